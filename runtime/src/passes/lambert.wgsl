// Plain Lambert shading with ordinary indexed vertex buffers: the reference frame that the
// benchmark compares the sketch passes against. Not part of the sketch.

struct Object {
    model_view: mat4x4<f32>,
    normal_view: mat4x4<f32>,
    id: u32,
    cell_size: f32,
}

@group(1) @binding(0) var<uniform> object: Object;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Varyings {
    var out: Varyings;
    out.clip = frame.projection * object.model_view * vec4<f32>(position, 1.0);
    out.normal = (object.normal_view * vec4<f32>(normal, 0.0)).xyz;
    return out;
}

@fragment
fn fs_main(in: Varyings) -> @location(0) vec4<f32> {
    let shade = max(dot(normalize(in.normal), frame.light_direction), 0.0);
    return vec4<f32>(vec3<f32>(shade), 1.0);
}
