//! The naga_oil measurement of docs/shader-variants.md ("naga_oil measured"): composes
//! Forward's covering variants (forward.wgsl and its includes, ported to naga_oil modules by
//! `gen.py`) with naga_oil 0.23 and with Antumbra's preprocessor + naga's WGSL parser, in the
//! same process, checks both give the same entry points (and naga_oil a subset of the
//! bindings: it drops unused globals), and prints the per-variant times. A standalone crate
//! (its own `[workspace]`), so naga_oil never enters Antumbra's build.
//!
//! `cargo run --manifest-path example_game/tools/naga-oil-bench/Cargo.toml` from the repository root.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;
use std::time::{Duration, Instant};

use antumbra::render::shaders::ShaderDefs;
use antumbra::render::variants::{downlevel_capabilities, lavapipe_capabilities};
use naga_oil::compose::{
    ComposableModuleDescriptor, Composer, NagaModuleDescriptor, ShaderDefValue,
};

const MODULES: [&str; 11] = [
    "types",
    "frame",
    "brdf",
    "ibl",
    "shaping",
    "lighting",
    "mesh",
    "shadow_types",
    "shadow",
    "light_loop",
    "opacity",
];

/// Runs gen.py into a temporary folder; (name, source) of each module and the top level.
fn generate() -> (Vec<(&'static str, String)>, String) {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join("antumbra-naga-oil-modules");
    let status = std::process::Command::new("python3")
        .arg(here.join("gen.py"))
        .arg(&out)
        .status()
        .expect("python3");
    assert!(status.success());
    let read = |n: &str| std::fs::read_to_string(out.join(format!("{n}.wgsl"))).unwrap();
    (
        MODULES.iter().map(|&n| (n, read(n))).collect(),
        read("forward"),
    )
}

fn composer(modules: &[(&str, String)]) -> Composer {
    let mut c = Composer::non_validating().with_capabilities(lavapipe_capabilities());
    for (name, source) in modules {
        c.add_composable_module(ComposableModuleDescriptor {
            source,
            file_path: name,
            ..Default::default()
        })
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    }
    c
}

fn defs_map(defs: ShaderDefs) -> HashMap<String, ShaderDefValue> {
    defs.iter_names()
        .map(|(n, _)| (n.to_string(), ShaderDefValue::Bool(true)))
        .collect()
}

fn compose(c: &mut Composer, top: &str, defs: ShaderDefs) -> naga::Module {
    c.make_naga_module(NagaModuleDescriptor {
        source: top,
        file_path: "forward",
        shader_defs: defs_map(defs),
        ..Default::default()
    })
    .unwrap_or_else(|e| panic!("{}: {}", defs.label(), e.emit_to_string(c)))
}

fn validate(m: &naga::Module) {
    for caps in [lavapipe_capabilities(), downlevel_capabilities()] {
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
            .validate(m)
            .unwrap();
    }
}

/// (entry point name, stage) and (group, binding) of a module.
fn interface(m: &naga::Module) -> (BTreeSet<String>, BTreeSet<(u32, u32)>) {
    let eps = m
        .entry_points
        .iter()
        .map(|e| format!("{}:{:?}", e.name, e.stage))
        .collect();
    let bindings = m
        .global_variables
        .iter()
        .filter_map(|(_, g)| g.binding.as_ref().map(|b| (b.group, b.binding)))
        .collect();
    (eps, bindings)
}

fn main() {
    let (modules, top) = generate();
    let variants: Vec<ShaderDefs> = antumbra::render::variants::reachable_with(
        &antumbra::render::variants::covering_light_kinds(),
    )
    .into_iter()
    .filter(|v| v.pipeline == "forward" || v.pipeline == "forward/transparent")
    .map(|v| {
        v.key
            .split(',')
            .filter(|n| !n.is_empty())
            .fold(ShaderDefs::empty(), |a, n| {
                a | ShaderDefs::from_name(n).unwrap()
            })
    })
    .collect();
    let n = variants.len();
    let (mut pre, mut parse, mut val) = (Duration::ZERO, Duration::ZERO, Duration::ZERO);
    let mut old = Vec::new();
    for &d in &variants {
        let t = Instant::now();
        let src = antumbra::render::forward::compose(antumbra::render::shaders::FORWARD, d);
        let t1 = Instant::now();
        let m = naga::front::wgsl::parse_str(&src).unwrap();
        let t2 = Instant::now();
        validate(&m);
        let t3 = Instant::now();
        pre += t1 - t;
        parse += t2 - t1;
        val += t3 - t2;
        old.push(interface(&m));
    }
    let t = Instant::now();
    let mut c = composer(&modules);
    let setup = t.elapsed();
    let (mut comp, mut val2) = (Duration::ZERO, Duration::ZERO);
    let mut first = Duration::ZERO;
    let mut fewer = 0;
    for (i, &d) in variants.iter().enumerate() {
        let t = Instant::now();
        let m = compose(&mut c, &top, d);
        let t1 = Instant::now();
        validate(&m);
        let t2 = Instant::now();
        comp += t1 - t;
        if i == 0 {
            first = t1 - t;
        }
        val2 += t2 - t1;
        let (eps, b) = interface(&m);
        assert_eq!(eps, old[i].0, "{}", d.label());
        assert!(
            b.is_subset(&old[i].1),
            "{}: {b:?} {:?}",
            d.label(),
            old[i].1
        );
        fewer += (b != old[i].1) as usize;
    }
    // Second pass with the same (warm) composer.
    let t = Instant::now();
    for &d in &variants {
        compose(&mut c, &top, d);
    }
    let warm = t.elapsed();
    // Preprocessor again (noise).
    let t = Instant::now();
    for &d in &variants {
        let src = antumbra::render::forward::compose(antumbra::render::shaders::FORWARD, d);
        naga::front::wgsl::parse_str(&src).unwrap();
    }
    let pre_again = t.elapsed();
    let ms = |d: Duration| d.as_secs_f64() * 1e3 / n as f64;
    println!(
        "forward variants={n}\n preprocess {:.3} ms + parse {:.3} ms + validate x2 {:.3} ms per variant\n naga_oil add modules {:?}; compose {:.3} ms (first {:?}) + validate x2 {:.3} ms per variant; warm compose {:.3} ms\n preprocess+parse again {:.3} ms; {fewer} with fewer bindings",
        ms(pre),
        ms(parse),
        ms(val),
        setup,
        ms(comp),
        first,
        ms(val2),
        ms(warm),
        ms(pre_again)
    );
}
