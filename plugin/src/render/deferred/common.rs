//! Small helpers both deferred modes use: pipeline keys, screen-sized targets, attachments.
//!
//! Consumes the frame context; produces wgpu descriptors. No state.

use crate::light::LightKinds;
use crate::render::frame::FrameCtx;
use crate::render::stages;

/// `name[FEATURE,…]` (+`+shadows`) for `FrameStats::pipeline_key`.
pub(crate) fn pipeline_key(name: &str, kinds: LightKinds, shadows: bool) -> String {
    let suffix = if shadows { "+shadows" } else { "" };
    format!("{name}[{}]{suffix}", stages::light_features(kinds).label())
}

/// A `TEXTURE_BINDING` render target of the current size (`targets::sampled_target`).
pub(crate) fn screen_texture(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
) -> (wgpu::Texture, wgpu::TextureView) {
    crate::render::targets::sampled_target(device, label, [width, height], format)
}

/// Screen-sized targets ([`screen_texture`]) of the current size, one per (label, format).
pub(crate) fn screen_views<const N: usize>(
    ctx: &FrameCtx,
    targets: [(&str, wgpu::TextureFormat); N],
) -> [wgpu::TextureView; N] {
    targets.map(|(label, format)| screen_texture(ctx.device, label, ctx.size(), format).1)
}

/// A bind group whose binding `i` is the texture view `views[i]`.
pub(crate) fn views_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    views: &[&wgpu::TextureView],
) -> wgpu::BindGroup {
    let entries: Vec<_> = views
        .iter()
        .enumerate()
        .map(|(i, view)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: wgpu::BindingResource::TextureView(view),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

/// Bind group layout entry for a texture read with `textureLoad` in the fragment stage.
pub(crate) fn load_entry(
    binding: u32,
    sample_type: wgpu::TextureSampleType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// The shared depth buffer as a read-only attachment: depth tests still run, and the same
/// texture may be bound for `textureLoad` in the pass (both are read-only uses).
pub(crate) fn read_only_depth<'a>(
    ctx: &FrameCtx<'a>,
) -> wgpu::RenderPassDepthStencilAttachment<'a> {
    wgpu::RenderPassDepthStencilAttachment {
        view: &ctx.targets.depth_view,
        depth_ops: None,
        stencil_ops: None,
    }
}

/// An additively blended colour target.
pub(crate) fn additive(format: wgpu::TextureFormat) -> Option<wgpu::ColorTargetState> {
    Some(wgpu::ColorTargetState {
        format,
        blend: Some(stages::ADDITIVE),
        write_mask: wgpu::ColorWrites::ALL,
    })
}

/// A colour attachment cleared to transparent black.
pub(crate) fn cleared(view: &wgpu::TextureView) -> wgpu::RenderPassColorAttachment<'_> {
    wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
            store: wgpu::StoreOp::Store,
        },
    }
}

/// A colour attachment that keeps its contents.
pub(crate) fn loaded(view: &wgpu::TextureView) -> wgpu::RenderPassColorAttachment<'_> {
    wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: wgpu::LoadOp::Load,
            store: wgpu::StoreOp::Store,
        },
    }
}
