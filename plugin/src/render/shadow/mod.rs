//! Shadow maps, GPU side: renders the views of `FrameShadows` into one depth atlas and binds
//! what the lighting shaders need to sample them (`shadow.inc.wgsl`, bind group 3).
//!
//! Consumes `FrameInput::shadows` (the CPU side's views, matrices, atlas rects, caster lists,
//! `dirty` flags, receivers), `FrameDraws` (casters are `items` indices), the uploaded meshes
//! and the frame bind group; produces the atlas contents, [`ShadowBindings`] (set as
//! `FrameCtx::shadow`) and `RenderReport::shadow_views_rendered`.
//!
//! ## The atlas
//! One `Depth32Float` texture, `FrameShadows::atlas_size`² texels (from `ShadowConfig::atlas`),
//! usage RENDER_ATTACHMENT | TEXTURE_BINDING | COPY_SRC. Each view owns a square tile
//! (`ShadowView::rect`); sampling maps `uv = uv_rect.xy + (ndc.xy·(0.5, −0.5) + 0.5)·uv_rect.zw`.
//! **Conventional depth**: 0 at the view's near plane, 1 at far, cleared to 1, depth test
//! `Less`, sampled with `LessEqual` comparison samplers (1 = lit). No moment atlas yet.
//!
//! ## Passes (in `Renderer::render`, before the mode's passes)
//! 1. `shadows` (debug group and timestamp; skipped when no view needs rendering): one render
//!    pass on the atlas with `LoadOp::Load` (`Clear(1.0)` when the atlas was just created).
//!    For each view to render: viewport + scissor on its tile; a full-tile triangle writing
//!    depth 1 with compare `Always` clears only that tile (cached tiles survive); then its
//!    casters, one `draw_indexed` each, with instance index = draw index (the shared mesh
//!    convention) and the view's `clip_from_world` from a 256-byte slot of a dynamic-offset
//!    uniform (`set_bind_group(1, …, &[view · 256])`): no per-view bind groups, no immediates.
//!
//! A view is rendered when the CPU marked it `dirty`, or when the atlas does not hold it as
//! sampled (new atlas, another world rendered in between — see `invalidate` — or another
//! tile drawn over its rect): static caching needs every frame prepared to be rendered.
//!
//! ## Culling and bias
//! - **No face culling**: both faces are rendered. The reference's shadow rays are blocked by
//!   either side of a triangle, single-sided planes (floors, walls, leaves) must cast, and the
//!   map then stores the surface nearest the light, which is what V_L sees. The acne this
//!   leaves on lit faces is what the bias below removes.
//! - `ShadowBias::constant` and `slope_scaled` are hardware depth bias (wgpu `DepthBiasState`,
//!   constant rounded to an integer): positive pushes stored depth away from the light. Shadow
//!   pipelines are cached per (constant, slope) pair.
//! - `ShadowBias::normal_offset_texels`, in the shader: the receiver moves along its shading
//!   normal by that many texels of the view at the receiver (`texel_size_m · clip.w`: `w` is
//!   the distance along the view axis for perspective views, 1 for cascades).
//!
//! ## Techniques on the GPU
//! - `Hard`: one `textureSampleCompareLevel` tap at the centre of the texel holding the
//!   receiver (a bilinear comparison tap there reads that texel alone): binary, nearest.
//! - `Pcf { kernel }`: the average of kernel × kernel bilinear (hardware 2×2) comparison taps
//!   one texel apart, i.e. a tent over kernel + 1 texels per axis, computed exactly with
//!   ((kernel + 1)/2)² weighted hardware taps (4 for 3×3; each covers two texel pairs, placed
//!   by their weights — 2.3× fewer taps, measured below). Taps are clamped half a texel inside
//!   the tile so they never read a neighbour tile (the CPU side pads tiles for the filter).
//! - `Vsm`, `Esm`, `Evsm`, `Msm`, `Pcss`: **not yet implemented on the GPU**; they are sampled
//!   as `Pcf { kernel: 3 }` and a warning is logged once per technique.
//! - View choice: spot = its view; point = the cube face of the major axis of `p − light`;
//!   directional = the first cascade whose view-depth range holds p, blended into the next
//!   over the blend band, unshadowed beyond the last. Outside a view's volume: lit.
//! - Cost: the `SHADOWS` permutation exists only when the frame has a shadowed light; in it,
//!   unshadowed lights (`view_count == 0`) and zero-contribution pixels skip the lookup.
//!
//! ## Cost (lavapipe, 2 cores, 1024² tiles; `tests/shadows.rs`, test `timing`)
//! - `shadows` pass, every view re-rendered: spot (1 tile) ≈ 5 ms, point (6) ≈ 13 ms,
//!   directional (4 cascades) ≈ 11 ms, about 2 ns per tile texel, of which the tile clear is
//!   over half (measured 11.3 → 4.3 ms without it; clearing the whole 4096² atlas instead
//!   costs 40 ms). With static caching a static scene renders 0 views: no pass at all.
//! - Sampling, 512², one shadowed light: forward pass ≈ 8 → 30 ms (PCF 3×3; hard −3 ms,
//!   5×5 +5 ms). The shader is written for llvmpipe, which runs both sides of divergent
//!   branches: one path per pixel to the taps, the second cascade of the blend band as a
//!   second loop iteration, `Hard` as a PCF tap (one code path), PCF with 4 taps for 3×3
//!   (from 9: the forward pass went 48 → 30 ms).
//!
//! ## Adopting shadows in a mode (Forward does this)
//! ```text
//! features.insert(shadow::FEATURE) when ctx.shadow.is_some()          // "SHADOWS" permutation
//! layouts = shadow::pipeline_layouts(&[frame, material?, mode's group 2?], ctx.layouts)
//! if let Some(s) = ctx.shadow { s.bind(&mut pass) }                   // groups 1 and 3
//! ```
//! and in WGSL, under `#if SHADOWS`: `shade_light_shadowed(lights[i], i, sp)` for draws where
//! `shadow_receives(draw)` (deferred modes store that bit in their G-buffer).
//!
//! `pipeline_layouts` always puts the material layout at group 1, and `bind` binds a
//! placeholder material group there (textured draws rebind their own). Layouts differing at
//! group 1 (`None` for untextured, material for textured) would break group 3 when a pass
//! switches pipelines: Vulkan keeps a set bound only while all lower sets' layouts match, and
//! wgpu 30 does not rebind after a `Some → None` change (measured: shadows vanished on the
//! untextured draws after the first textured one).

mod data;
mod resources;
#[cfg(test)]
mod tests;

use std::collections::{BTreeSet, HashMap, HashSet};

pub use data::{FALLBACK_PCF_KERNEL, ShadowData, gpu_technique, pack};
pub use resources::layout;

use resources::{bias_key, buffer, placeholder_material, write_grow};

use crate::gpu_types::{GpuShadowGlobals, GpuShadowPassView};
use crate::render::frame::{FrameCtx, SharedLayouts};
use crate::render::shaders;
use crate::shadow::{AtlasRect, TileKey};

/// The shader feature of the shadowed permutations.
pub const FEATURE: &str = "SHADOWS";
/// The bind group index of the sampling resources (see `shadow.inc.wgsl`).
pub const GROUP: u32 = 3;
/// Format of the shadow atlas.
pub const ATLAS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Stride of the shadow pass's per-view uniform slots (the dynamic-offset alignment).
const PASS_SLOT: u64 = 256;

/// The pipeline layout of a shadowed permutation: `layouts` with the material layout at
/// group 1 (textured or not, see the module docs), padded with `None` up to group 3, then the
/// shadow layout.
pub fn pipeline_layouts<'a>(
    layouts: &[Option<&'a wgpu::BindGroupLayout>],
    shared: &'a SharedLayouts,
) -> Vec<Option<&'a wgpu::BindGroupLayout>> {
    let mut out = layouts.to_vec();
    out.resize(GROUP as usize, None);
    out[1] = Some(&shared.material_texture);
    out.push(Some(&shared.shadow));
    out
}

/// What a mode binds to sample shadows (`FrameCtx::shadow`, set when the frame has them).
#[derive(Clone, Copy)]
pub struct ShadowBindings<'a> {
    /// Bind group 3 (`shadow.inc.wgsl`).
    pub group: &'a wgpu::BindGroup,
    /// A 1×1 material group for group 1 of untextured shadowed pipelines.
    pub material_placeholder: &'a wgpu::BindGroup,
}

impl ShadowBindings<'_> {
    /// Binds the placeholder material group at 1 and the sampling group at 3.
    pub fn bind(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_bind_group(1, self.material_placeholder, &[]);
        pass.set_bind_group(GROUP, self.group, &[]);
    }
}

/// The shadow pass pipeline's source.
pub fn pass_source() -> String {
    shaders::compose(shaders::SHADOW_PASS, &BTreeSet::new())
}

struct Atlas {
    size: u32,
    texture: wgpu::Texture,
    view: wgpu::TextureView,
}

/// What the atlas holds for one tile: its rect and the matrix it was rendered with.
type Content = (AtlasRect, [u32; 16]);

/// The shadow stage's GPU state, kept by the renderer.
pub struct ShadowStage {
    atlas: Option<Atlas>,
    globals: wgpu::Buffer,
    lights: wgpu::Buffer,
    views: wgpu::Buffer,
    receivers: wgpu::Buffer,
    pass_views: wgpu::Buffer,
    pass_layout: wgpu::BindGroupLayout,
    pass_group: Option<wgpu::BindGroup>,
    sample_group: Option<wgpu::BindGroup>,
    placeholder: wgpu::BindGroup,
    linear: wgpu::Sampler,
    casters: HashMap<(i32, u32), wgpu::RenderPipeline>,
    clear: Option<wgpu::RenderPipeline>,
    content: HashMap<TileKey, Content>,
    warned: HashSet<&'static str>,
    active: bool,
}

impl ShadowStage {
    /// `material_layout`: `SharedLayouts::material_texture` (for the placeholder group).
    pub fn new(device: &wgpu::Device, material_layout: &wgpu::BindGroupLayout) -> Self {
        use wgpu::BufferUsages as U;
        let comparison = |label, filter| {
            device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some(label),
                mag_filter: filter,
                min_filter: filter,
                compare: Some(wgpu::CompareFunction::LessEqual),
                ..Default::default()
            })
        };
        let pass_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("antumbra shadow pass view layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<GpuShadowPassView>() as u64,
                    ),
                },
                count: None,
            }],
        });
        let size = std::mem::size_of::<GpuShadowGlobals>() as u64;
        Self {
            atlas: None,
            globals: buffer(device, "antumbra shadow globals", size, U::UNIFORM),
            lights: buffer(device, "antumbra shadow lights", 1024, U::STORAGE),
            views: buffer(device, "antumbra shadow views", 4096, U::STORAGE),
            receivers: buffer(device, "antumbra shadow receivers", 256, U::STORAGE),
            pass_views: buffer(
                device,
                "antumbra shadow pass views",
                16 * PASS_SLOT,
                U::UNIFORM,
            ),
            pass_layout,
            pass_group: None,
            sample_group: None,
            placeholder: placeholder_material(device, material_layout),
            linear: comparison("antumbra shadow pcf sampler", wgpu::FilterMode::Linear),
            casters: HashMap::new(),
            clear: None,
            content: HashMap::new(),
            warned: HashSet::new(),
            active: false,
        }
    }

    /// Forgets what the atlas holds: every view is re-rendered next frame (call when the
    /// `FrameShadows` rendered next come from another world).
    pub fn invalidate(&mut self) {
        self.content.clear();
    }

    /// What modes bind when this frame has shadows.
    pub fn bindings(&self) -> Option<ShadowBindings<'_>> {
        let group = self.sample_group.as_ref().filter(|_| self.active)?;
        Some(ShadowBindings {
            group,
            material_placeholder: &self.placeholder,
        })
    }

    /// The atlas texture (tests, debug views).
    pub fn atlas(&self) -> Option<&wgpu::Texture> {
        self.atlas.as_ref().map(|a| &a.texture)
    }

    /// Uploads the sampling data and renders the views that need it. Returns whether the frame
    /// has shadows (then [`ShadowStage::bindings`] is `Some`).
    pub fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) -> bool {
        self.active = false;
        let Some(shadows) = ctx.input.shadows else {
            return false;
        };
        if shadows.lights.iter().all(|l| l.views.is_empty()) {
            return false;
        }
        let (device, queue) = (ctx.device, ctx.queue);
        let size = shadows.atlas_size.max(1);
        let fresh = self.atlas.as_ref().map(|a| a.size) != Some(size);
        if fresh {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("antumbra shadow atlas"),
                size: wgpu::Extent3d {
                    width: size,
                    height: size,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: ATLAS_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            self.atlas = Some(Atlas {
                size,
                texture,
                view,
            });
            self.content.clear();
            self.sample_group = None;
        }

        // 1. Sampling data, every frame (a few hundred bytes).
        let data = pack(
            shadows,
            ctx.input.lights,
            ctx.input.draws.items.len(),
            ctx.input.view,
        );
        for name in &data.fallbacks {
            if self.warned.insert(name) {
                log::warn!(
                    "shadow technique `{name}` is not implemented on the GPU yet: sampled as pcf {FALLBACK_PCF_KERNEL}x{FALLBACK_PCF_KERNEL}"
                );
            }
        }
        let mut regroup = self.sample_group.is_none();
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&data.globals));
        for (buf, bytes) in [
            (&mut self.lights, bytemuck::cast_slice(&data.lights)),
            (&mut self.views, bytemuck::cast_slice(&data.views)),
            (&mut self.receivers, bytemuck::cast_slice(&data.receivers)),
        ] {
            write_grow(device, queue, buf, bytes, &mut regroup);
        }
        if regroup {
            self.sample_group = Some(self.make_sample_group(device, &ctx.layouts.shadow));
        }
        self.active = true;

        // 2. Which views to render: dirty, or not what the atlas holds.
        let mut todo = Vec::new();
        let mut flat = 0u32;
        for light in &shadows.lights {
            for v in &light.views {
                let content = (v.rect, v.clip_from_world.to_cols_array().map(f32::to_bits));
                if fresh || v.dirty || self.content.get(&v.key) != Some(&content) {
                    todo.push((flat, v, light.bias, content));
                }
                flat += 1;
            }
        }
        ctx.report.shadow_views_rendered = todo.len() as u32;
        if todo.is_empty() {
            return true;
        }

        // 3. The shadow pass.
        let slots: Vec<u8> = todo
            .iter()
            .flat_map(|(_, v, _, _)| {
                let mut slot = vec![0u8; PASS_SLOT as usize];
                let m = GpuShadowPassView {
                    clip_from_world: v.clip_from_world.to_cols_array_2d(),
                };
                slot[..std::mem::size_of::<GpuShadowPassView>()]
                    .copy_from_slice(bytemuck::bytes_of(&m));
                slot
            })
            .collect();
        let mut regroup_pass = self.pass_group.is_none();
        write_grow(
            device,
            queue,
            &mut self.pass_views,
            &slots,
            &mut regroup_pass,
        );
        if regroup_pass {
            self.pass_group =
                Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("antumbra shadow pass views"),
                    layout: &self.pass_layout,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &self.pass_views,
                            offset: 0,
                            size: wgpu::BufferSize::new(
                                std::mem::size_of::<GpuShadowPassView>() as u64
                            ),
                        }),
                    }],
                }));
        }
        for (_, _, bias, _) in &todo {
            self.caster_pipeline(device, ctx.layouts, *bias);
        }
        if !fresh && self.clear.is_none() {
            self.clear = Some(self.clear_pipeline(device));
        }

        encoder.push_debug_group("shadows");
        let timestamp_writes = ctx.timer.render("shadows");
        let atlas = self.atlas.as_ref().expect("atlas created above");
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadows"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &atlas.view,
                depth_ops: Some(wgpu::Operations {
                    load: if fresh {
                        wgpu::LoadOp::Clear(1.0)
                    } else {
                        wgpu::LoadOp::Load
                    },
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let pass_group = self.pass_group.as_ref().expect("created above");
        let items = &ctx.input.draws.items;
        let mut calls = 0;
        for (slot, (_, v, bias, content)) in todo.iter().enumerate() {
            let r = v.rect;
            pass.set_viewport(
                r.x as f32,
                r.y as f32,
                r.size as f32,
                r.size as f32,
                0.0,
                1.0,
            );
            pass.set_scissor_rect(r.x, r.y, r.size, r.size);
            if let Some(clear) = self.clear.as_ref().filter(|_| !fresh) {
                pass.set_pipeline(clear);
                pass.draw(0..3, 0..1);
                calls += 1;
            }
            pass.set_pipeline(&self.casters[&bias_key(*bias)]);
            pass.set_bind_group(0, ctx.frame_group, &[]);
            pass.set_bind_group(1, pass_group, &[(slot as u64 * PASS_SLOT) as u32]);
            for &c in &v.casters {
                let Some(item) = items.get(c as usize) else {
                    continue;
                };
                let Some(mesh) = ctx.assets.uploaded_mesh(item.mesh) else {
                    continue;
                };
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.index_count, 0, c..c + 1);
                calls += 1;
            }
            // Another tile drawn over an old rect invalidates what was cached there.
            self.content
                .retain(|k, (old, _)| *k == v.key || !old.overlaps(&r));
            self.content.insert(v.key, *content);
        }
        drop(pass);
        encoder.pop_debug_group();
        ctx.report.draw_calls += calls;
        ctx.report.passes += 1;
        true
    }
}
