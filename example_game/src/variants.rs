//! `example_game variants`: enumerates the shader variants the renderer can request
//! (`antumbra::render::variants::reachable`) and validates each with naga under lavapipe's and
//! a downlevel adapter's capabilities (no GPU needed).
//!
//! Consumes nothing; produces exactly one stdout line, `variants reachable=N validated=N`
//! (distinct reachable variants, and how many validated with both sets), the first failures
//! on stderr, and an error (exit status 1) when validated < reachable.

use antumbra::render::variants::{Report, validate_reachable};

pub fn run() -> Result<(), String> {
    let report = validate_reachable();
    for e in &report.errors {
        eprintln!("{e}");
    }
    println!("{}", outcome(&report)?);
    Ok(())
}

/// The line to print, or the error when some variant failed (the line is in the error too).
fn outcome(report: &Report) -> Result<String, String> {
    let line = report.line();
    if report.validated < report.reachable {
        Err(format!(
            "{line}: {} variants failed naga validation",
            report.reachable - report.validated
        ))
    } else {
        Ok(line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_has_the_documented_format_and_a_failure_is_an_error() {
        let ok = Report {
            reachable: 12,
            validated: 12,
            errors: vec![],
            compose_time: Default::default(),
            validate_time: Default::default(),
        };
        assert_eq!(outcome(&ok).unwrap(), "variants reachable=12 validated=12");
        let bad = Report {
            reachable: 12,
            validated: 11,
            errors: vec!["x".into()],
            compose_time: Default::default(),
            validate_time: Default::default(),
        };
        let err = outcome(&bad).unwrap_err();
        assert!(
            err.starts_with("variants reachable=12 validated=11: 1 variants"),
            "{err}"
        );
    }
}
