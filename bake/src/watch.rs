//! `sketch-bake --watch`: rebake when a source mesh, the parameter file or a paper image it
//! names changes.
//!
//! The parent directories are watched, not the files, so that editors that save by writing a
//! temporary file and renaming it, or by deleting and re-creating, are seen; events are
//! debounced (a burst of them within [`QUIET`] is one rebake). A changed source rebakes its own
//! output, a changed parameter file every output, a mesh file that appears under a watched
//! directory is baked too; the [`Cache`] (kept in memory as well as on disk) makes each rebake
//! recompute only the stages whose inputs changed. A source or parameter file that fails to
//! read is reported and the last good output stays untouched (outputs are only ever replaced
//! whole, by rename).

use crate::jobs::Sources;
use crate::params::ParamsSource;
use crate::{BakeError, BakeReport, BatchJob, Cache, Params, Progress};
use notify::{RecursiveMode, Watcher};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How long the files must stay quiet before a rebake.
pub const QUIET: Duration = Duration::from_millis(50);

/// The files a watch session reacts to.
struct Watched {
    jobs: Vec<BatchJob>,
    /// The jobs' sources, absolute, in job order.
    sources: Vec<PathBuf>,
    config: Option<PathBuf>,
    /// The paper image and height map the parameter file names, absolute: a change to one is a
    /// change of the parameters.
    paper: Vec<PathBuf>,
    /// A batch's directory inputs, absolute: a mesh file appearing or vanishing under one
    /// changes the jobs.
    directories: Vec<PathBuf>,
}

impl Watched {
    fn new(sources: &Sources, config: Option<&Path>, log: &mut dyn FnMut(String)) -> Watched {
        let (jobs, problems) = sources.jobs();
        for problem in problems {
            log(format!("error: {problem}"));
        }
        Watched {
            sources: jobs.iter().map(|j| absolute(&j.input)).collect(),
            jobs,
            config: config.map(absolute),
            paper: paper_files(config),
            directories: sources.directories().iter().map(|d| absolute(d)).collect(),
        }
    }

    /// Whether `path` (absolute) is something this session watches; notes what in `changes`.
    fn note(&self, path: &Path, changes: &mut Changes) -> bool {
        if self.config.as_deref() == Some(path) || self.paper.iter().any(|p| p == path) {
            changes.config = true;
        } else if let Some(i) = self.sources.iter().position(|s| s == path) {
            changes.sources.insert(i);
            // A source found in a directory that is gone for good stops being one.
            changes.replan |= self.directories.iter().any(|d| path.starts_with(d));
        } else if self.directories.iter().any(|d| path.starts_with(d))
            && crate::mesh::SourceFormat::of(path).is_ok()
        {
            changes.replan = true;
        } else {
            return false;
        }
        true
    }
}

#[derive(Default)]
struct Changes {
    config: bool,
    /// Jobs whose source changed, by index.
    sources: BTreeSet<usize>,
    /// A source may have appeared or gone under a watched directory.
    replan: bool,
}

/// Bakes everything once, then again after every change, until the process is stopped. `log`
/// receives one line per bake or problem.
pub fn watch(
    sources: &Sources,
    params: &ParamsSource,
    cache: &Cache,
    progress: Progress,
    log: &mut dyn FnMut(String),
) -> Result<(), BakeError> {
    let config = params.config.as_deref();
    let mut watched = Watched::new(sources, config, log);
    let (sender, events) = mpsc::channel();
    let mut watcher = notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
        let _ = sender.send(event);
    })
    .map_err(|e| BakeError::Unfinished(format!("cannot watch files: {e}")))?;
    let recursive: BTreeSet<PathBuf> = watched.directories.iter().cloned().collect();
    for dir in &recursive {
        watcher
            .watch(dir, RecursiveMode::Recursive)
            .map_err(|e| BakeError::input(dir, format!("cannot watch: {e}")))?;
    }
    // The folders of single files; the paper's may change with the parameter file.
    let mut flat = BTreeSet::new();
    let mut watch_folders_of = |watched: &Watched, log: &mut dyn FnMut(String)| {
        let files = watched.sources.iter().chain(&watched.config);
        for file in files.chain(&watched.paper) {
            let dir = file.parent().unwrap_or(Path::new(".")).to_owned();
            if recursive.iter().any(|r| dir.starts_with(r)) || flat.contains(&dir) {
                continue;
            }
            match watcher.watch(&dir, RecursiveMode::NonRecursive) {
                Ok(()) => {
                    flat.insert(dir);
                }
                Err(e) => log(format!("error: {}: cannot watch: {e}", dir.display())),
            }
        }
    };
    watch_folders_of(&watched, log);

    let all: Vec<usize> = (0..watched.jobs.len()).collect();
    rebake(sources, &watched.jobs, &all, params, cache, progress, log);
    loop {
        let mut changes = Changes::default();
        let event = events
            .recv()
            .map_err(|_| BakeError::Unfinished("the file watcher stopped".to_owned()))?;
        if !touched(&event, &watched, &mut changes) {
            continue;
        }
        // Let the burst settle: an editor's save is several events. Only events about the
        // watched files extend the wait (readers of the output make events of their own).
        let mut quiet_from = Instant::now() + QUIET;
        loop {
            let left = quiet_from.saturating_duration_since(Instant::now());
            match events.recv_timeout(left) {
                Ok(event) => {
                    if touched(&event, &watched, &mut changes) {
                        quiet_from = Instant::now() + QUIET;
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => break,
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(BakeError::Unfinished("the file watcher stopped".to_owned()))
                }
            }
        }
        let mut which: Vec<usize> = changes.sources.iter().copied().collect();
        if changes.replan {
            // Keep the changed jobs by their source, and add the new ones.
            let changed: BTreeSet<PathBuf> =
                which.iter().map(|&i| watched.sources[i].clone()).collect();
            let before: BTreeSet<PathBuf> = watched.sources.iter().cloned().collect();
            watched = Watched::new(sources, config, log);
            for gone in before.difference(&watched.sources.iter().cloned().collect()) {
                log(format!(
                    "{}: no longer a source; its output stays",
                    gone.display()
                ));
            }
            which = (0..watched.jobs.len())
                .filter(|&i| {
                    changed.contains(&watched.sources[i]) || !before.contains(&watched.sources[i])
                })
                .collect();
        }
        if changes.config {
            which = (0..watched.jobs.len()).collect();
            watched.paper = paper_files(config);
            watch_folders_of(&watched, log);
        }
        rebake(sources, &watched.jobs, &which, params, cache, progress, log);
    }
}

/// The paper image and height map named by the parameter file, absolute (none when it does not
/// read: the bake reports that).
fn paper_files(config: Option<&Path>) -> Vec<PathBuf> {
    Params::load(config).map_or_else(
        |_| Vec::new(),
        |p| {
            [p.paper.image, p.paper.height_map]
                .into_iter()
                .flatten()
                .map(|f| absolute(&f))
                .collect()
        },
    )
}

/// Bakes the jobs `which` and logs what each bake did.
fn rebake(
    sources: &Sources,
    jobs: &[BatchJob],
    which: &[usize],
    params: &ParamsSource,
    cache: &Cache,
    progress: Progress,
    log: &mut dyn FnMut(String),
) {
    if which.is_empty() {
        return;
    }
    let start = Instant::now();
    let params = match params.load() {
        Ok(p) => p,
        Err(e) => return log(format!("error: {e}; the last good outputs stay")),
    };
    let jobs: Vec<BatchJob> = which.iter().map(|&i| jobs[i].clone()).collect();
    let results: Vec<Result<BakeReport, BakeError>> =
        match sources.bake(&jobs, &params, cache, progress) {
            Ok(batch) => batch.results,
            Err(e) => vec![Err(e)],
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

/// Notes in `changes` what an event touches; says whether it touched anything watched. A
/// watcher error counts as a change of everything.
fn touched(
    event: &notify::Result<notify::Event>,
    watched: &Watched,
    changes: &mut Changes,
) -> bool {
    let event = match event {
        Ok(event) if event.kind.is_access() => return false,
        Ok(event) => event,
        Err(_) => {
            changes.config = true;
            changes.replan = true;
            return true;
        }
    };
    let mut any = false;
    for path in &event.paths {
        any |= watched.note(&absolute(path), changes);
    }
    any
}
