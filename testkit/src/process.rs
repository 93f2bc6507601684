//! Child processes that must finish: a hang is a failure with the command named, not a CI run
//! that stops at its time limit.

use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs `command` with no input, its output captured; panics naming it if it has not finished
/// after `deadline` (and kills it).
pub fn output_within(command: &mut Command, deadline: Duration) -> Output {
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{command:?} does not start: {e}"));
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > deadline {
            let _ = child.kill();
            panic!("{command:?} hung for {deadline:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}
