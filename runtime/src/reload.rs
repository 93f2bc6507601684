//! Hot reload, as an opt-in for hosts (the viewer uses it): remembers which file each scene
//! model came from, and the render-parameter file if there is one, and reloads the ones whose
//! modification time changed. A reloaded model brings everything a rebake can change: geometry,
//! stroke directions, and its style (TAM, paper, tones; see [`Scene::replace`]). A file that
//! fails to load is reported and its last good version, style included, stays (in the scene, or
//! in the renderer); the camera is the host's and is never touched.

use crate::{load_model_with, ModelId, ReadPolicy, RuntimeError, Scene, SketchRenderer};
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
    pub what: Reload,
    /// `Err`: the file could not be loaded and its last good version stays.
    pub result: Result<(), RuntimeError>,
}

/// What a reloaded file was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reload {
    Model(ModelId),
    /// The render parameters; on success the renderer has them (`SketchRenderer::params`).
    Params,
}

/// The files behind a scene's models and a renderer's parameters.
#[derive(Debug, Default)]
pub struct HotReload {
    models: Vec<(WatchedFile, ModelId)>,
    /// How reloaded models read the files they name.
    policy: ReadPolicy,
    #[cfg(feature = "params-file")]
    params: Option<WatchedFile>,
}

impl HotReload {
    pub fn new() -> HotReload {
        HotReload::default()
    }

    /// Reloads models under `policy` (see [`crate::load_model_with`]) instead of the default.
    pub fn with_policy(policy: ReadPolicy) -> HotReload {
        HotReload {
            policy,
            ..HotReload::default()
        }
    }

    /// Reloads `model` from `path` whenever the file changes.
    pub fn track(&mut self, path: &Path, model: ModelId) {
        self.models.push((WatchedFile::new(path), model));
    }

    /// Sets the renderer's parameters from `path` (TOML, see [`crate::RenderParams::from_file`])
    /// whenever the file changes.
    #[cfg(feature = "params-file")]
    pub fn track_params(&mut self, path: &Path) {
        self.params = Some(WatchedFile::new(path));
    }

    /// Reloads every tracked file that changed since the last call (call it, say, a few times
    /// a second from the host's loop) and says what happened to each: the parameters first,
    /// then the models.
    pub fn poll(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        renderer: &mut SketchRenderer,
        scene: &mut Scene,
    ) -> Vec<Reloaded> {
        let mut out = Vec::new();
        #[cfg(feature = "params-file")]
        if let Some(file) = self.params.as_mut() {
            if file.changed() {
                let result = crate::RenderParams::from_file(&file.path)
                    .and_then(|params| renderer.set_params(params));
                out.push(Reloaded {
                    path: file.path.clone(),
                    what: Reload::Params,
                    result,
                });
            }
        }
        for (file, id) in &mut self.models {
            if file.changed() {
                let result = load_model_with(&file.path, &self.policy)
                    .and_then(|model| scene.replace(device, queue, renderer, *id, &model));
                out.push(Reloaded {
                    path: file.path.clone(),
                    what: Reload::Model(*id),
                    result,
                });
            }
        }
        out
    }
}
