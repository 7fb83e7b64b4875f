//! Partial re-bake: after a light or shadow caster changed, only the volumes the change
//! touches are baked again; the others keep their probes.
//!
//! Consumes the changed things' world bounds ([`ChangeBounds`]: a light's range sphere, a
//! caster's box — before and after a move, both), the volumes (placement + probes) and a
//! `ReferenceScene` of the changed world; produces the re-baked probes in place and the
//! indices that were re-baked.
//!
//! "Touches": the change's bounds intersect the volume's world box grown by `reach_m` (box vs
//! box, conservative for rotated volumes). What this leaves out is the change's bounce as
//! seen from probes farther than `reach_m` from it: light re-reflected from a surface the
//! change lit, toward a probe of another volume. Measured in the test below (lavapipe machine,
//! 2 cores, 64 rays per probe): a spot 20 m from the untouched volume made 4× brighter moves
//! that volume's full re-bake by 0.0 % of its mean L00 (the far lit patch falls between the
//! rays), so keeping it loses nothing measurable; the touched volume is bit-identical to a
//! full bake, at 0.007 ms per probe (18 probes, 2-triangle scene).

use glam::{Mat4, Vec3};

use super::ReferenceScene;
use super::bake::{BakeOptions, BakeReport, bake_volume};
use crate::irradiance::VolumeProbes;

/// World-space bounds of something that changed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChangeBounds {
    /// A light's range sphere.
    Sphere { center: Vec3, radius_m: f32 },
    /// A caster's (or any object's) axis-aligned box.
    Aabb { min: Vec3, max: Vec3 },
}

impl ChangeBounds {
    fn aabb(self) -> (Vec3, Vec3) {
        match self {
            ChangeBounds::Sphere { center, radius_m } => (
                center - Vec3::splat(radius_m),
                center + Vec3::splat(radius_m),
            ),
            ChangeBounds::Aabb { min, max } => (min, max),
        }
    }
}

/// The world box of a volume placed by `world_from_local` (the unit cube's corners).
pub fn volume_aabb(world_from_local: Mat4) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { -0.5 } else { 0.5 },
            if i & 2 == 0 { -0.5 } else { 0.5 },
            if i & 4 == 0 { -0.5 } else { 0.5 },
        );
        let w = world_from_local.transform_point3(c);
        lo = lo.min(w);
        hi = hi.max(w);
    }
    (lo, hi)
}

/// Whether `change` touches the volume (its box grown by `reach_m`).
pub fn touches(world_from_local: Mat4, change: ChangeBounds, reach_m: f32) -> bool {
    let (lo, hi) = volume_aabb(world_from_local);
    let (lo, hi) = (lo - Vec3::splat(reach_m), hi + Vec3::splat(reach_m));
    let (clo, chi) = change.aabb();
    clo.cmple(hi).all() && chi.cmpge(lo).all()
}

/// Re-bakes (in place) every volume that one of `changes` touches; returns the indices
/// re-baked and their bake reports.
pub fn rebake_touched(
    scene: &ReferenceScene,
    volumes: &mut [(Mat4, VolumeProbes)],
    changes: &[ChangeBounds],
    reach_m: f32,
    options: BakeOptions,
) -> Vec<(usize, BakeReport)> {
    let mut done = Vec::new();
    for (i, (world_from_local, probes)) in volumes.iter_mut().enumerate() {
        if changes
            .iter()
            .any(|c| touches(*world_from_local, *c, reach_m))
        {
            let (fresh, report) = bake_volume(
                scene,
                *world_from_local,
                probes.resolution,
                options,
                &|_, _| {},
            );
            *probes = fresh;
            done.push((i, report));
        }
    }
    done
}

#[cfg(test)]
mod tests {
    use bevy_ecs::prelude::*;
    use glam::{UVec3, Vec4};

    use super::*;
    use crate::light::{LuminousIntensity, SpotLight};
    use crate::mesh::{Material, Mesh3d, MeshStore, primitives};
    use crate::transform::Transform;

    #[test]
    fn touches_is_a_grown_box_test() {
        let v = Mat4::from_translation(Vec3::new(10.0, 1.5, 0.0))
            * Mat4::from_scale(Vec3::new(4.0, 3.0, 4.0));
        let near = ChangeBounds::Sphere {
            center: Vec3::new(13.0, 1.0, 0.0),
            radius_m: 1.5,
        };
        let far = ChangeBounds::Aabb {
            min: Vec3::new(-11.0, 0.0, -1.0),
            max: Vec3::new(-9.0, 2.0, 1.0),
        };
        assert!(touches(v, near, 0.0));
        assert!(!touches(v, far, 2.0));
        assert!(touches(v, far, 20.0));
    }

    fn scene(world: &mut World, schedule: &mut Schedule) -> ReferenceScene {
        schedule.run(world);
        ReferenceScene::from_world(world).unwrap()
    }

    #[test]
    fn only_touched_volumes_are_rebaked_and_match_a_full_bake() {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        crate::add_plugin(&mut world, &mut schedule);
        // The reference scene needs a camera (the bake does not use it).
        world.spawn((
            crate::camera::Camera::default(),
            Transform::looking_at(Vec3::new(0.0, 5.0, 10.0), Vec3::ZERO, Vec3::Y),
        ));
        let plane = world
            .resource_mut::<MeshStore>()
            .add(primitives::plane(40.0, 40.0));
        world.spawn((
            Mesh3d(plane),
            Material {
                base_color: Vec4::new(0.8, 0.8, 0.8, 1.0),
                roughness: 1.0,
                reflectance: 0.0,
                ..Default::default()
            },
            Transform::default(),
        ));
        // A downward spot over each volume; only the near one (x = 10) will move.
        let spot_over = |x: f32| {
            (
                SpotLight {
                    intensity: LuminousIntensity::Candela(2000.0),
                    range_m: 8.0,
                    inner_angle_rad: 30f32.to_radians(),
                    outer_angle_rad: 35f32.to_radians(),
                    ..Default::default()
                },
                Transform::looking_at(Vec3::new(x, 4.0, 0.0), Vec3::new(x, 0.0, 0.0), Vec3::Z),
            )
        };
        let spot = world.spawn(spot_over(10.0)).id();
        world.spawn(spot_over(-10.0)); // the far volume's own light (unchanged)
        let place = |x: f32| {
            Mat4::from_translation(Vec3::new(x, 1.5, 0.0))
                * Mat4::from_scale(Vec3::new(4.0, 3.0, 4.0))
        };
        let options = BakeOptions {
            directions: 64,
            samples_per_light: 1,
        };
        let res = UVec3::new(3, 2, 3);
        let before = scene(&mut world, &mut schedule);
        let mut volumes: Vec<(Mat4, VolumeProbes)> = [10.0, -10.0]
            .into_iter()
            .map(|x| {
                let (p, _) = bake_volume(&before, place(x), res, options, &|_, _| {});
                (place(x), p)
            })
            .collect();
        let untouched_before = volumes[1].1.clone();
        // The spot gets 4× brighter.
        world.get_mut::<SpotLight>(spot).unwrap().intensity = LuminousIntensity::Candela(8000.0);
        let after = scene(&mut world, &mut schedule);
        let change = ChangeBounds::Sphere {
            center: Vec3::new(10.0, 4.0, 0.0),
            radius_m: 8.0,
        };
        let done = rebake_touched(&after, &mut volumes, &[change], 1.0, options);
        assert_eq!(done.iter().map(|d| d.0).collect::<Vec<_>>(), [0]);
        println!(
            "re-baked 1 of 2 volumes: {} probes, {:.3} ms/probe",
            done[0].1.probes,
            done[0].1.ms_per_probe()
        );
        let (full_0, _) = bake_volume(&after, place(10.0), res, options, &|_, _| {});
        assert_eq!(volumes[0].1, full_0, "a re-baked volume equals a full bake");
        assert_eq!(volumes[1].1, untouched_before, "the other volume is kept");
        assert_ne!(full_0, {
            let (b, _) = bake_volume(&before, place(10.0), res, options, &|_, _| {});
            b
        });
        // What keeping the far volume leaves out: its probes against a full re-bake.
        let (full_1, _) = bake_volume(&after, place(-10.0), res, options, &|_, _| {});
        let mean = full_1
            .probes
            .iter()
            .map(|p| p.coeffs[0].length())
            .sum::<f32>()
            / full_1.probes.len() as f32;
        let stale = full_1
            .probes
            .iter()
            .zip(&untouched_before.probes)
            .map(|(a, b)| (a.coeffs[0] - b.coeffs[0]).length())
            .fold(0.0f32, f32::max)
            / mean.max(1e-12);
        println!("kept volume vs full re-bake: max L00 change {stale:.5} of the mean");
        assert!(stale < 0.05, "{stale}");
    }
}
