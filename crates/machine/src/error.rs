//! Load errors: what is wrong with a machine file and exactly where.

use std::ops::Range;

use kinematics::{IkError, Violation};

/// What is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LoadErrorKind {
    /// The file could not be read.
    #[error("cannot read the file: {0}")]
    Io(String),
    /// TOML syntax, an unknown key, a missing key or a wrong type (the TOML parser's message).
    #[error("{0}")]
    Syntax(String),
    /// A joint id outside 1…6.
    #[error("joint id {0} is outside 1…6")]
    JointId(i64),
    /// A joint id given twice.
    #[error("joint {0} is defined twice")]
    DuplicateJoint(u8),
    /// A joint id never given.
    #[error("joint {0} is missing (a Hexaglide has joints 1 to 6)")]
    MissingJoint(u8),
    /// A rail id given twice, outside 1…3, or missing.
    #[error("rail {0}: {1}")]
    Rail(i64, &'static str),
    /// A joint's rail and the rail's joint list disagree.
    #[error("joint {joint} says rail {rail}, but rail {rail} lists joints {listed:?}")]
    RailMismatch {
        /// The joint.
        joint: u8,
        /// The rail it names.
        rail: i64,
        /// The joints that rail lists.
        listed: [i64; 2],
    },
    /// A branch other than ±1.
    #[error("branch must be -1 or +1, found {0}")]
    Branch(i64),
    /// A value that must be positive (and finite) is not.
    #[error("`{key}` must be positive, found {value}")]
    NonPositive {
        /// The key.
        key: &'static str,
        /// The value found.
        value: f64,
    },
    /// A value that must be finite is not.
    #[error("`{0}` must be a finite number")]
    NotFinite(&'static str),
    /// A (min, max) range with min ≥ max.
    #[error("`{key}` must be [min, max] with min < max, found [{min}, {max}]")]
    Range {
        /// The key.
        key: &'static str,
        /// Minimum.
        min: f64,
        /// Maximum.
        max: f64,
    },
    /// A value outside its meaningful interval.
    #[error("`{key}` = {value} is outside {lo} … {hi}")]
    OutOfRange {
        /// The key.
        key: &'static str,
        /// The value.
        value: f64,
        /// Lowest allowed.
        lo: f64,
        /// Highest allowed.
        hi: f64,
    },
    /// The home pose cannot be reached.
    #[error("home pose is not reachable: {0}")]
    HomeUnreachable(IkError),
    /// The home pose violates machine limits.
    #[error("home pose violates the machine's limits: {}", list(.0))]
    HomeViolates(Vec<Violation>),
}

fn list(v: &[Violation]) -> String {
    v.iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}

/// A machine-file error with its location.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}:{column}: {kind}")]
pub struct LoadError {
    /// The file name as given.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub column: usize,
    /// Byte range in the file, for diagnostics with a caret.
    pub span: Range<usize>,
    /// What is wrong.
    pub kind: LoadErrorKind,
    /// The whole file text, for diagnostics.
    pub text: String,
}

impl LoadError {
    pub(crate) fn at(file: &str, text: &str, span: Range<usize>, kind: LoadErrorKind) -> LoadError {
        let start = span.start.min(text.len());
        let before = &text[..start];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        LoadError {
            file: file.to_string(),
            line,
            column,
            span,
            kind,
            text: text.to_string(),
        }
    }

    /// The source line the error points at.
    pub fn source_line(&self) -> &str {
        self.text.lines().nth(self.line - 1).unwrap_or("")
    }
}
