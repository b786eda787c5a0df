//! Planner properties: determinism, streaming with bounded memory, errors that name the line
//! and the limit, another `Kinematics`, and random polylines that never break a limit.

mod common;
use common::*;
use kinematics::{Cartesian, Hexaglide, Pose, Tool};
use planner::{Config, Corner, Feed, Limits, Move, MoveKind, PlanError, Planner};
use proptest::prelude::*;

fn zigzag(n: u32) -> Vec<Move> {
    (1..=n)
        .map(|i| {
            let x = -100.0 + 200.0 * ((i % 40) as f64 / 40.0);
            let y = if i % 2 == 0 { 20.0 } else { -20.0 };
            g64(
                g1(
                    p(x, y, -560.0 + (i % 7) as f64, 0.0, 0.0, (i % 5) as f64),
                    4000.0,
                    i,
                ),
                0.02,
                0.0,
            )
        })
        .collect()
}

#[test]
fn planning_twice_gives_bit_identical_knots() {
    let moves = zigzag(120);
    let (a, _) = run(&moves);
    let (b, _) = run(&moves);
    assert_eq!(a.knots.len(), b.knots.len());
    for (x, y) in a.knots.iter().zip(&b.knots) {
        assert_eq!(x.t.to_bits(), y.t.to_bits());
        for j in 0..6 {
            assert_eq!(x.q[j].to_bits(), y.q[j].to_bits());
            assert_eq!(x.qd[j].to_bits(), y.qd[j].to_bits());
        }
    }
}

#[test]
fn streams_with_bounded_memory_and_early_first_knot() {
    let m = Hexaglide::default_machine();
    let mut pl = Planner::new(&m, Tool::NONE, HOME, Limits::default(), Config::default()).unwrap();
    let moves = zigzag(3000);
    let mut first = None;
    let mut peak = (0, 0, 0);
    for (i, mv) in moves.iter().enumerate() {
        pl.push(mv).unwrap();
        if first.is_none() && pl.ready() > 0 {
            first = Some(i);
        }
        while pl.pop().is_some() {}
        let (s, g, r, _) = pl.buffered();
        peak = (peak.0.max(s), peak.1.max(g), peak.2.max(r));
    }
    pl.finish().unwrap();
    let first = first.expect("knots before finish");
    assert!(first < 10, "first knot after {first} of 3000 moves");
    // One window: ≤ max_window_points grid points plus what the filter still needs.
    assert!(
        peak.1 <= Config::default().max_window_points + 600,
        "grid {peak:?}"
    );
    assert!(peak.0 < 200 && peak.2 < 20_000, "{peak:?}");
}

#[test]
fn leaving_the_workspace_names_the_line_and_the_arm() {
    let moves = [
        g1(p(0.0, 0.0, -500.0, 0.0, 0.0, 0.0), 3000.0, 7),
        g1(p(0.0, 700.0, -500.0, 0.0, 0.0, 0.0), 3000.0, 8),
    ];
    let m = Hexaglide::default_machine();
    let Err(err) = planner::plan(
        &m,
        Tool::NONE,
        HOME,
        &moves,
        &Limits::default(),
        &Config::default(),
    ) else {
        panic!("a move to y = 700 must leave the workspace");
    };
    match &err {
        PlanError::Workspace {
            line, violations, ..
        } => {
            assert_eq!(*line, 8);
            assert!(!violations.is_empty());
        }
        e => panic!("{e:?}"),
    }
    let text = err.to_string();
    assert!(
        text.starts_with("line 8:") && text.contains("leaves the workspace"),
        "{text}"
    );
}

#[test]
fn bad_input_is_an_error_never_a_panic() {
    let m = Hexaglide::default_machine();
    let plan = |mv: Move| {
        planner::plan(
            &m,
            Tool::NONE,
            HOME,
            &[mv],
            &Limits::default(),
            &Config::default(),
        )
    };
    let nan = g1(p(f64::NAN, 0.0, -560.0, 0.0, 0.0, 0.0), 1000.0, 3);
    assert!(matches!(
        plan(nan),
        Err(PlanError::NotFinite { line: 3, .. })
    ));
    let zero_feed = g1(p(10.0, 0.0, -560.0, 0.0, 0.0, 0.0), 0.0, 4);
    assert!(matches!(
        plan(zero_feed),
        Err(PlanError::BadFeed { line: 4, .. })
    ));
    let off_circle = arc(
        p(10.0, 0.0, -560.0, 0.0, 0.0, 0.0),
        [0.0, 5.0, -560.0],
        true,
        1,
        1000.0,
        5,
    );
    assert!(matches!(
        plan(off_circle),
        Err(PlanError::BadArc { line: 5, .. })
    ));
    let dwell = Move {
        kind: MoveKind::Dwell { seconds: -1.0 },
        feed: Feed::Rapid,
        corner: Corner::ExactStop,
        line: 6,
    };
    assert!(matches!(
        plan(dwell),
        Err(PlanError::NotFinite { line: 6, .. })
    ));
    let bad = Limits {
        cart_accel: 0.0,
        ..Limits::default()
    };
    assert!(
        matches!(
            Planner::new(&m, Tool::NONE, HOME, bad, Config::default()),
            Err(PlanError::BadLimits)
        )
        .then_some(())
        .is_some()
    );
    // The envelope's share of the acceleration limits must be in (0, 1].
    for share in [0.0, -0.5, 1.5, f64::NAN] {
        let cfg = Config {
            accel_share: share,
            ..Config::default()
        };
        assert!(
            matches!(
                Planner::new(&m, Tool::NONE, HOME, Limits::default(), cfg),
                Err(PlanError::BadLimits)
            ),
            "accel_share {share}"
        );
    }
}

#[test]
fn identity_kinematics_plans_too() {
    let k = Cartesian::unlimited();
    let start = Pose::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let moves = [
        g1(p(100.0, 0.0, 0.0, 0.0, 0.0, 0.0), 6000.0, 1),
        g61(g1(p(100.0, 100.0, 0.0, 0.0, 0.0, 0.0), 6000.0, 2)),
    ];
    let lim = Limits::default();
    let plan = planner::plan(&k, Tool::NONE, start, &moves, &lim, &Config::default()).unwrap();
    let rep = planner::verify_plan(&k, Tool::NONE, start, &moves, &plan.knots, &lim, 0.001);
    assert_clean("cartesian machine", &plan, &rep, 0.01);
    // On identity kinematics the Cartesian-only plan respects the joint limits already
    // (same numbers here would differ, but joints are the axes): no derate below 1 needed
    // beyond the joint limits' own values.
    // A 2 s program with a start, a sharp blended corner and a stop: each costs about T.
    assert!(
        plan.stats.efficiency() > 0.65,
        "{}",
        figures("cartesian", &plan, &rep)
    );
}

#[test]
fn tool_length_is_planned_at_the_tip() {
    let m = Hexaglide::default_machine();
    let tool = Tool::new(100.0);
    let start = HOME.platform_to_tcp(tool); // tip 100 mm below the platform
    let moves = [
        g1(p(60.0, 0.0, start.pos.z, 10.0, 0.0, 0.0), 3000.0, 1),
        g1(p(60.0, 60.0, start.pos.z, 10.0, -10.0, 0.0), 3000.0, 2),
    ];
    let lim = Limits::default();
    let plan = planner::plan(&m, tool, start, &moves, &lim, &Config::default()).unwrap();
    let rep = planner::verify_plan(&m, tool, start, &moves, &plan.knots, &lim, 0.001);
    assert_clean("tool 100 mm", &plan, &rep, 0.01);
}

/// F12 230 into a blend at F344 within 8 mm of a window's committed start, which brakes at the
/// envelope's edge into the blend's feed: the speed hold the filter needs there begins before
/// the start can reach it. Holding again changed nothing and left a knot unrepaired after 16
/// rounds; now the stretch the start can reach is lowered (a proptest polyline, shrunk).
#[test]
fn a_hold_the_committed_start_cannot_reach_is_repaired_all_the_same() {
    let moves = [
        g64(
            g1(
                p(47.848765, 97.335422, -557.353822, 0.0, 0.0, 0.0),
                12230.85,
                1,
            ),
            0.160917,
            0.0,
        ),
        g61(g1(p(0.0, 0.0, -500.0, 0.0, 0.0, 0.0), 343.73, 2)),
    ];
    let (plan, rep) = run(&moves);
    assert_clean("hold out of reach", &plan, &rep, 0.160917);
    assert!(plan.stats.repairs < 16, "{}", figures("hold", &plan, &rep));
}

/// 0.7 mm CAM chords turning 3–5° each at F5 400 within G64 P2.6 µm: the corners' apexes are
/// crossed at 90 mm/s, and the joints' Hermite pieces between knots left the programmed path
/// by 2.6127 µm when the blends used all of P (a proptest dense run, shrunk).
#[test]
fn fast_corner_apexes_stay_within_the_tolerance() {
    const XY: [(f64, f64); 31] = [
        (0.7, 0.05),
        (1.39, 0.14),
        (2.07, 0.29),
        (2.74, 0.48),
        (3.39, 0.73),
        (4.03, 1.02),
        (4.65, 1.35),
        (5.24, 1.73),
        (5.8, 2.15),
        (6.33, 2.61),
        (6.83, 3.1),
        (7.29, 3.63),
        (7.71, 4.19),
        (8.09, 4.78),
        (8.42, 5.4),
        (8.71, 6.04),
        (8.95, 6.7),
        (9.14, 7.37),
        (9.28, 8.06),
        (9.37, 8.75),
        (9.42, 9.45),
        (9.42, 10.15),
        (9.37, 10.85),
        (9.27, 11.54),
        (9.12, 12.22),
        (8.93, 12.89),
        (8.69, 13.55),
        (8.41, 14.19),
        (8.09, 14.81),
        (7.72, 15.4),
        (7.31, 15.97),
    ];
    let tol = 0.002_612_305_284_070_523;
    let moves: Vec<Move> = XY
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| {
            g64(
                g1(p(x, y, -560.0, 0.0, 0.0, 0.0), 5400.68, i as u32 + 1),
                tol,
                0.0,
            )
        })
        .collect();
    let (plan, rep) = run(&moves);
    assert_clean("fast apexes", &plan, &rep, tol);
}

fn polyline() -> impl Strategy<Value = Vec<Move>> {
    let point = (
        -120.0..120.0f64,
        -120.0..120.0f64,
        -620.0..-500.0f64,
        -8.0..8.0f64,
    );
    let mv = (
        point,
        300.0..15000.0f64,
        prop_oneof![Just(None), (0.001..0.2f64).prop_map(Some)],
    );
    prop::collection::vec(mv, 2..7).prop_map(|v| {
        v.into_iter()
            .enumerate()
            .map(|(i, ((x, y, z, a), f, tol))| {
                let m = g1(p(x, y, z, a, 0.0, 0.0), f, i as u32 + 1);
                match tol {
                    None => g61(m),
                    Some(t) => g64(m, t, 0.0),
                }
            })
            .collect()
    })
}

/// CAM-like runs of short chords (0.05–1.5 mm, bending and wobbling, X/Y rounded to 0.01 mm
/// like post-processor output), which the path builder fits as splines where it can.
fn dense_run() -> impl Strategy<Value = Vec<Move>> {
    const Z: f64 = -560.0;
    (
        10usize..80,
        0.05f64..1.5,
        -0.1f64..0.1,
        0.0f64..0.05,
        0u64..1000,
        0.002f64..0.05,
        600.0f64..9000.0,
    )
        .prop_map(|(n, step, bend, wobble, seed, tol, f)| {
            let (mut x, mut y, mut heading, mut r) = (0.0f64, 0.0f64, 0.0f64, seed);
            let mut moves = Vec::with_capacity(n);
            for i in 0..n {
                r = r
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                heading += bend + ((r >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 2.0 * wobble;
                x = ((x + step * heading.cos()) * 100.0).round() / 100.0;
                y = ((y + step * heading.sin()) * 100.0).round() / 100.0;
                let m = g1(p(x, y, Z, 0.0, 0.0, 0.0), f, i as u32 + 1);
                moves.push(g64(m, tol, 0.0));
            }
            moves
        })
}

/// CAM-like chains of lines (some under 2 µm) and arcs (R 0.5–30 mm, 10–300°, either sense,
/// a few helical), each entered tangentially or after a kink of up to 60°, coordinates
/// rounded to 1 µm like post-processor output: every join is blended (quintic next to arcs)
/// or stopped.
fn line_arc_chain() -> impl Strategy<Value = Vec<Move>> {
    const Z: f64 = -560.0;
    let step = (
        any::<bool>(),
        // Lines of CAM output, and its sub-micrometre ones between arcs.
        prop_oneof![4 => 0.2f64..20.0, 1 => 0.0002f64..0.002],
        0.5f64..30.0,
        10.0f64..300.0,
        any::<bool>(),
        prop_oneof![Just(0.0), -1.0f64..1.0],
        prop_oneof![Just(0.0), -60.0f64..60.0],
    );
    (
        prop::collection::vec(step, 2..8),
        0.002f64..0.1,
        600.0f64..9000.0,
    )
        .prop_map(|(steps, tol, f)| {
            let round = |v: f64| (v * 1000.0).round() / 1000.0;
            let (mut x, mut y, mut z, mut heading) = (0.0f64, 0.0f64, Z, 0.0f64);
            let mut moves = Vec::with_capacity(steps.len());
            for (i, (is_arc, len, r, sweep, ccw, dz, kink)) in steps.into_iter().enumerate() {
                heading += kink.to_radians();
                let line = i as u32 + 1;
                if is_arc {
                    let sign = if ccw { 1.0 } else { -1.0 };
                    let (cx, cy) = (x - sign * r * heading.sin(), y + sign * r * heading.cos());
                    let phi = sign * sweep.to_radians();
                    let (rx, ry) = (x - cx, y - cy);
                    let (s, c) = phi.sin_cos();
                    x = round(cx + rx * c - ry * s);
                    y = round(cy + rx * s + ry * c);
                    z = round(z + dz);
                    heading += phi;
                    let m = arc(
                        p(x, y, z, 0.0, 0.0, 0.0),
                        [round(cx), round(cy), Z],
                        ccw,
                        1,
                        f,
                        line,
                    );
                    moves.push(g64(m, tol, 0.0));
                } else {
                    x = round(x + len * heading.cos());
                    y = round(y + len * heading.sin());
                    moves.push(g64(g1(p(x, y, z, 0.0, 0.0, 0.0), f, line), tol, 0.0));
                }
            }
            moves
        })
}

/// Cases per property: 8 in the suite, `PROPTEST_CASES` for a deeper run (18 000 found none
/// failing; CI's draws are new every run).
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(8)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]
    #[test]
    fn random_line_arc_chains_never_break_a_limit_or_the_tolerance(moves in line_arc_chain()) {
        // A chain of only sub-micrometre lines is over within a few servo periods: nothing to
        // sample (6 000 cases drew one).
        let mut at = HOME.pos;
        let mut length = 0.0;
        for m in &moves {
            match m.kind {
                MoveKind::Line { end } => {
                    length += (end.pos - at).norm();
                    at = end.pos;
                }
                _ => length = f64::INFINITY,
            }
        }
        prop_assume!(length > 0.05);
        let (plan, rep) = run(&moves);
        let tol = moves.iter().map(|m| match m.corner { Corner::Blend { tolerance: Some(t), .. } => t, _ => 0.0 }).fold(1e-4, f64::max);
        assert_clean("random line–arc chain", &plan, &rep, tol);
        prop_assert_eq!(plan.stats.unrepaired, 0);
    }

    #[test]
    fn random_dense_cam_never_breaks_a_limit_or_the_tolerance(moves in dense_run()) {
        let start = p(0.0, 0.0, -560.0, 0.0, 0.0, 0.0);
        let (plan, rep) = run_from(start, &moves);
        let tol = moves.iter().map(|m| match m.corner { Corner::Blend { tolerance: Some(t), .. } => t, _ => 0.0 }).fold(1e-4, f64::max);
        assert_clean("random dense CAM", &plan, &rep, tol);
        prop_assert_eq!(plan.stats.unrepaired, 0);
    }

    #[test]
    fn random_polylines_never_break_a_limit(moves in polyline()) {
        let (plan, rep) = run(&moves);
        let tol = moves.iter().map(|m| match m.corner { Corner::Blend { tolerance: Some(t), .. } => t, _ => 0.0 }).fold(1e-4, f64::max);
        assert_clean("random polyline", &plan, &rep, tol);
        prop_assert_eq!(plan.stats.unrepaired, 0);
    }
}
