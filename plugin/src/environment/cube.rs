//! Cube-map radiance: six square faces of linear-RGB f32 texels.
//!
//! Consumes six face images (or a closure of direction, or an equirect map) and produces
//! directions, exact texel solid angles and bilinear samples, so [`super::Sh9::project_cube`]
//! can integrate it the same way as an equirect map.
//!
//! # Convention (wgpu / Vulkan, identical to D3D and OpenGL)
//!
//! Faces are stored in array-layer order **+X, −X, +Y, −Y, +Z, −Z** ([`CubeFace::ALL`]). In a
//! face of size N, texel (x, y) — x to the right, y down, row 0 first in memory — has
//! `s = 2(x + ½)/N − 1` and `t = 2(y + ½)/N − 1`, and looks along (before normalising):
//! ```text
//! +X: ( 1, −t, −s)   −X: (−1, −t,  s)
//! +Y: ( s,  1,  t)   −Y: ( s, −1, −t)
//! +Z: ( s, −t,  1)   −Z: (−s, −t, −1)
//! ```
//! This is the table the GPU applies to a world direction as-is, so a cube texture uploaded
//! from these faces samples like [`CubeMap::sample`]. (So, for instance, the top row of +Y
//! faces −Z, and the −Z face's +s runs toward −X: seen from inside, face images appear mirrored
//! — the usual cube-map quirk, inherited from RenderMan's left-handed frame.)

use glam::{Vec2, Vec3};

use super::EnvironmentMap;

/// One face of a cube map, in wgpu array-layer order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CubeFace {
    PosX = 0,
    NegX = 1,
    PosY = 2,
    NegY = 3,
    PosZ = 4,
    NegZ = 5,
}

impl CubeFace {
    /// Array-layer order: +X, −X, +Y, −Y, +Z, −Z.
    pub const ALL: [CubeFace; 6] = [
        CubeFace::PosX,
        CubeFace::NegX,
        CubeFace::PosY,
        CubeFace::NegY,
        CubeFace::PosZ,
        CubeFace::NegZ,
    ];

    /// Unnormalised direction at face coordinates (s, t) ∈ [−1, 1]² (table in the module docs).
    pub fn direction(self, s: f32, t: f32) -> Vec3 {
        match self {
            CubeFace::PosX => Vec3::new(1.0, -t, -s),
            CubeFace::NegX => Vec3::new(-1.0, -t, s),
            CubeFace::PosY => Vec3::new(s, 1.0, t),
            CubeFace::NegY => Vec3::new(s, -1.0, -t),
            CubeFace::PosZ => Vec3::new(s, -t, 1.0),
            CubeFace::NegZ => Vec3::new(-s, -t, -1.0),
        }
    }

    /// The face a direction hits and its (s, t) there; inverse of [`Self::direction`]. Ties
    /// between axes go to x, then y (any choice is fine: both faces agree on the edge).
    pub fn from_direction(d: Vec3) -> (CubeFace, Vec2) {
        let a = d.abs();
        let (face, sc, tc, ma) = if a.x >= a.y && a.x >= a.z {
            if d.x >= 0.0 {
                (CubeFace::PosX, -d.z, -d.y, a.x)
            } else {
                (CubeFace::NegX, d.z, -d.y, a.x)
            }
        } else if a.y >= a.z {
            if d.y >= 0.0 {
                (CubeFace::PosY, d.x, d.z, a.y)
            } else {
                (CubeFace::NegY, d.x, -d.z, a.y)
            }
        } else if d.z >= 0.0 {
            (CubeFace::PosZ, d.x, -d.y, a.z)
        } else {
            (CubeFace::NegZ, -d.x, -d.y, a.z)
        };
        let ma = ma.max(1e-30);
        (face, Vec2::new(sc / ma, tc / ma))
    }
}

/// A cube map of `size × size` faces (convention in the [`cube`](super::cube) module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct CubeMap {
    size: u32,
    faces: [Vec<Vec3>; 6],
}

impl CubeMap {
    /// Wraps six row-major faces in [`CubeFace::ALL`] order. Refuses wrong sizes and
    /// non-finite or negative texels, as [`EnvironmentMap::new`] does.
    pub fn from_faces(size: u32, faces: [Vec<Vec3>; 6]) -> Result<Self, String> {
        if size == 0 {
            return Err("empty cube map".into());
        }
        for (face, texels) in CubeFace::ALL.iter().zip(&faces) {
            if texels.len() as u64 != size as u64 * size as u64 {
                return Err(format!(
                    "face {face:?} has {} texels, expected {size}×{size}",
                    texels.len()
                ));
            }
            if let Some(i) = texels
                .iter()
                .position(|t| !t.is_finite() || t.min_element() < 0.0)
            {
                return Err(format!(
                    "face {face:?} texel ({}, {}) is {} (radiance must be finite and ≥ 0)",
                    i as u32 % size,
                    i as u32 / size,
                    texels[i]
                ));
            }
        }
        Ok(Self { size, faces })
    }

    /// Each texel is `radiance(dir)` at its centre.
    pub fn from_fn(size: u32, radiance: impl Fn(Vec3) -> Vec3) -> Self {
        assert!(size > 0, "empty cube map");
        let faces = CubeFace::ALL.map(|face| {
            (0..size * size)
                .map(|i| radiance(Self::texel_dir(size, face, i % size, i / size)))
                .collect()
        });
        Self { size, faces }
    }

    /// Bilinear samples of `env` at the texel centres. Point sampling: choose `size` so a cube
    /// texel is no larger than an equirect texel (≈ width/4), or small suns can be missed.
    pub fn from_equirect(env: &EnvironmentMap, size: u32) -> Self {
        Self::from_fn(size, |d| env.sample(d))
    }

    pub fn size(&self) -> u32 {
        self.size
    }
    /// Row-major texels of one face, top row first.
    pub fn face(&self, face: CubeFace) -> &[Vec3] {
        &self.faces[face as usize]
    }
    pub fn texel(&self, face: CubeFace, x: u32, y: u32) -> Vec3 {
        self.faces[face as usize][(y * self.size + x) as usize]
    }

    /// Unit world direction through the centre of texel (x, y) of `face`.
    pub fn texel_dir(size: u32, face: CubeFace, x: u32, y: u32) -> Vec3 {
        let s = 2.0 * (x as f32 + 0.5) / size as f32 - 1.0;
        let t = 2.0 * (y as f32 + 0.5) / size as f32 - 1.0;
        face.direction(s, t).normalize()
    }

    /// Exact solid angle of texel (x, y) on any face of size `size`: the face is the plane at
    /// distance 1, and the solid angle of the rectangle [0, a]×[0, b] on it is
    /// `F(a, b) = atan(ab / √(a² + b² + 1))`, so a texel is F(a₁,b₁) − F(a₀,b₁) − F(a₁,b₀) +
    /// F(a₀,b₀). Summed over six faces it is exactly 4π. Computed in f64: for large faces it is a
    /// difference of nearly equal numbers.
    pub fn texel_solid_angle(size: u32, x: u32, y: u32) -> f32 {
        let f = |a: f64, b: f64| (a * b).atan2((a * a + b * b + 1.0).sqrt());
        let edge = |i: u32| 2.0 * i as f64 / size as f64 - 1.0;
        let (a0, a1, b0, b1) = (edge(x), edge(x + 1), edge(y), edge(y + 1));
        (f(a1, b1) - f(a0, b1) - f(a1, b0) + f(a0, b0)) as f32
    }

    /// Bilinear radiance in direction `dir` within the face it hits, clamped at the face's
    /// edges (no filtering across faces: the seams are at most half a texel off, which is
    /// immaterial for lighting integrals).
    pub fn sample(&self, dir: Vec3) -> Vec3 {
        let (face, st) = CubeFace::from_direction(dir);
        let n = self.size as f32;
        let fx = ((st.x + 1.0) * 0.5 * n - 0.5).clamp(0.0, n - 1.0);
        let fy = ((st.y + 1.0) * 0.5 * n - 0.5).clamp(0.0, n - 1.0);
        let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(self.size - 1), (y0 + 1).min(self.size - 1));
        let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
        let top = self.texel(face, x0, y0).lerp(self.texel(face, x1, y0), tx);
        let bottom = self.texel(face, x0, y1).lerp(self.texel(face, x1, y1), tx);
        top.lerp(bottom, ty)
    }
}
