//! RS274/NGC interpreter, LinuxCNC dialect: G-code text in, a stream of
//! canonical machine operations out.
//!
//! # Design
//! A program is read one line at a time (`source`), each line is cleaned and
//! parsed into a [`Block`](block::Block) with every expression already
//! evaluated (`parse`), and the block is executed by the modal interpreter
//! (`interp`), which queues [`Canon`] operations. [`Interpreter`] is an
//! `Iterator` over them: nothing is parsed ahead and nothing executed is kept,
//! so memory does not grow with program length; O-word loops and calls jump
//! back by byte offset in the text instead of keeping parsed bodies.
//!
//! Operations are in machine coordinates, millimetres and degrees, with work
//! offsets applied and the tool length offset carried separately (as
//! LinuxCNC's canon does). [`transcript`] maps them back to the exact text of
//! LinuxCNC's `rs274 -g`, which is how this crate is tested against LinuxCNC's
//! own suite and against `rs274` itself (differential testing).
//!
//! Errors are [`GcodeError`]s with a [`Span`] (file, byte range, line, column);
//! message texts are LinuxCNC's. Anything LinuxCNC accepts that this crate
//! does not implement (probing, threading, lathe cycles, splines, cutter
//! compensation with a radius, remapping…) is an `unsupported: …` error, never
//! skipped. To find every error before moving, run the iterator to the end
//! first ([`check`]).
//!
//! Rejected alternatives: an AST for the whole program (memory grows with the
//! program, and RS274 semantics are defined line by line, with expressions
//! evaluated when their line is read, so an AST would have to be re-evaluated
//! anyway); an existing G-code crate (none has the LinuxCNC dialect:
//! parameters, expressions, O-words, f64, spans).
//!
//! Tests: unit tests per module; `tests/conformance.rs` runs LinuxCNC's
//! `tests/interp` cases and the corpus from `../shared/corpus`;
//! `tests/oracle.rs` compares with `rs274` when installed.

// Axis loops index several parallel `[f64; 6]` arrays at once; an index
// reads better there than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod block;
pub mod canon;
pub mod error;
pub mod geometry;
mod interp;
pub mod params;
mod parse;
pub mod setup;
pub mod source;
pub mod span;
pub mod transcript;

pub use canon::{Canon, Op, Plane, Pose, Units};
pub use error::{ErrorKind, GcodeError};
pub use interp::Interpreter;
pub use setup::{Compat, Setup, Tool};
pub use span::Span;
pub use transcript::{Transcript, transcript};

/// Interprets a whole program without keeping its output; returns the number
/// of operations, or the first error. Run it before executing anything.
pub fn check(name: &str, src: &str, setup: &Setup) -> Result<usize, GcodeError> {
    let mut n = 0;
    for op in Interpreter::new(name, src, setup.clone()) {
        op?;
        n += 1;
    }
    Ok(n)
}
