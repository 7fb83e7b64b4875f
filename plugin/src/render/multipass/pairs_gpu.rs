//! The multi-pass mode's (draw, light) pair list on the GPU: rebuilt from the frame's draws
//! and lights when either changed, sorted by accumulator then draw, uploaded into a storage
//! buffer that grows in powers of two (the bind group is remade with it).
//!
//! Consumes `FrameCtx` (draws, lights, meshes, the change flags); produces
//! `ForwardMultiPassMode::pairs` and its buffer. The pairs themselves come from the pure
//! functions in [`super::pairs`].

use glam::Mat4;

use super::{ForwardMultiPassMode, pairs};
use crate::render::frame::FrameCtx;

pub(super) fn pairs_buffer(device: &wgpu::Device, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("multipass pairs"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl ForwardMultiPassMode {
    /// The prepare step of this mode (`Modes::prepare`, before any pass is recorded):
    /// rebuilds and uploads the (draw, light) pairs when lights or draws changed.
    pub fn prepare(&mut self, ctx: &FrameCtx) {
        let input = ctx.input;
        if self.built && !input.lights_changed && !input.draws_changed {
            return;
        }
        let store = input.meshes.store_id();
        let bounds: Vec<_> = input
            .draws
            .items
            .iter()
            .zip(&ctx.prepared.draws)
            .map(|(item, gpu)| {
                let local = match self.aabbs.get(&(store, item.mesh)) {
                    Some(b) => *b,
                    None => {
                        let mesh = input
                            .meshes
                            .get(item.mesh)
                            .filter(|m| !m.indices.is_empty())?;
                        let b = mesh.aabb();
                        self.aabbs.insert((store, item.mesh), b);
                        b
                    }
                };
                Some(pairs::world_aabb(
                    &Mat4::from_cols_array_2d(&gpu.world_from_local),
                    local,
                ))
            })
            .collect();
        self.pairs = pairs::object_light_pairs(&bounds, &ctx.prepared.lights);
        self.pairs
            .sort_by_key(|&[draw, light]| (light as usize % self.slots, draw, light));
        let bytes = (self.pairs.len() * 8) as u64;
        if bytes > self.pairs_buffer.size() {
            self.pairs_buffer = pairs_buffer(ctx.device, bytes.next_power_of_two());
            self.group = Self::make_group(ctx.device, &self.layout, &self.pairs_buffer);
        }
        if !self.pairs.is_empty() {
            ctx.queue
                .write_buffer(&self.pairs_buffer, 0, bytemuck::cast_slice(&self.pairs));
        }
        self.built = true;
    }
}
