//! Hot reload, as an opt-in for hosts (the viewer uses it): remembers which file each scene
//! model came from and reloads the ones whose modification time changed. A file that fails to
//! load is reported and its last good version stays in the scene; the camera is the host's and
//! is never touched.

use crate::{load_model, ModelId, RuntimeError, Scene, SketchRenderer};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// A file and the modification time last seen.
#[derive(Debug, Clone)]
pub struct WatchedFile {
    pub path: PathBuf,
    modified: Option<SystemTime>,
}

impl WatchedFile {
    pub fn new(path: &Path) -> WatchedFile {
        WatchedFile {
            path: path.to_owned(),
            modified: modified(path),
        }
    }

    /// True once after the file's modification time changes (not while it is missing, as it
    /// is for a moment when an editor deletes and re-creates it).
    pub fn changed(&mut self) -> bool {
        let now = modified(&self.path);
        let changed = now.is_some() && now != self.modified;
        if now.is_some() {
            self.modified = now;
        }
        changed
    }
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// What one reload did.
#[derive(Debug)]
pub struct Reloaded {
    pub path: PathBuf,
    /// `Err`: the file could not be loaded and the model's last good version stays.
    pub result: Result<(), RuntimeError>,
}

/// The files behind a scene's models.
#[derive(Debug, Default)]
pub struct HotReload {
    models: Vec<(WatchedFile, ModelId)>,
}

impl HotReload {
    pub fn new() -> HotReload {
        HotReload::default()
    }

    /// Reloads `model` from `path` whenever the file changes.
    pub fn track(&mut self, path: &Path, model: ModelId) {
        self.models.push((WatchedFile::new(path), model));
    }

    /// Reloads every tracked file that changed since the last call (call it, say, a few times
    /// a second from the host's loop) and says what happened to each.
    pub fn poll(
        &mut self,
        device: &wgpu::Device,
        renderer: &SketchRenderer,
        scene: &mut Scene,
    ) -> Vec<Reloaded> {
        let mut out = Vec::new();
        for (file, id) in &mut self.models {
            if file.changed() {
                let result = load_model(&file.path)
                    .and_then(|model| scene.replace(device, renderer, *id, &model));
                out.push(Reloaded {
                    path: file.path.clone(),
                    result,
                });
            }
        }
        out
    }
}
