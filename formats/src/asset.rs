//! Reading and writing a whole baked asset: the source glTF plus the `SKETCH_pencil` data.

use crate::corners::CornerColours;
use crate::extension::*;
use crate::ktx2::{Ktx2Texture, Supercompression, TexelFormat};
use crate::lines::MeshLines;
use crate::{Container, DataError, FormatError, GltfDocument, Limits, Located, ReadPolicy};
use serde_json::{json, Value};
use std::path::Path;

/// (mesh index, primitive index within the mesh).
pub type PrimitiveKey = (usize, usize);

/// The baked data of one mesh primitive, one entry per vertex of that primitive.
#[derive(Debug, Clone, PartialEq)]
pub struct PrimitiveBake {
    pub mesh: usize,
    pub primitive: usize,
    /// Unit stroke direction, tangent to the surface, model space.
    pub directions: Vec<[f32; 3]>,
    /// Principal curvatures (k1, k2), k1 ≥ k2.
    pub curvatures: Vec<[f32; 2]>,
    /// Confidence of the direction, 0 (umbilic / flat) to 1.
    pub weights: Vec<f32>,
    /// The corner colouring of the primitive's triangles (SPEC 3.3); assets baked before it
    /// existed have none, and a reader colours their corners itself. Read back, only its
    /// vertex count is checked here: [`CornerColours::check`] it against the triangles.
    pub corners: Option<CornerColours>,
}

/// Textures every baked asset carries.
#[derive(Debug, Clone, PartialEq)]
pub struct BakedTextures {
    pub tam: Ktx2Texture,
    /// Mean brightness of each TAM layer.
    pub tam_tones: Vec<f32>,
    pub paper_albedo: Ktx2Texture,
    pub paper_relief: Ktx2Texture,
}

/// Everything a bake adds to a source document.
#[derive(Debug, Clone, PartialEq)]
pub struct Bake {
    pub generator: String,
    pub source: SourceInfo,
    pub parameters: Value,
    pub principal_direction: PrincipalDirection,
    pub primitives: Vec<PrimitiveBake>,
    /// Normals to add to primitives whose source had none.
    pub added_normals: Vec<(PrimitiveKey, Vec<[f32; 3]>)>,
    pub textures: BakedTextures,
    /// How the embedded KTX2 textures store their levels.
    pub supercompression: Supercompression,
    /// Where the paper's two textures go.
    pub paper: PaperStorage,
    /// Feature lines (SPEC 5), per mesh; none for a bake without them.
    pub feature_lines: Vec<MeshLines>,
}

/// Where the paper's albedo and relief go.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum PaperStorage {
    /// Inside the glTF's binary buffer.
    #[default]
    Embedded,
    /// Two `.ktx2` files beside the asset, written separately with [`write_ktx2`] and shareable
    /// by many assets, as their URIs relative to the asset.
    Sidecar { albedo: String, relief: String },
}

/// Where the TAM goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TamStorage {
    /// Inside the glTF's binary buffer.
    Embedded,
    /// A `.ktx2` file beside the asset, written separately with [`write_ktx2`] and shareable
    /// by many assets; the string is its URI relative to the asset.
    Sidecar(String),
}

/// A baked asset as read back.
#[derive(Debug)]
pub struct BakedAsset {
    pub document: GltfDocument,
    pub gltf: gltf::Document,
    pub extension: RootExtension,
    pub primitives: Vec<PrimitiveBake>,
    pub textures: BakedTextures,
    /// Feature lines of the meshes that have them (SPEC 5).
    pub feature_lines: Vec<MeshLines>,
}

fn is_triangles(primitive: &Value) -> bool {
    matches!(
        primitive.get("mode").and_then(Value::as_u64).unwrap_or(4),
        4..=6
    )
}

/// (mesh, primitive) of every triangle primitive, in file order.
pub fn triangle_primitives(json: &Value) -> Vec<(usize, usize)> {
    let meshes = json.get("meshes").and_then(Value::as_array);
    meshes
        .into_iter()
        .flatten()
        .enumerate()
        .flat_map(|(m, mesh)| {
            let prims = mesh.get("primitives").and_then(Value::as_array);
            prims
                .into_iter()
                .flatten()
                .enumerate()
                .filter(|(_, p)| is_triangles(p))
                .map(move |(p, _)| (m, p))
        })
        .collect()
}

fn position_count(
    gltf: &gltf::Document,
    mesh: usize,
    primitive: usize,
) -> Result<usize, DataError> {
    gltf.meshes()
        .nth(mesh)
        .and_then(|m| m.primitives().nth(primitive))
        .and_then(|p| p.get(&gltf::Semantic::Positions))
        .map(|a| a.count())
        .ok_or_else(|| DataError::new(format!("mesh {mesh} primitive {primitive} has no POSITION")))
}

fn check_has_normals(json: &Value, mesh: usize, primitive: usize) -> Result<(), DataError> {
    match json["meshes"][mesh]["primitives"][primitive]["attributes"].get("NORMAL") {
        Some(_) => Ok(()),
        None => Err(DataError::new(format!(
            "mesh {mesh} primitive {primitive} has no NORMAL attribute"
        ))),
    }
}

fn check_primitive(bake: &PrimitiveBake, vertices: usize) -> Result<(), DataError> {
    let at = format!("mesh {} primitive {}", bake.mesh, bake.primitive);
    check_lengths(&at, bake, vertices)?;
    check_directions(&at, &bake.directions)?;
    check_curvatures(&at, &bake.curvatures)?;
    check_weights(&at, &bake.weights)
}

/// Every stream of the bake has one value per vertex.
fn check_lengths(at: &str, bake: &PrimitiveBake, vertices: usize) -> Result<(), DataError> {
    for (name, len) in [
        (DIRECTION_ATTRIBUTE, bake.directions.len()),
        (CURVATURES_ATTRIBUTE, bake.curvatures.len()),
        (WEIGHT_ATTRIBUTE, bake.weights.len()),
        (
            "corners.vertexColours",
            bake.corners
                .as_ref()
                .map_or(vertices, |c| c.vertex_colours.len()),
        ),
    ] {
        if len != vertices {
            return Err(DataError::new(format!(
                "{at}: {name} has {len} values for {vertices} vertices"
            )));
        }
    }
    Ok(())
}

fn check_directions(at: &str, directions: &[[f32; 3]]) -> Result<(), DataError> {
    for (i, d) in directions.iter().enumerate() {
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if !(len - 1.0).abs().lt(&1e-3) {
            return Err(DataError::new(format!(
                "{at}: direction of vertex {i} is not unit length ({d:?})"
            )));
        }
    }
    Ok(())
}

fn check_curvatures(at: &str, curvatures: &[[f32; 2]]) -> Result<(), DataError> {
    match curvatures
        .iter()
        .position(|k| !(k[0].is_finite() && k[1].is_finite() && k[0] >= k[1]))
    {
        Some(i) => Err(DataError::new(format!(
            "{at}: curvatures of vertex {i} are not finite with k1 >= k2 ({:?})",
            curvatures[i]
        ))),
        None => Ok(()),
    }
}

fn check_weights(at: &str, weights: &[f32]) -> Result<(), DataError> {
    match weights.iter().position(|w| !(0.0..=1.0).contains(w)) {
        Some(i) => Err(DataError::new(format!(
            "{at}: weight of vertex {i} is outside [0, 1] ({})",
            weights[i]
        ))),
        None => Ok(()),
    }
}

fn check_texture(
    name: &str,
    t: &Ktx2Texture,
    format: TexelFormat,
    layers: Option<u32>,
) -> Result<(), DataError> {
    if t.format != format {
        return Err(DataError::new(format!(
            "{name}: format {:?}, {format:?} expected",
            t.format
        )));
    }
    if let Some(layers) = layers {
        if t.layers != layers {
            return Err(DataError::new(format!(
                "{name}: {} layers, {layers} expected",
                t.layers
            )));
        }
    }
    if t.width != t.height || !t.width.is_power_of_two() {
        return Err(DataError::new(format!(
            "{name}: {}x{}, a square power-of-two size expected",
            t.width, t.height
        )));
    }
    if !t.has_full_mip_chain() {
        return Err(DataError::new(format!(
            "{name}: {} mip levels, a full chain of {} expected",
            t.levels.len(),
            crate::ktx2::full_mip_count(t.width, t.height)
        )));
    }
    Ok(())
}

fn check_textures(t: &BakedTextures) -> Result<(), DataError> {
    check_texture(
        "TAM",
        &t.tam,
        TexelFormat::R8Unorm,
        Some(t.tam_tones.len() as u32),
    )?;
    if t.tam_tones.iter().any(|v| !(0.0..=1.0).contains(v))
        || t.tam_tones.windows(2).any(|w| w[1] > w[0])
    {
        return Err(DataError::new(format!(
            "TAM tones must lie in [0, 1] and never increase: {:?}",
            t.tam_tones
        )));
    }
    check_texture(
        "paper albedo",
        &t.paper_albedo,
        TexelFormat::Rgba8Srgb,
        Some(1),
    )?;
    check_texture(
        "paper relief",
        &t.paper_relief,
        TexelFormat::Rgba8Unorm,
        Some(1),
    )
}

/// Adds the bake to the source document `doc` (taken, not copied: at 10M vertices its buffer
/// is half a gigabyte). Pure: nothing touches the disk.
pub fn bake_document(
    mut doc: GltfDocument,
    bake: &Bake,
    tam: &TamStorage,
) -> Result<GltfDocument, DataError> {
    let gltf = doc.typed()?;
    check_textures(&bake.textures)?;
    let wanted = triangle_primitives(&doc.json);
    for &(mesh, primitive) in &wanted {
        let mut matching = bake
            .primitives
            .iter()
            .filter(|b| (b.mesh, b.primitive) == (mesh, primitive));
        let data = matching.next().ok_or_else(|| {
            DataError::new(format!(
                "mesh {mesh} primitive {primitive} has no baked data"
            ))
        })?;
        if matching.next().is_some() {
            return Err(DataError::new(format!(
                "mesh {mesh} primitive {primitive} is baked twice"
            )));
        }
        check_primitive(data, position_count(&gltf, mesh, primitive)?)?;
        if let Some(corners) = &data.corners {
            check_corners(corners, &gltf, &doc, mesh, primitive)?;
        }
    }
    if let Some(extra) = bake
        .primitives
        .iter()
        .find(|b| !wanted.contains(&(b.mesh, b.primitive)))
    {
        return Err(DataError::new(format!(
            "baked data for mesh {} primitive {}, which is not a triangle primitive of the source",
            extra.mesh, extra.primitive
        )));
    }

    // Room for everything the bake appends, so the buffer is not grown by doubling (at 10M
    // vertices its slack was gigabytes of the bake's peak).
    doc.bin.reserve(appended_bytes(bake));
    for ((mesh, primitive), normals) in &bake.added_normals {
        let vertices = position_count(&gltf, *mesh, *primitive)?;
        if normals.len() != vertices {
            return Err(DataError::new(format!(
                "mesh {mesh} primitive {primitive}: {} normals for {vertices} vertices",
                normals.len()
            )));
        }
        let accessor = doc.push_f32_accessor(normals);
        doc.json["meshes"][mesh]["primitives"][primitive]["attributes"]["NORMAL"] = json!(accessor);
    }
    for &(mesh, primitive) in &wanted {
        check_has_normals(&doc.json, mesh, primitive)?;
    }
    for data in &bake.primitives {
        let mut extension = PrimitiveExtension {
            principal_direction: bake.principal_direction,
            ..PrimitiveExtension::default()
        };
        if let Some(corners) = &data.corners {
            extension.corners = Some(CornerAccessors {
                vertex_colours: doc.push_u8_accessor(&corners.vertex_colours),
                triangle_colours: doc.push_u8_accessor(&corners.triangle_colours),
            });
        }
        let direction = doc.push_f32_accessor(&data.directions);
        let curvatures = doc.push_f32_accessor(&data.curvatures);
        let weights: Vec<[f32; 1]> = data.weights.iter().map(|&w| [w]).collect();
        let weight = doc.push_f32_accessor(&weights);
        let prim = &mut doc.json["meshes"][data.mesh]["primitives"][data.primitive];
        prim["attributes"][&extension.direction] = json!(direction);
        prim["attributes"][&extension.curvatures] = json!(curvatures);
        prim["attributes"][&extension.weight] = json!(weight);
        set_extension(prim, json!(extension));
    }

    let embed =
        |doc: &mut GltfDocument, texture: &Ktx2Texture| -> Result<TextureSource, DataError> {
            let view = doc.push_buffer_view(&texture.to_bytes_with(bake.supercompression)?, None);
            Ok(TextureSource {
                buffer_view: Some(view),
                uri: None,
            })
        };
    let referenced = |uri: &String| TextureSource {
        buffer_view: None,
        uri: Some(uri.clone()),
    };
    let tam_source = match tam {
        TamStorage::Embedded => embed(&mut doc, &bake.textures.tam)?,
        TamStorage::Sidecar(uri) => referenced(uri),
    };
    let root = RootExtension {
        format_version: FORMAT_VERSION,
        generator: bake.generator.clone(),
        source: bake.source.clone(),
        bake_parameters: bake.parameters.clone(),
        tam: TonalArtMap {
            texture: tam_source,
            tones: bake.textures.tam_tones.clone(),
        },
        paper: Paper {
            albedo: match &bake.paper {
                PaperStorage::Embedded => embed(&mut doc, &bake.textures.paper_albedo)?,
                PaperStorage::Sidecar { albedo, .. } => referenced(albedo),
            },
            relief: match &bake.paper {
                PaperStorage::Embedded => embed(&mut doc, &bake.textures.paper_relief)?,
                PaperStorage::Sidecar { relief, .. } => referenced(relief),
            },
        },
    };
    set_extension(&mut doc.json, json!(root));
    for lines in &bake.feature_lines {
        crate::lines::write_mesh_lines(&mut doc, lines)?;
    }
    doc.declare_extension_used(EXTENSION_NAME);
    Ok(doc)
}

/// Checks a corner colouring against the triangles of `source`'s primitive.
fn check_corners(
    corners: &CornerColours,
    gltf: &gltf::Document,
    source: &GltfDocument,
    mesh: usize,
    primitive: usize,
) -> Result<(), DataError> {
    let at = |e: DataError| DataError::new(format!("mesh {mesh} primitive {primitive}: {e}"));
    let vertices = position_count(gltf, mesh, primitive)?;
    let triangles = gltf
        .meshes()
        .nth(mesh)
        .and_then(|m| m.primitives().nth(primitive))
        .ok_or_else(|| at(DataError::new("does not exist")))
        .and_then(|p| {
            crate::accessor::primitive_triangle_indices(&p, &source.bin, vertices).map_err(at)
        })?;
    corners.check(&triangles, vertices).map_err(at)
}

/// An upper bound of the bytes [`bake_document`] appends to the buffer: the streams, corner
/// colours, added normals, feature lines and embedded textures, each padded to 4 bytes.
pub fn appended_bytes(bake: &Bake) -> usize {
    let padded = |bytes: usize| bytes + 4;
    let primitives: usize = bake
        .primitives
        .iter()
        .map(|p| {
            let corners = p.corners.as_ref().map_or(0, |c| {
                padded(c.vertex_colours.len()) + padded(c.triangle_colours.len())
            });
            padded(12 * p.directions.len())
                + padded(8 * p.curvatures.len())
                + padded(4 * p.weights.len())
                + corners
        })
        .sum();
    let normals: usize = bake
        .added_normals
        .iter()
        .map(|(_, n)| padded(12 * n.len()))
        .sum();
    let lines: usize = bake
        .feature_lines
        .iter()
        .flat_map(|m| &m.sets)
        .map(|s| {
            padded(12 * s.positions.len())
                + padded(4 * s.arc_lengths.len())
                + padded(8 * s.segments.len())
        })
        .sum();
    let t = &bake.textures;
    let textures: usize = [&t.tam, &t.paper_albedo, &t.paper_relief]
        .iter()
        .map(|k| k.levels.iter().map(Vec::len).sum::<usize>() + 4096)
        .sum();
    primitives + normals + lines + textures
}

fn set_extension(object: &mut Value, value: Value) {
    if !object["extensions"].is_object() {
        object["extensions"] = json!({});
    }
    object["extensions"][EXTENSION_NAME] = value;
}

/// Writes the source document `source` with the bake added, atomically. A
/// [`TamStorage::Sidecar`] file is not written here.
pub fn write_baked(
    path: &Path,
    source: GltfDocument,
    bake: &Bake,
    container: Container,
    tam: &TamStorage,
) -> Result<(), FormatError> {
    bake_document(source, bake, tam)
        .at(path)?
        .write(path, container)
}

/// Writes a KTX2 file atomically (for a shared sidecar TAM).
pub fn write_ktx2(path: &Path, texture: &Ktx2Texture) -> Result<(), FormatError> {
    crate::write_atomic(path, &texture.to_bytes().at(path)?)
}

/// Reads a KTX2 file the user names (at most `max_image_bytes` of a regular file).
pub fn read_ktx2(path: &Path) -> Result<Ktx2Texture, FormatError> {
    let limits = Limits::default();
    let bytes = crate::read_regular_file(path, limits.max_image_bytes)?;
    Ktx2Texture::from_bytes_within(&bytes, &limits).at(path)
}

/// Reads and checks a baked asset: the extension, its version, every primitive's data and counts,
/// and the textures (a sidecar TAM is read from beside the file), with the default
/// [`ReadPolicy`].
pub fn read_baked(path: &Path) -> Result<BakedAsset, FormatError> {
    read_baked_with(path, &ReadPolicy::default())
}

/// [`read_baked`] under `policy` (a sidecar TAM above the asset needs an asset root).
pub fn read_baked_with(path: &Path, policy: &ReadPolicy) -> Result<BakedAsset, FormatError> {
    let bytes = crate::read_regular_file(path, policy.limits.max_file_bytes)?;
    let document = GltfDocument::parse_owned_with(bytes, path, policy)?;
    baked_from(document, path, policy)
}

/// [`read_baked_with`] of bytes already read from `path` (which names the file in errors and
/// anchors its referenced files).
pub fn parse_baked(
    bytes: &[u8],
    path: &Path,
    policy: &ReadPolicy,
) -> Result<BakedAsset, FormatError> {
    baked_from(GltfDocument::parse_with(bytes, path, policy)?, path, policy)
}

/// The baked asset in a parsed document.
fn baked_from(
    document: GltfDocument,
    path: &Path,
    policy: &ReadPolicy,
) -> Result<BakedAsset, FormatError> {
    let used = document
        .json
        .get("extensionsUsed")
        .and_then(Value::as_array);
    let declared = used.is_some_and(|u| u.iter().any(|v| v == EXTENSION_NAME));
    let root = document
        .json
        .pointer(&format!("/extensions/{EXTENSION_NAME}"));
    let root = match root {
        Some(root) if declared => root,
        _ => {
            return Err(FormatError::NotBaked {
                path: path.to_owned(),
                extension: EXTENSION_NAME,
            })
        }
    };
    let found = root
        .get("formatVersion")
        .and_then(Value::as_u64)
        .unwrap_or(0);
    if found != FORMAT_VERSION as u64 {
        return Err(FormatError::IncompatibleVersion {
            path: path.to_owned(),
            found: found.min(u32::MAX as u64) as u32,
            supported: FORMAT_VERSION,
        });
    }
    let extension: RootExtension = serde_json::from_value(root.clone())
        .map_err(|e| FormatError::invalid(path, format!("{EXTENSION_NAME} root object: {e}")))?;
    let gltf = document.typed().at(path)?;

    let mut primitives = Vec::new();
    for (mesh, primitive) in triangle_primitives(&document.json) {
        check_has_normals(&document.json, mesh, primitive).at(path)?;
        let vertices = position_count(&gltf, mesh, primitive).at(path)?;
        primitives.push(read_primitive(&document, &gltf, (mesh, primitive), vertices).at(path)?);
    }

    let limits = &policy.limits;
    let load = |name: &str, source: &TextureSource| -> Result<Ktx2Texture, FormatError> {
        let bytes = match (source.buffer_view, &source.uri) {
            (Some(view), None) => document.buffer_view_bytes(view).at(path)?.to_vec(),
            (None, Some(uri)) => policy.read_referenced(name, uri, path, limits.max_image_bytes)?,
            _ => Err(FormatError::invalid(
                path,
                format!("{name}: exactly one of bufferView and uri must be given"),
            ))?,
        };
        Ktx2Texture::from_bytes_within(&bytes, limits)
            .map_err(|e| FormatError::invalid(path, format!("{name}: {e}")))
    };
    let textures = BakedTextures {
        tam: load("TAM", &extension.tam.texture)?,
        tam_tones: extension.tam.tones.clone(),
        paper_albedo: load("paper albedo", &extension.paper.albedo)?,
        paper_relief: load("paper relief", &extension.paper.relief)?,
    };
    check_textures(&textures).at(path)?;
    let feature_lines = crate::lines::read_feature_lines(&document, &gltf).at(path)?;
    Ok(BakedAsset {
        document,
        gltf,
        extension,
        primitives,
        textures,
        feature_lines,
    })
}

/// Below this many vertices, a second thread costs more than it saves.
const PARALLEL_FROM_VERTICES: usize = 100_000;

/// The bake of a primitive of `vertices` vertices, read and checked.
fn read_primitive(
    document: &GltfDocument,
    gltf: &gltf::Document,
    (mesh, primitive): PrimitiveKey,
    vertices: usize,
) -> Result<PrimitiveBake, DataError> {
    let at = format!("mesh {mesh} primitive {primitive}");
    let prim = &document.json["meshes"][mesh]["primitives"][primitive];
    let ext: PrimitiveExtension =
        serde_json::from_value(prim["extensions"][EXTENSION_NAME].clone()).map_err(|e| {
            DataError::new(format!(
                "{at}: missing or invalid {EXTENSION_NAME} object ({e})"
            ))
        })?;
    let accessor = |name: &str| {
        prim["attributes"][name]
            .as_u64()
            .and_then(|i| gltf.accessors().nth(i as usize))
            .ok_or_else(|| DataError::new(format!("{at}: attribute {name} is missing")))
    };
    let named = |name: &str, e: DataError| DataError::new(format!("{at}: {name}: {e}"));
    let colours = |what: &str, index: usize| {
        let accessor = gltf.accessors().nth(index).ok_or_else(|| {
            DataError::new(format!(
                "{at}: corners.{what} names accessor {index}, which does not exist"
            ))
        })?;
        crate::accessor::read_u8(&accessor, &document.bin)
            .map_err(|e| DataError::new(format!("{at}: corners.{what}: {e}")))
    };
    let bin = &document.bin;
    // The streams are read and checked in two halves, on two cores for a large primitive.
    let read_directions = || {
        let directions = crate::accessor::read_f32::<3>(&accessor(&ext.direction)?, bin)
            .map_err(|e| named(&ext.direction, e))?;
        check_directions(&at, &directions)?;
        Ok(directions)
    };
    let read_rest = || -> Result<_, DataError> {
        let curvatures = crate::accessor::read_f32::<2>(&accessor(&ext.curvatures)?, bin)
            .map_err(|e| named(&ext.curvatures, e))?;
        check_curvatures(&at, &curvatures)?;
        let weights = crate::accessor::read_f32::<1>(&accessor(&ext.weight)?, bin)
            .map_err(|e| named(&ext.weight, e))?
            .into_flattened();
        check_weights(&at, &weights)?;
        let corners = match &ext.corners {
            Some(c) => Some(CornerColours {
                vertex_colours: colours("vertexColours", c.vertex_colours)?,
                triangle_colours: colours("triangleColours", c.triangle_colours)?,
            }),
            None => None,
        };
        Ok((curvatures, weights, corners))
    };
    let (directions, rest) = crate::parallel::join(
        vertices >= PARALLEL_FROM_VERTICES,
        read_directions,
        read_rest,
    );
    let (curvatures, weights, corners) = rest?;
    let bake = PrimitiveBake {
        mesh,
        primitive,
        directions: directions?,
        curvatures,
        weights,
        corners,
    };
    check_lengths(&at, &bake, vertices)?;
    Ok(bake)
}
