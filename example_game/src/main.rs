//! Antumbra's example game: a window with a fly/orbit camera over the showcase scene when a
//! display exists, otherwise a headless render to PNG; plus the `bench` tool.
//!
//! Usage: `example_game [COMMAND] [FLAGS]`; `example_game --help` lists the commands and
//! `example_game COMMAND --help` each one's flags ([`args`]).

mod args;
mod bench;
mod bench_cpu;
mod bench_hitch;
mod bench_lights;
mod bench_modes;
mod bench_planar;
mod bench_shadowed;
mod bench_shadows;
mod bench_shadows_chart;
mod bench_shadows_scenes;
mod bench_variants;
mod bench_versus;
mod chart;
mod compare;
mod fuzz;
mod headless;
mod ies_info;
mod memory;
mod scene_info;
mod setup;
mod sh_info;
mod stress;
mod variants;
mod window;

use args::{BenchTarget, Command};

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    // Help and usage errors print and exit here (status 0 and 2).
    let cli = <args::Cli as clap::Parser>::parse();
    let result = match &cli.command {
        None => {
            if cli.run.headless || !window::display_available() {
                headless::run(&cli.run)
            } else {
                window::run(&cli.run)
            }
        }
        Some(Command::Bench(bench)) => match &bench.target {
            None => bench::run(&bench.args),
            Some(BenchTarget::Lights(a)) => bench_lights::run(a),
            Some(BenchTarget::Modes(a)) => bench_modes::run(a),
            Some(BenchTarget::Shadows(a)) => bench_shadows::run(a),
            Some(BenchTarget::Hitch(a)) => bench_hitch::run(a),
            Some(BenchTarget::Variants(a)) => bench_variants::run(a),
            Some(BenchTarget::Versus(a)) => bench_versus::run(a),
            Some(BenchTarget::Cpu(a)) => bench_cpu::run(a),
        },
        Some(Command::Compare(a)) => compare::run(a),
        Some(Command::SceneInfo(a)) => scene_info::run(&a.file),
        Some(Command::IesInfo(a)) => ies_info::run(&a.file),
        Some(Command::ShInfo(a)) => sh_info::run(&a.file),
        Some(Command::Stress(a)) => stress::run(a),
        Some(Command::Fuzz(a)) => fuzz::run(a),
        Some(Command::Memory(a)) => memory::run(a),
        Some(Command::Variants) => variants::run(),
        Some(Command::FitLtc(a)) => fit_ltc(&a.file),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// `fit-ltc FILE`: fits the LTC table (`antumbra::shading::ltc_fit`) and writes it to FILE.
fn fit_ltc(path: &std::path::Path) -> Result<(), String> {
    let start = std::time::Instant::now();
    let table = antumbra::shading::ltc_fit::fit_table();
    let bytes = antumbra::shading::ltc_fit::table_bytes(&table);
    std::fs::write(path, &bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    println!(
        "ltc entries={} bytes={} seconds={:.1} file={}",
        table.len(),
        bytes.len(),
        start.elapsed().as_secs_f32(),
        path.display()
    );
    Ok(())
}
