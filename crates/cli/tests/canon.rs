//! `hexaglide canon` as a user runs it: the `rs274 -g` transcript on stdout, and an error at
//! its line and column with exit status 2.

mod common;

use std::process::{Command, Output};

fn canon(name: &str, text: &str) -> Output {
    let path = common::Scratch::new(name);
    std::fs::write(&path, text).unwrap();
    Command::new(env!("CARGO_BIN_EXE_hexaglide"))
        .arg("canon")
        .arg(&path)
        .output()
        .expect("runs")
}

#[test]
fn prints_the_transcript() {
    let o = canon("ok.ngc", "G21 G90\nG0 X1 Y2\nG1 Z-1 F100\nM2\n");
    assert!(o.status.success());
    let out = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    // rs274's preamble, the `%5d` counter, the N field and `%.4f` numbers.
    assert_eq!(lines[0], "    1 N..... USE_LENGTH_UNITS(CANON_UNITS_MM)");
    assert!(
        lines.contains(
            &"    8 N..... STRAIGHT_TRAVERSE(1.0000, 2.0000, 0.0000, 0.0000, 0.0000, 0.0000)"
        ),
        "{out}"
    );
    assert!(
        lines.contains(&"    9 N..... SET_FEED_RATE(100.0000)"),
        "{out}"
    );
    assert!(
        lines.contains(
            &"   10 N..... STRAIGHT_FEED(1.0000, 2.0000, -1.0000, 0.0000, 0.0000, 0.0000)"
        ),
        "{out}"
    );
    assert!(out.contains("PROGRAM_END()"), "{out}");
}

#[test]
fn an_error_names_its_line_and_column() {
    let o = canon("bad.ngc", "G21\nG1 X[1+] F100\nM2\n");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.ngc:2:8"), "{err}");
    assert!(err.contains("G1 X[1+] F100"), "{err}");
    // Nothing after the failing line is executed.
    assert!(!String::from_utf8_lossy(&o.stdout).contains("STRAIGHT_FEED"));
}

#[test]
fn cutter_compensation_offsets_the_path() {
    // G41.1 D0.2: a 0.1 in radius on the left; the convex corner at (1, 1)
    // is rounded with an arc about it (rs274 2.9 prints the same calls).
    let text = "G20 F10\nG0 X0 Y0\nG41.1 D0.2 G1 X1 Y0\nG1 X1 Y1\nG1 X2 Y1\nG40 G1 X3 Y1\nM2\n";
    let o = canon("comp.ngc", text);
    assert!(o.status.success());
    let out = String::from_utf8(o.stdout).unwrap();
    let calls: Vec<&str> = out.lines().map(|l| &l[13..]).collect();
    assert_eq!(
        calls[10..15],
        [
            "STRAIGHT_FEED(0.9000, 0.1000, 0.0000, 0.0000, 0.0000, 0.0000)",
            "STRAIGHT_FEED(0.9000, 1.0000, 0.0000, 0.0000, 0.0000, 0.0000)",
            "ARC_FEED(1.0000, 1.1000, 1.0000, 1.0000, -1, 0.0000, 0.0000, 0.0000, 0.0000)",
            "STRAIGHT_FEED(2.0000, 1.1000, 0.0000, 0.0000, 0.0000, 0.0000)",
            "COMMENT(\"interpreter: cutter radius compensation off\")",
        ],
        "{out}"
    );
}

#[test]
fn cutter_compensation_gouge_fails_on_its_line() {
    // The tool (0.25 in radius) cannot go down the 0.1 in step: the move held
    // back for the corner is never printed, as in rs274.
    let o = canon(
        "gouge.ngc",
        "G20 F10\nG0 X0 Y0\nG41.1 D0.5 G1 X1 Y0\nG1 X1 Y0.1\nG1 X0\nM2\n",
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("gouge.ngc:5:1"), "{err}");
    assert!(err.contains("without gouging"), "{err}");
    assert!(!String::from_utf8_lossy(&o.stdout).contains("STRAIGHT_FEED(1.0000"));
}
