//! Architecture invariants checked by machine (notes-style.md §1): which crates may never reach
//! which, and which crates may use the binary-only libraries.

mod common;

use common::root;

use std::collections::BTreeSet;
use std::process::Command;

/// (crate, depth: 0 = all it reaches, 1 = direct deps, crates it must never reach).
const NEVER: &[(&str, u32, &[&str])] = &[
    (
        "gcode",
        0,
        &["kinematics", "machine", "planner", "protocol"],
    ),
    (
        "mcu",
        0,
        &["kinematics", "machine", "planner", "gcode", "std"],
    ),
    ("protocol", 0, &["kinematics", "machine", "mcu"]),
    ("sim", 0, &["controller", "planner", "gcode"]),
    ("controller", 1, &["mcu"]),
    ("kinematics", 0, &["serde", "toml", "machine"]),
    (
        "planner",
        0,
        &["machine", "protocol", "mcu", "sim", "controller"],
    ),
    // The web front end drives the controller; it never plans or talks to MCU code itself.
    ("web", 1, &["mcu", "planner", "calibrate"]),
    (
        "calibrate",
        0,
        &["planner", "gcode", "controller", "sim", "mcu"],
    ),
];

/// Libraries only the binary (and the web front end) may use.
const BINARY_ONLY: &[&str] = &["clap", "miette", "anyhow", "indicatif"];
const BINARY_CRATES: &[&str] = &["cli", "web"];

fn members() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root().join("crates"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("Cargo.toml").exists())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The crates `krate` depends on (normal dependencies), to `depth` (0 = all).
fn deps(krate: &str, depth: u32) -> BTreeSet<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root()).args([
        "tree",
        "-p",
        krate,
        "-e",
        "normal",
        "--prefix",
        "none",
        "--format",
        "{lib}",
        "--offline",
    ]);
    if depth > 0 {
        cmd.args(["--depth", &depth.to_string()]);
    }
    let out = cmd.output().expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree -p {krate}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.trim().trim_end_matches(" (*)").to_string())
        .filter(|l| !l.is_empty())
        .collect()
}

#[test]
fn dependency_direction() {
    let members = members();
    let mut checked = 0;
    for &(krate, depth, never) in NEVER {
        if !members.iter().any(|m| m == krate) {
            println!("architecture: crate `{krate}` does not exist yet; its row is not checked");
            continue;
        }
        let d = deps(krate, depth);
        for n in never {
            assert!(
                !d.contains(*n),
                "`{krate}` must not depend on `{n}`; it reaches: {d:?}"
            );
        }
        checked += 1;
    }
    assert!(checked >= 3, "the core crates exist");
}

#[test]
fn binary_only_libraries_stay_in_the_binary() {
    for krate in members() {
        if BINARY_CRATES.contains(&krate.as_str()) {
            continue;
        }
        let d = deps(&krate, 0);
        for lib in BINARY_ONLY {
            assert!(
                !d.contains(*lib),
                "`{krate}` reaches `{lib}`, which only {BINARY_CRATES:?} may use"
            );
        }
        if krate != "web" {
            assert!(!d.contains("axum"), "`{krate}` reaches axum");
        }
    }
}
