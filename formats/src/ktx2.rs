//! KTX 2.0 files holding uncompressed 2D array textures with a mip chain.
//!
//! Only what the contract needs, written and read exactly as the KTX 2.0 specification lays it out:
//! identifier, header, index, level index, a basic data format descriptor (DFD), key/value data,
//! then the mip levels from the smallest to the base level, each 4-byte aligned; or, with
//! Zstandard supercompression (scheme 2), each level compressed on its own and unaligned, as the
//! specification requires.

use crate::{DataError, Limits};
use std::collections::BTreeMap;

const IDENTIFIER: [u8; 12] = [
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];
const HEADER_LEN: usize = 12 + 9 * 4 + 4 * 4 + 2 * 8;
const LEVEL_INDEX_ENTRY_LEN: usize = 3 * 8;

/// The texel formats the contract allows (values are VkFormat numbers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum TexelFormat {
    /// One linear channel: TAM tone levels.
    R8Unorm,
    /// Two linear channels.
    Rg8Unorm,
    /// Four linear channels: paper relief (normal + height).
    Rgba8Unorm,
    /// Four channels, colour in sRGB, alpha linear: paper albedo.
    Rgba8Srgb,
}

impl TexelFormat {
    pub fn vk_format(self) -> u32 {
        match self {
            TexelFormat::R8Unorm => 9,
            TexelFormat::Rg8Unorm => 16,
            TexelFormat::Rgba8Unorm => 37,
            TexelFormat::Rgba8Srgb => 43,
        }
    }

    pub fn from_vk_format(value: u32) -> Option<Self> {
        [
            TexelFormat::R8Unorm,
            TexelFormat::Rg8Unorm,
            TexelFormat::Rgba8Unorm,
            TexelFormat::Rgba8Srgb,
        ]
        .into_iter()
        .find(|f| f.vk_format() == value)
    }

    pub fn bytes_per_texel(self) -> usize {
        match self {
            TexelFormat::R8Unorm => 1,
            TexelFormat::Rg8Unorm => 2,
            TexelFormat::Rgba8Unorm | TexelFormat::Rgba8Srgb => 4,
        }
    }

    fn is_srgb(self) -> bool {
        self == TexelFormat::Rgba8Srgb
    }
}

/// How a KTX2 file stores its levels (the header's `supercompressionScheme`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Supercompression {
    /// As they are (scheme 0): what every KTX2 reader reads.
    #[default]
    None,
    /// Each level compressed with Zstandard (scheme 2), which KTX-Software (`ktx`, libktx) and
    /// other KTX2 readers inflate.
    Zstd,
}

impl Supercompression {
    fn scheme(self) -> u32 {
        match self {
            Supercompression::None => 0,
            Supercompression::Zstd => 2,
        }
    }
}

/// A 2D array texture with `levels.len()` mip levels. `levels[0]` is the base level.
/// Each level holds its layers one after another, rows tightly packed, top row first.
/// (Serde is for the bake's stage cache; files are KTX 2.0, through `to_bytes` / `from_bytes`.)
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Ktx2Texture {
    pub format: TexelFormat,
    pub width: u32,
    pub height: u32,
    pub layers: u32,
    pub levels: Vec<Vec<u8>>,
    /// Key/value metadata. Keys starting with `KTX` are reserved by the specification;
    /// the writer adds `KTXwriter` when it is absent.
    pub key_values: BTreeMap<String, Vec<u8>>,
}

/// Number of levels of a full mip chain down to 1×1.
pub fn full_mip_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// Width and height of mip `level` of a `width`×`height` base.
pub fn mip_size(width: u32, height: u32, level: u32) -> (u32, u32) {
    ((width >> level).max(1), (height >> level).max(1))
}

impl Ktx2Texture {
    /// Bytes one level must hold (all layers).
    pub fn level_len(&self, level: u32) -> usize {
        let (w, h) = mip_size(self.width, self.height, level);
        (w as usize)
            .saturating_mul(h as usize)
            .saturating_mul(self.layers as usize)
            .saturating_mul(self.format.bytes_per_texel())
    }

    /// The bytes of one layer of one level.
    pub fn layer(&self, level: u32, layer: u32) -> &[u8] {
        let len = self.level_len(level) / self.layers as usize;
        let start = len * layer as usize;
        &self.levels[level as usize][start..start + len]
    }

    /// True when `levels` runs down to 1×1.
    pub fn has_full_mip_chain(&self) -> bool {
        self.levels.len() as u32 == full_mip_count(self.width, self.height)
    }

    fn check_shape(&self) -> Result<(), DataError> {
        if self.width == 0 || self.height == 0 || self.layers == 0 {
            return Err(DataError::new(format!(
                "KTX2: texture size {}x{} with {} layers is empty",
                self.width, self.height, self.layers
            )));
        }
        let max_levels = full_mip_count(self.width, self.height);
        if self.levels.is_empty() || self.levels.len() as u32 > max_levels {
            return Err(DataError::new(format!(
                "KTX2: {} mip levels for a {}x{} texture (1 to {max_levels} allowed)",
                self.levels.len(),
                self.width,
                self.height
            )));
        }
        for (level, data) in self.levels.iter().enumerate() {
            let expected = self.level_len(level as u32);
            if data.len() != expected {
                return Err(DataError::new(format!(
                    "KTX2: mip level {level} holds {} bytes, {expected} expected",
                    data.len()
                )));
            }
        }
        Ok(())
    }

    /// Serialises to KTX 2.0 bytes, its levels as they are.
    pub fn to_bytes(&self) -> Result<Vec<u8>, DataError> {
        self.to_bytes_with(Supercompression::None)
    }

    /// Serialises to KTX 2.0 bytes, the levels supercompressed as `supercompression` says.
    pub fn to_bytes_with(&self, supercompression: Supercompression) -> Result<Vec<u8>, DataError> {
        self.check_shape()?;
        let stored: Vec<std::borrow::Cow<[u8]>> = match supercompression {
            Supercompression::None => self.levels.iter().map(|l| l.as_slice().into()).collect(),
            Supercompression::Zstd => self
                .levels
                .iter()
                .map(|l| {
                    let level = ruzstd::encoding::CompressionLevel::Fastest;
                    ruzstd::encoding::compress_to_vec(l.as_slice(), level).into()
                })
                .collect(),
        };
        // Supercompressed levels are byte-aligned (KTX 2.0, section 3.9.7).
        let alignment = match supercompression {
            Supercompression::None => 4,
            Supercompression::Zstd => 1,
        };
        let level_count = self.levels.len();
        let dfd = data_format_descriptor(self.format);
        let mut key_values = self.key_values.clone();
        key_values.entry("KTXwriter".to_owned()).or_insert_with(|| {
            format!("sketch-formats {}\0", env!("CARGO_PKG_VERSION")).into_bytes()
        });
        let kvd = key_value_data(&key_values)?;

        let dfd_offset = HEADER_LEN + level_count * LEVEL_INDEX_ENTRY_LEN;
        let kvd_offset = dfd_offset + dfd.len();
        let mut out = Vec::with_capacity(
            kvd_offset + kvd.len() + stored.iter().map(|l| l.len() + 4).sum::<usize>(),
        );
        out.extend_from_slice(&IDENTIFIER);
        for value in [
            self.format.vk_format(),
            1, // typeSize: 1-byte components
            self.width,
            self.height,
            0, // pixelDepth: 2D
            self.layers,
            1, // faceCount
            level_count as u32,
            supercompression.scheme(),
        ] {
            out.extend_from_slice(&value.to_le_bytes());
        }
        for value in [
            dfd_offset as u32,
            dfd.len() as u32,
            if kvd.is_empty() { 0 } else { kvd_offset as u32 },
            kvd.len() as u32,
        ] {
            out.extend_from_slice(&value.to_le_bytes());
        }
        out.extend_from_slice(&0u64.to_le_bytes()); // sgdByteOffset
        out.extend_from_slice(&0u64.to_le_bytes()); // sgdByteLength

        // Level data goes smallest level first; compute offsets before writing the index.
        let mut offsets = vec![0usize; level_count];
        let mut cursor = kvd_offset + kvd.len();
        for level in (0..level_count).rev() {
            cursor = cursor.next_multiple_of(alignment);
            offsets[level] = cursor;
            cursor += stored[level].len();
        }
        for (level, data) in stored.iter().enumerate() {
            out.extend_from_slice(&(offsets[level] as u64).to_le_bytes());
            out.extend_from_slice(&(data.len() as u64).to_le_bytes());
            out.extend_from_slice(&(self.levels[level].len() as u64).to_le_bytes());
        }
        out.extend_from_slice(&dfd);
        out.extend_from_slice(&kvd);
        for level in (0..level_count).rev() {
            out.resize(offsets[level], 0);
            out.extend_from_slice(&stored[level]);
        }
        Ok(out)
    }

    /// Parses KTX 2.0 bytes of one of the [`TexelFormat`]s, checking every offset and length,
    /// within the default [`Limits`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, DataError> {
        Self::from_bytes_within(bytes, &Limits::default())
    }

    /// [`Ktx2Texture::from_bytes`], refusing sizes and layer counts over `limits` before
    /// anything is allocated.
    pub fn from_bytes_within(bytes: &[u8], limits: &Limits) -> Result<Self, DataError> {
        let r = Reader(bytes);
        if bytes.len() < HEADER_LEN || bytes[..12] != IDENTIFIER {
            return Err(DataError::new(
                "not a KTX 2.0 file (bad identifier or too short)",
            ));
        }
        let vk_format = r.u32(12)?;
        let format = TexelFormat::from_vk_format(vk_format).ok_or_else(|| {
            DataError::new(format!(
                "KTX2: vkFormat {vk_format} is not one of R8/RG8/RGBA8 UNORM, RGBA8 SRGB"
            ))
        })?;
        let [type_size, width, height, depth, layers, faces, level_count, supercompression] =
            [16, 20, 24, 28, 32, 36, 40, 44].map(|o| r.u32(o).unwrap_or(0));
        if type_size != 1 {
            return Err(DataError::new(format!(
                "KTX2: typeSize {type_size}, 1 expected"
            )));
        }
        if depth != 0 || faces != 1 {
            return Err(DataError::new(format!(
                "KTX2: only 2D textures are supported (pixelDepth {depth}, faceCount {faces})"
            )));
        }
        let supercompression = match supercompression {
            0 => Supercompression::None,
            2 => Supercompression::Zstd,
            other => {
                return Err(DataError::new(format!(
                    "KTX2: supercompression scheme {other} is not supported (0, none, and 2, Zstandard, are)"
                )))
            }
        };
        if level_count == 0 {
            return Err(DataError::new(
                "KTX2: levelCount 0 (mips to be generated) is not supported",
            ));
        }
        let layers = layers.max(1);
        let size = limits.max_texture_size as u64;
        Limits::check("KTX2: pixelWidth", width as u64, size, "max_texture_size")?;
        Limits::check("KTX2: pixelHeight", height as u64, size, "max_texture_size")?;
        let max_layers = limits.max_texture_layers as u64;
        Limits::check(
            "KTX2: layerCount",
            layers as u64,
            max_layers,
            "max_texture_layers",
        )?;
        let kvd_offset = r.u32(56)? as usize;
        let kvd_len = r.u32(60)? as usize;
        let mut texture = Ktx2Texture {
            format,
            width,
            height,
            layers,
            levels: Vec::new(),
            key_values: parse_key_value_data(r.slice(kvd_offset, kvd_len)?)?,
        };
        if level_count > full_mip_count(width, height) {
            return Err(DataError::new(format!(
                "KTX2: {level_count} mip levels for a {width}x{height} texture"
            )));
        }
        for level in 0..level_count {
            let entry = HEADER_LEN + level as usize * LEVEL_INDEX_ENTRY_LEN;
            let offset = r.u64(entry)?;
            let length = r.u64(entry + 8)?;
            let uncompressed = r.u64(entry + 16)?;
            let expected = texture.level_len(level);
            let stored = match supercompression {
                Supercompression::None => length,
                Supercompression::Zstd => uncompressed,
            };
            if stored != expected as u64 {
                return Err(DataError::new(format!(
                    "KTX2: mip level {level} is {stored} bytes, {expected} expected"
                )));
            }
            let data = r.slice(
                usize::try_from(offset).unwrap_or(usize::MAX),
                usize::try_from(length).unwrap_or(usize::MAX),
            )?;
            texture.levels.push(match supercompression {
                Supercompression::None => data.to_vec(),
                Supercompression::Zstd => inflate(data, expected)
                    .map_err(|e| DataError::new(format!("KTX2: mip level {level}: {e}")))?,
            });
        }
        Ok(texture)
    }
}

/// Zstandard `data` that must inflate to exactly `expected` bytes (checked against the level's
/// size before this is called, so the output is bounded by what the texture's shape allows).
fn inflate(data: &[u8], expected: usize) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let decoder = ruzstd::decoding::StreamingDecoder::new(data)
        .map_err(|e| format!("not a Zstandard frame ({e})"))?;
    let mut out = Vec::with_capacity(expected);
    decoder
        .take(expected as u64 + 1)
        .read_to_end(&mut out)
        .map_err(|e| format!("Zstandard data does not decode ({e})"))?;
    if out.len() > expected {
        return Err(format!(
            "Zstandard data inflates to more than the {expected} bytes expected"
        ));
    }
    if out.len() < expected {
        return Err(format!(
            "Zstandard data inflates to {} bytes, {expected} expected",
            out.len()
        ));
    }
    Ok(out)
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn slice(&self, offset: usize, len: usize) -> Result<&[u8], DataError> {
        offset
            .checked_add(len)
            .and_then(|end| self.0.get(offset..end))
            .ok_or_else(|| {
                DataError::new(format!(
                    "KTX2: truncated ({} bytes, data needed at {offset}..{})",
                    self.0.len(),
                    offset.saturating_add(len)
                ))
            })
    }
    fn u32(&self, offset: usize) -> Result<u32, DataError> {
        Ok(u32::from_le_bytes(
            self.slice(offset, 4)?.try_into().unwrap_or_default(),
        ))
    }
    fn u64(&self, offset: usize) -> Result<u64, DataError> {
        Ok(u64::from_le_bytes(
            self.slice(offset, 8)?.try_into().unwrap_or_default(),
        ))
    }
}

/// The basic DFD block (Khronos Data Format 1.3, section 5) for an 8-bit-per-channel format.
fn data_format_descriptor(format: TexelFormat) -> Vec<u8> {
    const KHR_DF_MODEL_RGBSDA: u32 = 1;
    const KHR_DF_PRIMARIES_BT709: u32 = 1;
    const KHR_DF_TRANSFER_LINEAR: u32 = 1;
    const KHR_DF_TRANSFER_SRGB: u32 = 2;
    const KHR_DF_SAMPLE_DATATYPE_LINEAR: u32 = 0x10;
    const ALPHA_CHANNEL: u32 = 15;

    let channels = format.bytes_per_texel() as u32;
    let block_size = 24 + 16 * channels;
    let transfer = if format.is_srgb() {
        KHR_DF_TRANSFER_SRGB
    } else {
        KHR_DF_TRANSFER_LINEAR
    };
    let mut words = vec![
        4 + block_size,                                                         // dfdTotalSize
        0,                      // vendorId 0 (Khronos), descriptorType 0 (basic)
        2 | (block_size << 16), // versionNumber 2, descriptorBlockSize
        KHR_DF_MODEL_RGBSDA | (KHR_DF_PRIMARIES_BT709 << 8) | (transfer << 16), // flags 0
        0,                      // texelBlockDimension 1x1x1x1 (stored minus one)
        channels,               // bytesPlane0
        0,                      // bytesPlane4..7
    ];
    for channel in 0..channels {
        let is_alpha = channels == 4 && channel == 3;
        let mut channel_type = if is_alpha { ALPHA_CHANNEL } else { channel };
        if is_alpha && format.is_srgb() {
            channel_type |= KHR_DF_SAMPLE_DATATYPE_LINEAR;
        }
        words.push((channel * 8) | (7 << 16) | (channel_type << 24)); // bitOffset, bitLength-1
        words.push(0); // samplePosition0..3
        words.push(0); // sampleLower
        words.push(255); // sampleUpper
    }
    words.into_iter().flat_map(u32::to_le_bytes).collect()
}

/// Key/value data: entries sorted by key, each `length, key NUL value`, padded to 4 bytes.
fn key_value_data(entries: &BTreeMap<String, Vec<u8>>) -> Result<Vec<u8>, DataError> {
    let mut out = Vec::new();
    for (key, value) in entries {
        if key.is_empty() || key.as_bytes().contains(&0) {
            return Err(DataError::new(format!(
                "KTX2: invalid metadata key {key:?}"
            )));
        }
        let len = key.len() + 1 + value.len();
        out.extend_from_slice(&(len as u32).to_le_bytes());
        out.extend_from_slice(key.as_bytes());
        out.push(0);
        out.extend_from_slice(value);
        out.resize(out.len().next_multiple_of(4), 0);
    }
    Ok(out)
}

fn parse_key_value_data(mut bytes: &[u8]) -> Result<BTreeMap<String, Vec<u8>>, DataError> {
    let mut entries = BTreeMap::new();
    while bytes.len() >= 4 {
        let len = u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as usize;
        let entry = 4usize
            .checked_add(len)
            .and_then(|end| bytes.get(4..end))
            .ok_or_else(|| DataError::new("KTX2: key/value entry runs past the data"))?;
        let nul = entry
            .iter()
            .position(|&b| b == 0)
            .ok_or_else(|| DataError::new("KTX2: key/value entry without a NUL after the key"))?;
        let key = std::str::from_utf8(&entry[..nul])
            .map_err(|_| DataError::new("KTX2: key/value key is not UTF-8"))?;
        // What the writer refuses, the reader refuses too, so that whatever reads writes back.
        if key.is_empty() {
            return Err(DataError::new("KTX2: key/value entry with an empty key"));
        }
        if entries
            .insert(key.to_owned(), entry[nul + 1..].to_vec())
            .is_some()
        {
            return Err(DataError::new(format!(
                "KTX2: key/value key {key:?} appears twice"
            )));
        }
        let padded = (4 + len).next_multiple_of(4);
        bytes = bytes.get(padded..).unwrap_or_default();
    }
    Ok(entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(format: TexelFormat, width: u32, height: u32, layers: u32) -> Ktx2Texture {
        let mut texture = Ktx2Texture {
            format,
            width,
            height,
            layers,
            levels: Vec::new(),
            key_values: BTreeMap::from([("SKETCHparams".to_owned(), b"{\"a\":1}\0".to_vec())]),
        };
        for level in 0..full_mip_count(width, height) {
            let len = texture.level_len(level);
            texture.levels.push(
                (0..len)
                    .map(|i| (i * 7 + level as usize * 13) as u8)
                    .collect(),
            );
        }
        texture
    }

    #[test]
    fn round_trip_is_exact_for_every_format() {
        for format in [
            TexelFormat::R8Unorm,
            TexelFormat::Rg8Unorm,
            TexelFormat::Rgba8Unorm,
            TexelFormat::Rgba8Srgb,
        ] {
            let texture = sample(format, 16, 8, 3);
            let bytes = texture.to_bytes().unwrap();
            let mut back = Ktx2Texture::from_bytes(&bytes).unwrap();
            assert!(back.key_values.remove("KTXwriter").is_some());
            assert_eq!(back, texture, "{format:?}");
        }
    }

    #[test]
    fn the_ktx2_crate_reads_our_files() {
        let texture = sample(TexelFormat::R8Unorm, 32, 32, 8);
        let bytes = texture.to_bytes().unwrap();
        let reader = ktx2::Reader::new(&bytes[..]).expect("ktx2 crate rejects our file");
        let header = reader.header();
        assert_eq!(header.format, Some(ktx2::Format::R8_UNORM));
        assert_eq!(header.pixel_width, 32);
        assert_eq!(header.layer_count, 8);
        assert_eq!(header.level_count, 6);
        let levels: Vec<_> = reader.levels().collect();
        assert_eq!(levels.len(), 6);
        for (i, level) in levels.iter().enumerate() {
            assert_eq!(level.data, &texture.levels[i][..], "level {i}");
        }
        let dfd = reader.dfd_blocks().next().expect("a DFD block");
        assert_eq!(dfd.header.vendor_id, 0);
        let keys: Vec<_> = reader.key_value_data().map(|(k, _)| k.to_owned()).collect();
        assert_eq!(keys, ["KTXwriter", "SKETCHparams"]);
    }

    #[test]
    fn truncated_and_foreign_bytes_are_errors_not_panics() {
        let bytes = sample(TexelFormat::Rgba8Unorm, 8, 8, 2).to_bytes().unwrap();
        for cut in [0, 11, 12, 60, 100, bytes.len() - 1] {
            assert!(
                Ktx2Texture::from_bytes(&bytes[..cut]).is_err(),
                "cut at {cut}"
            );
        }
        assert!(Ktx2Texture::from_bytes(b"\x89PNG\r\n\x1a\nxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx").is_err());
    }

    #[test]
    fn levels_are_stored_smallest_first_and_aligned() {
        let bytes = sample(TexelFormat::R8Unorm, 8, 4, 1).to_bytes().unwrap();
        let r = Reader(&bytes);
        let offsets: Vec<u64> = (0..4)
            .map(|l| r.u64(HEADER_LEN + l * 24).unwrap())
            .collect();
        assert!(offsets.windows(2).all(|w| w[0] > w[1]), "{offsets:?}");
        assert!(offsets.iter().all(|o| o % 4 == 0));
    }

    #[test]
    fn zstd_supercompressed_files_round_trip_and_the_ktx2_crate_inflates_them() {
        for format in [TexelFormat::R8Unorm, TexelFormat::Rgba8Srgb] {
            let texture = sample(format, 32, 16, 3);
            let bytes = texture.to_bytes_with(Supercompression::Zstd).unwrap();
            assert!(
                bytes.len() < texture.to_bytes().unwrap().len() / 2,
                "compressed"
            );
            let mut back = Ktx2Texture::from_bytes(&bytes).unwrap();
            back.key_values.remove("KTXwriter");
            assert_eq!(back, texture, "{format:?}");

            // An independent reader sees scheme 2 and levels that inflate to ours.
            let reader = ktx2::Reader::new(&bytes[..]).expect("ktx2 crate rejects our file");
            let header = reader.header();
            assert_eq!(
                header.supercompression_scheme,
                Some(ktx2::SupercompressionScheme::Zstandard)
            );
            for (i, level) in reader.levels().enumerate() {
                assert_eq!(
                    level.uncompressed_byte_length,
                    texture.levels[i].len() as u64
                );
                let mut inflated = Vec::new();
                std::io::Read::read_to_end(
                    &mut ruzstd::decoding::StreamingDecoder::new(level.data).unwrap(),
                    &mut inflated,
                )
                .unwrap();
                assert_eq!(inflated, texture.levels[i], "level {i}");
            }
        }
    }

    #[test]
    fn zstd_levels_that_do_not_inflate_to_their_size_are_errors() {
        let texture = sample(TexelFormat::R8Unorm, 16, 16, 2);
        let bytes = texture.to_bytes_with(Supercompression::Zstd).unwrap();
        let r = Reader(&bytes);
        let base = HEADER_LEN; // level 0's index entry
        let (offset, length) = (
            r.u64(base).unwrap() as usize,
            r.u64(base + 8).unwrap() as usize,
        );
        // A declared size other than the level's is refused before anything is inflated.
        let mut declared = bytes.clone();
        declared[base + 16..base + 24].copy_from_slice(&(1u64 << 40).to_le_bytes());
        let err = Ktx2Texture::from_bytes(&declared).unwrap_err().to_string();
        assert!(err.contains("mip level 0"), "{err}");
        // Level 0 holding level 1's (smaller) stream: it inflates short.
        let one = r.u64(base + 24).unwrap() as usize;
        let one_len = r.u64(base + 32).unwrap() as usize;
        let mut swapped = bytes.clone();
        swapped[base..base + 8].copy_from_slice(&(one as u64).to_le_bytes());
        swapped[base + 8..base + 16].copy_from_slice(&(one_len as u64).to_le_bytes());
        let err = Ktx2Texture::from_bytes(&swapped).unwrap_err().to_string();
        assert!(err.contains("inflates to"), "{err}");
        // Garbage where the stream was.
        let mut garbage = bytes.clone();
        garbage[offset..offset + length].fill(0x55);
        assert!(Ktx2Texture::from_bytes(&garbage).is_err());
        // Every truncation is an error, not a panic.
        for cut in (0..bytes.len()).step_by(7) {
            assert!(
                Ktx2Texture::from_bytes(&bytes[..cut]).is_err(),
                "cut at {cut}"
            );
        }
    }

    #[test]
    fn full_mip_counts() {
        assert_eq!(full_mip_count(1024, 1024), 11);
        assert_eq!(full_mip_count(16, 8), 5);
        assert_eq!(full_mip_count(1, 1), 1);
        assert_eq!(mip_size(16, 8, 4), (1, 1));
    }
}
