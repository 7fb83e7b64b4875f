//! The data of an IES LM-63 photometric file, as the file states it.
//!
//! Consumes nothing itself: [`IesFile::parse`] (in `ies_parse.rs`) turns the bytes of an
//! LM-63-1986/1991/1995/2002/2019 file into an [`IesFile`], or an [`IesError`] naming the file,
//! the line and the problem. Produces the header fields, the tilt table, the angle grids and the
//! raw candela table (before any multiplier), plus the scale factors the file asks for.
//! `IesProfile` (in `profile.rs`) turns this into something to sample, integrate and bake.
//!
//! Only photometric type C (the one used for architectural and game lights) is accepted.

use std::fmt;
use std::path::Path;

/// Which edition of LM-63 a file follows, from its first line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IesFormat {
    /// No version line: LM-63-1986 (free-text header lines before `TILT=`).
    Lm63_1986,
    /// First line `IESNA91`; read exactly like 1986 apart from the version line.
    Lm63_1991,
    /// `IESNA:LM-63-1995`.
    Lm63_1995,
    /// `IESNA:LM-63-2002`.
    Lm63_2002,
    /// `IES:LM-63-2019`.
    Lm63_2019,
}

impl fmt::Display for IesFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            IesFormat::Lm63_1986 => "LM-63-1986",
            IesFormat::Lm63_1991 => "LM-63-1991",
            IesFormat::Lm63_1995 => "LM-63-1995",
            IesFormat::Lm63_2002 => "LM-63-2002",
            IesFormat::Lm63_2019 => "LM-63-2019",
        })
    }
}

/// Photometric goniometer type. Only [`PhotometricType::C`] is parsed; B and A are refused with
/// [`IesErrorKind::Unsupported`] because their angle systems (tilted polar axes) need a
/// different sampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhotometricType {
    C,
    B,
    A,
}

/// Units of the luminous opening's width/length/height.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnitsType {
    Feet,
    Metres,
}

impl UnitsType {
    /// Metres per unit, to convert the luminous opening's dimensions.
    pub fn metres_per_unit(&self) -> f64 {
        match self {
            UnitsType::Feet => 0.3048,
            UnitsType::Metres => 1.0,
        }
    }
}

/// One line of the header before `TILT=`: `[KEY] value`. Lines without a bracketed keyword
/// (the free text of LM-63-1986 files, or stray lines in later ones) have an empty `key`.
#[derive(Clone, Debug, PartialEq)]
pub struct IesKeyword {
    pub key: String,
    pub value: String,
    /// 1-based line number in the file.
    pub line: usize,
}

/// The lamp tilt table of `TILT=INCLUDE`: how the lamp output changes when the luminaire is
/// tilted away from its photometered orientation.
#[derive(Clone, Debug, PartialEq)]
pub struct TiltTable {
    /// 1 = lamp vertical base up or down, 2 = horizontal, stays horizontal when tilted,
    /// 3 = horizontal, tilts in a vertical plane.
    pub lamp_to_luminaire_geometry: u8,
    /// Tilt angles in degrees, strictly increasing.
    pub angles_deg: Vec<f64>,
    /// Multiplying factors, one per angle, finite and ≥ 0.
    pub factors: Vec<f64>,
}

impl TiltTable {
    /// Factor at `angle_deg`, linear between table entries and clamped to the end values
    /// outside the table (an empty table means 1).
    pub fn factor_at(&self, angle_deg: f64) -> f64 {
        let (a, f) = (&self.angles_deg, &self.factors);
        if a.is_empty() || a.len() != f.len() {
            return 1.0;
        }
        if angle_deg <= a[0] {
            return f[0];
        }
        let i = a.partition_point(|&x| x <= angle_deg);
        if i >= a.len() {
            return f[a.len() - 1];
        }
        let t = (angle_deg - a[i - 1]) / (a[i] - a[i - 1]);
        f[i - 1] + t * (f[i] - f[i - 1])
    }
}

/// What the `TILT=` line says. `TILT=<filename>` (an external tilt file) is refused by the
/// parser with [`IesErrorKind::ExternalTilt`]: the parser works on bytes without touching the
/// file system, and external tilt files are rare in practice; inline the table instead.
#[derive(Clone, Debug, PartialEq)]
pub enum Tilt {
    None,
    Include(TiltTable),
}

/// How the horizontal (C-plane) angles cover the circle, from the first and last angle.
///
/// The folds are what `IesProfile::candela` applies to φ before looking it up:
/// rotational ignores φ; quadrant maps φ into [0°, 90°] by mirroring about the 0–180° and the
/// 90–270° planes; bilateral mirrors φ > 180° to 360° − φ; bilateral-90–270 mirrors about the
/// 90–270° plane (φ → 180° − φ); full is periodic with period 360°.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HorizontalSymmetry {
    /// A single horizontal angle (normally 0°): the same vertical profile in every plane.
    Rotational,
    /// Angles 0°…90°: symmetric in each quadrant.
    Quadrant,
    /// Angles 0°…180°: symmetric about the 0–180° plane.
    Bilateral,
    /// Angles 90°…270° (allowed by LM-63-1995 and later): symmetric about the 90–270° plane.
    Bilateral90To270,
    /// Anything else, normally 0°…360°. When the angles do not span 360° (say 0°…350°) the gap
    /// between the last angle and the first + 360° is interpolated across.
    Full,
}

impl HorizontalSymmetry {
    /// One of `rotational`, `quadrant`, `bilateral`, `full` (both bilateral kinds are
    /// `bilateral`).
    pub fn name(&self) -> &'static str {
        match self {
            HorizontalSymmetry::Rotational => "rotational",
            HorizontalSymmetry::Quadrant => "quadrant",
            HorizontalSymmetry::Bilateral | HorizontalSymmetry::Bilateral90To270 => "bilateral",
            HorizontalSymmetry::Full => "full",
        }
    }

    /// Classifies strictly increasing horizontal angles in [0°, 360°].
    pub fn classify(horizontal_deg: &[f64]) -> HorizontalSymmetry {
        let (first, last) = match (horizontal_deg.first(), horizontal_deg.last()) {
            (Some(&f), Some(&l)) => (f, l),
            _ => return HorizontalSymmetry::Rotational,
        };
        if horizontal_deg.len() == 1 {
            HorizontalSymmetry::Rotational
        } else if first == 0.0 && last == 90.0 {
            HorizontalSymmetry::Quadrant
        } else if first == 0.0 && last == 180.0 {
            HorizontalSymmetry::Bilateral
        } else if first == 90.0 && last == 270.0 {
            HorizontalSymmetry::Bilateral90To270
        } else {
            HorizontalSymmetry::Full
        }
    }
}

/// A parsed type C IES file. Angles are in degrees as in the file: vertical θ from the nadir
/// (0° straight down the light's axis, 180° straight up), horizontal φ the C-plane angle.
#[derive(Clone, Debug, PartialEq)]
pub struct IesFile {
    /// The name the caller passed (usually the path); every error names it too.
    pub origin: String,
    pub format: IesFormat,
    pub keywords: Vec<IesKeyword>,
    pub tilt: Tilt,
    pub lamp_count: u32,
    /// Rated lumens per lamp; `None` for absolute photometry (the file says −1).
    pub lumens_per_lamp: Option<f64>,
    pub candela_multiplier: f64,
    pub photometric_type: PhotometricType,
    pub units: UnitsType,
    /// Luminous opening in `units` (negative values describe round shapes, as LM-63 allows).
    pub width: f64,
    pub length: f64,
    pub height: f64,
    pub ballast_factor: f64,
    /// The field after the ballast factor: the "ballast-lamp photometric factor" in LM-63-1986
    /// and -1991 (applied, see [`IesFile::candela_scale`]), "future use" in -1995/-2002 and the
    /// "file generation type" in -2019 (both recorded, not applied).
    pub second_factor: f64,
    pub input_watts: f64,
    /// Strictly increasing, within [0°, 180°], at least 2.
    pub vertical_deg: Vec<f64>,
    /// Strictly increasing, within [0°, 360°], at least 1.
    pub horizontal_deg: Vec<f64>,
    /// Candela exactly as written (before any multiplier), horizontal-major:
    /// `candela[h * vertical_deg.len() + v]`. Finite and ≥ 0.
    pub candela: Vec<f64>,
    pub symmetry: HorizontalSymmetry,
}

impl IesFile {
    /// Reads and parses a file; the error names `path`.
    pub fn load(path: &Path) -> Result<IesFile, IesError> {
        let origin = path.display().to_string();
        match std::fs::read(path) {
            Ok(bytes) => IesFile::parse(&bytes, &origin),
            Err(e) => Err(IesError {
                origin,
                line: None,
                kind: IesErrorKind::Io(e.to_string()),
            }),
        }
    }

    /// The file's candela value at horizontal index `h`, vertical index `v` (no multipliers).
    pub fn raw_candela(&self, h: usize, v: usize) -> Option<f64> {
        if v >= self.vertical_deg.len() {
            return None;
        }
        self.candela.get(h * self.vertical_deg.len() + v).copied()
    }

    /// The tilt factor applied: the table's factor at 0° tilt, i.e. the luminaire installed in
    /// its photometered orientation (1 for `TILT=NONE`). Well-formed files have 1.0 there
    /// unless the lamp was photometered in another position.
    pub fn tilt_factor(&self) -> f64 {
        match &self.tilt {
            Tilt::None => 1.0,
            Tilt::Include(t) => t.factor_at(0.0),
        }
    }

    /// Everything the file asks to multiply its candela values by:
    /// candela multiplier × ballast factor × tilt factor at 0° × (LM-63-1986/1991 only) the
    /// ballast-lamp photometric factor when it is > 0 (0 there means "not given").
    pub fn candela_scale(&self) -> f64 {
        let legacy = matches!(self.format, IesFormat::Lm63_1986 | IesFormat::Lm63_1991);
        let blp = if legacy && self.second_factor > 0.0 {
            self.second_factor
        } else {
            1.0
        };
        self.candela_multiplier * self.ballast_factor * self.tilt_factor() * blp
    }

    /// Declared rated lamp lumens, `lamps × lumens per lamp`; `None` for absolute photometry.
    pub fn declared_lumens(&self) -> Option<f64> {
        self.lumens_per_lamp.map(|l| l * self.lamp_count as f64)
    }

    /// First value of keyword `key` (without brackets, case-insensitive).
    pub fn keyword(&self, key: &str) -> Option<&str> {
        self.keywords
            .iter()
            .find(|k| k.key.eq_ignore_ascii_case(key))
            .map(|k| k.value.as_str())
    }
}

/// A refused file: which file (`origin`), where (`line`, 1-based, when known) and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{origin}{}: {kind}", line_suffix(.line))]
pub struct IesError {
    pub origin: String,
    pub line: Option<usize>,
    pub kind: IesErrorKind,
}

fn line_suffix(line: &Option<usize>) -> String {
    line.map(|l| format!(":{l}")).unwrap_or_default()
}

/// The problem in an [`IesError`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IesErrorKind {
    #[error("cannot read file: {0}")]
    Io(String),
    #[error(
        "unrecognised version line `{0}` (expected IESNA:LM-63-1995, IESNA:LM-63-2002, IES:LM-63-2019, IESNA91 or none)"
    )]
    UnsupportedVersion(String),
    #[error("no `TILT=` line before the end of the file")]
    MissingTilt,
    #[error("external tilt file `TILT={0}` is unsupported: inline it as TILT=INCLUDE")]
    ExternalTilt(String),
    #[error("unsupported: {0}")]
    Unsupported(String),
    #[error("file ends while reading {0}")]
    UnexpectedEof(String),
    #[error("{what}: `{token}` is not a number")]
    NotANumber { what: String, token: String },
    #[error("{what}: {reason}")]
    Invalid { what: String, reason: String },
    #[error("{what}: {count} is more than the limit of {limit}")]
    TooLarge {
        what: String,
        count: f64,
        limit: u64,
    },
    #[error("{what} must be strictly increasing: value {index} is {next} after {prev}")]
    NotMonotonic {
        what: String,
        index: usize,
        prev: f64,
        next: f64,
    },
    #[error(
        "the header promises {expected} numbers ({vertical} vertical + {horizontal} horizontal angles + {vertical}×{horizontal} candela) but the file holds {found}"
    )]
    CountMismatch {
        expected: usize,
        found: usize,
        vertical: usize,
        horizontal: usize,
    },
    #[error("{0} unexpected values after the candela table")]
    TrailingData(usize),
}
