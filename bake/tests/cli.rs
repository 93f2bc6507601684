//! The `sketch-bake` command line on good and bad files: exit codes, messages, no output written.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn meshes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes")
}

/// A stage cache of this test run's own, so that nothing from earlier runs is reused.
fn test_cache() -> &'static Path {
    static DIR: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    DIR.get_or_init(|| tempfile::tempdir().unwrap()).path()
}

fn sketch_bake(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
        .env("SKETCH_BAKE_CACHE", test_cache())
        .args(args)
        .output()
        .expect("sketch-bake runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A failing run: exit code 1, one clear error line naming `name` and containing `problem`, no panic.
fn assert_clean_failure(out: &Output, name: &str, problem: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "exit code; stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(err.contains(name), "the message names {name}: {err}");
    assert!(
        err.to_lowercase().contains(&problem.to_lowercase()),
        "the message says {problem:?}: {err}"
    );
}

fn inspect_json(path: &Path) -> Value {
    let out = sketch_bake(&["inspect", "--json", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_slice(&out.stdout).expect("inspect --json prints JSON")
}

#[test]
fn inspect_reads_every_real_mesh() {
    let mut seen = 0;
    for entry in std::fs::read_dir(meshes()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "md") {
            continue;
        }
        let report = inspect_json(&path);
        let mesh = &report["meshes"][0];
        assert!(mesh["vertices"].as_u64().unwrap() > 0, "{}", path.display());
        assert!(mesh["topology"]["triangles"].as_u64().unwrap() > 0);
        seen += 1;
    }
    assert_eq!(seen, 10);
}

#[test]
fn welding_joins_the_seams_of_split_meshes() {
    let suzanne = inspect_json(&meshes().join("suzanne_seams.glb"));
    assert_eq!(suzanne["meshes"][0]["vertices"], 7872);
    assert_eq!(suzanne["meshes"][0]["welded_vertices"], 2012);
    let teapot = inspect_json(&meshes().join("teapot.obj"));
    assert_eq!(teapot["meshes"][0]["welded_vertices"], 529);
    let bunny = inspect_json(&meshes().join("bunny.obj"));
    assert_eq!(bunny["meshes"][0]["welded_vertices"], 1839);
    assert_eq!(bunny["meshes"][0]["topology"]["boundary_edges"], 0);
    assert_eq!(bunny["meshes"][0]["topology"]["components"], 1);
}

#[test]
fn topology_is_reported_honestly() {
    let dragon = inspect_json(&meshes().join("dragon_res4.ply"));
    assert_eq!(dragon["meshes"][0]["topology"]["non_manifold_edges"], 803);
    let cylinder = inspect_json(&meshes().join("cylinder_locally_refined.glb"));
    assert!(
        cylinder["meshes"][0]["topology"]["boundary_edges"]
            .as_u64()
            .unwrap()
            > 0,
        "an open cylinder has borders"
    );
    let box_ = inspect_json(&meshes().join("box_textured.glb"));
    assert_eq!(
        box_["meshes"][0]["welded_vertices"], 8,
        "a cube welds to its 8 corners"
    );
}

#[test]
fn inspect_text_names_the_weld() {
    let out = sketch_bake(&[
        "inspect",
        meshes().join("suzanne_seams.glb").to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("7872 -> 2012 welded"), "{text}");
}

#[test]
fn help_documents_the_commands_and_exit_codes() {
    let out = sketch_bake(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "inspect",
        "--config",
        "--print-default-config",
        "--quiet",
        "Exit status",
    ] {
        assert!(text.contains(needle), "--help lacks {needle}");
    }
}

#[test]
fn the_default_config_round_trips_through_config() {
    let out = sketch_bake(&["--print-default-config"]);
    assert!(out.status.success());
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("params.toml");
    std::fs::write(&config, &out.stdout).unwrap();
    let out = sketch_bake(&[
        "inspect",
        "--config",
        config.to_str().unwrap(),
        meshes().join("bunny.obj").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn unknown_config_keys_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("params.toml");
    std::fs::write(&config, "[weld]\ntolerence = 1e-5\n").unwrap();
    let out = sketch_bake(&[
        "inspect",
        "-c",
        config.to_str().unwrap(),
        meshes().join("bunny.obj").to_str().unwrap(),
    ]);
    assert_clean_failure(&out, "params.toml", "tolerence");
}

/// A parameter file with a small TAM and paper, so that bakes in debug builds stay quick.
fn small_config(dir: &Path, extra: &str) -> PathBuf {
    let config = dir.join("small.toml");
    std::fs::write(
        &config,
        format!("[tam]\nsize = 64\n[paper]\nsize = 32\n{extra}"),
    )
    .unwrap();
    config
}

#[test]
fn a_bake_writes_an_asset_that_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let config = small_config(dir.path(), "");
    let output = dir.path().join("bunny.glb");
    let out = sketch_bake(&[
        "-q",
        "-c",
        config.to_str().unwrap(),
        meshes().join("bunny.obj").to_str().unwrap(),
        "-o",
        output.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("singular faces"));
    let asset = sketch_formats::read_baked(&output).expect("the bake reads back");
    // Its 1,839 vertices and the few that the crease test splits (tests/flat_normals.rs).
    let vertices = asset.primitives[0].directions.len();
    assert!((1839..1839 + 92).contains(&vertices), "{vertices}");
    assert_eq!(asset.extension.source.name, "bunny.obj");
    assert_eq!(
        asset.extension.bake_parameters["curvature"]["estimator"],
        "jet"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        2,
        "config and output, no temporary left"
    );
}

#[test]
fn a_bake_is_byte_deterministic_across_runs_and_thread_counts() {
    // Build systems and remote caches reuse outputs by their bytes. bunny_38k is large enough
    // for the parallel stages (and the solver's reductions) to split across threads.
    let dir = tempfile::tempdir().unwrap();
    let config = small_config(dir.path(), "");
    let bytes = |threads: &str, name: &str| {
        let output = dir.path().join(name);
        let out = Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "-q",
                "--no-cache",
                "-c",
                config.to_str().unwrap(),
                meshes().join("bunny_38k.glb").to_str().unwrap(),
                "-o",
                output.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        std::fs::read(output).unwrap()
    };
    let one = bytes("1", "a.glb");
    assert_eq!(one, bytes("2", "b.glb"));
    assert_eq!(one, bytes("2", "c.glb"));
    assert_eq!(one, bytes("4", "d.glb"));
}

#[test]
fn gltf_output_with_a_shared_sidecar_tam() {
    let dir = tempfile::tempdir().unwrap();
    let config = small_config(dir.path(), "[output]\ntam = \"sidecar\"\n");
    for mesh in ["teapot.obj", "fandisk.glb"] {
        let output = dir.path().join(mesh).with_extension("gltf");
        let out = sketch_bake(&[
            "-q",
            "-c",
            config.to_str().unwrap(),
            meshes().join(mesh).to_str().unwrap(),
            "-o",
            output.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        sketch_formats::read_baked(&output).expect("reads back with its sidecar");
    }
    let sidecars = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".ktx2")
        })
        .count();
    assert_eq!(sidecars, 1, "both models share one TAM file");
}

#[test]
fn a_bad_output_name_is_refused_before_any_work() {
    let out = sketch_bake(&[
        meshes().join("bunny.obj").to_str().unwrap(),
        "-o",
        "/tmp/out.fbx",
    ]);
    assert_clean_failure(&out, "out.fbx", ".glb or .gltf");
}

#[test]
fn usage_errors_exit_with_2() {
    assert_eq!(sketch_bake(&[]).status.code(), Some(2));
    assert_eq!(
        sketch_bake(&["in.obj"]).status.code(),
        Some(2),
        "missing --output"
    );
}

/// Writes `bytes` as `name` in a fresh directory, bakes and inspects it, and checks both fail
/// cleanly with `problem` and leave no output.
fn assert_bad_input(name: &str, bytes: &[u8], problem: &str) {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join(name);
    std::fs::write(&input, bytes).unwrap();
    let output = dir.path().join("out.glb");
    let out = sketch_bake(&[input.to_str().unwrap(), "-o", output.to_str().unwrap()]);
    assert_clean_failure(&out, name, problem);
    let out = sketch_bake(&["inspect", input.to_str().unwrap()]);
    assert_clean_failure(&out, name, problem);
    assert!(!output.exists());
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "only the input is left"
    );
}

fn box_document() -> (Value, Vec<u8>) {
    let doc = sketch_formats::GltfDocument::read(&meshes().join("box_textured.glb")).unwrap();
    (doc.json, doc.bin)
}

/// Byte offset of the first element of `accessor` in the document's single buffer.
fn accessor_offset(json: &Value, accessor: usize) -> usize {
    let view = json["accessors"][accessor]["bufferView"].as_u64().unwrap() as usize;
    let view_offset = json["bufferViews"][view]["byteOffset"]
        .as_u64()
        .unwrap_or(0);
    (view_offset
        + json["accessors"][accessor]["byteOffset"]
            .as_u64()
            .unwrap_or(0)) as usize
}

fn glb(json: Value, bin: Vec<u8>) -> Vec<u8> {
    sketch_formats::GltfDocument {
        json,
        bin,
        compression: Vec::new(),
    }
    .to_glb()
}

#[test]
fn missing_file() {
    let out = sketch_bake(&["inspect", "/nonexistent/model.glb"]);
    assert_clean_failure(&out, "model.glb", "no such file");
}

#[test]
fn unreadable_file() {
    // A directory named like a mesh cannot be read as one (works as root too, unlike chmod).
    let dir = tempfile::tempdir().unwrap();
    let fake = dir.path().join("folder.obj");
    std::fs::create_dir(&fake).unwrap();
    let out = sketch_bake(&["inspect", fake.to_str().unwrap()]);
    assert_clean_failure(&out, "folder.obj", "directory");
}

#[test]
fn truncated_glb() {
    let bytes = std::fs::read(meshes().join("suzanne_seams.glb")).unwrap();
    assert_bad_input("suzanne.glb", &bytes[..bytes.len() / 2], "truncated");
}

#[test]
fn accessor_out_of_range() {
    let (mut json, bin) = box_document();
    let position = json["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize;
    json["accessors"][position]["count"] = 10_000.into();
    assert_bad_input("box.glb", &glb(json, bin), "need");
}

#[test]
fn accessor_reference_out_of_range() {
    let (mut json, bin) = box_document();
    json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 99.into();
    assert_bad_input("box.glb", &glb(json, bin), "index");
}

#[test]
fn index_value_out_of_range() {
    let (json, mut bin) = box_document();
    let indices = json["meshes"][0]["primitives"][0]["indices"]
        .as_u64()
        .unwrap() as usize;
    let offset = accessor_offset(&json, indices);
    match json["accessors"][indices]["componentType"].as_u64() {
        Some(5123) => bin[offset..offset + 2].copy_from_slice(&500u16.to_le_bytes()),
        Some(5125) => bin[offset..offset + 4].copy_from_slice(&500u32.to_le_bytes()),
        other => panic!("box indices are {other:?}"),
    }
    assert_bad_input("box.glb", &glb(json, bin), "index 500 out of range");
}

#[test]
fn obj_index_out_of_range() {
    assert_bad_input("tri.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "line 4");
}

#[test]
fn nan_and_infinite_positions() {
    assert_bad_input(
        "nan.obj",
        b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n",
        "non-finite",
    );
    let ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n";
    assert_bad_input("inf.ply", ply, "non-finite");
    let (json, mut bin) = box_document();
    let position = json["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize;
    let offset = accessor_offset(&json, position);
    bin[offset..offset + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    assert_bad_input("nan.glb", &glb(json, bin), "non-finite");
}

#[test]
fn mesh_without_triangles() {
    assert_bad_input("points.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no triangles");
    let (mut json, bin) = box_document();
    json["meshes"][0]["primitives"][0]["mode"] = 0.into(); // points
    assert_bad_input("points.glb", &glb(json, bin), "no triangles");
}

#[test]
fn unknown_extension() {
    assert_bad_input("model.fbx", b"Kaydara FBX Binary", "unsupported file type");
    let (mut json, bin) = box_document();
    json["extensionsRequired"] = serde_json::json!(["ACME_warped_geometry"]);
    json["extensionsUsed"] = serde_json::json!(["ACME_warped_geometry"]);
    assert_bad_input("acme.glb", &glb(json, bin), "ACME_warped_geometry");
}

#[test]
fn a_draco_stream_that_does_not_decode() {
    // The box's own bytes taken for a Draco stream: refused with the codec named.
    let (mut json, bin) = box_document();
    json["extensionsRequired"] = serde_json::json!(["KHR_draco_mesh_compression"]);
    json["extensionsUsed"] = serde_json::json!(["KHR_draco_mesh_compression"]);
    let primitive = &mut json["meshes"][0]["primitives"][0];
    primitive["extensions"] = serde_json::json!({
        "KHR_draco_mesh_compression": { "bufferView": 0, "attributes": { "POSITION": 0 } }
    });
    assert_bad_input("draco.glb", &glb(json, bin), "KHR_draco_mesh_compression");
}

#[test]
fn not_a_mesh_at_all() {
    assert_bad_input("garbage.glb", b"glTF\x02\x00\x00\x00garbage", "truncated");
    assert_bad_input("garbage.gltf", b"{ not json", "does not parse");
    assert_bad_input("garbage.ply", b"\x00\x01\x02", "ply");
}

#[test]
fn tam_writes_the_contact_sheet_and_the_ktx2() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("small.toml");
    std::fs::write(&config, "[tam]\nsize = 64\n[paper]\nsize = 32\n").unwrap();
    let (sheet, ktx2) = (dir.path().join("sheet.png"), dir.path().join("tam.ktx2"));
    let out = sketch_bake(&[
        "tam",
        "-c",
        config.to_str().unwrap(),
        "--preview",
        sheet.to_str().unwrap(),
        "-o",
        ktx2.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("tone 7: mean 0.30"), "{text}");
    let png = image::open(&sheet).expect("the sheet is a PNG");
    assert!(png.width() > 64 && png.height() > 8 * 64);
    let tam = sketch_formats::asset::read_ktx2(&ktx2).unwrap();
    assert_eq!((tam.width, tam.layers, tam.levels.len()), (64, 8, 7));
}

#[test]
fn bad_tam_parameters_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("bad.toml");
    std::fs::write(&config, "[tam]\nsize = 1000\n").unwrap();
    let out = sketch_bake(&["tam", "-c", config.to_str().unwrap()]);
    assert_clean_failure(&out, "bad.toml", "tam.size");
    std::fs::write(&config, "[paper]\nimage = \"missing.png\"\n").unwrap();
    let out = sketch_bake(&["tam", "-c", config.to_str().unwrap()]);
    assert_clean_failure(&out, "missing.png", "no such file");
}

#[test]
fn a_closed_stdout_is_not_a_panic() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
        .args([
            "inspect",
            meshes().join("bunny.obj").to_str().unwrap(),
            meshes().join("teapot.obj").to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader goes away at once, like `| head -0`
    let out = child.wait_with_output().unwrap();
    assert!(!stderr(&out).contains("panicked"), "{}", stderr(&out));
    assert_eq!(out.status.code(), Some(0));
}

#[test]
fn a_directory_bakes_in_one_call_mirroring_its_tree_with_one_shared_tam() {
    let dir = tempfile::tempdir().unwrap();
    let source = dir.path().join("models");
    std::fs::create_dir_all(source.join("parts")).unwrap();
    std::fs::copy(meshes().join("teapot.obj"), source.join("teapot.obj")).unwrap();
    std::fs::copy(
        meshes().join("fandisk.glb"),
        source.join("parts/fandisk.glb"),
    )
    .unwrap();
    std::fs::write(source.join("parts/broken.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    std::fs::write(source.join("notes.txt"), "not a mesh").unwrap();
    let out = dir.path().join("baked");
    let config = small_config(
        dir.path(),
        "[output]\ntam = \"sidecar\"\npaper = \"sidecar\"\n",
    );
    let run = sketch_bake(&[
        "-q",
        "-c",
        config.to_str().unwrap(),
        source.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&run);
    // The broken model is reported by name and the exit status says so; the others are baked.
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(
        err.contains("broken.obj") && err.contains("1 of 3 model(s) failed"),
        "{err}"
    );
    assert!(!out.join("parts/broken.glb").exists());
    let mut shared: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "ktx2"))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    shared.sort();
    let kinds: Vec<&str> = shared.iter().map(|n| &n[..n.rfind('-').unwrap()]).collect();
    assert_eq!(
        kinds,
        ["paper-albedo", "paper-relief", "tam"],
        "one shared TAM and paper at the root: {shared:?}"
    );
    // parts/fandisk.glb names ../tam-*.ktx2: above its folder, so reading it takes an asset root.
    let err = sketch_formats::read_baked(&out.join("parts/fandisk.glb")).unwrap_err();
    assert!(
        matches!(err, sketch_formats::FormatError::Refused { .. }),
        "{err}"
    );
    let policy = sketch_formats::ReadPolicy::with_asset_root(&out);
    for baked in [out.join("teapot.glb"), out.join("parts/fandisk.glb")] {
        let asset = sketch_formats::read_baked_with(&baked, &policy)
            .unwrap_or_else(|e| panic!("{}: {e}", baked.display()));
        assert_eq!(asset.textures.tam.width, 64);
        assert_eq!(asset.textures.paper_albedo.layers, 1);
        let json = String::from_utf8_lossy(&std::fs::read(&baked).unwrap()).into_owned();
        assert!(
            json.contains("paper-relief-"),
            "the paper is referenced, not embedded"
        );
    }
    // Several files in one call, into a directory, as .gltf.
    let out2 = dir.path().join("flat");
    let run = sketch_bake(&[
        "-q",
        "-c",
        small_config(dir.path(), "").to_str().unwrap(),
        source.join("teapot.obj").to_str().unwrap(),
        source.join("parts/fandisk.glb").to_str().unwrap(),
        "-o",
        out2.to_str().unwrap(),
        "--format",
        "gltf",
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(out2.join("teapot.gltf").exists() && out2.join("fandisk.gltf").exists());
}

#[test]
fn outputs_inside_the_input_directory_are_not_baked_again() {
    let dir = tempfile::tempdir().unwrap();
    let models = dir.path().join("models");
    std::fs::create_dir_all(&models).unwrap();
    std::fs::copy(meshes().join("bunny.obj"), models.join("bunny.obj")).unwrap();
    let config = small_config(dir.path(), "");
    let out = models.join("baked");
    let run = || {
        sketch_bake(&[
            "-q",
            "-c",
            config.to_str().unwrap(),
            models.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
    };
    for _ in 0..2 {
        let result = run();
        assert!(result.status.success(), "{}", stderr(&result));
        let stdout = String::from_utf8_lossy(&result.stdout).into_owned();
        assert_eq!(
            stdout.lines().count(),
            1,
            "one model, not its output: {stdout}"
        );
    }
    assert!(!out.join("baked").exists());
}

#[test]
fn timings_print_each_stage_with_its_parts_and_the_loading_rate() {
    // Not a terminal here, so without --timings the stages print nothing.
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("bunny.glb");
    let bunny = meshes().join("bunny.obj");
    let out = out_path.to_str().unwrap();
    let quiet = sketch_bake(&[bunny.to_str().unwrap(), "-o", out, "--no-cache"]);
    assert!(quiet.status.success(), "{}", stderr(&quiet));
    assert!(!stderr(&quiet).contains(" s)"), "{}", stderr(&quiet));
    let timed = sketch_bake(&[
        bunny.to_str().unwrap(),
        "-o",
        out,
        "--no-cache",
        "--timings",
    ]);
    assert!(timed.status.success(), "{}", stderr(&timed));
    let err = stderr(&timed);
    let line = |start: &str| {
        err.lines()
            .find(|l| l.starts_with(start))
            .unwrap_or_else(|| panic!("no {start:?} line in {err}"))
            .to_owned()
    };
    assert!(line("loading").ends_with(" MB/s)"), "{err}");
    let stages = line("curvature and stroke field (");
    for part in [
        "edge graph",
        "curvature",
        "field",
        "flat regions",
        "feature lines",
    ] {
        assert!(stages.contains(&format!("{part} ")), "{part}: {stages}");
    }
    assert!(line("writing").ends_with(" s)"), "{err}");
}
