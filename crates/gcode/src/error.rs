//! Typed interpreter errors. The `Display` text of each kind is LinuxCNC's own
//! message where LinuxCNC has one, so `hexaglide canon` fails like `rs274`.
//! The span is data; rendering (source line, caret) is the binary's job.

use crate::span::Span;

/// An error with the place in the program that caused it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{kind}")]
pub struct GcodeError {
    /// What went wrong.
    pub kind: ErrorKind,
    /// Where: the offending word when known, else the whole block.
    pub span: Span,
}

/// What went wrong. Messages follow LinuxCNC's `rs274ngc_errors` texts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ErrorKind {
    // ---- lexical / syntax ----
    #[error("Bad character used")]
    BadCharacter,
    #[error("bad number format (conversion failed) parsing '{0}'")]
    BadNumberFormat(String),
    #[error("Unclosed comment found")]
    UnclosedComment,
    #[error("Named parameter not terminated")]
    NamedParamNotTerminated,
    #[error("Named parameter #<{0}> not defined")]
    NamedParamUndefined(String),
    #[error("Expected ] reading bracketed parameter")]
    ExpectedCloseBracketParam,
    #[error("Unclosed expression")]
    UnclosedExpression,
    #[error("Left bracket missing after slash with atan")]
    AtanSlashMissingBracket,
    #[error("Slash missing after first atan argument")]
    AtanMissingSlash,
    #[error("Unknown word starting with {0}")]
    UnknownWord(char),
    #[error("Unknown operation")]
    UnknownOperation,
    #[error("Equal sign missing in parameter setting")]
    EqualSignMissing,
    #[error("Parameter number out of range")]
    ParameterOutOfRange,
    #[error("Cannot set parameter {0}: read only")]
    ReadOnlyParameter(i32),
    #[error("Attempt to divide by zero")]
    DivideByZero,
    #[error("Zero or negative argument to square root")]
    NegativeSqrt,
    #[error("Zero or negative argument to ln")]
    NegativeLn,
    #[error("Argument to acos out of range")]
    AcosRange,
    #[error("Argument to asin out of range")]
    AsinRange,
    #[error("Attempt to raise negative to non-integer power")]
    NegativePower,
    #[error("Line number too large")]
    LineNumberTooLarge,
    #[error("Non-integer value for integer")]
    NonInteger,
    #[error("Negative {0} word used")]
    NegativeWord(char),
    #[error("Multiple {0} words on one line")]
    MultipleWords(char),
    #[error("Mixed radius-ijk format for arc")]
    MixedRadiusIjk,
    #[error("Two g codes used from same modal group")]
    TwoGCodesSameGroup,
    #[error("Two m codes used from same modal group")]
    TwoMCodesSameGroup,
    #[error("Too many M codes on line")]
    TooManyMCodes,
    #[error("Unknown g code used")]
    UnknownGCode,
    #[error("Unknown m code used: M{0}")]
    UnknownMCode(u16),
    #[error("unsupported: {0}")]
    Unsupported(String),
    #[error("{0}")]
    /// A LinuxCNC semantic error whose message is fixed text.
    Semantic(&'static str),
    #[error("{axis} value unspecified in canned cycle")]
    CycleAxisMissing { axis: char },
    #[error("R less than {axis} in cycle in {plane} plane")]
    CycleRBelowBottom { axis: char, plane: &'static str },
    #[error("Nested subroutine definition: o{0} sub")]
    NestedSub(String),
    #[error("o{0}: no matching open block")]
    NoOpenBlock(String),
    #[error("o{name} {keyword} without a matching start")]
    UnmatchedEnd { name: String, keyword: &'static str },
    #[error("Unable to find subroutine o<{name}> (in {file} or {name}.ngc on the subroutine path)")]
    SubNotFound { name: String, file: String },
    #[error("EOF in file:{file} seeking o-word: o{name}")]
    EofSeeking { file: String, name: String },
    #[error("Bad character '{0}' used")]
    BadCharacterUsed(char),
    #[error("{0} word with no G2, G3, G5, G87, or G10 L1 to use it")]
    IjkUnused(char),
    #[error("Cannot put an {0} in canned cycle")]
    RotaryInCycle(char),
    #[error("Requested tool {0} not found in the tool table")]
    ToolNotFound(i32),
    #[error("{0} requires D word to be a whole number")]
    DNotInteger(&'static str),
    #[error("{0} word missing in absolute center arc")]
    AbsoluteCentreMissing(char),
    #[error("Zero-radius arc: {0}")]
    ZeroRadiusArc(ArcReport),
    #[error("Radius to end of arc differs from radius to start: {0}")]
    ArcRadiusMismatch(ArcReport),
    #[error("Cannot assign to read-only parameter #<{0}>")]
    ReadOnlyNamed(String),
    #[error("M-code greater than 199: M{0}")]
    MCodeTooLarge(f64),
    #[error("cannot read file {path}: {reason}")]
    Io { path: String, reason: String },
    #[error("{0}")]
    /// A malformed tool table, variable file or INI file.
    Setup(String),
    #[error(
        "BUG: cutter compensation has generated an invalid arc with mismatched radii r1 {r1:.6} r2 {r2:.6}"
    )]
    /// LinuxCNC's own consistency check of a compensated arc whose end moved.
    CompArcMismatch { r1: f64, r2: f64 },
    #[error("expression nested more than {0} deep")]
    NestingTooDeep(u32),
    #[error("program read more than {0} lines (endless loop?)")]
    LineLimit(u64),
}

/// The geometry LinuxCNC reports for a bad arc: in-plane axis names, start,
/// centre and end (program units), both radii; `errors` adds abs/rel error.
#[derive(Debug, Clone, PartialEq)]
pub struct ArcReport {
    pub axes: (char, char),
    pub start: (f64, f64),
    pub centre: (f64, f64),
    pub end: (f64, f64),
    pub r1: f64,
    pub r2: f64,
    /// Print `abs_err`/`rel_err` too (the mismatch message does, zero-radius does not).
    pub errors: bool,
}

impl std::fmt::Display for ArcReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (a, b) = self.axes;
        write!(
            f,
            "start=({a}{:.4},{b}{:.4}) center=({a}{:.4},{b}{:.4}) end=({a}{:.4},{b}{:.4}) r1={:.4} r2={:.4}",
            self.start.0,
            self.start.1,
            self.centre.0,
            self.centre.1,
            self.end.0,
            self.end.1,
            self.r1,
            self.r2
        )?;
        if self.errors {
            let abs = (self.r1 - self.r2).abs();
            let rel = abs / self.r1.max(self.r2);
            write!(
                f,
                " abs_err={} rel_err={:.4}%",
                crate::interp::fmt_g4(abs),
                rel * 100.0
            )?;
        }
        Ok(())
    }
}

impl GcodeError {
    pub(crate) fn new(kind: ErrorKind, span: Span) -> Self {
        GcodeError { kind, span }
    }
}

pub(crate) type Result<T> = std::result::Result<T, GcodeError>;
