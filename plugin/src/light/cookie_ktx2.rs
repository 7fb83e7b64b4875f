//! KTX2 cookies: consumes the bytes of a `.ktx2` file (parsed by the `ktx2` crate); produces the
//! linear RGBA layers [`CookieImage::from_layers`](super::shaping::CookieImage::from_layers)
//! resamples and mip-maps (one layer for a projected or tiled cookie, six cube faces in
//! +X −X +Y −Y +Z −Z order, KTX2's own face order, for a point light's cube cookie).
//!
//! Supported: uncompressed level 0 of RGBA8 UNORM (read as linear), RGBA8 SRGB (decoded to
//! linear), RGBA16 SFLOAT and RGBA32 SFLOAT; further stored mips are ignored because the
//! cookie atlas builds its own chain at its own size. Supercompressed (Zstandard, zlib,
//! BasisLZ), block-compressed, 3D and array textures get an error naming the problem.

use glam::Vec4;

use super::shaping::CookieKind;

/// The 12-byte KTX 2.0 file identifier.
pub const MAGIC: [u8; 12] = [
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];

/// Largest side accepted (as for PNG/EXR cookies): refuses a header's absurd claims before any
/// allocation.
const MAX_SIDE: u32 = 16384;

pub fn is_ktx2(bytes: &[u8]) -> bool {
    bytes.starts_with(&MAGIC)
}

/// The layers of a KTX2 cookie, row 0 at the top (KTX2's default "rd" orientation, as in PNG).
pub fn decode(bytes: &[u8], kind: CookieKind) -> Result<Vec<(u32, u32, Vec<Vec4>)>, String> {
    // The crate slices the data format descriptor as [offset + 4, offset + length) and would
    // panic on a length under 4: check the raw field first (header bytes 48..56).
    let field = |at: usize| {
        bytes
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    match field(52) {
        Some(len) if len >= 4 => {}
        Some(len) => {
            return Err(format!(
                "data format descriptor of {len} bytes (at least 4)"
            ));
        }
        None => return Err("truncated KTX2 header".into()),
    }
    let reader = ktx2::Reader::new(bytes).map_err(|e| format!("not a valid KTX2 file: {e}"))?;
    let header = reader.header();
    if let Some(scheme) = header.supercompression_scheme {
        return Err(format!(
            "supercompressed KTX2 ({scheme:?}) is not supported: store the cookie uncompressed"
        ));
    }
    if header.pixel_depth > 1 || header.layer_count > 1 {
        return Err(format!(
            "3D or array KTX2 textures are not cookies (depth {}, layers {})",
            header.pixel_depth, header.layer_count
        ));
    }
    let (w, h) = (header.pixel_width, header.pixel_height.max(1));
    if w > MAX_SIDE || h > MAX_SIDE {
        return Err(format!("{w}×{h} is larger than {MAX_SIDE}×{MAX_SIDE}"));
    }
    let faces = header.face_count;
    match (kind, faces) {
        (CookieKind::Cube, 6) if w == h => {}
        (CookieKind::Cube, 6) => return Err(format!("cube faces must be square, got {w}×{h}")),
        (CookieKind::Cube, n) => return Err(format!("a cube cookie needs 6 faces, got {n}")),
        (_, 1) => {}
        (_, n) => return Err(format!("a 2D cookie needs 1 face, got {n}")),
    }
    use ktx2::Format as F;
    let (texel_bytes, read): (usize, fn(&[u8]) -> Vec4) = match header.format {
        Some(F::R8G8B8A8_UNORM) => (4, |b| {
            Vec4::new(b[0] as f32, b[1] as f32, b[2] as f32, b[3] as f32) / 255.0
        }),
        Some(F::R8G8B8A8_SRGB) => (4, |b| {
            let c = |v: u8| crate::shading::srgb_decode(v as f32 / 255.0);
            Vec4::new(c(b[0]), c(b[1]), c(b[2]), b[3] as f32 / 255.0)
        }),
        Some(F::R16G16B16A16_SFLOAT) => (8, |b| {
            let c = |i: usize| half::f16::from_le_bytes([b[2 * i], b[2 * i + 1]]).to_f32();
            Vec4::new(c(0), c(1), c(2), c(3))
        }),
        Some(F::R32G32B32A32_SFLOAT) => (16, |b| {
            let c =
                |i: usize| f32::from_le_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]]);
            Vec4::new(c(0), c(1), c(2), c(3))
        }),
        other => {
            return Err(format!(
                "unsupported KTX2 format {other:?} (RGBA8 UNORM/SRGB, RGBA16 SFLOAT or RGBA32 SFLOAT)"
            ));
        }
    };
    let level = reader
        .levels()
        .next()
        .ok_or_else(|| "no mip level stored".to_string())?;
    let face_bytes = w as usize * h as usize * texel_bytes;
    let needed = face_bytes * faces as usize;
    if level.data.len() < needed {
        return Err(format!(
            "level 0 holds {} bytes; {w}×{h}×{faces} face(s) need {needed}",
            level.data.len()
        ));
    }
    let mut layers = Vec::with_capacity(faces as usize);
    for face in level.data[..needed].chunks_exact(face_bytes) {
        let texels: Vec<Vec4> = face.chunks_exact(texel_bytes).map(read).collect();
        if let Some(i) = texels
            .iter()
            .position(|t| !t.is_finite() || t.min_element() < 0.0)
        {
            return Err(format!(
                "texel ({}, {}) is {:?}: cookie values must be finite and ≥ 0",
                i as u32 % w,
                i as u32 / w,
                texels[i]
            ));
        }
        layers.push((w, h, texels));
    }
    Ok(layers)
}

#[cfg(test)]
#[path = "cookie_ktx2_tests.rs"]
mod tests;
