//! The per-frame draw list: plain data the renderer consumes instead of querying the ECS.
//!
//! Consumes `Mesh3d` + `Material` + `GlobalTransform`; produces `FrameDraws`, CPU-typed: each
//! draw's `world_from_local` and material factors ([`DrawFactors`]). The renderer packs the
//! shader constants (`GpuDraw`, rebased) in its prepare step (`render::prepare::pack_draw`);
//! the CPU reference reads the same items. Rebuilt only when a drawable, its material or its
//! transform changed (or one was removed).

use bevy_ecs::prelude::*;
use glam::{Mat3, Mat4, Vec3, Vec4};

use crate::mesh::{Material, Mesh3d, MeshId};
use crate::stats::FrameStats;
use crate::surface::MaterialTextures;
use crate::transform::GlobalTransform;

/// One mesh instance to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawItem {
    pub entity: Entity,
    pub mesh: MeshId,
    /// The material's textures (`None`: none, the untextured permutation).
    pub textures: Option<MaterialTextures>,
    /// Alpha-blended (`Material::blend`): opaque passes skip it, the transparent pass draws it.
    pub blend: bool,
    /// World from mesh-local (f32, as `GlobalTransform`).
    pub world_from_local: Mat4,
    pub factors: DrawFactors,
}

/// A draw's material factors (what the shader constants hold besides the transform).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DrawFactors {
    /// Linear RGBA.
    pub base_color: Vec4,
    pub emissive_nits: Vec3,
    pub metallic: f32,
    pub perceptual_roughness: f32,
    pub reflectance: f32,
    /// `Material::normal_scale`, 0 without a normal map (the shader's switch).
    pub normal_scale: f32,
}

impl DrawFactors {
    pub fn of(material: &Material) -> Self {
        Self {
            base_color: material.base_color,
            emissive_nits: material.emissive_nits,
            metallic: material.metallic,
            perceptual_roughness: material.roughness,
            reflectance: material.reflectance,
            normal_scale: if material.normal_texture.is_some() {
                material.normal_scale
            } else {
                0.0
            },
        }
    }
}

/// Every opaque drawable of the frame, in entity order.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct FrameDraws {
    pub items: Vec<DrawItem>,
}

/// The normal matrix of `world_from_local` (inverse transpose of its 3×3 part), the one the GPU
/// and the CPU reference use. Degenerate (zero-scale) transforms have no inverse: the matrix
/// itself, and the shader's normalize_or guard turns the zero normal into a harmless one.
pub fn normal_from_local(world_from_local: Mat4) -> Mat3 {
    let normal = Mat3::from_mat4(world_from_local);
    if normal.determinant().abs() > 1e-30 {
        normal.inverse().transpose()
    } else {
        normal
    }
}

pub fn prepare_frame_draws(
    changed: Query<(), Or<(Changed<Mesh3d>, Changed<Material>, Changed<GlobalTransform>)>>,
    mut removed: RemovedComponents<Mesh3d>,
    drawables: Query<(Entity, &Mesh3d, &Material, &GlobalTransform)>,
    mut draws: ResMut<FrameDraws>,
    mut stats: ResMut<FrameStats>,
) {
    if changed.is_empty() && removed.read().count() == 0 && !draws.is_added() {
        return;
    }
    let start = std::time::Instant::now();
    let mut items: Vec<DrawItem> = drawables
        .iter()
        .filter(|(_, _, m, _)| m.validate().is_ok())
        .map(|(entity, mesh, material, transform)| DrawItem {
            entity,
            mesh: mesh.0,
            textures: material.textures(),
            blend: material.blend,
            world_from_local: Mat4::from(transform.0),
            factors: DrawFactors::of(material),
        })
        .collect();
    items.sort_by_key(|d| d.entity);
    draws.set_if_neq(FrameDraws { items });
    stats.draw_list_rebuilds += 1;
    stats.record_cpu("prepare_frame_draws", start.elapsed());
}
