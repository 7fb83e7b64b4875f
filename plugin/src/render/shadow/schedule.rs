//! The one owner of the shadow-atlas cache: which shadow views are re-rendered this frame.
//!
//! Consumes `FrameShadows` as the ECS extracted it (each view's rect, matrices and `changed`
//! flag, each light's technique and importance, `ShadowCaching`: the update budget and static
//! caching) and the GPU facts only the renderer knows: what each atlas tile holds (`held`: its
//! rect and rebased matrix, written by the depth pass; cleared for a new atlas or another world,
//! dropped for a tile another view was drawn over) and the render origin. Produces one
//! [`Decision`] per view, the counts, and — for views the budget defers — the view as last
//! rendered ([`Schedule::sampled`]), so the shader samples what the tile holds.
//!
//! Rules (a pure function of those inputs and [`Schedule`]'s own record of each tile):
//! - **Must** (rendered whatever the budget, counted in it): no record of the tile, or the
//!   atlas does not hold it as recorded (new atlas, another world, overdrawn, moved origin,
//!   moved or resized rect), static caching off, or another technique;
//! - **Stale** (rendered within the budget, longest-waiting first, then most important, then
//!   by key): `changed` (light, caster set or a caster), a new matrix (cascades follow the
//!   camera), or deferred before;
//! - otherwise **Clean**: the tile is sampled as it is.
//!
//! **New views spread over frames** ([`Schedule::set_new_view_limit`], the renderer's
//! `Compilation::Background`): a view never rendered before (a light's first shadow maps)
//! counts against a per-frame allowance instead of rendering whatever it costs; one beyond it
//! waits for a later frame, and a light with such a view is drawn unshadowed until all its
//! views have been rendered once ([`Schedule::complete`]) — a new point light's six faces
//! over three frames instead of one frame paying all six.
//!
//! Several views per frame: the budget is the frame's (spent view after view), and a tile
//! decided by an earlier view this frame keeps that decision, so views shared between cameras
//! (spot, point) are rendered once per frame. A tile not in the previous frame leaves the
//! record ([`Schedule::begin_frame`]). Why here and not in the ECS: only the renderer sees
//! what the atlas holds, and one owner means one rule set (before, the ECS marked views
//! `dirty` and the renderer re-checked its tiles).

use std::collections::HashMap;

use glam::DVec3;

use super::Content;
use super::prepare::content_of;
use crate::shadow::{FrameShadows, ShadowTechnique, ShadowView, TileKey};

/// What [`Schedule::plan`] decided for one view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decision {
    /// Rendered this frame.
    Render,
    /// The tile holds the view (or what it was last rendered with, when deferred): sampled
    /// as it is, see [`Schedule::sampled`].
    Keep,
}

/// A tile as last rendered.
#[derive(Debug)]
struct Tile {
    /// The view it was rendered from (casters left out).
    rendered: ShadowView,
    technique: ShadowTechnique,
    /// Frames it has been stale but deferred by the budget (> 0: sampled on `rendered`).
    pending: u32,
    /// The frame it was last planned in.
    seen: u64,
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum State {
    Must,
    Stale,
    Clean,
    /// Planned by an earlier view this frame.
    Planned,
    /// Never rendered, beyond the frame's allowance of new views.
    Later,
}

/// The decisions of one [`Schedule::plan`], in flat view order (lights, then their views).
#[derive(Debug, Default)]
pub struct Scheduled {
    pub decisions: Vec<Decision>,
    /// Views rendered by this plan.
    pub rendered: u32,
    /// Stale views this plan left for a later frame.
    pub deferred: u32,
}

/// Each tile's record across frames; see the module docs.
#[derive(Debug, Default)]
pub struct Schedule {
    tiles: HashMap<TileKey, Tile>,
    frame: u64,
    budget_used: u32,
    /// Never-rendered views a frame may render (`None`: all of them).
    new_limit: Option<u32>,
    new_used: u32,
}

impl Schedule {
    /// Starts a frame (before its first view is planned): a fresh budget, and tiles not
    /// planned in the previous frame leave.
    pub fn begin_frame(&mut self) {
        self.frame += 1;
        self.budget_used = 0;
        self.new_used = 0;
        let frame = self.frame;
        self.tiles.retain(|_, t| t.seen + 1 >= frame);
    }

    /// Decides which of `shadows`' views are rendered, given what the atlas holds (`held`)
    /// and the render origin the tiles are rendered relative to; records the outcome.
    pub fn plan(
        &mut self,
        shadows: &FrameShadows,
        held: &HashMap<TileKey, Content>,
        origin: DVec3,
    ) -> Scheduled {
        let caching = shadows.caching;
        let mut states = Vec::new();
        for light in &shadows.lights {
            for v in &light.views {
                let state = match self.tiles.get(&v.key) {
                    None => State::Must,
                    Some(t)
                        if t.rendered.rect != v.rect
                            || held.get(&v.key) != Some(&content_of(&t.rendered, origin)) =>
                    {
                        State::Must
                    }
                    Some(t) if t.seen == self.frame => State::Planned,
                    Some(t) if !caching.static_caching || t.technique != light.technique => {
                        State::Must
                    }
                    Some(t) => {
                        let stale = t.pending > 0
                            || v.changed
                            || t.rendered.clip_from_world != v.clip_from_world;
                        if stale { State::Stale } else { State::Clean }
                    }
                };
                states.push((state, v, light.technique, light.importance));
            }
        }

        // New views beyond the frame's allowance wait (no record: still new next frame).
        if let Some(limit) = self.new_limit {
            for s in states.iter_mut() {
                if s.0 == State::Must && !self.tiles.contains_key(&s.1.key) {
                    if self.new_used < limit {
                        self.new_used += 1;
                    } else {
                        s.0 = State::Later;
                    }
                }
            }
        }
        // The budget: views without content first (always), then the longest-waiting, most
        // important stale views.
        let must = states.iter().filter(|s| s.0 == State::Must).count() as u32;
        let mut stale: Vec<usize> = (0..states.len())
            .filter(|&i| states[i].0 == State::Stale)
            .collect();
        let pending = |k: &TileKey| self.tiles.get(k).map_or(0, |t| t.pending);
        stale.sort_by(|&a, &b| {
            let (ka, kb) = (&states[a].1.key, &states[b].1.key);
            pending(kb)
                .cmp(&pending(ka))
                .then(states[b].3.total_cmp(&states[a].3))
                .then(ka.cmp(kb))
        });
        let left = caching.update_budget.saturating_sub(self.budget_used);
        let room = left.saturating_sub(must) as usize;
        stale.truncate(room);
        self.budget_used = self.budget_used.saturating_add(must + stale.len() as u32);

        let mut out = Scheduled::default();
        for (i, &(state, v, technique, _)) in states.iter().enumerate() {
            let render = state == State::Must || (state == State::Stale && stale.contains(&i));
            if render {
                out.rendered += 1;
                let mut rendered = v.clone();
                rendered.casters.clear();
                self.tiles.insert(
                    v.key,
                    Tile {
                        rendered,
                        technique,
                        pending: 0,
                        seen: self.frame,
                    },
                );
            } else if state == State::Later {
                out.deferred += 1;
            } else if state != State::Planned {
                let t = self
                    .tiles
                    .get_mut(&v.key)
                    .expect("kept views have a record");
                t.seen = self.frame;
                if state == State::Stale {
                    out.deferred += 1;
                    t.pending += 1;
                }
            }
            out.decisions.push(if render {
                Decision::Render
            } else {
                Decision::Keep
            });
        }
        out
    }

    /// The view as the shader samples it: `v`, or the view its tile was last rendered from
    /// while the budget defers it (an outdated shadow, not a misplaced one).
    pub fn sampled<'a>(&'a self, v: &'a ShadowView) -> &'a ShadowView {
        match self.tiles.get(&v.key) {
            Some(t) if t.pending > 0 => &t.rendered,
            _ => v,
        }
    }

    /// Limits the never-rendered views a frame renders (`None`: no limit, every frame complete;
    /// see the module docs).
    pub fn set_new_view_limit(&mut self, limit: Option<u32>) {
        self.new_limit = limit;
    }

    /// Whether every view of `light` has been rendered at least once (else the light is drawn
    /// unshadowed this frame).
    pub fn complete(&self, light: &crate::shadow::ShadowedLight) -> bool {
        light.views.iter().all(|v| self.tiles.contains_key(&v.key))
    }

    /// Forgets every tile (the next plan renders every view).
    pub fn clear(&mut self) {
        self.tiles.clear();
    }
}

/// The schedule with a CPU stand-in for the atlas (what a depth pass would leave in `held`),
/// origin at zero: the ECS tests see which views a renderer would render.
#[cfg(test)]
#[derive(Default)]
pub(crate) struct CpuAtlas {
    pub schedule: Schedule,
    held: HashMap<TileKey, Content>,
}

#[cfg(test)]
impl CpuAtlas {
    /// One frame of one view: the keys rendered, and the plan.
    pub fn frame(
        &mut self,
        shadows: &FrameShadows,
    ) -> (std::collections::BTreeSet<TileKey>, Scheduled) {
        self.schedule.begin_frame();
        self.view(shadows, DVec3::ZERO)
    }

    /// Another view of the current frame (or the first after [`CpuAtlas::frame`]'s start).
    pub fn view(
        &mut self,
        shadows: &FrameShadows,
        origin: DVec3,
    ) -> (std::collections::BTreeSet<TileKey>, Scheduled) {
        let plan = self.schedule.plan(shadows, &self.held, origin);
        let views = shadows.lights.iter().flat_map(|l| &l.views);
        let mut keys = std::collections::BTreeSet::new();
        for (v, d) in views.zip(&plan.decisions) {
            if *d == Decision::Render {
                let content = content_of(v, origin);
                let r = content.0;
                self.held
                    .retain(|k, (old, _)| *k == v.key || !old.overlaps(&r));
                self.held.insert(v.key, content);
                keys.insert(v.key);
            }
        }
        (keys, plan)
    }

    /// Drops what the atlas holds (a new atlas).
    pub fn lose_contents(&mut self) {
        self.held.clear();
    }
}

#[cfg(test)]
#[path = "schedule_tests.rs"]
mod tests;
