// Screen-space ambient occlusion (thesis 2.4.3), at half resolution: samples in a hemisphere
// around each pixel's normal (Bavoil & Sainz), or in a whole sphere as Crytek's original does
// (for comparison: it greys flat surfaces, since half its samples lie behind them), rotated by a
// 4×4 pattern of angles and blurred over that pattern afterwards. Output: 1 = open, 0 = occluded.

// y: the depth-buffer value's bits (gbuffer.wgsl).
@group(1) @binding(0) var id_map: texture_2d<u32>;
@group(1) @binding(1) var normal_map: texture_2d<f32>;
@group(1) @binding(2) var occlusion_map: texture_2d<f32>;

const SAMPLES: u32 = 16u;

fn depth_at(pixel: vec2<i32>) -> f32 {
    return bitcast<f32>(textureLoad(id_map, pixel, 0).y);
}

// View-space position at a full-resolution pixel.
fn view_position(pixel: vec2<i32>) -> vec3<f32> {
    return view_position_at(vec2<f32>(pixel) + 0.5, depth_at(pixel));
}

@fragment
fn fs_occlusion(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(frame.viewport_size);
    let pixel = min(vec2<i32>(position.xy) * 2, size - 1);
    let packed = textureLoad(normal_map, pixel, 0);
    if (packed.w == 0.0) {
        return vec4<f32>(1.0);
    }
    let n = normalize(packed.xyz * 2.0 - 1.0);
    let p = view_position(pixel);
    let radius = frame.occlusion_radius;
    let sphere = frame.sphere_kernel == 1u;
    // The 4×4 rotation pattern the blur then averages away.
    let turn = f32(u32(pixel.x / 2) % 4u + 4u * (u32(pixel.y / 2) % 4u)) / 16.0 * 6.2831853;
    let helper = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(n.x) > 0.9);
    let t0 = normalize(cross(helper, n));
    let b0 = cross(n, t0);
    let t = t0 * cos(turn) + b0 * sin(turn);
    let b = cross(n, t);
    var occluded = 0.0;
    for (var i = 0u; i < SAMPLES; i++) {
        let f = (f32(i) + 0.5) / f32(SAMPLES);
        let phi = f32(hash(i) & 0xffffu) / 65536.0 * 6.2831853;
        // Heights spread evenly; a whole sphere for the Crytek comparison.
        let z = select(f, 2.0 * f - 1.0, sphere);
        let ring = sqrt(max(1.0 - z * z, 0.0));
        // More samples near the centre, where occlusion matters most.
        let reach = radius * mix(0.15, 1.0, f * f);
        let s = p + (t * (cos(phi) * ring) + b * (sin(phi) * ring) + n * z) * reach;
        let clip = frame.projection * vec4<f32>(s, 1.0);
        if (clip.w <= 0.0) {
            continue;
        }
        let screen = (clip.xy / clip.w * vec2<f32>(0.5, -0.5) + 0.5) * frame.viewport_size;
        let q = vec2<i32>(screen);
        if (any(q < vec2<i32>(0)) || any(q >= size)) {
            continue;
        }
        let scene = linear_depth(depth_at(q));
        let depth = -s.z;
        // Behind the surface seen there, and not by much more than the kernel (a distant
        // foreground object does not occlude).
        let bias = 0.002 * depth;
        if (scene < depth - bias) {
            occluded += smoothstep(0.0, 1.0, radius / max(abs(-p.z - scene), 1e-6));
        }
    }
    // Squared, so that the partial occlusion of a crease reads in the strokes.
    let open = 1.0 - occluded / f32(SAMPLES);
    return vec4<f32>(open * open);
}

// Averages the 4×4 rotation pattern (half resolution in, half resolution out).
@fragment
fn fs_blur(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(occlusion_map));
    let c = vec2<i32>(position.xy);
    var sum = 0.0;
    for (var j = -2; j < 2; j++) {
        for (var i = -2; i < 2; i++) {
            sum += textureLoad(occlusion_map, clamp(c + vec2<i32>(i, j), vec2<i32>(0), size - 1), 0).r;
        }
    }
    return vec4<f32>(sum / 16.0);
}
