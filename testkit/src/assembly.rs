//! A generated assembly of many small parts, as CAD exports them: each part its own glTF mesh
//! and node, flat-shaded boxes and smooth-sided cylinders with flat caps, laid out on a grid.

use glam::Vec3;
use serde_json::json;
use sketch_formats::GltfDocument;

/// Vertex positions, normals and triangles of one part.
type Part = (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>);

/// A box of `size`, its faces split (flat-shaded).
fn block(size: Vec3) -> Part {
    let (mut p, mut n, mut t) = (Vec::new(), Vec::new(), Vec::new());
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let normal = Vec3::from(std::array::from_fn(|k| if k == axis { sign } else { 0.0 }));
            let (u, v) = (
                normal.any_orthonormal_vector(),
                normal.cross(normal.any_orthonormal_vector()),
            );
            let base = p.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                p.push((0.5 * size * (normal + u * a + v * b)).to_array());
                n.push(normal.to_array());
            }
            t.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    (p, n, t)
}

/// A cylinder about +Y of `radius` and `height`, `sides` facets, smooth sides and flat caps.
fn cylinder(radius: f32, height: f32, sides: u32) -> Part {
    let (mut p, mut n, mut t) = (Vec::new(), Vec::new(), Vec::new());
    let around = |i: u32| {
        let a = i as f32 / sides as f32 * std::f32::consts::TAU;
        Vec3::new(a.cos(), 0.0, -a.sin())
    };
    for i in 0..=sides {
        for y in [-0.5f32, 0.5] {
            p.push((around(i) * radius + Vec3::Y * y * height).to_array());
            n.push(around(i).to_array());
        }
    }
    for i in 0..sides {
        let (a, b) = (2 * i, 2 * i + 2);
        t.extend([a, b, b + 1, a, b + 1, a + 1]);
    }
    for y in [-0.5f32, 0.5] {
        let centre = p.len() as u32;
        p.push([0.0, y * height, 0.0]);
        n.push([0.0, y.signum(), 0.0]);
        for i in 0..=sides {
            p.push((around(i) * radius + Vec3::Y * y * height).to_array());
            n.push([0.0, y.signum(), 0.0]);
        }
        for i in 0..sides {
            let (a, b) = (centre + 1 + i, centre + 2 + i);
            t.extend(if y > 0.0 {
                [centre, a, b]
            } else {
                [centre, b, a]
            });
        }
    }
    (p, n, t)
}

/// `parts` parts on a square grid one unit apart in x and z, every third a cylinder, sizes
/// varying from part to part (deterministically).
pub fn assembly(parts: usize) -> GltfDocument {
    let mut doc = GltfDocument::new_empty("sketch-testkit assembly");
    let columns = (parts as f32).sqrt().ceil().max(1.0) as usize;
    let (mut meshes, mut nodes) = (Vec::new(), Vec::new());
    for i in 0..parts {
        let k = i as f32;
        let (positions, normals, indices) = match i % 3 {
            2 => cylinder(
                0.25 + 0.1 * (k * 0.37).sin().abs(),
                0.4 + 0.3 * (k * 0.71).cos().abs(),
                16,
            ),
            _ => block(Vec3::new(
                0.4 + 0.4 * (k * 0.53).sin().abs(),
                0.2 + 0.5 * (k * 0.29).cos().abs(),
                0.4 + 0.4 * (k * 0.91).sin().abs(),
            )),
        };
        let position = doc.push_f32_accessor(&positions);
        let normal = doc.push_f32_accessor(&normals);
        let index = doc.push_index_accessor(&indices);
        meshes.push(json!({
            "name": format!("part {i}"),
            "primitives": [{ "attributes": { "POSITION": position, "NORMAL": normal }, "indices": index }],
        }));
        let (x, z) = ((i % columns) as f32, (i / columns) as f32);
        nodes.push(json!({ "name": format!("part {i}"), "mesh": i, "translation": [x, 0.0, z] }));
    }
    doc.json["meshes"] = json!(meshes);
    doc.json["nodes"] = json!(nodes);
    doc.json["scenes"] = json!([{ "nodes": (0..parts).collect::<Vec<_>>() }]);
    doc.json["scene"] = json!(0);
    doc
}
