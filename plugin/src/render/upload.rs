//! Per-frame GPU buffers: view uniform, light list and draw constants; and the render origin
//! of camera-relative rendering.
//!
//! Consumes `FrameInput` and the `Prepared` (packed, rebased) lists of `render::prepare`;
//! produces one bind group (group 0). Storage buffers grow by powers of
//! two and are rewritten only when their source resource changed, so a static scene uploads
//! lights and draws once.
//!
//! Camera-relative rendering: every position reaches the GPU measured from a *render origin*
//! near the camera — the camera position snapped to a [`ORIGIN_CELL_M`] grid, subtracted in
//! f64 on the CPU — so a scene 10⁶ m from the world origin gets the same small coordinates (and
//! the same f32 precision in the shaders) as one at the origin. Snapping (instead of the exact
//! camera position) keeps uploads and the shadow cache stable while the camera moves inside a
//! cell. The view matrices, draw transforms, light positions, light-shaping and irradiance-volume
//! matrices (all packed by `render::prepare`) and shadow `clip_from_world`s (packed by
//! `render::shadow` with the prepared origin) are rebased together, so no shader changes;
//! deferred reconstruction uses the rebased inverse.

use glam::{DMat4, DVec3, Mat4};

use crate::render::FrameInput;
use crate::render::gpu_types::{GpuDraw, GpuLight, GpuView};
use crate::render::prepare::Prepared;
use crate::render::shaping::ShapingGpu;

/// Grid the render origin snaps to, metres. Relative coordinates stay below a cell plus the
/// scene's extent around the camera (f32 ulp ≈ 4 µm at 64 m).
pub const ORIGIN_CELL_M: f64 = 64.0;

/// The render origin for a camera at `camera` (world, metres).
pub fn render_origin(camera: DVec3) -> DVec3 {
    let c = camera;
    if !c.is_finite() {
        return DVec3::ZERO;
    }
    (c / ORIGIN_CELL_M).round() * ORIGIN_CELL_M
}

/// `m` (mapping world to something) composed with a translation by `origin`, in f64: the result
/// maps origin-relative positions.
pub fn rebase_from_world(m: &Mat4, origin: DVec3) -> Mat4 {
    m.as_dmat4()
        .mul_mat4(&DMat4::from_translation(origin))
        .as_mat4()
}

pub struct FrameBuffers {
    view: wgpu::Buffer,
    lights: wgpu::Buffer,
    draws: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Set when buffers were reallocated (their contents are gone).
    stale: bool,
    /// The renderer's shaping generation the bind group was built with.
    pub shaping_generation: u64,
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
    pub fn new(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        shaping: &ShapingGpu,
    ) -> Self {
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
            shaping_generation: 0,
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
        prepared: &Prepared,
        size: (u32, u32),
        shaping: &ShapingGpu,
        shaping_replaced: bool,
    ) -> bool {
        let light_bytes = std::mem::size_of_val(prepared.lights.as_slice()) as u64;
        let draw_bytes = std::mem::size_of_val(prepared.draws.as_slice()) as u64;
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
            self.bind_group = Self::make_group(
                device,
                layout,
                &self.view,
                &self.lights,
                &self.draws,
                shaping,
            );
            self.stale = true;
        }
        let v = input.view;
        let (w, h) = (size.0.max(1) as f32, size.1.max(1) as f32);
        let gpu_view = GpuView {
            clip_from_world: v.clip_from_world.to_cols_array_2d(),
            world_from_clip: v.clip_from_world.inverse().to_cols_array_2d(),
            camera_position: v.position.as_vec3().to_array(),
            exposure: v.exposure,
            ambient: input.lights.ambient_nits.to_array(),
            light_count: prepared.lights.len() as u32,
            viewport: [w, h, 1.0 / w, 1.0 / h],
        };
        queue.write_buffer(&self.view, 0, bytemuck::bytes_of(&gpu_view));
        let upload_lights = (input.lights_changed || self.stale) && !prepared.lights.is_empty();
        if upload_lights {
            queue.write_buffer(&self.lights, 0, bytemuck::cast_slice(&prepared.lights));
        }
        if (input.draws_changed || self.stale) && !prepared.draws.is_empty() {
            queue.write_buffer(&self.draws, 0, bytemuck::cast_slice(&prepared.draws));
        }
        self.stale = false;
        upload_lights
    }
}
