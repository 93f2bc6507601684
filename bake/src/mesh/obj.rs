//! Wavefront OBJ: `v`, `vt`, `vn` and `f` (any polygon, fan-triangulated; negative indices allowed).
//! Other statements (groups, materials, lines) carry nothing the bake uses and are skipped.

use super::RawMesh;
use std::collections::HashMap;

/// A polygon corner: (position, texcoord, normal) indices, 0-based.
type Corner = (usize, Option<usize>, Option<usize>);

pub fn parse_obj(text: &str) -> Result<RawMesh, String> {
    let mut positions: Vec<[f32; 3]> = Vec::new();
    let mut texcoords: Vec<[f32; 2]> = Vec::new();
    let mut normals: Vec<[f32; 3]> = Vec::new();
    let mut polygons: Vec<Vec<Corner>> = Vec::new();

    let mut joined = String::new();
    for (number, raw) in text.lines().enumerate() {
        let line_no = number + 1;
        // A trailing backslash continues the statement on the next line.
        if let Some(head) = raw.strip_suffix('\\') {
            joined.push_str(head);
            joined.push(' ');
            continue;
        }
        joined.push_str(raw);
        let line = std::mem::take(&mut joined);
        let line = line.split('#').next().unwrap_or("");
        let mut words = line.split_whitespace();
        let at = |msg: String| format!("line {line_no}: {msg}");
        match words.next() {
            Some("v") => positions.push(floats::<3>(&mut words).map_err(at)?),
            Some("vt") => {
                let uv = floats::<2>(&mut words).map_err(at)?;
                texcoords.push(uv);
            }
            Some("vn") => normals.push(floats::<3>(&mut words).map_err(at)?),
            Some("f") => {
                let mut corners = Vec::new();
                for word in words {
                    let mut parts = word.split('/');
                    let index = |part: Option<&str>,
                                 len: usize,
                                 what: &str|
                     -> Result<Option<usize>, String> {
                        match part {
                            None | Some("") => Ok(None),
                            Some(text) => resolve(text, len)
                                .map(Some)
                                .map_err(|e| at(format!("{what} index {text}: {e}"))),
                        }
                    };
                    let v = index(parts.next(), positions.len(), "vertex")?
                        .ok_or_else(|| at(format!("face corner {word:?} has no vertex index")))?;
                    let vt = index(parts.next(), texcoords.len(), "texture")?;
                    let vn = index(parts.next(), normals.len(), "normal")?;
                    corners.push((v, vt, vn));
                }
                if corners.len() < 3 {
                    return Err(at(format!("face with {} corners", corners.len())));
                }
                polygons.push(corners);
            }
            _ => {}
        }
    }

    let corners = || polygons.iter().flatten();
    let with_uv = corners().all(|c| c.1.is_some());
    let with_normals = corners().all(|c| c.2.is_some());
    let mut mesh = RawMesh::default();
    let vertex_of = |c: &(usize, Option<usize>, Option<usize>),
                     mesh: &mut RawMesh,
                     map: &mut HashMap<_, u32>| {
        let key = (c.0, c.1.filter(|_| with_uv), c.2.filter(|_| with_normals));
        *map.entry(key).or_insert_with(|| {
            mesh.positions.push(positions[c.0]);
            if let (Some(uvs), Some(t)) = (mesh.texcoords.as_mut(), key.1) {
                // OBJ's v runs up, glTF's runs down.
                uvs.push([texcoords[t][0], 1.0 - texcoords[t][1]]);
            }
            if let (Some(ns), Some(n)) = (mesh.normals.as_mut(), key.2) {
                ns.push(normals[n]);
            }
            (mesh.positions.len() - 1) as u32
        })
    };
    if with_uv || with_normals {
        // Split positions per distinct corner, as glTF has one index per vertex.
        mesh.texcoords = with_uv.then(Vec::new);
        mesh.normals = with_normals.then(Vec::new);
        let mut map = HashMap::new();
        for polygon in &polygons {
            let ids: Vec<u32> = polygon
                .iter()
                .map(|c| vertex_of(c, &mut mesh, &mut map))
                .collect();
            fan(&ids, &mut mesh.triangles);
        }
    } else {
        // Positions alone: keep the file's vertex order and count.
        mesh.positions = positions;
        for polygon in &polygons {
            let ids: Vec<u32> = polygon.iter().map(|c| c.0 as u32).collect();
            fan(&ids, &mut mesh.triangles);
        }
    }
    Ok(mesh)
}

/// Triangulates a polygon as a fan around its first corner.
pub(super) fn fan(ids: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..ids.len().saturating_sub(1) {
        out.push([ids[0], ids[k], ids[k + 1]]);
    }
}

/// OBJ indices are 1-based; negative ones count back from the last element read so far.
fn resolve(text: &str, len: usize) -> Result<usize, String> {
    let value: i64 = text.parse().map_err(|_| "is not an integer".to_owned())?;
    let index = match value {
        v if v > 0 => v - 1,
        v if v < 0 => len as i64 + v,
        _ => return Err("0 is not a valid OBJ index".to_owned()),
    };
    if index < 0 || index as usize >= len {
        return Err(format!("out of range ({len} defined so far)"));
    }
    Ok(index as usize)
}

fn floats<const N: usize>(words: &mut std::str::SplitWhitespace) -> Result<[f32; N], String> {
    let mut out = [0.0f32; N];
    for value in out.iter_mut() {
        let word = words
            .next()
            .ok_or_else(|| format!("expected {N} numbers"))?;
        *value = word
            .parse()
            .map_err(|_| format!("{word:?} is not a number"))?;
        if !value.is_finite() {
            return Err(format!("non-finite value {word}"));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygons_are_triangulated_and_negative_indices_resolve() {
        let mesh = parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n").unwrap();
        assert_eq!(mesh.positions.len(), 4);
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn corners_with_uvs_split_vertices() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 0.5 0.5\nf 1/1 2/2 3/3\nf 1/4 3/3 2/2\n";
        let mesh = parse_obj(text).unwrap();
        assert_eq!(mesh.positions.len(), 4);
        assert_eq!(mesh.texcoords.unwrap()[3], [0.5, 0.5]);
    }

    #[test]
    fn bad_statements_name_the_line() {
        let err = parse_obj("v 0 0 0\nv 1 0 0\nf 1 2 7\n").unwrap_err();
        assert!(
            err.starts_with("line 3:") && err.contains("out of range"),
            "{err}"
        );
        let err = parse_obj("v 0 nan 0\n").unwrap_err();
        assert!(err.starts_with("line 1:"), "{err}");
        let err = parse_obj("v 0 0\n").unwrap_err();
        assert!(err.contains("expected 3 numbers"), "{err}");
    }
}
