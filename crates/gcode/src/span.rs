//! Source positions: where in which file a block, word or error came from.
//!
//! Spans are plain data (byte range, 1-based line and column) so that the
//! binary can render them with any diagnostics library; this crate knows none.

/// Which source a span points into: 0 is the main program, higher numbers are
/// external subroutine files in the order they were opened (see [`crate::Interpreter::file_name`]).
pub type FileId = u16;

/// A byte range in one source file, with its 1-based line and column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct Span {
    /// Source file the range is in.
    pub file: FileId,
    /// Byte offset of the first byte.
    pub start: usize,
    /// Byte length (0 for a point).
    pub len: usize,
    /// 1-based line number.
    pub line: u32,
    /// 1-based column (in bytes) of `start` within its line.
    pub col: u32,
}
