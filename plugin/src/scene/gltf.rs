//! glTF 2.0 import (.gltf with external or data-URI buffers, and .glb).
//!
//! Consumes a file path and an optional node name; produces a [`GltfModel`]: one
//! [`GltfPrimitive`] per triangle primitive (vertices already in model space, i.e. with the
//! node's world transform baked in), the decoded base-colour textures as RGBA8 sRGB, the
//! metallic-roughness / normal / emissive maps ([`MaterialMaps`]; the spawner puts them in the
//! `Material`), `TANGENT`s (into `MeshData::tangents`),
//! KHR_materials_emissive_strength folded into `emissive_nits`, and the KHR_lights_punctual
//! lights as components with model-space transforms (point/spot `intensity` in candela,
//! directional in lux, spot cone half-angles, the spot shining along the node's −Z). Nothing touches a
//! `World`: the scene spawner adds the results to the stores only once everything loaded.
//!
//! Baking the node transform into the vertices (rather than one entity per node) keeps
//! non-uniform scale and shear in a node hierarchy exact, which a TRS `Transform` cannot hold.
//!
//! Every buffer range, accessor type and index is checked before use (accessors are read by
//! `data.rs`, not `gltf`'s panicking reader), so a malformed or truncated file gives an error
//! naming the file and the problem, never a panic.

mod data;
#[cfg(test)]
mod tangent_tests;
#[cfg(test)]
mod tests;

use std::collections::HashMap;
use std::path::Path;

use glam::{Mat3, Mat4, Vec3, Vec4};
use gltf::accessor::Dimensions;
use gltf::khr_lights_punctual::Kind;
use gltf::mesh::{Mode, Semantic};

use crate::light::{DirectionalLight, LuminousIntensity, PointLight, SpotLight, SpotMode};
use crate::mesh::{Material, MeshData, TextureData, Vertex};
use crate::transform::Transform;
use data::{read_floats, read_indices, to_rgba8};

/// One triangle primitive of the file.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfPrimitive {
    /// `node/mesh#index`, for entity names and messages.
    pub name: String,
    /// Model-space vertices (node world transform applied), CCW front faces.
    pub mesh: MeshData,
    /// The primitive's material; `base_color_texture` is `None`, see `texture`.
    pub material: Material,
    /// Index into [`GltfModel::textures`] of the base-colour texture.
    pub texture: Option<usize>,
    /// The material's other maps, indices into [`GltfModel::material_maps`] (the spawner
    /// adds them to the `TextureStore` and the `Material`).
    pub maps: MaterialMaps,
}

/// A primitive's metallic-roughness, normal and emissive textures (indices into
/// [`GltfModel::material_maps`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MaterialMaps {
    /// Linear; G = roughness, B = metallic (multiplied into the factors by glTF's rules).
    pub metallic_roughness: Option<usize>,
    /// Linear tangent-space normals and the glTF `scale` of their XY.
    pub normal: Option<(usize, f32)>,
    /// sRGB; multiplied into `emissive_nits`.
    pub emissive: Option<usize>,
}

impl MaterialMaps {
    pub fn any(&self) -> bool {
        self.metallic_roughness.is_some() || self.normal.is_some() || self.emissive.is_some()
    }
}

/// A KHR_lights_punctual light, as the component it becomes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GltfLightKind {
    Directional(DirectionalLight),
    Point(PointLight),
    Spot(SpotLight),
}

#[derive(Clone, Debug, PartialEq)]
pub struct GltfLight {
    pub name: String,
    pub light: GltfLightKind,
    /// Model-space placement (scale dropped: it does not affect glTF lights).
    pub transform: Transform,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct GltfModel {
    pub primitives: Vec<GltfPrimitive>,
    pub textures: Vec<TextureData>,
    /// The glTF image index each texture was decoded from, so loads of different nodes of
    /// one file can share textures.
    pub texture_images: Vec<usize>,
    /// Decoded metallic-roughness, normal and emissive textures (see [`MaterialMaps`]).
    pub material_maps: Vec<TextureData>,
    pub lights: Vec<GltfLight>,
}

/// Why a glTF file could not be loaded; Display is `path: problem`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{path}: {problem}")]
pub struct GltfError {
    pub path: String,
    pub problem: String,
}

/// Deeper node chains are treated as a cycle (the JSON can express one).
const MAX_NODE_DEPTH: usize = 64;

/// Loads `path`; with `node`, only that node (first match by name) and its descendants.
pub fn load_gltf(path: &Path, node: Option<&str>) -> Result<GltfModel, GltfError> {
    let fail = |problem: String| GltfError {
        path: path.display().to_string(),
        problem,
    };
    let bytes = std::fs::read(path).map_err(|e| {
        fail(match e.kind() {
            std::io::ErrorKind::NotFound => "file not found".into(),
            _ => format!("cannot read: {e}"),
        })
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    // Our own checks should make the `gltf` crate and image decoders panic-free, but they are
    // third-party code fed user data: a panic there must still become an error, not a crash.
    match std::panic::catch_unwind(|| import(&bytes, base, node)) {
        Ok(result) => result.map_err(fail),
        Err(_) => Err(fail("malformed glTF (the importer panicked)".into())),
    }
}

fn import(bytes: &[u8], base: &Path, want: Option<&str>) -> Result<GltfModel, String> {
    // The GLB header states the file's length: say "truncated" plainly rather than relaying
    // whichever chunk parse error the cut happens to cause.
    if let Some(declared) = bytes.strip_prefix(b"glTF").and_then(|b| b.get(4..8)) {
        let declared =
            u32::from_le_bytes([declared[0], declared[1], declared[2], declared[3]]) as usize;
        if bytes.len() < declared {
            return Err(format!(
                "truncated GLB: the header declares {declared} bytes, the file has {}",
                bytes.len()
            ));
        }
    }
    // Parse, check the references gltf-json's validator dereferences unchecked (it indexes
    // `accessors` for POSITION before checking the index; found by `fuzz gltf`), then validate.
    let gltf::Gltf { document, blob } = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| format!("not a valid glTF or GLB file: {e}"))?;
    let json = document.into_json();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let refs = prim.attributes.values().chain(prim.indices.as_ref());
            if let Some(bad) = refs.map(|a| a.value()).find(|&a| a >= json.accessors.len()) {
                return Err(format!(
                    "not a valid glTF: mesh {m} primitive {p} refers to accessor {bad}, the file has {}",
                    json.accessors.len()
                ));
            }
        }
    }
    let document = gltf::Document::from_json(json)
        .map_err(|e| format!("not a valid glTF or GLB file: {e}"))?;
    let buffers = gltf::import_buffers(&document, Some(base), blob)
        .map_err(|e| format!("cannot load buffers: {e}"))?;
    // `gltf::Image::source` unwraps these (found by `fuzz gltf`): refuse them here instead.
    for (i, image) in document.as_json().images.iter().enumerate() {
        if image.buffer_view.is_some() && image.mime_type.is_none() {
            return Err(format!("image {i}: a bufferView image needs a mimeType"));
        }
        if image.buffer_view.is_none() && image.uri.is_none() {
            return Err(format!("image {i}: needs a uri or a bufferView"));
        }
    }
    for view in document.views() {
        let end = view.offset().checked_add(view.length());
        if end.is_none_or(|end| end > buffers[view.buffer().index()].len()) {
            return Err(format!(
                "buffer view {} runs past the end of buffer {} (file truncated?)",
                view.index(),
                view.buffer().index()
            ));
        }
    }

    let nodes = select_nodes(&document, want)?;
    let mut model = GltfModel::default();
    let mut textures: HashMap<usize, usize> = HashMap::new();
    let mut maps: HashMap<(usize, bool), usize> = HashMap::new();
    for (node, world) in nodes {
        let node_name = node
            .name()
            .map_or_else(|| format!("node{}", node.index()), str::to_owned);
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                let name = format!(
                    "{node_name}/{}#{}",
                    mesh.name().unwrap_or("mesh"),
                    prim.index()
                );
                let Some(mesh_data) = read_primitive(&prim, &buffers, &world, &name)? else {
                    continue;
                };
                let (material, texture) =
                    read_material(&prim.material(), base, &buffers, &mut textures, &mut model)?;
                let maps = read_maps(&prim.material(), base, &buffers, &mut maps, &mut model)?;
                model.primitives.push(GltfPrimitive {
                    name,
                    mesh: mesh_data,
                    material,
                    texture,
                    maps,
                });
            }
        }
        if let Some(light) = node.light() {
            model.lights.push(read_light(&light, &world, &node_name)?);
        }
    }
    Ok(model)
}

/// Every node to import with its world matrix: the whole default scene, or one subtree.
fn select_nodes<'a>(
    doc: &'a gltf::Document,
    want: Option<&str>,
) -> Result<Vec<(gltf::Node<'a>, Mat4)>, String> {
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            // No scene: every node that is nobody's child is a root.
            let children: std::collections::HashSet<usize> = doc
                .nodes()
                .flat_map(|n| n.children().map(|c| c.index()).collect::<Vec<_>>())
                .collect();
            doc.nodes()
                .filter(|n| !children.contains(&n.index()))
                .collect()
        }
    };
    // Depth-first pre-order with depths, so a subtree is a contiguous run.
    let mut all = Vec::new();
    for root in roots {
        walk(root, Mat4::IDENTITY, 0, &mut all)?;
    }
    let Some(name) = want else {
        return Ok(all.into_iter().map(|(n, m, _)| (n, m)).collect());
    };
    let Some(start) = all.iter().position(|(n, ..)| n.name() == Some(name)) else {
        let names: Vec<&str> = all.iter().filter_map(|(n, ..)| n.name()).take(20).collect();
        return Err(format!(
            "no node named \"{name}\" (nodes: {})",
            names.join(", ")
        ));
    };
    let depth = all[start].2;
    let end = all[start + 1..]
        .iter()
        .position(|(.., d)| *d <= depth)
        .map_or(all.len(), |p| start + 1 + p);
    Ok(all.drain(start..end).map(|(n, m, _)| (n, m)).collect())
}

fn walk<'a>(
    node: gltf::Node<'a>,
    parent: Mat4,
    depth: usize,
    out: &mut Vec<(gltf::Node<'a>, Mat4, usize)>,
) -> Result<(), String> {
    if depth > MAX_NODE_DEPTH {
        return Err(format!(
            "node hierarchy deeper than {MAX_NODE_DEPTH} levels (a cycle?)"
        ));
    }
    let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
    if !world.is_finite() {
        return Err(format!("node {} has a non-finite transform", node.index()));
    }
    out.push((node.clone(), world, depth));
    for child in node.children() {
        walk(child, world, depth + 1, out)?;
    }
    Ok(())
}

/// Reads one primitive into model space; `None` (with a warning) for points and lines.
fn read_primitive(
    prim: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
    world: &Mat4,
    name: &str,
) -> Result<Option<MeshData>, String> {
    let mode = prim.mode();
    if !matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    ) {
        log::warn!("glTF primitive {name}: {mode:?} is not drawable, skipped");
        return Ok(None);
    }
    let what = |s: &str| format!("{name}: {s}");
    let positions = prim
        .get(&Semantic::Positions)
        .ok_or_else(|| what("primitive has no POSITION attribute"))?;
    let positions = read_floats(&positions, buffers, &what("POSITION"), Dimensions::Vec3)?;
    let n = positions.len() / 3;
    let normals = match prim.get(&Semantic::Normals) {
        Some(acc) => Some(read_floats(
            &acc,
            buffers,
            &what("NORMAL"),
            Dimensions::Vec3,
        )?),
        None => None,
    };
    let uvs = match prim.get(&Semantic::TexCoords(0)) {
        Some(acc) => Some(read_floats(
            &acc,
            buffers,
            &what("TEXCOORD_0"),
            Dimensions::Vec2,
        )?),
        None => None,
    };
    let tangents = match prim.get(&Semantic::Tangents) {
        Some(acc) => Some(read_floats(
            &acc,
            buffers,
            &what("TANGENT"),
            Dimensions::Vec4,
        )?),
        None => None,
    };
    if normals.as_ref().is_some_and(|v| v.len() != n * 3)
        || uvs.as_ref().is_some_and(|v| v.len() != n * 2)
        || tangents.as_ref().is_some_and(|v| v.len() != n * 4)
    {
        return Err(what("attributes have different vertex counts"));
    }
    let raw = match prim.indices() {
        Some(acc) => read_indices(&acc, buffers).map_err(|e| what(&e))?,
        None => (0..n as u32).collect(), // non-indexed: every vertex once, in order
    };
    if let Some(bad) = raw.iter().find(|&&i| i as usize >= n) {
        return Err(what(&format!("index {bad} out of range ({n} vertices)")));
    }
    let mut indices = to_triangle_list(mode, &raw);
    if !indices.len().is_multiple_of(3) {
        return Err(what(&format!(
            "{} indices is not a whole number of triangles",
            indices.len()
        )));
    }

    let linear = Mat3::from_mat4(*world);
    let normal_matrix = linear.inverse().transpose();
    let mut vertices = Vec::with_capacity(n);
    for i in 0..n {
        let p = world.transform_point3(Vec3::from_slice(&positions[i * 3..]));
        if !p.is_finite() {
            return Err(what(&format!("vertex {i} has a non-finite position")));
        }
        let normal = normals.as_ref().map_or(Vec3::Y, |v| {
            (normal_matrix * Vec3::from_slice(&v[i * 3..])).normalize_or(Vec3::Y)
        });
        let uv = uvs.as_ref().map_or([0.0; 2], |v| [v[i * 2], v[i * 2 + 1]]);
        vertices.push(Vertex {
            position: p.to_array(),
            normal: normal.to_array(),
            uv,
        });
    }
    // A mirroring transform turns counter-clockwise triangles clockwise: swap to keep fronts.
    if linear.determinant() < 0.0 {
        for tri in indices.chunks_exact_mut(3) {
            tri.swap(1, 2);
        }
    }
    // Tangents follow the node's linear map; a mirroring one flips the bitangent's sign.
    let flip = linear.determinant().signum();
    let tangents = tangents.map_or_else(Vec::new, |t| {
        t.chunks_exact(4)
            .map(|t| {
                let xyz = linear * Vec3::new(t[0], t[1], t[2]);
                let w = if t[3] < 0.0 { -flip } else { flip };
                [xyz.x, xyz.y, xyz.z, w]
            })
            .collect()
    });
    let mut mesh = MeshData {
        name: name.to_owned(),
        vertices,
        indices,
        tangents,
    };
    if normals.is_none() {
        mesh.compute_normals();
    }
    Ok(Some(mesh))
}

fn to_triangle_list(mode: Mode, idx: &[u32]) -> Vec<u32> {
    match mode {
        // Strip: every other triangle flips winding; swap its first two to keep it CCW.
        Mode::TriangleStrip => (2..idx.len())
            .flat_map(|i| {
                if i % 2 == 0 {
                    [idx[i - 2], idx[i - 1], idx[i]]
                } else {
                    [idx[i - 1], idx[i - 2], idx[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..idx.len())
            .flat_map(|i| [idx[0], idx[i - 1], idx[i]])
            .collect(),
        _ => idx.to_vec(),
    }
}

fn read_material(
    mat: &gltf::Material,
    base: &Path,
    buffers: &[gltf::buffer::Data],
    cache: &mut HashMap<usize, usize>,
    model: &mut GltfModel,
) -> Result<(Material, Option<usize>), String> {
    let label = mat.name().map_or_else(
        || format!("material {}", mat.index().map_or(-1, |i| i as i64)),
        |n| format!("material \"{n}\""),
    );
    let pbr = mat.pbr_metallic_roughness();
    // glTF has no physical emissive unit; factor × KHR_materials_emissive_strength is read as nits.
    let emissive = Vec3::from(mat.emissive_factor()) * mat.emissive_strength().unwrap_or(1.0);
    let material = Material {
        base_color: Vec4::from(pbr.base_color_factor()),
        base_color_texture: None,
        metallic: pbr.metallic_factor(),
        roughness: pbr.roughness_factor(),
        reflectance: 0.5, // F0 = 4 %, glTF's default IOR of 1.5
        emissive_nits: emissive,
        blend: mat.alpha_mode() == gltf::material::AlphaMode::Blend,
        ..Material::default()
    };
    material.validate().map_err(|e| format!("{label}: {e}"))?;
    let Some(info) = pbr.base_color_texture() else {
        return Ok((material, None));
    };
    if info.tex_coord() != 0 {
        log::warn!(
            "glTF {label}: base colour texture uses TEXCOORD_{}, only set 0 is supported; ignored",
            info.tex_coord()
        );
        return Ok((material, None));
    }
    let image = info.texture().source();
    if let Some(&t) = cache.get(&image.index()) {
        return Ok((material, Some(t)));
    }
    let data = gltf::image::Data::from_source(image.source(), Some(base), buffers)
        .map_err(|e| format!("{label}: cannot decode image {}: {e}", image.index()))?;
    let rgba8 = to_rgba8(&data).map_err(|e| format!("{label}: image {}: {e}", image.index()))?;
    let name = image
        .name()
        .map_or_else(|| format!("image{}", image.index()), str::to_owned);
    model.textures.push(TextureData {
        name,
        width: data.width,
        height: data.height,
        rgba8,
        srgb: true,
    });
    model.texture_images.push(image.index());
    cache.insert(image.index(), model.textures.len() - 1);
    Ok((material, Some(model.textures.len() - 1)))
}

/// Decodes the material's metallic-roughness, normal and emissive textures into
/// `model.material_maps` (each image once per colour space).
fn read_maps(
    mat: &gltf::Material,
    base: &Path,
    buffers: &[gltf::buffer::Data],
    cache: &mut HashMap<(usize, bool), usize>,
    model: &mut GltfModel,
) -> Result<MaterialMaps, String> {
    let label = mat.name().map_or_else(
        || format!("material {}", mat.index().map_or(-1, |i| i as i64)),
        |n| format!("material \"{n}\""),
    );
    let mut load = |texture: gltf::Texture, tex_coord: u32, srgb: bool, what: &str| {
        if tex_coord != 0 {
            log::warn!("glTF {label}: {what} texture uses TEXCOORD_{tex_coord}; ignored");
            return Ok(None);
        }
        let image = texture.source();
        if let Some(&i) = cache.get(&(image.index(), srgb)) {
            return Ok(Some(i));
        }
        let data = gltf::image::Data::from_source(image.source(), Some(base), buffers)
            .map_err(|e| format!("{label}: cannot decode {what} image {}: {e}", image.index()))?;
        let rgba8 = to_rgba8(&data).map_err(|e| format!("{label}: {what} image: {e}"))?;
        model.material_maps.push(TextureData {
            name: image
                .name()
                .map_or_else(|| format!("image{}", image.index()), str::to_owned),
            width: data.width,
            height: data.height,
            rgba8,
            srgb,
        });
        cache.insert((image.index(), srgb), model.material_maps.len() - 1);
        Ok::<_, String>(Some(model.material_maps.len() - 1))
    };
    let pbr = mat.pbr_metallic_roughness();
    let metallic_roughness = match pbr.metallic_roughness_texture() {
        Some(i) => load(i.texture(), i.tex_coord(), false, "metallic-roughness")?,
        None => None,
    };
    let normal = match mat.normal_texture() {
        Some(n) => load(n.texture(), n.tex_coord(), false, "normal")?.map(|i| (i, n.scale())),
        None => None,
    };
    let emissive = match mat.emissive_texture() {
        Some(i) => load(i.texture(), i.tex_coord(), true, "emissive")?,
        None => None,
    };
    Ok(MaterialMaps {
        metallic_roughness,
        normal,
        emissive,
    })
}

fn read_light(
    light: &gltf::khr_lights_punctual::Light,
    world: &Mat4,
    node: &str,
) -> Result<GltfLight, String> {
    let name = light.name().unwrap_or(node).to_owned();
    let color = Vec3::from(light.color());
    let i = light.intensity();
    // KHR_lights_punctual: "When undefined, range is assumed to be infinite": no window, pure
    // inverse-square (culled only below `shading::UNBOUNDED_CUTOFF_LUX`).
    let range_m = light.range().unwrap_or(f32::INFINITY);
    let kind = match light.kind() {
        Kind::Directional => GltfLightKind::Directional(DirectionalLight {
            color,
            illuminance_lux: i,
            ..Default::default()
        }),
        Kind::Point => GltfLightKind::Point(PointLight {
            color,
            intensity: LuminousIntensity::Candela(i),
            range_m,
            radius_m: 0.0,
        }),
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => GltfLightKind::Spot(SpotLight {
            color,
            intensity: LuminousIntensity::Candela(i),
            range_m,
            radius_m: 0.0,
            inner_angle_rad: inner_cone_angle,
            outer_angle_rad: outer_cone_angle,
            mode: SpotMode::Smooth,
        }),
    };
    let checked = match &kind {
        GltfLightKind::Directional(l) => l.validate(),
        GltfLightKind::Point(l) => l.validate(),
        GltfLightKind::Spot(l) => l.validate(),
    };
    checked.map_err(|e| format!("light \"{name}\": {e}"))?;
    let (_, rotation, translation) = world.to_scale_rotation_translation();
    Ok(GltfLight {
        name,
        light: kind,
        transform: Transform {
            translation,
            rotation: rotation.normalize(),
            scale: Vec3::ONE,
        },
    })
}
