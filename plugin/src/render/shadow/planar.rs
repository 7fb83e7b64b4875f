//! Planar projected shadows into the screen-space shadow mask: the renderer's built-in
//! [`ShadowMaskWriter`] for `ShadowTechnique::Planar` lights (seed §3, both recipes).
//!
//! Consumes the frame's `FrameShadows::planar` (receivers with their world planes, casters;
//! `shadow::planar`), the lights (`FrameInput::lights`, positions rebased here with
//! `Prepared::origin`), the uploaded meshes and bind group 0; produces, in each planar light's
//! mask layer (cleared to 1 by the mask stage), V = 0 where a caster's projection covers a
//! receiver pixel. Passes (all through `render::pass`, timed under these names):
//!
//! | pass | when | what |
//! |---|---|---|
//! | `planar depth` | once per frame with a `Correct` light | depth pre-pass of every opaque draw into the writer's own depth-stencil texture (the volume stage's format) |
//! | `planar shadow` | per `Correct` light | stencil cleared; each receiver drawn depth-`Equal` writing its stencil id (r + 1); then per receiver every caster but itself projected by `S` with stencil `Equal r + 1`, pass op `Zero`: each receiver pixel written once, V = 0 |
//! | `planar shadow cheap` | per `Cheap` light | stencil cleared; the casters projected once per receiver with no depth or receiver test, stencil `Replace 1`; one full-screen triangle blended `SrcAlpha, OneMinusSrcAlpha` with (0, opacity) where the stencil is 1 |
//!
//! Invariants. `S = (P·L)·I − L·Pᵀ` (`shadow::planar::planar_projection`) with the plane
//! turned toward the light, rebased to the render origin in f64 and scaled to unit max entry
//! before the cast to f32. A projected fragment is kept only where `w(S·x) > 0` (the caster
//! point is below the light: not an anti-shadow through the light) and `P·x ≥
//! MIN_CASTER_HEIGHT_M` (on the light's side, not in the plane), both interpolated exactly
//! (they are affine in the caster's triangle): casters behind the plane or beyond the light
//! are clipped per fragment, and the clipper removes what is behind the camera. No depth test
//! and no polygon offset for the casters: the stencil says where the receiver is, so there is
//! no z-fighting. A receiver never casts onto its own plane.
//!
//! Pipelines: one set, compiled by the renderer's pipeline compiler (`Variants::exact("planar
//! shadows")`), warmed from the first frame with a planar light and a receiver
//! ([`ShadowMaskWriter::warm`]); until it is ready (`Compilation::Background` only) the planar
//! lights are drawn unshadowed (their layers stay 1).
//!
//! Why through the mask: every render mode reads it, so one writer serves all seven. In a
//! native frame (`FrameCtx::native_stencil`: forward multi-pass at 1× or deferred) the
//! `Correct` lights' per-light pass is left to the mode instead: [`native::NativePlanar`]
//! records it into the stencil its light draws test (docs/planar-shadows.md).

use bytemuck::{Pod, Zeroable};
use glam::{DVec3, DVec4};

use super::mask::{MaskLayer, ShadowMaskWriter};
use crate::light::{ExtractedLight, ExtractedLightKind};
use crate::render::frame::FrameCtx;
use crate::render::pass::{self, RenderPassSpec};
use crate::render::pipeline_variants::Variants;
use crate::shadow::planar::{
    MIN_CASTER_HEIGHT_M, light_vector, normalized_projection, orient_toward_light, rebase_plane,
};
use crate::shadow::{PlanarMode, ShadowTechnique};

/// The WGSL of the writer (imports the types module; no defs).
pub const SOURCE: &str = include_str!("planar.wgsl");

/// The writer's shader (no defs: one variant), composed like every other.
pub fn source() -> crate::render::shaders::ShaderSpec {
    crate::render::shaders::compose(SOURCE, crate::render::shaders::ShaderDefs::empty())
}

/// One (light, receiver) projection as `planar.wgsl` reads it (group 1, binding 0, dynamic
/// offset). Must match `GpuPlanarProjection` there (checked with naga).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuPlanarProjection {
    /// `S`, origin-relative, unit max entry.
    pub shadow_from_world: [[f32; 4]; 4],
    /// The receiver's plane, origin-relative, unit normal, light on its positive side.
    pub plane: [f32; 4],
    /// x: `MIN_CASTER_HEIGHT_M`; y: the cheap variant's opacity; zw: 0.
    pub params: [f32; 4],
}

/// The projection of `light` onto the world plane `plane` (unit normal) for a frame rendered
/// relative to `origin`; `None` when the light lies in the plane (nothing to project).
pub fn pack_projection(
    plane: DVec4,
    light: &ExtractedLight,
    origin: DVec3,
    opacity: f32,
) -> Option<GpuPlanarProjection> {
    let directional = matches!(light.kind, ExtractedLightKind::Directional);
    let l = light_vector(
        light.position - origin,
        -light.direction.as_dvec3(),
        directional,
    );
    let plane = orient_toward_light(rebase_plane(plane, origin), l)?;
    let s = normalized_projection(plane, l).as_mat4();
    if !s.is_finite() {
        return None;
    }
    Some(GpuPlanarProjection {
        shadow_from_world: s.to_cols_array_2d(),
        plane: plane.as_vec4().to_array(),
        params: [MIN_CASTER_HEIGHT_M as f32, opacity, 0.0, 0.0],
    })
}

mod native;
mod pipelines;

pub use native::NativePlanar;
use pipelines::Pipelines;

/// The planar writer (registered by the mask stage; it writes only `Planar` lights' layers).
pub struct PlanarMaskWriter {
    /// The one pipeline set (key `()`), through the renderer's compiler.
    pipelines: Variants<(), Pipelines>,
    /// The depth-stencil target and its size.
    depth: Option<([u32; 2], wgpu::TextureView)>,
    /// The projections' uniform buffer, its capacity in entries and its bind group.
    uniforms: Option<(usize, wgpu::Buffer, wgpu::BindGroup)>,
    /// This frame's natively shadowed `Correct` lights (`FrameCtx::native_stencil` frames).
    native: Option<NativePlanar>,
}

impl Default for PlanarMaskWriter {
    fn default() -> Self {
        Self {
            pipelines: Variants::exact("planar shadows").warm_on_cpu(),
            depth: None,
            uniforms: None,
            native: None,
        }
    }
}

/// The pipelines' build, for the compiling thread.
fn build(ctx: &FrameCtx) -> impl FnOnce() -> Pipelines + Send + 'static {
    let (device, frame) = (ctx.device.clone(), ctx.layouts.frame.clone());
    move || Pipelines::new(&device, &frame)
}

/// One planar light's work: its layer, mode, and (receiver index, projection entry) pairs.
struct Job<'l> {
    layer: &'l MaskLayer<'l>,
    mode: PlanarMode,
    pairs: Vec<(usize, usize)>,
}

fn draw_one(pass: &mut wgpu::RenderPass<'_>, ctx: &FrameCtx, draw: u32) -> u32 {
    let Some(item) = ctx.input.draws.items.get(draw as usize) else {
        return 0;
    };
    let Some(mesh) = ctx.assets.uploaded_mesh(item.mesh) else {
        return 0;
    };
    pass.set_vertex_buffer(0, mesh.vertices.slice(..));
    pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
    pass.draw_indexed(0..mesh.index_count, 0, draw..draw + 1);
    1
}

impl PlanarMaskWriter {
    /// This frame's natively shadowed lights, if the frame is a native one.
    pub fn native(&self) -> Option<&NativePlanar> {
        self.native.as_ref()
    }

    /// Forgets the last frame's native lights (every frame, before the writers run).
    pub fn clear_native(&mut self) {
        self.native = None;
    }

    fn ensure_depth(&mut self, device: &wgpu::Device, size: (u32, u32)) {
        let want = [size.0.max(1), size.1.max(1)];
        if self.depth.as_ref().map(|d| d.0) == Some(want) {
            return;
        }
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("antumbra planar depth-stencil"),
            size: wgpu::Extent3d {
                width: want[0],
                height: want[1],
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            // The volume stage's format, so the modes' native light pipelines fit both.
            format: super::volume::gpu::depth_stencil_format(device),
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        self.depth = Some((want, view));
    }

    /// Uploads `entries` at the device's uniform offset alignment; returns that stride.
    fn upload(
        &mut self,
        ctx: &FrameCtx,
        pipelines: &Pipelines,
        entries: &[GpuPlanarProjection],
    ) -> u64 {
        let align = ctx.device.limits().min_uniform_buffer_offset_alignment as u64;
        let size = std::mem::size_of::<GpuPlanarProjection>() as u64;
        let stride = size.div_ceil(align) * align;
        if self.uniforms.as_ref().is_none_or(|u| u.0 < entries.len()) {
            let capacity = entries.len().next_power_of_two();
            let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("antumbra planar projections"),
                size: stride * capacity as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("antumbra planar projections"),
                layout: &pipelines.layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &buffer,
                        offset: 0,
                        size: wgpu::BufferSize::new(size),
                    }),
                }],
            });
            self.uniforms = Some((capacity, buffer, group));
        }
        let mut bytes = vec![0u8; stride as usize * entries.len()];
        for (i, e) in entries.iter().enumerate() {
            let at = i * stride as usize;
            bytes[at..at + size as usize].copy_from_slice(bytemuck::bytes_of(e));
        }
        let (_, buffer, _) = self.uniforms.as_ref().expect("made above");
        // Queue writes land before the frame's commands.
        ctx.queue.write_buffer(buffer, 0, &bytes);
        stride
    }
}

impl ShadowMaskWriter for PlanarMaskWriter {
    /// Requests the pipelines in the background, once, from the first frame whose scene has a
    /// `Planar` light and a receiver (every adapter: small pipelines).
    fn warm(&self, ctx: &FrameCtx) {
        let Some(shadows) = ctx.input.shadows else {
            return;
        };
        let planar_light = shadows
            .lights
            .iter()
            .any(|l| matches!(l.technique, ShadowTechnique::Planar { .. }));
        if planar_light && !shadows.planar.receivers.is_empty() {
            self.pipelines.warm_once(ctx, [()], |()| build(ctx));
        }
    }

    fn write(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        layers: &[MaskLayer],
    ) {
        self.native = None;
        let Some(shadows) = ctx.input.shadows else {
            return;
        };
        let planar = &shadows.planar;
        let origin = ctx.prepared.origin;
        let mut entries = Vec::new();
        let mut jobs = Vec::new();
        for layer in layers {
            let ShadowTechnique::Planar { mode } = layer.technique else {
                continue;
            };
            let Some(light) = ctx.input.lights.lights.get(layer.frame_light as usize) else {
                continue;
            };
            let opacity = match mode {
                PlanarMode::Correct => 1.0,
                PlanarMode::Cheap { opacity } => opacity,
            };
            let mut pairs = Vec::new();
            for (r, receiver) in planar.receivers.iter().enumerate() {
                if let Some(e) = pack_projection(receiver.plane, light, origin, opacity) {
                    pairs.push((r, entries.len()));
                    entries.push(e);
                }
            }
            if !pairs.is_empty() {
                jobs.push(Job { layer, mode, pairs });
            }
        }
        if jobs.is_empty() {
            return;
        }
        // Compiling (Background only): the planar lights unshadowed this frame.
        let Some(p) = self.pipelines.if_ready(ctx, (), build(ctx)) else {
            return;
        };
        self.ensure_depth(ctx.device, ctx.size());
        let stride = self.upload(ctx, &p, &entries);
        let p = &p;
        let (Some((_, depth)), Some((_, _, group))) = (&self.depth, &self.uniforms) else {
            return;
        };
        // A native frame leaves its `Correct` lights' stencil to the mode (`native.rs`).
        let native = ctx.native_stencil;
        let masked = |job: &&Job| !(native && job.mode == PlanarMode::Correct);
        let ds = |depth_clear: Option<f32>| wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: depth_clear.map_or(wgpu::LoadOp::Load, wgpu::LoadOp::Clear),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(0),
                store: wgpu::StoreOp::Store,
            }),
        };
        pass::group(ctx, encoder, "planar shadows", |ctx, encoder| {
            if jobs.iter().any(|j| j.mode == PlanarMode::Correct) {
                let spec = RenderPassSpec::new("planar depth", &[], Some(ds(Some(0.0))));
                pass::render(ctx, encoder, spec, |pass, ctx| {
                    pass.set_pipeline(&p.prepass);
                    pass.set_bind_group(0, ctx.frame_group, &[]);
                    pass.set_bind_group(1, group, &[0]);
                    (0..ctx.input.draws.items.len() as u32)
                        .filter(|&i| !ctx.input.draws.items[i as usize].blend)
                        .map(|i| draw_one(pass, ctx, i))
                        .sum()
                });
            }
            for job in jobs.iter().filter(masked) {
                // Stencil ids are 8-bit: receivers go 255 to a pass (the stencil is cleared).
                for chunk in job.pairs.chunks(255) {
                    let color = [Some(pass::color(job.layer.view, None))];
                    let name = match job.mode {
                        PlanarMode::Correct => "planar shadow",
                        PlanarMode::Cheap { .. } => "planar shadow cheap",
                    };
                    let spec = RenderPassSpec::new(name, &color, Some(ds(None)));
                    pass::render(ctx, encoder, spec, |pass, ctx| {
                        pass.set_bind_group(0, ctx.frame_group, &[]);
                        let offset = |e: usize| [(e as u64 * stride) as u32];
                        let casters = &planar.casters;
                        let mut calls = 0;
                        match job.mode {
                            PlanarMode::Correct => {
                                pass.set_pipeline(&p.mark);
                                for (id, &(r, e)) in chunk.iter().enumerate() {
                                    pass.set_bind_group(1, group, &offset(e));
                                    pass.set_stencil_reference(id as u32 + 1);
                                    calls += draw_one(pass, ctx, planar.receivers[r].draw);
                                }
                                pass.set_pipeline(&p.caster);
                            }
                            PlanarMode::Cheap { .. } => {
                                pass.set_pipeline(&p.cheap_caster);
                            }
                        }
                        for (id, &(r, e)) in chunk.iter().enumerate() {
                            let receiver = planar.receivers[r].draw;
                            pass.set_bind_group(1, group, &offset(e));
                            pass.set_stencil_reference(match job.mode {
                                PlanarMode::Correct => id as u32 + 1,
                                PlanarMode::Cheap { .. } => 1,
                            });
                            for &c in casters.iter().filter(|&&c| c != receiver) {
                                calls += draw_one(pass, ctx, c);
                            }
                        }
                        if let PlanarMode::Cheap { .. } = job.mode {
                            pass.set_pipeline(&p.darken);
                            pass.set_bind_group(1, group, &offset(chunk[0].1));
                            pass.set_stencil_reference(1);
                            pass.draw(0..3, 0..1);
                            calls += 1;
                        }
                        calls
                    });
                }
            }
        });
        if native {
            let lights: Vec<_> = jobs
                .iter()
                .filter(|j| j.mode == PlanarMode::Correct)
                .map(|j| {
                    let pairs = j.pairs.iter();
                    native::NativePlanarLight {
                        frame_light: j.layer.frame_light,
                        layer: j.layer.view.clone(),
                        pairs: pairs.map(|&(r, e)| (planar.receivers[r].draw, e)).collect(),
                    }
                })
                .collect();
            let (depth, group) = (depth.clone(), group.clone());
            self.native = (!lights.is_empty()).then(|| NativePlanar {
                pipelines: p.clone(),
                depth,
                group,
                stride,
                lights,
            });
        }
    }
}

#[cfg(test)]
#[path = "planar_tests.rs"]
mod tests;
