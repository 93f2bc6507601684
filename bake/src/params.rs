//! Parameters of every bake stage, read from a TOML file. Every key is optional.
//!
//! [`DEFAULT_CONFIG`] is the documented parameter file that `--print-default-config` prints; a test
//! checks that it parses to exactly [`Params::default`], so the text and the code cannot drift apart.

use crate::BakeError;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub weld: WeldParams,
    pub output: OutputParams,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WeldParams {
    /// Merge distance, relative to the bounding-box diagonal of the mesh.
    pub tolerance: f64,
}

impl Default for WeldParams {
    fn default() -> Self {
        WeldParams { tolerance: 1e-6 }
    }
}

/// The container (GLB or glTF + bin) follows the output file's extension.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputParams {
    pub tam: TamPlacement,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TamPlacement {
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

[output]
# The container follows the output's extension: .glb is one binary file, .gltf a JSON file with a
# .bin beside it.
# Where the tonal art map goes. "embedded": inside the glTF's buffer.
# "sidecar": a .ktx2 file beside the output, which several models can share.
tam = "embedded"
"#;

impl Params {
    /// Reads a parameter file; an unknown key or a bad value is an error naming file, key and line.
    pub fn from_file(path: &Path) -> Result<Self, BakeError> {
        let text = std::fs::read_to_string(path).map_err(|e| BakeError::Config {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        Self::from_toml(&text).map_err(|message| BakeError::Config {
            path: path.to_owned(),
            message,
        })
    }

    pub fn from_toml(text: &str) -> Result<Self, String> {
        let params: Params =
            toml::from_str(text).map_err(|e| e.to_string().trim().replace('\n', " "))?;
        params.validate()?;
        Ok(params)
    }

    fn validate(&self) -> Result<(), String> {
        if !(self.weld.tolerance >= 0.0 && self.weld.tolerance < 0.1) {
            return Err(format!(
                "weld.tolerance = {} is outside [0, 0.1) (it is relative to the bounding-box diagonal)",
                self.weld.tolerance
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
    }
}
