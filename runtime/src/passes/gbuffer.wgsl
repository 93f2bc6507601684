// G-buffer: depth, view-space normal, object id, and for the interior pass each corner's stroke
// frame (stroke_frame.wgsl) with the fragment's barycentric coordinates.
//
// wgpu has no geometry shader, so a fragment cannot read its triangle's three corners. Instead,
// every vertex has a colour k in {0, 1, 2}, the three corners of a triangle always differing
// (vertices are copied where needed, see corners.rs), and writes its values into component k,
// scaled by its barycentric weight: interpolation then gives b_k · value_k at every fragment,
// from which value_k is recovered by dividing by b_k. A vertex writes the same in every
// triangle, so the draw is indexed and each vertex is shaded once, not once per triangle.
//
// Only two vectors are interpolated, because the software rasteriser's cost goes with their
// number (about a tenth of a Lambert frame each at 1M triangles), hardly with their components,
// and the work per pixel is left to the interior pass, which shades each pixel once where this
// pass shades every fragment of every tiny triangle.

struct Object {
    model_view: mat4x4<f32>,
    normal_view: mat4x4<f32>,
    // 1-based; 0 is the background
    id: u32,
    // edge of the cells (model units) whose vertices share one stroke pattern
    cell_size: f32,
}

@group(1) @binding(0) var<uniform> object: Object;

// scene.rs, GpuVertex
// (the normal and the direction arrive as Snorm16x4, fetched as floats)
struct Vertex {
    // w: the corner colour (0, 1 or 2)
    @location(0) position: vec4<f32>,
    @location(1) normal: vec4<f32>,
    // xyz: baked stroke direction (model space), w: its confidence weight
    @location(2) direction: vec4<f32>,
}

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    // xyz: view-space normal; w: barycentric weight b0 of the corner coloured 0
    @location(0) normal_b0: vec4<f32>,
    // xyz: corner k's corner_value in component k, times b_k; w: b1. b2 = 1 - b0 - b1.
    @location(1) corners_b1: vec4<f32>,
}

// A corner's direction code (0..4) and slot as one number that survives interpolation and
// division by b_k: the slot in steps of CODE_SPAN, the code 0.5 inside. The slot is the cell
// residue (0..124), or for stroke_space "surface" the residue (0..26) and the tangent frame's
// axis, residue * AXES + axis (0..80): the smaller the number, the more exactly b_k · value /
// b_k gives the code back.
const CODE_SPAN: f32 = 5.0;
const AXES: u32 = 3u;

fn corner_value(code: f32, slot: u32) -> f32 {
    return f32(slot) * CODE_SPAN + 0.5 + code;
}

@vertex
fn vs_main(v: Vertex) -> Varyings {
    return varyings_of(v);
}

fn varyings_of(v: Vertex) -> Varyings {
    let corner = u32(v.position.w);
    let p_view = object.model_view * vec4<f32>(v.position.xyz, 1.0);
    let d_view = object.model_view * vec4<f32>(v.direction.xyz, 0.0);
    let clip = frame.projection * p_view;
    let residue = cell_residue(cell_of(v.position.xyz, object.cell_size), residue_modulus());
    var value: f32;
    if (frame.stroke_space == 1u) {
        value = corner_value(direction_code(screen_direction(p_view, d_view)), residue);
    } else {
        let n = normalize(v.normal.xyz);
        let axis = nearest_perpendicular_axis(n);
        let code = tangent_code(v.direction.xyz, tangent_frame(n, axis));
        value = corner_value(code, residue * AXES + axis);
    }
    var bary = vec3<f32>(0.0);
    bary[corner] = 1.0;
    var out: Varyings;
    out.clip = clip;
    out.normal_b0 = vec4<f32>((object.normal_view * vec4<f32>(v.normal.xyz, 0.0)).xyz, bary.x);
    out.corners_b1 = vec4<f32>(value * bary, bary.y);
    return out;
}

struct Targets {
    // view-space normal facing the camera, as n * 0.5 + 0.5; a = 1 where there is a surface
    @location(0) normal: vec4<f32>,
    // x: low 16 bits: object id; high 16 bits: the facet's own normal, octahedral, 8 + 8 bits
    // (contours find creases with it even where the smooth shading normal hides them).
    // y: the depth-buffer value's bits, for the passes after (GLSL cannot read depth textures).
    @location(1) id: vec2<u32>,
    // The corners' stroke frames, for interior.wgsl: x: direction codes of corners 0 and
    // 1, y: barycentrics b0 and b1, z: direction code of corner 2 (unorm16 each, codes / 4)
    // and above it the three tangent-frame axes, 2 bits each, then 1 where the triangle faces
    // the camera (the normal target is turned to face it); w: the three cell residues, 8 bits
    // each.
    @location(2) strokes: vec4<u32>,
}

// The triangle's own normal at view-space position p, facing the camera.
fn facet_normal(p: vec3<f32>) -> vec3<f32> {
    var n = normalize(cross(dpdx(p), dpdy(p)));
    if (dot(n, p) > 0.0) {
        n = -n;
    }
    return n;
}

// A unit vector in 16 bits (octahedral map, 8 bits a coordinate).
fn pack_octahedral(n: vec3<f32>) -> u32 {
    var e = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    if (n.z < 0.0) {
        e = (1.0 - abs(e.yx)) * select(vec2<f32>(-1.0), vec2<f32>(1.0), e >= vec2<f32>(0.0));
    }
    let q = vec2<u32>(round(clamp(e * 0.5 + 0.5, vec2<f32>(0.0), vec2<f32>(1.0)) * 255.0));
    return q.x | (q.y << 8u);
}

// Corner k's direction code (0..1, for unorm16) and cell residue, from b_k · corner_value and
// b_k; any where b_k vanishes (it then weighs nothing).
struct Corner {
    code: f32,
    residue: u32,
    // the tangent frame's axis (0 for stroke_space "screen")
    axis: u32,
}

fn corner_at(scaled: f32, b: f32) -> Corner {
    let value = select(0.5, scaled / b, b >= 1e-5);
    let slot = floor(value / CODE_SPAN);
    let code = clamp((value - slot * CODE_SPAN - 0.5) * 0.25, 0.0, 1.0);
    if (frame.stroke_space == 1u) {
        return Corner(code, u32(clamp(slot, 0.0, 124.0)), 0u);
    }
    let s = u32(clamp(slot, 0.0, 80.0));
    return Corner(code, s / AXES, s % AXES);
}

// The G-buffer of one fragment, without its colour.
fn targets_of(in: Varyings, front: bool) -> Targets {
    var n = normalize(in.normal_b0.xyz);
    // Open meshes show their inside: light it as the side that faces the camera.
    if (!front) {
        n = -n;
    }
    var out: Targets;
    out.normal = vec4<f32>(n * 0.5 + 0.5, 1.0);
    let p = view_position_at(in.clip.xy, in.clip.z);
    out.id = vec2<u32>(
        (object.id & 0xffffu) | (pack_octahedral(facet_normal(p)) << 16u),
        bitcast<u32>(in.clip.z),
    );
    let b = vec2<f32>(in.normal_b0.w, in.corners_b1.w);
    let c0 = corner_at(in.corners_b1.x, b.x);
    let c1 = corner_at(in.corners_b1.y, b.y);
    let c2 = corner_at(in.corners_b1.z, 1.0 - b.x - b.y);
    out.strokes = vec4<u32>(
        pack2x16unorm(vec2<f32>(c0.code, c1.code)),
        pack2x16unorm(b),
        pack2x16unorm(vec2<f32>(c2.code, 0.0)) | ((c0.axis | (c1.axis << 2u) | (c2.axis << 4u) | (u32(front) << 6u)) << 16u),
        c0.residue | (c1.residue << 8u) | (c2.residue << 16u),
    );
    return out;
}

// The coloured styles (RenderParams::colour.materials): which colour the pipeline writes into
// the stroke target's spare bits. 0: none (graphite); 1: the material's base colour factor
// alone; 2: the factor times the base colour texture and the vertex colour (vs_material and
// fs_material, with the material vertex stream).
override MATERIAL: u32 = 0u;

// The primitive's material (material_upload.rs, MaterialUniform).
struct Material {
    // linear RGBA (glTF baseColorFactor)
    base_colour: vec4<f32>,
}

@group(2) @binding(0) var<uniform> material: Material;
@group(2) @binding(1) var base_colour_texture: texture_2d<f32>;
@group(2) @binding(2) var base_colour_sampler: sampler;

@fragment
fn fs_main(in: Varyings, @builtin(front_facing) front: bool) -> Targets {
    var out = targets_of(in, front);
    if (MATERIAL == 1u) {
        out.strokes = with_albedo(out.strokes, material.base_colour.rgb);
    }
    return out;
}

// A vertex with its material stream (material_upload.rs, GpuMaterialVertex).
struct MaterialVertex {
    @location(0) position: vec4<f32>,
    @location(1) normal: vec4<f32>,
    @location(2) direction: vec4<f32>,
    // the base colour texture's coordinates, KHR_texture_transform applied
    @location(3) uv: vec2<f32>,
    // COLOR_0, linear (white where the primitive has none)
    @location(4) colour: vec4<f32>,
}

struct MaterialVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal_b0: vec4<f32>,
    @location(1) corners_b1: vec4<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) colour: vec4<f32>,
}

@vertex
fn vs_material(v: MaterialVertex) -> MaterialVaryings {
    let plain = varyings_of(Vertex(v.position, v.normal, v.direction));
    return MaterialVaryings(plain.clip, plain.normal_b0, plain.corners_b1, v.uv, v.colour);
}

@fragment
fn fs_material(in: MaterialVaryings, @builtin(front_facing) front: bool) -> Targets {
    let texel = textureSample(base_colour_texture, base_colour_sampler, in.uv);
    var out = targets_of(Varyings(in.clip, in.normal_b0, in.corners_b1), front);
    out.strokes = with_albedo(out.strokes, material.base_colour.rgb * texel.rgb * in.colour.rgb);
    return out;
}
