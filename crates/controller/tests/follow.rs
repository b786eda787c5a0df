//! Following a joint trajectory: every axis tracks a smooth move with a
//! bounded following error, ends on its last knot, and the MCU executes
//! every segment once.

mod common;

use common::*;
use protocol::State;
use sim::SimConfig;

#[test]
fn follows_a_joint_trajectory_with_bounded_error() {
    let cfg = SimConfig::default();
    // 150 mm strokes, one or two cycles in 2 s: peak 424 mm/s, 1330 mm/s².
    let (m, segs) = moves(&cfg, 150.0, 2.0, 1);
    let mut s = session(cfg.clone(), sim::LinkFaults::NONE, 1);
    s.link_mut().rig_mut().record_trace();
    let report = s.run_job(&segs, 10_000_000, |_| {}).expect("job");
    assert_eq!(
        (report.mcu_received, report.mcu_executed),
        (segs.len() as u32, segs.len() as u32)
    );
    let rig = s.link().rig();
    let trace = rig.trace();
    let running: Vec<_> = trace.iter().filter(|r| r.state == State::Running).collect();
    assert!(
        running.len() as f64 >= 2.0 * cfg.servo_hz as f64 * 0.99,
        "ran {} ticks",
        running.len()
    );
    let mut worst_ferror = 0i32;
    let mut worst_path_um = 0.0f64;
    for r in &running {
        for i in 0..cfg.axes {
            worst_ferror = worst_ferror.max((r.commanded[i] - r.encoder[i]).abs());
        }
        // Measured positions against the analytic path at the trajectory
        // time: following error plus the Hermite interpolation error.
        let t = r.traj_time as f64 * 1e-6;
        let err = (0..cfg.axes)
            .map(|i| (r.encoder[i] as f64 * 1e-3 - m.position_mm(i, t)).abs())
            .fold(0.0, f64::max);
        worst_path_um = worst_path_um.max(err * 1000.0);
    }
    eprintln!(
        "worst following error {worst_ferror} counts, worst tracking error {worst_path_um:.1} µm"
    );
    assert!(worst_ferror <= 10, "following error {worst_ferror} counts");
    assert!(
        worst_path_um <= 15.0,
        "tracking error {worst_path_um:.1} µm"
    );
    // Ends where the trajectory ends, drives off, DACs at mid-scale.
    assert_eq!(rig.core().state(), State::Idle);
    for i in 0..cfg.axes {
        let end = (m.position_mm(i, 2.0) * 1000.0).round() as i32;
        assert!(
            (rig.core().position(i) - end).abs() <= 3,
            "axis {i} ends at {} not {end}",
            rig.core().position(i)
        );
        assert_eq!(rig.board().dac[i], mcu::DacCode::MID);
    }
    assert!(!rig.board().enabled);
}

/// Friction, a constant disturbance, velocity noise and an op-amp offset at
/// the drives: the integrator absorbs them and the error stays bounded.
#[test]
fn follows_despite_friction_disturbance_noise_and_offset() {
    let mut cfg = SimConfig::default();
    for (i, o) in cfg.options.iter_mut().enumerate() {
        o.friction_mm_s = 2.0;
        o.disturbance_mm_s = if i % 2 == 0 { 3.0 } else { -3.0 };
        o.velocity_noise_mm_s = 0.5;
        o.offset_volts = 0.02; // 1.2 mm/s of drift at "0 V"
    }
    let (_, segs) = moves(&cfg, 150.0, 2.0, 1);
    let mut s = session(cfg.clone(), sim::LinkFaults::NONE, 3);
    s.link_mut().rig_mut().record_trace();
    s.run_job(&segs, 10_000_000, |_| {}).expect("job");
    let trace = s.link().rig().trace();
    let worst = trace
        .iter()
        .filter(|r| r.state == State::Running)
        .flat_map(|r| (0..6).map(move |i| (r.commanded[i] - r.encoder[i]).abs()))
        .max()
        .unwrap_or(i32::MAX);
    eprintln!("with friction, disturbance, noise and offset: worst following error {worst} counts");
    // The loop is stiff at kp = 100/s: a velocity error δv settles at
    // e = δv/kp before the integrator removes it; friction flipping sign at a
    // reversal plus the disturbance is δv ≤ 2·2 + 3 mm/s → e ≤ 70 counts.
    assert!(worst <= 70, "following error {worst} counts");
}
