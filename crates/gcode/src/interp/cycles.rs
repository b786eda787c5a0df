//! Canned cycles G73 and G81–G86, G89, expanded into straight moves, dwells
//! and spindle calls exactly as LinuxCNC's `convert_cycle` does, in any plane
//! (XY drills along Z, XZ along Y, YZ along X), with G98/G99 retract, L
//! repeats and G91 increments. G87 (back boring) and G88 (manual retract) are
//! rejected: their motion depends on an operator.

use super::Core;
use crate::block::Block;
use crate::canon::{Direction, MotionMode, Op, Units};
use crate::error::{ErrorKind, Result};
use crate::interp::motion::plane_axes;

/// Largest L (holes per block) accepted: a block's moves are queued before
/// the first is returned, so this bounds the queue.
const MAX_REPEATS: u32 = 10_000;

/// Sticky cycle words, in program units.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CycleState {
    /// Bottom of the hole (drill axis), from the last Z (X, Y) word.
    pub bottom: f64,
    /// Retract plane R.
    pub r: f64,
    pub p: f64,
    pub q: f64,
    /// Drill-axis height when the current run of cycles began (LinuxCNC
    /// `cycle_il`): G98 retracts there, and G91 R counts from it.
    pub initial: Option<f64>,
}

impl CycleState {
    pub fn scale(&mut self, k: f64) {
        self.bottom *= k;
        self.r *= k;
        self.q *= k;
        self.initial = self.initial.map(|v| v * k);
    }
}

impl Core {
    fn cycle_move(&mut self, feed: bool, ax: (usize, usize, usize), a: f64, b: f64, c: f64) {
        let mut p = self.st.pos;
        p[ax.0] = a;
        p[ax.1] = b;
        p[ax.2] = c;
        let pose = self.machine(&p);
        let op = if feed {
            Op::StraightFeed(pose)
        } else {
            Op::StraightTraverse(pose)
        };
        self.emit_move(op, &p, [0.0; 2]);
        self.st.pos = p;
    }

    pub(crate) fn cycle(&mut self, m: u16, block: &Block) -> Result<()> {
        if matches!(m, 870 | 880) {
            return Err(self.err(ErrorKind::Unsupported(format!(
                "G{} canned cycle (needs an operator or spindle orientation)",
                m / 10
            ))));
        }
        if self.st.comp.is_some() {
            return Err(self.err(ErrorKind::Semantic(
                "Cannot use canned cycles with cutter compensation on",
            )));
        }
        if self.st.feed_mode == crate::canon::FeedMode::InverseTime {
            return Err(self.err(ErrorKind::Semantic(
                "Cannot use inverse time feed with canned cycles",
            )));
        }
        let plane = self.st.plane;
        let ax = plane_axes(plane);
        let letters = [b'x', b'y', b'z'];
        let (la, lb, lc) = (letters[ax.0], letters[ax.1], letters[ax.2]);
        let continuing = self.st.motion == Some(m);
        let r_word = match block.word(b'r') {
            Some(r) => r,
            None if continuing => self.st.cycle.r,
            None => {
                return Err(self.err(ErrorKind::Semantic(
                    "R clearance plane unspecified in canned cycle",
                )));
            }
        };
        let c_word = match block.word(lc) {
            Some(z) => Some(z),
            None if continuing => None,
            None => {
                let name = (lc as char).to_ascii_uppercase();
                return Err(self.err(ErrorKind::CycleAxisMissing { axis: name }));
            }
        };
        let repeats = match block.word(b'l') {
            None => 1,
            Some(l) if l < 0.0 || l.fract() != 0.0 => {
                return Err(self.err(ErrorKind::NegativeWord('L')));
            }
            Some(l) if l > f64::from(MAX_REPEATS) => {
                // One block's output is queued whole; bound it.
                let msg = format!("canned cycle repeat count L above {MAX_REPEATS}");
                return Err(self.err(ErrorKind::Unsupported(msg)));
            }
            Some(l) => l as u32,
        };
        if let Some(p) = block.word(b'p') {
            if p < 0.0 {
                return Err(self.err(ErrorKind::NegativeWord('P')));
            }
            self.st.cycle.p = p;
        }
        if let Some(q) = block.word(b'q') {
            if q <= 0.0 {
                return Err(self.err(ErrorKind::Semantic(
                    "Q word missing with G83 or Q value not positive",
                )));
            }
            self.st.cycle.q = q;
        } else if matches!(m, 730 | 830) && !continuing {
            return Err(self.err(ErrorKind::Semantic("Q word missing with G73 or G83")));
        }
        let old_c = *self.st.cycle.initial.get_or_insert(self.st.pos[ax.2]);
        let (r, bottom, inc_a, inc_b);
        if self.st.absolute {
            r = r_word;
            bottom = c_word.unwrap_or(self.st.cycle.bottom);
            inc_a = None;
            inc_b = None;
        } else {
            r = r_word + old_c;
            bottom = match c_word {
                Some(z) => r + z,
                None => self.st.cycle.bottom,
            };
            inc_a = Some(block.word(la).unwrap_or(0.0));
            inc_b = Some(block.word(lb).unwrap_or(0.0));
        }
        if r < bottom {
            let (n1, n2) = match plane {
                crate::canon::Plane::XY => ('Z', "XY"),
                crate::canon::Plane::XZ => ('Y', "XZ"),
                crate::canon::Plane::YZ => ('X', "YZ"),
            };
            return Err(self.err(ErrorKind::CycleRBelowBottom {
                axis: n1,
                plane: n2,
            }));
        }
        self.st.cycle.r = r_word;
        self.st.cycle.bottom = bottom;
        if m == 840 && !self.st.spindle_on {
            return Err(self.err(ErrorKind::Semantic(
                "Spindle not turning in G84 canned cycle",
            )));
        }
        // Below the R plane: go up to it first, then G98 retracts there.
        let mut old_c = old_c;
        if old_c < r {
            let (a, b) = (self.st.pos[ax.0], self.st.pos[ax.1]);
            self.cycle_move(false, ax, a, b, r);
            old_c = r;
        }
        let clear = if self.st.retract_old_z { old_c } else { r };
        let saved = (self.st.control, self.st.tolerance, self.st.naivecam);
        let switch = saved.0 != MotionMode::ExactPath;
        if switch {
            self.emit(Op::SetMotionControlMode {
                mode: MotionMode::ExactPath,
                tolerance: 0.0,
            });
        }
        let mut a = self.st.pos[ax.0];
        let mut b = self.st.pos[ax.1];
        // First approach height: G98 the initial level, G99 where the tool is
        // (rs274 2.9 and the 2.10 suite agree on this).
        let mut travel = if self.st.retract_old_z {
            old_c
        } else {
            self.st.pos[ax.2]
        };
        for _ in 0..repeats {
            match (inc_a, inc_b) {
                (Some(da), Some(db)) => {
                    a += da;
                    b += db;
                }
                _ => {
                    a = block.word(la).unwrap_or(a);
                    b = block.word(lb).unwrap_or(b);
                }
            }
            self.cycle_move(false, ax, a, b, travel);
            if travel != r {
                self.cycle_move(false, ax, a, b, r);
            }
            self.cycle_body(m, ax, a, b, r, bottom, clear)?;
            travel = clear;
        }
        if switch {
            let k = self.mm();
            self.emit(Op::SetMotionControlMode {
                mode: saved.0,
                tolerance: saved.1 * k,
            });
            if saved.0 == MotionMode::Continuous {
                self.emit(Op::SetNaivecamTolerance(saved.2 * k));
            }
        }
        self.st.motion = Some(m);
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn cycle_body(
        &mut self,
        m: u16,
        ax: (usize, usize, usize),
        a: f64,
        b: f64,
        r: f64,
        bottom: f64,
        clear: f64,
    ) -> Result<()> {
        let dwell = self.st.cycle.p;
        match m {
            810 => {
                self.cycle_move(true, ax, a, b, bottom);
                self.cycle_move(false, ax, a, b, clear);
            }
            820 => {
                self.cycle_move(true, ax, a, b, bottom);
                self.emit(Op::Dwell(dwell));
                self.cycle_move(false, ax, a, b, clear);
            }
            730 | 830 => {
                let delta = self.st.cycle.q;
                let rapid = if self.st.units == Units::Inch {
                    0.010
                } else {
                    0.254
                };
                let mut depth = r - delta;
                while depth > bottom {
                    self.cycle_move(true, ax, a, b, depth);
                    if m == 830 {
                        self.cycle_move(false, ax, a, b, r);
                    }
                    self.cycle_move(false, ax, a, b, depth + rapid);
                    depth -= delta;
                }
                self.cycle_move(true, ax, a, b, bottom);
                self.cycle_move(false, ax, a, b, clear);
            }
            840 => {
                self.emit(Op::DisableFeedOverride);
                self.emit(Op::DisableSpeedOverride);
                self.cycle_move(true, ax, a, b, bottom);
                self.emit(Op::StopSpindle { spindle: 0 });
                self.emit(Op::StartSpindle {
                    spindle: 0,
                    direction: Direction::CounterClockwise,
                });
                self.emit(Op::Dwell(dwell));
                self.cycle_move(true, ax, a, b, r);
                self.emit(Op::StopSpindle { spindle: 0 });
                self.emit(Op::StartSpindle {
                    spindle: 0,
                    direction: Direction::Clockwise,
                });
                self.emit(Op::EnableFeedOverride);
                self.emit(Op::EnableSpeedOverride);
                if clear != r {
                    self.cycle_move(false, ax, a, b, clear);
                }
            }
            850 => {
                self.cycle_move(true, ax, a, b, bottom);
                self.cycle_move(true, ax, a, b, r);
                if clear != r {
                    self.cycle_move(false, ax, a, b, clear);
                }
            }
            860 => {
                self.cycle_move(true, ax, a, b, bottom);
                self.emit(Op::Dwell(dwell));
                self.emit(Op::StopSpindle { spindle: 0 });
                self.cycle_move(false, ax, a, b, clear);
                // Restart the spindle the way it was turning.
                let direction = if self.st.spindle_cw {
                    Direction::Clockwise
                } else {
                    Direction::CounterClockwise
                };
                self.emit(Op::StartSpindle {
                    spindle: 0,
                    direction,
                });
            }
            _ => {
                // G89: dwell at the bottom, then feed straight out to the clear height.
                self.cycle_move(true, ax, a, b, bottom);
                self.emit(Op::Dwell(dwell));
                self.cycle_move(true, ax, a, b, clear);
            }
        }
        Ok(())
    }
}
