//! Receive-side frame accumulator: bytes in, whole checked frames out.
//!
//! Owns delimiter search and resynchronisation. Garbage, truncated frames
//! and bit flips are normal input, so `feed` returns an outcome, never an
//! error and never panics (fuzzed by `fuzz/fuzz_targets/decode.rs`). After any
//! bad frame the next 0x00 delimiter restarts reception (COBS guarantees no
//! 0x00 inside a frame).

use crate::Seq;
use crate::frame::{FrameError, MAX_FRAME, decode_frame};
use crate::msg::Msg;

/// What one `feed` of received bytes produced.
#[derive(Debug, PartialEq)]
pub enum Feed<'a> {
    /// All bytes taken; no frame is complete yet.
    Pending,
    /// A whole, CRC-checked frame; `rest` is the input after it.
    Frame {
        /// Its sequence byte.
        seq: Seq,
        /// Its message.
        msg: Msg,
        /// Unconsumed input.
        rest: &'a [u8],
    },
    /// Bad CRC, bad stuffing or too long: dropped; `rest` is the input after it.
    Dropped {
        /// Why.
        why: FrameError,
        /// Unconsumed input.
        rest: &'a [u8],
    },
}

/// Collects bytes up to a delimiter in a fixed buffer of [`MAX_FRAME`] bytes.
#[derive(Debug, Clone)]
pub struct Accumulator {
    buf: [u8; MAX_FRAME],
    len: usize,
    overflow: bool,
}

impl Default for Accumulator {
    fn default() -> Self {
        Self::new()
    }
}

impl Accumulator {
    /// An empty accumulator.
    pub const fn new() -> Self {
        Accumulator {
            buf: [0; MAX_FRAME],
            len: 0,
            overflow: false,
        }
    }

    /// Bytes held of an incomplete frame.
    pub fn pending_len(&self) -> usize {
        self.len
    }

    /// Takes bytes until a frame ends (or the input does). Call again with
    /// `rest` until it returns `Pending`.
    pub fn feed<'a>(&mut self, input: &'a [u8]) -> Feed<'a> {
        let mut i = 0;
        while i < input.len() {
            let b = input[i];
            i += 1;
            if b != 0 {
                if self.len < self.buf.len() {
                    self.buf[self.len] = b;
                    self.len += 1;
                } else {
                    self.overflow = true;
                }
                continue;
            }
            // Delimiter: an empty frame (repeated 0x00) is just idle line.
            if self.len == 0 && !self.overflow {
                continue;
            }
            let rest = &input[i..];
            let result = if self.overflow {
                Err(FrameError::TooLong)
            } else {
                decode_frame(&self.buf[..self.len])
            };
            self.len = 0;
            self.overflow = false;
            return match result {
                Ok((seq, msg)) => Feed::Frame { seq, msg, rest },
                Err(why) => Feed::Dropped { why, rest },
            };
        }
        Feed::Pending
    }
}
