//! Image error metrics: how far a rendered image is from the reference.
//! Feature `metrics` (nv-flip builds FLIP's C++ source); the runtime never depends on it.
//!
//! Consumes two linear-RGB radiance images in nits (row-major, top row first; usually the
//! `reference::ReferenceImage` and a GPU readback), the camera's exposure, and optionally an
//! exclusion mask; produces a [`CompareReport`] (FLIP, relative HDR error, RMSE, PSNR), per-pixel
//! error maps ([`Comparison`]), visibility errors ([`VisibilityReport`]) and silhouette masks
//! ([`edge_mask`]). [`output`] writes EXR/PNG files for humans.
//!
//! Definitions (each metric is computed over the pixels not excluded by the mask):
//! - **display image**: `srgb_encode(tonemap_pbr_neutral(radiance × exposure))` per channel,
//!   in [0, 1], with exactly `shading`'s functions (what the GPU presents).
//! - **hdr_rel**: per pixel `|Y(test) − Y(ref)| / max(Y(ref), ε)` on Rec. 709 luminance Y of
//!   the *linear* radiance. Luminance rather than per channel so a near-zero channel of a
//!   saturated colour does not blow up; FLIP covers colour shifts. ε (nits) defaults to
//!   0.001/exposure: errors are relative down to ~3/255 of display white, absolute below.
//!   Reported as mean, p99 (nearest rank) and max. NaN/∞ in the test image propagate.
//! - **rmse**: root mean square difference of the display image over all three channels;
//!   **psnr_db** = 20·log10(1 / rmse) with peak 1 (the 8-bit-like display range), capped at
//!   [`PSNR_CAP_DB`] for identical images.
//! - **flip**: NVIDIA ꟻLIP (LDR) of the display images quantised to 8 bits, at
//!   [`nv_flip::DEFAULT_PIXELS_PER_DEGREE`]; mean and p95 (nearest rank, unweighted) of the
//!   per-pixel map. FLIP itself sees the whole image (it filters spatially); the mask only
//!   selects the pixels pooled.

pub mod output;
#[cfg(feature = "reference")]
pub mod visibility;
#[cfg(feature = "reference")]
pub use visibility::{
    LightMismatch, SceneMismatch, visibility_mismatch, visibility_mismatch_against,
};

#[cfg(test)]
mod tests;

use glam::Vec3;

use crate::shading::{srgb_encode, tonemap_pbr_neutral};

/// Rec. 709 / sRGB luminance weights.
pub const LUMINANCE_WEIGHTS: [f32; 3] = [0.2126, 0.7152, 0.0722];
/// PSNR reported for identical images (instead of +∞, so reports stay finite and sortable).
pub const PSNR_CAP_DB: f32 = 100.0;

/// Hit id of a pixel whose primary ray missed (same value as `reference::MISS`).
pub const MISS_ID: u32 = u32::MAX;

/// How to compare.
#[derive(Clone, Copy, Debug)]
pub struct CompareOptions<'a> {
    /// Radiance → tonemapper input scale (`ExtractedView::exposure`, `ReferenceImage::exposure`).
    pub exposure: f32,
    /// ε of the relative HDR error, nits.
    pub hdr_epsilon_nits: f32,
    /// `true` = pixel excluded from every metric (e.g. from [`edge_mask`]).
    pub exclude: Option<&'a [bool]>,
    pub pixels_per_degree: f32,
}

impl CompareOptions<'_> {
    /// ε = 0.001 / exposure, no mask, FLIP's default viewing distance.
    pub fn new(exposure: f32) -> Self {
        Self {
            exposure,
            hdr_epsilon_nits: 1e-3 / exposure.max(f32::MIN_POSITIVE),
            exclude: None,
            pixels_per_degree: nv_flip::DEFAULT_PIXELS_PER_DEGREE,
        }
    }
}

/// The numbers a test or bench prints for one image pair.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompareReport {
    /// Pixels compared (not excluded).
    pub pixels: usize,
    pub flip_mean: f32,
    pub flip_p95: f32,
    pub hdr_rel_mean: f32,
    pub hdr_rel_p99: f32,
    pub hdr_rel_max: f32,
    pub rmse: f32,
    pub psnr_db: f32,
}

impl CompareReport {
    /// `name value` lines, in this order: flip_mean, flip_p95, hdr_rel_mean, hdr_rel_p99,
    /// hdr_rel_max, rmse, psnr_db (four decimals).
    pub fn lines(&self) -> Vec<String> {
        [
            ("flip_mean", self.flip_mean),
            ("flip_p95", self.flip_p95),
            ("hdr_rel_mean", self.hdr_rel_mean),
            ("hdr_rel_p99", self.hdr_rel_p99),
            ("hdr_rel_max", self.hdr_rel_max),
            ("rmse", self.rmse),
            ("psnr_db", self.psnr_db),
        ]
        .iter()
        .map(|(name, v)| format!("{name} {v:.4}"))
        .collect()
    }
}

/// A report plus the per-pixel maps it was pooled from (for heatmaps).
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    pub report: CompareReport,
    /// Per-pixel ꟻLIP error in [0, 1].
    pub flip_map: Vec<f32>,
    /// Per-pixel relative HDR error.
    pub hdr_rel_map: Vec<f32>,
}

/// Compares `test` against `reference` (both `width × height` linear nits).
///
/// # Panics
/// If the slices (or the mask) are not `width × height` long.
pub fn compare(
    width: u32,
    height: u32,
    reference: &[[f32; 3]],
    test: &[[f32; 3]],
    options: &CompareOptions,
) -> CompareReport {
    compare_full(width, height, reference, test, options).report
}

/// [`compare`], keeping the error maps.
pub fn compare_full(
    width: u32,
    height: u32,
    reference: &[[f32; 3]],
    test: &[[f32; 3]],
    options: &CompareOptions,
) -> Comparison {
    let n = (width * height) as usize;
    assert_eq!(reference.len(), n, "reference is not {width}×{height}");
    assert_eq!(test.len(), n, "test is not {width}×{height}");
    if let Some(mask) = options.exclude {
        assert_eq!(mask.len(), n, "mask is not {width}×{height}");
    }
    let keep = |i: usize| options.exclude.is_none_or(|m| !m[i]);

    let hdr_rel_map = hdr_relative_error(reference, test, options.hdr_epsilon_nits);
    let ref_display = tonemap_display(reference, options.exposure);
    let test_display = tonemap_display(test, options.exposure);
    let flip_map = flip_error_map(
        width,
        height,
        &to_rgb8(&ref_display),
        &to_rgb8(&test_display),
        options.pixels_per_degree,
    );

    let kept = |map: &[f32]| -> Vec<f32> { (0..n).filter(|&i| keep(i)).map(|i| map[i]).collect() };
    let mut hdr = kept(&hdr_rel_map);
    let mut flip = kept(&flip_map);
    let e = rmse(&ref_display, &test_display, options.exclude);
    let report = CompareReport {
        pixels: hdr.len(),
        flip_mean: mean(&flip),
        flip_p95: percentile(&mut flip, 0.95),
        hdr_rel_mean: mean(&hdr),
        hdr_rel_p99: percentile(&mut hdr, 0.99),
        hdr_rel_max: hdr.iter().copied().fold(0.0, |a, b| {
            if b.is_nan() || a.is_nan() {
                f32::NAN
            } else {
                a.max(b)
            }
        }),
        rmse: e,
        psnr_db: psnr_db(e, 1.0),
    };
    Comparison {
        report,
        flip_map,
        hdr_rel_map,
    }
}

pub fn luminance(c: [f32; 3]) -> f32 {
    Vec3::from_array(c).dot(Vec3::from_array(LUMINANCE_WEIGHTS))
}

/// Per pixel `|Y(test) − Y(ref)| / max(Y(ref), epsilon)`.
pub fn hdr_relative_error(reference: &[[f32; 3]], test: &[[f32; 3]], epsilon: f32) -> Vec<f32> {
    reference
        .iter()
        .zip(test)
        .map(|(&r, &t)| {
            let yr = luminance(r);
            (luminance(t) - yr).abs() / yr.max(epsilon)
        })
        .collect()
}

/// Linear nits → display values: `srgb_encode(tonemap_pbr_neutral(c × exposure))`, in [0, 1].
pub fn tonemap_display(radiance: &[[f32; 3]], exposure: f32) -> Vec<[f32; 3]> {
    radiance
        .iter()
        .map(|&c| {
            tonemap_pbr_neutral(Vec3::from_array(c) * exposure)
                .to_array()
                .map(srgb_encode)
        })
        .collect()
}

/// Display values in [0, 1] → tightly packed RGB8 (rounded; NaN becomes 0).
pub fn to_rgb8(display: &[[f32; 3]]) -> Vec<u8> {
    display
        .iter()
        .flat_map(|c| c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8))
        .collect()
}

/// Root mean square difference over all channels of the pixels not excluded (0 if none).
pub fn rmse(a: &[[f32; 3]], b: &[[f32; 3]], exclude: Option<&[bool]>) -> f32 {
    let (mut sum, mut count) = (0.0f64, 0usize);
    for (i, (pa, pb)) in a.iter().zip(b).enumerate() {
        if exclude.is_some_and(|m| m[i]) {
            continue;
        }
        for c in 0..3 {
            let d = (pa[c] - pb[c]) as f64;
            sum += d * d;
        }
        count += 3;
    }
    if count == 0 {
        0.0
    } else {
        (sum / count as f64).sqrt() as f32
    }
}

/// `20·log10(peak / rmse)`, capped at [`PSNR_CAP_DB`].
pub fn psnr_db(rmse: f32, peak: f32) -> f32 {
    if rmse.is_nan() {
        return f32::NAN;
    }
    if rmse <= 0.0 {
        return PSNR_CAP_DB;
    }
    (20.0 * (peak / rmse).log10()).min(PSNR_CAP_DB)
}

fn mean(values: &[f32]) -> f32 {
    if values.is_empty() {
        0.0
    } else {
        (values.iter().map(|&v| v as f64).sum::<f64>() / values.len() as f64) as f32
    }
}

/// Nearest-rank percentile (`p` in [0, 1]) of `values` (reordered in place); 0 if empty.
/// NaN sorts above every number, so a NaN pixel shows up in the top percentiles.
pub fn percentile(values: &mut [f32], p: f32) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let rank = ((p.clamp(0.0, 1.0) * values.len() as f32).ceil() as usize).clamp(1, values.len());
    let (_, v, _) = values.select_nth_unstable_by(rank - 1, |a, b| a.total_cmp(b));
    *v
}

/// Per-pixel ꟻLIP error of two tightly packed RGB8 sRGB images (values in [0, 1]).
pub fn flip_error_map(
    width: u32,
    height: u32,
    reference_rgb8: &[u8],
    test_rgb8: &[u8],
    pixels_per_degree: f32,
) -> Vec<f32> {
    let r = nv_flip::FlipImageRgb8::with_data(width, height, reference_rgb8);
    let t = nv_flip::FlipImageRgb8::with_data(width, height, test_rgb8);
    nv_flip::flip(r, t, pixels_per_degree).to_vec()
}

/// Shadow-visibility error of one light.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VisibilityReport {
    pub pixels: usize,
    /// Mean |V_test − V_ref|.
    pub mean_abs: f32,
    /// Fraction of pixels with |ΔV| > 0.5: "shadow on the wrong side of the edge".
    pub frac_over_half: f32,
}

impl VisibilityReport {
    pub fn lines(&self) -> Vec<String> {
        vec![
            format!("vis_mean_abs {:.4}", self.mean_abs),
            format!("vis_frac_over_half {:.4}", self.frac_over_half),
        ]
    }
}

/// Compares per-pixel visibility maps (same layout as `ReferenceImage::visibility[l]`).
pub fn visibility_error(
    reference: &[f32],
    test: &[f32],
    exclude: Option<&[bool]>,
) -> VisibilityReport {
    let (mut sum, mut over, mut count) = (0.0f64, 0usize, 0usize);
    for (i, (&r, &t)) in reference.iter().zip(test).enumerate() {
        if exclude.is_some_and(|m| m[i]) {
            continue;
        }
        let d = (t - r).abs();
        sum += d as f64;
        // A NaN visibility counts as wrong.
        over += usize::from(d > 0.5 || d.is_nan());
        count += 1;
    }
    if count == 0 {
        return VisibilityReport::default();
    }
    VisibilityReport {
        pixels: count,
        mean_abs: (sum / count as f64) as f32,
        frac_over_half: over as f32 / count as f32,
    }
}

/// Exclusion mask for silhouette and crease pixels: `true` where the pixel or any of its 8
/// neighbours (inside the image) is a miss, or any neighbour has a different hit id.
///
/// `hit_id` is `ReferenceImage::hit_id` (the smooth-surface id per pixel, [`MISS_ID`] for
/// misses), so object silhouettes, object-against-object edges and normal creases (split
/// vertices, e.g. a cube's edges) are masked, where the rasterizer's and the tracer's
/// coverage legitimately differ by sub-pixel amounts. Background (miss) pixels are excluded
/// as well: they carry no lighting and would only dilute the means.
pub fn edge_mask(width: u32, height: u32, hit_id: &[u32]) -> Vec<bool> {
    let (w, h) = (width as i64, height as i64);
    assert_eq!(
        hit_id.len(),
        (w * h) as usize,
        "hit ids are not {width}×{height}"
    );
    let mut mask = vec![false; hit_id.len()];
    for y in 0..h {
        for x in 0..w {
            let id = hit_id[(y * w + x) as usize];
            let mut masked = id == MISS_ID;
            for (dx, dy) in (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (dx, dy))) {
                let (nx, ny) = (x + dx, y + dy);
                if (0..w).contains(&nx)
                    && (0..h).contains(&ny)
                    && hit_id[(ny * w + nx) as usize] != id
                {
                    masked = true;
                }
            }
            mask[(y * w + x) as usize] = masked;
        }
    }
    mask
}
