//! The inspector's ECS side: listing, reading, writing, adding, duplicating, disabling and
//! deleting lights, and rebuilding a `SceneDesc` from the world for saving.
//!
//! Consumes the game's `World` (light components, `Name`, `Transform`, `FrameLights`,
//! `InvalidLight`, the active `Camera`); produces component writes (only when a value really
//! changed, so change detection stays quiet), spawned and despawned light entities, and
//! [`scene_from_world`]'s `SceneDesc`.
//!
//! **Enabled.** A light is switched off by moving its component into [`DisabledLight`] (the
//! component is removed, so every plugin system simply stops seeing it) and on by moving it
//! back. Disabled lights keep their `Transform`, `Name` and every other component.

use std::path::Path;

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::edit::{LightKind, LightValue};
use crate::camera::Camera;
use crate::light::{
    AmbientLight, DirectionalLight, DiskLight, FrameLights, InvalidLight, PointLight, RectLight,
    SpotLight,
};
use crate::render::RenderMode;
use crate::scene::{
    AmbientDesc, CameraDesc, DirectionalDesc, DiskDesc, LightDesc, MeshDesc, Orientation,
    PointDesc, RectDesc, SceneDesc, SpotDesc, scene_to_ron, validate_scene,
};
use crate::shadow::ShadowSettings;
use crate::transform::{GlobalTransform, Transform};

/// A light switched off in the inspector: the light component, parked here until it is
/// switched on again.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct DisabledLight(pub LightValue);

/// A game-owned light (a carried torch, a muzzle flash) that "Save" leaves out of the scene
/// file; it is listed and editable like any other.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Unsaved;

/// Where a light stands this frame.
#[derive(Clone, Debug, PartialEq)]
pub enum LightStatus {
    /// In `FrameLights`: drawn this frame.
    Visible,
    /// Valid but outside the view.
    Culled,
    /// Refused by validation (the reason).
    Invalid(String),
    /// Switched off ([`DisabledLight`]).
    Disabled,
    /// Ambient terms are summed, never culled.
    Ambient,
}

impl LightStatus {
    pub fn label(&self) -> &'static str {
        match self {
            LightStatus::Visible => "visible",
            LightStatus::Culled => "culled",
            LightStatus::Invalid(_) => "invalid",
            LightStatus::Disabled => "off",
            LightStatus::Ambient => "ambient",
        }
    }
}

/// One row of the lights list.
#[derive(Clone, Debug, PartialEq)]
pub struct LightEntry {
    pub entity: Entity,
    /// The entity's `Name`, else its id.
    pub name: String,
    pub kind: LightKind,
    pub status: LightStatus,
}

/// The light on `e` (enabled or parked in [`DisabledLight`]) and whether it is enabled.
pub fn read_light(world: &World, e: Entity) -> Option<(LightValue, bool)> {
    let entity = world.get_entity(e).ok()?;
    if let Some(l) = entity.get::<AmbientLight>() {
        return Some((LightValue::Ambient(*l), true));
    }
    if let Some(l) = entity.get::<DirectionalLight>() {
        return Some((LightValue::Directional(*l), true));
    }
    if let Some(l) = entity.get::<PointLight>() {
        return Some((LightValue::Point(*l), true));
    }
    if let Some(l) = entity.get::<SpotLight>() {
        return Some((LightValue::Spot(*l), true));
    }
    if let Some(l) = entity.get::<RectLight>() {
        return Some((LightValue::Rect(*l), true));
    }
    if let Some(l) = entity.get::<DiskLight>() {
        return Some((LightValue::Disk(*l), true));
    }
    entity.get::<DisabledLight>().map(|d| (d.0, false))
}

/// Every light entity, sorted by name (then entity).
pub fn list_lights(world: &mut World) -> Vec<LightEntry> {
    let mut q = world.query_filtered::<Entity, Or<(
        With<AmbientLight>,
        With<DirectionalLight>,
        With<PointLight>,
        With<SpotLight>,
        With<RectLight>,
        With<DiskLight>,
        With<DisabledLight>,
    )>>();
    let mut entities: Vec<Entity> = q.iter(world).collect();
    entities.sort();
    let visible: &[Entity] = world
        .get_resource::<FrameLights>()
        .map(|f| f.entities.as_slice())
        .unwrap_or(&[]);
    let mut list: Vec<LightEntry> = entities
        .into_iter()
        .filter_map(|e| {
            let (value, enabled) = read_light(world, e)?;
            let status = if !enabled {
                LightStatus::Disabled
            } else if let Some(bad) = world.get::<InvalidLight>(e) {
                LightStatus::Invalid(bad.0.to_string())
            } else if value.kind() == LightKind::Ambient {
                LightStatus::Ambient
            } else if visible.contains(&e) {
                LightStatus::Visible
            } else {
                LightStatus::Culled
            };
            Some(LightEntry {
                entity: e,
                name: entity_name(world, e),
                kind: value.kind(),
                status,
            })
        })
        .collect();
    list.sort_by(|a, b| {
        let key = |l: &LightEntry| l.name.to_lowercase();
        key(a).cmp(&key(b)).then(a.entity.cmp(&b.entity))
    });
    list
}

fn entity_name(world: &World, e: Entity) -> String {
    world
        .get::<Name>(e)
        .map(|n| n.as_str().to_owned())
        .unwrap_or_else(|| format!("{e}"))
}

/// Writes `value` to `e`'s light (or its parked copy) when it differs. The kind must match.
pub fn write_light(world: &mut World, e: Entity, value: LightValue) {
    fn set<C: Component<Mutability = bevy_ecs::component::Mutable> + PartialEq>(
        world: &mut World,
        e: Entity,
        v: C,
    ) {
        if let Some(mut c) = world.get_mut::<C>(e)
            && *c != v
        {
            *c = v;
        }
    }
    if let Some(mut d) = world.get_mut::<DisabledLight>(e) {
        if d.0.kind() == value.kind() && d.0 != value {
            d.0 = value;
        }
        return;
    }
    match value {
        LightValue::Ambient(l) => set(world, e, l),
        LightValue::Directional(l) => set(world, e, l),
        LightValue::Point(l) => set(world, e, l),
        LightValue::Spot(l) => set(world, e, l),
        LightValue::Rect(l) => set(world, e, l),
        LightValue::Disk(l) => set(world, e, l),
    }
}

fn insert_light(world: &mut World, e: Entity, value: LightValue) {
    let mut entity = world.entity_mut(e);
    match value {
        LightValue::Ambient(l) => entity.insert(l),
        LightValue::Directional(l) => entity.insert(l),
        LightValue::Point(l) => entity.insert(l),
        LightValue::Spot(l) => entity.insert(l),
        LightValue::Rect(l) => entity.insert(l),
        LightValue::Disk(l) => entity.insert(l),
    };
}

/// Switches the light on `e` on or off (see the module docs).
pub fn set_enabled(world: &mut World, e: Entity, enabled: bool) {
    let Some((value, was)) = read_light(world, e) else {
        return;
    };
    if was == enabled {
        return;
    }
    if enabled {
        world.entity_mut(e).remove::<DisabledLight>();
        insert_light(world, e, value);
    } else {
        let mut entity = world.entity_mut(e);
        match value.kind() {
            LightKind::Ambient => entity.remove::<AmbientLight>(),
            LightKind::Directional => entity.remove::<DirectionalLight>(),
            LightKind::Point => entity.remove::<PointLight>(),
            LightKind::Spot => entity.remove::<SpotLight>(),
            LightKind::Rect => entity.remove::<RectLight>(),
            LightKind::Disk => entity.remove::<DiskLight>(),
        };
        entity.remove::<InvalidLight>();
        entity.insert(DisabledLight(value));
    }
}

/// The first active camera's position and forward (world space).
pub fn active_camera(world: &mut World) -> Option<(Entity, Vec3, Vec3)> {
    let mut q = world.query::<(Entity, &Camera, &Transform, Option<&GlobalTransform>)>();
    q.iter(world)
        .filter(|(_, c, _, _)| c.active)
        .min_by_key(|(e, ..)| *e)
        .map(|(e, _, t, g)| match g {
            Some(g) if *g != GlobalTransform::default() => (e, g.translation(), g.forward()),
            _ => (e, t.translation, t.forward()),
        })
}

/// Where the camera looks: the point its forward ray meets y = 0 within 100 m, else 10 m ahead.
pub fn focus_point(position: Vec3, forward: Vec3) -> Vec3 {
    let f = forward.normalize_or(Vec3::NEG_Z);
    let t = if f.y < -1e-3 { -position.y / f.y } else { -1.0 };
    position + f * if t > 0.5 && t < 100.0 { t } else { 10.0 }
}

/// A name not yet used by any entity: `base`, else `base 2`, `base 3`, ….
fn unique_name(world: &mut World, base: &str) -> String {
    let mut q = world.query::<&Name>();
    let names: Vec<String> = q.iter(world).map(|n| n.as_str().to_owned()).collect();
    (1..)
        .map(|i| match i {
            1 => base.to_owned(),
            i => format!("{base} {i}"),
        })
        .find(|n| !names.contains(n))
        .expect("an unused name exists")
}

/// Spawns a light of `kind` (its component defaults) at the active camera's focus: point and
/// spot lights 1 m above it (a spot aimed straight down at it), a directional light shining
/// along the camera's forward. Without a camera, at the origin.
pub fn add_light(world: &mut World, kind: LightKind) -> Entity {
    let (position, forward) = active_camera(world)
        .map(|(_, p, f)| (p, f))
        .unwrap_or((Vec3::new(0.0, 0.0, 10.0), Vec3::NEG_Z));
    let focus = focus_point(position, forward);
    let transform = match kind {
        LightKind::Point | LightKind::Ambient => Transform::from_translation(focus + Vec3::Y),
        LightKind::Spot | LightKind::Rect | LightKind::Disk => {
            Transform::looking_at(focus + Vec3::Y, focus, Vec3::Z)
        }
        LightKind::Directional => Transform::looking_at(focus, focus + forward, Vec3::Y),
    };
    let name = Name::new(unique_name(world, kind.name()));
    let e = world.spawn((transform, name)).id();
    insert_light(world, e, LightValue::default_of(kind));
    e
}

/// Spawns a copy of `e`'s light (enabled, 0.5 m along +X, named `… copy`); `None` when `e`
/// has no light.
pub fn duplicate_light(world: &mut World, e: Entity) -> Option<Entity> {
    let (value, _) = read_light(world, e)?;
    let mut transform = world.get::<Transform>(e).copied().unwrap_or_default();
    if value.kind() != LightKind::Ambient {
        transform.translation += Vec3::X * 0.5;
    }
    let base = format!("{} copy", entity_name(world, e));
    let name = Name::new(unique_name(world, &base));
    let copy = world.spawn((transform, name)).id();
    insert_light(world, copy, value);
    Some(copy)
}

/// Despawns a light entity (and its children); other entities are left alone.
pub fn delete_light(world: &mut World, e: Entity) -> bool {
    read_light(world, e).is_some() && world.despawn(e)
}

/// The scene the world holds now, in the RON format: the active camera, the first ambient
/// light, every light (edited, added, duplicated; disabled ones too, saved switched on since
/// the format has no such flag) and `base`'s objects (meshes cannot be turned back into
/// descriptions). Values that did not change since `base` was loaded keep `base`'s exact text
/// (its `LookAt` orientations, its degrees) and `base`'s lights keep their order, new ones
/// follow by name; lights imported from glTF files by `base`'s objects are left out (the
/// objects import them again).
pub fn scene_from_world(
    world: &mut World,
    base: &SceneDesc,
    mode: Option<RenderMode>,
) -> SceneDesc {
    let mut scene = base.clone();
    scene.render_mode = mode.or(base.render_mode);
    scene.camera = camera_desc(world, &base.camera);
    let imported_prefixes: Vec<String> = base
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| {
            matches!(
                o.mesh,
                MeshDesc::Gltf {
                    import_lights: true,
                    ..
                }
            )
        })
        .map(|(i, o)| match o.name.as_str() {
            "" => format!("objects[{i}]/"),
            n => format!("{n}/"),
        })
        .collect();
    let mut ambient = None;
    let mut lights = Vec::new();
    for entry in list_lights(world) {
        if imported_prefixes.iter().any(|p| entry.name.starts_with(p))
            || world.get::<Unsaved>(entry.entity).is_some()
        {
            continue;
        }
        let Some((value, _)) = read_light(world, entry.entity) else {
            continue;
        };
        let transform = world
            .get::<Transform>(entry.entity)
            .copied()
            .unwrap_or_default();
        // The base light this entity was spawned from: same name (unnamed ones are `lights[i]`).
        let from = base
            .lights
            .iter()
            .enumerate()
            .find(|(i, l)| match l.name() {
                "" => entry.name == format!("lights[{i}]"),
                n => entry.name == n,
            });
        let order = from.map_or(usize::MAX, |(i, _)| i);
        let from = from.map(|(_, l)| l);
        match value {
            LightValue::Ambient(a) => {
                if ambient.is_none() {
                    // The update keeps fields a later version of the format adds.
                    #[allow(clippy::needless_update)]
                    let desc = AmbientDesc {
                        color: a.color,
                        intensity_nits: a.intensity_nits,
                        ..base.ambient.unwrap_or_default()
                    };
                    ambient = Some(desc);
                }
            }
            other => {
                let mut desc = light_desc(other, &transform, &entry.name, from);
                // The world's shadow settings (edited in the panel) replace the file's.
                let shadows = world.get::<ShadowSettings>(entry.entity).copied();
                match &mut desc {
                    LightDesc::Directional(d) => d.shadows = shadows,
                    LightDesc::Point(p) => p.shadows = shadows,
                    LightDesc::Spot(s) => s.shadows = shadows,
                    LightDesc::Rect(r) => r.shadows = shadows,
                    LightDesc::Disk(d) => d.shadows = shadows,
                }
                lights.push((order, desc))
            }
        }
    }
    // `list_lights` is sorted by name, so new lights stay in name order after the stable sort.
    lights.sort_by_key(|(order, _)| *order);
    scene.ambient = ambient;
    scene.lights = lights.into_iter().map(|(_, l)| l).collect();
    object_shadow_flags(world, &mut scene);
    scene
}

/// Copies the drawables' casts / receives flags back to the objects they were spawned from
/// (by name: `floor`, or `pillar/Shaft/...` for a glTF object's primitives). The format has
/// one flag per object, so a glTF object takes its first primitive's.
fn object_shadow_flags(world: &mut World, scene: &mut SceneDesc) {
    let mut q = world.query_filtered::<(
        Entity,
        &Name,
        Has<crate::shadow::NotShadowCaster>,
        Has<crate::shadow::NotShadowReceiver>,
    ), With<crate::mesh::Mesh3d>>();
    let mut drawables: Vec<(Entity, String, bool, bool)> = q
        .iter(world)
        .map(|(e, n, no_cast, no_receive)| (e, n.as_str().to_owned(), !no_cast, !no_receive))
        .collect();
    drawables.sort_by_key(|d| d.0);
    for (i, object) in scene.objects.iter_mut().enumerate() {
        let name = match object.name.as_str() {
            "" => format!("objects[{i}]"),
            n => n.to_owned(),
        };
        let prefix = format!("{name}/");
        if let Some((_, _, casts, receives)) = drawables
            .iter()
            .find(|d| d.1 == name || d.1.starts_with(&prefix))
        {
            object.casts_shadows = *casts;
            object.receives_shadows = *receives;
        }
    }
}

fn camera_desc(world: &mut World, base: &CameraDesc) -> CameraDesc {
    let Some((e, _, _)) = active_camera(world) else {
        return *base;
    };
    let (Some(camera), Some(t)) = (
        world.get::<Camera>(e).copied(),
        world.get::<Transform>(e).copied(),
    ) else {
        return *base;
    };
    let unchanged =
        same_rotation(base.to_transform().rotation, t.rotation) && base.position == t.translation;
    let distance = (base.look_at - base.position).length();
    let distance = if distance > 0.0 { distance } else { 10.0 };
    // The update keeps fields a later version of the format adds.
    #[allow(clippy::needless_update)]
    CameraDesc {
        position: t.translation,
        look_at: if unchanged {
            base.look_at
        } else {
            t.translation + t.forward() * distance
        },
        fov_y_deg: keep_deg(base.fov_y_deg, camera.fov_y_rad),
        near_m: camera.near_m,
        exposure: camera.exposure,
        ..*base
    }
}

fn same_rotation(a: glam::Quat, b: glam::Quat) -> bool {
    a.normalize().dot(b.normalize()).abs() > 1.0 - 1e-6
}

/// `base_deg` when it converts to exactly `rad`, else `rad` in degrees.
fn keep_deg(base_deg: f32, rad: f32) -> f32 {
    if base_deg.to_radians() == rad {
        base_deg
    } else {
        rad.to_degrees()
    }
}

/// The base light's position and orientation when the transform still matches them, else the
/// transform's translation and yaw/pitch/roll.
fn placement(t: &Transform, base: Option<(Vec3, Orientation)>) -> (Vec3, Orientation) {
    if let Some((p, o)) = base
        && p == t.translation
        && same_rotation(o.rotation(p), t.rotation)
    {
        return (p, o);
    }
    let ypr = super::edit::yaw_pitch_roll_deg(t.rotation);
    (
        t.translation,
        Orientation::YawPitchRollDeg(ypr.x, ypr.y, ypr.z),
    )
}

fn light_desc(value: LightValue, t: &Transform, name: &str, from: Option<&LightDesc>) -> LightDesc {
    // Unnamed base lights stay unnamed; everything not edited here (e.g. shadows) is kept.
    let name = match from {
        Some(l) => l.name().to_owned(),
        None => name.to_owned(),
    };
    match value {
        LightValue::Directional(d) => {
            let base = match from {
                Some(LightDesc::Directional(b)) => b.clone(),
                _ => DirectionalDesc::default(),
            };
            let (position, orientation) = placement(t, Some((base.position, base.orientation)));
            LightDesc::Directional(DirectionalDesc {
                name,
                position,
                orientation,
                color: d.color,
                illuminance_lux: d.illuminance_lux,
                angular_diameter_deg: keep_deg(base.angular_diameter_deg, d.angular_diameter_rad),
                ..base
            })
        }
        LightValue::Point(p) => {
            let base = match from {
                Some(LightDesc::Point(b)) => b.clone(),
                _ => PointDesc::default(),
            };
            LightDesc::Point(PointDesc {
                name,
                position: t.translation,
                color: p.color,
                intensity: p.intensity,
                range_m: p.range_m,
                radius_m: p.radius_m,
                ..base
            })
        }
        LightValue::Spot(s) => {
            let base = match from {
                Some(LightDesc::Spot(b)) => b.clone(),
                _ => SpotDesc::default(),
            };
            let (position, orientation) = placement(t, Some((base.position, base.orientation)));
            LightDesc::Spot(SpotDesc {
                name,
                position,
                orientation,
                color: s.color,
                intensity: s.intensity,
                range_m: s.range_m,
                radius_m: s.radius_m,
                inner_angle_deg: keep_deg(base.inner_angle_deg, s.inner_angle_rad),
                outer_angle_deg: keep_deg(base.outer_angle_deg, s.outer_angle_rad),
                mode: s.mode,
                ..base
            })
        }
        LightValue::Rect(r) => {
            let base = match from {
                Some(LightDesc::Rect(b)) => b.clone(),
                _ => RectDesc::default(),
            };
            let (position, orientation) = placement(t, Some((base.position, base.orientation)));
            LightDesc::Rect(RectDesc {
                name,
                position,
                orientation,
                color: r.color,
                intensity: r.intensity,
                width_m: r.width_m,
                height_m: r.height_m,
                range_m: r.range_m,
                ..base
            })
        }
        LightValue::Disk(d) => {
            let base = match from {
                Some(LightDesc::Disk(b)) => b.clone(),
                _ => DiskDesc::default(),
            };
            let (position, orientation) = placement(t, Some((base.position, base.orientation)));
            LightDesc::Disk(DiskDesc {
                name,
                position,
                orientation,
                color: d.color,
                intensity: d.intensity,
                radius_m: d.radius_m,
                range_m: d.range_m,
                ..base
            })
        }
        LightValue::Ambient(_) => unreachable!("ambient lights are not in `lights`"),
    }
}

/// [`scene_from_world`], validated, written to `path` with [`scene_to_ron`].
pub fn save_scene(
    world: &mut World,
    base: &SceneDesc,
    mode: Option<RenderMode>,
    path: &Path,
) -> Result<SceneDesc, String> {
    let scene = scene_from_world(world, base, mode);
    validate_scene(&scene, &path.display().to_string()).map_err(|e| e.to_string())?;
    let text = scene_to_ron(&scene).map_err(|e| format!("RON: {e}"))?;
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(scene)
}
