//! Reading and writing equirectangular radiance maps as OpenEXR (linear RGB, f32).
//!
//! Consumes a file path; produces an [`EnvironmentMap`] or an [`EnvironmentError`] naming the
//! file and the problem. Untrusted input is handled without panics and without trusting the
//! header: the claimed size is checked against [`MAX_MAP_WIDTH`] × [`MAX_MAP_HEIGHT`] and the
//! 2:1 shape before any pixel buffer is allocated, and that allocation is fallible.
//!
//! Radiance `.hdr` (RGBE) is recognised but refused: the workspace builds `image` with only its
//! `png` and `exr` features. Enabling `hdr` there would let [`EnvironmentMap::load`] decode it
//! through `image::codecs::hdr` the same way.

use glam::Vec3;
use image::codecs::openexr::{OpenExrDecoder, OpenExrEncoder};
use image::{ExtendedColorType, ImageDecoder, ImageEncoder};
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom};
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

impl EnvironmentMap {
    /// Loads an equirect OpenEXR map (RGB channels; alpha and other layers ignored). Values are
    /// taken as linear radiance in nits. Non-finite texels are refused; negative ones (ringing
    /// left by some resamplers) are clamped to 0.
    pub fn load(path: &Path) -> Result<Self, EnvironmentError> {
        let fail = |problem: String| EnvironmentError {
            path: path.to_path_buf(),
            problem,
        };
        let mut file = std::fs::File::open(path).map_err(|e| fail(format!("cannot open: {e}")))?;
        let mut magic = [0u8; 10];
        let got = read_prefix(&mut file, &mut magic).map_err(|e| fail(format!("read: {e}")))?;
        sniff(&magic[..got]).map_err(fail)?;
        file.seek(SeekFrom::Start(0))
            .map_err(|e| fail(format!("seek: {e}")))?;

        // The decoder is third-party code fed untrusted bytes: turn a panic in it into an error
        // too (the caller, e.g. `sh-info`, must not crash on a bad file).
        let decoded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            decode_exr(BufReader::new(file))
        }));
        let (width, height, mut texels) = match decoded {
            Ok(result) => result.map_err(fail)?,
            Err(_) => return Err(fail("the OpenEXR decoder panicked on this file".into())),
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

/// Accepts OpenEXR by its signature and names the formats people most often try instead.
fn sniff(prefix: &[u8]) -> Result<(), String> {
    if prefix.starts_with(&EXR_MAGIC) {
        Ok(())
    } else if prefix.starts_with(b"#?RADIANCE") || prefix.starts_with(b"#?RGBE") {
        Err(
            "Radiance .hdr is not supported by this build (the workspace's `image` crate lacks \
             its `hdr` feature); convert the map to OpenEXR"
                .into(),
        )
    } else if prefix.starts_with(b"\x89PNG") {
        Err(
            "PNG holds display-referred 8/16-bit colour; an environment map must be linear HDR \
             (OpenEXR)"
                .into(),
        )
    } else if prefix.is_empty() {
        Err("empty file".into())
    } else {
        Err("not an OpenEXR file (no OpenEXR signature)".into())
    }
}

/// Header first, size checks, then a fallible allocation and the pixel decode.
fn decode_exr(reader: BufReader<std::fs::File>) -> Result<(u32, u32, Vec<Vec3>), String> {
    let decoder = OpenExrDecoder::with_alpha_preference(reader, Some(false))
        .map_err(|e| format!("bad OpenEXR header: {e}"))?;
    let (width, height) = decoder.dimensions();
    check_dimensions(width, height)?;
    let count = width as usize * height as usize;
    let mut texels: Vec<Vec3> = Vec::new();
    texels.try_reserve_exact(count).map_err(|_| {
        format!(
            "cannot allocate {} MiB for {width}×{height} texels",
            (count * 12) >> 20
        )
    })?;
    texels.resize(count, Vec3::ZERO);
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
