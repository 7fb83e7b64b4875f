//! The cross-crate integration tests, one module per topic, linked into one binary.
//!
//! Each module's own `//!` says what it checks and against what; shared helpers live in
//! the `antumbra_tests` library (`common/mod.rs`).

mod accuracy;
mod analytic;
mod area_lights;
mod area_mirror;
mod environment_specular;
mod features;
mod first_use;
mod golden;
mod ibl_mirror;
mod material_maps;
mod modes;
mod robust;
mod shading_mirror;
mod shadows;
mod shaping;
mod tiled_oracle;
mod views;
