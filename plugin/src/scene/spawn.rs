//! Turning a validated [`SceneDesc`] into entities, and removing them again.
//!
//! Consumes a `SceneDesc` and the assets root (glTF files and images are read from it);
//! produces entities (`Camera`, `AmbientLight`, the three light kinds, `Mesh3d` + `Material`,
//! each with `Transform` and `Name`), new entries in the world's `MeshStore`/`TextureStore`,
//! and a [`SpawnedScene`] listing them. Loading happens in two phases: everything is
//! validated, generated, read and decoded into a plan first; only when that succeeded does the
//! world change, so a bad scene leaves the world exactly as it was.

use std::collections::HashMap;
use std::path::Path;

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::SceneError;
use super::format::*;
use super::gltf::{GltfLight, GltfLightKind, MaterialMaps, load_gltf};
use super::validate::{Ctx, label, validate_scene};
use crate::mesh::{
    Material, Mesh3d, MeshData, MeshId, MeshStore, TextureData, TextureId, TextureStore, primitives,
};
use crate::transform::Transform;

/// Sphere tessellation for `Sphere(r)`: smooth enough for specular highlights at 1080p.
const SPHERE_SECTORS: u32 = 48;
const SPHERE_STACKS: u32 = 24;

/// What [`spawn_scene`] created, for [`despawn_scene`] and for tests and tools.
#[derive(Clone, Debug, PartialEq)]
pub struct SpawnedScene {
    pub camera: Entity,
    pub ambient: Option<Entity>,
    /// Scene lights in file order, then lights imported from glTF files.
    pub lights: Vec<Entity>,
    /// Drawables: one per generated shape, one per glTF primitive.
    pub objects: Vec<Entity>,
    /// Meshes and textures added to the stores. The stores are append-only, so these stay
    /// valid (and allocated) after a despawn.
    pub meshes: Vec<MeshId>,
    pub textures: Vec<TextureId>,
    /// The environment light and irradiance volumes (`scene::shaping`).
    pub shaping: Vec<Entity>,
}

impl SpawnedScene {
    pub fn entities(&self) -> impl Iterator<Item = Entity> + '_ {
        std::iter::once(self.camera)
            .chain(self.ambient)
            .chain(self.lights.iter().copied())
            .chain(self.objects.iter().copied())
            .chain(self.shaping.iter().copied())
    }
}

/// One drawable entity to be spawned; indices refer to the plan's meshes and textures.
struct Draw {
    name: String,
    mesh: usize,
    material: Material,
    texture: Option<usize>,
    /// Metallic-roughness / normal / emissive maps, indices into `Plan::textures`.
    maps: MaterialMaps,
    transform: Transform,
    casts_shadows: bool,
    receives_shadows: bool,
    planar_receiver: Option<crate::shadow::PlanarShadowReceiver>,
}

/// Everything the scene needs, loaded but not yet in the world.
#[derive(Default)]
struct Plan {
    meshes: Vec<MeshData>,
    textures: Vec<TextureData>,
    draws: Vec<Draw>,
    gltf_lights: Vec<(String, GltfLightKind, Transform)>,
}

/// A glTF file (or one node of it) as plan indices, so instances share meshes and textures.
struct GltfEntry {
    primitives: Vec<(String, usize, Material, Option<usize>, MaterialMaps)>,
    lights: Vec<GltfLight>,
}

/// Validates `scene`, loads every asset it references, then spawns it into `world`.
/// On error nothing has been added to `world`.
pub fn spawn_scene(
    world: &mut World,
    scene: &SceneDesc,
    assets_root: &Path,
) -> Result<SpawnedScene, SceneError> {
    validate_scene(scene, "")?;
    let plan = prepare(scene, assets_root)?;
    let shaping = super::shaping::prepare(scene, assets_root)?;
    let mut spawned = commit(world, scene, plan);
    spawned.shaping = super::shaping::commit(world, shaping, &spawned.lights);
    Ok(spawned)
}

/// Despawns every entity of `spawned` that still exists; returns how many were despawned.
/// Meshes and textures stay in their (append-only) stores.
pub fn despawn_scene(world: &mut World, spawned: &SpawnedScene) -> usize {
    let mut n = 0;
    for e in spawned.entities() {
        if let Ok(entity) = world.get_entity_mut(e) {
            entity.despawn();
            n += 1;
        }
    }
    n
}

/// Fails on the first referenced asset that is not a file (cheap; no decoding).
pub(crate) fn check_assets_exist(
    scene: &SceneDesc,
    origin: &str,
    assets_root: &Path,
) -> Result<(), SceneError> {
    for (i, o) in scene.objects.iter().enumerate() {
        let gltf = match &o.mesh {
            MeshDesc::Gltf { path, .. } => Some(("mesh.path", path)),
            _ => None,
        };
        let texture = o
            .material
            .as_ref()
            .and_then(|m| m.base_color_texture.as_ref())
            .map(|p| ("material.base_color_texture", p));
        for (field, path) in gltf.into_iter().chain(texture) {
            if let Some(problem) = super::shaping::not_a_file(&assets_root.join(path)) {
                let cx = Ctx::item(origin, "objects", i, &o.name);
                return Err(cx.asset(field, path, problem));
            }
        }
    }
    super::shaping::check_files_exist(scene, origin, assets_root)
}

fn prepare(scene: &SceneDesc, root: &Path) -> Result<Plan, SceneError> {
    let mut plan = Plan::default();
    let mut shapes: HashMap<[u32; 4], usize> = HashMap::new();
    let mut files: HashMap<(String, Option<String>), GltfEntry> = HashMap::new();
    let mut images: HashMap<String, usize> = HashMap::new();

    for (i, object) in scene.objects.iter().enumerate() {
        let cx = Ctx::item("", "objects", i, &object.name);
        let name = if object.name.is_empty() {
            label("objects", i, "")
        } else {
            object.name.clone()
        };
        let transform = object.to_transform();
        // The scene's own material (with its texture) when given.
        let scene_material = match &object.material {
            Some(m) => {
                let texture = match &m.base_color_texture {
                    Some(path) => Some(load_image(&mut plan, &mut images, root, path, &cx)?),
                    None => None,
                };
                Some((m.to_component(), texture))
            }
            None => None,
        };
        let shape = match object.mesh {
            MeshDesc::Plane(x, z) => {
                Some(([0, x.to_bits(), z.to_bits(), 0], primitives::plane(x, z)))
            }
            MeshDesc::Cube(x, y, z) => Some((
                [1, x.to_bits(), y.to_bits(), z.to_bits()],
                primitives::cuboid(Vec3::new(x, y, z)),
            )),
            MeshDesc::Sphere(r) => Some((
                [2, r.to_bits(), 0, 0],
                primitives::uv_sphere(r, SPHERE_SECTORS, SPHERE_STACKS),
            )),
            MeshDesc::Gltf { .. } => None,
        };
        if let Some((key, data)) = shape {
            let mesh = *shapes.entry(key).or_insert_with(|| {
                plan.meshes.push(data);
                plan.meshes.len() - 1
            });
            let (material, texture) = scene_material.unwrap_or_default();
            plan.draws.push(Draw {
                name,
                mesh,
                material,
                texture,
                maps: MaterialMaps::default(),
                transform,
                casts_shadows: object.casts_shadows,
                receives_shadows: object.receives_shadows,
                planar_receiver: object.planar_receiver,
            });
            continue;
        }
        let MeshDesc::Gltf {
            path,
            node,
            import_lights,
        } = &object.mesh
        else {
            unreachable!("shapes handled above")
        };
        let key = (path.clone(), node.clone());
        if !files.contains_key(&key) {
            let model = load_gltf(&root.join(path), node.as_deref()).map_err(|e| {
                // The file is fine but has no such node: the `node` field is at fault.
                let field = if e.problem.starts_with("no node named") {
                    "mesh.node"
                } else {
                    "mesh.path"
                };
                cx.asset(field, path, e.problem)
            })?;
            if model.primitives.is_empty() && model.lights.is_empty() {
                return Err(cx.asset("mesh.path", path, "contains no triangle meshes"));
            }
            // Textures are keyed by (file, image) so two node selections of a file share them.
            let texture_ids: Vec<usize> = model
                .textures
                .into_iter()
                .zip(model.texture_images)
                .map(|(data, image)| {
                    *images
                        .entry(format!("{path}#image{image}"))
                        .or_insert_with(|| {
                            plan.textures.push(data);
                            plan.textures.len() - 1
                        })
                })
                .collect();
            let map_ids: Vec<usize> = model
                .material_maps
                .into_iter()
                .enumerate()
                .map(|(i, data)| {
                    // Keyed by (file, node selection, map): correct, if not shared across
                    // selections as the base-colour images are.
                    *images
                        .entry(format!("{path}#{node:?}#map{i}"))
                        .or_insert_with(|| {
                            plan.textures.push(data);
                            plan.textures.len() - 1
                        })
                })
                .collect();
            let primitives = model
                .primitives
                .into_iter()
                .map(|p| {
                    plan.meshes.push(p.mesh);
                    (
                        p.name,
                        plan.meshes.len() - 1,
                        p.material,
                        p.texture.map(|t| texture_ids[t]),
                        MaterialMaps {
                            metallic_roughness: p.maps.metallic_roughness.map(|t| map_ids[t]),
                            normal: p.maps.normal.map(|(t, scale)| (map_ids[t], scale)),
                            emissive: p.maps.emissive.map(|t| map_ids[t]),
                        },
                    )
                })
                .collect();
            files.insert(
                key.clone(),
                GltfEntry {
                    primitives,
                    lights: model.lights,
                },
            );
        }
        let entry = &files[&key];
        for (prim_name, mesh, material, texture, maps) in &entry.primitives {
            // A scene material replaces the file's whole material, maps included.
            let (material, texture, maps) = match scene_material {
                Some((m, t)) => (m, t, MaterialMaps::default()),
                None => (*material, *texture, *maps),
            };
            plan.draws.push(Draw {
                name: format!("{name}/{prim_name}"),
                mesh: *mesh,
                material,
                texture,
                maps,
                transform,
                casts_shadows: object.casts_shadows,
                receives_shadows: object.receives_shadows,
                planar_receiver: object.planar_receiver,
            });
        }
        if *import_lights {
            for light in &entry.lights {
                plan.gltf_lights.push((
                    format!("{name}/{}", light.name),
                    light.light,
                    compose(&transform, &light.transform),
                ));
            }
        }
    }
    Ok(plan)
}

/// `parent ∘ child` as a TRS transform for a light (lights ignore scale, so it is dropped).
fn compose(parent: &Transform, child: &Transform) -> Transform {
    let (_, rotation, translation) =
        (parent.to_affine() * child.to_affine()).to_scale_rotation_translation();
    Transform {
        translation,
        rotation: rotation.normalize(),
        scale: Vec3::ONE,
    }
}

fn load_image(
    plan: &mut Plan,
    cache: &mut HashMap<String, usize>,
    root: &Path,
    path: &str,
    cx: &Ctx,
) -> Result<usize, SceneError> {
    if let Some(&i) = cache.get(path) {
        return Ok(i);
    }
    let full = root.join(path);
    let fail = |problem: String| cx.asset("material.base_color_texture", path, problem);
    let reader = image::ImageReader::open(&full).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => fail(format!("file not found ({})", full.display())),
        _ => fail(format!("cannot read: {e}")),
    })?;
    let decoded = reader
        .with_guessed_format()
        .map_err(|e| fail(format!("cannot read: {e}")))?
        .decode()
        .map_err(|e| fail(format!("cannot decode image: {e}")))?
        .to_rgba8();
    let (width, height) = decoded.dimensions();
    plan.textures.push(TextureData {
        name: path.to_owned(),
        width,
        height,
        rgba8: decoded.into_raw(),
        srgb: true,
    });
    cache.insert(path.to_owned(), plan.textures.len() - 1);
    Ok(plan.textures.len() - 1)
}

fn commit(world: &mut World, scene: &SceneDesc, plan: Plan) -> SpawnedScene {
    world.init_resource::<MeshStore>();
    world.init_resource::<TextureStore>();
    let textures: Vec<TextureId> = {
        let mut store = world.resource_mut::<TextureStore>();
        plan.textures.into_iter().map(|t| store.add(t)).collect()
    };
    let meshes: Vec<MeshId> = {
        let mut store = world.resource_mut::<MeshStore>();
        plan.meshes.into_iter().map(|m| store.add(m)).collect()
    };

    let c = &scene.camera;
    let camera = world
        .spawn((c.to_camera(), c.to_transform(), Name::new("camera")))
        .id();
    let ambient = scene
        .ambient
        .map(|a| world.spawn((a.to_component(), Name::new("ambient"))).id());

    let mut lights = Vec::new();
    for (i, light) in scene.lights.iter().enumerate() {
        let name = Name::new(if light.name().is_empty() {
            label("lights", i, "")
        } else {
            light.name().to_owned()
        });
        let placed = |position: Vec3, orientation: &Orientation| Transform {
            rotation: orientation.rotation(position),
            ..Transform::from_translation(position)
        };
        let id = match light {
            LightDesc::Directional(d) => {
                world.spawn((d.to_component(), placed(d.position, &d.orientation), name))
            }
            LightDesc::Point(p) => world.spawn((
                p.to_component(),
                Transform::from_translation(p.position),
                name,
            )),
            LightDesc::Spot(s) => {
                world.spawn((s.to_component(), placed(s.position, &s.orientation), name))
            }
            LightDesc::Rect(r) => {
                world.spawn((r.to_component(), placed(r.position, &r.orientation), name))
            }
            LightDesc::Disk(d) => {
                world.spawn((d.to_component(), placed(d.position, &d.orientation), name))
            }
        };
        let mut id = id;
        if let Some(shadows) = light.shadows() {
            id.insert(*shadows);
        }
        lights.push(id.id());
    }
    for (name, light, transform) in plan.gltf_lights {
        let name = Name::new(name);
        let id = match light {
            GltfLightKind::Directional(l) => world.spawn((l, transform, name)),
            GltfLightKind::Point(l) => world.spawn((l, transform, name)),
            GltfLightKind::Spot(l) => world.spawn((l, transform, name)),
        };
        lights.push(id.id());
    }

    let objects = plan
        .draws
        .into_iter()
        .map(|d| {
            let material = Material {
                base_color_texture: d.texture.map(|t| textures[t]),
                metallic_roughness_texture: d.maps.metallic_roughness.map(|t| textures[t]),
                normal_texture: d.maps.normal.map(|(t, _)| textures[t]),
                normal_scale: d.maps.normal.map_or(d.material.normal_scale, |(_, s)| s),
                emissive_texture: d.maps.emissive.map(|t| textures[t]),
                ..d.material
            };
            let mut e = world.spawn((
                Mesh3d(meshes[d.mesh]),
                material,
                d.transform,
                Name::new(d.name),
            ));
            if !d.casts_shadows {
                e.insert(crate::shadow::NotShadowCaster);
            }
            if !d.receives_shadows {
                e.insert(crate::shadow::NotShadowReceiver);
            }
            if let Some(receiver) = d.planar_receiver {
                e.insert(receiver);
            }
            e.id()
        })
        .collect();
    SpawnedScene {
        camera,
        ambient,
        lights,
        objects,
        meshes,
        textures,
        shaping: Vec::new(),
    }
}
