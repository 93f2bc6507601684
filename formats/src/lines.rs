//! Feature lines (SPEC section 5): the edges a technical drawing needs (creases, open borders,
//! the borders between parts), baked per mesh as polylines that a renderer can dash and texture
//! along their length. Optional: an asset without them is drawn without them.

use crate::{DataError, GltfDocument};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// The version of the `featureLines` object this crate writes and reads. A reader skips an
/// object of another version (the lines are optional), so a change an older reader would
/// misread increments it without touching `FORMAT_VERSION`.
pub const FEATURE_LINES_VERSION: u32 = 1;

/// What a feature line stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum LineRole {
    /// An edge whose two faces meet at the crease angle or more.
    Crease,
    /// An edge of one face only: a hole or an open border.
    Boundary,
    /// An edge between faces of two primitives (two materials, or two parts of one mesh).
    Part,
}

impl LineRole {
    pub const ALL: [LineRole; 3] = [LineRole::Crease, LineRole::Boundary, LineRole::Part];

    pub fn name(self) -> &'static str {
        match self {
            LineRole::Crease => "crease",
            LineRole::Boundary => "boundary",
            LineRole::Part => "part",
        }
    }
}

/// The polylines of one role on one mesh, in the mesh's own coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct LineSet {
    pub role: LineRole,
    /// The chains' vertices, chain after chain; a vertex where chains meet is repeated in each,
    /// and a closed chain ends on a copy of its first vertex.
    pub positions: Vec<[f32; 3]>,
    /// Each vertex's distance along its chain from the chain's first vertex (mesh units).
    pub arc_lengths: Vec<f32>,
    /// The segments, as pairs of indices into `positions`, each chain's in order.
    pub segments: Vec<[u32; 2]>,
}

impl LineSet {
    /// The chains, each as its run of segments: a chain ends where the next segment does not
    /// start at the previous one's end.
    pub fn chains(&self) -> impl Iterator<Item = &[[u32; 2]]> {
        self.segments.chunk_by(|a, b| b[0] == a[1])
    }

    pub fn chain_count(&self) -> usize {
        self.chains().count()
    }

    /// The total length of its segments (mesh units).
    pub fn length(&self) -> f32 {
        self.segments
            .iter()
            .map(|&[a, b]| {
                let (a, b) = (self.positions[a as usize], self.positions[b as usize]);
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            })
            .sum()
    }

    /// Checks what a reader indexes by: one arc length per vertex, segments inside, values finite.
    pub fn check(&self) -> Result<(), DataError> {
        let role = self.role.name();
        if self.arc_lengths.len() != self.positions.len() {
            return Err(DataError::new(format!(
                "{role} lines: {} arc lengths for {} vertices",
                self.arc_lengths.len(),
                self.positions.len()
            )));
        }
        if self.positions.iter().flatten().any(|c| !c.is_finite()) {
            return Err(DataError::new(format!(
                "{role} lines: a position is not finite"
            )));
        }
        if self.arc_lengths.iter().any(|s| !s.is_finite() || *s < 0.0) {
            return Err(DataError::new(format!(
                "{role} lines: an arc length is negative or not finite"
            )));
        }
        let n = self.positions.len();
        if let Some(bad) = self.segments.iter().flatten().find(|&&i| i as usize >= n) {
            return Err(DataError::new(format!(
                "{role} lines: segment index {bad} lies past its {n} vertices"
            )));
        }
        Ok(())
    }
}

/// The feature lines of one mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshLines {
    pub mesh: usize,
    /// Degrees: the dihedral angle from which an edge was baked as a crease.
    pub crease_angle: f32,
    /// At most one set per role; roles without edges are left out.
    pub sets: Vec<LineSet>,
}

/// The `featureLines` member of a mesh's `extensions.SKETCH_pencil` object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
struct FeatureLinesObject {
    version: u32,
    crease_angle: f32,
    sets: Vec<LineSetObject>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
struct LineSetObject {
    role: LineRole,
    /// FLOAT VEC3 accessor.
    positions: usize,
    /// FLOAT SCALAR accessor.
    arc_length: usize,
    /// UNSIGNED_INT SCALAR accessor, two per segment.
    segments: usize,
}

/// Writes `lines` into `doc`: accessors (data, not vertex attributes: no bufferView target) and
/// the mesh's `featureLines` object, which replaces any the source had.
pub(crate) fn write_mesh_lines(doc: &mut GltfDocument, lines: &MeshLines) -> Result<(), DataError> {
    let mesh = &doc.json["meshes"][lines.mesh];
    if !mesh.is_object() {
        return Err(DataError::new(format!(
            "feature lines for mesh {}, which does not exist",
            lines.mesh
        )));
    }
    let mut sets = Vec::new();
    for set in &lines.sets {
        set.check()
            .map_err(|e| DataError::new(format!("mesh {}: {e}", lines.mesh)))?;
        let arc: Vec<[f32; 1]> = set.arc_lengths.iter().map(|&s| [s]).collect();
        sets.push(LineSetObject {
            role: set.role,
            positions: doc.push_f32_data_accessor(&set.positions),
            arc_length: doc.push_f32_data_accessor(&arc),
            segments: doc.push_u32_accessor(set.segments.as_flattened()),
        });
    }
    let object = FeatureLinesObject {
        version: FEATURE_LINES_VERSION,
        crease_angle: lines.crease_angle,
        sets,
    };
    let mesh = &mut doc.json["meshes"][lines.mesh];
    if !mesh["extensions"].is_object() {
        mesh["extensions"] = json!({});
    }
    let ours = &mut mesh["extensions"][crate::EXTENSION_NAME];
    if !ours.is_object() {
        *ours = json!({});
    }
    ours["featureLines"] = json!(object);
    Ok(())
}

/// The feature lines of every mesh of `doc` that has them in the version this crate reads,
/// read and checked.
pub(crate) fn read_feature_lines(
    doc: &GltfDocument,
    gltf: &gltf::Document,
) -> Result<Vec<MeshLines>, DataError> {
    let mut out = Vec::new();
    let meshes = doc.json["meshes"].as_array().map_or(&[][..], Vec::as_slice);
    for (m, mesh) in meshes.iter().enumerate() {
        let object = &mesh["extensions"][crate::EXTENSION_NAME]["featureLines"];
        if object.get("version").and_then(Value::as_u64) != Some(FEATURE_LINES_VERSION as u64) {
            continue;
        }
        let at = |e: String| DataError::new(format!("mesh {m}: featureLines: {e}"));
        let object: FeatureLinesObject =
            serde_json::from_value(object.clone()).map_err(|e| at(e.to_string()))?;
        let accessor = |index: usize| {
            gltf.accessors()
                .nth(index)
                .ok_or_else(|| at(format!("accessor {index} does not exist")))
        };
        let mut sets = Vec::new();
        for set in &object.sets {
            let name = set.role.name();
            let read = |e: DataError| at(format!("{name}: {e}"));
            let positions = crate::accessor::read_f32::<3>(&accessor(set.positions)?, &doc.bin)
                .map_err(read)?;
            let arc_lengths = crate::accessor::read_f32::<1>(&accessor(set.arc_length)?, &doc.bin)
                .map_err(read)?
                .into_flattened();
            let indices =
                crate::accessor::read_indices(&accessor(set.segments)?, &doc.bin).map_err(read)?;
            if indices.len() % 2 != 0 {
                return Err(at(format!("{name}: an odd number of segment indices")));
            }
            let segments = indices.chunks_exact(2).map(|s| [s[0], s[1]]).collect();
            let set = LineSet {
                role: set.role,
                positions,
                arc_lengths,
                segments,
            };
            set.check().map_err(|e| at(e.to_string()))?;
            sets.push(set);
        }
        out.push(MeshLines {
            mesh: m,
            crease_angle: object.crease_angle,
            sets,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> GltfDocument {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        GltfDocument::single_mesh(
            "test",
            "square",
            &p,
            &[[0.0, 0.0, 1.0]; 4],
            None,
            &[0, 1, 2, 0, 2, 3],
        )
    }

    /// The square's border as one closed chain.
    fn border() -> MeshLines {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0],
        ];
        MeshLines {
            mesh: 0,
            crease_angle: 30.0,
            sets: vec![LineSet {
                role: LineRole::Boundary,
                positions: p.to_vec(),
                arc_lengths: vec![0.0, 1.0, 2.0, 3.0, 4.0],
                segments: vec![[0, 1], [1, 2], [2, 3], [3, 4]],
            }],
        }
    }

    fn read_back(doc: &GltfDocument) -> Result<Vec<MeshLines>, DataError> {
        read_feature_lines(doc, &doc.typed()?)
    }

    #[test]
    fn lines_read_back_as_written() {
        let mut doc = square();
        write_mesh_lines(&mut doc, &border()).unwrap();
        let lines = read_back(&doc).unwrap();
        assert_eq!(lines, vec![border()]);
        assert_eq!(lines[0].sets[0].chain_count(), 1);
        assert_eq!(lines[0].sets[0].length(), 4.0);
    }

    #[test]
    fn bad_lines_are_refused_with_what_is_wrong() {
        let mut bad = border();
        bad.sets[0].segments[3] = [3, 5];
        let err = write_mesh_lines(&mut square(), &bad).unwrap_err();
        assert!(err.to_string().contains("index 5"), "{err}");

        let mut doc = square();
        write_mesh_lines(&mut doc, &border()).unwrap();
        let set = "/meshes/0/extensions/SKETCH_pencil/featureLines/sets/0";
        let mut wrong_type = doc.clone();
        let segments = wrong_type
            .json
            .pointer(&format!("{set}/segments"))
            .unwrap()
            .clone();
        *wrong_type
            .json
            .pointer_mut(&format!("{set}/positions"))
            .unwrap() = segments;
        let err = read_back(&wrong_type).unwrap_err().to_string();
        assert!(err.contains("mesh 0: featureLines: boundary"), "{err}");
        let mut missing = doc.clone();
        *missing
            .json
            .pointer_mut(&format!("{set}/arcLength"))
            .unwrap() = json!(99);
        let err = read_back(&missing).unwrap_err().to_string();
        assert!(err.contains("accessor 99 does not exist"), "{err}");
    }

    #[test]
    fn lines_of_an_unknown_version_are_skipped() {
        let mut doc = square();
        write_mesh_lines(&mut doc, &border()).unwrap();
        *doc.json
            .pointer_mut("/meshes/0/extensions/SKETCH_pencil/featureLines/version")
            .unwrap() = json!(2);
        assert_eq!(read_back(&doc).unwrap(), vec![]);
    }
}
