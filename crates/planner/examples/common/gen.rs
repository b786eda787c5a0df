// Program generators shared by the benchmark and the throughput/memory examples (included with
// `include!`, so each target stays one file).

/// Move `i` of a dense CAM program: 0.4 mm chords of a slow spiral-like wave inside the
/// default machine's envelope, G64 P0.01, F3000; endless (i wraps).
#[allow(dead_code)]
fn cam_move(i: u64) -> planner::Move {
    let k = (i % 20_000) as f64;
    let t = k * 0.004; // 0.4 mm chords at radius ~100 (slowly varying)
    let r = 60.0 + 20.0 * (t * 0.37).sin();
    let x = r * t.cos();
    let y = r * t.sin();
    let z = -560.0 + 5.0 * (t * 0.11).sin();
    let pose = kinematics::Pose::new(x, y, z, 0.0, 0.0, 0.0);
    planner::Move::line(pose, 3000.0, (i + 1) as u32).with_corner(planner::Corner::Blend {
        tolerance: Some(0.01),
        merge: 0.0,
    })
}

/// Move `i` of a program of long lines: 80–150 mm moves between corners of a star, F6000.
#[allow(dead_code)]
fn long_move(i: u64) -> planner::Move {
    let a = (i % 7) as f64 * 2.0 * std::f64::consts::TAU / 7.0;
    let r = 150.0;
    let pose = kinematics::Pose::new(r * a.cos(), r * a.sin() * 0.8, -560.0, 0.0, 0.0, 0.0);
    planner::Move::line(pose, 6000.0, (i + 1) as u32)
}
