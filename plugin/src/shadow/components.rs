//! Shadow components a game puts on entities, and their validation.
//!
//! Consumes nothing; produces the per-light [`ShadowSettings`] and the per-entity
//! [`NotShadowCaster`] / [`NotShadowReceiver`] markers that `prepare_shadow_views` reads.
//! Every drawable casts and receives shadows unless marked; a light casts shadows only when it
//! carries `ShadowSettings` with `enabled: true`.

use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// Largest EVSM exponent for f32 moments. EVSM stores `exp(c·d)` and `exp(c·d)²` with the warped
/// depth `d ∈ [-1, 1]`; the square must stay below f32::MAX ≈ e^88.7, so `2c ≤ 88.7`, `c ≤ 44.3`.
/// 42 leaves headroom for the blur's weighted sums.
pub const EVSM_MAX_EXPONENT_F32: f32 = 42.0;
/// Largest EVSM exponent for f16 moments: f16::MAX = 65504 ≈ e^11.09, so `2c ≤ 11.09`.
pub const EVSM_MAX_EXPONENT_F16: f32 = 5.54;

/// Precision of a moment atlas texel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum MomentFormat {
    /// 16-bit float channels: half the bandwidth, but VSM's `d²` loses precision and EVSM must
    /// clamp its exponents to [`EVSM_MAX_EXPONENT_F16`].
    F16,
    /// 32-bit float channels (the default for every moment technique: the issue asks for f32
    /// where precision needs it, and all of VSM, EVSM and MSM need it at our depth ranges).
    #[default]
    F32,
}

impl MomentFormat {
    /// The largest EVSM exponent whose squared warp fits this format.
    pub fn max_evsm_exponent(self) -> f32 {
        match self {
            MomentFormat::F16 => EVSM_MAX_EXPONENT_F16,
            MomentFormat::F32 => EVSM_MAX_EXPONENT_F32,
        }
    }
}

/// How a shadow map is filtered into the visibility `V_L(x) ∈ [0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ShadowTechnique {
    /// One depth comparison: aliased, binary edges. Depth atlas only.
    Hard,
    /// Percentage-closer filtering over a `kernel × kernel` texel footprint (odd, 1..=15), built
    /// from hardware 2×2 comparison taps. Depth atlas only.
    Pcf { kernel: u32 },
    /// Variance shadow maps: moments (d, d²) in the moment atlas (2 channels, f32), blurred by a
    /// separable Gaussian of `blur_radius` texels (0..=16), visibility from Chebyshev's bound;
    /// `bleed_reduction ∈ [0, 1)` remaps the bound to cut light bleeding.
    Vsm {
        blur_radius: u32,
        bleed_reduction: f32,
    },
    /// Exponential shadow maps: `exp(exponent·d)` (1 channel, f32), exponent in (0, 88]
    /// (exp(88) is near f32::MAX).
    Esm { exponent: f32 },
    /// Exponential VSM: positive and negative warps `[c⁺, c⁻]` with their squares (4 channels).
    /// Exponents must be > 0; values above the moment format's limit
    /// ([`EVSM_MAX_EXPONENT_F32`] / [`EVSM_MAX_EXPONENT_F16`]) are clamped, not refused.
    Evsm {
        exponents: [f32; 2],
        format: MomentFormat,
    },
    /// Moment shadow maps (Peters & Klein 2015): 4 moments (f32), `moment_bias ∈ [0, 0.01]`
    /// blends toward a safe distribution (3e-5 is the paper's value for 32-bit moments).
    Msm { moment_bias: f32 },
    /// Percentage-closer soft shadows: a blocker search of `blocker_samples` taps, a penumbra
    /// width from `light_size`, then PCF with `filter_samples` taps. `light_size` is the emitter
    /// radius in metres for spot and point lights, the angular diameter in radians for
    /// directional lights; 0 means "use the light's own `radius_m` / `angular_diameter_rad`".
    /// `max_penumbra_texels` caps the filter footprint (and the seam padding of the tile).
    Pcss {
        light_size: f32,
        blocker_samples: u32,
        filter_samples: u32,
        max_penumbra_texels: u32,
    },
    /// Visibility from a per-light **screen-space mask** (`render::shadow::mask`): an R8 layer
    /// at the render target's size, written each frame before lighting by the renderer's
    /// registered mask writers (`Renderer::add_shadow_mask_writer`), read at the shaded
    /// pixel. No shadow-map tiles. A layer no writer touches reads 1 (lit). Transparent
    /// surfaces read 1 too (the mask describes the opaque surface behind them).
    ScreenMask,
    /// **Planar projected shadows** (seed §3; Blinn 1988) onto the `PlanarShadowReceiver`s:
    /// exact hard shadows on flat receivers, nothing on other surfaces (they read lit).
    /// Through the screen-space mask (so every render mode): the renderer's planar writer
    /// (`render::shadow::planar`) projects the casters onto each receiver's plane and writes
    /// V = 0 where they land on its pixels. No shadow-map tiles.
    Planar {
        #[serde(default)]
        mode: PlanarMode,
    },
    /// Stencil shadow volumes (Crow 1977; z-fail: Everitt & Kilgard 2002): exact hard
    /// shadows from the casters' silhouettes, extruded on the GPU each frame and counted in
    /// the stencil, written into the light's screen-space mask layer
    /// (`render::shadow::volume`, docs/shadow-volumes.md). No shadow-map tiles.
    Volume,
    /// **Ray-traced shadows** (`render::shadow::raytrace`, docs/raytraced-shadows.md): GPU
    /// shadow rays from each pixel's surface through a BVH of the casters, into the mask.
    /// `rays == 1`: one ray to the light's centre (hard); up to [`MAX_RAYTRACED_RAYS`]: rays
    /// over the light's `radius_m` / `angular_diameter_rad` (soft), `denoise`d on request.
    Raytraced {
        rays: u32,
        #[serde(default)]
        denoise: bool,
    },
}

/// The most rays per pixel and light of `ShadowTechnique::Raytraced`.
pub const MAX_RAYTRACED_RAYS: u32 = 64;

/// Which of the seed's two planar-shadow recipes (`ShadowTechnique::Planar`).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub enum PlanarMode {
    /// The seed's correct one: the receivers' pixels marked in a stencil (depth pre-pass,
    /// receivers drawn depth-`Equal`), the projected casters written only there and each
    /// pixel once; the light's contribution removed exactly (V = 0).
    #[default]
    Correct,
    /// The seed's hack: the casters projected once into a stencil with no receiver test and
    /// no depth, then one alpha-blended full-screen pass darkens the marked pixels to
    /// V = 1 − `opacity` (0 < opacity ≤ 1): shadows spill off the receiver and over whatever
    /// is in front of it.
    Cheap { opacity: f32 },
}

impl Default for ShadowTechnique {
    fn default() -> Self {
        ShadowTechnique::Pcf { kernel: 3 }
    }
}

impl ShadowTechnique {
    /// Short name used by benchmarks and logs (`hard`, `pcf`, `vsm`, `esm`, `evsm`, `msm`, `pcss`,
    /// `mask`, `planar`, `planar-cheap`, `volume`, `raytraced`).
    pub fn name(&self) -> &'static str {
        match self {
            ShadowTechnique::Hard => "hard",
            ShadowTechnique::Pcf { .. } => "pcf",
            ShadowTechnique::Vsm { .. } => "vsm",
            ShadowTechnique::Esm { .. } => "esm",
            ShadowTechnique::Evsm { .. } => "evsm",
            ShadowTechnique::Msm { .. } => "msm",
            ShadowTechnique::Pcss { .. } => "pcss",
            ShadowTechnique::ScreenMask => "mask",
            ShadowTechnique::Planar {
                mode: PlanarMode::Correct,
            } => "planar",
            ShadowTechnique::Planar {
                mode: PlanarMode::Cheap { .. },
            } => "planar-cheap",
            ShadowTechnique::Volume => "volume",
            ShadowTechnique::Raytraced { .. } => "raytraced",
        }
    }

    /// Can forward multi-pass and deferred shadow this light natively, by the stencil test of
    /// its own light draws (`Volume`, planar `Correct`; `render::shadow::native`)?
    pub fn native_stencil(&self) -> bool {
        matches!(
            self,
            ShadowTechnique::Volume
                | ShadowTechnique::Planar {
                    mode: PlanarMode::Correct
                }
        )
    }

    /// Does this light take its visibility from a screen-space mask instead of shadow maps
    /// (no atlas tiles; a mask layer instead)?
    pub fn uses_screen_mask(&self) -> bool {
        matches!(
            self,
            ShadowTechnique::ScreenMask
                | ShadowTechnique::Planar { .. }
                | ShadowTechnique::Volume
                | ShadowTechnique::Raytraced { .. }
        )
    }

    /// Does this technique render into the moment atlas (and so need a blur/resolve pass)?
    pub fn uses_moments(&self) -> bool {
        matches!(
            self,
            ShadowTechnique::Vsm { .. }
                | ShadowTechnique::Esm { .. }
                | ShadowTechnique::Evsm { .. }
                | ShadowTechnique::Msm { .. }
        )
    }

    /// How far (texels) the filter reaches beyond the texel under the sample. Tiles are padded
    /// by this much (spot fov margin, cube-face widening) so filtering at a tile's edge reads
    /// texels that belong to the same view.
    pub fn filter_radius_texels(&self) -> u32 {
        match *self {
            ShadowTechnique::Hard => 1,
            ShadowTechnique::Pcf { kernel } => kernel / 2 + 1,
            ShadowTechnique::Vsm { blur_radius, .. } => blur_radius + 1,
            ShadowTechnique::Esm { .. } | ShadowTechnique::Msm { .. } => 2,
            ShadowTechnique::Evsm { .. } => 2,
            ShadowTechnique::Pcss {
                max_penumbra_texels,
                ..
            } => max_penumbra_texels + 1,
            ShadowTechnique::ScreenMask
            | ShadowTechnique::Planar { .. }
            | ShadowTechnique::Volume
            | ShadowTechnique::Raytraced { .. } => 0,
        }
    }

    /// The technique as the renderer must apply it: EVSM exponents clamped to their format.
    pub fn clamped(&self) -> Self {
        match *self {
            ShadowTechnique::Evsm { exponents, format } => {
                let max = format.max_evsm_exponent();
                ShadowTechnique::Evsm {
                    exponents: exponents.map(|c| c.min(max)),
                    format,
                }
            }
            other => other,
        }
    }

    pub fn validate(&self) -> Result<(), ShadowError> {
        match *self {
            ShadowTechnique::Hard => Ok(()),
            ShadowTechnique::Pcf { kernel } => {
                if kernel % 2 == 0 || !(1..=15).contains(&kernel) {
                    return Err(err(
                        "pcf.kernel",
                        format!("must be odd in 1..=15, got {kernel}"),
                    ));
                }
                Ok(())
            }
            ShadowTechnique::Vsm {
                blur_radius,
                bleed_reduction,
            } => {
                if blur_radius > 16 {
                    return Err(err(
                        "vsm.blur_radius",
                        format!("must be ≤ 16, got {blur_radius}"),
                    ));
                }
                range("vsm.bleed_reduction", bleed_reduction, 0.0, 1.0, false)
            }
            ShadowTechnique::Esm { exponent } => {
                positive("esm.exponent", exponent)?;
                range("esm.exponent", exponent, 0.0, 88.0, true)
            }
            ShadowTechnique::Evsm { exponents, .. } => {
                positive("evsm.exponents[0]", exponents[0])?;
                positive("evsm.exponents[1]", exponents[1])
            }
            ShadowTechnique::Msm { moment_bias } => {
                range("msm.moment_bias", moment_bias, 0.0, 0.01, true)
            }
            ShadowTechnique::Pcss {
                light_size,
                blocker_samples,
                filter_samples,
                max_penumbra_texels,
            } => {
                if !light_size.is_finite() || light_size < 0.0 {
                    return Err(err(
                        "pcss.light_size",
                        format!("must be finite ≥ 0, got {light_size}"),
                    ));
                }
                if !(1..=64).contains(&blocker_samples) || !(1..=64).contains(&filter_samples) {
                    return Err(err(
                        "pcss.samples",
                        "blocker and filter samples must be in 1..=64",
                    ));
                }
                if !(1..=32).contains(&max_penumbra_texels) {
                    return Err(err("pcss.max_penumbra_texels", "must be in 1..=32"));
                }
                Ok(())
            }
            ShadowTechnique::ScreenMask | ShadowTechnique::Volume => Ok(()),
            ShadowTechnique::Raytraced { rays, .. } => {
                if (1..=MAX_RAYTRACED_RAYS).contains(&rays) {
                    Ok(())
                } else {
                    Err(err(
                        "raytraced.rays",
                        format!("must be in 1..={MAX_RAYTRACED_RAYS}, got {rays}"),
                    ))
                }
            }
            ShadowTechnique::Planar { mode } => match mode {
                PlanarMode::Correct => Ok(()),
                PlanarMode::Cheap { opacity } => {
                    if opacity.is_finite() && opacity > 0.0 && opacity <= 1.0 {
                        Ok(())
                    } else {
                        Err(err(
                            "planar.mode.opacity",
                            format!("must be in (0, 1], got {opacity}"),
                        ))
                    }
                }
            },
        }
    }
}

/// Depth bias: the trade between shadow acne and peter-panning.
///
/// A shadow map stores one depth per texel, so a lit surface compared against its own
/// (quantised, texel-wide) depth finds itself partly "behind" itself: **acne**, a moiré of false
/// shadow, worst where the surface is steep to the light. Pushing the comparison away from the
/// light removes acne, but pushed too far the shadow detaches from its caster's contact point:
/// **peter-panning** (objects seem to float). The three terms remove acne at different costs:
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShadowBias {
    /// Constant offset, in steps of the depth format (wgpu `DepthBiasState::constant`, rounded
    /// to an integer). Fixes quantisation; too large → peter-panning everywhere. ≥ 0.
    pub constant: f32,
    /// Multiplies the primitive's maximum depth slope (wgpu `DepthBiasState::slope_scale`): bias
    /// grows where acne is worst (grazing surfaces) and vanishes on surfaces facing the light. ≥ 0.
    pub slope_scaled: f32,
    /// The receiver's position is moved along its normal by this many shadow-map texels (world
    /// size of a texel at the receiver): fixes acne at grazing angles without moving depth, so
    /// it peter-pans less than depth bias, but it shifts thin casters' shadows. ≥ 0, ≤ 8.
    pub normal_offset_texels: f32,
}

impl Default for ShadowBias {
    fn default() -> Self {
        // Placeholders until the benchmark's acne/peter-panning table picks them.
        Self {
            constant: 2.0,
            slope_scaled: 1.5,
            normal_offset_texels: 1.0,
        }
    }
}

impl ShadowBias {
    /// The bias `technique` is applied with: PCF kernels wider than 3×3 compare the receiver's
    /// depth at taps up to `kernel/2 + 1` texels away, where a sloped receiver's own depth has
    /// moved by that many texels' worth of slope, so the slope-scaled and normal-offset terms
    /// grow with the footprint (× (kernel/2 + 1) / 2: 1 for 3×3, 1.5 for 5×5, 2 for 7×7). The
    /// constant term, a depth-format quantisation fix, does not. Other techniques: unchanged.
    pub fn for_technique(&self, technique: &ShadowTechnique) -> ShadowBias {
        let scale = match technique {
            ShadowTechnique::Pcf { .. } => (technique.filter_radius_texels() as f32 / 2.0).max(1.0),
            _ => 1.0,
        };
        ShadowBias {
            constant: self.constant,
            slope_scaled: self.slope_scaled * scale,
            normal_offset_texels: (self.normal_offset_texels * scale).min(8.0),
        }
    }

    pub fn validate(&self) -> Result<(), ShadowError> {
        range("bias.constant", self.constant, 0.0, 1e6, true)?;
        range("bias.slope_scaled", self.slope_scaled, 0.0, 1e3, true)?;
        range(
            "bias.normal_offset_texels",
            self.normal_offset_texels,
            0.0,
            8.0,
            true,
        )
    }
}

/// Cascades of a directional light's shadow (ignored on spot and point lights).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CascadeSettings {
    /// Number of cascades, 1..=4.
    pub count: u32,
    /// Split scheme blend in [0, 1]: 0 = uniform splits, 1 = logarithmic (Zhang et al. 2006).
    pub lambda: f32,
    /// View depth the last cascade ends at, metres (> the camera's near plane).
    pub max_distance_m: f32,
    /// Fraction in [0, 0.5] of each cascade's depth range, at its far end, over which it is
    /// blended with the next cascade (hides the resolution jump at the split).
    pub blend_band: f32,
    /// Fit the split range to the view depths of the visible shadow receivers (their bounding
    /// boxes) instead of `camera near … max_distance_m` (sample-distribution shadow maps from
    /// bounds rather than a depth-buffer reduction; see `cascades::fit_split_range`).
    pub fit_to_receivers: bool,
}

impl Default for CascadeSettings {
    fn default() -> Self {
        Self {
            count: 4,
            lambda: 0.75,
            max_distance_m: 100.0,
            blend_band: 0.1,
            fit_to_receivers: true,
        }
    }
}

impl CascadeSettings {
    pub fn validate(&self) -> Result<(), ShadowError> {
        if !(1..=4).contains(&self.count) {
            return Err(err(
                "cascades.count",
                format!("must be in 1..=4, got {}", self.count),
            ));
        }
        range("cascades.lambda", self.lambda, 0.0, 1.0, true)?;
        positive("cascades.max_distance_m", self.max_distance_m)?;
        range("cascades.blend_band", self.blend_band, 0.0, 0.5, true)
    }
}

/// Shadows of the light on this entity (directional, spot or point).
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShadowSettings {
    pub enabled: bool,
    pub technique: ShadowTechnique,
    /// Edge, in texels, of each of the light's tiles (a spot's map, a cube face, a cascade) when
    /// the light is important enough; the allocator scales it by importance, rounds to a power
    /// of two and lowers it under atlas pressure. 16..=16384.
    pub resolution: u32,
    pub bias: ShadowBias,
    pub cascades: CascadeSettings,
    /// User weight (> 0, finite) on the light's importance: higher keeps resolution longer
    /// under atlas pressure and is dropped last.
    pub priority: f32,
}

impl Default for ShadowSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            technique: ShadowTechnique::default(),
            resolution: 1024,
            bias: ShadowBias::default(),
            cascades: CascadeSettings::default(),
            priority: 1.0,
        }
    }
}

impl ShadowSettings {
    pub fn validate(&self) -> Result<(), ShadowError> {
        self.technique.validate()?;
        if !(16..=16384).contains(&self.resolution) {
            return Err(err(
                "resolution",
                format!("must be in 16..=16384 texels, got {}", self.resolution),
            ));
        }
        self.bias.validate()?;
        self.cascades.validate()?;
        positive("priority", self.priority)
    }
}

/// This drawable casts no shadow (it is left out of every shadow view's caster list).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NotShadowCaster;

/// This drawable is lit as if unshadowed (`FrameShadows::receives_shadow` is false for it).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NotShadowReceiver;

/// Why shadow settings were refused; the light is then drawn unshadowed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct ShadowError {
    pub field: &'static str,
    pub reason: String,
}

fn err(field: &'static str, reason: impl Into<String>) -> ShadowError {
    ShadowError {
        field,
        reason: reason.into(),
    }
}

fn positive(field: &'static str, v: f32) -> Result<(), ShadowError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(err(field, format!("must be finite and > 0, got {v}")));
    }
    Ok(())
}

/// `v` finite in `[lo, hi]` (or `[lo, hi)` when `hi_inclusive` is false).
fn range(
    field: &'static str,
    v: f32,
    lo: f32,
    hi: f32,
    hi_inclusive: bool,
) -> Result<(), ShadowError> {
    let ok = v.is_finite() && v >= lo && if hi_inclusive { v <= hi } else { v < hi };
    if !ok {
        let close = if hi_inclusive { ']' } else { ')' };
        return Err(err(
            field,
            format!("must be in [{lo}, {hi}{close}, got {v}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
#[path = "components_tests.rs"]
mod tests;
