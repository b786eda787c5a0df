//! The text LinuxCNC's stand-alone interpreter prints with `rs274 -g`: one
//! canonical call per line, `%5d` counter, N field, `%.4f` reals, positions in
//! program units and in the active work coordinate system.
//!
//! Our operations carry machine millimetres; this module tracks the offset,
//! rotation and unit calls in the stream and maps each position back, so the
//! printed numbers equal `rs274`'s to within rounding.

use std::fmt::Write;

use crate::canon::{Canon, Direction, FeedMode, MotionMode, Op, Plane, Pose, ProgramCoords, Units};
use crate::error::GcodeError;
use crate::setup::{Compat, Setup};

/// Formats a canonical stream as `rs274 -g` does.
#[derive(Debug, Clone)]
pub struct Printer {
    counter: u32,
    units: Units,
    origin: Pose,
    g92: Pose,
    rotation: f64,
    feed_mode: FeedMode,
    compat: Compat,
    /// Units tool-table entries are printed in (`Setup::machine_units`).
    pub machine_units: Units,
}

/// Result of [`transcript`]: the text and, if the program failed, the error.
#[derive(Debug, Clone)]
pub struct Transcript {
    pub text: String,
    pub error: Option<GcodeError>,
    /// Name and text of the line the error is on (it may be in a subroutine file).
    pub error_line: Option<(String, String)>,
}

impl Printer {
    pub fn new(compat: Compat) -> Self {
        Printer {
            counter: 0,
            units: Units::Mm,
            origin: Pose::default(),
            g92: Pose::default(),
            rotation: 0.0,
            feed_mode: FeedMode::UnitsPerMinute,
            compat,
            machine_units: Units::Inch,
        }
    }

    fn len(&self, v: f64) -> f64 {
        v / self.units.mm()
    }

    /// Follows an operation without printing it, keeping `rs274`'s canon
    /// position: the last motion end in program coordinates, shifted (not
    /// rotated) when offsets change and rescaled when units change — what
    /// LinuxCNC re-reads after a tool change.
    pub(crate) fn observe(&mut self, op: &Op, program: Option<&ProgramCoords>, pos: &mut [f64; 6]) {
        match op {
            Op::UseLengthUnits(u) => {
                let k = self.units.mm() / u.mm();
                for p in pos.iter_mut().take(3) {
                    *p *= k;
                }
                self.units = *u;
            }
            Op::SetG5xOffset { offset, .. } => {
                self.shift(pos, &self.origin.clone(), offset);
                self.origin = *offset;
            }
            Op::SetG92Offset(p) => {
                self.shift(pos, &self.g92.clone(), p);
                self.g92 = *p;
            }
            Op::SetXyRotation(r) => self.rotation = *r,
            Op::StraightTraverse(p) | Op::StraightFeed(p) | Op::ArcFeed { end: p, .. } => {
                *pos = program.map_or_else(|| self.program(p), |q| q.end)
            }
            _ => {}
        }
    }

    fn shift(&self, pos: &mut [f64; 6], old: &Pose, new: &Pose) {
        let k = self.units.mm();
        for i in 0..6 {
            let d = old.0[i] - new.0[i];
            pos[i] += if i < 3 { d / k } else { d };
        }
    }

    /// Machine mm → program coordinates, undoing `R·(p + g92) + g5x`.
    fn program(&self, m: &Pose) -> [f64; 6] {
        let k = self.units.mm();
        let (x, y) = (m.0[0] - self.origin.0[0], m.0[1] - self.origin.0[1]);
        let (x, y) = if self.rotation == 0.0 {
            (x, y)
        } else {
            let (s, c) = (-self.rotation).to_radians().sin_cos();
            (x * c - y * s, x * s + y * c)
        };
        [
            (x - self.g92.0[0]) / k,
            (y - self.g92.0[1]) / k,
            (m.0[2] - self.origin.0[2] - self.g92.0[2]) / k,
            m.0[3] - self.origin.0[3] - self.g92.0[3],
            m.0[4] - self.origin.0[4] - self.g92.0[4],
            m.0[5] - self.origin.0[5] - self.g92.0[5],
        ]
    }

    fn pose6(&self, p: &Pose) -> String {
        let q = self.program(p);
        format!(
            "{:.4}, {:.4}, {:.4}, {:.4}, {:.4}, {:.4}",
            q[0], q[1], q[2], q[3], q[4], q[5]
        )
    }

    fn lengths6(&self, p: &Pose) -> String {
        format!(
            "{:.4}, {:.4}, {:.4}, {:.4}, {:.4}, {:.4}",
            self.len(p.0[0]),
            self.len(p.0[1]),
            self.len(p.0[2]),
            p.0[3],
            p.0[4],
            p.0[5]
        )
    }

    /// A motion's call text from its exact program coordinates.
    fn motion_call(&mut self, op: &Op, p: &ProgramCoords) -> String {
        let e = &p.end;
        match op {
            Op::ArcFeed {
                plane, rotation, ..
            } => {
                let (a1, a2, a3) = crate::interp::plane_axes(*plane);
                format!(
                    "ARC_FEED({:.4}, {:.4}, {:.4}, {:.4}, {rotation}, {:.4}, {:.4}, {:.4}, {:.4})",
                    e[a1], e[a2], p.centre[0], p.centre[1], e[a3], e[3], e[4], e[5]
                )
            }
            _ => {
                let name = if matches!(op, Op::StraightTraverse(_)) {
                    "STRAIGHT_TRAVERSE"
                } else {
                    "STRAIGHT_FEED"
                };
                format!(
                    "{name}({:.4}, {:.4}, {:.4}, {:.4}, {:.4}, {:.4})",
                    e[0], e[1], e[2], e[3], e[4], e[5]
                )
            }
        }
    }

    /// The call text of one operation (without counter and N field).
    pub fn call(&mut self, op: &Op) -> String {
        match op {
            Op::UseLengthUnits(u) => {
                self.units = *u;
                let name = if *u == Units::Mm {
                    "CANON_UNITS_MM"
                } else {
                    "CANON_UNITS_INCHES"
                };
                format!("USE_LENGTH_UNITS({name})")
            }
            Op::SetG5xOffset { index, offset } => {
                self.origin = *offset;
                format!("SET_G5X_OFFSET({index}, {})", self.lengths6(offset))
            }
            Op::SetG92Offset(p) => {
                self.g92 = *p;
                format!("SET_G92_OFFSET({})", self.lengths6(p))
            }
            Op::SetXyRotation(r) => {
                self.rotation = *r;
                format!("SET_XY_ROTATION({r:.4})")
            }
            Op::SetFeedReference => "SET_FEED_REFERENCE(CANON_XYZ)".into(),
            Op::OnReset => "ON_RESET()".into(),
            Op::Comment(t) => format!("COMMENT(\"{t}\")"),
            Op::Message(t) => format!("MESSAGE(\"{t}\")"),
            Op::SetFeedRate(f) => {
                format!("SET_FEED_RATE({:.4})", self.len(*f))
            }
            Op::SetFeedMode(m) => {
                self.feed_mode = *m;
                format!(
                    "SET_FEED_MODE(0, {})",
                    i32::from(*m == FeedMode::UnitsPerRev)
                )
            }
            Op::SelectPlane(p) => {
                let name = match p {
                    Plane::XY => "CANON_PLANE_XY",
                    Plane::XZ => "CANON_PLANE_XZ",
                    Plane::YZ => "CANON_PLANE_YZ",
                };
                format!("SELECT_PLANE({name})")
            }
            Op::SetMotionControlMode { mode, tolerance } => match mode {
                MotionMode::ExactPath => "SET_MOTION_CONTROL_MODE(CANON_EXACT_PATH)".into(),
                MotionMode::ExactStop => "SET_MOTION_CONTROL_MODE(CANON_EXACT_STOP)".into(),
                MotionMode::Continuous => {
                    format!(
                        "SET_MOTION_CONTROL_MODE(CANON_CONTINUOUS, {:.6})",
                        self.len(*tolerance)
                    )
                }
            },
            Op::SetNaivecamTolerance(t) => format!("SET_NAIVECAM_TOLERANCE({:.4})", self.len(*t)),
            Op::StraightTraverse(p) => format!("STRAIGHT_TRAVERSE({})", self.pose6(p)),
            Op::StraightFeed(p) => format!("STRAIGHT_FEED({})", self.pose6(p)),
            Op::ArcFeed {
                end,
                centre,
                plane,
                rotation,
                ..
            } => {
                let e = self.program(end);
                let c = self.program(&Pose([centre[0], centre[1], centre[2], 0.0, 0.0, 0.0]));
                let (a1, a2, a3) = crate::interp::plane_axes(*plane);
                format!(
                    "ARC_FEED({:.4}, {:.4}, {:.4}, {:.4}, {rotation}, {:.4}, {:.4}, {:.4}, {:.4})",
                    e[a1], e[a2], c[a1], c[a2], e[a3], e[3], e[4], e[5]
                )
            }
            Op::Dwell(s) => format!("DWELL({s:.4})"),
            Op::StartSpindle { spindle, direction } => match direction {
                Direction::Clockwise => format!("START_SPINDLE_CLOCKWISE({spindle})"),
                Direction::CounterClockwise => format!("START_SPINDLE_COUNTERCLOCKWISE({spindle})"),
            },
            Op::StopSpindle { spindle } => format!("STOP_SPINDLE_TURNING({spindle})"),
            Op::SetSpindleSpeed { spindle, rpm } => {
                format!("SET_SPINDLE_SPEED({spindle}, {rpm:.4})")
            }
            Op::SetSpindleMode { spindle, css_max } => {
                format!("SET_SPINDLE_MODE({spindle} {css_max:.4})")
            }
            Op::SelectTool(t) => format!("SELECT_TOOL({t})"),
            Op::StartChange => "START_CHANGE()".into(),
            Op::ChangeTool(t) => match self.compat {
                Compat::V2_9 => format!("CHANGE_TOOL({t})"),
                Compat::V2_10 => "CHANGE_TOOL()".into(),
            },
            Op::UseToolLengthOffset(p) => format!(
                "USE_TOOL_LENGTH_OFFSET({:.4} {:.4} {:.4}, {:.4} {:.4} {:.4}, 0.0000 0.0000 0.0000)",
                self.len(p.0[0]),
                self.len(p.0[1]),
                self.len(p.0[2]),
                p.0[3],
                p.0[4],
                p.0[5]
            ),
            Op::FloodOn => "FLOOD_ON()".into(),
            Op::FloodOff => "FLOOD_OFF()".into(),
            Op::MistOn => "MIST_ON()".into(),
            Op::MistOff => "MIST_OFF()".into(),
            Op::EnableFeedOverride => "ENABLE_FEED_OVERRIDE()".into(),
            Op::DisableFeedOverride => "DISABLE_FEED_OVERRIDE()".into(),
            Op::EnableSpeedOverride => "ENABLE_SPEED_OVERRIDE(0)".into(),
            Op::DisableSpeedOverride => "DISABLE_SPEED_OVERRIDE(0)".into(),
            Op::PalletShuttle => "PALLET_SHUTTLE()".into(),
            Op::ProgramStop => "PROGRAM_STOP()".into(),
            Op::OptionalProgramStop => "OPTIONAL_PROGRAM_STOP()".into(),
            Op::ProgramEnd => "PROGRAM_END()".into(),
            Op::Finish => "FINISH()".into(),
            Op::Print(_) => String::new(),
            Op::SetToolTableEntry {
                pocket,
                tool,
                offset: o,
                front_angle,
                back_angle,
                orientation,
                ..
            } => {
                // rs274 prints tool-table values in machine units (its INI units).
                let k = self.machine_units.mm();
                format!(
                    "SET_TOOL_TABLE_ENTRY({pocket}, {tool}, {:.4} {:.4} {:.4} {:.4} {:.4} {:.4} 0.0000 0.0000 0.0000, \
                     {front_angle:.4}, {back_angle:.4}, {orientation})",
                    o.0[0] / k,
                    o.0[1] / k,
                    o.0[2] / k,
                    o.0[3],
                    o.0[4],
                    o.0[5]
                )
            }
        }
    }

    /// One full line: counter, N field and call.
    pub fn line(&mut self, out: &mut String, c: &Canon) {
        if let Some(p) = &c.program {
            let call = self.motion_call(&c.op, p);
            self.raw(out, c.n.map(|n| (n, c.n_digits)), &call);
            return;
        }
        if let Op::Print(text) = &c.op {
            // rs274 writes PRINT text straight to stdout, without counter.
            out.push_str(text);
            out.push('\n');
            return;
        }
        let call = self.call(&c.op);
        self.raw(out, c.n.map(|n| (n, c.n_digits)), &call);
    }

    fn raw(&mut self, out: &mut String, n: Option<(i64, u8)>, call: &str) {
        self.counter += 1;
        let _ = match n {
            None => writeln!(out, "{:5} N..... {call}", self.counter),
            Some((n, w)) => {
                // rs274 pads the digits to six columns, then the call.
                let digits = format!("{n:0w$}", w = usize::from(w));
                writeln!(out, "{:5} N{digits:<6}{call}", self.counter)
            }
        };
    }

    /// The `ON_RESET()` lines `rs274` prints when it exits: 2.9 prints two;
    /// 2.10 two after a clean run without INI file, else one (as its test
    /// suite's expected files show).
    pub fn exit(&mut self, out: &mut String, failed: bool, ini: bool) {
        self.raw(out, None, "ON_RESET()");
        if self.compat == Compat::V2_9 || !(failed || ini) {
            self.raw(out, None, "ON_RESET()");
        }
    }
}

/// Interprets `src` and returns what `rs274 -g` would print on stdout, plus
/// the error (which `rs274` prints on stderr) if the program failed.
pub fn transcript(name: &str, src: &str, setup: &Setup) -> Transcript {
    let mut printer = Printer::new(setup.compat);
    printer.machine_units = setup.machine_units;
    let mut text = String::new();
    let mut error = None;
    let mut it = crate::Interpreter::new(name, src, setup.clone());
    for item in it.by_ref() {
        match item {
            Ok(c) => printer.line(&mut text, &c),
            Err(e) => {
                error = Some(e);
                break;
            }
        }
    }
    printer.exit(&mut text, error.is_some(), setup.ini_loaded);
    let error_line = error.as_ref().map(|e| {
        let file = usize::from(e.span.file);
        let body = it.file_text(file).unwrap_or("");
        let line = body
            .get(e.span.start..)
            .unwrap_or("")
            .lines()
            .next()
            .unwrap_or("");
        let line = if e.span.col > 1 {
            // The span starts mid-line: take the whole line it is on.
            let start = body[..e.span.start.min(body.len())]
                .rfind(['\n', '\r'])
                .map_or(0, |i| i + 1);
            body[start..].lines().next().unwrap_or(line)
        } else {
            line
        };
        (
            it.file_name(file).unwrap_or(name).to_owned(),
            line.to_owned(),
        )
    });
    Transcript {
        text,
        error,
        error_line,
    }
}
