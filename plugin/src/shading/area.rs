//! Area-light shading with linearly transformed cosines (Heitz, Dupuy, Hill, Neubelt 2016),
//! once, in Rust; mirrored in `render/shaders/area.inc.wgsl` (same names, same guards).
//!
//! Consumes an emitter ([`AreaGeometry`]: centre, emission normal, unit local X, half sizes,
//! rectangle or disk), its luminance (colour × nits), the surface and the shading point;
//! produces reflected radiance (nits), unshadowed. Diffuse is the exact form factor of the
//! emitter's polygon clipped to the surface's horizon; GGX specular is the same integral over
//! the polygon after the inverse LTC matrix of the table ([`ltc_lookup`], fitted to this
//! plugin's own BRDF by [`super::ltc_fit`]) blended with the diffuse form factor by the
//! table's cosine weight w (the fit is the mixture (1 − w)·LTC + w·cos/π, which gives rough
//! lobes their tail at no cost), times the BRDF's directional albedo split into its F0 and
//! F90 parts (the table's magnitudes), as Schlick's Fresnel needs. A disk is the regular
//! [`DISK_SIDES`]-gon of the same area (its error is measured in docs/area-lights.md).
//!
//! Invariants: the emitter is one-sided (points on or behind its plane get 0); the range window
//! is `range_window` on the distance to the nearest point of the emitter, so the light is
//! exactly 0 beyond `range` of it (the culling bounds rely on it); vertices are CCW around the
//! direction of emission, so a lit polygon integrates to a positive value; every
//! degenerate input (v ∥ n, a vertex on the horizon, a point on an edge's line) stays finite.

use glam::{Vec2, Vec3, Vec4};

use super::{SurfaceParams, normalize_or, range_window};

/// Entries per side of the LTC table (perceptual roughness × √(1 − N·V)).
pub const LTC_SIZE: usize = 64;
/// Sides of the polygon a disk is shaded as (same area as the disk).
pub const DISK_SIDES: u32 = 16;
/// N·V floor of the table lookup and the frame (the BRDF's own 1e-4 clamp).
pub const MIN_N_DOT_V: f32 = 1e-4;

/// The committed table (`ltc_table.bin`, written by `example_game fit-ltc`): `LTC_SIZE²`
/// entries, row `j` (√(1 − N·V)) major, 8 little-endian f32 each: the inverse matrix's
/// `a b c d` (rows `[a 0 b; 0 c 0; d 0 1]`), then the magnitudes `n1 n2` (∫f·cos·(1 − F_c)
/// and ∫f·cos·F_c with F = 1 and F_c = (1 − V·H)⁵), the cosine weight `w` and a zero.
static LTC_BYTES: &[u8] = include_bytes!("ltc_table.bin");

/// The table as `[matrix, magnitudes]` per entry.
pub fn ltc_table() -> &'static [[Vec4; 2]] {
    static TABLE: std::sync::OnceLock<Vec<[Vec4; 2]>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| decode_table(LTC_BYTES))
}

/// Decodes a table file (the layout `ltc_table.bin` has); a file of the wrong size gives the identity LTC
/// (a Lambertian lobe) everywhere, which a test refuses.
pub fn decode_table(bytes: &[u8]) -> Vec<[Vec4; 2]> {
    let n = LTC_SIZE * LTC_SIZE;
    if bytes.len() != n * 32 {
        return vec![[Vec4::new(1.0, 0.0, 1.0, 0.0), Vec4::new(1.0, 0.0, 0.0, 0.0)]; n];
    }
    let f = |k: usize| f32::from_le_bytes(bytes[4 * k..4 * k + 4].try_into().unwrap());
    (0..n)
        .map(|e| {
            let b = 8 * e;
            [
                Vec4::new(f(b), f(b + 1), f(b + 2), f(b + 3)),
                Vec4::new(f(b + 4), f(b + 5), f(b + 6), f(b + 7)),
            ]
        })
        .collect()
}

/// Table coordinates (in entries) of a surface: x from the perceptual roughness (clamped as
/// the BRDF clamps it), y from √(1 − N·V).
#[allow(clippy::manual_clamp)] // max/min (not clamp): NaN becomes the floor, as in the WGSL
pub fn ltc_coords(perceptual_roughness: f32, n_dot_v: f32) -> Vec2 {
    let r = perceptual_roughness
        .max(super::MIN_PERCEPTUAL_ROUGHNESS)
        .min(1.0);
    let c = n_dot_v.max(MIN_N_DOT_V).min(1.0);
    let m = (LTC_SIZE - 1) as f32;
    Vec2::new(r * m, (1.0 - c).sqrt() * m)
}

/// Bilinear lookup of the table: (inverse matrix `a b c d`, magnitudes `n1 n2` and the cosine
/// weight `w`).
pub fn ltc_lookup(perceptual_roughness: f32, n_dot_v: f32) -> (Vec4, Vec3) {
    let t = ltc_table();
    let xy = ltc_coords(perceptual_roughness, n_dot_v);
    let m = LTC_SIZE - 1;
    let x0 = (xy.x.floor() as usize).min(m);
    let y0 = (xy.y.floor() as usize).min(m);
    let x1 = (x0 + 1).min(m);
    let y1 = (y0 + 1).min(m);
    let tx = xy.x - x0 as f32;
    let ty = xy.y - y0 as f32;
    let at = |x: usize, y: usize| t[y * LTC_SIZE + x];
    let lerp = |k: usize| {
        let a = at(x0, y0)[k] + (at(x1, y0)[k] - at(x0, y0)[k]) * tx;
        let b = at(x0, y1)[k] + (at(x1, y1)[k] - at(x0, y1)[k]) * tx;
        a + (b - a) * ty
    };
    (lerp(0), lerp(1).truncate())
}

/// The inverse LTC matrix `[a 0 b; 0 c 0; d 0 1]` times `w`.
pub fn ltc_apply(m: Vec4, w: Vec3) -> Vec3 {
    Vec3::new(m.x * w.x + m.y * w.z, m.z * w.y, m.w * w.x + w.z)
}

/// A unit vector perpendicular to unit `n` (Duff et al. 2017's branchless basis).
pub fn any_tangent(n: Vec3) -> Vec3 {
    let s = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (s + n.z);
    Vec3::new(1.0 + s * n.x * n.x * a, s * n.x * n.y * a, -s * n.x)
}

/// One emitter in world (or camera-relative) space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaGeometry {
    pub center: Vec3,
    /// Unit direction of emission (the light's local −Z).
    pub normal: Vec3,
    /// Unit local X (perpendicular to `normal`).
    pub tangent: Vec3,
    /// Half width along `tangent` and half height along `cross(tangent, normal)`; a disk has
    /// its radius in both.
    pub half_size: Vec2,
    pub disk: bool,
}

impl AreaGeometry {
    /// The emitter's local Y: `cross(tangent, normal)`, so that `tangent × y = −normal` and
    /// [`AreaGeometry::vertex`] runs counter-clockwise around the emission direction.
    pub fn bitangent(&self) -> Vec3 {
        self.tangent.cross(self.normal)
    }

    /// Vertices of the shaded polygon: 4 for a rectangle, [`DISK_SIDES`] for a disk.
    pub fn vertex_count(&self) -> u32 {
        if self.disk { DISK_SIDES } else { 4 }
    }

    /// Vertex `k` of the polygon: the rectangle's corners (+,+), (−,+), (−,−), (+,−), or the
    /// regular polygon whose area is the disk's (circumradius R·√(2π / (K·sin(2π/K)))).
    pub fn vertex(&self, k: u32) -> Vec3 {
        let y = self.bitangent();
        if self.disk {
            let step = std::f32::consts::TAU / DISK_SIDES as f32;
            let scale = (std::f32::consts::TAU / (DISK_SIDES as f32 * step.sin())).sqrt();
            let phi = step * k as f32;
            let r = self.half_size.x * scale;
            self.center + self.tangent * (r * phi.cos()) + y * (r * phi.sin())
        } else {
            let sx = if k == 0 || k == 3 { 1.0 } else { -1.0 };
            let sy = if k < 2 { 1.0 } else { -1.0 };
            self.center + self.tangent * (sx * self.half_size.x) + y * (sy * self.half_size.y)
        }
    }

    /// The light's weight at `p` before its integral: 0 on or behind the emitting plane
    /// (one-sided), else the range window on the distance to the emitter (`range = +∞`: 1).
    /// The shading and the reference's area integral both start from it.
    pub fn window_at(&self, p: Vec3, range: f32) -> f32 {
        if (p - self.center).dot(self.normal) <= 0.0 {
            return 0.0;
        }
        range_window(self.distance_sq(p), range)
    }

    /// Squared distance from `p` to the nearest point of the emitter (rectangle or disk).
    pub fn distance_sq(&self, p: Vec3) -> f32 {
        let q = p - self.center;
        let lx = q.dot(self.tangent);
        let ly = q.dot(self.bitangent());
        let lz = q.dot(self.normal);
        if self.disk {
            let rho = (lx * lx + ly * ly).sqrt();
            let dr = (rho - self.half_size.x).max(0.0);
            dr * dr + lz * lz
        } else {
            let dx = (lx.abs() - self.half_size.x).max(0.0);
            let dy = (ly.abs() - self.half_size.y).max(0.0);
            dx * dx + dy * dy + lz * lz
        }
    }
}

/// ∫ of the clamped cosine over the spherical edge a → b (unnormalised, the polygon's
/// vertices relative to the shading point): `cross(â, b̂).z · θ / sin θ`, with θ from atan2
/// (accurate at both ends) and θ / sin θ → 1 for a vanishing edge.
pub fn edge_integral(a: Vec3, b: Vec3) -> f32 {
    let a = normalize_or(a, Vec3::Z);
    let b = normalize_or(b, Vec3::Z);
    let c = a.cross(b);
    let s = c.length();
    let theta = s.atan2(a.dot(b));
    let k = if s > 1e-7 { theta / s } else { 1.0 };
    c.z * k
}

/// Where edge a → b (a.z and b.z on opposite sides of 0) crosses the horizon z = 0.
pub fn horizon_point(a: Vec3, b: Vec3) -> Vec3 {
    let t = a.z / (a.z - b.z);
    let p = a + (b - a) * t;
    Vec3::new(p.x, p.y, 0.0)
}

/// A polygon's clamped-cosine integral, clipped to z > 0 edge by edge (a convex polygon
/// leaves the upper hemisphere at most once and comes back at most once; the clipped
/// polygon's horizon edge runs from the exit to the entry point).
#[derive(Clone, Copy, Debug, Default)]
pub struct ClipSum {
    pub sum: f32,
    pub exit: Vec3,
    pub entry: Vec3,
    pub has_exit: bool,
    pub has_entry: bool,
}

impl ClipSum {
    pub fn edge(&mut self, a: Vec3, b: Vec3) {
        let (up_a, up_b) = (a.z > 0.0, b.z > 0.0);
        if up_a && up_b {
            self.sum += edge_integral(a, b);
        } else if up_a {
            let x = horizon_point(a, b);
            self.sum += edge_integral(a, x);
            self.exit = x;
            self.has_exit = true;
        } else if up_b {
            let x = horizon_point(a, b);
            self.sum += edge_integral(x, b);
            self.entry = x;
            self.has_entry = true;
        }
    }

    /// The clipped polygon's integral of cos/π (its form factor), ≥ 0.
    pub fn finish(&self) -> f32 {
        let mut s = self.sum;
        if self.has_exit && self.has_entry {
            s += edge_integral(self.exit, self.entry);
        }
        s.max(0.0) * (0.5 * std::f32::consts::FRAC_1_PI)
    }
}

/// Radiance (nits) reflected toward `v` at `p` (normal `n`) from an emitter of `luminance`
/// (colour × nits), unshadowed, with the range window on the distance to the emitter
/// (`range = +∞`: none; see `range_window`).
pub fn area_light_radiance(
    surface: &SurfaceParams,
    g: &AreaGeometry,
    luminance: Vec3,
    range: f32,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Vec3 {
    let window = g.window_at(p, range);
    if window <= 0.0 {
        return Vec3::ZERO;
    }
    let (diffuse_ff, specular_ff, magnitude) = area_form_factors(surface, g, p, n, v);
    let f0 = surface.f0();
    let f90 = (f0.max_element() * 50.0 * 0.33).clamp(0.0, 1.0);
    let specular = (f0 * magnitude.x + Vec3::splat(f90 * magnitude.y)) * specular_ff;
    luminance * window * (surface.diffuse_color() * diffuse_ff + specular)
}

/// The emitter's diffuse form factor (∫cos/π over the clipped polygon), the fraction of the
/// GGX lobe it covers (`(1 − w)` × the LTC-transformed polygon's form factor + `w` × the
/// diffuse one) and the lobe's magnitudes.
pub fn area_form_factors(
    surface: &SurfaceParams,
    g: &AreaGeometry,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> (f32, f32, Vec2) {
    let n_dot_v = n.dot(v).clamp(MIN_N_DOT_V, 1.0);
    let (m, magnitude) = ltc_lookup(surface.perceptual_roughness, n_dot_v);
    // The LTC frame: x toward v's projection, z = n.
    let t1 = normalize_or(v - n * n.dot(v), any_tangent(n));
    let t2 = n.cross(t1);
    let local = |w: Vec3| Vec3::new(w.dot(t1), w.dot(t2), w.dot(n));
    let (diffuse, specular) =
        lobe_form_factors(m, magnitude.z, g.vertex_count(), |k| local(g.vertex(k) - p));
    (diffuse, specular, magnitude.truncate())
}

/// The form factors of a polygon of `count` vertices (`vertex(k)`, relative to the shading
/// point in the LTC frame: x toward the view, z the normal), each clipped to its horizon:
/// (diffuse, the lobe's fraction `(1 − w)` × LTC-transformed by `m` + `w` × diffuse). The
/// shading above and the fit (`ltc_fit`) both use it.
pub fn lobe_form_factors(m: Vec4, w: f32, count: u32, vertex: impl Fn(u32) -> Vec3) -> (f32, f32) {
    let first = vertex(0);
    let (mut diffuse, mut specular) = (ClipSum::default(), ClipSum::default());
    let mut prev = first;
    for k in 1..=count {
        let cur = if k == count { first } else { vertex(k) };
        diffuse.edge(prev, cur);
        specular.edge(ltc_apply(m, prev), ltc_apply(m, cur));
        prev = cur;
    }
    let diffuse = diffuse.finish();
    (diffuse, specular.finish() * (1.0 - w) + diffuse * w)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(center: Vec3, w: f32, h: f32) -> AreaGeometry {
        AreaGeometry {
            center,
            normal: Vec3::NEG_Y,
            tangent: Vec3::X,
            half_size: Vec2::new(0.5 * w, 0.5 * h),
            disk: false,
        }
    }

    /// The form factor of a square straight above, against the closed form for a point under
    /// the corner of an a×b rectangle at height c (four of them make a centred one).
    #[test]
    fn diffuse_form_factor_is_exact_for_a_rectangle() {
        let (a, b, c) = (1.0f32, 1.0f32, 1.0f32);
        let x = a / c;
        let y = b / c;
        let corner = 1.0 / (2.0 * std::f32::consts::PI)
            * (x / (1.0 + x * x).sqrt() * (y / (1.0 + x * x).sqrt()).atan()
                + y / (1.0 + y * y).sqrt() * (x / (1.0 + y * y).sqrt()).atan());
        let g = rect(Vec3::new(0.0, c, 0.0), 2.0 * a, 2.0 * b);
        let s = SurfaceParams {
            base_color: Vec3::ONE,
            metallic: 0.0,
            perceptual_roughness: 0.5,
            reflectance: 0.5,
        };
        let (ff, _, _) = area_form_factors(&s, &g, Vec3::ZERO, Vec3::Y, Vec3::Y);
        assert!((ff - 4.0 * corner).abs() < 1e-5, "{ff} vs {}", 4.0 * corner);
        // Behind the emitter and beyond the range: nothing.
        let l = Vec3::ONE;
        assert_eq!(
            area_light_radiance(&s, &g, l, 10.0, Vec3::new(0.0, 2.0, 0.0), Vec3::Y, Vec3::Y),
            Vec3::ZERO
        );
        assert_eq!(
            area_light_radiance(&s, &g, l, 0.5, Vec3::ZERO, Vec3::Y, Vec3::Y),
            Vec3::ZERO
        );
    }

    /// Half the rectangle below the horizon: clipping keeps exactly the upper half.
    #[test]
    fn clipping_at_the_horizon_keeps_the_upper_part() {
        // A vertical 2×2 square in the plane z = 1 (local), centred on the horizon.
        let g = AreaGeometry {
            center: Vec3::new(0.0, 0.0, 1.0),
            normal: Vec3::NEG_Z,
            tangent: Vec3::X,
            half_size: Vec2::new(1.0, 1.0),
            disk: false,
        };
        let upper = AreaGeometry {
            center: Vec3::new(0.0, 0.5, 1.0),
            half_size: Vec2::new(1.0, 0.5),
            ..g
        };
        let s = SurfaceParams {
            base_color: Vec3::ONE,
            metallic: 0.0,
            perceptual_roughness: 1.0,
            reflectance: 0.5,
        };
        // Surface normal +Y: the horizon is the plane y = 0.
        let (full, ..) = area_form_factors(&s, &g, Vec3::ZERO, Vec3::Y, Vec3::Y);
        let (half, ..) = area_form_factors(&s, &upper, Vec3::ZERO, Vec3::Y, Vec3::Y);
        assert!(half > 0.01);
        assert!((full - half).abs() < 1e-5, "{full} vs {half}");
    }

    #[test]
    fn the_committed_table_has_the_expected_size() {
        assert_eq!(LTC_BYTES.len(), LTC_SIZE * LTC_SIZE * 32);
        let (m, mag) = ltc_lookup(1.0, 1.0);
        assert!(m.is_finite() && mag.is_finite());
        // A rough lobe at normal incidence is nearly a cosine: a ≈ c, b ≈ d ≈ 0.
        assert!((m.x - m.z).abs() < 0.05 * m.x, "{m}");
    }
}
