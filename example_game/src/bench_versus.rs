//! `bench versus --peer PATH`: our frame times beside another engine's, measured in the same run.
//!
//! Consumes the path of a peer program that renders the bench scenes of shared/bench/*.md and
//! prints one `… median_ms=X …` line per run (shared/peers/bevy_many_lights: `--lights N` for
//! the many-lights scene, `--scene shadowed --spots S --points P [--no-shadows]` for the
//! shadowed one). Produces, per case and repetition, a `versus run …` line; per case a summary
//! `versus case=… ours_ms=… peer_ms=… ratio=…` (medians of the repetitions' medians; `ratio` =
//! ours / peer, so 0.33 means a third of the peer's time) and, for the shadowed scene, a
//! `shadow_cost` case (shadows on − off, each side from its own runs); and bench_versus.csv.
//!
//! Both programs run alternated — A B, then B A on the next repetition — so drift on a noisy
//! machine falls on both. Ours runs in this process with a fresh renderer per run, in the mode
//! `--mode` (default `auto`), caching of static shadow views off, at 960×540; frames are
//! timed like the peer times its own: wall clock from the update to the GPU having finished
//! (`Renderer::wait_idle`), median of `--frames` after `--warmup` frames (and after every
//! pipeline the scene needs is compiled). The project's build and tests never need the peer.

use std::io::Write;
use std::path::Path;
use std::process::Command;

use antumbra::render::{RenderMode, Renderer};
use antumbra::shadow::ShadowConfig;
use antumbra::shadow::ShadowTechnique;
use glam::UVec2;

use crate::args::BenchVersusArgs;
use crate::bench::median;
use crate::setup::Game;

const SIZE: UVec2 = UVec2::new(960, 540);

/// One scene configuration both programs render.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Case {
    ManyLights {
        n: usize,
    },
    Shadowed {
        spots: usize,
        points: usize,
        shadows: bool,
    },
}

impl Case {
    fn name(self) -> String {
        match self {
            Case::ManyLights { n } => format!("many_lights_n{n}"),
            Case::Shadowed {
                spots,
                points,
                shadows,
            } => format!(
                "shadowed_s{spots}_p{points}_{}",
                if shadows { "on" } else { "off" }
            ),
        }
    }

    fn peer_args(self, frames: u32, warmup: u32) -> Vec<String> {
        let mut a: Vec<String> = match self {
            Case::ManyLights { n } => vec!["--lights".into(), n.to_string()],
            Case::Shadowed {
                spots,
                points,
                shadows,
            } => {
                let mut a = vec![
                    "--scene".into(),
                    "shadowed".into(),
                    "--spots".into(),
                    spots.to_string(),
                    "--points".into(),
                    points.to_string(),
                ];
                if !shadows {
                    a.push("--no-shadows".into());
                }
                a
            }
        };
        a.extend([
            "--frames".into(),
            frames.to_string(),
            "--warmup".into(),
            warmup.to_string(),
        ]);
        a
    }
}

/// The cases `--cases` names: `many` (N = 0, 256, 1024, 4096), `shadowed` ((S,P) = (0,0),
/// (4,0), (16,0), (4,4), shadows on and off), or both (`all`, the default).
fn cases(which: &str, lights: &Option<Vec<usize>>) -> Result<Vec<Case>, String> {
    let many = || {
        lights
            .clone()
            .unwrap_or_else(|| vec![0, 256, 1024, 4096])
            .into_iter()
            .map(|n| Case::ManyLights { n })
            .collect::<Vec<_>>()
    };
    let shadowed = || {
        [(0, 0), (4, 0), (16, 0), (4, 4)]
            .into_iter()
            .flat_map(|(spots, points)| {
                [true, false].map(|shadows| Case::Shadowed {
                    spots,
                    points,
                    shadows,
                })
            })
            .collect::<Vec<_>>()
    };
    match which {
        "many" => Ok(many()),
        "shadowed" => Ok(shadowed()),
        "all" => Ok(many().into_iter().chain(shadowed()).collect()),
        other => Err(format!(
            "--cases must be many, shadowed or all, got {other:?}"
        )),
    }
}

/// The `median_ms=` value of the peer's output line.
fn parse_peer_median(stdout: &str) -> Option<f64> {
    stdout
        .split_whitespace()
        .find_map(|w| w.strip_prefix("median_ms="))
        .and_then(|v| v.parse().ok())
}

fn run_peer(peer: &Path, case: Case, frames: u32, warmup: u32) -> Result<f64, String> {
    let out = Command::new(peer)
        .args(case.peer_args(frames, warmup))
        .output()
        .map_err(|e| format!("{}: cannot run the peer: {e}", peer.display()))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    parse_peer_median(&stdout).ok_or_else(|| {
        format!(
            "{}: no median_ms= in its output for {} (status {}): {}",
            peer.display(),
            case.name(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
        )
    })
}

fn game_for(case: Case) -> Result<Game, String> {
    match case {
        Case::ManyLights { n } => Game::many_lights(n, SIZE),
        Case::Shadowed {
            spots,
            points,
            shadows,
        } => {
            let mut game = crate::bench_shadowed::shadowed_game(
                spots,
                points,
                ShadowTechnique::Pcf { kernel: 3 },
            )?;
            game.world.resource_mut::<ShadowConfig>().static_caching = false;
            crate::bench_shadows::set_all(&mut game.world, |s| s.enabled = shadows);
            Ok(game)
        }
    }
}

fn run_ours(case: Case, mode: RenderMode, frames: u32, warmup: u32) -> Result<f64, String> {
    let mut r = Renderer::headless().map_err(|e| e.to_string())?;
    r.set_mode(mode);
    let mut game = game_for(case)?;
    game.set_viewport(SIZE);
    let view = crate::bench::offscreen_view(&r, SIZE, "bench versus target");
    let mut wall = Vec::new();
    for i in 0..warmup + frames {
        let start = std::time::Instant::now();
        game.advance(1.0 / 60.0);
        r.render_world(&mut game.world, &view, SIZE.x, SIZE.y)
            .map_err(|e| e.to_string())?;
        r.wait_idle();
        if i >= warmup {
            wall.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    Ok(median(wall))
}

pub fn run(args: &BenchVersusArgs) -> Result<(), String> {
    let peer = args.peer.as_path();
    if !peer.is_file() {
        return Err(format!(
            "{}: no such program (build shared/peers/bevy_many_lights as its README says)",
            peer.display()
        ));
    }
    let mode = args.mode.unwrap_or(RenderMode::Auto);
    let cases = cases(&args.cases, &args.lights)?;
    let adapter = Renderer::headless()
        .map_err(|e| e.to_string())?
        .adapter_name();
    println!(
        "bench versus: adapter {adapter} {}x{} mode {} vs {}, {} reps alternated, {} warm-up + {} frames, medians",
        SIZE.x,
        SIZE.y,
        mode.name(),
        peer.display(),
        args.reps,
        args.warmup,
        args.frames
    );
    let mut csv = std::fs::File::create(&args.csv).map_err(|e| e.to_string())?;
    writeln!(csv, "case,rep,ours_ms,peer_ms").map_err(|e| e.to_string())?;
    let mut summary: Vec<(Case, f64, f64)> = Vec::new();
    for case in cases {
        let (mut ours, mut theirs) = (Vec::new(), Vec::new());
        for rep in 1..=args.reps {
            // A B on odd repetitions, B A on even ones.
            let ours_first = rep % 2 == 1;
            let (mut o, mut p) = (f64::NAN, f64::NAN);
            for side in 0..2 {
                if (side == 0) == ours_first {
                    o = run_ours(case, mode, args.frames, args.warmup)?;
                } else {
                    p = run_peer(peer, case, args.frames, args.warmup)?;
                }
            }
            println!(
                "versus run case={} rep={rep} ours_ms={o:.1} peer_ms={p:.1}",
                case.name()
            );
            writeln!(csv, "{},{rep},{o:.3},{p:.3}", case.name()).map_err(|e| e.to_string())?;
            ours.push(o);
            theirs.push(p);
        }
        let (o, p) = (median(ours), median(theirs));
        print_case(&case.name(), o, p);
        summary.push((case, o, p));
    }
    // Shadow cost: on − off of each side, where both were run.
    for &(case, on_ours, on_peer) in &summary {
        let Case::Shadowed {
            spots,
            points,
            shadows: true,
        } = case
        else {
            continue;
        };
        let off = Case::Shadowed {
            spots,
            points,
            shadows: false,
        };
        if let Some(&(_, off_ours, off_peer)) = summary.iter().find(|(c, _, _)| *c == off) {
            print_case(
                &format!("shadowed_s{spots}_p{points}_shadow_cost"),
                on_ours - off_ours,
                on_peer - off_peer,
            );
        }
    }
    println!("wrote {}", args.csv.display());
    Ok(())
}

fn print_case(name: &str, ours_ms: f64, peer_ms: f64) {
    println!(
        "versus case={name} ours_ms={ours_ms:.1} peer_ms={peer_ms:.1} ratio={:.3}",
        ours_ms / peer_ms
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_peers_median() {
        let line = "bevy scene=shadowed spots=4 points=4 shadows=on median_ms=421.700 p10_ms=412.6 p90_ms=478.2 frames=30\n";
        assert_eq!(parse_peer_median(line), Some(421.7));
        assert_eq!(parse_peer_median("bevy N=0 frames=30"), None);
        assert_eq!(parse_peer_median("median_ms=abc"), None);
    }

    #[test]
    fn peer_arguments_name_the_scene() {
        let a = Case::Shadowed {
            spots: 16,
            points: 0,
            shadows: false,
        }
        .peer_args(30, 5);
        assert_eq!(
            a.join(" "),
            "--scene shadowed --spots 16 --points 0 --no-shadows --frames 30 --warmup 5"
        );
        assert_eq!(
            Case::ManyLights { n: 256 }.peer_args(7, 2).join(" "),
            "--lights 256 --frames 7 --warmup 2"
        );
    }

    #[test]
    fn case_lists() {
        assert_eq!(cases("many", &None).unwrap().len(), 4);
        assert_eq!(cases("shadowed", &None).unwrap().len(), 8);
        assert_eq!(cases("all", &Some(vec![16])).unwrap().len(), 9);
        assert!(cases("some", &None).is_err());
    }
}
