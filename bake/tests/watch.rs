//! `sketch-bake --watch` driven through real file writes in a temporary directory, with bounded
//! waits: parameter changes rebake reusing the unchanged half, a broken save is reported and the
//! next good one is baked, and a reader never sees a half-written output.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(60);

struct Watching {
    child: Child,
    lines: mpsc::Receiver<String>,
}

impl Watching {
    /// The next log line that starts with `baked` or `error`.
    fn next(&self) -> String {
        self.next_where(|line| line.starts_with("baked") || line.starts_with("error"))
    }

    /// The next log line that `wanted` accepts.
    fn next_where(&self, wanted: impl Fn(&str) -> bool) -> String {
        loop {
            let line = self
                .lines
                .recv_timeout(WAIT)
                .expect("the watcher reports within a minute");
            eprintln!("watch log: {line}");
            if wanted(&line) {
                return line;
            }
        }
    }
}

impl Drop for Watching {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start(dir: &Path) -> Watching {
    start_with(dir, &["source.obj", "-o", "out.glb"])
}

/// `sketch-bake --watch -c bake.toml --cache cache ARGS...` in `dir`.
fn start_with(dir: &Path, args: &[&str]) -> Watching {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
        .current_dir(dir)
        .args(["--watch", "-q", "--cache", "cache", "-c", "bake.toml"])
        .args(args)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (sender, lines) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = sender.send(line);
        }
    });
    Watching { child, lines }
}

/// A GLB whose header length is its file length: whole, not half-written.
fn whole_glb(bytes: &[u8]) -> bool {
    bytes.len() >= 12
        && &bytes[..4] == b"glTF"
        && u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize == bytes.len()
}

#[test]
fn watch_rebakes_what_changed_survives_bad_saves_and_never_shows_half_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes");
    let good = std::fs::read(meshes.join("bunny.obj")).unwrap();
    std::fs::write(dir.path().join("source.obj"), &good).unwrap();
    std::fs::write(dir.path().join("bake.toml"), "[tam]\nsize = 128\n").unwrap();
    let watching = start(dir.path());
    let out = dir.path().join("out.glb");
    let first = watching.next();
    assert!(
        first.starts_with("baked") && first.contains("reused: nothing;"),
        "{first}"
    );
    let baked = std::fs::read(&out).unwrap();

    // A reader polling the output the whole time.
    let stop = Arc::new(AtomicBool::new(false));
    let (torn, reads) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
    let reader = {
        let (stop, torn, reads, out) = (stop.clone(), torn.clone(), reads.clone(), out.clone());
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                if let Ok(bytes) = std::fs::read(&out) {
                    reads.fetch_add(1, Ordering::Relaxed);
                    if !whole_glb(&bytes) {
                        torn.fetch_add(1, Ordering::Relaxed);
                    }
                }
            }
        })
    };

    // A TAM-only change: the curvature and field are reused.
    std::fs::write(
        dir.path().join("bake.toml"),
        "[tam]\nsize = 128\nseed = 9\n",
    )
    .unwrap();
    let line = watching.next();
    assert!(
        line.contains("reused: curvature, field, paper; computed: tam"),
        "{line}"
    );
    let after_tam = std::fs::read(&out).unwrap();
    assert_ne!(after_tam, baked, "a new TAM is a new output");

    // A smoothing change: the TAM is reused.
    std::fs::write(
        dir.path().join("bake.toml"),
        "[tam]\nsize = 128\nseed = 9\n[field]\nsmoothing = \"thesis\"\n",
    )
    .unwrap();
    let line = watching.next();
    assert!(
        line.contains("reused: curvature, tam, paper; computed: field"),
        "{line}"
    );

    // A half-written mesh: reported, and the last good output stays.
    let kept = std::fs::read(&out).unwrap();
    std::fs::write(dir.path().join("source.obj"), &good[..good.len() / 3]).unwrap();
    let line = watching.next();
    assert!(
        line.starts_with("error") && line.contains("source.obj"),
        "{line}"
    );
    assert_eq!(
        std::fs::read(&out).unwrap(),
        kept,
        "the last good output is untouched"
    );

    // Deleted, then re-created with the good content (an editor's save): baked again.
    std::fs::remove_file(dir.path().join("source.obj")).unwrap();
    std::thread::sleep(Duration::from_millis(50));
    std::fs::write(dir.path().join("source.obj"), &good).unwrap();
    let mut line = watching.next();
    if line.starts_with("error") {
        // The deletion alone can be a burst of its own.
        line = watching.next();
    }
    assert!(line.starts_with("baked"), "{line}");

    stop.store(true, Ordering::Relaxed);
    reader.join().unwrap();
    println!(
        "reader: {} reads, {} torn",
        reads.load(Ordering::Relaxed),
        torn.load(Ordering::Relaxed)
    );
    assert!(reads.load(Ordering::Relaxed) > 10);
    assert_eq!(
        torn.load(Ordering::Relaxed),
        0,
        "a reader saw a half-written output"
    );
}

#[test]
fn a_watched_batch_rebakes_the_changed_model_all_for_new_parameters_and_follows_its_directory() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes");
    let models = dir.path().join("models");
    std::fs::create_dir_all(&models).unwrap();
    std::fs::copy(meshes.join("bunny.obj"), models.join("a.obj")).unwrap();
    let teapot = std::fs::read(meshes.join("teapot.obj")).unwrap();
    std::fs::write(models.join("b.obj"), &teapot).unwrap();
    std::fs::write(dir.path().join("bake.toml"), "[tam]\nsize = 64\n").unwrap();
    let watching = start_with(dir.path(), &["models", "-o", "out"]);
    let mut first = [watching.next(), watching.next()];
    first.sort();
    assert!(first[0].starts_with("baked out/a.glb"), "{first:?}");
    assert!(first[1].starts_with("baked out/b.glb"), "{first:?}");

    // Only b changes, and only by a comment: its welded surface is the same, so every stage
    // comes from the cache, and a is not rebaked.
    let mut edited = b"# re-exported\n".to_vec();
    edited.extend_from_slice(&teapot);
    std::fs::write(models.join("b.obj"), edited).unwrap();
    let line = watching.next();
    assert!(
        line.starts_with("baked out/b.glb")
            && line.contains("reused: curvature, field, tam, paper; computed: nothing"),
        "{line}"
    );

    // New TAM parameters rebake both (had a been rebaked above, its line would come first
    // here, without a new TAM).
    std::fs::write(dir.path().join("bake.toml"), "[tam]\nsize = 64\nseed = 3\n").unwrap();
    let mut lines = [watching.next(), watching.next()];
    lines.sort();
    for (line, name) in lines.iter().zip(["a", "b"]) {
        assert!(
            line.starts_with(&format!("baked out/{name}.glb"))
                && line.contains("reused: curvature, field, paper; computed: tam"),
            "{line}"
        );
    }

    // A new file in the directory is baked; a copy of a has a's geometry, so all is reused.
    std::fs::copy(models.join("a.obj"), models.join("c.obj")).unwrap();
    let line = watching.next();
    assert!(
        line.starts_with("baked out/c.glb")
            && line.contains("reused: curvature, field, tam, paper; computed: nothing"),
        "{line}"
    );
    // A source deleted for good stops being one; its output stays.
    std::fs::remove_file(models.join("b.obj")).unwrap();
    let line = watching.next_where(|line| line.contains("no longer a source"));
    assert!(line.contains("b.obj"), "{line}");
    assert!(dir.path().join("out/b.glb").exists());
    // And a parameter change now bakes a and c only.
    std::fs::write(dir.path().join("bake.toml"), "[tam]\nsize = 64\nseed = 4\n").unwrap();
    let mut lines = [watching.next(), watching.next()];
    lines.sort();
    assert!(lines[0].starts_with("baked out/a.glb"), "{lines:?}");
    assert!(lines[1].starts_with("baked out/c.glb"), "{lines:?}");
}

#[test]
fn ctrl_c_stops_the_watcher_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes");
    std::fs::copy(meshes.join("bunny.obj"), dir.path().join("source.obj")).unwrap();
    std::fs::write(dir.path().join("bake.toml"), "[tam]\nsize = 64\n").unwrap();
    let mut watching = start(dir.path());
    assert!(watching.next().starts_with("baked"));
    let pid = watching.child.id().to_string();
    let sent = Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(sent.success());
    let deadline = std::time::Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(status) = watching.child.try_wait().unwrap() {
            break status;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "still running after SIGINT"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status:?}");
    let stray: Vec<_> = [dir.path().to_owned(), dir.path().join("cache")]
        .iter()
        .flat_map(|d| std::fs::read_dir(d).unwrap())
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.contains(".tmp-"))
        .collect();
    assert!(stray.is_empty(), "temporary files left: {stray:?}");
}

/// A `size`² grey paper image whose pixels depend on `seed`.
fn write_paper_image(path: &Path, seed: u32) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let image = image::RgbImage::from_fn(64, 64, |x, y| {
        let v = (200 + (x * 7 + y * 13 + seed * 31) % 50) as u8;
        image::Rgb([v, v, v])
    });
    let temporary = path.with_extension("tmp.png");
    image.save(&temporary).unwrap();
    std::fs::rename(temporary, path).unwrap();
}

#[test]
fn an_edited_paper_image_named_by_the_parameter_file_rebakes_the_paper() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes");
    std::fs::copy(meshes.join("bunny.obj"), d.join("source.obj")).unwrap();
    write_paper_image(&d.join("paper/tooth.png"), 1);
    let config = |image: &str| {
        std::fs::write(
            d.join("bake.toml"),
            format!("[tam]\nsize = 64\n[paper]\nimage = \"{image}\"\n"),
        )
        .unwrap()
    };
    config("paper/tooth.png");
    let watching = start(d);
    let first = watching.next();
    assert!(first.starts_with("baked"), "{first}");

    // The image is in a folder of its own, which the watcher has to watch for it.
    write_paper_image(&d.join("paper/tooth.png"), 2);
    let line = watching.next();
    assert!(
        line.contains("reused: curvature, field, tam; computed: paper"),
        "{line}"
    );

    // The parameter file now names an image elsewhere: its folder is watched from then on.
    write_paper_image(&d.join("other/grain.png"), 3);
    config("other/grain.png");
    let line = watching.next();
    assert!(line.contains("computed: paper"), "{line}");
    write_paper_image(&d.join("other/grain.png"), 4);
    let line = watching.next();
    assert!(
        line.contains("reused: curvature, field, tam; computed: paper"),
        "{line}"
    );
}
