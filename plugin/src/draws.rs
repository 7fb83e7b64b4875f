//! The per-frame draw list: plain data the renderer consumes instead of querying the ECS.
//!
//! Consumes `Mesh3d` + `Material` + `GlobalTransform`; produces `FrameDraws`. Rebuilt only
//! when a drawable, its material or its transform changed (or one was removed).

use bevy_ecs::prelude::*;
use glam::{Mat3, Mat4};

use crate::mesh::{Material, Mesh3d, MeshId};
use crate::render::gpu_types::GpuDraw;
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
    /// Shader constants for this draw.
    pub gpu: GpuDraw,
}

/// Every opaque drawable of the frame, in entity order.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct FrameDraws {
    pub items: Vec<DrawItem>,
}

/// Packs a material and transform into shader constants.
pub fn gpu_draw(material: &Material, world_from_local: Mat4) -> GpuDraw {
    let normal = Mat3::from_mat4(world_from_local);
    // Degenerate (zero-scale) transforms have no inverse: fall back to the matrix itself, and
    // the shader's normalize_or guard turns the zero normal into a harmless one.
    let normal_from_local = if normal.determinant().abs() > 1e-30 {
        normal.inverse().transpose()
    } else {
        normal
    };
    GpuDraw {
        world_from_local: world_from_local.to_cols_array_2d(),
        normal_from_local: [
            normal_from_local.x_axis.extend(0.0).to_array(),
            normal_from_local.y_axis.extend(0.0).to_array(),
            normal_from_local.z_axis.extend(0.0).to_array(),
        ],
        base_color: material.base_color.to_array(),
        emissive: material.emissive_nits.to_array(),
        metallic: material.metallic,
        perceptual_roughness: material.roughness,
        reflectance: material.reflectance,
        normal_scale: if material.normal_texture.is_some() {
            material.normal_scale
        } else {
            0.0
        },
        _pad: 0.0,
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
            gpu: gpu_draw(material, Mat4::from(transform.0)),
        })
        .collect();
    items.sort_by_key(|d| d.entity);
    draws.set_if_neq(FrameDraws { items });
    stats.draw_list_rebuilds += 1;
    stats.record_cpu("prepare_frame_draws", start.elapsed());
}
