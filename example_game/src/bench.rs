//! `bench`: frame times of the showcase and of the many-lights scene, printed as a table and
//! written as CSV. Each case renders 5 warm-up frames, then the median of 30 timed frames; a
//! frame is timed from submit to the GPU having finished (GPU timestamps summed over passes
//! where the adapter has them, and wall clock with a wait on the queue, both reported).

use std::io::Write;

use antumbra::render::Renderer;
use glam::UVec2;

use crate::args::BenchArgs;
use crate::setup::Game;

const WARMUP: usize = 5;
const FRAMES: usize = 30;

pub struct Row {
    pub case: String,
    pub lights: usize,
    pub gpu_ms: Option<f64>,
    pub wall_ms: f64,
}

/// GPU ms per pass name over a run of frames (passes of one name in a frame summed).
#[derive(Default)]
pub struct PassTimes(std::collections::BTreeMap<String, Vec<f64>>);

impl PassTimes {
    /// Adds one frame's timed passes (`Renderer::wait_idle`).
    pub fn add_frame(&mut self, timed: &[(String, f64)]) {
        let mut frame: std::collections::BTreeMap<&str, f64> = Default::default();
        for (name, ms) in timed {
            *frame.entry(name).or_default() += ms;
        }
        for (name, ms) in frame {
            self.0.entry(name.to_string()).or_default().push(ms);
        }
    }

    /// The median of each pass, by name.
    pub fn medians(self) -> impl Iterator<Item = (String, f64)> {
        self.0.into_iter().map(|(k, v)| (k, median(v)))
    }
}

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// A render target of the renderer's output format that benchmarks draw into (the view keeps
/// its texture alive).
pub fn offscreen_view(renderer: &Renderer, size: UVec2, label: &str) -> wgpu::TextureView {
    let target = renderer.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size.x,
            height: size.y,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: renderer.output_format(),
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    target.create_view(&Default::default())
}

/// Times `FRAMES` frames of `game` (after warm-up) into an offscreen target.
pub fn time_game(renderer: &mut Renderer, game: &mut Game, size: UVec2) -> (Option<f64>, f64) {
    let view = offscreen_view(renderer, size, "bench target");
    let (mut gpu, mut wall) = (Vec::new(), Vec::new());
    for i in 0..WARMUP + FRAMES {
        game.advance(1.0 / 60.0);
        let start = std::time::Instant::now();
        if let Err(e) = renderer.render_world(&mut game.world, &view, size.x, size.y) {
            eprintln!("render failed: {e}");
            break;
        }
        let passes = renderer.wait_idle();
        let elapsed = start.elapsed().as_secs_f64() * 1e3;
        if i >= WARMUP {
            wall.push(elapsed);
            if !passes.is_empty() {
                gpu.push(passes.iter().map(|(_, ms)| ms).sum());
            }
        }
    }
    ((!gpu.is_empty()).then(|| median(gpu)), median(wall))
}

pub fn run(args: &BenchArgs) -> Result<(), String> {
    let size = args.size;
    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    println!(
        "bench: adapter {} size {}x{} warmup {WARMUP} frames {FRAMES} (medians)",
        renderer.adapter_name(),
        size.x,
        size.y
    );
    let mut rows = Vec::new();
    let mut showcase = Game::load(&args.scene, size, true)?;
    let lights = showcase
        .world
        .query::<&antumbra::light::PointLight>()
        .iter(&showcase.world)
        .count();
    let (gpu_ms, wall_ms) = time_game(&mut renderer, &mut showcase, size);
    rows.push(Row {
        case: "showcase".into(),
        lights,
        gpu_ms,
        wall_ms,
    });
    for n in [16usize, 64, 256] {
        let mut game = Game::many_lights(n, size)?;
        let (gpu_ms, wall_ms) = time_game(&mut renderer, &mut game, size);
        rows.push(Row {
            case: format!("many_lights_{n}"),
            lights: n,
            gpu_ms,
            wall_ms,
        });
    }
    let fwd16 = rows
        .iter()
        .find(|r| r.case == "many_lights_16")
        .map(|r| r.wall_ms)
        .unwrap_or(f64::NAN);
    println!(
        "{:<18} {:>7} {:>10} {:>10} {:>12}",
        "case", "lights", "gpu_ms", "wall_ms", "vs_N16"
    );
    for r in &rows {
        let gpu = r
            .gpu_ms
            .map(|g| format!("{g:.3}"))
            .unwrap_or_else(|| "n/a".into());
        println!(
            "{:<18} {:>7} {:>10} {:>10.3} {:>12.2}",
            r.case,
            r.lights,
            gpu,
            r.wall_ms,
            r.wall_ms / fwd16
        );
        println!(
            "bench case={} mode=forward lights={} gpu_ms={} wall_ms={:.3}",
            r.case, r.lights, gpu, r.wall_ms
        );
    }
    let mut csv =
        std::fs::File::create(&args.csv).map_err(|e| format!("{}: {e}", args.csv.display()))?;
    writeln!(csv, "case,mode,lights,width,height,gpu_ms,wall_ms").map_err(|e| e.to_string())?;
    for r in &rows {
        let gpu = r.gpu_ms.map(|g| format!("{g:.4}")).unwrap_or_default();
        writeln!(
            csv,
            "{},forward,{},{},{},{gpu},{:.4}",
            r.case, r.lights, size.x, size.y, r.wall_ms
        )
        .map_err(|e| e.to_string())?;
    }
    println!("wrote {}", args.csv.display());
    bench_reference(args)
}

/// The CPU reference on the showcase: seconds per image and rays per second (all cores).
fn bench_reference(args: &BenchArgs) -> Result<(), String> {
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    println!(
        "{:<18} {:>9} {:>8} {:>10} {:>12} {:>10}",
        "reference", "size", "samples", "seconds", "Mrays", "Mrays/s"
    );
    for (w, h) in [(256u32, 256u32), (960, 540)] {
        let mut game = Game::load(&args.scene, UVec2::new(w, h), false)?;
        game.advance(0.0);
        let options = antumbra::reference::ReferenceOptions {
            width: w,
            height: h,
            samples_per_light: 16,
            shadows: true,
        };
        let image = antumbra::reference::render_world(&mut game.world, &options)
            .map_err(|e| e.to_string())?;
        let s = image.stats;
        println!(
            "{:<18} {:>9} {:>8} {:>10.3} {:>12.2} {:>10.2}",
            "showcase",
            format!("{w}x{h}"),
            16,
            s.total_seconds,
            s.rays() as f64 * 1e-6,
            s.rays_per_second() * 1e-6
        );
        println!(
            "bench reference scene=showcase size={w}x{h} samples=16 threads={threads} seconds={:.3} rays={} mrays_per_s={:.2}",
            s.total_seconds,
            s.rays(),
            s.rays_per_second() * 1e-6
        );
    }
    Ok(())
}
