//! Inputs the fuzz targets (fuzz/, scripts/fuzz) once crashed on, kept in fuzz/regressions/TARGET/
//! and checked here with the targets' own properties on every test run.

use sketch_formats::{Ktx2Texture, ReadPolicy};
use std::path::{Path, PathBuf};

fn inputs(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/regressions")
        .join(target);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut out: Vec<_> = entries
        .flatten()
        .map(|e| e.path())
        .map(|p| (p.clone(), std::fs::read(&p).unwrap()))
        .collect();
    out.sort();
    out
}

#[test]
fn ktx2_inputs_read_as_an_error_or_round_trip() {
    let cases = inputs("ktx2_read");
    assert!(!cases.is_empty(), "the empty-key regression is kept");
    for (path, bytes) in cases {
        match Ktx2Texture::from_bytes(&bytes) {
            Err(e) => eprintln!("{}: {e}", path.display()),
            Ok(texture) => {
                let written = texture.to_bytes().unwrap_or_else(|e| {
                    panic!("{}: reads but does not write: {e}", path.display())
                });
                let again = Ktx2Texture::from_bytes(&written).unwrap();
                assert_eq!(again.levels, texture.levels, "{}", path.display());
            }
        }
    }
}

#[test]
fn baked_asset_inputs_read_as_an_error_or_an_asset() {
    for (path, bytes) in inputs("baked_asset_read") {
        let _ = sketch_formats::parse_baked(&bytes, &path, &ReadPolicy::default());
    }
}
