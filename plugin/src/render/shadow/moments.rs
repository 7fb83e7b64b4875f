//! The moment atlas (VSM, ESM, EVSM, MSM): filled from the depth tiles of moment-technique
//! lights, blurred, and sampled with bilinear filtering by `shadow.inc.wgsl`.
//!
//! Consumes the depth atlas (after the `shadows` pass), the frame's moment-technique views and
//! which of them need new moments; produces the moment atlas contents (same size and tile
//! layout as the depth atlas, so a view's `uv_rect` addresses both) and the view bound at
//! group 3 binding 6 (a 1×1 placeholder when the frame has no moment light: the atlas exists
//! only while a frame has one).
//!
//! ## Format (chosen per frame, [`moment_format`])
//! - **Rgba32Float** when the adapter has `FLOAT32_FILTERABLE` (lavapipe has it): VSM's
//!   `E[d²] − E[d]²` cancels catastrophically in f16 (10-bit mantissa: variance resolution
//!   ~1e-3 of the depth range, so bleeding and acne at any range over a few metres), MSM's
//!   Hamburger solve needs 4 moments to ~1e-5 (the paper's 32-bit case, moment bias 3e-5), and
//!   EVSM's exponents may then be 42 (`exp(2·42) < f32::MAX`). ESM uses one channel of it.
//! - **Rgba16Float** when every moment light of the frame is `Evsm { format: F16 }` (it asked
//!   for half the bandwidth), or when the adapter cannot filter f32 (Rgba16Float is always
//!   filterable): exponents are then clamped for f16 (EVSM ≤ 5.54, ESM ≤ 9.7, see
//!   `data::ESM_MAX_EXPONENT_F16`) and a warning is logged once.
//!
//! One texture means one format: a frame mixing f16-EVSM with other moment lights stores all
//! in f32 (f16 only ever asks for less).
//!
//! ## Passes (`moments`, after `shadows`; none when no moment tile needs updating)
//! Per tile whose depth was re-rendered (or whose moments the atlas does not hold): one pass
//! converting depth → linear depth → moments and blurring along x into a scratch texture of
//! the tile's size, then one pass blurring along y into the tile's rect. The blur is a
//! Gaussian of σ = (radius + 1)/2 over ±radius texels (`Vsm::blur_radius`, or
//! [`DEFAULT_BLUR_RADIUS`] for ESM/EVSM/MSM, whose settings have no radius); radius 0 is the
//! conversion alone.

use std::collections::{HashMap, HashSet};

use super::{Content, PASS_SLOT, resources::buffer, resources::write_grow};
use crate::render::frame::FrameCtx;
use crate::render::gpu_types::GpuMomentTile;
use crate::render::pass::{self, RenderPassSpec, Timing};
use crate::render::pipeline_variants::Variants;
use crate::render::shaders;
use crate::render::targets::sampled_target as texture;
use crate::shadow::{ShadowTechnique, ShadowView, TileKey};

/// Blur radius of ESM, EVSM and MSM tiles, texels (VSM has its own setting).
pub const DEFAULT_BLUR_RADIUS: u32 = 2;

const SOURCE: &str = include_str!("moments.wgsl");

/// The moment pass's shader source.
pub fn pass_source() -> shaders::ShaderSpec {
    shaders::compose(SOURCE, shaders::ShaderDefs::empty())
}

/// The moment atlas format for a frame whose moment lights use `techniques`, on a device that
/// can (`f32_filterable`) or cannot filter f32 textures. `None`: no moment light.
pub fn moment_format<'a>(
    techniques: impl IntoIterator<Item = &'a ShadowTechnique>,
    f32_filterable: bool,
) -> Option<wgpu::TextureFormat> {
    let mut any = false;
    let mut f32_needed = false;
    for t in techniques.into_iter().filter(|t| t.uses_moments()) {
        any = true;
        f32_needed |= !matches!(
            t,
            ShadowTechnique::Evsm {
                format: crate::shadow::MomentFormat::F16,
                ..
            }
        );
    }
    any.then_some(if f32_needed && f32_filterable {
        wgpu::TextureFormat::Rgba32Float
    } else {
        wgpu::TextureFormat::Rgba16Float
    })
}

/// Blur radius of a moment technique's tiles, texels.
pub fn blur_radius(t: &ShadowTechnique) -> u32 {
    match t {
        ShadowTechnique::Vsm { blur_radius, .. } => *blur_radius,
        _ => DEFAULT_BLUR_RADIUS,
    }
}

struct Atlas {
    format: wgpu::TextureFormat,
    size: [u32; 2],
    view: wgpu::TextureView,
    _texture: wgpu::Texture,
}

/// One tile to convert this frame.
pub struct MomentJob<'a> {
    pub view: &'a ShadowView,
    pub tile: GpuMomentTile,
    pub content: Content,
}

pub struct MomentStage {
    atlas: Option<Atlas>,
    scratch: Option<(u32, wgpu::TextureFormat, wgpu::Texture, wgpu::TextureView)>,
    placeholder: wgpu::TextureView,
    pub(super) sampler: wgpu::Sampler,
    layout_h: wgpu::BindGroupLayout,
    layout_v: wgpu::BindGroupLayout,
    tiles: wgpu::Buffer,
    /// The horizontal and vertical pass by moment format, compiled by the renderer's
    /// compiler: both formats warmed from the renderer's first frame ([`MomentStage::warm`]),
    /// so the first moment-shadowed frame finds them ready; otherwise that frame waits (a
    /// moment tile has no stand-in: unconverted, it would hold the last contents).
    pipelines: Variants<wgpu::TextureFormat, (wgpu::RenderPipeline, wgpu::RenderPipeline)>,
    /// This frame's pipelines for the atlas format ([`MomentStage::select`], in the shadow
    /// stage's prepare step; `None`: no moment atlas, or they failed to compile).
    chosen: Option<(wgpu::RenderPipeline, wgpu::RenderPipeline)>,
    content: HashMap<TileKey, Content>,
    pub(super) f32_filterable: bool,
    warned: bool,
}

impl MomentStage {
    pub fn new(device: &wgpu::Device) -> Self {
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty,
            count: None,
        };
        let uniform = entry(
            0,
            wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: true,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<GpuMomentTile>() as u64),
            },
        );
        let tex = |binding, sample_type| {
            entry(
                binding,
                wgpu::BindingType::Texture {
                    sample_type,
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
            )
        };
        let layout = |label, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            })
        };
        let layout_h = layout(
            "antumbra moment pass h",
            &[uniform, tex(1, wgpu::TextureSampleType::Depth)],
        );
        let layout_v = layout(
            "antumbra moment pass v",
            &[
                uniform,
                tex(2, wgpu::TextureSampleType::Float { filterable: false }),
            ],
        );
        let (_, placeholder) = texture(
            device,
            "antumbra moment placeholder",
            [1, 1],
            wgpu::TextureFormat::Rgba16Float,
        );
        let f32_filterable = device
            .features()
            .contains(wgpu::Features::FLOAT32_FILTERABLE);
        Self {
            atlas: None,
            scratch: None,
            placeholder,
            sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("antumbra moment sampler"),
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            }),
            layout_h,
            layout_v,
            tiles: buffer(
                device,
                "antumbra moment tiles",
                16 * PASS_SLOT,
                wgpu::BufferUsages::UNIFORM,
            ),
            pipelines: Variants::exact("shadow moments").warm_on_cpu(),
            chosen: None,
            content: HashMap::new(),
            f32_filterable,
            warned: false,
        }
    }

    /// What group 3 binding 6 binds: the atlas, or the placeholder.
    pub fn view(&self) -> &wgpu::TextureView {
        self.atlas.as_ref().map_or(&self.placeholder, |a| &a.view)
    }

    /// The atlas format, while a moment atlas exists.
    pub fn format(&self) -> Option<wgpu::TextureFormat> {
        self.atlas.as_ref().map(|a| a.format)
    }

    pub fn invalidate(&mut self) {
        self.content.clear();
    }

    /// Makes the atlas match `format`/`size` (drops it for `None`). Returns whether the
    /// bound view changed (the sampling group must be rebuilt).
    pub fn ensure(
        &mut self,
        device: &wgpu::Device,
        format: Option<wgpu::TextureFormat>,
        size: [u32; 2],
        wants_f32: bool,
    ) -> bool {
        if format == Some(wgpu::TextureFormat::Rgba16Float) && wants_f32 && !self.warned {
            self.warned = true;
            log::warn!(
                "the adapter cannot filter f32 textures (FLOAT32_FILTERABLE): moments are stored in Rgba16Float, exponents clamped for f16"
            );
        }
        let current = self.atlas.as_ref().map(|a| (a.format, a.size));
        let wanted = format.map(|f| (f, size));
        if current == wanted {
            return false;
        }
        self.content.clear();
        self.atlas = format.map(|format| {
            let (texture, view) = texture(device, "antumbra moment atlas", size, format);
            Atlas {
                format,
                size,
                view,
                _texture: texture,
            }
        });
        true
    }

    /// Chooses the frame's moment pipelines for the atlas format (after [`MomentStage::ensure`],
    /// before any pass is recorded): a frame with a moment light waits for them unless warmed
    /// (no stand-in, see `pipelines`).
    pub fn select(&mut self, ctx: &FrameCtx) {
        self.chosen = self.format().and_then(|format| {
            self.pipelines
                .pipeline(ctx, format, self.build(ctx, format))
        });
    }

    /// Whether the atlas already holds `content` for `key` (then no conversion is needed).
    pub fn holds(&self, key: &TileKey, content: &Content) -> bool {
        self.content.get(key) == Some(content)
    }

    /// Converts and blurs `jobs` from `depth` into the moment atlas: two `moments` passes a
    /// job, timed as one span (their draws are not counted as draw calls, as before).
    pub fn record(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        depth: &wgpu::TextureView,
        jobs: &[MomentJob<'_>],
    ) {
        let (device, queue) = (ctx.device, ctx.queue);
        let Some(atlas) = self.atlas.as_ref() else {
            return;
        };
        if jobs.is_empty() {
            return;
        }
        let format = atlas.format;
        let edge = jobs.iter().map(|j| j.view.rect.size).max().unwrap_or(1);
        if self
            .scratch
            .as_ref()
            .is_none_or(|s| s.0 < edge || s.1 != format)
        {
            let (t, v) = texture(device, "antumbra moment scratch", [edge; 2], format);
            self.scratch = Some((edge, format, t, v));
        }
        let scratch = &self.scratch.as_ref().expect("created above").3;
        let slots: Vec<u8> = jobs
            .iter()
            .flat_map(|j| {
                let mut slot = vec![0u8; PASS_SLOT as usize];
                slot[..std::mem::size_of::<GpuMomentTile>()]
                    .copy_from_slice(bytemuck::bytes_of(&j.tile));
                slot
            })
            .collect();
        let mut regroup = false;
        write_grow(device, queue, &mut self.tiles, &slots, &mut regroup);
        let binding = |b| wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: b,
                offset: 0,
                size: wgpu::BufferSize::new(std::mem::size_of::<GpuMomentTile>() as u64),
            }),
        };
        let group = |layout, index, view| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("antumbra moment pass"),
                layout,
                entries: &[
                    binding(&self.tiles),
                    wgpu::BindGroupEntry {
                        binding: index,
                        resource: wgpu::BindingResource::TextureView(view),
                    },
                ],
            })
        };
        let group_h = group(&self.layout_h, 1, depth);
        let group_v = group(&self.layout_v, 2, scratch);
        // Chosen by `select`; a pipeline that failed to compile (reported): no tile converted.
        let Some((h, v)) = self.chosen.clone() else {
            return;
        };
        // One timestamp span over all the moment passes: begin on the first, end on the last.
        let span = pass::span(ctx, "moments");
        let last = 2 * jobs.len() - 1;
        for (i, job) in jobs.iter().enumerate() {
            let offset = (i as u64 * PASS_SLOT) as u32;
            let r = job.view.rect;
            for (k, (target, pipeline, group, origin)) in [
                (scratch, &h, &group_h, (0, 0)),
                (&atlas.view, &v, &group_v, (r.x, r.y)),
            ]
            .into_iter()
            .enumerate()
            {
                let part = 2 * i + k;
                let color = [Some(pass::color(target, None))];
                let spec = RenderPassSpec::new("moments", &color, None).timing(Timing::Part {
                    span: span.clone(),
                    first: part == 0,
                    last: part == last,
                });
                pass::render(ctx, encoder, spec, |pass, _| {
                    let s = r.size as f32;
                    pass.set_viewport(origin.0 as f32, origin.1 as f32, s, s, 0.0, 1.0);
                    pass.set_scissor_rect(origin.0, origin.1, r.size, r.size);
                    pass.set_pipeline(pipeline);
                    pass.set_bind_group(0, group, &[offset]);
                    pass.draw(0..3, 0..1);
                    0
                });
            }
            // Another tile written over an old rect invalidates what was cached there.
            self.content
                .retain(|k, (old, _)| *k == job.view.key || !old.overlaps(&r));
            self.content.insert(job.view.key, job.content);
        }
    }

    /// The build of `format`'s pipelines, to run on the compiling thread.
    fn build(
        &self,
        ctx: &FrameCtx,
        format: wgpu::TextureFormat,
    ) -> impl FnOnce() -> (wgpu::RenderPipeline, wgpu::RenderPipeline) + Send + 'static {
        let device = ctx.device.clone();
        let (h, v) = (self.layout_h.clone(), self.layout_v.clone());
        move || pipelines(&device, &h, &v, format)
    }

    /// Requests both moment formats' pipelines in the background, once (from the renderer's
    /// first frame; two small fullscreen pipelines each).
    pub fn warm(&self, ctx: &FrameCtx) {
        let formats = [
            wgpu::TextureFormat::Rgba16Float,
            wgpu::TextureFormat::Rgba32Float,
        ];
        self.pipelines
            .warm_once(ctx, formats, |f| self.build(ctx, f));
    }

    /// Forgets tiles that are no longer moment tiles this frame.
    pub fn retain(&mut self, keys: &HashSet<TileKey>) {
        self.content.retain(|k, _| keys.contains(k));
    }
}

fn pipelines(
    device: &wgpu::Device,
    layout_h: &wgpu::BindGroupLayout,
    layout_v: &wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
) -> (wgpu::RenderPipeline, wgpu::RenderPipeline) {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("moment pass"),
        source: pass_source().wgpu_source(),
    });
    let make = |layout: &wgpu::BindGroupLayout, entry: &str| {
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("moment pass"),
            bind_group_layouts: &[Some(layout)],
            immediate_size: 0,
        });
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("moment pass"),
            layout: Some(&pl),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_tile"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                targets: &[Some(format.into())],
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    (
        make(layout_h, "fs_horizontal"),
        make(layout_v, "fs_vertical"),
    )
}
