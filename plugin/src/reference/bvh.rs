//! The reference tracer's acceleration structure: an obvhs CWBVH over all world triangles.
//!
//! Consumes the scene's world-space triangles; produces closest-hit queries (triangle index,
//! distance, barycentrics) for primary rays and any-hit occlusion queries for shadow rays.
//!
//! Triangles are stored in the BVH's leaf order (`primitive_indices`), so a leaf's primitive
//! id indexes our arrays directly without the extra indirection.

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::{
    BvhBuildParams, cwbvh::CwBvh, cwbvh::builder::build_cwbvh_from_tris, ray::Ray, ray::RayHit,
    triangle::Triangle,
};

use super::scene::ReferenceTriangle;

/// Barycentric slack of the ray/triangle test. Möller–Trumbore is not watertight: a ray
/// through a shared edge can miss both triangles by rounding, which would leak a lit pixel
/// into an umbra. Accepting −1e-6 makes neighbours overlap by a few ulps instead; the
/// silhouette grows by ~1e-6 of a triangle, far below a pixel.
const BARY_EPS: f32 = 1e-6;

/// `d` with every −0.0 component made +0.0. obvhs' CWBVH node test takes the ray's octant
/// from `d < 0` (false for −0.0) but its inverse direction from `signum` (−1 for −0.0), so a
/// direction with a −0.0 component (e.g. `-Vec3::Y` negated from a light's travel) swaps
/// that axis' slab bounds and misses every box. Adding +0.0 maps −0.0 to +0.0 and leaves
/// every other value unchanged (IEEE 754, round to nearest).
#[inline(always)]
fn positive_zeros(d: Vec3A) -> Vec3A {
    d + Vec3A::ZERO
}

/// Precomputed Möller–Trumbore edges of one triangle.
#[derive(Clone, Copy, Debug)]
struct Tri {
    v0: Vec3A,
    e1: Vec3A,
    e2: Vec3A,
}

impl Tri {
    /// `(t, u, v)` with `P = v0 + u·e1 + v·e2` for `tmin < t < tmax`. With `cull_back`, only
    /// counter-clockwise (front) faces hit, as the rasterizer's back-face culling does.
    #[inline(always)]
    fn intersect(
        &self,
        o: Vec3A,
        d: Vec3A,
        tmin: f32,
        tmax: f32,
        cull_back: bool,
    ) -> Option<(f32, f32, f32)> {
        let p = d.cross(self.e2);
        // det = −d·(e1×e2): positive when the ray meets the CCW front face.
        let det = self.e1.dot(p);
        if det == 0.0 || !det.is_finite() || (cull_back && det < 0.0) {
            return None;
        }
        let inv = 1.0 / det;
        let s = o - self.v0;
        let u = s.dot(p) * inv;
        if !(-BARY_EPS..=1.0 + BARY_EPS).contains(&u) {
            return None;
        }
        let q = s.cross(self.e1);
        let v = d.dot(q) * inv;
        if v < -BARY_EPS || u + v > 1.0 + BARY_EPS {
            return None;
        }
        let t = self.e2.dot(q) * inv;
        (t > tmin && t < tmax).then_some((t, u, v))
    }
}

/// A closest hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Index into the scene's `triangles`.
    pub triangle: u32,
    pub t: f32,
    /// Barycentric weights of vertices 1 and 2 (vertex 0 gets `1 − u − v`).
    pub u: f32,
    pub v: f32,
}

/// Closest-hit and occlusion queries over the scene's triangles.
pub struct SceneBvh {
    bvh: Option<CwBvh>,
    /// In BVH leaf order.
    tris: Vec<Tri>,
    casts_shadow: Vec<bool>,
    /// Leaf-order index → scene triangle index.
    scene_index: Vec<u32>,
    pub build_seconds: f64,
}

impl SceneBvh {
    pub fn build(triangles: &[ReferenceTriangle]) -> Self {
        let start = std::time::Instant::now();
        if triangles.is_empty() {
            return Self {
                bvh: None,
                tris: Vec::new(),
                casts_shadow: Vec::new(),
                scene_index: Vec::new(),
                build_seconds: 0.0,
            };
        }
        let prims: Vec<Triangle> = triangles
            .iter()
            .map(|t| Triangle {
                v0: t.positions[0].into(),
                v1: t.positions[1].into(),
                v2: t.positions[2].into(),
            })
            .collect();
        // Medium build: PLOC + reinsertion. Build time is milliseconds for our scene sizes and
        // the traversal is what we pay for (millions of shadow rays). No spatial pre-splits, so
        // leaves map one-to-one onto triangles.
        let bvh = build_cwbvh_from_tris(
            &prims,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        let scene_index = bvh.primitive_indices.clone();
        let tris = scene_index
            .iter()
            .map(|&i| {
                let p = &triangles[i as usize].positions;
                let v0 = Vec3A::from(p[0]);
                Tri {
                    v0,
                    e1: Vec3A::from(p[1]) - v0,
                    e2: Vec3A::from(p[2]) - v0,
                }
            })
            .collect();
        let casts_shadow = scene_index
            .iter()
            .map(|&i| triangles[i as usize].casts_shadow)
            .collect();
        Self {
            bvh: Some(bvh),
            tris,
            casts_shadow,
            scene_index,
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }

    /// Closest front-facing triangle hit by the ray `origin + t·dir`, `0 < t < tmax`.
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3, tmax: f32) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let (o, d) = (Vec3A::from(origin), positive_zeros(Vec3A::from(dir)));
        let mut hit = RayHit::none();
        let ray = Ray::new(o, d, 0.0, tmax);
        bvh.ray_traverse(ray, &mut hit, |ray, id| {
            self.tris[id]
                .intersect(ray.origin, ray.direction, ray.tmin, ray.tmax, true)
                .map_or(f32::INFINITY, |h| h.0)
        });
        if hit.t < tmax && hit.primitive_id != obvhs::ray::INVALID_ID {
            let id = hit.primitive_id as usize;
            // Recompute u, v for the winning triangle only: cheaper than carrying them through
            // the traversal, and exact (same inputs, same arithmetic, so the same t).
            if let Some((t, u, v)) = self.tris[id].intersect(o, d, 0.0, f32::INFINITY, true) {
                return Some(Hit {
                    triangle: self.scene_index[id],
                    t,
                    u,
                    v,
                });
            }
        }
        None
    }

    /// Is anything that casts shadows on the segment `origin + t·dir`, `0 < t < tmax`?
    pub fn occluded(&self, origin: Vec3, dir: Vec3, tmax: f32) -> bool {
        let Some(bvh) = self.bvh.as_ref() else {
            return false;
        };
        let d = positive_zeros(Vec3A::from(dir));
        let ray = Ray::new(Vec3A::from(origin), d, 0.0, tmax);
        !bvh.ray_traverse_miss(ray, |ray, id| {
            if !self.casts_shadow[id] {
                return f32::INFINITY;
            }
            // Shadow rays see both sides: an open mesh still blocks light from behind.
            self.tris[id]
                .intersect(ray.origin, ray.direction, ray.tmin, ray.tmax, false)
                .map_or(f32::INFINITY, |h| h.0)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn tri(z: f32, casts_shadow: bool) -> ReferenceTriangle {
        ReferenceTriangle {
            positions: [
                Vec3::new(-1.0, -1.0, z),
                Vec3::new(1.0, -1.0, z),
                Vec3::new(0.0, 1.0, z),
            ],
            normals: [Vec3::Z; 3],
            uvs: [Vec2::ZERO; 3],
            tangents: [glam::Vec4::ZERO; 3],
            draw: 0,
            surface: 0,
            casts_shadow,
        }
    }

    #[test]
    fn tiny_scenes_hit_and_occlude() {
        assert!(
            SceneBvh::build(&[])
                .closest_hit(Vec3::ZERO, Vec3::Z, f32::INFINITY)
                .is_none()
        );
        let one = SceneBvh::build(&[tri(-2.0, true)]);
        let hit = one
            .closest_hit(Vec3::ZERO, Vec3::NEG_Z, f32::INFINITY)
            .unwrap();
        assert_eq!(hit.triangle, 0);
        assert!((hit.t - 2.0).abs() < 1e-6);
        assert!((hit.u - 0.25).abs() < 1e-6 && (hit.v - 0.5).abs() < 1e-6);
        assert!(one.occluded(Vec3::ZERO, Vec3::NEG_Z, 3.0));
        assert!(
            !one.occluded(Vec3::ZERO, Vec3::NEG_Z, 1.5),
            "tmax ends before the triangle"
        );
        // Closest of several, and non-casters are invisible to shadow rays only.
        let two = SceneBvh::build(&[tri(-5.0, true), tri(-3.0, false)]);
        assert_eq!(
            two.closest_hit(Vec3::ZERO, Vec3::NEG_Z, f32::INFINITY)
                .unwrap()
                .triangle,
            1
        );
        assert!(!two.occluded(Vec3::ZERO, Vec3::NEG_Z, 4.0));
        assert!(two.occluded(Vec3::ZERO, Vec3::NEG_Z, 6.0));
    }

    /// A direction with a −0.0 component (a sun's travel negated) used to miss every box
    /// (docs/shadow-volumes.md, "Found on the way"): a slab under the light must block it.
    #[test]
    fn negative_zero_direction_components_still_hit() {
        let slab = SceneBvh::build(&[tri(-2.0, true), tri(-4.0, true)]);
        for dir in [
            Vec3::new(-0.0, 0.0, -1.0),
            Vec3::new(0.0, -0.0, -1.0),
            Vec3::new(-0.0, -0.0, -1.0),
            -Vec3::new(0.0, 0.0, 1.0),
        ] {
            assert!(slab.occluded(Vec3::ZERO, dir, 10.0), "{dir:?} occluded");
            let hit = slab.closest_hit(Vec3::ZERO, dir, f32::INFINITY);
            assert!(hit.is_some_and(|h| (h.t - 2.0).abs() < 1e-6), "{dir:?} hit");
        }
        // Off-axis rays with −0.0 in one component and a real slope in another.
        let d = Vec3::new(-0.0, 0.1, -1.0).normalize();
        assert!(slab.occluded(Vec3::ZERO, d, 10.0));
    }
}
