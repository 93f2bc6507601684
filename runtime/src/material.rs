//! Each primitive's glTF material as the coloured-pencil style draws it: the base colour
//! (`baseColorFactor` × `baseColorTexture` × `COLOR_0`), read from the baked file's own glTF,
//! which the bake keeps byte for byte (formats/SPEC.md 2). Images are decoded once per file and
//! shared by the materials that use them.

use gltf::texture::{MagFilter, MinFilter, WrappingMode};
use sketch_formats::{accessor, DataError};
use std::sync::Arc;

/// What a primitive's strokes are coloured by. The default (a primitive without a material) is
/// glTF's default material: white, which draws as graphite.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialData {
    /// `baseColorFactor`, linear RGBA.
    pub base_colour: [f32; 4],
    pub texture: Option<MaterialTexture>,
    /// The texture's coordinates per vertex, `KHR_texture_transform` already applied; empty
    /// without a texture.
    pub tex_coords: Vec<[f32; 2]>,
    /// `COLOR_0` per vertex, linear RGBA; empty where the primitive has none.
    pub colours: Vec<[f32; 4]>,
}

impl Default for MaterialData {
    fn default() -> Self {
        MaterialData {
            base_colour: [1.0; 4],
            texture: None,
            tex_coords: Vec::new(),
            colours: Vec::new(),
        }
    }
}

impl MaterialData {
    /// Whether the colour changes over the surface (a texture or vertex colours), so that the
    /// G-buffer needs a vertex stream for it.
    pub fn varies(&self) -> bool {
        self.texture.is_some() || !self.colours.is_empty()
    }
}

/// A base-colour texture with its glTF sampler.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialTexture {
    pub image: Arc<TextureImage>,
    pub sampler: TextureSampler,
}

/// A decoded image: RGBA8, sRGB-encoded as glTF's base colour textures are.
#[derive(Debug, PartialEq)]
pub struct TextureImage {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<u8>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Wrap {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// glTF's sampler: wrapping per axis, and whether magnification, minification and the mip
/// levels are filtered (linear) or nearest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TextureSampler {
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
    pub linear_mag: bool,
    pub linear_min: bool,
    pub linear_mip: bool,
}

/// glTF's defaults for a texture without a sampler: repeat, filtered, mipmapped.
impl Default for TextureSampler {
    fn default() -> Self {
        TextureSampler {
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            linear_mag: true,
            linear_min: true,
            linear_mip: true,
        }
    }
}

/// Largest side of a material image the runtime decodes (the decoder refuses larger ones before
/// allocating); a side the device cannot hold is drawn from a smaller mip level.
const MAX_IMAGE_SIDE: u32 = 16384;

/// Decoded images of a glTF document, by image index, each decoded on first use.
pub(crate) struct Images<'a> {
    gltf: &'a gltf::Document,
    bin: &'a [u8],
    decoded: Vec<Option<Arc<TextureImage>>>,
}

impl<'a> Images<'a> {
    pub fn new(gltf: &'a gltf::Document, bin: &'a [u8]) -> Images<'a> {
        Images {
            gltf,
            bin,
            decoded: vec![None; gltf.images().len()],
        }
    }

    /// Image `index`, or `None` for a type the runtime does not decode.
    fn get(&mut self, index: usize) -> Result<Option<Arc<TextureImage>>, DataError> {
        if let Some(Some(image)) = self.decoded.get(index) {
            return Ok(Some(image.clone()));
        }
        let image = self
            .gltf
            .images()
            .nth(index)
            .ok_or_else(|| DataError::new(format!("image {index} does not exist")))?;
        let Some(decoded) = decode(&image, self.bin)? else {
            return Ok(None);
        };
        let decoded = Arc::new(decoded);
        self.decoded[index] = Some(decoded.clone());
        Ok(Some(decoded))
    }
}

fn decode(image: &gltf::Image, bin: &[u8]) -> Result<Option<TextureImage>, DataError> {
    let at = |message: String| DataError::new(format!("image {}: {message}", image.index()));
    let view = match image.source() {
        gltf::image::Source::View { view, .. } => view,
        // The bake embeds every image it keeps (SPEC 2); a host's own file may not.
        gltf::image::Source::Uri { .. } => {
            return Err(at("is not embedded in the file's buffer".to_owned()))
        }
    };
    let bytes = view
        .offset()
        .checked_add(view.length())
        .and_then(|end| bin.get(view.offset()..end))
        .ok_or_else(|| {
            at(format!(
                "bufferView {} lies outside the buffer",
                view.index()
            ))
        })?;
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| at(e.to_string()))?;
    let decodable = [image::ImageFormat::Png, image::ImageFormat::Jpeg];
    let declared = match image.source() {
        gltf::image::Source::View { mime_type, .. } => mime_type,
        gltf::image::Source::Uri { mime_type, .. } => mime_type.unwrap_or(""),
    };
    // What the bytes say, or failing that the declared type: a PNG or JPEG that does not
    // decode is an error, another type is skipped.
    let png_or_jpeg = match reader.format() {
        Some(format) => decodable.contains(&format),
        None => matches!(declared, "image/png" | "image/jpeg"),
    };
    if !png_or_jpeg {
        return Ok(None);
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    reader.limits(limits);
    let rgba = reader
        .decode()
        .map_err(|e| at(format!("cannot be decoded ({e})")))?
        .into_rgba8();
    Ok(Some(TextureImage {
        width: rgba.width(),
        height: rgba.height(),
        texels: rgba.into_raw(),
    }))
}

/// The material of `primitive` with its per-vertex streams (`vertex_count` each, checked).
pub(crate) fn material_of(
    primitive: &gltf::Primitive,
    bin: &[u8],
    vertex_count: usize,
    images: &mut Images,
) -> Result<MaterialData, DataError> {
    let material = primitive.material();
    let pbr = material.pbr_metallic_roughness();
    let mut out = MaterialData {
        base_colour: pbr.base_color_factor(),
        ..MaterialData::default()
    };
    if let Some(colours) = primitive.get(&gltf::Semantic::Colors(0)) {
        out.colours = checked_stream(accessor::read_unit::<4>(&colours, bin)?, vertex_count)?;
    }
    let Some(info) = pbr.base_color_texture() else {
        return Ok(out);
    };
    let set = info
        .texture_transform()
        .and_then(|t| t.tex_coord())
        .unwrap_or(info.tex_coord());
    // A texture without its coordinates cannot be placed: the factor alone colours it.
    let Some(coords) = primitive.get(&gltf::Semantic::TexCoords(set)) else {
        return Ok(out);
    };
    let texture = info.texture();
    // An image of a type the runtime does not decode (WebP, KTX2 by their extensions) leaves
    // the factor alone colouring the part, as a viewer without the extension would.
    let Some(image) = images.get(texture.source().index())? else {
        return Ok(out);
    };
    out.texture = Some(MaterialTexture {
        image,
        sampler: sampler_of(&texture.sampler()),
    });
    let transform = info
        .texture_transform()
        .map(|t| uv_transform(t.offset(), t.rotation(), t.scale()));
    let mut coords = checked_stream(accessor::read_unit::<2>(&coords, bin)?, vertex_count)?;
    if let Some(m) = transform {
        for uv in &mut coords {
            *uv = [
                m[0][0] * uv[0] + m[0][1] * uv[1] + m[0][2],
                m[1][0] * uv[0] + m[1][1] * uv[1] + m[1][2],
            ];
        }
    }
    out.tex_coords = coords;
    Ok(out)
}

fn checked_stream<T>(stream: Vec<T>, vertex_count: usize) -> Result<Vec<T>, DataError> {
    if stream.len() != vertex_count {
        return Err(DataError::new(format!(
            "a texture coordinate or colour stream of {} entries for {vertex_count} vertices",
            stream.len()
        )));
    }
    Ok(stream)
}

/// `KHR_texture_transform` as the two rows of an affine map: translation × rotation × scale,
/// as the extension's GLSL defines it (its column-major `mat3(cos, sin, 0, -sin, cos, 0, ..)`).
fn uv_transform([ox, oy]: [f32; 2], rotation: f32, [sx, sy]: [f32; 2]) -> [[f32; 3]; 2] {
    let (sin, cos) = rotation.sin_cos();
    [[cos * sx, -sin * sy, ox], [sin * sx, cos * sy, oy]]
}

fn sampler_of(sampler: &gltf::texture::Sampler) -> TextureSampler {
    let wrap = |mode| match mode {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
    };
    let (linear_min, linear_mip) = match sampler.min_filter() {
        Some(MinFilter::Nearest | MinFilter::NearestMipmapNearest) => (false, false),
        Some(MinFilter::NearestMipmapLinear) => (false, true),
        Some(MinFilter::LinearMipmapNearest) | Some(MinFilter::Linear) => (true, false),
        Some(MinFilter::LinearMipmapLinear) | None => (true, true),
    };
    TextureSampler {
        wrap_u: wrap(sampler.wrap_s()),
        wrap_v: wrap(sampler.wrap_t()),
        linear_mag: sampler.mag_filter() != Some(MagFilter::Nearest),
        linear_min,
        linear_mip,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_texture_transform_offsets_rotates_and_scales_as_the_extension_says() {
        // Offset (0.5, 0), rotation π/2, scale 2: (1, 0) scales to (2, 0), turns to (0, 2)
        // and moves to (0.5, 2); (0, 1) to (0, 2), (-2, 0), (-1.5, 0).
        let m = uv_transform([0.5, 0.0], std::f32::consts::FRAC_PI_2, [2.0, 2.0]);
        let at = |u: f32, v: f32| {
            [
                m[0][0] * u + m[0][1] * v + m[0][2],
                m[1][0] * u + m[1][1] * v + m[1][2],
            ]
        };
        let [u, v] = at(1.0, 0.0);
        assert!((u - 0.5).abs() < 1e-5 && (v - 2.0).abs() < 1e-5, "{u} {v}");
        let [u, v] = at(0.0, 1.0);
        assert!((u + 1.5).abs() < 1e-5 && v.abs() < 1e-5, "{u} {v}");
    }
}
