//! On-demand readback of the tile light lists (tests, tools): runs the tiled-forward culling
//! pass ([`super::forward::ListCull`], the same shader and inputs the modes use) over the
//! renderer's current depth buffer and reads lists, counts, overflow and depth back, blocking.

use bevy_ecs::world::World;

use crate::camera::ExtractedView;
use crate::light::FrameLights;
use crate::render::Renderer;

use super::cull::{self, GpuTileParams};
use super::forward::ListCull;

/// The tile lists of one frame as the GPU built them.
#[derive(Clone, Debug)]
pub struct TileListsReadback {
    pub size: (u32, u32),
    pub tiles: (u32, u32),
    /// Lights in each tile's list (row-major tiles), ≤ `params.list_capacity`.
    pub counts: Vec<u32>,
    /// `params.list_capacity` slots per tile; the first `counts[t]` are light indices.
    pub lists: Vec<u32>,
    /// (tile, light) pairs dropped because a list was full.
    pub overflow: u32,
    /// The depth buffer the lists were built from (reverse Z, row-major, top row first).
    pub depth: Vec<f32>,
    pub params: GpuTileParams,
    /// View-space culling spheres; entry j is light `params.first_punctual + j`.
    pub spheres: Vec<[f32; 4]>,
}

impl TileListsReadback {
    /// The light indices listed for tile (x, y).
    pub fn tile(&self, x: u32, y: u32) -> &[u32] {
        let t = (y * self.tiles.0 + x) as usize;
        let start = t * self.params.list_capacity as usize;
        &self.lists[start..start + self.counts[t] as usize]
    }
}

/// Culls the lights of `world`'s current `FrameLights`/`ExtractedView` against the depth buffer
/// `renderer` left (render a frame first, e.g. in `TiledForward`), and reads the result back.
pub fn debug_read_tile_lists(
    renderer: &Renderer,
    world: &World,
) -> Result<TileListsReadback, String> {
    let (device, queue) = (&renderer.device, &renderer.queue);
    let targets = renderer.targets.as_ref().ok_or("nothing rendered yet")?;
    let view = world
        .get_resource::<ExtractedView>()
        .ok_or("no ExtractedView")?;
    // World space, like `view` (packed at the world origin).
    let lights = &crate::render::prepare::pack_lights(
        &world
            .get_resource::<FrameLights>()
            .ok_or("no FrameLights")?
            .lights,
        glam::DVec3::ZERO,
    );
    let mut cull = ListCull::new(device);
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("tile lists readback"),
    });
    let source = super::forward::CullSource {
        device,
        queue,
        view,
        lights,
        depth: &targets.depth,
    };
    cull.record_outside_frame(source, &mut encoder);
    let (lists, _) = cull.lists().ok_or("no lists")?;
    let map = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
    let staging = |src: &wgpu::Buffer, encoder: &mut wgpu::CommandEncoder| {
        let dst = cull::buffer(device, "tile readback", src.size(), map);
        encoder.copy_buffer_to_buffer(src, 0, &dst, 0, src.size());
        dst
    };
    let counts = staging(&lists.counts, &mut encoder);
    let list_data = staging(&lists.lists, &mut encoder);
    let overflow = staging(&cull.culler.overflow.buffer, &mut encoder);
    let (w, h) = targets.size;
    let padded =
        (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let depth = cull::buffer(device, "depth readback", (padded * h) as u64, map);
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &targets.depth,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::DepthOnly,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &depth,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        targets.depth.size(),
    );
    queue.submit([encoder.finish()]);
    let u32s = |b: Vec<u8>| bytemuck::pod_collect_to_vec::<u8, u32>(&b);
    let depth_bytes = crate::render::readback::read_buffer(device, &depth)?;
    let depth = depth_bytes
        .chunks(padded as usize)
        .flat_map(|row| bytemuck::pod_collect_to_vec::<u8, f32>(&row[..(w * 4) as usize]))
        .collect();
    Ok(TileListsReadback {
        size: targets.size,
        tiles: lists.tiles,
        counts: u32s(crate::render::readback::read_buffer(device, &counts)?),
        lists: u32s(crate::render::readback::read_buffer(device, &list_data)?),
        overflow: u32s(crate::render::readback::read_buffer(device, &overflow)?)[0],
        depth,
        params: cull::tile_params(view, lights, targets.size),
        spheres: cull::cull_spheres(lights, view.view_from_world),
    })
}
