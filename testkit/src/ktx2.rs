//! KTX2 textures of the contract, built in memory, with every mip level.

use sketch_formats::ktx2::full_mip_count;
use sketch_formats::{Ktx2Texture, TexelFormat};
use std::collections::BTreeMap;

/// A square texture of `size` with every level, each byte `value(layer, level)`.
pub fn texture(
    format: TexelFormat,
    size: u32,
    layers: u32,
    value: impl Fn(u32, u32) -> u8,
) -> Ktx2Texture {
    let mut texture = Ktx2Texture {
        format,
        width: size,
        height: size,
        layers,
        levels: Vec::new(),
        key_values: BTreeMap::new(),
    };
    for level in 0..full_mip_count(size, size) {
        let per_layer = texture.level_len(level) / layers as usize;
        texture.levels.push(
            (0..texture.level_len(level))
                .map(|i| value((i / per_layer) as u32, level))
                .collect(),
        );
    }
    texture
}

/// A texture whose bytes are a deterministic function of their place and level, with one
/// key/value entry: for round trips, where every byte must come back.
pub fn patterned_texture(format: TexelFormat, size: u32, layers: u32) -> Ktx2Texture {
    let mut texture = texture(format, size, layers, |_, _| 0);
    for (level, bytes) in texture.levels.iter_mut().enumerate() {
        for (i, b) in bytes.iter_mut().enumerate() {
            *b = (i * 31 + level * 7) as u8 ^ 0x5A;
        }
    }
    texture
        .key_values
        .insert("SKETCHtest".to_owned(), b"1\0".to_vec());
    texture
}
