//! `fuzz`: placeholder.
use crate::args::Args;
pub fn run(_args: &Args) -> Result<(), String> {
    Err("fuzz: not implemented yet".into())
}
