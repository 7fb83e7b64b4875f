//! Reading equirectangular radiance maps from OpenEXR (linear RGB, f32) or Radiance `.hdr`
//! (RGBE, flat or run-length-encoded scanlines), and writing OpenEXR.
//!
//! Consumes a file path; produces an [`EnvironmentMap`] or an [`EnvironmentError`] naming the
//! file and the problem. The format is chosen by the file's signature, not its extension.
//! Untrusted input is handled without panics and without trusting the header: the claimed
//! size is checked against [`MAX_MAP_WIDTH`] × [`MAX_MAP_HEIGHT`] and the 2:1 shape before any
//! pixel buffer is allocated, and that allocation is fallible.
//!
//! Radiance `.hdr` values are read as the format defines them: the stored RGBE value divided
//! by the header's `EXPOSURE` (the product of all such lines) and per channel by `COLORCORR`
//! gives the original value. That value is taken as nits, the same convention as OpenEXR maps
//! (a map converted between the two formats lights a scene identically); Radiance's 179 lm/W
//! white efficacy is not applied, since published HDRIs are relative and are scaled by
//! `EnvironmentLight`'s intensity anyway. Only the standard `-Y h +X w` orientation and the
//! RGB primaries (`32-bit_rle_rgbe`) are accepted; XYZE files are refused by name.

use glam::Vec3;
use image::codecs::hdr::HdrDecoder;
use image::codecs::openexr::{OpenExrDecoder, OpenExrEncoder};
use image::{ExtendedColorType, ImageDecoder, ImageEncoder, ImageError};
use std::io::{BufRead, BufReader, BufWriter, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use super::EnvironmentMap;

/// Largest width accepted from a file (16k: the biggest HDRIs in common use).
pub const MAX_MAP_WIDTH: u32 = 16384;
/// Largest height accepted from a file.
pub const MAX_MAP_HEIGHT: u32 = 8192;

/// A map file that could not be read or written.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct EnvironmentError {
    pub path: PathBuf,
    pub problem: String,
}

const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// A map file's format, from its signature.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MapFormat {
    OpenExr,
    /// Radiance RGBE; `strict` when the file opens with the standard `#?RADIANCE` line (the
    /// older `#?RGBE` programme line is read by the decoder's lenient mode).
    Radiance {
        strict: bool,
    },
}

impl EnvironmentMap {
    /// Loads an equirect OpenEXR (RGB channels; alpha and other layers ignored) or Radiance
    /// `.hdr` map (see the module docs for its units). Values are taken as linear radiance in
    /// nits. Non-finite texels are refused; negative ones (ringing left by some resamplers) are
    /// clamped to 0.
    pub fn load(path: &Path) -> Result<Self, EnvironmentError> {
        let fail = |problem: String| EnvironmentError {
            path: path.to_path_buf(),
            problem,
        };
        let mut file = std::fs::File::open(path).map_err(|e| fail(format!("cannot open: {e}")))?;
        let mut magic = [0u8; 10];
        let got = read_prefix(&mut file, &mut magic).map_err(|e| fail(format!("read: {e}")))?;
        let format = sniff(&magic[..got]).map_err(fail)?;
        file.seek(SeekFrom::Start(0))
            .map_err(|e| fail(format!("seek: {e}")))?;

        // The decoder is third-party code fed untrusted bytes: turn a panic in it into an error
        // too (the caller, e.g. `sh-info`, must not crash on a bad file).
        let decoded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| match format {
            MapFormat::OpenExr => decode_exr(BufReader::new(file)),
            MapFormat::Radiance { strict } => {
                decode_radiance(BufReader::new(file), strict, check_dimensions)
            }
        }));
        let (width, height, mut texels) = match decoded {
            Ok(result) => result.map_err(fail)?,
            Err(_) => return Err(fail("the image decoder panicked on this file".into())),
        };
        for (i, t) in texels.iter_mut().enumerate() {
            if !t.is_finite() {
                let (x, y) = (i as u32 % width, i as u32 / width);
                return Err(fail(format!("texel ({x}, {y}) is not finite ({t})")));
            }
            *t = t.max(Vec3::ZERO);
        }
        EnvironmentMap::new(width, height, texels).map_err(fail)
    }

    /// Writes the map as an uncompressed RGB f32 OpenEXR file (12 bytes per texel).
    pub fn save_exr(&self, path: &Path) -> Result<(), EnvironmentError> {
        let fail = |problem: String| EnvironmentError {
            path: path.to_path_buf(),
            problem,
        };
        let file = std::fs::File::create(path).map_err(|e| fail(format!("cannot create: {e}")))?;
        OpenExrEncoder::new(BufWriter::new(file))
            .write_image(
                bytemuck::cast_slice(&self.texels),
                self.width,
                self.height,
                ExtendedColorType::Rgb32F,
            )
            .map_err(|e| fail(format!("cannot write OpenEXR: {e}")))
    }
}

/// Reads up to `buf.len()` bytes (fewer only at end of file).
fn read_prefix(file: &mut std::fs::File, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match file.read(&mut buf[got..])? {
            0 => break,
            n => got += n,
        }
    }
    Ok(got)
}

/// Recognises OpenEXR and Radiance by their signatures and names the formats people most
/// often try instead.
fn sniff(prefix: &[u8]) -> Result<MapFormat, String> {
    if prefix.starts_with(&EXR_MAGIC) {
        Ok(MapFormat::OpenExr)
    } else if prefix.starts_with(b"#?RADIANCE") {
        Ok(MapFormat::Radiance { strict: true })
    } else if prefix.starts_with(b"#?RGBE") {
        Ok(MapFormat::Radiance { strict: false })
    } else if prefix.starts_with(b"\x89PNG") {
        Err(
            "PNG holds display-referred 8/16-bit colour; an environment map must be linear HDR \
             (OpenEXR or Radiance .hdr)"
                .into(),
        )
    } else if prefix.is_empty() {
        Err("empty file".into())
    } else {
        Err("not an OpenEXR or Radiance .hdr file (no signature of either)".into())
    }
}

/// Decodes a Radiance RGBE image: header, `check` on the claimed size, a fallible allocation,
/// the scanlines (flat or RLE), then the header's `EXPOSURE` and `COLORCORR` divided out.
/// Shared with cookie loading (`light::shaping`), which passes its own size check.
pub(crate) fn decode_radiance<R: BufRead>(
    reader: R,
    strict: bool,
    check: impl Fn(u32, u32) -> Result<(), String>,
) -> Result<(u32, u32, Vec<Vec3>), String> {
    let decoder = HdrDecoder::with_strictness(reader, strict)
        .map_err(|e| format!("bad Radiance .hdr header: {e}"))?;
    let meta = decoder.metadata();
    let (width, height) = decoder.dimensions();
    check(width, height)?;
    let scale = radiance_scale(meta.exposure, meta.color_correction)?;
    let mut texels = alloc_texels(width, height)?;
    decoder
        .read_image(bytemuck::cast_slice_mut(&mut texels))
        .map_err(|e| match e {
            ImageError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
                format!(
                    "truncated Radiance .hdr: the pixel data ends before {width}×{height} texels"
                )
            }
            e => format!("bad Radiance .hdr data: {e}"),
        })?;
    if scale != Vec3::ONE {
        for t in &mut texels {
            *t *= scale;
        }
    }
    Ok((width, height, texels))
}

/// Per-channel factor turning stored Radiance values into original ones:
/// `1 / (EXPOSURE · COLORCORR)`. Non-positive or non-finite header values are refused.
fn radiance_scale(
    exposure: Option<f32>,
    color_correction: Option<(f32, f32, f32)>,
) -> Result<Vec3, String> {
    let exposure = exposure.unwrap_or(1.0);
    let (r, g, b) = color_correction.unwrap_or((1.0, 1.0, 1.0));
    let divisor = Vec3::new(r, g, b) * exposure;
    if !(divisor.is_finite() && divisor.min_element() > 0.0) {
        return Err(format!(
            "EXPOSURE {exposure} × COLORCORR ({r} {g} {b}) must be finite and > 0"
        ));
    }
    let scale = divisor.recip();
    if !scale.is_finite() {
        return Err(format!(
            "EXPOSURE {exposure} × COLORCORR ({r} {g} {b}) is too small"
        ));
    }
    Ok(scale)
}

/// A zeroed texel buffer, allocated fallibly (the size came from an untrusted header).
fn alloc_texels(width: u32, height: u32) -> Result<Vec<Vec3>, String> {
    let count = width as usize * height as usize;
    let mut texels: Vec<Vec3> = Vec::new();
    texels.try_reserve_exact(count).map_err(|_| {
        format!(
            "cannot allocate {} MiB for {width}×{height} texels",
            (count * 12) >> 20
        )
    })?;
    texels.resize(count, Vec3::ZERO);
    Ok(texels)
}

/// Header first, size checks, then a fallible allocation and the pixel decode.
fn decode_exr(reader: BufReader<std::fs::File>) -> Result<(u32, u32, Vec<Vec3>), String> {
    let decoder = OpenExrDecoder::with_alpha_preference(reader, Some(false))
        .map_err(|e| format!("bad OpenEXR header: {e}"))?;
    let (width, height) = decoder.dimensions();
    check_dimensions(width, height)?;
    let mut texels = alloc_texels(width, height)?;
    // glam's Vec3 is three packed f32s (12 bytes, no padding): exactly the Rgb32F layout.
    decoder
        .read_image(bytemuck::cast_slice_mut(&mut texels))
        .map_err(|e| format!("bad OpenEXR data: {e}"))?;
    Ok((width, height, texels))
}

/// Refuses sizes beyond the cap and shapes that cannot be an equirect panorama (a 6:1 cube
/// strip, a photo), allowing 1 % slack for odd-sized exports such as 2049×1024.
pub(crate) fn check_dimensions(width: u32, height: u32) -> Result<(), String> {
    if width == 0 || height == 0 {
        return Err(format!("empty image ({width}×{height})"));
    }
    if width > MAX_MAP_WIDTH || height > MAX_MAP_HEIGHT {
        return Err(format!(
            "{width}×{height} is larger than the {MAX_MAP_WIDTH}×{MAX_MAP_HEIGHT} limit"
        ));
    }
    let slack = (width / 100).max(2) as i64;
    if (width as i64 - 2 * height as i64).abs() > slack {
        return Err(format!(
            "{width}×{height} is not an equirectangular (2:1) panorama"
        ));
    }
    Ok(())
}

#[cfg(test)]
#[path = "io_hdr_tests.rs"]
mod hdr_tests;
