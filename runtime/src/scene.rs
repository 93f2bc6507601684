//! Models on the GPU: each primitive's corner-coloured vertex copies (see `mesh_upload`) in a
//! vertex buffer and its triangles over them in an index buffer, one draw per (node instance,
//! primitive), a storage buffer of what the interior pass needs of each draw, and the style
//! (TAM and paper textures, see `style_upload`) the passes sample.
//!
//! A scene holds several models, each with its own transform on top of its glTF node hierarchy.
//! It draws them all with one style: the first model's, until [`Scene::set_style`] or a
//! [`Scene::replace`] brings another. A replaced model (a hot reload) always brings its own, so
//! a rebake with a new `[tam]` or `[paper]` is on screen with its geometry, never stale; models
//! baked with other styles in one scene are drawn with the most recent one.

use crate::asset::ModelData;
use crate::gpu_checks::validated;
use crate::passes::interior::ObjectCells;
use crate::passes::lines::{GpuSegment, LineObject};
use crate::passes::{Layouts, ObjectUniform};
use crate::style_upload::{fingerprint, Style};
use crate::{RuntimeError, SketchRenderer};
use glam::{Mat4, Vec3};
use sketch_formats::BakedTextures;

/// Names a model in its scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ModelId(usize);

/// One draw: a primitive placed by one node instance.
pub struct Draw {
    /// Node world transform (mesh space → model space).
    pub(crate) node_world: Mat4,
    pub(crate) object: wgpu::Buffer,
    pub(crate) bind_group: wgpu::BindGroup,
    /// Triangles over the primitive's coloured vertex copies (see `mesh_upload`).
    pub(crate) indices: wgpu::Buffer,
    /// The coloured vertex copies (`GpuVertex`), shared by the primitive's instances.
    pub(crate) vertices: wgpu::Buffer,
    /// The primitive's material (group 2 of the G-buffer) and, where its colour varies over the
    /// surface, its per-vertex stream (material_upload.rs).
    pub(crate) material: wgpu::BindGroup,
    pub(crate) material_vertices: Option<wgpu::Buffer>,
    pub(crate) index_count: u32,
    /// Diagonal of the primitive's bounds (mesh space): the unit of the stroke-pattern cells.
    pub(crate) size: f32,
    /// Its longest triangle edge (mesh space): cells are at least as long (renderer.rs, prepare).
    pub(crate) longest_edge: f32,
    /// The primitive's bounds (mesh space), for culling.
    pub(crate) mesh_bounds: (Vec3, Vec3),
}

/// One node instance's feature lines: the segments of its mesh, every role in one buffer.
pub struct LineDraw {
    /// Node world transform (mesh space → model space).
    pub(crate) node_world: Mat4,
    /// `LineObject` (passes/lines.rs), written by `prepare`.
    pub(crate) object: wgpu::Buffer,
    pub(crate) bind_group: wgpu::BindGroup,
    /// `GpuSegment`s, one instance each.
    pub(crate) segments: wgpu::Buffer,
    pub(crate) segment_count: u32,
    /// The lines' bounds (mesh space), for culling; the dash length is measured at their middle.
    pub(crate) mesh_bounds: (Vec3, Vec3),
}

struct SceneModel {
    transform: Mat4,
    draws: Vec<Draw>,
    lines: Vec<LineDraw>,
    /// Bounds in model space (after the node transforms).
    bounds: (Vec3, Vec3),
}

#[derive(Default)]
pub struct Scene {
    models: Vec<Option<SceneModel>>,
    style: Option<Style>,
    objects: Option<Objects>,
}

/// Room for the interior pass's `ObjectCells` of every draw, written by `prepare`.
pub(crate) struct Objects {
    pub(crate) buffer: wgpu::Buffer,
    pub(crate) bind_group: wgpu::BindGroup,
    capacity: usize,
}

impl Scene {
    pub fn new() -> Scene {
        Scene::default()
    }

    /// Uploads `model` placed by `transform`; the first model also sets the style.
    pub fn add(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        renderer: &SketchRenderer,
        model: &ModelData,
        transform: Mat4,
    ) -> Result<ModelId, RuntimeError> {
        let uploaded = self.upload(device, queue, renderer.layouts(), model, transform)?;
        if self.style.is_none() {
            self.set_style(device, queue, renderer, &model.textures)?;
        }
        self.make_room_for_objects(device, renderer.layouts(), uploaded.draws.len())?;
        self.models.push(Some(uploaded));
        Ok(ModelId(self.models.len() - 1))
    }

    /// Replaces a model's data (a reloaded file), keeping its transform, and makes its style
    /// (TAM, paper, tones) the scene's. On an error nothing changes.
    pub fn replace(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        renderer: &SketchRenderer,
        id: ModelId,
        model: &ModelData,
    ) -> Result<(), RuntimeError> {
        let transform = self.model(id)?.transform;
        let uploaded = self.upload(device, queue, renderer.layouts(), model, transform)?;
        self.set_style(device, queue, renderer, &model.textures)?;
        let more = uploaded
            .draws
            .len()
            .saturating_sub(self.model(id)?.draws.len());
        self.make_room_for_objects(device, renderer.layouts(), more)?;
        self.models[id.0] = Some(uploaded);
        Ok(())
    }

    pub fn set_transform(&mut self, id: ModelId, transform: Mat4) -> Result<(), RuntimeError> {
        self.models
            .get_mut(id.0)
            .and_then(Option::as_mut)
            .ok_or_else(|| RuntimeError::Scene(format!("no model {}", id.0)))?
            .transform = transform;
        Ok(())
    }

    pub fn remove(&mut self, id: ModelId) {
        if let Some(slot) = self.models.get_mut(id.0) {
            *slot = None;
        }
    }

    /// A new objects buffer when the draws, with `more` that the caller is adding, outgrow the
    /// current one (at least 16 entries). Called before the scene changes, so that a refusal
    /// leaves it as it was.
    fn make_room_for_objects(
        &mut self,
        device: &wgpu::Device,
        layouts: &Layouts,
        more: usize,
    ) -> Result<(), RuntimeError> {
        let draws = self.draws().count() + more;
        if self.objects.as_ref().is_some_and(|o| o.capacity >= draws) {
            return Ok(());
        }
        let capacity = draws.next_power_of_two().max(16);
        let bytes = capacity * std::mem::size_of::<ObjectCells>();
        let limit = device.limits().max_storage_buffer_binding_size as usize;
        if bytes > limit {
            return Err(RuntimeError::Unsupported(format!(
                "room for {draws} draws in one scene ({bytes} bytes of per-draw data; the device binds at most {limit})"
            )));
        }
        let (buffer, bind_group) = validated(device, "the scene's per-draw data", || {
            crate::passes::buffer_group(
                device,
                "sketch objects",
                &layouts.objects,
                wgpu::BufferUsages::STORAGE,
                bytes,
            )
        })?;
        self.objects = Some(Objects {
            buffer,
            bind_group,
            capacity,
        });
        Ok(())
    }

    pub(crate) fn objects(&self) -> Option<&Objects> {
        self.objects.as_ref()
    }

    /// Each model's bounds (model space) with its transform to world space.
    pub(crate) fn model_boxes(&self) -> impl Iterator<Item = ((Vec3, Vec3), Mat4)> + '_ {
        self.models
            .iter()
            .flatten()
            .map(|m| (m.bounds, m.transform))
    }

    /// World-space bounds of everything in the scene.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut out: Option<(Vec3, Vec3)> = None;
        for ((lo, hi), transform) in self.model_boxes() {
            for corner in crate::cover::box_corners(lo, hi) {
                let p = transform.transform_point3(corner);
                out = Some(out.map_or((p, p), |(a, b)| (a.min(p), b.max(p))));
            }
        }
        out
    }

    /// Uses `textures` (a model's TAM and paper) for the whole scene; the textures it already
    /// uses are not uploaded again (a batch of models sharing one TAM reloads it once).
    pub fn set_style(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        renderer: &SketchRenderer,
        textures: &BakedTextures,
    ) -> Result<(), RuntimeError> {
        let fingerprint = fingerprint(textures);
        if self
            .style
            .as_ref()
            .is_some_and(|s| s.fingerprint == fingerprint)
        {
            return Ok(());
        }
        self.style = Some(Style::upload(
            device,
            queue,
            renderer,
            textures,
            fingerprint,
        )?);
        Ok(())
    }

    pub(crate) fn style(&self) -> Option<&Style> {
        self.style.as_ref()
    }

    /// Every draw with its full transform (model transform × node world).
    pub(crate) fn draws_with_transforms(&self) -> impl Iterator<Item = (&Draw, Mat4)> {
        self.models
            .iter()
            .flatten()
            .flat_map(|m| m.draws.iter().map(move |d| (d, m.transform * d.node_world)))
    }

    pub(crate) fn line_draws_with_transforms(&self) -> impl Iterator<Item = (&LineDraw, Mat4)> {
        self.models
            .iter()
            .flatten()
            .flat_map(|m| m.lines.iter().map(move |d| (d, m.transform * d.node_world)))
    }

    pub(crate) fn draws(&self) -> impl Iterator<Item = &Draw> {
        self.models.iter().flatten().flat_map(|m| m.draws.iter())
    }

    fn model(&self, id: ModelId) -> Result<&SceneModel, RuntimeError> {
        self.models
            .get(id.0)
            .and_then(Option::as_ref)
            .ok_or_else(|| RuntimeError::Scene(format!("no model {}", id.0)))
    }

    /// `model`'s draws on the GPU, checked against the device's buffer limits first and
    /// created inside error scopes.
    fn upload(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layouts: &Layouts,
        model: &ModelData,
        transform: Mat4,
    ) -> Result<SceneModel, RuntimeError> {
        let max = device.limits().max_buffer_size;
        for primitive in &model.primitives {
            // The G-buffer's vertex copies: at most one per index.
            let bytes = primitive.indices.len() as u64
                * std::mem::size_of::<crate::mesh_upload::GpuVertex>() as u64;
            if bytes > max {
                return Err(RuntimeError::Unsupported(format!(
                    "buffers of {bytes} bytes (mesh {} primitive {}'s vertices; the device's buffers hold at most {max})",
                    primitive.mesh, primitive.primitive
                )));
            }
        }
        for lines in &model.lines {
            let segments: usize = lines.sets.iter().map(|s| s.segments.len()).sum();
            let bytes = segments as u64 * std::mem::size_of::<GpuSegment>() as u64;
            if bytes > max {
                return Err(RuntimeError::Unsupported(format!(
                    "buffers of {bytes} bytes (mesh {}'s feature lines; the device's buffers hold at most {max})",
                    lines.mesh
                )));
            }
        }
        validated(device, "uploading a model", || {
            self.create_draws(device, queue, layouts, model, transform)
        })?
    }

    fn create_draws(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layouts: &Layouts,
        model: &ModelData,
        transform: Mat4,
    ) -> Result<SceneModel, RuntimeError> {
        let mut draws = Vec::new();
        let mut bounds: Option<(Vec3, Vec3)> = None;
        let mut textures = crate::material_upload::MaterialTextures::default();
        for primitive in &model.primitives {
            let n = primitive.positions.len();
            if primitive.normals.len() != n
                || primitive.directions.len() != n
                || primitive.weights.len() != n
            {
                return Err(RuntimeError::Scene(format!(
                    "mesh {} primitive {}: vertex streams of different lengths",
                    primitive.mesh, primitive.primitive
                )));
            }
            if primitive.indices.is_empty() {
                continue;
            }
            let worlds: Vec<Mat4> = model
                .instances
                .iter()
                .filter(|i| i.mesh == primitive.mesh)
                .map(|i| i.world)
                .collect();
            let buffers = crate::mesh_upload::upload_primitive(device, queue, primitive, &worlds)?;
            let material = textures.group(device, queue, &layouts.material, &primitive.material);
            if let Some((lo, hi)) = buffers.bounds {
                bounds = Some(bounds.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
            }
            for &node_world in &worlds {
                let (object, bind_group) = crate::passes::buffer_group(
                    device,
                    "sketch object",
                    &layouts.object,
                    wgpu::BufferUsages::UNIFORM,
                    std::mem::size_of::<ObjectUniform>(),
                );
                draws.push(Draw {
                    node_world,
                    object,
                    bind_group,
                    indices: buffers.indices.clone(),
                    vertices: buffers.vertices.clone(),
                    material: material.clone(),
                    material_vertices: buffers.material_vertices.clone(),
                    index_count: buffers.index_count,
                    size: buffers.size,
                    longest_edge: buffers.longest_edge,
                    mesh_bounds: buffers.mesh_bounds,
                });
            }
        }
        let lines = line_draws(device, layouts, model)?;
        Ok(SceneModel {
            transform,
            draws,
            lines,
            bounds: bounds.unwrap_or((Vec3::ZERO, Vec3::ZERO)),
        })
    }
}

/// A hash of everything in `textures` the style is made of: one pass over the bytes, once a
/// reload, where an upload would also convert them and copy them to the GPU.
/// The feature lines of every instance of every mesh that has them, checked first (a host may
/// build or edit `ModelData`).
fn line_draws(
    device: &wgpu::Device,
    layouts: &Layouts,
    model: &ModelData,
) -> Result<Vec<LineDraw>, RuntimeError> {
    let mut out = Vec::new();
    for lines in &model.lines {
        let invalid = |e: sketch_formats::DataError| {
            RuntimeError::Scene(format!("mesh {} feature lines: {e}", lines.mesh))
        };
        let mut segments = Vec::new();
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for set in &lines.sets {
            set.check().map_err(invalid)?;
            segments.extend(GpuSegment::of_set(set));
            for p in &set.positions {
                (lo, hi) = (lo.min(Vec3::from(*p)), hi.max(Vec3::from(*p)));
            }
        }
        if segments.is_empty() {
            continue;
        }
        let buffer = crate::passes::buffer_init(
            device,
            "sketch line segments",
            wgpu::BufferUsages::VERTEX,
            bytemuck::cast_slice(&segments),
        );
        for instance in model.instances.iter().filter(|i| i.mesh == lines.mesh) {
            let (object, bind_group) = crate::passes::buffer_group(
                device,
                "sketch line object",
                &layouts.object,
                wgpu::BufferUsages::UNIFORM,
                std::mem::size_of::<LineObject>(),
            );
            out.push(LineDraw {
                node_world: instance.world,
                object,
                bind_group,
                segments: buffer.clone(),
                segment_count: segments.len() as u32,
                mesh_bounds: (lo, hi),
            });
        }
    }
    Ok(out)
}

/// Transforms that place models side by side along +X, each starting where the previous one
/// ended, with a gap of a tenth of its size (how the viewer and `sketch-render` lay out several
/// files).
pub fn side_by_side(models: &[ModelData]) -> Vec<Mat4> {
    let mut offset = 0.0f32;
    models
        .iter()
        .map(|model| {
            let (lo, hi) = model.bounds().unwrap_or_default();
            let shift = offset - lo.x;
            offset = shift + hi.x + 0.1 * (hi - lo).length();
            Mat4::from_translation(Vec3::new(shift, 0.0, 0.0))
        })
        .collect()
}
