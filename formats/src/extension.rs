//! Serde types of the `SKETCH_pencil` glTF extension (see `formats/SPEC.md`).

use serde::{Deserialize, Serialize};

/// Name of the vendor extension, as it appears in `extensionsUsed` and `extensions` objects.
pub const EXTENSION_NAME: &str = "SKETCH_pencil";
/// Version of this contract. A reader accepts exactly this version; any change that an older
/// reader would misread increments it.
pub const FORMAT_VERSION: u32 = 1;

/// Per-vertex attribute names (glTF requires application-specific names to start with `_`).
pub const DIRECTION_ATTRIBUTE: &str = "_SKETCH_DIRECTION";
pub const CURVATURES_ATTRIBUTE: &str = "_SKETCH_CURVATURES";
pub const WEIGHT_ATTRIBUTE: &str = "_SKETCH_WEIGHT";

/// The root `extensions.SKETCH_pencil` object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct RootExtension {
    pub format_version: u32,
    /// Tool and version that baked the file.
    pub generator: String,
    pub source: SourceInfo,
    /// Every parameter the bake used, as the bake's parameter file spells them.
    pub bake_parameters: serde_json::Value,
    pub tam: TonalArtMap,
    pub paper: Paper,
}

/// Where the baked data came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct SourceInfo {
    /// File name of the source mesh (no directories).
    pub name: String,
    /// BLAKE3 hash of the source file's bytes, 64 lowercase hex digits.
    pub blake3: String,
}

/// The tonal art map: a KTX2 R8 2D array, layer 0 the lightest tone, with a full mip chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct TonalArtMap {
    pub texture: TextureSource,
    /// Mean brightness (0 black … 1 white) of each layer, non-increasing, one per layer.
    pub tones: Vec<f32>,
}

/// Paper textures, each a single-layer KTX2 2D array with a full mip chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Paper {
    /// RGBA8 sRGB: the paper's colour.
    pub albedo: TextureSource,
    /// RGBA8 linear: R, G, B = tangent-space normal mapped from [-1, 1] to [0, 255]; A = height.
    pub relief: TextureSource,
}

/// A KTX2 file, embedded (a bufferView of this glTF) or beside it (a relative URI).
/// Exactly one of the two fields is present.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct TextureSource {
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub buffer_view: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub uri: Option<String>,
}

/// Which principal direction `_SKETCH_DIRECTION` follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum PrincipalDirection {
    /// Direction of the largest normal curvature k1 (across a cylinder's axis).
    Maximum,
    /// Direction of the smallest normal curvature k2 (along a cylinder's axis).
    Minimum,
}

/// The `extensions.SKETCH_pencil` object of one mesh primitive.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct PrimitiveExtension {
    /// Attribute name of the VEC3 float unit stroke direction (model space, tangent to the surface).
    pub direction: String,
    pub principal_direction: PrincipalDirection,
    /// Attribute name of the VEC2 float principal curvatures (k1 ≥ k2, 1/model units).
    pub curvatures: String,
    /// Attribute name of the SCALAR float confidence weight in [0, 1].
    pub weight: String,
    /// The corner colouring the runtime draws with (SPEC 3.3); optional, later in version 1.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub corners: Option<CornerAccessors>,
}

/// The accessors (not vertex attributes) of a primitive's corner colouring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct CornerAccessors {
    /// UNSIGNED_BYTE SCALAR, one per vertex: the colours it is drawn in, as bits 0 to 2.
    pub vertex_colours: usize,
    /// UNSIGNED_BYTE SCALAR, one per triangle: its corners' colours, as a permutation index.
    pub triangle_colours: usize,
}

impl Default for PrimitiveExtension {
    fn default() -> Self {
        PrimitiveExtension {
            direction: DIRECTION_ATTRIBUTE.to_owned(),
            principal_direction: PrincipalDirection::Maximum,
            curvatures: CURVATURES_ATTRIBUTE.to_owned(),
            weight: WEIGHT_ATTRIBUTE.to_owned(),
            corners: None,
        }
    }
}
