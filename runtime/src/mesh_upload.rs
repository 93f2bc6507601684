//! A primitive's vertex and index buffers: its corner-coloured vertex copies (see
//! `sketch_formats::corners`) and its triangles over them, with the sizes the interior pass
//! measures its stroke cells by.
//!
//! At 1M vertices this is most of `Scene::add`, so it writes straight into the queue's staging
//! memory in pieces that stay in the cache, and fills the two buffers on two cores.

use crate::asset::PrimitiveData;
use crate::material_upload::{material_vertex, GpuMaterialVertex};
use crate::RuntimeError;
use glam::{Mat4, Vec3};
use sketch_formats::corners::colour_corners;
use sketch_formats::DataError;

/// The vertex record of gbuffer.wgsl. Unit vectors (and the weight, in [0, 1]) as 16-bit
/// signed normalised integers (a step of 3e-5), which the vertex fetch turns back into floats:
/// 32 bytes a vertex rather than 48, for a third less to build and upload at load.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct GpuVertex {
    position: [f32; 4],
    normal: [i16; 4],
    direction: [i16; 4],
}

/// A primitive on the GPU, shared by the draws of its node instances.
pub(crate) struct PrimitiveBuffers {
    pub vertices: wgpu::Buffer,
    /// The material stream (`GpuMaterialVertex`) of a primitive whose colour varies (a
    /// texture, vertex colours), one per vertex copy.
    pub material_vertices: Option<wgpu::Buffer>,
    pub indices: wgpu::Buffer,
    pub index_count: u32,
    /// Diagonal of the primitive's bounds (mesh space): the unit of the stroke-pattern cells.
    pub size: f32,
    /// Its longest triangle edge (mesh space): cells are at least as long (renderer.rs).
    pub longest_edge: f32,
    /// Its bounds in scene space, over the instances it was uploaded for (`None` for none).
    pub bounds: Option<(Vec3, Vec3)>,
    /// Its bounds in mesh space, for culling each instance.
    pub mesh_bounds: (Vec3, Vec3),
}

/// Below this many indices, a second thread costs more than it saves.
const PARALLEL_FROM_INDICES: usize = 300_000;

/// Uploads `primitive`, whose streams the caller has checked to have one entry per vertex,
/// and measures its bounds in scene space under each of `instances` (node world transforms).
/// Its triangles and the bake's corner colouring are checked here, on the core that writes
/// the index buffer while the other writes the vertices; an asset baked without a colouring
/// is coloured first.
pub(crate) fn upload_primitive(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    primitive: &PrimitiveData,
    instances: &[Mat4],
) -> Result<PrimitiveBuffers, RuntimeError> {
    let n = primitive.positions.len();
    let invalid = |e: DataError| {
        RuntimeError::Scene(format!(
            "mesh {} primitive {}: {e}",
            primitive.mesh, primitive.primitive
        ))
    };
    let coloured;
    let corners = match &primitive.corners {
        Some(corners) => corners,
        None => {
            check_index_range(&primitive.indices, n).map_err(invalid)?;
            coloured = colour_corners(&primitive.indices, n);
            &coloured
        }
    };
    // What the vertex copies need before the rest of the check (below) has run.
    corners
        .check_sizes(primitive.indices.len() / 3, n)
        .map_err(invalid)?;
    let material = &primitive.material;
    for (what, len) in [
        ("texture coordinates", material.tex_coords.len()),
        ("vertex colours", material.colours.len()),
    ] {
        if len != 0 && len != n {
            return Err(invalid(DataError::new(format!(
                "{len} {what} for {n} vertices"
            ))));
        }
    }
    if let Some(texture) = &material.texture {
        let image = &texture.image;
        let texels = image.width as u64 * image.height as u64 * 4;
        if texels == 0 || texels != image.texels.len() as u64 {
            return Err(invalid(DataError::new(format!(
                "a {}x{} texture image of {} bytes",
                image.width,
                image.height,
                image.texels.len()
            ))));
        }
    }
    // Whole triangles only: a host's `ModelData` may end in a partial one.
    let index_count = primitive.indices.len() / 3 * 3;
    let vertex_size = std::mem::size_of::<GpuVertex>();
    let (vertices, mut vertex_staging) = staged_buffer(
        device,
        queue,
        "sketch vertices",
        wgpu::BufferUsages::VERTEX,
        corners.copy_count() * vertex_size,
    );
    let (material_vertices, mut material_staging) = match material.varies() {
        true => {
            let (buffer, staging) = staged_buffer(
                device,
                queue,
                "sketch material vertices",
                wgpu::BufferUsages::VERTEX,
                corners.copy_count() * std::mem::size_of::<GpuMaterialVertex>(),
            );
            (Some(buffer), staging)
        }
        false => (None, None),
    };
    let (indices, mut index_staging) = staged_buffer(
        device,
        queue,
        "sketch indices",
        wgpu::BufferUsages::INDEX,
        index_count * 4,
    );
    // The two halves of the work are about even at 1M vertices on two cores: the triangles
    // are checked as they are written (one pass over them), and each side measures the
    // longest edge of half of them.
    let (first_half, second_half) = primitive.indices[..index_count].split_at(index_count / 6 * 3);
    let fill_indices = || {
        corners.check_vertex_colours()?;
        let numbers = corners.copy_numbers();
        let mut refused = None;
        let triangles = primitive.indices[..index_count]
            .chunks_exact(3)
            .zip(&corners.triangle_colours)
            .enumerate();
        let over_copies = triangles.map_while(|(t, (triangle, &p))| {
            let triangle = [triangle[0], triangle[1], triangle[2]];
            match corners.check_triangle(t, triangle, p) {
                Ok(()) => Some(numbers.triangle(triangle, p)),
                Err(e) => {
                    refused = Some(e);
                    None
                }
            }
        });
        match index_staging.as_mut() {
            Some(staging) => write_in_pieces(staging.slice(..), over_copies),
            // Nothing to write to (a lost device), but the check still stands.
            None => over_copies.for_each(drop),
        }
        match refused {
            Some(e) => Err(e),
            None => Ok(longest_edge(&primitive.positions, second_half)),
        }
    };
    let fill_vertices = || {
        if let Some(staging) = vertex_staging.as_mut() {
            let vertex = |(v, colour)| gpu_vertex(primitive, v, colour);
            write_in_pieces(staging.slice(..), corners.copies().map(vertex));
        }
        if let Some(staging) = material_staging.as_mut() {
            let vertex = |(v, _)| material_vertex(material, v as usize);
            write_in_pieces(staging.slice(..), corners.copies().map(vertex));
        }
        let (lo, hi) = bounds(primitive.positions.iter().map(|p| Vec3::from(*p)));
        let in_scene = instances.iter().map(|world| {
            bounds(
                primitive
                    .positions
                    .iter()
                    .map(|p| world.transform_point3(Vec3::from(*p))),
            )
        });
        let in_scene = in_scene.reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)));
        let first_edge = longest_edge(&primitive.positions, first_half);
        ((lo, hi), in_scene, first_edge)
    };
    let (checked, (mesh_bounds, scene_bounds, first_edge)) = sketch_formats::parallel::join(
        index_count >= PARALLEL_FROM_INDICES,
        fill_indices,
        fill_vertices,
    );
    let longest_edge = checked.map_err(invalid)?.max(first_edge);
    // Dropping the staging views queues the writes.
    drop((vertex_staging, material_staging, index_staging));
    Ok(PrimitiveBuffers {
        vertices,
        material_vertices,
        indices,
        index_count: index_count as u32,
        size: (mesh_bounds.1 - mesh_bounds.0).length(),
        longest_edge,
        bounds: scene_bounds,
        mesh_bounds,
    })
}

fn check_index_range(indices: &[u32], vertex_count: usize) -> Result<(), DataError> {
    match indices.iter().find(|&&i| i as usize >= vertex_count) {
        Some(i) => Err(DataError::new(format!(
            "index {i} lies past its {vertex_count} vertices"
        ))),
        None => Ok(()),
    }
}

fn gpu_vertex(primitive: &PrimitiveData, vertex: u32, colour: u8) -> GpuVertex {
    let i = vertex as usize;
    let [px, py, pz] = primitive.positions[i];
    let [nx, ny, nz] = primitive.normals[i];
    let [dx, dy, dz] = primitive.directions[i];
    GpuVertex {
        // w: the copy's corner colour, its varying slot in the G-buffer.
        position: [px, py, pz, colour as f32],
        normal: [nx, ny, nz, 0.0].map(snorm16),
        direction: [dx, dy, dz, primitive.weights[i]].map(snorm16),
    }
}

/// `value` in [-1, 1] as a `Snorm16` vertex component, rounded half away from zero (`as`
/// truncates; `f32::round` is a library call on baseline x86-64, 5 % of `Scene::add`).
fn snorm16(value: f32) -> i16 {
    let scaled = value.clamp(-1.0, 1.0) * 32767.0;
    (scaled + 0.5f32.copysign(scaled)) as i16
}

/// A buffer of `usage` and `len` bytes (rounded up to whole words) with the queue's staging
/// memory for its contents, which the caller writes in full before dropping the view. A buffer
/// mapped at creation is first filled with zeros by wgpu, a fifth of `Scene::add` at 1M
/// vertices on the software driver; staging memory is handed out as it is. The view is `None`
/// when the write is invalid (a lost device: an error the caller's error scope reports).
fn staged_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    usage: wgpu::BufferUsages,
    len: usize,
) -> (wgpu::Buffer, Option<wgpu::QueueWriteBufferView>) {
    let size = (len as u64)
        .next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT)
        .max(wgpu::COPY_BUFFER_ALIGNMENT);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let staging = wgpu::BufferSize::new(size).and_then(|s| queue.write_buffer_with(&buffer, 0, s));
    (buffer, staging)
}

/// Writes `items` in order into `out` through a small buffer that stays in the cache; bytes
/// past the last item are zeroed (staging memory comes uninitialised).
fn write_in_pieces<T: bytemuck::Pod>(
    mut out: wgpu::WriteOnly<'_, [u8]>,
    items: impl Iterator<Item = T>,
) {
    const PIECE: usize = 4096;
    let mut items = items.peekable();
    let mut piece = Vec::with_capacity(PIECE);
    let mut at = 0;
    while items.peek().is_some() && at < out.len() {
        piece.clear();
        piece.extend(items.by_ref().take(PIECE));
        let bytes: &[u8] = bytemuck::cast_slice(&piece);
        let end = (at + bytes.len()).min(out.len());
        out.slice(at..end).copy_from_slice(&bytes[..end - at]);
        at = end;
    }
    out.slice(at..).fill(0);
}

/// The box around `points` (an empty box, from `f32::MAX` to `f32::MIN`, around none).
fn bounds(points: impl Iterator<Item = Vec3>) -> (Vec3, Vec3) {
    points.fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(a, b), p| (a.min(p), b.max(p)),
    )
}

fn longest_edge(positions: &[[f32; 3]], indices: &[u32]) -> f32 {
    indices
        .chunks_exact(3)
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| Vec3::from(positions[a as usize]).distance(Vec3::from(positions[b as usize])))
        .fold(0.0, f32::max)
}
