//! Size-dependent render targets: the HDR colour target and the reverse-Z depth buffer.
//!
//! Consumes a size; produces textures recreated only when the size changes.
//! Formats: HDR `Rgba16Float` (8 B/px, holds exposed radiance, clamped to the f16 range),
//! depth `Depth32Float` (4 B/px, reverse Z: cleared to 0, `Greater` passes).

pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

pub struct Targets {
    pub size: (u32, u32),
    pub hdr: wgpu::Texture,
    pub hdr_view: wgpu::TextureView,
    pub depth: wgpu::Texture,
    pub depth_view: wgpu::TextureView,
}

impl Targets {
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        let make = |label, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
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
        let hdr = make("antumbra hdr target", HDR_FORMAT, hdr_usage);
        let depth = make("antumbra depth", DEPTH_FORMAT, usage);
        Self {
            size: (width, height),
            hdr_view: hdr.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            hdr,
            depth,
        }
    }
}
