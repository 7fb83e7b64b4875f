//! Image files for humans: linear EXR, tonemapped PNG, error heatmaps, ꟻLIP maps.
//!
//! Consumes row-major, top-row-first images (linear nits, display values, or scalar error
//! maps) and writes them with the `image` crate; the file type follows the path's extension
//! (`.exr` / `.png`). Heatmaps use ꟻLIP's magma colour map so every error picture in the
//! project reads the same way (black = no error, yellow-white = the top of the range).

use std::path::Path;

use image::{ImageError, Rgb32FImage, RgbImage};

use super::{to_rgb8, tonemap_display};

fn size_error(what: &str) -> ImageError {
    ImageError::Parameter(image::error::ParameterError::from_kind(
        image::error::ParameterErrorKind::Generic(format!(
            "{what}: data length does not match width × height"
        )),
    ))
}

/// Writes linear RGB (nits, or anything f32) as a 32-bit float EXR. Values are stored as is
/// (no exposure), so the file is the ground truth for external viewers and tools.
pub fn write_exr(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgb: &[[f32; 3]],
) -> Result<(), ImageError> {
    let data: Vec<f32> = rgb.iter().flatten().copied().collect();
    let img = Rgb32FImage::from_raw(width, height, data).ok_or_else(|| size_error("write_exr"))?;
    img.save(path)
}

/// Writes what the GPU would present: `srgb_encode(tonemap_pbr_neutral(radiance × exposure))`.
pub fn write_tonemapped_png(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    radiance: &[[f32; 3]],
    exposure: f32,
) -> Result<(), ImageError> {
    write_rgb8(
        path,
        width,
        height,
        to_rgb8(&tonemap_display(radiance, exposure)),
    )
}

/// Writes a scalar error map through the magma colour map, `0 → black`, `max_value →` the top
/// of the map (values above clamp). Pixels marked in `exclude` are drawn mid-grey, so masked
/// regions are visibly distinct from zero error.
pub fn write_heatmap_png(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    values: &[f32],
    max_value: f32,
    exclude: Option<&[bool]>,
) -> Result<(), ImageError> {
    if values.len() != (width * height) as usize {
        return Err(size_error("write_heatmap_png"));
    }
    let scale = if max_value > 0.0 {
        1.0 / max_value
    } else {
        0.0
    };
    let scaled: Vec<f32> = values
        .iter()
        .map(|&v| {
            if v.is_nan() {
                1.0
            } else {
                (v * scale).clamp(0.0, 1.0)
            }
        })
        .collect();
    let mut rgb = magma(width, height, &scaled);
    if let Some(mask) = exclude {
        for (px, _) in rgb.chunks_exact_mut(3).zip(mask).filter(|(_, m)| **m) {
            px.copy_from_slice(&[128, 128, 128]);
        }
    }
    write_rgb8(path, width, height, rgb)
}

/// Writes a ꟻLIP error map (values in [0, 1]) through magma, as the ꟻLIP tool shows it.
pub fn write_flip_png(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    flip_map: &[f32],
) -> Result<(), ImageError> {
    write_heatmap_png(path, width, height, flip_map, 1.0, None)
}

/// Writes values in [0, 1] (e.g. one light's visibility) as grey levels, linearly.
pub fn write_gray_png(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    values: &[f32],
) -> Result<(), ImageError> {
    let rgb = values
        .iter()
        .flat_map(|&v| [(v.clamp(0.0, 1.0) * 255.0).round() as u8; 3])
        .collect();
    write_rgb8(path, width, height, rgb)
}

fn magma(width: u32, height: u32, values01: &[f32]) -> Vec<u8> {
    nv_flip::FlipImageFloat::with_data(width, height, values01)
        .apply_color_lut(&nv_flip::magma_lut())
        .to_vec()
}

fn write_rgb8(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgb: Vec<u8>,
) -> Result<(), ImageError> {
    RgbImage::from_raw(width, height, rgb)
        .ok_or_else(|| size_error("png"))?
        .save(path)
}
