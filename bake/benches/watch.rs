//! Watch-mode latency: from the write of a changed parameter file (or mesh) to the new output on
//! disk, through the real `sketch-bake --watch` process, for a 100k-vertex torus:
//! `cargo bench -p sketch-bake --bench watch` (add `-- VERTICES` for another size).
//!
//! Each change is new (a fresh seed, alignment or scale), so it is computed, not found in the
//! cache. The time includes the debounce ([`sketch_bake::watch::QUIET`]) and the write.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

#[path = "support/torus.rs"]
mod torus;

const RUNS: usize = 5;

fn main() {
    let vertices = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(100_000);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let written = torus::torus_ply(&d.join("torus.ply"), vertices);
    let config = |tam_seed: u64, alignment: f64| {
        std::fs::write(
            d.join("bake.toml"),
            format!("[tam]\nseed = {tam_seed}\n[field]\nalignment = {alignment}\n"),
        )
        .unwrap()
    };
    config(1, 1.0);
    let mut child = Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
        .current_dir(d)
        .args(["--watch", "-q", "--cache", "cache", "-c", "bake.toml"])
        .args(["torus.ply", "-o", "torus.glb"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (sender, lines) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = sender.send((Instant::now(), line));
        }
    });
    let next = || loop {
        let (at, line) = lines
            .recv_timeout(Duration::from_secs(120))
            .expect("the watcher reports");
        if line.starts_with("baked") || line.starts_with("error") {
            return (at, line);
        }
    };
    let (_, first) = next();
    println!("torus, {written} vertices; first bake: {first}");

    let measure = |label: &str, change: &mut dyn FnMut(usize)| {
        let mut times = Vec::new();
        let mut last = String::new();
        for run in 0..RUNS {
            std::thread::sleep(Duration::from_millis(300));
            let start = Instant::now();
            change(run);
            let (at, line) = next();
            assert!(line.starts_with("baked"), "{line}");
            times.push(at.duration_since(start).as_secs_f64());
            last = line;
        }
        times.sort_by(f64::total_cmp);
        println!(
            "{label:<16} median {:.3} s, best {:.3} s  [{}]",
            times[RUNS / 2],
            times[0],
            last.split_once('(')
                .map_or("", |(_, s)| s.trim_end_matches(')'))
        );
    };
    measure("TAM only", &mut |run| config(100 + run as u64, 1.0));
    measure("smoothing only", &mut |run| {
        config(100 + RUNS as u64 - 1, 1.5 + run as f64)
    });
    measure("mesh", &mut |run| {
        torus::torus_ply_scaled(
            &d.join("torus.ply"),
            vertices,
            1.0 + 0.01 * (run + 1) as f32,
        );
    });
    let _ = child.kill();
    let _ = child.wait();
}
