//! What the renderer needs of a device, checked before anything is created, and GPU object
//! creation run inside error scopes: a host gets a [`RuntimeError`], never wgpu's default
//! uncaptured-error panic, and keeps its own error handler (the library installs none).

use crate::RuntimeError;

/// A limit of `wgpu::Limits`, by the field that holds it.
type LimitField = fn(&mut wgpu::Limits) -> &mut u32;

/// The least the passes need of each limit they depend on, with what needs it.
const NEEDS: [(LimitField, u32, &str); 5] = [
    (
        |l| &mut l.max_storage_buffers_per_shader_stage,
        1,
        "storage buffers in fragment shaders (the interior pass reads each draw's stroke cells from one; WebGL2 has none)",
    ),
    (|l| &mut l.max_color_attachments, 3, "colour attachments (the G-buffer's)"),
    (
        |l| &mut l.max_color_attachment_bytes_per_sample,
        32,
        "bytes of colour attachments a pixel (the G-buffer's)",
    ),
    (|l| &mut l.max_bind_groups, 4, "bind groups (the interior pass's)"),
    (
        |l| &mut l.max_sampled_textures_per_shader_stage,
        8,
        "sampled textures a shader stage",
    ),
];

/// The downlevel capabilities the passes need, with what needs them.
const DOWNLEVEL_NEEDS: [(wgpu::DownlevelFlags, &str); 1] = [(
    wgpu::DownlevelFlags::FRAGMENT_STORAGE,
    "storage buffers in fragment shaders (the interior pass's stroke cells; GLES 3.0 and WebGL2 have none)",
)];

/// wgpu's downlevel defaults (what nearly every adapter, GLES 3.1 included, offers), raised to
/// what the passes need. Frames and textures over `max_texture_dimension_2d` are refused when
/// they come, so a host that wants larger ones asks for more.
pub(crate) fn required_limits() -> wgpu::Limits {
    let mut limits = wgpu::Limits::downlevel_defaults();
    for (field, least, _) in NEEDS {
        let limit = field(&mut limits);
        *limit = (*limit).max(least);
    }
    limits
}

/// `Unsupported` naming the first limit in `limits` below what the passes need.
fn check_limits(mut limits: wgpu::Limits) -> Result<(), RuntimeError> {
    for (field, least, what) in NEEDS {
        let has = *field(&mut limits);
        if has < least {
            return Err(RuntimeError::Unsupported(format!(
                "{least} {what}; the device allows {has}"
            )));
        }
    }
    Ok(())
}

/// `Unsupported` naming the first capability `device` lacks.
pub(crate) fn check_device(device: &wgpu::Device) -> Result<(), RuntimeError> {
    check_limits(device.limits())
}

/// `Unsupported` naming the first capability or limit `adapter` lacks, before a device is asked
/// of it.
pub(crate) fn check_adapter(adapter: &wgpu::Adapter) -> Result<(), RuntimeError> {
    let flags = adapter.get_downlevel_capabilities().flags;
    for (flag, what) in DOWNLEVEL_NEEDS {
        if !flags.contains(flag) {
            return Err(RuntimeError::Unsupported(what.to_owned()));
        }
    }
    check_limits(adapter.limits())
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
