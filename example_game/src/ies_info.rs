//! `ies-info FILE`: a one-line summary of an IES photometric file.
//!
//! Consumes the path of an IES LM-63 file; produces exactly one line on stdout,
//!
//! ```text
//! ies file=<path> format=LM-63-2002 type=C symmetry=quadrant vertical=5 horizontal=3 max_cd=100000 lumens_declared=50000 lumens_integrated=98595.711
//! ```
//!
//! with `symmetry` one of rotational/quadrant/bilateral/full, `max_cd` and
//! `lumens_integrated` after the file's multipliers (candela multiplier, ballast factor, tilt
//! at 0°), and `lumens_declared=absolute` for absolute photometry (lumens per lamp −1).
//! Errors come back as a message that names the file (and line, where there is one).

use std::path::Path;

use antumbra::photometry::{IesFile, IesNormalization, IesProfile, PhotometricType};

pub fn run(path: &Path) -> Result<(), String> {
    println!("{}", summary(path)?);
    Ok(())
}

/// The line `run` prints, without printing it.
pub fn summary(path: &Path) -> Result<String, String> {
    let file = IesFile::load(path).map_err(|e| e.to_string())?;
    let profile = IesProfile::new(&file, IesNormalization::None).map_err(|e| e.to_string())?;
    let ptype = match file.photometric_type {
        PhotometricType::C => "C",
        PhotometricType::B => "B",
        PhotometricType::A => "A",
    };
    let declared = file
        .declared_lumens()
        .map_or_else(|| "absolute".to_string(), num);
    Ok(format!(
        "ies file={} format={} type={ptype} symmetry={} vertical={} horizontal={} max_cd={} \
         lumens_declared={declared} lumens_integrated={}",
        path.display(),
        file.format,
        file.symmetry.name(),
        file.vertical_deg.len(),
        file.horizontal_deg.len(),
        num(profile.max_candela()),
        num(profile.lumens()),
    ))
}

/// At most three decimals, trailing zeros dropped: `100000`, `997.453`, `0.5`.
fn num(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}
