//! GPU ray-traced shadows (seed §3: V_L(x) evaluated exactly) for lights with
//! `ShadowTechnique::Raytraced`, written into their screen-space mask layers
//! (`render::shadow::mask`; docs/raytraced-shadows.md).
//!
//! Consumes the frame (`FrameCtx`: the rebased view, packed lights, draws, `FrameShadows`'
//! `casts_shadow` / `receives_shadow` / `source_size`, the `MeshStore`) and the `Raytraced`
//! lights' [`MaskLayer`]s; produces V ∈ [0, 1] in each such layer (cleared to 1 before).
//! Per frame, in the debug group `raytraced shadows`:
//! 1. `raytrace surfaces`: every opaque draw into the writer's own `Depth32Float` and an
//!    `Rgba16Float` target (geometric normal toward the eye, receiver flag);
//! 2. `raytrace shadows` (compute, one dispatch for all lights): per pixel and light, the
//!    surface point reconstructed from the depth (camera-relative), pushed off along the
//!    normal as the reference does, `rays` any-hit shadow rays through the casters' BVH
//!    ([`bvh_gpu`]), V into a storage buffer (f32 per pixel and light);
//! 3. `raytrace resolve` / `raytrace denoise` (compute, each only when a light needs it): V,
//!    as traced / filtered by the edge-aware spatial denoiser (lights with `denoise` and more
//!    than one ray), packed to 8 bits in 256-byte-aligned rows;
//! 4. one `copy_buffer_to_texture` per light into its mask layer (R8Unorm is not a storage
//!    format in core WebGPU).
//!
//! The BVH. Casters are the frame's draws with `casts_shadow` (no `NotShadowCaster`),
//! blended ones included (the reference traces them too). It is **built** (obvhs, on the
//! CPU) when the caster set changes (another mesh, a caster added or removed: the key is
//! the store and the casters' mesh ids in draw order), **refit** (same tree, triangles and
//! boxes recomputed) when only their matrices or the render origin changed, and left alone
//! otherwise: a static scene uploads its BVH once. Costs in [`RaytraceStats`] and
//! docs/raytraced-shadows.md.
//!
//! Invariants: everything is relative to the render origin (triangles rebased in f64, the
//! view's inverse in f64), so precision does not depend on the distance from the world
//! origin; a frame without `Raytraced` lights records nothing; the per-pixel random rotation
//! of the soft-shadow rays is seeded by the pixel and the light's slot only (still images
//! are stable; no temporal accumulation).

pub mod bvh_gpu;
pub mod gpu;

use std::time::Duration;

use glam::{DVec3, Mat4};
use wgpu::util::DeviceExt;

use self::bvh_gpu::{Caster, GpuBvhNode, GpuRtTriangle, SceneBvhGpu};
use self::gpu::{
    FLAG_BOUNDED, FLAG_DENOISE, GpuRtLight, GpuRtParams, Pipelines, RESOLVE_GROUP, TRACE_GROUP,
};
use super::mask::MaskLayer;
use crate::mesh::MeshId;
use crate::render::frame::FrameCtx;
use crate::render::gpu_types::{LIGHT_DIRECTIONAL, LIGHT_FLAG_UNBOUNDED, LIGHT_SPOT};
use crate::render::pass::{self, RenderPassSpec};
use crate::shadow::ShadowTechnique;

/// Radius of the spatial denoiser, pixels (a 7 × 7 window).
pub const DENOISE_RADIUS: u32 = 3;

/// What the ray tracer did in the last frame that had `Raytraced` lights.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RaytraceStats {
    /// Lights traced.
    pub lights: u32,
    pub triangles: u32,
    pub nodes: u32,
    /// Longest root-to-leaf path of the tree.
    pub depth: u32,
    /// This frame built the tree / refit it (neither: it was reused as is).
    pub built: bool,
    pub refit: bool,
    /// Wall time of the last build and of the last refit, ms (CPU; upload not included).
    pub build_ms: f64,
    pub refit_ms: f64,
    /// Rays the dispatch could cast: Σ over the lights of rays × pixels (the traced count is
    /// lower: sky, non-receivers and pixels out of a light's reach cast none).
    pub ray_budget: u64,
}

/// The BVH, what it was built from, and its buffers.
struct BvhCache {
    key: (u64, Vec<MeshId>),
    matrices: Vec<Mat4>,
    origin: DVec3,
    bvh: SceneBvhGpu,
    nodes: wgpu::Buffer,
    triangles: wgpu::Buffer,
    /// Capacity of the buffers, bytes.
    capacity: (u64, u64),
}

/// Frame-sized resources (recreated when the size or the light count grows).
struct Targets {
    size: [u32; 2],
    depth: wgpu::TextureView,
    surface: wgpu::TextureView,
    lights: u32,
    raw: wgpu::Buffer,
    packed: wgpu::Buffer,
}

/// The ray-traced shadow writer (run by the mask stage for `Raytraced` lights).
#[derive(Default)]
pub struct RaytraceStage {
    pipelines: Option<Pipelines>,
    bvh: Option<BvhCache>,
    targets: Option<Targets>,
    pub stats: RaytraceStats,
}

/// Bytes per row of the packed V: the width rounded up to `COPY_BYTES_PER_ROW_ALIGNMENT`.
pub fn row_bytes(width: u32) -> u32 {
    width.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

fn storage(device: &wgpu::Device, label: &str, bytes: &[u8]) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
    })
}

/// `bytes`, or 48 zero bytes when empty (no binding may be empty).
fn non_empty(bytes: &[u8]) -> std::borrow::Cow<'_, [u8]> {
    if bytes.is_empty() {
        vec![0u8; 48].into()
    } else {
        bytes.into()
    }
}

/// A sampled render target's view (`targets::sampled_target`).
fn texture(
    device: &wgpu::Device,
    label: &str,
    size: [u32; 2],
    format: wgpu::TextureFormat,
) -> wgpu::TextureView {
    crate::render::targets::sampled_target(device, label, size, format).1
}

impl RaytraceStage {
    /// Builds, refits or keeps the casters' BVH for this frame (see the module docs).
    fn update_bvh(&mut self, ctx: &FrameCtx) {
        let Some(shadows) = ctx.input.shadows else {
            return;
        };
        let mut ids = Vec::new();
        let mut casters = Vec::new();
        for (i, item) in ctx.input.draws.items.iter().enumerate() {
            if !shadows.casts_shadow.get(i).copied().unwrap_or(true) {
                continue;
            }
            let Some(mesh) = ctx.input.meshes.get(item.mesh) else {
                continue;
            };
            ids.push(item.mesh);
            casters.push(Caster {
                mesh,
                world_from_local: item.world_from_local,
            });
        }
        let key = (ctx.input.meshes.store_id(), ids);
        let matrices: Vec<Mat4> = casters.iter().map(|c| c.world_from_local).collect();
        let origin = ctx.prepared.origin;
        self.stats.built = false;
        self.stats.refit = false;
        let reuse = self.bvh.as_mut().filter(|c| c.key == key);
        let upload = match reuse {
            Some(c) if c.matrices == matrices && c.origin == origin => false,
            Some(c) => {
                c.bvh.refit(&casters, origin);
                c.matrices = matrices;
                c.origin = origin;
                self.stats.refit = true;
                self.stats.refit_ms = ms(c.bvh.last);
                true
            }
            None => {
                let bvh = SceneBvhGpu::build(&casters, origin);
                if bvh.depth > bvh_gpu::MAX_DEPTH {
                    log::warn!(
                        "ray-traced shadows: BVH depth {} exceeds the traversal stack ({}): \
                         deep subtrees may be skipped",
                        bvh.depth,
                        bvh_gpu::MAX_DEPTH
                    );
                }
                self.stats.built = true;
                self.stats.build_ms = ms(bvh.last);
                let nodes = storage(
                    ctx.device,
                    "antumbra raytrace bvh nodes",
                    &non_empty(bytemuck::cast_slice(&bvh.nodes)),
                );
                let triangles = storage(
                    ctx.device,
                    "antumbra raytrace bvh triangles",
                    &non_empty(bytemuck::cast_slice(&bvh.triangles)),
                );
                self.bvh = Some(BvhCache {
                    key,
                    matrices,
                    origin,
                    capacity: (nodes.size(), triangles.size()),
                    nodes,
                    triangles,
                    bvh,
                });
                false
            }
        };
        let Some(c) = self.bvh.as_ref() else {
            return;
        };
        if upload {
            let n: &[u8] = bytemuck::cast_slice::<GpuBvhNode, u8>(&c.bvh.nodes);
            let t: &[u8] = bytemuck::cast_slice::<GpuRtTriangle, u8>(&c.bvh.triangles);
            if n.len() as u64 <= c.capacity.0 && t.len() as u64 <= c.capacity.1 {
                // Queue writes land before the frame's commands.
                ctx.queue.write_buffer(&c.nodes, 0, n);
                ctx.queue.write_buffer(&c.triangles, 0, t);
            }
        }
        self.stats.triangles = c.bvh.triangles.len() as u32;
        self.stats.nodes = c.bvh.nodes.len() as u32;
        self.stats.depth = c.bvh.depth;
    }

    fn ensure_targets(&mut self, device: &wgpu::Device, size: [u32; 2], lights: u32) {
        if self
            .targets
            .as_ref()
            .is_some_and(|t| t.size == size && t.lights >= lights)
        {
            return;
        }
        let pixels = u64::from(size[0]) * u64::from(size[1]);
        let buffer = |label: &str, bytes: u64, copy_src: bool| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes.max(16),
                usage: wgpu::BufferUsages::STORAGE
                    | if copy_src {
                        wgpu::BufferUsages::COPY_SRC
                    } else {
                        wgpu::BufferUsages::empty()
                    },
                mapped_at_creation: false,
            })
        };
        self.targets = Some(Targets {
            size,
            depth: texture(device, "antumbra raytrace depth", size, gpu::DEPTH_FORMAT),
            surface: texture(
                device,
                "antumbra raytrace surfaces",
                size,
                gpu::SURFACE_FORMAT,
            ),
            lights,
            raw: buffer(
                "antumbra raytrace visibility",
                4 * pixels * u64::from(lights),
                false,
            ),
            packed: buffer(
                "antumbra raytrace packed visibility",
                u64::from(row_bytes(size[0])) * u64::from(size[1]) * u64::from(lights),
                true,
            ),
        });
    }

    /// Writes the `Raytraced` lights' layers (see the module docs).
    pub fn write(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        layers: &[MaskLayer],
    ) {
        let Some(shadows) = ctx.input.shadows else {
            return;
        };
        let mut jobs: Vec<(&MaskLayer, GpuRtLight)> = Vec::new();
        for layer in layers {
            let ShadowTechnique::Raytraced { rays, denoise } = layer.technique else {
                continue;
            };
            let Some(light) = ctx.prepared.lights.get(layer.frame_light as usize) else {
                continue;
            };
            let size = shadows
                .lights
                .iter()
                .find(|l| l.entity == layer.entity)
                .map_or(0.0, |l| l.source_size);
            let directional = light.kind == LIGHT_DIRECTIONAL;
            let area = light.is_area();
            let rays = rays.clamp(1, crate::shadow::MAX_RAYTRACED_RAYS);
            let mut flags = if denoise { FLAG_DENOISE } else { 0 };
            if !directional && light.flags & LIGHT_FLAG_UNBOUNDED == 0 {
                flags |= FLAG_BOUNDED;
            }
            // An area light: its emitter (`GpuLight::area_half_x`), the range test from the
            // centre grown by the emitter's extent (conservative).
            let half_x = glam::Vec3::from_array(light.area_half_x());
            let (tangent, half_width, half_height, range) = match light.area_sphere() {
                Some((_, reach)) => (
                    half_x.normalize_or_zero().to_array(),
                    half_x.length(),
                    light.area_half_y(),
                    reach,
                ),
                None => ([0.0; 3], 0.0, 0.0, light.range),
            };
            jobs.push((
                layer,
                GpuRtLight {
                    position: light.position,
                    kind: light.kind,
                    direction: light.direction,
                    range,
                    radius: if directional {
                        0.0
                    } else if area {
                        half_width
                    } else {
                        light.radius.max(0.0)
                    },
                    sin_max: if directional {
                        (0.5 * size.min(std::f32::consts::PI)).sin()
                    } else {
                        0.0
                    },
                    cos_outer: if light.kind == LIGHT_SPOT {
                        light.spot_cos_outer
                    } else {
                        -2.0
                    },
                    rays,
                    slot: jobs.len() as u32,
                    flags,
                    pad_a: 0,
                    pad_b: 0,
                    tangent,
                    half_height,
                },
            ));
        }
        if jobs.is_empty() {
            return;
        }
        if self.pipelines.is_none() {
            self.pipelines = Some(Pipelines::new(ctx.device, &ctx.layouts.frame));
        }
        self.update_bvh(ctx);
        let (w, h) = ctx.size();
        let size = [w.max(1), h.max(1)];
        self.ensure_targets(ctx.device, size, jobs.len() as u32);
        let row_words = row_bytes(size[0]) / 4;
        let view = &ctx.prepared.view;
        let world_from_clip = view.clip_from_world.as_dmat4().inverse().as_mat4();
        let params = GpuRtParams {
            world_from_clip: world_from_clip.to_cols_array_2d(),
            eye: view.position.as_vec3().to_array(),
            light_count: jobs.len() as u32,
            size,
            row_words,
            node_count: self.bvh.as_ref().map_or(0, |c| c.bvh.nodes.len() as u32),
            seed: 0,
            layer_pixels: size[0] * size[1],
            layer_words: row_words * size[1],
            denoise_radius: DENOISE_RADIUS,
        };
        self.stats.lights = jobs.len() as u32;
        self.stats.ray_budget = jobs
            .iter()
            .map(|(_, l)| u64::from(l.rays) * u64::from(size[0]) * u64::from(size[1]))
            .sum();
        let device = ctx.device;
        let params_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("antumbra raytrace params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let records: Vec<GpuRtLight> = jobs.iter().map(|(_, l)| *l).collect();
        let lights_buffer = storage(
            device,
            "antumbra raytrace lights",
            bytemuck::cast_slice(&records),
        );
        let receives: Vec<u32> = (0..ctx.input.draws.items.len())
            .map(|i| u32::from(shadows.receives_shadow.get(i).copied().unwrap_or(true)))
            .collect();
        let receives_buffer = storage(
            device,
            "antumbra raytrace receivers",
            &non_empty(bytemuck::cast_slice(&receives)),
        );
        let (Some(p), Some(t), Some(bvh)) = (&self.pipelines, &self.targets, &self.bvh) else {
            return;
        };
        let receivers_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("antumbra raytrace receivers"),
            layout: &p.receivers_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: receives_buffer.as_entire_binding(),
            }],
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("antumbra raytrace"),
            layout: &p.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: params_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: lights_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: bvh.nodes.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: bvh.triangles.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(&t.depth),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::TextureView(&t.surface),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: t.raw.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 7,
                    resource: t.packed.as_entire_binding(),
                },
            ],
        });
        let n = jobs.len() as u32;
        pass::group(ctx, encoder, "raytraced shadows", |ctx, encoder| {
            let color = [Some(pass::color(
                &t.surface,
                Some(wgpu::Color::TRANSPARENT),
            ))];
            let depth = wgpu::RenderPassDepthStencilAttachment {
                view: &t.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            };
            let spec = RenderPassSpec::new("raytrace surfaces", &color, Some(depth));
            pass::render(ctx, encoder, spec, |pass, ctx| {
                pass.set_bind_group(0, ctx.frame_group, &[]);
                pass.set_bind_group(1, &receivers_group, &[]);
                crate::render::stages::draw_meshes(pass, ctx, &p.surfaces, None)
            });
            pass::compute(ctx, encoder, "raytrace shadows", |pass, _| {
                pass.set_pipeline(&p.trace);
                pass.set_bind_group(0, &group, &[]);
                pass.dispatch_workgroups(
                    size[0].div_ceil(TRACE_GROUP.0),
                    size[1].div_ceil(TRACE_GROUP.1),
                    n,
                );
            });
            let resolve_groups = (
                size[0].div_ceil(4).div_ceil(RESOLVE_GROUP.0),
                size[1].div_ceil(RESOLVE_GROUP.1),
            );
            for (name, pipeline, filtered) in [
                ("raytrace resolve", &p.resolve, false),
                ("raytrace denoise", &p.denoise, true),
            ] {
                if !jobs.iter().any(|(_, l)| denoised(l) == filtered) {
                    continue;
                }
                pass::compute(ctx, encoder, name, |pass, _| {
                    pass.set_pipeline(pipeline);
                    pass.set_bind_group(0, &group, &[]);
                    pass.dispatch_workgroups(resolve_groups.0, resolve_groups.1, n);
                });
            }
            pass::group(ctx, encoder, "raytrace mask copy", |_, encoder| {
                for (layer, light) in &jobs {
                    encoder.copy_buffer_to_texture(
                        wgpu::TexelCopyBufferInfo {
                            buffer: &t.packed,
                            layout: wgpu::TexelCopyBufferLayout {
                                offset: u64::from(light.slot)
                                    * u64::from(row_words * 4)
                                    * u64::from(size[1]),
                                bytes_per_row: Some(row_words * 4),
                                rows_per_image: Some(size[1]),
                            },
                        },
                        wgpu::TexelCopyTextureInfo {
                            texture: layer.texture,
                            mip_level: 0,
                            origin: wgpu::Origin3d {
                                x: 0,
                                y: 0,
                                z: layer.layer,
                            },
                            aspect: wgpu::TextureAspect::All,
                        },
                        wgpu::Extent3d {
                            width: size[0],
                            height: size[1],
                            depth_or_array_layers: 1,
                        },
                    );
                }
            });
        });
    }
}

/// Does `resolve`'s denoising entry point write this light (`trace.wgsl` `resolve`)?
fn denoised(l: &GpuRtLight) -> bool {
    l.flags & FLAG_DENOISE != 0 && l.rays > 1
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

impl crate::render::Renderer {
    /// What the ray-traced shadows did in the last frame that had `Raytraced` lights
    /// (tests, benchmarks).
    pub fn raytrace_stats(&self) -> RaytraceStats {
        self.shadow.raytrace_stage().stats
    }

    /// Can this device run the compute tracer (compute shaders, where the renderer made its
    /// own device and so knows the adapter; 5 storage buffers and 2 sampled textures per
    /// stage)? Where it cannot, a game sets `ShadowConfig::raytracing = false` and
    /// `Raytraced` lights use PCSS (`shadow::area::frame_technique`).
    pub fn supports_raytraced_shadows(&self) -> bool {
        let limits = self.device.limits();
        let compute = self.context.as_ref().is_none_or(|c| {
            c.adapter
                .get_downlevel_capabilities()
                .flags
                .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
        });
        compute
            && limits.max_storage_buffers_per_shader_stage >= 5
            && limits.max_sampled_textures_per_shader_stage >= 2
    }
}

#[cfg(test)]
mod tests;
