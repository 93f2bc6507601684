//! The `--report` file of a batch (every model's report or its error, the caches used), and
//! the merge of the reports of a batch's shards into the report of the whole batch.

use crate::remote::RemoteStats;
use crate::{BakeError, BakeReport, BatchJob};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// A run's report, as written.
#[derive(Debug, Clone)]
pub struct Report {
    /// `K/N` when the run baked one shard of a batch.
    pub shard: Option<String>,
    pub cache: Option<PathBuf>,
    pub remote_cache: Option<RemoteStats>,
    /// One entry per job, in job order.
    pub models: Vec<Value>,
}

impl Report {
    /// The report of `jobs` and their `results`, with no cache named.
    pub fn new(jobs: &[BatchJob], results: &[Result<BakeReport, BakeError>]) -> Self {
        let models = jobs
            .iter()
            .zip(results)
            .map(|(job, result)| match result {
                Ok(report) => serde_json::to_value(report).unwrap_or_default(),
                Err(e) => json!({
                    "input": job.input,
                    "output": job.output,
                    "error": e.to_string(),
                }),
            })
            .collect();
        Report {
            shard: None,
            cache: None,
            remote_cache: None,
            models,
        }
    }

    pub fn to_json(&self) -> Value {
        json!({
            "generator": crate::GENERATOR,
            "shard": self.shard,
            "cache": self.cache,
            "remote_cache": self.remote_cache,
            "models": self.models,
        })
    }

    /// Writes the report to `path` (atomically).
    pub fn write(&self, path: &Path) -> Result<(), BakeError> {
        let text = serde_json::to_string_pretty(&self.to_json()).unwrap_or_default();
        Ok(sketch_formats::write_atomic(path, text.as_bytes())?)
    }
}

/// Reads the shards' `reports` and writes the report of the whole batch to `output`: every
/// model once, sorted by output path; each shard's cache use under `shards`. Reports of
/// another generator, or two that hold the same model, are an error naming the file.
pub fn merge(reports: &[PathBuf], output: &Path) -> Result<(), BakeError> {
    let mut models: Vec<Value> = Vec::new();
    let mut shards = Vec::new();
    for path in reports {
        let bytes = sketch_formats::read_regular_file(path, 1 << 30)?;
        let report: Value = serde_json::from_slice(&bytes)
            .map_err(|e| BakeError::input(path, format!("not a report: {e}")))?;
        if report["generator"] != crate::GENERATOR {
            return Err(BakeError::input(
                path,
                format!(
                    "written by {}, not {}: shards must be baked by the same tool",
                    report["generator"],
                    crate::GENERATOR
                ),
            ));
        }
        let Some(found) = report["models"].as_array() else {
            return Err(BakeError::input(path, "not a report: no models"));
        };
        for model in found {
            if models.iter().any(|m| m["output"] == model["output"]) {
                return Err(BakeError::input(
                    path,
                    format!(
                        "{} is also in an earlier report: these are not shards of one batch",
                        model["output"]
                    ),
                ));
            }
            models.push(model.clone());
        }
        shards.push(json!({
            "report": path,
            "shard": report["shard"],
            "cache": report["cache"],
            "remote_cache": report["remote_cache"],
        }));
    }
    models.sort_by(|a, b| a["output"].as_str().cmp(&b["output"].as_str()));
    let merged = json!({
        "generator": crate::GENERATOR,
        "shards": shards,
        "models": models,
    });
    let text = serde_json::to_string_pretty(&merged).unwrap_or_default();
    Ok(sketch_formats::write_atomic(output, text.as_bytes())?)
}
