//! View volumes as planes: the frustum of a clip matrix, box tests against it, and the depth
//! extent of a box clipped to it.
//!
//! Consumes `clip_from_world` matrices (f64, any depth convention whose planes are
//! `0 ≤ z ≤ w`: reverse-Z and conventional alike) and world boxes; produces inward planes,
//! booleans and clipped depth ranges. Conservative: a box is culled only when one plane has it
//! wholly outside, so a visible box is never lost (some invisible ones pass).

use glam::{DMat4, DVec3, DVec4, Vec3};

use super::views::box_corner;

/// A view volume as six inward planes `n·p + d ≥ 0` (Gribb–Hartmann; the depth planes are
/// `0 ≤ z ≤ w`, which holds for reverse-Z as for conventional depth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frustum(pub [DVec4; 6]);

impl Frustum {
    pub fn from_clip(clip_from_world: &DMat4) -> Self {
        let m = clip_from_world.transpose();
        let (r0, r1, r2, r3) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
        Self([r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2])
    }

    /// Conservative: false only when the box is entirely outside one plane.
    pub fn intersects_aabb(&self, lo: Vec3, hi: Vec3) -> bool {
        let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
        self.0.iter().all(|p| {
            let n = p.truncate();
            let v = DVec3::select(n.cmpge(DVec3::ZERO), hi, lo);
            n.dot(v) + p.w >= 0.0
        })
    }

    /// The range of `axis · p` over the part of the box inside the frustum (`None` when none
    /// is): the box's six faces clipped against every plane (Sutherland–Hodgman), then the
    /// extremes over the clipped polygons' vertices. For a floor reaching behind the camera
    /// this is the depth range the camera actually sees of it, not the box's.
    pub fn clipped_extent(&self, lo: DVec3, hi: DVec3, axis: DVec3) -> Option<(f64, f64)> {
        let corner = |i: usize| box_corner(lo, hi, i);
        // Faces as corner indices (x−, x+, y−, y+, z−, z+), each a loop.
        const FACES: [[usize; 4]; 6] = [
            [0, 2, 6, 4],
            [1, 3, 7, 5],
            [0, 1, 5, 4],
            [2, 3, 7, 6],
            [0, 1, 3, 2],
            [4, 5, 7, 6],
        ];
        let mut range: Option<(f64, f64)> = None;
        for face in FACES {
            let mut poly: Vec<DVec3> = face.iter().map(|&i| corner(i)).collect();
            for plane in &self.0 {
                let dist = |p: DVec3| plane.truncate().dot(p) + plane.w;
                let mut out = Vec::with_capacity(poly.len() + 1);
                for (k, &a) in poly.iter().enumerate() {
                    let b = poly[(k + 1) % poly.len()];
                    let (da, db) = (dist(a), dist(b));
                    if da >= 0.0 {
                        out.push(a);
                    }
                    if (da >= 0.0) != (db >= 0.0) {
                        out.push(a + (b - a) * (da / (da - db)));
                    }
                }
                poly = out;
                if poly.is_empty() {
                    break;
                }
            }
            for p in poly {
                let d = axis.dot(p);
                range = Some(range.map_or((d, d), |(x, y)| (x.min(d), y.max(d))));
            }
        }
        range
    }
}
