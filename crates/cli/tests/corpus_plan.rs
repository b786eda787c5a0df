//! The planner on real CAM programs of the shared corpus (`../shared/corpus`, read at test
//! time, never copied): each is planned by `hexaglide plan --json`, which verifies the output
//! at the servo period (FK of every sample), and must hold every limit and stay within its
//! `G64` tolerance. A floor under each efficiency guards the measured figures against
//! regressions. Skips with a notice where the corpus is absent; under CI that is a failure.
//! `cargo test -p cli --test corpus_plan -- --nocapture` prints the figures.

mod common;

use common::{corpus, hexaglide, num, with_program_end};

/// (program, path tolerance in mm — `G64 P` (+ Q) or the machine's default 0.01 —,
/// efficiency floor a little under what was measured).
const PROGRAMS: &[(&str, f64, f64)] = &[
    ("cncjs/jsdc.gcode", 0.01, 0.85),
    ("bcnc/sample.gcode", 0.01, 0.76),
    ("camotics/examples/scorpion/scorpion.nc", 0.01, 0.80),
    ("camotics/examples/locket/engrave.ngc", 0.01, 0.42),
    ("pygcode/linuxcnc/Heart.tap", 0.01, 0.86),
    ("gcode-rs/_dxf2gcode_join.ngc", 0.01, 0.92),
    ("led_floor/6mm/1024_block_14bit.nc", 0.01, 0.90),
    ("freecad/PathTests/test_linuxcnc_metric_ref.ngc", 0.01, 0.92),
    // Arcs joined to arcs and lines, tangent to CAM rounding or not: quintic blends.
    ("tinyg/birthday.nc", 0.01, 0.92),
    ("ugs/test_files/arc_rword_test.gcode", 0.01, 0.92),
    // Arcs with 0.3 µm lines and arcs between them (cut out by the blends around them).
    ("pygcode/linuxcnc/Alien.tap", 0.01, 0.93),
    // G64 P0.1 Q0.01 (mm): merged CAM points, then blended or fitted.
    ("linuxcnc-tp-nc_files/performance/LHchips4.ngc", 0.11, 0.31),
];

#[test]
fn corpus_cam_programs_hold_every_limit_within_their_tolerance() {
    let Some(dir) = corpus() else {
        return;
    };
    let mut failures = Vec::new();
    for &(name, tol, floor) in PROGRAMS {
        let file = with_program_end(&dir, name).expect("corpus program readable");
        let out = hexaglide(&["plan", file.to_str().unwrap(), "--json"]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{name}: {stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json = stdout.lines().last().unwrap_or("");
        let v: serde_json::Value = serde_json::from_str(json).expect("one JSON object");
        let eff = num(&v, "efficiency");
        eprintln!(
            "{name}: {:.1} s, bound {:.1} s, efficiency {eff:.3}, jerk-aware bound {:.1} s (ceiling {:.3}), deviation {:.4} mm, v {:.3} a {:.3} j {:.3}, {:.0} blocks in {:.2} s",
            num(&v, "duration_s"),
            num(&v, "bound_s"),
            num(&v, "bound_jerk_s"),
            num(&v, "jerk_ceiling"),
            num(&v, "max_path_deviation_mm"),
            num(&v, "max_joint_velocity_ratio"),
            num(&v, "max_joint_accel_ratio"),
            num(&v, "max_joint_jerk_ratio"),
            num(&v, "blocks"),
            num(&v, "planning_s"),
        );
        let checks = [
            ("fk failures", num(&v, "fk_failures"), 0.0),
            ("feed", num(&v, "max_feed_ratio"), 1.0 + 1e-6),
            (
                "joint velocity",
                num(&v, "max_joint_velocity_ratio"),
                1.0 + 1e-6,
            ),
            (
                "joint acceleration",
                num(&v, "max_joint_accel_ratio"),
                1.0 + 1e-6,
            ),
            (
                "cartesian acceleration",
                num(&v, "max_cart_accel_ratio"),
                1.0 + 1e-6,
            ),
            ("joint jerk", num(&v, "max_joint_jerk_ratio"), 1.01),
            ("unrepaired knots", num(&v, "unrepaired"), 0.0),
            ("path deviation", num(&v, "max_path_deviation_mm"), tol),
        ];
        for (what, got, limit) in checks {
            if got > limit {
                failures.push(format!("{name}: {what} {got} > {limit}"));
            }
        }
        // T*₂ ≤ the jerk-aware bound ≤ any plan within the jerk limits, this one included.
        let (bound, bound_jerk) = (num(&v, "bound_s"), num(&v, "bound_jerk_s"));
        if bound > bound_jerk * (1.0 + 1e-9) || bound_jerk > num(&v, "duration_s") * (1.0 + 1e-9) {
            failures.push(format!(
                "{name}: bounds {bound} s, {bound_jerk} s out of order with the plan's {} s",
                num(&v, "duration_s")
            ));
        }
        if eff < floor {
            failures.push(format!("{name}: efficiency {eff:.3} < {floor}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
