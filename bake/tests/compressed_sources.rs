//! Compressed glTF sources (issue #19): the shared meshes compressed by glTF-Transform's CLI
//! (`tests/data/compressed/make.sh`: Draco, meshopt over quantization, quantization alone)
//! bake like the uncompressed files, into plain glTF; a damaged stream is an error, never a panic.

use glam::Vec3;
use sketch_bake::{bake, Cache, Params, Progress};
use sketch_formats::{accessor, read_baked, BakedAsset, GltfDocument};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn meshes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes")
}

fn compressed(name: &str) -> PathBuf {
    meshes().join("../compressed").join(name)
}

/// Bakes `input` into `dir` through the library's whole pipeline, welding at `weld_tolerance`,
/// and reads the result back.
fn bake_into(
    dir: &Path,
    input: &Path,
    weld_tolerance: f64,
    cache: &Cache,
) -> (BakedAsset, sketch_bake::BakeReport) {
    let stem = input.file_stem().unwrap().to_string_lossy();
    let output = dir.join(format!("{stem}.baked.glb"));
    let mut params = Params::default();
    params.weld.tolerance = weld_tolerance;
    let report = bake(input, &output, &params, cache, Progress::hidden())
        .unwrap_or_else(|e| panic!("{}: {e}", input.display()));
    (read_baked(&output).unwrap(), report)
}

/// One vertex of a baked mesh, for comparing two bakes.
struct Vertex {
    /// In the mesh's bounding box scaled to a unit longest side (which a quantizer's scale and
    /// offset leave where it was).
    position: [f32; 3],
    normal: [f32; 3],
    direction: [f32; 3],
    weight: f32,
}

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The vertices of mesh `mesh`, all its primitives together.
fn mesh_vertices(asset: &BakedAsset, mesh: usize) -> Vec<Vertex> {
    let mut out = Vec::new();
    for baked in asset.primitives.iter().filter(|p| p.mesh == mesh) {
        let gltf_mesh = asset.gltf.meshes().nth(mesh).unwrap();
        let primitive = gltf_mesh.primitives().nth(baked.primitive).unwrap();
        let read = |semantic| {
            let a = primitive.get(&semantic).unwrap();
            accessor::read_f32::<3>(&a, &asset.document.bin).unwrap()
        };
        let normals = read(gltf::Semantic::Normals);
        for (i, p) in read(gltf::Semantic::Positions).into_iter().enumerate() {
            out.push(Vertex {
                position: p,
                normal: normals[i],
                direction: baked.directions[i],
                weight: baked.weights[i],
            });
        }
    }
    let (lo, hi) = out.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(v.position.into()), hi.max(v.position.into())),
    );
    let side = (hi - lo).max_element().max(1e-30);
    for v in &mut out {
        v.position = ((Vec3::from(v.position) - lo) / side).into();
    }
    out
}

/// The angle between the baked stroke lines (sign-free) of every confident vertex of
/// `compressed` and of the original's vertex at the same place, in degrees; and the share of
/// the compressed file's vertices that found one. Where a crease splits a vertex (one copy per
/// face normal, each with its direction in its own tangent plane), the copy with the closest
/// normal is the same vertex.
fn direction_errors(original: &BakedAsset, compressed: &BakedAsset) -> (Vec<f32>, f32) {
    const CELL: f32 = 1.0 / 128.0;
    // Far above 14-bit quantization (6e-5 of the longest side), far below the vertex spacing.
    const SAME_PLACE: f32 = 5e-4;
    let meshes = original.gltf.meshes().len();
    assert_eq!(compressed.gltf.meshes().len(), meshes, "mesh count");
    let mut errors = Vec::new();
    let (mut matched, mut total) = (0usize, 0usize);
    for mesh in 0..meshes {
        let reference = mesh_vertices(original, mesh);
        let key = |p: [f32; 3]| p.map(|c| (c / CELL).floor() as i32);
        let mut grid: HashMap<[i32; 3], Vec<usize>> = HashMap::new();
        for (i, v) in reference.iter().enumerate() {
            grid.entry(key(v.position)).or_default().push(i);
        }
        for vertex in mesh_vertices(compressed, mesh) {
            total += 1;
            let p = vertex.position;
            let c = key(p);
            // (not at the same place, normals disagree, index)
            let mut best = (true, f32::INFINITY, usize::MAX);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for &i in grid
                            .get(&[c[0] + dx, c[1] + dy, c[2] + dz])
                            .into_iter()
                            .flatten()
                        {
                            let q = reference[i].position;
                            let dist = (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f32>().sqrt();
                            let candidate = (
                                dist > SAME_PLACE,
                                -dot(vertex.normal, reference[i].normal),
                                i,
                            );
                            if (candidate.0, candidate.1) < (best.0, best.1) {
                                best = candidate;
                            }
                        }
                    }
                }
            }
            if best.0 {
                continue;
            }
            matched += 1;
            let (d, e) = (vertex.direction, reference[best.2].direction);
            // Where the original has no clear direction, any direction is as good as another.
            if reference[best.2].weight < 0.5 {
                continue;
            }
            let norm = |v: [f32; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let (nd, ne) = (norm(d), norm(e));
            if nd < 1e-6 || ne < 1e-6 {
                continue;
            }
            let cos = (dot(d, e) / (nd * ne)).abs();
            errors.push(cos.min(1.0).acos().to_degrees());
        }
    }
    (errors, matched as f32 / total.max(1) as f32)
}

fn percentile(sorted: &[f32], q: f32) -> f32 {
    sorted[((sorted.len() - 1) as f32 * q).round() as usize]
}

#[test]
fn compressed_sources_bake_like_the_uncompressed_files() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::disabled().in_memory();
    // (source, its compressed copies, the weld tolerance both bakes use).
    let default = Params::default().weld.tolerance;
    let cases: &[(&str, &[&str], f64)] = &[
        ("bunny_38k", &["draco", "meshopt"], default),
        ("fandisk", &["draco", "meshopt", "quantize"], default),
        // The engine's parts have cracks a few millionths of a part wide, which the default
        // tolerance (1e-6 of the box) keeps open and 14-bit quantization (a step of 6e-5) closes:
        // the compressed file is then another surface, whose strokes flow across the closed
        // cracks (median 1.1 deg, p90 43 deg at the default). Welded above the quantization
        // step, both bakes see one surface.
        ("2CylinderEngine", &["draco", "meshopt"], 1e-4),
        ("suzanne_seams", &["draco", "meshopt"], default),
        ("box_textured", &["draco", "meshopt", "quantize"], default),
    ];
    let mut table = String::new();
    let mut failed = Vec::new();
    for &(model, codecs, tolerance) in cases {
        let original = meshes().join(format!("{model}.glb"));
        let (original, _) = bake_into(dir.path(), &original, tolerance, &cache);
        for codec in codecs {
            let source = compressed(&format!("{model}.{codec}.glb"));
            let (baked, report) = bake_into(dir.path(), &source, tolerance, &cache);
            assert!(
                !report.compression.is_empty(),
                "{model}.{codec}: the report names the compression"
            );
            // Written plain: no codec left for a viewer (or our runtime) to need.
            let json = &baked.document.json;
            for key in ["extensionsUsed", "extensionsRequired"] {
                let list = json.get(key).and_then(|v| v.as_array());
                for name in list.into_iter().flatten() {
                    let name = name.as_str().unwrap();
                    assert!(
                        !name.contains("draco")
                            && !name.contains("meshopt")
                            && !name.contains("quantization"),
                        "{model}.{codec}: {key} still names {name}"
                    );
                }
            }
            let (mut errors, matched) = direction_errors(&original, &baked);
            assert!(
                matched > 0.95,
                "{model}.{codec}: only {matched} of the vertices found"
            );
            if errors.is_empty() {
                // A box: no vertex has a clear direction in either file.
                table += &format!("{model}.{codec}: no confident vertex\n");
                continue;
            }
            errors.sort_by(f32::total_cmp);
            let (median, p90) = (percentile(&errors, 0.5), percentile(&errors, 0.9));
            table += &format!(
                "{model}.{codec}: {} confident vertices, median {median:.2} deg, p90 {p90:.2} deg ({:.1} % matched)\n",
                errors.len(),
                matched * 100.0
            );
            if !(median < 0.5 && p90 < 2.0) {
                failed.push(format!("{model}.{codec}"));
            }
        }
    }
    eprintln!("{table}");
    assert!(
        failed.is_empty(),
        "directions differ in {failed:?}:\n{table}"
    );
}

/// A GLB's JSON and binary chunk.
fn split_glb(glb: &[u8]) -> (serde_json::Value, Vec<u8>) {
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let json = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    (json, glb[20 + json_len + 8..].to_vec())
}

/// Where the first compressed stream's byteOffset and byteLength are in the JSON: the Draco
/// bufferView's, or the meshopt extension's of the first view.
fn stream_pointer(json: &serde_json::Value) -> &'static str {
    match json.pointer("/bufferViews/0/extensions/EXT_meshopt_compression") {
        Some(_) => "/bufferViews/0/extensions/EXT_meshopt_compression",
        None => "/bufferViews/0",
    }
}

fn glb(json: serde_json::Value, bin: Vec<u8>) -> Vec<u8> {
    GltfDocument {
        json,
        bin,
        compression: Vec::new(),
    }
    .to_glb()
}

#[test]
fn damaged_streams_are_errors_not_panics() {
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    for name in [
        "fandisk.draco.glb",
        "fandisk.meshopt.glb",
        "suzanne_seams.draco.glb",
    ] {
        let path = compressed(name);
        let (json, bin) = split_glb(&std::fs::read(&path).unwrap());
        let stream = json.pointer(stream_pointer(&json)).unwrap();
        let offset = stream["byteOffset"].as_u64().unwrap_or(0) as usize;
        let length = stream["byteLength"].as_u64().unwrap() as usize;
        // Cut short: the stream's declared length ends early, the file well-formed around it.
        for keep in [1, 16, length / 2, length - 1] {
            let mut json = json.clone();
            json.pointer_mut(stream_pointer(&json.clone())).unwrap()["byteLength"] = keep.into();
            let err = GltfDocument::parse(&glb(json, bin.clone()), &path)
                .map(|_| ())
                .expect_err(&format!("{name} with {keep} of {length} stream bytes"));
            assert!(err.to_string().contains(name), "{err}");
        }
        // Flipped bytes: an error, or geometry that the rest of the load checks like any other.
        let mut refused = 0;
        for _ in 0..300 {
            let mut damaged = bin.clone();
            for _ in 0..1 + next() % 4 {
                let at = offset + (next() as usize) % length;
                damaged[at] ^= 1 << (next() % 8);
            }
            let bytes = glb(json.clone(), damaged);
            match GltfDocument::parse(&bytes, &path) {
                Err(_) => refused += 1,
                Ok(doc) => {
                    let _ = sketch_bake::mesh::surface_meshes(&doc);
                }
            }
        }
        eprintln!("{name}: {refused} of 300 damaged streams refused");
    }
}

#[test]
fn inspect_names_the_compression() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sketch-bake"))
        .arg("inspect")
        .arg(compressed("fandisk.meshopt.glb"))
        .arg(compressed("fandisk.draco.glb"))
        .arg(meshes().join("fandisk.glb"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("compression: EXT_meshopt_compression, KHR_mesh_quantization"),
        "{text}"
    );
    assert!(
        text.contains("compression: KHR_draco_mesh_compression"),
        "{text}"
    );
    assert!(text.contains("compression: none"), "{text}");
}
