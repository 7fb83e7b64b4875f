//! Photometry: unit conventions and measured light distributions (IES LM-63 files).
//!
//! Consumes photometric numbers ([`units`]) and the bytes of IES files ([`IesFile::parse`],
//! [`IesFile::load`]); produces converted quantities, parsed file data with checked headers,
//! and [`IesProfile`]s that give candela toward any light-local direction, the total flux and
//! regular tables to upload as GPU textures.
//!
//! ```text
//! bytes ──IesFile::parse──▶ IesFile (header, tilt, raw grid) ──IesProfile::new──▶ IesProfile
//!        (IesError names file:line)                            candela(θ, φ) / lumens() / bake_table
//! ```
//!
//! Axes: θ from the light's −Z (its beam axis, the IES nadir), φ from +X toward +Y; see
//! [`profile`] for the full convention and the interpolation/integration rules.

pub mod ies;
mod ies_parse;
pub mod profile;
pub mod units;

pub use ies::{
    HorizontalSymmetry, IesError, IesErrorKind, IesFile, IesFormat, IesKeyword, PhotometricType,
    Tilt, TiltTable, UnitsType,
};
pub use ies_parse::{MAX_ANGLES, MAX_CANDELA, MAX_VALUES};
pub use profile::{IesNormalization, IesProfile};

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_robustness;
