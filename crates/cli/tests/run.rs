//! `hexaglide run` and `hexaglide check` end to end on the simulator: every example completes
//! without a fault within the accuracy targets, and bad programs are refused at the right line
//! before anything moves.

mod common;

use common::{hexaglide, num, root, tmp};

use std::process::Command;

/// Runs an example with `--report` and returns the report.
fn run_example(name: &str) -> serde_json::Value {
    let report = tmp(&format!("{name}.json"));
    let o = hexaglide(&[
        "run",
        &format!("examples/{name}.ngc"),
        "--quiet",
        "--report",
        report.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{name}: {stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("completed"), "{stdout}");
    serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap()
}

#[test]
fn every_example_completes_without_a_fault() {
    let mut names: Vec<String> = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".ngc"))
        .map(|n| n.trim_end_matches(".ngc").to_string())
        .collect();
    names.sort();
    assert!(names.len() >= 8, "{names:?}");
    for name in &names {
        let r = run_example(name);
        assert_eq!(r["completed"], true, "{name}: {r}");
        assert_eq!(r["faults"].as_array().unwrap().len(), 0, "{name}: {r}");
        assert!(num(&r, "cycle_time_s") > 0.0, "{name}");
        assert!(
            num(&r, "joint_velocity_utilisation") <= 1.0 + 1e-6,
            "{name}: {r}"
        );
        for fe in r["following_error_max_um"].as_array().unwrap() {
            assert!(fe.as_f64().unwrap() < 100.0, "{name}: {r}");
        }
        eprintln!(
            "{name}: cycle {:.2} s, contour max {:.2} µm rms {:.2} µm",
            num(&r, "cycle_time_s"),
            num(&r, "contour_error_max_um"),
            num(&r, "contour_error_rms_um")
        );
    }
}

#[test]
fn straight_lines_and_slow_circles_stay_within_five_micrometres() {
    for name in ["lines", "circle_r100_f1000"] {
        let r = run_example(name);
        assert!(num(&r, "contour_error_max_um") <= 5.0, "{name}: {r}");
    }
}

#[test]
fn bad_programs_are_refused_at_their_line_before_motion() {
    let cases = [
        (
            "unreachable.ngc",
            "G21 G90 G54\nG0 Z10\nG1 X0 Y0 Z-500 F1000\n",
            3,
            "cannot reach",
        ),
        (
            "travel.ngc",
            "G21 G90 G54\nG0 Z10\nG1 X480 F1000\nM2\n",
            3,
            "outside its travel",
        ),
        (
            "unsupported.ngc",
            "G21 G90 G54\nG0 Z10\nG38.2 Z-5 F100\nM2\n",
            3,
            "unsupported",
        ),
        ("syntax.ngc", "G21 G90 G54\nG1 X[1 + ] F100\nM2\n", 2, ""),
    ];
    for (file, text, line, what) in cases {
        let path = tmp(file);
        std::fs::write(&path, text).unwrap();
        for cmd in ["check", "run"] {
            let o = hexaglide(
                &[cmd, path.to_str().unwrap(), "--quiet"][..if cmd == "run" { 3 } else { 2 }],
            );
            assert_eq!(o.status.code(), Some(1), "{cmd} {file}");
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                err.contains(&format!("{file}:{line}:")),
                "{cmd} {file}: {err}"
            );
            assert!(err.contains(what), "{cmd} {file}: {err}");
            assert!(
                !String::from_utf8_lossy(&o.stdout).contains("completed"),
                "{cmd} {file} moved"
            );
        }
    }
}

#[test]
fn a_pulled_cable_stops_the_run_with_a_fault() {
    let report = tmp("disconnect.json");
    let o = hexaglide(&[
        "run",
        "examples/circle_r100_f5000.ngc",
        "--quiet",
        "--fault-disconnect-at",
        "2.0",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["completed"], false);
    assert!(!r["faults"].as_array().unwrap().is_empty(), "{r}");
}

#[test]
fn ctrl_c_holds_on_the_path_then_aborts() {
    let report = tmp("interrupt.json");
    let child = Command::new(env!("CARGO_BIN_EXE_hexaglide"))
        .current_dir(root())
        .args([
            "run",
            "examples/circle_r100_f1000.ngc",
            "--quiet",
            "--realtime",
            "--report",
            report.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // In real time the program takes 78 s; interrupt it while it cuts.
    std::thread::sleep(std::time::Duration::from_secs(3));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["completed"], false);
    let faults = r["faults"].to_string();
    assert!(faults.contains("aborted"), "{faults}");
    // The stop followed the programmed path.
    assert!(num(&r, "contour_error_max_um") <= 10.0, "{r}");
    assert!(num(&r, "cycle_time_s") < 20.0, "{r}");
}
