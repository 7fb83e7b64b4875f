//! A sampleable luminous-intensity distribution built from an [`IesFile`].
//!
//! Consumes a parsed [`IesFile`] and an [`IesNormalization`]; produces candela values for any
//! direction ([`IesProfile::candela`]), the total luminous flux ([`IesProfile::lumens`]) and
//! regular tables for GPU textures ([`IesProfile::bake_table`]).
//!
//! **Axis convention** (light-local space; the project's lights shine along local −Z):
//! θ is the angle from the nadir, i.e. from the light's −Z axis (θ = 0 straight along the beam,
//! θ = π straight back); φ is measured around that axis from the light's +X toward +Y, which
//! is the LM-63 sense (C90 is 90° counter-clockwise from C0 seen from above, i.e. from +Z).
//! A unit direction is `(sinθ cosφ, sinθ sinφ, −cosθ)`. The C0 plane is the luminaire's +X.
//!
//! **Interpolation**: φ is first folded by the file's symmetry (see [`HorizontalSymmetry`]),
//! then the grid is interpolated bilinearly in (θ, φ) in degrees. Directions outside the
//! file's vertical range (e.g. θ > 90° for a 0–90° downlight) give 0. Angles within
//! [`SNAP_DEG`] of a grid angle snap to it, so that sampling at a grid angle converted to f32
//! radians returns the tabulated value exactly.
//!
//! **Integration**: the symmetry is unfolded into a full 0–360° grid (every mirror image of a
//! tabulated plane becomes a grid plane) and the bilinear interpolant is integrated *exactly*
//! over the sphere: in θ each cell's linear segment is integrated against sinθ in closed form
//! (a trapezoid rule with exact sinθ weights), in φ the trapezoid rule is exact for linear
//! segments. So [`IesProfile::lumens`] is precisely the flux of what `candela` returns.

use glam::Vec3;

use super::ies::{HorizontalSymmetry, IesError, IesErrorKind, IesFile};

/// Angles (degrees) this close to a grid angle are taken as that grid angle. About 1.7e-6 rad:
/// several f32 ulps at π, far below any real grid spacing.
pub const SNAP_DEG: f64 = 1e-4;

/// Largest value a normalised profile may hold (well inside f32).
const MAX_NORMALISED: f64 = 1e12;

/// How the candela values are scaled after the file's own multipliers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum IesNormalization {
    /// Absolute candela: file values × candela multiplier × ballast factor × tilt factor.
    #[default]
    None,
    /// Divided by the peak so the brightest direction is 1: a pure shape, to multiply by a
    /// light's own peak intensity (an all-zero profile stays 0).
    Peak,
    /// Divided by the integrated flux so the whole sphere emits 1 lm: candela per lumen.
    /// Multiply by a light's lumens to get candela; an isotropic profile becomes 1/4π, which
    /// matches the project's `cd = lm / 4π` (an all-zero profile stays 0).
    Flux,
}

/// A type C intensity distribution, ready to sample. See the module docs for the axes.
#[derive(Clone, Debug, PartialEq)]
pub struct IesProfile {
    symmetry: HorizontalSymmetry,
    vertical_deg: Vec<f64>,
    horizontal_deg: Vec<f64>,
    /// Scaled candela, horizontal-major `[h * n_v + v]`.
    candela: Vec<f64>,
    max_cd: f64,
    lumens: f64,
}

impl IesProfile {
    /// Applies the file's multipliers ([`IesFile::candela_scale`]) and then `normalization`.
    /// Only fails for an `IesFile` assembled by hand whose table sizes disagree (a parsed file
    /// always fits).
    pub fn new(file: &IesFile, normalization: IesNormalization) -> Result<IesProfile, IesError> {
        let (n_v, n_h) = (file.vertical_deg.len(), file.horizontal_deg.len());
        if n_v == 0 || n_h == 0 || file.candela.len() != n_v * n_h {
            return Err(IesError {
                origin: file.origin.clone(),
                line: None,
                kind: IesErrorKind::Invalid {
                    what: "candela table".into(),
                    reason: format!(
                        "{} values for {n_v} vertical × {n_h} horizontal angles",
                        file.candela.len()
                    ),
                },
            });
        }
        let scale = file.candela_scale();
        let mut p = IesProfile {
            symmetry: file.symmetry,
            vertical_deg: file.vertical_deg.clone(),
            horizontal_deg: file.horizontal_deg.clone(),
            candela: file.candela.iter().map(|c| c * scale).collect(),
            max_cd: 0.0,
            lumens: 0.0,
        };
        p.update_stats();
        let divisor = match normalization {
            IesNormalization::None => 1.0,
            IesNormalization::Peak => p.max_cd,
            IesNormalization::Flux => p.lumens,
        };
        // A spike on a vanishingly small solid angle has almost no flux; dividing by it would
        // leave values an f32 cannot hold.
        let ratio = p.max_cd / divisor;
        if divisor > 0.0 && (ratio.is_nan() || ratio > MAX_NORMALISED) {
            return Err(IesError {
                origin: file.origin.clone(),
                line: None,
                kind: IesErrorKind::Invalid {
                    what: "normalisation".into(),
                    reason: format!(
                        "peak {} cd over {} lm total is too concentrated to normalise",
                        p.max_cd, p.lumens
                    ),
                },
            });
        }
        if divisor > 0.0 && divisor != 1.0 {
            p.candela.iter_mut().for_each(|c| *c /= divisor);
            p.update_stats();
        }
        Ok(p)
    }

    fn update_stats(&mut self) {
        self.max_cd = self.candela.iter().copied().fold(0.0, f64::max);
        self.lumens = self.integrate();
    }

    pub fn symmetry(&self) -> HorizontalSymmetry {
        self.symmetry
    }
    /// First and last vertical angle, degrees from the nadir.
    pub fn vertical_range_deg(&self) -> (f64, f64) {
        (
            self.vertical_deg[0],
            self.vertical_deg[self.vertical_deg.len() - 1],
        )
    }
    /// Largest candela value (the bilinear interpolant never exceeds its grid values).
    pub fn max_candela(&self) -> f64 {
        self.max_cd
    }
    /// Total luminous flux over the sphere, lm (exact integral of [`IesProfile::candela`]).
    pub fn lumens(&self) -> f64 {
        self.lumens
    }

    /// Intensity (cd, or the normalised unit) toward θ from −Z, φ from +X toward +Y, radians.
    pub fn candela(&self, theta_rad: f32, phi_rad: f32) -> f32 {
        self.candela_deg(
            (theta_rad as f64).to_degrees(),
            (phi_rad as f64).to_degrees(),
        ) as f32
    }

    /// Intensity toward a light-local direction (need not be normalised; zero gives 0).
    pub fn candela_toward(&self, local_dir: Vec3) -> f32 {
        let len = local_dir.length();
        if !(len.is_finite() && len > 0.0) {
            return 0.0;
        }
        let d = (local_dir / len).as_dvec3();
        let theta = (-d.z).clamp(-1.0, 1.0).acos().to_degrees();
        // On the axis φ is undefined; take the C0 plane rather than atan2's ±0 sign games.
        let phi = if d.x == 0.0 && d.y == 0.0 {
            0.0
        } else {
            d.y.atan2(d.x).to_degrees()
        };
        self.candela_deg(theta, phi) as f32
    }

    /// [`IesProfile::candela`] in degrees and f64.
    pub fn candela_deg(&self, theta_deg: f64, phi_deg: f64) -> f64 {
        if !theta_deg.is_finite() || !phi_deg.is_finite() {
            return 0.0;
        }
        let Some((v0, v1, tv)) = locate(&self.vertical_deg, theta_deg) else {
            return 0.0;
        };
        let (h0, h1, th) = self.locate_phi(phi_deg);
        let n_v = self.vertical_deg.len();
        let at = |h: usize, v: usize| self.candela[h * n_v + v];
        let lo = lerp(at(h0, v0), at(h0, v1), tv);
        let hi = lerp(at(h1, v0), at(h1, v1), tv);
        lerp(lo, hi, th)
    }

    /// Folds φ by the symmetry and finds the horizontal cell: (index, next index, weight).
    fn locate_phi(&self, phi_deg: f64) -> (usize, usize, f64) {
        let h = &self.horizontal_deg;
        let p = phi_deg.rem_euclid(360.0);
        let folded = match self.symmetry {
            HorizontalSymmetry::Rotational => return (0, 0, 0.0),
            HorizontalSymmetry::Quadrant => {
                let q = p % 180.0;
                if q > 90.0 { 180.0 - q } else { q }
            }
            HorizontalSymmetry::Bilateral => {
                if p > 180.0 {
                    360.0 - p
                } else {
                    p
                }
            }
            HorizontalSymmetry::Bilateral90To270 => {
                if p < 90.0 {
                    180.0 - p
                } else if p > 270.0 {
                    540.0 - p
                } else {
                    p
                }
            }
            HorizontalSymmetry::Full => {
                let (first, last) = (h[0], h[h.len() - 1]);
                // Bring p into [first, first + 360) and interpolate across the gap if needed.
                let p = if p < first - SNAP_DEG { p + 360.0 } else { p };
                if p > last + SNAP_DEG {
                    let span = first + 360.0 - last;
                    let t = snap_t((p - last) / span, p - last, first + 360.0 - p);
                    return (h.len() - 1, 0, t);
                }
                p
            }
        };
        // Folding is exact up to rounding, so clamping into the stored range is safe.
        let x = folded.clamp(h[0], h[h.len() - 1]);
        locate(h, x).unwrap_or((0, 0, 0.0))
    }

    /// The symmetry unfolded onto φ ∈ [0°, 360°]: (φ grid in degrees, candela `[j * n_v + v]`).
    /// Every mirror image of a tabulated plane is a grid plane, and 0° and 360° are always
    /// present, so linear interpolation on this grid equals [`IesProfile::candela`].
    pub fn unfolded(&self) -> (Vec<f64>, Vec<f64>) {
        let mut phis = vec![0.0, 360.0];
        for &a in &self.horizontal_deg {
            match self.symmetry {
                HorizontalSymmetry::Rotational => {}
                HorizontalSymmetry::Quadrant => {
                    phis.extend([a, 180.0 - a, 180.0 + a, 360.0 - a]);
                }
                HorizontalSymmetry::Bilateral => phis.extend([a, 360.0 - a]),
                HorizontalSymmetry::Bilateral90To270 => {
                    phis.extend([a, (180.0 - a).rem_euclid(360.0)]);
                }
                HorizontalSymmetry::Full => phis.push(a),
            }
        }
        phis.retain(|p| (0.0..=360.0).contains(p));
        phis.sort_by(f64::total_cmp);
        phis.dedup_by(|a, b| (*a - *b).abs() <= 1e-9);
        let n_v = self.vertical_deg.len();
        let mut cd = Vec::with_capacity(phis.len() * n_v);
        for &p in &phis {
            // 360° is folded like 0° by rem_euclid; evaluate just below it instead so that a
            // Full file with a distinct 360° plane keeps that plane's values.
            let p = if p == 360.0 { 360.0 - 1e-12 } else { p };
            let (h0, h1, t) = self.locate_phi(p);
            for v in 0..n_v {
                cd.push(lerp(
                    self.candela[h0 * n_v + v],
                    self.candela[h1 * n_v + v],
                    t,
                ));
            }
        }
        (phis, cd)
    }

    /// Exact flux of the bilinear interpolant over the unfolded grid (see module docs).
    fn integrate(&self) -> f64 {
        let v = &self.vertical_deg;
        let n_v = v.len();
        // θ weights: for a linear segment from a to b, ∫ I sinθ dθ = wa·I(a) + wb·I(b) with
        // wa = cos a − (sin b − sin a)/h and wb = (sin b − sin a)/h − cos b.
        let mut w = vec![0.0; n_v];
        for i in 0..n_v - 1 {
            let (a, b) = (v[i].to_radians(), v[i + 1].to_radians());
            let h = b - a;
            let s = (b.sin() - a.sin()) / h;
            w[i] += a.cos() - s;
            w[i + 1] += s - b.cos();
        }
        let (phis, cd) = self.unfolded();
        let column = |j: usize| -> f64 { (0..n_v).map(|i| w[i] * cd[j * n_v + i]).sum() };
        let mut total = 0.0;
        let mut prev = column(0);
        for j in 1..phis.len() {
            let next = column(j);
            total += (phis[j] - phis[j - 1]).to_radians() * 0.5 * (prev + next);
            prev = next;
        }
        total
    }

    /// A regular table for a GPU texture, row-major `[row * width_phi + col]`:
    /// row r is θ = r/(height−1) · 180° (rows span nadir to zenith inclusive, so the peak and
    /// the cut-off edge are tabulated; one row means θ = 0), column c is φ = c/width · 360°
    /// (no duplicate 360° column; width 1 samples φ = 0 and is the 1D table for rotationally
    /// symmetric profiles). A shader reproduces it with u = φ/2π + 0.5/width (repeat) and
    /// v = (θ/π · (height−1) + 0.5)/height (clamp). Empty when either size is 0 or the product
    /// overflows.
    pub fn bake_table(&self, width_phi: usize, height_theta: usize) -> Vec<f32> {
        let n = match width_phi.checked_mul(height_theta) {
            Some(n) if n <= isize::MAX as usize / 4 => n,
            _ => return Vec::new(),
        };
        let mut out = Vec::with_capacity(n);
        for r in 0..height_theta {
            let theta = if height_theta > 1 {
                r as f64 / (height_theta - 1) as f64 * 180.0
            } else {
                0.0
            };
            for c in 0..width_phi {
                let phi = c as f64 / width_phi as f64 * 360.0;
                out.push(self.candela_deg(theta, phi) as f32);
            }
        }
        out
    }
}

impl IesFile {
    /// Flux of the candela grid with the file's multipliers applied, lm (see module docs).
    pub fn integrated_lumens(&self) -> Result<f64, IesError> {
        Ok(IesProfile::new(self, IesNormalization::None)?.lumens())
    }

    /// `(integrated − declared) / declared`; `None` for absolute photometry. For relative
    /// photometry this is the luminaire efficiency minus 1 (lamp lumens include the light the
    /// fitting absorbs), so real luminaires give values ≤ 0.
    pub fn lumens_relative_difference(&self) -> Result<Option<f64>, IesError> {
        let integrated = self.integrated_lumens()?;
        Ok(self.declared_lumens().map(|d| (integrated - d) / d))
    }
}

/// Weight snapping: a point within [`SNAP_DEG`] of either cell end takes that end's value.
fn snap_t(t: f64, from_lo: f64, to_hi: f64) -> f64 {
    if from_lo.abs() <= SNAP_DEG {
        0.0
    } else if to_hi.abs() <= SNAP_DEG {
        1.0
    } else {
        t.clamp(0.0, 1.0)
    }
}

/// Finds x's cell on strictly increasing `grid`: (lower index, upper index, weight of upper).
/// `None` when x is outside [first − SNAP_DEG, last + SNAP_DEG].
fn locate(grid: &[f64], x: f64) -> Option<(usize, usize, f64)> {
    let (first, last) = (*grid.first()?, *grid.last()?);
    if x < first - SNAP_DEG || x > last + SNAP_DEG {
        return None;
    }
    if grid.len() == 1 {
        return Some((0, 0, 0.0));
    }
    let x = x.clamp(first, last);
    // First index whose angle is > x, kept within 1..len-1 so (i-1, i) is a valid cell.
    let i = grid.partition_point(|&g| g <= x).clamp(1, grid.len() - 1);
    let (a, b) = (grid[i - 1], grid[i]);
    Some((i - 1, i, snap_t((x - a) / (b - a), x - a, b - x)))
}

/// `a + t(b − a)` written so that t = 0 gives exactly a and t = 1 exactly b.
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    if t == 0.0 {
        a
    } else if t == 1.0 {
        b
    } else {
        a * (1.0 - t) + b * t
    }
}
