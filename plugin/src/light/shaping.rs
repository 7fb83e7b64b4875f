//! Light shaping: IES profiles and projective cookies on point/spot lights — the components,
//! their prepared tables, and the sampling math (the single source, mirrored line by line in
//! `render/shaping/shaping.inc.wgsl`; the CPU reference calls these same functions).
//!
//! Consumes `IesProfile`s and cookie images (PNG, sRGB → linear; EXR, linear); produces
//! `LightProfile` / `Cookie` components whose tables are computed once, and the per-frame
//! atlases ([`IesAtlas`], [`CookieArray`]) and per-light [`LightShape`]s (packed for the GPU by
//! `render::shaping::gpu`).
//!
//! **IES table**: each profile is resampled (with the profile's own bilinear interpolation and
//! symmetry unfolding, `IesProfile::bake_table`) onto a regular grid of [`IES_THETA_SAMPLES`]
//! vertical angles θ ∈ [0°, 180°] (columns, θ = c/(N−1)·180°) by 1 row (rotationally
//! symmetric: the 1D table) or [`IES_PHI_SAMPLES`] rows (φ = r/M·360°, wrapping). Values are
//! divided by the profile's peak, so a table is a shape in [0, 1]. Sampling is bilinear
//! (clamped in θ, wrapped in φ), done by hand with texel loads on the GPU so both sides
//! compute the same numbers (R32Float is not filterable on every adapter anyway).
//!
//! **Cookies**: every cookie is resized to [`COOKIE_SIZE`]² per face, stored as RGBA f16
//! (values rounded to f16 on the CPU too), with a full box-filtered mip chain. A 2D cookie is
//! one layer projected through the spot's projector (`clip_from_world`: perspective of field
//! of view 2·outer angle, aspect 1, looking down the light's −Z; uv = ndc·(½, −½) + ½,
//! outside the frustum: black); a cube cookie is six layers (+X −X +Y −Y +Z −Z, the
//! `environment::cube` convention) indexed by the light-local direction. Filtering is
//! trilinear, by hand: bilinear within a level (clamp to edge), linear between the two levels
//! around the LOD `log2(pixel footprint / cookie texel footprint)` — both footprints are
//! world sizes at the shaded point, computed from distances (no screen derivatives, so the
//! same formula works in compute shaders and in the reference; surface slant is ignored).
//!
//! **Tiled cookies** (directional lights, cloud shadows): one layer repeated over the plane
//! perpendicular to the light, in light space: uv = (x_light − scroll·t, y_light − scroll·t)
//! / scale_m with wrapped (repeat) bilinear filtering, the same trilinear LOD with a texel
//! footprint of scale_m / [`COOKIE_SIZE`] (constant: parallel light). t is
//! [`CookieClock::elapsed_s`]; the offset is reduced modulo the tile on the CPU (f64) so
//! the GPU's f32 uv stays small however long the game runs.

use std::path::Path;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{Mat4, Quat, Vec2, Vec3, Vec4};

use crate::environment::cube::CubeFace;
use crate::photometry::IesProfile;
use crate::transform::GlobalTransform;

pub use super::shaping_tiled::*;

/// θ samples per IES row (columns of the atlas).
pub const IES_THETA_SAMPLES: u32 = 256;
/// φ rows of a profile that is not rotationally symmetric.
pub const IES_PHI_SAMPLES: u32 = 64;
/// Edge of every cookie layer, texels (mip 0).
pub const COOKIE_SIZE: u32 = 128;
/// Mip levels of a cookie layer (128 → 1).
pub const COOKIE_LEVELS: u32 = COOKIE_SIZE.ilog2() + 1;

pub use crate::shared::Shared;

/// How a [`LightProfile`] sets the light's intensity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ProfileIntensity {
    /// The file's absolute candela (after its multipliers): the light's own `intensity` is
    /// ignored, its `color` still tints.
    #[default]
    FromFile,
    /// The profile's shape scaled so its peak is the light's own intensity (in candela; a
    /// `Lumens` intensity is converted with the project's lm/4π convention first).
    PeakIsLightIntensity,
}

/// A prepared IES table (see the module docs): `rows × IES_THETA_SAMPLES`, peak 1.
#[derive(Clone, Debug, PartialEq)]
pub struct IesTable {
    pub rows: u32,
    /// Row-major `[row * IES_THETA_SAMPLES + column]`.
    pub values: Vec<f32>,
    /// The profile's peak, cd (the factor the table was divided by).
    pub peak_cd: f32,
}

impl IesTable {
    pub fn from_profile(profile: &IesProfile) -> IesTable {
        let rows = if profile.symmetry() == crate::photometry::HorizontalSymmetry::Rotational {
            1
        } else {
            IES_PHI_SAMPLES
        };
        let n = IES_THETA_SAMPLES as usize;
        // bake_table is θ-major (row = θ, column = φ); the atlas is φ-major.
        let baked = profile.bake_table(rows as usize, n);
        let peak = profile.max_candela() as f32;
        let inv = if peak > 0.0 { 1.0 / peak } else { 0.0 };
        let mut values = vec![0.0; rows as usize * n];
        for t in 0..n {
            for r in 0..rows as usize {
                values[r * n + t] = baked[t * rows as usize + r] * inv;
            }
        }
        IesTable {
            rows,
            values,
            peak_cd: peak,
        }
    }
}

/// A measured intensity distribution on a point or spot light (the light shines along its
/// local −Z = the IES nadir; φ = 0 is its local +X). On a spot light the cone still applies.
#[derive(Component, Clone, Debug)]
pub struct LightProfile {
    pub profile: Arc<IesProfile>,
    pub intensity: ProfileIntensity,
    pub table: Shared<IesTable>,
}

impl LightProfile {
    pub fn new(profile: IesProfile, intensity: ProfileIntensity) -> LightProfile {
        let table = Shared(Arc::new(IesTable::from_profile(&profile)));
        LightProfile {
            profile: Arc::new(profile),
            intensity,
            table,
        }
    }

    /// Loads and parses an IES file (absolute photometry; see `ProfileIntensity`).
    pub fn load(path: &Path, intensity: ProfileIntensity) -> Result<LightProfile, ShapingError> {
        let file = crate::photometry::IesFile::load(path).map_err(|e| ShapingError {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        let profile =
            IesProfile::new(&file, crate::photometry::IesNormalization::None).map_err(|e| {
                ShapingError {
                    path: path.display().to_string(),
                    reason: e.to_string(),
                }
            })?;
        Ok(LightProfile::new(profile, intensity))
    }
}

impl PartialEq for LightProfile {
    fn eq(&self, other: &Self) -> bool {
        self.table == other.table && self.intensity == other.intensity
    }
}

/// A cookie that failed to load: the file and the problem.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{path}: {reason}")]
pub struct ShapingError {
    pub path: String,
    pub reason: String,
}

/// Whether a cookie is one projected image or a cube.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CookieKind {
    /// For spot lights: projected through the spot's frustum.
    Projected,
    /// For point lights: six faces indexed by the direction from the light.
    Cube,
    /// For directional lights: one layer tiled over light space, scrolling
    /// ([`Cookie::tiling`]).
    Tiled,
}

/// Cookie texels: `layers` (1 or 6) × [`COOKIE_LEVELS`] mips of linear RGBA, f16-rounded.
#[derive(Clone, Debug, PartialEq)]
pub struct CookieImage {
    pub kind: CookieKind,
    /// `levels[layer][mip]`, each `(COOKIE_SIZE >> mip)²` row-major texels, top row first.
    pub levels: Vec<Vec<Vec<Vec4>>>,
}

fn f16_round(v: Vec4) -> Vec4 {
    Vec4::from_array(v.to_array().map(|x| half::f16::from_f32(x).to_f32()))
}

impl CookieImage {
    /// From `layers` images of any size (linear RGBA, row-major): resized bilinearly to
    /// `COOKIE_SIZE`², mip-mapped by 2×2 box filtering.
    pub fn from_layers(
        kind: CookieKind,
        layers: &[(u32, u32, Vec<Vec4>)],
    ) -> Result<CookieImage, String> {
        let expected = match kind {
            CookieKind::Projected | CookieKind::Tiled => 1,
            CookieKind::Cube => 6,
        };
        if layers.len() != expected {
            return Err(format!(
                "{expected} layer(s) expected, got {}",
                layers.len()
            ));
        }
        let mut levels = Vec::new();
        for (w, h, texels) in layers {
            let (w, h) = (*w, *h);
            if w == 0 || h == 0 || texels.len() != (w * h) as usize {
                return Err(format!(
                    "bad image size {w}×{h} for {} texels",
                    texels.len()
                ));
            }
            let n = COOKIE_SIZE;
            let mut level: Vec<Vec4> = (0..n * n)
                .map(|i| {
                    let (x, y) = (i % n, i / n);
                    // Texel-centre mapping, clamp to edge.
                    let fx =
                        ((x as f32 + 0.5) * w as f32 / n as f32 - 0.5).clamp(0.0, (w - 1) as f32);
                    let fy =
                        ((y as f32 + 0.5) * h as f32 / n as f32 - 0.5).clamp(0.0, (h - 1) as f32);
                    let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
                    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
                    let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
                    let at = |x: u32, y: u32| texels[(y * w + x) as usize];
                    let top = at(x0, y0).lerp(at(x1, y0), tx);
                    let bottom = at(x0, y1).lerp(at(x1, y1), tx);
                    f16_round(top.lerp(bottom, ty).max(Vec4::ZERO))
                })
                .collect();
            let mut mips = Vec::new();
            let mut size = n;
            loop {
                let next_size = size / 2;
                let next: Vec<Vec4> = (0..next_size * next_size)
                    .map(|i| {
                        let (x, y) = (2 * (i % next_size), 2 * (i / next_size));
                        let at = |x: u32, y: u32| level[(y * size + x) as usize];
                        f16_round(
                            (at(x, y) + at(x + 1, y) + at(x, y + 1) + at(x + 1, y + 1)) * 0.25,
                        )
                    })
                    .collect();
                mips.push(std::mem::replace(&mut level, next));
                if next_size == 0 {
                    break;
                }
                size = next_size;
            }
            levels.push(mips);
        }
        Ok(CookieImage { kind, levels })
    }

    /// Reads a PNG (8/16-bit, sRGB-decoded to linear), an OpenEXR or Radiance `.hdr` (linear;
    /// `.hdr` with its EXPOSURE/COLORCORR divided out) image or a KTX2 texture (see
    /// `cookie_ktx2`). A PNG/EXR/.hdr cube cookie is a horizontal strip of six square
    /// faces (+X −X +Y −Y +Z −Z); a KTX2 cube cookie is a cube map (6 faces, same order).
    pub fn load(path: &Path, kind: CookieKind) -> Result<CookieImage, ShapingError> {
        let fail = |reason: String| ShapingError {
            path: path.display().to_string(),
            reason,
        };
        let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read: {e}")))?;
        if super::cookie_ktx2::is_ktx2(&bytes) {
            let layers = super::cookie_ktx2::decode(&bytes, kind).map_err(fail)?;
            return CookieImage::from_layers(kind, &layers).map_err(fail);
        }
        let (w, h, texels) = if bytes.starts_with(b"#?RADIANCE") || bytes.starts_with(b"#?RGBE") {
            decode_radiance_cookie(&bytes).map_err(fail)?
        } else {
            decode_image_cookie(&bytes).map_err(fail)?
        };
        let layers = match kind {
            CookieKind::Projected | CookieKind::Tiled => vec![(w, h, texels)],
            CookieKind::Cube => {
                if w != 6 * h {
                    return Err(fail(format!(
                        "a cube cookie is a 6:1 strip of faces, got {w}×{h}"
                    )));
                }
                (0..6)
                    .map(|f| {
                        let face = (0..h * h)
                            .map(|i| texels[((i / h) * w + f * h + i % h) as usize])
                            .collect();
                        (h, h, face)
                    })
                    .collect()
            }
        };
        CookieImage::from_layers(kind, &layers).map_err(fail)
    }

    pub fn layer_count(&self) -> u32 {
        self.levels.len() as u32
    }
}

/// Largest cookie side accepted from a file.
const MAX_COOKIE_SIDE: u32 = 16384;

/// PNG or OpenEXR through `image`, with its limits refusing absurd header sizes before
/// anything is decoded.
fn decode_image_cookie(bytes: &[u8]) -> Result<(u32, u32, Vec<Vec4>), String> {
    let format = image::guess_format(bytes)
        .map_err(|e| format!("not a PNG, EXR, Radiance .hdr or KTX2 image: {e}"))?;
    let linear = match format {
        image::ImageFormat::Png => false,
        image::ImageFormat::OpenExr => true,
        other => {
            return Err(format!(
                "unsupported image format {other:?} (PNG, EXR, Radiance .hdr or KTX2)"
            ));
        }
    };
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(512 << 20);
    limits.max_image_width = Some(MAX_COOKIE_SIDE);
    limits.max_image_height = Some(MAX_COOKIE_SIDE);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| format!("decode failed: {e}"))?;
    let rgba = img.to_rgba32f();
    let (w, h) = rgba.dimensions();
    let decode = |c: f32| {
        if linear {
            c
        } else {
            crate::shading::srgb_decode(c)
        }
    };
    let texels = rgba
        .pixels()
        .map(|p| Vec4::new(decode(p.0[0]), decode(p.0[1]), decode(p.0[2]), p.0[3]))
        .collect();
    Ok((w, h, texels))
}

/// Radiance `.hdr` through the environment maps' decoder (same header handling), opaque.
fn decode_radiance_cookie(bytes: &[u8]) -> Result<(u32, u32, Vec<Vec4>), String> {
    let strict = bytes.starts_with(b"#?RADIANCE");
    let check = |w: u32, h: u32| {
        if w == 0 || h == 0 || w > MAX_COOKIE_SIDE || h > MAX_COOKIE_SIDE {
            Err(format!(
                "{w}×{h} is empty or larger than {MAX_COOKIE_SIDE}×{MAX_COOKIE_SIDE}"
            ))
        } else {
            Ok(())
        }
    };
    let decoded = std::panic::catch_unwind(|| {
        crate::environment::io::decode_radiance(std::io::Cursor::new(bytes), strict, check)
    });
    let (w, h, rgb) = decoded.map_err(|_| "the Radiance .hdr decoder panicked".to_string())??;
    Ok((w, h, rgb.into_iter().map(|c| c.extend(1.0)).collect()))
}

/// A coloured texture scaling a light's intensity: projected on a spot light, a cube on a
/// point light, tiled in light space on a directional light (a kind that does not match the
/// light is ignored, with a warning).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct Cookie {
    pub image: Shared<CookieImage>,
    /// Only for [`CookieKind::Tiled`].
    pub tiling: CookieTiling,
}

impl Cookie {
    pub fn new(image: CookieImage) -> Cookie {
        Cookie {
            image: Shared(Arc::new(image)),
            tiling: CookieTiling::default(),
        }
    }
    pub fn load(path: &Path, kind: CookieKind) -> Result<Cookie, ShapingError> {
        CookieImage::load(path, kind).map(Cookie::new)
    }
    /// The tiling of a [`CookieKind::Tiled`] cookie.
    pub fn with_tiling(mut self, tiling: CookieTiling) -> Cookie {
        self.tiling = tiling;
        self
    }
}

/// The light's rigid frame: light-local from world (scale removed; +X kept as φ = 0).
pub fn light_from_world(t: &GlobalTransform) -> Mat4 {
    let (_, rotation, translation): (Vec3, Quat, Vec3) = t.0.to_scale_rotation_translation();
    Mat4::from_rotation_translation(rotation.normalize(), translation).inverse()
}

/// The spot's projector: world → clip space [−1, 1]² × [0, 1] (wgpu depth), field of view
/// twice the outer angle, near 1 cm (points nearer than that are outside). Depth is never
/// tested, so an unbounded spot (`range_m` = +∞) gets a far plane of 10⁹ m: finite, and the
/// matrix stays well-conditioned.
pub fn projector_clip_from_world(
    light_from_world: Mat4,
    outer_angle_rad: f32,
    range_m: f32,
) -> Mat4 {
    let f = 1.0 / outer_angle_rad.tan();
    let (near, far) = (0.01, range_m.clamp(0.02, 1e9));
    let a = far / (near - far);
    let projection = Mat4::from_cols(
        Vec4::new(f, 0.0, 0.0, 0.0),
        Vec4::new(0.0, f, 0.0, 0.0),
        Vec4::new(0.0, 0.0, a, -1.0),
        Vec4::new(0.0, 0.0, a * near, 0.0),
    );
    projection * light_from_world
}

/// Bilinear IES lookup of a light-local direction (from the light toward the surface) in
/// `atlas` rows `first_row..first_row + rows` (width [`IES_THETA_SAMPLES`]).
pub fn ies_sample(atlas: &[f32], first_row: u32, rows: u32, local_dir: Vec3) -> f32 {
    let d = local_dir.normalize_or(Vec3::NEG_Z);
    let n = IES_THETA_SAMPLES;
    let theta = (-d.z).clamp(-1.0, 1.0).acos();
    let x = theta / std::f32::consts::PI * (n - 1) as f32;
    let x0 = (x.floor() as u32).min(n - 1);
    let x1 = (x0 + 1).min(n - 1);
    let tx = x - x0 as f32;
    let mut phi = d.y.atan2(d.x);
    if phi < 0.0 {
        phi += std::f32::consts::TAU;
    }
    let y = phi / std::f32::consts::TAU * rows as f32;
    let y0 = (y.floor() as u32).min(rows - 1);
    let y1 = (y0 + 1) % rows;
    let ty = y - y.floor();
    let at = |r: u32, c: u32| atlas[((first_row + r) * n + c) as usize];
    let a = at(y0, x0) + (at(y0, x1) - at(y0, x0)) * tx;
    let b = at(y1, x0) + (at(y1, x1) - at(y1, x0)) * tx;
    a + (b - a) * ty
}

/// Projected-cookie uv of world point p, or None outside the projector's frustum.
pub fn cookie_uv_projected(clip_from_world: Mat4, p: Vec3) -> Option<Vec2> {
    let clip = clip_from_world * p.extend(1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    if ndc.x.abs() > 1.0 || ndc.y.abs() > 1.0 {
        return None;
    }
    Some(Vec2::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5))
}

/// Cube-cookie (face, uv) of a light-local direction.
pub fn cookie_uv_cube(local_dir: Vec3) -> (u32, Vec2) {
    let (face, st) = CubeFace::from_direction(local_dir);
    (face as u32, st * 0.5 + Vec2::splat(0.5))
}

/// Mip LOD: log2 of the ratio of the pixel's world footprint (`pixel_m`) to a cookie texel's
/// world footprint at the point (`texel_m`), clamped to the chain.
pub fn cookie_lod(pixel_m: f32, texel_m: f32) -> f32 {
    (pixel_m / texel_m.max(1e-12))
        .max(1.0)
        .log2()
        .min((COOKIE_LEVELS - 1) as f32)
}

/// World size of one screen pixel at distance `distance_m` from the camera:
/// 2·distance / (viewport height · P₁₁), with P₁₁ = |row 1 of clip_from_world's 3×3| (the
/// view rotation is orthonormal).
pub fn pixel_footprint_m(clip_from_world: Mat4, viewport_height: f32, distance_m: f32) -> f32 {
    let r = clip_from_world.row(1).truncate().length();
    2.0 * distance_m / (viewport_height.max(1.0) * r.max(1e-12))
}

/// Trilinear cookie lookup (see the module docs) in one layer of `levels[layer][mip]`.
pub fn cookie_sample(levels: &[Vec<Vec4>], uv: Vec2, lod: f32) -> Vec3 {
    let l0 = lod.floor().max(0.0) as u32;
    let l1 = (l0 + 1).min(COOKIE_LEVELS - 1);
    let t = lod - l0 as f32;
    let a = cookie_bilinear(&levels[l0 as usize], COOKIE_SIZE >> l0, uv);
    let b = cookie_bilinear(&levels[l1 as usize], COOKIE_SIZE >> l1, uv);
    a + (b - a) * t
}

fn cookie_bilinear(texels: &[Vec4], size: u32, uv: Vec2) -> Vec3 {
    let m = (size - 1) as f32;
    let fx = (uv.x * size as f32 - 0.5).clamp(0.0, m);
    let fy = (uv.y * size as f32 - 0.5).clamp(0.0, m);
    let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(size - 1), (y0 + 1).min(size - 1));
    let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
    let at = |x: u32, y: u32| texels[(y * size + x) as usize].truncate();
    let top = at(x0, y0) + (at(x1, y0) - at(x0, y0)) * tx;
    let bottom = at(x0, y1) + (at(x1, y1) - at(x0, y1)) * tx;
    top + (bottom - top) * ty
}

/// The IES profiles of a frame, packed row after row.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct IesAtlas {
    /// `rows × IES_THETA_SAMPLES` values.
    pub values: Vec<f32>,
    pub rows: u32,
}

/// The cookies of a frame: their layers in order (a cube takes six).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CookieArray {
    /// `layers[layer][mip]` texels.
    pub layers: Vec<Vec<Vec<Vec4>>>,
}

/// Everything the shaping code needs for one light: what the GPU record holds, in CPU form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightShape {
    pub light_from_world: Mat4,
    pub clip_from_world: Mat4,
    pub cookie: Option<(CookieKind, u32)>,
    /// World size of a cookie texel at 1 m from the light, metres.
    pub cookie_texel_at_1m: f32,
    /// (first row, rows) in the IES atlas.
    pub ies: Option<(u32, u32)>,
}

impl LightShape {
    /// The RGB factor on the light's intensity at world point p (the GPU's
    /// `light_shaping_factor`). `pixel_m`: the pixel's world footprint at p.
    pub fn factor(&self, atlas: &IesAtlas, cookies: &CookieArray, p: Vec3, pixel_m: f32) -> Vec3 {
        let local = self.light_from_world.transform_point3(p);
        let mut f = Vec3::ONE;
        if let Some((first, rows)) = self.ies {
            f *= ies_sample(&atlas.values, first, rows, local);
        }
        if let Some((kind, layer)) = self.cookie {
            // Tiled: parallel light, the texel footprint does not grow with distance.
            let texel = if kind == CookieKind::Tiled {
                self.cookie_texel_at_1m
            } else {
                self.cookie_texel_at_1m * local.length()
            };
            let lod = cookie_lod(pixel_m, texel);
            f *= match kind {
                CookieKind::Projected => match cookie_uv_projected(self.clip_from_world, p) {
                    Some(uv) => cookie_sample(&cookies.layers[layer as usize], uv, lod),
                    None => Vec3::ZERO,
                },
                CookieKind::Cube => {
                    let (face, uv) = cookie_uv_cube(local);
                    cookie_sample(&cookies.layers[(layer + face) as usize], uv, lod)
                }
                CookieKind::Tiled => cookie_sample_wrapped(
                    &cookies.layers[layer as usize],
                    cookie_uv_tiled(self.clip_from_world, p),
                    lod,
                ),
            };
        }
        f
    }
}
