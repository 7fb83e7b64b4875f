//! Cascaded shadow maps for directional lights: pure geometry, no ECS.
//!
//! Consumes the camera (position, basis, fov, aspect, near), the light's direction, its
//! `CascadeSettings`, the tile edge each cascade got, and optionally the world AABB of all
//! shadow casters; produces one [`Cascade`] per split: view-depth range and blend band, a
//! bounding sphere of the view-frustum slice, and texel-snapped orthographic matrices.
//!
//! ## Geometry
//! - Splits (Zhang et al. 2006, parallel-split shadow maps), `n` = camera near, `f` =
//!   `max(max_distance_m, 2n)` (the projection has no far plane), `m` = count:
//!   `C_i = λ·n·(f/n)^(i/m) + (1−λ)·(n + (f−n)·i/m)`, with `C_0 = n` and `C_m = f` exactly.
//! - Cascade `i` covers view depths `[C_i − b_{i−1}, C_{i+1}]` where `b_{i−1} = band·(C_i −
//!   C_{i−1})` is the previous cascade's blend band (0 for the first); the shader blends from
//!   `blend_start_m = C_{i+1} − band·(C_{i+1} − C_i)` to `C_{i+1}` into cascade `i+1`.
//! - Each slice's corners are built directly in view space (`±z·tan(fov/2)·aspect`,
//!   `±z·tan(fov/2)`, `−z`) and its minimal bounding sphere is centred on the view axis. The
//!   radius depends only on fov, aspect and the split depths, so it — and the texel size — does
//!   not change when the camera moves or turns: no shimmering from resizing.
//! - The ortho box's half-extent is `h = r·res/(res − 2)`, one texel larger than the sphere, so
//!   the sphere stays covered after the centre is snapped by up to one texel.
//! - Snapping: the sphere centre's coordinates on the light's right/up/forward axes are rounded
//!   to multiples of the texel size `2h/res`. The matrix translation is built from those
//!   multiples directly, so a camera move smaller than half a texel leaves `clip_from_world`
//!   bit-identical, and larger moves shift every world point by whole texels.
//! - Fitting (`CascadeSettings::fit_to_receivers`, on by default): the split range is the
//!   visible shadow receivers' view-depth range (from their bounding boxes) snapped outward to
//!   quarter octaves ([`fit_split_range`]) instead of `near … max_distance`, so a scene whose
//!   receivers end at 17 m does not spread its cascades over 100 m.
//! - Depth: the near plane sits toward the light at `reach` from the centre, where `reach`
//!   covers every caster of the scene (from the casters' AABB; a tall object outside the sphere
//!   still shadows into it), is at least `r + texel`, and is rounded up to a multiple of `r` so
//!   it too stays constant under small moves. The far plane is `r + texel` beyond the centre.
//!   So casters between the light and the cascade's sphere are inside the depth range, not
//!   clipped ("pancaking" by extending the near plane, no depth-clamp feature needed).
//!   Depth is reverse-Z (see `views`): 1 at the near plane (toward the light), 0 at the far.
//! - Precision: all of this is computed in f64 relative to the snapped centre, so a camera
//!   10⁶ m from the origin gives finite, consistent matrices. The f32 `clip_from_world` the GPU
//!   gets then has ~6 cm absolute precision there (f32 ulp at 10⁶); a renderer drawing
//!   camera-relative can use the f64 matrices to build its own.

use glam::{DMat4, DVec3, DVec4};

use super::components::CascadeSettings;
use crate::camera::ExtractedView;

/// The camera as cascades see it, in f64.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CascadeCamera {
    pub position: DVec3,
    /// World-space unit axes of the view: right (+X), up (+Y), forward (−Z of the view).
    pub right: DVec3,
    pub up: DVec3,
    pub forward: DVec3,
    pub fov_y_rad: f64,
    /// Width / height.
    pub aspect: f64,
    pub near_m: f64,
}

impl CascadeCamera {
    pub fn from_view(view: &ExtractedView) -> Self {
        let m = view.world_from_view.as_dmat4();
        Self {
            position: view.position,
            right: m.x_axis.truncate().normalize(),
            up: m.y_axis.truncate().normalize(),
            forward: -m.z_axis.truncate().normalize(),
            fov_y_rad: f64::from(view.fov_y_rad),
            aspect: f64::from(view.viewport.x.max(1)) / f64::from(view.viewport.y.max(1)),
            near_m: f64::from(view.near_m),
        }
    }
}

/// One cascade of a directional light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cascade {
    /// View depth (metres along the camera's forward) where this cascade starts, including the
    /// overlap with the previous cascade's blend band.
    pub near_m: f64,
    /// View depth where it ends (the split `C_{i+1}`).
    pub far_m: f64,
    /// From this view depth up to `far_m` the shader blends into the next cascade
    /// (`== far_m` for the last cascade).
    pub blend_start_m: f64,
    /// Snapped world-space centre of the cascade's sphere.
    pub center: DVec3,
    /// Centre before snapping (for tests and debug views).
    pub center_unsnapped: DVec3,
    pub radius_m: f64,
    /// Half-width of the ortho box, metres.
    pub half_extent_m: f64,
    /// World size of one shadow-map texel, metres (normal-offset bias scales by it).
    pub texel_size_m: f64,
    /// Distance from the centre toward the light to the near plane, and away to the far plane.
    pub reach_toward_light_m: f64,
    pub reach_away_m: f64,
    pub light_from_world: DMat4,
    pub clip_from_world: DMat4,
}

/// Split depths `C_0..=C_m` (see the module docs). `count` ≥ 1.
pub fn cascade_splits(near: f64, far: f64, count: u32, lambda: f64) -> Vec<f64> {
    let m = count.max(1);
    let n = near.max(1e-6);
    let f = far.max(n * 2.0);
    let mut out: Vec<f64> = (0..=m)
        .map(|i| {
            let t = f64::from(i) / f64::from(m);
            lambda * n * (f / n).powf(t) + (1.0 - lambda) * (n + (f - n) * t)
        })
        .collect();
    out[0] = n;
    out[m as usize] = f;
    out
}

/// The 8 world-space corners of the view-frustum slice between view depths `z0` and `z1`.
pub fn slice_corners(cam: &CascadeCamera, z0: f64, z1: f64) -> [DVec3; 8] {
    let t = (0.5 * cam.fov_y_rad).tan();
    let mut out = [DVec3::ZERO; 8];
    for (i, z) in [z0, z1].into_iter().enumerate() {
        let (hy, hx) = (z * t, z * t * cam.aspect);
        for (j, (sx, sy)) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)]
            .into_iter()
            .enumerate()
        {
            out[i * 4 + j] =
                cam.position + cam.forward * z + cam.right * (sx * hx) + cam.up * (sy * hy);
        }
    }
    out
}

/// Minimal sphere around the slice `[z0, z1]` of a symmetric frustum: returns the view depth
/// of its centre (on the view axis) and its radius.
pub fn slice_bounding_sphere(tan_half_fov_y: f64, aspect: f64, z0: f64, z1: f64) -> (f64, f64) {
    // A corner at depth z is z·k from the axis.
    let k2 = tan_half_fov_y * tan_half_fov_y * (1.0 + aspect * aspect);
    let zc = 0.5 * (z0 + z1) * (1.0 + k2);
    if zc >= z1 {
        // Wide frusta: the far rectangle's circumcircle already contains the near corners.
        (z1, z1 * k2.sqrt())
    } else {
        (zc, ((z1 - zc).powi(2) + z1 * z1 * k2).sqrt())
    }
}

/// Orthonormal light basis `(right, up, forward)` for a light shining along `dir`. When `dir`
/// is (nearly) parallel to +Y another reference axis is used, so the basis never degenerates.
pub fn light_basis(dir: DVec3) -> (DVec3, DVec3, DVec3) {
    let f = dir.try_normalize().unwrap_or(DVec3::NEG_Y);
    let reference = if f.y.abs() < 0.99 { DVec3::Y } else { DVec3::Z };
    let right = f.cross(reference).normalize();
    let up = right.cross(f);
    (right, up, f)
}

/// Light-space view matrix: rows `right`, `up`, `−forward`, translated so `origin` (given by
/// its coordinates on those axes) maps to 0.
fn view_matrix(basis: (DVec3, DVec3, DVec3), origin: DVec3) -> DMat4 {
    let (r, u, f) = basis;
    DMat4::from_cols(
        DVec4::new(r.x, u.x, -f.x, 0.0),
        DVec4::new(r.y, u.y, -f.y, 0.0),
        DVec4::new(r.z, u.z, -f.z, 0.0),
        DVec4::new(-origin.x, -origin.y, origin.z, 1.0),
    )
}

/// Orthographic box `x, y ∈ [−h, h]`, view z from `+near_z` (depth 1) to `−far_z` (depth 0):
/// reverse-Z, like every shadow view.
fn ortho(h: f64, near_z: f64, far_z: f64) -> DMat4 {
    let l = near_z + far_z;
    DMat4::from_cols(
        DVec4::new(1.0 / h, 0.0, 0.0, 0.0),
        DVec4::new(0.0, 1.0 / h, 0.0, 0.0),
        DVec4::new(0.0, 0.0, 1.0 / l, 0.0),
        DVec4::new(0.0, 0.0, far_z / l, 1.0),
    )
}

/// The view-depth range `(near, far)` the splits span. Without receivers (or with
/// `fit_to_receivers` off: pass `None`) that is `near … max_distance`. With the visible
/// receivers' view depths `lo … hi` it is their range widened outward to the nearest
/// quarter-octave steps `near·2^(k/4)` and clamped to `near … max_distance` (at least `2·near`
/// deep): the splits, the cascades' radii and so their texel sizes change only when the
/// receivers' range crosses a step (about 19 %), so a moving camera does not make the maps
/// shimmer, and a static view keeps its cached maps.
pub fn fit_split_range(near: f64, max_distance: f64, receivers: Option<(f64, f64)>) -> (f64, f64) {
    let full = (near, max_distance.max(2.0 * near));
    let Some((lo, hi)) = receivers else {
        return full;
    };
    if !(lo.is_finite() && hi.is_finite()) || hi < near || lo > full.1 {
        return full;
    }
    let step = |d: f64| 4.0 * (d / near).log2();
    let at = |k: f64| near * 2f64.powf(k / 4.0);
    let n = at(step(lo.max(near)).floor()).max(near);
    let f = at(step(hi.max(near)).ceil()).min(full.1);
    let n = n.min(f / 2.0).max(near);
    (n, f.max(2.0 * n))
}

/// Computes the cascades of a directional light shining along `light_dir`, each for a tile of
/// `resolutions[i]` texels (missing entries reuse the last). `casters` is the world AABB of
/// every shadow caster, if any.
pub fn compute_cascades(
    cam: &CascadeCamera,
    light_dir: DVec3,
    settings: &CascadeSettings,
    resolutions: &[u32],
    casters: Option<(DVec3, DVec3)>,
) -> Vec<Cascade> {
    let count = settings.count.clamp(1, 4);
    let splits = cascade_splits(
        cam.near_m,
        f64::from(settings.max_distance_m),
        count,
        f64::from(settings.lambda),
    );
    let band = f64::from(settings.blend_band).clamp(0.0, 0.5);
    let tan = (0.5 * cam.fov_y_rad).tan();
    let basis = light_basis(light_dir);
    let (right, up, fwd) = basis;
    (0..count as usize)
        .map(|i| {
            let near = if i == 0 {
                splits[0]
            } else {
                splits[i] - band * (splits[i] - splits[i - 1])
            };
            let far = splits[i + 1];
            let blend_start = if i + 1 == count as usize {
                far
            } else {
                far - band * (far - splits[i])
            };
            let (zc, r) = slice_bounding_sphere(tan, cam.aspect, near, far);
            let res = f64::from(
                resolutions
                    .get(i)
                    .or(resolutions.last())
                    .copied()
                    .unwrap_or(1024)
                    .max(4),
            );
            let h = r * res / (res - 2.0);
            let texel = 2.0 * h / res;
            let center = cam.position + cam.forward * zc;
            // Coordinates on the light axes, rounded to whole texels.
            let snap = |v: f64| (v / texel).round() * texel;
            let q = DVec3::new(
                snap(center.dot(right)),
                snap(center.dot(up)),
                snap(center.dot(fwd)),
            );
            let snapped = right * q.x + up * q.y + fwd * q.z;
            let away = r + texel;
            let mut reach = away;
            if let Some((lo, hi)) = casters {
                for c in 0..8 {
                    let p = super::views::box_corner(lo, hi, c);
                    // Distance toward the light from the (snapped) centre plane.
                    let toward = q.z - p.dot(fwd);
                    if toward.is_finite() {
                        reach = reach.max(toward);
                    }
                }
            }
            let reach = (reach / r).ceil() * r;
            let light_from_world = view_matrix(basis, q);
            let clip_from_world = ortho(h, reach, away) * light_from_world;
            Cascade {
                near_m: near,
                far_m: far,
                blend_start_m: blend_start,
                center: snapped,
                center_unsnapped: center,
                radius_m: r,
                half_extent_m: h,
                texel_size_m: texel,
                reach_toward_light_m: reach,
                reach_away_m: away,
                light_from_world,
                clip_from_world,
            }
        })
        .collect()
}

#[cfg(test)]
#[path = "cascades_tests.rs"]
mod tests;
