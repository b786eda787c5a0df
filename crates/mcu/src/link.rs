//! The MCU side of the link: bytes from the host in, acks and telemetry out.
//!
//! Owns the receive accumulator, the in-order [`protocol::Receiver`], the
//! transmit byte ring and the reply policy (protocol.md §3): a delivered
//! command is executed and acknowledged (one cumulative `Ack` per poll, or
//! carried by any reply frame's seq byte); duplicates are re-acked; gaps and
//! corrupt frames get one `Nak`; a segment that finds the queue full is left
//! unacknowledged so the host resends it later. Every valid frame feeds the
//! link watchdog. Runs in the main loop, never in the servo interrupt.

use protocol::{Accumulator, Feed, MAX_FRAME, Msg, Receiver, Seq, Verdict, encode_frame};

use crate::core::{Core, Handled};
use crate::hal::Serial;

const TX_CAP: usize = 1024;

/// Counters for diagnostics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Frames that failed CRC, stuffing or length checks.
    pub corrupt: u32,
    /// Duplicates discarded.
    pub duplicates: u32,
    /// Frames discarded for arriving after a gap.
    pub out_of_order: u32,
    /// Outgoing frames dropped because the transmit ring was full.
    pub tx_dropped: u32,
}

/// Link state of one MCU.
pub struct McuLink {
    acc: Accumulator,
    rx: Receiver,
    tx: [u8; TX_CAP],
    tx_head: usize,
    tx_len: usize,
    ack_due: bool,
    stats: LinkStats,
}

impl Default for McuLink {
    fn default() -> Self {
        Self::new()
    }
}

impl McuLink {
    /// A link expecting host seq 0.
    pub const fn new() -> Self {
        McuLink {
            acc: Accumulator::new(),
            rx: Receiver::new(),
            tx: [0; TX_CAP],
            tx_head: 0,
            tx_len: 0,
            ack_due: false,
            stats: LinkStats {
                corrupt: 0,
                duplicates: 0,
                out_of_order: 0,
                tx_dropped: 0,
            },
        }
    }

    /// Counters.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// Reads what the serial port has, executes commands on `core`, queues
    /// replies and telemetry, and writes what the port takes. `now`: clock ticks.
    pub fn poll<S: Serial>(&mut self, core: &mut Core, serial: &mut S, now: u32) {
        let mut buf = [0u8; 64];
        loop {
            let n = serial.read(&mut buf);
            if n == 0 {
                break;
            }
            let mut input = &buf[..n];
            loop {
                match self.acc.feed(input) {
                    Feed::Pending => break,
                    Feed::Frame { seq, msg, rest } => {
                        input = rest;
                        core.link_alive(now);
                        self.on_frame(core, seq, &msg, now);
                    }
                    Feed::Dropped { rest, .. } => {
                        input = rest;
                        self.stats.corrupt += 1;
                        if self.rx.on_corrupt() {
                            self.send(&Msg::Nak);
                        }
                    }
                }
            }
        }
        if let Some(t) = core.take_telemetry() {
            self.send(&Msg::Telemetry(t));
        }
        if self.ack_due {
            self.send(&Msg::Ack);
        }
        self.flush(serial);
    }

    fn on_frame(&mut self, core: &mut Core, seq: Seq, msg: &Msg, now: u32) {
        match self.rx.classify(seq, msg) {
            Verdict::Deliver => match core.handle(msg, now) {
                Handled::Busy => {}
                Handled::Done => {
                    self.rx.accept();
                    self.ack_due = true;
                    if matches!(msg, Msg::Identify) {
                        self.send(&Msg::Identity(core.identity()));
                    }
                }
                Handled::Rejected(reason) => {
                    self.rx.accept();
                    self.send(&Msg::Rejected { seq: seq.0, reason });
                }
            },
            Verdict::Duplicate => {
                self.stats.duplicates += 1;
                self.ack_due = true;
            }
            Verdict::OutOfOrder { nak } => {
                self.stats.out_of_order += 1;
                if nak {
                    self.send(&Msg::Nak);
                }
            }
        }
    }

    /// Encodes a reply; its seq byte is the cumulative ack. Dropped if the
    /// ring is full (MCU → host is best-effort).
    fn send(&mut self, msg: &Msg) {
        let mut frame = [0u8; MAX_FRAME];
        let Ok(bytes) = encode_frame(self.rx.expected(), msg, &mut frame) else {
            return;
        };
        if TX_CAP - self.tx_len < bytes.len() {
            self.stats.tx_dropped += 1;
            return;
        }
        for &b in bytes {
            self.tx[(self.tx_head + self.tx_len) % TX_CAP] = b;
            self.tx_len += 1;
        }
        self.ack_due = false;
    }

    fn flush<S: Serial>(&mut self, serial: &mut S) {
        while self.tx_len > 0 {
            let run = self.tx_len.min(TX_CAP - self.tx_head);
            let n = serial.write(&self.tx[self.tx_head..self.tx_head + run]);
            self.tx_head = (self.tx_head + n) % TX_CAP;
            self.tx_len -= n;
            if n < run {
                break;
            }
        }
    }
}
