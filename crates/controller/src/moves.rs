//! From canonical operations to the planner's moves: the controller's reading of a program.
//!
//! Owns the modal state the planner needs beside the geometry — feed mode and rate (G93 /
//! G94 / G95 with the spindle speed), the corner mode (G61, G61.1 → exact stop; G64 P Q →
//! blend tolerance and collinear merging), the tool length offset (a change is a [`Step::Tool`]
//! at rest: the planner plans one tool at a time) — and the events that are not motion
//! (spindle, coolant, tool change, messages, program stops), which are reported with their
//! line. Degrees become radians here, through `kinematics::Pose::from_mm_deg`.

use gcode::canon::{Direction, FeedMode, MotionMode};
use gcode::{Canon, GcodeError, Interpreter, Op};
use kinematics::{Pose, Tool, Vec3};
use machine::Machine;
use planner::{Config, Corner, Feed, Limits, Move, MoveKind};

/// Something the program does that is not a move.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// Spindle on (rpm, clockwise?).
    Spindle {
        /// Speed (rpm).
        rpm: f64,
        /// M3 (true) or M4.
        clockwise: bool,
    },
    /// Spindle off (M5).
    SpindleOff,
    /// Coolant on/off (M7, M8 / M9).
    Coolant(bool),
    /// Tool change (M6) to this tool.
    ToolChange(i32),
    /// `(MSG,…)` text.
    Message(String),
    /// M0 / M60: a program stop — the machine stops there and waits for `Resume`.
    ProgramStop,
    /// M1: an optional stop — a program stop if the operator's optional-stop switch is on.
    OptionalStop,
    /// M2 / M30 or the closing `%`.
    ProgramEnd,
}

/// One step of a program.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// A move for the planner.
    Move(Move),
    /// The tool length offset changed (at rest): plan on with this tool.
    Tool(Tool),
    /// A non-motion event at `line`.
    Event {
        /// Source line.
        line: u32,
        /// What happens.
        event: Event,
    },
}

/// The planner limits for `machine` (mm, radians, seconds, as the machine crate hands out).
pub fn planner_limits(machine: &Machine) -> Limits {
    let j = machine.joint_limits;
    let c = machine.cartesian_limits;
    Limits {
        joint_velocity: [j.velocity; 6],
        joint_accel: [j.acceleration; 6],
        joint_jerk: [j.jerk; 6],
        max_feed: c.feed,
        cart_accel: c.acceleration,
        cart_jerk: c.jerk,
        angular_velocity: c.angular_velocity,
        angular_accel: c.angular_acceleration,
        default_tolerance: machine.planner.blend_tolerance,
    }
}

/// The planner configuration for `machine`: its servo period and, where the machine file sets
/// it, the envelope's share of the acceleration limits; the rest the planner's defaults.
pub fn planner_config(machine: &Machine) -> Config {
    let d = Config::default();
    Config {
        servo_period: machine.planner.servo_period,
        accel_share: machine.planner.accel_share.unwrap_or(d.accel_share),
        ..d
    }
}

/// Reads a program's canonical operations as [`Step`]s.
pub struct Steps<'a> {
    it: Interpreter<'a>,
    feed_mode: FeedMode,
    feed: f64,
    rpm: f64,
    corner: Corner,
    done: bool,
}

impl<'a> Steps<'a> {
    /// Steps of an interpreter.
    pub fn new(it: Interpreter<'a>) -> Steps<'a> {
        Steps {
            it,
            feed_mode: FeedMode::UnitsPerMinute,
            feed: 0.0,
            rpm: 0.0,
            corner: Corner::Blend {
                tolerance: None,
                merge: 0.0,
            },
            done: false,
        }
    }

    fn feed(&self) -> Feed {
        match self.feed_mode {
            // In G93 the interpreter has already turned F into length·F per minute for each
            // move (as LinuxCNC's canon does), so the move takes 1/F minutes at that rate.
            FeedMode::InverseTime | FeedMode::UnitsPerMinute => Feed::PerMinute(self.feed),
            // G95: mm per revolution at the programmed spindle speed.
            FeedMode::UnitsPerRev => Feed::PerMinute(self.feed * self.rpm),
        }
    }

    fn step(&mut self, c: Canon) -> Option<Step> {
        let line = c.span.line;
        let ev = |event| Some(Step::Event { line, event });
        match c.op {
            Op::SetFeedRate(f) => self.feed = f,
            Op::SetFeedMode(m) => self.feed_mode = m,
            Op::SetSpindleSpeed { rpm, .. } => self.rpm = rpm,
            Op::SetMotionControlMode { mode, tolerance } => {
                self.corner = match mode {
                    MotionMode::ExactStop | MotionMode::ExactPath => Corner::ExactStop,
                    MotionMode::Continuous => Corner::Blend {
                        tolerance: (tolerance > 0.0).then_some(tolerance),
                        merge: match self.corner {
                            Corner::Blend { merge, .. } => merge,
                            Corner::ExactStop => 0.0,
                        },
                    },
                };
            }
            Op::SetNaivecamTolerance(q) => {
                if let Corner::Blend { tolerance, .. } = self.corner {
                    self.corner = Corner::Blend {
                        tolerance,
                        merge: q.max(0.0),
                    };
                }
            }
            Op::StraightTraverse(p) => {
                return Some(Step::Move(Move::rapid(Pose::from_mm_deg(p.0), line)));
            }
            Op::StraightFeed(p) => {
                let kind = MoveKind::Line {
                    end: Pose::from_mm_deg(p.0),
                };
                return Some(Step::Move(Move {
                    kind,
                    feed: self.feed(),
                    corner: self.corner,
                    line,
                }));
            }
            Op::ArcFeed {
                end,
                centre,
                normal,
                rotation,
                ..
            } => {
                // The planner's arcs turn counter-clockwise about their normal.
                let sign = if rotation < 0 { -1.0 } else { 1.0 };
                let kind = MoveKind::Arc {
                    end: Pose::from_mm_deg(end.0),
                    centre: Vec3::from(centre),
                    normal: Vec3::from(normal) * sign,
                    turns: rotation.unsigned_abs().max(1),
                };
                return Some(Step::Move(Move {
                    kind,
                    feed: self.feed(),
                    corner: self.corner,
                    line,
                }));
            }
            Op::Dwell(seconds) => {
                let kind = MoveKind::Dwell {
                    seconds: seconds.max(0.0),
                };
                return Some(Step::Move(Move {
                    kind,
                    feed: Feed::Rapid,
                    corner: Corner::ExactStop,
                    line,
                }));
            }
            Op::UseToolLengthOffset(off) => return Some(Step::Tool(Tool::new(off.0[2]))),
            Op::StartSpindle { direction, .. } => {
                return ev(Event::Spindle {
                    rpm: self.rpm,
                    clockwise: direction == Direction::Clockwise,
                });
            }
            Op::StopSpindle { .. } => return ev(Event::SpindleOff),
            Op::FloodOn | Op::MistOn => return ev(Event::Coolant(true)),
            Op::FloodOff | Op::MistOff => return ev(Event::Coolant(false)),
            Op::ChangeTool(t) => return ev(Event::ToolChange(t)),
            Op::Message(m) => return ev(Event::Message(m)),
            Op::ProgramStop | Op::PalletShuttle => return ev(Event::ProgramStop),
            Op::OptionalProgramStop => return ev(Event::OptionalStop),
            Op::ProgramEnd | Op::Finish => {
                self.done = true;
                return ev(Event::ProgramEnd);
            }
            _ => {}
        }
        None
    }
}

impl Iterator for Steps<'_> {
    type Item = Result<Step, GcodeError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            match self.it.next()? {
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
                Ok(c) => {
                    if let Some(s) = self.step(c) {
                        return Some(Ok(s));
                    }
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steps(src: &str) -> Vec<Step> {
        let m = machine::default_machine();
        let setup = crate::program::setup(&m, crate::program::DEFAULT_TOOL_TABLE).unwrap();
        Steps::new(Interpreter::new("t.ngc", src, setup))
            .map(|s| s.unwrap())
            .collect()
    }

    #[test]
    fn feeds_corners_and_events() {
        let s = steps(
            "G21 G90 G54\nG61\nG1 X10 Y0 F600\nG64 P0.05\nG2 X20 Y0 I5 J0\nS1000 M3\nG93 G1 X0 F2\nM5\nM2\n",
        );
        let moves: Vec<&Move> = s
            .iter()
            .filter_map(|s| if let Step::Move(m) = s { Some(m) } else { None })
            .collect();
        assert_eq!(moves.len(), 3);
        assert_eq!(moves[0].corner, Corner::ExactStop);
        assert_eq!(moves[0].feed, Feed::PerMinute(600.0));
        // G54 = (0, 30, −530) from the machine file.
        let MoveKind::Line { end } = moves[0].kind else {
            panic!()
        };
        // Z is not programmed, so it stays at home's −560.
        assert!((end.pos - Vec3::new(10.0, 30.0, -560.0)).amax() < 1e-12);
        // G64 P without Q merges within P too, as LinuxCNC (SET_NAIVECAM_TOLERANCE).
        assert_eq!(
            moves[1].corner,
            Corner::Blend {
                tolerance: Some(0.05),
                merge: 0.05
            }
        );
        let MoveKind::Arc { normal, turns, .. } = moves[1].kind else {
            panic!()
        };
        assert_eq!(
            (normal.z, turns),
            (-1.0, 1),
            "G2 turns clockwise: normal −Z"
        );
        // G93 F2 over 20 mm: the interpreter's canon rate is 40 mm/min, half a minute.
        assert_eq!(moves[2].feed, Feed::PerMinute(40.0));
        assert!(s.contains(&Step::Event {
            line: 6,
            event: Event::Spindle {
                rpm: 1000.0,
                clockwise: true
            }
        }));
        assert!(s.contains(&Step::Event {
            line: 8,
            event: Event::SpindleOff
        }));
        assert_eq!(
            s.last(),
            Some(&Step::Event {
                line: 9,
                event: Event::ProgramEnd
            })
        );
    }

    #[test]
    fn the_program_starts_where_the_machine_stands() {
        // Home is machine (0, 0, −560), program (0, −30, −30) in G54: a first incremental move
        // and a first arc start there.
        let s = steps("G21 G91\nG1 X10 F600\nG90 G3 X0 Y-20 I-10 J0\nM2\n");
        let moves: Vec<&Move> = s
            .iter()
            .filter_map(|s| if let Step::Move(m) = s { Some(m) } else { None })
            .collect();
        let MoveKind::Line { end } = moves[0].kind else {
            panic!()
        };
        assert!(
            (end.pos - Vec3::new(10.0, 0.0, -560.0)).amax() < 1e-12,
            "{end:?}"
        );
        let MoveKind::Arc { centre, .. } = moves[1].kind else {
            panic!()
        };
        assert!(
            (centre.x - 0.0).abs() < 1e-12 && (centre.y - 0.0).abs() < 1e-12,
            "{centre:?}"
        );
    }

    #[test]
    fn tool_length_offset_is_a_step() {
        let s = steps("G21 G90 G54\nT2 M6\nG43 H2\nG0 Z10\nM2\n");
        assert!(s.contains(&Step::Tool(Tool::new(50.0))), "{s:?}");
        assert!(s.contains(&Step::Event {
            line: 2,
            event: Event::ToolChange(2)
        }));
    }
}
