//! Shader composition with `naga_oil`: every embedded WGSL file is a naga_oil module or a
//! top-level shader that imports them.
//!
//! Consumes a top-level shader's source and a [`ShaderDefs`] set; produces a [`ShaderSpec`]
//! (the request, cheap to hash and compare) and from it a `naga::Module` (composed by a
//! per-thread `naga_oil` [`Composer`] that holds every module of [`MODULES`]). Pipelines take
//! the module as `wgpu::ShaderSource::Naga`, so wgpu never parses WGSL for them.
//! Invariants: [`ShaderDefs`] is the only way to build the def map (names →
//! `ShaderDefValue::Bool(true)`); a spec keeps only the defs its shader and the modules it can
//! import test ([`tested_defs`]), so two requests that compose the same module are one spec.
//! naga_oil treats an unknown `#ifdef` name as absent, so `defs_tests` checks every name the
//! sources test is a flag. Why naga_oil: a maintained module system (Bevy's), with naga 30 as
//! the renderer uses, whose composition costs what a WGSL parse costs (docs/shader-variants.md).

use std::cell::RefCell;
use std::collections::HashMap;

use naga_oil::compose::{
    ComposableModuleDescriptor, Composer, NagaModuleDescriptor, ShaderDefValue,
};

use super::ShaderDefs;

/// Every composable module, in import order (a module imports only earlier ones): the name
/// after `antumbra::` in `#import` lines, and its source.
pub const MODULES: [(&str, &str); 22] = [
    ("types", include_str!("types.inc.wgsl")),
    ("frame", include_str!("frame.inc.wgsl")),
    ("brdf", include_str!("brdf.inc.wgsl")),
    ("ibl", include_str!("ibl.inc.wgsl")),
    ("shaping", include_str!("../shaping/shaping.inc.wgsl")),
    ("area", include_str!("area.inc.wgsl")),
    ("lighting", include_str!("lighting.inc.wgsl")),
    ("mesh", include_str!("mesh.inc.wgsl")),
    ("shadow_types", include_str!("shadow_types.inc.wgsl")),
    ("shadow", include_str!("shadow.inc.wgsl")),
    ("light_loop", include_str!("light_loop.inc.wgsl")),
    ("opacity", include_str!("../forward/opacity.inc.wgsl")),
    ("heat", include_str!("../forward/heat.inc.wgsl")),
    ("tonemap", include_str!("../tonemap/tonemap.inc.wgsl")),
    ("receives", include_str!("../deferred/receives.inc.wgsl")),
    (
        "octahedral",
        include_str!("../deferred/octahedral.inc.wgsl"),
    ),
    ("split_sum", include_str!("../deferred/split_sum.inc.wgsl")),
    (
        "light_volume",
        include_str!("../deferred/light_volume.inc.wgsl"),
    ),
    (
        "dl_common",
        include_str!("../deferred_lighting/dl_common.inc.wgsl"),
    ),
    ("tiled", include_str!("../tiled/tiled.inc.wgsl")),
    ("tile_cull", include_str!("../tiled/tile_cull.inc.wgsl")),
    ("fullscreen", include_str!("fullscreen.inc.wgsl")),
];

/// The source of module `name` (`antumbra::name`).
pub fn module_source(name: &str) -> Option<&'static str> {
    MODULES.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

/// The def names `source`'s `#ifdef` / `#ifndef` lines test, with their 1-based line numbers.
pub fn tested_names(source: &str) -> Vec<(usize, &str)> {
    source
        .lines()
        .enumerate()
        .filter_map(|(n, line)| {
            let t = line.trim();
            let name = t
                .strip_prefix("#ifdef ")
                .or_else(|| t.strip_prefix("#ifndef "))?;
            Some((n + 1, name.trim()))
        })
        .collect()
}

/// The modules `source`'s `#import antumbra::NAME::…` lines name (whatever their condition).
pub fn imported_modules(source: &str) -> Vec<&str> {
    source
        .lines()
        .filter_map(|l| {
            let rest = l.trim().strip_prefix("#import antumbra::")?;
            rest.split("::").next()
        })
        .collect()
}

/// Every def `source` or a module it can import (transitively) tests: the defs that can
/// change its composed module. An unknown name is left out (`defs_tests` reports it).
pub fn tested_defs(source: &'static str) -> ShaderDefs {
    thread_local! {
        static CACHE: RefCell<HashMap<usize, ShaderDefs>> = RefCell::new(HashMap::new());
    }
    let key = source.as_ptr() as usize;
    if let Some(d) = CACHE.with(|c| c.borrow().get(&key).copied()) {
        return d;
    }
    let mut defs = ShaderDefs::empty();
    let mut stack = vec![source];
    let mut seen: Vec<&str> = Vec::new();
    while let Some(s) = stack.pop() {
        for (_, name) in tested_names(s) {
            defs |= ShaderDefs::from_name(name).unwrap_or(ShaderDefs::empty());
        }
        for m in imported_modules(s) {
            if !seen.contains(&m) {
                seen.push(m);
                stack.extend(module_source(m));
            }
        }
    }
    CACHE.with(|c| c.borrow_mut().insert(key, defs));
    defs
}

/// A shader request: a top-level source and the defs it is composed with (only those it
/// tests, see [`tested_defs`]). Equal specs compose equal modules.
#[derive(Clone, Copy, Debug)]
pub struct ShaderSpec {
    pub top: &'static str,
    pub defs: ShaderDefs,
}

impl PartialEq for ShaderSpec {
    fn eq(&self, other: &Self) -> bool {
        std::ptr::eq(self.top, other.top) && self.defs == other.defs
    }
}
impl Eq for ShaderSpec {}
impl std::hash::Hash for ShaderSpec {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        (self.top.as_ptr() as usize, self.top.len(), self.defs).hash(state);
    }
}

fn new_composer() -> Composer {
    let mut c = Composer::non_validating()
        .with_capabilities(crate::render::variants::lavapipe_capabilities());
    for (name, source) in MODULES {
        if let Err(e) = c.add_composable_module(ComposableModuleDescriptor {
            source,
            file_path: name,
            ..Default::default()
        }) {
            panic!("shader module {name}: {}", e.emit_to_string(&c));
        }
    }
    c
}

thread_local! {
    /// One composer per thread (`make_naga_module` takes `&mut self`; pipelines compile on
    /// worker threads and the variant validation on rayon's): adding the modules costs
    /// tens of milliseconds once per thread.
    static COMPOSER: RefCell<Option<Composer>> = const { RefCell::new(None) };
}

impl ShaderSpec {
    pub fn new(top: &'static str, defs: ShaderDefs) -> Self {
        Self {
            top,
            defs: defs & tested_defs(top),
        }
    }

    /// The def map naga_oil composes with: each enabled [`ShaderDefs`] name → `Bool(true)`.
    pub fn def_map(&self) -> HashMap<String, ShaderDefValue> {
        self.defs
            .iter_names()
            .map(|(n, _)| (n.to_string(), ShaderDefValue::Bool(true)))
            .collect()
    }

    /// The composed module. Err: naga_oil's message.
    pub fn try_module(&self) -> Result<naga::Module, String> {
        COMPOSER.with(|cell| {
            let mut slot = cell.borrow_mut();
            let c = slot.get_or_insert_with(new_composer);
            c.make_naga_module(NagaModuleDescriptor {
                source: self.top,
                file_path: self.top.lines().next().unwrap_or("shader"),
                shader_defs: self.def_map(),
                ..Default::default()
            })
            .map_err(|e| format!("[{}]: {}", self.defs.label(), e.emit_to_string(c)))
        })
    }

    /// The composed module. The sources are ours, so failure is a bug: it panics with the
    /// reason (and the naga tests catch it in `cargo test`).
    pub fn module(&self) -> naga::Module {
        self.try_module()
            .unwrap_or_else(|e| panic!("shader compose: {e}"))
    }

    /// The module as a wgpu shader source (no WGSL parse at pipeline creation).
    pub fn wgpu_source(&self) -> wgpu::ShaderSource<'static> {
        wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(self.module()))
    }

    /// The composed module written back as WGSL with naga_oil's name decorations removed
    /// (for tests that look at what a permutation contains).
    pub fn text(&self) -> String {
        let module = self.module();
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("[{}]: {e:?}", self.defs.label()));
        let text =
            naga::back::wgsl::write_string(&module, &info, naga::back::wgsl::WriterFlags::empty())
                .unwrap();
        undecorate(&text)
    }

    /// Whether [`ShaderSpec::text`] contains `pattern`.
    pub fn contains(&self, pattern: &str) -> bool {
        self.text().contains(pattern)
    }
}

/// `text` without naga_oil's `X_naga_oil_mod_X…X` name suffixes.
pub fn undecorate(text: &str) -> String {
    const PRE: &str = "X_naga_oil_mod_X";
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(PRE) {
        out.push_str(&rest[..at]);
        let tail = &rest[at + PRE.len()..];
        let n = tail
            .find(|c: char| !(c.is_ascii_uppercase() || c.is_ascii_digit()))
            .unwrap_or(tail.len());
        // The encoded module name ends with the closing `X`.
        rest = &tail[n..];
    }
    out.push_str(rest);
    out
}

/// [`ShaderSpec::new`] (the one way every mode composes a shader).
pub fn compose(top: &'static str, defs: ShaderDefs) -> ShaderSpec {
    ShaderSpec::new(top, defs)
}
