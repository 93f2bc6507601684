//! The `sketch-bake` command line: parse, call the library, print, exit code.

use clap::{Parser, Subcommand};
use sketch_bake::jobs::Sources;
use sketch_bake::params::{ParamsSource, DEFAULT_CONFIG};
use sketch_bake::{inspect, BakeError, Cache, Progress};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Bakes meshes for sketch rendering: principal curvature directions, a smoothed stroke field, a
/// tonal art map and paper textures, written as glTF 2.0 with the SKETCH_pencil extension.
///
/// Inputs: .glb, .gltf, .obj, .ply (ASCII or binary). Output: .glb (default) or .gltf + .bin.
///
/// Batch: several inputs, or directories (searched recursively for those extensions), bake in
/// parallel into the output directory, mirroring each directory's tree; the TAM and paper are
/// made once and, with `[output] tam = "sidecar"`, shared as one file at the output's root. A
/// failing model is reported and does not stop the others.
///
/// Exit status: 0 on success, 1 when a file could not be read, checked or written (the message names
/// the file and the problem), 2 on a usage error.
///
#[derive(Debug, Parser)]
#[command(name = "sketch-bake", version, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,

    /// Source meshes, or directories of them, to bake.
    #[arg(required_unless_present = "print_default_config")]
    inputs: Vec<PathBuf>,

    /// Output file (.glb or .gltf) for one input, or output directory for a batch. Files are
    /// written to a temporary file and renamed, never half-written.
    #[arg(short, long, required_unless_present = "print_default_config")]
    output: Option<PathBuf>,

    /// Keep running: bake again whenever a source mesh, the parameter file or a paper image it
    /// names changes (a source rebakes its own output, the others all of them), recomputing
    /// only the stages whose inputs changed. Ctrl-C stops it.
    #[arg(long)]
    watch: bool,

    /// Stage cache directory: curvature, field, TAM and paper results are kept there by a hash
    /// of their inputs, so a rebake only recomputes what changed. Default: $SKETCH_BAKE_CACHE,
    /// else $XDG_CACHE_HOME/sketch-bake, else ~/.cache/sketch-bake; pruned to 2 GiB.
    #[arg(long, value_name = "DIR", conflicts_with = "no_cache")]
    cache: Option<PathBuf>,

    /// Compute every stage; neither read nor write the stage cache (local or remote).
    #[arg(long)]
    no_cache: bool,

    /// A shared stage cache that speaks the HTTP cache protocol of Bazel and Buck2 (GET / PUT
    /// of URL/ac/.. and URL/cas/..: bazel-remote, BuildBuddy, nginx with WebDAV). The local
    /// cache is read first; a miss asks the remote; a computed stage is written to both. A
    /// remote that fails (down, slow, an error, wrong bytes) is turned off for the rest of the
    /// run and reported once; the bake goes on with the same result. Default:
    /// $SKETCH_BAKE_REMOTE_CACHE. Not used by --watch.
    #[arg(long, value_name = "URL", conflicts_with = "no_cache")]
    remote_cache: Option<String>,

    /// Headers for the remote cache (authentication), one `Name: value` per line; also
    /// $SKETCH_BAKE_REMOTE_HEADERS, lines of the same form. Never printed, never part of a key.
    #[arg(long, value_name = "FILE")]
    remote_header_file: Option<PathBuf>,

    /// Seconds one request to the remote cache may take before the remote is turned off for
    /// the run.
    #[arg(long, value_name = "SECONDS", default_value_t = sketch_bake::remote::DEFAULT_TIMEOUT.as_secs_f64())]
    remote_timeout: f64,

    /// Bake only shard K of N of a batch (K from 1), chosen by a hash of each model's path in
    /// the output directory: N machines of a CI matrix split a batch with no coordinator, each
    /// model in exactly one shard. `sketch-bake merge-reports` joins their --report files.
    #[arg(long, value_name = "K/N", conflicts_with = "watch")]
    shard: Option<sketch_bake::jobs::Shard>,

    /// Write a JSON report: each model's output, its meshes, which stages came from the cache,
    /// and the failures. (A watch session logs the same per bake instead.)
    #[arg(long, value_name = "JSON", conflicts_with = "watch")]
    report: Option<PathBuf>,

    /// Container of batch outputs.
    #[arg(long, value_enum, default_value = "glb")]
    format: Format,

    /// Print a parameter file with every parameter, its default and its meaning, then exit.
    #[arg(long)]
    print_default_config: bool,

    #[command(flatten)]
    common: Common,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Format {
    /// Binary glTF, one file.
    Glb,
    /// JSON glTF with a .bin beside it.
    Gltf,
}

#[derive(Debug, clap::Args)]
struct Common {
    /// Parameter file (TOML; see --print-default-config). Unknown keys are an error.
    #[arg(short, long, global = true, value_name = "FILE")]
    config: Option<PathBuf>,

    /// A folder that files named by a source (glTF buffers, images) may also lie under. Without
    /// it, such a file must be inside the source's own folder: absolute paths, URLs, `..` and
    /// symbolic links that lead out are refused, so an untrusted glTF cannot make the bake
    /// embed other files of this machine. Overrides `[input] asset_root`.
    #[arg(long, global = true, value_name = "DIR")]
    asset_root: Option<PathBuf>,

    /// No progress output (it is also hidden when stderr is not a terminal).
    #[arg(short, long, global = true)]
    quiet: bool,

    /// Print each stage's duration as a line on stderr, terminal or not (with the parts of the
    /// curvature and field stage, and the loading rate): for logs and benchmarks.
    #[arg(long, global = true)]
    timings: bool,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Read meshes and report what the import and weld stages make of them: vertices before and
    /// after welding, components, boundary and non-manifold edges, degenerate triangles.
    Inspect {
        /// Files to inspect; each is reported, a failing one does not stop the others.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// One JSON object per file instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Join the --report files of the shards of one batch (`--shard K/N`) into the report of
    /// the whole batch: its models sorted by output; a model found in two reports is an error.
    MergeReports {
        /// The shards' reports.
        #[arg(required = true)]
        reports: Vec<PathBuf>,
        /// The merged report.
        #[arg(short, long, value_name = "JSON")]
        output: PathBuf,
    },
    /// Generate the tonal art map and the paper from the parameter file (sections [tam] and
    /// [paper]) and print each tone level's mean brightness.
    Tam {
        /// Write a contact sheet (PNG) of every tone and mip level and of the paper, to look at.
        #[arg(long, value_name = "PNG")]
        preview: Option<PathBuf>,
        /// Write the TAM as a KTX2 file, e.g. a sidecar that many baked models share
        /// (supercompressed as `[output] supercompression` says).
        #[arg(short, long, value_name = "KTX2")]
        output: Option<PathBuf>,
    },
}

/// Ctrl-C (and SIGTERM): remove this process's temporary files, then exit. Outputs are only
/// ever replaced by rename, so they are whole either way; what could be left is a temporary
/// file beside an output or in the cache.
mod interrupt {
    use sketch_bake::jobs::Sources;
    use std::collections::BTreeSet;
    use std::path::{Path, PathBuf};

    /// Installs the handler. A watch session ends with success (it is how one stops it), an
    /// interrupted bake with 130, the shell's code for SIGINT.
    pub fn clean_up_on_interrupt(sources: &Sources, cache: Option<&Path>, watching: bool) {
        let dir_of = |p: &Path| match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
            _ => PathBuf::from("."),
        };
        // Temporary files lie beside outputs: in the output's directory, or anywhere under a
        // batch's root (a watch may add sources, and so output directories, later).
        let (mut fixed, root) = match sources {
            Sources::One(job) => (vec![dir_of(&job.output)], None),
            Sources::Batch { root, .. } => (Vec::new(), Some(root.clone())),
        };
        fixed.extend(cache.map(Path::to_owned));
        let suffix = format!(".tmp-{}", std::process::id());
        let result = ctrlc::set_handler(move || {
            // Let the writes in flight finish (their outputs are then whole and new) and start
            // no others, so no temporary file can appear after the sweep below.
            let _held = sketch_formats::hold_writes();
            let dirs: BTreeSet<PathBuf> = fixed
                .iter()
                .cloned()
                .chain(root.iter().flat_map(|r| subdirectories(r)))
                .collect();
            for dir in &dirs {
                for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
                    if entry.file_name().to_string_lossy().ends_with(&suffix) {
                        let _ = std::fs::remove_file(entry.path());
                    }
                }
            }
            eprintln!("stopped");
            std::process::exit(if watching { 0 } else { 130 });
        });
        if let Err(e) = result {
            eprintln!("warning: Ctrl-C will not clean up temporary files: {e}");
        }
    }

    /// `dir` and every directory below it.
    fn subdirectories(dir: &Path) -> Vec<PathBuf> {
        let mut out = vec![dir.to_owned()];
        let mut i = 0;
        while i < out.len() {
            let entries = std::fs::read_dir(&out[i]).into_iter().flatten().flatten();
            let below: Vec<PathBuf> = entries.map(|e| e.path()).filter(|p| p.is_dir()).collect();
            out.extend(below);
            i += 1;
        }
        out
    }
}

/// Set once stdout is a closed pipe (`sketch-bake inspect x | head`).
static STDOUT_CLOSED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Writes to stdout. Once the reader has closed the pipe, output is dropped and the work goes on
/// (files are still written), instead of panicking as `println!` would.
fn write_stdout(args: std::fmt::Arguments) {
    use std::io::Write;
    use std::sync::atomic::Ordering;
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout.write_fmt(args).and_then(|()| stdout.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            STDOUT_CLOSED.store(true, Ordering::Relaxed);
        } else {
            eprintln!("error: cannot write to standard output: {e}");
        }
    }
}

macro_rules! out {
    ($($arg:tt)*) => { write_stdout(format_args!($($arg)*)) };
}

macro_rules! outln {
    ($($arg:tt)*) => { write_stdout(format_args!("{}\n", format_args!($($arg)*))) };
}

fn run(cli: Cli) -> Result<(), BakeError> {
    if cli.print_default_config {
        out!("{DEFAULT_CONFIG}");
        return Ok(());
    }
    let source = ParamsSource {
        config: cli.common.config.clone(),
        asset_root: cli.common.asset_root.clone(),
    };
    let params = source.load()?;
    let progress = Progress::with_timings(cli.common.quiet, cli.common.timings);
    match cli.command {
        Some(Command::Inspect { inputs, json }) => {
            let mut failed = 0;
            for input in &inputs {
                match inspect::inspect(input, &params, progress) {
                    Ok(report) if json => {
                        outln!("{}", serde_json::to_string(&report).unwrap_or_default())
                    }
                    Ok(report) => out!("{report}"),
                    Err(e) => {
                        eprintln!("error: {e}");
                        failed += 1;
                    }
                }
            }
            match failed {
                0 => Ok(()),
                n => Err(BakeError::Unfinished(format!(
                    "{n} of {} file(s) could not be inspected",
                    inputs.len()
                ))),
            }
        }
        Some(Command::MergeReports { reports, output }) => {
            sketch_bake::report::merge(&reports, &output)?;
            outln!("wrote {}", output.display());
            Ok(())
        }
        Some(Command::Tam { preview, output }) => {
            let ((tam, paper), _) =
                sketch_bake::tam::textures(&params, &Cache::disabled(), progress)?;
            let t = &tam.texture;
            outln!(
                "TAM {}x{}, {} tone levels, {} mip levels, {} strokes",
                t.width,
                t.height,
                t.layers,
                t.levels.len(),
                tam.strokes.len()
            );
            for (level, (tone, target)) in tam.tones.iter().zip(&params.tam.tones).enumerate() {
                outln!("  tone {level}: mean {tone:.4} (target {target:.4})");
            }
            outln!("paper {}x{}", paper.albedo.width, paper.albedo.height);
            if let Some(path) = preview {
                sketch_bake::tam::write_preview(&path, &tam, &paper)?;
                outln!("wrote {}", path.display());
            }
            if let Some(path) = output {
                // As a bake writes its sidecar: `[output] supercompression` applies.
                let bytes = tam
                    .texture
                    .to_bytes_with(params.output.supercompression)
                    .map_err(|e| BakeError::input(&path, e.0))?;
                sketch_formats::write_atomic(&path, &bytes)?;
                outln!("wrote {}", path.display());
            }
            Ok(())
        }
        None => {
            let Some(output) = cli.output.clone() else {
                unreachable!("clap requires --output");
            };
            let dir = match cli.no_cache {
                true => None,
                false => cli.cache.clone().or_else(Cache::default_dir),
            };
            let cache = dir.map_or_else(Cache::disabled, Cache::on_disk);
            // A watch session also keeps what it computed in memory, with or without a directory.
            let cache = if cli.watch { cache.in_memory() } else { cache };
            let cache = match remote_cache(&cli)? {
                Some(remote) => cache.with_remote(remote),
                None => cache,
            };
            // One input file bakes to the output file, unless the output is a directory.
            let single = cli.inputs.len() == 1 && !cli.inputs[0].is_dir() && !output.is_dir();
            let sources = if single {
                Sources::One(sketch_bake::BatchJob {
                    input: cli.inputs[0].clone(),
                    output: output.clone(),
                })
            } else {
                if output_is_file(&output) {
                    return Err(BakeError::input(
                        &output,
                        "several inputs or a directory bake into an output directory, not one file",
                    ));
                }
                let extension = match cli.format {
                    Format::Glb => "glb",
                    Format::Gltf => "gltf",
                };
                Sources::Batch {
                    inputs: cli.inputs.clone(),
                    root: output.clone(),
                    extension: extension.to_owned(),
                }
            };
            interrupt::clean_up_on_interrupt(&sources, cache.dir(), cli.watch);
            if cli.watch {
                return sketch_bake::watch::watch(
                    &sources,
                    &source,
                    &cache,
                    progress,
                    &mut |line| eprintln!("{line}"),
                );
            }
            let (jobs, problems) = sources.jobs();
            let jobs = match (&cli.shard, &sources) {
                (Some(shard), Sources::Batch { root, .. }) => shard.jobs(jobs, root),
                _ => jobs,
            };
            for problem in &problems {
                eprintln!("error: {problem}");
            }
            let not_started = problems.len();
            let batch = sources.bake(&jobs, &params, &cache, progress)?;
            for path in &batch.sidecars {
                outln!("wrote {}", path.display());
            }
            let results = batch.results;
            let remote = cache.remote_stats();
            if let Some(failure) = remote.as_ref().and_then(|r| r.failure.as_ref()) {
                eprintln!("warning: remote cache turned off for this run: {failure}");
            }
            if let Some(path) = &cli.report {
                let report = sketch_bake::report::Report {
                    shard: cli.shard.map(|s| format!("{}/{}", s.index, s.count)),
                    cache: cache.dir().map(Path::to_owned),
                    remote_cache: remote,
                    ..sketch_bake::report::Report::new(&jobs, &results)
                };
                report.write(path)?;
            }
            let mut failed = not_started;
            for result in results {
                match result {
                    Ok(report) if single => print_report(&report),
                    Ok(report) => outln!("wrote {}", report.output.display()),
                    Err(e) if single => return Err(e),
                    Err(e) => {
                        eprintln!("error: {e}");
                        failed += 1;
                    }
                }
            }
            let total = jobs.len() + not_started;
            match failed {
                0 => Ok(()),
                n => Err(BakeError::Unfinished(format!(
                    "{n} of {total} model(s) failed"
                ))),
            }
        }
    }
}

/// The remote cache the options and environment name, if any (none with --no-cache or --watch).
fn remote_cache(cli: &Cli) -> Result<Option<sketch_bake::remote::RemoteCache>, BakeError> {
    use sketch_bake::remote::{parse_headers, read_header_file, RemoteCache};
    let from_env = || {
        std::env::var("SKETCH_BAKE_REMOTE_CACHE")
            .ok()
            .filter(|v| !v.is_empty())
    };
    let url = match cli.remote_cache.clone().or_else(from_env) {
        Some(url) if !cli.no_cache && !cli.watch => url,
        _ => return Ok(None),
    };
    let mut headers = match &cli.remote_header_file {
        Some(path) => read_header_file(path)?,
        None => Vec::new(),
    };
    if let Ok(text) = std::env::var("SKETCH_BAKE_REMOTE_HEADERS") {
        headers.extend(parse_headers(&text).map_err(|line| {
            BakeError::Usage(format!(
                "SKETCH_BAKE_REMOTE_HEADERS, line {line}: a `Name: value` header expected"
            ))
        })?);
    }
    let timeout = std::time::Duration::try_from_secs_f64(cli.remote_timeout)
        .ok()
        .filter(|t| !t.is_zero())
        .ok_or_else(|| {
            BakeError::Usage("--remote-timeout: a positive number of seconds expected".into())
        })?;
    RemoteCache::new(&url, headers, timeout).map(Some)
}

fn output_is_file(output: &Path) -> bool {
    sketch_bake::output_container(output).is_ok()
}

/// Meshes listed one by one up to this many; an assembly of more gets one line of totals.
const MESHES_LISTED: usize = 12;

fn print_report(report: &sketch_bake::BakeReport) {
    if report.meshes.len() > MESHES_LISTED {
        let sum =
            |f: fn(&sketch_bake::MeshSummary) -> usize| report.meshes.iter().map(f).sum::<usize>();
        let welded = sum(|m| m.welded_vertices);
        let confident: f32 = report
            .meshes
            .iter()
            .map(|m| m.confident * m.welded_vertices as f32)
            .sum::<f32>()
            / welded.max(1) as f32;
        outln!(
            "{} meshes: {} vertices ({welded} welded), {:.0}% with a clear direction, {} singular faces in the stroke field",
            report.meshes.len(),
            sum(|m| m.vertices),
            confident * 100.0,
            sum(|m| m.singular_faces)
        );
        outln!(
            "feature lines: {} crease, {} border and {} part edges in {} polylines",
            sum(|m| m.crease_edges),
            sum(|m| m.boundary_edges),
            sum(|m| m.part_edges),
            sum(|m| m.line_chains)
        );
    }
    for m in report
        .meshes
        .iter()
        .filter(|_| report.meshes.len() <= MESHES_LISTED)
    {
        outln!(
            "mesh {}: {} vertices ({} welded), {:.0}% with a clear direction, {} singular faces in the stroke field",
            m.mesh,
            m.vertices,
            m.welded_vertices,
            m.confident * 100.0,
            m.singular_faces
        );
        if m.line_chains > 0 {
            outln!(
                "mesh {}: feature lines: {} crease, {} border and {} part edges in {} polylines",
                m.mesh,
                m.crease_edges,
                m.boundary_edges,
                m.part_edges,
                m.line_chains
            );
        }
    }
    for sidecar in &report.sidecars {
        outln!("wrote {}", sidecar.display());
    }
    if !report.compression.is_empty() {
        outln!(
            "decoded {}: the source is {}, the output {} (its geometry uncompressed, so that any glTF viewer opens it)",
            report.compression.join(", "),
            megabytes(report.source_bytes),
            megabytes(report.output_bytes)
        );
    }
    outln!("wrote {}", report.output.display());
}

fn megabytes(bytes: u64) -> String {
    format!("{:.2} MB", bytes as f64 / 1e6)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if !cli.watch {
        tune_allocator_for_one_bake();
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Tunes glibc's allocator for a process that bakes and exits: one arena, no block of its own
/// mapping, and nothing handed back to the system until the end. The stages allocate and free
/// arrays of the mesh's size one after the other, and every fresh page costs the kernel's first
/// touch (on the 2-core VM of the README 2–8 µs a page); reusing what the last stage freed costs
/// nothing. With blocks of 1 MiB and more mapped apart and unmapped when freed (as before) the
/// 1M-vertex torus took 340,000 page faults and 0.6–0.7 s of system time; tuned, about 100,000
/// faults, the whole bake 1.69–1.78 → 1.50 s and at 4M 7.0–7.3 → 6.4–6.8 s, the peak still under
/// 500 bytes a vertex (README, Benchmarks, ninth step). The small blocks that workers allocate
/// in their loops come from glibc's per-thread caches, which take no lock. Not for `--watch`,
/// which lives on between bakes.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn tune_allocator_for_one_bake() {
    const M_TRIM_THRESHOLD: std::ffi::c_int = -1;
    const M_MMAP_MAX: std::ffi::c_int = -4;
    const M_ARENA_MAX: std::ffi::c_int = -8;
    extern "C" {
        fn mallopt(param: std::ffi::c_int, value: std::ffi::c_int) -> std::ffi::c_int;
    }
    // SAFETY: mallopt only sets an allocator parameter; it is called before any thread starts.
    unsafe {
        mallopt(M_ARENA_MAX, 1);
        mallopt(M_MMAP_MAX, 0);
        mallopt(M_TRIM_THRESHOLD, std::ffi::c_int::MAX);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn tune_allocator_for_one_bake() {}
