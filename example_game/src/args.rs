//! Command-line arguments (hand-parsed: a handful of flags needs no parser crate).

use std::path::PathBuf;

use glam::UVec2;

pub const USAGE: &str = "\
usage: example_game [COMMAND] [FLAGS]

commands:
  (none)   open a window (or render headless when there is no display)
  bench lights   cost per shaded pixel of cookies, IES and the environment modes, with errors
  bench modes [--quick] [--mode M]
           every render mode on the many-lights scene, N = 16 … 4096 (--quick: 16, 256):
           table, bench_modes.csv, bench_modes.png
  bench shadows [--quick] [--scene shadowed]
           every shadow technique x setting vs the reference's V_L: table,
           bench_shadows.csv, bench_shadows.png; --scene shadowed: the shadow cost
           (--lights S,P: one configuration; --quick: 2 + 7 frames)
  bench    time the showcase and the many-lights scene (N = 16, 64, 256) at 960x540,
           and the reference ray tracer
  compare  GPU image vs the CPU ray-traced reference: writes gpu/reference .png/.exr,
           error.png, flip.png; prints flip_mean, flip_p95, hdr_rel_*, rmse, psnr_db
  scene-info FILE
           load a RON/.gltf/.glb scene without rendering; one line per light (SI units)
  ies-info FILE
           parse an IESNA LM-63 profile; one summary line (symmetry, max cd, lumens)
  sh-info FILE
           SH9 radiance coefficients of an equirectangular HDR map and SH9 irradiance error
  stress [SCENE] [--quick] [--mode M] [--soak N]
           hostile scenes in every render mode: one line per scene and mode with
           nonfinite_pixels / validation_errors / warnings / ms; --soak N: N frames of churn
  fuzz ron|gltf|ies|image [--count N] [--seed S]
           seeded structure-aware mutations of the assets/ corpus through each loader
  help     this text

flags:
  --scene PATH    RON scene to load (default assets/scenes/showcase.ron)
  --headless      render offscreen even when a display exists
  --out PATH      PNG to write in headless mode, or with --screenshot-after (default showcase.png)
  --frames N      frames to render headless (default 1; the light animates at 60 Hz)
  --size WxH      image size (default 1280x720; bench uses 960x540)
  --mode NAME     render mode: forward-multi-pass, forward, deferred, deferred-lighting,
                  tiled-forward, tiled-deferred, clustered, auto (default: the scene's, else forward)
  --inspector     window: open the inspector panel at start (F1 toggles it)
  --screenshot-after N
                  window: after N frames save a screenshot of the window (incl. the
                  inspector) to --out and exit
  --csv PATH      bench: CSV to write (default bench.csv)
  --samples S     compare: shadow rays per light per pixel for sized lights (default 16)
  --unshadowed    compare: the reference ignores shadows too
  --no-mask       compare: keep silhouette-edge pixels in the metrics
  --lights LIST   bench modes: light counts, e.g. 1,4,16 (default 16,64,256,1024,4096)

window keys: drag/wheel orbit, WASD fly, click/L/G lights, T torch, P/N day-night, 1-7/0 mode,
  M MSAA 1x/4x, F2 debug view, C cascade tint, F1 inspector, Esc quit (README \"Example game\")";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    Run,
    Bench,
    Compare,
    SceneInfo,
    IesInfo,
    ShInfo,
    Stress,
    Fuzz,
    Help,
}

#[derive(Clone, Debug)]
pub struct Args {
    pub command: Command,
    pub scene: PathBuf,
    pub headless: bool,
    pub out: PathBuf,
    pub frames: u32,
    pub size: Option<UVec2>,
    pub csv: PathBuf,
    pub samples: u32,
    pub unshadowed: bool,
    pub no_mask: bool,
    pub mode: Option<antumbra::render::RenderMode>,
    /// `bench modes` → `Some("modes")`.
    pub bench_target: Option<String>,
    /// `--quick`: fewer cases and frames.
    pub quick: bool,
    /// The FILE of `scene-info`, `ies-info`, `sh-info`.
    pub file: Option<PathBuf>,
    /// `--inspector`: the window opens with the inspector panel shown.
    pub inspector: bool,
    /// `--screenshot-after N`: the window saves frame N (with its overlay) to `out` and exits.
    pub screenshot_after: Option<u32>,
    /// `bench modes --lights 1,2,4`: light counts instead of the default list.
    pub lights: Option<Vec<usize>>,
    /// `stress --soak N`, `fuzz --count N`, `fuzz --seed S` (robustness tools; see stress.rs, fuzz.rs).
    pub soak: Option<u32>,
    pub count: Option<u64>,
    pub seed: u64,
}

impl Args {
    /// The mode to render with: `--mode`, else the scene's `render_mode`, else `Forward`.
    pub fn render_mode(
        &self,
        scene: Option<antumbra::render::RenderMode>,
    ) -> antumbra::render::RenderMode {
        self.mode.or(scene).unwrap_or_default()
    }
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

impl Args {
    pub fn parse(mut it: impl Iterator<Item = String>) -> Result<Self, String> {
        let mut a = Args {
            command: Command::Run,
            scene: PathBuf::from(crate::setup::DEFAULT_SCENE),
            headless: false,
            out: PathBuf::from("showcase.png"),
            frames: 1,
            size: None,
            csv: PathBuf::from("bench.csv"),
            samples: 16,
            unshadowed: false,
            no_mask: false,
            mode: None,
            bench_target: None,
            quick: false,
            file: None,
            inspector: false,
            screenshot_after: None,
            lights: None,
            soak: None,
            count: None,
            seed: 1,
        };
        let mut first = true;
        while let Some(arg) = it.next() {
            let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
            match arg.as_str() {
                "bench" if first => a.command = Command::Bench,
                "compare" if first => a.command = Command::Compare,
                "scene-info" if first => a.command = Command::SceneInfo,
                "ies-info" if first => a.command = Command::IesInfo,
                "sh-info" if first => a.command = Command::ShInfo,
                "stress" if first => a.command = Command::Stress,
                "fuzz" if first => a.command = Command::Fuzz,
                "--soak" | "--count" | "--seed" => {
                    let n: u64 = value(&arg)?
                        .parse()
                        .map_err(|_| format!("{arg} wants a number"))?;
                    match arg.as_str() {
                        "--soak" => a.soak = Some(n as u32),
                        "--count" => a.count = Some(n),
                        _ => a.seed = n,
                    }
                }
                "--samples" => {
                    a.samples = value("--samples")?
                        .parse()
                        .map_err(|_| "--samples wants a number".to_string())?
                }
                "--unshadowed" => a.unshadowed = true,
                "--no-mask" => a.no_mask = true,
                "--mode" => a.mode = Some(value("--mode")?.parse()?),
                "--quick" => a.quick = true,
                "--lights" => {
                    let list = value("--lights")?;
                    let ns: Result<Vec<usize>, _> =
                        list.split(',').map(|n| n.trim().parse::<usize>()).collect();
                    a.lights =
                        Some(ns.map_err(|_| {
                            format!("--lights wants numbers like 1,4,16, got {list}")
                        })?);
                }
                "modes" if a.command == Command::Bench && a.bench_target.is_none() => {
                    a.bench_target = Some("modes".into())
                }
                "shadows" if a.command == Command::Bench && a.bench_target.is_none() => {
                    a.bench_target = Some("shadows".into())
                }
                "lights" if a.command == Command::Bench && a.bench_target.is_none() => {
                    a.bench_target = Some("lights".into())
                }
                "help" | "--help" | "-h" => a.command = Command::Help,
                "--scene" => a.scene = PathBuf::from(value("--scene")?),
                "--headless" => a.headless = true,
                "--out" => a.out = PathBuf::from(value("--out")?),
                "--frames" => {
                    a.frames = value("--frames")?
                        .parse()
                        .map_err(|_| "--frames wants a number".to_string())?
                }
                "--size" => a.size = Some(parse_size(&value("--size")?)?),
                "--csv" => a.csv = PathBuf::from(value("--csv")?),
                "--inspector" => a.inspector = true,
                "--screenshot-after" => {
                    let n: u32 = value("--screenshot-after")?
                        .parse()
                        .map_err(|_| "--screenshot-after wants a frame count".to_string())?;
                    a.screenshot_after = Some(n.max(1));
                }
                other
                    if matches!(
                        a.command,
                        Command::SceneInfo
                            | Command::IesInfo
                            | Command::ShInfo
                            | Command::Fuzz
                            | Command::Stress
                    ) && a.file.is_none()
                        && !other.starts_with("--") =>
                {
                    a.file = Some(PathBuf::from(other))
                }
                other => return Err(format!("unknown argument {other}")),
            }
            first = false;
        }
        Ok(a)
    }
}
