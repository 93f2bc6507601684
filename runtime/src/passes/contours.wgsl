// Contours (thesis 2.1.2, 3.2) from the G-buffer: where the depth leaves the plane of its
// neighbours (silhouettes, depth jumps), where the facet normal turns (creases, overlaps at equal
// depth), and where the object id changes (touching objects). Output: edge strength 0..1.
//
// The depth test is scale-free: 1 / linear depth is affine in screen space on any plane, so its
// deviation from the plane through the centre pixel's neighbours, relative to its own value,
// is zero on planes and slopes of every steepness, and the same at every camera distance for
// the same shape (the thesis's detector on raw depth fails near and far, its chapter 4).

// x: object id and facet normal, y: depth bits (gbuffer.wgsl).
@group(1) @binding(0) var id_map: texture_2d<u32>;

// What is affine in screen space on any plane: 1 / linear depth in perspective, the linear
// depth itself in an orthographic view.
fn inverse_depth(d: f32) -> f32 {
    let near = frame.near;
    let far = frame.far;
    if (frame.orthographic != 0u) {
        return linear_depth(d);
    }
    return (far - d * (far - near)) / (far * near);
}


fn unpack_octahedral(bits: u32) -> vec3<f32> {
    let e = vec2<f32>(f32(bits & 255u), f32((bits >> 8u) & 255u)) / 255.0 * 2.0 - 1.0;
    var n = vec3<f32>(e, 1.0 - abs(e.x) - abs(e.y));
    if (n.z < 0.0) {
        n = vec3<f32>((1.0 - abs(e.yx)) * select(vec2<f32>(-1.0), vec2<f32>(1.0), e >= vec2<f32>(0.0)), n.z);
    }
    return normalize(n);
}

struct Surface {
    // facet normal (the background: facing the camera)
    normal: vec3<f32>,
    // object id, 0 on the background
    id: f32,
    // 1 / linear depth
    w: f32,
}

fn load_surface(p: vec2<i32>) -> Surface {
    let size = vec2<i32>(frame.viewport_size);
    let texel = textureLoad(id_map, clamp(p, vec2<i32>(0), size - 1), 0);
    let id = f32(texel.x & 0xffffu);
    let w = inverse_depth(bitcast<f32>(texel.y));
    if (id == 0.0) {
        return Surface(vec3<f32>(0.0, 0.0, 1.0), 0.0, w);
    }
    return Surface(unpack_octahedral(texel.x >> 16u), id, w);
}

@fragment
fn fs_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let c = vec2<i32>(position.xy);
    let r = max(i32(round(frame.contour_width)), 1);
    // Samples of the 3×3 Sobel stencil, spread by the line width.
    var w: array<f32, 9>;
    var n: array<vec3<f32>, 9>;
    var id_edge = 0.0;
    let centre_id = load_surface(c).id;
    for (var j = 0; j < 3; j++) {
        for (var i = 0; i < 3; i++) {
            let surface = load_surface(c + vec2<i32>(i - 1, j - 1) * r);
            w[j * 3 + i] = surface.w;
            n[j * 3 + i] = surface.normal;
            if (surface.id != centre_id) {
                id_edge = 1.0;
            }
        }
    }
    // Depth: the plane through the opposite neighbours predicts the centre; each pair's miss,
    // relative to the centre's own 1 / depth.
    let wc = w[4];
    var miss = 0.0;
    miss = max(miss, abs(w[3] + w[5] - 2.0 * wc));
    miss = max(miss, abs(w[1] + w[7] - 2.0 * wc));
    miss = max(miss, abs(w[0] + w[8] - 2.0 * wc));
    miss = max(miss, abs(w[2] + w[6] - 2.0 * wc));
    // Relative to the depth: in perspective, a jump of Δz at depth z misses 1 / z by about
    // Δz / z², which is Δz / z of the centre's 1 / z; an orthographic view has no depth of
    // its own, and takes its distance to the target instead.
    let scale = select(max(wc, 1e-12), frame.view_distance, frame.orthographic != 0u);
    let depth_edge = smoothstep(1.0, 2.0, miss / scale / frame.contour_depth_threshold);
    // Facet normals: Sobel on each component (creases, and overlaps at equal depth).
    let gx = (n[2] + 2.0 * n[5] + n[8]) - (n[0] + 2.0 * n[3] + n[6]);
    let gy = (n[6] + 2.0 * n[7] + n[8]) - (n[0] + 2.0 * n[1] + n[2]);
    let turn = sqrt(dot(gx, gx) + dot(gy, gy)) / 4.0;
    let normal_edge = smoothstep(1.0, 1.5, turn / frame.contour_normal_threshold);
    // Lighter with distance (RenderParams::width_by_distance), at the nearest surface sampled:
    // the detector's reach is its width, so a far outline fades rather than thins.
    let most = max(max(max(w[0], w[1]), max(w[2], w[3])), max(max(w[4], w[5]), max(max(w[6], w[7]), w[8])));
    let least = min(min(min(w[0], w[1]), min(w[2], w[3])), min(min(w[4], w[5]), min(min(w[6], w[7]), w[8])));
    let depth = select(1.0 / max(most, 1e-30), least, frame.orthographic != 0u);
    let strength = max(max(depth_edge, normal_edge), id_edge) * width_at(depth);
    return vec4<f32>(strength, 0.0, 0.0, 1.0);
}
