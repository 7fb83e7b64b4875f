//! The `shadows` render pass: the views to re-render into their atlas tiles (tile clear, then
//! casters), one pass for all of them, or one timed pass per view part when profiling.
//! Consumes the views chosen by `ShadowStage::record`; produces the atlas depth and the
//! stage's record of what each tile holds.
//!
//! A re-rendered tile is cleared only in the cells its casters may write now or wrote at its
//! last render (`crate::shadow::footprint`; the whole tile when that is unknown: a new or
//! moved tile, or one drawn over), as scissored clear triangles.
//!
//! One render pass holds all views: on a software rasterizer a render pass on the atlas costs
//! per *atlas* texel whatever it draws, so per-view passes would multiply that cost. A view's
//! casters of one mesh at consecutive draw indices are one instanced draw. Tried and not
//! taken: `Depth16Unorm` (a 16-bit depth changes what the hardware bias means and every
//! measured error), back-face culling (single-sided casters must cast, see "Culling and bias"
//! in `mod.rs`). The measured costs per texel, draw and pass are in `docs/performance.md`.

use std::collections::HashMap;

use super::{PASS_SLOT, ShadowStage, Todo, bias_key, content_clip};
use crate::render::frame::FrameCtx;
use crate::render::gpu_types::GpuShadowPassView;
use crate::render::pass::{self, RenderPassSpec, Timing};
use crate::shadow::footprint::{CELLS, Footprint};
use crate::shadow::{ShadowLightKind, ShadowView};

use super::resources::write_grow;

/// At most this many scissored clears per tile (`Footprint::rects` coarsens the grid above).
const MAX_CLEAR_RECTS: usize = 24;
/// A clear draw's fixed cost in texels cleared, for choosing between the tiles' clears and one
/// `LoadOp::Clear` of the whole atlas (an estimate: a scissored full-tile triangle ≈ 10 µs on
/// lavapipe, at 0.75 ns per texel cleared).
const CLEAR_DRAW_TEXELS: u64 = 16384;

impl ShadowStage {
    /// The cells of `v`'s tile its render must clear: its footprint and the one its tile was
    /// last rendered with, or every cell when the tile's last content is unknown.
    pub(super) fn clear_cells(&self, v: &ShadowView) -> Footprint {
        let known = self.content.get(&v.key).is_some_and(|c| c.0 == v.rect)
            && v.rect.size.is_multiple_of(CELLS);
        match self.drawn.get(&v.key).filter(|_| known) {
            Some(last) => last.union(v.footprint),
            None => Footprint::FULL,
        }
    }

    /// What clearing `v`'s tile costs, in texels: the texels its clear rectangles cover plus
    /// [`CLEAR_DRAW_TEXELS`] per rectangle.
    pub(super) fn clear_texels(&self, v: &ShadowView) -> u64 {
        self.clear_rects(v)
            .iter()
            .map(|r| u64::from(r[2]) * u64::from(r[3]) + CLEAR_DRAW_TEXELS)
            .sum()
    }

    /// The scissor rectangles (atlas texels: x, y, width, height) that clear `v`'s tile.
    pub(super) fn clear_rects(&self, v: &ShadowView) -> Vec<[u32; 4]> {
        let r = v.rect;
        let cells = self.clear_cells(v);
        if cells == Footprint::FULL || !r.size.is_multiple_of(CELLS) {
            return vec![[r.x, r.y, r.size, r.size]];
        }
        let c = r.size / CELLS;
        cells
            .rects(MAX_CLEAR_RECTS)
            .into_iter()
            .map(|[x0, y0, x1, y1]| [r.x + x0 * c, r.y + y0 * c, (x1 - x0) * c, (y1 - y0) * c])
            .collect()
    }

    /// The `shadows` pass: `todo`'s views into their depth tiles (`clear_all`: the whole atlas
    /// is cleared first, else each tile is), with the caster and clear pipelines
    /// [`ShadowStage::prepare`] looked up.
    pub(super) fn render_depth(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        todo: &[Todo<'_>],
        clear_all: bool,
    ) {
        let (device, queue) = (ctx.device, ctx.queue);
        let slots: Vec<u8> = todo
            .iter()
            .flat_map(|(_, _, _, content, _)| {
                let mut slot = vec![0u8; PASS_SLOT as usize];
                // The rebased matrix (`content_of`): what the tile will hold.
                let m = GpuShadowPassView {
                    clip_from_world: content_clip(content).to_cols_array_2d(),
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

        let atlas = self.atlas.as_ref().expect("atlas created above");
        let pass_group = self.pass_group.as_ref().expect("created above");
        let items = &ctx.input.draws.items;
        let clear = self.clear.as_ref().filter(|_| !clear_all);
        let clears: Vec<Vec<[u32; 4]>> = todo
            .iter()
            .map(|t| match clear {
                Some(_) => self.clear_rects(t.1),
                None => Vec::new(),
            })
            .collect();
        // Normally one pass for every view; profiling: a timed pass per view part (its
        // tile clear, its casters), named "shadow clear|casters KIND INDEX".
        let parts: Vec<(std::ops::Range<usize>, Part, String)> = if self.profile {
            let mut count: HashMap<ShadowLightKind, u32> = HashMap::new();
            let mut parts = Vec::new();
            for (i, t) in todo.iter().enumerate() {
                let n = count.entry(t.4).or_default();
                let kind = match t.4 {
                    ShadowLightKind::Directional => "sun",
                    ShadowLightKind::Spot => "spot",
                    ShadowLightKind::Point => "point",
                };
                if clear.is_some() {
                    parts.push((i..i + 1, Part::Clear, format!("shadow clear {kind} {n}")));
                }
                parts.push((
                    i..i + 1,
                    Part::Casters,
                    format!("shadow casters {kind} {n}"),
                ));
                *n += 1;
            }
            parts
        } else {
            vec![(0..todo.len(), Part::Both, "shadows".into())]
        };
        // The casters' first draw is this pass's (no warm draw needed after it).
        self.warm_drawn |= !todo.is_empty();
        let mut first = true;
        for (range, part, name) in parts {
            let depth = wgpu::RenderPassDepthStencilAttachment {
                view: &atlas.view,
                depth_ops: Some(wgpu::Operations {
                    load: if clear_all && first {
                        wgpu::LoadOp::Clear(0.0)
                    } else {
                        wgpu::LoadOp::Load
                    },
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            };
            first = false;
            let spec = RenderPassSpec::new("shadows", &[], Some(depth)).timing(Timing::As(&name));
            let casters = &self.casters;
            let clears = &clears;
            pass::render(ctx, encoder, spec, |pass, ctx| {
                let mut calls = 0;
                for slot in range {
                    let (_, v, bias, _, _) = &todo[slot];
                    let r = v.rect;
                    pass.set_viewport(
                        r.x as f32,
                        r.y as f32,
                        r.size as f32,
                        r.size as f32,
                        0.0,
                        1.0,
                    );
                    if let Some(clear) = clear.filter(|_| part != Part::Casters) {
                        let rects = &clears[slot];
                        if !rects.is_empty() {
                            pass.set_pipeline(clear);
                        }
                        // The full-tile triangle, scissored to each rectangle.
                        for &[x, y, w, h] in rects {
                            pass.set_scissor_rect(x, y, w, h);
                            pass.draw(0..3, 0..1);
                            calls += 1;
                        }
                    }
                    if part == Part::Clear {
                        continue;
                    }
                    pass.set_scissor_rect(r.x, r.y, r.size, r.size);
                    let Some(pipeline) = casters.get(&bias_key(*bias)) else {
                        continue;
                    };
                    pass.set_pipeline(pipeline);
                    pass.set_bind_group(0, ctx.frame_group, &[]);
                    pass.set_bind_group(1, pass_group, &[(slot as u64 * PASS_SLOT) as u32]);
                    let mut bound = None;
                    for run in caster_runs(&v.casters, items) {
                        let Some(mesh) = ctx.assets.uploaded_mesh(run.mesh) else {
                            continue;
                        };
                        if bound != Some(run.mesh) {
                            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                            pass.set_index_buffer(
                                mesh.indices.slice(..),
                                wgpu::IndexFormat::Uint32,
                            );
                            bound = Some(run.mesh);
                        }
                        pass.draw_indexed(0..mesh.index_count, 0, run.draws);
                        calls += 1;
                    }
                }
                calls
            });
        }
        for (_, v, _, content, _) in todo {
            // Another tile drawn over an old rect invalidates what was cached there.
            let r = v.rect;
            self.content
                .retain(|k, (old, _)| *k == v.key || !old.overlaps(&r));
            self.content.insert(v.key, *content);
            self.drawn.insert(v.key, v.footprint);
        }
        // A footprint is only trusted while its tile's content entry is (`clear_cells`).
        let content = &self.content;
        self.drawn.retain(|k, _| content.contains_key(k));
    }
}

/// Consecutive draw indices of one mesh: one instanced `draw_indexed` (instance index = draw
/// index). On lavapipe each draw call costs tens of µs whatever it covers, so 64 cubes drawn
/// one by one into a view cost more than their texels (see the module docs above).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct CasterRun {
    pub mesh: crate::mesh::MeshId,
    pub draws: std::ops::Range<u32>,
}

/// `casters` (ascending draw indices) as runs of consecutive indices sharing a mesh; indices
/// past `items` are skipped.
pub(super) fn caster_runs(casters: &[u32], items: &[crate::draws::DrawItem]) -> Vec<CasterRun> {
    let mut runs: Vec<CasterRun> = Vec::new();
    for &c in casters {
        let Some(item) = items.get(c as usize) else {
            continue;
        };
        match runs.last_mut() {
            Some(r) if r.mesh == item.mesh && r.draws.end == c => r.draws.end = c + 1,
            _ => runs.push(CasterRun {
                mesh: item.mesh,
                draws: c..c + 1,
            }),
        }
    }
    runs
}

/// What one `shadows` render pass draws of its views.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Part {
    Both,
    Clear,
    Casters,
}
