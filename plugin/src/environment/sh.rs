//! Real spherical harmonics up to l = 2 (nine coefficients per colour channel).
//!
//! Consumes radiance maps (equirect or cube) or unit directions; produces [`Sh9`] radiance
//! coefficients L_lm, their reconstruction, the irradiance E(n) they imply (two equivalent
//! forms, plus 4×4 matrices for a shader), and windowed copies that ring less.
//!
//! Basis (Ramamoorthi & Hanrahan 2001, eq. 3, their rounded constants), evaluated at
//! `(x, y, z) = to_sh_frame(world dir) = (x_w, −z_w, y_w)` so that z is up:
//! ```text
//! Y00  = 0.282095                 Y1-1 = 0.488603 y    Y10 = 0.488603 z    Y11 = 0.488603 x
//! Y2-2 = 1.092548 xy   Y2-1 = 1.092548 yz   Y20 = 0.315392 (3z² − 1)
//! Y21  = 1.092548 xz   Y22  = 0.546274 (x² − y²)
//! ```
//! Coefficient index k = l(l+1) + m, i.e. the order above ([`SH_LM`]).

use glam::{DVec3, Mat4, Vec3, Vec4};
use rayon::prelude::*;
use std::f32::consts::PI;

use super::{CubeMap, EnvironmentMap};

/// Number of coefficients per channel (bands l = 0, 1, 2).
pub const SH_COUNT: usize = 9;

/// (l, m) of coefficient k; k = l(l+1) + m.
pub const SH_LM: [(u32, i32); SH_COUNT] = [
    (0, 0),
    (1, -1),
    (1, 0),
    (1, 1),
    (2, -2),
    (2, -1),
    (2, 0),
    (2, 1),
    (2, 2),
];

/// Â_l: the clamped-cosine kernel's SH coefficients (times √(4π/(2l+1))), R&H eq. 8/9:
/// π, 2π/3, π/4. Irradiance coefficients are E_lm = Â_l L_lm.
pub const A_HAT: [f32; 3] = [PI, 2.0 * PI / 3.0, PI / 4.0];

/// R&H eq. 12/13 constants c1..c5 (`R_H_C[0]` is c1).
pub const R_H_C: [f32; 5] = [0.429043, 0.511664, 0.743125, 0.886227, 0.247708];

/// World direction → the frame the SH formulas are written in: (x, −z, y), so SH z is world
/// +Y (up), SH y is world −Z (forward), SH x is world +X. A proper rotation.
pub fn to_sh_frame(world: Vec3) -> Vec3 {
    Vec3::new(world.x, -world.z, world.y)
}

/// The nine basis functions at a unit world direction, in [`SH_LM`] order.
pub fn sh9_basis(world_dir: Vec3) -> [f32; SH_COUNT] {
    let Vec3 { x, y, z } = to_sh_frame(world_dir);
    [
        0.282095,
        0.488603 * y,
        0.488603 * z,
        0.488603 * x,
        1.092548 * x * y,
        1.092548 * y * z,
        0.315392 * (3.0 * z * z - 1.0),
        1.092548 * x * z,
        0.546274 * (x * x - y * y),
    ]
}

/// Per-band σ-factors that taper the SH series to reduce ringing (negative lobes next to
/// bright, small lights), at the cost of blurring.
///
/// With the window width `w = (l_max + 1) / strength = 3 / strength` (in bands) and `t = l / w`:
/// ```text
/// Hanning:  σ_l = (1 + cos(π t)) / 2          for t < 1, else 0
/// Lanczos:  σ_l = sin(π t) / (π t)  (σ_0 = 1) for t < 1, else 0
/// ```
/// `strength = 0` is no windowing; `strength = 1` makes the window reach 0 at l = 3, the first
/// band SH9 drops. σ_0 is always 1, so the mean radiance (and the ambient term) is preserved.
///
/// Ringing is *not* monotonic in the strength for SH9: a delta light's irradiance
/// `¼ + ½σ₁ cos γ + (5/16)σ₂ P₂(cos γ)` dips to −3.7 % of its peak unwindowed and to −2.1 %
/// with Hanning at strength 0.6 or Lanczos at 0.75 (near their best), but to −6.7 % with
/// Hanning at strength 1, where σ₂ has fallen much further than σ₁. Hanning at strength 1.5
/// (σ = 1, ½, 0) is exactly non-negative. Measure with [`super::negative_lobe`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Window {
    #[default]
    None,
    Hanning {
        strength: f32,
    },
    Lanczos {
        strength: f32,
    },
}

impl Window {
    /// σ_l for band `l`.
    pub fn factor(self, l: u32) -> f32 {
        let (strength, hanning) = match self {
            Window::None => return 1.0,
            Window::Hanning { strength } => (strength, true),
            Window::Lanczos { strength } => (strength, false),
        };
        if strength <= 0.0 || l == 0 {
            return 1.0;
        }
        let t = l as f32 * strength / 3.0;
        if t >= 1.0 {
            0.0
        } else if hanning {
            0.5 * (1.0 + (PI * t).cos())
        } else {
            (PI * t).sin() / (PI * t)
        }
    }
}

/// Nine RGB coefficients, in [`SH_LM`] order. Holding radiance L_lm (nits·sr^½ — the basis is
/// orthonormal over the sphere) unless a method says otherwise.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sh9 {
    pub coeffs: [Vec3; SH_COUNT],
}

impl Sh9 {
    /// Index of (l, m) in `coeffs`.
    pub fn index(l: u32, m: i32) -> usize {
        assert!(
            l <= 2 && m.unsigned_abs() <= l,
            "no SH9 coefficient ({l}, {m})"
        );
        (l as i32 * (l as i32 + 1) + m) as usize
    }

    pub fn get(&self, l: u32, m: i32) -> Vec3 {
        self.coeffs[Self::index(l, m)]
    }

    /// L_lm = Σ_texels L · Y_lm(centre) · ΔΩ with the exact per-row solid angle; rows are summed
    /// in parallel and in f64 (a 16k map has 10⁸ terms).
    pub fn project_equirect(env: &EnvironmentMap) -> Self {
        let sums = (0..env.height())
            .into_par_iter()
            .map(|y| {
                let omega = env.texel_solid_angle(y) as f64;
                let mut row = [DVec3::ZERO; SH_COUNT];
                for x in 0..env.width() {
                    let l = env.texel(x, y).as_dvec3();
                    let basis = sh9_basis(env.texel_dir(x, y));
                    for (acc, b) in row.iter_mut().zip(basis) {
                        *acc += l * b as f64;
                    }
                }
                row.map(|r| r * omega)
            })
            .reduce(|| [DVec3::ZERO; SH_COUNT], add9);
        Self {
            coeffs: sums.map(|c| c.as_vec3()),
        }
    }

    /// The same projection over the six faces of a cube map, with the exact cube texel solid
    /// angle ([`CubeMap::texel_solid_angle`]).
    pub fn project_cube(cube: &CubeMap) -> Self {
        let n = cube.size();
        let sums = (0..6 * n)
            .into_par_iter()
            .map(|row| {
                let (face, y) = (super::CubeFace::ALL[(row / n) as usize], row % n);
                let mut acc = [DVec3::ZERO; SH_COUNT];
                for x in 0..n {
                    let w = cube.texel(face, x, y).as_dvec3()
                        * CubeMap::texel_solid_angle(n, x, y) as f64;
                    let basis = sh9_basis(CubeMap::texel_dir(n, face, x, y));
                    for (a, b) in acc.iter_mut().zip(basis) {
                        *a += w * b as f64;
                    }
                }
                acc
            })
            .reduce(|| [DVec3::ZERO; SH_COUNT], add9);
        Self {
            coeffs: sums.map(|c| c.as_vec3()),
        }
    }

    /// The band-limited radiance Σ L_lm Y_lm(dir) (rings and can go negative near small lights).
    pub fn radiance(&self, dir: Vec3) -> Vec3 {
        let basis = sh9_basis(dir.normalize());
        self.coeffs.iter().zip(basis).map(|(c, b)| *c * b).sum()
    }

    /// Irradiance (lux) at unit world normal `n`, R&H eq. 13 — the quadratic form with c1..c5:
    /// ```text
    /// E(n) = c1 L22 (x² − y²) + c3 L20 z² + c4 L00 − c5 L20
    ///      + 2 c1 (L2-2 xy + L21 xz + L2-1 yz) + 2 c2 (L11 x + L1-1 y + L10 z)
    /// ```
    /// with (x, y, z) the SH-frame normal.
    pub fn irradiance(&self, n: Vec3) -> Vec3 {
        let Vec3 { x, y, z } = to_sh_frame(n.normalize());
        let [c1, c2, c3, c4, c5] = R_H_C;
        let l = |l, m| self.get(l, m);
        l(2, 2) * (c1 * (x * x - y * y)) + l(2, 0) * (c3 * z * z) + l(0, 0) * c4 - l(2, 0) * c5
            + (l(2, -2) * (x * y) + l(2, 1) * (x * z) + l(2, -1) * (y * z)) * (2.0 * c1)
            + (l(1, 1) * x + l(1, -1) * y + l(1, 0) * z) * (2.0 * c2)
    }

    /// Irradiance by the convolution form E(n) = Σ_lm Â_l L_lm Y_lm(n); equal to
    /// [`Self::irradiance`] up to the rounding of R&H's constants.
    pub fn irradiance_convolved(&self, n: Vec3) -> Vec3 {
        self.convolved().radiance(n)
    }

    /// The irradiance coefficients E_lm = Â_l L_lm (evaluate with [`Self::radiance`]).
    pub fn convolved(&self) -> Self {
        let mut out = *self;
        for (c, (l, _)) in out.coeffs.iter_mut().zip(SH_LM) {
            *c *= A_HAT[l as usize];
        }
        out
    }

    /// Each band scaled by the window's σ_l.
    pub fn windowed(&self, window: Window) -> Self {
        let mut out = *self;
        for (c, (l, _)) in out.coeffs.iter_mut().zip(SH_LM) {
            *c *= window.factor(l);
        }
        out
    }

    /// R&H eq. 12 as one symmetric 4×4 matrix per channel (R, G, B), already rotated into
    /// **world** space: `E_c(n) = (n, 1)ᵀ M_c (n, 1)` for a unit world normal n. This is the
    /// form a shader wants (three mat4 uniforms, no SH-frame swizzle).
    pub fn irradiance_matrices(&self) -> [Mat4; 3] {
        let [c1, c2, c3, c4, c5] = R_H_C;
        // P maps homogeneous world (x, y, z, 1) to SH-frame (x, −z, y, 1); M_world = Pᵀ M_sh P.
        let p = Mat4::from_cols(Vec4::X, Vec4::Z, Vec4::NEG_Y, Vec4::W);
        std::array::from_fn(|ch| {
            let l = |l, m| self.get(l, m)[ch];
            let m_sh = Mat4::from_cols(
                Vec4::new(c1 * l(2, 2), c1 * l(2, -2), c1 * l(2, 1), c2 * l(1, 1)),
                Vec4::new(c1 * l(2, -2), -c1 * l(2, 2), c1 * l(2, -1), c2 * l(1, -1)),
                Vec4::new(c1 * l(2, 1), c1 * l(2, -1), c3 * l(2, 0), c2 * l(1, 0)),
                Vec4::new(
                    c2 * l(1, 1),
                    c2 * l(1, -1),
                    c2 * l(1, 0),
                    c4 * l(0, 0) - c5 * l(2, 0),
                ),
            );
            p.transpose() * m_sh * p
        })
    }
}

fn add9(mut a: [DVec3; SH_COUNT], b: [DVec3; SH_COUNT]) -> [DVec3; SH_COUNT] {
    for (x, y) in a.iter_mut().zip(b) {
        *x += y;
    }
    a
}
