//! The stage cache: results of the expensive stages (curvature, stroke field, TAM, paper), kept
//! on disk between bakes, each under a hash of everything it depends on.
//!
//! A key covers the stage's inputs (source bytes or an earlier stage's key), the stage's own
//! parameters, the format version, the generator's version and [`SCHEMA`], so an entry can only
//! be found by a bake that would compute the same value: a TAM-only change finds the curvature
//! and field, a smoothing-only change finds the curvature, a new mesh finds the TAM. Entries are
//! bincode files named by their key, each behind the BLAKE3 hash of its payload, written
//! atomically (not synced: the hash catches what a crash may leave); one that fails its hash or
//! does not decode counts as a miss and is replaced. The directory is kept under [`SIZE_LIMIT`] by removing the entries
//! used least recently.
//!
//! A watch session also keeps entries in memory (up to [`MEMORY_LIMIT`], the least recently used
//! going first), so a rebake reads nothing back, with or without the directory.
//!
//! A build farm's remote cache ([`RemoteCache`]) is the last tier: asked after memory and the
//! directory, written with them, and what it returns is kept locally too.

use crate::mesh::{load_model_from, load_model_metered, read_source, SourceFormat, SourceModel};
use crate::remote::{RemoteCache, RemoteStats};
use crate::BakeError;
use serde::de::DeserializeOwned;
use serde::Serialize;
use sketch_formats::ReadPolicy;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Bumped whenever a cached stage's algorithm or the layout of an entry changes.
pub const SCHEMA: u32 = 4;

/// The cache directory is pruned to this many bytes after each bake.
pub const SIZE_LIMIT: u64 = 2 << 30;

/// A watch session's memory keeps this many bytes of entries at most (but always those of the
/// latest bake).
pub const MEMORY_LIMIT: usize = 512 << 20;

/// A stage whose result is cached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    Curvature,
    Field,
    Tam,
    Paper,
}

impl Stage {
    fn name(self) -> &'static str {
        match self {
            Stage::Curvature => "curvature",
            Stage::Field => "field",
            Stage::Tam => "tam",
            Stage::Paper => "paper",
        }
    }
}

/// Whether a stage's result came from the cache.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Reuse {
    Reused,
    Computed,
}

/// A stage and the hash of its inputs: source bytes, earlier stages' keys, parameter sections
/// (as [`json`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Key {
    stage: Stage,
    hash: blake3::Hash,
}

impl Key {
    pub fn new(stage: Stage, inputs: &[&[u8]]) -> Key {
        let mut hasher = blake3::Hasher::new();
        hasher.update(&sketch_formats::FORMAT_VERSION.to_le_bytes());
        hasher.update(&SCHEMA.to_le_bytes());
        hasher.update(crate::GENERATOR.as_bytes());
        hasher.update(stage.name().as_bytes());
        for input in inputs {
            hasher.update(&(input.len() as u64).to_le_bytes());
            hasher.update(input);
        }
        Key {
            stage,
            hash: hasher.finalize(),
        }
    }

    pub fn as_bytes(&self) -> &[u8; 32] {
        self.hash.as_bytes()
    }

    /// The entry's file name in the directory, which also names it at a remote cache.
    fn file_name(&self) -> String {
        format!("{}-{}.bin", self.stage.name(), self.hash.to_hex())
    }
}

/// A parameter section as key input: its JSON, which is stable (struct field order, no maps).
pub fn json<T: Serialize>(section: &T) -> Vec<u8> {
    serde_json::to_vec(section).unwrap_or_default()
}

/// Where the cache lives, if anywhere, and what the current session keeps in memory.
#[derive(Debug, Default)]
pub struct Cache {
    dir: Option<PathBuf>,
    memory: Option<Mutex<Memory>>,
    /// Watch sessions only: the source models read lately, most recent last.
    sources: Option<Mutex<Vec<RememberedSource>>>,
    /// A build farm's shared cache, asked after the directory (`remote.rs`).
    remote: Option<Arc<RemoteCache>>,
}

#[derive(Debug)]
struct RememberedSource {
    path: PathBuf,
    weld: crate::WeldParams,
    limits: sketch_formats::Limits,
    model: Arc<SourceModel>,
}

/// How many source models a watch session keeps (each is its mesh, welded, and its document).
const REMEMBERED_SOURCES: usize = 8;

#[derive(Debug)]
struct Memory {
    entries: HashMap<Key, Remembered>,
    /// Counts bakes, to know which entries were used least recently.
    generation: u64,
    limit: usize,
}

#[derive(Debug)]
struct Remembered {
    encoded: Arc<Vec<u8>>,
    used: u64,
}

impl Cache {
    /// No cache: every stage is computed.
    pub fn disabled() -> Self {
        Cache::default()
    }

    /// A cache in `dir`, created when first written.
    pub fn on_disk(dir: impl Into<PathBuf>) -> Self {
        Cache {
            dir: Some(dir.into()),
            ..Cache::default()
        }
    }

    /// Also reads and writes entries at a remote cache, after the directory and memory.
    pub fn with_remote(mut self, remote: RemoteCache) -> Self {
        self.remote = Some(Arc::new(remote));
        self
    }

    /// What this run did with the remote cache, if there is one.
    pub fn remote_stats(&self) -> Option<RemoteStats> {
        self.remote.as_ref().map(|r| r.stats())
    }

    /// Also keeps entries in memory, up to [`MEMORY_LIMIT`] (for watch sessions).
    pub fn in_memory(self) -> Self {
        self.in_memory_up_to(MEMORY_LIMIT)
    }

    fn in_memory_up_to(mut self, limit: usize) -> Self {
        self.memory = Some(Mutex::new(Memory {
            entries: HashMap::new(),
            generation: 0,
            limit,
        }));
        self.sources = Some(Mutex::new(Vec::new()));
        self
    }

    /// `path` loaded with the weld parameters `weld`. A watch session keeps the last few: when the file's
    /// bytes are those loaded before, it skips parsing and welding (a TAM-only rebake then does
    /// not read the mesh again). Only OBJ and PLY, which are the whole source: a glTF's buffers
    /// and images may lie in other files.
    /// `meter` is advanced by the bytes parsed.
    pub fn source_model(
        &self,
        path: &Path,
        weld: &crate::WeldParams,
        policy: &ReadPolicy,
        meter: &crate::Meter,
    ) -> Result<Arc<SourceModel>, BakeError> {
        let load = || load_model_metered(path, weld, policy, meter).map(Arc::new);
        let Some(sources) = &self.sources else {
            return load();
        };
        if !matches!(
            SourceFormat::of(path),
            Ok(SourceFormat::Obj | SourceFormat::Ply)
        ) {
            return load();
        }
        let bytes = read_source(path, policy)?;
        let hash = crate::content_hash(&bytes);
        let lock = || sources.lock().unwrap_or_else(|e| e.into_inner());
        {
            let mut sources = lock();
            let same = |s: &RememberedSource| {
                s.path == path
                    && s.weld == *weld
                    && s.limits == policy.limits
                    && s.model.hash == hash
            };
            if let Some(i) = sources.iter().position(same) {
                // Most recent last.
                let known = sources.remove(i);
                let model = known.model.clone();
                sources.push(known);
                meter.advance(bytes.len() as u64);
                return Ok(model);
            }
        }
        // Loaded from the bytes just hashed: the file is read once.
        let model = Arc::new(load_model_from(path, &bytes, weld, policy, meter)?);
        let mut sources = lock();
        sources.retain(|s| s.path != path);
        if sources.len() == REMEMBERED_SOURCES {
            sources.remove(0);
        }
        sources.push(RememberedSource {
            path: path.to_owned(),
            weld: weld.clone(),
            limits: policy.limits.clone(),
            model: model.clone(),
        });
        Ok(model)
    }

    /// The default directory: `$SKETCH_BAKE_CACHE`, else `$XDG_CACHE_HOME/sketch-bake`, else
    /// `$HOME/.cache/sketch-bake` (`%LOCALAPPDATA%\sketch-bake` on Windows).
    pub fn default_dir() -> Option<PathBuf> {
        let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
        if let Some(dir) = var("SKETCH_BAKE_CACHE") {
            return Some(dir.into());
        }
        if let Some(dir) = var("XDG_CACHE_HOME") {
            return Some(Path::new(&dir).join("sketch-bake"));
        }
        if let Some(dir) = var("LOCALAPPDATA") {
            return Some(Path::new(&dir).join("sketch-bake"));
        }
        var("HOME").map(|home| Path::new(&home).join(".cache/sketch-bake"))
    }

    /// Whether anything is kept at all; keys need not be computed otherwise.
    pub fn enabled(&self) -> bool {
        self.dir.is_some() || self.memory.is_some() || self.remote.is_some()
    }

    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    fn file(&self, key: &Key) -> Option<PathBuf> {
        self.dir.as_ref().map(|d| d.join(key.file_name()))
    }

    /// The entry for `key`, if there is one that decodes and that `valid` accepts.
    fn get<T: DeserializeOwned>(&self, key: &Key, valid: impl Fn(&T) -> bool) -> Option<T> {
        let decode = |bytes: &[u8]| -> Option<T> {
            let (hash, payload) = bytes.split_at_checked(32)?;
            if crate::content_hash(payload).as_bytes() != hash {
                return None;
            }
            let (value, _) =
                bincode::serde::decode_from_slice(payload, bincode::config::standard()).ok()?;
            valid(&value).then_some(value)
        };
        if let Some(memory) = &self.memory {
            let mut memory = memory.lock().unwrap_or_else(|e| e.into_inner());
            let generation = memory.generation;
            if let Some(entry) = memory.entries.get_mut(key) {
                entry.used = generation;
                let bytes = entry.encoded.clone();
                drop(memory);
                if let Some(value) = decode(&bytes) {
                    return Some(value);
                }
            }
        }
        if let Some(path) = self.file(key) {
            if let Some(value) = std::fs::read(&path).ok().and_then(|b| {
                let value = decode(&b)?;
                self.remember(key, Arc::new(b));
                Some(value)
            }) {
                // Mark it as recently used, for pruning.
                if let Ok(file) = std::fs::File::options().append(true).open(&path) {
                    let _ = file.set_modified(std::time::SystemTime::now());
                }
                return Some(value);
            }
        }
        // Last, the remote; what it has is kept here too.
        let bytes = self.remote.as_ref()?.get(key.file_name().as_bytes())?;
        let value = decode(&bytes)?;
        self.keep(key, bytes);
        Some(value)
    }

    /// The entry for `key` if there is one that `valid` accepts, else `compute`'s result, which
    /// is then stored; says which.
    pub fn cached<T: Serialize + DeserializeOwned, E>(
        &self,
        key: &Key,
        valid: impl Fn(&T) -> bool,
        compute: impl FnOnce() -> Result<T, E>,
    ) -> Result<(T, Reuse), E> {
        if let Some(value) = self.get(key, valid) {
            return Ok((value, Reuse::Reused));
        }
        let value = compute()?;
        self.put(key, &value);
        Ok((value, Reuse::Computed))
    }

    /// Stores `value` under `key`. A cache that cannot be written is not an error for the bake.
    fn put<T: Serialize>(&self, key: &Key, value: &T) {
        if !self.enabled() {
            return;
        }
        let Ok(payload) = bincode::serde::encode_to_vec(value, bincode::config::standard()) else {
            return;
        };
        let mut bytes = Vec::with_capacity(32 + payload.len());
        bytes.extend_from_slice(crate::content_hash(&payload).as_bytes());
        bytes.extend_from_slice(&payload);
        if let Some(remote) = &self.remote {
            remote.put(key.file_name().as_bytes(), &bytes);
        }
        self.keep(key, bytes);
    }

    /// Keeps an entry's bytes in the directory and in memory.
    fn keep(&self, key: &Key, bytes: Vec<u8>) {
        if let (Some(dir), Some(path)) = (&self.dir, self.file(key)) {
            if std::fs::create_dir_all(dir).is_ok() {
                let _ = sketch_formats::write_atomic_unsynced(&path, &bytes);
            }
        }
        self.remember(key, Arc::new(bytes));
    }

    fn remember(&self, key: &Key, bytes: Arc<Vec<u8>>) {
        if let Some(memory) = &self.memory {
            let mut memory = memory.lock().unwrap_or_else(|e| e.into_inner());
            let generation = memory.generation;
            let entry = Remembered {
                encoded: bytes,
                used: generation,
            };
            memory.entries.insert(*key, entry);
        }
    }

    /// Ends a bake: brings the memory back under its limit, forgetting the entries used least
    /// recently (never those of this bake), and prunes the directory.
    pub fn finish_bake(&self) {
        if let Some(memory) = &self.memory {
            let mut memory = memory.lock().unwrap_or_else(|e| e.into_inner());
            let mut total: usize = memory.entries.values().map(|e| e.encoded.len()).sum();
            let mut by_age: Vec<(u64, Key)> =
                memory.entries.iter().map(|(k, e)| (e.used, *k)).collect();
            by_age.sort_by_key(|(used, _)| *used);
            let generation = memory.generation;
            for (used, key) in by_age {
                if total <= memory.limit || used == generation {
                    break;
                }
                if let Some(entry) = memory.entries.remove(&key) {
                    total -= entry.encoded.len();
                }
            }
            memory.generation += 1;
        }
        if let Some(dir) = &self.dir {
            prune(dir, SIZE_LIMIT);
        }
    }
}

/// Removes the least recently used entries of `dir` until it holds at most `limit` bytes.
fn prune(dir: &Path, limit: u64) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut files: Vec<(std::time::SystemTime, u64, PathBuf)> = entries
        .filter_map(Result::ok)
        .filter(|e| e.path().extension().is_some_and(|x| x == "bin"))
        .filter_map(|e| {
            let meta = e.metadata().ok()?;
            Some((meta.modified().ok()?, meta.len(), e.path()))
        })
        .collect();
    let mut total: u64 = files.iter().map(|f| f.1).sum();
    files.sort();
    for (_, len, path) in files {
        if total <= limit {
            break;
        }
        if std::fs::remove_file(&path).is_ok() {
            total -= len;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Meter;

    fn weld(tolerance: f64) -> crate::WeldParams {
        crate::WeldParams {
            tolerance,
            ..Default::default()
        }
    }

    #[test]
    fn a_watch_session_reads_a_source_again_only_when_its_bytes_change() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("tri.obj");
        let write = |z: f32| {
            std::fs::write(&path, format!("v 0 0 0\nv 1 0 0\nv 0 1 {z}\nf 1 2 3\n")).unwrap()
        };
        write(0.0);
        let watching = Cache::disabled().in_memory();
        let first = watching
            .source_model(&path, &weld(1e-6), &ReadPolicy::default(), &Meter::hidden())
            .unwrap();
        assert!(Arc::ptr_eq(
            &first,
            &watching
                .source_model(&path, &weld(1e-6), &ReadPolicy::default(), &Meter::hidden())
                .unwrap()
        ));
        // Another weld tolerance, or new bytes: read again.
        assert!(!Arc::ptr_eq(
            &first,
            &watching
                .source_model(&path, &weld(1e-3), &ReadPolicy::default(), &Meter::hidden())
                .unwrap()
        ));
        write(0.5);
        let edited = watching
            .source_model(&path, &weld(1e-6), &ReadPolicy::default(), &Meter::hidden())
            .unwrap();
        assert!(!Arc::ptr_eq(&first, &edited));
        assert_ne!(first.hash, edited.hash);
        // A plain bake keeps nothing.
        let plain = Cache::disabled();
        assert!(!Arc::ptr_eq(
            &plain
                .source_model(&path, &weld(1e-6), &ReadPolicy::default(), &Meter::hidden())
                .unwrap(),
            &plain
                .source_model(&path, &weld(1e-6), &ReadPolicy::default(), &Meter::hidden())
                .unwrap()
        ));
    }

    #[test]
    fn an_entry_comes_back_and_a_corrupt_one_is_a_miss() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::on_disk(dir.path());
        let key = Key::new(Stage::Field, &[b"source", &json(&1u32)]);
        assert!(cache.get::<Vec<u32>>(&key, |_| true).is_none());
        cache.put(&key, &vec![1u32, 2, 3]);
        assert_eq!(cache.get::<Vec<u32>>(&key, |_| true), Some(vec![1, 2, 3]));
        assert!(
            cache.get::<Vec<u32>>(&key, |v| v.len() == 4).is_none(),
            "an entry the caller rejects is a miss"
        );
        let file = cache.file(&key).unwrap();
        let mut bytes = std::fs::read(&file).unwrap();
        *bytes.last_mut().unwrap() ^= 1; // still decodes, as [1, 2, 2]: the hash catches it
        std::fs::write(&file, &bytes).unwrap();
        assert!(cache.get::<Vec<u32>>(&key, |_| true).is_none());
        std::fs::write(&file, b"\xff\xff\xff").unwrap();
        assert!(cache.get::<Vec<u32>>(&key, |_| true).is_none());
    }

    #[test]
    fn keys_change_with_every_input_and_parameter() {
        let key = |stage, source: &[u8], param: &str| Key::new(stage, &[source, &json(&param)]);
        let base = key(Stage::Tam, b"a", "x");
        assert_eq!(base, key(Stage::Tam, b"a", "x"));
        assert_ne!(base, key(Stage::Paper, b"a", "x"));
        assert_ne!(base, key(Stage::Tam, b"b", "x"));
        assert_ne!(base, key(Stage::Tam, b"a", "y"));
        // Lengths are hashed, so moving bytes between inputs is a different key.
        assert_ne!(
            Key::new(Stage::Tam, &[b"ab", b"c"]),
            Key::new(Stage::Tam, &[b"a", b"bc"])
        );
    }

    #[test]
    fn the_memory_forgets_the_least_recently_used_entries_beyond_its_limit() {
        // Each entry: 32 bytes of hash and 9 of payload (u64::MAX, varint); room for two.
        let cache = Cache::disabled().in_memory_up_to(100);
        let key = |name: &[u8]| Key::new(Stage::Tam, &[name]);
        let (a, b, c) = (key(b"a"), key(b"b"), key(b"c"));
        let get = |k: &Key| cache.get::<u64>(k, |_| true);
        cache.put(&a, &u64::MAX);
        cache.finish_bake();
        cache.put(&b, &u64::MAX);
        cache.finish_bake();
        assert!(get(&a).is_some(), "a is used again, b is now the oldest");
        cache.finish_bake();
        cache.put(&c, &u64::MAX);
        cache.finish_bake();
        assert!(get(&a).is_some() && get(&c).is_some());
        assert_eq!(get(&b), None);
    }

    #[test]
    fn pruning_removes_the_least_recently_used_first() {
        let dir = tempfile::tempdir().unwrap();
        let old = dir.path().join("tam-old.bin");
        let new = dir.path().join("tam-new.bin");
        std::fs::write(&old, [0u8; 100]).unwrap();
        std::fs::write(&new, [0u8; 100]).unwrap();
        let past = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
        std::fs::File::options()
            .append(true)
            .open(&old)
            .unwrap()
            .set_modified(past)
            .unwrap();
        prune(dir.path(), 150);
        assert!(!old.exists() && new.exists());
    }
}
