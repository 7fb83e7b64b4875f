//! Cascade splits and matrices: coverage, monotonic splits, texel snapping, no NaN.

use std::f64::consts::FRAC_PI_2;

use glam::{DQuat, DVec3};

use super::*;
use crate::shadow::test_rng::Rng;

fn camera(position: DVec3, yaw: f64, pitch: f64) -> CascadeCamera {
    let q = DQuat::from_rotation_y(yaw) * DQuat::from_rotation_x(pitch);
    CascadeCamera {
        position,
        right: q * DVec3::X,
        up: q * DVec3::Y,
        forward: q * DVec3::NEG_Z,
        fov_y_rad: 60f64.to_radians(),
        aspect: 16.0 / 9.0,
        near_m: 0.1,
    }
}

fn random_dir(rng: &mut Rng) -> DVec3 {
    loop {
        let v = DVec3::new(
            rng.unit() * 2.0 - 1.0,
            rng.unit() * 2.0 - 1.0,
            rng.unit() * 2.0 - 1.0,
        );
        if v.length_squared() > 0.01 && v.length_squared() <= 1.0 {
            return v.normalize();
        }
    }
}

fn settings(count: u32, lambda: f32, far: f32, band: f32) -> CascadeSettings {
    CascadeSettings {
        count,
        lambda,
        max_distance_m: far,
        blend_band: band,
        fit_to_receivers: false,
    }
}

fn assert_inside(c: &Cascade, p: DVec3, what: &str) {
    let q = c.clip_from_world.project_point3(p);
    let eps = 1e-9 * (1.0 + p.abs().max_element() / c.radius_m);
    assert!(q.is_finite(), "{what}: {q}");
    assert!(
        q.x.abs() <= 1.0 + eps && q.y.abs() <= 1.0 + eps,
        "{what}: {q}"
    );
    assert!(q.z >= -eps && q.z <= 1.0 + eps, "{what}: depth {}", q.z);
}

#[test]
fn splits_are_monotonic_and_end_at_near_and_far() {
    let mut rng = Rng::new(7);
    for _ in 0..2000 {
        let n = rng.unit() * 2.0 + 1e-3;
        let f = n * (1.0 + rng.unit() * 1e4);
        let m = rng.range(1, 5);
        let lambda = rng.unit();
        let s = cascade_splits(n, f, m, lambda);
        assert_eq!(s.len(), m as usize + 1);
        assert_eq!(s[0], n.max(1e-6));
        assert_eq!(s[m as usize], f.max(2.0 * n));
        assert!(s.windows(2).all(|w| w[1] > w[0]), "{s:?}");
    }
    // λ = 0 is uniform, λ = 1 logarithmic.
    let u = cascade_splits(1.0, 5.0, 4, 0.0);
    assert_eq!(u, vec![1.0, 2.0, 3.0, 4.0, 5.0]);
    let l = cascade_splits(1.0, 16.0, 4, 1.0);
    assert!(
        l.iter()
            .zip([1.0, 2.0, 4.0, 8.0, 16.0])
            .all(|(a, b)| (a - b).abs() < 1e-12)
    );
}

#[test]
fn every_slice_corner_is_inside_its_cascade() {
    let mut rng = Rng::new(11);
    for iter in 0..2000 {
        let pos = DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5) * 200.0;
        let mut cam = camera(pos, rng.unit() * 7.0, rng.unit() * 3.0 - 1.5);
        cam.fov_y_rad = 0.2 + rng.unit() * 2.5;
        cam.aspect = 0.3 + rng.unit() * 3.0;
        let s = settings(
            rng.range(1, 5),
            rng.unit() as f32,
            5.0 + rng.unit() as f32 * 500.0,
            rng.unit() as f32 * 0.5,
        );
        let res = [1 << rng.range(5, 13)];
        let cascades = compute_cascades(&cam, random_dir(&mut rng), &s, &res, None);
        assert_eq!(cascades.len(), s.count as usize);
        for (i, c) in cascades.iter().enumerate() {
            for p in slice_corners(&cam, c.near_m, c.far_m) {
                assert_inside(c, p, &format!("iter {iter} cascade {i}"));
            }
            assert!(c.blend_start_m <= c.far_m && c.blend_start_m >= c.near_m);
        }
        // Consecutive cascades overlap exactly on the blend band.
        for w in cascades.windows(2) {
            assert!((w[1].near_m - w[0].blend_start_m).abs() < 1e-9);
        }
    }
}

#[test]
fn casters_toward_the_light_are_inside_the_depth_range() {
    let cam = camera(DVec3::ZERO, 0.0, 0.0);
    let dir = DVec3::new(0.3, -1.0, 0.2).normalize();
    // A tall tower 200 m above the scene, far outside every cascade sphere.
    let bounds = (DVec3::new(-50.0, 0.0, -80.0), DVec3::new(50.0, 200.0, 0.0));
    let cascades = compute_cascades(
        &cam,
        dir,
        &CascadeSettings::default(),
        &[1024],
        Some(bounds),
    );
    for c in &cascades {
        let top = c.center - dir * (c.reach_toward_light_m * 0.999);
        let q = c.clip_from_world.project_point3(top);
        assert!(
            q.z <= 1.0 && q.z > 0.99,
            "{q} (reverse-Z: 1 at the near plane)"
        );
        for corner in [bounds.0, bounds.1] {
            let toward = c.center.dot(dir) - corner.dot(dir);
            assert!(toward <= c.reach_toward_light_m + 1e-9);
        }
    }
}

#[test]
fn sub_texel_camera_moves_leave_matrices_identical() {
    let mut rng = Rng::new(3);
    let s = CascadeSettings::default();
    for _ in 0..300 {
        let dir = random_dir(&mut rng);
        let cam = camera(
            DVec3::new(rng.unit(), rng.unit(), rng.unit()) * 50.0,
            rng.unit() * 6.0,
            0.3,
        );
        let res = [2048];
        let base = compute_cascades(&cam, dir, &s, &res, None);
        for (i, c) in base.iter().enumerate() {
            // Put cascade i's centre exactly on its texel grid, then move by 0.3 texel.
            let mut on_grid = cam;
            on_grid.position += c.center - c.center_unsnapped;
            let a = compute_cascades(&on_grid, dir, &s, &res, None)[i];
            let mut moved = on_grid;
            let step = random_dir(&mut rng) * (0.3 * c.texel_size_m);
            moved.position += step;
            let b = compute_cascades(&moved, dir, &s, &res, None)[i];
            assert_eq!(
                a.clip_from_world.as_mat4(),
                b.clip_from_world.as_mat4(),
                "cascade {i}"
            );
            assert_eq!(a.radius_m, c.radius_m);
        }
    }
}

#[test]
fn larger_moves_shift_shadows_by_whole_texels_and_turns_keep_texel_size() {
    let mut rng = Rng::new(5);
    let s = CascadeSettings::default();
    let dir = DVec3::new(-0.4, -1.0, 0.25).normalize();
    let world_point = DVec3::new(3.0, 0.5, -7.0);
    for _ in 0..500 {
        let cam = camera(
            DVec3::new(rng.unit(), 1.0, rng.unit()) * 20.0,
            rng.unit() * 6.0,
            -0.2,
        );
        let mut moved = cam;
        moved.position += random_dir(&mut rng) * rng.unit() * 3.0;
        let (yaw, pitch) = (rng.unit() * 6.0, rng.unit() - 0.5);
        let turned = camera(cam.position, yaw, pitch);
        let a = compute_cascades(&cam, dir, &s, &[1024], None);
        let b = compute_cascades(&moved, dir, &s, &[1024], None);
        let t = compute_cascades(&turned, dir, &s, &[1024], None);
        for i in 0..a.len() {
            let (pa, pb) = (
                a[i].clip_from_world.project_point3(world_point),
                b[i].clip_from_world.project_point3(world_point),
            );
            for d in [(pa.x - pb.x) * 512.0, (pa.y - pb.y) * 512.0] {
                assert!(
                    (d - d.round()).abs() < 1e-6,
                    "cascade {i}: shift {d} texels"
                );
            }
            assert_eq!(a[i].texel_size_m, t[i].texel_size_m);
        }
    }
}

#[test]
fn no_nan_for_light_along_up_or_camera_far_from_origin() {
    let s = CascadeSettings::default();
    for dir in [
        DVec3::NEG_Y,
        DVec3::Y,
        DVec3::new(1e-9, -1.0, 0.0),
        DVec3::ZERO,
    ] {
        for pos in [DVec3::ZERO, DVec3::new(1e6, 10.0, -1e6), DVec3::splat(1e6)] {
            for pitch in [0.0, -FRAC_PI_2 + 1e-4, FRAC_PI_2 - 1e-4] {
                let cam = camera(pos, 0.5, pitch);
                let bounds = Some((pos - DVec3::splat(100.0), pos + DVec3::splat(100.0)));
                for c in compute_cascades(&cam, dir, &s, &[2048], bounds) {
                    assert!(
                        c.clip_from_world.is_finite() && c.light_from_world.is_finite(),
                        "{dir} {pos}"
                    );
                    assert!(c.clip_from_world.as_mat4().is_finite());
                    for p in slice_corners(&cam, c.near_m, c.far_m) {
                        assert_inside(&c, p, &format!("{dir} {pos} {pitch}"));
                    }
                }
            }
        }
    }
}

#[test]
fn camera_from_extracted_view_matches_its_basis() {
    use crate::camera::Camera;
    use crate::transform::{GlobalTransform, Transform};
    let t = Transform::looking_at(
        glam::Vec3::new(1.0, 2.0, 3.0),
        glam::Vec3::ZERO,
        glam::Vec3::Y,
    );
    let v = ExtractedView::new(
        &Camera::default(),
        &GlobalTransform(t.to_affine()),
        glam::UVec2::new(200, 100),
    );
    let c = CascadeCamera::from_view(&v);
    assert!((c.forward - t.forward().as_dvec3()).length() < 1e-6);
    assert!((c.aspect - 2.0).abs() < 1e-12);
    assert!(c.right.cross(c.up).dot(-c.forward) > 0.999);
}

#[test]
fn split_range_fits_receivers_in_quarter_octaves() {
    // No receivers, or fitting off: the configured range.
    assert_eq!(fit_split_range(0.1, 100.0, None), (0.1, 100.0));
    // Receivers 4.3–17 m away: the range snaps outward to near·2^(k/4).
    let (n, f) = fit_split_range(0.1, 100.0, Some((4.3, 17.0)));
    let steps = |d: f64| 4.0 * (d / 0.1).log2();
    assert!(n <= 4.3 && n > 4.3 / 2f64.powf(0.25), "{n}");
    assert!(f >= 17.0 && f < 17.0 * 2f64.powf(0.25), "{f}");
    assert!(
        (steps(n) - steps(n).round()).abs() < 1e-9 && (steps(f) - steps(f).round()).abs() < 1e-9
    );
    // Small changes of the receivers' range keep it (no re-split, no shimmer).
    assert_eq!(fit_split_range(0.1, 100.0, Some((4.31, 16.9))), (n, f));
    // Clamped to the configured range; never thinner than 2× its near end.
    assert_eq!(
        fit_split_range(0.1, 100.0, Some((0.01, 500.0))),
        (0.1, 100.0)
    );
    let (n, f) = fit_split_range(0.1, 100.0, Some((30.0, 30.0)));
    assert!(f >= 2.0 * n && n <= 30.0 && f >= 30.0, "{n} {f}");
    // Receivers wholly beyond the shadow distance: nothing to fit, the configured range.
    assert_eq!(
        fit_split_range(0.1, 100.0, Some((150.0, 200.0))),
        (0.1, 100.0)
    );
    // Non-finite input is ignored.
    assert_eq!(
        fit_split_range(0.1, 100.0, Some((f64::NAN, 3.0))),
        (0.1, 100.0)
    );
}
