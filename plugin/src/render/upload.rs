//! Per-frame GPU buffers: view uniform, light list and draw constants.
//!
//! Consumes `FrameInput`; produces one bind group (group 0). Storage buffers grow by powers of
//! two and are rewritten only when their source resource changed, so a static scene uploads
//! lights and draws once.

use crate::gpu_types::{GpuDraw, GpuLight, GpuView};
use crate::render::FrameInput;
use crate::render::shaping::ShapingGpu;

pub struct FrameBuffers {
    view: wgpu::Buffer,
    lights: wgpu::Buffer,
    draws: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Set when buffers were reallocated (their contents are gone).
    stale: bool,
}

fn storage(device: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl FrameBuffers {
    pub fn new(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, shaping: &ShapingGpu) -> Self {
        let view = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("antumbra view uniform"),
            size: std::mem::size_of::<GpuView>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let lights = storage(
            device,
            "antumbra lights",
            64 * std::mem::size_of::<GpuLight>() as u64,
        );
        let draws = storage(
            device,
            "antumbra draws",
            64 * std::mem::size_of::<GpuDraw>() as u64,
        );
        let bind_group = Self::make_group(device, layout, &view, &lights, &draws, shaping);
        Self {
            view,
            lights,
            draws,
            bind_group,
            stale: true,
        }
    }

    fn make_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        view: &wgpu::Buffer,
        lights: &wgpu::Buffer,
        draws: &wgpu::Buffer,
        shaping: &ShapingGpu,
    ) -> wgpu::BindGroup {
        let mut entries = vec![
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: view.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: lights.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: draws.as_entire_binding(),
                },
            ];
        entries.extend(shaping.entries());
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("antumbra frame bind group"),
            layout,
            entries: &entries,
        })
    }

    /// True until the first upload (buffers hold nothing yet).
    pub fn is_stale(&self) -> bool {
        self.stale
    }

    pub fn bind_group(&self) -> &wgpu::BindGroup {
        &self.bind_group
    }

    /// Writes this frame's data; returns whether the light list was uploaded.
    /// `shaping_replaced`: a shaping resource was reallocated (the bind group is rebuilt).
    #[allow(clippy::too_many_arguments)]
    pub fn upload(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        input: &FrameInput,
        size: (u32, u32),
        shaping: &ShapingGpu,
        shaping_replaced: bool,
    ) -> bool {
        let light_bytes = std::mem::size_of_val(input.lights.lights.as_slice()) as u64;
        let draw_bytes = (input.draws.items.len() * std::mem::size_of::<GpuDraw>()) as u64;
        let mut regroup = shaping_replaced;
        if light_bytes > self.lights.size() {
            self.lights = storage(device, "antumbra lights", light_bytes.next_power_of_two());
            regroup = true;
        }
        if draw_bytes > self.draws.size() {
            self.draws = storage(device, "antumbra draws", draw_bytes.next_power_of_two());
            regroup = true;
        }
        if regroup {
            self.bind_group =
                Self::make_group(device, layout, &self.view, &self.lights, &self.draws, shaping);
            self.stale = true;
        }
        let v = input.view;
        let (w, h) = (size.0.max(1) as f32, size.1.max(1) as f32);
        let gpu_view = GpuView {
            clip_from_world: v.clip_from_world.to_cols_array_2d(),
            world_from_clip: v.clip_from_world.inverse().to_cols_array_2d(),
            camera_position: v.position.to_array(),
            exposure: v.exposure,
            ambient: input.lights.ambient_nits.to_array(),
            light_count: input.lights.lights.len() as u32,
            viewport: [w, h, 1.0 / w, 1.0 / h],
        };
        queue.write_buffer(&self.view, 0, bytemuck::bytes_of(&gpu_view));
        let upload_lights = (input.lights_changed || self.stale) && !input.lights.lights.is_empty();
        if upload_lights {
            queue.write_buffer(&self.lights, 0, bytemuck::cast_slice(&input.lights.lights));
        }
        if (input.draws_changed || self.stale) && !input.draws.items.is_empty() {
            let draws: Vec<GpuDraw> = input.draws.items.iter().map(|d| d.gpu).collect();
            queue.write_buffer(&self.draws, 0, bytemuck::cast_slice(&draws));
        }
        self.stale = false;
        upload_lights
    }
}
