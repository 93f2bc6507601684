//! What a run bakes: one source to one file, or a batch of sources and directories into an
//! output directory that mirrors their trees.

use crate::{bake, bake_batch, BakeError, BatchJob, BatchReport, Cache, Params, Progress};
use std::path::{Path, PathBuf};

/// The sources of a run.
#[derive(Debug, Clone)]
pub enum Sources {
    /// One source baked to one file, with its sidecar TAM (if any) beside it.
    One(BatchJob),
    /// Files and directories (searched recursively by extension) baked into `root`, each
    /// directory's files at the same relative path, as `.<extension>`.
    Batch {
        inputs: Vec<PathBuf>,
        root: PathBuf,
        extension: String,
    },
}

impl Sources {
    /// The jobs, in a stable order, and the problems met finding them (an input that cannot be
    /// read, two sources that would write the same output), one line each.
    pub fn jobs(&self) -> (Vec<BatchJob>, Vec<String>) {
        match self {
            Sources::One(job) => (vec![job.clone()], Vec::new()),
            Sources::Batch {
                inputs,
                root,
                extension,
            } => batch_jobs(inputs, root, extension),
        }
    }

    /// Bakes `jobs` (some or all of [`Sources::jobs`]): one model with [`bake`], a batch with
    /// [`bake_batch`] into its root.
    pub fn bake(
        &self,
        jobs: &[BatchJob],
        params: &Params,
        cache: &Cache,
        progress: Progress,
    ) -> Result<BatchReport, BakeError> {
        match self {
            Sources::One(job) => Ok(BatchReport {
                sidecars: Vec::new(),
                results: vec![bake(&job.input, &job.output, params, cache, progress)],
            }),
            Sources::Batch { root, .. } => bake_batch(jobs, root, params, cache, progress),
        }
    }

    /// The directories searched for sources (a batch's directory inputs).
    pub fn directories(&self) -> Vec<PathBuf> {
        match self {
            Sources::One(_) => Vec::new(),
            Sources::Batch { inputs, .. } => {
                inputs.iter().filter(|i| i.is_dir()).cloned().collect()
            }
        }
    }
}

fn batch_jobs(inputs: &[PathBuf], root: &Path, extension: &str) -> (Vec<BatchJob>, Vec<String>) {
    let mut jobs: Vec<BatchJob> = Vec::new();
    let mut problems = Vec::new();
    let add = |input: PathBuf,
               relative: PathBuf,
               jobs: &mut Vec<BatchJob>,
               problems: &mut Vec<String>| {
        let target = root.join(relative.with_extension(extension));
        match jobs.iter().find(|j| j.output == target) {
            Some(earlier) => problems.push(format!(
                "{}: would write {}, as {} does",
                input.display(),
                target.display(),
                earlier.input.display()
            )),
            None => jobs.push(BatchJob {
                input,
                output: target,
            }),
        }
    };
    for input in inputs {
        if input.is_dir() {
            let mut files = Vec::new();
            // The outputs are sources of a supported type too: never bake them again.
            let skip = std::path::absolute(root).ok();
            if let Err(e) = walk(input, skip.as_deref(), &mut files) {
                problems.push(format!("{}: {e}", input.display()));
            }
            files.sort();
            for file in files {
                let relative = file.strip_prefix(input).unwrap_or(&file).to_owned();
                add(file, relative, &mut jobs, &mut problems);
            }
        } else if input.exists() {
            let name = PathBuf::from(input.file_name().unwrap_or_default());
            add(input.clone(), name, &mut jobs, &mut problems);
        } else {
            problems.push(format!("{}: no such file or directory", input.display()));
        }
    }
    (jobs, problems)
}

/// Every file under `dir` that the bake reads, by extension, outside `skip`.
fn walk(dir: &Path, skip: Option<&Path>, files: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if skip.is_some_and(|s| std::path::absolute(&path).is_ok_and(|p| p == s)) {
            continue;
        }
        if path.is_dir() {
            walk(&path, skip, files)?;
        } else if crate::mesh::SourceFormat::of(&path).is_ok() {
            files.push(path);
        }
    }
    Ok(())
}

/// One machine's share of a batch, `index` of `count` (from 1), as `--shard K/N` gives it: N
/// machines of a CI matrix split a batch with no coordinator, each model in exactly one shard.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let expected = || format!("{text:?}: K/N expected, with 1 <= K <= N (e.g. 2/4)");
        let (k, n) = text.split_once('/').ok_or_else(expected)?;
        let (index, count) = (
            k.trim().parse().map_err(|_| expected())?,
            n.trim().parse().map_err(|_| expected())?,
        );
        if index == 0 || index > count {
            return Err(expected());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// Whether the model at `relative` (its output's path inside the batch's output
    /// directory) is this shard's: by a hash of the path with `/` between its parts, the same
    /// on every machine and platform.
    pub fn holds(&self, relative: &Path) -> bool {
        let parts: Vec<String> = relative
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        let hash = blake3::hash(parts.join("/").as_bytes());
        let mut first = [0u8; 8];
        first.copy_from_slice(&hash.as_bytes()[..8]);
        u64::from_le_bytes(first) % self.count as u64 == (self.index - 1) as u64
    }

    /// The jobs of a batch into `root` that are this shard's.
    pub fn jobs(&self, jobs: Vec<BatchJob>, root: &Path) -> Vec<BatchJob> {
        jobs.into_iter()
            .filter(|job| self.holds(job.output.strip_prefix(root).unwrap_or(&job.output)))
            .collect()
    }
}

#[cfg(test)]
mod shard_tests {
    use super::*;

    #[test]
    fn shards_parse_and_split_a_batch_into_disjoint_parts_that_cover_it() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
        for bad in ["0/4", "5/4", "1", "a/b", "1/0", "/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        let root = Path::new("out");
        let batch = |models: usize| -> Vec<BatchJob> {
            (0..models)
                .map(|i| BatchJob {
                    input: PathBuf::from(format!("in/part{i}.obj")),
                    output: root.join(format!("sub{}/part{i}.glb", i % 3)),
                })
                .collect()
        };
        // N from 1 to 5 over a batch of 40: every model in exactly one shard.
        let jobs = batch(40);
        for count in 1..=5 {
            let shards: Vec<Vec<BatchJob>> = (1..=count)
                .map(|index| Shard { index, count }.jobs(jobs.clone(), root))
                .collect();
            let mut all: Vec<&BatchJob> = shards.iter().flatten().collect();
            assert_eq!(all.len(), jobs.len(), "{count} shards: each model once");
            all.sort_by(|a, b| a.output.cmp(&b.output));
            all.dedup();
            assert_eq!(all.len(), jobs.len(), "{count} shards: no model twice");
        }
        // And about evenly: 200 models in 4 shards of 50 ± 20.
        let jobs = batch(200);
        for index in 1..=4 {
            let share = Shard { index, count: 4 }.jobs(jobs.clone(), root).len();
            assert!((30..=70).contains(&share), "a fair share: {share}");
        }
    }
}
