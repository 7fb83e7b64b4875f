//! The range box of an area light: what clustered assignment and the multi-pass pairs test
//! against a cluster's or a draw's AABB, on top of the light's bounding sphere.
//!
//! Consumes a packed `GpuLight` of kind `LIGHT_RECT` / `LIGHT_DISK` (gpu_types.rs); produces
//! an oriented box and a conservative box–AABB overlap test. Invariants: the box holds every
//! point the light can reach — the window (`shading::area`) is 0 beyond `range` of the
//! emitter and the emitter is one-sided, so the lit region lies in the emitter's rectangle
//! (a disk: its square) grown by `range` in its plane and extended by `range` on its front
//! side only; the test is a separating-axis test on the box's 3 axes and the AABB's 3 (the 9
//! edge-pair axes are skipped, so it may keep a pair that does not touch, never drop one that
//! does). Why: an area light's sphere (range + half-diagonal around its centre) is twice as
//! deep as its lit region and wider than it, so a box keeps many area lights costing what
//! they light.

use glam::{Mat4, Vec3};

use crate::render::gpu_types::{GpuLight, LIGHT_DISK};

/// An oriented box: centre, unit axes and half extents along them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaBox {
    pub center: Vec3,
    pub axes: [Vec3; 3],
    pub half: Vec3,
}

impl AreaBox {
    /// The range box of an area light (`None` for other kinds or a degenerate one).
    pub fn of(light: &GpuLight) -> Option<AreaBox> {
        if !light.is_area() {
            return None;
        }
        let half_x = Vec3::from_array(light.area_half_x());
        let hw = half_x.length();
        let normal = Vec3::from_array(light.direction);
        let x = half_x.normalize_or_zero();
        if x == Vec3::ZERO {
            return None;
        }
        let y = x.cross(normal);
        let hh = if light.kind == LIGHT_DISK {
            hw
        } else {
            light.area_half_y()
        };
        let r = light.range;
        Some(AreaBox {
            center: Vec3::from_array(light.position) + normal * (0.5 * r),
            axes: [x, y, normal],
            half: Vec3::new(hw + r, hh + r, 0.5 * r),
        })
    }

    /// The box under an affine `m` with orthonormal rotation (a view matrix), then with z
    /// negated when `flip_z` (clustered assignment's view depth = −z).
    pub fn transformed(&self, m: &Mat4, flip_z: bool) -> AreaBox {
        let f = |v: Vec3| {
            if flip_z { Vec3::new(v.x, v.y, -v.z) } else { v }
        };
        AreaBox {
            center: f(m.transform_point3(self.center)),
            axes: self.axes.map(|a| f(m.transform_vector3(a))),
            half: self.half,
        }
    }

    /// Conservative overlap with the AABB `lo..hi` (see the module docs).
    pub fn touches_aabb(&self, lo: Vec3, hi: Vec3) -> bool {
        let c = (lo + hi) * 0.5;
        let h = (hi - lo) * 0.5;
        let d = self.center - c;
        // The AABB's axes: the box's extent along each world axis.
        for k in 0..3 {
            let reach: f32 = (0..3).map(|i| self.axes[i][k].abs() * self.half[i]).sum();
            if d[k].abs() > h[k] + reach {
                return false;
            }
        }
        // The box's axes: the AABB's extent along each.
        for i in 0..3 {
            let a = self.axes[i];
            let reach = a.abs().dot(h);
            if d.dot(a).abs() > self.half[i] + reach {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::gpu_types::LIGHT_RECT;

    fn rect() -> GpuLight {
        // A 2 × 1 m panel at y = 3 facing down, range 1 m.
        GpuLight {
            position: [0.0, 3.0, 0.0],
            range: 1.0,
            direction: [0.0, -1.0, 0.0],
            kind: LIGHT_RECT,
            spot_cos_outer: 1.0,
            spot_cos_inner: 0.0,
            radius: 0.0,
            shaping: 0.5f32.to_bits(),
            ..Default::default()
        }
    }

    #[test]
    fn the_range_box_is_the_emitter_grown_by_the_range_on_its_front() {
        let b = AreaBox::of(&rect()).unwrap();
        let cube = |c: Vec3| (c - Vec3::splat(0.05), c + Vec3::splat(0.05));
        // Inside: below the panel down to range, beside it within range.
        for p in [
            Vec3::new(0.0, 2.1, 0.0),
            Vec3::new(1.9, 2.5, 0.0),
            Vec3::new(0.0, 2.5, 1.4),
        ] {
            let (lo, hi) = cube(p);
            assert!(b.touches_aabb(lo, hi), "{p}");
        }
        // Outside: behind the panel, below its range, beyond its side.
        for p in [
            Vec3::new(0.0, 3.2, 0.0),
            Vec3::new(0.0, 1.8, 0.0),
            Vec3::new(2.2, 2.5, 0.0),
            Vec3::new(0.0, 2.5, 1.7),
        ] {
            let (lo, hi) = cube(p);
            assert!(!b.touches_aabb(lo, hi), "{p}");
        }
        // The sphere the other culling paths use reaches all of these.
        let (c, r) = rect().area_sphere().unwrap();
        assert!(Vec3::new(0.0, 3.2, 0.0).distance(c) < r);
    }
}
