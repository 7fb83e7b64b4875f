//! Command-line arguments (clap derive): the window/headless flags at the top level, and one
//! subcommand per tool, each with its own flags and `--help`.
//!
//! Consumes the process's arguments; produces a [`Cli`]: either no subcommand (open a window,
//! or render headless when there is no display) with [`RunArgs`], or one [`Command`] whose
//! struct holds exactly the flags that tool reads, defaults filled in. Each tool module takes
//! its own struct. Flag names, defaults and value formats (`--size WxH`, `--lights 1,4,16`,
//! `--mode NAME`) are the scripts' interface: keep them. A repeated flag takes its last value
//! (`args_override_self` on every command: clap does not propagate it).

use std::path::PathBuf;

use antumbra::render::RenderMode;
use clap::{Args, Parser, Subcommand};
use glam::UVec2;

use crate::setup::DEFAULT_SCENE;

/// Antumbra's example game: a window with a fly/orbit camera over the showcase scene when a
/// display exists, otherwise a headless render to PNG; plus benchmarks and asset tools.
#[derive(Parser, Debug)]
#[command(
    name = "example_game",
    args_conflicts_with_subcommands = true,
    args_override_self = true,
    after_help = crate::window::KEYS
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    // The flags of the window / headless run (no subcommand).
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Time the showcase and the many-lights scene (N = 16, 64, 256) at 960x540, and the
    /// reference ray tracer; `bench lights|modes|shadows` run the other benchmarks.
    Bench(Bench),
    /// GPU image vs the CPU ray-traced reference: writes gpu/reference .png/.exr, error.png,
    /// flip.png; prints flip_mean, flip_p95, hdr_rel_*, rmse, psnr_db.
    Compare(CompareArgs),
    /// Load a RON/.gltf/.glb scene without rendering; one line per light (SI units).
    SceneInfo(FileArgs),
    /// Parse an IESNA LM-63 profile; one summary line (symmetry, max cd, lumens).
    IesInfo(FileArgs),
    /// SH9 radiance coefficients of an equirectangular map (.exr or Radiance .hdr) and SH9 irradiance error.
    ShInfo(FileArgs),
    /// Hostile scenes in every render mode: one line per scene and mode with
    /// nonfinite_pixels / validation_errors / warnings / ms.
    Stress(StressArgs),
    /// Seeded structure-aware mutations of the assets/ corpus through each loader.
    Fuzz(FuzzArgs),
    /// GPU bytes per pixel of each render mode's targets with the driver workarounds on and
    /// off, and what the adapter's blend probe chose.
    Memory(MemoryArgs),
    /// Validate every shader variant the renderer can request with naga (lavapipe's and a
    /// downlevel adapter's capabilities); prints `variants reachable=N validated=N`.
    Variants,
    /// Fit the area lights' LTC table to the plugin's GGX BRDF (docs/area-lights.md) and write
    /// it to FILE (the committed one is plugin/src/shading/ltc_table.bin).
    FitLtc(FileArgs),
}

// The window / headless run.
#[derive(Args, Clone, Debug)]
pub struct RunArgs {
    /// RON scene to load (default assets/scenes/showcase.ron).
    #[arg(long, value_name = "PATH", default_value = DEFAULT_SCENE, hide_default_value = true)]
    pub scene: PathBuf,
    /// Render offscreen even when a display exists.
    #[arg(long)]
    pub headless: bool,
    /// PNG to write in headless mode, or with --screenshot-after.
    #[arg(long, value_name = "PATH", default_value = "showcase.png")]
    pub out: PathBuf,
    /// Frames to render headless (the light animates at 60 Hz).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub frames: u32,
    /// Image (or window) size.
    #[arg(long, value_name = "WxH", default_value = "1280x720", value_parser = parse_size)]
    pub size: UVec2,
    /// Render mode (default: the scene's, else forward).
    #[arg(long, value_name = "NAME", long_help = MODE_HELP)]
    pub mode: Option<RenderMode>,
    /// Window: open the inspector panel at start (F1 toggles it).
    #[arg(long)]
    pub inspector: bool,
    /// Window: after N frames save a screenshot of the window (incl. the inspector) to --out
    /// and exit (0 counts as 1).
    #[arg(long, value_name = "N", value_parser = parse_frame_count)]
    pub screenshot_after: Option<u32>,
}

const MODE_HELP: &str = "Render mode: forward-multi-pass, forward, deferred, deferred-lighting, \
tiled-forward, tiled-deferred, clustered, auto (default: the scene's, else forward)";

impl RunArgs {
    /// The mode to render with: `--mode`, else the scene's `render_mode`, else `Forward`.
    pub fn render_mode(&self, scene: Option<RenderMode>) -> RenderMode {
        self.mode.or(scene).unwrap_or_default()
    }
}

// `bench`, or one of its targets.
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true, args_override_self = true)]
pub struct Bench {
    #[command(subcommand)]
    pub target: Option<BenchTarget>,
    #[command(flatten)]
    pub args: BenchArgs,
}

// The frame-time table of plain `bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Showcase scene to time (default assets/scenes/showcase.ron).
    #[arg(long, value_name = "PATH", default_value = DEFAULT_SCENE, hide_default_value = true)]
    pub scene: PathBuf,
    /// Image size.
    #[arg(long, value_name = "WxH", default_value = "960x540", value_parser = parse_size)]
    pub size: UVec2,
    /// CSV to write.
    #[arg(long, value_name = "PATH", default_value = "bench.csv")]
    pub csv: PathBuf,
}

#[derive(Subcommand, Debug)]
pub enum BenchTarget {
    /// Cost per shaded pixel of cookies, IES and the environment modes, with errors.
    Lights(BenchLightsArgs),
    /// Every render mode on the many-lights scene, N = 16 … 4096: table, bench_modes.csv,
    /// bench_modes.png.
    Modes(BenchModesArgs),
    /// Every shadow technique x setting vs the reference's V_L: table, bench_shadows.csv,
    /// bench_shadows.png; --scene shadowed: the shadow cost.
    Shadows(BenchShadowsArgs),
    /// What compiling a shader def out saves vs the code compiled in and never taken.
    Variants(BenchVariantsArgs),
    /// The frame on which a scene first uses a feature (cookie, IES, shadowed point,
    /// environment, MSAA) vs its steady frames: `hitch feature=… first_ms=… steady_ms=…`.
    Hitch(BenchHitchArgs),
    /// Our frame times beside a peer engine's on the bench scenes, alternated in one run:
    /// `versus case=… ours_ms=… peer_ms=… ratio=…`, bench_versus.csv.
    Versus(BenchVersusArgs),
    /// CPU ms per frame of the plugin's systems and the renderer's prepare on the many-lights
    /// scene, every light changed, one thread: `cpu step=… lights=N ms=…`, `cpu total …`.
    Cpu(BenchCpuArgs),
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct BenchCpuArgs {
    /// Light counts (default 1024,4096,10000).
    #[arg(long, value_name = "LIST", value_parser = parse_lights)]
    pub lights: Option<::std::vec::Vec<usize>>,
    /// Image size (the cluster grid's).
    #[arg(long, value_name = "WxH", default_value = "960x540", value_parser = parse_size)]
    pub size: UVec2,
    /// Timed frames per light count (medians).
    #[arg(long, default_value_t = 15)]
    pub frames: usize,
    /// Frames run before timing.
    #[arg(long, default_value_t = 3)]
    pub warmup: usize,
    /// Rayon threads for the steps that use it.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Also time the clustered assignment as it was before (same run, alternated) and check
    /// that both give the same lists.
    #[arg(long)]
    pub compare: bool,
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct BenchVersusArgs {
    /// The peer program (shared/peers/bevy_many_lights, built as its README says).
    #[arg(long, value_name = "PATH")]
    pub peer: PathBuf,
    /// Which cases: many, shadowed or all.
    #[arg(long, value_name = "WHICH", default_value = "all")]
    pub cases: String,
    /// Light counts of the many-lights cases (default 0,256,1024,4096).
    #[arg(long, value_name = "LIST", value_parser = parse_lights)]
    pub lights: Option<::std::vec::Vec<usize>>,
    /// Our render mode (default auto).
    #[arg(long, value_name = "NAME")]
    pub mode: Option<RenderMode>,
    /// Repetitions of each case, alternating which program runs first.
    #[arg(long, default_value_t = 3)]
    pub reps: u32,
    /// Timed frames per run.
    #[arg(long, default_value_t = 30)]
    pub frames: u32,
    /// Frames dropped before timing.
    #[arg(long, default_value_t = 5)]
    pub warmup: u32,
    /// CSV to write.
    #[arg(long, value_name = "PATH", default_value = "bench_versus.csv")]
    pub csv: PathBuf,
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct BenchHitchArgs {
    /// The render mode (default forward).
    #[arg(long, value_name = "NAME")]
    pub mode: Option<RenderMode>,
    /// Image size.
    #[arg(long, value_name = "WxH", default_value = "480x270", value_parser = parse_size)]
    pub size: UVec2,
    /// CSV to write.
    #[arg(long, value_name = "PATH", default_value = "bench_hitch.csv")]
    pub csv: PathBuf,
    /// Also print, per frame, where its time went (recording thread, GPU passes, pipelines
    /// compiled and waited for); `ANTUMBRA_TRACE_PIPELINES=1` prints each compile.
    #[arg(long)]
    pub trace: bool,
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct BenchLightsArgs {
    /// Image size.
    #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_size)]
    pub size: UVec2,
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct MemoryArgs {
    /// Image size.
    #[arg(long, value_name = "WxH", default_value = "256x144", value_parser = parse_size)]
    pub size: UVec2,
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct BenchVariantsArgs {
    /// Image size.
    #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_size)]
    pub size: UVec2,
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct BenchModesArgs {
    /// N = 16, 256 only.
    #[arg(long)]
    pub quick: bool,
    /// Time only this mode (and forward, which the others are compared with).
    #[arg(long, value_name = "NAME")]
    pub mode: Option<RenderMode>,
    /// Light counts, e.g. 1,4,16 (default 16,64,256,1024,4096).
    #[arg(long, value_name = "LIST", value_parser = parse_lights)]
    pub lights: Option<::std::vec::Vec<usize>>,
    /// Image size.
    #[arg(long, value_name = "WxH", default_value = "960x540", value_parser = parse_size)]
    pub size: UVec2,
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct BenchShadowsArgs {
    /// Fewer scenes and settings (with --scene shadowed: 2 + 7 frames).
    #[arg(long)]
    pub quick: bool,
    /// `shadowed`: the shadow cost on the shadowed-lights scene instead of the accuracy table;
    /// `sphere`: the same cost lines on the accuracy table's sphere-over-plane scene (one spot);
    /// `planar`: planar shadows against shadow maps on assets/scenes/planar.ron.
    #[arg(long, value_name = "SCENE", value_parser = ["shadowed", "sphere", "planar"])]
    pub scene: Option<String>,
    /// CSV of the accuracy table.
    #[arg(long, value_name = "PATH", default_value = "bench_shadows.csv")]
    pub csv: PathBuf,
    /// With --scene shadowed: one configuration of S shadowed spot and P shadowed point lights
    /// (default 0,0 4,0 16,0 4,4).
    #[arg(long, value_name = "S,P", value_parser = parse_lights)]
    pub lights: Option<::std::vec::Vec<usize>>,
    /// With --scene shadowed: the render mode (default forward).
    #[arg(long, value_name = "NAME")]
    pub mode: Option<RenderMode>,
    /// With --scene shadowed or sphere: every shadowed light's technique, `pcf` (3×3), `mask`
    /// (a screen-space mask, left half shadowed, written by an `ImageMaskWriter`), `volume`
    /// (stencil shadow volumes), `planar` (planar `Correct`, the floor the receiver) or
    /// `raytraced` (GPU shadow rays, one per pixel and light).
    #[arg(long, value_name = "NAME", default_value = "pcf", value_parser = ["pcf", "mask", "volume", "planar", "raytraced"])]
    pub technique: String,
    /// With --scene shadowed or sphere: how forward multi-pass and deferred shadow `volume`
    /// and `planar` lights: `native` (the stencil test of their own light draws) or `mask`
    /// (through the screen-space mask, as every other mode); `Renderer::set_native_stencil`.
    /// Printed as `stencil=` on the cost lines.
    #[arg(long, value_name = "HOW", default_value = "native", value_parser = ["native", "mask"])]
    pub stencil: String,
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct CompareArgs {
    /// RON scene to render (default assets/scenes/showcase.ron).
    #[arg(long, value_name = "PATH", default_value = DEFAULT_SCENE, hide_default_value = true)]
    pub scene: PathBuf,
    /// Image size.
    #[arg(long, value_name = "WxH", default_value = "256x256", value_parser = parse_size)]
    pub size: UVec2,
    /// Render mode (default: the scene's, else forward).
    #[arg(long, value_name = "NAME", long_help = MODE_HELP)]
    pub mode: Option<RenderMode>,
    /// Shadow rays per light per pixel for sized lights.
    #[arg(long, value_name = "S", default_value_t = 16)]
    pub samples: u32,
    /// The reference ignores shadows too.
    #[arg(long)]
    pub unshadowed: bool,
    /// Keep silhouette-edge pixels in the metrics.
    #[arg(long)]
    pub no_mask: bool,
    /// Override the technique of every shadowed light of the scene (hard, pcf, vsm, esm,
    /// evsm, msm, pcss, mask, planar, planar-cheap, volume, raytraced: `antumbra::shadow::TECHNIQUES_BY_NAME`).
    #[arg(long, value_name = "NAME", value_parser = parse_technique)]
    pub technique: Option<antumbra::shadow::ShadowTechnique>,
}

fn parse_technique(s: &str) -> Result<antumbra::shadow::ShadowTechnique, String> {
    antumbra::shadow::technique_by_name(s)
}

impl CompareArgs {
    /// The mode to render with: `--mode`, else the scene's `render_mode`, else `Forward`.
    pub fn render_mode(&self, scene: Option<RenderMode>) -> RenderMode {
        self.mode.or(scene).unwrap_or_default()
    }
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct FileArgs {
    /// The file to read.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct StressArgs {
    /// Only the scene of this name.
    #[arg(value_name = "SCENE")]
    pub scene: Option<String>,
    /// Smaller images.
    #[arg(long)]
    pub quick: bool,
    /// Only this render mode (default: every mode).
    #[arg(long, value_name = "NAME")]
    pub mode: Option<RenderMode>,
    /// N frames of churn on one renderer instead: memory, live buffers/textures, atlas tiles.
    #[arg(long, value_name = "N")]
    pub soak: Option<u32>,
}

#[derive(Args, Debug)]
#[command(args_override_self = true)]
pub struct FuzzArgs {
    /// The loader to fuzz.
    #[arg(value_name = "TARGET", value_parser = ["ron", "gltf", "ies", "image"])]
    pub target: String,
    /// Mutated inputs to try.
    #[arg(long, value_name = "N", default_value_t = 10_000)]
    pub count: u64,
    /// Seed of the mutations.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
}

fn parse_size(s: &str) -> Result<UVec2, String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or(format!("--size wants WxH, got {s}"))?;
    let w: u32 = w.parse().map_err(|_| format!("bad width in {s}"))?;
    let h: u32 = h.parse().map_err(|_| format!("bad height in {s}"))?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(format!("--size must be 1..=16384 in each axis, got {s}"));
    }
    Ok(UVec2::new(w, h))
}

fn parse_lights(list: &str) -> Result<Vec<usize>, String> {
    list.split(',')
        .map(|n| n.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--lights wants numbers like 1,4,16, got {list}"))
}

fn parse_frame_count(s: &str) -> Result<u32, String> {
    let n: u32 = s
        .parse()
        .map_err(|_| "--screenshot-after wants a frame count".to_string())?;
    Ok(n.max(1))
}

#[cfg(test)]
#[path = "args_tests.rs"]
mod tests;
