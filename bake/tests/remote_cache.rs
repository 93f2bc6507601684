//! The remote stage cache against a real HTTP cache server: nginx with WebDAV (Debian's
//! `nginx-core`, which Bazel's documentation names as a cache backend), started by each test on
//! a loopback port and stopped after. Sharded batches and their merged reports.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

const NGINX: &str = "/usr/sbin/nginx";
const TOKEN: &str = "Bearer s3cret-token";

/// An nginx serving a WebDAV store in a temporary folder, killed when dropped. `/` stores
/// anything; `/secure/` needs the `Authorization` header [`TOKEN`]; `/broken/` answers 500.
struct Nginx {
    child: Child,
    port: u16,
    store: PathBuf,
    _dir: tempfile::TempDir,
}

impl Nginx {
    fn start() -> Nginx {
        assert!(
            Path::new(NGINX).exists(),
            "{NGINX} is missing: install Debian's nginx-core (scripts/setup does)"
        );
        let dir = tempfile::tempdir().unwrap();
        let prefix = dir.path();
        let store = prefix.join("store");
        for sub in ["store", "temp"] {
            std::fs::create_dir(prefix.join(sub)).unwrap();
        }
        let port = free_port();
        let p = prefix.display();
        let temp = |name: &str| format!("{name} {p}/temp/{name};");
        let conf = format!(
            "master_process off;\ndaemon off;\npid {p}/nginx.pid;\nerror_log {p}/error.log;\n\
             events {{ worker_connections 64; }}\n\
             http {{\n  access_log off;\n  {}\n  {}\n  {}\n  {}\n  {}\n\
               server {{\n    listen 127.0.0.1:{port};\n    root {p}/store;\n    client_max_body_size 0;\n\
                 location / {{ dav_methods PUT; create_full_put_path on; }}\n\
                 location /secure/ {{\n      if ($http_authorization != \"{TOKEN}\") {{ return 401; }}\n      dav_methods PUT; create_full_put_path on;\n    }}\n\
                 location /broken/ {{ return 500; }}\n  }}\n}}\n",
            temp("client_body_temp_path"),
            temp("proxy_temp_path"),
            temp("fastcgi_temp_path"),
            temp("uwsgi_temp_path"),
            temp("scgi_temp_path"),
        );
        std::fs::write(prefix.join("nginx.conf"), conf).unwrap();
        let child = Command::new(NGINX)
            .arg("-p")
            .arg(prefix)
            .arg("-c")
            .arg(prefix.join("nginx.conf"))
            .arg("-e")
            .arg(prefix.join("error.log"))
            .spawn()
            .unwrap();
        let error_log = prefix.join("error.log");
        let server = Nginx {
            child,
            port,
            store,
            _dir: dir,
        };
        let start = Instant::now();
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "nginx did not start: {}",
                std::fs::read_to_string(&error_log).unwrap_or_default()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        server
    }

    fn url(&self, path: &str) -> String {
        format!("http://127.0.0.1:{}{path}", self.port)
    }

    /// Every file the store holds under `sub` (`ac` or `cas`), at any depth.
    fn files(&self, sub: &str) -> Vec<PathBuf> {
        let mut out = Vec::new();
        let mut dirs = vec![self.store.join(sub)];
        while let Some(dir) = dirs.pop() {
            for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
                match entry.path() {
                    p if p.is_dir() => dirs.push(p),
                    p => out.push(p),
                }
            }
        }
        out
    }
}

impl Drop for Nginx {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn free_port() -> u16 {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    listener.local_addr().unwrap().port()
}

fn meshes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes")
}

/// A folder with the bunny and a small parameter file.
fn workspace() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(meshes().join("bunny.obj"), dir.path().join("bunny.obj")).unwrap();
    std::fs::write(dir.path().join("bake.toml"), "[tam]\nsize = 64\n").unwrap();
    dir
}

/// `sketch-bake bunny.obj -o OUT --cache CACHE --report REPORT ARGS...` in `dir`, with no
/// remote from the environment; its output, and the report.
fn bake(dir: &Path, out: &str, cache: &str, args: &[&str]) -> (Output, Value) {
    let report = format!("{out}.report.json");
    let output = Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
        .current_dir(dir)
        .env_remove("SKETCH_BAKE_REMOTE_CACHE")
        .env_remove("SKETCH_BAKE_REMOTE_HEADERS")
        .args(["bunny.obj", "-o", out, "-c", "bake.toml", "-q"])
        .args(["--cache", cache, "--report", &report])
        .args(args)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", stderr(&output));
    let report = serde_json::from_slice(&std::fs::read(dir.join(report)).unwrap()).unwrap();
    (output, report)
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// "reused" or "computed" for the model's curvature, field, TAM and paper.
fn stages(report: &Value) -> Vec<String> {
    let model = &report["models"][0];
    let mesh = &model["meshes"][0];
    [
        &mesh["curvature"],
        &mesh["field"],
        &model["tam"],
        &model["paper"],
    ]
    .iter()
    .map(|v| v.as_str().unwrap().to_owned())
    .collect()
}

fn remote(report: &Value) -> (u64, u64, u64, Option<String>) {
    let r = &report["remote_cache"];
    let n = |k: &str| r[k].as_u64().unwrap();
    (
        n("hits"),
        n("misses"),
        n("writes"),
        r["failure"].as_str().map(str::to_owned),
    )
}

const REUSED: &str = "reused";
const COMPUTED: &str = "computed";

#[test]
fn a_second_machine_takes_every_stage_from_the_remote_with_the_same_bytes() {
    let server = Nginx::start();
    let dir = workspace();
    let d = dir.path();
    let url = server.url("/");
    // Machine A: empty caches; every stage computed and written to both.
    let (_, first) = bake(d, "a.glb", "cache-a", &["--remote-cache", &url]);
    assert_eq!(stages(&first), [COMPUTED; 4]);
    assert_eq!(remote(&first), (0, 4, 4, None));
    assert_eq!(server.files("ac").len(), 4);
    assert_eq!(server.files("cas").len(), 4);
    // Machine B: a fresh local cache; every stage from the remote, the same file.
    let (_, second) = bake(d, "b.glb", "cache-b", &["--remote-cache", &url]);
    assert_eq!(stages(&second), [REUSED; 4]);
    assert_eq!(remote(&second), (4, 0, 0, None));
    assert_eq!(
        std::fs::read(d.join("a.glb")).unwrap(),
        std::fs::read(d.join("b.glb")).unwrap()
    );
    // ... and B's local cache now holds them: a third bake there does not ask the remote.
    let (_, third) = bake(d, "c.glb", "cache-b", &["--remote-cache", &url]);
    assert_eq!(stages(&third), [REUSED; 4]);
    assert_eq!(remote(&third), (0, 0, 0, None));
}

#[test]
fn corrupted_entries_are_detected_and_recomputed_and_the_remote_turned_off() {
    let server = Nginx::start();
    let dir = workspace();
    let d = dir.path();
    let url = server.url("/");
    bake(d, "a.glb", "cache-a", &["--remote-cache", &url]);
    // Every stored entry loses its last byte, as a truncated upload would.
    for file in server.files("cas") {
        let mut bytes = std::fs::read(&file).unwrap();
        bytes.pop();
        std::fs::write(&file, bytes).unwrap();
    }
    let (output, report) = bake(d, "b.glb", "cache-b", &["--remote-cache", &url]);
    assert_eq!(stages(&report), [COMPUTED; 4]);
    let (hits, _, writes, failure) = remote(&report);
    assert_eq!(
        (hits, writes),
        (0, 0),
        "turned off at the first wrong entry"
    );
    assert!(failure.unwrap().contains("corrupted"));
    let warnings = stderr(&output).matches("remote cache turned off").count();
    assert_eq!(warnings, 1, "reported once: {}", stderr(&output));
    assert_eq!(
        std::fs::read(d.join("a.glb")).unwrap(),
        std::fs::read(d.join("b.glb")).unwrap()
    );
}

#[test]
fn a_remote_that_is_down_slow_or_failing_costs_nothing_but_a_warning() {
    let server = Nginx::start();
    let dir = workspace();
    let d = dir.path();
    let (_, reference) = bake(d, "reference.glb", "cache-ref", &[]);
    assert_eq!(stages(&reference), [COMPUTED; 4]);
    assert!(reference["remote_cache"].is_null());
    let expected = std::fs::read(d.join("reference.glb")).unwrap();

    // A server that accepts connections and never answers.
    let silent = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let silent_url = format!("http://{}/", silent.local_addr().unwrap());
    let down_url = format!("http://127.0.0.1:{}/", free_port());
    let cases = [
        ("down", down_url, "GET"),
        ("silent", silent_url, "timed out"),
        ("failing", server.url("/broken/"), "HTTP status 500"),
    ];
    for (name, url, reason) in cases {
        let out = format!("{name}.glb");
        let cache = format!("cache-{name}");
        let args = ["--remote-cache", &url, "--remote-timeout", "1"];
        let (output, report) = bake(d, &out, &cache, &args);
        assert_eq!(stages(&report), [COMPUTED; 4], "{name}");
        let (hits, misses, writes, failure) = remote(&report);
        assert_eq!(
            (hits, misses, writes),
            (0, 0, 0),
            "{name}: off after one request"
        );
        let failure = failure.unwrap_or_default();
        assert!(failure.contains(reason), "{name}: {failure}");
        assert_eq!(
            stderr(&output).matches("remote cache turned off").count(),
            1
        );
        assert_eq!(std::fs::read(d.join(&out)).unwrap(), expected, "{name}");
    }
    drop(silent);
}

#[test]
fn headers_authenticate_and_are_never_printed() {
    let server = Nginx::start();
    let dir = workspace();
    let d = dir.path();
    let url = server.url("/secure/");
    std::fs::write(
        d.join("headers"),
        format!("# the build farm's token\nAuthorization: {TOKEN}\n"),
    )
    .unwrap();
    let (output, report) = bake(
        d,
        "a.glb",
        "cache-a",
        &["--remote-cache", &url, "--remote-header-file", "headers"],
    );
    assert_eq!(remote(&report), (0, 4, 4, None), "{}", stderr(&output));
    // Without the header the server refuses: reported, and the bake goes on.
    let (output, report) = bake(d, "b.glb", "cache-b", &["--remote-cache", &url]);
    let failure = remote(&report).3.unwrap();
    assert!(failure.contains("401"), "{failure}");
    assert_eq!(stages(&report), [COMPUTED; 4]);
    // The same header from the environment works too.
    let out = Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
        .current_dir(d)
        .env("SKETCH_BAKE_REMOTE_CACHE", &url)
        .env(
            "SKETCH_BAKE_REMOTE_HEADERS",
            format!("Authorization: {TOKEN}"),
        )
        .args([
            "bunny.obj",
            "-o",
            "c.glb",
            "-c",
            "bake.toml",
            "--cache",
            "cache-c",
        ])
        .args(["--report", "c.json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let env_report: Value =
        serde_json::from_slice(&std::fs::read(d.join("c.json")).unwrap()).unwrap();
    assert_eq!(remote(&env_report), (4, 0, 0, None));
    for text in [
        stderr(&output),
        stderr(&out),
        report.to_string(),
        env_report.to_string(),
    ] {
        assert!(!text.contains("s3cret"), "the token leaked: {text}");
    }
}

#[test]
fn shards_of_a_batch_merge_into_the_report_of_the_whole_batch() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("models/parts")).unwrap();
    for (name, to) in [
        ("bunny.obj", "models/bunny.obj"),
        ("teapot.obj", "models/teapot.obj"),
        ("box_textured.glb", "models/parts/box.glb"),
        ("bunny.obj", "models/parts/bunny_copy.obj"),
    ] {
        std::fs::copy(meshes().join(name), d.join(to)).unwrap();
    }
    std::fs::write(d.join("bake.toml"), "[tam]\nsize = 64\n").unwrap();
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
            .current_dir(d)
            .env_remove("SKETCH_BAKE_REMOTE_CACHE")
            .args(["-c", "bake.toml", "-q", "--no-cache"])
            .args(args)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
    };
    run(&["models", "-o", "out", "--report", "whole.json"]);
    // The shards as three CI machines would bake them, each with its own (empty) stage cache,
    // through the example script of the README, which the merge step then joins.
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/build-farm/ci-shard.sh");
    let example = |args: &[&str], cache: &str| {
        let out = Command::new("bash")
            .current_dir(d)
            .arg(&script)
            .args(args)
            .env("SKETCH_BAKE", env!("CARGO_BIN_EXE_sketch-bake"))
            .env("BAKE_CONFIG", "bake.toml")
            .env("SKETCH_BAKE_CACHE", d.join(cache))
            .env_remove("SKETCH_BAKE_REMOTE_CACHE")
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
    };
    for k in 1..=3 {
        example(
            &[&k.to_string(), "3", "models", "out"],
            &format!("cache{k}"),
        );
    }
    example(&["merge", "out"], "unused");
    let read = |name: &str| -> Value {
        serde_json::from_slice(&std::fs::read(d.join(name)).unwrap()).unwrap()
    };
    let mut whole: Vec<Value> = read("whole.json")["models"].as_array().unwrap().clone();
    whole.sort_by(|a, b| a["output"].as_str().cmp(&b["output"].as_str()));
    let merged = read("out/report.json");
    assert_eq!(merged["models"].as_array().unwrap(), &whole);
    assert_eq!(merged["shards"].as_array().unwrap().len(), 3);
    let sizes: Vec<usize> = (1..=3)
        .map(|k| {
            read(&format!("out/report-{k}-of-3.json"))["models"]
                .as_array()
                .unwrap()
                .len()
        })
        .collect();
    assert_eq!(
        sizes.iter().sum::<usize>(),
        4,
        "every model in exactly one shard: {sizes:?}"
    );
    // A report merged with itself is refused: the same model twice.
    let out = Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
        .current_dir(d)
        .args([
            "merge-reports",
            "whole.json",
            "whole.json",
            "-o",
            "twice.json",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(stderr(&out).contains("whole.json"), "{}", stderr(&out));
}
