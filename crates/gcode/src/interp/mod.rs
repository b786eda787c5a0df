//! The modal interpreter: executes blocks in LinuxCNC's order and produces
//! canonical operations.
//!
//! Owns the machine state RS274 defines (modes, offsets, current point) and the
//! order of execution within a block (`execute_block` in LinuxCNC):
//! comment, feed mode, F, S, T, M codes, G codes (dwell, plane, units, cutter
//! compensation, tool length, coordinate system, control mode, distance
//! modes, retract mode, non-modal group 0, motion), then stops.
//! State is kept in *program units* and the current work coordinate system,
//! as LinuxCNC does, so its arithmetic (and rounding) is reproduced; positions
//! are converted to machine millimetres only when an operation is emitted.
//!
//! Submodules by word family: `modal` (F S T M, plane, units, modes),
//! `motion` (G0 G1 G2 G3 and arc geometry), `offsets` (G10 G28 G30 G52 G53
//! G5x G92), `cycles` (G73 G81–G89), `control` (O-words and program flow),
//! `comp` (cutter radius compensation and its pending-move queue).

mod comp;
mod control;
mod cycles;
mod modal;
pub(crate) mod motion;
mod offsets;

use std::borrow::Cow;
use std::collections::VecDeque;

use crate::block::Block;
use crate::canon::{Canon, FeedMode, MotionMode, Op, Plane, Pose, Units};
use crate::error::{ErrorKind, GcodeError, Result};
use crate::params::Params;
use crate::parse::Reader;
use crate::setup::{Compat, Setup};
use crate::source::Cursor;
use crate::span::Span;

pub use control::ControlState;
pub(crate) use motion::{fmt_g4, plane_axes};

/// Cutter compensation side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    Left,
    Right,
}

/// Interpreter state in program units and the current coordinate system.
#[derive(Debug, Clone)]
pub(crate) struct State {
    pub units: Units,
    /// Current point X Y Z A B C.
    pub pos: [f64; 6],
    /// Active coordinate system, 1 (G54) … 9 (G59.3).
    pub origin_index: u8,
    /// Its offset, program units.
    pub origin: [f64; 6],
    /// Its XY rotation, degrees.
    pub rotation: f64,
    /// G92/G52 offset, program units.
    pub axis_offset: [f64; 6],
    /// Tool length offset in effect, program units.
    pub tool_offset: [f64; 6],
    pub plane: Plane,
    pub absolute: bool,
    pub ijk_absolute: bool,
    pub feed_mode: FeedMode,
    pub feed_rate: f64,
    pub speed: f64,
    pub spindle_on: bool,
    /// Direction of the last M3/M4 (true = M3).
    pub spindle_cw: bool,
    /// Modal motion code ×10 (G0 = 0, G1 = 10, …, G80 = 800); `None` before any.
    pub motion: Option<u16>,
    /// G98 (true) or G99.
    pub retract_old_z: bool,
    pub cycle: cycles::CycleState,
    pub control: MotionMode,
    pub tolerance: f64,
    pub naivecam: f64,
    pub tool: i32,
    pub selected_tool: Option<i32>,
    pub mist: bool,
    pub flood: bool,
    /// Cutter radius compensation in effect (G41/G42), radius in program units.
    pub comp: Option<comp::CompMode>,
    /// `comp` is set with a radius > 0: moves go through `comp.rs`. Kept
    /// apart from `comp` so the plain path tests one flag.
    pub comp_moves_tool: bool,
    /// The next move is the first since G41/G42 (LinuxCNC `cutter_comp_firstmove`).
    pub comp_first: bool,
    /// The programmed (uncompensated) X Y Z; `pos` is the tool's, offset from it.
    pub programmed: [f64; 3],
    /// Just after G40 the next move must be straight (LinuxCNC `arc_not_allowed`).
    pub arc_not_allowed: bool,
    pub feed_override: bool,
    pub speed_override: bool,
}

impl State {
    fn new() -> Self {
        State {
            units: Units::Mm,
            pos: [0.0; 6],
            origin_index: 1,
            origin: [0.0; 6],
            rotation: 0.0,
            axis_offset: [0.0; 6],
            tool_offset: [0.0; 6],
            plane: Plane::XY,
            absolute: true,
            ijk_absolute: false,
            feed_mode: FeedMode::UnitsPerMinute,
            feed_rate: 0.0,
            speed: 0.0,
            spindle_on: false,
            spindle_cw: true,
            motion: Some(800),
            retract_old_z: false,
            cycle: cycles::CycleState::default(),
            control: MotionMode::Continuous,
            tolerance: 0.0,
            naivecam: 0.0,
            tool: 0,
            selected_tool: None,
            mist: false,
            flood: false,
            comp: None,
            comp_moves_tool: false,
            comp_first: true,
            programmed: [0.0; 3],
            arc_not_allowed: false,
            feed_override: true,
            speed_override: true,
        }
    }
}

/// Everything block execution touches, split from the source text so that a
/// block borrowed from the reader can be executed against it.
pub(crate) struct Core {
    pub st: State,
    pub params: Params,
    pub setup: Setup,
    pub out: VecDeque<Canon>,
    /// Span and N number of the block being executed, stamped on its output.
    pub span: Span,
    pub n: Option<i64>,
    pub n_digits: u8,
    /// What `rs274`'s canon layer believes the position is (see `Printer::observe`).
    pub canon_pos: [f64; 6],
    /// Follows the emitted stream for `canon_pos`.
    pub canon: crate::transcript::Printer,
    /// `rs274`'s pocket-0 copy of the loaded tool's entry: at start the
    /// table's first tool number with zero offsets, then whatever M6 loads;
    /// G43 without H and G10 L1 of that tool use it.
    pub spindle: crate::setup::Tool,
    /// Moves held back by cutter compensation, and the calls queued behind them.
    pub pending: comp::Pending,
}

impl Core {
    /// Queues an operation for the current block.
    #[inline]
    pub fn emit(&mut self, op: Op) {
        if !self.pending.is_empty() && comp::queued_kind(&op) {
            // Behind the move cutter compensation holds, as LinuxCNC's enqueue_*.
            let c = Canon {
                op,
                span: self.span,
                n: self.n,
                n_digits: self.n_digits,
                program: None,
            };
            self.pending.push_other(c);
            return;
        }
        if matches!(
            op,
            Op::UseLengthUnits(_)
                | Op::SetG5xOffset { .. }
                | Op::SetG92Offset(_)
                | Op::SetXyRotation(_)
        ) {
            self.canon.observe(&op, None, &mut self.canon_pos);
        }
        self.out.push_back(Canon {
            op,
            span: self.span,
            n: self.n,
            n_digits: self.n_digits,
            program: None,
        });
    }

    /// Queues a motion ending at `end` (program coordinates).
    #[inline]
    pub fn emit_move(&mut self, op: Op, end: &[f64; 6], centre: [f64; 2]) {
        let stamp = comp::Stamp::new(self.span, self.n, self.n_digits);
        self.emit_move_at(op, end, centre, stamp);
    }

    /// Queues a motion with the span and N number of the block that made it.
    #[inline]
    pub fn emit_move_at(&mut self, op: Op, end: &[f64; 6], centre: [f64; 2], at: comp::Stamp) {
        let program = Some(crate::canon::ProgramCoords { end: *end, centre });
        self.canon_pos = *end;
        self.out.push_back(Canon {
            op,
            span: at.span,
            n: at.n,
            n_digits: at.n_digits,
            program,
        });
    }

    pub fn err(&self, kind: ErrorKind) -> GcodeError {
        GcodeError::new(kind, self.span)
    }

    /// Millimetres per program unit.
    #[inline]
    pub fn mm(&self) -> f64 {
        self.st.units.mm()
    }

    /// Program units per machine (tool table / parameter) unit.
    pub fn user_to_program(&self) -> f64 {
        self.setup.machine_units.mm() / self.st.units.mm()
    }

    /// A program-coordinate point as a machine pose in mm: `R·(p + g92) + g5x`.
    #[inline]
    pub fn machine(&self, p: &[f64; 6]) -> Pose {
        let st = &self.st;
        let x = p[0] + st.axis_offset[0];
        let y = p[1] + st.axis_offset[1];
        let (x, y) = if st.rotation == 0.0 {
            (x, y)
        } else {
            let (s, c) = st.rotation.to_radians().sin_cos();
            (x * c - y * s, x * s + y * c)
        };
        let k = self.mm();
        Pose([
            (x + st.origin[0]) * k,
            (y + st.origin[1]) * k,
            (p[2] + st.axis_offset[2] + st.origin[2]) * k,
            p[3] + st.axis_offset[3] + st.origin[3],
            p[4] + st.axis_offset[4] + st.origin[4],
            p[5] + st.axis_offset[5] + st.origin[5],
        ])
    }

    /// A length pose (offsets) from program units to mm; angles unchanged.
    pub fn pose_mm(&self, v: &[f64; 6]) -> Pose {
        let k = self.mm();
        Pose([v[0] * k, v[1] * k, v[2] * k, v[3], v[4], v[5]])
    }

    /// Emits the three calls LinuxCNC makes when the active system changes.
    pub fn emit_offsets(&mut self) {
        let offset = self.pose_mm(&self.st.origin);
        self.emit(Op::SetG5xOffset {
            index: self.st.origin_index,
            offset,
        });
        let g92 = self.pose_mm(&self.st.axis_offset);
        self.emit(Op::SetG92Offset(g92));
        self.emit(Op::SetXyRotation(self.st.rotation));
    }

    /// Brings #5420–#5425 (current position) and the predefined named
    /// parameters up to date with the state, as LinuxCNC does after every block.
    fn update_position_params(&mut self) {
        for i in 0..6 {
            self.params.set(crate::params::POSITION + i, self.st.pos[i]);
        }
        let st = &self.st;
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        let p = &mut self.params.predefined;
        p[..6].copy_from_slice(&st.pos);
        p[6] = b(st.units == Units::Mm);
        p[7] = b(st.units == Units::Inch);
        p[8] = b(st.absolute);
        p[9] = b(!st.absolute);
        p[10] = f64::from(st.tool);
        p[11] = f64::from(st.selected_tool.unwrap_or(-1));
        p[12] = st.feed_rate;
        p[13] = st.speed;
        p[14] = match st.plane {
            Plane::XY => 170.0,
            Plane::XZ => 180.0,
            Plane::YZ => 190.0,
        };
        p[15] = 540.0
            + f64::from(st.origin_index.min(6) - 1) * 10.0
            + if st.origin_index > 6 {
                f64::from(st.origin_index - 6)
            } else {
                0.0
            };
        p[16] = st.motion.map_or(0.0, f64::from); // LinuxCNC reports G codes ×10
        p[22] = match st.comp {
            None => 400.0,
            Some(c) if c.side == Side::Left => 410.0,
            Some(_) => 420.0,
        };
        p[23] = b(st.feed_mode == FeedMode::InverseTime);
        p[24] = b(st.feed_mode == FeedMode::UnitsPerMinute);
        p[25] = b(st.feed_mode == FeedMode::UnitsPerRev);
        p[26] = b(st.tool_offset.iter().any(|v| *v != 0.0));
        p[27] = b(!st.retract_old_z);
        p[28] = b(st.retract_old_z);
        p[29] = 1.0; // constant RPM (G97): G96 is not offered
        p[30] = 0.0;
        p[31] = b(st.ijk_absolute);
        p[32] = 0.0; // lathe diameter mode (G7) is not offered
        p[33] = 1.0;
        p[34] = b(st.spindle_on);
        p[35] = b(st.spindle_on && st.spindle_cw);
        p[36] = b(st.mist);
        p[37] = b(st.flood);
        p[38] = b(st.speed_override);
        p[39] = b(st.feed_override);
        p[40] = 0.0;
        p[41] = 1.0;
        (p[18], p[19]) = match self.setup.compat {
            Compat::V2_9 => (2.9, 0.0),
            Compat::V2_10 => (2.10, 0.0),
        };
    }
}

/// A streaming interpreter: an iterator of canonical operations, each
/// `Ok(Canon)`, or one `Err` after which it ends.
///
/// Memory is bounded by the longest line and the subroutine/loop nesting, not by
/// program length: lines are read one at a time from the text and nothing
/// parsed is kept (loops and calls jump back by byte offset).
pub struct Interpreter<'a> {
    files: Vec<(String, Cow<'a, str>)>,
    file: usize,
    cursor: Cursor,
    reader: Reader,
    block: Block,
    core: Core,
    ctl: ControlState,
    started: bool,
    finished: bool,
    failed: Option<GcodeError>,
    lines_read: u64,
}

impl<'a> Interpreter<'a> {
    /// Interprets `text` (shown as `name` in diagnostics).
    pub fn new(name: &str, text: &'a str, setup: Setup) -> Self {
        let mut params = Params::default();
        let mut var_error = None;
        if let Some(var) = &setup.var_file
            && let Err(e) = params.load_var_file(var)
        {
            var_error = Some(e);
        }
        for (name, v) in &setup.ini_vars {
            params.define_readonly(name, *v);
        }
        let setup_first_tool = setup.tools.first().map(|t| t.number);
        let mut it = Interpreter {
            files: vec![(name.to_owned(), Cow::Borrowed(text))],
            file: 0,
            cursor: Cursor::START,
            reader: Reader::default(),
            block: Block::default(),
            core: Core {
                st: State::new(),
                params,
                setup,
                out: VecDeque::new(),
                span: Span::default(),
                n: None,
                n_digits: 0,
                canon_pos: [0.0; 6],
                canon: crate::transcript::Printer::new(Compat::V2_10),
                spindle: crate::setup::Tool {
                    number: setup_first_tool.unwrap_or(0),
                    ..Default::default()
                },
                pending: comp::Pending::default(),
            },
            ctl: ControlState::default(),
            started: false,
            finished: false,
            failed: None,
            lines_read: 0,
        };
        if let Some(e) = var_error {
            it.ctl.pending_error = Some(GcodeError::new(ErrorKind::Setup(e), Span::default()));
        }
        it
    }

    /// Name of source file `id` (0 is the main program).
    pub fn file_name(&self, id: usize) -> Option<&str> {
        self.files.get(id).map(|(n, _)| n.as_str())
    }

    /// Text of source file `id`.
    pub fn file_text(&self, id: usize) -> Option<&str> {
        self.files.get(id).map(|(_, t)| t.as_ref())
    }

    /// Current numbered parameter value (for tests and tools).
    pub fn param(&self, n: usize) -> Option<f64> {
        self.core.params.get(n)
    }

    /// The modal state now, as G-code that re-establishes it in a fresh interpreter: a line
    /// with the units, then one with the distance modes, plane, feed mode, feed rate (not in
    /// G93, where every block carries its own), spindle speed, coordinate system and path
    /// control. It is what an MDI session carries from one line to the next (LinuxCNC keeps one
    /// interpreter for all of MDI). Not in it: tool length offset, cutter compensation, and
    /// offsets stored by G92 or G10 (those live in parameters).
    pub fn modal_block(&self) -> String {
        // Rust prints f64 without an exponent and with the digits that read back exactly.
        fn num(x: f64) -> String {
            format!("{x}")
        }
        let st = &self.core.st;
        let mut b = String::from(match st.units {
            Units::Inch => "G20\n",
            Units::Mm => "G21\n",
        });
        b += if st.absolute { "G90" } else { "G91" };
        b += if st.ijk_absolute { " G90.1" } else { " G91.1" };
        b += match st.plane {
            Plane::XY => " G17",
            Plane::XZ => " G18",
            Plane::YZ => " G19",
        };
        b += match st.feed_mode {
            FeedMode::InverseTime => " G93",
            FeedMode::UnitsPerMinute => " G94",
            FeedMode::UnitsPerRev => " G95",
        };
        if st.feed_mode != FeedMode::InverseTime && st.feed_rate > 0.0 {
            b += &format!(" F{}", num(st.feed_rate));
        }
        if st.speed > 0.0 {
            b += &format!(" S{}", num(st.speed));
        }
        b += match st.origin_index {
            2 => " G55",
            3 => " G56",
            4 => " G57",
            5 => " G58",
            6 => " G59",
            7 => " G59.1",
            8 => " G59.2",
            9 => " G59.3",
            _ => " G54",
        };
        match st.control {
            MotionMode::ExactPath => b += " G61",
            MotionMode::ExactStop => b += " G61.1",
            MotionMode::Continuous if st.tolerance > 0.0 => {
                b += &format!(" G64 P{} Q{}", num(st.tolerance), num(st.naivecam));
            }
            MotionMode::Continuous => b += " G64",
        }
        b + "\n"
    }

    /// The preamble `rs274` emits before reading the program.
    fn start(&mut self) {
        let c = &mut self.core;
        c.emit(Op::UseLengthUnits(Units::Mm));
        c.emit_offsets_preamble();
        c.emit(Op::SetFeedReference);
        c.emit(Op::OnReset);
        // Load the G54 offsets stored in the parameters, as LinuxCNC's init does.
        let scale = c.user_to_program();
        let base = crate::params::G54_BASE;
        for i in 0..6 {
            c.st.origin[i] =
                c.params.get(base + i).unwrap_or(0.0) * if i < 3 { scale } else { 1.0 };
        }
        for i in 0..6 {
            c.st.axis_offset[i] = c.params.get(crate::params::G92_FLAG + 1 + i).unwrap_or(0.0)
                * if i < 3 { scale } else { 1.0 };
        }
        c.st.rotation = c.params.get(base + 9).unwrap_or(0.0);
        c.params.set(crate::params::COORD_SYSTEM, 1.0);
        if let Some(m) = c.setup.start_position {
            // Machine mm and degrees → machine coordinates in program units → program.
            let k = c.mm();
            let m = [m[0] / k, m[1] / k, m[2] / k, m[3], m[4], m[5]];
            let p = c.program_of_machine(&m);
            c.st.pos = p;
            c.canon_pos = p;
        }
        c.update_position_params();
    }

    /// Reads and executes lines until some output is queued or the program ends.
    fn step(&mut self) -> Result<()> {
        if let Some(e) = self.ctl.pending_error.take() {
            return Err(e);
        }
        if !self.started {
            self.started = true;
            self.start();
            return Ok(());
        }
        let file = self.file;
        let text: &str = &self.files[file].1;
        let Some(line) = crate::source::next_line(text, &mut self.cursor) else {
            return self.end_of_file();
        };
        self.lines_read += 1;
        let span = line.span(file);
        if let Some(limit) = self.core.setup.line_limit
            && self.lines_read > limit
        {
            return Err(GcodeError::new(ErrorKind::LineLimit(limit), span));
        }
        let skipping = self.ctl.skipping();
        if line.text.as_bytes().contains(&b'#') {
            // Parameters mirroring the state (#5420…, #<_x>…) are brought up
            // to date only for lines that can read them.
            self.core.span.line = line.number;
            self.core.update_position_params();
            self.core.params.predefined[crate::params::LINE_PREDEF] = f64::from(line.number);
        }
        let kind = self.reader.read(
            line.text,
            span,
            &self.core.params,
            &mut self.block,
            skipping,
        )?;
        match kind {
            crate::parse::LineKind::Percent => return self.percent(span),
            crate::parse::LineKind::Deleted => return Ok(()),
            crate::parse::LineKind::Block => {}
        }
        self.core.span = span;
        self.core.n = self.block.n;
        self.core.n_digits = self.block.n_digits;
        if self.block.o.is_some() || skipping {
            return self.control(line.start);
        }
        if self.block.empty {
            return Ok(());
        }
        self.ctl.program_started = true;
        let end = self.core.execute(&mut self.block)?;
        if end {
            self.finish_program();
        }
        Ok(())
    }

    fn finish_program(&mut self) {
        self.finished = true;
    }
}

impl Core {
    fn emit_offsets_preamble(&mut self) {
        self.emit(Op::SetG5xOffset {
            index: 1,
            offset: Pose::default(),
        });
        self.emit(Op::SetG92Offset(Pose::default()));
        self.emit(Op::SetXyRotation(0.0));
    }

    /// Executes one block; returns true when it ended the program (M2/M30).
    fn execute(&mut self, block: &mut Block) -> Result<bool> {
        for (target, v) in block.assigns.drain(..) {
            match target {
                crate::block::Target::Numbered(n) => {
                    self.params.set(n, v);
                }
                crate::block::Target::Named(name) => {
                    if name.starts_with('_') && self.params.is_readonly(&name) {
                        return Err(self.err(ErrorKind::ReadOnlyNamed(name)));
                    }
                    self.params.set_named(&name, v);
                }
            }
        }
        for text in std::mem::take(&mut block.prints) {
            let msg = modal::substitute(&text.trim_start()[6..], &self.params);
            self.emit(Op::Print(msg));
        }
        modal::check_block(self, block)?;
        if let Some(c) = block.comment.take() {
            self.comment(&c);
        }
        if let Some(g) = block.g(14) {
            self.spindle_mode(g)?;
        }
        if let Some(g) = block.g(5) {
            self.feed_mode(g);
        }
        if let Some(f) = block.word(b'f')
            && self.st.feed_mode != FeedMode::InverseTime
        {
            self.st.feed_rate = f;
            self.emit(Op::SetFeedRate(f * self.feed_scale()));
        }
        if let Some(s) = block.word(b's') {
            self.st.speed = s;
            self.emit(Op::SetSpindleSpeed { spindle: 0, rpm: s });
        }
        if block.has(b't') {
            self.tool_select(block)?;
        }
        self.convert_m(block)?;
        self.convert_g(block)?;
        if block.m(6) == Some(6) {
            // rs274 re-reads its position from the canon layer after a tool
            // change, which knows nothing of tool length offsets.
            self.st.pos = self.canon_pos;
        }
        if let Some(m) = block.m(4) {
            return self.convert_stop(m);
        }
        Ok(false)
    }

    /// Feed values are lengths per minute (or per revolution): mm per program unit.
    pub fn feed_scale(&self) -> f64 {
        self.mm()
    }

    fn convert_g(&mut self, block: &mut Block) -> Result<()> {
        if block.g(0) == Some(40) {
            let Some(p) = block.word(b'p') else {
                return Err(self.err(ErrorKind::Semantic("Dwell time P word missing with G4")));
            };
            if p < 0.0 {
                return Err(self.err(ErrorKind::NegativeWord('P')));
            }
            self.emit(Op::Dwell(p));
        }
        if let Some(g) = block.g(2) {
            self.set_plane(g)?;
        }
        if let Some(g) = block.g(6) {
            self.length_units(g)?;
        }
        if let Some(g) = block.g(7) {
            self.cutter_comp(g, block)?;
        }
        if let Some(g) = block.g(8) {
            self.tool_length_offset(g, block)?;
        }
        if let Some(g) = block.g(12) {
            self.coordinate_system(g)?;
        }
        if let Some(g) = block.g(13) {
            self.control_mode(g, block)?;
        }
        if let Some(g) = block.g(3) {
            self.distance_mode(g)?;
        }
        if let Some(g) = block.g(4) {
            self.ijk_distance_mode(g);
        }
        if let Some(g) = block.g(10) {
            self.st.retract_old_z = g == 980;
            let text = if g == 980 { "old_z" } else { "r_plane" };
            self.emit(Op::Comment(format!(
                "interpreter: retract mode set to {text}"
            )));
        }
        if let Some(g) = block.g(0) {
            self.modal_0(g, block)?;
        }
        if let Some(m) = modal::motion_to_be(self, block)? {
            self.convert_motion(m, block)?;
        }
        Ok(())
    }
}

impl Iterator for Interpreter<'_> {
    type Item = Result<Canon>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(c) = self.core.out.pop_front() {
                return Some(Ok(c));
            }
            if let Some(e) = self.failed.take() {
                return Some(Err(e));
            }
            if self.finished {
                return None;
            }
            if let Err(e) = self.step() {
                // Like LinuxCNC, what the failing block did before the error
                // stands (it is queued); the error follows it and ends the stream.
                self.finished = true;
                self.failed = Some(e);
            }
        }
    }
}

/// Which LinuxCNC dialect differences apply.
impl Core {
    pub fn compat(&self) -> Compat {
        self.setup.compat
    }
}
