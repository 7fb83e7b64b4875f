//! Spot and point shadow views, their depth ranges, and the frustum test casters are culled
//! with. Pure.
//!
//! Consumes a light's position, direction, range and cone, the tile edge it was given, and the
//! world bounds of the frame's casters and receivers; produces perspective `light_from_world` /
//! `clip_from_world` matrices (f64) and frustum planes for culling world-space AABBs.
//!
//! ## Conventions
//! - Every shadow view (these and the cascades) uses **reverse-Z depth**: 1 at the near plane,
//!   0 at the far plane, stored in `Depth32Float`, depth test `Greater`, sampled with
//!   `GreaterEqual` comparisons (1 = lit). A float's relative precision is constant, and with
//!   reverse-Z the depth of a point at distance `z` is ≈ `near/z`, so a depth step is about
//!   `2⁻²³·z·(far − z)/far` metres whatever the near plane: the near plane can be tiny
//!   ([`MIN_NEAR_M`]) at no cost (measured in `reverse_z_depth_step_is_micrometres`).
//!   Hardware depth bias is applied negated (toward smaller depth = away from the light).
//!   Moment techniques store linear depth `(dist − near)/(far − near)`, from `near_m`/`far_m`.
//! - Depth range ([`fit_depth_range`]), from what the view must contain, never from the
//!   light's range alone (a `range_m` of 1000 or `f32::MAX` meaning "unlimited" must not clip
//!   casters): near = half the nearest view-axis distance of the casters' boxes that meet the
//!   view, floored at [`MIN_NEAR_M`] (a box holding the light gives the floor), rounded down to
//!   a power of two; far = 1.05 × the farthest distance of the receivers' boxes that meet the
//!   view, rounded up to a quarter octave, at most the range. Rounding keeps the matrices — and the
//!   cached tiles — unchanged under small moves. A receiver beyond far is beyond every
//!   receiver; one nearer than near has no caster in front of it: both read lit, correctly.
//! - Spot: looks along the spot's direction with `tan(fov/2) = tan(outer)·res/(res − 2·pad)`:
//!   the cone's rim fits the tile with `pad` texels to spare for the filter kernel.
//! - Point: six cube faces in the standard cube-map order and orientation (+X, −X, +Y, −Y,
//!   +Z, −Z; up −Y, −Y, +Z, −Z, −Y, −Y, as for rendering a cube map), each widened from 90° to
//!   `tan(fov/2) = res/(res − 2·pad)` so a filter kernel near a face's edge reads texels of the
//!   same face instead of a neighbour tile (seam filtering). Faces live in separate atlas
//!   tiles, so the shader selects the face by the major axis of `x − light` and projects with
//!   that face's `clip_from_world`; the orientation table only has to match itself. Each face
//!   fits its own depth range (a caster straddling two faces counts in both).

pub use super::frustum::Frustum;
use glam::{DMat4, DVec3, DVec4, Mat4, Vec3};

/// A perspective shadow view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerspectiveView {
    pub light_from_world: DMat4,
    pub clip_from_world: DMat4,
    pub near_m: f64,
    pub far_m: f64,
    /// Full field of view (square), radians.
    pub fov_rad: f64,
}

/// Cube faces: (forward, up), standard cube-map order.
pub const CUBE_FACES: [(DVec3, DVec3); 6] = [
    (DVec3::X, DVec3::NEG_Y),
    (DVec3::NEG_X, DVec3::NEG_Y),
    (DVec3::Y, DVec3::Z),
    (DVec3::NEG_Y, DVec3::NEG_Z),
    (DVec3::Z, DVec3::NEG_Y),
    (DVec3::NEG_Z, DVec3::NEG_Y),
];

/// The smallest near plane a perspective shadow view gets, metres (1 mm).
pub const MIN_NEAR_M: f64 = 1e-3;

/// World bounds of the frame's draws as a view's depth range needs them: `casters[i]` /
/// `receivers[i]` say whether box `i` casts into / receives from this light.
#[derive(Clone, Copy)]
pub struct DepthBoxes<'a> {
    pub bounds: &'a [(Vec3, Vec3)],
    pub casters: &'a [bool],
    pub receivers: &'a [bool],
}

/// The range of view-axis distances (`−z` in `light_from_world`) of the box's corners.
fn box_depths(light_from_world: &DMat4, lo: Vec3, hi: Vec3) -> (f64, f64) {
    let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
    (0..8).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), i| {
        let d = -light_from_world.transform_point3(box_corner(lo, hi, i)).z;
        (a.min(d), b.max(d))
    })
}

/// Near and far plane of a perspective view (see the module docs): `light_from_world` and
/// `half_tan` (tan of half the square fov) place it, `range` (any non-negative value, up to
/// `f32::MAX`) bounds the far plane. Always finite, `MIN_NEAR_M.min(range/2) ≤ near < far`.
pub fn fit_depth_range(
    light_from_world: &DMat4,
    half_tan: f64,
    range: f64,
    boxes: DepthBoxes<'_>,
) -> (f64, f64) {
    let range = if range.is_finite() {
        range.max(0.0)
    } else {
        f64::MAX
    };
    let floor = MIN_NEAR_M.min(0.5 * range).max(1e-9);
    // The whole volume the light can reach in this view, for the boxes' test.
    let volume = Frustum::from_clip(
        &(perspective(2.0 * half_tan.atan(), floor, range.max(2.0 * floor)) * light_from_world),
    );
    let (mut nearest, mut farthest) = (f64::INFINITY, 0.0f64);
    for (i, &(lo, hi)) in boxes.bounds.iter().enumerate() {
        let (cast, receive) = (boxes.casters[i], boxes.receivers[i]);
        if !(cast || receive) || !lo.is_finite() || !hi.is_finite() {
            continue;
        }
        if !volume.intersects_aabb(lo, hi) {
            continue;
        }
        let (a, b) = box_depths(light_from_world, lo, hi);
        if cast {
            nearest = nearest.min(a);
        }
        if receive {
            farthest = farthest.max(b);
        }
    }
    let near = if nearest.is_finite() {
        // Rounded down to a power of two: stable under small moves.
        let half = (0.5 * nearest).max(floor);
        2f64.powf(half.log2().floor())
            .clamp(floor, (0.5 * range).max(floor))
    } else {
        floor
    };
    let far = if farthest > 0.0 {
        // 5 % beyond the farthest receiver: its depth must not round to below 0 (uncovered).
        let steps = (4.0 * (1.05 * farthest / near).log2()).ceil().max(1.0);
        (near * 2f64.powf(steps / 4.0)).min(range)
    } else {
        range.min(2.0 * near)
    };
    (near, far.max(2.0 * near))
}

/// Right-handed view matrix at `eye` looking along `forward`; `up` is replaced by another axis
/// when parallel to `forward`.
pub fn look_to(eye: DVec3, forward: DVec3, up: DVec3) -> DMat4 {
    let f = forward.try_normalize().unwrap_or(DVec3::NEG_Z);
    let up = if f.cross(up).length_squared() < 1e-12 {
        if f.y.abs() < 0.9 { DVec3::Y } else { DVec3::X }
    } else {
        up
    };
    let r = f.cross(up).normalize();
    let u = r.cross(f);
    DMat4::from_cols(
        DVec4::new(r.x, u.x, -f.x, 0.0),
        DVec4::new(r.y, u.y, -f.y, 0.0),
        DVec4::new(r.z, u.z, -f.z, 0.0),
        DVec4::new(-r.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

/// Right-handed perspective, square aspect, reverse-Z depth (1 at `near`, 0 at `far`).
pub fn perspective(fov_rad: f64, near: f64, far: f64) -> DMat4 {
    let f = 1.0 / (0.5 * fov_rad).tan();
    let a = near / (far - near);
    DMat4::from_cols(
        DVec4::new(f, 0.0, 0.0, 0.0),
        DVec4::new(0.0, f, 0.0, 0.0),
        DVec4::new(0.0, 0.0, a, -1.0),
        DVec4::new(0.0, 0.0, a * far, 0.0),
    )
}

/// `tan(half fov)` scale that leaves `pad` spare texels on each side of a `res`-texel tile.
fn pad_scale(res: u32, pad: u32) -> f64 {
    let res = f64::from(res.max(4));
    let pad = f64::from(pad).min(res / 4.0);
    res / (res - 2.0 * pad)
}

fn view(
    eye: DVec3,
    forward: DVec3,
    up: DVec3,
    half_tan: f64,
    range: f64,
    boxes: DepthBoxes<'_>,
) -> PerspectiveView {
    let fov = 2.0 * half_tan.atan();
    let light_from_world = look_to(eye, forward, up);
    let (near, far) = fit_depth_range(&light_from_world, half_tan, range, boxes);
    PerspectiveView {
        light_from_world,
        clip_from_world: perspective(fov, near, far) * light_from_world,
        near_m: near,
        far_m: far,
        fov_rad: fov,
    }
}

/// The shadow view of a spot light at `position` shining along `direction`.
pub fn spot_view(
    position: Vec3,
    direction: Vec3,
    outer_angle_rad: f32,
    range_m: f32,
    res: u32,
    pad: u32,
    boxes: DepthBoxes<'_>,
) -> PerspectiveView {
    let outer = f64::from(outer_angle_rad).clamp(1e-4, 89f64.to_radians());
    // Cap at 170° total: beyond that the projection's texel density collapses at the edges.
    let half_tan = (outer.tan() * pad_scale(res, pad)).min(85f64.to_radians().tan());
    view(
        position.as_dvec3(),
        direction.as_dvec3(),
        DVec3::Y,
        half_tan,
        f64::from(range_m),
        boxes,
    )
}

/// The six cube-face views of a point light (order of [`CUBE_FACES`]).
pub fn point_views(
    position: Vec3,
    range_m: f32,
    res: u32,
    pad: u32,
    boxes: DepthBoxes<'_>,
) -> [PerspectiveView; 6] {
    let half_tan = pad_scale(res, pad);
    CUBE_FACES.map(|(f, u)| {
        view(
            position.as_dvec3(),
            f,
            u,
            half_tan,
            f64::from(range_m),
            boxes,
        )
    })
}

/// Corner `i` (0..8) of the box `lo..hi`: bit 0 picks x, bit 1 y, bit 2 z (set: `hi`).
pub fn box_corner(lo: DVec3, hi: DVec3, i: usize) -> DVec3 {
    DVec3::new(
        if i & 1 == 0 { lo.x } else { hi.x },
        if i & 2 == 0 { lo.y } else { hi.y },
        if i & 4 == 0 { lo.z } else { hi.z },
    )
}

/// World AABB of a local AABB under `world_from_local` (Arvo's method).
pub fn world_aabb(lo: Vec3, hi: Vec3, world_from_local: &Mat4) -> (Vec3, Vec3) {
    let c = world_from_local.transform_point3(0.5 * (lo + hi));
    let e = 0.5 * (hi - lo);
    let m = glam::Mat3::from_mat4(*world_from_local);
    let ext = Vec3::new(
        m.row(0).abs().dot(e),
        m.row(1).abs().dot(e),
        m.row(2).abs().dot(e),
    );
    (c - ext, c + ext)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn depth(v: &PerspectiveView, p: DVec3) -> DVec3 {
        v.clip_from_world.project_point3(p)
    }

    /// A floor (receiver) 10 m wide at y = −7 and a caster box 1 m under the light.
    const FLOOR_AND_BOX: [(Vec3, Vec3); 2] = [
        (Vec3::new(-10.0, -7.0, -10.0), Vec3::new(10.0, -7.0, 10.0)),
        (Vec3::new(-0.5, 1.5, -0.5), Vec3::new(0.5, 2.0, 0.5)),
    ];

    fn floor_and_box() -> DepthBoxes<'static> {
        DepthBoxes {
            bounds: &FLOOR_AND_BOX,
            casters: &[true, true],
            receivers: &[true, false],
        }
    }

    #[test]
    fn spot_view_covers_the_cone_with_padding() {
        let v = spot_view(
            Vec3::new(0.0, 3.0, 0.0),
            Vec3::NEG_Y,
            30f32.to_radians(),
            10.0,
            512,
            4,
            floor_and_box(),
        );
        // The box is 1 m under the light: near = 0.5 m; the floor is 10 m down, the range 10.
        assert_eq!((v.near_m, v.far_m), (0.5, 10.0));
        // Along the axis: near → 1, far → 0 (reverse-Z).
        assert!((depth(&v, DVec3::new(0.0, 3.0 - v.near_m, 0.0)).z - 1.0).abs() < 1e-9);
        assert!(depth(&v, DVec3::new(0.0, -7.0, 0.0)).z.abs() < 1e-9);
        // The cone's rim lands `pad` texels inside the tile edge.
        let rim = DVec3::new(30f64.to_radians().tan() * 5.0, -2.0, 0.0);
        let q = depth(&v, rim);
        let max = q.x.abs().max(q.y.abs());
        assert!((max - (512.0 - 8.0) / 512.0).abs() < 1e-6, "{q}");
        // Straight down is parallel to the default up: still finite.
        assert!(v.clip_from_world.is_finite());
    }

    /// The depth range comes from the boxes, not from the range: a light whose range means
    /// "unlimited" (1000 m, `f32::MAX`) gets the same near plane as one of 10 m, and a far
    /// plane at the farthest receiver; every matrix stays finite.
    #[test]
    fn depth_range_follows_the_boxes_whatever_the_range() {
        let at = |range: f32, boxes| {
            spot_view(
                Vec3::new(0.0, 3.0, 0.0),
                Vec3::NEG_Y,
                30f32.to_radians(),
                range,
                512,
                4,
                boxes,
            )
        };
        let short = at(10.0, floor_and_box());
        for range in [1000.0, f32::MAX, f32::INFINITY] {
            let v = at(range, floor_and_box());
            assert_eq!(v.near_m, short.near_m, "{range}");
            // The floor is 10 m away: far = the quarter octave of near past 1.05 × 10 m
            // (0.5·2^(18/4) = 11.3 m).
            assert!(
                v.far_m >= 10.0 && v.far_m < 10.0 * 1.19,
                "{range}: {}",
                v.far_m
            );
            assert!(v.clip_from_world.is_finite() && v.clip_from_world.as_mat4().is_finite());
        }
        // A caster box holding the light: the near plane is the 1 mm floor.
        let inside = [(Vec3::new(-0.5, 2.5, -0.5), Vec3::new(0.5, 3.5, 0.5))];
        let v = at(
            1000.0,
            DepthBoxes {
                bounds: &inside,
                casters: &[true],
                receivers: &[true],
            },
        );
        assert_eq!(v.near_m, MIN_NEAR_M);
        assert!(v.far_m > 0.5 && v.far_m < 1.0, "{}", v.far_m);
        // No boxes at all, or degenerate ranges: still ordered and finite.
        let none = DepthBoxes {
            bounds: &[],
            casters: &[],
            receivers: &[],
        };
        for range in [0.0, 1e-7, 1.0, f32::MAX] {
            let v = at(range, none);
            assert!(v.near_m > 0.0 && v.near_m < v.far_m, "{range}: {v:?}");
            assert!(v.clip_from_world.is_finite(), "{range}");
        }
    }

    /// Reverse-Z Depth32Float with a 1 mm near plane: the largest step between consecutive
    /// stored depths over a view's whole range, for a far plane of 10 m and 100 m (and, for
    /// comparison, what conventional depth would leave). Measured: 10 m → 0.29 µm, 100 m →
    /// 2.9 µm (≈ 2⁻²³·far/4, at mid-range); conventional depth at 1 mm / 100 m: 0.60 m at the
    /// far end.
    #[test]
    fn reverse_z_depth_step_is_micrometres() {
        for (far, limit) in [(10.0f64, 1e-6), (100.0, 1e-5)] {
            let near = MIN_NEAR_M;
            let m = perspective(1.0, near, far);
            // Stored depth of distance z, as the GPU computes it (f32), and back.
            let depth = |z: f64| {
                let c = m.as_mat4() * glam::Vec4::new(0.0, 0.0, -z as f32, 1.0);
                c.z / c.w
            };
            let distance = |d: f32| near * far / (f64::from(d) * (far - near) + near);
            let mut largest = 0.0f64;
            for k in 1..=2000 {
                let z = far * f64::from(k) / 2000.0;
                let d = depth(z);
                if d <= 0.0 {
                    continue; // the far plane itself
                }
                let step = distance(f32::from_bits(d.to_bits() - 1)) - distance(d);
                largest = largest.max(step);
            }
            println!("near {near} far {far}: largest reverse-Z depth step {largest:.3e} m");
            assert!(largest < limit, "far {far}: {largest} m");
            assert!(
                largest > 0.1 * limit,
                "far {far}: {largest} m (the measure is live)"
            );
        }
        // Conventional depth, same planes: ulp(1) · z² / near at the far end.
        let conventional = f64::from(f32::EPSILON) * 0.5 * 100.0 * 100.0 / MIN_NEAR_M;
        assert!(conventional > 0.5, "{conventional}");
    }

    #[test]
    fn cube_faces_cover_every_direction_once_and_overlap_at_seams() {
        let floor = [(Vec3::splat(-20.0), Vec3::splat(20.0))];
        let boxes = DepthBoxes {
            bounds: &floor,
            casters: &[false],
            receivers: &[true],
        };
        let views = point_views(Vec3::ZERO, 10.0, 256, 2, boxes);
        let mut rng = crate::shadow::test_rng::Rng::new(9);
        for _ in 0..5000 {
            let d =
                DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5).normalize() * 5.0;
            let inside: Vec<usize> = (0..6)
                .filter(|&i| {
                    let q = depth(&views[i], d);
                    let w = (views[i].clip_from_world * d.extend(1.0)).w;
                    w > 0.0 && q.x.abs() <= 1.0 && q.y.abs() <= 1.0 && (0.0..=1.0).contains(&q.z)
                })
                .collect();
            assert!(!inside.is_empty(), "{d} not covered");
            // The major-axis face always sees it.
            let a = d.abs();
            let major = if a.x >= a.y && a.x >= a.z {
                if d.x > 0.0 { 0 } else { 1 }
            } else if a.y >= a.z {
                if d.y > 0.0 { 2 } else { 3 }
            } else if d.z > 0.0 {
                4
            } else {
                5
            };
            assert!(inside.contains(&major), "{d}: {inside:?}");
        }
        assert!(views[0].fov_rad > 90f64.to_radians());
    }

    #[test]
    fn frustum_culls_boxes_outside() {
        let far = [(Vec3::new(-1.0, -1.0, -9.0), Vec3::new(1.0, 1.0, -8.0))];
        let boxes = DepthBoxes {
            bounds: &far,
            casters: &[false],
            receivers: &[true],
        };
        let v = spot_view(
            Vec3::ZERO,
            Vec3::NEG_Z,
            20f32.to_radians(),
            10.0,
            256,
            1,
            boxes,
        );
        let f = Frustum::from_clip(&v.clip_from_world);
        assert!(f.intersects_aabb(Vec3::new(-0.5, -0.5, -5.5), Vec3::new(0.5, 0.5, -4.5)));
        assert!(
            !f.intersects_aabb(Vec3::new(-0.5, -0.5, 4.5), Vec3::new(0.5, 0.5, 5.5)),
            "behind"
        );
        assert!(
            !f.intersects_aabb(Vec3::new(-0.5, -0.5, -15.5), Vec3::new(0.5, 0.5, -14.5)),
            "beyond range"
        );
        assert!(
            !f.intersects_aabb(Vec3::new(5.0, -0.5, -2.0), Vec3::new(6.0, 0.5, -1.0)),
            "outside cone"
        );
    }

    #[test]
    fn world_aabb_contains_transformed_corners() {
        let m = Mat4::from_scale_rotation_translation(
            Vec3::new(1.0, 2.0, 0.5),
            glam::Quat::from_rotation_y(0.7),
            Vec3::new(3.0, 0.0, -1.0),
        );
        let (lo, hi) = world_aabb(Vec3::splat(-1.0), Vec3::splat(1.0), &m);
        for c in 0..8 {
            let p = Vec3::new(
                if c & 1 == 0 { -1.0 } else { 1.0 },
                if c & 2 == 0 { -1.0 } else { 1.0 },
                if c & 4 == 0 { -1.0 } else { 1.0 },
            );
            let w = m.transform_point3(p);
            assert!(w.cmpge(lo - 1e-5).all() && w.cmple(hi + 1e-5).all());
        }
    }

    /// A floor reaching behind and beside a camera looking down at it: the clipped extent is
    /// the seen part's depth range (the box's own reaches behind the camera), matching a dense
    /// ray-cast of the floor through the view.
    #[test]
    fn clipped_extent_is_the_visible_depth_range() {
        let cam = crate::camera::ExtractedView::new(
            &crate::camera::Camera::default(),
            &crate::transform::GlobalTransform(
                crate::transform::Transform::looking_at(
                    Vec3::new(0.0, 4.0, 7.0),
                    Vec3::new(0.0, 0.5, 0.0),
                    Vec3::Y,
                )
                .to_affine(),
            ),
            glam::UVec2::new(160, 120),
        );
        let frustum = Frustum::from_clip(&cam.clip_from_world.as_dmat4());
        let forward = (cam.world_from_view.z_axis.truncate() * -1.0).as_dvec3();
        let eye = cam.position;
        let (lo, hi) = (DVec3::new(-10.0, 0.0, -10.0), DVec3::new(10.0, 0.0, 10.0));
        let (a, b) = frustum.clipped_extent(lo, hi, forward).unwrap();
        let (a, b) = (a - forward.dot(eye), b - forward.dot(eye));
        // Ray-cast the floor through a grid of pixels.
        let world_from_clip = cam.clip_from_world.inverse().as_dmat4();
        let (mut near, mut far) = (f64::INFINITY, 0.0f64);
        for y in 0..=120 {
            for x in 0..=160 {
                let ndc = DVec3::new(x as f64 / 80.0 - 1.0, 1.0 - y as f64 / 60.0, 0.5);
                let d = (world_from_clip.project_point3(ndc) - eye).normalize();
                let t = -eye.y / d.y;
                let p = eye + d * t;
                if d.y < 0.0 && p.x.abs() <= 10.0 && p.z.abs() <= 10.0 {
                    near = near.min(forward.dot(p - eye));
                    far = far.max(forward.dot(p - eye));
                }
            }
        }
        // The clip is exact; the ray-cast's rows are ~0.4 m of depth apart at the grazing far
        // edge, so it can only find less of the range there.
        assert!(
            (a - near).abs() < 0.05 && b >= far - 1e-6 && b < far + 0.5,
            "{a}..{b} vs {near}..{far}"
        );
        assert!(
            a > 3.0,
            "the box's own extent would start behind the camera: {a}"
        );
        // A box wholly behind the camera has no visible part.
        let behind = frustum.clipped_extent(
            DVec3::new(-1.0, 3.0, 9.0),
            DVec3::new(1.0, 5.0, 11.0),
            forward,
        );
        assert_eq!(behind, None);
    }
}
