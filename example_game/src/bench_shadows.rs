//! `bench shadows`: every shadow technique × setting against the reference's exact V_L, and
//! `bench shadows --scene shadowed`: the shadow cost on shared/bench/shadowed-scene.md.
//!
//! **Error table** (scenes of `bench_shadows_scenes`: sphere over plane with a spot, a room with
//! a spot, the room with a point light, a 140 m courtyard with a sun; one light each): per row,
//! GPU visibility = luminance shadowed / luminance with the light's shadows off (Forward, at
//! `ERROR_SIZE`), against the reference's V_L (16 shadow rays per pixel) with silhouette edges
//! and unlit pixels excluded: mean |ΔV|, fraction |ΔV| > 0.5, acne fraction (of the pixels the
//! reference has fully lit, V ≥ 0.99, those the GPU has below 0.5), peter-panning fraction (of
//! the reference's umbra, V ≤ 0.01, those the GPU has above 0.5: detached shadows and light
//! leaks), then at 960×540 with caching off the median GPU ms of the shadow passes (`shadows` and
//! `moments`) and the shading overhead (the `forward` pass minus the same pass with shadows
//! off, measured in the same run). Prints one row per scene × technique × setting, writes
//! `bench_shadows.csv` and `bench_shadows.png` (mean |ΔV| over the scenes vs GPU ms, Pareto
//! front marked). `--quick`: one setting per technique on the sphere scene. The exact
//! hard-shadow families are rows too: `volume` (stencil shadow volumes), `planar` and
//! `planar-cheap` (the scenes' floors are `PlanarShadowReceiver`s; everything else reads a
//! planar light unshadowed, so their error counts the missed self- and wall shadows);
//! their shadow passes are the writers' (`SHADOW_PASSES`), and `volume` rows add the
//! stencil fill at 960×540 and 1920×1080 (a `stencil_fill` line, two CSV columns).
//!
//! **Shadowed scene**: (S, P) = (0,0), (4,0), (16,0), (4,4), PCF 3×3, caching off then on, each
//! with shadows off in the same run: 5 warm-up + 30 frames, medians, one line each.

use std::io::Write;
use std::path::Path;

use antumbra::metrics;
use antumbra::prelude::*;
use antumbra::reference::{self, ReferenceOptions};
use antumbra::render::{RenderMode, Renderer};
use antumbra::scene::SceneDesc;
use antumbra::shadow::{FrameShadows, MomentFormat, PlanarMode, ShadowConfig, ShadowSettings};
use bevy_ecs::prelude::*;
use glam::UVec2;

use crate::args::BenchShadowsArgs;
use crate::bench::median;
use crate::bench_shadows_scenes as scenes;
use crate::setup::Game;

const ERROR_SIZE: UVec2 = UVec2::new(192, 192);
/// The passes a technique's shadows cost: the maps' (`shadows`, `moments`), the stencil
/// volumes' and the planar writer's (`render::shadow::volume`, `render::shadow::planar`).
pub(crate) const SHADOW_PASSES: [&str; 12] = [
    "shadows",
    "moments",
    "raytrace surfaces",
    "raytrace shadows",
    "raytrace resolve",
    "raytrace denoise",
    "shadow volume depth",
    "shadow volume extrude",
    "shadow volume stencil",
    "planar depth",
    "planar shadow",
    "planar shadow cheap",
];
/// The second resolution of the stencil-fill read-back (issue 17 asks for both).
pub(crate) const FILL_SIZE_HD: UVec2 = UVec2::new(1920, 1080);
pub(crate) const TIME_SIZE: UVec2 = UVec2::new(960, 540);

/// One technique × setting.
#[derive(Clone)]
pub struct Setting {
    pub label: String,
    pub settings: ShadowSettings,
}

fn with(technique: ShadowTechnique, resolution: u32, label: String) -> Setting {
    Setting {
        label,
        settings: ShadowSettings {
            technique,
            resolution,
            ..Default::default()
        },
    }
}

/// The settings swept (`quick`: the default-like one per technique).
pub fn settings(quick: bool) -> Vec<Setting> {
    let raytraced = |rays, denoise| ShadowTechnique::Raytraced { rays, denoise };
    let pcss = |max: u32| ShadowTechnique::Pcss {
        light_size: 0.0,
        blocker_samples: 16,
        filter_samples: 16,
        max_penumbra_texels: max,
    };
    let vsm = |blur, bleed| ShadowTechnique::Vsm {
        blur_radius: blur,
        bleed_reduction: bleed,
    };
    let evsm = |c: f32, format| ShadowTechnique::Evsm {
        exponents: [c, c.min(10.0)],
        format,
    };
    let mut out = vec![
        with(ShadowTechnique::Hard, 1024, "res=1024".into()),
        with(
            ShadowTechnique::Pcf { kernel: 3 },
            1024,
            "k=3 res=1024".into(),
        ),
        with(vsm(2, 0.2), 1024, "blur=2 bleed=0.2 res=1024".into()),
        with(
            ShadowTechnique::Esm { exponent: 80.0 },
            1024,
            "c=80 res=1024".into(),
        ),
        with(
            evsm(42.0, MomentFormat::F32),
            1024,
            "c=42/10 f32 res=1024".into(),
        ),
        with(
            ShadowTechnique::Msm { moment_bias: 3e-5 },
            1024,
            "bias=3e-5 res=1024".into(),
        ),
        with(pcss(8), 1024, "max=8 res=1024".into()),
        // The exact hard-shadow families (issue 17): no map, so no resolution.
        with(ShadowTechnique::Volume, 1024, "stencil".into()),
        with(
            ShadowTechnique::Planar {
                mode: PlanarMode::Correct,
            },
            1024,
            "correct floor".into(),
        ),
        with(
            ShadowTechnique::Planar {
                mode: PlanarMode::Cheap { opacity: 0.75 },
            },
            1024,
            "cheap opacity=0.75 floor".into(),
        ),
        with(raytraced(8, true), 1024, "rays=8 denoise=on".into()),
    ];
    if quick {
        return out;
    }
    // The ray tracer: 1 (hard), 2, 4, 8, 16 rays, with and without the spatial denoiser.
    for rays in [1, 2, 4, 8, 16] {
        for denoise in [false, true] {
            if (rays, denoise) == (8, true) || (rays == 1 && denoise) {
                continue; // in the quick list / the denoiser skips one-ray lights
            }
            let word = if denoise { "on" } else { "off" };
            out.push(with(
                raytraced(rays, denoise),
                1024,
                format!("rays={rays} denoise={word}"),
            ));
        }
    }
    for res in [512, 2048, 4096] {
        out.push(with(ShadowTechnique::Hard, res, format!("res={res}")));
        out.push(with(
            ShadowTechnique::Pcf { kernel: 3 },
            res,
            format!("k=3 res={res}"),
        ));
        out.push(with(
            vsm(2, 0.2),
            res,
            format!("blur=2 bleed=0.2 res={res}"),
        ));
    }
    for k in [5, 7] {
        out.push(with(
            ShadowTechnique::Pcf { kernel: k },
            1024,
            format!("k={k} res=1024"),
        ));
    }
    for (blur, bleed) in [(0, 0.2), (4, 0.2), (2, 0.0), (2, 0.5)] {
        out.push(with(
            vsm(blur, bleed),
            1024,
            format!("blur={blur} bleed={bleed} res=1024"),
        ));
    }
    out.push(with(
        ShadowTechnique::Esm { exponent: 40.0 },
        1024,
        "c=40 res=1024".into(),
    ));
    out.push(with(
        evsm(5.54, MomentFormat::F16),
        1024,
        "c=5.54 f16 res=1024".into(),
    ));
    out.push(with(
        ShadowTechnique::Msm { moment_bias: 3e-4 },
        1024,
        "bias=3e-4 res=1024".into(),
    ));
    out.push(with(pcss(16), 1024, "max=16 res=1024".into()));
    // Bias sweep on PCF 3×3 (constant, slope-scaled, normal offset in texels).
    for (c, s, n) in [
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 1.0),
        (2.0, 1.5, 0.0),
        (4.0, 3.0, 2.0),
    ] {
        let mut x = with(
            ShadowTechnique::Pcf { kernel: 3 },
            1024,
            format!("k=3 res=1024 bias={c}/{s}/{n}"),
        );
        x.settings.bias.constant = c;
        x.settings.bias.slope_scaled = s;
        x.settings.bias.normal_offset_texels = n;
        out.push(x);
    }
    out
}

pub struct Row {
    pub scene: &'static str,
    pub technique: &'static str,
    pub setting: String,
    pub tile: u32,
    pub mean_abs: f32,
    pub frac_over_half: f32,
    pub acne: f32,
    pub peter_panning: f32,
    pub shadow_ms: f64,
    pub shading_ms: f64,
    /// `Volume` rows: the stencil fill (volume pixels per screen pixel) at `TIME_SIZE` and
    /// at `FILL_SIZE_HD` (`Renderer::shadow_volume_fill`); `None` for the others.
    pub fill: Option<(f64, f64)>,
}

type SceneFn = fn(ShadowSettings) -> SceneDesc;

fn scene_list(quick: bool) -> Vec<(&'static str, SceneFn)> {
    let all: Vec<(&'static str, SceneFn)> = vec![
        ("sphere", scenes::sphere_over_plane),
        ("room_spot", |s| scenes::room(false, s)),
        ("room_point", |s| scenes::room(true, s)),
        ("courtyard", scenes::courtyard),
    ];
    if quick { all[..1].to_vec() } else { all }
}

pub(crate) fn spawn(desc: &SceneDesc, size: UVec2) -> Result<Game, String> {
    let mut game = Game::empty(size);
    antumbra::scene::spawn_scene(&mut game.world, desc, Path::new("."))
        .map_err(|e| e.to_string())?;
    Ok(game)
}

pub(crate) fn set_all(world: &mut World, f: impl Fn(&mut ShadowSettings)) {
    let mut q = world.query::<&mut ShadowSettings>();
    for mut s in q.iter_mut(world) {
        f(&mut s);
    }
}

fn luminance_image(r: &mut Renderer, game: &mut Game) -> Result<Vec<f32>, String> {
    game.advance(0.0);
    r.render_world_to_image(&mut game.world, ERROR_SIZE.x, ERROR_SIZE.y)
        .map_err(|e| e.to_string())?;
    let hdr = r.read_hdr().map_err(|e| e.to_string())?;
    Ok(hdr.rgb.iter().map(|c| metrics::luminance(*c)).collect())
}

/// Median GPU ms per named pass group over `frames` frames (after 2 warm-up frames).
fn time_passes(r: &mut Renderer, game: &mut Game, frames: usize) -> (f64, f64) {
    game.set_viewport(TIME_SIZE);
    let view = crate::bench::offscreen_view(r, TIME_SIZE, "bench shadows target");
    let (mut shadow, mut forward) = (Vec::new(), Vec::new());
    for i in 0..frames + 2 {
        game.advance(1.0 / 60.0);
        if r.render_world(&mut game.world, &view, TIME_SIZE.x, TIME_SIZE.y)
            .is_err()
        {
            break;
        }
        let passes = r.wait_idle();
        if i >= 2 {
            let sum = |names: &[&str]| -> f64 {
                passes
                    .iter()
                    .filter(|(n, _)| names.contains(&n.as_str()))
                    .map(|p| p.1)
                    .sum()
            };
            shadow.push(sum(&SHADOW_PASSES));
            forward.push(sum(&["forward"]));
        }
    }
    game.set_viewport(ERROR_SIZE);
    (median(shadow), median(forward))
}

/// The reference's V_L and the pixels to leave out (edges, unlit), per scene.
struct Truth {
    v: Vec<f32>,
    mask: Vec<bool>,
    unshadowed: Vec<f32>,
}

fn truth(game: &mut Game) -> Result<Truth, String> {
    game.advance(0.0);
    let image = reference::render_world(
        &mut game.world,
        &ReferenceOptions {
            width: ERROR_SIZE.x,
            height: ERROR_SIZE.y,
            samples_per_light: 16,
            shadows: true,
        },
    )
    .map_err(|e| e.to_string())?;
    let mut mask = metrics::edge_mask(ERROR_SIZE.x, ERROR_SIZE.y, &image.hit_id);
    let dark = 1e-3 / image.exposure;
    for (i, m) in mask.iter_mut().enumerate() {
        *m |= metrics::luminance(image.unshadowed[i]) < dark;
    }
    Ok(Truth {
        v: image
            .visibility
            .first()
            .cloned()
            .ok_or("reference has no light")?,
        mask,
        unshadowed: image
            .unshadowed
            .iter()
            .map(|c| metrics::luminance(*c))
            .collect(),
    })
}

fn measure(
    r: &mut Renderer,
    game: &mut Game,
    t: &Truth,
    setting: &Setting,
    forward_off_ms: f64,
    frames: usize,
) -> Result<Row, String> {
    let s = setting.settings;
    set_all(&mut game.world, |x| {
        let keep = x.cascades.max_distance_m;
        *x = s;
        x.cascades.max_distance_m = keep;
    });
    game.world.resource_mut::<ShadowConfig>().static_caching = true;
    let lit = luminance_image(r, game)?;
    let tile = game
        .world
        .resource::<FrameShadows>()
        .lights
        .first()
        .and_then(|l| l.views.first())
        .map_or(0, |v| v.rect.size);
    set_all(&mut game.world, |x| x.enabled = false);
    let unlit = luminance_image(r, game)?;
    set_all(&mut game.world, |x| x.enabled = true);
    let dark = 1e-6;
    let mut mask = t.mask.clone();
    let gpu: Vec<f32> = (0..lit.len())
        .map(|i| {
            if unlit[i] < dark || t.unshadowed[i] <= 0.0 {
                mask[i] = true;
            }
            if unlit[i] > 0.0 {
                (lit[i] / unlit[i]).min(1.0)
            } else {
                1.0
            }
        })
        .collect();
    let vis = metrics::visibility_error(&t.v, &gpu, Some(&mask));
    let frac = |want: fn(f32) -> bool, bad: fn(f32) -> bool| {
        let idx: Vec<usize> = (0..gpu.len())
            .filter(|&i| !mask[i] && want(t.v[i]))
            .collect();
        idx.iter().filter(|&&i| bad(gpu[i])).count() as f32 / idx.len().max(1) as f32
    };
    game.world.resource_mut::<ShadowConfig>().static_caching = false;
    let (shadow_ms, forward_ms) = time_passes(r, game, frames);
    game.world.resource_mut::<ShadowConfig>().static_caching = true;
    let fill = (s.technique == ShadowTechnique::Volume)
        .then(|| stencil_fills(r, game, ERROR_SIZE))
        .transpose()?;
    Ok(Row {
        scene: "",
        technique: s.technique.name(),
        setting: setting.label.clone(),
        tile,
        mean_abs: vis.mean_abs,
        frac_over_half: vis.frac_over_half,
        acne: frac(|v| v >= 0.99, |g| g < 0.5),
        peter_panning: frac(|v| v <= 0.01, |g| g > 0.5),
        shadow_ms,
        shading_ms: forward_ms - forward_off_ms,
        fill,
    })
}

/// The stencil fill of one frame at `TIME_SIZE` and one at `FILL_SIZE_HD` (volume pixels the
/// stencil passes rasterize per screen pixel, read back from the volumes).
/// The viewport is `restore` afterwards.
pub(crate) fn stencil_fills(
    r: &mut Renderer,
    game: &mut Game,
    restore: UVec2,
) -> Result<(f64, f64), String> {
    let mut at = |size: UVec2| -> Result<f64, String> {
        game.set_viewport(size);
        let view = crate::bench::offscreen_view(r, size, "bench shadows fill target");
        game.advance(0.0);
        r.render_world(&mut game.world, &view, size.x, size.y)
            .map_err(|e| e.to_string())?;
        r.wait_idle();
        r.shadow_volume_fill()
            .ok_or_else(|| "no shadow-volume frame to read the fill of".to_string())
    };
    let fills = (at(TIME_SIZE)?, at(FILL_SIZE_HD)?);
    game.set_viewport(restore);
    Ok(fills)
}

pub fn run(args: &BenchShadowsArgs) -> Result<(), String> {
    if matches!(args.scene.as_deref(), Some("shadowed" | "sphere")) {
        return crate::bench_shadowed::run(args);
    }
    if args.scene.as_deref() == Some("planar") {
        return crate::bench_planar::run(args);
    }
    let quick = args.quick;
    let frames = if quick { 3 } else { 5 };
    let mut r = Renderer::headless().map_err(|e| e.to_string())?;
    r.set_mode(RenderMode::Forward);
    println!(
        "bench shadows: adapter {} error {}x{} (reference 16 rays/px) timing {}x{} caching off, median of {frames} frames",
        r.adapter_name(),
        ERROR_SIZE.x,
        ERROR_SIZE.y,
        TIME_SIZE.x,
        TIME_SIZE.y
    );
    println!(
        "{:<11} {:<6} {:<30} {:>5} {:>8} {:>8} {:>7} {:>7} {:>9} {:>9}",
        "scene",
        "tech",
        "setting",
        "tile",
        "mean|dV|",
        "dV>0.5",
        "acne",
        "peterp",
        "shadow_ms",
        "shade_ms"
    );
    let mut rows = Vec::new();
    for (name, make) in scene_list(quick) {
        let mut game = spawn(&make(ShadowSettings::default()), ERROR_SIZE)?;
        let t = truth(&mut game)?;
        set_all(&mut game.world, |x| x.enabled = false);
        let (_, forward_off_ms) = time_passes(&mut r, &mut game, frames);
        set_all(&mut game.world, |x| x.enabled = true);
        for setting in settings(quick) {
            let mut row = measure(&mut r, &mut game, &t, &setting, forward_off_ms, frames)?;
            row.scene = name;
            println!(
                "{:<11} {:<6} {:<30} {:>5} {:>8.4} {:>8.4} {:>7.4} {:>7.4} {:>9.2} {:>9.2}",
                row.scene,
                row.technique,
                row.setting,
                row.tile,
                row.mean_abs,
                row.frac_over_half,
                row.acne,
                row.peter_panning,
                row.shadow_ms,
                row.shading_ms
            );
            if let Some((sd, hd)) = row.fill {
                println!(
                    "  stencil_fill {} {}x{}={sd:.3} {}x{}={hd:.3} (volume pixels per screen pixel)",
                    row.scene, TIME_SIZE.x, TIME_SIZE.y, FILL_SIZE_HD.x, FILL_SIZE_HD.y
                );
            }
            if row.technique == "raytraced" {
                // The last frame drawn was a timing frame: the stats are at TIME_SIZE.
                let st = r.raytrace_stats();
                println!(
                    "  raytrace scene={name} {} triangles={} ray_budget={} rays_per_s={:.3e} (ray budget / GPU ms of the ray-traced passes)",
                    row.setting.replace(' ', ","),
                    st.triangles,
                    st.ray_budget,
                    st.ray_budget as f64 / (row.shadow_ms * 1e-3)
                );
            }
            rows.push(row);
        }
    }
    let csv_path = &args.csv;
    let mut csv = std::fs::File::create(csv_path).map_err(|e| e.to_string())?;
    writeln!(
        csv,
        "scene,technique,setting,tile,mean_abs_dv,frac_dv_over_half,acne_frac,peter_panning_frac,shadow_gpu_ms,shading_overhead_ms,stencil_fill_960x540,stencil_fill_1920x1080"
    )
    .map_err(|e| e.to_string())?;
    for r in &rows {
        writeln!(
            csv,
            "{},{},{},{},{:.5},{:.5},{:.5},{:.5},{:.3},{:.3},{},{}",
            r.scene,
            r.technique,
            r.setting,
            r.tile,
            r.mean_abs,
            r.frac_over_half,
            r.acne,
            r.peter_panning,
            r.shadow_ms,
            r.shading_ms,
            r.fill.map_or(String::new(), |f| format!("{:.3}", f.0)),
            r.fill.map_or(String::new(), |f| format!("{:.3}", f.1)),
        )
        .map_err(|e| e.to_string())?;
    }
    println!("wrote {}", csv_path.display());
    let points = crate::bench_shadows_chart::pareto_points(&rows);
    println!("pareto front (mean over scenes): technique setting gpu_ms mean|dV|");
    for p in points.iter().filter(|p| p.pareto) {
        println!(
            "  pareto {} {} {:.2} {:.4}",
            p.technique, p.setting, p.ms, p.err
        );
    }
    crate::bench_shadows_chart::time_vs_error("bench_shadows.png", &points)
        .map_err(|e| e.to_string())?;
    println!("wrote bench_shadows.png");
    Ok(())
}
