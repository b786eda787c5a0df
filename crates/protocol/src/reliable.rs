//! Reliable, ordered, exactly-once delivery of host → MCU commands, sans-IO.
//!
//! Owns the host's [`Sender`] (bounded window of stored frames, cumulative
//! acks, go-back-N retransmission on timeout or NAK, RFC 6298 retransmission
//! timer) and the MCU's [`Receiver`] (in-order acceptance, duplicate discard,
//! one NAK per resynchronisation). Neither reads a clock: every call takes
//! `now` in microseconds, so tests drive them with invented times. MCU →
//! host traffic is best-effort (as in Klipper, notes-link.md §2): telemetry
//! is periodic, so a lost one is replaced by the next.

use crate::Seq;
use crate::frame::{FrameError, MAX_FRAME, encode_frame};
use crate::msg::Msg;

/// A time in microseconds on the sender's clock (any epoch).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default, Hash)]
pub struct Micros(pub u64);

impl Micros {
    /// `self − earlier`, zero if `earlier` is later.
    pub fn since(self, earlier: Micros) -> u64 {
        self.0.saturating_sub(earlier.0)
    }
}

/// RFC 6298 bounds: Klipper's 25 ms floor; a ceiling far below the MCU's
/// queue depth would be pointless, far above it only delays the watchdog.
pub const RTO_MIN_US: u64 = 25_000;
/// Upper bound of the retransmission timeout.
pub const RTO_MAX_US: u64 = 1_000_000;
const RTO_INITIAL_US: u64 = 100_000;

/// Why a message could not be queued for sending.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SendError {
    /// The window is full; wait for acks.
    #[error("send window full")]
    WindowFull,
    /// MCU → host messages are never sent reliably.
    #[error("message type 0x{0:02x} is not a host command")]
    NotACommand(u8),
    /// Encoding failed.
    #[error(transparent)]
    Frame(#[from] FrameError),
}

#[derive(Clone, Copy)]
struct Slot {
    bytes: [u8; MAX_FRAME],
    len: usize,
    sent_at: Micros,
    transmissions: u32,
}

const EMPTY: Slot = Slot {
    bytes: [0; MAX_FRAME],
    len: 0,
    sent_at: Micros(0),
    transmissions: 0,
};

/// Counters for diagnostics and tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SenderStats {
    /// Frames sent for the first time.
    pub sent: u64,
    /// Frames sent again.
    pub retransmitted: u64,
    /// Retransmission timer expiries.
    pub timeouts: u64,
    /// NAKs acted upon.
    pub naks: u64,
    /// Frames acknowledged.
    pub acked: u64,
}

/// Host side: at most `W` (≤ 127) frames in flight, each stored until acked.
pub struct Sender<const W: usize> {
    slots: [Slot; W],
    /// Oldest unacknowledged sequence number.
    base: Seq,
    /// Next sequence number to assign.
    next: Seq,
    /// Next frame to (re)transmit; base ≤ cursor ≤ next.
    cursor: Seq,
    /// One past the highest frame ever transmitted; base ≤ sent_hi ≤ next.
    sent_hi: Seq,
    srtt_us: Option<u64>,
    rttvar_us: u64,
    rto_us: u64,
    stats: SenderStats,
}

impl<const W: usize> Default for Sender<W> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const W: usize> Sender<W> {
    const WINDOW_OK: () = assert!(
        W > 0 && W < 128,
        "window must be 1..=127 (half the sequence space)"
    );

    /// A sender whose first frame gets seq 0.
    pub fn new() -> Self {
        let () = Self::WINDOW_OK;
        Sender {
            slots: [EMPTY; W],
            base: Seq(0),
            next: Seq(0),
            cursor: Seq(0),
            sent_hi: Seq(0),
            srtt_us: None,
            rttvar_us: 0,
            rto_us: RTO_INITIAL_US,
            stats: SenderStats::default(),
        }
    }

    /// Frames queued or sent and not yet acknowledged.
    pub fn in_flight(&self) -> usize {
        self.next.since(self.base) as usize
    }

    /// True when `push` would succeed.
    pub fn has_room(&self) -> bool {
        self.in_flight() < W
    }

    /// Current retransmission timeout, µs.
    pub fn rto_us(&self) -> u64 {
        self.rto_us
    }

    /// Counters.
    pub fn stats(&self) -> SenderStats {
        self.stats
    }

    /// Encodes `msg` under the next sequence number; it goes out on a later
    /// `poll_transmit`.
    pub fn push(&mut self, msg: &Msg) -> Result<Seq, SendError> {
        if msg.is_from_mcu() {
            return Err(SendError::NotACommand(msg.type_id()));
        }
        if !self.has_room() {
            return Err(SendError::WindowFull);
        }
        let seq = self.next;
        let slot = &mut self.slots[seq.0 as usize % W];
        slot.len = encode_frame(seq, msg, &mut slot.bytes)?.len();
        slot.transmissions = 0;
        self.next = seq.next();
        Ok(seq)
    }

    /// The next frame to write to the link, if any: first a retransmission
    /// if the oldest frame timed out (go-back-N, RTO doubles: RFC 6298 §5.5),
    /// else the next unsent frame.
    pub fn poll_transmit(&mut self, now: Micros) -> Option<&[u8]> {
        if self.in_flight() > 0 && self.cursor != self.base {
            let oldest = &self.slots[self.base.0 as usize % W];
            if now.since(oldest.sent_at) >= self.rto_us {
                self.stats.timeouts += 1;
                self.rto_us = (self.rto_us * 2).min(RTO_MAX_US);
                self.cursor = self.base;
            }
        }
        if self.cursor == self.next {
            return None;
        }
        let slot = &mut self.slots[self.cursor.0 as usize % W];
        if slot.transmissions == 0 {
            self.stats.sent += 1;
        } else {
            self.stats.retransmitted += 1;
        }
        slot.transmissions += 1;
        slot.sent_at = now;
        self.cursor = self.cursor.next();
        if self.cursor.since(self.base) > self.sent_hi.since(self.base) {
            self.sent_hi = self.cursor;
        }
        Some(&slot.bytes[..slot.len])
    }

    /// Handles a cumulative ack: every frame before `next_expected` arrived.
    /// Acks outside the window (stale or bogus) are ignored.
    pub fn on_ack(&mut self, next_expected: Seq, now: Micros) {
        let acked = next_expected.since(self.base) as usize;
        if acked == 0 || acked > self.sent_hi.since(self.base) as usize {
            return;
        }
        // Karn's rule: time only frames sent once.
        let newest = &self.slots[next_expected.0.wrapping_sub(1) as usize % W];
        if newest.transmissions == 1 {
            self.rtt_sample(now.since(newest.sent_at));
        } else if let Some(srtt) = self.srtt_us {
            self.rto_us = (srtt + (4 * self.rttvar_us).max(1000)).clamp(RTO_MIN_US, RTO_MAX_US);
        }
        self.stats.acked += acked as u64;
        self.base = next_expected;
        if self.cursor.since(self.base) > self.next.since(self.base) {
            self.cursor = self.base; // cursor was behind the new base
        }
    }

    /// Handles a NAK: acks what it acknowledges, then resends from the
    /// oldest unacknowledged frame, unless that frame was (re)sent so
    /// recently that the NAK predates it (avoids retransmission storms).
    pub fn on_nak(&mut self, next_expected: Seq, now: Micros) {
        self.on_ack(next_expected, now);
        if self.in_flight() == 0 || self.cursor == self.base {
            return;
        }
        let oldest = &self.slots[self.base.0 as usize % W];
        let guard = self.srtt_us.unwrap_or(0);
        if oldest.transmissions > 1 && now.since(oldest.sent_at) < guard {
            return;
        }
        self.stats.naks += 1;
        self.cursor = self.base;
    }

    /// RFC 6298 §2: srtt ← 7/8 srtt + 1/8 r; rttvar ← 3/4 rttvar + 1/4 |srtt − r|.
    fn rtt_sample(&mut self, r: u64) {
        let srtt = match self.srtt_us {
            None => {
                self.rttvar_us = r / 2;
                r
            }
            Some(s) => {
                self.rttvar_us = (3 * self.rttvar_us + s.abs_diff(r)) / 4;
                (7 * s + r) / 8
            }
        };
        self.srtt_us = Some(srtt);
        // rto = srtt + max(G, 4·rttvar), clock granularity G = 1 ms.
        self.rto_us = (srtt + (4 * self.rttvar_us).max(1000)).clamp(RTO_MIN_US, RTO_MAX_US);
    }
}

/// What the MCU should do with a received, CRC-checked command frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The expected frame: execute it, then call [`Receiver::accept`] (or not,
    /// to refuse it for now; the host will resend it).
    Deliver,
    /// Already executed: discard, re-send the ack.
    Duplicate,
    /// A gap before it (a frame was lost): discard; `nak` says whether to
    /// send a NAK (only the first time since the last good frame).
    OutOfOrder {
        /// Send a NAK.
        nak: bool,
    },
}

/// MCU side: accepts host frames strictly in order.
#[derive(Debug, Clone, Default)]
pub struct Receiver {
    expected: Seq,
    nak_sent: bool,
}

impl Receiver {
    /// A receiver expecting seq 0.
    pub const fn new() -> Self {
        Receiver {
            expected: Seq(0),
            nak_sent: false,
        }
    }

    /// The next sequence number expected: the value for every MCU frame's seq byte.
    pub fn expected(&self) -> Seq {
        self.expected
    }

    /// Classifies a good frame with sequence number `seq`. `Identify` restarts
    /// numbering (a new host session), so it is always delivered.
    pub fn classify(&mut self, seq: Seq, msg: &Msg) -> Verdict {
        if matches!(msg, Msg::Identify) {
            self.expected = seq;
        }
        let ahead = seq.since(self.expected);
        if ahead == 0 {
            Verdict::Deliver
        } else if ahead >= 128 {
            Verdict::Duplicate
        } else {
            let nak = !self.nak_sent;
            self.nak_sent = true;
            Verdict::OutOfOrder { nak }
        }
    }

    /// Marks the delivered frame executed.
    pub fn accept(&mut self) {
        self.expected = self.expected.next();
        self.nak_sent = false;
    }

    /// A corrupt frame was seen: whether to send a NAK (once per resync).
    pub fn on_corrupt(&mut self) -> bool {
        let nak = !self.nak_sent;
        self.nak_sent = true;
        nak
    }
}
