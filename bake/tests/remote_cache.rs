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
        // A marker only this server's store holds: the test talks to its own nginx, not to
        // another test's that took the same free port first.
        let marker = format!("{}", prefix.display());
        std::fs::write(store.join("marker"), &marker).unwrap();
        let error_log = prefix.join("error.log");
        for _attempt in 0..20 {
            let port = free_port();
            std::fs::write(prefix.join("nginx.conf"), config(prefix, port)).unwrap();
            let mut child = Command::new(NGINX)
                .arg("-p")
                .arg(prefix)
                .arg("-c")
                .arg(prefix.join("nginx.conf"))
                .arg("-e")
                .arg(&error_log)
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap();
            let start = Instant::now();
            while start.elapsed() < Duration::from_secs(20) {
                if child.try_wait().unwrap().is_some() {
                    break; // it could not listen (the port was taken): try another
                }
                if serves(port, "/marker").is_some_and(|body| body.ends_with(&marker)) {
                    return Nginx {
                        child,
                        port,
                        store,
                        _dir: dir,
                    };
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
        panic!(
            "nginx did not start: {}",
            std::fs::read_to_string(&error_log).unwrap_or_default()
        );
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

/// The configuration of a server in `prefix` on `port`.
fn config(prefix: &Path, port: u16) -> String {
    let p = prefix.display();
    let temp = |name: &str| format!("{name} {p}/temp/{name};");
    format!(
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
    )
}

/// The body of a plain HTTP/1.0 GET of `path` on the loopback `port`, if anything answers.
fn serves(port: u16, path: &str) -> Option<String> {
    use std::io::{Read, Write};
    let mut stream = std::net::TcpStream::connect(("127.0.0.1", port)).ok()?;
    stream.set_read_timeout(Some(Duration::from_secs(5))).ok()?;
    write!(stream, "GET {path} HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n").ok()?;
    let mut response = String::new();
    stream.read_to_string(&mut response).ok()?;
    Some(response)
}

fn free_port() -> u16 {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    listener.local_addr().unwrap().port()
}

fn meshes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes")
}

/// The batch every test bakes: three models (two OBJ, one GLB) in `models/`, and a small
/// parameter file. Its remote entries: the TAM and paper once, a curvature and a field per model.
const MODELS: [(&str, &str); 3] = [
    ("bunny.obj", "bunny.obj"),
    ("teapot.obj", "teapot.obj"),
    ("box_textured.glb", "parts/box.glb"),
];
const ENTRIES: u64 = 2 + 2 * MODELS.len() as u64;

fn workspace() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("models/parts")).unwrap();
    for (name, to) in MODELS {
        std::fs::copy(meshes().join(name), dir.path().join("models").join(to)).unwrap();
    }
    std::fs::write(dir.path().join("bake.toml"), "[tam]\nsize = 64\n").unwrap();
    dir
}

/// `sketch-bake models -o OUT --cache CACHE --report OUT.report.json ARGS...` in `dir`, with no
/// remote from the environment; its output, and the report.
fn bake(dir: &Path, out: &str, cache: &str, args: &[&str]) -> (Output, Value) {
    let report = format!("{out}.report.json");
    let output = Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
        .current_dir(dir)
        .env_remove("SKETCH_BAKE_REMOTE_CACHE")
        .env_remove("SKETCH_BAKE_REMOTE_HEADERS")
        .args(["models", "-o", out, "-c", "bake.toml", "-q"])
        .args(["--cache", cache, "--report", &report])
        .args(args)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", stderr(&output));
    let report = serde_json::from_slice(&std::fs::read(dir.join(report)).unwrap()).unwrap();
    (output, report)
}

/// The baked files under `dir`, by path relative to it, with their bytes.
fn outputs(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut dirs = vec![dir.to_owned()];
    while let Some(d) = dirs.pop() {
        for entry in std::fs::read_dir(&d).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                dirs.push(path);
            } else {
                let bytes = std::fs::read(&path).unwrap();
                out.push((path.strip_prefix(dir).unwrap().to_owned(), bytes));
            }
        }
    }
    out.sort();
    assert_eq!(
        out.len(),
        MODELS.len(),
        "{:?}",
        out.iter().map(|o| &o.0).collect::<Vec<_>>()
    );
    out
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// For each model, "reused" or "computed" for its curvature, field, TAM and paper.
fn stages(report: &Value) -> Vec<Vec<String>> {
    let models = report["models"].as_array().unwrap();
    assert_eq!(models.len(), MODELS.len());
    models
        .iter()
        .map(|model| {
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
        })
        .collect()
}

fn all(stage: &str) -> Vec<Vec<String>> {
    vec![vec![stage.to_owned(); 4]; MODELS.len()]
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
    let (_, first) = bake(d, "a", "cache-a", &["--remote-cache", &url]);
    assert_eq!(stages(&first), all(COMPUTED));
    assert_eq!(remote(&first), (0, ENTRIES, ENTRIES, None));
    assert_eq!(server.files("ac").len() as u64, ENTRIES);
    assert_eq!(server.files("cas").len() as u64, ENTRIES);
    // Machine B: a fresh local cache; every stage from the remote, the same files.
    let (_, second) = bake(d, "b", "cache-b", &["--remote-cache", &url]);
    assert_eq!(stages(&second), all(REUSED));
    assert_eq!(remote(&second), (ENTRIES, 0, 0, None));
    assert_eq!(outputs(&d.join("a")), outputs(&d.join("b")));
    // ... and B's local cache now holds them: a third bake there does not ask the remote.
    let (_, third) = bake(d, "c", "cache-b", &["--remote-cache", &url]);
    assert_eq!(stages(&third), all(REUSED));
    assert_eq!(remote(&third), (0, 0, 0, None));
}

#[test]
fn garbage_truncated_or_deleted_entries_are_recomputed_with_the_same_bytes() {
    let dir = workspace();
    let d = dir.path();
    let (_, reference) = bake(d, "reference", "cache-ref", &[]);
    assert_eq!(stages(&reference), all(COMPUTED));
    let expected = outputs(&d.join("reference"));
    type Damage = fn(&Path);
    let cases: [(&str, Damage, bool); 3] = [
        (
            "garbage",
            |f| {
                std::fs::write(f, vec![0x5a; std::fs::metadata(f).unwrap().len() as usize]).unwrap()
            },
            true,
        ),
        (
            "truncated",
            |f| {
                let mut bytes = std::fs::read(f).unwrap();
                bytes.pop();
                std::fs::write(f, bytes).unwrap();
            },
            true,
        ),
        // Content gone but the action entry left (an evicting server): misses, not failures.
        ("deleted", |f| std::fs::remove_file(f).unwrap(), false),
    ];
    for (name, damage, is_failure) in cases {
        let server = Nginx::start();
        let url = server.url("/");
        bake(
            d,
            &format!("{name}-seed"),
            &format!("cache-{name}-seed"),
            &["--remote-cache", &url],
        );
        for file in server.files("cas") {
            damage(&file);
        }
        let (output, report) = bake(d, name, &format!("cache-{name}"), &["--remote-cache", &url]);
        assert_eq!(stages(&report), all(COMPUTED), "{name}");
        assert_eq!(outputs(&d.join(name)), expected, "{name}");
        let (hits, misses, writes, failure) = remote(&report);
        assert_eq!(hits, 0, "{name}");
        let warnings = stderr(&output).matches("remote cache turned off").count();
        if is_failure {
            assert_eq!(writes, 0, "{name}: turned off at the first wrong entry");
            assert!(failure.unwrap().contains("corrupted"), "{name}");
            assert_eq!(warnings, 1, "{name}: reported once: {}", stderr(&output));
        } else {
            assert_eq!(
                (misses, writes, failure),
                (ENTRIES, ENTRIES, None),
                "{name}"
            );
            assert_eq!(warnings, 0, "{name}");
        }
    }
}

#[test]
fn a_remote_that_is_down_slow_or_failing_costs_nothing_but_a_warning() {
    let server = Nginx::start();
    let dir = workspace();
    let d = dir.path();
    let (_, reference) = bake(d, "reference", "cache-ref", &[]);
    assert_eq!(stages(&reference), all(COMPUTED));
    assert!(reference["remote_cache"].is_null());
    let expected = outputs(&d.join("reference"));

    // A server that accepts connections and never answers.
    let silent = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let silent_url = format!("http://{}/", silent.local_addr().unwrap());
    // Port 1 (tcpmux): closed, and out of the range the tests' servers take their ports from.
    let down_url = "http://127.0.0.1:1/".to_owned();
    let cases = [
        ("down", down_url, "GET"),
        ("silent", silent_url, "timed out"),
        ("failing", server.url("/broken/"), "HTTP status 500"),
    ];
    for (name, url, reason) in cases {
        let cache = format!("cache-{name}");
        let args = ["--remote-cache", &url, "--remote-timeout", "1"];
        let (output, report) = bake(d, name, &cache, &args);
        assert_eq!(stages(&report), all(COMPUTED), "{name}");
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
        assert_eq!(outputs(&d.join(name)), expected, "{name}");
    }
    drop(silent);
}

#[test]
fn a_remote_stopped_in_the_middle_of_a_batch_leaves_the_same_outputs() {
    let dir = workspace();
    let d = dir.path();
    bake(d, "reference", "cache-ref", &[]);
    let expected = outputs(&d.join("reference"));
    let mut server = Nginx::start();
    let url = server.url("/");
    // Stopped as soon as the batch has written its first entry (the TAM or the paper, made
    // before any model), while the models' stages are still to come.
    let store = server.store.clone();
    let pid = server.child.id();
    let stopper = std::thread::spawn(move || {
        let start = Instant::now();
        while !store.join("cas").exists() && start.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(1));
        }
        let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
    });
    let (output, report) = bake(d, "stopped", "cache-stopped", &["--remote-cache", &url]);
    stopper.join().unwrap();
    let _ = server.child.wait();
    assert_eq!(stages(&report), all(COMPUTED));
    assert_eq!(outputs(&d.join("stopped")), expected);
    let (_, _, writes, failure) = remote(&report);
    assert!(
        writes < ENTRIES,
        "stopped before the batch was done: {writes} writes"
    );
    assert!(failure.is_some(), "the stop is reported");
    assert_eq!(
        stderr(&output).matches("remote cache turned off").count(),
        1
    );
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
        "a",
        "cache-a",
        &["--remote-cache", &url, "--remote-header-file", "headers"],
    );
    assert_eq!(
        remote(&report),
        (0, ENTRIES, ENTRIES, None),
        "{}",
        stderr(&output)
    );
    // Without the header the server refuses: reported, and the bake goes on.
    let (output, report) = bake(d, "b", "cache-b", &["--remote-cache", &url]);
    let failure = remote(&report).3.unwrap();
    assert!(failure.contains("401"), "{failure}");
    assert_eq!(stages(&report), all(COMPUTED));
    // The same header from the environment works too.
    let out = Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
        .current_dir(d)
        .env("SKETCH_BAKE_REMOTE_CACHE", &url)
        .env(
            "SKETCH_BAKE_REMOTE_HEADERS",
            format!("Authorization: {TOKEN}"),
        )
        .args(["models", "-o", "c", "-c", "bake.toml", "--cache", "cache-c"])
        .args(["--report", "c.json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let env_report: Value =
        serde_json::from_slice(&std::fs::read(d.join("c.json")).unwrap()).unwrap();
    assert_eq!(remote(&env_report), (ENTRIES, 0, 0, None));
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
