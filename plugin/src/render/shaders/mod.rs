//! The embedded WGSL sources and permutation composition.
//!
//! Consumes a top-level shader and a [`ShaderDefs`] set; produces a [`ShaderSpec`] whose
//! module naga_oil composes from the shared modules (see [`compose`](mod@compose)). Every
//! shader and module is compiled into the binary, so renderers need no asset files at run time.

pub mod compose;
mod defs;
#[cfg(test)]
mod defs_tests;

pub use defs::ShaderDefs;

pub const DEPTH_PREPASS: &str = include_str!("depth_prepass.wgsl");
pub const FORWARD: &str = include_str!("../forward/forward.wgsl");
pub const TONEMAP: &str = include_str!("../tonemap/tonemap.wgsl");
pub const SHADOW_PASS: &str = include_str!("../shadow/shadow_pass.wgsl");
pub const SKY: &str = include_str!("../sky.wgsl");

pub use compose::{ShaderSpec, compose};
