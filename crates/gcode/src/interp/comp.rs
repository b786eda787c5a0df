//! Cutter radius compensation (G40, G41/G42, G41.1/G42.1) with a non-zero
//! radius, in G17 and G18, as LinuxCNC 2.9's rs274ngc does it.
//!
//! Owns the compensated geometry (`convert_straight_comp1/comp2`,
//! `convert_arc_comp1/comp2` in LinuxCNC's `interp_convert.cc`) and the
//! *pending-move queue* (`interp_queue.cc`): the last compensated move is
//! held back until the next one is known, because a concave corner moves
//! its end point back to where the two offset paths intersect
//! (`move_endpoint_and_flush`). While a move is held, the canonical calls
//! LinuxCNC queues too (feed, dwell, spindle, coolant, comments) wait behind
//! it; every other call (messages, tool select, units…) goes out at once,
//! ahead of it, exactly as in LinuxCNC's transcripts.
//!
//! Geometry is plane-agnostic as in LinuxCNC: (first, second) are the
//! plane's in-plane axes (`plane_axes`: X Y in G17, Z X in G18), the third is
//! the plane normal. Positions are program coordinates; `st.pos` is where
//! the tool centre is, `st.programmed` the programmed (uncompensated) point.
//! Lathe tools (orientation 1–8 in G18) are moved from the radius centre to
//! the tool's origin only when a queued move is issued (`latheorigin_x/z`).
//!
//! Does not know: arc centre rules (`motion.rs`), what comes after G40.
//! Tests: the unit tests below; `tests/conformance.rs` (LinuxCNC's
//! `tests/ccomp/*`, `interp/cam-nisley`, `bad/ccomp-arcexit`);
//! `tests/oracle.rs` (`cutter_comp_agrees_with_rs274`).

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use super::{Core, Side};
use crate::block::Block;
use crate::canon::{Canon, Op, Plane};
use crate::error::{ErrorKind, Result};
use crate::span::Span;

/// LinuxCNC `TOLERANCE_CONCAVE_CORNER`: radians within which a corner is
/// taken as straight (no corner arc) or as a reversal.
const SMALL: f64 = 0.05;
/// LinuxCNC 2.9 `TOLERANCE_EQUAL`.
const TOLERANCE_EQUAL: f64 = 0.0001;

/// π/2 − `FRAC_PI_2`: what LinuxCNC's long-double `M_PI_2l` adds.
const PIO2_LO: f64 = 6.123_233_995_736_766e-17;

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `a + h·M_PI_2l + x` as C evaluates it on x86-64 — in extended precision,
/// because LinuxCNC writes its angles with the long-double constants
/// `M_PIl`/`M_PI_2l` — rounded once to double where it is stored. Plain
/// f64 arithmetic lands an ulp away often enough to flip a `%.4f` tie in
/// the transcript.
fn add_half_pis(a: f64, h: f64, x: f64) -> f64 {
    let hi = h * FRAC_PI_2;
    let lo = h.mul_add(FRAC_PI_2, -hi) + h * PIO2_LO;
    let (s, e) = two_sum(a, hi);
    let (s2, e2) = two_sum(s, x);
    s2 + (e + e2 + lo)
}

/// Compensation in effect (set by G41/G42, cleared by G40 and M2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CompMode {
    pub side: Side,
    /// Tool radius, program units, never negative (a negative table
    /// diameter switches the side, as LinuxCNC).
    pub radius: f64,
    /// Lathe tool orientation (0 or 9: a mill, no origin shift).
    pub orientation: i32,
}

/// Where a queued move came from, stamped on it when it is issued.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stamp {
    pub span: Span,
    pub n: Option<i64>,
    pub n_digits: u8,
}

impl Stamp {
    #[inline]
    pub fn new(span: Span, n: Option<i64>, n_digits: u8) -> Self {
        Stamp { span, n, n_digits }
    }
}

#[derive(Debug, Clone)]
enum Queued {
    /// Straight move; `dir` is the programmed direction in the plane (LinuxCNC
    /// keeps it to detect a move reversed by a concave corner).
    Line {
        traverse: bool,
        dir: [f64; 2],
        end: [f64; 6],
        stamp: Stamp,
    },
    /// Arc in the plane about `centre`; `original_turns` is its sweep as
    /// computed (0: a corner arc, whose end never moves).
    Arc {
        original_turns: f64,
        end: [f64; 6],
        centre: [f64; 2],
        turn: i32,
        stamp: Stamp,
    },
    Other(Canon),
}

/// LinuxCNC's `qc()` queue with its `endpoint`: the start, in the plane, of
/// the queued move (valid after `set_endpoint`).
#[derive(Debug, Default)]
pub(crate) struct Pending {
    items: Vec<Queued>,
    endpoint: Option<[f64; 2]>,
}

impl Pending {
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Holds a non-motion call behind the queued move.
    pub fn push_other(&mut self, c: Canon) {
        self.items.push(Queued::Other(c));
    }

    /// G20/G21 with a move held: LinuxCNC's `qc_scale`.
    pub fn scale(&mut self, k: f64, plane: Plane) {
        let (a1, a2, a3) = super::plane_axes(plane);
        if self.items.is_empty() {
            return;
        }
        for q in &mut self.items {
            // LinuxCNC's `qc_scale` rescales the endpoint once per queued
            // item, not once: with calls queued behind the move it ends up
            // off, and the next corner's gouge check sees that. Reproduced.
            if let Some(e) = &mut self.endpoint {
                e[0] *= k;
                e[1] *= k;
            }
            match q {
                Queued::Line { end, .. } => {
                    for i in [a1, a2, a3] {
                        end[i] *= k;
                    }
                }
                Queued::Arc { end, centre, .. } => {
                    for i in [a1, a2, a3] {
                        end[i] *= k;
                    }
                    centre[0] *= k;
                    centre[1] *= k;
                }
                // Issued after USE_LENGTH_UNITS, rs274's canon reads the
                // rate in the new units: keep the number, not the speed.
                Queued::Other(Canon {
                    op: Op::SetFeedRate(f),
                    ..
                }) => *f /= k,
                Queued::Other(_) => {}
            }
        }
    }

    /// The first queued move, if it is an arc: (end, centre, turn) in the plane.
    fn front_arc(&self, a1: usize, a2: usize) -> Option<([f64; 2], [f64; 2], i32)> {
        match self.items.first() {
            Some(Queued::Arc {
                end, centre, turn, ..
            }) => Some(([end[a1], end[a2]], *centre, *turn)),
            _ => None,
        }
    }
}

/// Tool on the inside of an arc turning `turn` (LinuxCNC `TOOL_INSIDE_ARC`).
fn inside(side: Side, turn: i32) -> bool {
    (side == Side::Left && turn > 0) || (side == Side::Right && turn < 0)
}

/// Signed sweep of an arc from (x1, y1) to (x2, y2) about a centre, turning
/// `turn` times (LinuxCNC `find_turn`).
fn find_turn(x1: f64, y1: f64, cx: f64, cy: f64, turn: i32, x2: f64, y2: f64) -> f64 {
    if turn == 0 {
        return 0.0;
    }
    let mut alpha = (y1 - cy).atan2(x1 - cx);
    let mut beta = (y2 - cy).atan2(x2 - cx);
    if turn > 0 {
        if beta <= alpha {
            beta += TAU;
        }
        beta - alpha + f64::from(turn - 1) * TAU
    } else {
        if alpha <= beta {
            alpha += TAU;
        }
        beta - alpha + f64::from(turn + 1) * TAU
    }
}

fn semantic(core: &Core, msg: &'static str) -> crate::error::GcodeError {
    core.err(ErrorKind::Semantic(msg))
}

impl Core {
    fn stamp(&self) -> Stamp {
        Stamp {
            span: self.span,
            n: self.n,
            n_digits: self.n_digits,
        }
    }

    /// A tool-table length in program units the way LinuxCNC converts it
    /// (`USER_TO_PROGRAM_LEN`): through millimetres with the stand-alone
    /// canon's `GET_EXTERNAL_LENGTH_UNITS` of 0.03937007874016 in/mm, which
    /// is not exactly 1/25.4 — it decides entry moves exactly one radius long.
    fn table_length(&self, v: f64) -> f64 {
        match self.setup.machine_units {
            crate::canon::Units::Inch => v / 0.039_370_078_740_16 / self.st.units.mm(),
            crate::canon::Units::Mm => v / self.st.units.mm(),
        }
    }

    /// The compensation in effect when it moves the tool (radius > 0).
    #[inline]
    pub(crate) fn comp_active(&self) -> Option<CompMode> {
        if self.st.comp_moves_tool {
            self.st.comp
        } else {
            None
        }
    }

    /// G40/G41/G42/G41.1/G42.1 (LinuxCNC `convert_cutter_compensation`).
    pub(crate) fn cutter_comp(&mut self, g: u16, block: &Block) -> Result<()> {
        if g == 400 {
            return self.comp_off();
        }
        if self.st.plane == Plane::YZ {
            return Err(semantic(
                self,
                "Cutter radius compensation allowed only in XY, XZ planes",
            ));
        }
        if self.st.comp.is_some() {
            return Err(semantic(self, "Cannot turn cutter radius comp on when on"));
        }
        let mut side = if g == 410 || g == 411 {
            Side::Left
        } else {
            Side::Right
        };
        let name = if side == Side::Left { "G41" } else { "G42" };
        let (radius, orientation) = if g == 411 || g == 421 {
            let Some(d) = block.word(b'd') else {
                return Err(semantic(
                    self,
                    if side == Side::Left {
                        "G41.1 with no D word"
                    } else {
                        "G42.1 with no D word"
                    },
                ));
            };
            let orientation = match block.word(b'l') {
                Some(l) => {
                    if self.st.plane != Plane::XZ {
                        return Err(semantic(
                            self,
                            if side == Side::Left {
                                "G41.1 with L word, but plane is not G18"
                            } else {
                                "G42.1 with L word, but plane is not G18"
                            },
                        ));
                    }
                    l.round() as i32
                }
                None => 0,
            };
            (d / 2.0, orientation)
        } else {
            let tool = match block.word(b'd') {
                // LinuxCNC `is_near_int`: within 1e-4 of a whole number, not negative.
                Some(d) => {
                    let t = (d + 0.5) as i32;
                    if (f64::from(t) - d).abs() >= 0.0001 || t < 0 {
                        return Err(self.err(ErrorKind::DNotInteger(name)));
                    }
                    Some(t)
                }
                None => None,
            };
            // No D: the tool in the spindle (rs274's pocket 0).
            let entry = match tool {
                None => self.spindle,
                Some(0) => crate::setup::Tool::default(),
                Some(t) => *self
                    .setup
                    .tool(t)
                    .ok_or_else(|| self.err(ErrorKind::ToolNotFound(t)))?,
            };
            let o = entry.orientation;
            if self.st.plane != Plane::XZ && o != 0 && o != 9 {
                return Err(semantic(
                    self,
                    if side == Side::Left {
                        "G41 with lathe tool, but plane is not G18"
                    } else {
                        "G42 with lathe tool, but plane is not G18"
                    },
                ));
            }
            (self.table_length(entry.diameter) / 2.0, o)
        };
        let radius = if radius < 0.0 {
            // A negative diameter (a worn tool against a nominal path): the other side.
            side = if side == Side::Left {
                Side::Right
            } else {
                Side::Left
            };
            -radius
        } else {
            radius
        };
        let text = if side == Side::Left { "left" } else { "right" };
        self.emit(Op::Comment(format!(
            "interpreter: cutter radius compensation on {text}"
        )));
        self.st.comp = Some(CompMode {
            side,
            radius,
            orientation,
        });
        self.st.comp_moves_tool = radius > 0.0;
        self.st.comp_first = true;
        Ok(())
    }

    /// G40 (LinuxCNC `convert_cutter_compensation_off`): the held move is
    /// issued as it is, and the next move starts from the programmed point,
    /// so it is the exit move; it must be straight.
    fn comp_off(&mut self) -> Result<()> {
        self.emit(Op::Comment(
            "interpreter: cutter radius compensation off".into(),
        ));
        if self.comp_active().is_some() && !self.st.comp_first {
            let (a1, a2, _) = super::plane_axes(self.st.plane);
            let (cx, cy) = (self.st.pos[a1], self.st.pos[a2]);
            self.move_endpoint_and_flush(cx, cy)?;
            self.dequeue();
            self.st.pos[..3].copy_from_slice(&self.st.programmed);
            self.st.arc_not_allowed = true;
        }
        self.st.comp = None;
        self.st.comp_moves_tool = false;
        self.st.comp_first = true;
        Ok(())
    }

    /// Issues everything queued (LinuxCNC `dequeue_canons`).
    pub(crate) fn dequeue(&mut self) {
        self.pending.endpoint = None;
        if self.pending.items.is_empty() {
            return;
        }
        let plane = self.st.plane;
        let items = std::mem::take(&mut self.pending.items);
        for q in &items {
            match q {
                Queued::Line {
                    traverse,
                    end,
                    stamp,
                    ..
                } => {
                    let mut e = *end;
                    if plane == Plane::XZ {
                        e[0] = self.lathe_origin_x(e[0]);
                        e[2] = self.lathe_origin_z(e[2]);
                    }
                    let pose = self.machine(&e);
                    let op = if *traverse {
                        Op::StraightTraverse(pose)
                    } else {
                        Op::StraightFeed(pose)
                    };
                    self.emit_move_at(op, &e, [0.0; 2], self.issued(stamp));
                }
                Queued::Arc {
                    end,
                    centre,
                    turn,
                    stamp,
                    ..
                } => {
                    let (mut e, mut c) = (*end, *centre);
                    if plane == Plane::XZ {
                        // In G18 the first coordinate is Z, the second X.
                        e[2] = self.lathe_origin_z(e[2]);
                        e[0] = self.lathe_origin_x(e[0]);
                        c = [self.lathe_origin_z(c[0]), self.lathe_origin_x(c[1])];
                    }
                    self.emit_arc_at(plane, &e, c[0], c[1], *turn, self.issued(stamp));
                }
                Queued::Other(c) => {
                    let mut c = c.clone();
                    (c.n, c.n_digits) = (self.n, self.n_digits);
                    self.out.push_back(c);
                }
            }
        }
        // Keep the allocation: the queue refills at every move.
        let mut items = items;
        items.clear();
        self.pending.items = items;
    }

    /// A held move keeps the span of the block that programmed it, but
    /// carries the N number of the block that issues it: rs274's transcript
    /// prints the N of the block being executed when a call is made.
    fn issued(&self, stamp: &Stamp) -> Stamp {
        Stamp {
            span: stamp.span,
            n: self.n,
            n_digits: self.n_digits,
        }
    }

    /// LinuxCNC `latheorigin_x`: from the radius centre to a lathe tool's origin.
    fn lathe_origin_x(&self, x: f64) -> f64 {
        let Some(c) = self.st.comp else { return x };
        match c.orientation {
            1 | 2 | 6 => x - c.radius,
            3 | 4 | 8 => x + c.radius,
            _ => x,
        }
    }

    /// LinuxCNC `latheorigin_z`.
    fn lathe_origin_z(&self, z: f64) -> f64 {
        let Some(c) = self.st.comp else { return z };
        match c.orientation {
            2 | 3 | 7 => z - c.radius,
            1 | 4 | 5 => z + c.radius,
            _ => z,
        }
    }

    fn set_endpoint(&mut self, x: f64, y: f64) {
        self.pending.endpoint = Some([x, y]);
    }

    /// Moves the end of every queued move to (x, y) in the plane, then issues
    /// them (LinuxCNC `move_endpoint_and_flush`). A move that would now run
    /// backwards, or an arc that would now sweep further, gouges: an error.
    fn move_endpoint_and_flush(&mut self, x: f64, y: f64) -> Result<()> {
        if self.pending.items.is_empty() {
            return Ok(());
        }
        let (a1, a2, _) = super::plane_axes(self.st.plane);
        let endpoint = self.pending.endpoint;
        let ep = endpoint.unwrap_or([0.0; 2]);
        let mut fail = None;
        let units = self.st.units;
        for q in &mut self.pending.items {
            match q {
                Queued::Arc {
                    original_turns,
                    end,
                    centre,
                    turn,
                    ..
                } => {
                    let r1 = (end[a1] - centre[0]).hypot(end[a2] - centre[1]);
                    let r2 = (x - centre[0]).hypot(y - centre[1]);
                    let l1 = *original_turns;
                    let l2 = find_turn(ep[0], ep[1], centre[0], centre[1], *turn, x, y);
                    end[a1] = x;
                    end[a2] = y;
                    if (r1 - r2).abs() > 0.01 {
                        fail = Some(ErrorKind::CompArcMismatch { r1, r2 });
                        break;
                    }
                    // The slack is 0.001 (radians) in inch programs, 0.0254 in mm ones.
                    let slack = match units {
                        crate::canon::Units::Mm => 0.0254,
                        crate::canon::Units::Inch => 0.001,
                    };
                    if l1 != 0.0 && endpoint.is_some() && l2.abs() > l1.abs() + slack {
                        fail = Some(ErrorKind::Semantic(ARC_CONCAVE_GOUGE));
                        break;
                    }
                }
                Queued::Line {
                    traverse, dir, end, ..
                } => {
                    let dot = dir[0] * (x - ep[0]) + dir[1] * (y - ep[1]);
                    if endpoint.is_some() && dot < 0.0 {
                        // The path crossed itself: we backed up further than the line is long.
                        fail = Some(ErrorKind::Semantic(if *traverse {
                            "Straight traverse in concave corner cannot be reached by the tool without gouging"
                        } else {
                            "Straight feed in concave corner cannot be reached by the tool without gouging"
                        }));
                        break;
                    }
                    end[a1] = x;
                    end[a2] = y;
                }
                Queued::Other(_) => {}
            }
        }
        if let Some(kind) = fail {
            return Err(self.err(kind));
        }
        self.dequeue();
        self.set_endpoint(x, y);
        Ok(())
    }

    fn enqueue_line(&mut self, traverse: bool, dir: [f64; 2], end: [f64; 6]) {
        let stamp = self.stamp();
        self.pending.items.push(Queued::Line {
            traverse,
            dir,
            end,
            stamp,
        });
    }

    fn enqueue_arc(&mut self, original_turns: f64, end: [f64; 6], centre: [f64; 2], turn: i32) {
        let stamp = self.stamp();
        self.pending.items.push(Queued::Arc {
            original_turns,
            end,
            centre,
            turn,
            stamp,
        });
    }

    /// A point with in-plane coordinates (x, y) and third coordinate z,
    /// rotaries from `rest`.
    fn point(&self, rest: &[f64; 6], x: f64, y: f64, z: f64) -> [f64; 6] {
        let (a1, a2, a3) = super::plane_axes(self.st.plane);
        let mut p = *rest;
        p[a1] = x;
        p[a2] = y;
        p[a3] = z;
        p
    }

    fn set_programmed(&mut self, end: &[f64; 6]) {
        self.st.programmed.copy_from_slice(&end[..3]);
    }

    /// G0/G1 with compensation on (LinuxCNC `convert_straight`'s comp branch).
    pub(crate) fn straight_comp(&mut self, m: u16, block: &Block, end: [f64; 6]) -> Result<()> {
        if block.g(0) == Some(530) {
            return Err(semantic(self, "Cannot use g53 with cutter radius comp"));
        }
        if self.st.comp_first {
            self.straight_comp1(m == 0, end)
        } else {
            self.straight_comp2(m == 0, end)
        }
    }

    /// The entry move (LinuxCNC `convert_straight_comp1`): a line from the
    /// current point tangent to the tool circle at the programmed end.
    fn straight_comp1(&mut self, traverse: bool, end: [f64; 6]) -> Result<()> {
        let Some(c) = self.comp_active() else {
            return Ok(());
        };
        let (a1, a2, a3) = super::plane_axes(self.st.plane);
        let (cx, cy) = (self.st.pos[a1], self.st.pos[a2]);
        let (px, py, pz) = (end[a1], end[a2], end[a3]);
        if (px - cx).hypot(py - cy) <= c.radius {
            return Err(semantic(
                self,
                "Length of cutter compensation entry move is not greater than the tool radius",
            ));
        }
        let h = if c.side == Side::Left { 1.0 } else { -1.0 };
        let alpha = add_half_pis((py - cy).atan2(px - cx), h, 0.0);
        let ex = px + c.radius * alpha.cos();
        let ey = py + c.radius * alpha.sin();
        self.set_endpoint(cx, cy);
        let tool = self.point(&end, ex, ey, pz);
        self.enqueue_line(traverse, [alpha.cos(), alpha.sin()], tool);
        self.st.comp_first = false;
        self.st.pos = tool;
        self.set_programmed(&end);
        Ok(())
    }

    /// Every later straight move (LinuxCNC `convert_straight_comp2`): offset
    /// the line; at a convex corner go round it on an arc about the
    /// programmed corner; at a concave one pull the held move's end back to
    /// the intersection.
    fn straight_comp2(&mut self, traverse: bool, end: [f64; 6]) -> Result<()> {
        let Some(c) = self.comp_active() else {
            return Ok(());
        };
        let (a1, a2, a3) = super::plane_axes(self.st.plane);
        let (cx, cy, cz) = (self.st.pos[a1], self.st.pos[a2], self.st.pos[a3]);
        let p = self.st.programmed;
        let (opx, opy) = (p[a1], p[a2]);
        let (px, py, pz) = (end[a1], end[a2], end[a3]);
        let (mut ex, mut ey) = (cx, cy);
        if py == opy && px == opx {
            // No motion in the plane (a Z move): passes through at the tool's place.
            let tool = self.point(&end, cx, cy, pz);
            self.enqueue_line(traverse, [0.0, 0.0], tool);
        } else {
            let r = c.radius;
            let mut theta = (cy - opy).atan2(cx - opx);
            let mut alpha = (py - opy).atan2(px - opx);
            let (beta, gamma) = if c.side == Side::Left {
                if theta < alpha {
                    theta = add_half_pis(theta, 4.0, 0.0);
                }
                (add_half_pis(theta - alpha, -1.0, 0.0), FRAC_PI_2)
            } else {
                if alpha < theta {
                    alpha = add_half_pis(alpha, 4.0, 0.0);
                }
                (add_half_pis(alpha - theta, -1.0, 0.0), -FRAC_PI_2)
            };
            ex = px + r * (alpha + gamma).cos();
            ey = py + r * (alpha + gamma).sin();
            let mid_x = opx + r * (alpha + gamma).cos();
            let mid_y = opy + r * (alpha + gamma).sin();
            let front = self.pending.front_arc(a1, a2);
            let concave = !(-SMALL..=PI + SMALL).contains(&beta)
                // An "h" shape: over the round top, then down beside the
                // stem; LinuxCNC keeps the tool above and beside it.
                || (beta > PI - SMALL
                    && front.is_some_and(|(_, _, turn)| {
                        (c.side == Side::Right && turn > 0) || (c.side == Side::Left && turn < 0)
                    }));
            if !concave && beta > SMALL {
                // Convex corner: an arc about the programmed corner (a rapid
                // cannot arc: a straight traverse instead).
                self.move_endpoint_and_flush(cx, cy)?;
                if traverse {
                    let tool = self.point(&end, mid_x, mid_y, cz);
                    self.enqueue_line(true, [0.0, 0.0], tool);
                } else {
                    let tool = self.point(&end, mid_x, mid_y, cz);
                    let turn = if c.side == Side::Left { -1 } else { 1 };
                    self.enqueue_arc(0.0, tool, [opx, opy], turn);
                }
                self.dequeue();
                self.set_endpoint(mid_x, mid_y);
            } else if concave {
                let (mx, my) = match front {
                    None => {
                        // line → line: back along the held move to the intersection.
                        let halfcorner = add_half_pis(beta, 2.0, 0.0) / 2.0;
                        if halfcorner == 0.0 {
                            return Err(semantic(
                                self,
                                "Zero degree inside corner is invalid for cutter compensation",
                            ));
                        }
                        let retreat = r / halfcorner.tan();
                        (
                            cx + retreat * (theta + gamma).cos(),
                            cy + retreat * (theta + gamma).sin(),
                        )
                    }
                    Some((pend, pcentre, pturn)) => {
                        // arc → line: where the held (compensated) arc meets the offset line.
                        let oldrad = (pcentre[1] - pend[1]).hypot(pcentre[0] - pend[0]);
                        let base_dir = (py - opy).atan2(px - opx);
                        let theta = add_half_pis(base_dir, if pturn > 0 { 1.0 } else { -1.0 }, 0.0);
                        let phi = (pcentre[1] - opy).atan2(pcentre[0] - opx);
                        let tool_inside = inside(c.side, pturn);
                        let oldrad_uncomp = if tool_inside { oldrad + r } else { oldrad - r };
                        let d = oldrad_uncomp * (theta - phi).cos();
                        let d2 = if tool_inside { d - r } else { d + r };
                        let l = d2 / oldrad;
                        if !(-1.0..=1.0).contains(&l) {
                            return Err(semantic(
                                self,
                                "Arc to straight motion makes a corner the compensated tool can't fit in without gouging",
                            ));
                        }
                        let angle = if tool_inside == (pturn > 0) {
                            add_half_pis(-l.acos() + theta, 2.0, 0.0)
                        } else {
                            add_half_pis(l.acos() + theta, 2.0, 0.0)
                        };
                        (
                            pcentre[0] + oldrad * angle.cos(),
                            pcentre[1] + oldrad * angle.sin(),
                        )
                    }
                };
                self.move_endpoint_and_flush(mx, my)?;
            } else {
                // Collinear, or tangent arc → line: nothing to join.
                self.dequeue();
                self.set_endpoint(cx, cy);
            }
            let tool = self.point(&end, ex, ey, pz);
            self.enqueue_line(traverse, [px - opx, py - opy], tool);
        }
        self.st.pos = self.point(&end, ex, ey, pz);
        self.set_programmed(&end);
        Ok(())
    }

    /// G2/G3 with compensation on. `end` is the programmed end; the centre
    /// comes from `centre_of(start)` (the arc's own rules, from the given
    /// start point), `turns` its P count.
    pub(crate) fn arc_comp(
        &mut self,
        cw: bool,
        block: &Block,
        end: [f64; 6],
        turns: i32,
    ) -> Result<()> {
        if self.st.comp_first {
            self.arc_comp1(cw, block, end, turns)
        } else {
            self.arc_comp2(cw, block, end, turns)
        }
    }

    /// Tool radius check of `arc_data_comp_r`/`_ijk`: the tool must fit inside.
    fn check_fits(&self, side: Side, cw: bool, arc_radius: f64, r: f64) -> Result<()> {
        let turn = if cw { -1 } else { 1 };
        if arc_radius <= r && inside(side, turn) {
            return Err(semantic(
                self,
                "Tool radius not less than arc radius with comp",
            ));
        }
        Ok(())
    }

    /// The entry arc (LinuxCNC `convert_arc_comp1`): an arc through the
    /// programmed end, tangent to the tool at its current place.
    fn arc_comp1(&mut self, cw: bool, block: &Block, end: [f64; 6], turns: i32) -> Result<()> {
        let Some(c) = self.comp_active() else {
            return Ok(());
        };
        let (a1, a2, a3) = super::plane_axes(self.st.plane);
        let cur = self.st.pos;
        let (cx, cy, cz) = (cur[a1], cur[a2], cur[a3]);
        let (mut ex, mut ey, ez) = (end[a1], end[a2], end[a3]);
        if (ex - cx).hypot(ey - cy) <= c.radius {
            return Err(semantic(
                self,
                "Radius of cutter compensation entry arc is not greater than the tool radius",
            ));
        }
        if let Some(rw) = block.word(b'r') {
            self.check_fits(c.side, cw, rw.abs(), c.radius)?;
        }
        let (c1, c2) = self.arc_centre(block, cw, &cur, &end)?;
        if block.word(b'r').is_none() {
            self.check_fits(c.side, cw, (c1 - cx).hypot(c2 - cy), c.radius)?;
        }
        let turn = if cw { -turns } else { turns };
        self.inverse_time_arc(block, &cur, (c1, c2), &end, turns, cw);
        let gamma = if inside(c.side, turn) {
            (c2 - ey).atan2(c1 - ex)
        } else {
            (ey - c2).atan2(ex - c1)
        };
        self.st.comp_first = false;
        self.set_programmed(&end);
        ex += c.radius * gamma.cos();
        ey += c.radius * gamma.sin();
        // The compensated arc's centre: on the line from its end through the
        // programmed centre, equidistant from its start and end.
        let b_len = (cy - ey).hypot(cx - ex) / 2.0;
        let ab_ang = (c2 - ey).atan2(c1 - ex);
        let a_ang = (cy - ey).atan2(cx - ex) - ab_ang;
        if a_ang.cos().abs() < TOLERANCE_EQUAL {
            return Err(semantic(
                self,
                "Tool radius not less than arc radius with comp",
            ));
        }
        let c_len = b_len / a_ang.cos();
        let (nc1, nc2) = (ex + c_len * ab_ang.cos(), ey + c_len * ab_ang.sin());
        if ((nc1 - ex).hypot(nc2 - ey) - (nc1 - cx).hypot(nc2 - cy)).abs()
            > super::motion::spiral_abs_tolerance(self.st.units)
        {
            return Err(semantic(self, "Bug in tool radius comp"));
        }
        if c.orientation != 0 && c.orientation != 9 {
            // A lathe tool's origin moves first, or the arc would not be one.
            let here = self.point(&end, cx, cy, cz);
            self.enqueue_line(false, [0.0, 0.0], here);
            self.set_endpoint(cx, cy);
        }
        let tool = self.point(&end, ex, ey, ez);
        let sweep = find_turn(cx, cy, nc1, nc2, turn, ex, ey);
        self.enqueue_arc(sweep, tool, [nc1, nc2], turn);
        self.st.pos = tool;
        Ok(())
    }

    /// Every later arc (LinuxCNC `convert_arc_comp2`): the arc offset by the
    /// radius, with a corner arc before it at a convex corner, or the held
    /// move's end pulled back at a concave one.
    fn arc_comp2(&mut self, cw: bool, block: &Block, end: [f64; 6], turns: i32) -> Result<()> {
        let Some(c) = self.comp_active() else {
            return Ok(());
        };
        let (a1, a2, a3) = super::plane_axes(self.st.plane);
        let (cx, cy, cz) = (self.st.pos[a1], self.st.pos[a2], self.st.pos[a3]);
        let mut start = self.st.pos;
        start[..3].copy_from_slice(&self.st.programmed);
        let (opx, opy) = (start[a1], start[a2]);
        let (ex, ey, ez) = (end[a1], end[a2], end[a3]);
        let (c1, c2) = self.arc_centre(block, cw, &start, &end)?;
        let turn = if cw { -turns } else { turns };
        self.inverse_time_arc(block, &start, (c1, c2), &end, turns, cw);
        let r = c.radius;
        let side = c.side;
        let arc_radius = (c1 - ex).hypot(c2 - ey);
        let mut theta = (cy - opy).atan2(cx - opx);
        theta = add_half_pis(theta, if side == Side::Left { -1.0 } else { 1.0 }, 0.0);
        let mut delta = (c2 - opy).atan2(c1 - opx);
        let alpha = add_half_pis(delta, if cw { 1.0 } else { -1.0 }, 0.0);
        let mut beta = if side == Side::Left {
            theta - alpha
        } else {
            alpha - theta
        };
        // Normalised to (−90°, 270°].
        if beta > 1.5 * PI {
            beta = add_half_pis(beta, -4.0, 0.0);
        } else if beta < -FRAC_PI_2 {
            beta = add_half_pis(beta, 4.0, 0.0);
        }
        let gamma = if (side == Side::Left && !cw) || (side == Side::Right && cw) {
            // Cutting inside the arc.
            if arc_radius <= r {
                return Err(semantic(
                    self,
                    "Tool radius not less than arc radius with comp",
                ));
            }
            (c2 - ey).atan2(c1 - ex)
        } else {
            delta = add_half_pis(delta, 2.0, 0.0);
            (ey - c2).atan2(ex - c1)
        };
        let nex = ex + r * gamma.cos();
        let ney = ey + r * gamma.sin();
        let tool = self.point(&end, nex, ney, ez);
        let main_sweep = find_turn(opx, opy, c1, c2, turn, ex, ey);
        if !(-SMALL..=PI + SMALL).contains(&beta)
            // Convex corner on a tangent arc→arc (atop an "m") or line→arc (atop an "h").
            || ((beta - PI).abs() < SMALL && !inside(side, turn))
        {
            // Concave.
            let (mx, my) = match self.pending.front_arc(a1, a2) {
                None => {
                    // line → arc
                    let cyy = arc_radius * add_half_pis(beta, -1.0, 0.0).sin();
                    let (dist, angle) = if inside(side, turn) {
                        let dist = arc_radius - r;
                        let l = (cyy + r) / dist;
                        if !(-1.0..=1.0).contains(&l) {
                            return Err(semantic(self, ARC_CONCAVE_GOUGE));
                        }
                        (
                            dist,
                            if turn > 0 {
                                theta + l.asin()
                            } else {
                                theta - l.asin()
                            },
                        )
                    } else {
                        let dist = arc_radius + r;
                        let l = (cyy - r) / dist;
                        if !(-1.0..=1.0).contains(&l) {
                            return Err(semantic(self, ARC_CONCAVE_GOUGE));
                        }
                        (
                            dist,
                            if turn > 0 {
                                add_half_pis(theta, 2.0, -l.asin())
                            } else {
                                add_half_pis(theta, 2.0, l.asin())
                            },
                        )
                    };
                    (c1 + dist * angle.cos(), c2 + dist * angle.sin())
                }
                Some((pend, pc, pturn)) => {
                    // arc → arc: where the two compensated circles meet.
                    let oldrad = (pc[1] - pend[1]).hypot(pc[0] - pend[0]);
                    let newrad = if inside(side, turn) {
                        arc_radius - r
                    } else {
                        arc_radius + r
                    };
                    let arc_cc = (pc[1] - c2).hypot(pc[0] - c1);
                    if oldrad == 0.0 || arc_cc == 0.0 {
                        return Err(semantic(
                            self,
                            "Arc to arc motion is invalid because the arcs have the same center",
                        ));
                    }
                    let a = (oldrad * oldrad + arc_cc * arc_cc - newrad * newrad)
                        / (2.0 * oldrad * arc_cc);
                    if !(-1.0..=1.0).contains(&a) {
                        return Err(semantic(
                            self,
                            "Arc to arc motion makes a corner the compensated tool can't fit in without gouging",
                        ));
                    }
                    let pullback = a.acos();
                    let cc_dir = (c2 - pc[1]).atan2(c1 - pc[0]);
                    let dir = if inside(side, pturn) == (turn > 0) {
                        cc_dir + pullback
                    } else {
                        cc_dir - pullback
                    };
                    (pc[0] + oldrad * dir.cos(), pc[1] + oldrad * dir.sin())
                }
            };
            self.move_endpoint_and_flush(mx, my)?;
            self.enqueue_arc(main_sweep, tool, [c1, c2], turn);
        } else if beta > SMALL {
            // Convex: a corner arc about the programmed point, then the arc.
            let mx = opx + r * delta.cos();
            let my = opy + r * delta.sin();
            self.dequeue();
            let corner = self.point(&end, mx, my, cz);
            let corner_turn = if side == Side::Left { -1 } else { 1 };
            self.enqueue_arc(0.0, corner, [opx, opy], corner_turn);
            self.dequeue();
            self.set_endpoint(mx, my);
            self.enqueue_arc(main_sweep, tool, [c1, c2], turn);
        } else {
            // Tangent: the arc alone.
            self.dequeue();
            self.set_endpoint(cx, cy);
            self.enqueue_arc(main_sweep, tool, [c1, c2], turn);
        }
        self.set_programmed(&end);
        self.st.pos = tool;
        Ok(())
    }
}

const ARC_CONCAVE_GOUGE: &str =
    "Arc move in concave corner cannot be reached by the tool without gouging";

/// Which canonical calls LinuxCNC queues behind a held move (`enqueue_*`
/// in `interp_queue.cc`); all others are issued at once.
#[inline]
pub(crate) fn queued_kind(op: &Op) -> bool {
    matches!(
        op,
        Op::SetFeedRate(_)
            | Op::Dwell(_)
            | Op::SetFeedMode(_)
            | Op::MistOn
            | Op::MistOff
            | Op::FloodOn
            | Op::FloodOff
            | Op::StartSpindle { .. }
            | Op::StopSpindle { .. }
            | Op::SetSpindleMode { .. }
            | Op::SetSpindleSpeed { .. }
            | Op::Comment(_)
    )
}

#[cfg(test)]
mod tests {
    //! Expected calls are `rs274` 2.9's own output for the same programs.
    use crate::{Compat, Setup};

    /// The calls after the preamble and before the program end, without
    /// counter and N field; or the error and the line it names.
    fn run(src: &str) -> String {
        let mut setup = Setup {
            compat: Compat::V2_9,
            ..Setup::default()
        };
        setup
            .load_tool_table("T1 P1 Z0.1 D0.2\nT2 P2 Z0.2 D0.5\nT4 P4 Z0 D-0.2\n")
            .unwrap();
        let t = crate::transcript("t.ngc", src, &setup);
        let mut out: Vec<String> = t
            .text
            .lines()
            .skip(8)
            .map(|l| l[13..].to_owned())
            .take_while(|l| !l.starts_with("SET_G5X_OFFSET") && !l.starts_with("ON_RESET"))
            .collect();
        if let Some(e) = &t.error {
            out.push(format!("error line {}: {e}", e.span.line));
        }
        out.join("\n")
    }

    #[test]
    fn entry_line_then_convex_corner_arc() {
        // mill-zchanges' line entry: tangent entry, then an arc round the corner.
        let src = "g20 f60\ng0 x.25 y-.5\ng41 g1 d2 x.5 y-.25\ng1 x.75\ng40 x1\nm2\n";
        let mut setup = Setup {
            compat: Compat::V2_9,
            ..Setup::default()
        };
        setup.load_tool_table("T2 P2 Z0.7 D0.125\n").unwrap();
        let t = crate::transcript("t.ngc", src, &setup);
        let calls: Vec<&str> = t.text.lines().map(|l| &l[13..]).collect();
        assert_eq!(
            &calls[9..15],
            [
                "COMMENT(\"interpreter: cutter radius compensation on left\")",
                "STRAIGHT_FEED(0.4558, -0.2058, 0.0000, 0.0000, 0.0000, 0.0000)",
                "ARC_FEED(0.5000, -0.1875, 0.5000, -0.2500, -1, 0.0000, 0.0000, 0.0000, 0.0000)",
                "STRAIGHT_FEED(0.7500, -0.1875, 0.0000, 0.0000, 0.0000, 0.0000)",
                "COMMENT(\"interpreter: cutter radius compensation off\")",
                "STRAIGHT_FEED(1.0000, -0.2500, 0.0000, 0.0000, 0.0000, 0.0000)",
            ]
        );
    }

    #[test]
    fn concave_corner_is_trimmed_and_calls_wait_behind_the_held_move() {
        let src = "g20 f10\ng0 x0 y0\ng41 d1 g1 x1 y0\n(msg,hello)\nm3 s100\ng4 p1\ng1 x1 y1\nm8\nt2\ng1 x0 y1\nm2\n";
        assert_eq!(
            run(src),
            "STRAIGHT_TRAVERSE(0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000)
COMMENT(\"interpreter: cutter radius compensation on left\")
MESSAGE(\"hello\")
STRAIGHT_FEED(0.9000, 0.1000, 0.0000, 0.0000, 0.0000, 0.0000)
SET_SPINDLE_SPEED(0, 100.0000)
START_SPINDLE_CLOCKWISE(0)
DWELL(1.0000)
SELECT_TOOL(2)
STRAIGHT_FEED(0.9000, 0.9000, 0.0000, 0.0000, 0.0000, 0.0000)
FLOOD_ON()
STRAIGHT_FEED(-0.0000, 0.9000, 0.0000, 0.0000, 0.0000, 0.0000)"
        );
    }

    #[test]
    fn program_stop_issues_the_held_move() {
        let src = "g20 f10\ng0 x0 y0\ng41 d1 g1 x1 y0\ng1 x1 y1\nm0\ng1 x0 y1\nm2\n";
        let out = run(src);
        assert!(
            out.contains(
                "STRAIGHT_FEED(0.9000, 1.0000, 0.0000, 0.0000, 0.0000, 0.0000)\nPROGRAM_STOP()"
            ),
            "{out}"
        );
    }

    #[test]
    fn z_only_move_passes_through_at_the_tool_position() {
        let src = "g20 f10\ng0 x0 y0\ng41 d1 g1 x1 y0\ng1 z-1\ng1 x2\ng40 x3\nm2\n";
        let out = run(src);
        assert!(
            out.contains("STRAIGHT_FEED(1.0000, 0.1000, -1.0000, 0.0000, 0.0000, 0.0000)"),
            "{out}"
        );
    }

    #[test]
    fn negative_diameter_switches_side() {
        let src = "g20 f10\ng0 x0 y0\ng41 d4 g1 x1 y0\ng40 x2\nm2\n";
        let out = run(src);
        assert!(out.contains("compensation on right"), "{out}");
        assert!(
            out.contains("STRAIGHT_FEED(1.0000, -0.1000, 0.0000"),
            "{out}"
        );
    }

    #[test]
    fn errors_name_the_line_and_lose_the_held_move() {
        let cases = [
            (
                "g20 f10\ng41 d1 g1 x0.05\nm2\n",
                "error line 2: Length of cutter compensation entry move is not greater than the tool radius",
            ),
            (
                "g20 f10\ng41 d1 g3 x0.05 i0.1\nm2\n",
                "error line 2: Radius of cutter compensation entry arc is not greater than the tool radius",
            ),
            (
                "g20 f10\ng41 d2 g1 x2\ng3 x2 y0.4 j0.2\nm2\n",
                "error line 3: Tool radius not less than arc radius with comp",
            ),
            (
                "g20 f10\ng41 d1 g1 x1\ng1 x2\ng40\ng2 i1\nm2\n",
                "error line 5: The move just after exiting cutter compensation mode must be straight, not an arc",
            ),
            (
                "g20 f10\ng41 d1\ng64 p0.01\nm2\n",
                "error line 3: Cannot change control mode with cutter radius compensation on",
            ),
            (
                "g20 f10\ng19\ng41 d1\nm2\n",
                "error line 3: Cutter radius compensation allowed only in XY, XZ planes",
            ),
            (
                "g20 f10\ng41 d1\ng41 d1\nm2\n",
                "error line 3: Cannot turn cutter radius comp on when on",
            ),
            ("g20 f10\ng41.1\nm2\n", "error line 2: G41.1 with no D word"),
        ];
        for (src, want) in cases {
            let out = run(src);
            assert_eq!(out.lines().last().unwrap_or(""), want, "{src}");
        }
        // A gouge: the held move is never issued.
        let out = run("g20 f10\ng0 x0 y0\ng41 d2 g1 x1 y0\ng1 x1 y0.1\ng1 x0\nm2\n");
        assert!(out.ends_with("without gouging"), "{out}");
        assert!(!out.contains("STRAIGHT_FEED(1.0000"), "{out}");
    }

    #[test]
    fn find_turn_sweeps() {
        use std::f64::consts::{FRAC_PI_2, PI};
        assert!((super::find_turn(1.0, 0.0, 0.0, 0.0, 1, 0.0, 1.0) - FRAC_PI_2).abs() < 1e-12);
        assert!((super::find_turn(1.0, 0.0, 0.0, 0.0, -1, 0.0, 1.0) + 1.5 * PI).abs() < 1e-12);
        assert!((super::add_half_pis(0.0, 2.0, 0.0) - PI).abs() < 1e-15);
    }
}
