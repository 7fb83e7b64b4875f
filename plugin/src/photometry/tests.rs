//! Tests of the IES parser and profile against the files in `assets/profiles/`.
//!
//! Consumes those files (embedded at compile time, so no test reads anything at run time) and
//! small inline files; checks header fields, symmetry folding, exact grid values, multipliers,
//! flux integration and normalisation. The declared-vs-integrated lumen differences quoted in
//! the comments were measured with this code and cross-checked with an independent script.

use super::*;
use std::f32::consts::PI;

pub(super) const FILES: [(&str, &[u8]); 6] = [
    (
        "lm63_2002_spec_example_typec.ies",
        include_bytes!("../../../assets/profiles/lm63_2002_spec_example_typec.ies"),
    ),
    (
        "tilt_include_rotational.ies",
        include_bytes!("../../../assets/profiles/tilt_include_rotational.ies"),
    ),
    (
        "absolute_photometry_full360.ies",
        include_bytes!("../../../assets/profiles/absolute_photometry_full360.ies"),
    ),
    (
        "bilateral_2019_lambert.ies",
        include_bytes!("../../../assets/profiles/bilateral_2019_lambert.ies"),
    ),
    (
        "uplight_1995_multiplier.ies",
        include_bytes!("../../../assets/profiles/uplight_1995_multiplier.ies"),
    ),
    (
        "full_1986_tilt.ies",
        include_bytes!("../../../assets/profiles/full_1986_tilt.ies"),
    ),
];

fn file(name: &str) -> IesFile {
    let (_, bytes) = FILES.iter().find(|(n, _)| *n == name).expect(name);
    IesFile::parse(bytes, name).unwrap_or_else(|e| panic!("{e}"))
}

fn profile(f: &IesFile) -> IesProfile {
    IesProfile::new(f, IesNormalization::None).unwrap()
}

fn rel_diff(f: &IesFile) -> f64 {
    f.lumens_relative_difference().unwrap().unwrap()
}

fn rad(deg: f64) -> f32 {
    (deg as f32).to_radians()
}

fn inline(body: &str) -> Result<IesFile, IesError> {
    IesFile::parse(body.as_bytes(), "inline.ies")
}

#[test]
fn spec_example_2002_quadrant() {
    let f = file("lm63_2002_spec_example_typec.ies");
    assert_eq!(f.format, IesFormat::Lm63_2002);
    assert_eq!(f.keyword("TEST"), Some("ABC1234"));
    assert_eq!(f.keyword("_price"), Some("Make us an offer"));
    let Tilt::Include(t) = &f.tilt else {
        panic!("tilt")
    };
    assert_eq!(t.lamp_to_luminaire_geometry, 1);
    assert_eq!(t.angles_deg.len(), 13);
    assert_eq!(t.factors[1], 0.95);
    assert_eq!(f.tilt_factor(), 1.0);
    assert_eq!((f.lamp_count, f.lumens_per_lamp), (1, Some(50000.0)));
    assert_eq!(f.units, UnitsType::Feet);
    assert_eq!((f.width, f.length, f.height), (0.5, 0.6, 0.0));
    assert_eq!(f.input_watts, 495.0);
    assert_eq!(f.vertical_deg, [0.0, 22.5, 45.0, 67.5, 90.0]);
    assert_eq!(f.horizontal_deg, [0.0, 45.0, 90.0]);
    assert_eq!(f.symmetry, HorizontalSymmetry::Quadrant);
    let p = profile(&f);
    assert_eq!(p.max_candela(), 100000.0);
    // The standard's example is illustrative, not a real luminaire: integrated 98 595.7 lm vs
    // 50 000 declared, +97.19 %.
    assert!((rel_diff(&f) - 0.971_914).abs() < 1e-5, "{}", rel_diff(&f));
}

#[test]
fn quadrant_folds_agree() {
    let p = profile(&file("lm63_2002_spec_example_typec.ies"));
    for theta in [0.0, 10.0, 33.0, 45.0, 80.0, 90.0] {
        for phi in [0.0, 12.0, 45.0, 60.0, 89.0, 90.0] {
            let t = rad(theta);
            let a = p.candela(t, rad(phi));
            for other in [180.0 - phi, 360.0 - phi, 180.0 + phi, phi - 360.0] {
                let b = p.candela(t, rad(other));
                assert!(
                    (a - b).abs() <= 1e-4 * a.max(1.0),
                    "θ{theta} φ{phi}/{other}"
                );
            }
        }
    }
    // Between planes the value is the linear blend: at θ=22.5°, φ=22.5° halfway 50000↔35000.
    assert!((p.candela(rad(22.5), rad(22.5)) - 42500.0).abs() < 0.05);
}

#[test]
fn rotational_tilt_file_is_phi_independent() {
    let f = file("tilt_include_rotational.ies");
    assert_eq!(f.format, IesFormat::Lm63_2002);
    assert_eq!(f.symmetry, HorizontalSymmetry::Rotational);
    assert_eq!(f.units, UnitsType::Metres);
    assert_eq!(f.input_watts, 10.0);
    // The tilt table is 1.00 at 0°, so the candela are unchanged.
    assert_eq!(f.tilt_factor(), 1.0);
    let p = profile(&f);
    assert_eq!(p.max_candela(), 1000.0);
    for theta in [0.0, 5.0, 30.0, 67.5, 89.0] {
        let v = p.candela(rad(theta), 0.0);
        for phi in [0.3, 1.0, 2.5, 4.0, 6.0, -1.0] {
            assert_eq!(p.candela(rad(theta), phi), v);
        }
    }
    // Synthetic file: 3226.85 lm integrated vs 1000 declared, +222.68 %.
    assert!((rel_diff(&f) - 2.226_850).abs() < 1e-5, "{}", rel_diff(&f));
    // A 1D table for the GPU: width 1, rows from the nadir.
    let table = p.bake_table(1, 5);
    assert_eq!(table, [1000.0, 700.0, 100.0, 0.0, 0.0]);
}

#[test]
fn absolute_full_circle() {
    let f = file("absolute_photometry_full360.ies");
    assert_eq!(f.lumens_per_lamp, None);
    assert_eq!(f.declared_lumens(), None);
    assert_eq!(f.lumens_relative_difference().unwrap(), None);
    assert_eq!(
        f.keyword("_ABSOLUTE"),
        Some("ABSOLUTE PHOTOMETRY - DO NOT SCALE")
    );
    assert_eq!((f.vertical_deg.len(), f.horizontal_deg.len()), (19, 37));
    assert_eq!(f.symmetry, HorizontalSymmetry::Full);
    let p = profile(&f);
    assert_eq!(p.max_candela(), 3500.0);
    // Absolute photometry: nothing to compare with; the grid integrates to 5174.13 lm.
    assert!((p.lumens() - 5174.1318).abs() < 1e-3, "{}", p.lumens());
    // A downlight: nothing above the horizon.
    assert_eq!(p.candela(rad(120.0), 0.0), 0.0);
}

#[test]
fn bilateral_2019_file() {
    let f = file("bilateral_2019_lambert.ies");
    assert_eq!(f.format, IesFormat::Lm63_2019);
    assert_eq!(f.symmetry, HorizontalSymmetry::Bilateral);
    // 2019's "file generation type" 1.10000 is recorded, not applied.
    assert_eq!(f.second_factor, 1.1);
    assert_eq!(f.candela_scale(), 1.0);
    let p = profile(&f);
    assert_eq!(p.max_candela(), 477.46);
    // Continuous flux is exactly 1000 lm; linear interpolation of cosθ over 10° steps loses
    // a little: 997.453 lm, −0.2547 %.
    assert!((rel_diff(&f) + 0.002_547).abs() < 2e-6, "{}", rel_diff(&f));
    for theta in [0.0, 15.0, 50.0, 85.0] {
        for phi in [10.0, 45.0, 100.0, 170.0] {
            let a = p.candela(rad(theta), rad(phi));
            let b = p.candela(rad(theta), rad(360.0 - phi));
            assert!((a - b).abs() <= 1e-4 * a.max(1.0));
        }
    }
    // Not quadrant-symmetric: the front (φ=0) is three times the back (φ=180).
    let front = p.candela(0.3, 0.0);
    assert!((front / p.candela(0.3, PI) - 3.0).abs() < 1e-3);
}

#[test]
fn uplight_1995_crlf_and_multiplier() {
    let f = file("uplight_1995_multiplier.ies");
    assert_eq!(f.format, IesFormat::Lm63_1995);
    assert_eq!(f.symmetry, HorizontalSymmetry::Rotational);
    assert_eq!(f.candela_multiplier, 2.0);
    assert_eq!(f.width, -1.0);
    let p = profile(&f);
    assert_eq!(p.vertical_range_deg(), (90.0, 180.0));
    assert_eq!(p.max_candela(), 2.0 * 159.155);
    assert_eq!(p.candela(PI, 0.0), (2.0f64 * 159.155) as f32);
    // Below the horizon an uplight gives nothing.
    assert_eq!(p.candela(rad(45.0), 0.0), 0.0);
    // Lambertian uplight, 5° steps: 999.365 lm integrated vs 1000, −0.0635 %.
    assert!((rel_diff(&f) + 0.000_635).abs() < 2e-6, "{}", rel_diff(&f));
}

#[test]
fn full_1986_with_tilt_factor() {
    let f = file("full_1986_tilt.ies");
    assert_eq!(f.format, IesFormat::Lm63_1986);
    // The free-text line that starts with "TILT FACTOR" is not the TILT= line.
    assert_eq!(f.keywords.len(), 3);
    assert_eq!(f.keywords[2].key, "");
    assert_eq!(f.tilt_factor(), 0.95);
    assert_eq!(f.symmetry, HorizontalSymmetry::Full);
    let p = profile(&f);
    assert!((p.max_candela() - 145.21 * 0.95).abs() < 1e-9);
    // The source data describe 1000 lm; the tilt factor 0.95 at 0° makes it 950.000 lm
    // integrated, −5.0000 % from declared (the interpolation of this profile is exact).
    assert!((rel_diff(&f) + 0.05).abs() < 2e-6, "{}", rel_diff(&f));
    // Full circle: +Y (φ=90°) brighter than −Y (φ=270°), and φ wraps at 360°.
    assert!(p.candela(0.5, rad(90.0)) > p.candela(0.5, rad(270.0)));
    assert_eq!(p.candela(0.5, 0.0), p.candela(0.5, 2.0 * PI));
    assert_eq!(p.candela(0.5, -0.0001), p.candela(0.5, 2.0 * PI - 0.0001));
}

#[test]
fn grid_angles_give_file_values_exactly() {
    for (name, _) in FILES {
        let f = file(name);
        let p = profile(&f);
        let s = f.candela_scale();
        for (h, &phi) in f.horizontal_deg.iter().enumerate() {
            for (v, &theta) in f.vertical_deg.iter().enumerate() {
                let want = (f.raw_candela(h, v).unwrap() * s) as f32;
                assert_eq!(
                    p.candela(rad(theta), rad(phi)),
                    want,
                    "{name} θ{theta} φ{phi}"
                );
            }
        }
    }
}

#[test]
fn direction_convention() {
    let p = profile(&file("bilateral_2019_lambert.ies"));
    use glam::Vec3;
    // −Z is the beam axis (θ = 0), +X is φ = 0, +Y is φ = 90°.
    assert_eq!(p.candela_toward(-Vec3::Z), p.candela(0.0, 0.0));
    let d = Vec3::new(1.0, 0.0, -1.0);
    assert_eq!(p.candela_toward(d), p.candela(PI / 4.0, 0.0));
    let d = Vec3::new(0.0, 2.0, -2.0);
    assert!((p.candela_toward(d) - p.candela(PI / 4.0, PI / 2.0)).abs() < 1e-3);
    assert_eq!(p.candela_toward(Vec3::Z), 0.0);
    assert_eq!(p.candela_toward(Vec3::ZERO), 0.0);
}

#[test]
fn normalisations() {
    let f = file("lm63_2002_spec_example_typec.ies");
    let peak = IesProfile::new(&f, IesNormalization::Peak).unwrap();
    assert_eq!(peak.max_candela(), 1.0);
    assert_eq!(peak.candela(0.0, 0.0), 1.0);
    let flux = IesProfile::new(&f, IesNormalization::Flux).unwrap();
    assert!((flux.lumens() - 1.0).abs() < 1e-12);
    // An isotropic 100 cd source: exactly 4π · 100 lm, and Flux gives 1/4π cd per lm.
    let iso =
        inline("IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 180\n0\n100 100\n")
            .unwrap();
    let p = IesProfile::new(&iso, IesNormalization::None).unwrap();
    assert!((p.lumens() - 400.0 * std::f64::consts::PI).abs() < 1e-9);
    let p = IesProfile::new(&iso, IesNormalization::Flux).unwrap();
    let quarter_pi = 1.0 / (4.0 * std::f64::consts::PI);
    assert!((p.candela_deg(37.0, 11.0) - quarter_pi).abs() < 1e-12);
    assert!((p.candela(1.0, 2.0) - units::point_cd_from_lm(1.0)).abs() < 1e-7);
}

#[test]
fn bake_table_layout() {
    let p = profile(&file("lm63_2002_spec_example_typec.ies"));
    let t = p.bake_table(8, 9);
    assert_eq!(t.len(), 72);
    for r in 0..9 {
        for c in 0..8 {
            let (theta, phi) = (r as f32 / 8.0 * PI, c as f32 / 8.0 * 2.0 * PI);
            assert!((t[r * 8 + c] - p.candela(theta, phi)).abs() < 0.05);
        }
    }
    assert_eq!(t[0], 100000.0);
    assert!(t[8 * 5..].iter().all(|&v| v == 0.0), "above the horizon");
    assert!(p.bake_table(0, 4).is_empty() && p.bake_table(4, 0).is_empty());
    assert!(p.bake_table(usize::MAX, 2).is_empty());
}

const HEAD: &str = "IESNA:LM-63-2002\n[TEST] x\nTILT=NONE\n";

#[test]
fn multipliers_and_legacy_factor() {
    // Ballast factor 0.5 and candela multiplier 3: 100 → 150.
    let f = inline(&format!(
        "{HEAD}1 1000 3 2 1 1 2 0 0 0\n0.5 1 0\n0 90\n0\n100 50\n"
    ))
    .unwrap();
    assert_eq!(profile(&f).candela(0.0, 0.0), 150.0);
    // LM-63-1986: the second field is the ballast-lamp photometric factor and is applied.
    let body = "free text\nTILT=NONE\n1 1000 1 2 1 1 2 0 0 0\n1 0.8 0\n0 90\n0\n100 50\n";
    assert_eq!(profile(&inline(body).unwrap()).candela(0.0, 0.0), 80.0);
    let f = inline(&format!("IESNA91\n{}", &body[10..])).unwrap();
    assert_eq!(f.format, IesFormat::Lm63_1991);
    assert_eq!(profile(&f).candela(0.0, 0.0), 80.0);
}

#[test]
fn other_symmetries() {
    // 90–270: symmetric about the 90–270 plane, so φ and 180° − φ agree.
    let f = inline(&format!(
        "{HEAD}1 1000 1 2 3 1 2 0 0 0\n1 1 0\n0 90\n90 180 270\n10 0 20 0 30 0\n"
    ))
    .unwrap();
    assert_eq!(f.symmetry, HorizontalSymmetry::Bilateral90To270);
    assert_eq!(f.symmetry.name(), "bilateral");
    let p = profile(&f);
    assert_eq!(p.candela(0.0, rad(180.0)), 20.0);
    assert_eq!(p.candela(0.0, 0.0), 20.0);
    assert!((p.candela(0.0, rad(30.0)) - p.candela(0.0, rad(150.0))).abs() < 1e-4);
    assert!((p.candela(0.0, rad(300.0)) - p.candela(0.0, rad(240.0))).abs() < 1e-4);
    // The unfolded integral equals a direct midpoint integration of `candela`.
    let direct = midpoint_flux(&p, 360, 720);
    assert!(
        (p.lumens() - direct).abs() < 1e-3 * direct,
        "{} {direct}",
        p.lumens()
    );
    // Full with a gap (0, 120, 240): 240 → 360 is interpolated toward the 0° plane.
    let f = inline(&format!(
        "{HEAD}1 1000 1 2 3 1 2 0 0 0\n1 1 0\n0 90\n0 120 240\n10 0 40 0 70 0\n"
    ))
    .unwrap();
    assert_eq!(f.symmetry, HorizontalSymmetry::Full);
    let p = profile(&f);
    assert!((p.candela(0.0, rad(300.0)) - 40.0).abs() < 1e-4);
    let direct = midpoint_flux(&p, 360, 720);
    assert!((p.lumens() - direct).abs() < 1e-3 * direct);
}

/// Brute-force flux by the midpoint rule on a fine (θ, φ) grid.
fn midpoint_flux(p: &IesProfile, n_theta: usize, n_phi: usize) -> f64 {
    let (dt, dp) = (180.0 / n_theta as f64, 360.0 / n_phi as f64);
    let mut sum = 0.0;
    for i in 0..n_theta {
        let t = (i as f64 + 0.5) * dt;
        for j in 0..n_phi {
            sum += p.candela_deg(t, (j as f64 + 0.5) * dp) * t.to_radians().sin();
        }
    }
    sum * dt.to_radians() * dp.to_radians()
}

#[test]
fn file_integrals_match_brute_force() {
    for (name, _) in FILES {
        let p = profile(&file(name));
        let direct = midpoint_flux(&p, 720, 720);
        assert!((p.lumens() - direct).abs() < 1e-4 * direct, "{name}");
    }
}

fn kind(body: &str) -> IesErrorKind {
    inline(body).unwrap_err().kind
}

#[test]
fn refusals_are_clear() {
    let e = inline("IESNA:LM-63-2002\nTILT=lamp.tlt\n1 1000 1 2 1 1 2 0 0 0\n").unwrap_err();
    assert_eq!(e.kind, IesErrorKind::ExternalTilt("lamp.tlt".into()));
    assert_eq!(e.line, Some(2));
    assert!(
        e.to_string()
            .starts_with("inline.ies:2: external tilt file"),
        "{e}"
    );
    let b = format!("{HEAD}1 1000 1 2 1 2 2 0 0 0\n1 1 0\n0 90\n0\n1 1\n");
    assert!(matches!(kind(&b), IesErrorKind::Unsupported(m) if m.contains("type B")));
    let e = inline(&format!(
        "{HEAD}1 1000 1 3 2 1 2 0 0 0\n1 1 0\n0 45 90\n0 90\n1 2 3\n"
    ))
    .unwrap_err();
    assert!(matches!(
        e.kind,
        IesErrorKind::CountMismatch {
            expected: 11,
            found: 8,
            ..
        }
    ));
    assert!(e.to_string().contains("inline.ies:8:"), "{e}");
    let e = inline(&format!(
        "{HEAD}1 1000 1 3 1 1 2 0 0 0\n1 1 0\n0 45 45\n0\n1 2 3\n"
    ))
    .unwrap_err();
    assert!(matches!(
        e.kind,
        IesErrorKind::NotMonotonic { index: 2, .. }
    ));
    assert_eq!(e.line, Some(6));
    let neg = format!("{HEAD}1 1000 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 -2\n");
    assert!(matches!(kind(&neg), IesErrorKind::Invalid { .. }));
    for bad in ["NaN", "inf", "1e999", "12x"] {
        let b = format!("{HEAD}1 1000 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 {bad}\n");
        assert!(matches!(kind(&b), IesErrorKind::NotANumber { .. }), "{bad}");
    }
    let trailing = format!("{HEAD}1 1000 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 2 3\n");
    assert_eq!(kind(&trailing), IesErrorKind::TrailingData(1));
    assert_eq!(
        kind("IESNA:LM-63-2002\n[TEST] x\n"),
        IesErrorKind::MissingTilt
    );
    assert!(matches!(
        kind("IESNA:LM-63-2008\nTILT=NONE\n"),
        IesErrorKind::UnsupportedVersion(_)
    ));
    // Huge header counts are refused before anything is allocated for them.
    let huge = format!("{HEAD}1 1000 1 20000 1 1 2 0 0 0\n1 1 0\n");
    assert!(matches!(kind(&huge), IesErrorKind::TooLarge { .. }));
    let huge = format!("{HEAD}1 1000 1 9000 9000 1 2 0 0 0\n1 1 0\n0\n");
    assert!(matches!(kind(&huge), IesErrorKind::CountMismatch { .. }));
    let lumens = format!("{HEAD}1 0 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 1\n");
    assert!(
        matches!(kind(&lumens), IesErrorKind::Invalid { what, .. } if what == "lumens per lamp")
    );
    let tilt = "IESNA:LM-63-2002\nTILT=INCLUDE\n1 3 0 10 20 1 -1 1\n";
    assert!(matches!(kind(tilt), IesErrorKind::Invalid { .. }));
    let e = IesFile::load(std::path::Path::new("/nonexistent/x.ies")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("/nonexistent/x.ies: cannot read file"),
        "{e}"
    );
}
