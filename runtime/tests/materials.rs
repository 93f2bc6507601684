//! The materials the runtime reads from a baked file's glTF (issue #18): base colour factor,
//! base colour texture with its sampler and `KHR_texture_transform`, `COLOR_0` as normalized
//! bytes; a broken image is an error naming it; the vertex colours reach the frame.

mod common;

use glam::{Mat4, Vec3};
use serde_json::json;
use sketch_formats::{write_baked, Container, TamStorage};
use sketch_runtime::{load_model, Camera, DrawingStyle, Headless, Scene, Wrap};
use std::path::{Path, PathBuf};

/// The test square with vertex colours (red on the left, blue on the right, as unsigned bytes),
/// texture coordinates, and a material whose texture is `image` (PNG bytes), shifted and
/// scaled by `KHR_texture_transform`.
fn square_with_material(dir: &Path, image: &[u8]) -> PathBuf {
    let (mut doc, bake) = common::square([1.0, 0.0, 0.0]);
    let colours: [[u8; 4]; 4] = [
        [255, 0, 0, 255],
        [0, 0, 255, 255],
        [0, 0, 255, 255],
        [255, 0, 0, 255],
    ];
    let view = doc.push_buffer_view(colours.as_flattened(), Some(34962));
    let accessors = doc.json["accessors"].as_array_mut().unwrap();
    accessors.push(json!({
        "bufferView": view, "componentType": 5121, "normalized": true, "count": 4, "type": "VEC4"
    }));
    let colour = accessors.len() - 1;
    let uv = doc.push_f32_accessor(&[[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0f32]]);
    let image_view = doc.push_buffer_view(image, None);
    let primitive = &mut doc.json["meshes"][0]["primitives"][0];
    primitive["attributes"]["COLOR_0"] = json!(colour);
    primitive["attributes"]["TEXCOORD_0"] = json!(uv);
    primitive["material"] = json!(0);
    doc.json["materials"] = json!([{
        "pbrMetallicRoughness": {
            "baseColorFactor": [0.5, 1.0, 1.0, 1.0],
            "baseColorTexture": {
                "index": 0,
                "extensions": { "KHR_texture_transform": { "offset": [0.5, 0.0], "scale": [0.5, 1.0] } }
            }
        }
    }]);
    doc.json["textures"] = json!([{ "source": 0, "sampler": 0 }]);
    doc.json["samplers"] = json!([{ "magFilter": 9728, "wrapS": 33071, "wrapT": 33648 }]);
    doc.json["images"] = json!([{ "bufferView": image_view, "mimeType": "image/png" }]);
    doc.json["extensionsUsed"]
        .as_array_mut()
        .map(|a| a.push(json!("KHR_texture_transform")))
        .unwrap_or_else(|| doc.json["extensionsUsed"] = json!(["KHR_texture_transform"]));
    let path = dir.join("square.glb");
    write_baked(&path, doc, &bake, Container::Glb, &TamStorage::Embedded).unwrap();
    path
}

/// A 2 × 1 PNG: white, then grey.
fn png() -> Vec<u8> {
    let image = image::RgbaImage::from_raw(2, 1, vec![255, 255, 255, 255, 128, 128, 128, 255]);
    let mut out = std::io::Cursor::new(Vec::new());
    image
        .unwrap()
        .write_to(&mut out, image::ImageFormat::Png)
        .unwrap();
    out.into_inner()
}

#[test]
fn the_material_its_texture_sampler_transform_and_vertex_colours_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let model = load_model(&square_with_material(dir.path(), &png())).unwrap();
    let material = &model.primitives[0].material;
    assert_eq!(material.base_colour, [0.5, 1.0, 1.0, 1.0]);
    assert_eq!(material.colours[0], [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(material.colours[1], [0.0, 0.0, 1.0, 1.0]);
    // u' = 0.5 u + 0.5 (scale, then offset); v unchanged.
    assert_eq!(
        material.tex_coords,
        [[0.5, 1.0], [1.0, 1.0], [1.0, 0.0], [0.5, 0.0]]
    );
    let texture = material.texture.as_ref().expect("a texture");
    assert_eq!((texture.image.width, texture.image.height), (2, 1));
    assert_eq!(
        texture.image.texels,
        [255, 255, 255, 255, 128, 128, 128, 255]
    );
    assert_eq!(texture.sampler.wrap_u, Wrap::ClampToEdge);
    assert_eq!(texture.sampler.wrap_v, Wrap::MirroredRepeat);
    assert!(!texture.sampler.linear_mag && texture.sampler.linear_min);
    // A model without materials keeps glTF's default, white, with nothing varying.
    let plain = load_model(&common::baked_square(dir.path())).unwrap();
    assert_eq!(plain.primitives[0].material, Default::default());
}

#[test]
fn a_png_that_cannot_be_decoded_is_an_error_that_names_it_and_a_webp_is_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let path = square_with_material(dir.path(), b"\x89PNG\r\n\x1a\nnot really");
    let message = load_model(&path).unwrap_err().to_string();
    assert!(
        message.contains("image 0") && message.contains("square.glb"),
        "{message}"
    );
    // An image of a type the runtime does not decode (WebP) is not an error: the factor alone
    // colours the part, as in a viewer without that extension.
    let path = square_with_material(dir.path(), b"RIFF\x10\0\0\0WEBPVP8 ");
    let model = load_model(&path).unwrap();
    assert_eq!(model.primitives[0].material.texture, None);
    assert_eq!(
        model.primitives[0].material.base_colour,
        [0.5, 1.0, 1.0, 1.0]
    );
}

#[test]
fn the_vertex_colours_reach_the_frame_in_coloured_pencil() {
    let dir = tempfile::tempdir().unwrap();
    let model = load_model(&square_with_material(dir.path(), &png())).unwrap();
    let gpu = Headless::new().unwrap();
    let size = (120, 120);
    let mut renderer = gpu.renderer(size).unwrap();
    renderer
        .set_params(DrawingStyle::ColouredPencil.params())
        .unwrap();
    let mut scene = Scene::new();
    scene
        .add(&gpu.device, &gpu.queue, &renderer, &model, Mat4::IDENTITY)
        .unwrap();
    // Facing the square, lit from the front: hatched, light.
    let camera = Camera::orbit(Vec3::ZERO, 3.0, 0.0, 0.0, 0.9);
    let frame = gpu.render(&renderer, &camera, &scene).unwrap();
    // Red on the left third, blue on the right (the factor halves red, the texture greys the
    // right half a little: neither changes which channel leads).
    let lead = |x0: u32, x1: u32| {
        let (mut r, mut b) = (0u64, 0u64);
        for y in 40..80 {
            for x in x0..x1 {
                let p = &frame.rgba[4 * (y * size.0 + x) as usize..];
                r += p[0] as u64;
                b += p[2] as u64;
            }
        }
        (r as f64 - b as f64) / (40 * (x1 - x0)) as f64
    };
    let (left, right) = (lead(30, 45), lead(75, 90));
    println!("red minus blue: left {left:.1}, right {right:.1}");
    assert!(left > 5.0 && right < -5.0, "left {left}, right {right}");
}
