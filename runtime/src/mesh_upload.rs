//! A primitive's vertex and index buffers: its corner-coloured vertex copies (see
//! `sketch_formats::corners`) and its triangles over them, with the sizes the interior pass
//! measures its stroke cells by.
//!
//! At 1M vertices this is most of `Scene::add`, so it writes straight into the queue's staging
//! memory in pieces that stay in the cache, and fills the two buffers on two cores.

use crate::asset::PrimitiveData;
use crate::RuntimeError;
use glam::Vec3;
use sketch_formats::corners::colour_corners;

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
    pub indices: wgpu::Buffer,
    pub index_count: u32,
    /// Diagonal of the primitive's bounds (mesh space): the unit of the stroke-pattern cells.
    pub size: f32,
    /// Its longest triangle edge (mesh space): cells are at least as long (renderer.rs).
    pub longest_edge: f32,
}

/// Below this many indices, a second thread costs more than it saves.
const PARALLEL_FROM_INDICES: usize = 300_000;

/// Uploads `primitive`, whose streams and indices the caller has checked. The bake's corner
/// colouring is checked against the triangles first (a host may build `ModelData` itself); an
/// asset baked without one is coloured here.
pub(crate) fn upload_primitive(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    primitive: &PrimitiveData,
) -> Result<PrimitiveBuffers, RuntimeError> {
    let n = primitive.positions.len();
    let coloured;
    let corners = match &primitive.corners {
        Some(corners) => {
            corners.check(&primitive.indices, n).map_err(|e| {
                RuntimeError::Scene(format!(
                    "mesh {} primitive {}: {e}",
                    primitive.mesh, primitive.primitive
                ))
            })?;
            corners
        }
        None => {
            coloured = colour_corners(&primitive.indices, n);
            &coloured
        }
    };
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
    let (indices, mut index_staging) = staged_buffer(
        device,
        queue,
        "sketch indices",
        wgpu::BufferUsages::INDEX,
        index_count * 4,
    );
    let mut fill_vertices = || {
        if let Some(staging) = vertex_staging.as_mut() {
            let vertex = |(v, colour)| gpu_vertex(primitive, v, colour);
            write_in_pieces(staging.slice(..), corners.copies().map(vertex));
        }
        bounds_diagonal(&primitive.positions)
    };
    let mut fill_indices = || {
        if let Some(staging) = index_staging.as_mut() {
            let numbers = corners.copy_numbers();
            let triangles = primitive
                .indices
                .chunks_exact(3)
                .zip(&corners.triangle_colours);
            let over_copies = triangles.map(|(t, &p)| numbers.triangle([t[0], t[1], t[2]], p));
            write_in_pieces(staging.slice(..), over_copies);
        }
        longest_edge(&primitive.positions, &primitive.indices)
    };
    let on_two_cores = (primitive.indices.len() >= PARALLEL_FROM_INDICES)
        .then(|| {
            std::thread::scope(|scope| {
                // A thread that cannot start is no error: this one then does both, below.
                let indices = std::thread::Builder::new()
                    .spawn_scoped(scope, &mut fill_indices)
                    .ok()?;
                let size = fill_vertices();
                Some((size, indices.join().unwrap_or(0.0)))
            })
        })
        .flatten();
    let (size, longest_edge) = match on_two_cores {
        Some(measured) => measured,
        None => (fill_vertices(), fill_indices()),
    };
    // Dropping the staging views queues the writes.
    drop((vertex_staging, index_staging));
    Ok(PrimitiveBuffers {
        vertices,
        indices,
        index_count: index_count as u32,
        size,
        longest_edge,
    })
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

fn bounds_diagonal(positions: &[[f32; 3]]) -> f32 {
    let (lo, hi) = positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(a, b), p| (a.min(Vec3::from(*p)), b.max(Vec3::from(*p))),
    );
    (hi - lo).length()
}

fn longest_edge(positions: &[[f32; 3]], indices: &[u32]) -> f32 {
    indices
        .chunks_exact(3)
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| Vec3::from(positions[a as usize]).distance(Vec3::from(positions[b as usize])))
        .fold(0.0, f32::max)
}
