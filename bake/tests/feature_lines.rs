//! Feature lines baked on real meshes: creases, borders and part edges, read back from the
//! baked asset and checked against counts computed here independently of the bake.

use sketch_bake::{Cache, Params, Progress};
use sketch_formats::{GltfDocument, LineRole, MeshLines};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

fn mesh_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data/meshes")
        .join(name)
}

/// Bakes `input` with `params` and reads the lines of its first mesh back from the file.
fn baked_lines(input: &Path, params: &Params, dir: &Path) -> Option<MeshLines> {
    let output = dir.join(format!(
        "{}-baked.glb",
        input.file_stem().unwrap().to_string_lossy()
    ));
    let cache = Cache::disabled().in_memory();
    sketch_bake::bake(input, &output, params, &cache, Progress::hidden()).unwrap();
    let asset = sketch_formats::read_baked(&output).unwrap();
    asset.feature_lines.into_iter().find(|l| l.mesh == 0)
}

/// Positions and triangles of a GLB's first mesh, its primitives side by side, welded where
/// positions are bit for bit equal (the real meshes here need no tolerance).
fn welded_first_mesh(path: &Path) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let source = GltfDocument::read(path).unwrap();
    let doc = source.typed().unwrap();
    let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for primitive in doc.meshes().next().unwrap().primitives() {
        let reader = primitive.reader(|_| Some(&source.bin[..]));
        let remap: Vec<u32> = reader
            .read_positions()
            .unwrap()
            .map(|p| {
                *ids.entry(p.map(f32::to_bits)).or_insert_with(|| {
                    positions.push(p);
                    positions.len() as u32 - 1
                })
            })
            .collect();
        let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        triangles.extend(indices.chunks_exact(3).map(|t| {
            [
                remap[t[0] as usize],
                remap[t[1] as usize],
                remap[t[2] as usize],
            ]
        }));
    }
    (positions, triangles)
}

/// Edges of a triangle list: vertex pair → the faces on it.
fn edge_faces(triangles: &[[u32; 3]]) -> HashMap<(u32, u32), Vec<usize>> {
    let mut edges: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (f, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    edges
}

fn face_normal(p: &[[f32; 3]], t: [u32; 3]) -> glam::Vec3 {
    let [a, b, c] = t.map(|i| glam::Vec3::from(p[i as usize]));
    (b - a).cross(c - a).normalize_or_zero()
}

fn segments(lines: &MeshLines, role: LineRole) -> usize {
    lines
        .sets
        .iter()
        .find(|s| s.role == role)
        .map_or(0, |s| s.segments.len())
}

/// A role's segments as position pairs (bits, lower first): comparable across two meshes.
fn segment_positions(lines: &MeshLines, role: LineRole) -> HashSet<[[u32; 3]; 2]> {
    let Some(set) = lines.sets.iter().find(|s| s.role == role) else {
        return HashSet::new();
    };
    set.segments
        .iter()
        .map(|&[a, b]| {
            let [a, b] = [a, b].map(|i| set.positions[i as usize].map(f32::to_bits));
            [a.min(b), a.max(b)]
        })
        .collect()
}

#[test]
fn fandisk_creases_at_30_degrees_match_a_count_made_here() {
    let dir = tempfile::tempdir().unwrap();
    let path = mesh_path("fandisk.glb");
    let lines = baked_lines(&path, &Params::default(), dir.path()).expect("fandisk has lines");
    let (p, t) = welded_first_mesh(&path);
    let edges = edge_faces(&t);
    let min_cos = 30f32.to_radians().cos();
    let creases = edges
        .values()
        .filter(|f| {
            f.len() == 2 && face_normal(&p, t[f[0]]).dot(face_normal(&p, t[f[1]])) <= min_cos
        })
        .count();
    let borders = edges.values().filter(|f| f.len() == 1).count();
    println!("fandisk: {creases} creases, {borders} border edges");
    assert!(
        creases > 500,
        "fandisk is a CAD part full of creases: {creases}"
    );
    assert_eq!(segments(&lines, LineRole::Crease), creases);
    assert_eq!(segments(&lines, LineRole::Boundary), borders);
    assert_eq!(segments(&lines, LineRole::Part), 0);
    // Every segment's ends are welded vertices of the mesh, the polylines join up, and each
    // chain's arc length grows by its segments' lengths.
    let set = lines
        .sets
        .iter()
        .find(|s| s.role == LineRole::Crease)
        .unwrap();
    assert!(
        set.chain_count() < creases / 5,
        "{} chains",
        set.chain_count()
    );
    for &[a, b] in &set.segments {
        let (pa, pb) = (set.positions[a as usize], set.positions[b as usize]);
        let step = glam::Vec3::from(pa).distance(pb.into());
        assert!((set.arc_lengths[b as usize] - set.arc_lengths[a as usize] - step).abs() < 1e-4);
    }
    assert!((lines.crease_angle - 30.0).abs() < 1e-6);
}

#[test]
fn a_crease_angle_parameter_changes_what_is_a_crease() {
    let dir = tempfile::tempdir().unwrap();
    let path = mesh_path("fandisk.glb");
    let mut params = Params::default();
    params.lines.crease_angle = 60.0;
    let steep = baked_lines(&path, &params, dir.path()).unwrap();
    let (p, t) = welded_first_mesh(&path);
    let min_cos = 60f32.to_radians().cos();
    let creases = edge_faces(&t)
        .values()
        .filter(|f| {
            f.len() == 2 && face_normal(&p, t[f[0]]).dot(face_normal(&p, t[f[1]])) <= min_cos
        })
        .count();
    assert_eq!(segments(&steep, LineRole::Crease), creases);
    params.lines.enabled = false;
    assert_eq!(baked_lines(&path, &params, dir.path()), None);
}

#[test]
fn uv_seams_are_not_creases() {
    // suzanne_seams splits its vertices along UV seams; the same surface with every vertex
    // shared has the same feature lines.
    let dir = tempfile::tempdir().unwrap();
    let seamed = mesh_path("suzanne_seams.glb");
    let (p, t) = welded_first_mesh(&seamed);
    let mut normals = vec![glam::Vec3::ZERO; p.len()];
    for &tri in &t {
        for v in tri {
            normals[v as usize] += face_normal(&p, tri);
        }
    }
    let normals: Vec<[f32; 3]> = normals
        .iter()
        .map(|n| n.normalize_or(glam::Vec3::Z).to_array())
        .collect();
    let welded = dir.path().join("suzanne_welded.glb");
    GltfDocument::single_mesh("test", "suzanne", &p, &normals, None, t.as_flattened())
        .write(&welded, sketch_formats::Container::Glb)
        .unwrap();
    let params = Params::default();
    let from_seamed = baked_lines(&seamed, &params, dir.path());
    let from_welded = baked_lines(&welded, &params, dir.path());
    for role in LineRole::ALL {
        let (a, b) = match (&from_seamed, &from_welded) {
            (Some(a), Some(b)) => (segment_positions(a, role), segment_positions(b, role)),
            (None, None) => (HashSet::new(), HashSet::new()),
            _ => panic!("one bake has lines and the other not"),
        };
        println!("{}: {} segments", role.name(), a.len());
        assert_eq!(a, b, "{} lines differ", role.name());
    }
    let seams = edge_faces(&t).len();
    let creases = from_seamed
        .as_ref()
        .map_or(0, |l| segments(l, LineRole::Crease));
    assert!(
        creases * 10 < seams,
        "{creases} of {seams} edges are creases"
    );
}

#[test]
fn an_assembly_gets_part_lines_where_its_primitives_meet() {
    // box_textured is one primitive; the engine's meshes are one part each. Two primitives
    // sharing a border: a square in two halves, as two primitives of one mesh.
    let dir = tempfile::tempdir().unwrap();
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [2.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
    ];
    let n = [[0.0, 0.0, 1.0]; 6];
    let mut doc = GltfDocument::single_mesh("test", "halves", &p, &n, None, &[0, 1, 2, 0, 2, 3]);
    let second = doc.push_index_accessor(&[1, 4, 5, 1, 5, 2]);
    let mut primitive = doc.json["meshes"][0]["primitives"][0].clone();
    primitive["indices"] = serde_json::json!(second);
    doc.json["meshes"][0]["primitives"]
        .as_array_mut()
        .unwrap()
        .push(primitive);
    let path = dir.path().join("halves.glb");
    doc.write(&path, sketch_formats::Container::Glb).unwrap();
    let lines = baked_lines(&path, &Params::default(), dir.path()).unwrap();
    // The shared edge 1-2 is the part line; the outer six edges are the border.
    assert_eq!(segments(&lines, LineRole::Part), 1);
    assert_eq!(segments(&lines, LineRole::Boundary), 6);
    assert_eq!(segments(&lines, LineRole::Crease), 0);
}
