//! What a render mode binds to sample shadows, and which shadow permutation it builds.
//!
//! Consumes the shadow stage's bind groups and this frame's technique summary (every shadowed
//! light PCF or hard, kernels ≤ 3, deferred lookups allowed); produces the frame's shadow
//! `ShaderDefs` (the lean builds only when every light allows them, so a frame that needs the
//! general build never gets a lean pipeline) and the two `set_bind_group` calls every shadowed
//! pass makes.

use super::{
    FEATURES_ALL, FEATURES_ALL_DEFER, FEATURES_PCF_ONLY, FEATURES_PCF_ONLY_DEFER, FEATURES_PCF3,
    FEATURES_PCF3_DEFER, GROUP,
};
use crate::render::shaders::ShaderDefs;

/// The frame's shadow shader features (`FrameCtx::shadow_defs`), known from
/// `ShadowStage::prepare` on, so a mode chooses its pipeline variants before any pass records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShadowDefs {
    /// [`ShadowBindings::features`].
    pub features: ShaderDefs,
    /// [`ShadowBindings::light_loop_features`].
    pub light_loop: ShaderDefs,
}

/// What a mode binds to sample shadows (`FrameCtx::shadow`, set when the frame has them).
#[derive(Clone, Copy)]
pub struct ShadowBindings<'a> {
    /// Bind group 3 (`shadow.inc.wgsl`).
    pub group: &'a wgpu::BindGroup,
    /// A 1×1 material group for group 1 of untextured shadowed pipelines.
    pub material_placeholder: &'a wgpu::BindGroup,
    /// Every shadowed light is `Hard` or `Pcf` this frame.
    pub pcf_only: bool,
    /// With `pcf_only`: every PCF kernel is ≤ 3.
    pub pcf3: bool,
    /// Forward and Clustered may defer the lookups ([`DEFER_FEATURE`](super::DEFER_FEATURE))
    /// this frame.
    pub defer: bool,
}

impl ShadowBindings<'_> {
    /// The shader features of this frame's shadowed permutation: [`FEATURE`](super::FEATURE), plus
    /// [`PCF_ONLY_FEATURE`](super::PCF_ONLY_FEATURE) when no light needs the moment or PCSS paths (a mode that keys its
    /// pipelines by these gets the faster shader; one that only adds `FEATURE` stays correct).
    pub fn features(&self) -> ShaderDefs {
        match (self.pcf_only, self.pcf3) {
            (true, true) => FEATURES_PCF3,
            (true, false) => FEATURES_PCF_ONLY,
            _ => FEATURES_ALL,
        }
    }

    /// [`ShadowBindings::features`] plus [`DEFER_FEATURE`](super::DEFER_FEATURE) when the frame allows it: for
    /// shaders with Forward's light loop over every light (forward.wgsl) and Clustered's over
    /// each cluster's list (clustered.wgsl; their opaque passes only).
    pub fn light_loop_features(&self) -> ShaderDefs {
        match (self.pcf_only, self.pcf3, self.defer) {
            (true, true, true) => FEATURES_PCF3_DEFER,
            (true, false, true) => FEATURES_PCF_ONLY_DEFER,
            (false, _, true) => FEATURES_ALL_DEFER,
            _ => self.features(),
        }
    }

    /// Binds the placeholder material group at 1 and the sampling group at 3.
    pub fn bind(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_bind_group(1, self.material_placeholder, &[]);
        pass.set_bind_group(GROUP, self.group, &[]);
    }
}
