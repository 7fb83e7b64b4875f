//! The reachable shader variants: every (pipeline kind, WGSL) the renderer can request at run
//! time, and their naga validation under two capability sets.
//!
//! Consumes nothing but the modes' own source functions (the ones their pipeline caches call,
//! with the same key types), iterated over every value those keys can take at run time;
//! produces [`Variant`]s deduplicated by generated source. Invariants: a key dimension a mode
//! uses appears here through that mode's function, so a new def or key field changes the set
//! (and the validation test sees it). The light kinds a frame can have are
//! [`reachable_light_kinds`] (`cull_and_collect_lights`: a cookie only on its light kind, IES
//! only on point and spot lights). The two capability sets are documented in
//! `docs/shader-variants.md`: [`lavapipe_capabilities`] (what wgpu validates with on lavapipe,
//! the fullest device the renderer asks for) and [`downlevel_capabilities`].

use std::collections::HashSet;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::light::{EnvironmentDiffuse, LightKinds};
use crate::render::deferred::volumes::{LightVolumes, VolumeDraw};
use crate::render::forward::ForwardKey;
use crate::render::mode::DebugView;
use crate::render::shaders::{self, ShaderDefs, ShaderSpec};
use crate::render::stages::Instrument;
use crate::render::{
    clustered, deferred, deferred_lighting, forward, multipass, shadow, sky, tiled, tonemap,
};

/// One reachable variant: the pipeline kind that builds it and its shader.
#[derive(Clone, Debug)]
pub struct Variant {
    /// `mode/pass` (the first that reaches this shader).
    pub pipeline: &'static str,
    /// The key it was made from, for error messages.
    pub key: String,
    pub source: ShaderSpec,
    /// Needs `SHADER_EARLY_DEPTH_TEST` (only requested on a device with it).
    pub needs_early_depth: bool,
}

/// Every `LightKinds` a frame can have: ambient × environment mode × volumes (16 unlit
/// combinations) × each of directional, point, spot absent / present / present with its
/// cookie kind × IES (only with a point or spot light) × area lights absent / present.
pub fn reachable_light_kinds() -> Vec<LightKinds> {
    let envs = [
        None,
        Some(EnvironmentDiffuse::Sh9),
        Some(EnvironmentDiffuse::IrradianceMap),
        Some(EnvironmentDiffuse::Ambient),
    ];
    // (present, cookie) per light kind.
    let light = [(false, false), (true, false), (true, true)];
    let mut all = Vec::new();
    for ambient in [false, true] {
        for environment in envs {
            for irradiance_volume in [false, true] {
                for (directional, cookie_tiled) in light {
                    for (point, cookie_cube) in light {
                        for (spot, cookie_projected) in light {
                            for (ies, area) in
                                [(false, false), (true, false), (false, true), (true, true)]
                            {
                                if ies && !(point || spot) {
                                    continue;
                                }
                                all.push(LightKinds {
                                    ambient,
                                    directional,
                                    point,
                                    spot,
                                    area,
                                    ies,
                                    cookie_projected,
                                    cookie_cube,
                                    cookie_tiled,
                                    environment,
                                    irradiance_volume,
                                });
                            }
                        }
                    }
                }
            }
        }
    }
    all
}

/// The shadow defs `ShadowBindings::features` returns, and none.
fn binding_shadow_sets() -> Vec<ShaderDefs> {
    std::iter::once(ShaderDefs::empty())
        .chain(
            shadow::FEATURE_SETS
                .iter()
                .copied()
                .filter(|s| !s.contains(shadow::DEFER_FEATURE)),
        )
        .collect()
}

/// Forward's light-loop sets (`ShadowBindings::light_loop_features`), and none.
fn light_loop_shadow_sets() -> Vec<ShaderDefs> {
    std::iter::once(ShaderDefs::empty())
        .chain(shadow::FEATURE_SETS.iter().copied())
        .collect()
}

fn forward_keys(kinds: &[LightKinds]) -> Vec<ForwardKey> {
    [false, true]
        .into_iter()
        .flat_map(|base_color_texture| {
            kinds.iter().map(move |&kinds| ForwardKey {
                kinds,
                base_color_texture,
            })
        })
        .collect()
}

/// Collects variants, dropping a shader already seen: the same top-level source with the same
/// defs it tests ([`ShaderSpec`] equality), i.e. the same composed module.
struct Set {
    seen: HashSet<ShaderSpec>,
    out: Vec<Variant>,
}

impl Set {
    fn add(&mut self, pipeline: &'static str, key: impl FnOnce() -> String, source: ShaderSpec) {
        if self.seen.insert(source) {
            self.out.push(Variant {
                pipeline,
                key: key(),
                needs_early_depth: false,
                source,
            });
        }
    }

    /// Like [`Set::add`], for a source composed with `defs` (marks `FORCE_EARLY_DEPTH`).
    fn add_defs(&mut self, pipeline: &'static str, defs: ShaderDefs, source: ShaderSpec) {
        let before = self.out.len();
        self.add(pipeline, || defs.label(), source);
        if self.out.len() > before {
            self.out[before].needs_early_depth = defs.contains(ShaderDefs::FORCE_EARLY_DEPTH);
        }
    }
}

/// Every variant the renderer can request, deduplicated by source (see the module docs).
pub fn reachable() -> Vec<Variant> {
    reachable_with(&reachable_light_kinds())
}

/// A covering subset of [`reachable_light_kinds`] for `cargo test`: each of the 51
/// per-light combinations (kinds, IES, cookies) once, the i-th with the (i mod 16)-th unlit
/// combination (ambient, environment mode, volume), so every per-light and every unlit
/// combination occurs, each with the full product of the other key dimensions; area lights on
/// every other entry and once alone (52 entries).
pub fn covering_light_kinds() -> Vec<LightKinds> {
    let all = reachable_light_kinds();
    let mut lights: Vec<LightKinds> = Vec::new();
    let mut unlit: Vec<LightKinds> = Vec::new();
    for k in all.iter().filter(|k| !k.area) {
        if !lights.contains(&k.lights_only()) {
            lights.push(k.lights_only());
        }
        if !unlit.contains(&k.unlit_only()) {
            unlit.push(k.unlit_only());
        }
    }
    // Area lights (their own `AREA_LIGHTS` code, independent of the other kinds' and of the
    // shaping) on every other combination, and once alone.
    let only_area = LightKinds {
        area: true,
        ..Default::default()
    };
    lights
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let u = unlit[i % unlit.len()];
            LightKinds {
                ambient: u.ambient,
                environment: u.environment,
                irradiance_volume: u.irradiance_volume,
                area: i % 2 == 1,
                ..*l
            }
        })
        .chain([only_area])
        .collect()
}

/// [`reachable`] for the frames whose light kinds are in `kinds` (every other key dimension
/// complete).
pub fn reachable_with(kinds: &[LightKinds]) -> Vec<Variant> {
    let kinds = kinds.to_vec();
    let keys = forward_keys(&kinds);
    let binding_sets = binding_shadow_sets();
    let mut set = Set {
        seen: HashSet::new(),
        out: Vec::new(),
    };
    let none = ShaderDefs::empty();

    // Passes without permutations (MSAA changes only pipeline state, not the source).
    set.add_defs(
        "depth pre-pass",
        none,
        shaders::compose(shaders::DEPTH_PREPASS, none),
    );
    set.add_defs("shadow pass", none, shadow::pass_source());
    set.add_defs("shadow moments", none, shadow::moments::pass_source());
    set.add_defs("sky", none, sky::source());
    set.add_defs("planar shadows", none, shadow::planar::source());
    set.add_defs(
        "shadow volumes/extrude",
        none,
        shadow::volume::gpu::silhouette_source(),
    );
    set.add_defs(
        "shadow volumes/stencil",
        none,
        shadow::volume::gpu::stencil_source(),
    );
    for srgb in [false, true] {
        set.add(
            "tonemap",
            || format!("srgb_encode={srgb}"),
            tonemap::source(srgb),
        );
    }

    // Forward (and the transparent pass of Forward, ForwardMultiPass, the deferred modes).
    for &key in &keys {
        for shadow in light_loop_shadow_sets() {
            set.add_defs("forward", key.features() | shadow, key.source_with(shadow));
        }
        for shadows in [false, true] {
            let defs = forward::transparent::features(key, shadows);
            set.add_defs(
                "forward/transparent",
                defs,
                forward::transparent::source(key, shadows),
            );
        }
    }

    // Clustered and TiledForward: opaque pass by key × shadow defs × instrumentation × early
    // depth; their own transparent passes; the tile cull by transparency × MSAA.
    for &key in &keys {
        // Clustered's opaque pass has Forward's deferred shadowed loop too.
        for shadow in light_loop_shadow_sets() {
            for count in Instrument::ALL {
                for early in [false, true] {
                    let defs = crate::render::stages::early_depth_for(
                        count.apply(clustered::features_with(key, shadow)),
                        early,
                    );
                    set.add_defs(
                        "clustered",
                        defs,
                        clustered::pipeline_source(key, shadow, count, early),
                    );
                }
            }
        }
        for &shadow in &binding_sets {
            for count in Instrument::ALL {
                for early in [false, true] {
                    let defs = crate::render::stages::early_depth_for(
                        count.apply(key.features() | shadow),
                        early,
                    );
                    set.add_defs(
                        "tiled-forward",
                        defs,
                        tiled::forward::pipeline_source(key, shadow, count, early),
                    );
                }
            }
        }
        for shadows in [false, true] {
            let label = || clustered::label(key, shadows);
            set.add(
                "clustered/transparent",
                label,
                clustered::transparent_source(key, shadows),
            );
            set.add(
                "tiled-forward/transparent",
                || tiled::forward::label(key, shadows),
                tiled::forward::transparent_source(key, shadows),
            );
        }
    }
    for transparent in [false, true] {
        for samples in [1, 4] {
            let defs = tiled::cull::cull_features(tiled::forward::cull_base(transparent), samples);
            set.add_defs(
                "tiled/cull",
                defs,
                tiled::cull::compose(tiled::cull::TILE_CULL, defs),
            );
        }
    }

    // TiledDeferred: G-buffer by unlit kinds × texture × shadows; the compute shade pass by
    // kinds × shadow defs × instrumentation; the blit.
    for &key in &keys {
        let unlit = ForwardKey {
            kinds: key.kinds.unlit_only(),
            ..key
        };
        for shadows in [false, true] {
            set.add(
                "tiled-deferred/gbuffer",
                || format!("{unlit:?} shadows={shadows}"),
                tiled::deferred::gbuffer_source(unlit, shadows),
            );
        }
    }
    for &kinds in &kinds {
        for &shadow in &binding_sets {
            for count in Instrument::ALL {
                set.add(
                    "tiled-deferred/shade",
                    || format!("{kinds:?} {} {count:?}", shadow.label()),
                    tiled::deferred::shade_pipeline_source(kinds, shadow, count),
                );
            }
        }
    }
    set.add_defs(
        "tiled-deferred/blit",
        none,
        tiled::cull::compose(tiled::cull::BLIT, none),
    );

    // ForwardMultiPass: by key × shadow defs; the resolve by MSAA.
    for &key in &keys {
        for &shadow in &binding_sets {
            set.add_defs(
                "forward-multi-pass",
                key.features() | shadow,
                multipass::source_with(key, shadow),
            );
        }
    }
    for samples in [1, 4] {
        set.add(
            "forward-multi-pass/resolve",
            || format!("samples={samples}"),
            multipass::resolve_source(samples),
        );
    }

    // Deferred and DeferredLighting: the G-buffer / normals / material passes, the light
    // volumes of each draw by shadow defs × the shaping that draw's lights can have, the
    // G-buffer debug views.
    for &key in &keys {
        for shadows in [false, true] {
            // Both G-buffer layouts: with the remainder target (truncating blends) and without.
            for no_remainder in [false, true] {
                let g = deferred::GBufferKey {
                    unlit: key.kinds.unlit_only(),
                    base_color_texture: key.base_color_texture,
                    shadows,
                    no_remainder,
                };
                set.add_defs("deferred/gbuffer", g.features(), g.source());
            }
            let defs = deferred_lighting::normals_features(key.base_color_texture, shadows);
            set.add_defs(
                "deferred-lighting/normals",
                defs,
                deferred_lighting::compose(deferred_lighting::NORMALS_SOURCE, defs),
            );
        }
        let m = deferred_lighting::MaterialKey {
            unlit: key.kinds.unlit_only(),
            base_color_texture: key.base_color_texture,
        };
        set.add_defs("deferred-lighting/material", m.features(), m.source());
    }
    let light_passes: [(&'static str, fn(ShaderDefs) -> ShaderSpec); 3] = [
        ("deferred/light", deferred::light_source),
        ("deferred/light", deferred::light_source_no_remainder),
        (
            "deferred-lighting/accumulate",
            deferred_lighting::accumulate_source,
        ),
    ];
    for (pipeline, compose) in light_passes {
        for &kinds in &kinds {
            for draw in VolumeDraw::ALL {
                for &shadow in &binding_sets {
                    set.add(
                        pipeline,
                        || format!("{draw:?} {} {kinds:?}", shadow.label()),
                        LightVolumes::source_with(compose, draw, shadow, kinds),
                    );
                }
            }
        }
    }
    set.add_defs(
        "deferred/resolve",
        none,
        shaders::compose(deferred::RESOLVE_SOURCE, none),
    );
    for view in DebugView::ALL {
        for thin in [false, true] {
            if let Some(source) = deferred::debug::source(view, thin) {
                set.add("deferred/debug", || format!("{view:?} thin={thin}"), source);
            }
        }
    }
    set.out
}

/// The device features the renderer asks for (`GpuContext::from_instance`) that change naga
/// validation, as lavapipe grants them: `SHADER_EARLY_DEPTH_TEST`, with a compliant
/// (non-downlevel) Vulkan adapter's flags.
pub fn lavapipe_capabilities() -> naga::valid::Capabilities {
    wgpu_naga_bridge::features_to_naga_capabilities(
        crate::render::context::WANTED_FEATURES,
        wgpu::DownlevelFlags::compliant(),
    )
}

/// A downlevel adapter: none of the optional features and only the downlevel flag the renderer
/// requires (`MULTISAMPLED_SHADING`: ForwardMultiPass's MSAA resolve reads `sample_index`).
pub fn downlevel_capabilities() -> naga::valid::Capabilities {
    wgpu_naga_bridge::features_to_naga_capabilities(
        wgpu::Features::empty(),
        wgpu::DownlevelFlags::MULTISAMPLED_SHADING,
    )
}

/// Composes `v` and validates it with each capability set it can meet at run time (variants
/// that need the early depth test only with [`lavapipe_capabilities`]). Err: the first failure.
pub fn validate(v: &Variant) -> Result<(), String> {
    validate_timed(v).0
}

/// [`validate`], with the time composing took and the time validating took.
fn validate_timed(v: &Variant) -> (Result<(), String>, Duration, Duration) {
    let t = Instant::now();
    let r = v.source.try_module();
    let composed = t.elapsed();
    let module = match r {
        Ok(m) => m,
        Err(e) => {
            return (
                Err(format!("{} [{}]: compose error:\n{e}", v.pipeline, v.key)),
                composed,
                Duration::ZERO,
            );
        }
    };
    let r = check(v, &module);
    (r, composed, t.elapsed() - composed)
}

fn check(v: &Variant, module: &naga::Module) -> Result<(), String> {
    let _ = v.pipeline;
    let mut sets = vec![("lavapipe", lavapipe_capabilities())];
    if !v.needs_early_depth {
        sets.push(("downlevel", downlevel_capabilities()));
    }
    for (name, caps) in sets {
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
            .validate(module)
            .map_err(|e| {
                format!(
                    "{} [{}] with the {name} capabilities:\n{e:?}",
                    v.pipeline, v.key,
                )
            })?;
    }
    Ok(())
}

/// The result of validating the whole reachable set.
#[derive(Debug)]
pub struct Report {
    pub reachable: usize,
    pub validated: usize,
    /// The failures' messages (at most the first few).
    pub errors: Vec<String>,
    /// Time spent composing (naga_oil) and validating (naga, both capability sets), summed
    /// over the threads.
    pub compose_time: Duration,
    pub validate_time: Duration,
}

impl Report {
    /// `variants reachable=N validated=N` (the `example_game variants` line).
    pub fn line(&self) -> String {
        format!(
            "variants reachable={} validated={}",
            self.reachable, self.validated
        )
    }
}

/// Validates every reachable variant on rayon's pool.
pub fn validate_reachable() -> Report {
    validate_all(&reachable())
}

/// Validates `variants` on rayon's pool.
pub fn validate_all(variants: &[Variant]) -> Report {
    let results: Vec<_> = variants.par_iter().map(validate_timed).collect();
    let errors: Vec<String> = results
        .iter()
        .filter_map(|(r, _, _)| r.as_ref().err().cloned())
        .collect();
    Report {
        reachable: variants.len(),
        validated: variants.len() - errors.len(),
        errors: errors.into_iter().take(5).collect(),
        compose_time: results.iter().map(|r| r.1).sum(),
        validate_time: results.iter().map(|r| r.2).sum(),
    }
}

#[cfg(test)]
mod tests;
