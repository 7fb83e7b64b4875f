//! Antumbra's example game: a window with a fly/orbit camera over the showcase scene when a
//! display exists, otherwise a headless render to PNG; plus the `bench` tool.
//!
//! Usage: `example_game [bench|compare] [--scene PATH] [--headless] [--out PNG] [--frames N] [--size WxH]`

mod args;
mod bench;
mod bench_lights;
mod bench_modes;
mod bench_shadowed;
mod bench_shadows;
mod bench_shadows_chart;
mod bench_shadows_scenes;
mod chart;
mod compare;
mod fuzz;
mod headless;
mod ies_info;
mod scene_info;
mod setup;
mod sh_info;
mod stress;
mod window;

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let args = match args::Args::parse(std::env::args().skip(1)) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}\n\n{}", args::USAGE);
            std::process::exit(2);
        }
    };
    let result = match args.command {
        args::Command::Run => {
            if args.headless || !window::display_available() {
                headless::run(&args)
            } else {
                window::run(&args)
            }
        }
        args::Command::Bench => match args.bench_target.as_deref() {
            Some("modes") => bench_modes::run(&args, args.quick),
            Some("shadows") => bench_shadows::run(&args),
            Some("lights") => bench_lights::run(&args),
            Some(other) => Err(format!(
                "unknown bench {other:?}; expected `bench` or `bench modes`"
            )),
            None => bench::run(&args),
        },
        args::Command::Compare => compare::run(&args),
        args::Command::IesInfo => match &args.file {
            Some(f) => ies_info::run(f),
            None => Err("ies-info needs a FILE (.ies)".into()),
        },
        args::Command::ShInfo => match &args.file {
            Some(f) => sh_info::run(f),
            None => Err("sh-info needs a FILE (equirectangular .exr or .hdr)".into()),
        },
        args::Command::SceneInfo => match &args.file {
            Some(f) => scene_info::run(f),
            None => Err("scene-info needs a FILE (RON, .gltf or .glb)".into()),
        },
        args::Command::Stress => stress::run(&args),
        args::Command::Fuzz => fuzz::run(&args),
        args::Command::Help => {
            println!("{}", args::USAGE);
            Ok(())
        }
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
