//! Typed shader definitions: the one table of the names that `#ifdef NAME` / `#ifndef NAME`
//! lines of the embedded WGSL test (composed by naga_oil, see [`super::compose`]).
//!
//! Consumes nothing; produces [`ShaderDefs`], a bit set with one flag per definition whose
//! Rust name *is* its WGSL name (bitflags' name table: [`ShaderDefs::from_name`],
//! [`ShaderDefs::names`]). Invariants: the def map naga_oil composes with is built only from
//! these flags (`ShaderSpec::def_map`); naga_oil takes an unknown `#ifdef` name as absent, so
//! the `every_shader_def_name_is_known_and_every_def_is_used` test scans every embedded source
//! and fails on a name that is not here (a typo) and on a def no shader tests. Permutation keys
//! are `ShaderDefs` values, so two equal sets are one pipeline.

bitflags::bitflags! {
    /// A permutation's enabled shader definitions.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
    pub struct ShaderDefs: u64 {
        // Light kinds present (`stages::light_features`).
        const AMBIENT = 1 << 0;
        const LIGHT_DIRECTIONAL = 1 << 1;
        const LIGHT_POINT = 1 << 2;
        const LIGHT_SPOT = 1 << 3;
        /// Clustered: point or spot lights present (the cluster lists are read).
        const PUNCTUAL = 1 << 4;
        // Light shaping and the unlit term (`shaping::features`).
        const LIGHT_SHAPING = 1 << 5;
        const IES = 1 << 6;
        const COOKIES = 1 << 7;
        const COOKIE_TILED = 1 << 8;
        const COOKIE_PROJECTED = 1 << 9;
        const COOKIE_CUBE = 1 << 10;
        const ENVIRONMENT = 1 << 11;
        const ENV_SH9 = 1 << 12;
        const ENV_MAP = 1 << 13;
        const ENV_AMBIENT = 1 << 14;
        const IRRADIANCE_VOLUME = 1 << 15;
        const DIFFUSE_GI = 1 << 16;
        const SHAPING_ANY = 1 << 17;
        // Materials and passes.
        const BASE_COLOR_TEXTURE = 1 << 18;
        const TRANSPARENT = 1 << 19;
        // Shadows (`render::shadow`).
        const SHADOWS = 1 << 20;
        const SHADOW_PCF_ONLY = 1 << 21;
        const SHADOW_PCF3 = 1 << 22;
        const SHADOW_DEFER = 1 << 23;
        // Instrumented permutations (`stages::Instrument`, `stages::early_depth_for`).
        const COUNT_EVALS = 1 << 24;
        const FORCE_EARLY_DEPTH = 1 << 25;
        const DEBUG_HEATMAP = 1 << 26;
        // Deferred G-buffer debug views (`deferred::debug`).
        const DEBUG_DEPTH = 1 << 27;
        const DEBUG_NORMAL = 1 << 28;
        const DEBUG_BASE_COLOR = 1 << 29;
        const DEBUG_METALLIC_ROUGHNESS = 1 << 30;
        /// DeferredLighting's thin G-buffer.
        const THIN = 1 << 31;
        // Tiled light culling (`tiled::cull`).
        const TILE_LISTS = 1 << 32;
        const TRANSPARENT_BOUNDS = 1 << 33;
        const MSAA_DEPTH = 1 << 34;
        /// Multi-pass resolve of per-sample accumulators.
        const MSAA = 1 << 35;
        /// Tonemap writes sRGB-encoded values (non-sRGB swapchain).
        const SRGB_ENCODE = 1 << 36;
        /// Deferred without the remainder target (`render::workarounds`: blends round).
        const NO_REMAINDER = 1 << 37;
        /// Rectangle or disk lights present (`shading::area`'s LTC mirror, the LTC table).
        const AREA_LIGHTS = 1 << 38;
    }
}

impl ShaderDefs {
    /// The WGSL names of the enabled definitions, sorted (the order pipeline labels and
    /// `FrameStats::pipeline_key` show).
    pub fn names(self) -> Vec<&'static str> {
        let mut names: Vec<&'static str> = self.iter_names().map(|(name, _)| name).collect();
        names.sort_unstable();
        names
    }

    /// [`ShaderDefs::names`] joined by commas.
    pub fn label(self) -> String {
        self.names().join(",")
    }

    /// This set plus `other` when `on`.
    pub fn with_if(self, other: ShaderDefs, on: bool) -> ShaderDefs {
        if on { self | other } else { self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_sort() {
        for (name, def) in ShaderDefs::all().iter_names() {
            assert_eq!(ShaderDefs::from_name(name), Some(def));
        }
        assert_eq!(ShaderDefs::from_name("SHADOW"), None);
        let f = ShaderDefs::SHADOWS | ShaderDefs::AMBIENT | ShaderDefs::LIGHT_SPOT;
        assert_eq!(f.label(), "AMBIENT,LIGHT_SPOT,SHADOWS");
    }
}
