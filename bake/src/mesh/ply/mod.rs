//! Stanford PLY, ASCII and binary (either byte order): vertex `x y z` (+ `nx ny nz`) and face
//! index lists (fan-triangulated). Other elements and properties are read past and ignored.
//!
//! The header is read first (`header`); the layouts exporters write are then read whole slices
//! or line pieces at a time on every core (`binary`, `ascii`), and anything else value by value
//! (`general`), which also reports what is wrong with a file the fast readers turn down.

mod ascii;
mod binary;
mod general;
mod header;

use super::RawMesh;
use crate::Meter;
use header::{parse_header, Element, Encoding, Property, Scalar};
use sketch_formats::Limits;

/// Parses a PLY file; element counts over `limits.max_elements` are refused before reading.
pub fn parse_ply(bytes: &[u8], limits: &Limits) -> Result<RawMesh, String> {
    parse_ply_metered(bytes, limits, &Meter::hidden())
}

/// [`parse_ply`], advancing `meter` by the bytes parsed (an ASCII body piece by piece).
pub fn parse_ply_metered(bytes: &[u8], limits: &Limits, meter: &Meter) -> Result<RawMesh, String> {
    let counted = std::sync::atomic::AtomicU64::new(0);
    let advance = |amount: usize| {
        counted.fetch_add(amount as u64, std::sync::atomic::Ordering::Relaxed);
        meter.advance(amount as u64);
    };
    let mesh = parse_ply_counting(bytes, limits, &advance);
    // What the pieces did not count (the header, a binary body, the general reader's reading).
    meter.advance((bytes.len() as u64).saturating_sub(counted.into_inner()));
    mesh
}

fn parse_ply_counting(
    bytes: &[u8],
    limits: &Limits,
    advance: &(dyn Fn(usize) + Sync),
) -> Result<RawMesh, String> {
    let (encoding, elements, body) = parse_header(bytes)?;
    for element in &elements {
        Limits::check(
            &format!("element {}", element.name),
            element.count as u64,
            limits.max_elements,
            "max_elements",
        )
        .map_err(|e| e.0)?;
    }
    let fast = match encoding {
        Encoding::Ascii => ascii::read(&bytes[body..], &elements, advance),
        _ => binary::read(&bytes[body..], encoding == Encoding::BigEndian, &elements),
    };
    if let Some(mesh) = fast {
        return Ok(mesh);
    }
    general::read(encoding, &elements, &bytes[body..])
}

/// The layout both fast readers take, as exporters write it: a `vertex` element of scalar
/// properties only, then a `face` element whose one property is its index list.
struct CommonLayout<'a> {
    vertex: &'a Element,
    /// The vertex properties in row order.
    vertex_scalars: Vec<(&'a str, Scalar)>,
    face: &'a Element,
    /// The face list's count and index types.
    list: (Scalar, Scalar),
}

fn common_layout(elements: &[Element]) -> Option<CommonLayout<'_>> {
    let [vertex, face] = elements else {
        return None;
    };
    if vertex.name != "vertex" || face.name != "face" {
        return None;
    }
    let vertex_scalars = vertex
        .properties
        .iter()
        .map(|property| match property {
            Property::Scalar(name, kind) => Some((name.as_str(), *kind)),
            Property::List(..) => None,
        })
        .collect::<Option<_>>()?;
    let [Property::List(name, count, index)] = face.properties.as_slice() else {
        return None;
    };
    if name != "vertex_indices" && name != "vertex_index" {
        return None;
    }
    Some(CommonLayout {
        vertex,
        vertex_scalars,
        face,
        list: (*count, *index),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASCII: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";

    fn binary(big_endian: bool) -> Vec<u8> {
        let format = if big_endian {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let mut out = format!("ply\nformat {format} 1.0\ncomment x\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n").into_bytes();
        let f = |v: f32| {
            if big_endian {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        let u = |v: u32| {
            if big_endian {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        for p in [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0f32],
        ] {
            for c in p {
                out.extend_from_slice(&f(c));
            }
            out.push(200);
        }
        out.push(4);
        for i in 0..4 {
            out.extend_from_slice(&u(i));
        }
        out
    }

    #[test]
    fn ascii_and_both_binary_orders_agree() {
        let ascii = parse_ply(ASCII.as_bytes(), &Limits::default()).unwrap();
        assert_eq!(ascii.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        for big in [false, true] {
            let bin = parse_ply(&binary(big), &Limits::default()).unwrap();
            assert_eq!(bin.positions, ascii.positions, "big endian: {big}");
            assert_eq!(bin.triangles, ascii.triangles);
        }
    }

    /// The general reader's mesh for `bytes` (what the binary fast path must give).
    fn general(bytes: &[u8]) -> Result<RawMesh, String> {
        let (_, _, body) = parse_header(bytes)?;
        // An extra (empty) element makes the fast path decline.
        let text = String::from_utf8_lossy(&bytes[..body]).replace(
            "end_header",
            "element nothing 0\nproperty uchar unused\nend_header",
        );
        let mut extended = text.into_bytes();
        extended.extend_from_slice(&bytes[body..]);
        parse_ply(&extended, &Limits::default())
    }

    #[test]
    fn the_binary_fast_path_reads_what_the_general_reader_reads() {
        for big in [false, true] {
            let bytes = binary(big);
            let (_, elements, body) = parse_header(&bytes).unwrap();
            let fast = binary::read(&bytes[body..], big, &elements);
            // The test file's face is a quad: the fast path declines it.
            assert!(fast.is_none());
        }
        let mut torus = Vec::new();
        let (n, m) = (30usize, 12usize);
        let header = format!("ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty double x\nproperty float y\nproperty uchar q\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n", n * m, 2 * n * m);
        torus.extend_from_slice(header.as_bytes());
        for i in 0..n {
            for j in 0..m {
                let (u, v) = (i as f64 * 0.2, j as f64 * 0.5);
                torus.extend_from_slice(&((2.0 + v.cos()) * u.cos()).to_le_bytes());
                torus.extend_from_slice(&(((2.0 + v.cos()) * u.sin()) as f32).to_le_bytes());
                torus.push(7);
                torus.extend_from_slice(&(v.sin() as f32).to_le_bytes());
                for c in [v.cos() * u.cos(), v.cos() * u.sin(), v.sin()] {
                    torus.extend_from_slice(&(c as f32).to_le_bytes());
                }
            }
        }
        for i in 0..n {
            for j in 0..m {
                let at = |i: usize, j: usize| ((i % n) * m + j % m) as i32;
                for t in [
                    [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                    [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
                ] {
                    torus.push(3);
                    for k in t {
                        torus.extend_from_slice(&k.to_le_bytes());
                    }
                }
            }
        }
        let (_, elements, body) = parse_header(&torus).unwrap();
        let fast = binary::read(&torus[body..], false, &elements).expect("the fast layout");
        assert_eq!(fast, general(&torus).unwrap());
        assert_eq!(fast.triangles.len(), 2 * n * m);
        assert!(fast.normals.is_some());
        // An index past the vertices, or a file cut short: declined, and the general reader
        // reports it.
        let mut bad = torus.clone();
        let last = bad.len() - 4;
        bad[last..].copy_from_slice(&(n as i32 * m as i32).to_le_bytes());
        assert!(binary::read(&bad[body..], false, &elements).is_none());
        assert!(parse_ply(&bad, &Limits::default())
            .unwrap_err()
            .contains("out of range"));
        let short = &torus[..torus.len() - 1];
        assert!(binary::read(&short[body..], false, &elements).is_none());
        assert!(parse_ply(short, &Limits::default())
            .unwrap_err()
            .contains("truncated"));
    }

    /// A torus as an ASCII PLY of over a MiB, with normals and a colour on each vertex row and
    /// the given line end.
    fn ascii_torus(line_end: &str) -> String {
        let (n, m) = (200usize, 100usize);
        let mut text = format!("ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n", n * m, n * m);
        for i in 0..n {
            for j in 0..m {
                let (u, v) = (i as f64 * 0.0314, j as f64 * 0.0628);
                let (c, s) = (v.cos(), v.sin());
                text += &format!(
                    "{:.7} {:.7} {:.7} {:.5} {:.5} {:.5} 200{line_end}",
                    (2.0 + c) * u.cos(),
                    (2.0 + c) * u.sin(),
                    s,
                    c * u.cos(),
                    c * u.sin(),
                    s
                );
            }
        }
        for i in 0..n {
            for j in 0..m {
                let at = |i: usize, j: usize| (i % n) * m + j % m;
                // Quads, fanned into two triangles.
                let quad = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                text += &format!(
                    "4 {} {} {} {}{line_end}",
                    quad[0], quad[1], quad[2], quad[3]
                );
            }
        }
        text
    }

    #[test]
    fn the_ascii_fast_path_reads_what_the_general_reader_reads() {
        for line_end in ["\n", "\r\n"] {
            let text = ascii_torus(line_end);
            assert!(text.len() > ascii::ASCII_PARALLEL_FROM_BYTES);
            let (_, elements, body) = parse_header(text.as_bytes()).unwrap();
            let fast =
                ascii::read(&text.as_bytes()[body..], &elements, &|_| {}).expect("the fast layout");
            let general = general(text.as_bytes()).unwrap();
            assert_eq!(fast, general);
            assert_eq!(fast.triangles.len(), 2 * 200 * 100);
            assert_eq!(fast.normals.as_ref().map(Vec::len), Some(200 * 100));
        }
        let text = ascii_torus("\n");
        let (_, elements, body) = parse_header(text.as_bytes()).unwrap();
        let fast = |text: &str| ascii::read(&text.as_bytes()[body..], &elements, &|_| {});
        // A row across two lines is valid PLY: the fast path declines it, the general reader
        // reads it.
        let split = text.replacen(" 200\n", "\n200\n", 1);
        assert!(fast(&split).is_none());
        assert_eq!(
            parse_ply(split.as_bytes(), &Limits::default()).unwrap(),
            general(text.as_bytes()).unwrap()
        );
        // The bytes parsed are counted once, whichever reader read them.
        for bytes in [text.as_bytes(), split.as_bytes()] {
            let meter = Meter::counting();
            parse_ply_metered(bytes, &Limits::default(), &meter).unwrap();
            assert_eq!(meter.done(), bytes.len() as u64);
        }
        // A bad index, a non-finite position, a file cut short: declined, and reported.
        for (damaged, message) in [
            (text.replacen("4 0 100 ", "4 0 20000 ", 1), "out of range"),
            (
                text.replacen(" 200\n", " 200\n1 inf 0 0 0 0 200\n", 1),
                "non-finite",
            ),
            (text[..text.len() - 20].to_owned(), "truncated"),
        ] {
            assert!(fast(&damaged).is_none(), "{message}");
            let err = parse_ply(damaged.as_bytes(), &Limits::default()).unwrap_err();
            assert!(err.contains(message), "{err}");
        }
    }

    #[test]
    fn truncated_and_out_of_range_are_errors() {
        let bytes = binary(false);
        let err = parse_ply(&bytes[..bytes.len() - 3], &Limits::default()).unwrap_err();
        assert!(err.contains("truncated"), "{err}");
        let err = parse_ply(
            ASCII.replace("4 0 1 2 3", "3 0 1 9").as_bytes(),
            &Limits::default(),
        )
        .unwrap_err();
        assert!(err.contains("out of range"), "{err}");
        assert!(parse_ply(b"not a ply", &Limits::default()).is_err());
    }
}
