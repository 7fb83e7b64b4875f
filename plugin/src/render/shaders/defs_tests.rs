//! Every `#ifdef` / `#ifndef` name of every embedded WGSL source is a [`ShaderDefs`] flag, and every flag is
//! tested by some shader. The sources are found the way the crate embeds them: each
//! `include_str!` of a `.wgsl` file in a Rust file under `src/`, resolved beside that file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::ShaderDefs;
use super::compose::tested_names;

fn files_ending(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files_ending(&path, ext, out);
        } else if path.extension().is_some_and(|e| e == ext) {
            out.push(path);
        }
    }
}

fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// (path, text) of every WGSL file some `include_str!` embeds.
pub(crate) fn embedded_wgsl() -> BTreeMap<PathBuf, String> {
    let mut files = Vec::new();
    files_ending(&src_dir(), "rs", &mut files);
    let mut wgsl = BTreeMap::new();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        for piece in text.split("include_str!(\"").skip(1) {
            let Some(name) = piece.split('"').next().filter(|n| n.ends_with(".wgsl")) else {
                continue;
            };
            let path = file.parent().unwrap().join(name);
            let body = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {name}: {e}", file.display()));
            wgsl.insert(path.canonicalize().unwrap(), body);
        }
    }
    wgsl
}

#[test]
fn every_shader_def_name_is_known_and_every_def_is_used() {
    let sources = embedded_wgsl();
    // Every .wgsl file of the crate is embedded (a file only on disk would escape the scan).
    let mut on_disk = Vec::new();
    files_ending(&src_dir(), "wgsl", &mut on_disk);
    let on_disk: Vec<PathBuf> = on_disk.iter().map(|p| p.canonicalize().unwrap()).collect();
    let missing: Vec<_> = on_disk
        .iter()
        .filter(|p| !sources.contains_key(*p))
        .collect();
    assert!(
        missing.is_empty(),
        "WGSL files no include_str! embeds: {missing:?}"
    );
    assert!(
        sources.len() >= 38,
        "found {} embedded sources",
        sources.len()
    );
    let mut used = ShaderDefs::empty();
    let mut unknown = Vec::new();
    for (path, text) in &sources {
        for (line, name) in tested_names(text) {
            match ShaderDefs::from_name(name) {
                Some(def) => used |= def,
                None => unknown.push(format!("{}:{line}: {name}", path.display())),
            }
        }
    }
    assert!(unknown.is_empty(), "unknown shader defs: {unknown:#?}");
    let dead = ShaderDefs::all() - used;
    assert!(dead.is_empty(), "defs no shader tests: {}", dead.label());
}

#[test]
fn the_scan_reads_ifdef_and_ifndef_and_an_unknown_name_is_not_a_def() {
    let src = "a\n#ifdef SHADOW\nb\n#else\nc\n#endif\n  #ifndef THIN\nd\n#endif\n";
    assert_eq!(tested_names(src), [(2, "SHADOW"), (7, "THIN")]);
    // A typo names no flag, so the scan above reports it (naga_oil alone would compile the
    // block out silently).
    assert!(ShaderDefs::from_name("SHADOW").is_none());
    assert_eq!(ShaderDefs::from_name("THIN"), Some(ShaderDefs::THIN));
}

#[test]
fn a_spec_keeps_only_the_defs_its_shader_and_imports_test() {
    use super::compose::{tested_defs, undecorate};
    // The tonemap shader tests SRGB_ENCODE and imports nothing that tests SHADOWS.
    let spec = super::compose(
        super::TONEMAP,
        ShaderDefs::SRGB_ENCODE | ShaderDefs::SHADOWS,
    );
    assert_eq!(spec.defs, ShaderDefs::SRGB_ENCODE);
    // Forward reaches the shadow module through its imports.
    assert!(tested_defs(super::FORWARD).contains(ShaderDefs::SHADOWS | ShaderDefs::SHADOW_PCF3));
    assert_eq!(
        undecorate("let x = shadow_pcssX_naga_oil_mod_XMFXW4ZDPO5ZQX(a);"),
        "let x = shadow_pcss(a);"
    );
}
