//! Local `Transform`s and their propagated `GlobalTransform`s.
//!
//! Consumes `Transform` components and the `ChildOf` hierarchy; produces `GlobalTransform`
//! (world from local). Only entities whose own or an ancestor's transform changed are
//! recomputed, and `GlobalTransform` is written only when its value changes, so downstream
//! change detection (light lists, draw lists) sees real changes only.

use bevy_ecs::prelude::*;
use glam::{Affine3A, Mat3, Quat, Vec3};
use serde::{Deserialize, Serialize};

/// Position, orientation and scale relative to the parent (or the world for roots).
/// Lights and cameras look along their local −Z (the glTF convention).
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[require(GlobalTransform)]
#[serde(default, deny_unknown_fields)]
pub struct Transform {
    /// Metres.
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    pub fn from_translation(translation: Vec3) -> Self {
        Self {
            translation,
            ..Self::IDENTITY
        }
    }

    /// A transform at `eye` whose −Z points at `target` (right-handed, Y up).
    pub fn looking_at(eye: Vec3, target: Vec3, up: Vec3) -> Self {
        let forward = (target - eye).normalize_or(Vec3::NEG_Z);
        // Pick another up when forward ∥ up, so the basis never degenerates.
        let up = if forward.cross(up).length_squared() < 1e-8 {
            if forward.y.abs() < 0.9 {
                Vec3::Y
            } else {
                Vec3::X
            }
        } else {
            up
        };
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        let rotation = Quat::from_mat3(&Mat3::from_cols(right, up, -forward));
        Self {
            translation: eye,
            rotation,
            scale: Vec3::ONE,
        }
    }

    pub fn with_scale(mut self, scale: Vec3) -> Self {
        self.scale = scale;
        self
    }

    pub fn to_affine(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// Unit vector this transform looks along (local −Z).
    pub fn forward(&self) -> Vec3 {
        self.rotation * Vec3::NEG_Z
    }
}

/// World from local, after the parent chain has been applied.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct GlobalTransform(pub Affine3A);

impl GlobalTransform {
    pub fn translation(&self) -> Vec3 {
        self.0.translation.into()
    }
    /// World-space direction of local −Z, normalised (robust to non-uniform and negative scale).
    pub fn forward(&self) -> Vec3 {
        self.0
            .transform_vector3(Vec3::NEG_Z)
            .normalize_or(Vec3::NEG_Z)
    }
}

/// Recomputes `GlobalTransform` for every root whose subtree has a changed `Transform` or
/// changed parentage.
pub fn propagate_transforms(
    roots: Query<(Entity, Ref<Transform>, Option<&Children>), Without<ChildOf>>,
    changed: Query<(), Or<(Changed<Transform>, Changed<ChildOf>)>>,
    nodes: Query<(Ref<Transform>, Option<&Children>), With<ChildOf>>,
    mut globals: Query<&mut GlobalTransform>,
) {
    for (root, transform, children) in &roots {
        let dirty = transform.is_changed() || changed.contains(root);
        let world = transform.to_affine();
        if dirty && let Ok(mut g) = globals.get_mut(root) {
            g.set_if_neq(GlobalTransform(world));
        }
        if let Some(children) = children {
            for &child in children {
                propagate_recursive(child, world, dirty, &changed, &nodes, &mut globals, 0);
            }
        }
    }
}

fn propagate_recursive(
    entity: Entity,
    parent: Affine3A,
    parent_dirty: bool,
    changed: &Query<(), Or<(Changed<Transform>, Changed<ChildOf>)>>,
    nodes: &Query<(Ref<Transform>, Option<&Children>), With<ChildOf>>,
    globals: &mut Query<&mut GlobalTransform>,
    depth: u32,
) {
    // A hierarchy deeper than this is a cycle or a bug in user data; stop rather than overflow.
    if depth > 256 {
        return;
    }
    let Ok((transform, children)) = nodes.get(entity) else {
        return;
    };
    let dirty = parent_dirty || changed.contains(entity);
    let world = parent * transform.to_affine();
    if dirty && let Ok(mut g) = globals.get_mut(entity) {
        g.set_if_neq(GlobalTransform(world));
    }
    if let Some(children) = children {
        for &child in children {
            propagate_recursive(child, world, dirty, changed, nodes, globals, depth + 1);
        }
    }
}
