//! The runtime apart from the lab: which crates each cargo feature of `antumbra` links.
//!
//! Consumes `cargo tree -p antumbra --no-default-features [--features F] -e normal` of this
//! workspace (the committed `Cargo.lock`, `--offline`: the tree needs no build and no network,
//! only the sources a build of this binary already fetched); produces pass/fail on the crate
//! sets `docs/cargo-features.md` documents. A game that turns the features off must not link
//! the lab's crates (FLIP's C++ build, the BVH, the file watcher, the scene formats), and each
//! feature must add what it says, or it would be declared while doing nothing.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// Crates that only features bring in (each feature's own in [`FEATURE_CRATES`]).
const LAB_CRATES: &[&str] = &[
    "nv-flip",
    "nv-flip-sys",
    "obvhs",
    "notify",
    "ron",
    "gltf",
    "egui",
    "egui-wgpu",
    "winit",
];

/// Each feature and crates it must add to the bare runtime.
const FEATURE_CRATES: &[(&str, &[&str])] = &[
    ("scene", &["ron", "gltf"]),
    ("hot-reload", &["notify", "ron", "gltf"]),
    ("reference", &["obvhs"]),
    ("metrics", &["nv-flip"]),
    (
        "inspector",
        &["egui", "egui-wgpu", "egui-winit", "winit", "ron", "obvhs"],
    ),
];

/// The crate names of `antumbra`'s normal-dependency tree with `args` added.
fn tree(args: &[&str]) -> BTreeSet<String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| env!("CARGO").into());
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = Command::new(cargo)
        .current_dir(&workspace)
        .args([
            "tree",
            "-p",
            "antumbra",
            "-e",
            "normal",
            "--prefix",
            "none",
            "--offline",
        ])
        .args(args)
        .output()
        .expect("run cargo tree");
    assert!(
        out.status.success(),
        "cargo tree {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .expect("utf-8")
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_owned)
        .collect()
}

fn missing<'a>(crates: &BTreeSet<String>, wanted: &[&'a str]) -> Vec<&'a str> {
    wanted
        .iter()
        .copied()
        .filter(|c| !crates.contains(*c))
        .collect()
}

#[test]
fn the_bare_runtime_links_no_lab_crate() {
    let crates = tree(&["--no-default-features"]);
    // The parse found the tree: what rendering needs is there.
    assert_eq!(
        missing(
            &crates,
            &["antumbra", "wgpu", "naga", "bevy_ecs", "glam", "image"]
        ),
        Vec::<&str>::new(),
        "{crates:?}"
    );
    let lab: Vec<_> = LAB_CRATES.iter().filter(|c| crates.contains(**c)).collect();
    assert!(lab.is_empty(), "the runtime links {lab:?}");
}

#[test]
fn each_feature_adds_its_crates_and_the_default_is_scene() {
    for (feature, wanted) in FEATURE_CRATES {
        let crates = tree(&["--no-default-features", "--features", feature]);
        assert_eq!(
            missing(&crates, wanted),
            Vec::<&str>::new(),
            "feature {feature}"
        );
    }
    // The default set loads scenes; the lab and the tools stay off.
    let default = tree(&[]);
    assert_eq!(missing(&default, &["ron", "gltf"]), Vec::<&str>::new());
    for c in ["nv-flip", "obvhs", "notify", "egui"] {
        assert!(!default.contains(c), "the default features link {c}");
    }
}

/// Top-level modules of `plugin/src` behind a feature: the runtime must not name them.
const LAB_MODULES: &[&str] = &["reference", "metrics", "scene", "inspector"];

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("read plugin/src") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The lab modules `code` names: `crate::X` paths and `X` inside `use crate::{…}` groups.
fn lab_modules_named(code: &str) -> Vec<&'static str> {
    let mut named = Vec::new();
    for (i, _) in code.match_indices("crate::") {
        let rest = &code[i + "crate::".len()..];
        let scope = if let Some(group) = rest.strip_prefix('{') {
            &group[..group.find(';').unwrap_or(group.len())]
        } else {
            rest
        };
        for m in LAB_MODULES {
            let hit = if rest.starts_with('{') {
                scope
                    .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                    .any(|w| w == *m)
            } else {
                scope.starts_with(m)
                    && !scope[m.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '_')
            };
            if hit && !named.contains(m) {
                named.push(*m);
            }
        }
    }
    named
}

#[test]
fn runtime_modules_name_no_lab_module() {
    // The scan sees a lab path where one is written (so the check below can fail).
    assert_eq!(
        lab_modules_named("use crate::reference::ReferenceScene;"),
        ["reference"]
    );
    assert_eq!(
        lab_modules_named("use crate::{light::X, scene::Y};"),
        ["scene"]
    );
    assert!(lab_modules_named("use crate::scenery::X; crate::shading::srgb_decode").is_empty());

    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../plugin/src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut offenders = Vec::new();
    for path in &files {
        let rel = path.strip_prefix(&src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let top = top.trim_end_matches(".rs");
        let name = rel.file_name().unwrap().to_string_lossy();
        // Test code may use a feature under `#[cfg(feature = …)]`; `lib.rs` declares them.
        if LAB_MODULES.contains(&top) || name.contains("tests") || top == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(path).expect("read source");
        let code = text.split("#[cfg(test)]\nmod tests {").next().unwrap();
        let code: String = code
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        for m in lab_modules_named(&code) {
            offenders.push(format!("{} names crate::{m}", rel.display()));
        }
    }
    assert!(files.len() > 100, "found {} sources", files.len());
    assert!(offenders.is_empty(), "runtime → lab: {offenders:?}");
}
