//! `hexaglide convert` as a user runs it: the joint-space output it writes is read back by
//! forward kinematics (its axis words interpolated joint-linearly, FK at 64 points per segment)
//! and measured against the programmed path; refusals name the line.

mod common;

use common::{Scratch, hexaglide, root};

use std::path::{Path, PathBuf};
use std::process::Output;

use controller::convert::{self, Axes, Options};
use controller::program::{self, DEFAULT_TOOL_TABLE};

/// A scratch program `tag` holding `text`, removed when dropped.
fn scratch(tag: &str, text: &str) -> Scratch {
    let p = Scratch::new(tag);
    std::fs::write(&p, text).unwrap();
    p
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Segments the summary reports.
fn segments(o: &Output) -> usize {
    let e = stderr(o);
    let word = e
        .split(": ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .unwrap_or_else(|| panic!("no summary in {e}"));
    word.parse().unwrap_or_else(|_| panic!("no count in {e}"))
}

/// Converts `program` (a path) at `tol` to a file, checks the exit status and returns the
/// output text with its FK read-back.
fn convert_file(
    program: &Path,
    tol: f64,
    extra: &[&str],
) -> (String, convert::Verification, Output) {
    let out = Scratch::new(&format!(
        "{}.out.ngc",
        program.file_name().unwrap().to_string_lossy()
    ));
    let tol_s = tol.to_string();
    let mut args = vec![
        "convert",
        program.to_str().unwrap(),
        "--tolerance",
        &tol_s,
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = hexaglide(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let src = std::fs::read_to_string(program).unwrap();
    let m = machine::default_machine();
    let axes = if extra.contains(&"XYZUVW") {
        Axes::Xyzuvw
    } else {
        Axes::Xyzabc
    };
    let opt = Options {
        tolerance: tol,
        axes,
        ..Options::default()
    };
    let setup = program::setup(&m, DEFAULT_TOOL_TABLE).unwrap();
    let name = program.display().to_string();
    let v =
        convert::verify(&m, &name, &src, setup, &text, &opt, 64).unwrap_or_else(|e| panic!("{e}"));
    (text, v, o)
}

#[test]
fn every_example_stays_within_the_tolerance_and_keeps_the_feed() {
    let mut names: Vec<PathBuf> = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "ngc"))
        .collect();
    names.sort();
    assert!(names.len() >= 5);
    for p in names {
        let (text, v, o) = convert_file(&p, 0.01, &[]);
        assert!(v.max_deviation <= 0.01, "{}: {v:?}", p.display());
        assert!(
            v.max_deviation > 0.0 && v.points > 64,
            "{}: {v:?}",
            p.display()
        );
        assert!(
            (v.output_minutes - v.programmed_minutes).abs() <= 1e-8 * v.programmed_minutes,
            "{}: {v:?}",
            p.display()
        );
        assert_eq!(v.segments, segments(&o));
        assert!(stderr(&o).contains("segments/mm"));
        assert!(text.contains(&format!("(source: {})", p.display())));
        interprets_in_machine_coordinates(&text, v.segments);
    }
}

/// The output is G-code an RS274 interpreter takes as it is: every segment a straight feed in
/// inverse time, at the written slider positions even under a work offset (G54 is not zero in
/// the default machine's setup).
fn interprets_in_machine_coordinates(text: &str, segments: usize) {
    let m = machine::default_machine();
    let setup = program::setup(&m, DEFAULT_TOOL_TABLE).unwrap();
    let mut feeds = Vec::new();
    let mut inverse_time = false;
    for c in gcode::Interpreter::new("out.ngc", text, setup) {
        match c
            .unwrap_or_else(|e| panic!("the output does not interpret: {e:?}"))
            .op
        {
            gcode::Op::SetFeedMode(mode) => {
                inverse_time = mode == gcode::canon::FeedMode::InverseTime
            }
            gcode::Op::StraightFeed(p) => {
                assert!(inverse_time);
                feeds.push(p);
            }
            gcode::Op::StraightTraverse(_) | gcode::Op::ArcFeed { .. } => panic!("not a G1"),
            _ => {}
        }
    }
    assert_eq!(feeds.len(), segments);
    let first = text.lines().find(|l| l.starts_with("G53 G1 ")).unwrap();
    let words: Vec<f64> = first
        .split(' ')
        .skip(2)
        .take(6)
        .map(|w| w[1..].parse().unwrap())
        .collect();
    assert_eq!(words.len(), 6, "{first}");
    for (got, want) in feeds[0].0.iter().zip(&words) {
        assert!((got - want).abs() < 1e-9, "{first} vs {:?}", feeds[0]);
    }
}

#[test]
fn tool_change_spindle_and_coolant_reach_the_output() {
    let (text, _, _) = convert_file(&root().join("examples/cam_pocket.ngc"), 0.01, &[]);
    let body: Vec<&str> = text.lines().filter(|l| !l.starts_with('(')).collect();
    for w in ["T1", "M6", "S12000", "M3", "M8", "M9", "M30"] {
        assert!(body.contains(&w), "{w} missing");
    }
    assert!(!body.iter().any(|l| l.starts_with("G0")));
    assert!(
        body.iter()
            .filter(|l| l.starts_with("G53 G1 "))
            .all(|l| l.contains(" F"))
    );
}

#[test]
fn tighter_tolerance_more_segments() {
    let p = root().join("examples/circle_r100_f1000.ngc");
    let (_, loose, o1) = convert_file(&p, 0.05, &[]);
    let (_, tight, o2) = convert_file(&p, 0.005, &[]);
    let (n1, n2) = (segments(&o1), segments(&o2));
    // Chord error ∝ segment², so ten times tighter ≈ √10 times the segments.
    let r = n2 as f64 / n1 as f64;
    assert!((2.5..4.0).contains(&r), "{n1} → {n2}");
    assert!(loose.max_deviation <= 0.05 && tight.max_deviation <= 0.005);
    assert!(
        loose.max_deviation > 0.005,
        "the loose one uses its tolerance: {loose:?}"
    );
}

#[test]
fn helix_g91_tilts_and_tool_length_offset() {
    let p = scratch(
        "mixed.ngc",
        "G21 G90 G17 G94 G54\nT2 M6 G43 H2\nG0 X40 Y0 Z10\nG1 Z0 F600\n\
         G91 G3 X0 Y0 Z-6 I-40 J0 P2 F1200\nG90 G1 X-60 Y-40 A8 B-6 F2000\n\
         G2 X60 Y-40 I60 J0 A-8 B6\nG91 G1 X-20 Y20 Z5\nG90 G0 Z20 A0 B0\nM2\n",
    );
    let (text, v, _) = convert_file(&p, 0.01, &["--axes", "XYZUVW"]);
    assert!(v.max_deviation <= 0.01, "{v:?}");
    assert!(v.max_angle > 1e-7, "the tilts are measured: {v:?}");
    assert!(text.contains("(tool length 50 mm"));
    let g1: Vec<&str> = text.lines().filter(|l| l.starts_with("G53 G1 ")).collect();
    assert!(
        g1.iter()
            .all(|l| l.contains(" U") && l.contains(" V") && l.contains(" W"))
    );
    // The same program with no tool offset needs other slider positions.
    let bare = scratch(
        "bare.ngc",
        &std::fs::read_to_string(&p).unwrap().replace(" G43 H2", ""),
    );
    let (text2, v2, _) = convert_file(&bare, 0.01, &["--axes", "XYZUVW"]);
    assert!(v2.max_deviation <= 0.01);
    assert_ne!(
        text.lines().filter(|l| l.starts_with("G53 G1 ")).nth(3),
        text2.lines().filter(|l| l.starts_with("G53 G1 ")).nth(3)
    );
}

#[test]
fn stdout_and_verify() {
    let p = scratch("line.ngc", "G21 G90 G1 X100 F1000\nM2\n");
    let o = hexaglide(&[
        "convert",
        p.to_str().unwrap(),
        "--tolerance",
        "0.02",
        "--verify",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout.clone()).unwrap();
    assert!(out.starts_with("(hexaglide convert"));
    assert!(out.contains("(tolerance: 0.02 mm"));
    assert!(out.lines().any(|l| l == "G93"));
    assert!(stderr(&o).contains("verified by FK at"), "{}", stderr(&o));
}

#[test]
fn refuses_with_the_line() {
    let p = scratch("far.ngc", "G21 G90\nG1 X10 F500\nG1 X4000\nM2\n");
    let o = hexaglide(&["convert", p.to_str().unwrap(), "--tolerance", "0.01"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(":3:"), "{}", stderr(&o));
    assert!(stderr(&o).contains("nothing converted"));
    assert!(o.stdout.is_empty());
    let o = hexaglide(&["convert", p.to_str().unwrap(), "--tolerance", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    let o = hexaglide(&[
        "convert",
        p.to_str().unwrap(),
        "--tolerance",
        "0.01",
        "--axes",
        "XYZ",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

/// Independent of the library's read-back: the R 100 circle test's output, parsed here, its
/// segments interpolated joint-linearly and FK'd here, measured against the circle as a set
/// (radius about the G54 centre and height), with no timing or fraction bookkeeping.
#[test]
fn circle_output_stays_on_the_circle() {
    let (text, _, _) = convert_file(&root().join("examples/circle_r100_f1000.ngc"), 0.01, &[]);
    let m = machine::default_machine();
    let kin = &m.kinematics;
    let (cx, cy, cz) = (m.work_offset.x, m.work_offset.y, m.work_offset.z);
    let knots: Vec<kinematics::Joints> = text
        .lines()
        .filter(|l| l.starts_with("G53 G1 "))
        .map(|l| {
            let v: Vec<f64> = l
                .split(' ')
                .skip(2)
                .take(6)
                .map(|w| w[1..].parse().unwrap())
                .collect();
            kinematics::Joints::from_column_slice(&v)
        })
        .collect();
    let tcp = |q: &kinematics::Joints, guess: &kinematics::Pose| {
        kin.fk(q, guess).expect("FK of a written pose").pose
    };
    let on_circle = |p: &kinematics::Pose| {
        let r = (p.pos.x - cx).hypot(p.pos.y - cy);
        (r - 100.0).abs().max((p.pos.z - cz).abs())
    };
    let mut guess = kin.home_pose();
    let (mut worst, mut segments): (f64, usize) = (0.0, 0);
    for pair in knots.windows(2) {
        let a = tcp(&pair[0], &guess);
        let b = tcp(&pair[1], &a);
        guess = b;
        // Segments of the two turns: both ends on the circle (the plunge and rapids are not).
        if on_circle(&a) > 1e-5 || on_circle(&b) > 1e-5 {
            continue;
        }
        segments += 1;
        let mut g = a;
        for k in 1..32 {
            let s = k as f64 / 32.0;
            g = tcp(&(pair[0] + (pair[1] - pair[0]) * s), &g);
            worst = worst.max(on_circle(&g));
        }
    }
    assert!(segments > 400, "{segments} segments on the circle");
    assert!(worst <= 0.01, "{worst} mm off the circle");
    assert!(worst > 0.002, "the tolerance is used: {worst}");
}
