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
    #[error("{0}")]
    /// A LinuxCNC error whose message carries computed values (arc radii, O-word names).
    Detailed(String),
    #[error("cannot read file {path}: {reason}")]
    Io { path: String, reason: String },
    #[error("{0}")]
    /// A malformed tool table, variable file or INI file.
    Setup(String),
    #[error("program read more than {0} lines (endless loop?)")]
    LineLimit(u64),
}

impl GcodeError {
    pub(crate) fn new(kind: ErrorKind, span: Span) -> Self {
        GcodeError { kind, span }
    }
}

pub(crate) type Result<T> = std::result::Result<T, GcodeError>;
