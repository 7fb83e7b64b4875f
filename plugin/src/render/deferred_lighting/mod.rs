//! Placeholder: this mode is being written. Until then it records nothing.

use crate::render::frame::{FrameCtx, SharedLayouts};

pub struct DeferredLightingMode;

impl DeferredLightingMode {
    pub fn new(_device: &wgpu::Device, _layouts: &SharedLayouts) -> Self {
        Self
    }

    pub fn record(&mut self, _ctx: &mut FrameCtx, _encoder: &mut wgpu::CommandEncoder) {}
}
