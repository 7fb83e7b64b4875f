//! The cross-crate integration tests, one module per topic, linked into one binary.
//!
//! Each module's own `//!` says what it checks and against what; shared helpers live in
//! the `antumbra_tests` library (`common/mod.rs`).

mod analytic;
mod shading_mirror;
mod ibl_mirror;
mod environment_specular;
mod golden;
mod accuracy;
mod modes;
mod tiled_oracle;
mod shadows;
mod shaping;
mod robust;
mod material_maps;
