//! What the renderer needs of a device, checked before anything is created, and GPU object
//! creation run inside error scopes: a host gets a [`RuntimeError`], never wgpu's default
//! uncaptured-error panic, and keeps its own error handler (the library installs none).

use crate::RuntimeError;

/// The limits the passes need, each with what needs it.
fn needs(limits: &wgpu::Limits) -> [(bool, String); 5] {
    [
        (
            limits.max_storage_buffers_per_shader_stage >= 1,
            "storage buffers in fragment shaders (the interior pass reads each draw's stroke cells from one; WebGL2 has none)".to_owned(),
        ),
        (
            limits.max_color_attachments >= 3,
            format!("3 colour attachments (the G-buffer's; the device allows {})", limits.max_color_attachments),
        ),
        (
            limits.max_color_attachment_bytes_per_sample >= 32,
            format!(
                "32 bytes of colour attachments a pixel (the G-buffer's; the device allows {})",
                limits.max_color_attachment_bytes_per_sample
            ),
        ),
        (
            limits.max_bind_groups >= 4,
            format!("4 bind groups (the interior pass's; the device allows {})", limits.max_bind_groups),
        ),
        (
            limits.max_sampled_textures_per_shader_stage >= 8,
            format!(
                "8 sampled textures a shader stage (the device allows {})",
                limits.max_sampled_textures_per_shader_stage
            ),
        ),
    ]
}

/// `Unsupported` naming the first capability `device` lacks.
pub(crate) fn check_device(device: &wgpu::Device) -> Result<(), RuntimeError> {
    match needs(&device.limits()).into_iter().find(|(ok, _)| !ok) {
        Some((_, what)) => Err(RuntimeError::Unsupported(what)),
        None => Ok(()),
    }
}

/// A `what` of `width`×`height` texels (× `layers`) fits the device's textures.
pub(crate) fn check_texture_size(
    device: &wgpu::Device,
    what: &str,
    (width, height): (u32, u32),
    layers: u32,
) -> Result<(), RuntimeError> {
    let limits = device.limits();
    let max = limits.max_texture_dimension_2d;
    if width > max || height > max {
        return Err(RuntimeError::Unsupported(format!(
            "{what} of {width}×{height} is larger than the device's textures ({max}×{max})"
        )));
    }
    if layers > limits.max_texture_array_layers {
        return Err(RuntimeError::Unsupported(format!(
            "{what} has {layers} layers, the device's textures at most {}",
            limits.max_texture_array_layers
        )));
    }
    Ok(())
}

/// Runs `create` inside validation and out-of-memory error scopes; an error either caught
/// becomes `RuntimeError::Gpu` naming `what`.
pub(crate) fn validated<T>(
    device: &wgpu::Device,
    what: &str,
    create: impl FnOnce() -> T,
) -> Result<T, RuntimeError> {
    let memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let value = create();
    let invalid = pollster::block_on(validation.pop());
    let out_of_memory = pollster::block_on(memory.pop());
    match invalid.or(out_of_memory) {
        Some(e) => Err(RuntimeError::Gpu(format!("{what}: {e}"))),
        None => Ok(value),
    }
}
