//! Parameters of every bake stage, read from a TOML file. Every key is optional.
//!
//! [`DEFAULT_CONFIG`] is the documented parameter file that `--print-default-config` prints; a test
//! checks that it parses to exactly [`Params::default`], so the text and the code cannot drift apart.

use crate::curvature::CurvatureParams;
use crate::field::FieldParams;
use crate::lines::LinesParams;
use crate::tam::{PaperParams, TamParams};
use crate::BakeError;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub weld: WeldParams,
    pub curvature: CurvatureParams,
    pub field: FieldParams,
    pub lines: LinesParams,
    pub tam: TamParams,
    pub paper: PaperParams,
    pub output: OutputParams,
    /// How source files are read. Not written into outputs: it says where this machine keeps
    /// files and how far it trusts them, not how the output was made.
    #[serde(skip_serializing)]
    pub input: InputParams,
}

/// What a source file may make the bake read (see `sketch_formats::ReadPolicy`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InputParams {
    /// A folder that files named by a source (glTF buffers, images) may lie under besides the
    /// source's own folder; relative to the parameter file. `--asset-root` sets it too.
    pub asset_root: Option<std::path::PathBuf>,
    pub limits: sketch_formats::Limits,
}

impl InputParams {
    pub fn policy(&self) -> sketch_formats::ReadPolicy {
        sketch_formats::ReadPolicy {
            asset_root: self.asset_root.clone(),
            limits: self.limits.clone(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WeldParams {
    /// Merge distance, relative to the bounding-box diagonal of the mesh.
    pub tolerance: f64,
    /// Degrees: normals computed for an OBJ or PLY without them are smooth only across edges
    /// whose faces meet at less than this.
    pub crease_angle: f32,
}

impl Default for WeldParams {
    fn default() -> Self {
        WeldParams {
            tolerance: 1e-6,
            crease_angle: 30.0,
        }
    }
}

/// The container (GLB or glTF + bin) follows the output file's extension.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputParams {
    pub tam: Placement,
    pub paper: Placement,
    pub supercompression: sketch_formats::Supercompression,
}

/// Where a style texture goes: into each output, or one shared file beside the outputs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Placement {
    #[default]
    Embedded,
    Sidecar,
}

/// The parameter file with every key at its default, and what each one means.
pub const DEFAULT_CONFIG: &str = r#"# sketch-bake parameter file.
# Every key is optional: a missing key takes the default shown here. Unknown keys are an error.

[weld]
# Vertices closer than this are merged into one before curvature is computed, so that a mesh split
# at UV or normal seams is treated as the one surface it is. Relative to the bounding-box diagonal
# of each mesh. Results are mapped back to every original vertex: the output keeps the source's
# vertices, seams included.
tolerance = 1e-6
# Degrees. An OBJ or PLY without normals gets normals smoothed across its edges except its creases,
# so CAD parts keep them: a vertex on a crease is written once per side. A crease is an edge whose
# faces meet at this angle or more (Blender's auto smooth) and that stands out from the faces beside
# it (their other edges bend by at most a third as much, or are creases too, and one of them is
# that flat): the steep edges of a coarse scan lie among edges nearly as steep and stay smooth (the
# bundled bunny splits 35 of its 1,839 vertices, the dragon 289 of 5,205). 180 smooths across
# every edge; 0 shades every face flat. A glTF without normals is shaded flat over its own vertices
# (glTF 2.0, 3.7.2.1), whatever this says.
crease_angle = 30.0

# Principal curvature directions of the welded surface.
[curvature]
# "jet": a cubic height function fitted around each vertex (accurate on irregular meshes; the
# default). "sphere": the thesis's normal-cycle tensor over a ball (eq. 2.3). "rings": the thesis's
# edge traversal (eq. 2.4).
estimator = "jet"
# jet: rings of neighbours in the fit (more are taken where these hold too few points).
jet_rings = 2
# sphere: radius of the ball, in mean edge lengths.
sphere_radius = 2.0
# rings: number of edge steps.
rings = 2
# Confidence of a direction = (1 - exp(-bending * flat_radius * diagonal)) * |k1 - k2| / (|k1| + |k2|),
# bending = sum |dihedral| / sum |edge| of the edges used (about the curvature, so independent of
# the mesh's resolution), diagonal = the bounding box's; the surface counts as clearly curved once
# its radius of curvature is well below flat_radius * diagonal. The weight is 0 on flat parts and
# at umbilics, near 1 where the surface clearly bends one way.
flat_radius = 0.25

# The stroke field: the maximum-curvature directions as a line field (d and -d are one stroke),
# smoothed where the confidence is low.
[field]
# "global": the smoothest field that follows confident directions, one sparse solve (Knoppel et
# al. 2013). "thesis": the thesis's local iteration. "none": the raw directions.
smoothing = "global"
# global: how strongly confident vertices keep their direction against smoothness.
alignment = 1.0
# thesis: number of iterations.
iterations = 30
# global: the linear solver. "conjugate-gradient": preconditioned conjugate gradients, linear in
# the mesh size. "cholesky": sparse Cholesky, exact but slower beyond ~100k vertices.
solver = "conjugate-gradient"
# conjugate-gradient: stop when the relative residual |b - Az| / |b| falls below this (1e-5: on
# the test meshes the directions then lie within 0.11 degrees of the exact solve's, and within
# 0.02 at nine in ten vertices)...
tolerance = 1e-5
# ...or after this many iterations.
max_iterations = 2000
# Flat regions (the planar faces of CAD parts), where the curvature gives no direction and the
# smoothed field wanders: triangles whose normals stay within flat_angle degrees of a seed's form a
# region, and every region of at least flat_min_area of the mesh's area is hatched with straight
# parallel strokes at one direction in its plane (model space: the same from every view). A
# vertex all of whose triangles lie in one region takes its direction; the others keep the field,
# so strokes turn smoothly into curved neighbours. flat_angle = 0 turns this off.
flat_angle = 2.0
flat_min_area = 0.005
# "field": the region's mean field direction (strokes continue those of the faces around it), or
# its longest edge where the field there has no direction. "longest-edge": along the region's
# longest border edge.
flat_direction = "field"

# Feature lines for technical drawing (formats/SPEC.md section 5): on the welded surface, the edges
# whose faces meet at crease_angle or more (creases), the edges of one face (open borders) and the
# edges between two primitives of a mesh (parts), each chained into polylines that end at corners
# turning more than 60 degrees and where three or more lines meet. The runtime draws them by role.
[lines]
enabled = true
# Degrees.
crease_angle = 30.0

# The tonal art map (TAM): tone levels of pencil hatching from white paper to the darkest, each with
# a full mip chain, every stroke of a lighter level also in every darker one and every finer mip.
[tam]
# Seed of every random choice: the same seed and parameters give the same bytes.
seed = 1
# Width and height of the finest level in pixels (a power of two). The runtime samples about one
# texel per screen pixel, so 512 serves strokes drawn up to 512 px per tile (the runtime's default
# stroke_scale is 384); 1024 is sharper for larger strokes, and 4x the work and the file size.
size = 512
# Target mean brightness of each tone level, lightest first (1 = white paper). Each level is
# hatched until it reaches its target within 0.01, at every mip level.
tones = [1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3]
# Smallest mip level that gets strokes of its own; smaller ones are averaged down from it.
smallest_drawn = 32
# First tone level (0-based) that also gets strokes across the reference direction
# (cross-hatching); a number >= the number of tones turns it off.
cross_hatch_from = 7

# One pencil stroke. Strokes run along the texture's +u axis (the reference direction the runtime
# turns onto the surface's curvature direction), with a small random deviation.
[tam.stroke]
# Width in pixels, the same at every mip level, so strokes keep their width on screen.
width = 1.6
# Length as a fraction of the tile, and its random variation (fraction of the length).
length = 0.32
length_jitter = 0.35
# Largest deviation from the reference direction, in degrees.
angle_jitter_degrees = 6.0
# Largest bend: the curve's sagitta as a fraction of its length.
bend = 0.015
# Fractions of the stroke over which the pressure rises as the pencil lands and falls as it lifts.
land = 0.12
lift = 0.3
# Each stroke's pressure is drawn in [min_pressure, 1].
min_pressure = 0.55
# Brightness of the pencil: the colour of one full-pressure stroke, 0 black ... 1 white.
brightness = 0.35
# Hardness, 0 soft ... 1 hard: how much of the paper's tooth shows through the graphite.
hardness = 0.45
# Size of the graphite grain in pixels.
grain_size = 1.3

# Lee et al.'s capped darkness (thesis eq. 2.1, 2.2): a stroke of colour c_s changes a pixel c_t to
# c_t - mu_b * c_a with c_a = c_t * (1 - c_s); where c_t > white_threshold, c_a is first scaled by mu_w.
# Repeated strokes darken ever less; paper that is still white resists the first strokes.
[tam.darkness]
mu_b = 0.4
mu_w = 0.5
white_threshold = 0.95

# The paper (thesis 2.4.2): albedo, and a height map with the normal map derived from it; all tile.
[paper]
seed = 7
# Width and height in pixels (a power of two); ignored when an image or height map is given.
size = 512
# Colour of the paper, sRGB in [0, 1].
color = [0.96, 0.945, 0.91]
# Size of the paper's coarsest bumps in pixels, and the number of fibres on one tile.
tooth_size = 3.0
fibres = 900
# How much the height darkens the colour in the valleys (0: flat colour).
shading = 0.08
# Steepness of the normal map.
relief = 2.0
# Your own paper instead of the generated one: an albedo image (PNG) and/or a height map (PNG grey,
# or EXR for float heights: its Y channel, else R). Square, power of two; relative paths are
# relative to this file. Without a height map, the image's brightness is used as height.
# image = "paper.png"
# height_map = "paper-height.exr"

[output]
# The container follows the output's extension: .glb is one binary file, .gltf a JSON file with a
# .bin beside it.
# Where the tonal art map goes. "embedded": inside the glTF's buffer.
# "sidecar": a .ktx2 file beside the output, which several models can share.
tam = "embedded"
# Where the paper's two textures (albedo and relief) go, as for the TAM: "embedded", or
# "sidecar" (paper-albedo-<hash>.ktx2 and paper-relief-<hash>.ktx2 beside the output, or at a
# batch's root).
paper = "embedded"
# How the KTX2 textures (the TAM, embedded or sidecar, and the paper) store their mip levels.
# "none": as they are, which every KTX2 reader and every version of sketch-runtime reads.
# "zstd": each level compressed with Zstandard (KTX2 supercompression scheme 2), read by this
# sketch-runtime and by KTX-Software (ktx, libktx); a quarter fewer bytes for a small model (the
# textures' graphite grain is noise), nothing for a large one's geometry.
supercompression = "none"

# What a source file may make the bake read. A glTF names other files (buffers, images): each must
# be a relative URI inside the source's own folder (no absolute paths, no file: or other URLs, no
# "..", no symbolic link, that leads out of it), and a regular file (no device, FIFO or socket).
[input]
# A folder the named files may also lie under, for pipelines that keep shared buffers or textures
# above their models; relative to this file. --asset-root sets it on the command line.
# asset_root = "../shared"

# Upper bounds on what one file may declare, checked before anything of that size is allocated.
# Raise them only for files you trust.
[input.limits]
# Bytes of one source file and of one glTF buffer (4 GiB).
max_file_bytes = 4294967296
# Bytes of one image that a glTF names (256 MiB).
max_image_bytes = 268435456
# Vertices, indices or faces in one accessor or one PLY element.
max_elements = 200000000
# Nodes of one glTF.
max_nodes = 1000000
# Meshes of one glTF, and primitives of all its meshes together.
max_meshes = 1000000
# Accessors of one glTF.
max_accessors = 4000000
# Images (and buffers) of one glTF.
max_images = 100000
# Width and height of one KTX2 texture, and its array layers.
max_texture_size = 16384
max_texture_layers = 256
"#;

/// Where a run's parameters come from: the parameter file (read again by a watch session each
/// time it changes) and what the command line sets over it.
#[derive(Debug, Clone, Default)]
pub struct ParamsSource {
    pub config: Option<std::path::PathBuf>,
    /// `--asset-root`, over `[input] asset_root`.
    pub asset_root: Option<std::path::PathBuf>,
}

impl ParamsSource {
    pub fn load(&self) -> Result<Params, BakeError> {
        let mut params = Params::load(self.config.as_deref())?;
        if let Some(dir) = &self.asset_root {
            params.input.asset_root = Some(dir.clone());
        }
        Ok(params)
    }
}

impl Params {
    /// The parameters of a run: from the file when one is given, else the defaults.
    pub fn load(config: Option<&Path>) -> Result<Self, BakeError> {
        config.map_or_else(|| Ok(Params::default()), Params::from_file)
    }

    /// Reads a parameter file; an unknown key or a bad value is an error naming file, key and line.
    pub fn from_file(path: &Path) -> Result<Self, BakeError> {
        let text = std::fs::read_to_string(path).map_err(|e| BakeError::Config {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        let mut params = Self::from_toml(&text).map_err(|message| BakeError::Config {
            path: path.to_owned(),
            message,
        })?;
        // Paths in the file are relative to the file.
        let dir = path.parent().unwrap_or(Path::new("."));
        let files = [
            &mut params.paper.image,
            &mut params.paper.height_map,
            &mut params.input.asset_root,
        ];
        for file in files.into_iter().flatten() {
            if file.is_relative() {
                *file = dir.join(&*file);
            }
        }
        Ok(params)
    }

    pub fn from_toml(text: &str) -> Result<Self, String> {
        let params: Params =
            toml::from_str(text).map_err(|e| e.to_string().trim().replace('\n', " "))?;
        params.validate()?;
        Ok(params)
    }

    fn validate(&self) -> Result<(), String> {
        self.curvature.validate()?;
        self.field.validate()?;
        self.tam.validate()?;
        self.paper.validate()?;
        if !(self.weld.tolerance >= 0.0 && self.weld.tolerance < 0.1) {
            return Err(format!(
                "weld.tolerance = {} is outside [0, 0.1) (it is relative to the bounding-box diagonal)",
                self.weld.tolerance
            ));
        }
        if !(0.0..=180.0).contains(&self.weld.crease_angle) {
            return Err(format!(
                "weld.crease_angle = {} is outside [0, 180] degrees",
                self.weld.crease_angle
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_documented_file_is_exactly_the_defaults() {
        assert_eq!(
            Params::from_toml(DEFAULT_CONFIG).unwrap(),
            Params::default()
        );
    }

    #[test]
    fn the_documented_file_names_every_parameter() {
        let table: toml::Table =
            toml::from_str(&toml::to_string(&Params::default()).unwrap()).unwrap();
        let documented: toml::Table = toml::from_str(DEFAULT_CONFIG).unwrap();
        for (section, keys) in &table {
            for key in keys.as_table().unwrap().keys() {
                assert!(
                    documented[section].get(key).is_some(),
                    "{section}.{key} is not documented"
                );
            }
        }
        // [input] is not serialised into outputs, so its limits are checked on their own.
        let limits: toml::Table =
            toml::from_str(&toml::to_string(&sketch_formats::Limits::default()).unwrap()).unwrap();
        for key in limits.keys() {
            assert!(
                documented["input"]["limits"].get(key).is_some(),
                "input.limits.{key} is not documented"
            );
        }
    }

    #[test]
    fn unknown_keys_are_named() {
        let err = Params::from_toml("[weld]\ntolerence = 1e-5\n").unwrap_err();
        assert!(err.contains("tolerence"), "{err}");
        let err = Params::from_toml("[curvatur]\n").unwrap_err();
        assert!(err.contains("curvatur"), "{err}");
    }

    #[test]
    fn bad_values_are_rejected() {
        assert!(Params::from_toml("[weld]\ntolerance = -1.0\n").is_err());
        assert!(Params::from_toml("[output]\ntam = \"inline\"\n").is_err());
        assert!(Params::from_toml("[tam]\nsize = 1000\n").is_err());
        assert!(Params::from_toml("[paper]\nsize = 100\n").is_err());
        assert!(Params::from_toml("[tam]\ntones = [0.5, 0.9]\n").is_err());
        let err = Params::from_toml("[tam.stroke]\nwidht = 2.0\n").unwrap_err();
        assert!(err.contains("widht"), "{err}");
    }
}
