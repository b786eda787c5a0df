//! Text checks over the workspace's sources (notes-style.md §1 and §2.1).

mod common;

use common::root;

use std::path::{Path, PathBuf};

/// Every `.rs` file under `crates/*/src`, skipping build output and fuzz targets' artifacts.
fn sources() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        for e in rd.flatten() {
            let p = e.path();
            let name = e.file_name();
            if p.is_dir() {
                if name != "target" && name != "corpus" && name != "artifacts" {
                    walk(&p, out);
                }
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    for e in std::fs::read_dir(root().join("crates")).unwrap().flatten() {
        walk(&e.path().join("src"), &mut out);
    }
    out.sort();
    out
}

fn rel(p: &Path) -> String {
    p.strip_prefix(root()).unwrap().display().to_string()
}

#[test]
fn every_module_says_what_it_owns() {
    let missing: Vec<String> = sources()
        .into_iter()
        .filter(|p| {
            let text = std::fs::read_to_string(p).unwrap();
            !text.trim_start().starts_with("//!")
        })
        .map(|p| rel(&p))
        .collect();
    assert!(
        missing.is_empty(),
        "modules without a `//!` header: {missing:#?}"
    );
}

#[test]
fn degrees_are_converted_only_at_the_edge() {
    // Invariant 8: radians inside. Conversions live in kinematics' units.rs and in the G-code
    // expression evaluator (RS274's SIN takes degrees).
    let allowed =
        |r: &str| r == "crates/kinematics/src/units.rs" || r.starts_with("crates/gcode/src/");
    let mut bad = Vec::new();
    for p in sources() {
        let r = rel(&p);
        if allowed(&r) {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            if code.contains("to_radians(")
                || code.contains("to_degrees(")
                || code.contains("/ 180.0")
            {
                bad.push(format!("{r}:{}: {}", n + 1, line.trim()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "degree conversions outside units.rs: {bad:#?}"
    );
}

#[test]
fn the_mcu_has_no_heap() {
    for p in sources() {
        let r = rel(&p);
        if r.starts_with("crates/mcu/") || r.starts_with("crates/protocol/") {
            let text = std::fs::read_to_string(&p).unwrap();
            assert!(!text.contains("extern crate alloc"), "{r} uses the heap");
            assert!(!text.contains("extern crate std"), "{r} uses std");
        }
    }
}
