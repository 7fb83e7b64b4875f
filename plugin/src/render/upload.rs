//! Per-frame GPU buffers: view uniform, light list and draw constants; and camera-relative
//! rendering ([`Rebase`]).
//!
//! Consumes `FrameInput`; produces one bind group (group 0). Storage buffers grow by powers of
//! two and are rewritten only when their source resource changed, so a static scene uploads
//! lights and draws once.
//!
//! Camera-relative rendering: every position reaches the GPU measured from a *render origin*
//! near the camera — the camera position snapped to a [`ORIGIN_CELL_M`] grid, subtracted in
//! f64 on the CPU — so a scene 10⁶ m from the world origin gets the same small coordinates (and
//! the same f32 precision in the shaders) as one at the origin. Snapping (instead of the exact
//! camera position) keeps uploads and the shadow cache stable while the camera moves inside a
//! cell. The view matrices, draw transforms, light positions, light-shaping and irradiance-volume
//! matrices and shadow `clip_from_world`s are rebased together, so no shader changes; deferred
//! reconstruction uses the rebased inverse.

use glam::{DMat4, DVec3, Mat4};

use crate::camera::ExtractedView;
use crate::draws::FrameDraws;
use crate::gpu_types::{GpuDraw, GpuLight, GpuView};
use crate::light::FrameLights;
use crate::render::FrameInput;
use crate::render::shaping::ShapingGpu;
use crate::shadow::FrameShadows;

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

/// The frame's data with positions relative to the render origin (owned copies, made only
/// when the origin is not the world origin).
pub struct Rebase {
    /// Whether the origin moved since the previous frame (everything must be re-uploaded).
    pub moved: bool,
    copies: Option<(ExtractedView, FrameLights, FrameDraws, Option<FrameShadows>)>,
}

impl Rebase {
    /// Rebases `input` around the camera; `last_origin` is the previous frame's origin and is
    /// updated.
    pub fn new(input: &FrameInput, last_origin: &mut Option<DVec3>) -> Self {
        let origin = render_origin(input.view.position);
        let moved = *last_origin != Some(origin);
        *last_origin = Some(origin);
        let copies = (origin != DVec3::ZERO).then(|| {
            let mut lights = input.lights.clone();
            for l in &mut lights.lights {
                if l.kind != crate::gpu_types::LIGHT_DIRECTIONAL {
                    l.position = rebase_point(l.position, origin);
                }
            }
            // Light shaping (cookies, IES) and irradiance volumes carry world-space matrices.
            for shape in &mut lights.shaping.shapes {
                shape.light_from_world = rebase_from_world(&shape.light_from_world, origin);
                shape.clip_from_world = rebase_from_world(&shape.clip_from_world, origin);
            }
            for v in &mut lights.shaping.volumes.volumes {
                v.local_from_world = rebase_from_world(&v.local_from_world, origin);
            }
            let mut draws = input.draws.clone();
            for d in &mut draws.items {
                let t = &mut d.gpu.world_from_local[3];
                let p = rebase_point([t[0], t[1], t[2]], origin);
                t[..3].copy_from_slice(&p);
            }
            let shadows = input.shadows.map(|s| {
                let mut s = s.clone();
                for light in &mut s.lights {
                    for v in &mut light.views {
                        v.clip_from_world = rebase_from_world(&v.clip_from_world, origin);
                        v.light_from_world = rebase_from_world(&v.light_from_world, origin);
                    }
                }
                s
            });
            (input.view.rebased(origin), lights, draws, shadows)
        });
        Self { moved, copies }
    }

    /// The frame input the renderer records from: the rebased copies, or `input` itself.
    pub fn input<'a>(&'a self, input: &FrameInput<'a>) -> FrameInput<'a> {
        match &self.copies {
            None => FrameInput {
                lights_changed: input.lights_changed || self.moved,
                draws_changed: input.draws_changed || self.moved,
                ..*input
            },
            Some((view, lights, draws, shadows)) => FrameInput {
                view,
                lights,
                draws,
                meshes: input.meshes,
                textures: input.textures,
                lights_changed: input.lights_changed || self.moved,
                draws_changed: input.draws_changed || self.moved,
                shadows: shadows.as_ref(),
            },
        }
    }
}

/// `p − origin` in f64, back to f32.
fn rebase_point(p: [f32; 3], origin: DVec3) -> [f32; 3] {
    (glam::Vec3::from_array(p).as_dvec3() - origin)
        .as_vec3()
        .to_array()
}

pub struct FrameBuffers {
    view: wgpu::Buffer,
    lights: wgpu::Buffer,
    draws: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Set when buffers were reallocated (their contents are gone).
    stale: bool,
    /// The render origin of the last frame ([`Rebase`]).
    pub origin: Option<DVec3>,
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
            origin: None,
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
