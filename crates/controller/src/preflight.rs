//! The whole-program preflight: before anything moves, interpret the program to its end and
//! check every pose along every move against every limit of the machine.
//!
//! Owns the sampling of canonical motions for the check (`gcode::geometry::Motion`, at most
//! `step_mm` of path and `step_deg` of angle apart, ends included), the mapping of TCP poses to
//! platform poses with the active tool length, and the report: each problem with its span, the
//! source line and what is violated (which arm, which limit, by how much). Interpretation
//! errors end the pass (the interpreter's state after an error is undefined); pose problems are
//! collected, one per distinct limit per block, up to a cap.
//!
//! The planner checks again at every grid point of the final, blended path; this pass exists so
//! that a program that cannot be finished is refused as a whole, with every reason, first.

use gcode::geometry::Motion;
use gcode::{Canon, GcodeError, Interpreter, Op, Setup, Span};
use kinematics::{Kinematics, Pose, Tool, Violation};

/// One reason the program cannot run.
#[derive(Debug, Clone, PartialEq)]
pub enum ProblemKind {
    /// The interpreter refused the program here (syntax, semantics, unsupported word).
    Interpreter(GcodeError),
    /// A pose on this block's path violates a limit.
    Pose {
        /// What is violated.
        violation: Violation,
        /// The first TCP pose where it is (mm, degrees).
        tcp: [f64; 6],
    },
}

/// A problem with where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The block (or word) at fault.
    pub span: Span,
    /// Source file name of `span`.
    pub file: String,
    /// The source line's text.
    pub line_text: String,
    /// What is wrong.
    pub kind: ProblemKind,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}: ", self.file, self.span.line, self.span.col)?;
        match &self.kind {
            ProblemKind::Interpreter(e) => write!(f, "{}", e.kind),
            ProblemKind::Pose { violation, tcp } => write!(
                f,
                "{violation} at X{:.3} Y{:.3} Z{:.3} A{:.3} B{:.3} C{:.3}",
                tcp[0], tcp[1], tcp[2], tcp[3], tcp[4], tcp[5]
            ),
        }
    }
}

/// Sampling and reporting settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Longest path between two checked poses (mm).
    pub step_mm: f64,
    /// Largest angle change between two checked poses (degrees).
    pub step_deg: f64,
    /// Problems kept; further ones are only counted.
    pub max_problems: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            step_mm: 2.0,
            step_deg: 0.5,
            max_problems: 100,
        }
    }
}

/// What the preflight found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Report {
    /// Problems, in program order.
    pub problems: Vec<Problem>,
    /// Problems beyond `max_problems`, counted only.
    pub more: usize,
    /// Canonical operations interpreted.
    pub ops: usize,
    /// Motions (traverses, feeds, arcs).
    pub motions: usize,
    /// Poses checked.
    pub poses_checked: usize,
    /// Tool-tip path length (mm).
    pub path_mm: f64,
    /// Smallest and largest TCP coordinates reached (mm, degrees).
    pub extent: Option<([f64; 6], [f64; 6])>,
}

impl Report {
    /// True when the program may run.
    pub fn ok(&self) -> bool {
        self.problems.is_empty() && self.more == 0
    }
}

/// The preflight every program gets before it moves: on `machine`, from its home pose, with the
/// default sampling.
pub fn check_machine(machine: &machine::Machine, name: &str, text: &str, setup: Setup) -> Report {
    check(
        &machine.kinematics,
        name,
        text,
        setup,
        crate::program::start_pose(machine),
        Options::default(),
    )
}

/// Runs the preflight of `text` (named `name`) on `kin`, starting at the TCP pose `start`
/// (mm, degrees).
pub fn check(
    kin: &dyn Kinematics,
    name: &str,
    text: &str,
    setup: Setup,
    start: [f64; 6],
    opt: Options,
) -> Report {
    let mut it = Interpreter::new(name, text, setup);
    let mut rep = Report::default();
    let mut at = gcode::Pose(start);
    let mut tool = Tool::NONE;
    // (span start, discriminant of the violation, arm) already reported.
    let mut seen: Vec<(usize, u16, std::mem::Discriminant<Violation>, Option<u8>)> = Vec::new();
    let mut last_block = usize::MAX;
    let mut pending: Vec<(Violation, [f64; 6])> = Vec::new();
    while let Some(item) = it.next() {
        let canon: Canon = match item {
            Ok(c) => c,
            Err(e) => {
                let span = e.span;
                rep.push(problem_at(&it, span, ProblemKind::Interpreter(e)), opt);
                break;
            }
        };
        rep.ops += 1;
        match &canon.op {
            Op::UseToolLengthOffset(off) => tool = Tool::new(off.0[2]),
            op => {
                let Some(motion) = Motion::of(op, at) else {
                    continue;
                };
                rep.motions += 1;
                rep.path_mm += motion.length();
                if canon.span.start != last_block {
                    seen.clear();
                    last_block = canon.span.start;
                }
                let n = motion.parts(opt.step_mm, opt.step_deg);
                for k in 0..=n {
                    // The start was checked as the previous move's end.
                    if k == 0 && rep.motions > 1 {
                        continue;
                    }
                    let tcp = motion.at(k as f64 / n as f64).0;
                    rep.extend(&tcp);
                    rep.poses_checked += 1;
                    let platform = Pose::from_mm_deg(tcp).tcp_to_platform(tool);
                    kin.check(&platform, &mut |v| {
                        let key = (
                            canon.span.start,
                            canon.span.file,
                            std::mem::discriminant(&v),
                            arm_of(&v),
                        );
                        if !seen.contains(&key) {
                            seen.push(key);
                            pending.push((v, tcp));
                        }
                    });
                    for (violation, tcp) in pending.drain(..) {
                        let kind = ProblemKind::Pose { violation, tcp };
                        rep.push(problem_at(&it, canon.span, kind), opt);
                    }
                }
                at = motion.to();
            }
        }
    }
    rep
}

impl Report {
    fn push(&mut self, p: Problem, opt: Options) {
        if self.problems.len() < opt.max_problems {
            self.problems.push(p);
        } else {
            self.more += 1;
        }
    }

    fn extend(&mut self, p: &[f64; 6]) {
        let (lo, hi) = self.extent.get_or_insert((*p, *p));
        for i in 0..6 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
}

fn arm_of(v: &Violation) -> Option<u8> {
    match v {
        Violation::Ik(kinematics::IkError::Unreachable { arm, .. })
        | Violation::Travel { arm, .. }
        | Violation::Cone { arm, .. }
        | Violation::TypeI { arm, .. } => Some(arm.number()),
        Violation::Carriage { a, .. } => Some(a.number()),
        _ => None,
    }
}

fn problem_at(it: &Interpreter<'_>, span: Span, kind: ProblemKind) -> Problem {
    let file = it.file_name(span.file as usize).unwrap_or("?").to_string();
    let line_text = it
        .file_text(span.file as usize)
        .and_then(|t| t.lines().nth(span.line.saturating_sub(1) as usize))
        .unwrap_or("")
        .to_string();
    Problem {
        span,
        file,
        line_text,
        kind,
    }
}
