//! The wire protocol between the Hexaglide host and its motion MCU: the only
//! code the two share (`no_std`, no allocator; `docs/protocol.md` is the spec).
//!
//! Owns byte stuffing ([`cobs`]), frames (version, sequence number, type,
//! length, CRC-32: [`frame`]), the message set ([`msg`]), the receive-side
//! frame [`accumulator`] and the host's reliable-delivery state machine
//! ([`reliable`]: ack, retransmit on timeout or NAK, bounded window,
//! duplicate discard), driven by explicit time arguments so it is testable
//! without a clock. Does not know serial ports, threads or the MCU's control
//! law.
//!
//! Decision: fixed-width little-endian fields written by hand (`wire`).
//! Rejected: postcard's varint serde encoding, because the spec must show
//! exact bytes that do not depend on values and a segment frame's size must
//! be bounded by its axis count alone (the MCU sizes its buffers from it).
//! CRC-32 rather than Klipper's CRC-16: a 6-axis segment frame is ~70 bytes
//! (notes-link.md §6 suggests CRC-32 past ~64 B), and at BER 1e-4 about one
//! frame in 20 is corrupted, so a 2^-16 miss rate would let corrupt frames
//! through in a long job.
//! Tests: `tests/wire.rs` (exact bytes of every message, the spec's examples),
//! `tests/accumulator.rs`, `tests/reliable.rs`; fuzz target in `fuzz/`.
#![no_std]

pub mod accumulator;
pub mod cobs;
pub mod frame;
pub mod msg;
pub mod reliable;
mod wire;

pub use accumulator::{Accumulator, Feed};
pub use frame::{
    FrameError, MAX_FRAME, MAX_PAYLOAD, MAX_RAW, PROTOCOL_VERSION, decode_frame, encode_frame,
};
pub use msg::{
    AxisConfig, AxisTelemetry, Config, Fault, Identity, Knot, MAX_AXES, Msg, Param, PerAxis,
    RejectReason, Segment, State, Telemetry,
};
pub use reliable::{Micros, Receiver, Sender, Verdict};

/// A frame's sequence number. Host → MCU: the command's number. MCU → host:
/// the next host sequence number the MCU expects (a cumulative ack).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Seq(pub u8);

impl Seq {
    /// The following sequence number (wraps at 256).
    pub fn next(self) -> Seq {
        Seq(self.0.wrapping_add(1))
    }
    /// `self − other` modulo 256: how far `self` is ahead of `other`.
    pub fn since(self, other: Seq) -> u8 {
        self.0.wrapping_sub(other.0)
    }
}
