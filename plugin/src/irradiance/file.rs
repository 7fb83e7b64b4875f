//! The baked-volume file (`*.irrvol`, next to the scene), version 1, little-endian:
//!
//! ```text
//! offset  size  field
//! 0       8     magic "ANTIRRV\0"
//! 8       4     version u32 = 1
//! 12      12    resolution x, y, z (u32 each, 2..=256)
//! 24      4     SH order stored: u32 = 9 (coefficients per probe)
//! 28      …     x·y·z probes (x fastest, then y, z), each 9 coefficients L_lm in SH_LM
//!               order × (r, g, b) f32: radiance in nits, real orthonormal basis
//!               (`environment::sh`), world axes
//! ```
//! The file's length must be exactly 28 + x·y·z·108 bytes; sizes are checked before anything
//! is allocated, so a corrupt header cannot ask for a huge buffer.

use std::path::Path;

use glam::{UVec3, Vec3};

use super::VolumeProbes;
use crate::environment::Sh9;

pub const MAGIC: &[u8; 8] = b"ANTIRRV\0";
pub const VERSION: u32 = 1;
const HEADER: usize = 28;
const PROBE_BYTES: usize = 9 * 3 * 4;

/// A volume file that could not be read: the file and the problem.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{path}: {reason}")]
pub struct VolumeFileError {
    pub path: String,
    pub reason: String,
}

pub fn to_bytes(p: &VolumeProbes) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + p.probes.len() * PROBE_BYTES);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    for c in p.resolution.to_array() {
        out.extend_from_slice(&c.to_le_bytes());
    }
    out.extend_from_slice(&9u32.to_le_bytes());
    for probe in &p.probes {
        for c in probe.coeffs {
            for v in c.to_array() {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    out
}

pub fn from_bytes(bytes: &[u8]) -> Result<VolumeProbes, String> {
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err("not an Antumbra irradiance volume (bad magic)".into());
    }
    let u = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes"));
    let version = u(8);
    if version != VERSION {
        return Err(format!(
            "version {version}, this build reads version {VERSION}"
        ));
    }
    let res = UVec3::new(u(12), u(16), u(20));
    if res.min_element() < 2 || res.max_element() > 256 {
        return Err(format!("resolution {res} out of range (2..=256 per axis)"));
    }
    if u(24) != 9 {
        return Err(format!("{} coefficients per probe, expected 9", u(24)));
    }
    let n = (res.x * res.y * res.z) as usize;
    let expected = HEADER + n * PROBE_BYTES;
    if bytes.len() != expected {
        return Err(format!(
            "{} bytes, expected {expected} for {res} probes",
            bytes.len()
        ));
    }
    let f = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes"));
    let mut probes = Vec::with_capacity(n);
    for i in 0..n {
        let mut sh = Sh9::default();
        for c in 0..9 {
            let o = HEADER + i * PROBE_BYTES + c * 12;
            sh.coeffs[c] = Vec3::new(f(o), f(o + 4), f(o + 8));
        }
        if !sh.coeffs.iter().all(|c| c.is_finite()) {
            return Err(format!("probe {i} holds a non-finite coefficient"));
        }
        probes.push(sh);
    }
    Ok(VolumeProbes {
        resolution: res,
        probes,
    })
}

pub fn save(path: &Path, p: &VolumeProbes) -> Result<(), VolumeFileError> {
    std::fs::write(path, to_bytes(p)).map_err(|e| VolumeFileError {
        path: path.display().to_string(),
        reason: format!("cannot write: {e}"),
    })
}

pub fn load(path: &Path) -> Result<VolumeProbes, VolumeFileError> {
    let fail = |reason: String| VolumeFileError {
        path: path.display().to_string(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    from_bytes(&bytes).map_err(fail)
}
