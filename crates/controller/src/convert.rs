//! Joint-space G-code export (`hexaglide convert`): the source paper's route to existing
//! controllers. Each slider position q1…q6 (mm) goes on one axis word of a 6-axis Cartesian
//! controller (Mach3, LinuxCNC with trivial kinematics, grblHAL), which then interpolates the
//! sliders linearly. Owns the segmentation that keeps that joint-linear interpolation within a
//! TCP tolerance of the programmed path, the inverse-time (`G93`) feeds that keep the programmed
//! TCP feed, the words carried over, and [`verify`], which reads such output back.
//!
//! Deviation of a segment from knot t₀ to t₁ of a move (t: fraction of the move): at interior
//! fractions s, FK(q₀ + s·(q₁ − q₀)) against the programmed pose at t₀ + s·(t₁ − t₀), i.e. the
//! point where the controller is *at the same time*, which bounds the distance to the path as a
//! set from above. Position error |ΔTCP| (mm) and orientation error θ·`angle_length` (θ the
//! rotation angle between the two orientations, rad; a point `angle_length` mm from the TCP
//! moves by about that much), the larger of the two. Joint values are rounded to the printed
//! precision before they are checked, so what is checked is what is written.
//!
//! Segment lengths: greedy, each segment as long as the tolerance allows. The chord error of
//! joint-linear interpolation grows with the square of the segment, so the search steps by
//! h·√(tol/dev) and stops once within 3 % of the tolerance (about 1.5 % of the longest
//! passing span) or a bracket of 3 %. Then equal parts: the fewest (n − 1, n − 2, …, from the
//! greedy count n) that pass are written; otherwise n equal parts, otherwise the greedy knots.
//!
//! Rapids are segmented with the same tolerance (a joint-space straight line can leave the
//! workspace of a parallel machine) and written as `G1` in `G93` at the machine's rapid rate,
//! not as `G0`: several controllers move `G0` axes independently (dog-leg rapids), which is
//! not joint-linear. Every motion line carries `G53`: slider positions are machine coordinates,
//! whatever work offsets the target holds. The output runs in `G61` (exact path), since
//! blending in joint space has no TCP bound. Tool length offsets are folded into the joints and
//! cancelled (`G49`) on the target. Does not know the planner, time-optimal feeds or the link.
//! Tests: the `tests` module below and `crates/cli/tests/convert.rs`.

use std::fmt::Write as _;

use gcode::canon::{Direction, FeedMode};
use gcode::geometry::Motion;
use gcode::{GcodeError, Interpreter, Op, Setup, Span};
use kinematics::{FkError, Hexaglide, IkError, Joints, Mat3, Pose, Tool, units};
use machine::Machine;

use crate::preflight::{self, Report};
use crate::program::start_pose;

/// Decimals of a written slider position: 1 nm, far below any tolerance asked for.
const JOINT_DECIMALS: i32 = 6;
/// Significant digits of a written inverse-time feed: timing drift stays negligible.
const FEED_DIGITS: i32 = 10;

/// Longest comment text written.
const COMMENT_CHARS: usize = 160;

/// Share of the tolerance a segment may use at its check points: the 1 % left covers the
/// points between them (the deviation is smooth in s; 16 parts miss < 0.5 % of its peak).
const ACCEPT: f64 = 0.99;

/// Which axis words carry q1…q6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Axes {
    /// q1…q6 on X Y Z A B C.
    #[default]
    Xyzabc,
    /// q1…q6 on X Y Z U V W (controllers whose A B C are rotary only).
    Xyzuvw,
}

impl Axes {
    /// The six axis letters in joint order.
    pub fn letters(self) -> [char; 6] {
        match self {
            Axes::Xyzabc => ['X', 'Y', 'Z', 'A', 'B', 'C'],
            Axes::Xyzuvw => ['X', 'Y', 'Z', 'U', 'V', 'W'],
        }
    }
}

/// Conversion settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Largest TCP deviation from the programmed path (mm).
    pub tolerance: f64,
    /// Axis words of the output.
    pub axes: Axes,
    /// Lever (mm) turning an orientation error θ (rad) into a length θ·lever, checked
    /// against `tolerance`: 100 mm, the reach of a long tool or a large cutter's rim.
    pub angle_length: f64,
    /// Equal parts each segment is checked at (interior points: `samples` − 1).
    pub samples: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            tolerance: 0.01,
            axes: Axes::Xyzabc,
            angle_length: 100.0,
            samples: 16,
        }
    }
}

/// Figures of one conversion.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    /// Motions converted (zero-length ones are dropped).
    pub moves: usize,
    /// Segments written, feeds and rapids.
    pub segments: usize,
    /// Of which rapids.
    pub rapid_segments: usize,
    /// Tool-tip path length of feeds (mm).
    pub feed_mm: f64,
    /// Tool-tip path length of rapids (mm).
    pub rapid_mm: f64,
    /// Largest deviation of a written segment at its check points (mm, angle as θ·lever).
    pub max_deviation: f64,
    /// Forward kinematics evaluated.
    pub fk_evaluations: usize,
    /// Fastest slider speed the output asks for (mm/s): above the machine's joint velocity
    /// limit, the target controller slows down and the programmed feed is not kept there.
    pub max_joint_speed: f64,
}

impl Stats {
    /// Segments per mm of tool-tip path (feeds and rapids); 0 for no path.
    pub fn segments_per_mm(&self) -> f64 {
        let mm = self.feed_mm + self.rapid_mm;
        if mm > 0.0 {
            self.segments as f64 / mm
        } else {
            0.0
        }
    }
}

/// A converted program.
#[derive(Debug, Clone, PartialEq)]
pub struct Conversion {
    /// The joint-space G-code.
    pub text: String,
    /// Its figures.
    pub stats: Stats,
}

/// Why a program was not converted. Every variant names the source line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConvertError {
    /// The tolerance or lever is not a positive finite number, or too few samples.
    #[error("bad option: {0}")]
    BadOption(&'static str),
    /// The preflight refused the program (its problems, each with its line).
    #[error("preflight refused the program: {}", first_problem(.0))]
    Refused(Box<Report>),
    /// The interpreter failed on a second pass (the preflight passed it once).
    #[error("line {}: {}", .0.span.line, .0.kind)]
    Interpreter(GcodeError),
    /// A feed move without a usable feed rate.
    #[error("line {line}: feed move with feed rate {feed} ({mode:?})")]
    NoFeed {
        /// Source line.
        line: u32,
        /// The block.
        span: Span,
        /// The feed word (mm/min, mm/rev or 1/min).
        feed: f64,
        /// The feed mode.
        mode: FeedMode,
    },
    /// A pose on the path has no inverse kinematics (between the preflight's samples).
    #[error("line {line}: unreachable at {fraction:.4} of the move: {error}")]
    Unreachable {
        /// Source line.
        line: u32,
        /// The block.
        span: Span,
        /// Where along the move.
        fraction: f64,
        /// The IK failure.
        error: IkError,
    },
    /// Even a tiny segment does not stay within the tolerance (singular neighbourhood).
    #[error(
        "line {line}: joint-linear segments cannot keep {tolerance} mm at {fraction:.6} of the move"
    )]
    CannotSegment {
        /// Source line.
        line: u32,
        /// The block.
        span: Span,
        /// Where along the move.
        fraction: f64,
        /// The tolerance asked for (mm).
        tolerance: f64,
    },
}

fn first_problem(r: &Report) -> String {
    match r.problems.first() {
        Some(p) => format!("{} (and {} more)", p, r.problems.len() + r.more - 1),
        None => "no details".to_string(),
    }
}

/// Converts `text` (named `name`) for `m`. Runs the whole-program preflight first and refuses
/// what it refuses. `setup` comes from [`crate::program::setup`].
pub fn convert(
    m: &Machine,
    name: &str,
    text: &str,
    setup: Setup,
    opt: &Options,
) -> Result<Conversion, ConvertError> {
    check_options(opt)?;
    let start = start_pose(m);
    let report = preflight::check_machine(m, name, text, setup.clone());
    if !report.ok() {
        return Err(ConvertError::Refused(Box::new(report)));
    }
    let mut w = Writer::new(m, name, opt);
    let mut st = State::new(m, start);
    w.header(&st);
    let mut it = Interpreter::new(name, text, setup);
    // The block the last op came from, and the source line last named in a comment.
    let mut last_block = None;
    let mut named = None;
    while let Some(item) = it.next() {
        let canon = item.map_err(ConvertError::Interpreter)?;
        let span = canon.span;
        let block = (span.file, span.line);
        let coolant = matches!(
            canon.op,
            Op::FloodOn | Op::FloodOff | Op::MistOn | Op::MistOff
        );
        if last_block != Some(block) || !coolant {
            st.flush_coolant(&mut w);
        }
        last_block = Some(block);
        // Each source line once, above what it produced (comments speak for themselves).
        let speaks = matches!(canon.op, Op::Comment(_) | Op::Message(_) | Op::Print(_));
        if named != Some(block) && span.line > 0 && !speaks {
            named = Some(block);
            if let Some(line) = block_text(&it, span) {
                w.block_comment(span.line, line);
            }
        }
        match &canon.op {
            Op::SetFeedRate(f) => st.feed = *f,
            Op::SetFeedMode(mode) => st.feed_mode = *mode,
            Op::SetSpindleSpeed { rpm, .. } => {
                st.rpm = *rpm;
                w.line(&format!("S{}", num(*rpm, 3)));
            }
            Op::StartSpindle { direction, .. } => w.line(match direction {
                Direction::Clockwise => "M3",
                Direction::CounterClockwise => "M4",
            }),
            Op::StopSpindle { .. } => w.line("M5"),
            Op::SelectTool(t) => w.line(&format!("T{t}")),
            Op::ChangeTool(_) => w.line("M6"),
            Op::UseToolLengthOffset(off) => {
                // As the preflight: the tool's length is the offset's Z.
                let tool = Tool::new(off.0[2]);
                st.at = retool(st.at, st.tool, tool);
                st.tool = tool;
                w.line(&format!(
                    "(tool length {} mm: folded into the joints, not applied here)",
                    num(off.0[2], 4)
                ));
            }
            Op::FloodOn => st.flood = true,
            Op::MistOn => st.mist = true,
            Op::FloodOff => st.flood = false,
            Op::MistOff => st.mist = false,
            Op::Dwell(s) => w.line(&format!("G4 P{}", num(*s, 4))),
            Op::ProgramStop => w.line("M0"),
            Op::OptionalProgramStop => w.line("M1"),
            Op::ProgramEnd => {
                let line = block_text(&it, span).unwrap_or("");
                w.line(if has_m30(line) { "M30" } else { "M2" });
                st.ended = true;
            }
            Op::Message(s) => w.line(&format!("(MSG, {})", sanitize(s.trim()))),
            // The interpreter's own notes on modal changes are not the program's.
            Op::Comment(s) if s.starts_with("interpreter:") => {}
            Op::Comment(s) | Op::Print(s) => w.line(&format!("({})", sanitize(s.trim()))),
            op => {
                if let Some(motion) = Motion::of(op, st.at) {
                    let rapid = matches!(op, Op::StraightTraverse(_));
                    let minutes = st.minutes(m, &motion, rapid, span)?;
                    st.at = motion.to();
                    if minutes > 0.0 {
                        st.convert_move(m, &motion, rapid, minutes, span, opt, &mut w)?;
                    }
                }
            }
        }
    }
    st.flush_coolant(&mut w);
    if !st.ended {
        w.line("M2");
    }
    Ok(Conversion {
        text: w.out,
        stats: st.stats,
    })
}

/// The source text of a block (its span covers the whole line): by offset, not by counting
/// lines, which would make long programs quadratic.
fn block_text<'t>(it: &'t Interpreter<'_>, span: Span) -> Option<&'t str> {
    it.file_text(span.file as usize)?
        .get(span.start..span.start + span.len)
}

fn check_options(opt: &Options) -> Result<(), ConvertError> {
    if !(opt.tolerance.is_finite() && opt.tolerance > 0.0) {
        return Err(ConvertError::BadOption(
            "tolerance must be positive and finite",
        ));
    }
    if !(opt.angle_length.is_finite() && opt.angle_length > 0.0) {
        return Err(ConvertError::BadOption(
            "angle length must be positive and finite",
        ));
    }
    if opt.samples < 2 {
        return Err(ConvertError::BadOption("at least 2 samples per segment"));
    }
    Ok(())
}

/// The interpreter's M2 and M30 are both `ProgramEnd`; the block tells them apart.
fn has_m30(line: &str) -> bool {
    let s: String = line
        .split('(')
        .next()
        .unwrap_or("")
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect::<String>()
        .to_ascii_uppercase();
    s.match_indices("M30")
        .any(|(i, _)| !s[i + 3..].starts_with(|c: char| c.is_ascii_digit() || c == '.'))
        || s.match_indices("M030").next().is_some()
}

/// Text safe inside a G-code comment on any controller: no parentheses, one line, ASCII
/// (Mach3 reads ANSI), at most `COMMENT_CHARS` characters (grblHAL's line buffer is small).
fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '(' => '[',
            ')' => ']',
            '\n' | '\r' | '\t' => ' ',
            c if c.is_ascii() && !c.is_ascii_control() => c,
            _ => '?',
        })
        .take(COMMENT_CHARS)
        .collect()
}

/// `v` with `decimals` decimals, trailing zeros dropped, never `-0`.
fn num(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".to_string() } else { s }
}

/// `v` rounded to `decimals` decimals, as `num` writes it.
fn round_to(v: f64, decimals: i32) -> f64 {
    let k = 10f64.powi(decimals);
    (v * k).round() / k
}

/// An inverse-time feed with `FEED_DIGITS` significant digits.
fn feed_word(f: f64) -> String {
    let mag = f.abs().log10().floor() as i32;
    let decimals = (FEED_DIGITS - 1 - mag).clamp(0, 12) as usize;
    num(f, decimals)
}

/// The TCP pose of the platform that holds `at` with tool `old`, once the tool is `new`: a
/// tool length offset moves nothing, so the next move starts where the platform is.
fn retool(at: gcode::Pose, old: Tool, new: Tool) -> gcode::Pose {
    let platform = Pose::from_mm_deg(at.0).tcp_to_platform(old);
    let tcp = platform.platform_to_tcp(new);
    // Angles as programmed (not re-wrapped): the next move interpolates from them.
    gcode::Pose([tcp.pos.x, tcp.pos.y, tcp.pos.z, at.0[3], at.0[4], at.0[5]])
}

/// The rotation angle (rad) between two orientations, stable for small angles.
fn rotation_angle(a: &Mat3, b: &Mat3) -> f64 {
    let r = a.transpose() * b;
    let s = 0.5
        * ((r[(2, 1)] - r[(1, 2)]).powi(2)
            + (r[(0, 2)] - r[(2, 0)]).powi(2)
            + (r[(1, 0)] - r[(0, 1)]).powi(2))
        .sqrt();
    let c = 0.5 * (r.trace() - 1.0);
    s.atan2(c)
}

/// The larger of the position error |ΔTCP| (mm) and the orientation error θ·lever of an
/// achieved platform pose against the programmed TCP pose.
fn deviation(achieved_platform: &Pose, programmed_tcp: &Pose, tool: Tool, lever: f64) -> f64 {
    let tcp = achieved_platform.platform_to_tcp(tool);
    let pos = (tcp.pos - programmed_tcp.pos).norm();
    let ang = rotation_angle(&achieved_platform.rotation(), &programmed_tcp.rotation());
    pos.max(ang * lever)
}

struct Writer<'a> {
    out: String,
    m: &'a Machine,
    name: &'a str,
    opt: &'a Options,
}

impl<'a> Writer<'a> {
    fn new(m: &'a Machine, name: &'a str, opt: &'a Options) -> Writer<'a> {
        Writer {
            out: String::new(),
            m,
            name,
            opt,
        }
    }

    fn line(&mut self, s: &str) {
        self.out.push_str(s);
        self.out.push('\n');
    }

    fn block_comment(&mut self, line: u32, text: &str) {
        let t = text.trim();
        if !t.is_empty() {
            self.line(&format!("(line {line}: {})", sanitize(t)));
        }
    }

    fn header(&mut self, st: &State) {
        let l = self.opt.axes.letters();
        let m = self.m;
        let file = if m.file.is_empty() {
            "built-in default"
        } else {
            &m.file
        };
        let mut h = String::new();
        let _ = writeln!(
            h,
            "(hexaglide convert: joint-space G-code, slider positions in mm)"
        );
        let _ = writeln!(h, "(machine: {} [{}])", sanitize(&m.name), sanitize(file));
        let _ = writeln!(h, "(source: {})", sanitize(self.name));
        let _ = writeln!(
            h,
            "(tolerance: {} mm TCP, orientation as angle x {} mm)",
            num(self.opt.tolerance, 6),
            num(self.opt.angle_length, 3)
        );
        let _ = writeln!(
            h,
            "(axes: {}=q1 {}=q2 {}=q3 {}=q4 {}=q5 {}=q6 - trivial kinematics, no tool offsets)",
            l[0], l[1], l[2], l[3], l[4], l[5]
        );
        let _ = writeln!(
            h,
            "(feeds: G93 inverse time; rapids: G1 at the rapid rate {} mm/min)",
            num(m.cartesian_limits.feed * 60.0, 3)
        );
        let q = st.q;
        let _ = writeln!(
            h,
            "(starts at home joints: {})",
            (0..6)
                .map(|i| format!("{}{}", l[i], num(q[i], JOINT_DECIMALS as usize)))
                .collect::<Vec<_>>()
                .join(" ")
        );
        let _ = writeln!(h, "G21 G90 G17 G40 G49 G80");
        let _ = writeln!(h, "G61");
        let _ = writeln!(h, "G93");
        self.out.push_str(&h);
    }

    fn segment(&mut self, q: &Joints, minutes: f64) {
        let l = self.opt.axes.letters();
        // G53: slider positions are machine coordinates, whatever work offset the target has.
        let mut s = String::from("G53 G1");
        for i in 0..6 {
            let _ = write!(s, " {}{}", l[i], num(q[i], JOINT_DECIMALS as usize));
        }
        let _ = write!(s, " F{}", feed_word(1.0 / minutes));
        self.line(&s);
    }
}

struct State {
    at: gcode::Pose,
    tool: Tool,
    feed: f64,
    feed_mode: FeedMode,
    rpm: f64,
    flood: bool,
    mist: bool,
    /// Coolant as last written (flood, mist): one block's changes are written together.
    coolant_written: (bool, bool),
    ended: bool,
    /// Joints written last (rounded), where the next segment starts.
    q: Joints,
    stats: Stats,
}

impl State {
    fn new(m: &Machine, start: [f64; 6]) -> State {
        let home = Pose::from_mm_deg(start);
        let q = m
            .kinematics
            .ik(&home)
            .map(|s| s.joints.map(|v| round_to(v, JOINT_DECIMALS)))
            .unwrap_or_else(|_| m.kinematics.home_joints());
        State {
            at: gcode::Pose(start),
            tool: Tool::NONE,
            feed: 0.0,
            feed_mode: FeedMode::UnitsPerMinute,
            rpm: 0.0,
            flood: false,
            mist: false,
            coolant_written: (false, false),
            ended: false,
            q,
            stats: Stats::default(),
        }
    }

    /// Writes the coolant state if it changed: M9 stops both, so an "off" writes M9 and then
    /// switches on again what stays on.
    fn flush_coolant(&mut self, w: &mut Writer<'_>) {
        let (flood, mist) = self.coolant_written;
        if (flood, mist) == (self.flood, self.mist) {
            return;
        }
        let off = (flood && !self.flood) || (mist && !self.mist);
        if off {
            w.line("M9");
        }
        if self.mist && (off || !mist) {
            w.line("M7");
        }
        if self.flood && (off || !flood) {
            w.line("M8");
        }
        self.coolant_written = (self.flood, self.mist);
    }

    /// Duration of a move (minutes) at the programmed feed, or at the rapid rate. Zero for a
    /// move that goes nowhere.
    fn minutes(
        &self,
        m: &Machine,
        motion: &Motion,
        rapid: bool,
        span: Span,
    ) -> Result<f64, ConvertError> {
        let len = motion.length();
        let (f, t) = (motion.from().0, motion.to().0);
        let abc = ((3..6).map(|i| (t[i] - f[i]).powi(2)).sum::<f64>()).sqrt();
        if len <= 1e-9 && abc <= 1e-9 {
            return Ok(0.0);
        }
        if rapid {
            let cl = &m.cartesian_limits;
            let lin = len / (cl.feed * 60.0);
            let ang = units::rad(motion.angle_change()) / (cl.angular_velocity * 60.0);
            return Ok(lin.max(ang));
        }
        let bad = || ConvertError::NoFeed {
            line: span.line,
            span,
            feed: self.feed,
            mode: self.feed_mode,
        };
        if !(self.feed.is_finite() && self.feed > 0.0) {
            return Err(bad());
        }
        // Rotary-only moves take F in degrees per minute, as in LinuxCNC.
        let path = if len > 1e-9 { len } else { abc };
        match self.feed_mode {
            // In G93 the interpreter already reports the rate as length × F (mm/min), as
            // LinuxCNC's inverse_time_rate_straight/arc do: the same division holds.
            FeedMode::UnitsPerMinute | FeedMode::InverseTime => Ok(path / self.feed),
            FeedMode::UnitsPerRev => {
                if self.rpm > 0.0 {
                    Ok(path / (self.feed * self.rpm))
                } else {
                    Err(bad())
                }
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn convert_move(
        &mut self,
        m: &Machine,
        motion: &Motion,
        rapid: bool,
        minutes: f64,
        span: Span,
        opt: &Options,
        w: &mut Writer<'_>,
    ) -> Result<(), ConvertError> {
        let seg = Segmenter {
            kin: &m.kinematics,
            motion,
            tool: self.tool,
            opt,
            span,
        };
        let (knots, dev, fk) = seg.run(self.q)?;
        let mut speed: f64 = 0.0;
        for pair in knots.windows(2) {
            let dt = (pair[1].0 - pair[0].0) * minutes;
            w.segment(&pair[1].1, dt);
            speed = speed.max((pair[1].1 - pair[0].1).amax() / (dt * 60.0));
        }
        let n = knots.len() - 1;
        let s = &mut self.stats;
        s.moves += 1;
        s.segments += n;
        s.fk_evaluations += fk;
        s.max_deviation = s.max_deviation.max(dev);
        s.max_joint_speed = s.max_joint_speed.max(speed);
        if rapid {
            s.rapid_segments += n;
            s.rapid_mm += motion.length();
        } else {
            s.feed_mm += motion.length();
        }
        if let Some(last) = knots.last() {
            self.q = last.1;
        }
        Ok(())
    }
}

/// The segmentation of one move.
struct Segmenter<'a> {
    kin: &'a Hexaglide,
    motion: &'a Motion,
    tool: Tool,
    opt: &'a Options,
    span: Span,
}

/// A knot: fraction of the move and the (rounded) joints there.
type Knot = (f64, Joints);

impl Segmenter<'_> {
    fn programmed(&self, t: f64) -> Pose {
        Pose::from_mm_deg(self.motion.at(t).0)
    }

    fn knot(&self, t: f64) -> Result<Joints, ConvertError> {
        let platform = self.programmed(t).tcp_to_platform(self.tool);
        match self.kin.ik(&platform) {
            Ok(s) => Ok(s.joints.map(|v| round_to(v, JOINT_DECIMALS))),
            Err(error) => Err(ConvertError::Unreachable {
                line: self.span.line,
                span: self.span,
                fraction: t,
                error,
            }),
        }
    }

    /// Largest deviation of the joint-linear segment a → b at its interior check points;
    /// infinite where FK fails. Adds the FK evaluations to `fk`.
    fn check(&self, a: &Knot, b: &Knot, fk: &mut usize) -> f64 {
        let n = self.opt.samples;
        let mut worst: f64 = 0.0;
        for k in 1..n {
            let s = k as f64 / n as f64;
            let prog = self.programmed(a.0 + s * (b.0 - a.0));
            let q = a.1 + (b.1 - a.1) * s;
            // The programmed pose is within the tolerance of the answer: a close warm start.
            let guess = prog.tcp_to_platform(self.tool);
            *fk += 1;
            let got: Result<_, FkError> = self.kin.fk(&q, &guess);
            match got {
                Ok(sol) => {
                    worst = worst.max(deviation(
                        &sol.pose,
                        &prog,
                        self.tool,
                        self.opt.angle_length,
                    ))
                }
                Err(_) => return f64::INFINITY,
            }
        }
        worst
    }

    /// Knots from 0 to 1 (the first one `q0`, where the previous move ended), the largest
    /// deviation of the segments chosen and the FK evaluations spent.
    fn run(&self, q0: Joints) -> Result<(Vec<Knot>, f64, usize), ConvertError> {
        let tol = self.opt.tolerance;
        let mut fk = 0;
        let mut knots = vec![(0.0, q0)];
        let mut worst: f64 = 0.0;
        let mut h = 1.0;
        while let Some(&a) = knots.last().filter(|k| k.0 < 1.0) {
            let mut pass: Option<(f64, Knot, f64)> = None; // (h, knot, dev)
            let mut fail = f64::INFINITY; // shortest failing h
            let mut tries = 0;
            loop {
                tries += 1;
                let t1 = if a.0 + h >= 1.0 - 1e-12 { 1.0 } else { a.0 + h };
                let h_eff = t1 - a.0;
                let b = (t1, self.knot(t1)?);
                let dev = self.check(&a, &b, &mut fk);
                if dev <= ACCEPT * tol {
                    if pass.is_none_or(|p| h_eff > p.0) {
                        pass = Some((h_eff, b, dev));
                    }
                    if t1 >= 1.0 || dev >= 0.97 * ACCEPT * tol {
                        break;
                    }
                } else {
                    fail = fail.min(h_eff);
                }
                let lo = pass.map_or(0.0, |p| p.0);
                if pass.is_some() && (fail - lo) <= 0.03 * lo {
                    break;
                }
                if pass.is_some() && tries >= 12 {
                    break;
                }
                if pass.is_none() && h_eff < 1e-9 {
                    return Err(ConvertError::CannotSegment {
                        line: self.span.line,
                        span: self.span,
                        fraction: a.0,
                        tolerance: tol,
                    });
                }
                // dev ∝ h²: aim at 95 % of the tolerance, inside the bracket (lo, fail).
                let aim = if dev.is_finite() && dev > 0.0 {
                    h_eff * (0.95 * tol / dev).sqrt()
                } else if dev == 0.0 {
                    h_eff * 4.0
                } else {
                    h_eff / 4.0
                };
                let mut next = aim.clamp(h_eff / 8.0, h_eff * 4.0);
                if fail.is_finite() && next >= fail {
                    next = 0.5 * (lo + fail);
                }
                if next <= lo {
                    next = if fail.is_finite() {
                        0.5 * (lo + fail)
                    } else {
                        lo * 2.0
                    };
                }
                h = next;
            }
            let (hp, b, dev) = pass.expect("the loop leaves only with a passing span");
            worst = worst.max(dev);
            knots.push(b);
            h = hp;
        }
        let n = knots.len() - 1;
        // The fewest equal parts that pass, counting down from n − 1; else n equal parts.
        let mut best = None;
        let mut parts = n.saturating_sub(1);
        while parts >= 1 {
            match self.even(q0, parts, &mut fk)? {
                Some(found) => {
                    best = Some(found);
                    parts -= 1;
                }
                None => break,
            }
        }
        if best.is_none() && n > 1 {
            best = self.even(q0, n, &mut fk)?;
        }
        if let Some((even, even_worst)) = best {
            return Ok((even, even_worst, fk));
        }
        Ok((knots, worst, fk))
    }

    /// `parts` equal parts of the move with their largest deviation, if all pass.
    fn even(
        &self,
        q0: Joints,
        parts: usize,
        fk: &mut usize,
    ) -> Result<Option<(Vec<Knot>, f64)>, ConvertError> {
        let mut even = vec![(0.0, q0)];
        let mut worst: f64 = 0.0;
        for k in 1..=parts {
            let t = if k == parts {
                1.0
            } else {
                k as f64 / parts as f64
            };
            let b = (t, self.knot(t)?);
            let dev = self.check(even.last().expect("starts non-empty"), &b, fk);
            if dev > ACCEPT * self.opt.tolerance {
                return Ok(None);
            }
            worst = worst.max(dev);
            even.push(b);
        }
        Ok(Some((even, worst)))
    }
}

/// What reading a conversion back found: the output's segments interpolated joint-linearly
/// in time (durations from their `G93` feeds), FK at points along each, against the programmed
/// pose at the same time of the programmed path at the programmed feed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Verification {
    /// Segments read.
    pub segments: usize,
    /// Poses compared.
    pub points: usize,
    /// Largest TCP position error (mm).
    pub max_position: f64,
    /// Largest orientation error (rad).
    pub max_angle: f64,
    /// Largest of position and angle × lever (mm), the converter's measure.
    pub max_deviation: f64,
    /// The source line where `max_deviation` is.
    pub worst_line: u32,
    /// Motion time of the output (minutes).
    pub output_minutes: f64,
    /// Motion time of the programmed path (minutes).
    pub programmed_minutes: f64,
}

/// Why an output could not be verified.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum VerifyError {
    /// An output line this module does not write.
    #[error("output line {line}: {what}")]
    Parse {
        /// 1-based line of the output.
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// The source program did not interpret or time.
    #[error(transparent)]
    Program(#[from] ConvertError),
    /// FK of an output pose failed.
    #[error("output line {line}: forward kinematics: {error}")]
    Fk {
        /// 1-based line of the output.
        line: usize,
        /// The failure.
        error: FkError,
    },
}

/// One programmed move on the time line.
struct Timed {
    motion: Motion,
    tool: Tool,
    start: f64,
    minutes: f64,
    line: u32,
}

/// The programmed path of `text` with its timing (minutes), moves of zero duration left out.
fn timeline(m: &Machine, name: &str, text: &str, setup: Setup) -> Result<Vec<Timed>, ConvertError> {
    let mut st = State::new(m, start_pose(m));
    let mut out = Vec::new();
    let mut clock = 0.0;
    for item in Interpreter::new(name, text, setup) {
        let canon = item.map_err(ConvertError::Interpreter)?;
        match &canon.op {
            Op::SetFeedRate(f) => st.feed = *f,
            Op::SetFeedMode(mode) => st.feed_mode = *mode,
            Op::SetSpindleSpeed { rpm, .. } => st.rpm = *rpm,
            Op::UseToolLengthOffset(off) => {
                let tool = Tool::new(off.0[2]);
                st.at = retool(st.at, st.tool, tool);
                st.tool = tool;
            }
            op => {
                if let Some(motion) = Motion::of(op, st.at) {
                    let rapid = matches!(op, Op::StraightTraverse(_));
                    let minutes = st.minutes(m, &motion, rapid, canon.span)?;
                    st.at = motion.to();
                    if minutes > 0.0 {
                        out.push(Timed {
                            motion,
                            tool: st.tool,
                            start: clock,
                            minutes,
                            line: canon.span.line,
                        });
                        clock += minutes;
                    }
                }
            }
        }
    }
    Ok(out)
}

/// A segment of the output: joints at its end, duration (minutes), output line.
type OutSegment = (Joints, f64, usize);

/// Reads the `G1 … F…` lines of a conversion (`G93` required before the first one).
fn parse_output(out: &str, axes: Axes) -> Result<Vec<OutSegment>, VerifyError> {
    let letters = axes.letters();
    let mut segs = Vec::new();
    let mut inverse_time = false;
    let mut q: Option<[Option<f64>; 6]> = None;
    for (i, raw) in out.lines().enumerate() {
        let line = i + 1;
        let err = |what: String| VerifyError::Parse { line, what };
        // Comments: ( … ) and ; to the end of the line.
        let mut code = String::new();
        let mut depth = 0;
        for c in raw.chars() {
            match c {
                '(' => depth += 1,
                ')' if depth > 0 => depth -= 1,
                ';' if depth == 0 => break,
                c if depth == 0 && !c.is_whitespace() => code.push(c.to_ascii_uppercase()),
                _ => {}
            }
        }
        let mut words = Vec::new();
        let mut rest = code.as_str();
        while let Some(letter) = rest.chars().next() {
            let body = &rest[letter.len_utf8()..];
            let end = body
                .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+'))
                .unwrap_or(body.len());
            let value: f64 = body[..end]
                .parse()
                .map_err(|_| err(format!("bad number after {letter}")))?;
            words.push((letter, value));
            rest = &body[end..];
        }
        let mut axis = [None; 6];
        let (mut feed, mut g1) = (None, false);
        for &(letter, v) in &words {
            match letter {
                'G' if v == 93.0 => inverse_time = true,
                'G' if v == 1.0 => g1 = true,
                'G' if v == 53.0 => {}
                'G' if v == 0.0 => return Err(err("G0: rapids are written as G1".into())),
                'G' if v == 94.0 || v == 95.0 => inverse_time = false,
                'F' => feed = Some(v),
                l => {
                    if let Some(k) = letters.iter().position(|&a| a == l) {
                        axis[k] = Some(v);
                    }
                }
            }
        }
        if !axis.iter().any(Option::is_some) {
            continue;
        }
        if !g1 {
            return Err(err("axis words without G1".into()));
        }
        if !inverse_time {
            return Err(err("motion outside G93".into()));
        }
        let f = feed.ok_or_else(|| err("G93 motion without F".into()))?;
        if !(f.is_finite() && f > 0.0) {
            return Err(err(format!("inverse-time feed {f}")));
        }
        let prev = q.get_or_insert([None; 6]);
        for k in 0..6 {
            if axis[k].is_some() {
                prev[k] = axis[k];
            }
        }
        let Some(all) = prev.iter().copied().collect::<Option<Vec<f64>>>() else {
            return Err(err("first motion must set all six axes".into()));
        };
        segs.push((Joints::from_column_slice(&all), 1.0 / f, line));
    }
    Ok(segs)
}

/// Verifies `output`, a conversion of `text` for `m` with `opt`, at `per_segment` equal parts
/// of every output segment.
pub fn verify(
    m: &Machine,
    name: &str,
    text: &str,
    setup: Setup,
    output: &str,
    opt: &Options,
    per_segment: usize,
) -> Result<Verification, VerifyError> {
    let moves = timeline(m, name, text, setup)?;
    let segs = parse_output(output, opt.axes)?;
    let kin = &m.kinematics;
    let per = per_segment.max(1);
    let mut v = Verification {
        segments: segs.len(),
        programmed_minutes: moves.last().map_or(0.0, |t| t.start + t.minutes),
        ..Verification::default()
    };
    let mut q0 = State::new(m, start_pose(m)).q;
    let mut clock = 0.0;
    let mut cursor = 0;
    for &(q1, minutes, line) in &segs {
        for k in 1..=per {
            let s = k as f64 / per as f64;
            let tau = clock + minutes * s;
            // The programmed move under way at `tau` (the last one past the end).
            while cursor + 1 < moves.len() && tau > moves[cursor].start + moves[cursor].minutes {
                cursor += 1;
            }
            let Some(mv) = moves.get(cursor) else {
                return Err(VerifyError::Parse {
                    line,
                    what: "motion in the output, none in the program".into(),
                });
            };
            let t = ((tau - mv.start) / mv.minutes).clamp(0.0, 1.0);
            let prog = Pose::from_mm_deg(mv.motion.at(t).0);
            let q = q0 + (q1 - q0) * s;
            let sol = kin
                .fk(&q, &prog.tcp_to_platform(mv.tool))
                .map_err(|error| VerifyError::Fk { line, error })?;
            let tcp = sol.pose.platform_to_tcp(mv.tool);
            let pos = (tcp.pos - prog.pos).norm();
            let ang = rotation_angle(&sol.pose.rotation(), &prog.rotation());
            let dev = pos.max(ang * opt.angle_length);
            v.points += 1;
            v.max_position = v.max_position.max(pos);
            v.max_angle = v.max_angle.max(ang);
            if dev > v.max_deviation {
                v.max_deviation = dev;
                v.worst_line = mv.line;
            }
        }
        clock += minutes;
        q0 = q1;
    }
    v.output_minutes = clock;
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::{DEFAULT_TOOL_TABLE, setup};

    /// The one call into the API: convert `src` at `tol` and read the output back at 64 points
    /// per segment.
    fn run(src: &str, tol: f64) -> (Conversion, Verification) {
        let m = machine::default_machine();
        let opt = Options {
            tolerance: tol,
            ..Options::default()
        };
        let s = setup(&m, DEFAULT_TOOL_TABLE).unwrap();
        let c = convert(&m, "t.ngc", src, s.clone(), &opt).unwrap_or_else(|e| panic!("{e}"));
        let v = verify(&m, "t.ngc", src, s, &c.text, &opt, 64).unwrap_or_else(|e| panic!("{e}"));
        (c, v)
    }

    fn within(src: &str, tol: f64) -> (Conversion, Verification) {
        let (c, v) = run(src, tol);
        assert!(
            v.max_deviation <= tol,
            "FK deviation {} > {tol}\n{}",
            v.max_deviation,
            c.text
        );
        assert!(c.stats.max_deviation <= tol);
        assert_eq!(v.segments, c.stats.segments);
        // The feed is kept: the output takes the programmed time.
        assert!(
            (v.output_minutes - v.programmed_minutes).abs() <= 1e-9 * v.programmed_minutes.max(1.0),
            "{} min vs {} min",
            v.output_minutes,
            v.programmed_minutes
        );
        (c, v)
    }

    #[test]
    fn lines_across_the_envelope() {
        let (c, v) = within(
            "G21 G90 G0 X-150 Y-100 Z0\nG1 X150 Y100 Z-50 F3000\nG1 Y-100\nG0 X0 Y0 Z100\nM2\n",
            0.01,
        );
        assert!(c.stats.feed_mm > 500.0);
        // A straight TCP line is not straight in joint space: it needs several segments.
        assert!(c.stats.segments > 4, "{}", c.stats.segments);
        assert!(
            v.max_position > 0.002,
            "the check measures something: {v:?}"
        );
    }

    #[test]
    fn arcs_and_helices() {
        let (c, _) = within(
            "G21 G90 G0 X100 Y0 Z0\nG3 X100 Y0 I-100 J0 F1000\n\
             G2 X0 Y100 Z-20 I-100 J0 F1200\nG18 G2 X-50 Z-20 I-25 K0 F800\nM2\n",
            0.01,
        );
        // A joint-linear chord of an R 100 circle alone needs √(8·R·tol) ≈ 2.8 mm or less.
        let circle = 2.0 * std::f64::consts::PI * 100.0;
        assert!(c.stats.segments as f64 >= circle / (8.0f64 * 100.0 * 0.01).sqrt());
    }

    #[test]
    fn tilts_keep_orientation() {
        let (_, v) = within(
            "G21 G90 G0 X-100 Y-80 Z20\nG1 Z0 F500\nG1 X100 A0 B15 F1500\nG1 Y80 A15 B15\n\
             G1 X60 Y0 A0 B10 F3000\nG3 X-60 Y0 I-60 J0 A0 B-10 F1200\nM2\n",
            0.01,
        );
        assert!(v.max_angle * 100.0 <= 0.01);
        assert!(v.max_angle > 0.0);
    }

    #[test]
    fn incremental_moves() {
        let (c, _) = within(
            "G21 G90 G0 X-50 Y0 Z0\nG91 G1 X10 F1000\nX10 Y5\nG2 X20 Y0 I10 J0\nG1 Z-5 A5\nG90 G1 X0 Y0\nM2\n",
            0.01,
        );
        assert!(c.stats.moves >= 6);
    }

    #[test]
    fn tool_length_offset_is_folded_into_the_joints() {
        let src = "G21 G90 T3 M6 G43 H3\nG0 X-100 Y0 Z10\nG1 X100 A10 F2000\nM2\n";
        let (long, _) = within(src, 0.01);
        let (none, _) = within(&src.replace(" G43 H3", ""), 0.01);
        assert!(long.text.contains("(tool length 100 mm"));
        // The same tool-tip path with a 100 mm tool needs other slider positions.
        assert_ne!(long.text, none.text);
        assert!(!long.text.lines().any(|l| l.starts_with("G43")));
    }

    #[test]
    fn tolerance_sets_the_segment_count() {
        let src = "G21 G90 G0 X-150 Y-100 Z0\nG1 X150 Y100 F3000\nG3 X150 Y100 I-150 J-100\nM2\n";
        let n: Vec<usize> = [0.1, 0.01, 0.001]
            .iter()
            .map(|&t| within(src, t).0.stats.segments)
            .collect();
        // Chord error ∝ h², so ten times tighter is about √10 ≈ 3.2 times more segments.
        for w in n.windows(2) {
            let r = w[1] as f64 / w[0] as f64;
            assert!((2.4..4.2).contains(&r), "{n:?}");
        }
    }

    #[test]
    fn no_more_segments_than_needed() {
        let m = machine::default_machine();
        let src = "G21 G90 G0 X-150 Y-100 Z0\nG1 X150 Y100 F3000\nM2\n";
        let (c, _) = within(src, 0.01);
        // Rewrite the feed move in one segment fewer, equal parts: it must leave the tolerance.
        let seg = Segmenter {
            kin: &m.kinematics,
            motion: &Motion::Line {
                from: gcode::Pose([-150.0, -70.0, -530.0, 0.0, 0.0, 0.0]),
                to: gcode::Pose([150.0, 130.0, -530.0, 0.0, 0.0, 0.0]),
            },
            tool: Tool::NONE,
            opt: &Options::default(),
            span: Span::default(),
        };
        // The rapid's segments as written, then the feed move in one part fewer.
        let feed_segments = c.stats.segments - c.stats.rapid_segments;
        let n = feed_segments - 1;
        let mut text: String = c
            .text
            .lines()
            .take_while(|l| !l.starts_with("(line 2"))
            .map(|l| format!("{l}\n"))
            .collect();
        for k in 1..=n {
            let q = seg.knot(k as f64 / n as f64).unwrap();
            let w: Vec<String> = (0..6)
                .map(|i| format!("{}{}", "XYZABC".as_bytes()[i] as char, q[i]))
                .collect();
            // 300 · √2 … mm at 3000 mm/min, in n equal times.
            let minutes = seg.motion.length() / 3000.0 / n as f64;
            text.push_str(&format!("G1 {} F{}\n", w.join(" "), 1.0 / minutes));
        }
        let s = setup(&m, DEFAULT_TOOL_TABLE).unwrap();
        let v = verify(&m, "t.ngc", src, s, &text, &Options::default(), 64).unwrap();
        assert_eq!(v.segments, c.stats.segments - 1);
        assert!(v.max_deviation > 0.01, "{n} parts would do: {v:?}");
    }

    #[test]
    fn words_carried_over_in_order() {
        let (c, _) = run(
            "G21 G90 T2 M6\nS12000 M3\nM8\n(MSG, roughing)\nG0 X10 Y0 Z5\nG4 P1.5\nM7\nM9\nM0\nM1\nM4\nG1 X20 F500\nM5\nM30\n",
            0.01,
        );
        let words: Vec<&str> = c
            .text
            .lines()
            .filter(|l| {
                !l.starts_with("(line") && !l.starts_with("G53 G1 ") && !l.starts_with("(hexa")
            })
            .collect();
        let body = words.join("\n") + "\n";
        let want = [
            "T2",
            "M5",
            "M6",
            "S12000",
            "M3",
            "M8",
            "(MSG, roughing)",
            "G4 P1.5",
            "M7",
            "M9",
            "M0",
            "M1",
            "M4",
            "M5",
            "M30",
        ];
        let mut at = 0;
        for w in want {
            let i = body[at..]
                .find(&format!("\n{w}\n"))
                .unwrap_or_else(|| panic!("{w} missing after byte {at}:\n{body}"));
            at += i + 1;
        }
        let head: Vec<&str> = c.text.lines().take(10).collect();
        assert!(head.iter().any(|l| l.starts_with("(source: t.ngc")));
        assert!(head.iter().any(|l| l.starts_with("(tolerance: 0.01 mm")));
        assert!(
            head.iter()
                .any(|l| l.starts_with("(machine: hexaglide-default"))
        );
        assert!(head.contains(&"G93"));
    }

    #[test]
    fn axes_letters_and_inverse_time() {
        let m = machine::default_machine();
        let opt = Options {
            axes: Axes::Xyzuvw,
            ..Options::default()
        };
        let s = setup(&m, DEFAULT_TOOL_TABLE).unwrap();
        let src = "G21 G90 G1 X0 Y0 Z0 F1000\nG91 X50\nG1 Y20 F500\nM2\n";
        let c = convert(&m, "t", src, s.clone(), &opt).unwrap();
        let g1: Vec<&str> = c
            .text
            .lines()
            .filter(|l| l.starts_with("G53 G1 "))
            .collect();
        assert!(
            g1.iter()
                .all(|l| l.contains(" U") && l.contains(" W") && !l.contains(" A"))
        );
        let v = verify(&m, "t", src, s, &c.text, &opt, 32).unwrap();
        // From home (0, 0, −560) to G54 zero (0, 30, −530) and 50 mm at 1000 mm/min, then
        // 20 mm at 500 mm/min.
        let want = (30.0f64.hypot(30.0) + 50.0) / 1000.0 + 20.0 / 500.0;
        assert!((v.output_minutes - want).abs() < 1e-9, "{v:?}");
        assert!(v.max_deviation <= 0.01);
    }

    #[test]
    fn feed_modes_g95_g93_and_rotary_only() {
        // From G54 zero: 10 mm at 0.1 mm/rev × 1000 rpm, one G93 move of 1/4 min, then 30°
        // of A alone at 600 °/min.
        let (c, v) = within(
            "G21 G90 G1 X0 Y0 Z0 F1000\nS1000 M3\nG95 G1 X10 F0.1\nG93 G1 Y10 F4\nG94 G1 A30 F600\nM2\n",
            0.01,
        );
        let want = 30.0f64.hypot(30.0) / 1000.0 + 10.0 / 100.0 + 0.25 + 30.0 / 600.0;
        assert!((v.output_minutes - want).abs() < 1e-9, "{v:?}");
        assert!(c.stats.segments >= 4);
    }

    #[test]
    fn refuses_what_the_preflight_refuses() {
        let m = machine::default_machine();
        let s = setup(&m, DEFAULT_TOOL_TABLE).unwrap();
        let src = "G21 G90\nG1 X10 F100\nG1 X5000 F100\nM2\n";
        match convert(&m, "bad.ngc", src, s.clone(), &Options::default()) {
            Err(e @ ConvertError::Refused(_)) => {
                assert!(e.to_string().contains("bad.ngc:3:"), "{e}");
            }
            other => panic!("{other:?}"),
        }
        let opt = Options {
            tolerance: 0.0,
            ..Options::default()
        };
        assert!(matches!(
            convert(&m, "t", "G1 X1 F1\n", s.clone(), &opt),
            Err(ConvertError::BadOption(_))
        ));
        // G95 with the spindle at rest: no feed to keep.
        match convert(&m, "t", "G21 G95 G1 X10 F0.1\nM2\n", s, &Options::default()) {
            Err(ConvertError::NoFeed { line: 1, .. }) | Err(ConvertError::Refused(_)) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn output_parser_rejects_what_it_does_not_write() {
        for bad in [
            "G93\nG0 X1 Y2 Z3 A4 B5 C6\n",
            "G1 X1 Y2 Z3 A4 B5 C6 F1\n",
            "G93\nG1 X1 F2\n",
        ] {
            assert!(matches!(
                parse_output(bad, Axes::Xyzabc),
                Err(VerifyError::Parse { line: 2 | 1, .. })
            ));
        }
        assert!(has_m30("N100 M30 (end)") && !has_m30("M2 (M30)") && !has_m30("M300"));
        assert_eq!(feed_word(1234.5678901234), "1234.56789");
        assert_eq!(num(-0.0000001, 6), "0");
        assert_eq!(sanitize("a (b) → c"), "a [b] ? c");
        assert_eq!(sanitize(&"x".repeat(500)).len(), COMMENT_CHARS);
    }
}
