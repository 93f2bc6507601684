// Feature lines (formats/SPEC.md 3.4): each segment is a quad of its role's width facing the
// screen, capped past its ends, drawn into the contour image (blend max) so that the composite
// draws it in graphite with the contours. A line behind the surface the G-buffer holds is
// hidden: dashed along its arc length at its role's hidden width, or not drawn.

struct RoleStyle {
    // pixels; 0 for a role that is not drawn
    half_width: f32,
    darkness: f32,
    // pixels; 0 where hidden lines are not drawn
    hidden_half_width: f32,
    // the dash's share of one dash period
    dash_duty: f32,
}

// `LineRoles` in passes/uniforms.rs, in LineRole's order: crease, boundary, part.
struct LineRoles {
    roles: array<RoleStyle, 3>,
    // pixels of one dash and one gap
    dash_period: f32,
    // pixels over which the pencil lands (and lifts, over twice as many)
    taper: f32,
    // 0..1: how much of the graphite's streaks show
    grain: f32,
}

// `LineObject` in passes/uniforms.rs: one node instance's lines.
struct LineObject {
    model_view: mat4x4<f32>,
    // at the instance's distance
    mesh_units_per_pixel: f32,
}

@group(1) @binding(0) var ids_map: texture_2d<u32>;
@group(1) @binding(1) var<uniform> line_roles: LineRoles;
@group(2) @binding(0) var<uniform> line_object: LineObject;

// A line passes behind the surface where it lies farther than the surface's depth by more than
// this share of it, plus SLOPE_SLACK of the depth that a pixel spans per pixel of its width: the
// faces beside a crease, seen at a slant, recede from it that fast.
const DEPTH_SLACK: f32 = 0.003;
const SLOPE_SLACK: f32 = 6.0;

struct Segment {
    // mesh space, and the arc length at each end (mesh units)
    @location(0) a: vec4<f32>,
    @location(1) b: vec4<f32>,
    // the arc length at the chain's far end
    @location(2) chain_end: f32,
    // the role, and CLOSED
    @location(3) role: u32,
}

// In Segment.role: the segment's chain is a closed loop, drawn at full pressure.
const CLOSED: u32 = 256u;

struct LineVertex {
    @builtin(position) position: vec4<f32>,
    // pixels from the centre line
    @location(0) across: f32,
    // mesh units along its chain
    @location(1) arc: f32,
    // view depth
    @location(2) depth: f32,
    // mesh units from here to the chain's end
    @location(3) to_end: f32,
    // RenderParams::width_by_distance's factor at this depth
    @location(4) width: f32,
    @location(5) @interpolate(flat) role: u32,
}

// The six corners of the quad (two triangles) as bits: which end (0 at a, 1 at b) and which side.
const END_BITS: u32 = 22u; // 0b010110: corners 1, 2, 4
const SIDE_BITS: u32 = 52u; // 0b110100: corners 2, 4, 5

@vertex
fn vs_line(@builtin(vertex_index) corner: u32, segment: Segment) -> LineVertex {
    var out: LineVertex;
    let style = line_roles.roles[min(segment.role & 255u, 2u)];
    out.role = segment.role;
    let drawn = max(style.half_width, style.hidden_half_width);
    var a = line_object.model_view * vec4<f32>(segment.a.xyz, 1.0);
    var b = line_object.model_view * vec4<f32>(segment.b.xyz, 1.0);
    var arc_a = segment.a.w;
    var arc_b = segment.b.w;
    // Clipped to the near plane, so that both ends project.
    let near = frame.near;
    if (drawn <= 0.0 || (-a.z < near && -b.z < near)) {
        out.position = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        return out;
    }
    if (-a.z < near) {
        let t = (near + a.z) / (a.z - b.z);
        a = mix(a, b, t);
        arc_a = mix(arc_a, arc_b, t);
    } else if (-b.z < near) {
        let t = (near + b.z) / (b.z - a.z);
        b = mix(b, a, t);
        arc_b = mix(arc_b, arc_a, t);
    }
    let clip_a = frame.projection * a;
    let clip_b = frame.projection * b;
    let half_viewport = 0.5 * frame.viewport_size;
    let along_px = clip_b.xy / clip_b.w * half_viewport - clip_a.xy / clip_a.w * half_viewport;
    let length_px = length(along_px);
    let along = select(vec2<f32>(1.0, 0.0), along_px / length_px, length_px > 1e-6);
    let normal = vec2<f32>(-along.y, along.x);
    let end = f32((END_BITS >> corner) & 1u);
    let side = select(-1.0, 1.0, ((SIDE_BITS >> corner) & 1u) == 1u);
    // A pixel more than the width, for the antialiased edge.
    let depth = -select(a, b, end > 0.5).z;
    out.width = width_at(depth);
    let reach = drawn * out.width + 1.0;
    let clip = select(clip_a, clip_b, end > 0.5);
    let offset = (normal * side + along * (2.0 * end - 1.0)) * reach;
    out.position = vec4<f32>(clip.xy + offset / half_viewport * clip.w, clip.z, clip.w);
    out.across = side * reach;
    // The caps reach past the ends: their arc length runs on at the segment's rate.
    let arc_per_px = (arc_b - arc_a) / max(length_px, 1e-6);
    out.arc = mix(arc_a, arc_b, end) + (2.0 * end - 1.0) * reach * arc_per_px;
    out.to_end = segment.chain_end - out.arc;
    out.depth = depth;
    return out;
}

@fragment
fn fs_line(line: LineVertex) -> @location(0) vec4<f32> {
    let style = line_roles.roles[min(line.role & 255u, 2u)];
    let surface = linear_depth(bitcast<f32>(textureLoad(ids_map, vec2<i32>(line.position.xy), 0).g));
    let slack = surface * DEPTH_SLACK + SLOPE_SLACK * (style.half_width + 1.0) * pixel_span(surface);
    var half = style.half_width * line.width;
    let from_start = line.arc / line_object.mesh_units_per_pixel;
    if (line.depth > surface + slack) {
        let in_dash = fract(from_start / line_roles.dash_period) < style.dash_duty;
        half = select(0.0, style.hidden_half_width * line.width, in_dash);
    }
    let coverage = select(0.0, clamp(half + 0.5 - abs(line.across), 0.0, 1.0), half > 0.0);
    let graphite = style.darkness * pressure(line, from_start) * streaks(from_start, line.across, half);
    return vec4<f32>(coverage * graphite, 0.0, 0.0, 0.0);
}

// Smooth value noise along x (pixels) at a period of `period`, on its own row of lattice values.
fn streak_noise(x: f32, period: f32, row: u32) -> f32 {
    let t = x / period;
    let i = floor(t);
    let f = t - i;
    let seed = row * 0x9e3779b9u;
    let a = f32(hash(u32(i32(i)) ^ seed) & 0xffffu) / 65535.0;
    let b = f32(hash(u32(i32(i) + 1) ^ seed) & 0xffffu) / 65535.0;
    return mix(a, b, f * f * (3.0 - 2.0 * f));
}

// The graphite of a pencil line: runs a few pixels long where it took more or less of the
// pencil, different on each pixel row across the line (a stroke is several grains wide), and
// lighter at the line's sides than along its middle. `along` is pixels along the chain (fixed to
// the edge), `across` pixels from its centre line, `half` its half width. 1 where grain is 0.
fn streaks(along: f32, across: f32, half: f32) -> f32 {
    let grain = line_roles.grain;
    let row = u32(i32(floor(across + 8.0)));
    let runs = 0.6 * streak_noise(along, 3.0, row) + 0.4 * streak_noise(along, 11.0, row + 17u);
    let side = clamp(abs(across) / max(half, 0.5), 0.0, 1.0);
    let profile = 1.0 - 0.5 * side * side;
    return 1.0 - grain * (1.0 - runs * profile);
}

// The pencil's pressure along an open chain: it lands over `taper` pixels and lifts over twice
// as many, as the TAM's strokes do (never below MIN_PRESSURE, so short lines still show).
const MIN_PRESSURE: f32 = 0.5;

fn pressure(line: LineVertex, from_start: f32) -> f32 {
    let taper = line_roles.taper;
    if ((line.role & CLOSED) != 0u || taper <= 0.0) {
        return 1.0;
    }
    let to_end = line.to_end / line_object.mesh_units_per_pixel;
    let landed = smoothstep(-1.0, taper, from_start);
    let lifted = smoothstep(-1.0, 2.0 * taper, to_end);
    return mix(MIN_PRESSURE, 1.0, landed * lifted);
}
