#![allow(dead_code)] // each target uses what it needs
//! What the import targets share: an empty folder that anchors the relative URIs a fuzzed
//! glTF names (so nothing it names exists, unless it names its own folder's absent files).

use std::path::PathBuf;

/// `name` inside a folder made empty for this fuzzing process.
pub fn anchored(name: &str) -> PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("sketch-fuzz-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        dir
    })
    .join(name)
}

/// Imports `data` as the source file `name` (its extension picks the reader): load, weld,
/// normals where missing, then the weld stage and the topology report of every mesh.
pub fn import(name: &str, data: &[u8]) {
    let path = anchored(name);
    let policy = sketch_formats::ReadPolicy::default();
    if let Ok(model) = sketch_bake::mesh::load_model_from(
        &path,
        data,
        &Default::default(),
        &policy,
        &sketch_bake::Meter::hidden(),
    ) {
        for mesh in &model.meshes {
            let welded = mesh.welded(1e-6);
            let _ = sketch_bake::mesh::topology(&welded.positions, &welded.triangles);
        }
    }
}
