//! A whole program through the whole chain in-process — interpreter, planner, protocol bytes,
//! MCU core, plant — measured as the source paper measures its machine: the ISO 230-4 radial
//! deviation of a circle and the contour error of straight lines.

mod common;

use controller::evaluate::Sample;
use controller::job;

/// Runs `text` on the simulated default machine; returns the executed TCP path and outcome.
fn machine_program(text: &str) -> (Vec<Sample>, job::Outcome) {
    let (exec, o) = common::run_program(text, true, |_, _| {});
    assert!(o.completed, "{o:?}");
    (exec, o)
}

#[test]
fn circle_r100_at_f1000_has_a_radial_deviation_within_5_um() {
    // G54 puts the work origin at machine (0, 30, −530): the circle's centre.
    let (exec, o) =
        machine_program("G21 G90 G17 G54 G61\nG0 X100 Y0 Z0\nG3 X100 Y0 I-100 J0 F1000\nM2\n");
    // The circle starts where the rapid comes to rest, (100, 30, −530): take everything after.
    let start = exec
        .iter()
        .position(|s| (s.p[0] - 100.0).hypot(s.p[1] - 30.0).hypot(s.p[2] + 530.0) < 0.002)
        .expect("the rapid reaches the circle");
    let on_circle: Vec<f64> = exec[start..]
        .iter()
        .map(|s| s.p[0].hypot(s.p[1] - 30.0))
        .collect();
    assert!(
        on_circle.len() > 1000,
        "{} samples on the circle",
        on_circle.len()
    );
    let max = on_circle.iter().copied().fold(f64::MIN, f64::max);
    let min = on_circle.iter().copied().fold(f64::MAX, f64::min);
    let f_um = (max - min) * 1000.0;
    eprintln!(
        "radial deviation F = {f_um:.2} µm over {} samples; contour max {:.2} µm",
        on_circle.len(),
        o.contour_error_max_um
    );
    assert!(f_um <= 5.0, "radial deviation {f_um:.2} µm");
    assert!(o.contour_error_max_um <= 5.0);
}

#[test]
fn straight_lines_of_several_step_sizes_stay_within_5_um() {
    let (_, o) = machine_program(
        "G21 G90 G54 G64 P0.01\nG0 X-100 Y-50 Z0\nG1 X-99 F600\nG1 X-89\nG1 X-39 F2000\nG1 X61 Y50 F3000\nG61 G1 X100\nM2\n",
    );
    eprintln!(
        "lines: contour max {:.2} µm, RMS {:.2} µm",
        o.contour_error_max_um, o.contour_error_rms_um
    );
    assert!(o.contour_error_max_um <= 5.0, "{o:?}");
}
