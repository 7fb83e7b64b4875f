//! The techniques by name, for tools (`example_game compare --technique NAME`, benches): one
//! row per name with the settings it stands for. Adding a technique to the tools is one row.
//!
//! Consumes a name; produces a `ShadowTechnique` or an error listing every valid name.
//! Invariant: each row's name is its technique's `ShadowTechnique::name()` (unit-tested), so
//! what a tool prints reads back.

use super::{PlanarMode, ShadowTechnique};

/// `(name, technique)`, in the order tools list them. Parameters are the defaults the
/// benchmarks picked (docs/shadows.md) or the inspector starts with.
pub const TECHNIQUES_BY_NAME: &[(&str, ShadowTechnique)] = &[
    ("hard", ShadowTechnique::Hard),
    ("pcf", ShadowTechnique::Pcf { kernel: 3 }),
    (
        "vsm",
        ShadowTechnique::Vsm {
            blur_radius: 2,
            bleed_reduction: 0.2,
        },
    ),
    ("esm", ShadowTechnique::Esm { exponent: 40.0 }),
    (
        "evsm",
        ShadowTechnique::Evsm {
            exponents: [40.0, 5.0],
            format: super::MomentFormat::F32,
        },
    ),
    ("msm", ShadowTechnique::Msm { moment_bias: 3e-5 }),
    (
        "pcss",
        ShadowTechnique::Pcss {
            light_size: 0.0,
            blocker_samples: 16,
            filter_samples: 16,
            max_penumbra_texels: 16,
        },
    ),
    ("mask", ShadowTechnique::ScreenMask),
    (
        "planar",
        ShadowTechnique::Planar {
            mode: PlanarMode::Correct,
        },
    ),
    (
        "planar-cheap",
        ShadowTechnique::Planar {
            mode: PlanarMode::Cheap { opacity: 0.75 },
        },
    ),
    ("volume", ShadowTechnique::Volume),
    (
        "raytraced",
        ShadowTechnique::Raytraced {
            rays: 1,
            denoise: false,
        },
    ),
];

/// The technique named `name` (case-insensitive), or an error naming the valid ones.
pub fn technique_by_name(name: &str) -> Result<ShadowTechnique, String> {
    TECHNIQUES_BY_NAME
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name.trim()))
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            let names: Vec<&str> = TECHNIQUES_BY_NAME.iter().map(|(n, _)| *n).collect();
            format!(
                "unknown shadow technique {name:?}; valid: {}",
                names.join(", ")
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_is_valid_and_named_as_its_technique() {
        for (name, t) in TECHNIQUES_BY_NAME {
            assert_eq!(t.name(), *name);
            t.validate().unwrap();
            assert_eq!(technique_by_name(name).unwrap(), *t);
        }
        assert_eq!(
            technique_by_name(" PCF ").unwrap(),
            ShadowTechnique::Pcf { kernel: 3 }
        );
    }

    #[test]
    fn unknown_names_list_the_valid_ones() {
        let e = technique_by_name("shadowvolumes").unwrap_err();
        assert!(e.contains("\"shadowvolumes\""), "{e}");
        assert!(
            e.contains("hard, pcf, vsm, esm, evsm, msm, pcss, mask, planar"),
            "{e}"
        );
    }
}
