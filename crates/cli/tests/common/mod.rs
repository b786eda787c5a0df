//! Shared by the CLI's test binaries: the workspace root and running the built `hexaglide`.
#![allow(dead_code)] // each test binary uses a different subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[path = "../../src/scratch.rs"]
mod scratch;
pub use scratch::Scratch;

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// Runs `hexaglide ARGS` from the workspace root and waits for it.
pub fn hexaglide(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hexaglide"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A path named `name` in a scratch folder removed when the result is dropped.
pub fn tmp(name: &str) -> Scratch {
    Scratch::new(name)
}

/// Corpus program `name` of `dir` copied to a scratch file with a program end appended
/// (corpus files often end without one, which the preflight requires); None where unreadable.
pub fn with_program_end(dir: &Path, name: &str) -> Option<Scratch> {
    let text = std::fs::read_to_string(dir.join(name)).ok()?;
    let file = tmp(&name.replace(['/', ' '], "_"));
    std::fs::write(&file, format!("{text}\nM2\n")).unwrap();
    Some(file)
}

/// The shared corpus beside the checkout (`../shared/corpus`), or None with a notice where it
/// is absent; under CI its absence is a failure.
pub fn corpus() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/corpus");
    if dir.join("MANIFEST.tsv").is_file() {
        return Some(dir);
    }
    if std::env::var_os("CI").is_some() {
        panic!("corpus not found at {} (required under CI)", dir.display());
    }
    eprintln!("notice: corpus not found at {}; skipping", dir.display());
    None
}

/// A number in a JSON report (panics naming the key).
pub fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}
