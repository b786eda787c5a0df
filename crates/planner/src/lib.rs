//! Time-optimal feed along a blended pose path, in two passes: reachability analysis on a path
//! grid under Cartesian *and* joint limits (TOPP-RA, Pham & Pham 2018), then a jerk-limited
//! profile inside that envelope, streamed through a bounded look-ahead window.
//!
//! # Method
//! 1. **Path** (`path.rs`, `geom.rs`, `fit.rs`): lines, arcs and helices of the TCP with A/B/C
//!    interpolated linearly along them; `G64 Q` merges near-collinear lines; a run of short
//!    lines (CAM chords ≤ `fit_max_chord`, turns ≤ 0.5 rad, one feed) becomes one
//!    curvature-continuous cubic B-spline within `G64 P` (control points on the polyline
//!    resampled at equal arc length, clamped G2 onto its first and last line, every piece
//!    checked against the chords; where a piece strays the run is split at the vertex);
//!    remaining line–line corners get a G2 blend in all six coordinates, piecewise cubic
//!    with χ‴ = ±(u₂ − u₁)/d² (the least peak geometric jerk), sized by `G64 P` and using at
//!    most half of either line; corners next to arcs and helices, and
//!    tangent joins where the curvature steps (line → tangent arc), get the quintic Hermite
//!    of the two neighbours' jets (χ, χ′, χ″) at cut points d before and after the join,
//!    stretched in σ so that |p′| ≤ 1 and shrunk until its sampled distance to the cut-away
//!    path is within `G64 P`; the geometry uses 0.999 of `G64 P`, the rest is for the joints'
//!    Hermite pieces between knots; `G61`, non-tangent corners at rapids and corners where no
//!    blend fits stop exactly; tangent joins (collinear G1/G0 raster rows included) never stop.
//! 2. **Envelope** (`topp.rs`): on a grid of the path parameter s (≤ `grid_step`, finer on
//!    blends, 0.5–1 `grid_step` along a spline that hardly turns), every limit becomes linear in (s̈, ṡ²) through the exact path derivatives
//!    (`Kinematics::path_derivatives`: q′ = ∂q/∂χ·χ′, q″ = ∂q/∂χ·χ″ + χ′ᵀ∂²q/∂χ²χ′):
//!    |q_j′|·ṡ ≤ V_j, |q_j′·s̈ + q_j″·ṡ²| ≤ A_j for each joint, the feed |p′|·ṡ ≤ F, per-axis
//!    TCP acceleration, angular rate and acceleration. A backward pass computes the controllable
//!    sets and a forward pass the time-optimal ṡ(s) (Pham & Pham, IEEE T-RO 34(3), 2018;
//!    box constraints solved in closed form, notes-planning.md §3.3). Jerk enters the envelope
//!    as speed caps from the geometric terms q‴·ṡ³ and p‴·ṡ³ and at curvature steps.
//! 3. **Jerk** (`profile.rs`): the envelope, planned at a share k of the acceleration limits
//!    (`Config::accel_share`, 0.5), is averaged in time over a window T = 2·k·A/J (FIR
//!    kinematic smoothing: Biagiotti & Melchiorri 2012; Tajima & Sencer 2016), which bounds s⃛
//!    and keeps the path; every stop gets a standstill of T so the averaged motion stops exactly
//!    there, and every dip of the envelope (a corner) is held for T (`topp::erode`) so the
//!    average cannot overshoot it. The averaged profile is checked at every knot against every
//!    limit (velocity, acceleration, finite-difference jerk; joints and TCP), where it crosses
//!    grid points (speed caps and acceleration rows) and, for joint jerk, on the Hermite output
//!    sampled at the servo period; the envelope is lowered where it fails, on the grid points
//!    of the stretch the filter averaged and the nearest one beyond each end (`planner.rs`;
//!    widened by a fixed 1 mm instead, the repairs cost 4 % of the corpus programs' time,
//!    a third of one program crawling at 0.3 mm/s). A speed cap the filter overshoots is
//!    held for T around it; where that hold is already in place and a window's committed
//!    start, braking at the envelope's edge, cannot reach its first points, the stretch is
//!    lowered instead, so every repair round changes the envelope. Cost: about T per stop or
//!    sharp corner over the bound (notes-planning.md §6); a stretch between two stops that a
//!    window commits whole gets its own T′ = √(v·T/u) ≤ T with its accelerations at T′/T,
//!    so the jerk bound holds and slow stop-to-stop moves pay T′ instead of T; or, where
//!    sooner, accelerations up to the whole A with the window its own raw profile needs
//!    (a cruise between accelerating and braking swings s̈ by its peak only; a crest too
//!    short to cruise is capped until it does), which makes a move from rest to rest the
//!    jerk-limited S-curve (`Planner::stretch_windows`). Elsewhere every change of speed Δv takes
//!    Δv/(k·A) + T, least at k = √(Δv·J/2)/A: a jerk-limited optimum needs 2√(Δv/J), so the
//!    full-A filter (k = 1, T = 0.12 s on the default machine) spent 2.5× that on the 20 mm/s
//!    dips of corner-dense programs; k = 0.5 halves T and costs rapids from rest a little
//!    (74 corpus programs Σbound/Σduration 0.900 → 0.923; the trade is measured in `Config`).
//!    A stretch between stops that no window commits whole gets its window where it leaves
//!    its stop, c·T with its accelerations at c·k·A for c of 1, 0.7, 0.5 or 0.35, whichever
//!    plans the part that window commits soonest with each deep dip held for c·T (priced at
//!    (1 − v_d/v)·c·T), and keeps it to its next stop, where the window may change
//!    (`Planner::open_stretches`; corpus: geometric mean of durations −1.6 %, an engraving
//!    and a CAM relief 12–15 % sooner, corner-dense PCBs 4 %, none slower by 0.4 %).
//! 4. **Streaming** (`planner.rs`): a window of `lookahead` mm (or `max_window_points`) ending in
//!    a stop is planned and all but its last `reserve` mm committed (or up to the last stop in
//!    the later half of that, so that a stretch between stops is committed whole and gets
//!    its own window, §3); memory depends on the window, not on the program (7.0 MB peak RSS
//!    for 10⁵ and for 10⁶ lines, `examples/memory.rs`).
//! 5. **Output** (`output.rs`): knots every `knot_period` with exact IK position and velocity of
//!    every joint (q′ and q″ at a knot are the Hermite interpolation, in s, of the exact values
//!    at the grid points around it wherever the path between them is C²; across stops,
//!    corners and curvature steps they are evaluated exactly); joints follow cubic Hermite
//!    segments between knots; `verify.rs` samples those
//!    at the servo period, maps them back by FK and measures everything against the limits and
//!    the programmed path.
//! 6. **Bound and baseline**, same grid, same windows: T*₂ (all velocity and acceleration
//!    limits, no jerk — no jerk-limited plan can beat it) and the Cartesian-only plan, derated
//!    by the one global factor that makes it respect every joint limit. Beside them a
//!    jerk-aware bound, T*₂ under speed caps that every motion within the TCP's per-axis jerk
//!    and acceleration limits obeys on this path (`Stats::bound_jerk_s`): across the tangent
//!    the jerk is p‴⊥ṡ³ + 3p″⊥ṡs̈, exactly p‴⊥ṡ³ where the curvature is zero (the ends of
//!    corner blends); near a stop that is not a reversal the motion is at rest with zero
//!    acceleration, so it is under the jerk-limited braking curve; at a corner blend the
//!    direction across its outgoing line (of least ‖·‖₁ for the incoming motion) comes to
//!    rest with zero acceleration at the blend's end, and the one across the incoming line
//!    leaves rest at its start, so the TCP's motion along it is under the braking curve for
//!    as far as it moves monotonically along it (lines, blends, fitted cubics); and along a
//!    line ṡ is a one-dimensional jerk-limited motion, which between the caps of the line's
//!    ends cannot rise above the crest it has room for; and where the path curls (κ² at
//!    least K over a stretch) the turning centripetal acceleration is jerk along the
//!    tangent, κ²v³, so the tangential acceleration of any motion above (‖t‖₁·J/K)^⅓ is
//!    driven up until it passes its limit or the motion leaves the stretch, which caps the
//!    speed inside it near that value (`planner::curl_cap`). T*₂ ≤ it ≤ any jerk-limited
//!    plan, this one included (asserted on every test program, the property tests and the
//!    corpus programs); T*₂ / it (`Stats::jerk_ceiling`) is the highest efficiency any
//!    jerk-limited plan of this path can reach. It is a lower bound, not an optimum
//!    (`notes-planning.md` §6 calls that T*₃).
//!
//! # Known limits (measured by `tests/programs.rs`, `examples/throughput.rs` and the corpus
//! programs of `cli/tests/corpus_plan.rs`; the corpus sums by `cli/tests/corpus_figures.rs`)
//! - On 14 of the 74 corpus programs no plan within the jerk limits can reach efficiency 0.80
//!   on the blended path: their jerk ceilings are 0.36–0.78 (a 3-D relief raster, bear.nc,
//!   0.55 against the 0.35 reached; a CAM relief, headrough.nc, 0.72 against 0.54; an
//!   engraving, locket, 0.78 against 0.61; LHchips4 0.66 against 0.38; 3D_Chips 0.62 against
//!   0.44; LinuxCNC's random-line and kink stress tests 0.36 and 0.38; its spiral test of
//!   0.01 mm chords, curling to a radius of 25 µm at the largest feed, 0.55 against 0.38,
//!   0.97 before the curl caps). Measured against the
//!   jerk-aware bound the plans reach 0.966 in all (Σ over the 74; 0.954 against T*₂), and 59
//!   of the 74 reach 0.80 of it; 57 reach 0.80 of T*₂. Of the 3 others under 0.80, a PCB
//!   (TinyPOV, 0.61 against a ceiling of 0.81) is corner-dense, a laser raster (la_peinture,
//!   0.74 against 0.91) dense in feed changes between G1 and G0, and a 25.4 mm square at
//!   the largest feed (UGS's mixing_units, 0.63 against 0.86; under G61 it takes 1.42 s
//!   instead of 1.65 s, each side a stop-to-stop S-curve) all corners, where the FIR filter
//!   holds every dip for its window. What any jerk layer could still win at the corner
//!   speeds these plans have (`cli/tests/profile_model.rs`: ideal jerk-limited S-curves
//!   between consecutive minima of the planned TCP speed, TCP limits only, a model):
//!   TinyPOV's cuts 483.4 → 413.2 s, so ≤ 0.67 for the program; mixing_units 1.0 → 0.8 s of
//!   its 1.65 s, ≤ 0.70. On both the corner speeds bind as much as the filter: a 90° corner
//!   within 0.01 mm runs at 3–4 mm/s under the geometric-jerk cap of its blend
//!   (`CORNER_JERK_SHARE`), where the jerk-free bound takes √(A·R) and the jerk-aware bound
//!   caps a blend only at its ends (zero curvature); per-axis S-curves overlapped across the
//!   corner (each axis's change of speed v in 2√(v/J), the path then passing the corner at
//!   v^1.5/(6√J)) would allow (6·√J·ε)^⅔ ≈ 5.6 mm/s there, an FIR corner smoothing in the
//!   manner of Tajima & Sencer not built here. On la_peinture the filter's share is larger: the stretches between its speed
//!   minima take 921.1 s, as ideal S-curves at the peaks the plan reaches in them 831.1 s,
//!   0.82 (its rows end in dips of 0.4 mm/s, each held for T, and it ramps at k·A; a jerk
//!   layer other than one FIR window per stretch could reach 0.80 there). A CamBam profile
//!   of plunges, rapids and one arc (Alien_Face) reaches 0.81
//!   (0.79 while its 39–52 mm rapids between stops, split by window commit points or
//!   refused a window of their own, ran 20–25 % over their S-curves). Tried and not kept:
//!   stretches between deep dips (≤ 0.1 of the crests either side) planned like those
//!   between stops, with their own windows, switched at the dip's flat bottom (every window
//!   centred on the same lag T/2, so that a switch at constant speed is continuous to the
//!   jerk): mixing_units 1.65 → 1.48 s, but the 74 programs' geometric mean +0.09 % (a
//!   stress test +9 %, engraving +2.5 %); the bottoms must stay flat through the repairs (a
//!   repair lowering part of one left the wrong window running into the next stretch, 5 %
//!   over the jerk limit, unrepaired), and held for a stretch's own shorter window a dip
//!   inside it let the filter cross the feed by 10⁻⁴ between knots (DXF473, 3 % sooner).
//! - On the 74 corpus programs that plan, Σbound/Σduration is 0.954 and 57 of them reach 0.80
//!   (0.949 with T for every stretch that no window commits whole, 0.946 with one acceleration share for every stretch between stops, 55 with line ends
//!   gridded to `FINE_STEP` at any feed, 54 with one filter window for every stretch; 0.92 and 53 with half the jerk limit for the geometric term, no feed share
//!   on blends and quartic Bézier corners, `planner.rs`, `geom.rs`; 0.90 and 46 with the
//!   envelope at the full acceleration and T = 2A/J; on the 52 measured earlier, 0.81 before
//!   arc blending and 0.87 before repairs were confined to the stretch they fix). Arc joins are blended: 0.81 → 0.87
//!   (`communicator.nc`, 4 335 arcs, 0.49 → 0.70, 0.79 at k = 0.5, 0.82 with the geometric
//!   share at 0.7; `birthday.nc` 0.62 → 0.87; `Alien.tap`, arcs with 0.3 µm moves between
//!   them, 0.85 → 0.95). A corner or a curvature step within 0.01 mm still caps
//!   the speed under the jerk limit: a serpentine of tangent half-circles R2 flips the
//!   centripetal acceleration by 2 500 mm/s² at 50 mm/s within a 2 mm ramp and runs at 0.70
//!   of the jerk-free bound (`tests/programs.rs`). Unblended joins (`G64 P0`) keep the cap
//!   at which the step of q″·ṡ² is ≤ J × servo period. A 90° corner between a plunge and an
//!   arc is blended like a line corner, at a crawl (notes-planning.md §6), and can take a
//!   little longer than the exact stop it replaced (+2 % on a FreeCAD test program of four
//!   such corners).
//! - Dense CAM chords of smooth curves are fitted (`fit.rs`) and run near the bound (0.93 on
//!   the test's 0.25 mm sine, 0.95–0.99 on `examples/throughput.rs`; they were 0.63 and 0.69
//!   with a blend at every chord corner, whose curvature bump 0 → κ → 0 per chord made a dip
//!   of the geometric-jerk cap at every vertex, held for T by `topp::erode`). What stays far
//!   from the bound are programs of real corners: a 3-D relief raster (0.38) turns 5–30° every
//!   0.3–0.8 mm, too sharp to fit within 0.01 mm, and each blended corner caps the speed at
//!   (0.7·J/|p‴|)^⅓ (10–50 mm/s there; the jerk-free bound takes it at the centripetal limit,
//!   ~70 mm/s), then holds that dip for T; a laser raster (0.72) stops or reverses at the end
//!   of every row, and a jerk-limited stop from 100 mm/s costs at least 2·(2√(v/J) − v/A) ≈
//!   0.11 s more than a jerk-free one (J = 50 000, A = 3 000) — the filter's cost, T + the
//!   slower ramps, ≈ 0.13 s, is close to that, so the bound T*₂ cannot be reached there by
//!   any jerk-limited plan.
//! - The jerk limit is held by the filter window plus checks at knots (2 ms), at grid points
//!   and on the output itself: the planner samples its Hermite segments at the servo period
//!   and checks their third-difference joint jerk, exactly what `verify` and the MCU see (a
//!   micro-blend crossed within one knot period showed there at up to 12× the limit on corpus
//!   programs and nowhere in the knots' accelerations; now ≤ 1.01 on every corpus program
//!   measured). Cartesian jerk is checked at the knots only: `verify` reports it at the servo
//!   period too (`VerifyReport::max_cart_jerk_ratio`), where the joints' C¹ Hermite pieces
//!   step in acceleration at every knot and third differences see each step as jerk: ≤ 1.14
//!   on the test programs, up to 2.6× on the corpus (DXF473, bear; bear 1.0 with knots every
//!   1 ms, at 31 % more instructions). Velocities making
//!   the pieces C² (the cubic spline's through the knots) brought DXF473 to 1.1 but crossed
//!   the feed by 0.14 % at micro-blends crossed within a few knots, where no spline through
//!   2 ms knots is smooth; not kept.
//!   Checking it like the joints' (their third differences mapped through (∂q/∂χ)⁻¹ at each
//!   knot, added to the knots' own TCP jerk) held it at ≤ 1.011 on DXF473 and LHchips4, but
//!   took 1.9× the instructions (a Jacobian per knot) and left 7 knots of tiger.nc at 1.03
//!   unrepaired; not kept either.
//!
//! Rejected: Cartesian planning derated by one global factor so that no slider exceeds its
//! limit (LinuxCNC with non-trivial kinematics today). It runs the whole program at its worst
//! pose's speed; it is computed here only as the baseline. Rejected for the jerk layer:
//! third-order TOPP (Pham & Pham, ICRA 2017), whose profiles do not join smoothly and whose
//! integration stops at singularities, and per-segment Ruckig solves in the loop (LinuxCNC
//! PR #4154's "solve storm").
//!
//! Deterministic: no clock is read (architecture invariant 5, `clippy.toml`); the same moves
//! and machine give bit-identical knots (`tests/plan.rs`).
//!
//! # Use
//! ```
//! use kinematics::{Hexaglide, Pose, Tool};
//! use planner::{Config, Limits, Move, Planner};
//! let machine = Hexaglide::default_machine();
//! let start = Pose::new(0.0, 0.0, -560.0, 0.0, 0.0, 0.0);
//! let mut p = Planner::new(&machine, Tool::NONE, start, Limits::default(), Config::default()).unwrap();
//! p.push(&Move::line(Pose::new(50.0, 0.0, -560.0, 0.0, 0.0, 0.0), 3000.0, 1)).unwrap();
//! p.finish().unwrap();
//! let mut last = None;
//! while let Some(k) = p.pop() { last = Some(k); } // send (t, q, q̇) to the MCU
//! assert!((last.unwrap().tcp.pos.x - 50.0).abs() < 1e-9);
//! ```

mod error;
mod fit;
mod geom;
mod limits;
mod moves;
mod output;
mod path;
mod planner;
mod profile;
mod topp;
mod verify;

pub use error::{ArcProblem, PlanError};
pub use limits::{Config, Limits};
pub use moves::{Corner, Feed, Move, MoveKind};
pub use output::{JointSegment, Knot};
pub use path::SegmentKind;
pub use planner::{Planner, Stats};
pub use verify::{Verifier, VerifyReport, verify_plan};

use kinematics::{Kinematics, Pose, Tool};

/// A whole plan in memory (tests, small programs): the knots and the figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Every knot, in time order.
    pub knots: Vec<Knot>,
    /// The run's figures.
    pub stats: Stats,
}

/// Plans `moves` from rest at `start` and collects every knot.
pub fn plan(
    kin: &dyn Kinematics,
    tool: Tool,
    start: Pose,
    moves: &[Move],
    lim: &Limits,
    cfg: &Config,
) -> Result<Plan, PlanError> {
    let mut p = Planner::new(kin, tool, start, *lim, *cfg)?;
    let mut knots = Vec::new();
    for m in moves {
        p.push(m)?;
        while let Some(k) = p.pop() {
            knots.push(k);
        }
    }
    p.finish()?;
    while let Some(k) = p.pop() {
        knots.push(k);
    }
    Ok(Plan {
        knots,
        stats: *p.stats(),
    })
}
