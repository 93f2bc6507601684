//! `sketch-bake`: the offline half of the sketch renderer.
//!
//! The bake ([`bake`], in `pipeline.rs`) is a pipeline of stages, each a function of its inputs and
//! parameters: load ([`mesh::load_model`]) → weld ([`mesh::weld_surface`]) → curvature
//! ([`curvature::estimate`]) → stroke field ([`field::line_field`]) → feature lines ([`lines::feature_lines`]) → TAM and paper
//! ([`tam::textures`]) → write (`sketch_formats::write_baked`). The curvature, field, TAM and
//! paper go through the [`cache`], so a rebake recomputes only what its inputs changed; [`jobs`]
//! says what a run bakes and [`watch`] rebakes on change.

pub mod cache;
pub mod curvature;
mod error;
pub mod field;
pub mod inspect;
pub mod jobs;
pub mod lines;
pub mod mesh;
pub mod params;
mod pipeline;
mod progress;
pub mod remote;
pub mod report;
mod rounding;
pub mod tam;
pub mod watch;

pub use cache::{Cache, Reuse};
pub use error::BakeError;
pub use params::{Params, WeldParams};
pub use pipeline::{
    bake, bake_batch, output_container, BakeReport, BatchJob, BatchReport, MeshSummary,
};
pub use progress::{Meter, Progress};

/// Written into every output as the glTF `asset.generator` and the extension's `generator`.
pub const GENERATOR: &str = concat!("sketch-bake ", env!("CARGO_PKG_VERSION"));

/// BLAKE3 of `bytes`, on every core for a large input (the same hash as `blake3::hash`): a
/// source file or a cache entry is tens of megabytes, which one core hashes in tens of
/// milliseconds while the other waits.
pub(crate) fn content_hash(bytes: &[u8]) -> blake3::Hash {
    blake3::Hasher::new().update_rayon(bytes).finalize()
}
