//! Unit tests of the shadow components: defaults, validation and technique names.

use super::*;

#[test]
fn defaults_are_valid() {
    ShadowSettings::default().validate().unwrap();
    for t in [
        ShadowTechnique::Hard,
        ShadowTechnique::Pcf { kernel: 5 },
        ShadowTechnique::Vsm {
            blur_radius: 2,
            bleed_reduction: 0.3,
        },
        ShadowTechnique::Esm { exponent: 80.0 },
        ShadowTechnique::Evsm {
            exponents: [40.0, 5.0],
            format: MomentFormat::F32,
        },
        ShadowTechnique::Msm { moment_bias: 3e-5 },
        ShadowTechnique::Pcss {
            light_size: 0.0,
            blocker_samples: 16,
            filter_samples: 16,
            max_penumbra_texels: 8,
        },
        ShadowTechnique::ScreenMask,
        ShadowTechnique::Planar {
            mode: PlanarMode::Correct,
        },
        ShadowTechnique::Planar {
            mode: PlanarMode::Cheap { opacity: 0.75 },
        },
        ShadowTechnique::Volume,
        ShadowTechnique::Raytraced {
            rays: 1,
            denoise: false,
        },
        ShadowTechnique::Raytraced {
            rays: 16,
            denoise: true,
        },
    ] {
        t.validate().unwrap();
    }
}

#[test]
fn bad_values_are_refused() {
    let mut s = ShadowSettings::default();
    s.bias.constant = f32::NAN;
    assert_eq!(s.validate().unwrap_err().field, "bias.constant");
    let mut s = ShadowSettings::default();
    s.cascades.count = 5;
    assert_eq!(s.validate().unwrap_err().field, "cascades.count");
    assert!(ShadowTechnique::Pcf { kernel: 4 }.validate().is_err());
    assert!(
        ShadowTechnique::Vsm {
            blur_radius: 1,
            bleed_reduction: 1.0
        }
        .validate()
        .is_err()
    );
    assert!(
        ShadowTechnique::Evsm {
            exponents: [-1.0, 2.0],
            format: MomentFormat::F32
        }
        .validate()
        .is_err()
    );
}

#[test]
fn evsm_exponents_clamp_to_format() {
    for (format, max) in [(MomentFormat::F32, 42.0), (MomentFormat::F16, 5.54)] {
        let t = ShadowTechnique::Evsm {
            exponents: [100.0, 3.0],
            format,
        }
        .clamped();
        let ShadowTechnique::Evsm { exponents, .. } = t else {
            unreachable!()
        };
        assert_eq!(exponents, [max, 3.0f32.min(max)]);
        // The clamped warp squared stays finite in the format (d ∈ [-1, 1]).
        let top = (2.0 * max as f64).exp();
        let limit = if format == MomentFormat::F16 {
            65504.0
        } else {
            f32::MAX as f64
        };
        assert!(top < limit, "{format:?}");
    }
}
