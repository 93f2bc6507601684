// The interior pass's surface mapping (stroke_space "surface", issue #16; interior.wgsl calls
// surface_strokes): the TAM in each corner's tangent plane about its cell's model-space centre,
// glued to the model, at a constant size on screen.
//
// A corner's direction is its angle in the tangent frame of the pixel's own normal (mesh space),
// the frame the G-buffer measured it in at the corner's normal: the same direction there,
// turning smoothly with the normal in between, and the same whatever the camera.
//
// Tiles of 2^i mesh units (octave i) would grow and shrink on screen with the distance, so each
// pixel takes the two octaves whose tiles are nearest the stroke scale on screen and blends them
// (Bénard et al. 2011's "infinite zoom"), each filtered over the pixel's footprint. Praun's TAM
// keeps its strokes' width and spacing on screen at every mip level, so marks keep their size
// at any distance and appear or fade as the weights turn, never popping. (A blend over the
// middle half of each octave only, so that half of the pixels need one octave, cost llvmpipe as
// much and let the strokes change faster under a dolly.)
//
// The paper's tooth is glued to the marks too: each lookup reads the paper's height map at the
// same surface point, in the TAM's frame, where strokes run along +u. A tooth fixed on the
// screen would flicker through marks that stay on the model; the bare paper around them stays on
// the screen, as a sheet does. (Blending the corners' coordinates for one paper lookup an octave
// aliased where a triangle spans two cells.)
fn surface_strokes(packed: vec4<u32>, bary: vec3<f32>, codes: vec3<f32>, o: ObjectCells, near: vec3<i32>, p_view: vec3<f32>, n: vec3<f32>, layer: f32) -> Strokes {
    let to_mesh = mat3x3<f32>(o.mesh_from_view[0].xyz, o.mesh_from_view[1].xyz, o.mesh_from_view[2].xyz);
    let to_view = mat3x3<f32>(o.view_from_mesh[0].xyz, o.view_from_mesh[1].xyz, o.view_from_mesh[2].xyz);
    // Sampled more densely (frame.pixel_density > 1), the marks keep their size in the
    // drawing's pixels: their footprint is a pixel of the drawing, not of the target.
    let target_footprint = footprint_at(p_view, n);
    let footprint = Footprint(target_footprint.x * frame.pixel_density, target_footprint.y * frame.pixel_density);
    // The pixel's size in mesh units, and the octave whose tiles show at the stroke scale: the
    // finer one (i) shows at 1..1/2 of it, the coarser (i + 1) at 2..1.
    let pixel_size = pixel_span(-p_view.z) * length(o.mesh_from_view[0].xyz);
    let octave = log2(frame.stroke_scale * pixel_size);
    let i = floor(octave);
    let coarse_weight = octave - i;
    var at: SurfacePoint;
    at.p = (o.mesh_from_view * vec4<f32>(p_view, 1.0)).xyz;
    // The surface's own normal in mesh space (normals go back by the transpose of to_view), not
    // the one turned to face the camera.
    let facing = select(-1.0, 1.0, ((packed.z >> 22u) & 1u) == 1u);
    at.n = normalize(transpose(to_view) * n) * facing;
    at.step_x = to_mesh * footprint.x;
    at.step_y = to_mesh * footprint.y;
    at.octave = i32(i);
    at.scale = exp2(-i);
    at.weights = vec2<f32>(1.0 - coarse_weight, coarse_weight);
    at.layer = layer;
    at.cell = o.cell.x;
    // Unrolled: llvmpipe keeps arrays indexed in a loop in memory.
    let c0 = surface_corner(at, codes.x, (packed.z >> 16u) & 3u, cell_near(packed.w & 0xffu, near, SURFACE_RESIDUES));
    let c1 = surface_corner(at, codes.y, (packed.z >> 18u) & 3u, cell_near((packed.w >> 8u) & 0xffu, near, SURFACE_RESIDUES));
    let c2 = surface_corner(at, codes.z, (packed.z >> 20u) & 3u, cell_near((packed.w >> 16u) & 0xffu, near, SURFACE_RESIDUES));
    let brightness = dot(bary, vec3<f32>(c0.brightness, c1.brightness, c2.brightness));
    let heaviest = heaviest_corner(bary);
    let along = select(select(c2.along, c1.along, heaviest == 1u), c0.along, heaviest == 0u);
    let dir = screen_direction(vec4<f32>(p_view, 1.0), vec4<f32>(to_view * along, 0.0));
    return Strokes(brightness, dir);
}

// What surface_corner needs of the pixel (mesh space).
struct SurfacePoint {
    p: vec3<f32>,
    n: vec3<f32>,
    // the footprint (footprint_at)
    step_x: vec3<f32>,
    step_y: vec3<f32>,
    // the finer octave, 2^-octave, and the two octaves' weights
    octave: i32,
    scale: f32,
    weights: vec2<f32>,
    layer: f32,
    // cell edge
    cell: f32,
}

// One corner's strokes on paper, and its direction (for the AOV).
struct SurfaceCorner {
    brightness: f32,
    along: vec3<f32>,
}

fn surface_corner(at: SurfacePoint, code: f32, axis: u32, cell: vec3<i32>) -> SurfaceCorner {
    let along = tangent_of(code, tangent_frame(at.n, axis));
    let across = cross(at.n, along);
    let offset = at.p - (vec3<f32>(cell) + 0.5) * at.cell;
    let d = vec2<f32>(dot(offset, along), dot(offset, across));
    let dx = vec2<f32>(dot(at.step_x, along), dot(at.step_x, across));
    let dy = vec2<f32>(dot(at.step_y, along), dot(at.step_y, across));
    var brightness = 0.0;
    if (at.weights.x > 0.0) {
        let uv = d * at.scale + cell_offset(cell, at.octave);
        brightness += at.weights.x * surface_octave(uv, dx * at.scale, dy * at.scale, at.layer);
    }
    if (at.weights.y > 0.0) {
        let s = 0.5 * at.scale;
        let uv = d * s + cell_offset(cell, at.octave + 1);
        brightness += at.weights.y * surface_octave(uv, dx * s, dy * s, at.layer);
    }
    // Two independent patterns averaged have less contrast than either: scale the difference
    // from the tone back up (Bénard et al. 2011's contrast compensation), so that strokes stay
    // as crisp half-way between octaves as on one.
    let mean = layer_brightness(at.layer);
    let restored = mean + (brightness - mean) * inverseSqrt(dot(at.weights, at.weights));
    return SurfaceCorner(clamp(restored, 0.0, 1.0), along);
}

// One octave of one corner: the TAM at coordinates uv (footprint ddx, ddy) on the paper's tooth
// at the same place.
fn surface_octave(uv: vec2<f32>, ddx: vec2<f32>, ddy: vec2<f32>, layer: f32) -> f32 {
    let to_paper = frame.stroke_scale / frame.paper_scale;
    let relief = textureSampleGrad(paper_relief, repeat_sampler, uv * to_paper, ddx * to_paper, ddy * to_paper);
    return on_paper(tam_value_grad(uv, layer, ddx, ddy), -(relief.x * 2.0 - 1.0));
}

// How far the surface point under a pixel moves per pixel step in x and in y, on the tangent
// plane of normal n at view-space point p: the footprint that the TAM lookups filter over.
struct Footprint {
    x: vec3<f32>,
    y: vec3<f32>,
}

const MAX_STRETCH: f32 = 2.0;

fn footprint_at(p: vec3<f32>, n: vec3<f32>) -> Footprint {
    // The steps at p's depth across the view ray, then slid along the ray onto the plane.
    let depth = -p.z;
    let span = pixel_span(depth);
    let rx = vec3<f32>(span * frame.projection[1][1] / frame.projection[0][0] * frame.viewport_size.y / frame.viewport_size.x, 0.0, 0.0);
    let ry = vec3<f32>(0.0, -span, 0.0);
    // n faces the camera, so n·ray < 0; nearly edge-on it is held off 0 (a footprint of about a
    // thousand pixels, the TAM's coarsest level).
    let ray = view_ray(p);
    let np = min(dot(n, ray), -1e-3 * length(ray));
    let fx = rx - ray * (dot(n, rx) / np);
    let fy = ry - ray * (dot(n, ry) / np);
    // A slanted surface stretches the footprint along one axis, and the sampler's level follows
    // the longer one: the hatching of a face seen at a grazing angle (a CAD part's top) blurred
    // into a mottled grey. The longer axis is held to MAX_STRETCH times the shorter, so the level
    // stays within one of the sharp one; the strokes alias a little there instead.
    let lx = length(fx);
    let ly = length(fy);
    let fx_held = fx * min(1.0, MAX_STRETCH * ly / max(lx, 1e-30));
    let fy_held = fy * min(1.0, MAX_STRETCH * lx / max(ly, 1e-30));
    return Footprint(fx_held, fy_held);
}
