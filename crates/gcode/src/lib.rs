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
//! does not implement (probing, threading, lathe cycles, splines,
//! remapping…) is an `unsupported: …` error, never skipped. Cutter radius
//! compensation (G41/G42 with a radius) holds each move back until the next
//! is known, as LinuxCNC does (`interp::comp`); at most a few moves are held. To find every error before moving, run the iterator to the end
//! first ([`check`]).
//!
//! Rejected alternatives: an AST for the whole program (memory grows with the
//! program, and RS274 semantics are defined line by line, with expressions
//! evaluated when their line is read, so an AST would have to be re-evaluated
//! anyway); an existing G-code crate (none has the LinuxCNC dialect:
//! parameters, expressions, O-words, f64, spans).
//!
//! Each motion also carries its [`ProgramCoords`](canon::ProgramCoords): the
//! same end point in the program's frame and units, exactly as computed, so a
//! transcript never suffers a mm round trip in its last printed digit.
//!
//! Where LinuxCNC's behaviour is a quirk rather than geometry, this crate
//! follows it and says so at the spot (G10 L2 on the active system leaves
//! G92 out of the rotation; a tool change re-reads the position from the canon
//! layer, dropping the G43 shift of that block; G98 approaches the first hole
//! of a cycle run at the initial level). One exception: G84 in G18/G19, where
//! LinuxCNC feeds along permuted axes; we tap along the plane normal.
//! Where 2.9 and 2.10 differ, [`Compat`] selects the transcript (2.10 default).
//!
//! Safety limits a controller wants and LinuxCNC lacks: [`Setup::line_limit`]
//! ends endless O-word loops; canned cycles accept at most 10 000 repeats
//! per block (a block's output is queued whole).
//!
//! Tests: unit tests per module; `tests/canon.rs` pins golden transcripts of
//! `tests/data/canon/*.ngc` (checked against `rs274`); `tests/conformance.rs`
//! runs LinuxCNC's `tests/interp` cases from `../shared/corpus/TESTS.tsv`;
//! `tests/corpus.rs` runs every corpus program; `tests/oracle.rs` compares
//! with LinuxCNC 2.9's `rs274` (installed by `ci-setup.sh`) on the corpus and
//! on generated programs; `fuzz/` is a cargo-fuzz target; `benches/` measures
//! throughput.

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
