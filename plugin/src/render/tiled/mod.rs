//! Placeholder: these modes are being written. Until then they record nothing.

use crate::render::frame::{FrameCtx, SharedLayouts};

pub struct TiledForwardMode;

impl TiledForwardMode {
    pub fn new(_device: &wgpu::Device, _layouts: &SharedLayouts) -> Self {
        Self
    }

    pub fn record(&mut self, _ctx: &mut FrameCtx, _encoder: &mut wgpu::CommandEncoder) {}
}

pub struct TiledDeferredMode;

impl TiledDeferredMode {
    pub fn new(_device: &wgpu::Device, _layouts: &SharedLayouts) -> Self {
        Self
    }

    pub fn record(&mut self, _ctx: &mut FrameCtx, _encoder: &mut wgpu::CommandEncoder) {}
}
