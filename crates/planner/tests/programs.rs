//! Example programs through plan + verify: lines, squares, circles, helices, 5-axis, the
//! workspace edge, dense CAM. Each asserts every limit at the servo period, the path deviation,
//! and where the issue sets one, the efficiency or the speed-up over the derated baseline.

mod common;
use common::*;
use planner::{Feed, Move, MoveKind};

const Z: f64 = -560.0;

#[test]
fn long_lines() {
    let moves = [
        g1(p(150.0, 0.0, Z, 0.0, 0.0, 0.0), 6000.0, 1),
        g1(p(150.0, 150.0, Z, 0.0, 0.0, 0.0), 6000.0, 2),
        g61(g1(p(-100.0, 150.0, -500.0, 0.0, 0.0, 0.0), 6000.0, 3)),
        g1(p(-100.0, -100.0, -500.0, 0.0, 0.0, 0.0), 6000.0, 4),
    ];
    let (plan, rep) = run(&moves);
    assert_clean("long lines", &plan, &rep, 0.01);
    assert!(
        plan.stats.efficiency() >= 0.90,
        "{}",
        figures("long lines", &plan, &rep)
    );
}

fn square(corner: impl Fn(planner::Move) -> planner::Move) -> Vec<planner::Move> {
    let pts = [(100.0, 0.0), (100.0, 100.0), (0.0, 100.0), (0.0, 0.0)];
    pts.iter()
        .enumerate()
        .map(|(i, &(x, y))| corner(g1(p(x, y, Z, 0.0, 0.0, 0.0), 4000.0, i as u32 + 1)))
        .collect()
}

#[test]
fn square_with_sharp_corners_blended_within_p() {
    for tol in [0.005, 0.05] {
        let (plan, rep) = run(&square(|m| g64(m, tol, 0.0)));
        assert_clean(&format!("square G64 P{tol}"), &plan, &rep, tol);
        assert!(
            plan.stats.efficiency() >= 0.90,
            "{}",
            figures("square", &plan, &rep)
        );
    }
}

#[test]
fn square_in_exact_stop_stops_at_every_corner() {
    let (plan, rep) = run(&square(g61));
    assert_clean("square G61", &plan, &rep, 1e-4);
    // The TCP stops at each corner: the knot nearest to it is almost still (the filtered
    // motion passes the corner at ṡ = 0 between knots).
    for (x, y) in [(100.0, 0.0), (100.0, 100.0), (0.0, 100.0)] {
        let d = |k: &planner::Knot| ((k.tcp.pos.x - x).powi(2) + (k.tcp.pos.y - y).powi(2)).sqrt();
        let near = plan
            .knots
            .iter()
            .min_by(|a, b| d(a).total_cmp(&d(b)))
            .unwrap();
        assert!(
            d(near) < 1e-3 && near.sd < 1.0,
            "no stop at ({x}, {y}): {near:?}"
        );
    }
    // At machining tolerances a 90° corner is jerk-limited to a crawl (notes-planning.md §6),
    // so a blend only pays once the tolerance is generous.
    let blended = run(&square(|m| g64(m, 0.5, 0.0))).0;
    assert!(
        blended.stats.duration_s < plan.stats.duration_s,
        "G64 P0.5 {} vs G61 {}",
        blended.stats.duration_s,
        plan.stats.duration_s
    );
}

#[test]
fn circle() {
    let moves = [
        Move::rapid(p(50.0, 0.0, Z, 0.0, 0.0, 0.0), 1),
        arc(
            p(50.0, 0.0, Z, 0.0, 0.0, 0.0),
            [0.0, 0.0, Z],
            true,
            1,
            3000.0,
            2,
        ),
    ];
    let (plan, rep) = run(&moves);
    assert_clean("circle R50 F3000", &plan, &rep, 0.001);
    assert!(
        plan.stats.efficiency() >= 0.90,
        "{}",
        figures("circle", &plan, &rep)
    );
}

#[test]
fn helix_with_tangent_lead_in() {
    let moves = [
        g1(p(30.0, -40.0, Z, 0.0, 0.0, 0.0), 2000.0, 1),
        // Tangent lead-in along +y onto a CCW helix about (0, 0): three turns up 15 mm.
        g1(p(30.0, 0.0, Z, 0.0, 0.0, 0.0), 2000.0, 2),
        arc(
            p(30.0, 0.0, Z + 15.0, 0.0, 0.0, 0.0),
            [0.0, 0.0, Z],
            true,
            3,
            2000.0,
            3,
        ),
    ];
    let (plan, rep) = run(&moves);
    assert_clean("helix", &plan, &rep, 0.01);
    assert!(
        plan.stats.efficiency() >= 0.90,
        "{}",
        figures("helix", &plan, &rep)
    );
}

#[test]
fn five_axis_tilts() {
    let moves = [
        g1(p(80.0, 0.0, Z, 10.0, 0.0, 0.0), 5000.0, 1),
        g1(p(80.0, 80.0, -540.0, 10.0, -12.0, 0.0), 5000.0, 2),
        g1(p(-60.0, 80.0, -560.0, -5.0, -12.0, 15.0), 5000.0, 3),
        g1(p(-60.0, -60.0, -600.0, 0.0, 8.0, 0.0), 5000.0, 4),
        g1(p(0.0, 0.0, Z, 0.0, 0.0, 0.0), 5000.0, 5),
    ];
    let (plan, rep) = run(&moves);
    assert_clean("5-axis", &plan, &rep, 0.01);
    assert!(
        plan.stats.efficiency() >= 0.85,
        "{}",
        figures("5-axis", &plan, &rep)
    );
}

/// Down to z = −800 with A = 20°: a slider moves 3.7× as fast as the TCP there.
fn edge_program() -> Vec<Move> {
    let f = 20000.0;
    vec![
        g1(p(-250.0, 100.0, Z, 20.0, 0.0, 0.0), f, 1),
        g1(p(-250.0, 100.0, -800.0, 20.0, 0.0, 0.0), f, 2),
        g1(p(-250.0, 100.0, Z, 20.0, 0.0, 0.0), f, 3),
        g1(p(200.0, 100.0, Z, 0.0, 0.0, 0.0), f, 4),
        g1(p(200.0, -100.0, Z, 0.0, 0.0, 0.0), f, 5),
        g1(p(-200.0, -100.0, Z, 0.0, 0.0, 0.0), f, 6),
        g1(p(-200.0, 100.0, Z, 0.0, 0.0, 0.0), f, 7),
        g1(p(200.0, 100.0, Z, 0.0, 0.0, 0.0), f, 8),
    ]
}

#[test]
fn edge_pass_where_joint_limits_bind() {
    let (plan, rep) = run(&edge_program());
    assert_clean("edge", &plan, &rep, 0.01);
    let s = &plan.stats;
    assert!(
        s.cartesian_joint_velocity_ratio > 1.2,
        "joint limits must bind: {s:?}"
    );
    assert!(
        rep.max_joint_velocity_ratio > 0.95,
        "the planner must use the joint speed: {}",
        figures("edge", &plan, &rep)
    );
    assert!(
        s.derated_cartesian_s() >= 1.3 * s.duration_s,
        "{}",
        figures("edge", &plan, &rep)
    );
}

#[test]
fn dense_cam_polyline() {
    // A sine wave as a CAM post-processor writes it: 0.25 mm chords.
    let mut moves = vec![Move::rapid(p(-75.0, 0.0, Z, 0.0, 0.0, 0.0), 1)];
    for i in 1..=600 {
        let x = -75.0 + 0.25 * i as f64;
        let y = 20.0 * (x / 15.0).sin();
        moves.push(g64(g1(p(x, y, Z, 0.0, 0.0, 0.0), 3000.0, i + 1), 0.01, 0.0));
    }
    let (plan, rep) = run(&moves);
    assert_clean("dense CAM", &plan, &rep, 0.01);
    // The target: 0.80. The chords are fitted as one spline (0.88); blending each
    // chord corner on its own made the curvature oscillate along the wave, and its geometric
    // jerk (which the jerk-free bound ignores) capped the speed (0.63).
    assert!(
        plan.stats.efficiency() >= 0.80,
        "{}",
        figures("dense CAM", &plan, &rep)
    );
}

#[test]
fn g64_q_merges_collinear_cam_points() {
    // Points on a line with 2 µm of noise: Q 0.005 makes one segment of them.
    let mut moves = Vec::new();
    for i in 1..=40 {
        let noise = if i % 2 == 0 { 0.002 } else { -0.002 };
        moves.push(g64(
            g1(p(2.0 * i as f64, noise, Z, 0.0, 0.0, 0.0), 6000.0, i),
            0.01,
            0.005,
        ));
    }
    let (merged, rep) = run(&moves);
    assert_clean("G64 Q", &merged, &rep, 0.01);
    let unmerged: Vec<Move> = moves.iter().map(|m| g64(*m, 0.01, 0.0)).collect();
    let (plain, _) = run(&unmerged);
    assert!(
        merged.stats.segments < plain.stats.segments / 4,
        "{} vs {}",
        merged.stats.segments,
        plain.stats.segments
    );
    assert!(
        merged.stats.efficiency() >= 0.85,
        "{}",
        figures("G64 Q", &merged, &rep)
    );
}

#[test]
fn rapids_and_dwell() {
    let moves = [
        Move::rapid(p(100.0, 50.0, -500.0, 0.0, 0.0, 0.0), 1),
        Move {
            kind: MoveKind::Dwell { seconds: 0.5 },
            feed: Feed::Rapid,
            corner: planner::Corner::ExactStop,
            line: 2,
        },
        Move::rapid(p(-100.0, -50.0, -600.0, 0.0, 0.0, 0.0), 3),
    ];
    let (plan, rep) = run(&moves);
    assert_clean("rapids", &plan, &rep, 1e-4);
    assert!((plan.stats.dwell_s - 0.5).abs() < 1e-12);
    // The TCP stands still at the first end for the dwell (less the filter's T, spent stopping).
    let at_end: Vec<f64> = plan
        .knots
        .iter()
        .filter(|k| (k.tcp.pos.x - 100.0).abs() < 1e-9 && k.sd == 0.0)
        .map(|k| k.t)
        .collect();
    let span = at_end.last().unwrap() - at_end.first().unwrap();
    assert!(
        (0.5 - 2.0 * 0.004..=0.5 + 0.004).contains(&span),
        "standstill {span}"
    );
    // A rapid reaches the machine's top speed on a long line.
    assert!(
        plan.knots
            .iter()
            .any(|k| k.feed > 0.99 * planner::Limits::default().max_feed)
    );
}

#[test]
fn inverse_time_feed() {
    // G93 F30: each move takes 1/30 min = 2 s at least.
    let mut m = g1(p(40.0, 0.0, Z, 0.0, 0.0, 0.0), 1.0, 1);
    m.feed = Feed::InverseTime(30.0);
    let (plan, rep) = run(&[g61(m)]);
    assert_clean("G93", &plan, &rep, 1e-4);
    assert!(
        plan.stats.duration_s >= 2.0 && plan.stats.duration_s < 2.5,
        "{}",
        plan.stats.duration_s
    );
}

#[test]
fn g64_q_on_a_curve_stays_within_p_plus_q() {
    // Chords of 0.3 mm on a circle of R 20 in XZ: Q 0.03 merges runs whose points stay within
    // 0.03 mm of the chord; the path must stay within P + Q of the programmed chords.
    let mut moves = Vec::new();
    for i in 1..=400 {
        let a = i as f64 * 0.015;
        let (x, z) = (20.0 * a.sin(), Z + 20.0 * (1.0 - a.cos()));
        moves.push(g64(g1(p(x, 0.0, z, 0.0, 0.0, 0.0), 3000.0, i), 0.01, 0.03));
    }
    let (plan, rep) = run(&moves);
    assert_clean("G64 Q on a curve", &plan, &rep, 0.04);
}

#[test]
fn collinear_rapids_in_a_raster_row_do_not_stop() {
    // A raster row as image engravers write it: short G1 runs and G0 hops along one line.
    let mut moves = Vec::new();
    let mut x = -60.0;
    let mut line = 1;
    for _ in 0..12 {
        for _ in 0..6 {
            x += 0.125;
            moves.push(g64(
                g1(p(x, 0.0, Z, 0.0, 0.0, 0.0), 6000.0, line),
                0.01,
                0.0,
            ));
            line += 1;
        }
        x += 6.0;
        moves.push(Move::rapid(p(x, 0.0, Z, 0.0, 0.0, 0.0), line));
        line += 1;
    }
    let (plan, rep) = run(&moves);
    assert_clean("raster row", &plan, &rep, 1e-4);
    // Only the program's end stops: the TCP never stands still on the way.
    let last = plan.knots.last().unwrap().t;
    let still = plan
        .knots
        .iter()
        .filter(|k| k.t > 0.2 && k.t < last - 0.2 && k.sd < 1.0)
        .count();
    assert_eq!(still, 0, "{}", figures("raster row", &plan, &rep));
    // 1.8 s of program: the start and the end stop cost the filter window T each.
    assert!(
        plan.stats.efficiency() >= 0.70,
        "{}",
        figures("raster row", &plan, &rep)
    );
}

#[test]
fn rapid_plunging_tangentially_into_a_slow_feed() {
    // V-carving: G0 down to the surface, then G1 on down along the same line at a crawl, then
    // across; and a G1 at one feed running tangentially into a G1 at a much lower one.
    let mut moves = Vec::new();
    for i in 0..4 {
        let x = 10.0 * i as f64;
        moves.push(Move::rapid(p(x, 0.0, Z + 2.5, 0.0, 0.0, 0.0), 4 * i + 1));
        moves.push(Move::rapid(p(x, 0.0, Z, 0.0, 0.0, 0.0), 4 * i + 2));
        moves.push(g64(
            g1(p(x, 0.0, Z - 0.08, 0.0, 0.0, 0.0), 150.0, 4 * i + 3),
            0.02,
            0.0,
        ));
        moves.push(g64(
            g1(p(x + 2.0, 0.5, Z - 0.1, 0.0, 0.0, 0.0), 150.0, 4 * i + 4),
            0.02,
            0.0,
        ));
    }
    moves.push(g64(
        g1(p(60.0, 0.5, Z - 0.1, 0.0, 0.0, 0.0), 6000.0, 20),
        0.02,
        0.0,
    ));
    moves.push(g64(
        g1(p(62.0, 0.5, Z - 0.1, 0.0, 0.0, 0.0), 100.0, 21),
        0.02,
        0.0,
    ));
    let (plan, rep) = run(&moves);
    assert_clean("plunge", &plan, &rep, 0.02);
    assert_eq!(
        plan.stats.unrepaired,
        0,
        "{}",
        figures("plunge", &plan, &rep)
    );
}

/// A profile of lines and arcs, tangent and not: a G2 quintic blend at every join within
/// `G64 P`, so the TCP never stops between the first move and the last.
#[test]
fn arcs_and_lines_blend_without_stopping() {
    let r = 34f64.sqrt();
    let profile = |tol: f64| {
        vec![
            g64(g1(p(40.0, 0.0, Z, 0.0, 0.0, 0.0), 3000.0, 1), tol, 0.0),
            // Tangent quarter arc R5 (a curvature step at either end).
            g64(
                arc(
                    p(45.0, 5.0, Z, 0.0, 0.0, 0.0),
                    [40.0, 5.0, Z],
                    true,
                    1,
                    3000.0,
                    2,
                ),
                tol,
                0.0,
            ),
            g64(g1(p(45.0, 30.0, Z, 0.0, 0.0, 0.0), 3000.0, 3), tol, 0.0),
            // An arc entered 31° off the line's direction, left tangentially.
            g64(
                arc(
                    p(50.0 + r, 33.0, Z, 0.0, 0.0, 0.0),
                    [50.0, 33.0, Z],
                    false,
                    1,
                    3000.0,
                    4,
                ),
                tol,
                0.0,
            ),
            g64(g1(p(50.0 + r, 10.0, Z, 0.0, 0.0, 0.0), 3000.0, 5), tol, 0.0),
            g64(g1(p(0.0, 10.0, Z, 0.0, 0.0, 0.0), 3000.0, 6), tol, 0.0),
        ]
    };
    let mut durations = Vec::new();
    for tol in [0.01, 0.05] {
        let name = format!("arcs and lines G64 P{tol}");
        let (plan, rep) = run(&profile(tol));
        assert_clean(&name, &plan, &rep, tol);
        let n = plan.knots.len();
        let still = plan.knots[20..n - 20]
            .iter()
            .filter(|k| k.sd < 1e-6)
            .count();
        assert_eq!(still, 0, "{}", figures(&name, &plan, &rep));
        durations.push(plan.stats.duration_s);
    }
    let exact: Vec<Move> = profile(0.01).into_iter().map(g61).collect();
    let (stop, rep) = run(&exact);
    assert_clean("arcs and lines G61", &stop, &rep, 1e-4);
    assert!(
        durations[0] < stop.stats.duration_s && durations[1] < durations[0],
        "G64 P0.01 {} s, P0.05 {} s, G61 {} s",
        durations[0],
        durations[1],
        stop.stats.duration_s
    );
}

/// A serpentine of tangent half-circles R2 turning alternately left and right: the
/// curvature flips by 1/mm at every join, which a quintic blend ramps within `G64 P`.
/// Unblended (`G64 P0`) the planner caps the speed at each step instead. The flip of the
/// centripetal acceleration (±1 250 mm/s² at 50 mm/s) within a ramp of 2 mm holds the
/// speed near 30 mm/s under the jerk limit, which the jerk-free bound ignores (0.67). The
/// blend beats the capped steps by 12 % (2.54 s against 2.89 s; with the raw profile at the
/// full acceleration and the filter at T = 2A/J, `Config::accel_share` 1, 2.88 s against
/// 3.58 s: the capped steps are speed dips, which the shorter window serves best).
#[test]
fn serpentine_of_tangent_arcs() {
    let program = |tol: f64| {
        let mut moves = vec![g64(
            g1(p(10.0, -2.0, Z, 0.0, 0.0, 0.0), 3000.0, 1),
            tol,
            0.0,
        )];
        for i in 0..10 {
            let y = 4.0 * i as f64;
            let centre = [10.0, y, Z];
            let m = arc(
                p(10.0, y + 2.0, Z, 0.0, 0.0, 0.0),
                centre,
                i % 2 == 0,
                1,
                3000.0,
                i + 2,
            );
            moves.push(g64(m, tol, 0.0));
        }
        moves.push(g64(
            g1(p(0.0, 38.0, Z, 0.0, 0.0, 0.0), 3000.0, 12),
            tol,
            0.0,
        ));
        moves
    };
    let (plan, rep) = run(&program(0.01));
    assert_clean("serpentine G64 P0.01", &plan, &rep, 0.01);
    let (raw, rep_raw) = run(&program(0.0));
    assert_clean("serpentine G64 P0", &raw, &rep_raw, 1e-4);
    assert!(
        plan.stats.efficiency() >= 0.6 && plan.stats.duration_s < 0.9 * raw.stats.duration_s,
        "{} / unblended {} s",
        figures("serpentine", &plan, &rep),
        raw.stats.duration_s
    );
}

/// CAM output's sub-micrometre moves between two arcs (here a 0.3 µm line turned 5°) are cut
/// out by one blend from arc to arc: blends confined to half of such a move would all but
/// stop the machine there.
#[test]
fn micro_moves_between_arcs_are_cut_out_by_the_blend() {
    let (mx, my) = (20.0 + 0.0003 * 5f64.to_radians().sin(), 10.0 + 0.0003);
    let moves: Vec<Move> = [
        g1(p(10.0, 0.0, Z, 0.0, 0.0, 0.0), 1200.0, 1),
        arc(
            p(20.0, 10.0, Z, 0.0, 0.0, 0.0),
            [10.0, 10.0, Z],
            true,
            1,
            1200.0,
            2,
        ),
        g1(p(mx, my, Z, 0.0, 0.0, 0.0), 1200.0, 3),
        arc(
            p(mx + 10.0, my + 10.0, Z, 0.0, 0.0, 0.0),
            [mx + 10.0, my, Z],
            false,
            1,
            1200.0,
            4,
        ),
        g1(p(40.0, my + 10.0, Z, 0.0, 0.0, 0.0), 1200.0, 5),
    ]
    .into_iter()
    .map(|m| g64(m, 0.01, 0.0))
    .collect();
    let (plan, rep) = run(&moves);
    assert_clean("micro move between arcs", &plan, &rep, 0.01);
    let near = |k: &planner::Knot| (k.tcp.pos.x - 20.0).hypot(k.tcp.pos.y - 10.0) < 1.0;
    let slowest = plan
        .knots
        .iter()
        .filter(|k| near(k))
        .map(|k| k.feed)
        .fold(f64::INFINITY, f64::min);
    assert!(
        slowest > 10.0,
        "{} mm/s at the micro move: {}",
        slowest,
        figures("micro move", &plan, &rep)
    );
}

/// A "song" (tinyg's song.gcode): collinear Z moves of 0.002–0.35 mm, each at its own feed
/// of 10–26 mm/min, the machine's motion as the notes. The filter lifts the shorter notes
/// over their feed by a few 10⁻³ and the repair lowers the profile it averaged there; widened
/// by a fixed 1 mm each side, one repair slowed 7 s of motion at 0.3 mm/s (here efficiency
/// 0.56, the corpus program 0.45 at 2.2× its envelope); confined to the stretch, 0.80 and 0.67.
#[test]
fn crawling_notes_repair_only_where_they_overshoot() {
    let mut moves = Vec::new();
    let (mut z, mut seed) = (Z, 12345u64);
    for i in 0..150u32 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let r = (seed >> 33) as f64 / (1u64 << 31) as f64; // [0, 1)
        let len = [0.0017, 0.044, 0.078, 0.088, 0.35][(r * 5.0) as usize];
        let feed = [9.8, 15.6, 17.5, 19.6, 23.3, 26.2][i as usize % 6];
        z += len;
        moves.push(g64(
            g1(p(0.0, 0.0, z, 0.0, 0.0, 0.0), feed, i + 1),
            0.01,
            0.0,
        ));
    }
    let (plan, rep) = run(&moves);
    assert_clean("notes", &plan, &rep, 0.01);
    assert!(
        plan.stats.efficiency() >= 0.6,
        "{}",
        figures("notes", &plan, &rep)
    );
}

/// The least distance in which a 1-D motion within acceleration `a` and jerk `j` rises by `dv`
/// to a crest `vc` at zero acceleration, while `dv` ≤ a²/(2j) (τ = √(2dv/j), d = vc·τ − jτ³/6).
fn rise(vc: f64, dv: f64, j: f64) -> f64 {
    let t = (2.0 * dv / j).sqrt();
    vc * t - j * t * t * t / 6.0
}

/// A laser raster's pattern along X: 0.5 mm burns at F6000 (100 mm/s) between 6 mm rapids,
/// all on one line. Between two points at 100 mm/s, 6 mm apart, T*₂ accelerates at A to
/// √(100² + 2A·3) ≈ 167 mm/s and back; a motion within the jerk limit J rises above 100 only
/// to the crest vc with 2·rise(vc, vc − 100) = 6 mm (≈ 118 mm/s). So over the 20 rapids the
/// jerk-aware bound is at least 20·6/vc plus the burns at 100 mm/s, which T*₂ (all its
/// ramps from and to rest included) is below: the crest caps bind.
#[test]
fn rapids_between_slow_burns_are_capped_at_their_crest() {
    let lim = planner::Limits::default();
    let mut moves = Vec::new();
    let mut x = -70.0;
    for i in 0..20 {
        x += 0.5;
        moves.push(g1(p(x, 0.0, Z, 0.0, 0.0, 0.0), 6000.0, 2 * i + 1));
        x += 6.0;
        moves.push(Move::rapid(p(x, 0.0, Z, 0.0, 0.0, 0.0), 2 * i + 2));
    }
    x += 0.5;
    moves.push(g1(p(x, 0.0, Z, 0.0, 0.0, 0.0), 6000.0, 41));
    let (plan, rep) = run_from(p(-70.0, 0.0, Z, 0.0, 0.0, 0.0), &moves);
    assert_clean("raster of rapids", &plan, &rep, 0.01);
    let (mut lo, mut hi) = (100.0, 300.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if 2.0 * rise(mid, mid - 100.0, lim.cart_jerk) <= 6.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert!(hi - 100.0 <= lim.cart_accel.powi(2) / (2.0 * lim.cart_jerk));
    let floor = 21.0 * 0.5 / 100.0 + 20.0 * 6.0 / hi;
    let s = &plan.stats;
    assert!(
        s.bound_s < floor && floor <= s.bound_jerk_s,
        "T*₂ {} s, crest floor {floor} s, jerk-aware bound {} s",
        s.bound_s,
        s.bound_jerk_s
    );
}

/// A square at the largest feed, its corners blended within 0.01 mm: at each corner the axis
/// of the line before it comes to rest with zero acceleration at the blend's end, so it
/// brakes along the jerk-limited curve, which T*₂ does not: the jerk ceiling falls well
/// below 1 (0.94 with the caps across the tangent and at stops alone, 0.79 with the rests
/// and the crests; this test and the one above fail on that earlier code).
#[test]
fn a_square_brakes_each_axis_to_rest_at_its_corners() {
    let moves: Vec<Move> = [(25.0, 0.0), (25.0, 25.0), (0.0, 25.0), (0.0, 0.0)]
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| {
            g64(
                g1(p(x, y, Z, 0.0, 0.0, 0.0), 20_000.0, i as u32 + 1),
                0.01,
                0.0,
            )
        })
        .collect();
    let (plan, rep) = run_from(p(0.0, 0.0, Z, 0.0, 0.0, 0.0), &moves);
    assert_clean("square at the largest feed", &plan, &rep, 0.01);
    assert!(
        plan.stats.jerk_ceiling() < 0.9,
        "{}",
        figures("square at the largest feed", &plan, &rep)
    );
}

/// One line from rest to rest at F6000, well inside every joint limit: the jerk-limited
/// optimum cruises at 100 mm/s and spends 2·√(v/J) ≈ 89 ms on each of its two speed changes
/// (v below A²/J, so the acceleration never saturates), in all L/v + 2·√(v/J). The stretch's
/// own window and acceleration (`Planner::stretch_windows`) make the filtered profile that
/// S-curve: the planner is within 1 % of it. The envelope at half the acceleration with the
/// default window took v/(A/2) + T = 127 ms instead (the old figure, 3 % over).
#[test]
fn a_line_from_rest_to_rest_is_the_jerk_limited_s_curve() {
    let lim = planner::Limits::default();
    let (len, v) = (100.0, 100.0);
    let moves = [g61(g1(p(len, 0.0, Z, 0.0, 0.0, 0.0), 60.0 * v, 1))];
    let (plan, rep) = run_from(p(0.0, 0.0, Z, 0.0, 0.0, 0.0), &moves);
    assert_clean("rest to rest", &plan, &rep, 1e-4);
    assert!(v < lim.cart_accel.powi(2) / lim.cart_jerk);
    let optimum = rest_to_rest(len, v, lim.cart_accel, lim.cart_jerk);
    let d = plan.stats.duration_s;
    assert!(
        optimum <= d && d <= 1.01 * optimum && d < len / v + v / (0.5 * lim.cart_accel) + 0.06,
        "{d} s against the S-curve's {optimum} s; {}",
        figures("rest to rest", &plan, &rep)
    );
}

/// The time-optimal jerk-limited motion from rest to rest over `len` (at most `v`, with
/// acceleration `a` and jerk `j`): each change of speed by v from rest takes 2√(v/j) below
/// a²/j, v/a + a/j above, over v/2 of that time; where `len` is too short to reach `v`, the
/// peak both changes fill it with.
fn rest_to_rest(len: f64, v: f64, a: f64, j: f64) -> f64 {
    let ramp = |v: f64| {
        if v <= a * a / j {
            2.0 * (v / j).sqrt()
        } else {
            v / a + a / j
        }
    };
    let dist = |v: f64| v * ramp(v);
    let vp = if dist(v) <= len {
        v
    } else {
        let (mut lo, mut hi) = (0.0, v);
        for _ in 0..100 {
            let m = 0.5 * (lo + hi);
            if dist(m) <= len { lo = m } else { hi = m }
        }
        lo
    };
    2.0 * ramp(vp) + (len - dist(vp)) / vp
}

/// Alien_Face's first two rapids, up 33 mm and then 38.6 mm across, at the poses it runs
/// them: each is its own jerk-limited S-curve between stops, within the crest the filter
/// needs (a cruise of its window). At the whole acceleration the second one's single step
/// from rest needed a little more than the default window (the corner's rows from the rapid
/// before it), no window fitted and it ran at half the acceleration: 18 % over the two
/// S-curves in all, 6 % now that the share is capped where that step fits.
#[test]
fn rapids_from_rest_to_rest_are_their_s_curves() {
    let lim = planner::Limits::default();
    let (a, b): ([f64; 2], [f64; 2]) = ([0.0, 0.0], [-7.610729, -37.871569]);
    let z = -526.825;
    let moves = [
        Move::rapid(p(a[0], a[1], z, 0.0, 0.0, 0.0), 1),
        Move::rapid(p(b[0], b[1], z, 0.0, 0.0, 0.0), 2),
    ];
    let (plan, rep) = run_from(p(a[0], a[1], Z, 0.0, 0.0, 0.0), &moves);
    assert_clean("rapids", &plan, &rep, 1e-4);
    // Across, each axis takes its share: the path's limits are A/‖u‖∞ and J/‖u‖∞.
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let across = (dx * dx + dy * dy).sqrt();
    let u = dx.abs().max(dy.abs()) / across;
    let (acc, jerk, v) = (lim.cart_accel, lim.cart_jerk, lim.max_feed);
    let optimum = rest_to_rest(z - Z, v, acc, jerk) + rest_to_rest(across, v, acc / u, jerk / u);
    assert_within("rapids", &plan, &rep, optimum, 1.08);
}

/// Three lines between stops, longer together than the look-ahead (150 mm): the first window
/// would commit all but its last 50 mm, inside the second line, which both windows then
/// planned with the filter's default window at half the acceleration (2.968 s in all, 3.5 %
/// over the three S-curves at 100 mm/s). Its commit point moves back to the stop, so each
/// line is committed whole and is its own jerk-limited S-curve.
#[test]
fn lines_between_stops_past_the_look_ahead_are_each_an_s_curve() {
    let lim = planner::Limits::default();
    let v = 100.0;
    let xs = [60.0, -40.0, 60.0];
    let moves: Vec<_> = xs
        .iter()
        .enumerate()
        .map(|(i, &x)| g61(g1(p(x, 0.0, Z, 0.0, 0.0, 0.0), 60.0 * v, i as u32 + 1)))
        .collect();
    let (plan, rep) = run_from(p(0.0, 0.0, Z, 0.0, 0.0, 0.0), &moves);
    assert_clean("lines past the look-ahead", &plan, &rep, 1e-4);
    assert!(plan.stats.windows > 1, "{} windows", plan.stats.windows);
    let optimum: f64 = [60.0, 100.0, 100.0]
        .iter()
        .map(|&len| rest_to_rest(len, v, lim.cart_accel, lim.cart_jerk))
        .sum();
    assert_within("lines past the look-ahead", &plan, &rep, optimum, 1.01);
}

/// Ten turns of a 0.5 mm circle at the largest feed. T*₂ runs it at the centripetal limit
/// √(A·R) ≈ 39 mm/s; a motion within the per-axis jerk limit cannot keep above about
/// (√2·J·R²)^⅓ ≈ 26 mm/s for long, since the turning centripetal acceleration is jerk along
/// the tangent, κ²v³ (`curl_cap`), which no tangential jerk can cancel for more than a few
/// milliseconds. The jerk-aware bound holds the circle to that, with room for the ends: at
/// least 0.9 of the turns' length at 1.05 × that speed (1.16 s against T*₂'s 0.80 s; the
/// plan takes 2.05 s). Without the curl caps it was T*₂, the cross-track jerk of a circle
/// being zero.
#[test]
fn a_tight_circle_is_held_to_its_jerk_limited_speed_in_the_jerk_aware_bound() {
    let lim = planner::Limits::default();
    let r = 0.5;
    let start = p(r, 0.0, Z, 0.0, 0.0, 0.0);
    let moves = [arc(start, [0.0, 0.0, Z], true, 10, 20_000.0, 1)];
    let (plan, rep) = run_from(start, &moves);
    assert_clean("tight circle", &plan, &rep, 0.01);
    let len = 10.0 * std::f64::consts::TAU * r;
    let v = (2f64.sqrt() * lim.cart_jerk * r * r).cbrt();
    assert!(v < (lim.cart_accel * r).sqrt());
    let s = &plan.stats;
    assert!(
        s.bound_jerk_s >= 0.9 * len / (1.05 * v) && s.bound_s < 0.8 * s.bound_jerk_s,
        "T*₂ {} s, jerk-aware bound {} s, {len} mm at {v} mm/s: {} s",
        s.bound_s,
        s.bound_jerk_s,
        len / v
    );
}

/// A staircase of 2 mm steps at F1500 between two stops: 300 mm, twice the look-ahead, so
/// no window commits it whole. Each 90° corner within 0.01 mm dips to about 3.5 mm/s, and
/// under the filter every change of speed Δv takes Δv/(k·A) + T, least at k ≈ 0.25 for these
/// 20 mm/s dips (`Config::accel_share`). The stretch gets its own window where it starts
/// (`Planner::open_stretches`), kept to its end: here 0.5·T with its accelerations at
/// 0.5·k·A, 22.73 s (efficiency 0.561). With T for every stretch that a window does not
/// commit whole it took 24.35 s (0.523).
#[test]
fn a_corner_dense_cut_past_the_look_ahead_gets_its_own_window() {
    let (mut x, mut y) = (-75.0, -75.0);
    let moves: Vec<_> = (0..150)
        .map(|i| {
            if i % 2 == 0 {
                x += 2.0;
            } else {
                y += 2.0;
            }
            g1(p(x, y, Z, 0.0, 0.0, 0.0), 1500.0, i + 1)
        })
        .collect();
    let (plan, rep) = run_from(p(-75.0, -75.0, Z, 0.0, 0.0, 0.0), &moves);
    assert_clean("staircase", &plan, &rep, 0.01);
    assert!(plan.stats.windows > 2, "{} windows", plan.stats.windows);
    assert!(
        plan.stats.efficiency() >= 0.54,
        "{}",
        figures("staircase", &plan, &rep)
    );
}
