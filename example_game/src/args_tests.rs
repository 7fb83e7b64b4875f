//! Tests of the command line ([`super::Cli`]): every subcommand and flag scripts use exists,
//! has its `--help`, parses to the documented defaults, and bad values are refused.

use std::path::Path;

use antumbra::render::RenderMode;
use clap::error::ErrorKind;
use clap::{CommandFactory, Parser};
use glam::UVec2;

use super::*;

fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
    Cli::try_parse_from(std::iter::once("example_game").chain(args.iter().copied()))
}

/// Every subcommand path and its long flags (the scripts' interface).
const INTERFACE: &[(&str, &[&str])] = &[
    (
        "",
        &[
            "scene",
            "headless",
            "out",
            "frames",
            "size",
            "mode",
            "inspector",
            "screenshot-after",
        ],
    ),
    ("bench", &["scene", "size", "csv"]),
    ("bench lights", &["size"]),
    ("bench modes", &["quick", "mode", "lights", "size"]),
    (
        "bench shadows",
        &[
            "quick",
            "scene",
            "csv",
            "lights",
            "mode",
            "technique",
            "stencil",
        ],
    ),
    ("bench variants", &["size"]),
    ("bench hitch", &["mode", "size", "csv", "trace"]),
    (
        "bench versus",
        &[
            "peer", "cases", "lights", "mode", "reps", "frames", "warmup", "csv",
        ],
    ),
    (
        "bench cpu",
        &["lights", "size", "frames", "warmup", "threads", "compare"],
    ),
    (
        "compare",
        &[
            "scene",
            "size",
            "mode",
            "samples",
            "unshadowed",
            "no-mask",
            "technique",
        ],
    ),
    ("scene-info", &[]),
    ("ies-info", &[]),
    ("sh-info", &[]),
    ("stress", &["quick", "mode", "soak"]),
    ("fuzz", &["count", "seed"]),
    ("memory", &["size"]),
    ("variants", &[]),
    ("fit-ltc", &[]),
];

#[test]
fn the_command_line_is_consistent() {
    Cli::command().debug_assert();
}

#[test]
fn every_subcommand_has_its_own_help_listing_its_flags() {
    let mut paths = Vec::new();
    fn walk(cmd: &clap::Command, prefix: &str, out: &mut Vec<(String, Vec<String>)>) {
        let flags = cmd
            .get_arguments()
            .filter_map(|a| a.get_long())
            .filter(|l| *l != "help")
            .map(str::to_owned)
            .collect();
        out.push((prefix.trim().to_owned(), flags));
        for sub in cmd.get_subcommands().filter(|s| s.get_name() != "help") {
            walk(sub, &format!("{prefix} {}", sub.get_name()), out);
        }
    }
    walk(&Cli::command(), "", &mut paths);
    let expected: Vec<(String, Vec<String>)> = INTERFACE
        .iter()
        .map(|(p, f)| (p.to_string(), f.iter().map(|f| f.to_string()).collect()))
        .collect();
    assert_eq!(paths, expected);
    for (path, flags) in INTERFACE {
        let mut argv: Vec<&str> = path.split_whitespace().collect();
        argv.push("--help");
        let err = parse(&argv).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::DisplayHelp, "{path}: {err}");
        let help = err.render().to_string();
        for flag in *flags {
            assert!(help.contains(&format!("--{flag}")), "{path} --help: {help}");
        }
    }
    // `help` and `help COMMAND` too, and the top-level help ends with the window's keys.
    let help = parse(&["help"]).unwrap_err();
    assert_eq!(help.kind(), ErrorKind::DisplayHelp);
    assert!(help.render().to_string().contains("F1 inspector"));
    let help = parse(&["help", "bench", "modes"]).unwrap_err();
    assert!(help.render().to_string().contains("--lights"));
}

#[test]
fn no_arguments_open_the_showcase_with_the_old_defaults() {
    let cli = parse(&[]).unwrap();
    assert!(cli.command.is_none());
    let r = cli.run;
    assert_eq!(r.scene, Path::new(crate::setup::DEFAULT_SCENE));
    assert!(!r.headless && !r.inspector);
    assert_eq!(r.out, Path::new("showcase.png"));
    assert_eq!(r.frames, 1);
    assert_eq!(r.size, UVec2::new(1280, 720));
    assert_eq!(r.mode, None);
    assert_eq!(r.screenshot_after, None);
    assert_eq!(
        r.render_mode(Some(RenderMode::Clustered)),
        RenderMode::Clustered
    );
    assert_eq!(r.render_mode(None), RenderMode::Forward);
}

#[test]
fn run_flags_parse_and_the_last_repeat_wins() {
    let cli = parse(&[
        "--inspector",
        "--screenshot-after",
        "0",
        "--out",
        "shot.png",
        "--size",
        "320X200",
        "--mode",
        "tiled-deferred",
        "--headless",
        "--frames",
        "2",
        "--frames",
        "3",
        "--scene",
        "a.ron",
    ])
    .unwrap();
    let r = cli.run;
    assert!(r.inspector && r.headless);
    assert_eq!(r.screenshot_after, Some(1), "0 counts as 1");
    assert_eq!(r.out, Path::new("shot.png"));
    assert_eq!(r.size, UVec2::new(320, 200));
    assert_eq!(r.mode, Some(RenderMode::TiledDeferred));
    assert_eq!(
        r.render_mode(Some(RenderMode::Forward)),
        RenderMode::TiledDeferred
    );
    assert_eq!(r.frames, 3);
    assert_eq!(r.scene, Path::new("a.ron"));
}

#[test]
fn bench_targets_parse_with_their_defaults() {
    let Some(Command::Bench(b)) = parse(&["bench"]).unwrap().command else {
        panic!("bench")
    };
    assert!(b.target.is_none());
    assert_eq!(b.args.size, UVec2::new(960, 540));
    assert_eq!(b.args.csv, Path::new("bench.csv"));
    assert_eq!(b.args.scene, Path::new(crate::setup::DEFAULT_SCENE));

    let cli = parse(&[
        "bench",
        "modes",
        "--quick",
        "--mode",
        "clustered",
        "--lights",
        "1, 4,16",
    ]);
    let Some(Command::Bench(Bench {
        target: Some(BenchTarget::Modes(m)),
        ..
    })) = cli.unwrap().command
    else {
        panic!("bench modes")
    };
    assert!(m.quick);
    assert_eq!(m.mode, Some(RenderMode::Clustered));
    assert_eq!(m.lights, Some(vec![1, 4, 16]));
    assert_eq!(m.size, UVec2::new(960, 540));

    let cli = parse(&["bench", "shadows", "--scene", "shadowed", "--lights", "4,0"]);
    let Some(Command::Bench(Bench {
        target: Some(BenchTarget::Shadows(s)),
        ..
    })) = cli.unwrap().command
    else {
        panic!("bench shadows")
    };
    assert_eq!(s.scene.as_deref(), Some("shadowed"));
    assert_eq!(s.lights, Some(vec![4, 0]));
    assert_eq!(s.csv, Path::new("bench_shadows.csv"));
    assert!(!s.quick && s.mode.is_none());

    let cli = parse(&["bench", "lights", "--size", "8x8", "--size", "64x32"]).unwrap();
    let Some(Command::Bench(Bench {
        target: Some(BenchTarget::Lights(l)),
        ..
    })) = cli.command
    else {
        panic!("bench lights")
    };
    assert_eq!(l.size, UVec2::new(64, 32), "the last repeat wins");
    let Some(Command::Bench(b)) = parse(&["bench", "lights"]).unwrap().command else {
        panic!("bench lights")
    };
    let Some(BenchTarget::Lights(l)) = b.target else {
        panic!("bench lights")
    };
    assert_eq!(l.size, UVec2::new(512, 512));
    let cli = parse(&["bench", "variants"]).unwrap();
    let Some(Command::Bench(Bench {
        target: Some(BenchTarget::Variants(v)),
        ..
    })) = cli.command
    else {
        panic!("bench variants")
    };
    assert_eq!(v.size, UVec2::new(512, 512));
    let cli = parse(&["bench", "cpu", "--lights", "16,10000", "--compare"]).unwrap();
    let Some(Command::Bench(Bench {
        target: Some(BenchTarget::Cpu(c)),
        ..
    })) = cli.command
    else {
        panic!("bench cpu")
    };
    assert_eq!(c.lights, Some(vec![16, 10_000]));
    assert!(c.compare);
    assert_eq!(
        (c.threads, c.frames, c.warmup),
        (1, 15, 3),
        "one thread by default"
    );
    assert_eq!(c.size, UVec2::new(960, 540));
}

#[test]
fn tool_subcommands_parse_with_their_defaults() {
    let Some(Command::Compare(c)) = parse(&["compare"]).unwrap().command else {
        panic!("compare")
    };
    assert_eq!(c.size, UVec2::new(256, 256));
    assert_eq!(c.samples, 16);
    assert!(!c.unshadowed && !c.no_mask && c.mode.is_none());
    let cli = parse(&[
        "compare",
        "--samples",
        "4",
        "--unshadowed",
        "--no-mask",
        "--no-mask",
    ]);
    let Some(Command::Compare(c)) = cli.unwrap().command else {
        panic!("compare")
    };
    assert!(c.samples == 4 && c.unshadowed && c.no_mask);

    for (name, file) in [
        ("scene-info", "a.glb"),
        ("ies-info", "b.ies"),
        ("sh-info", "c.exr"),
    ] {
        let cmd = parse(&[name, file]).unwrap().command.unwrap();
        let (Command::SceneInfo(a) | Command::IesInfo(a) | Command::ShInfo(a)) = cmd else {
            panic!("{name}")
        };
        assert_eq!(a.file, Path::new(file));
        let err = parse(&[name]).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::MissingRequiredArgument, "{name}");
    }

    let cli = parse(&["stress", "far-from-origin", "--quick", "--mode", "forward"]).unwrap();
    let Some(Command::Stress(s)) = cli.command else {
        panic!("stress")
    };
    assert_eq!(s.scene.as_deref(), Some("far-from-origin"));
    assert!(s.quick && s.soak.is_none());
    assert_eq!(s.mode, Some(RenderMode::Forward));
    let Some(Command::Stress(s)) = parse(&["stress", "--soak", "300"]).unwrap().command else {
        panic!("stress --soak")
    };
    assert_eq!((s.scene, s.soak), (None, Some(300)));

    let Some(Command::Fuzz(f)) = parse(&["fuzz", "gltf"]).unwrap().command else {
        panic!("fuzz")
    };
    assert_eq!((f.target.as_str(), f.count, f.seed), ("gltf", 10_000, 1));
    let cli = parse(&["fuzz", "ies", "--count", "5", "--seed", "7"]).unwrap();
    let Some(Command::Fuzz(f)) = cli.command else {
        panic!("fuzz")
    };
    assert_eq!((f.target.as_str(), f.count, f.seed), ("ies", 5, 7));

    assert!(matches!(
        parse(&["variants"]).unwrap().command,
        Some(Command::Variants)
    ));
    let err = parse(&["variants", "--quick"]).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::UnknownArgument);
}

#[test]
fn bad_values_and_misplaced_flags_are_refused_with_the_reason() {
    for (argv, says) in [
        (
            &["--size", "0x5"][..],
            "--size must be 1..=16384 in each axis, got 0x5",
        ),
        (&["--size", "640"], "--size wants WxH, got 640"),
        (&["--size", "ax5"], "bad width in ax5"),
        (&["--mode", "fast"], "unknown render mode \"fast\""),
        (&["--frames", "many"], "many"),
        (
            &["--screenshot-after", "x"],
            "--screenshot-after wants a frame count",
        ),
        (
            &["bench", "modes", "--lights", "1,x"],
            "--lights wants numbers like 1,4,16, got 1,x",
        ),
        (&["bench", "shadows", "--scene", "other.ron"], "shadowed"),
        (&["fuzz", "wav"], "ron"),
        (&["scene-info", "a.ron", "--headless"], "--headless"),
        (&["--bogus"], "--bogus"),
        (&["bogus"], "bogus"),
    ] {
        let err = parse(argv)
            .err()
            .unwrap_or_else(|| panic!("{argv:?} parsed"));
        let text = err.render().to_string();
        assert!(text.contains(says), "{argv:?}: {text}");
        assert_eq!(err.exit_code(), 2, "{argv:?}");
    }
}

#[test]
fn compare_technique_is_a_name_from_the_table_and_unknown_names_list_the_valid_ones() {
    let Some(Command::Compare(c)) = parse(&["compare", "--technique", "planar"])
        .unwrap()
        .command
    else {
        panic!("compare")
    };
    assert_eq!(
        c.technique,
        Some(antumbra::shadow::ShadowTechnique::Planar {
            mode: antumbra::shadow::PlanarMode::Correct
        })
    );
    for (name, t) in antumbra::shadow::TECHNIQUES_BY_NAME {
        let Some(Command::Compare(c)) = parse(&["compare", "--technique", name]).unwrap().command
        else {
            panic!("compare")
        };
        assert_eq!(c.technique, Some(*t));
    }
    let err = parse(&["compare", "--technique", "blobs"])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("\"blobs\"")
            && err.contains("hard, pcf, vsm, esm, evsm, msm, pcss, mask, planar"),
        "{err}"
    );
}
