//! A tiny WGSL preprocessor for feature permutations.
//!
//! Consumes shader source with `#include "name"`, `#if DEF`, `#if !DEF`, `#else` and
//! `#endif` lines, plus the enabled [`ShaderDefs`]; produces plain WGSL in which disabled code
//! is simply absent (an absent def costs no binding and no branch). A `DEF` that is not a
//! [`ShaderDefs`] name is an error, not an absent def. Includes resolve from the embedded
//! table in [`crate::render::shaders`]. Other lines are copied unchanged.

use crate::render::shaders::ShaderDefs;

/// The definition names `source`'s `#if` lines test, with their 1-based line numbers (no
/// include is followed).
pub fn tested_names(source: &str) -> Vec<(usize, &str)> {
    source
        .lines()
        .enumerate()
        .filter_map(|(n, line)| {
            let cond = line.trim().strip_prefix("#if ")?.trim();
            Some((n + 1, cond.strip_prefix('!').unwrap_or(cond).trim()))
        })
        .collect()
}

/// Expands `source`. `lookup` returns an include's text by name.
pub fn preprocess(
    source: &str,
    features: ShaderDefs,
    lookup: &dyn Fn(&str) -> Option<&'static str>,
) -> Result<String, String> {
    let mut out = String::with_capacity(source.len() * 2);
    expand(source, features, lookup, &mut out, 0)?;
    Ok(out)
}

fn expand(
    source: &str,
    features: ShaderDefs,
    lookup: &dyn Fn(&str) -> Option<&'static str>,
    out: &mut String,
    depth: u32,
) -> Result<(), String> {
    if depth > 8 {
        return Err("#include nested deeper than 8 (a cycle?)".into());
    }
    // Each entry: (this branch active, some branch of this #if already taken, parent active).
    let mut stack: Vec<(bool, bool)> = Vec::new();
    let active = |stack: &Vec<(bool, bool)>| stack.iter().all(|(a, _)| *a);
    for (n, line) in source.lines().enumerate() {
        let t = line.trim();
        if let Some(cond) = t.strip_prefix("#if ") {
            let cond = cond.trim();
            let (negated, name) = match cond.strip_prefix('!') {
                Some(name) => (true, name.trim()),
                None => (false, cond),
            };
            let def = ShaderDefs::from_name(name)
                .ok_or(format!("line {}: unknown shader def {name}", n + 1))?;
            let value = features.contains(def) != negated;
            stack.push((value, value));
        } else if t == "#else" {
            let top = stack
                .last_mut()
                .ok_or(format!("line {}: #else without #if", n + 1))?;
            top.0 = !top.1;
            top.1 = true;
        } else if t == "#endif" {
            stack
                .pop()
                .ok_or(format!("line {}: #endif without #if", n + 1))?;
        } else if let Some(name) = t.strip_prefix("#include ") {
            if active(&stack) {
                let name = name.trim().trim_matches('"');
                let text = lookup(name).ok_or(format!("line {}: unknown include {name}", n + 1))?;
                expand(text, features, lookup, out, depth + 1)?;
            }
        } else if active(&stack) {
            out.push_str(line);
            out.push('\n');
        }
    }
    if !stack.is_empty() {
        return Err("unterminated #if".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn branches_and_includes() {
        let src = "a\n#if THIN\nb\n#else\nc\n#endif\n#if !THIN\nd\n#endif\n#include \"inc\"\n";
        let lookup = |n: &str| if n == "inc" { Some("e") } else { None };
        let on = ShaderDefs::THIN;
        assert_eq!(preprocess(src, on, &lookup).unwrap(), "a\nb\ne\n");
        assert_eq!(
            preprocess(src, ShaderDefs::empty(), &lookup).unwrap(),
            "a\nc\nd\ne\n"
        );
        assert!(preprocess("#if THIN\n", on, &lookup).is_err());
        assert!(preprocess("#include \"nope\"\n", on, &lookup).is_err());
        assert_eq!(tested_names(src), [(2, "THIN"), (7, "THIN")]);
    }

    #[test]
    fn an_unknown_def_is_an_error_not_an_absent_feature() {
        let err =
            preprocess("a\n#if SHADOW\nb\n#endif\n", ShaderDefs::all(), &|_| None).unwrap_err();
        assert!(err.contains("line 2: unknown shader def SHADOW"), "{err}");
    }
}
