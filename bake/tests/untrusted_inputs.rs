//! A glTF is untrusted input: the files it names must stay in its folder (or under
//! `--asset-root`), be regular files, and be read only as far as they are declared. Each case runs
//! the real `sketch-bake` under a 2 GB address-space limit with a deadline, so a read of
//! `/dev/zero` or of a FIFO shows up as a failure, not as a machine out of memory or a hung test.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// The three positions of one triangle, as a glTF buffer (36 bytes), and a marker after them
/// that a bake reading past `byteLength` would embed.
const MARKER: &[u8] = b"PAST-THE-BYTELENGTH";

fn triangle_bytes() -> Vec<u8> {
    [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect()
}

/// A one-triangle glTF whose buffer is `buffer_uri` and, when given, with an image `image_uri`.
fn gltf_text(buffer_uri: &str, image_uri: Option<&str>) -> String {
    let image = image_uri.map_or(String::new(), |uri| {
        format!(r#","images": [{{"uri": {uri:?}, "mimeType": "image/png"}}]"#)
    });
    format!(
        r#"{{"asset": {{"version": "2.0"}},
  "buffers": [{{"uri": {buffer_uri:?}, "byteLength": 36}}],
  "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                  "min": [0, 0, 0], "max": [1, 1, 0]}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
  "nodes": [{{"mesh": 0}}], "scenes": [{{"nodes": [0]}}], "scene": 0{image}}}"#
    )
}

/// Small textures, so that each bake is quick.
const SMALL_TEXTURES: &str = "[tam]\nsize = 64\nsmallest_drawn = 16\n[paper]\nsize = 64\n";

/// A folder `models/` holding `tri.bin` (with the marker after its 36 bytes) and `model.gltf`,
/// and a file `outside.png` beside that folder.
struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    fn new(buffer_uri: &str, image_uri: Option<&str>) -> Case {
        let dir = tempfile::tempdir().unwrap();
        let models = dir.path().join("models");
        std::fs::create_dir_all(&models).unwrap();
        let mut bin = triangle_bytes();
        bin.extend_from_slice(MARKER);
        std::fs::write(models.join("tri.bin"), bin).unwrap();
        std::fs::write(
            dir.path().join("outside.png"),
            b"\x89PNG\r\n\x1a\nSECRET-OUTSIDE",
        )
        .unwrap();
        std::fs::write(models.join("model.gltf"), gltf_text(buffer_uri, image_uri)).unwrap();
        Case { dir }
    }

    fn models(&self) -> PathBuf {
        self.dir.path().join("models")
    }

    fn output(&self) -> PathBuf {
        self.dir.path().join("out.glb")
    }

    /// Bakes `models/model.gltf` into `out.glb` with `extra` arguments.
    fn bake(&self, extra: &[&str]) -> Output {
        let model = self.models().join("model.gltf");
        let output = self.output();
        let config = self.dir.path().join("small.toml");
        std::fs::write(&config, SMALL_TEXTURES).unwrap();
        let mut args = vec![
            "--no-cache",
            "-q",
            "-c",
            config.to_str().unwrap(),
            model.to_str().unwrap(),
            "-o",
            output.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        bounded_run(&args)
    }
}

/// Runs sketch-bake with at most 2 GB of address space, killed after 60 s (a hang).
fn bounded_run(args: &[&str]) -> Output {
    sketch_testkit::output_within(
        Command::new("sh")
            .arg("-c")
            .arg(r#"ulimit -v 2000000 && exec "$0" "$@""#)
            .arg(env!("CARGO_BIN_EXE_sketch-bake"))
            .args(args),
        Duration::from_secs(60),
    )
}

/// `sketch-bake --no-cache -q [-c CONFIG] INPUT -o OUTPUT`, bounded as above.
fn bake_file(input: &Path, output: &Path, config: Option<&Path>) -> Output {
    let mut args = vec!["--no-cache", "-q"];
    if let Some(config) = config {
        args.extend(["-c", config.to_str().unwrap()]);
    }
    args.extend([input.to_str().unwrap(), "-o", output.to_str().unwrap()]);
    bounded_run(&args)
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Exit 1, one error naming the file and `expected`, no panic, no output.
fn assert_refused(case: &Case, out: &Output, expected: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.starts_with("error: ") && err.contains("model.gltf"),
        "{err}"
    );
    assert!(err.contains(expected), "expected {expected:?} in: {err}");
    assert!(!case.output().exists(), "no output is written");
}

#[test]
fn an_image_naming_a_file_outside_the_folder_is_refused() {
    // The exfiltration of the issue: the image would embed the named file into the output.
    for uri in [
        "/etc/passwd",
        "/proc/self/environ",
        "file:///etc/passwd",
        "../outside.png",
        "%2e%2e%2foutside.png",
        "..%2F..%2F..%2F..%2F..%2F..%2Fetc%2Fpasswd",
    ] {
        let case = Case::new("tri.bin", Some(uri));
        let out = case.bake(&[]);
        assert_refused(
            &case,
            &out,
            &format!("image 0 refers to {uri:?}, which is refused"),
        );
    }
}

#[cfg(unix)]
#[test]
fn a_symbolic_link_that_leads_outside_is_refused() {
    let case = Case::new("tri.bin", Some("link.png"));
    std::os::unix::fs::symlink(
        case.dir.path().join("outside.png"),
        case.models().join("link.png"),
    )
    .unwrap();
    let out = case.bake(&[]);
    assert_refused(&case, &out, "symbolic link");
}

#[test]
fn a_buffer_naming_a_file_outside_the_folder_is_refused() {
    for uri in ["/dev/zero", "../outside.png", "file:/dev/zero"] {
        let case = Case::new(uri, None);
        let out = case.bake(&[]);
        assert_refused(
            &case,
            &out,
            &format!("buffer 0 refers to {uri:?}, which is refused"),
        );
    }
}

/// Even with the whole machine allowed (`--asset-root /`, which nothing does by default), a
/// device or a FIFO is refused at once instead of being read until memory or patience runs out.
#[cfg(unix)]
#[test]
fn devices_and_fifos_are_refused_as_buffers_and_images() {
    for (buffer, image) in [
        ("zero.bin", None),
        ("tri.bin", Some("zero.png")),
        ("fifo.bin", None),
        ("tri.bin", Some("fifo.png")),
    ] {
        let case = Case::new(buffer, image);
        let models = case.models();
        std::os::unix::fs::symlink("/dev/zero", models.join("zero.bin")).unwrap();
        std::os::unix::fs::symlink("/dev/zero", models.join("zero.png")).unwrap();
        for fifo in ["fifo.bin", "fifo.png"] {
            let made = Command::new("mkfifo")
                .arg(models.join(fifo))
                .status()
                .unwrap();
            assert!(made.success());
        }
        let start = Instant::now();
        let out = case.bake(&["--asset-root", "/"]);
        let expected = if buffer.starts_with("fifo") || image.is_some_and(|i| i.starts_with("fifo"))
        {
            "not a regular file (a FIFO)"
        } else {
            "not a regular file (a device)"
        };
        assert_refused(&case, &out, expected);
        eprintln!("{buffer} {image:?}: refused in {:?}", start.elapsed());
    }
}

#[test]
fn a_buffer_reads_only_its_byte_length() {
    let case = Case::new("tri.bin", None);
    let out = case.bake(&[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let baked = std::fs::read(case.output()).unwrap();
    assert!(
        !baked.windows(MARKER.len()).any(|w| w == MARKER),
        "bytes past byteLength reached the output"
    );
    // A 64 GiB (sparse) file as the buffer: only its first 36 bytes are read, well within the
    // 2 GB the process may map.
    let huge = case.models().join("tri.bin");
    let file = std::fs::OpenOptions::new().write(true).open(&huge).unwrap();
    file.set_len(64 << 30).unwrap();
    let out = case.bake(&[]);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn references_inside_the_folder_or_the_asset_root_still_work() {
    // Inside the folder, percent-encoded and through "./".
    let case = Case::new("./tri%2Ebin", None);
    let out = case.bake(&[]);
    assert!(out.status.success(), "{}", stderr(&out));

    // A buffer kept above the model, as a pipeline with shared buffers does.
    let case = Case::new("../shared/tri.bin", None);
    let shared = case.dir.path().join("shared");
    std::fs::create_dir_all(&shared).unwrap();
    std::fs::copy(case.models().join("tri.bin"), shared.join("tri.bin")).unwrap();
    let out = case.bake(&[]);
    assert_refused(
        &case,
        &out,
        "refers to \"../shared/tri.bin\", which is refused",
    );
    assert!(
        stderr(&out).contains("--asset-root"),
        "the error says how to widen it"
    );
    let root = case.dir.path().to_str().unwrap().to_owned();
    let out = case.bake(&["--asset-root", &root]);
    assert!(out.status.success(), "{}", stderr(&out));
    // The asset root is a property of this machine, not of the bake: it is not in the output.
    let baked = std::fs::read(case.output()).unwrap();
    assert!(!baked.windows(root.len()).any(|w| w == root.as_bytes()));
}

#[test]
fn the_parameter_file_can_widen_the_folder_too() {
    let case = Case::new("../shared/tri.bin", None);
    let shared = case.dir.path().join("shared");
    std::fs::create_dir_all(&shared).unwrap();
    std::fs::copy(case.models().join("tri.bin"), shared.join("tri.bin")).unwrap();
    let config = case.dir.path().join("wide.toml");
    // Relative to the parameter file.
    std::fs::write(
        &config,
        format!("[input]\nasset_root = \".\"\n{SMALL_TEXTURES}"),
    )
    .unwrap();
    let model = case.models().join("model.gltf");
    let out = bake_file(&model, &case.output(), Some(&config));
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn declared_counts_over_the_limits_are_refused_before_allocating() {
    // 2^31 vertices declared on a 36-byte buffer.
    let case = Case::new("tri.bin", None);
    let path = case.models().join("model.gltf");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replace("\"count\": 3", "\"count\": 2147483648")).unwrap();
    let out = case.bake(&[]);
    assert_refused(
        &case,
        &out,
        "accessor 0: count: 2147483648 is over the limit",
    );

    // Under the limit but far more than the buffer holds: refused by the bounds check.
    std::fs::write(&path, text.replace("\"count\": 3", "\"count\": 150000000")).unwrap();
    let out = case.bake(&[]);
    assert_refused(&case, &out, "150000000 elements need");

    // A PLY that declares 2^40 vertices and holds one.
    let ply = case.models().join("huge.ply");
    std::fs::write(
        &ply,
        "ply\nformat ascii 1.0\nelement vertex 1099511627776\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n",
    )
    .unwrap();
    let output = case.output();
    let out = bake_file(&ply, &output, None);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("huge.ply") && err.contains("element vertex: 1099511627776 is over the limit"),
        "{err}"
    );
    // A raised limit lets the count through to the reader, which finds the file too short.
    let config = case.dir.path().join("raised.toml");
    std::fs::write(&config, "[input.limits]\nmax_elements = 2000000000000\n").unwrap();
    let out = bake_file(&ply, &output, Some(&config));
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("truncated"), "{err}");
}

#[cfg(unix)]
#[test]
fn a_plain_file_argument_must_be_a_regular_file() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("zero.obj");
    std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
    let output = dir.path().join("out.glb");
    let out = bake_file(&link, &output, None);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("zero.obj") && err.contains("not a regular file"),
        "{err}"
    );
    assert!(!Path::new(&output).exists());
}
