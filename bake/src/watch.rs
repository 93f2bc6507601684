//! `sketch-bake --watch`: rebake when a source mesh or the parameter file changes.
//!
//! The parent directories are watched, not the files, so that editors that save by writing a
//! temporary file and renaming it, or by deleting and re-creating, are seen; events are
//! debounced (a burst of them within [`QUIET`] is one rebake). A changed source rebakes its own
//! output, a changed parameter file every output; the [`Cache`] (kept in memory as well as on
//! disk) makes each rebake recompute only the stages whose inputs changed. A source or parameter
//! file that fails to read is reported and the last good output stays untouched (outputs are
//! only ever replaced whole, by rename).

use crate::{bake, bake_batch, BakeError, BakeReport, BatchJob, Cache, Params, Progress};
use notify::{RecursiveMode, Watcher};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How long the files must stay quiet before a rebake.
pub const QUIET: Duration = Duration::from_millis(50);

/// What to watch: the jobs, and for a batch the output root that holds the shared TAM.
pub struct WatchPlan<'a> {
    pub jobs: &'a [BatchJob],
    /// `None` for one model baked to one file (`bake`), `Some(root)` for a batch (`bake_batch`).
    pub batch_root: Option<&'a Path>,
    pub config: Option<&'a Path>,
}

/// Bakes everything once, then again after every change, until the process is stopped. `log`
/// receives one line per bake or problem.
pub fn watch(
    plan: &WatchPlan,
    cache: &Cache,
    progress: Progress,
    log: &mut dyn FnMut(String),
) -> Result<(), BakeError> {
    let sources: Vec<PathBuf> = plan.jobs.iter().map(|j| absolute(&j.input)).collect();
    let config = plan.config.map(absolute);
    let watched: BTreeSet<PathBuf> = sources.iter().cloned().chain(config.clone()).collect();
    let (sender, events) = mpsc::channel();
    let mut watcher = notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
        let _ = sender.send(event);
    })
    .map_err(|e| BakeError::Unfinished(format!("cannot watch files: {e}")))?;
    let directories: BTreeSet<PathBuf> = watched
        .iter()
        .map(|p| p.parent().unwrap_or(Path::new(".")).to_owned())
        .collect();
    for dir in &directories {
        watcher
            .watch(dir, RecursiveMode::NonRecursive)
            .map_err(|e| BakeError::input(dir, format!("cannot watch: {e}")))?;
    }

    let all: Vec<usize> = (0..plan.jobs.len()).collect();
    rebake(plan, &all, cache, progress, log);
    loop {
        let mut changed = BTreeSet::new();
        let event = events
            .recv()
            .map_err(|_| BakeError::Unfinished("the file watcher stopped".to_owned()))?;
        if !touched(&event, &watched, &mut changed) {
            continue;
        }
        // Let the burst settle: an editor's save is several events. Only events about the
        // watched files extend the wait (readers of the output make events of their own).
        let mut quiet_from = Instant::now() + QUIET;
        loop {
            let left = quiet_from.saturating_duration_since(Instant::now());
            match events.recv_timeout(left) {
                Ok(event) => {
                    if touched(&event, &watched, &mut changed) {
                        quiet_from = Instant::now() + QUIET;
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => break,
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(BakeError::Unfinished("the file watcher stopped".to_owned()))
                }
            }
        }
        let jobs: Vec<usize> = match &config {
            Some(c) if changed.contains(c) => all.clone(),
            _ => (0..plan.jobs.len())
                .filter(|&i| changed.contains(&sources[i]))
                .collect(),
        };
        rebake(plan, &jobs, cache, progress, log);
    }
}

/// Bakes the jobs `which` and logs what each bake did.
fn rebake(
    plan: &WatchPlan,
    which: &[usize],
    cache: &Cache,
    progress: Progress,
    log: &mut dyn FnMut(String),
) {
    let start = Instant::now();
    let params = match plan
        .config
        .map_or_else(|| Ok(Params::default()), Params::from_file)
    {
        Ok(p) => p,
        Err(e) => return log(format!("error: {e}; the last good outputs stay")),
    };
    let results: Vec<Result<BakeReport, BakeError>> = match plan.batch_root {
        None => which
            .iter()
            .map(|&i| {
                let job = &plan.jobs[i];
                bake(&job.input, &job.output, &params, cache, progress)
            })
            .collect(),
        Some(root) => {
            let jobs: Vec<BatchJob> = which.iter().map(|&i| plan.jobs[i].clone()).collect();
            match bake_batch(&jobs, root, &params, cache, progress) {
                Ok(batch) => batch.results,
                Err(e) => vec![Err(e)],
            }
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    for result in results {
        match result {
            Ok(report) => log(format!(
                "baked {} in {seconds:.2} s ({})",
                report.output.display(),
                describe(&report)
            )),
            Err(e) => log(format!("error: {e}; the last good output stays")),
        }
    }
}

/// "reused: curvature, field; computed: tam, paper".
pub fn describe(report: &BakeReport) -> String {
    let (reused, computed) = report.stages();
    let list = |names: Vec<&str>| {
        if names.is_empty() {
            "nothing".to_owned()
        } else {
            names.join(", ")
        }
    };
    format!("reused: {}; computed: {}", list(reused), list(computed))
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

/// Adds the watched files an event touches to `changed`; says whether there were any. A
/// watcher error counts as touching everything.
fn touched(
    event: &notify::Result<notify::Event>,
    watched: &BTreeSet<PathBuf>,
    changed: &mut BTreeSet<PathBuf>,
) -> bool {
    let event = match event {
        Ok(event) if event.kind.is_access() => return false,
        Ok(event) => event,
        Err(_) => {
            changed.extend(watched.iter().cloned());
            return true;
        }
    };
    let mut any = false;
    for path in event.paths.iter().map(|p| absolute(p)) {
        if watched.contains(&path) {
            changed.insert(path);
            any = true;
        }
    }
    any
}
