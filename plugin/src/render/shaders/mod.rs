//! The embedded WGSL sources and permutation composition.
//!
//! Consumes a shader name and a [`ShaderDefs`] set; produces preprocessed WGSL (see
//! [`super::preprocess`]). Every shader and include is compiled into the binary, so renderers
//! need no asset files at run time.

mod defs;
#[cfg(test)]
mod defs_tests;

pub use defs::ShaderDefs;

pub const TYPES: &str = include_str!("types.inc.wgsl");
pub const LIGHTING: &str = include_str!("lighting.inc.wgsl");
pub const TONEMAP_INC: &str = include_str!("../tonemap/tonemap.inc.wgsl");
pub const MESH: &str = include_str!("mesh.inc.wgsl");
pub const LIGHT_LOOP: &str = include_str!("light_loop.inc.wgsl");
pub const DEPTH_PREPASS: &str = include_str!("depth_prepass.wgsl");
pub const FORWARD: &str = include_str!("../forward/forward.wgsl");
pub const TONEMAP: &str = include_str!("../tonemap/tonemap.wgsl");
pub const SHADOW_TYPES: &str = include_str!("shadow_types.inc.wgsl");
pub const SHADOW_INC: &str = include_str!("shadow.inc.wgsl");
pub const SHADOW_PASS: &str = include_str!("../shadow/shadow_pass.wgsl");
pub const SHAPING_INC: &str = include_str!("../shaping/shaping.inc.wgsl");
pub const IBL_INC: &str = include_str!("ibl.inc.wgsl");
pub const SKY: &str = include_str!("../sky.wgsl");

/// Include files by the name used in `#include "…"`.
pub fn include(name: &str) -> Option<&'static str> {
    match name {
        "types.inc.wgsl" => Some(TYPES),
        "lighting.inc.wgsl" => Some(LIGHTING),
        "tonemap.inc.wgsl" => Some(TONEMAP_INC),
        "mesh.inc.wgsl" => Some(MESH),
        "light_loop.inc.wgsl" => Some(LIGHT_LOOP),
        "shadow_types.inc.wgsl" => Some(SHADOW_TYPES),
        "shadow.inc.wgsl" => Some(SHADOW_INC),
        "shaping.inc.wgsl" => Some(SHAPING_INC),
        "ibl.inc.wgsl" => Some(IBL_INC),
        _ => None,
    }
}

/// Preprocesses `source` with `features`. The sources are ours, so failure is a bug: it
/// panics with the reason (and the naga tests catch it in `cargo test`).
pub fn compose(source: &str, features: ShaderDefs) -> String {
    super::preprocess::preprocess(source, features, &include)
        .unwrap_or_else(|e| panic!("shader preprocess: {e}"))
}
