//! Shared helpers of the planner tests: one function calls the API (notes-style.md §2.7).
#![allow(dead_code)]

use kinematics::{Hexaglide, Pose, Tool};
use planner::{Config, Corner, Feed, Limits, Move, MoveKind, Plan, VerifyReport};

/// Default machine's home TCP pose.
pub const HOME: Pose = Pose::new(0.0, 0.0, -560.0, 0.0, 0.0, 0.0);

/// mm/deg pose helper.
pub fn p(x: f64, y: f64, z: f64, a: f64, b: f64, c: f64) -> Pose {
    Pose::from_mm_deg([x, y, z, a, b, c])
}

pub fn g1(end: Pose, f: f64, line: u32) -> Move {
    Move::line(end, f, line)
}

pub fn g64(m: Move, tol: f64, q: f64) -> Move {
    m.with_corner(Corner::Blend {
        tolerance: Some(tol),
        merge: q,
    })
}

pub fn g61(m: Move) -> Move {
    m.with_corner(Corner::ExactStop)
}

pub fn arc(end: Pose, centre: [f64; 3], ccw: bool, turns: u32, f: f64, line: u32) -> Move {
    let n = if ccw { 1.0 } else { -1.0 };
    Move {
        kind: MoveKind::Arc {
            end,
            centre: kinematics::Vec3::new(centre[0], centre[1], centre[2]),
            normal: kinematics::Vec3::new(0.0, 0.0, n),
            turns,
        },
        feed: Feed::PerMinute(f),
        corner: Corner::Blend {
            tolerance: None,
            merge: 0.0,
        },
        line,
    }
}

/// Plans and verifies `moves` on the default machine from `start`.
pub fn run_from(start: Pose, moves: &[Move]) -> (Plan, VerifyReport) {
    let m = Hexaglide::default_machine();
    let lim = Limits::default();
    let cfg = Config::default();
    let plan = planner::plan(&m, Tool::NONE, start, moves, &lim, &cfg).expect("plans");
    let rep = planner::verify_plan(
        &m,
        Tool::NONE,
        start,
        moves,
        &plan.knots,
        &lim,
        cfg.servo_period,
    );
    (plan, rep)
}

pub fn run(moves: &[Move]) -> (Plan, VerifyReport) {
    run_from(HOME, moves)
}

/// One line of figures, for failure messages and `--nocapture` runs.
pub fn figures(name: &str, plan: &Plan, rep: &VerifyReport) -> String {
    let s = &plan.stats;
    format!(
        "{name}: T {:.4} s, bound {:.4} s, eff {:.4}, jerk-aware bound {:.4} s (ceiling {:.4}), derated {:.4} s (×{:.3}), dev {:.2e} mm, feed {:.6}, v {:.6}, a {:.6}, j {:.4}, cart a {:.4} j {:.4}, repairs {}, unrepaired {}, fk fails {}",
        s.duration_s,
        s.bound_s,
        s.efficiency(),
        s.bound_jerk_s,
        s.jerk_ceiling(),
        s.derated_cartesian_s(),
        s.derated_cartesian_s() / s.duration_s,
        rep.max_path_deviation_mm,
        rep.max_feed_ratio,
        rep.max_joint_velocity_ratio,
        rep.max_joint_accel_ratio,
        rep.max_joint_jerk_ratio,
        rep.max_cart_accel_ratio,
        rep.max_cart_jerk_ratio,
        s.repairs,
        s.unrepaired,
        rep.fk_failures,
    )
}

/// Every limit held and the path stayed within `tol` mm.
pub fn assert_clean(name: &str, plan: &Plan, rep: &VerifyReport, tol: f64) {
    let f = figures(name, plan, rep);
    println!("{f}");
    assert!(rep.samples > 10, "{f}");
    assert_eq!(rep.fk_failures, 0, "{f}");
    assert!(rep.max_feed_ratio <= 1.0 + 1e-6, "feed: {f}");
    assert!(rep.max_cart_accel_ratio <= 1.0 + 1e-6, "cart accel: {f}");
    assert!(rep.max_joint_velocity_ratio <= 1.0 + 1e-6, "joint v: {f}");
    assert!(rep.max_joint_accel_ratio <= 1.0 + 1e-6, "joint a: {f}");
    assert!(rep.max_joint_jerk_ratio <= 1.01, "joint j: {f}");
    assert_eq!(plan.stats.unrepaired, 0, "unrepaired: {f}");
    assert!(rep.max_path_deviation_mm <= tol, "deviation: {f}");
    // T*₂ ≤ the jerk-aware bound ≤ any plan within the jerk limits, this one included.
    assert!(
        plan.stats.bound_s <= plan.stats.bound_jerk_s * (1.0 + 1e-9),
        "bound: {f}"
    );
    assert!(
        plan.stats.bound_jerk_s <= plan.stats.duration_s * (1.0 + 1e-9),
        "jerk-aware bound: {f}"
    );
}

/// The plan takes at least `optimum` (s) and at most `factor` times it.
pub fn assert_within(name: &str, plan: &Plan, rep: &VerifyReport, optimum: f64, factor: f64) {
    let d = plan.stats.duration_s;
    assert!(
        optimum <= d && d <= factor * optimum,
        "{d} s against the S-curves' {optimum} s; {}",
        figures(name, plan, rep)
    );
}
