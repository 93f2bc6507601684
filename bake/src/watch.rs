//! `sketch-bake --watch`: rebake when the source mesh or the parameter file changes.
//!
//! The parent directories are watched, not the files, so that editors that save by writing a
//! temporary file and renaming it, or by deleting and re-creating, are seen; events are
//! debounced (a burst of them within [`QUIET`] is one rebake). Each rebake reuses, from a
//! [`StageCache`], the half of the bake whose inputs did not change. A source or parameter file
//! that fails to read is reported and the last good output stays untouched (outputs are only
//! ever replaced whole, by rename).

use crate::{bake_cached, BakeError, Params, Progress, StageCache};
use notify::{RecursiveMode, Watcher};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How long the files must stay quiet before a rebake.
pub const QUIET: Duration = Duration::from_millis(150);

/// Bakes once, then again after every change, until the process is stopped. `log` receives one
/// line per bake or problem.
pub fn watch(
    input: &Path,
    output: &Path,
    config: Option<&Path>,
    progress: Progress,
    log: &mut dyn FnMut(String),
) -> Result<(), BakeError> {
    let watched: Vec<PathBuf> = std::iter::once(input).chain(config).map(absolute).collect();
    let (sender, events) = mpsc::channel();
    let mut watcher = notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
        let _ = sender.send(event);
    })
    .map_err(|e| BakeError::Unfinished(format!("cannot watch files: {e}")))?;
    let mut directories: Vec<PathBuf> = watched
        .iter()
        .map(|p| p.parent().unwrap_or(Path::new(".")).to_owned())
        .collect();
    directories.dedup();
    for dir in &directories {
        watcher
            .watch(dir, RecursiveMode::NonRecursive)
            .map_err(|e| BakeError::input(dir, format!("cannot watch: {e}")))?;
    }
    let mut cache = StageCache::default();
    let rebake = |cache: &mut StageCache, log: &mut dyn FnMut(String)| {
        let start = Instant::now();
        let params = match config.map_or_else(|| Ok(Params::default()), Params::from_file) {
            Ok(p) => p,
            Err(e) => return log(format!("error: {e}; the last good output stays")),
        };
        match bake_cached(input, output, &params, cache, progress) {
            Ok((report, used)) => log(format!(
                "baked {} in {:.2} s (curvature and field: {}, TAM and paper: {})",
                report.output.display(),
                start.elapsed().as_secs_f64(),
                if used.mesh_reused {
                    "reused"
                } else {
                    "computed"
                },
                if used.textures_reused {
                    "reused"
                } else {
                    "computed"
                },
            )),
            Err(e) => log(format!("error: {e}; the last good output stays")),
        }
    };
    rebake(&mut cache, log);
    loop {
        let event = events
            .recv()
            .map_err(|_| BakeError::Unfinished("the file watcher stopped".to_owned()))?;
        if !concerns(&event, &watched) {
            continue;
        }
        // Let the burst settle: an editor's save is several events. Only events about the
        // watched files extend the wait (readers of the output make events of their own).
        let mut quiet_from = Instant::now() + QUIET;
        loop {
            let left = quiet_from.saturating_duration_since(Instant::now());
            match events.recv_timeout(left) {
                Ok(event) if concerns(&event, &watched) => quiet_from = Instant::now() + QUIET,
                Ok(_) => {}
                Err(mpsc::RecvTimeoutError::Timeout) => break,
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(BakeError::Unfinished("the file watcher stopped".to_owned()))
                }
            }
        }
        rebake(&mut cache, log);
    }
}

fn absolute(path: &Path) -> PathBuf {
    let path = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
    // Resolve the directory (symlinks, ..) but not the file, which may not exist mid-save.
    match (path.parent(), path.file_name()) {
        (Some(dir), Some(name)) => dir
            .canonicalize()
            .unwrap_or_else(|_| dir.to_owned())
            .join(name),
        _ => path,
    }
}

/// Whether an event touches one of the watched files (by name in its directory).
fn concerns(event: &notify::Result<notify::Event>, watched: &[PathBuf]) -> bool {
    let Ok(event) = event else { return true };
    if event.kind.is_access() {
        return false;
    }
    event.paths.iter().any(|p| watched.contains(&absolute(p)))
}
