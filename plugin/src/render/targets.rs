//! Size-dependent render targets: the HDR colour target and the reverse-Z depth buffer, plus
//! their multisampled twins when MSAA is on.
//!
//! Consumes a size and a sample count; produces textures recreated only when either changes.
//! Formats: HDR `Rgba16Float` (8 B/px, holds exposed radiance, clamped to the f16 range),
//! depth `Depth32Float` (4 B/px, reverse Z: cleared to 0, `Greater` passes). With
//! `samples` = 4 (`Renderer::set_msaa`), the forward pass of an MSAA-capable mode draws into
//! `msaa` (4 × 12 B/px = 48 B/px more, 24.9 MB at 960×540) and resolves colour into `hdr`;
//! the single-sample depth buffer is then not written (depth is not resolved). The
//! multisampled depth is also `TEXTURE_BINDING`: tiled forward's tile cull reads its samples.

pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A single-sample 2D `RENDER_ATTACHMENT | TEXTURE_BINDING` texture of `size` and its view: the
/// one helper for the targets passes write and later passes sample (the deferred G-buffers,
/// the moment atlas and its scratch, the ray-trace stage's depth and surface targets).
pub(crate) fn sampled_target(
    device: &wgpu::Device,
    label: &str,
    size: [u32; 2],
    format: wgpu::TextureFormat,
) -> (wgpu::Texture, wgpu::TextureView) {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    (texture, view)
}

/// A 1×1 `RENDER_ATTACHMENT` view of `format` with `samples` samples: the scratch target of a
/// warm draw (`sky::SkyPass::warm_draw`, `shadow::warm_draw`), never read.
pub(crate) fn scratch_target(
    device: &wgpu::Device,
    label: &str,
    format: wgpu::TextureFormat,
    samples: u32,
) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&Default::default())
}

/// A depth attachment cleared to the far plane (0, reverse Z) and discarded: a warm draw's.
pub(crate) fn discarded_depth(
    view: &wgpu::TextureView,
) -> wgpu::RenderPassDepthStencilAttachment<'_> {
    wgpu::RenderPassDepthStencilAttachment {
        view,
        depth_ops: Some(wgpu::Operations {
            load: wgpu::LoadOp::Clear(0.0),
            store: wgpu::StoreOp::Discard,
        }),
        stencil_ops: None,
    }
}

/// The multisampled colour and depth attachments.
pub struct MsaaTargets {
    pub samples: u32,
    pub hdr_view: wgpu::TextureView,
    pub depth: wgpu::Texture,
    pub depth_view: wgpu::TextureView,
}

pub struct Targets {
    pub size: (u32, u32),
    pub hdr: wgpu::Texture,
    pub hdr_view: wgpu::TextureView,
    pub depth: wgpu::Texture,
    pub depth_view: wgpu::TextureView,
    /// Present when the renderer's MSAA sample count is above 1.
    pub msaa: Option<MsaaTargets>,
}

impl Targets {
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        Self::with_samples(device, width, height, 1)
    }

    pub fn with_samples(device: &wgpu::Device, width: u32, height: u32, samples: u32) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        let make = |label, format, usage, sample_count| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC;
        // Compute-shaded modes (tiled deferred) may write the HDR target as a storage texture.
        let hdr_usage =
            usage | wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_DST;
        let hdr = make("antumbra hdr target", HDR_FORMAT, hdr_usage, 1);
        let depth = make("antumbra depth", DEPTH_FORMAT, usage, 1);
        let msaa = (samples > 1).then(|| {
            let rt = wgpu::TextureUsages::RENDER_ATTACHMENT;
            let view = |t: wgpu::Texture| t.create_view(&Default::default());
            let depth_usage = rt | wgpu::TextureUsages::TEXTURE_BINDING;
            let depth = make("antumbra msaa depth", DEPTH_FORMAT, depth_usage, samples);
            MsaaTargets {
                samples,
                hdr_view: view(make("antumbra msaa hdr", HDR_FORMAT, rt, samples)),
                depth_view: depth.create_view(&Default::default()),
                depth,
            }
        });
        Self {
            size: (width, height),
            hdr_view: hdr.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            hdr,
            depth,
            msaa,
        }
    }

    /// The MSAA sample count of the targets (1 without MSAA).
    pub fn samples(&self) -> u32 {
        self.msaa.as_ref().map_or(1, |m| m.samples)
    }
}
