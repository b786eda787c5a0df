//! The streaming planner: moves in, knots out, through a bounded look-ahead window.
//!
//! Owns the pipeline path builder → grid → TOPP-RA envelope → filtered profile → knots, and
//! the repair loop that keeps the filtered profile inside every limit: each knot's joint and
//! Cartesian velocity, acceleration and (finite-difference) jerk are checked where they are
//! produced, and the Hermite output between knots is sampled at the servo period for its
//! third-difference joint jerk (`Prev::sampled_jerk`, what `verify` measures); a violation
//! lowers the envelope over the stretch of raw profile the filter averaged (s_r(t−T)…s_r(t))
//! and the window is planned again (the envelope re-solved only where the lowered caps reach,
//! the knots from the last checkpoint before the first changed raw piece: the knots before it
//! would come out bit-identical). A window is planned once `lookahead` mm
//! (or `max_window_points`) are queued; it ends in a stop (so it is always feasible) and its
//! first half is committed, so memory is bounded by the window, not the program. In the same
//! windows, on the same grid, it computes the bound T*₂ (no jerk, exact limits) and the
//! Cartesian-only plan whose global derate gives the baseline (`Stats`).
//!
//! Cost (callgrind, `examples/throughput.rs`): the exact path derivatives are evaluated once
//! per grid point; a knot takes its position from the exact IK but q′, q″ from the grid
//! (`joint_derivatives`) where the path between the two points is C²; the grid is 0.05 mm
//! fine at segment ends only, 4 intervals per gentle blend, and a point every 0.5–1 mm along
//! a fitted spline that hardly turns (dense CAM: 6 → 0.45 points per 0.4 mm chord). With the
//! fit's closed-form pieces and hull bound (`fit.rs`), the TOPP rows kept solved for s̈ and
//! built once per window for all its solves (`topp.rs`), path derivatives by angular velocity
//! (`kinematics`), reciprocal limits, hinted lookups, an in-place previous-knot state at the
//! knots and repair rounds that resume where the envelope changed, `throughput 5000` takes
//! 0.57 G instructions (0.62 G before the bound and baseline shared the envelope's rows,
//! 0.75 G before the row reuse and resumed repairs, 2.24 G before the fit; `throughput
//! 100000`: dense CAM ≈ 2 480× real time on one core with the bound and baseline, 2 590×
//! without, long lines ≈ 3 760× and 4 070×). The bound and baseline: the bound is solved on
//! the envelope's rows rescaled to limit 1, and the Cartesian-only plan only where a joint
//! limit comes near binding (`Topp::joints_slack`), its forward pass only as far as the
//! window is committed. On large corpus programs
//! (`controller/benches/corpus_plan.rs`, medians of five, a quiet day): 2 160–4 970× with the
//! bound and baseline, 2 340–5 010× without; the slowest, a laser raster, is now machined 9 %
//! faster (`Config::accel_share`) and planned 7 % cheaper (repair passes cut short), 0.97× that
//! real-time factor by instruction counts. Its micro-blends at row reversals still need about
//! 500 repair rounds, most for the TCP jerk term 3·p″·ṡ·s̈ (this shared machine moves such
//! figures by ±10 % between runs, and by more under outside load).
//! Does not read a clock (architecture invariant 5); tests: `tests/plan.rs`.

use std::cell::Cell;
use std::collections::VecDeque;

use kinematics::{IkError, Joints, Kinematics, Pose, Tool, Vec3, Violation};

use crate::error::PlanError;
use crate::geom::{self, Jet, Shape};
use crate::limits::{Config, Limits};
use crate::moves::Move;
use crate::output::Knot;
use crate::path::{PathBuilder, Segment, SegmentKind};
use crate::profile::{Raw, State};
use crate::topp::{CART, GridPoint, Topp, Variant, erode, interval_time};

/// Passes per window that stop T after their first failing knot (`Planner::plan_window`).
/// With 2, la_peinture's first 30 000 lines take 8 % fewer instructions (889 → 817 M; 1: 834 M,
/// 4: 811 M), tiger's first 20 000 12 % and DXF473's first 40 000 15 % fewer, every plan within
/// 0.1 % of its duration; stopping at every failing spot (repairing one spot per round) left
/// 46 knots unrepaired on the 74 corpus programs, 2 leaves 1 (LHchips4, as without early stops
/// at `Config::accel_share` 0.5), which the late rounds' jerk repair clears (0 on all 74).
const EARLY_STOPS: usize = 2;

/// Share of a jerk limit given to the pure geometric term q‴·ṡ³ when capping speed (the
/// rest is for the filter's s⃛ and s̈ terms; the knot checks repair what the sum exceeds).
/// 0.5 against 0.3 on the 52 corpus programs: 2.1 % less time per program (geometric mean;
/// corner-dense programs 6–13 %), tiger and tball-pocket 2–3 % slower, no limit broken. Where
/// the speed sits at such a cap for long (a small arc: |p‴| = 1/R², so ṡ ≤ (share·J·R²)^⅓)
/// the profile is flat and the filter adds nothing, so a larger share is nearly free there.
/// With the envelope at half the acceleration (`Config::accel_share`) and blends capped at
/// `BLEND_FEED_SHARE` of the feed, on the 74 corpus programs with the quartic corners used
/// then: 0.7 took 0.5 % less time than 0.5 (runs with the blend cap at 0.998 and 0.997;
/// communicator.nc 0.79 → 0.82 efficiency, bear.nc and headrough.nc −5…−6 %, the stress tests
/// −7…−9 %); 0.85 left 4 knots of LHchips4 unrepaired. Without the blend cap, 0.6 and 0.7 let
/// the feed reach 1.00004 and 1.00017 of its limit (the Hermite pieces over a micro-blend,
/// below). Line corners have their own share, `CORNER_JERK_SHARE`.
const GEOMETRIC_JERK_SHARE: f64 = 0.7;
/// The share of the TCP's jerk limit for the geometric term on a line corner's blend
/// (`Shape::Corner`), whose |χ‴| is at its peak all along the blend, where the filter's s̈
/// and s⃛ terms also peak (a quartic's was largest at its ends, where χ″ = 0). At 0.7 the
/// corner-dense programs ran 2–3 % faster (bear.nc 517.7 s against 531.9 s) but la_peinture's
/// first 30 000 lines took 275 repair rounds and 861 M instructions; at 0.6, 214 and 831 M
/// (833 M with the quartic corners), the 74 corpus programs 0.09 % slower in all.
const CORNER_JERK_SHARE: f64 = 0.6;
/// Share of the programmed feed a corner blend's grid points cap the envelope at (the bound
/// keeps the exact feed). A blend's |p′| varies between its grid points, so knots there
/// crossed the cap (each such knot cost a repair that lowered the stretch around it); and a
/// micro-blend crossed at the feed in a few knots (a plunge at F30 turning into a cut, 10 µm
/// of blend, |p‴| ≈ 3·10⁵ mm⁻²) is where the joints' Hermite pieces between knots run up to
/// 0.12 % faster than the knots themselves.
/// Measured with `GEOMETRIC_JERK_SHARE` at 0.5: 0.997 took 0.96 % less time on the 74 corpus
/// programs (cameo.nc −2.6 %, 1 543 → 1 400 repair rounds; eagle −0.6 %), and on cameo.nc
/// 0.998 and 0.999 were within 0.05 % of each other, 0.9995 0.1 % and 0.9999 1.1 % slower.
/// At 0.7, `verify`'s feed on DXF473: 1.00017 without the cap, 0.99921 at 0.999, 0.99902 at
/// 0.998. Those runs capped the bound too; the envelope alone (as here), with the share at
/// 0.7: the 74 programs 1.5 % faster than with neither change, repair rounds 10 066 → 6 146
/// (cameo.nc 1 543 → 225), the feed at most 0.99905 of its limit.
const BLEND_FEED_SHARE: f64 = 0.998;
/// Tolerance of the knots' feed check on the margin-scaled feed: the profile cruises at that
/// cap, and a blend's |p′| between the samples of its speed bound exceeds the bound by up to
/// 2·10⁻⁷ (each such knot cost a repair that lowered the stretch by 15 %); the margin keeps
/// 10⁻³ to the programmed feed. 10⁻⁴, not 10⁻⁵: under a filter window shorter than T
/// (`Planner::open_stretches`) the filter averages a gentle blend's F/|p′| bump into the
/// lines beside it by a few 10⁻⁵ (eagle.gcode: 361 repair rounds, 54 at 10⁻⁴; on the 74
/// corpus programs 22 % fewer rounds, 9 % less planning time, the same durations, the feed
/// at most 0.99945 of its limit at the servo period instead of 0.99938).
const FEED_SLACK: f64 = 1.0 + 1e-4;
/// Smallest repair cap on ṡ²: 10⁻³ of the point's own caps (3 % of its speed), so a repair
/// that cannot converge slows a stretch down but never freezes it (it is counted instead).
fn floor(p: &GridPoint) -> f64 {
    1e-3 * p.x_cart.min(p.x_joint).min(p.x_jerk).min(1e12)
}

/// Shortest filter window of a stretch between stops, as a share of T (a floor: on the G61
/// calibration pattern 0.25 and 0.05 plan alike).
const MIN_STRETCH_WINDOW: f64 = 0.125;

/// Shares of T tried for a stretch a window leaves uncommitted (`Planner::open_stretches`),
/// besides the whole T.
const OPEN_SHARES: [f64; 3] = [0.7, 0.5, 0.35];

/// Finest grid step near segment ends (mm): dips of the envelope sit at corners, and holding
/// them for T (`topp::erode`) needs points within ṡ·T of the corner (0.06 mm at 1 mm/s for
/// the default T). 0.01 mm cost twice the grid points on dense CAM for no measurable gain
/// (same efficiency and limit ratios on the corpus programs).
const FINE_STEP: f64 = 0.05;
/// …and at most this share of F·T on a segment of feed F (mm/s): at a crawl a whole grid
/// interval is seconds of motion, and the envelope changes speed across one interval (x is
/// linear in s between points), so a feed step between two 0.08 mm moves at 0.3 mm/s took
/// 0.2 s and the moves next to a slower one ran at half their feed (tinyg's song.gcode,
/// 1 407 notes of 0.04–0.4 mm/s, 349 s against 219 s at its feeds). Measured on the 74
/// corpus programs (Σ duration): 0.25 → song 279 s; 0.1 → −0.73 % (song 251 s, DXF473
/// 8 528 → 8 116 s, vcarve −6.5 %); 0.15 +0.03 % on that; 0.07 −0.08 % (a G61 calibration
/// pattern at F500 −3.7 %); 0.05 −0.04 % more (song +1.8 %, the pattern −1.7 %); 0.03 on
/// song alone 254 s. At 0.05 against `FINE_STEP` alone: −0.85 %, no program slower by more
/// than 0.11 % (a LED-floor raster, 19.71 → 19.73 s), 10 % more grid points in all.
const SLOW_FINE_SHARE: f64 = 0.05;

/// Fewest grid intervals of a blend (even, so the midpoint, where the blend's χ″ peaks and its
/// χ‴ changes sign, is a grid point: χ″ is linear on each half, so the rows at the interval
/// ends bound it). 8 doubled the grid of dense CAM, whose path is all blends of
/// small turns; corners turning more than ~6° keep 8.
const BLEND_INTERVALS: usize = 4;

/// On a fitted spline a grid point ends the first piece at least this share of `grid_step`
/// past the previous one. Knots interpolate q′ between grid points (`joint_derivatives`), and
/// its error grows with the interval: a whole `grid_step` (1.2 mm of 0.4 mm pieces) left
/// sampled joint jerks of 1.15× the limit to repair on dense CAM, 0.7 four, 0.5 none.
const SPLINE_GRID: f64 = 0.5;
/// …and only while the tangent turns less than this (rad) since the previous grid point.
/// Dense CAM of a 70 mm radius turns 0.011 rad per 0.8 mm; without the limit a program of
/// 0.03 mm chords round 0.3 mm corners ran 16 % slower (the rows and the geometric-jerk
/// estimate saw the corner only at its ends; the knot checks then repaired it).
const SPLINE_GRID_TURN: f64 = 0.02;

/// The cap on ṡ² that every motion along the path within the per-axis TCP limits (jerk
/// `jerk`, acceleration `accel`) obeys at a point of jet `jet` (∞ where it finds none).
///
/// The TCP jerk is p‴ṡ³ + 3p″ṡs̈ + p′s⃛. Across the tangent t = p′/|p′| the s⃛ term vanishes:
/// j⊥ = p‴⊥ṡ³ + 3p″⊥ṡs̈, with ‖j⊥‖₂ ≤ ‖j‖₂ ≤ √3·jerk, and the tangential acceleration
/// |p′|s̈ + (t·p″)ṡ² is at most √3·accel, which bounds |s̈|. So ṡ is at most the positive root
/// of (‖p‴⊥‖ − 3‖p″⊥‖·|t·p″|/|p′|)·v³ − 3√3·accel·‖p″⊥‖/|p′|·v − √3·jerk (found by Newton's
/// method from above, so never below it). Where the curvature is zero (p″ ∥ p′ up to
/// 10⁻⁹ mm⁻¹, whose neglected 3·p″⊥·ṡ·s̈ is a few 10⁻⁵ of the jerk limit at most at the
/// speeds and accelerations the limits allow: the ends of corner blends, of fitted splines
/// clamped G2 onto lines), the jerk is p‴ṡ³ + λ·p′ whatever s̈ and s⃛ are, so its largest
/// axis is at least ṡ³·m, m = min over λ of ‖p‴ + λ·p′‖∞, and ṡ³ ≤ jerk/m. Both are
/// necessary conditions, unlike the planner's geometric-jerk caps (`GEOMETRIC_JERK_SHARE`),
/// which leave room for the s̈ and s⃛ terms; they feed `Variant::BoundJerk`.
fn normal_jerk_cap(jet: &Jet, jerk: f64, accel: f64) -> f64 {
    let p1: Vec3 = jet.d1.fixed_rows::<3>(0).into_owned();
    let p2: Vec3 = jet.d2.fixed_rows::<3>(0).into_owned();
    let p3: Vec3 = jet.d3.fixed_rows::<3>(0).into_owned();
    let n1 = p1.norm();
    if n1 <= 0.0 || p3.amax() <= 0.0 {
        return f64::INFINITY;
    }
    let t = p1 / n1;
    let p2_perp = (p2 - t * t.dot(&p2)).norm();
    if p2_perp <= 1e-9 {
        // min over λ of max_k |p3_k + λ·p1_k|: convex and piecewise linear in λ, least where
        // two of its pieces cross or one is zero.
        let f = |l: f64| (0..3).fold(0.0f64, |m, k| m.max((p3[k] + l * p1[k]).abs()));
        let mut m = f(0.0);
        for k in 0..3 {
            if p1[k] != 0.0 {
                m = m.min(f(-p3[k] / p1[k]));
            }
            for l in k + 1..3 {
                for sg in [1.0, -1.0] {
                    let d = p1[k] - sg * p1[l];
                    if d != 0.0 {
                        m = m.min(f((sg * p3[l] - p3[k]) / d));
                    }
                }
            }
        }
        return if m > 0.0 {
            (jerk / m).powf(2.0 / 3.0)
        } else {
            f64::INFINITY
        };
    }
    let r3 = 3f64.sqrt();
    let c3 = (p3 - t * t.dot(&p3)).norm() - 3.0 * p2_perp * t.dot(&p2).abs() / n1;
    let c1 = 3.0 * r3 * accel * p2_perp / n1;
    let c0 = r3 * jerk;
    if c3 <= 0.0 {
        return f64::INFINITY;
    }
    // f(v) = c3·v³ − c1·v − c0 is convex and increasing from this v on, where f ≥ 0: Newton's
    // steps fall monotonically onto the one positive root.
    let mut v = (2.0 * c0 / c3).cbrt().max((2.0 * c1 / c3).sqrt());
    for _ in 0..60 {
        let f = c3 * v * v * v - c1 * v - c0;
        let d = 3.0 * c3 * v * v - c1;
        if f <= 0.0 || d <= 0.0 {
            break;
        }
        let step = f / d;
        v -= step;
        if step <= 1e-12 * v {
            break;
        }
    }
    v * v
}

/// The raw profile of points a..b of `grid` under `topp`'s solution: (duration, s̈) per interval.
fn raw_pieces(topp: &Topp, grid: &[GridPoint], a: usize, b: usize, out: &mut Vec<(f64, f64)>) {
    out.clear();
    for i in a..b {
        let dt = interval_time(grid[i + 1].s - grid[i].s, topp.x[i], topp.x[i + 1]);
        out.push((dt, topp.u[i]));
    }
}

/// A stretch of a window planned with its own filter window: its first and last points and
/// the window (s).
type Stretch = (usize, usize, f64);

/// A stretch between two stops that `Planner::stretch_windows` plans with its own window:
/// its points a..b of the window, the acceleration share σ it tries, T′ = √(v·T/u) before
/// clamping, and M (`row_jerk_scale`, the largest over its points).
#[derive(Debug, Clone, Copy)]
struct Trial {
    a: usize,
    b: usize,
    sigma: f64,
    t_old: f64,
    m: f64,
}

/// The curl caps' shortest stretch beyond a point (mm), and how many doublings of it are
/// tried (up to 16 mm; a longer stretch's cap is lower, but slowly: the δ needed falls as
/// 1/√length, and a stretch that no longer curls as tightly stops the doubling).
const CURL_D0: f64 = 1.0 / 1024.0;
const CURL_LEVELS: u32 = 15;

/// Rows with a jerk limit: the joints, then X Y Z.
const JERK_ROWS: usize = CART + 3;

/// Each jerk row's A/J over τ = max A/J (`Limits::fir_window`).
fn row_jerk_weights(lim: &Limits) -> [f64; JERK_ROWS] {
    let tau = lim.fir_window(1.0);
    let mut w = [lim.cart_accel / lim.cart_jerk / tau; JERK_ROWS];
    for (w, (a, j)) in w
        .iter_mut()
        .zip(lim.joint_accel.iter().zip(&lim.joint_jerk))
    {
        *w = a / j / tau;
    }
    w
}

/// M of a grid point for `stretch_window`: the largest |∂q_j/∂s|/J_j and |∂p_k/∂s|/J over
/// τ = max A/J, from its rows (a = ∂/∂s over A) and `weights` (A/J over τ per row).
fn row_jerk_scale(g: &GridPoint, weights: &[f64; JERK_ROWS]) -> f64 {
    (0..JERK_ROWS).fold(0.0f64, |m, r| m.max(g.a[r].abs() * weights[r]))
}

/// Whether `x` rises (or stays) to a peak and then only falls (or stays).
fn unimodal(x: &[f64]) -> bool {
    let peak = x
        .iter()
        .enumerate()
        .fold(0, |k, (i, &v)| if v > x[k] { i } else { k });
    x[..=peak].windows(2).all(|p| p[1] >= p[0]) && x[peak..].windows(2).all(|p| p[1] <= p[0])
}

/// The shortest filter window t (s) under which the raw pieces `(dt, s̈)` of a stretch, at
/// rest before and after, hold k·|s̈_r(t′) − s̈_r(t′ − t)| ≤ t for all t′ (the filtered s⃛
/// times k, within 1): from k·max|s̈| (one step from rest) up, each try the window its
/// largest lagged step needs; k·2·max|s̈| holds always. None where that exceeds `max`.
fn stretch_window(pieces: &[(f64, f64)], k: f64, max: f64) -> Option<f64> {
    let mut starts = Vec::with_capacity(pieces.len() + 1);
    let mut t = 0.0;
    let mut peak = 0.0f64;
    for &(dt, u) in pieces {
        if !dt.is_finite() {
            return None;
        }
        starts.push(t);
        t += dt;
        peak = peak.max(u.abs());
    }
    let end = t;
    let at = |x: f64| -> f64 {
        if x < 0.0 || x >= end {
            return 0.0;
        }
        let i = starts.partition_point(|&s| s <= x);
        pieces[i - 1].1
    };
    // f(t′) = s̈_r(t′) − s̈_r(t′ − lag) is piecewise constant, stepping where either term
    // does: at the starts and the end, and those plus lag.
    let swing = |lag: f64| -> f64 {
        let mut m = 0.0f64;
        for &x in starts.iter().chain(std::iter::once(&end)) {
            m = m.max((at(x) - at(x - lag)).abs());
            m = m.max((at(x + lag) - at(x)).abs());
        }
        m
    };
    let mut lag = k * peak;
    for _ in 0..6 {
        if lag > max {
            return None;
        }
        let need = k * swing(lag);
        if need <= lag * (1.0 + 1e-12) {
            return Some(lag);
        }
        lag = need;
    }
    let lag = lag.max(2.0 * k * peak);
    (lag <= max).then_some(lag)
}

/// κ² of the TCP path at `jet` (|p′ × p″|²/|p′|⁶), ‖t‖₁ of its unit tangent, and |p′|.
fn curl_terms(jet: &Jet) -> [f64; 3] {
    let (p1, p2) = (tcp(&jet.d1), tcp(&jet.d2));
    let n = p1.norm();
    if n <= 0.0 {
        return [0.0; 3];
    }
    [
        p1.cross(&p2).norm_squared() / n.powi(6),
        p1.abs().sum() / n,
        n,
    ]
}

/// The TCP speed no motion within per-axis acceleration `a` and jerk `j` can exceed at a
/// point at least `dist` of path from either end of a stretch on which κ² ≥ `k2` and
/// ‖t‖₁ ≤ `tm`; ∞ where none below `v_hi` follows.
///
/// With v the speed, t the unit tangent and a_t = a·t (so v̇ = a_t), ȧ_t = j·t + a·ṫ and
/// a·ṫ = |a − a_t·t|²/v = κ²v³: the rotation of the centripetal acceleration is jerk along
/// the tangent. |j·t| ≤ ‖t‖₁·J and |a_t| ≤ ‖t‖₁·A =: Â per axis, so on the stretch
/// ȧ_t ≥ k2·v³ − tm·J, and with e = v − v* ≥ 0 that is ≥ δ + γ·e (δ = k2·v*³ − tm·J,
/// γ = 3·k2·v*², the tangent of a convex function). If δ > 0 a motion at v* with a_t ≥ 0
/// keeps accelerating (ë ≥ δ + γe), so d(a_t²)/dt ≥ d(2δe + γe²)/dt: a_t ≤ Â bounds e by
/// e_m (2δ·e_m + γ·e_m² = Â²), and ė ≥ √(2δe + γe²) brings e there within
/// T = u/√γ, cosh u = 1 + γ·e_m/δ (e = (δ/γ)(cosh √γt − 1) at least), covering at most
/// v*·T + δ/γ^{3/2}·(sinh u − u): then a_t would pass Â, so the motion must have left the
/// stretch. With a_t < 0 the same holds backwards in time. Where that length is less than
/// `dist`, v* is impossible; it falls as v* rises, so the cap is found by bisection between
/// (tm·J/k2)^⅓, where δ = 0, and `v_hi`.
fn curl_cap(k2: f64, tm: f64, dist: f64, a: f64, j: f64, v_hi: f64) -> f64 {
    if k2 <= 0.0 || dist <= 0.0 || !v_hi.is_finite() {
        return f64::INFINITY;
    }
    let am = tm * a;
    let reach = |v: f64| {
        let delta = k2 * v * v * v - tm * j;
        if delta <= 0.0 {
            return f64::INFINITY;
        }
        let gamma = 3.0 * k2 * v * v;
        let em = (am * am) / (delta + (delta * delta + gamma * am * am).sqrt());
        let u = (1.0 + gamma * em / delta).acosh();
        let g = gamma.sqrt();
        v * u / g + delta / (gamma * g) * (u.sinh() - u)
    };
    if reach(v_hi) >= dist {
        return f64::INFINITY;
    }
    // Bisection in log v (the bracket can span a factor of 100), to 0.1 %.
    let (mut lo, mut hi) = ((tm * j / k2).cbrt().ln(), v_hi.ln());
    while hi - lo > 1e-3 {
        let mid = 0.5 * (lo + hi);
        if reach(mid.exp()) < dist {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi.exp()
}

/// Whether path tangents `a` then `b` reverse the TCP's direction (through such a stop its
/// acceleration may stay on; through any other it must vanish, being continuous).
fn reverses(a: &geom::V6, b: &geom::V6) -> bool {
    let (a, b) = (a.fixed_rows::<3>(0), b.fixed_rows::<3>(0));
    let (na, nb) = (a.norm(), b.norm());
    na > 0.0 && nb > 0.0 && a.dot(&b) <= -(1.0 - 1e-9) * na * nb
}

/// The fastest speed of one axis `dist` away from a point where it is at rest with zero
/// acceleration, moving monotonically (towards it or away from it), within acceleration `a`
/// and jerk `j`: full jerk until full acceleration, then full acceleration (v = (j/2)·(6d/j)^⅔
/// for d ≤ a³/(6j²), then v² = v₁² + 2a·(d − d₁) from v₁ = a²/(2j)). Reachability backwards
/// (or forwards) in time from the rest state: no motion covers `dist` from it faster.
fn brake(dist: f64, a: f64, j: f64) -> f64 {
    let d = dist.max(0.0);
    let d1 = a * a * a / (6.0 * j * j);
    if d <= d1 {
        0.5 * j * (6.0 * d / j).cbrt().powi(2)
    } else {
        let v1 = a * a / (2.0 * j);
        (v1 * v1 + 2.0 * a * (d - d1)).sqrt()
    }
}

/// The cap on ṡ² at path distance `d` from a stop on a line of shape `shape` (before or after
/// it) that every motion within the per-axis TCP acceleration and jerk limits obeys when it
/// is at rest with zero acceleration at the stop: its fastest axis (‖p′‖∞ = m) moves m·d
/// from rest, at most at `brake`(m·d) (the same as s̈ bounded by A/m and s⃛ by J/m).
fn stop_cap(shape: &Shape, d: f64, lim: &Limits) -> f64 {
    let Shape::Line { d: dir, .. } = *shape else {
        return f64::INFINITY;
    };
    let m = dir.fixed_rows::<3>(0).amax();
    if m <= 0.0 || d.is_nan() {
        return f64::INFINITY;
    }
    let v = brake(m * d, lim.cart_accel, lim.cart_jerk) / m;
    v * v
}

/// The least distance in which a motion within acceleration `a` and jerk `j` gains `dv` of
/// speed before reaching speed `vc` with zero acceleration (a crest): before the crest its
/// acceleration is at most min(a, j·τ) τ earlier, so its speed is at least vc − jτ²/2, then
/// linearly less; the distance is the integral of that least speed until it has fallen by
/// `dv`. By symmetry also the least distance in which it loses `dv` after a crest.
fn crest_dist(vc: f64, dv: f64, a: f64, j: f64) -> f64 {
    let dv = dv.max(0.0);
    let dv1 = a * a / (2.0 * j);
    if dv <= dv1 {
        let t = (2.0 * dv / j).sqrt();
        vc * t - j * t * t * t / 6.0
    } else {
        let t1 = a / j;
        let t2 = (dv - dv1) / a;
        vc * t1 - j * t1 * t1 * t1 / 6.0 + (vc - dv1) * t2 - 0.5 * a * t2 * t2
    }
}

/// The highest speed a one-dimensional motion within acceleration `a` and jerk `j` can reach
/// anywhere between two points `len` apart where it is at most `v1` and `v2` (∞ where it
/// finds no cap below `vmax`). Above both, its highest speed is at a crest (zero
/// acceleration), which needs `crest_dist` on either side: the largest vc with
/// crest_dist(vc, vc − v1) + crest_dist(vc, vc − v2) ≤ len (increasing in vc: bisection).
fn crest_cap(v1: f64, v2: f64, len: f64, a: f64, j: f64, vmax: f64) -> f64 {
    let need = |vc: f64| crest_dist(vc, vc - v1, a, j) + crest_dist(vc, vc - v2, a, j);
    let lo = v1.max(v2);
    if lo.is_nan() || lo >= vmax || need(vmax) <= len {
        return f64::INFINITY;
    }
    if need(lo) >= len {
        return lo;
    }
    let (mut lo, mut hi) = (lo, vmax);
    while hi - lo > 1e-9 * hi {
        let mid = 0.5 * (lo + hi);
        if need(mid) <= len {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// A direction of the TCP's position (`dir`, ‖dir‖₁ = 1, so that the per-axis limits bound
/// dir·p̈ by A and dir·p⃛ by J) along which it is at rest with zero acceleration at position
/// dir·p = `at`, moving in direction `sign` on one side of it (`Planner::approach_rest`).
#[derive(Debug, Clone, Copy)]
struct Rest {
    dir: Vec3,
    at: f64,
    sign: f64,
}

impl Rest {
    /// The rest at `c` of the direction ⊥ `rest` (unit-σ TCP directions) along which a motion
    /// in direction `moving` is fastest for the per-axis limits: dir maximises |dir·moving|
    /// over ‖dir‖₁ = 1, dir·rest = 0, a linear function on a polygon, so at one of its
    /// vertices, which lie where one coordinate of dir is zero. `None` where `moving` has no
    /// part across `rest` (a reversal, a straight join).
    fn across(rest: &Vec3, moving: &Vec3, c: &Vec3) -> Option<Rest> {
        let mut best: Option<(f64, Vec3)> = None;
        let mut consider = |w: Vec3| {
            let n = w.abs().sum();
            if n > 0.0 {
                let w = w / n;
                let e = w.dot(moving).abs();
                if e > 1e-9 && best.is_none_or(|b| e > b.0) {
                    best = Some((e, w));
                }
            }
        };
        for k in 0..3 {
            if rest[k] == 0.0 {
                consider(Vec3::ith(k, 1.0));
            }
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let mut w = Vec3::zeros();
            w[i] = rest[j];
            w[j] = -rest[i];
            consider(w);
        }
        let (_, dir) = best?;
        Some(Rest {
            dir,
            at: dir.dot(c),
            sign: dir.dot(moving).signum(),
        })
    }
}

/// Most rests of directions followed at once (`Planner::departures`).
const MAX_DEPARTURES: usize = 8;

/// The TCP part of a 6-vector.
fn tcp(v: &geom::V6) -> Vec3 {
    v.fixed_rows::<3>(0).into_owned()
}

/// Whether the TCP moves monotonically along `r.dir` in direction `r.sign` (or rests) all
/// along `seg`: a line's p′ is constant, a corner blend's p′ = u1 + w·(u2 − u1) with w
/// rising from 0 to 1, so between its ends', and a fitted cubic's dir·p′ is a quadratic in σ,
/// whose least on [0, len] is at an end or at its vertex. Arcs and quintic blends are not
/// followed (their caps are left out, which only weakens the bound).
fn monotone(seg: &Segment, r: &Rest) -> bool {
    let along = |v: &geom::V6| r.dir.dot(&tcp(v)) * r.sign;
    match seg.shape {
        Shape::Line { d, .. } => along(&d) >= 0.0,
        Shape::Corner { u1, u2, .. } => along(&u1) >= 0.0 && along(&u2) >= 0.0,
        Shape::Cubic { c, .. } => {
            // f(σ) = c₁ + 2c₂σ + 3c₃σ² along dir.
            let (a, b, c) = (3.0 * along(&c[3]), 2.0 * along(&c[2]), along(&c[1]));
            let l = seg.len;
            let vertex = -b / (2.0 * a);
            c >= 0.0
                && c + b * l + a * l * l >= 0.0
                && (a == 0.0 || !(vertex > 0.0 && vertex < l) || c - b * b / (4.0 * a) >= 0.0)
        }
        _ => false,
    }
}

/// The cap on ṡ² at a point of jet `jet` from rest `r` (`brake` of the distance along r.dir,
/// over |r.dir·p′|), ∞ where the TCP does not move along r.dir; and whether to go on further
/// from the rest: the cap binds here at `feed` (the segment's, mm/s of |p′|·ṡ), or the TCP
/// does not move along r.dir here. (Further on the distance only grows; a cap left out where
/// the path turns to move faster along r.dir, or speeds up, only weakens the bound. On a
/// raster row that a reversal's rest direction crosses at a quarter, following it to the
/// largest feed from any direction went on for 20 mm and doubled the cost of `hexaglide
/// plan`; to the largest feed from this direction, eagle.gcode's splines still cost 12 %
/// more instructions.)
fn rest_cap(jet: &Jet, r: &Rest, lim: &Limits, feed: f64) -> (f64, bool) {
    let v = brake(
        (r.dir.dot(&tcp(&jet.x)) - r.at).abs(),
        lim.cart_accel,
        lim.cart_jerk,
    );
    let p1 = r.dir.dot(&tcp(&jet.d1)).abs();
    let cap = if p1 > 0.0 {
        (v / p1).powi(2)
    } else {
        f64::INFINITY
    };
    (
        cap,
        p1 == 0.0 || v * tcp(&jet.d1).norm() < feed.min(lim.max_feed) * p1,
    )
}

/// Whether the TCP directions of two path tangents differ by less than `SPLINE_GRID_TURN`.
fn hardly_turns(a: &geom::V6, b: &geom::V6) -> bool {
    let (a, b) = (a.fixed_rows::<3>(0), b.fixed_rows::<3>(0));
    a.normalize().dot(&b.normalize()) >= SPLINE_GRID_TURN.cos()
}

/// σ of the grid points of a segment after its start: `n` equal intervals, the first and last
/// halved repeatedly down to `fine` (lines and arcs; blends are already fine).
fn grid_positions(len: f64, n: usize, kind: SegmentKind, fine: f64) -> Vec<f64> {
    let h = len / n as f64;
    let mut out = Vec::with_capacity(n + 16);
    let levels = if matches!(kind, SegmentKind::Blend | SegmentKind::Spline) {
        0
    } else {
        ((h / fine).log2().floor().max(0.0) as usize).min(6)
    };
    for k in (1..=levels).rev() {
        out.push(h / f64::powi(2.0, k as i32));
    }
    for i in 1..n {
        out.push(h * i as f64);
    }
    for k in 1..=levels {
        out.push(len - h / f64::powi(2.0, k as i32));
    }
    out.push(len);
    out
}

/// The number of items whose key is ≤ s (a partition point) in a list sorted by `key`,
/// trying the last answer and the next two first: the knots of a window ask in increasing s
/// (the binary searches over a window's segments and grid points were 6 % and 4 % of planning
/// a CAM raster program: their elements are large, so each step is a cache miss).
/// A stale hint (the list was drained from the front) only costs the binary search.
fn hinted(hint: &Cell<usize>, n: usize, key: impl Fn(usize) -> f64, s: f64) -> usize {
    let h = hint.get();
    for i in h..(h + 3).min(n + 1) {
        if (i == 0 || key(i - 1) <= s) && (i == n || key(i) > s) {
            hint.set(i);
            return i;
        }
    }
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if key(mid) <= s {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    hint.set(lo);
    lo
}

/// The larger of a ratio so far `r` and a new one `x` ≥ 0: `f64::max` for every number (a NaN
/// `x` is ignored), without its NaN handling of `r` (a ratio so far is never NaN: it starts
/// at 0). A knot folds ~36 ratios; `f64::max`'s NaN checks were a quarter of its checks.
#[inline]
fn worse(r: f64, x: f64) -> f64 {
    if x > r { x } else { r }
}

/// Figures of one run, accumulated while streaming.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    /// Moves pushed.
    pub blocks: u64,
    /// Path segments (after merging and blending).
    pub segments: u64,
    /// Grid points.
    pub grid_points: u64,
    /// Knots emitted.
    pub knots: u64,
    /// Windows planned.
    pub windows: u64,
    /// Repair rounds.
    pub repairs: u64,
    /// Knots still over a limit after `max_repairs` rounds (0 on every test program and on the
    /// 74 corpus programs that plan).
    pub unrepaired: u64,
    /// Duration of the plan (s).
    pub duration_s: f64,
    /// T*₂: time-optimal duration under the same velocity and acceleration limits, no jerk.
    pub bound_s: f64,
    /// T*₂ with the speed caps every jerk-limited motion along the path obeys (`x_jbound`:
    /// `normal_jerk_cap`, `stop_cap`, `rest_cap`, `crest_cap`, `curl_cap`): no plan within the jerk limits
    /// can beat it either, so bound_s / bound_jerk_s is the highest efficiency any such plan
    /// can reach.
    pub bound_jerk_s: f64,
    /// Duration of the Cartesian-only plan (feed, axis and angular limits), before derating.
    pub cartesian_s: f64,
    /// Programmed dwell time (s), part of every duration above.
    pub dwell_s: f64,
    /// Largest joint speed / limit of the Cartesian-only plan (on the grid).
    pub cartesian_joint_velocity_ratio: f64,
    /// Largest joint acceleration / limit of the Cartesian-only plan (on the grid).
    pub cartesian_joint_accel_ratio: f64,
}

impl Stats {
    /// The global feed factor k ≤ 1 that makes the Cartesian-only plan respect every joint
    /// limit: speeds scale with k and accelerations with k² (TOPP-RA's constraints are
    /// homogeneous in (ṡ², s̈), so the plan under (k·F, k²·A) is the plan under (F, A) slowed
    /// by k).
    pub fn derate(&self) -> f64 {
        let kv = 1.0 / self.cartesian_joint_velocity_ratio.max(1e-300);
        let ka = 1.0 / self.cartesian_joint_accel_ratio.max(1e-300).sqrt();
        kv.min(ka).min(1.0)
    }
    /// The derated Cartesian baseline's duration (s).
    pub fn derated_cartesian_s(&self) -> f64 {
        (self.cartesian_s - self.dwell_s) / self.derate() + self.dwell_s
    }
    /// bound / duration.
    pub fn efficiency(&self) -> f64 {
        if self.duration_s > 0.0 {
            self.bound_s / self.duration_s
        } else {
            1.0
        }
    }
    /// bound / jerk-aware bound: the highest `efficiency` a plan within the jerk limits can
    /// reach on this path.
    pub fn jerk_ceiling(&self) -> f64 {
        if self.bound_jerk_s > 0.0 {
            self.bound_s / self.bound_jerk_s
        } else {
            1.0
        }
    }
}

/// Joint path derivatives kept beside each grid point for the baseline's ratios.
#[derive(Debug, Clone, Copy)]
struct PointExtra {
    q1: Joints,
    q2: Joints,
    p2: Vec3,
    /// For the jerk-aware bound's curl caps (`Planner::curl_caps`; zero without figures):
    /// the TCP path's curvature κ², ‖t‖₁ of its unit tangent, and |p′|.
    curl: [f64; 3],
    /// The path from the previous grid point to this one is one C² piece (within a segment,
    /// or across a join where q′ and q″ agree): knots between them may interpolate q′, q″.
    smooth: bool,
}

/// A limit the filtered profile broke: at knot time `t` by `ratio`; `at`: a speed cap (s, x)
/// of a grid point it crossed too fast; `jerk`: a jerk among the limits broken at the knot
/// (the joints' or the TCP's, knot to knot; not the servo-rate samples of `Prev::sampled_jerk`,
/// which a lower speed repairs).
#[derive(Debug, Clone, Copy)]
struct Bad {
    t: f64,
    ratio: f64,
    at: Option<(f64, f64)>,
    jerk: bool,
}

/// The points of `win[..n]` a repair lowers for a stretch [lo, hi] of path: those inside it and
/// the nearest one outside on either side (never the window's start, the committed state).
/// The stretch used to be widened by `grid_step` (1 mm) on each side instead, which at a
/// crawl is seconds of motion: a program of 0.3 mm/s notes (song.gcode) ran 2.2× its
/// envelope for one repair, enclosure.nc 18 % over it.
fn around(win: &[GridPoint], n: usize, lo: f64, hi: f64) -> std::ops::Range<usize> {
    let n = n.min(win.len());
    let first = win[..n]
        .partition_point(|p| p.s < lo)
        .saturating_sub(1)
        .max(1);
    let last = win[..n].partition_point(|p| p.s <= hi) + 1;
    first..last.min(n).max(first)
}

/// Knots between two saved states of a window's knot pass: a repair round resumes from the
/// last one before its first changed raw piece instead of from the window's start (la_peinture's
/// first 30 k lines, instructions: 256 → 64 −1.2 %; 32 and 16 cost more in saved states).
const CHECKPOINT_KNOTS: u64 = 64;

/// The knot pass's state before the knot `knot` (what a repair round resumes from: the knots
/// before it depend only on raw pieces the round did not change, so they would come out
/// bit-identical).
#[derive(Debug, Clone, Copy)]
struct Checkpoint {
    knot: u64,
    prev: Option<Prev>,
    /// Length of `out` (the knots of this window so far are its tail).
    out: usize,
    bad: usize,
    past_commit: bool,
    knot_commit: u64,
    prev_commit: Option<Prev>,
}

/// The previous knot's accelerations, for the jerk check.
#[derive(Debug, Clone, Copy)]
struct Prev {
    t: f64,
    s: f64,
    qdd: Joints,
    pdd: Vec3,
    q: Joints,
    qd: Joints,
    /// The output sampled as the MCU and `verify` see it: the Hermite segments between knots
    /// at the servo period (index of the next sample, the last three samples, how many).
    next_sample: u64,
    samples: [Joints; 3],
    sampled: u8,
}

impl Prev {
    /// Samples the Hermite segment from this knot to `k` at the servo period `h` and returns
    /// the largest third-difference joint jerk / limit (what `verify` measures: a jerk peak
    /// inside a knot period, e.g. a micro-blend crossed in one, shows here and not in the
    /// knots' own accelerations). Updates the sample history.
    fn sampled_jerk(&mut self, k: &Knot, h: f64, jerk: &[f64; 6]) -> f64 {
        // The cubic Hermite of `output::JointSegment::hermite`, positions only.
        let dt = k.t - self.t;
        if dt.is_nan() || dt <= 0.0 {
            return 0.0;
        }
        let dq = k.q - self.q;
        let c2 = (dq * 3.0 / dt - self.qd * 2.0 - k.qd) / dt;
        let c3 = (self.qd + k.qd - dq * 2.0 / dt) / (dt * dt);
        let mut worst: f64 = 0.0;
        let inv_h3 = 1.0 / (h * h * h);
        let scale: [f64; 6] = std::array::from_fn(|j| inv_h3 / jerk[j]);
        loop {
            let t = self.next_sample as f64 * h;
            if t > k.t {
                break;
            }
            self.next_sample += 1;
            let x = t - self.t;
            let q = self.q + (self.qd + (c2 + c3 * x) * x) * x;
            if self.sampled == 3 {
                let d3 = q - self.samples[2] * 3.0 + self.samples[1] * 3.0 - self.samples[0];
                for j in 0..6 {
                    worst = worse(worst, d3[j].abs() * scale[j]);
                }
            }
            self.samples = [self.samples[1], self.samples[2], q];
            self.sampled = (self.sampled + 1).min(3);
        }
        worst
    }
}

/// Reciprocals of the limits times their margins, for the checks of every knot (a division
/// per limit per knot was a tenth of the knot's time).
#[derive(Debug, Clone, Copy)]
struct Inverse {
    joint_velocity: [f64; 6],
    joint_accel: [f64; 6],
    joint_jerk: [f64; 6],
    angular_velocity: f64,
    cart_accel: f64,
    angular_accel: f64,
    cart_jerk: f64,
}

impl Inverse {
    fn new(l: &Limits, c: &Config) -> Inverse {
        let (mv, ma, mj) = (c.velocity_margin, c.accel_margin, c.jerk_margin);
        Inverse {
            joint_velocity: l.joint_velocity.map(|x| 1.0 / (x * mv)),
            joint_accel: l.joint_accel.map(|x| 1.0 / (x * ma)),
            joint_jerk: l.joint_jerk.map(|x| 1.0 / (x * mj)),
            angular_velocity: 1.0 / (l.angular_velocity * mv),
            cart_accel: 1.0 / (l.cart_accel * ma),
            angular_accel: 1.0 / (l.angular_accel * ma),
            // The TCP jerk is checked against the limit itself: the filter window T = 2kA/J
            // bounds it at J·accel_margin on a full swing of the Cartesian acceleration (every
            // rapid of a raster program), over J·jerk_margin by 4.7 %, and each such knot cost
            // a repaired window; jerk_margin is for the joints' servo-rate third differences.
            cart_jerk: 1.0 / l.cart_jerk,
        }
    }
}

/// The streaming planner.
pub struct Planner<'k> {
    kin: &'k dyn Kinematics,
    tool: Tool,
    lim: Limits,
    cfg: Config,
    inv: Inverse,
    path: PathBuilder,
    segs: VecDeque<Segment>,
    /// History (points the filtered motion has not passed yet) then the window from `w0`.
    grid: Vec<GridPoint>,
    extra: Vec<PointExtra>,
    w0: usize,
    topp: Topp,
    aux: Topp,
    x0: f64,
    x0_bound: f64,
    x0_bound_jerk: f64,
    x0_cart: f64,
    raw: Raw,
    next_knot: u64,
    prev: Option<Prev>,
    /// Knots ready to pop; during `plan_window` its tail holds the window's tentative knots
    /// (pushed in place and truncated by a repair round: moving them from a separate buffer
    /// was one copy of every knot).
    out: VecDeque<Knot>,
    finished: bool,
    last_check: f64,
    /// TCP axes that left rest with zero acceleration and have moved monotonically since
    /// (`rest_cap`, with figures only).
    departures: Vec<Rest>,
    /// The stretch between stops that the last window left uncommitted: its filter window
    /// and the path position up to which its points' accelerations are scaled to it
    /// (`Planner::open_stretches`).
    open: Option<(f64, f64)>,
    /// Lookup hints of `segment_at`, `joint_derivatives` and `check_crossings`.
    hints: [Cell<usize>; 3],
    stats: Stats,
}

impl<'k> Planner<'k> {
    /// A planner for machine `kin` with `tool`, starting at rest at TCP pose `start`.
    pub fn new(
        kin: &'k dyn Kinematics,
        tool: Tool,
        start: Pose,
        lim: Limits,
        cfg: Config,
    ) -> Result<Planner<'k>, PlanError> {
        if !(lim.is_valid()
            && cfg.filter_factor.is_finite()
            && cfg.filter_factor > 0.0
            && cfg.accel_share > 0.0
            && cfg.accel_share <= 1.0)
        {
            return Err(PlanError::BadLimits);
        }
        Ok(Planner {
            kin,
            tool,
            lim,
            cfg,
            inv: Inverse::new(&lim, &cfg),
            path: PathBuilder::new(
                &start,
                lim.max_feed,
                lim.default_tolerance,
                cfg.orientation_tolerance,
                cfg.fit_max_chord,
                lim.cart_accel,
            ),
            segs: VecDeque::new(),
            grid: Vec::new(),
            extra: Vec::new(),
            w0: 0,
            topp: Topp::default(),
            aux: Topp::default(),
            x0: 0.0,
            x0_bound: 0.0,
            x0_bound_jerk: 0.0,
            x0_cart: 0.0,
            raw: Raw::new(lim.fir_window(cfg.filter_factor * cfg.accel_share)),
            next_knot: 0,
            prev: None,
            out: VecDeque::new(),
            finished: false,
            last_check: f64::NEG_INFINITY,
            departures: Vec::new(),
            open: None,
            hints: [Cell::new(0), Cell::new(0), Cell::new(0)],
            stats: Stats::default(),
        })
    }

    /// Queues one move; plans whatever windows became ready.
    pub fn push(&mut self, m: &Move) -> Result<(), PlanError> {
        if self.finished {
            return Err(PlanError::Finished { line: m.line });
        }
        self.stats.blocks += 1;
        self.path.push(m)?;
        self.drain_path()
    }

    /// Ends the program: plans the rest, to a stop.
    pub fn finish(&mut self) -> Result<(), PlanError> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        self.path.finish()?;
        self.drain_path()?;
        while self.grid.len() >= self.w0 + 2 && self.window_ready() {
            self.plan_window(false)?;
        }
        self.plan_window(true)
    }

    /// The next knot, if one is ready.
    pub fn pop(&mut self) -> Option<Knot> {
        self.out.pop_front()
    }

    /// Knots ready now.
    pub fn ready(&self) -> usize {
        self.out.len()
    }

    /// What the planner holds now: (segments, grid points, raw profile pieces, ready knots).
    /// Bounded by the look-ahead window, not by the program (`tests/plan.rs`).
    pub fn buffered(&self) -> (usize, usize, usize, usize) {
        (
            self.segs.len() + self.path.out.len(),
            self.grid.len(),
            self.raw.pieces.len(),
            self.out.len(),
        )
    }

    /// Figures so far (complete after `finish`).
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The limits in use.
    pub fn limits(&self) -> &Limits {
        &self.lim
    }

    /// The method parameters in use.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    fn window_ready(&self) -> bool {
        match (self.grid.get(self.w0), self.grid.last()) {
            (Some(a), Some(b)) => {
                b.s - a.s >= self.cfg.lookahead || self.grid.len() >= self.cfg.max_window_points
            }
            _ => false,
        }
    }

    fn drain_path(&mut self) -> Result<(), PlanError> {
        while let Some(seg) = self.path.out.pop_front() {
            self.stats.segments += 1;
            self.add_segment(seg)?;
        }
        Ok(())
    }

    /// The constraints of the path at s on `seg`.
    fn point(&mut self, seg: &Segment, s: f64) -> Result<(GridPoint, PointExtra, Jet), PlanError> {
        let jet = seg.eval(s);
        let (pp, d1, d2) = geom::platform(&jet, self.tool.length);
        let pd = self
            .kin
            .path_derivatives(&pp, &d1, &d2)
            .map_err(|e| self.ik_error(seg, s, &jet, e))?;
        if s - self.last_check >= self.cfg.check_step || seg.stop.is_some() && s >= seg.s1() {
            self.last_check = s;
            self.check(seg, s, &jet, &pp)?;
        }
        let l = &self.lim;
        let mut a = [0.0; crate::topp::ROWS];
        let mut b = [0.0; crate::topp::ROWS];
        let mut x_joint = f64::INFINITY;
        for j in 0..6 {
            a[j] = pd.dq[j] / l.joint_accel[j];
            b[j] = pd.ddq[j] / l.joint_accel[j];
            let q1 = pd.dq[j].abs();
            if q1 > 0.0 {
                x_joint = x_joint.min((l.joint_velocity[j] / q1).powi(2));
            }
        }
        let mut x_cart = f64::INFINITY;
        let mut x_jerk = f64::INFINITY;
        // Geometric jerk p‴·ṡ³ ≤ share·J (the filter bounds the p′·s⃛ term).
        let jerk_budget = l.cart_jerk
            * if matches!(seg.shape, Shape::Corner { .. }) {
                CORNER_JERK_SHARE
            } else {
                GEOMETRIC_JERK_SHARE
            };
        for k in 0..3 {
            a[CART + k] = jet.d1[k] / l.cart_accel;
            b[CART + k] = jet.d2[k] / l.cart_accel;
            a[CART + 3 + k] = jet.d1[3 + k] / l.angular_accel;
            b[CART + 3 + k] = jet.d2[3 + k] / l.angular_accel;
            let w = jet.d1[3 + k].abs();
            if w > 0.0 {
                x_cart = x_cart.min((l.angular_velocity / w).powi(2));
            }
            let p3 = jet.d3[k].abs();
            if p3 > 0.0 {
                x_jerk = x_jerk.min((jerk_budget / p3).cbrt().powi(2));
            }
        }
        let p1 = match seg.shape {
            Shape::Cubic { speed, .. } | Shape::Quintic { speed, .. } => speed,
            _ => jet.d1.fixed_rows::<3>(0).norm(),
        };
        if p1 > 0.0 {
            x_cart = x_cart.min((seg.feed / p1).powi(2));
        }
        let w1 = jet.d1.fixed_rows::<3>(3).norm();
        if w1 > 0.0 && seg.ang_feed.is_finite() {
            x_cart = x_cart.min((seg.ang_feed / w1).powi(2));
        }
        let gp = GridPoint {
            s,
            a,
            b,
            x_cart,
            x_joint,
            x_jerk,
            x_jbound: if self.cfg.figures {
                normal_jerk_cap(&jet, l.cart_jerk, l.cart_accel)
            } else {
                f64::INFINITY
            },
            // The envelope's own cap (the bound keeps the exact feed).
            x_repair: if seg.kind == SegmentKind::Blend {
                x_cart * (BLEND_FEED_SHARE * BLEND_FEED_SHARE)
            } else {
                f64::INFINITY
            },
            x_erode: f64::INFINITY,
            a_scale: 1.0,
            stop: false,
            repaired: false,
            dwell: 0.0,
            line: seg.line,
        };
        let ex = PointExtra {
            q1: pd.dq,
            q2: pd.ddq,
            p2: jet.d2.fixed_rows::<3>(0).into_owned(),
            curl: if self.cfg.figures {
                curl_terms(&jet)
            } else {
                [0.0; 3]
            },
            smooth: true,
        };
        Ok((gp, ex, jet))
    }

    fn ik_error(&self, seg: &Segment, s: f64, jet: &Jet, e: IkError) -> PlanError {
        PlanError::Workspace {
            line: seg.line,
            s,
            pose: geom::pose(&jet.x),
            violations: vec![Violation::Ik(e)],
        }
    }

    fn check(&self, seg: &Segment, s: f64, jet: &Jet, platform: &Pose) -> Result<(), PlanError> {
        let mut violations = Vec::new();
        self.kin.check(platform, &mut |v| violations.push(v));
        if violations.is_empty() {
            Ok(())
        } else {
            Err(PlanError::Workspace {
                line: seg.line,
                s,
                pose: geom::pose(&jet.x),
                violations,
            })
        }
    }

    fn add_segment(&mut self, seg: Segment) -> Result<(), PlanError> {
        if seg.len <= 0.0 {
            // A standstill only (a dwell): add it to the last point.
            if self.grid.is_empty() {
                let (mut gp, ex, _) = self.point(&seg, seg.s0)?;
                gp.stop = true;
                self.push_point(gp, ex);
            }
            if let (Some(last), Some(d)) = (self.grid.last_mut(), seg.stop) {
                last.stop = true;
                last.dwell += d;
            }
            self.segs.push_back(seg);
            return Ok(());
        }
        self.segs.push_back(seg);
        if self.cfg.figures {
            // Directions that left rest keep their caps while the TCP moves on monotonically
            // along them (checked on every segment, also the spline pieces not gridded); the
            // direction across the first line of a corner blend leaves rest with zero
            // acceleration at the blend's start (`rest_cap`). A newer rest of the same
            // direction is nearer, so its caps are lower; at most `MAX_DEPARTURES` are kept
            // (dropping one only weakens the bound).
            self.departures.retain(|r| monotone(&seg, r));
            if let Shape::Corner { c, u1, u2, .. } = seg.shape
                && let Some(r) = Rest::across(&tcp(&u1), &tcp(&u2), &tcp(&c))
            {
                self.departures
                    .retain(|o| o.dir != r.dir || o.sign != r.sign);
                if self.departures.len() == MAX_DEPARTURES {
                    self.departures.remove(0);
                }
                self.departures.push(r);
            }
        }
        // A fitted spline is C² across its pieces: its grid need not stop at every piece (a
        // CAM chord of 0.4 mm), only about every `SPLINE_GRID·grid_step` and at its end.
        if seg.coarse
            && seg.stop.is_none()
            && let Some(last) = self.grid.last()
            && !last.stop
            && seg.s1() - last.s < SPLINE_GRID * self.cfg.grid_step
            && self
                .path
                .out
                .front()
                .is_some_and(|g| g.kind == SegmentKind::Spline)
            // Only where the path hardly turns: the grid must resolve the curvature (a
            // 0.3 mm corner radius of 0.03 mm chords turned 100° between two points).
            && hardly_turns(&self.segment_at(last.s).eval(last.s).d1, &seg.eval(seg.s1()).d1)
        {
            return Ok(());
        }

        // Two intervals per segment; one on a spline piece that hardly turns (two on 0.4 mm
        // pieces of dense CAM doubled its grid; one on every piece left a CAM program with
        // 1 mm pieces round its curves 5 % slower).
        let gentle = seg.kind == SegmentKind::Spline
            && hardly_turns(&seg.eval(seg.s0).d1, &seg.eval(seg.s1()).d1);
        let n = ((seg.len / self.cfg.grid_step).ceil() as usize).max(if gentle { 1 } else { 2 });
        let n = if seg.kind == SegmentKind::Blend {
            // A sharp corner is a deep dip of the envelope: twice the points.
            let (a, b) = (seg.eval(seg.s0).d1, seg.eval(seg.s1()).d1);
            let turn = (a.normalize() - b.normalize()).norm();
            let min = if turn > 0.1 {
                2 * BLEND_INTERVALS
            } else {
                BLEND_INTERVALS
            };
            n.max(min).next_multiple_of(2)
        } else {
            n
        };
        // Joins without an arc are C² by construction (blends are G2 with their lines, lines
        // join lines only where tangent): nothing to cap, and knots may interpolate across.
        let mut join_smooth = self.grid.last().is_some_and(|g| !g.stop);
        // The join point is also the start of this segment: its feed caps hold there too (a
        // rapid running tangentially into a slow G1 must arrive at the G1's feed, not pass the
        // join at the rapid's and slow down inside the G1).
        if join_smooth
            && let Some(prev) = self.segs.iter().rev().nth(1)
            && (prev.feed != seg.feed || prev.ang_feed != seg.ang_feed)
        {
            let (gp, _, _) = self.point(&seg, seg.s0)?;
            if let Some(last) = self.grid.last_mut() {
                last.x_cart = last.x_cart.min(gp.x_cart);
            }
        }
        if self.cfg.figures
            && !matches!(seg.shape, Shape::Line { .. })
            && let Some(last) = self.grid.last_mut()
            && (last.s - seg.s0).abs() <= 1e-9
        {
            // The join is also this segment's start, where its own jet holds (a corner blend's
            // χ‴ starts there; the line before it has none, nor has a line itself).
            last.x_jbound = last.x_jbound.min(normal_jerk_cap(
                &seg.eval(seg.s0),
                self.lim.cart_jerk,
                self.lim.cart_accel,
            ));
        }
        if self.grid.is_empty() {
            let (mut gp, ex, _) = self.point(&seg, seg.s0)?;
            gp.stop = true;
            self.push_point(gp, ex);
        } else if let Some(last) = self.grid.last()
            && !last.stop
            && (seg.kind == SegmentKind::Arc
                || self.segs.iter().rev().nth(1).map(|g| g.kind) == Some(SegmentKind::Arc))
        {
            // A join without a stop: cap the speed so that the step of q″·ṡ² (a curvature
            // step left unblended, e.g. line → tangent arc under `G64 P0`) is at most
            // J·servo period, a bounded discrete jerk. A blended join is C² and needs none.
            let (_, ex, _) = self.point(&seg, seg.s0)?;
            let prev = self.extra[self.extra.len() - 1];
            let close = |a: &Joints, b: &Joints| (a - b).amax() <= 1e-9 * (1.0 + a.amax());
            join_smooth = close(&ex.q1, &prev.q1) && close(&ex.q2, &prev.q2);
            let h = self.cfg.servo_period * self.cfg.jerk_margin;
            let mut cap = f64::INFINITY;
            for j in 0..6 {
                let d = (ex.q2[j] - prev.q2[j]).abs();
                if d > 1e-12 {
                    cap = cap.min(self.lim.joint_jerk[j] * h / d);
                }
            }
            for k in 0..3 {
                let d = (ex.p2[k] - prev.p2[k]).abs();
                if d > 1e-12 {
                    cap = cap.min(self.lim.cart_jerk * h / d);
                }
            }
            if let Some(last) = self.grid.last_mut() {
                last.x_jerk = last.x_jerk.min(cap);
            }
        }
        // A line leaving a stop at rest: its departure is jerk-limited (`stop_cap`).
        let departs =
            self.cfg.figures
                && self.grid.last().is_some_and(|g| g.stop)
                && !self.segs.iter().rev().nth(1).is_some_and(|p| {
                    p.len > 0.0 && reverses(&p.eval(p.s1()).d1, &seg.eval(seg.s0).d1)
                });
        // At a crawl ṡ·T is shorter than `FINE_STEP`: the ends are refined to a share of it.
        let fine = FINE_STEP.min(SLOW_FINE_SHARE * seg.feed * self.raw.window);
        let sigmas = grid_positions(seg.len, n, seg.kind, fine);
        let m = sigmas.len();
        for (i, &sigma) in sigmas.iter().enumerate() {
            let i = i + 1;
            let n = m;
            let s = if i == n { seg.s1() } else { seg.s0 + sigma };
            let (mut gp, mut ex, _) = self.point(&seg, s)?;
            ex.smooth = i > 1 || join_smooth;
            if i == n
                && let Some(d) = seg.stop
            {
                gp.stop = true;
                gp.dwell = d;
            }
            // Geometric joint jerk q‴·ṡ³ with q‴ from the exact q″ of neighbouring points of
            // this segment (a step of q″ at a join is capped above, as a curvature step).
            if i > 1 {
                let prev = &self.extra[self.extra.len() - 1];
                let ds = s - self.grid[self.grid.len() - 1].s;
                if ds > 0.0 {
                    let mut cap = f64::INFINITY;
                    for j in 0..6 {
                        let q3 = ((ex.q2[j] - prev.q2[j]) / ds).abs();
                        if q3 > 0.0 {
                            cap = cap.min(
                                (GEOMETRIC_JERK_SHARE * self.lim.joint_jerk[j] / q3)
                                    .cbrt()
                                    .powi(2),
                            );
                        }
                    }
                    gp.x_jerk = gp.x_jerk.min(cap);
                    let n = self.grid.len();
                    self.grid[n - 1].x_jerk = self.grid[n - 1].x_jerk.min(cap);
                }
            }
            if departs {
                gp.x_jbound = gp.x_jbound.min(stop_cap(&seg.shape, s - seg.s0, &self.lim));
            }
            if !self.departures.is_empty() {
                let (jet, lim) = (seg.eval(s), &self.lim);
                self.departures.retain(|r| {
                    let (cap, binds) = rest_cap(&jet, r, lim, seg.feed);
                    gp.x_jbound = gp.x_jbound.min(cap);
                    binds
                });
            }
            let stops = gp.stop;
            self.push_point(gp, ex);
            if stops && self.cfg.figures {
                self.approach_caps(&seg);
            }
            if self.window_ready() {
                self.plan_window(false)?;
            }
        }
        // An axis that moves along the first line of a corner blend and rests along the
        // second comes to rest with zero acceleration at the blend's end.
        if self.cfg.figures
            && let Shape::Corner { c, u1, u2, .. } = seg.shape
            && let Some(r) = Rest::across(&tcp(&u2), &tcp(&u1), &tcp(&c))
        {
            self.approach_rest(&r, seg.s1());
        }
        Ok(())
    }

    /// The approach of an axis to its rest `r` at path parameter `s_rest` (the end of the last
    /// segment): `rest_cap` on the window's points before it, back through the segments along
    /// which the axis moves monotonically towards it, as far as the cap can bind. Like
    /// `approach_caps`, only the window's points after its committed start get one.
    fn approach_rest(&mut self, r: &Rest, s_rest: f64) {
        let Some(mut j) = self.segs.len().checked_sub(1) else {
            return;
        };
        let mut i = self.grid.len();
        while i > self.w0 + 1 {
            i -= 1;
            let s = self.grid[i].s;
            if s >= s_rest {
                continue;
            }
            while j > 0 && self.segs[j].s0 > s {
                j -= 1;
                if !monotone(&self.segs[j], r) {
                    return;
                }
            }
            if self.segs[j].s0 > s {
                return;
            }
            let seg = &self.segs[j];
            let (cap, binds) = rest_cap(&seg.eval(s), r, &self.lim, seg.feed);
            let g = &mut self.grid[i];
            g.x_jbound = g.x_jbound.min(cap);
            if !binds {
                return;
            }
        }
    }

    /// The jerk-limited approach to a stop at the end of line `seg`, just gridded: its points'
    /// `x_jbound` (`stop_cap`). Only where the next segment is known and does not reverse along
    /// the line (through a reversal the acceleration need not vanish at the stop) or the
    /// stop dwells. Only the window's points get one: a cap missed on a committed point only
    /// weakens the bound (and binds only within the braking distance from full feed, 19 mm at
    /// the default limits, inside `Config::reserve`).
    fn approach_caps(&mut self, seg: &Segment) {
        if !matches!(seg.shape, Shape::Line { .. }) {
            return;
        }
        let dwells = seg.stop.is_some_and(|d| d > 0.0);
        let next = self.path.out.front();
        if !dwells && next.is_none_or(|n| reverses(&seg.eval(seg.s1()).d1, &n.eval(n.s0).d1)) {
            return;
        }
        let end = seg.s1();
        for g in self.grid[self.w0..].iter_mut().rev().skip(1) {
            if g.s < seg.s0 {
                break;
            }
            g.x_jbound = g.x_jbound.min(stop_cap(&seg.shape, end - g.s, &self.lim));
        }
    }

    fn push_point(&mut self, gp: GridPoint, ex: PointExtra) {
        self.stats.grid_points += 1;
        self.grid.push(gp);
        self.extra.push(ex);
    }

    /// Plans the current window and commits its first half (all of it if `last`).
    fn plan_window(&mut self, last: bool) -> Result<(), PlanError> {
        let w0 = self.w0;
        let n = self.grid.len() - w0;
        if n == 0 {
            return Ok(());
        }
        if n == 1 {
            if last {
                self.final_standstill();
            }
            return Ok(());
        }
        self.stats.windows += 1;
        let kc = if last {
            n - 1
        } else {
            let win = &self.grid[w0..];
            let (s0, s1) = (win[0].s, win[n - 1].s);
            // Commit all but the last `reserve` mm (at least half the window): the stop at the
            // window's end cannot reach back further than a stopping distance.
            let keep_from = (s1 - self.cfg.reserve).max(s0 + 0.5 * (s1 - s0));
            let by_s = win.partition_point(|p| p.s <= keep_from).saturating_sub(1);
            let kc = by_s.clamp(1, n - 1);
            // Back to the last stop in the later half of that, if any: a stretch between two
            // stops is planned with its own window only where a window commits it whole
            // (`stretch_windows`), and a commit point inside one split it into two planned
            // with T (Alien_Face's 49 mm rapid 25 % over its S-curve; corpus: geometric
            // mean of durations −0.11 %, song −2.4 %, Alien_Face −1.5 %, enclosure +0.2 %,
            // no other slower by 0.05 %, planning as before).
            (kc / 2..=kc)
                .rev()
                .find(|&j| j > 0 && win[j].stop)
                .unwrap_or(kc)
        };
        if self.stats.windows == 1 && self.grid[w0].dwell > 0.0 {
            self.raw.push(self.grid[w0].dwell, 0.0, 0.0);
            self.stats.dwell_s += self.grid[w0].dwell;
        }
        let (len0, t_end0, s_end0) = (self.raw.pieces.len(), self.raw.t_end, self.raw.s_end);
        let (knot0, prev0, out0) = (self.next_knot, self.prev, self.out.len());
        let variant = Variant::Envelope {
            v: self.cfg.velocity_margin,
            a: self.cfg.accel_margin * self.cfg.accel_share,
        };
        let w = self.raw.window;
        // Envelope, then its dips held for T (topp::erode), then the envelope under those caps.
        for g in &mut self.grid[w0..] {
            g.x_erode = f64::INFINITY;
        }
        self.topp.solve(&self.grid[w0..], variant, self.x0);
        let mut stretches = self.stretch_windows(kc, n, variant, w);
        let (opens, open_next) = self.open_stretches(kc, n, variant, w);
        // Dips are held for the window of the open stretch they lie in, elsewhere for T: held
        // for their own shorter windows, the dips of stretches a window commits whole let
        // DXF473 past its TCP jerk (3.0×) and feed (1.00018) limits at the servo period.
        let window_at = |i: usize| {
            opens
                .iter()
                .find(|o| o.0 <= i && i <= o.1)
                .map_or(w, |o| o.2)
        };
        let (mut resolve, eroded) = erode(&mut self.grid[w0..], &self.topp.x, window_at, variant);
        for &o in &opens {
            if o.2 < w {
                let k = stretches.partition_point(|s| s.0 < o.0);
                stretches.insert(k, o);
            }
        }
        let mut round = 0;
        // The first passes of a window stop T after their first failing knot (`early` of
        // them): the repair there changes the raw profile from about that point on, so every
        // knot past it would be computed again (half a window per repaired window on average;
        // la_peinture's repairs were 15 % of its planning). Later passes run to the end and
        // collect every failing knot, so that a window of many failing spots is repaired in
        // few rounds, all at once, as before.
        let mut early = EARLY_STOPS;
        let mut bad: Vec<Bad> = Vec::new();
        let mut commit;
        let mut knot_commit;
        let mut prev_commit;
        let mut past_commit;
        // A repair round's envelope differs from the last round's from some raw piece on (a
        // lowered cap and the deceleration into it); the knots before that piece are the
        // last round's. Resuming there rather than at the window's start: tball-pocket (slow
        // long windows, 50 000 knots each) computed 4.2 knots per committed one.
        let mut checkpoints: Vec<Checkpoint> = Vec::new();
        let (mut old_x, mut old_u) = (Vec::new(), Vec::new());
        let mut piece_t = Vec::with_capacity(n);
        // The points whose caps changed since the envelope was last solved: those `erode`
        // capped (kept even where no cap fell below the solution, which skips the re-solve:
        // the caps still lower K_i, and a repair's re-solve must see them), then those each
        // repair lowered.
        let mut dirty = eroded;
        // The acceleration scales a repair round lowered, with their old values.
        let mut weakened: Vec<(usize, f64)> = Vec::new();
        loop {
            if resolve {
                self.topp
                    .resolve(&self.grid[w0..], variant, self.x0, dirty.clone(), n);
                if self.topp.forced && !weakened.is_empty() {
                    // Weaker braking left the committed start unable to stop in time (tiger.nc
                    // under servo-rate TCP jerk repairs: a forced stop, joint jerk 21×): the
                    // round keeps its lowered caps and gives its lowered accelerations back
                    // (latest first: a point two failing knots lowered gets its first value).
                    for &(i, a) in weakened.iter().rev() {
                        self.grid[w0 + i].a_scale = a;
                    }
                    let lo = weakened.iter().map(|w| w.0).min().unwrap_or(0);
                    let hi = weakened.iter().map(|w| w.0).max().unwrap_or(0) + 1;
                    self.topp
                        .resolve(&self.grid[w0..], variant, self.x0, lo..hi, n);
                }
                weakened.clear();
                dirty = n..0;
            }
            resolve = true;
            // Raw profile of the whole window; knots are checked up to T past the commit point
            // (their filter window reaches back into raw committed now) but only emitted up to it.
            commit = (self.raw.pieces.len(), self.raw.t_end, self.raw.s_end);
            piece_t.clear();
            // The window of the stretch starting at point i, and of the one ending there
            // (`stretches` is in path order, so sorted by either end).
            let window_of = |i: usize| {
                let k = stretches.binary_search_by_key(&i, |s| s.0);
                k.ok().map(|k| stretches[k].2)
            };
            let window_to = |i: usize| {
                let k = stretches.binary_search_by_key(&i, |s| s.1);
                k.ok().map(|k| stretches[k].2)
            };
            if self.grid[w0].stop {
                // The last window committed this stop's standstill for the window it was
                // reached with; the stretch leaving it may need a longer one.
                let (now, next) = (
                    self.raw.window_at(self.raw.t_end),
                    window_of(0).unwrap_or(w),
                );
                self.raw.push((next - now).max(0.0), 0.0, 0.0);
                self.raw.switch(self.raw.t_end, next);
            }
            let mut committed = false;
            for i in 0..n - 1 {
                piece_t.push(self.raw.t_end);
                let delta = self.grid[w0 + i + 1].s - self.grid[w0 + i].s;
                let (xa, xb) = (self.topp.x[i], self.topp.x[i + 1]);
                let mut dt = interval_time(delta, xa, xb);
                if !dt.is_finite() {
                    dt = 2.0 * delta / 1e-3; // unreachable in practice: every cap has a floor
                }
                self.raw.push(dt, xa.sqrt(), self.topp.u[i]);
                let g = &self.grid[w0 + i + 1];
                if g.stop {
                    let (tl, tr) = (window_to(i + 1), window_of(i + 1));
                    // The program's end needs only the window it is reached with (the
                    // filtered motion rests that long after the raw), and no switch.
                    let end = last && i + 2 == n;
                    let hold = if end {
                        tl.unwrap_or(w)
                    } else {
                        tl.unwrap_or(w).max(tr.unwrap_or(w))
                    };
                    if i + 1 == kc && !end {
                        // Committed: the standstill of the window it is reached with; the
                        // next window adds what the stretch it plans from here needs (it
                        // cannot be known here, and T for it cost T − T′ at every window
                        // boundary, now mostly at stops).
                        let reached = tl.unwrap_or(w);
                        self.raw.push(reached + g.dwell, 0.0, 0.0);
                        commit = (self.raw.pieces.len(), self.raw.t_end, self.raw.s_end);
                        committed = true;
                        self.raw.push(hold - reached, 0.0, 0.0);
                    } else {
                        self.raw.push(hold + g.dwell, 0.0, 0.0);
                    }
                    if end {
                        // Nothing follows.
                    } else if let Some(t) = tr {
                        self.raw.switch(self.raw.t_end, t);
                    } else if tl.is_some() {
                        self.raw.switch(self.raw.t_end, w);
                    }
                }
                if i + 1 == kc && !committed {
                    commit = (self.raw.pieces.len(), self.raw.t_end, self.raw.s_end);
                }
            }
            let t_commit = commit.1;
            let t_check = if last {
                self.raw.t_end
            } else {
                (t_commit + w).min(self.raw.t_end)
            };
            let start = Checkpoint {
                knot: knot0,
                prev: prev0,
                out: out0,
                bad: 0,
                past_commit: false,
                knot_commit: knot0,
                prev_commit: prev0,
            };
            let cp = if round == 0 {
                checkpoints.clear();
                start
            } else {
                // Piece i is (x_i, x_i+1, u_i): the first that changed, and when it starts.
                let x = &self.topp.x;
                let changed = (0..n - 1)
                    .find(|&i| {
                        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
                        !(same(old_u[i], self.topp.u[i]) && same(old_x[i + 1], x[i + 1]))
                    })
                    .map_or(f64::INFINITY, |i| piece_t[i]);
                let period = self.cfg.knot_period;
                let k = checkpoints.partition_point(|c| (c.knot as f64 * period) < changed);
                checkpoints.truncate(k.max(1));
                checkpoints.last().copied().unwrap_or(start)
            };
            self.next_knot = cp.knot;
            self.prev = cp.prev;
            self.out.truncate(cp.out);
            bad.truncate(cp.bad);
            past_commit = cp.past_commit;
            knot_commit = cp.knot_commit;
            prev_commit = cp.prev_commit;
            let bad0 = bad.len();
            let mut stop_at = f64::INFINITY;
            let mut cut = false;
            loop {
                let t = self.next_knot as f64 * self.cfg.knot_period;
                if t > t_check {
                    break;
                }
                if t > stop_at {
                    cut = true;
                    early -= 1;
                    break;
                }
                if (self.next_knot - knot0) % CHECKPOINT_KNOTS == 0
                    && checkpoints.last().is_none_or(|c| c.knot < self.next_knot)
                {
                    checkpoints.push(Checkpoint {
                        knot: self.next_knot,
                        prev: self.prev,
                        out: self.out.len(),
                        bad: bad.len(),
                        past_commit,
                        knot_commit,
                        prev_commit,
                    });
                }
                if t > t_commit && !past_commit {
                    // The state after the last committed knot (kept once, not per knot).
                    past_commit = true;
                    knot_commit = self.next_knot;
                    prev_commit = self.prev;
                }
                let st = self.raw.filtered(t);
                let (knot, qdd, pdd, ratio) = match self.knot(t, st) {
                    Ok(k) => k,
                    Err(e) => {
                        self.out.truncate(out0); // nothing tentative is left to pop
                        return Err(e);
                    }
                };
                if ratio > 1.0 + 1e-7 {
                    // Which kind of limit, only for the rare knot that fails (kept out of
                    // `knot`: its two ratios cost 1 % of la_peinture's instructions).
                    let jerk = self.knot_jerk(t, &qdd, &pdd) > 1.0 + 1e-7;
                    bad.push(Bad {
                        t,
                        ratio,
                        at: None,
                        jerk,
                    });
                }
                if let Some((pt, ps)) = self.prev.as_ref().map(|p| (p.t, p.s)) {
                    self.check_crossings(pt, ps, t, st.s, &mut bad);
                }
                // Updated in place: a copy of `Prev` per knot was a share of the planner's
                // memcpy (9 % of its instructions on dense CAM).
                match self.prev.as_mut() {
                    Some(p) => {
                        let r = p.sampled_jerk(&knot, self.cfg.servo_period, &self.lim.joint_jerk)
                            / self.cfg.jerk_margin;
                        if r > 1.0 + 1e-7 {
                            bad.push(Bad {
                                t,
                                ratio: r,
                                at: None,
                                jerk: false,
                            });
                        }
                        p.t = t;
                        p.s = st.s;
                        p.qdd = qdd;
                        p.pdd = pdd;
                        p.q = knot.q;
                        p.qd = knot.qd;
                    }
                    None => {
                        self.prev = Some(Prev {
                            t,
                            s: st.s,
                            qdd,
                            pdd,
                            q: knot.q,
                            qd: knot.qd,
                            next_sample: 0,
                            samples: [Joints::zeros(); 3],
                            sampled: 0,
                        })
                    }
                }
                self.next_knot += 1;
                if t <= t_commit {
                    self.out.push_back(knot);
                }
                if early > 0 && bad.len() > bad0 && stop_at.is_infinite() {
                    stop_at = t + w;
                }
            }
            if !past_commit {
                knot_commit = self.next_knot;
                prev_commit = self.prev;
            }
            if bad.is_empty() {
                break; // a pass that found nothing ran to the end
            }
            if round >= self.cfg.max_repairs && !cut {
                self.stats.unrepaired += bad.len() as u64;
                break;
            }
            if round >= self.cfg.max_repairs {
                // Out of repairs, the pass cut short: check the rest of the window as it is.
                early = 0;
                resolve = false;
            } else {
                round += 1;
                self.stats.repairs += 1;
                let win = &mut self.grid[w0..];
                for b in &bad {
                    // A speed cap the filter overshot: hold the raw profile at that cap for T
                    // around the point, like `erode`.
                    if let Some((s, x)) = b.at {
                        let r = 0.7 * x.sqrt() * w;
                        let mut held = false;
                        for i in around(win, n, s - r, s + r) {
                            let p = &mut win[i];
                            held |= x < p.x_repair;
                            dirty = dirty.start.min(i)..dirty.end.max(i + 1);
                            p.x_repair = p.x_repair.min(x);
                            p.repaired = true;
                        }
                        if held {
                            continue;
                        }
                        // The hold is in place and the filter still overshoots: the committed
                        // start brakes at the envelope's edge into it and cannot reach its first
                        // points in time (the window's start was committed on a ramp into a dip
                        // the last window's knots did not reach). Lower what it can reach, as
                        // below; holding again changed nothing and left a knot unrepaired after
                        // 16 rounds (a proptest polyline: F12230 into F344).
                    }
                    // Anything else: lower the raw profile the filter averaged into this knot.
                    // Where a knot's jerk still fails in the later half of the rounds, its
                    // acceleration too: the filter's s⃛ is the raw s̈'s swing over T, which a
                    // lower speed alone need not shrink (LHchips4's one unrepaired knot, TCP
                    // jerk 1.012× after 16 rounds; from the first round, the program took
                    // 17 % longer).
                    let (lo, hi) = (self.raw.raw_s(b.t - w), self.raw.raw_s(b.t));
                    // At least 2 % below the speed there, at most 5 % in x: 15 % (0.9/ratio, at
                    // most 0.85) slowed whole stretches for a knot 10⁻⁵ over its limit; gentler,
                    // the 74 corpus programs took 0.07 % less time (flowsnake −3 %, song −1.8 %),
                    // none longer, with 2 % more repair rounds. Before `erode` let repair caps
                    // be, it left LHchips4's knots unrepaired.
                    let f = (0.98 / b.ratio).clamp(0.25, 0.95);
                    for i in around(win, n, lo, hi) {
                        let p = &mut win[i];
                        dirty = dirty.start.min(i)..dirty.end.max(i + 1);
                        p.x_repair = p.x_repair.min(self.topp.x[i] * f).max(floor(p));
                        p.repaired = true;
                        if b.jerk && 2 * round > self.cfg.max_repairs {
                            weakened.push((i, p.a_scale));
                            p.a_scale = (p.a_scale * 0.8).max(0.05);
                        }
                    }
                }
            }
            old_x.clone_from(&self.topp.x);
            old_u.clone_from(&self.topp.u);
            self.raw.truncate(len0, t_end0, s_end0);
        }
        self.raw.truncate(commit.0, commit.1, commit.2);
        self.next_knot = knot_commit;
        self.prev = prev_commit;
        self.stats.knots += (self.out.len() - out0) as u64;
        self.x0 = self.topp.x[kc];
        let dwell: f64 = self.grid[w0 + 1..=w0 + kc].iter().map(|g| g.dwell).sum();
        self.stats.dwell_s += dwell;
        // The bound and the Cartesian-only plan, on the same grid and window.
        if self.cfg.figures {
            self.figures(kc, n, dwell);
        }
        self.open = open_next;
        self.w0 += kc;
        self.topp.advance(kc);
        if last {
            self.final_standstill();
        }
        // Keep the raw history the filter still needs, the grid points and segments the
        // filtered motion has not passed yet.
        let t_next = self.next_knot as f64 * self.cfg.knot_period;
        self.raw.trim(t_next - w - self.cfg.knot_period);
        let s_keep = self.prev.map_or(0.0, |p| p.s);
        let j = self
            .grid
            .partition_point(|p| p.s < s_keep)
            .saturating_sub(1)
            .min(self.w0);
        self.grid.drain(0..j);
        self.extra.drain(0..j);
        self.w0 -= j;
        while self.segs.len() > 1 && self.segs[0].s1() < s_keep - 1e-9 {
            self.segs.pop_front();
        }
        Ok(())
    }

    /// The bound T*₂ and the Cartesian-only plan over the committed part [0, kc] of the window.
    fn figures(&mut self, kc: usize, n: usize, dwell: f64) {
        let w0 = self.w0;
        let same_start = self.x0_bound.to_bits() == self.x0_cart.to_bits();
        self.aux.solve_with_rows_of(
            &self.topp,
            &self.grid[w0..],
            Variant::Bound,
            self.x0_bound,
            n,
        );
        let bound = self.aux.duration(&self.grid[w0..], kc);
        self.stats.bound_s += bound + dwell;
        self.x0_bound = self.aux.x[kc];
        // Where no joint limit comes near binding (most programs away from the workspace's
        // edge), the Cartesian-only plan is the bound's (`Topp::joints_slack`); solving it
        // again was half of these figures' cost.
        if same_start && self.aux.joints_slack(&self.grid[w0..], 1e-6) {
            self.stats.cartesian_s += bound + dwell;
        } else {
            // Same grid: the bound's rows with c = 1 hold the Cartesian ones.
            self.aux
                .resolve(&self.grid[w0..], Variant::Cartesian, self.x0_cart, 0..n, kc);
            self.stats.cartesian_s += self.aux.duration(&self.grid[w0..], kc) + dwell;
        }
        self.x0_cart = self.aux.x[kc];
        for i in 0..=kc {
            let ex = &self.extra[w0 + i];
            let x = self.aux.x[i];
            let us = [
                if i > 0 { self.aux.u[i - 1] } else { 0.0 },
                if i < kc { self.aux.u[i] } else { 0.0 }, // the next window checks the rest
            ];
            for j in 0..6 {
                let v = ex.q1[j].abs() * x.sqrt() / self.lim.joint_velocity[j];
                self.stats.cartesian_joint_velocity_ratio =
                    self.stats.cartesian_joint_velocity_ratio.max(v);
                for u in us {
                    let a = (ex.q1[j] * u + ex.q2[j] * x).abs() / self.lim.joint_accel[j];
                    self.stats.cartesian_joint_accel_ratio =
                        self.stats.cartesian_joint_accel_ratio.max(a);
                }
            }
        }
        // The bound again under the caps every jerk-limited motion obeys (same rows).
        self.crest_caps(n);
        self.curl_caps(kc, n);
        self.aux.resolve(
            &self.grid[w0..],
            Variant::BoundJerk,
            self.x0_bound_jerk,
            0..n,
            kc,
        );
        self.stats.bound_jerk_s += self.aux.duration(&self.grid[w0..], kc) + dwell;
        self.x0_bound_jerk = self.aux.x[kc];
    }

    /// The stretches between two stops that the window commits whole (points a..b of the
    /// window, both stops), each with its own filter window t, and their accelerations
    /// scaled (`a_scale`) and crests capped (`x_erode`) to match; the envelope re-solved.
    ///
    /// The filtered s⃛ is (s̈_r(t′) − s̈_r(t′ − t))/t. The default T = 2kA/J covers any swing
    /// of s̈_r (−kA…+kA), and so does T′ = √(v·T/u) ≤ T with the stretch's accelerations at
    /// T′/T (2kA·(T′/T)/T′ = J; peak speed v at s̈ up to u): a move then takes v·T/(u·T′) + T′
    /// past its cruise, and a G61 calibration pattern of 4 400 stops at F500 (T′ ≈ 17 ms)
    /// took 968 s against 1 079 s with T. But a move that accelerates, cruises for t and
    /// brakes swings s̈_r by its peak only: the s⃛ term of every jerk row is within its limit
    /// where τ·M·|s̈_r(t′) − s̈_r(t′ − t)| ≤ t (τ = max A/J, M the largest of the rows'
    /// |∂q/∂s|, |∂p/∂s| over their limits, each weighted by its A/J over τ), measured on the
    /// stretch's own raw profile (`stretch_window`). So each stretch also tries the
    /// accelerations σ·k, σ = √(v/(u·τ·α)) (α = M·u; up to the whole acceleration, σ·k ≤ 1),
    /// which minimises v/(σ·u) + τ·σ·α, with the window its profile needs; where that
    /// profile has no cruise (s̈_r swings from +u to −u at its crest) it is capped at the
    /// speed v_c at which it cruises for that window. From rest to rest that is the
    /// jerk-limited S-curve (jerk phases of t each: v/A + A/J for a rapid at the feed, not
    /// v/(kA) + T; `tests/programs.rs` checks a line against it). The sooner of the two is
    /// kept. On the 74 corpus programs of ≥ 0.5 s: 0.41 % less time (geometric mean;
    /// tangent_check 4.2 %, a calibration pattern 3.8 %, text engraving and FreeCAD's test
    /// programs 1.2–1.9 %), every limit held, 1 % more repairs (the dip holds of
    /// `topp::erode` and the repairs change the raw profile after it is measured here; the
    /// knot checks cover what they change). The window changes only at
    /// the end of a standstill at least as long as both windows (`profile::Raw::switch`),
    /// where raw and filtered motion rest; the stretches are independent TOPP problems
    /// (x = 0 at both ends), so changing one leaves the others' solutions alone.
    fn stretch_windows(&mut self, kc: usize, n: usize, variant: Variant, w: f64) -> Vec<Stretch> {
        let w0 = self.w0;
        let tau = self.lim.fir_window(1.0);
        let weights = row_jerk_weights(&self.lim);
        let mut trials: Vec<Trial> = Vec::new();
        let mut from = self.grid[w0].stop.then_some(0);
        for b in 1..=kc {
            if !self.grid[w0 + b].stop {
                continue;
            }
            if let Some(a) = from
                && b >= a + 2
            {
                let v = self.topp.x[a..=b]
                    .iter()
                    .fold(0.0f64, |m, &x| m.max(x))
                    .sqrt();
                let u = self.topp.u[a..b]
                    .iter()
                    .fold(0.0f64, |m, &u| m.max(u.abs()));
                let m = self.grid[w0 + a..=w0 + b]
                    .iter()
                    .fold(0.0f64, |m, g| m.max(row_jerk_scale(g, &weights)));
                if u > 0.0 && v > 0.0 && m > 0.0 {
                    // At most the share whose single step from rest fits the default
                    // window (τ·M·σ·u ≤ T): above it `stretch_window` finds no window and
                    // the stretch fell back to T and k·A (Alien_Face's rapids of 39 mm at
                    // the whole A, each 20 % over the S-curve, `tests/programs.rs`; corpus:
                    // geometric mean of durations −0.04 %, none slower by 0.05 %).
                    let sigma = (v / (u * tau * m * u))
                        .sqrt()
                        .min(0.999 * w / (tau * m * u))
                        .clamp(MIN_STRETCH_WINDOW, 1.0 / self.cfg.accel_share);
                    trials.push(Trial {
                        a,
                        b,
                        sigma,
                        t_old: (v * w / u).sqrt(),
                        m,
                    });
                }
            }
            from = Some(b);
        }
        let mut stretches: Vec<Stretch> = Vec::new();
        if trials.is_empty() {
            return stretches;
        }
        // T′ first, then σ with its measured window. The stops themselves keep their scale:
        // an interval's rows hold at both ends, so the stretch's inner points scale every
        // interval of it and none beyond.
        let scaled = trials[0].a + 1..trials[trials.len() - 1].b;
        let mut olds = Vec::with_capacity(trials.len());
        for &Trial { a, b, t_old, .. } in &trials {
            let t = t_old.clamp(MIN_STRETCH_WINDOW * w, w);
            let t = if t < 0.8 * w { t } else { w };
            for g in &mut self.grid[w0 + a + 1..w0 + b] {
                g.a_scale *= t / w;
            }
            olds.push(t);
        }
        self.topp
            .resolve(&self.grid[w0..], variant, self.x0, scaled.clone(), n);
        let win = &self.grid[w0..];
        let old_costs: Vec<f64> = trials
            .iter()
            .zip(&olds)
            .map(|(tr, &t)| t + self.topp.duration_of(win, tr.a..tr.b))
            .collect();
        for (&Trial { a, b, sigma, .. }, &t) in trials.iter().zip(&olds) {
            for g in &mut self.grid[w0 + a + 1..w0 + b] {
                g.a_scale *= sigma * w / t;
            }
        }
        self.topp
            .resolve(&self.grid[w0..], variant, self.x0, scaled, n);
        // A crest of peak v_p, reached at u₁ and left at u₂, capped at v_c loses
        // (v_p² − v_c²)·h of path to a cruise, h = (1/u₁ + 1/u₂)/2, which takes t at v_c:
        // h·v_c² + t·v_c − h·v_p² = 0.
        let mut pieces = Vec::new();
        // Each stretch's measured window, or None and whether its crest was capped.
        let mut fits: Vec<(Option<f64>, bool)> = Vec::with_capacity(trials.len());
        let mut crested = n..0;
        for &Trial { a, b, m, .. } in &trials {
            raw_pieces(&self.topp, &self.grid[w0..], a, b, &mut pieces);
            // Only a single rise and fall, the move the measured window is derived for: a
            // dip inside the stretch is held by `topp::erode` and may be lowered by repairs
            // after this measurement (on the corpus the guard moves no program by 0.25 %).
            let hump = unimodal(&self.topp.x[a..=b]);
            let fit = stretch_window(&pieces, tau * m, w).filter(|_| hump);
            if fit.is_none() && hump {
                let (u1, u2) = pieces
                    .iter()
                    .fold((0.0f64, 0.0f64), |(p, q), &(_, u)| (p.max(u), q.max(-u)));
                let vp = self.topp.x[a..=b]
                    .iter()
                    .fold(0.0f64, |m, &x| m.max(x))
                    .sqrt();
                let t = tau * m * u1.max(u2);
                if u1 > 0.0 && u2 > 0.0 && t <= w {
                    // The cap holds at grid points: the cruise may lose an interval at
                    // either end.
                    let t = t + 2.0 * pieces.iter().fold(0.0f64, |m, p| m.max(p.0));
                    let h = 0.5 * (1.0 / u1 + 1.0 / u2);
                    let vc = (-t + (t * t + 4.0 * h * h * vp * vp).sqrt()) / (2.0 * h);
                    for g in &mut self.grid[w0 + a + 1..w0 + b] {
                        g.x_erode = g.x_erode.min(vc * vc);
                    }
                    crested = crested.start.min(a + 1)..crested.end.max(b);
                    fits.push((None, true));
                    continue;
                }
            }
            fits.push((fit, false));
        }
        if !crested.is_empty() {
            self.topp
                .resolve(&self.grid[w0..], variant, self.x0, crested.clone(), n);
        }
        let mut back = n..0;
        for (k, &Trial { a, b, sigma, m, .. }) in trials.iter().enumerate() {
            let (mut fit, capped) = fits[k];
            if capped {
                raw_pieces(&self.topp, &self.grid[w0..], a, b, &mut pieces);
                fit = stretch_window(&pieces, tau * m, w);
            }
            let fit = fit.map(|t| t.max(MIN_STRETCH_WINDOW * w)).filter(|&t| {
                t + self.topp.duration_of(&self.grid[w0..], a..b) < (1.0 - 1e-3) * old_costs[k]
            });
            if let Some(t) = fit {
                stretches.push((a, b, t));
                continue;
            }
            let t = olds[k];
            for g in &mut self.grid[w0 + a + 1..w0 + b] {
                g.a_scale *= t / (sigma * w);
                g.x_erode = f64::INFINITY;
            }
            if t < w {
                stretches.push((a, b, t));
            }
            back = back.start.min(a + 1)..back.end.max(b);
        }
        if !back.is_empty() {
            self.topp
                .resolve(&self.grid[w0..], variant, self.x0, back, n);
        }
        stretches
    }

    /// Filter windows for the stretches between stops that this window does not commit
    /// whole: the one it continues (the last window chose its window, `self.open`) and the one
    /// leaving its last committed stop, which is chosen here. Every change of speed Δv takes
    /// Δv/(k·A) + T under the filter, least at k = √(Δv·J/2)/A (`Config::accel_share`): a
    /// corner-dense cut at 25 mm/s wants k ≈ 0.25, a rapid k = 1. The window can change only
    /// in a standstill, so a stretch keeps the window chosen where it starts, with its
    /// accelerations at T_o/T (as a stretch's T′, `stretch_windows`): the window's envelope is
    /// solved with the stretch at each share c of `OPEN_SHARES`, and the least duration of its
    /// committed part plus c·T for each deep dip (held for c·T by `erode`, weighed by its
    /// depth) wins. Its stops are not priced: a stop's standstill is the longer of the windows
    /// either side, which a next stretch at T makes T whatever c is (pricing them chose 0.7 on
    /// a test's long lines, 0.6 % slower). Returns the stretches (first point, last point,
    /// window) and the state for the next window.
    fn open_stretches(
        &mut self,
        kc: usize,
        n: usize,
        variant: Variant,
        w: f64,
    ) -> (Vec<Stretch>, Option<(f64, f64)>) {
        let w0 = self.w0;
        let mut opens = Vec::new();
        let mut next = None;
        let stop_after =
            |g: &[GridPoint], a: usize| (a + 1..n).find(|&j| g[j].stop).unwrap_or(n - 1);
        let mut dirty = n..0;
        if !self.grid[w0].stop
            && let Some((t, scaled)) = self.open
        {
            let b = stop_after(&self.grid[w0..], 0);
            if t < w {
                for (i, g) in self.grid[w0 + 1..=w0 + b].iter_mut().enumerate() {
                    if g.s > scaled && !g.stop {
                        g.a_scale *= t / w;
                        dirty = dirty.start.min(i + 1)..dirty.end.max(i + 2);
                    }
                }
            }
            if b > kc {
                next = Some((t, self.grid[w0 + b].s));
            }
            opens.push((0, b, t));
        }
        let last_stop = (0..=kc).rev().find(|&j| self.grid[w0 + j].stop);
        if let Some(a) = last_stop.filter(|&a| a < kc) {
            let b = stop_after(&self.grid[w0..], a);
            // Deep dips of the envelope in the committed part, each weighed by its depth
            // below the crest before it: a hold of T at v_d costs about (1 − v_d/v)·T.
            let x = &self.topp.x;
            let (mut holds, mut crest, mut falling) = (0.0, 0.0f64, false);
            for i in a + 1..kc {
                crest = crest.max(x[i]);
                if x[i] < x[i - 1] {
                    falling = true;
                } else if x[i] > x[i - 1] && falling {
                    holds += 1.0 - (x[i - 1] / crest).sqrt();
                    falling = false;
                    crest = x[i];
                }
            }
            let saved: Vec<f64> = self.grid[w0 + a + 1..=w0 + b]
                .iter()
                .map(|g| g.a_scale)
                .collect();
            // The stretch's accelerations at c of their own (a stop keeps its scale, as in
            // `stretch_windows`).
            let scale = |grid: &mut [GridPoint], c: f64| {
                for (g, &k) in grid.iter_mut().zip(&saved) {
                    if !g.stop {
                        g.a_scale = k * c;
                    }
                }
            };
            let range = a + 1..b + 1;
            let mut best = (
                self.topp.duration_of(&self.grid[w0..], a..kc) + w * holds,
                1.0,
            );
            for &c in &OPEN_SHARES {
                scale(&mut self.grid[w0 + a + 1..=w0 + b], c);
                self.topp
                    .resolve(&self.grid[w0..], variant, self.x0, range.clone(), n);
                let cost = self.topp.duration_of(&self.grid[w0..], a..kc) + c * w * holds;
                if cost < best.0 {
                    best = (cost, c);
                }
            }
            let c = best.1;
            scale(&mut self.grid[w0 + a + 1..=w0 + b], c);
            dirty = dirty.start.min(range.start)..dirty.end.max(range.end);
            let t = c * w;
            opens.push((a, b, t));
            next = Some((t, self.grid[w0 + b].s));
        }
        if !dirty.is_empty() {
            self.topp
                .resolve(&self.grid[w0..], variant, self.x0, dirty, n);
        }
        (opens, next)
    }

    /// The crest caps of the window's lines (`crest_cap`): along a line the TCP's acceleration
    /// is p′·s̈ and its jerk p′·s⃛, so ṡ is a one-dimensional motion within A/‖p′‖∞ and
    /// J/‖p′‖∞, at most the caps of its end points there (the feed, the joints' velocity, the
    /// jerk-aware caps, zero at a stop), which every plan obeys. A short rapid between two
    /// slow feeds cannot rise as high as T*₂'s triangle. Recomputed per window from the ends'
    /// caps (a line's crest cap is only on its interior points, never an end of another).
    fn crest_caps(&mut self, n: usize) {
        let w0 = self.w0;
        let grid = &mut self.grid[w0..w0 + n];
        let (a, j, vmax) = (self.lim.cart_accel, self.lim.cart_jerk, self.lim.max_feed);
        let cap = |g: &GridPoint| {
            if g.stop {
                0.0
            } else {
                g.x_cart.min(g.x_joint).min(g.x_jbound).sqrt()
            }
        };
        let first = self.segs.partition_point(|g| g.s1() < grid[0].s);
        for seg in self.segs.range(first..) {
            let Shape::Line { d, .. } = seg.shape else {
                continue;
            };
            let m = d.fixed_rows::<3>(0).amax();
            let i0 = grid.partition_point(|g| g.s < seg.s0 - 1e-9);
            let i1 = grid.partition_point(|g| g.s <= seg.s1() + 1e-9);
            if m <= 0.0 || i1 < i0 + 3 {
                continue;
            }
            let i1 = i1 - 1;
            if (grid[i0].s - seg.s0).abs() > 1e-9 || (grid[i1].s - seg.s1()).abs() > 1e-9 {
                continue;
            }
            let (v1, v2) = (cap(&grid[i0]), cap(&grid[i1]));
            // The crest cap is at least the higher end's: where every interior point is
            // capped that low already (a line at its feed between two of the same), it
            // cannot bind (la_peinture: the bisection on every one of its 0.125 mm lines was
            // a fifth of `hexaglide plan`'s time).
            let lo = v1.max(v2);
            if grid[i0 + 1..i1].iter().all(|g| cap(g) <= lo) {
                continue;
            }
            let v = crest_cap(v1, v2, seg.len, a / m, j / m, vmax / m);
            if v.is_finite() {
                for g in &mut grid[i0 + 1..i1] {
                    g.x_jbound = g.x_jbound.min(v * v);
                }
            }
        }
    }

    /// The curl caps of the window's points (`curl_cap`): for each point where the path
    /// turns tightly enough to cap it below its other caps, the stretches reaching d = 2⁻¹⁰,
    /// 2⁻⁹, … mm of path beyond it on both sides without a stop, each with its least κ²
    /// and largest ‖t‖₁ (sliding-window extremes, O(window) per length), and the lowest of
    /// their caps. Path length between grid points is counted at the lower |p′| of the two,
    /// so it is never overstated; κ² and ‖t‖₁ are those of the grid points, as every cap of
    /// the bound is. Only the committed points [0, kc] get one: the rest are in the next
    /// window too, with more path beyond them.
    fn curl_caps(&mut self, kc: usize, n: usize) {
        let w0 = self.w0;
        let (a, j) = (self.lim.cart_accel, self.lim.cart_jerk);
        let grid = &self.grid[w0..w0 + n];
        let extra = &self.extra[w0..w0 + n];
        // (point, speed cap so far, the TCP speed its other caps allow, whether a longer
        // stretch can still lower it).
        let mut cands: Vec<(usize, f64, f64, bool)> = Vec::new();
        for i in 1..=kc.min(n.saturating_sub(2)) {
            let [k2, t1, speed] = extra[i].curl;
            let g = &grid[i];
            let v_hi = g.x_cart.min(g.x_joint).min(g.x_jbound).sqrt() * speed;
            // No stretch around i curls more than i itself, nor has a smaller ‖t‖₁.
            if !g.stop && speed > 0.0 && v_hi.is_finite() && k2 * v_hi.powi(3) > t1 * j {
                cands.push((i, f64::INFINITY, v_hi, true));
            }
        }
        if cands.is_empty() {
            return;
        }
        let mut c = Vec::with_capacity(n);
        let mut stops = Vec::with_capacity(n + 1);
        c.push(0.0);
        stops.extend([0, usize::from(grid[0].stop)]);
        for i in 1..n {
            let l = (grid[i].s - grid[i - 1].s) * extra[i].curl[2].min(extra[i - 1].curl[2]);
            c.push(c[i - 1] + l.max(0.0));
            stops.push(stops[i] + usize::from(grid[i].stop));
        }
        // Sliding-window least κ² and largest ‖t‖₁ over the points lo..next.
        let mut kmin: VecDeque<usize> = VecDeque::new();
        let mut tmax: VecDeque<usize> = VecDeque::new();
        for level in 0..CURL_LEVELS {
            let d = CURL_D0 * f64::from(1u32 << level);
            kmin.clear();
            tmax.clear();
            let mut next = 0usize;
            let mut any = false;
            // The stretch lo..=hi: the largest lo with c[i] − c[lo] ≥ d, the least hi with
            // c[hi] − c[i] ≥ d (both rise with i); neither exists for longer stretches if
            // not now.
            let (mut lo_end, mut hi) = (0usize, 0usize); // lo_end: first with c > c[i] − d
            for cand in cands.iter_mut().filter(|c| c.3) {
                let (i, best, v_hi, _) = *cand;
                while lo_end < n && c[lo_end] <= c[i] - d {
                    lo_end += 1;
                }
                hi = hi.max(i);
                while hi < n && c[hi] < c[i] + d {
                    hi += 1;
                }
                if lo_end == 0 || hi >= n {
                    cand.3 = false;
                    continue;
                }
                let lo = lo_end - 1;
                if stops[hi + 1] > stops[lo] {
                    cand.3 = false;
                    continue;
                }
                if lo > next {
                    kmin.clear();
                    tmax.clear();
                    next = lo;
                }
                while next <= hi {
                    let [k2, t1, _] = extra[next].curl;
                    while kmin.back().is_some_and(|&b| extra[b].curl[0] >= k2) {
                        kmin.pop_back();
                    }
                    kmin.push_back(next);
                    while tmax.back().is_some_and(|&b| extra[b].curl[1] <= t1) {
                        tmax.pop_back();
                    }
                    tmax.push_back(next);
                    next += 1;
                }
                while kmin.front().is_some_and(|&f| f < lo) {
                    kmin.pop_front();
                }
                while tmax.front().is_some_and(|&f| f < lo) {
                    tmax.pop_front();
                }
                let (Some(&kf), Some(&tf)) = (kmin.front(), tmax.front()) else {
                    continue;
                };
                let (k2, tm) = (extra[kf].curl[0], extra[tf].curl[1]);
                let top = v_hi.min(best);
                // Every longer stretch's cap is above (tm·J/k2)^⅓, which only rises: within
                // 1 % of it, stop.
                if k2 * top.powi(3) <= tm * j * 1.03 {
                    cand.3 = false;
                    continue;
                }
                any = true;
                cand.1 = best.min(curl_cap(k2, tm, d, a, j, top));
            }
            if !any {
                break;
            }
        }
        for &(i, v, ..) in &cands {
            if v.is_finite() {
                let g = &mut self.grid[w0 + i];
                g.x_jbound = g.x_jbound.min((v / extra[i].curl[2]).powi(2));
            }
        }
    }

    /// Checks the filtered profile where it crosses grid points between two knots (a blend can
    /// be shorter than a knot period at speed): speed caps and acceleration rows.
    fn check_crossings(&self, ta: f64, sa: f64, tb: f64, sb: f64, bad: &mut Vec<Bad>) {
        if sb.is_nan() || sb <= sa {
            return;
        }
        let (mv, ma) = (self.cfg.velocity_margin, self.cfg.accel_margin);
        let n = self.grid.len();
        let grid = &self.grid;
        let i0 = hinted(&self.hints[2], n, |i| grid[i].s, sa);
        for i in i0..n {
            let g = &self.grid[i];
            if g.s > sb {
                break;
            }
            let t = ta + (g.s - sa) / (sb - sa) * (tb - ta);
            let st = self.raw.filtered(t);
            let x = st.v * st.v;
            let cap = g.x_cart.min(g.x_joint) * mv * mv;
            let rv = if cap > 0.0 {
                (x / cap).sqrt()
            } else if x > 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
            // The point's own speed limit: its caps and the rows at s̈ = 0.
            let mut mvc = cap;
            let mut ra: f64 = 0.0;
            for k in 0..crate::topp::ROWS {
                ra = ra.max((g.a[k] * st.a + g.b[k] * x).abs() / ma);
                if g.b[k] != 0.0 {
                    mvc = mvc.min(ma / g.b[k].abs());
                }
            }
            let r = rv.max(ra);
            // A speed cap is checked to 3·10⁻⁴ of the margin-scaled cap: the filter overshoots
            // a held dip by up to a few 10⁻⁴ where the grid resolves the hold's edge coarsely (a
            // spline's end pieces, 0.8 mm apart), still inside the velocity margin (10⁻³), and
            // each such repair cost a 5 % slowdown over ±0.7·ṡ·T (10⁻⁵: la_peinture 403
            // repaired windows, 1051.8 s; 3·10⁻⁴: 292, 1047.0 s; tball-pocket 5397 → 5232 s).
            if rv > 1.0 + 3e-4 || ra > 1.0 + 1e-7 {
                bad.push(Bad {
                    t,
                    ratio: r,
                    at: Some((g.s, (0.9 * mvc.min(x / (r * r))).max(floor(g)))),
                    jerk: false,
                });
            }
        }
    }

    /// The last knot, at the end of the raw profile, where the filtered motion has stopped.
    fn final_standstill(&mut self) {
        let t = self.raw.t_end;
        let last_t = self.out.back().map_or(f64::NEG_INFINITY, |k| k.t);
        if t > last_t + 1e-9 {
            let st = self.raw.filtered(t);
            if let Ok((knot, _, _, _)) = self.knot(t, st) {
                self.out.push_back(knot);
                self.stats.knots += 1;
            }
        }
        self.stats.duration_s = self.out.back().map_or(0.0, |k| k.t).max(self.raw.t_end);
    }

    fn segment_at(&self, s: f64) -> &Segment {
        let segs = &self.segs;
        let i = hinted(&self.hints[0], segs.len(), |i| segs[i].s0, s);
        &segs[i.saturating_sub(1).min(segs.len() - 1)]
    }

    /// q′ and q″ at s, from the exact values at the grid points around it: q′ by the cubic
    /// Hermite in s through (q′, q″) at both points (error O(Δ⁴·q⁽⁵⁾), far below the IK's
    /// own on a ≤ 1 mm grid), q″ linearly. A knot's position is still exact IK; this spares
    /// it the second-order derivatives of the IK, which cost 4× the IK itself (callgrind:
    /// 36 % of the planner's instructions on dense CAM went to knots).
    /// `None` where the two points straddle a join that is not C² (a stop, a corner, a
    /// curvature step) or s is outside the grid: the caller evaluates the IK's derivatives.
    fn joint_derivatives(&self, s: f64) -> Option<(Joints, Joints)> {
        let n = self.grid.len();
        let grid = &self.grid;
        let i = hinted(&self.hints[1], n, |i| grid[i].s, s);
        if i == 0 || i >= n {
            return None;
        }
        let (g0, g1) = (&self.grid[i - 1], &self.grid[i]);
        let (e0, e1) = (&self.extra[i - 1], &self.extra[i]);
        let h = g1.s - g0.s;
        if !e1.smooth || h <= 0.0 {
            return None;
        }
        if s == g0.s {
            return Some((e0.q1, e0.q2));
        }
        let t = (s - g0.s) / h;
        let (t2, t3) = (t * t, t * t * t);
        let (h00, h10, h01, h11) = (
            2.0 * t3 - 3.0 * t2 + 1.0,
            t3 - 2.0 * t2 + t,
            -2.0 * t3 + 3.0 * t2,
            t3 - t2,
        );
        let q1 = e0.q1 * h00 + e0.q2 * (h10 * h) + e1.q1 * h01 + e1.q2 * (h11 * h);
        let q2 = e0.q2 * (1.0 - t) + e1.q2 * t;
        Some((q1, q2))
    }

    /// The knot at filtered state `st` and its worst limit ratio (> 1: over a limit).
    // Inlined into the knot pass: returned through a call, the 300-byte result was copied
    // once more per knot (1 % of la_peinture's instructions).
    #[inline(always)]
    fn knot(&self, t: f64, st: State) -> Result<(Knot, Joints, Vec3, f64), PlanError> {
        let seg = self.segment_at(st.s);
        let jet = seg.eval(st.s);
        let (pp, _, _) = geom::platform(&jet, self.tool.length);
        let q = self
            .kin
            .inverse(&pp)
            .map_err(|e| self.ik_error(seg, st.s, &jet, e))?;
        let (dq, ddq) = match self.joint_derivatives(st.s) {
            Some(d) => d,
            None => {
                let (_, d1, d2) = geom::platform(&jet, self.tool.length);
                let pd = self
                    .kin
                    .path_derivatives(&pp, &d1, &d2)
                    .map_err(|e| self.ik_error(seg, st.s, &jet, e))?;
                (pd.dq, pd.ddq)
            }
        };
        let (v, a) = (st.v, st.a);
        let qd = dq * v;
        let qdd = dq * a + ddq * (v * v);
        let p1: Vec3 = jet.d1.fixed_rows::<3>(0).into_owned();
        let p2: Vec3 = jet.d2.fixed_rows::<3>(0).into_owned();
        let w1: Vec3 = jet.d1.fixed_rows::<3>(3).into_owned();
        let w2: Vec3 = jet.d2.fixed_rows::<3>(3).into_owned();
        let pdd = p1 * a + p2 * (v * v);
        let wd = w1 * v;
        let wdd = w1 * a + w2 * (v * v);
        let feed = p1.norm() * v;
        let inv = &self.inv;
        let mv = self.cfg.velocity_margin;
        let mut r = worse(0.0, feed / seg.feed / (mv * FEED_SLACK));
        if seg.ang_feed.is_finite() {
            r = worse(r, wd.norm() / seg.ang_feed / (mv * FEED_SLACK));
        }
        for k in 0..3 {
            r = worse(r, wd[k].abs() * inv.angular_velocity);
            r = worse(r, pdd[k].abs() * inv.cart_accel);
            r = worse(r, wdd[k].abs() * inv.angular_accel);
        }
        for j in 0..6 {
            r = worse(r, qd[j].abs() * inv.joint_velocity[j]);
            r = worse(r, qdd[j].abs() * inv.joint_accel[j]);
        }
        r = worse(r, self.knot_jerk(t, &qdd, &pdd));
        let knot = Knot {
            t,
            q,
            qd,
            tcp: geom::pose(&jet.x),
            s: st.s,
            sd: v,
            feed,
            feed_limit: seg.feed,
            line: seg.line,
            moves: seg.moves,
        };
        Ok((knot, qdd, pdd, r))
    }

    /// The worst of the joints' and the TCP's jerk ratios from the previous knot to one at `t`
    /// with accelerations `qdd`, `pdd` (finite differences of the exact accelerations).
    #[inline(always)]
    fn knot_jerk(&self, t: f64, qdd: &Joints, pdd: &Vec3) -> f64 {
        let mut r: f64 = 0.0;
        if let Some(p) = &self.prev {
            let dt = t - p.t;
            if dt > 0.0 {
                let (idt, inv) = (1.0 / dt, &self.inv);
                for j in 0..6 {
                    r = worse(r, (qdd[j] - p.qdd[j]).abs() * idt * inv.joint_jerk[j]);
                }
                for k in 0..3 {
                    r = worse(r, (pdd[k] - p.pdd[k]).abs() * idt * inv.cart_jerk);
                }
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jet(d1: [f64; 3], d2: [f64; 3], d3: [f64; 3]) -> Jet {
        let v = |a: [f64; 3]| geom::V6::new(a[0], a[1], a[2], 0.0, 0.0, 0.0);
        Jet {
            x: v([0.0; 3]),
            d1: v(d1),
            d2: v(d2),
            d3: v(d3),
        }
    }

    /// At the entry of a 90° corner blend in XY (χ′ = x̂, χ″ = 0, χ‴ = (ŷ − x̂)/d²) the jerk
    /// is (ŷ − x̂)·ṡ³/d² + λ·x̂: its Y component alone is ṡ³/d², so ṡ ≤ (J·d²)^⅓.
    #[test]
    fn the_jerk_cap_at_a_blend_entry_is_the_closed_form() {
        let (j, d) = (50_000.0, 0.2);
        let cap = normal_jerk_cap(
            &jet(
                [1.0, 0.0, 0.0],
                [0.0; 3],
                [-1.0 / (d * d), 1.0 / (d * d), 0.0],
            ),
            j,
            3000.0,
        );
        let v = (j * d * d).cbrt();
        assert!((cap - v * v).abs() <= 1e-9 * v * v, "{cap} vs {}", v * v);
        // Diagonal in XY: the cross-track jerk splits over X and Y, each 1/√2 of it.
        let r = std::f64::consts::FRAC_1_SQRT_2;
        let cap = normal_jerk_cap(
            &jet([r, r, 0.0], [0.0; 3], [-r / (d * d), r / (d * d), 0.0]),
            j,
            3000.0,
        );
        let v = (j * d * d / r).cbrt();
        assert!((cap - v * v).abs() <= 1e-9 * v * v, "{cap} vs {}", v * v);
    }

    /// A line (no χ‴) has no cap; on a circle of radius r at constant ṡ the jerk is
    /// ṡ³/r² across the tangent, within the general cap's necessary bound.
    #[test]
    fn the_jerk_cap_is_never_below_what_a_motion_can_reach() {
        let (j, a) = (50_000.0, 3000.0);
        assert_eq!(
            normal_jerk_cap(&jet([1.0, 0.0, 0.0], [0.0; 3], [0.0; 3]), j, a),
            f64::INFINITY
        );
        // Unit-speed circle of radius r at the point (r, 0): p′ = ŷ, p″ = −x̂/r, p‴ = −ŷ/r².
        // At constant ṡ = v the jerk is −ŷ·v³/r², within J while v ≤ (J·r²)^⅓: the cap
        // must allow at least that.
        for r in [0.5, 2.0, 20.0] {
            let cap = normal_jerk_cap(
                &jet(
                    [0.0, 1.0, 0.0],
                    [-1.0 / r, 0.0, 0.0],
                    [0.0, -1.0 / (r * r), 0.0],
                ),
                j,
                a,
            );
            let v = (j * r * r).cbrt();
            assert!(cap >= v * v, "r {r}: {cap} < {}", v * v);
        }
    }

    /// The jerk-limited braking curve: full jerk from rest up to full acceleration, then full
    /// acceleration; continuous where they meet, and the distances of both phases' closed forms.
    #[test]
    fn the_stop_cap_is_the_jerk_limited_braking_curve() {
        let lim = Limits::default();
        let line = Shape::Line {
            c0: geom::V6::zeros(),
            d: geom::V6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        };
        let (a, j) = (lim.cart_accel, lim.cart_jerk);
        assert_eq!(stop_cap(&line, 0.0, &lim), 0.0);
        // After τ of full jerk: v = Jτ²/2 at d = Jτ³/6.
        let tau = 0.01;
        let x = stop_cap(&line, j * tau * tau * tau / 6.0, &lim);
        assert!((x.sqrt() - j * tau * tau / 2.0).abs() < 1e-9);
        let d1 = a * a * a / (6.0 * j * j);
        let (lo, hi) = (
            stop_cap(&line, d1 * (1.0 - 1e-9), &lim),
            stop_cap(&line, d1 * (1.0 + 1e-9), &lim),
        );
        assert!((hi - lo).abs() < 1e-6 * hi);
        // Far out, v² grows by 2A per mm.
        let x = stop_cap(&line, 11.0, &lim) - stop_cap(&line, 10.0, &lim);
        assert!((x - 2.0 * a).abs() < 1e-6);
        // Along a diagonal each axis carries 1/√2: the line may brake √2 harder.
        let r = std::f64::consts::FRAC_1_SQRT_2;
        let diag = Shape::Line {
            c0: geom::V6::zeros(),
            d: geom::V6::new(r, r, 0.0, 0.0, 0.0, 0.0),
        };
        assert!(stop_cap(&diag, 5.0, &lim) > stop_cap(&line, 5.0, &lim));
    }

    fn seg(shape: Shape, len: f64) -> Segment {
        Segment {
            shape,
            kind: SegmentKind::Line,
            len,
            s0: 0.0,
            feed: 100.0,
            ang_feed: 1.0,
            stop: None,
            line: 1,
            moves: (0, 0),
            rapid: false,
            coarse: false,
        }
    }

    fn v6(a: [f64; 3]) -> geom::V6 {
        geom::V6::new(a[0], a[1], a[2], 0.0, 0.0, 0.0)
    }

    /// X into Y: X comes to rest (dir x̂, all of the incoming motion); X into the XY diagonal:
    /// the direction across the diagonal of least ‖·‖₁ that the X motion moves along is
    /// (x̂ − ŷ)/2, which carries half of it; a reversal or a straight join has none.
    #[test]
    fn a_corner_rests_the_direction_across_its_outgoing_line() {
        let (x, y) = (Vec3::x(), Vec3::y());
        let c = Vec3::new(3.0, 4.0, 5.0);
        let r = Rest::across(&y, &x, &c).unwrap();
        assert!(
            (r.dir - x).norm() < 1e-15 && r.at == 3.0 && r.sign == 1.0,
            "{r:?}"
        );
        let r = Rest::across(&y, &(-x), &c).unwrap();
        assert!(r.dir.dot(&(-x)) * r.sign == 1.0, "{r:?}");
        let diag = (x + y).normalize();
        let r = Rest::across(&diag, &x, &c).unwrap();
        assert!(r.dir.dot(&diag).abs() < 1e-15, "{r:?}");
        assert!((r.dir.abs().sum() - 1.0).abs() < 1e-15);
        assert!((r.dir.dot(&x) * r.sign - 0.5).abs() < 1e-15, "{r:?}");
        assert!(Rest::across(&x, &(-x), &c).is_none());
        assert!(Rest::across(&x, &x, &c).is_none());
    }

    /// A line towards the rest and a corner blend whose ends both move towards it are
    /// monotone; a blend that turns back along dir is not; a cubic whose dir·p′ dips below
    /// zero inside its span (and only there) is not, the same cubic on a shorter span is.
    #[test]
    fn monotone_follows_lines_blends_and_cubics() {
        let r = Rest {
            dir: Vec3::x(),
            at: 0.0,
            sign: 1.0,
        };
        let line = |d: [f64; 3]| {
            seg(
                Shape::Line {
                    c0: v6([0.0; 3]),
                    d: v6(d),
                },
                1.0,
            )
        };
        assert!(monotone(&line([1.0, 0.0, 0.0]), &r));
        assert!(monotone(&line([0.0, 1.0, 0.0]), &r));
        assert!(!monotone(&line([-1.0, 0.0, 0.0]), &r));
        let corner = |u1: [f64; 3], u2: [f64; 3]| {
            seg(
                Shape::Corner {
                    c: v6([0.0; 3]),
                    u1: v6(u1),
                    u2: v6(u2),
                    d: 0.1,
                },
                0.2,
            )
        };
        assert!(monotone(&corner([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), &r));
        assert!(!monotone(&corner([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]), &r));
        // dir·p′ = (σ − 1)² − 0.01: negative on (0.9, 1.1) only.
        let cubic = |len: f64| {
            seg(
                Shape::Cubic {
                    c: [
                        v6([0.0; 3]),
                        v6([0.99, 0.0, 0.0]),
                        v6([-1.0, 0.0, 0.0]),
                        v6([1.0 / 3.0, 0.0, 0.0]),
                    ],
                    speed: 1.0,
                },
                len,
            )
        };
        assert!(!monotone(&cubic(2.0), &r));
        assert!(monotone(&cubic(0.85), &r));
        let helix = Shape::Helix {
            c: Vec3::zeros(),
            u: Vec3::x(),
            v: Vec3::y(),
            n: Vec3::z(),
            r0: 1.0,
            dr: 0.0,
            k: 0.0,
            w: 1.0,
            a0: Vec3::zeros(),
            da: Vec3::zeros(),
        };
        assert!(!monotone(&seg(helix, 1.0), &r));
    }

    /// Along x̂ at distance d from a rest of x̂, the cap is the braking curve; along the
    /// diagonal the X axis carries 1/√2 of ṡ, so ṡ may be √2 times the X axis's speed; past the
    /// braking distance from the largest feed the cap no longer binds; where the TCP does not
    /// move along x̂ it has none, and the walk goes on.
    #[test]
    fn the_rest_cap_is_the_braking_curve_along_its_direction() {
        let lim = Limits::default();
        let r = Rest {
            dir: Vec3::x(),
            at: 10.0,
            sign: 1.0,
        };
        let at = |x: f64, d1: [f64; 3]| Jet {
            x: v6([x, 7.0, -3.0]),
            d1: v6(d1),
            d2: v6([0.0; 3]),
            d3: v6([0.0; 3]),
        };
        for d in [0.001, 0.1, 2.0, 10.0] {
            let (cap, binds) = rest_cap(&at(10.0 - d, [1.0, 0.0, 0.0]), &r, &lim, lim.max_feed);
            let v = brake(d, lim.cart_accel, lim.cart_jerk);
            assert!(
                (cap - v * v).abs() <= 1e-12 * v * v,
                "{d}: {cap} vs {}",
                v * v
            );
            assert_eq!(binds, v < lim.max_feed);
            let k = std::f64::consts::FRAC_1_SQRT_2;
            let (cap, binds) = rest_cap(&at(10.0 - d, [k, k, 0.0]), &r, &lim, lim.max_feed);
            assert!((cap - 2.0 * v * v).abs() <= 1e-9 * v * v);
            // At the largest feed along the diagonal the X axis moves at k of it.
            assert_eq!(binds, v < k * lim.max_feed);
        }
        assert_eq!(
            rest_cap(&at(5.0, [0.0, 1.0, 0.0]), &r, &lim, lim.max_feed),
            (f64::INFINITY, true)
        );
        assert!(!rest_cap(&at(-100.0, [1.0, 0.0, 0.0]), &r, &lim, lim.max_feed).1);
        // At a slower feed the walk stops sooner.
        assert!(!rest_cap(&at(9.0, [1.0, 0.0, 0.0]), &r, &lim, 10.0).1);
    }

    /// On a circle of curvature κ uniform motion at (J/κ²)^⅓ keeps every axis within the jerk
    /// limit (the jerk κ²v³ turns with the tangent), so no curl cap is below it, whatever the
    /// stretch; over a long stretch the cap falls to (‖t‖₁·J/κ²)^⅓, and over a short one it
    /// is higher or absent.
    #[test]
    fn the_curl_cap_is_above_uniform_circling_and_falls_to_its_asymptote() {
        let lim = Limits::default();
        let (a, j) = (lim.cart_accel, lim.cart_jerk);
        let tm = 2f64.sqrt();
        for r in [0.05, 0.5, 5.0] {
            let k2 = 1.0 / (r * r);
            let uniform = (j / k2).cbrt();
            let asymptote = (tm * j / k2).cbrt();
            let mut last = f64::INFINITY;
            for dist in [0.001, 0.01, 0.1, 1.0, 10.0, 100.0, 1e4] {
                let v = curl_cap(k2, tm, dist, a, j, 1e3);
                assert!(
                    v >= asymptote && v >= uniform && v <= last,
                    "R{r} d{dist}: {v}"
                );
                last = v;
            }
            assert!(last <= 1.01 * asymptote, "R{r}: {last} against {asymptote}");

            // Below the other caps' speed nothing follows.
            assert_eq!(curl_cap(k2, tm, 1.0, a, j, 0.9 * asymptote), f64::INFINITY);
        }
    }

    /// A trapezoid (accelerate, cruise, brake) swings s̈ by its peak only where the cruise is at
    /// least the window; a triangle swings by twice it at its crest, so it needs twice the
    /// window; and a window that does not fit under `max` is refused.
    #[test]
    fn the_stretch_window_is_the_lagged_swing_of_its_raw_profile() {
        let k = 1e-5; // τ·M: the window a unit s̈ step needs
        let u = 3000.0;
        let trapezoid = [(0.05, u), (0.04, 0.0), (0.05, -u)];
        let t = stretch_window(&trapezoid, k, 1.0).unwrap();
        assert!((t - k * u).abs() < 1e-12, "{t}");
        let short = [(0.05, u), (0.02, 0.0), (0.05, -u)];
        let t = stretch_window(&short, k, 1.0).unwrap();
        assert!((t - 2.0 * k * u).abs() < 1e-12, "{t}");
        let triangle = [(0.05, u), (0.05, -u)];
        assert_eq!(stretch_window(&triangle, k, 1.0), Some(2.0 * k * u));
        // Only single humps take it (`unimodal`).
        assert!(unimodal(&[0.0, 1.0, 2.0, 2.0, 1.0, 0.0]) && unimodal(&[0.0, 3.0, 3.0]));
        assert!(!unimodal(&[0.0, 2.0, 1.0, 2.0, 0.0]));
        assert_eq!(stretch_window(&triangle, k, 1.5 * k * u), None);
        // Every lag step the window allows is within it: sampled densely.
        for pieces in [&trapezoid[..], &short[..], &triangle[..]] {
            let t = stretch_window(pieces, k, 1.0).unwrap();
            let at = |x: f64| {
                let mut t0 = 0.0;
                for &(dt, a) in pieces {
                    if x >= t0 && x < t0 + dt {
                        return a;
                    }
                    t0 += dt;
                }
                0.0
            };
            for i in -100..1600 {
                let x = i as f64 * 1e-4;
                assert!(k * (at(x) - at(x - t)).abs() <= t * (1.0 + 1e-12));
            }
        }
    }

    /// Stop to stop (both ends at rest) a crest vc ≤ A²/(2J) above them needs 2·(2/3)·vc·τ,
    /// τ = √(2vc/J) of path, so vc = (3·len/4)^⅔·(J/2)^⅓; a motion that gets there (jerk +J then
    /// −J up to the crest and mirrored) is never capped below its crest; a rapid long enough
    /// to reach the largest feed has no cap; ends too close for any crest cap at the higher.
    #[test]
    fn the_crest_cap_is_the_jerk_limited_peak_between_two_slow_points() {
        let (a, j, vmax) = (3000.0, 50_000.0, 333.0);
        let len = 0.5;
        let v = crest_cap(0.0, 0.0, len, a, j, vmax);
        let closed = (0.75 * len).powf(2.0 / 3.0) * (0.5 * j).cbrt();
        assert!(closed < a * a / (2.0 * j));
        assert!((v - closed).abs() <= 1e-6 * closed, "{v} vs {closed}");
        // Feasible: from v1 at zero acceleration, jerk J for τ and −J for τ: the crest is
        // v1 + Jτ² at zero acceleration after 2·(v1·τ + Jτ³/6 + (v1 + Jτ²/2)·τ + Jτ³/2 − Jτ³/6).
        for (v1, tau) in [(0.0f64, 0.01f64), (100.0, 0.02), (50.0, 0.05)] {
            let half = v1 * tau
                + j * tau.powi(3) / 6.0
                + (v1 + 0.5 * j * tau * tau) * tau
                + 0.5 * j * tau.powi(3)
                - j * tau.powi(3) / 6.0;
            let crest = v1 + j * tau * tau;
            let v = crest_cap(v1, v1, 2.0 * half, a, j, vmax);
            assert!(v >= crest * (1.0 - 1e-9), "{v1} {tau}: {v} < {crest}");
        }
        assert_eq!(crest_cap(100.0, 100.0, 100.0, a, j, vmax), f64::INFINITY);
        assert_eq!(crest_cap(10.0, 100.0, 1e-3, a, j, vmax), 100.0);
        // crest_dist is continuous where the jerk phase reaches full acceleration.
        let dv1 = a * a / (2.0 * j);
        let (lo, hi) = (
            crest_dist(200.0, dv1 * (1.0 - 1e-9), a, j),
            crest_dist(200.0, dv1 * (1.0 + 1e-9), a, j),
        );
        assert!((hi - lo).abs() < 1e-6 * hi);
    }
}
