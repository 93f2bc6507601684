//! The on-disk stage cache, seen through `sketch-bake --report`: a rebake recomputes only the
//! stages whose inputs changed, and what comes from the cache is byte for byte what a fresh
//! bake makes.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn meshes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes")
}

/// Runs `sketch-bake ARGS... --report report.json` in `dir` and returns the report.
fn bake(dir: &Path, args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
        .current_dir(dir)
        .args(["-q", "--report", "report.json"])
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap()
}

/// Each model's stages as "name: reused|computed" (mesh stages of every mesh alike).
fn stages(report: &Value) -> Vec<Vec<String>> {
    report["models"]
        .as_array()
        .unwrap()
        .iter()
        .map(|model| {
            let mut out = Vec::new();
            for stage in ["curvature", "field"] {
                let uses: Vec<&str> = model["meshes"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|m| m[stage].as_str().unwrap())
                    .collect();
                assert!(uses.windows(2).all(|w| w[0] == w[1]), "{uses:?}");
                out.push(format!("{stage}: {}", uses[0]));
            }
            for stage in ["tam", "paper"] {
                out.push(format!("{stage}: {}", model[stage].as_str().unwrap()));
            }
            out
        })
        .collect()
}

fn expect(report: &Value, model: usize, expected: [&str; 4]) {
    let got = &stages(report)[model];
    let names = ["curvature", "field", "tam", "paper"];
    let expected: Vec<String> = names
        .iter()
        .zip(expected)
        .map(|(n, e)| format!("{n}: {e}"))
        .collect();
    assert_eq!(got, &expected);
}

const REUSED: &str = "reused";
const COMPUTED: &str = "computed";

#[test]
fn a_rebake_recomputes_only_the_stages_whose_inputs_changed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(meshes().join("bunny.obj"), d.join("bunny.obj")).unwrap();
    std::fs::copy(meshes().join("teapot.obj"), d.join("teapot.obj")).unwrap();
    std::fs::write(d.join("bake.toml"), "[tam]\nsize = 64\n").unwrap();
    let run = |input: &str, output: &str| {
        bake(
            d,
            &[input, "-o", output, "-c", "bake.toml", "--cache", "cache"],
        )
    };

    let first = run("bunny.obj", "a.glb");
    expect(&first, 0, [COMPUTED; 4]);
    let again = run("bunny.obj", "b.glb");
    expect(&again, 0, [REUSED; 4]);
    let fresh = bake(
        d,
        &["bunny.obj", "-o", "c.glb", "-c", "bake.toml", "--no-cache"],
    );
    expect(&fresh, 0, [COMPUTED; 4]);
    let bytes = |name: &str| std::fs::read(d.join(name)).unwrap();
    assert_eq!(bytes("a.glb"), bytes("b.glb"), "a cached bake is the same");
    assert_eq!(
        bytes("a.glb"),
        bytes("c.glb"),
        "and the same as a fresh one"
    );

    std::fs::write(d.join("bake.toml"), "[tam]\nsize = 64\nseed = 5\n").unwrap();
    expect(
        &run("bunny.obj", "a.glb"),
        0,
        [REUSED, REUSED, COMPUTED, REUSED],
    );
    std::fs::write(
        d.join("bake.toml"),
        "[tam]\nsize = 64\nseed = 5\n[field]\nsmoothing = \"thesis\"\n",
    )
    .unwrap();
    expect(
        &run("bunny.obj", "a.glb"),
        0,
        [REUSED, COMPUTED, REUSED, REUSED],
    );
    std::fs::write(
        d.join("bake.toml"),
        "[tam]\nsize = 64\nseed = 5\n[field]\nsmoothing = \"thesis\"\n[curvature]\nestimator = \"rings\"\n",
    )
    .unwrap();
    expect(
        &run("bunny.obj", "a.glb"),
        0,
        [COMPUTED, COMPUTED, REUSED, REUSED],
    );
    // Another mesh reuses the textures.
    expect(
        &run("teapot.obj", "t.glb"),
        0,
        [COMPUTED, COMPUTED, REUSED, REUSED],
    );
}

#[test]
fn a_corrupt_cache_entry_is_recomputed_and_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("bake.toml"), "[tam]\nsize = 64\n").unwrap();
    let bunny = meshes().join("bunny.obj");
    let run = |output: &str| {
        bake(
            d,
            &[
                bunny.to_str().unwrap(),
                "-o",
                output,
                "-c",
                "bake.toml",
                "--cache",
                "cache",
            ],
        )
    };
    run("a.glb");
    let entries: Vec<PathBuf> = std::fs::read_dir(d.join("cache"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(entries.len(), 4, "one entry per cached stage: {entries:?}");
    for entry in &entries {
        let mut bytes = std::fs::read(entry).unwrap();
        bytes.truncate(bytes.len() / 2);
        std::fs::write(entry, bytes).unwrap();
    }
    expect(&run("b.glb"), 0, [COMPUTED; 4]);
    expect(&run("c.glb"), 0, [REUSED; 4]);
    let bytes = |name: &str| std::fs::read(d.join(name)).unwrap();
    assert_eq!(bytes("a.glb"), bytes("b.glb"));
    assert_eq!(bytes("a.glb"), bytes("c.glb"));
}

#[test]
fn a_batch_rebake_recomputes_only_the_model_that_changed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let models = d.join("models");
    std::fs::create_dir_all(models.join("parts")).unwrap();
    std::fs::copy(meshes().join("bunny.obj"), models.join("bunny.obj")).unwrap();
    std::fs::copy(meshes().join("teapot.obj"), models.join("parts/part.obj")).unwrap();
    std::fs::write(d.join("bake.toml"), "[tam]\nsize = 64\n").unwrap();
    let run = || {
        bake(
            d,
            &["models", "-o", "out", "-c", "bake.toml", "--cache", "cache"],
        )
    };
    let first = run();
    expect(&first, 0, [COMPUTED, COMPUTED, COMPUTED, COMPUTED]);
    expect(&first, 1, [COMPUTED, COMPUTED, COMPUTED, COMPUTED]);
    // The part is re-exported as a different mesh.
    std::fs::copy(
        meshes().join("dragon_res4.ply"),
        models.join("parts/part.ply"),
    )
    .unwrap();
    std::fs::remove_file(models.join("parts/part.obj")).unwrap();
    let second = run();
    let outputs: Vec<&str> = second["models"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["output"].as_str().unwrap())
        .collect();
    assert_eq!(outputs, ["out/bunny.glb", "out/parts/part.glb"]);
    expect(&second, 0, [REUSED; 4]);
    expect(&second, 1, [COMPUTED, COMPUTED, REUSED, REUSED]);
}
