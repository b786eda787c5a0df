//! From moves to path segments: `G64 Q` merging, spline fits of CAM chords, corner blending
//! within `G64 P`, exact stops.
//!
//! Owns the streaming stages that turn [`Move`]s into [`Segment`]s with a global path parameter
//! s: the merger (a run of lines whose interior points stay within Q of the chord becomes one
//! line, as LinuxCNC's naive-CAM detector), the fit of runs of short lines (`fit.rs`) and the
//! blender. Line–line corners get a G2 piecewise-cubic blend (`geom.rs`) sized so its midpoint
//! stays within P of the corner; corners next to an arc, and tangent joins where the curvature
//! steps (line → tangent arc), get a G2 quintic Hermite blend (`geom.rs`) shrunk until its
//! sampled distance to the path it cuts off is within P. Every blend uses at most half of
//! either neighbour. `G61`, non-tangent corners at rapids, and corners where no blend fits stop
//! exactly; tangent joins pass without stopping, rapids included: a raster row of G1 runs and
//! G0 hops along one line is one motion whose feed cap changes, as in LinuxCNC's trajectory
//! planner, which blends rapids under G64 too. Each stage holds at most one run or move, so
//! memory does not grow with the program. Does not know limits or time.

use std::collections::VecDeque;

use kinematics::{Pose, Vec3, units::rad};

use crate::error::{ArcProblem, PlanError};
use crate::fit::{self, Chord};
use crate::geom::{Jet, Shape, V6, vec6};
use crate::moves::{Corner, Feed, Move, MoveKind};

/// Path length (mm of σ) given to one radian of a move of the angles only, so such moves get
/// a grid and a parameter like any other.
pub(crate) const ROTATION_LENGTH: f64 = 100.0;

/// Longest run merged by `G64 Q` (bounds the work per merged point).
const MAX_MERGE: usize = 64;

/// A tangent join at a rapid passes without a stop only if the slower feed is at least this
/// share of the faster: a rapid plunging tangentially into a slow feed (V-carving: 333 → 2.5
/// mm/s) is nearly a stop anyway, and the filtered profile could not be repaired under the
/// step (efficiency 0.88 → 0.26 on a corpus V-carve); raster rows (100 ↔ 333 mm/s) pass.
const RAPID_FEED_STEP: f64 = 0.2;

/// Direction change (rad) below which a join counts as tangent.
const TANGENT: f64 = 1e-6;

/// Step of p″ (1/mm: a radius of 1 km) below which a tangent join next to an arc is left
/// as it is (an arc split in two).
const CURVATURE_STEP: f64 = 1e-6;
/// Share of `G64 P` the path's geometry may use: the rest is for the joints' Hermite pieces
/// between knots, which leave the exact path by up to a few 10⁻⁴ of P where a corner's apex
/// is crossed fast (0.7 mm chords at F5400 within P 2.6 µm: 2.6127 µm measured at full P).
const TOLERANCE_SHARE: f64 = 0.999;
/// Share of `G64 P` an arc blend's sampled deviation may reach: the samples can miss the
/// peak between them by a little.
const BLEND_MARGIN: f64 = 0.9;
/// Moves shorter than this share of `G64 P` are cut out by the blend around them (`corner`).
const ABSORB: f64 = 0.1;
/// Most moves held for one such blend.
const MAX_ABSORBED: usize = 8;
/// Samples of an arc blend's deviation (intervals over its length).
const BLEND_SAMPLES: usize = 32;

/// Longest run of lines fitted as one spline (bounds the work and the latency of a fit; a
/// run cut here is blended at the cut like any corner).
const MAX_FIT: usize = 1024;
/// Fewest lines fitted: the first and the last stay lines, the spline runs between them.
const MIN_FIT: usize = 4;
/// Largest turn (rad) between two lines of a fitted run: sharper is a corner of the part,
/// not a chord of a curve.
pub(crate) const FIT_TURN: f64 = 0.5;

/// What kind of primitive a segment is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentKind {
    /// A programmed (possibly trimmed or merged) line.
    Line,
    /// A programmed arc or helix.
    Arc,
    /// A corner blend.
    Blend,
    /// A piece of a spline fitted to a run of short lines (`fit.rs`).
    Spline,
}

/// One primitive of the planned path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Segment {
    pub shape: Shape,
    pub kind: SegmentKind,
    /// σ-length.
    pub len: f64,
    /// Global path parameter at σ = 0.
    pub s0: f64,
    /// TCP speed cap (mm/s) on |p′|·ṡ.
    pub feed: f64,
    /// Angular speed cap (rad/s) on |θ′|·ṡ, for moves of the angles only.
    pub ang_feed: f64,
    /// `Some(dwell)`: the path stops at the end of this segment and stands `dwell` seconds.
    pub stop: Option<f64>,
    /// Source line.
    pub line: u32,
    /// Range of input-move indices whose programmed geometry this segment follows.
    pub moves: (u64, u64),
    /// Whether this is a rapid.
    pub rapid: bool,
    /// A fitted spline piece far enough from its run's ends that the grid may pass it
    /// without a point (`planner.rs`; near the ends the profile switches between
    /// accelerating and braking, and a coarse grid delays the switch).
    pub coarse: bool,
}

impl Segment {
    pub fn s1(&self) -> f64 {
        self.s0 + self.len
    }
    pub fn eval(&self, s: f64) -> Jet {
        self.shape.eval((s - self.s0).clamp(0.0, self.len))
    }
}

/// A move after validation, with its start pose and resolved geometry.
#[derive(Debug, Clone, Copy)]
struct Prim {
    shape: Shape,
    kind: SegmentKind,
    len: f64,
    end: V6,
    feed: f64,
    ang_feed: f64,
    rapid: bool,
    corner: Corner,
    line: u32,
    moves: (u64, u64),
    dwell: Option<f64>,
    coarse: bool,
}

impl Prim {
    /// Unit-σ direction at the end and the start.
    fn dir_end(&self) -> V6 {
        self.shape.eval(self.len).d1
    }
    fn dir_start(&self) -> V6 {
        self.shape.eval(0.0).d1
    }
}

/// Feed caps (mm/s on TCP speed, rad/s on angular speed) of a move of σ-length `len` that moves
/// the TCP `dist` mm and the angles `ang` rad.
fn feed_caps(
    feed: Feed,
    len: f64,
    dist: f64,
    ang: f64,
    max_feed: f64,
    line: u32,
) -> Result<(f64, f64, bool), PlanError> {
    let pos = |f: f64| {
        if f.is_finite() && f > 0.0 {
            Ok(f)
        } else {
            Err(PlanError::BadFeed { line, feed: f })
        }
    };
    let translating = dist > 1e-9;
    Ok(match feed {
        Feed::Rapid => (max_feed, f64::INFINITY, true),
        Feed::PerMinute(f) => {
            let f = pos(f)? / 60.0;
            if translating {
                (f.min(max_feed), f64::INFINITY, false)
            } else {
                // LinuxCNC: a move of rotary axes only reads F as degrees per minute.
                (max_feed, rad(f), false)
            }
        }
        Feed::InverseTime(f) => {
            let per_s = pos(f)? / 60.0; // the move takes 1/F minutes
            if translating {
                ((dist * per_s).min(max_feed), f64::INFINITY, false)
            } else {
                let _ = len;
                (max_feed, ang * per_s, false)
            }
        }
    })
}

/// Resolves a move (not a dwell) starting at `start` into a primitive.
fn resolve(m: &Move, start: &V6, idx: u64, max_feed: f64) -> Result<Prim, PlanError> {
    let line = m.line;
    let (shape, kind, len, end, dist, ang) = match m.kind {
        MoveKind::Line { end } => {
            if !end.is_finite() {
                return Err(PlanError::NotFinite {
                    line,
                    what: "end pose",
                });
            }
            let e = vec6(&end);
            let delta = e - start;
            let dist = delta.fixed_rows::<3>(0).norm();
            let ang = delta.fixed_rows::<3>(3).norm();
            let len = if dist > 1e-9 {
                dist
            } else {
                ang * ROTATION_LENGTH
            };
            let d = if len > 0.0 { delta / len } else { V6::zeros() };
            (
                Shape::Line { c0: *start, d },
                SegmentKind::Line,
                len,
                e,
                dist,
                ang,
            )
        }
        MoveKind::Arc {
            end,
            centre,
            normal,
            turns,
        } => {
            if !end.is_finite() || !centre.iter().all(|x| x.is_finite()) {
                return Err(PlanError::NotFinite {
                    line,
                    what: "arc end or centre",
                });
            }
            let bad = |reason| PlanError::BadArc { line, reason };
            if turns == 0 {
                return Err(bad(ArcProblem::ZeroTurns));
            }
            let nn = normal.norm();
            if !(nn.is_finite() && nn > 1e-9) {
                return Err(bad(ArcProblem::BadNormal));
            }
            let n = normal / nn;
            let e = vec6(&end);
            let p0: Vec3 = start.fixed_rows::<3>(0).into_owned();
            let p1 = end.pos;
            // Centre moved into the start's plane (its normal component is meaningless).
            let c = centre + n * (p0 - centre).dot(&n);
            let r0v = p0 - c;
            let r0 = r0v.norm();
            if r0 < 1e-6 {
                return Err(bad(ArcProblem::ZeroRadius { radius: r0 }));
            }
            let u = r0v / r0;
            let v = n.cross(&u);
            let rel = p1 - c;
            let k_total = rel.dot(&n);
            let plane = rel - n * k_total;
            let r1 = plane.norm();
            // The interpreter checks the radii (LinuxCNC accepts 0.05 mm or 0.1 %); a residue
            // within that is spread as a spiral, so the path still ends where programmed.
            if (r1 - r0).abs() > 0.05f64.max(1e-3 * r0) {
                return Err(bad(ArcProblem::RadiusMismatch { start: r0, end: r1 }));
            }
            let mut phi = plane.dot(&v).atan2(plane.dot(&u));
            if phi <= 1e-12 {
                phi += std::f64::consts::TAU;
            }
            let phi = phi + std::f64::consts::TAU * (turns - 1) as f64;
            let k = k_total / phi;
            let rm = 0.5 * (r0 + r1);
            let len = phi * (rm * rm + k * k).sqrt();
            let a0: Vec3 = start.fixed_rows::<3>(3).into_owned();
            let da = (end.angles - a0) / len;
            let shape = Shape::Helix {
                c,
                u,
                v,
                n,
                r0,
                dr: (r1 - r0) / phi,
                k,
                w: phi / len,
                a0,
                da,
            };
            (
                shape,
                SegmentKind::Arc,
                len,
                e,
                len,
                (end.angles - a0).norm(),
            )
        }
        MoveKind::Dwell { .. } => unreachable_dwell(),
    };
    let (feed, ang_feed, rapid) = feed_caps(m.feed, len, dist, ang, max_feed, line)?;
    Ok(Prim {
        shape,
        kind,
        len,
        end,
        feed,
        ang_feed,
        rapid,
        corner: m.corner,
        line,
        moves: (idx, idx),
        dwell: None,
        coarse: false,
    })
}

/// Dwells never reach `resolve` (the blender handles them first); this keeps the match total
/// without a panic path.
fn unreachable_dwell() -> (Shape, SegmentKind, f64, V6, f64, f64) {
    (
        Shape::Line {
            c0: V6::zeros(),
            d: V6::zeros(),
        },
        SegmentKind::Line,
        0.0,
        V6::zeros(),
        0.0,
        0.0,
    )
}

/// The streaming path builder: moves in, segments out.
#[derive(Debug)]
pub(crate) struct PathBuilder {
    max_feed: f64,
    default_tolerance: f64,
    orientation_tolerance: f64,
    /// The TCP pose at the end of everything pushed so far.
    cur: V6,
    /// Input move index of the next push.
    next_idx: u64,
    /// Merge run: moves that may still become one line (first..last), with their end points.
    run: Vec<(Move, u64, V6)>,
    run_start: V6,
    /// Lines collected for a spline fit (`fit.rs`), not yet emitted.
    chords: Vec<Prim>,
    /// Longest line (mm) that may join a fitted run; 0 switches fitting off.
    fit_max_chord: f64,
    /// Cartesian acceleration limit (mm/s²), for the braking distance near a run's ends.
    cart_accel: f64,
    /// The move whose end corner is not decided yet, and how much of its start a blend took.
    pending: Option<(Prim, f64)>,
    /// Moves after the pending one too short to blend around (`ABSORB`), held until the next
    /// corner: a blend from the pending move to the next one may cut them out.
    absorbed: Vec<Prim>,
    /// Global s of the next emitted segment.
    s: f64,
    pub out: VecDeque<Segment>,
}

impl PathBuilder {
    pub fn new(
        start: &Pose,
        max_feed: f64,
        default_tolerance: f64,
        orientation_tolerance: f64,
        fit_max_chord: f64,
        cart_accel: f64,
    ) -> PathBuilder {
        PathBuilder {
            max_feed,
            default_tolerance,
            orientation_tolerance,
            chords: Vec::new(),
            fit_max_chord,
            cart_accel,
            cur: vec6(start),
            next_idx: 0,
            run: Vec::new(),
            run_start: vec6(start),
            pending: None,
            absorbed: Vec::new(),
            s: 0.0,
            out: VecDeque::new(),
        }
    }

    pub fn push(&mut self, m: &Move) -> Result<(), PlanError> {
        let idx = self.next_idx;
        self.next_idx += 1;
        if let MoveKind::Dwell { seconds } = m.kind {
            if !(seconds.is_finite() && seconds >= 0.0) {
                return Err(PlanError::NotFinite {
                    line: m.line,
                    what: "dwell time",
                });
            }
            self.flush_run()?;
            self.stop_pending(seconds);
            return Ok(());
        }
        if let Corner::Blend {
            tolerance: Some(t),
            merge,
        } = m.corner
        {
            if !(t.is_finite() && t >= 0.0 && merge.is_finite() && merge >= 0.0) {
                return Err(PlanError::NotFinite {
                    line: m.line,
                    what: "G64 tolerance",
                });
            }
        }
        let end = match m.kind {
            MoveKind::Line { end } | MoveKind::Arc { end, .. } => end,
            MoveKind::Dwell { .. } => return Ok(()),
        };
        if !end.is_finite() {
            return Err(PlanError::NotFinite {
                line: m.line,
                what: "end pose",
            });
        }
        let e = vec6(&end);
        if self.try_merge(m, idx, &e) {
            self.cur = e;
            return Ok(());
        }
        self.flush_run()?;
        if mergeable(m) {
            self.run_start = self.cur;
            self.run.push((*m, idx, e));
            self.cur = e;
            return Ok(());
        }
        let prim = resolve(m, &self.cur, idx, self.max_feed)?;
        self.cur = e;
        self.accept(prim);
        Ok(())
    }

    /// Ends the program: everything is emitted, the last segment stops.
    pub fn finish(&mut self) -> Result<(), PlanError> {
        self.flush_run()?;
        self.stop_pending(0.0);
        Ok(())
    }

    fn try_merge(&mut self, m: &Move, idx: u64, e: &V6) -> bool {
        let Some((first, _, _)) = self.run.first() else {
            return false;
        };
        if !mergeable(m)
            || m.feed != first.feed
            || m.corner != first.corner
            || self.run.len() >= MAX_MERGE
        {
            return false;
        }
        let Corner::Blend { merge: q, .. } = m.corner else {
            return false;
        };
        let a = self.run_start;
        let chord = e - a;
        let cp = chord.fixed_rows::<3>(0).into_owned();
        let l2 = cp.norm_squared();
        if l2 < 1e-18 {
            return false;
        }
        let mut last_t = 0.0;
        for (_, _, p) in &self.run {
            let rel = p - a;
            let t = rel.fixed_rows::<3>(0).dot(&cp) / l2;
            if !(t > last_t && t < 1.0) {
                return false; // the run must advance along the chord
            }
            let off = rel - chord * t;
            if off.fixed_rows::<3>(0).norm() > q
                || off.fixed_rows::<3>(3).norm() > self.orientation_tolerance
            {
                return false;
            }
            last_t = t;
        }
        self.run.push((*m, idx, *e));
        true
    }

    fn flush_run(&mut self) -> Result<(), PlanError> {
        if self.run.is_empty() {
            return Ok(());
        }
        let (first, lo, _) = self.run[0];
        let (last, hi, end) = self.run[self.run.len() - 1];
        self.run.clear();
        let mut m = first;
        m.kind = MoveKind::Line {
            end: crate::geom::pose(&end),
        };
        m.corner = last.corner;
        let mut prim = resolve(&m, &self.run_start, lo, self.max_feed)?;
        prim.moves = (lo, hi);
        self.accept(prim);
        Ok(())
    }

    /// Takes the next primitive: collects runs of short lines for a spline fit, passes the
    /// rest to the corner decision.
    fn accept(&mut self, next: Prim) {
        if next.len <= 0.0 {
            return; // a move to where we are: nothing to plan
        }
        if self.fittable(&next) {
            let continues = self.chords.last().is_none_or(|last| {
                last.feed == next.feed
                    && last.ang_feed == next.ang_feed
                    && last.corner == next.corner
                    && angle(&last.dir_end(), &next.dir_start()) <= FIT_TURN
            });
            if !continues || self.chords.len() >= MAX_FIT {
                self.flush_fit();
            }
            self.chords.push(next);
        } else {
            self.flush_fit();
            self.corner(next);
        }
    }

    /// Whether `p` may be a chord of a fitted run: a translating G1 line, short, under `G64`
    /// with a tolerance.
    fn fittable(&self, p: &Prim) -> bool {
        let tol = self.tolerance(p);
        p.kind == SegmentKind::Line
            && !p.rapid
            && p.dwell.is_none()
            && p.len <= self.fit_max_chord
            && tol > 0.0
            && matches!(p.shape, Shape::Line { d, .. } if (d.fixed_rows::<3>(0).norm() - 1.0).abs() < 1e-9)
    }

    /// The share of a primitive's `G64 P` tolerance its end corner is blended within (0 under
    /// `G61`; `TOLERANCE_SHARE`).
    fn tolerance(&self, p: &Prim) -> f64 {
        match p.corner {
            Corner::Blend { tolerance, .. } => {
                TOLERANCE_SHARE * tolerance.unwrap_or(self.default_tolerance)
            }
            Corner::ExactStop => 0.0,
        }
    }

    /// Emits the collected run: fitted where it fits, split at the vertices where it does not.
    fn flush_fit(&mut self) {
        // Taken out and put back so that the buffer keeps its allocation.
        let run = std::mem::take(&mut self.chords);
        // Every collected primitive is a line (`fittable`).
        let chords: Vec<Chord> = run
            .iter()
            .filter_map(|p| match p.shape {
                Shape::Line { c0, d } => Some(Chord {
                    a: c0,
                    d,
                    len: p.len,
                }),
                _ => None,
            })
            .collect();
        self.emit_run(&run, &chords);
        self.chords = run;
        self.chords.clear();
    }

    /// `chords[i]` is the geometry of `run[i]` (built once per run, sliced at every split).
    fn emit_run(&mut self, run: &[Prim], chords: &[Chord]) {
        if run.len() < MIN_FIT {
            for p in run {
                self.corner(*p);
            }
            return;
        }
        let res = fit::fit(chords, self.tolerance(&run[0]), self.orientation_tolerance);
        match res {
            Err(fit::Split(v)) => {
                self.emit_run(&run[..v], &chords[..v]);
                self.emit_run(&run[v..], &chords[v..]);
            }
            Ok(f) => {
                // The first and last lines stay whole; the spline runs between them.
                let (first, last) = (run[0], run[run.len() - 1]);
                self.corner(first);
                // Braking distance at the run's feed (twice v²/2A): pieces closer to an end
                // keep their grid points.
                let near = first.feed * first.feed / self.cart_accel;
                let total = f.pieces.iter().map(|p| p.len).sum::<f64>();
                let mut at = 0.0;
                for piece in &f.pieces {
                    let coarse = at >= near && total - at - piece.len >= near;
                    at += piece.len;
                    let shape = Shape::Cubic {
                        c: piece.c,
                        speed: piece.speed,
                    };
                    self.corner(Prim {
                        shape,
                        kind: SegmentKind::Spline,
                        len: piece.len,
                        end: shape.eval(piece.len).x,
                        moves: (run[piece.chords.0].moves.0, run[piece.chords.1].moves.1),
                        coarse,
                        ..run[piece.along]
                    });
                }
                self.corner(last);
            }
        }
    }

    /// Takes the next primitive for the corner decision. A move shorter than `ABSORB` of the
    /// tolerance (CAM output's 0.3 µm lines and arcs between two arcs) would confine the blends
    /// on either side to half of itself, with a curvature that all but stops the machine
    /// there; it is held instead, and the blend from the move before it to the move after it
    /// cuts it out (within the tolerance less its length). Where no such blend fits, the held
    /// moves are planned as they are.
    fn corner(&mut self, next: Prim) {
        if next.len <= 0.0 {
            return;
        }
        let held: f64 = self.absorbed.iter().map(|p| p.len).sum();
        if let Some((prev, _)) = &self.pending
            && self.absorbed.len() < MAX_ABSORBED
            && self.absorbable(prev, &next, held + next.len)
        {
            self.absorbed.push(next);
            return;
        }
        if self.absorbed.is_empty() {
            return self.decide(next);
        }
        if let Some((prev, trim)) = self.pending.take() {
            let tol = self.tolerance(&prev) - held;
            if self.absorbable(&prev, &next, held)
                && let Some(blend) = self.arc_blend(&prev, &next, tol)
            {
                self.absorbed.clear();
                self.emit_blended(prev, trim, blend, next);
                return;
            }
            self.pending = Some((prev, trim));
        }
        self.release_absorbed();
        self.decide(next);
    }

    /// Plans the held moves as they are.
    fn release_absorbed(&mut self) {
        for p in std::mem::take(&mut self.absorbed) {
            self.decide(p);
        }
    }

    /// Whether a blend from `prev` may cut out held moves of total length `held` before
    /// `next`: both blended under `G64` with a tolerance, neither a rapid nor a dwell.
    fn absorbable(&self, prev: &Prim, next: &Prim, held: f64) -> bool {
        let tol = self.tolerance(prev).min(self.tolerance(next));
        held < ABSORB * tol
            && !(prev.rapid || next.rapid)
            && prev.dwell.is_none()
            && next.dwell.is_none()
            && matches!(prev.kind, SegmentKind::Line | SegmentKind::Arc)
            && matches!(next.kind, SegmentKind::Line | SegmentKind::Arc)
    }

    /// Decides the corner between the pending move and `next`, emits the pending move.
    fn decide(&mut self, next: Prim) {
        if next.len <= 0.0 {
            return;
        }
        let Some((prev, trim)) = self.pending.take() else {
            self.pending = Some((next, 0.0));
            return;
        };
        let u1 = prev.dir_end();
        let u2 = next.dir_start();
        let turn = angle(&u1, &u2);
        // A rapid always carries `ExactStop` (`Move::rapid`); whether the modal state is G61 is
        // told by the move after it.
        let exact_stop = if prev.rapid {
            matches!(next.corner, Corner::ExactStop)
        } else {
            matches!(prev.corner, Corner::ExactStop)
        };
        // A tangent join (collinear raster moves, G1 → G0 → G1 along one line) needs no stop,
        // even next to a rapid: the path has no corner, only the feed cap changes, and the
        // envelope decelerates to the lower cap before it (LinuxCNC's TP blends rapids too).
        let gentle = prev.feed.min(next.feed) >= RAPID_FEED_STEP * prev.feed.max(next.feed);
        let tol = self.tolerance(&prev);
        if turn < TANGENT && !exact_stop && (gentle || !(prev.rapid || next.rapid)) {
            // A curvature step (line → tangent arc, arcs of different radii) becomes a ramp
            // of curvature within `G64 P`; where none fits, the planner caps the speed at the
            // step instead (`planner.rs`).
            let arcs = prev.kind == SegmentKind::Arc || next.kind == SegmentKind::Arc;
            if arcs
                && !(prev.rapid || next.rapid)
                && tol > 0.0
                && curvature_step(&prev, &next) > CURVATURE_STEP
                && let Some(blend) = self.arc_blend(&prev, &next, tol)
            {
                self.emit_blended(prev, trim, blend, next);
                return;
            }
            return self.emit_whole(prev, trim, None, next);
        }
        if exact_stop || prev.rapid || next.rapid || tol <= 0.0 {
            return self.emit_whole(prev, trim, Some(0.0), next);
        }
        if prev.kind != SegmentKind::Line || next.kind != SegmentKind::Line {
            // Next to an arc: a quintic G2 blend, or an exact stop where none fits.
            match self.arc_blend(&prev, &next, tol) {
                Some(blend) => self.emit_blended(prev, trim, blend, next),
                None => self.emit_whole(prev, trim, Some(0.0), next),
            }
            return;
        }
        // Blend size: midpoint deviation d/6·|u₂ − u₁| ≤ ε in position and in orientation
        // (`Shape::Corner`), and d ≤ half of either line.
        let du = u2 - u1;
        let dp = du.fixed_rows::<3>(0).norm();
        let da = du.fixed_rows::<3>(3).norm();
        let mut d = (prev.len * 0.5).min(next.len * 0.5);
        if dp > 0.0 {
            d = d.min(6.0 * tol / dp);
        }
        if da > 0.0 {
            d = d.min(6.0 * self.orientation_tolerance / da);
        }
        if d <= 1e-9 {
            return self.emit_whole(prev, trim, Some(0.0), next);
        }
        self.emit(&prev, trim, prev.len - d, None);
        let c = prev.end;
        let blend = Prim {
            shape: Shape::Corner { c, u1, u2, d },
            kind: SegmentKind::Blend,
            len: 2.0 * d,
            end: c + u2 * d,
            feed: prev.feed.min(next.feed),
            ang_feed: prev.ang_feed.min(next.ang_feed),
            rapid: false,
            corner: prev.corner,
            line: next.line,
            moves: (prev.moves.0, next.moves.1), // a blend may reach back over a whole merged run
            dwell: None,
            coarse: false,
        };
        self.emit(&blend, 0.0, blend.len, None);
        self.pending = Some((next, d));
    }

    /// Emits the rest of `prev` whole (`stop`: stopping at its end); `next` waits, uncut.
    fn emit_whole(&mut self, prev: Prim, trim: f64, stop: Option<f64>, next: Prim) {
        self.emit(&prev, trim, prev.len, stop);
        self.pending = Some((next, 0.0));
    }

    /// Emits `prev` up to the blend's cut, then the blend; `next` waits, its first d cut.
    fn emit_blended(&mut self, prev: Prim, trim: f64, (d, blend): (f64, Prim), next: Prim) {
        self.emit(&prev, trim, prev.len - d, None);
        self.emit(&blend, 0.0, blend.len, None);
        self.pending = Some((next, d));
    }

    /// The quintic G2 blend of the corner between `prev` and `next` (next to an arc, or across
    /// held moves, `corner`; `geom.rs`), and its cut d: cut points σ = d before the corner and
    /// d after it (d ≤ half of either), the quintic Hermite of their jets, d shrunk until the
    /// blend's sampled
    /// distance to the cut-away path is within `BLEND_MARGIN` of `tol` (and of the
    /// orientation tolerance). `None` if no blend with d of at least 1 nm fits.
    fn arc_blend(&self, prev: &Prim, next: &Prim, tol: f64) -> Option<(f64, Prim)> {
        let (a, b) = (prev.shape.eval(prev.len), next.shape.eval(0.0));
        let du = b.d1 - a.d1;
        let dp = du.fixed_rows::<3>(0).norm();
        let da = du.fixed_rows::<3>(3).norm();
        let dk = (b.d2 - a.d2).fixed_rows::<3>(0).norm();
        let ot = self.orientation_tolerance;
        // First guess: a quartic corner's midpoint rule, 3d/16·|Δu|, for the turn, and for the
        // curvature step the quintic ramp's largest error, 0.0107·Δκ·d² (the interpolant of
        // ξ²·H(ξ) on [−1, 1] strays by at most 0.0215 of its end value).
        let mut d = (prev.len * 0.5).min(next.len * 0.5);
        if dp > 0.0 {
            d = d.min(16.0 * tol / (3.0 * dp));
        }
        if da > 0.0 {
            d = d.min(16.0 * ot / (3.0 * da));
        }
        if dk > 0.0 {
            d = d.min((tol / (0.0107 * dk)).sqrt());
        }
        for _ in 0..12 {
            if d <= 1e-6 {
                return None;
            }
            let (a, b) = (prev.shape.eval(prev.len - d), next.shape.eval(d));
            // σ-length: 2d first, then stretched until the speed |p′| nowhere exceeds 1 (the
            // neighbours' speed at the cut points), so the blend's feed cap does not dip below
            // theirs; a dip shorter than the jerk filter's window was overshot and repaired.
            let mut h = 2.0 * d;
            let mut shape = Shape::hermite5(&a, &b, h);
            let mut speed = max_speed(&shape, h);
            for _ in 0..8 {
                if speed <= 1.0 {
                    break;
                }
                // Overstretched a little: h·speed alone approached 1 from above.
                h *= 1.0 + 1.5 * (speed - 1.0);
                shape = Shape::hermite5(&a, &b, h);
                speed = max_speed(&shape, h);
            }
            if let Shape::Quintic { speed: bound, .. } = &mut shape {
                *bound = speed.max(1.0);
            }
            let (ep, ea) = blend_deviation(&shape, h, d, prev, next);
            let fp = if ep > 0.0 {
                BLEND_MARGIN * tol / ep
            } else {
                1.0
            };
            let fa = if ea > 0.0 {
                BLEND_MARGIN * ot / ea
            } else {
                1.0
            };
            let f = fp.min(fa);
            if f >= 1.0 {
                let blend = Prim {
                    shape,
                    kind: SegmentKind::Blend,
                    len: h,
                    end: shape.eval(h).x,
                    feed: prev.feed.min(next.feed),
                    ang_feed: prev.ang_feed.min(next.ang_feed),
                    rapid: false,
                    corner: prev.corner,
                    line: next.line,
                    moves: (prev.moves.0, next.moves.1),
                    dwell: None,
                    coarse: false,
                };
                return Some((d, blend));
            }
            // The error grows like d at a turn and like d² at a curvature step: scaling d by
            // the ratio converges from above in a few rounds either way.
            d *= f.clamp(0.25, 0.95);
        }
        None
    }

    fn stop_pending(&mut self, dwell: f64) {
        self.flush_fit();
        self.release_absorbed();
        if let Some((prev, trim)) = self.pending.take() {
            self.emit(&prev, trim, prev.len, Some(dwell));
        } else if dwell > 0.0 {
            // A dwell with nothing pending: stand at the end of the last segment.
            if let Some(last) = self.out.back_mut() {
                last.stop = Some(last.stop.unwrap_or(0.0) + dwell);
            } else {
                let p = self.cur;
                self.out.push_back(Segment {
                    shape: Shape::Line {
                        c0: p,
                        d: V6::zeros(),
                    },
                    kind: SegmentKind::Line,
                    len: 0.0,
                    s0: self.s,
                    feed: self.max_feed,
                    ang_feed: f64::INFINITY,
                    stop: Some(dwell),
                    line: 0,
                    moves: (
                        self.next_idx.saturating_sub(1),
                        self.next_idx.saturating_sub(1),
                    ),
                    rapid: false,
                    coarse: false,
                });
            }
        }
    }

    /// Emits σ ∈ [from, to] of `p` as a segment.
    fn emit(&mut self, p: &Prim, from: f64, to: f64, stop: Option<f64>) {
        let len = (to - from).max(0.0);
        let shape = if from > 0.0 {
            p.shape.trimmed(from)
        } else {
            p.shape
        };
        let stop = match (stop, p.dwell) {
            (Some(a), Some(b)) => Some(a + b),
            (a, b) => a.or(b),
        };
        self.out.push_back(Segment {
            shape,
            kind: p.kind,
            len,
            s0: self.s,
            feed: p.feed,
            ang_feed: p.ang_feed,
            stop,
            line: p.line,
            moves: p.moves,
            rapid: p.rapid,
            coarse: p.coarse,
        });
        self.s += len;
    }
}

fn mergeable(m: &Move) -> bool {
    matches!(m.kind, MoveKind::Line { .. })
        && matches!(m.feed, Feed::PerMinute(_))
        && matches!(m.corner, Corner::Blend { merge, .. } if merge > 0.0)
}

/// Step of the TCP's σ-curvature vector p″ at the join of `prev` and `next` (1/mm).
fn curvature_step(prev: &Prim, next: &Prim) -> f64 {
    (next.shape.eval(0.0).d2 - prev.shape.eval(prev.len).d2)
        .fixed_rows::<3>(0)
        .norm()
}

/// Largest sampled TCP speed |p′| of a quintic blend over σ ∈ [0, h], ends included.
fn max_speed(blend: &Shape, h: f64) -> f64 {
    (0..=BLEND_SAMPLES)
        .map(|i| {
            let d1 = blend.eval(h * i as f64 / BLEND_SAMPLES as f64).d1;
            d1.fixed_rows::<3>(0).norm()
        })
        .fold(0.0, f64::max)
}

/// Largest sampled distance (position, mm; orientation, rad) of a quintic blend over σ ∈
/// [0, h] from the path it replaces: the last d of `prev` and the first d of `next`. Each
/// sample is projected on both pieces by Newton steps from the point at the same share of
/// the way.
fn blend_deviation(blend: &Shape, h: f64, d: f64, prev: &Prim, next: &Prim) -> (f64, f64) {
    let pos = |v: &V6| -> Vec3 { v.fixed_rows::<3>(0).into_owned() };
    let project = |shape: &Shape, lo: f64, hi: f64, x: &Vec3, mut s: f64| -> (f64, V6) {
        for _ in 0..4 {
            let j = shape.eval(s);
            let r = pos(&j.x) - x;
            let t = pos(&j.d1);
            let fp = t.norm_squared() + r.dot(&pos(&j.d2));
            if fp <= 0.0 {
                break;
            }
            s = (s - r.dot(&t) / fp).clamp(lo, hi);
        }
        let p = shape.eval(s).x;
        ((pos(&p) - x).norm(), p)
    };
    let (mut ep, mut ea) = (0.0f64, 0.0f64);
    for i in 1..BLEND_SAMPLES {
        let share = i as f64 / BLEND_SAMPLES as f64;
        let x = blend.eval(h * share).x;
        let xp = pos(&x);
        let along = (2.0 * share - 1.0) * d; // path length from the corner, as a first guess
        let on_prev = project(
            &prev.shape,
            prev.len - d,
            prev.len,
            &xp,
            (prev.len + along).min(prev.len),
        );
        let on_next = project(&next.shape, 0.0, d, &xp, along.max(0.0));
        let (dist, p) = if on_prev.0 <= on_next.0 {
            on_prev
        } else {
            on_next
        };
        ep = ep.max(dist);
        ea = ea.max((x - p).fixed_rows::<3>(3).norm());
    }
    (ep, ea)
}

/// Angle between two 6-D directions.
fn angle(a: &V6, b: &V6) -> f64 {
    let (na, nb) = (a.norm(), b.norm());
    if na == 0.0 || nb == 0.0 {
        return std::f64::consts::PI;
    }
    let c = a.dot(b) / (na * nb);
    let s = (a / na - b / nb).norm();
    // 2·asin(|â − b̂|/2) is accurate near 0, where acos is not.
    if c > 0.0 {
        2.0 * (0.5 * s).min(1.0).asin()
    } else {
        std::f64::consts::PI - 2.0 * (0.5 * (a / na + b / nb).norm()).min(1.0).asin()
    }
}

/// The programmed (unblended, unmerged) geometry of a move from `start`, for `verify`:
/// its shape, σ-length and end. `None` for dwells and invalid moves.
pub(crate) fn programmed(m: &Move, start: &V6) -> Option<(Shape, f64, V6)> {
    if matches!(m.kind, MoveKind::Dwell { .. }) {
        return None;
    }
    let p = resolve(m, start, 0, f64::INFINITY).ok()?;
    Some((p.shape, p.len, p.end))
}
