//! Wavefront OBJ: `v`, `vt`, `vn` and `f` (any polygon, fan-triangulated; negative indices allowed).
//! Other statements (groups, materials, lines) carry nothing the bake uses and are skipped.

use super::decimal::plain_f32;
use super::lines::{piece_count, pieces_at_line_ends};
use super::RawMesh;
use crate::Meter;
use rayon::prelude::*;
use std::collections::HashMap;

/// Below this size a file is parsed in one piece (splitting would cost more than it saves).
const PARALLEL_FROM_BYTES: usize = 1 << 20;

/// A polygon corner: position, texcoord and normal indices, 0-based; [`NONE`] where absent.
type Corner = [u32; 3];
const NONE: u32 = u32::MAX;

/// What the statements of a file (or of one piece of it) define, in order.
#[derive(Default)]
struct Statements {
    positions: Vec<[f32; 3]>,
    texcoords: Vec<[f32; 2]>,
    normals: Vec<[f32; 3]>,
    corners: Vec<Corner>,
    /// Corners of each polygon, in order.
    sizes: Vec<u32>,
    /// Where the indices of a piece need the counts of the pieces before it (see [`Reach`]).
    reach: [Reach; 3],
    /// Corners holding a negative index, resolved within the piece: (corner, slot, index counted
    /// from the piece's first element, which may lie before it).
    relative: Vec<(usize, usize, i64)>,
}

/// How far one piece's indices of one kind (positions, texcoords, normals) reach outside it: an
/// index is valid when it names an element defined before it, so a piece is valid once the
/// pieces before it define more than `ahead` and at least `-behind` elements.
#[derive(Clone, Copy)]
struct Reach {
    /// The largest (index − elements of this kind defined so far in the piece).
    ahead: i64,
    /// The smallest negative index resolved within the piece (0 if none).
    behind: i64,
}

impl Default for Reach {
    fn default() -> Self {
        Reach {
            ahead: i64::MIN,
            behind: 0,
        }
    }
}

/// Parses an OBJ file. A large file is parsed in pieces on every core (split at line ends) and
/// joined; any problem is reported by parsing it again in one piece, which names the line.
pub fn parse_obj(text: &str) -> Result<RawMesh, String> {
    parse_obj_metered(text, &Meter::hidden())
}

/// [`parse_obj`], advancing `meter` by the bytes of each piece parsed.
pub fn parse_obj_metered(text: &str, meter: &Meter) -> Result<RawMesh, String> {
    let whole = || Ok(build_mesh(vec![parse_piece(text, true)?]));
    if text.len() < PARALLEL_FROM_BYTES {
        let mesh = whole();
        meter.advance(text.len() as u64);
        return mesh;
    }
    let count = piece_count(text.len());
    // A line ending in a backslash continues on the next one.
    let pieces = pieces_at_line_ends(text.as_bytes(), count, |line| line.ends_with(b"\\"));
    // One piece a task: rayon would otherwise hand out runs of pieces, and the last run, parsed
    // on one core while the other has finished its share, is what the small pieces are for.
    let parsed: Result<Vec<Statements>, String> = pieces
        .into_par_iter()
        .with_max_len(1)
        .map(|range| {
            // Pieces end after a '\n', so each is whole UTF-8.
            let piece = &text[range];
            let statements = parse_piece(piece, false);
            meter.advance(piece.len() as u64);
            statements
        })
        .collect();
    match parsed {
        Ok(mut pieces) => match resolve_across(&mut pieces) {
            true => Ok(build_mesh(pieces)),
            false => whole(),
        },
        Err(_) => whole(),
    }
}

/// Makes the pieces' indices global (a negative index counts back from where it stands, so it
/// needs the counts of the pieces before), and checks that every index names an element defined
/// before it. False if one does not.
fn resolve_across(pieces: &mut [Statements]) -> bool {
    let mut bases = [0i64; 3];
    for piece in pieces {
        for (reach, base) in piece.reach.iter().zip(bases) {
            if reach.ahead >= base || reach.behind + base < 0 {
                return false;
            }
        }
        for &(corner, slot, index) in &piece.relative {
            piece.corners[corner][slot] = (bases[slot] + index) as u32;
        }
        bases[0] += piece.positions.len() as i64;
        bases[1] += piece.texcoords.len() as i64;
        bases[2] += piece.normals.len() as i64;
    }
    true
}

/// The statements of `text`. With `exact` (the whole file), every index is checked as it is read
/// and an error names its line; otherwise (one piece of many) indices that reach outside the
/// piece are left for [`join`] to check.
fn parse_piece(text: &str, exact: bool) -> Result<Statements, String> {
    let mut out = Statements::default();
    let mut joined = String::new();
    for (number, raw) in text.lines().enumerate() {
        // A trailing backslash continues the statement on the next line.
        if let Some(head) = raw.strip_suffix('\\') {
            joined.push_str(head);
            joined.push(' ');
            continue;
        }
        let line = match joined.is_empty() {
            true => raw,
            false => {
                joined.push_str(raw);
                joined.as_str()
            }
        };
        statement(line, exact, &mut out).map_err(|e| format!("line {}: {e}", number + 1))?;
        joined.clear();
    }
    Ok(out)
}

fn statement(line: &str, exact: bool, out: &mut Statements) -> Result<(), String> {
    match plain_statement(line.as_bytes(), exact, out) {
        true => Ok(()),
        false => general_statement(line, exact, out),
    }
}

/// Any statement, as [`statement`] reads it.
fn general_statement(line: &str, exact: bool, out: &mut Statements) -> Result<(), String> {
    // A byte loop: lines are short, and this runs once per line.
    let line = match line.bytes().position(|b| b == b'#') {
        Some(i) => &line[..i],
        None => line,
    };
    let mut words = line.split_ascii_whitespace();
    match words.next() {
        Some("v") => out.positions.push(floats::<3>(&mut words)?),
        Some("vt") => out.texcoords.push(floats::<2>(&mut words)?),
        Some("vn") => out.normals.push(floats::<3>(&mut words)?),
        Some("f") => {
            let first = out.corners.len();
            for word in words {
                let corner = face_corner(word, exact, out)?;
                out.corners.push(corner);
            }
            let size = out.corners.len() - first;
            if size < 3 {
                return Err(format!("face with {size} corners"));
            }
            out.sizes.push(size as u32);
        }
        _ => {}
    }
    Ok(())
}

/// `v x y z` and `f i j k …` in their plainest forms, read straight from the bytes: numbers
/// that [`plain_f32`] reads, and positive vertex indices alone. These are most of a large file
/// (and read in about half the time of [`statement`]'s general reading, which gives the same
/// result). False, with nothing added, for any other line, which [`statement`] then reads.
fn plain_statement(line: &[u8], exact: bool, out: &mut Statements) -> bool {
    match line {
        [b'v', b' ' | b'\t', rest @ ..] => {
            let mut words = plain_words(rest);
            let mut position = [0.0f32; 3];
            for value in &mut position {
                match words.next().and_then(plain_f32) {
                    Some(v) => *value = v,
                    None => return false,
                }
            }
            if words.next().is_some() {
                return false;
            }
            out.positions.push(position);
            true
        }
        [b'f', b' ' | b'\t', rest @ ..] => {
            let (first, reach) = (out.corners.len(), out.reach[0]);
            let defined = out.positions.len() as i64;
            let plain = 'face: {
                for word in plain_words(rest) {
                    // 1-based; a plain word has at most nine digits, so no overflow.
                    let index = match word.len() {
                        1..=9 if word.iter().all(u8::is_ascii_digit) => {
                            word.iter().fold(0i64, |n, &d| n * 10 + (d - b'0') as i64) - 1
                        }
                        _ => -1,
                    };
                    // Not plain, 0, or out of range: the general reading says which.
                    if index < 0 || (exact && index >= defined) {
                        break 'face false;
                    }
                    let ahead = &mut out.reach[0].ahead;
                    *ahead = (*ahead).max(index - defined);
                    out.corners.push([index as u32, NONE, NONE]);
                }
                out.corners.len() - first >= 3
            };
            if !plain {
                out.corners.truncate(first);
                out.reach[0] = reach;
                return false;
            }
            out.sizes.push((out.corners.len() - first) as u32);
            true
        }
        _ => false,
    }
}

/// The words of a plain line: split at spaces and tabs (other whitespace is not plain).
fn plain_words(rest: &[u8]) -> impl Iterator<Item = &[u8]> {
    rest.split(|&b| b == b' ' || b == b'\t')
        .filter(|word| !word.is_empty())
}

/// One `v`, `v/vt`, `v//vn` or `v/vt/vn` word of a face, resolved (see [`parse_piece`]).
fn face_corner(word: &str, exact: bool, out: &mut Statements) -> Result<Corner, String> {
    let lens = [out.positions.len(), out.texcoords.len(), out.normals.len()];
    let mut corner = [NONE; 3];
    let (mut slot, mut begin) = (0, 0);
    for (i, b) in word.bytes().chain([b'/']).enumerate() {
        if b != b'/' {
            continue;
        }
        let part = &word[begin..i];
        begin = i + 1;
        if !part.is_empty() {
            let what = ["vertex", "texture", "normal"][slot];
            let at = |e: String| format!("{what} index {part}: {e}");
            let value = parse_index(part).ok_or_else(|| at("is not an integer".into()))?;
            let len = lens[slot] as i64;
            let index = match value {
                0 => return Err(at("0 is not a valid OBJ index".into())),
                v if v > 0 => v - 1,
                v => len + v,
            };
            let reach = &mut out.reach[slot];
            if exact || value > 0 {
                if exact && !(0..len).contains(&index) {
                    return Err(at(format!("out of range ({len} defined so far)")));
                }
                reach.ahead = reach.ahead.max(index - len);
                corner[slot] = u32::try_from(index).map_err(|_| at("is too large".into()))?;
            } else {
                // Counted from the piece's start: joining adds the pieces before it.
                reach.behind = reach.behind.min(index);
                out.relative.push((out.corners.len(), slot, index));
                corner[slot] = 0;
            }
        }
        slot += 1;
        if slot == 3 {
            break;
        }
    }
    if corner[0] == NONE {
        return Err(format!("face corner {word:?} has no vertex index"));
    }
    Ok(corner)
}

/// A decimal integer with an optional sign, as `i64::from_str` reads it but without its
/// generality (this is most of a face line).
fn parse_index(text: &str) -> Option<i64> {
    let (negative, digits) = match text.as_bytes() {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        all => (false, all),
    };
    if digits.is_empty() || digits.len() > 18 {
        return text.parse().ok(); // empty, or long enough to overflow: the library decides
    }
    let mut value = 0i64;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        value = value * 10 + (d - b'0') as i64;
    }
    Some(if negative { -value } else { value })
}

/// The mesh the pieces' statements describe: positions alone keep the file's vertices; with
/// texture coordinates or normals on every corner, a vertex per distinct corner (glTF has one
/// index per vertex).
fn build_mesh(mut pieces: Vec<Statements>) -> RawMesh {
    let every = |slot: usize| {
        pieces
            .par_iter()
            .all(|p| p.corners.par_iter().all(|c| c[slot] != NONE))
    };
    let (with_uv, with_normals) = (every(1), every(2));
    let concat = |pick: fn(&mut Statements) -> &mut Vec<[f32; 3]>, pieces: &mut [Statements]| {
        let mut all = std::mem::take(pick(&mut pieces[0]));
        for piece in &mut pieces[1..] {
            all.append(pick(piece));
        }
        all
    };
    let positions = concat(|p| &mut p.positions, &mut pieces);
    if !(with_uv || with_normals) {
        // Positions alone: the file's vertex order and count, triangles fanned piece by piece.
        return RawMesh {
            positions,
            triangles: fan_pieces(&pieces),
            ..RawMesh::default()
        };
    }
    let normals = concat(|p| &mut p.normals, &mut pieces);
    let texcoords: Vec<[f32; 2]> = pieces
        .iter_mut()
        .flat_map(|p| p.texcoords.drain(..))
        .collect();
    let mut mesh = RawMesh {
        texcoords: with_uv.then(Vec::new),
        normals: with_normals.then(Vec::new),
        ..RawMesh::default()
    };
    let mut map: HashMap<Corner, u32> = HashMap::new();
    let mut ids = Vec::new();
    for piece in &pieces {
        for polygon in polygons(piece) {
            ids.clear();
            for c in polygon {
                let key = [
                    c[0],
                    if with_uv { c[1] } else { NONE },
                    if with_normals { c[2] } else { NONE },
                ];
                let id = *map.entry(key).or_insert_with(|| {
                    mesh.positions.push(positions[c[0] as usize]);
                    if let Some(uvs) = mesh.texcoords.as_mut() {
                        // OBJ's v runs up, glTF's runs down.
                        let t = texcoords[c[1] as usize];
                        uvs.push([t[0], 1.0 - t[1]]);
                    }
                    if let Some(ns) = mesh.normals.as_mut() {
                        ns.push(normals[c[2] as usize]);
                    }
                    (mesh.positions.len() - 1) as u32
                });
                ids.push(id);
            }
            fan(&ids, &mut mesh.triangles);
        }
    }
    mesh
}

/// The corners of each polygon of a piece.
fn polygons(piece: &Statements) -> impl Iterator<Item = &[Corner]> {
    let mut start = 0;
    piece.sizes.iter().map(move |&size| {
        let polygon = &piece.corners[start..start + size as usize];
        start += size as usize;
        polygon
    })
}

/// The fans of every polygon by their position indices, each piece on its own core, written
/// into one list where each piece's triangles go.
fn fan_pieces(pieces: &[Statements]) -> Vec<[u32; 3]> {
    let counts: Vec<usize> = pieces
        .iter()
        .map(|p| p.corners.len() - 2 * p.sizes.len())
        .collect();
    let mut triangles = vec![[0u32; 3]; counts.iter().sum()];
    let mut rest = triangles.as_mut_slice();
    let mut shares = Vec::with_capacity(pieces.len());
    for &count in &counts {
        let (share, after) = rest.split_at_mut(count);
        shares.push(share);
        rest = after;
    }
    shares
        .into_par_iter()
        .zip(pieces)
        .for_each(|(share, piece)| {
            let mut out = share.iter_mut();
            for polygon in polygons(piece) {
                for k in 1..polygon.len() - 1 {
                    if let Some(t) = out.next() {
                        *t = [polygon[0][0], polygon[k][0], polygon[k + 1][0]];
                    }
                }
            }
        });
    triangles
}

/// Triangulates a polygon as a fan around its first corner.
pub(super) fn fan(ids: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..ids.len().saturating_sub(1) {
        out.push([ids[0], ids[k], ids[k + 1]]);
    }
}

fn floats<const N: usize>(words: &mut std::str::SplitAsciiWhitespace) -> Result<[f32; N], String> {
    let mut out = [0.0f32; N];
    for value in out.iter_mut() {
        let word = words
            .next()
            .ok_or_else(|| format!("expected {N} numbers"))?;
        *value = match plain_f32(word.as_bytes()) {
            Some(v) => v,
            None => word
                .parse()
                .map_err(|_| format!("{word:?} is not a number"))?,
        };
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

    /// A file of more than [`PARALLEL_FROM_BYTES`]: a strip of quads, every corner with a
    /// texture and a normal index, written with positive and negative indices, comments and
    /// statements continued over lines.
    fn large_obj(negative_every: usize) -> String {
        use std::fmt::Write;
        let mut text = String::new();
        let columns = 40_000;
        for i in 0..columns {
            let x = i as f32 * 0.001;
            writeln!(text, "v {x} 0 0\nv {x} 1 0 # a comment\nvt {x} 0\nvt {x} 1").unwrap();
            if i % 7 == 0 {
                writeln!(text, "vn 0 \\\n 0 1").unwrap();
            } else {
                writeln!(text, "vn 0 0 1").unwrap();
            }
            if i > 0 {
                let (a, b, c, d) = (2 * i - 1, 2 * i + 1, 2 * i + 2, 2 * i);
                let n = i + 1;
                if i % negative_every == 0 {
                    // The same corners, counted back from the last ones read.
                    writeln!(text, "f -4/-4/-2 -2/-2/-1 -1/-1/-1 -3/-3/-2").unwrap();
                } else {
                    writeln!(
                        text,
                        "f {a}/{a}/{} {b}/{b}/{n} {c}/{c}/{n} {d}/{d}/{}",
                        n - 1,
                        n - 1
                    )
                    .unwrap();
                }
            }
        }
        text
    }

    #[test]
    fn a_file_parsed_in_pieces_is_the_file_parsed_whole() {
        for negative_every in [1, 3, 1000] {
            let text = large_obj(negative_every);
            assert!(text.len() > PARALLEL_FROM_BYTES);
            let pieces = pieces_at_line_ends(text.as_bytes(), 8, |_| false);
            assert!(pieces.len() > 1 && pieces.last().unwrap().end == text.len());
            let whole = build_mesh(vec![parse_piece(&text, true).unwrap()]);
            let meter = Meter::counting();
            let parsed = parse_obj_metered(&text, &meter).unwrap();
            assert_eq!(
                parsed, whole,
                "negative indices every {negative_every} faces"
            );
            assert_eq!(
                meter.done(),
                text.len() as u64,
                "every piece's bytes counted"
            );
            assert_eq!(parsed.triangles.len(), 2 * (40_000 - 1));
        }
    }

    #[test]
    fn an_index_past_the_vertices_read_so_far_is_an_error_in_pieces_too() {
        // A face that names a vertex defined only later in the file (in a later piece), and one
        // counting back past the file's start: the messages of the whole-file parse.
        let text = large_obj(1000);
        let lines = text.lines().count();
        for (face, line) in [("f 1 2 79999", lines / 3), ("f -1 -2 -90000", lines / 2)] {
            let mut damaged: Vec<&str> = text.lines().collect();
            damaged.insert(line, face);
            let damaged = damaged.join("\n");
            let err = parse_obj(&damaged).unwrap_err();
            assert!(
                err.starts_with(&format!("line {}:", line + 1)) && err.contains("out of range"),
                "{err}"
            );
        }
    }

    /// What a piece's statements hold, to compare two readings of it.
    fn held(s: &Statements) -> impl PartialEq + std::fmt::Debug {
        let bits = |p: &[[f32; 3]]| p.iter().map(|v| v.map(f32::to_bits)).collect::<Vec<_>>();
        let reach = s.reach.map(|r| (r.ahead, r.behind));
        let t = s
            .texcoords
            .iter()
            .map(|v| v.map(f32::to_bits))
            .collect::<Vec<_>>();
        let lists = (s.corners.clone(), s.sizes.clone(), s.relative.clone(), t);
        (bits(&s.positions), bits(&s.normals), lists, reach)
    }

    #[test]
    fn plain_lines_read_as_the_general_reading_reads_them() {
        let lines = [
            "v 1 2 3",
            "v -0.5 +2.25 .5",
            "v\t2.699945\t0.000000\t-0.008796",
            "v 16777217 0.1 0.2",
            "v 1e3 2 3",
            "v 1 2 3 1.0",
            "v 1 2",
            "v 1 2 x",
            "vt 0.5 0.5",
            "vn 0 0 1",
            "f 1 2 3",
            "f 1  2   3 ",
            "f 0001 2 3 4 5",
            "f 1 2",
            "f 0 1 2",
            "f 1 2 99",
            "f -1 -2 -3",
            "f 1/1 2/1 3/1",
            "f 1//1 2//1 3//1",
            "f 1234567890 1 2",
            "f 1 2 3 # a comment",
            "f 3 2 1\r",
        ];
        for exact in [true, false] {
            for line in lines {
                let mut both = Statements::default();
                let mut general = Statements::default();
                for prefix in [
                    "v 0 0 0", "v 1 0 0", "v 0 1 0", "v 1 1 0", "v 2 2 2", "vt 0 0", "vn 0 0 1",
                ] {
                    statement(prefix, exact, &mut both).unwrap();
                    general_statement(prefix, exact, &mut general).unwrap();
                }
                let read = statement(line, exact, &mut both);
                let expected = general_statement(line, exact, &mut general);
                assert_eq!(read, expected, "{line:?}, exact {exact}");
                assert_eq!(held(&both), held(&general), "{line:?}, exact {exact}");
            }
        }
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
