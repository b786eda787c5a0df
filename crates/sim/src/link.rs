//! The in-process byte link, one [`Pipe`] per direction, with seeded fault
//! injection: bit errors, dropped, duplicated and delayed frames, disconnect.
//!
//! Owns byte transport and its faults only. Faults act per frame (bytes up
//! to a 0x00 delimiter) except bit errors, which hit any bit, delimiters
//! included, at the configured rate (a geometric gap between errors, so
//! the cost is per error, not per bit). A delayed frame can overtake others
//! (reordering), as on a USB hub under load.

use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What goes wrong on a link direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkFaults {
    /// Probability that any one bit is flipped.
    pub bit_error_rate: f64,
    /// Probability that a frame is lost.
    pub drop: f64,
    /// Probability that a frame arrives twice.
    pub duplicate: f64,
    /// Probability that a frame is delayed by `delay_us`.
    pub delay: f64,
    /// Extra latency of a delayed frame, µs.
    pub delay_us: u64,
    /// The cable is pulled: nothing passes.
    pub disconnected: bool,
}

impl LinkFaults {
    /// A perfect link.
    pub const NONE: LinkFaults = LinkFaults {
        bit_error_rate: 0.0,
        drop: 0.0,
        duplicate: 0.0,
        delay: 0.0,
        delay_us: 0,
        disconnected: false,
    };
    /// With bit-error rate `p`.
    pub fn bit_error_rate(self, p: f64) -> Self {
        LinkFaults {
            bit_error_rate: p,
            ..self
        }
    }
    /// With frame-drop probability `p`.
    pub fn drop(self, p: f64) -> Self {
        LinkFaults { drop: p, ..self }
    }
    /// With frame-duplication probability `p`.
    pub fn duplicate(self, p: f64) -> Self {
        LinkFaults {
            duplicate: p,
            ..self
        }
    }
    /// With probability `p` of an extra `us` of delay.
    pub fn delay(self, p: f64, us: u64) -> Self {
        LinkFaults {
            delay: p,
            delay_us: us,
            ..self
        }
    }
}

/// Counters of one direction.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PipeStats {
    /// Frames written.
    pub frames: u64,
    /// Frames dropped (including by disconnect).
    pub dropped: u64,
    /// Frames duplicated.
    pub duplicated: u64,
    /// Frames delayed.
    pub delayed: u64,
    /// Bits flipped.
    pub bits_flipped: u64,
}

/// One direction of the link.
pub struct Pipe {
    faults: LinkFaults,
    latency_us: u64,
    partial: Vec<u8>,
    in_flight: VecDeque<(u64, Vec<u8>)>,
    ready: VecDeque<u8>,
    rng: ChaCha8Rng,
    bits_to_error: u64,
    stats: PipeStats,
}

impl Pipe {
    /// A pipe with fixed `latency_us`, faults and seed.
    pub fn new(faults: LinkFaults, latency_us: u64, seed: u64) -> Self {
        let mut p = Pipe {
            faults,
            latency_us,
            partial: Vec::with_capacity(256),
            in_flight: VecDeque::new(),
            ready: VecDeque::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            bits_to_error: u64::MAX,
            stats: PipeStats::default(),
        };
        p.draw_gap();
        p
    }

    /// Changes the faults from now on (a disconnect also loses frames in flight).
    pub fn set_faults(&mut self, faults: LinkFaults) {
        if faults.disconnected && !self.faults.disconnected {
            self.stats.dropped += self.in_flight.len() as u64;
            self.in_flight.clear();
            self.partial.clear();
        }
        let ber_changed = faults.bit_error_rate != self.faults.bit_error_rate;
        self.faults = faults;
        if ber_changed {
            self.draw_gap();
        }
    }

    /// Current faults.
    pub fn faults(&self) -> LinkFaults {
        self.faults
    }

    /// Counters.
    pub fn stats(&self) -> PipeStats {
        self.stats
    }

    /// Bits until the next error: geometric with parameter `bit_error_rate`.
    fn draw_gap(&mut self) {
        let p = self.faults.bit_error_rate;
        self.bits_to_error = if p <= 0.0 {
            u64::MAX
        } else {
            let u: f64 = self.rng.random::<f64>().max(f64::MIN_POSITIVE);
            (u.ln() / (1.0 - p).ln()).floor().min(1e18) as u64
        };
    }

    /// Sends `bytes` at time `now` (µs).
    pub fn write(&mut self, bytes: &[u8], now: u64) {
        if self.faults.disconnected {
            return;
        }
        for &b in bytes {
            self.partial.push(b);
            if b == 0 {
                let frame = std::mem::take(&mut self.partial);
                self.dispatch(frame, now);
            }
        }
    }

    fn dispatch(&mut self, mut frame: Vec<u8>, now: u64) {
        self.stats.frames += 1;
        let f = self.faults;
        if f.drop > 0.0 && self.rng.random::<f64>() < f.drop {
            self.stats.dropped += 1;
            return;
        }
        let bits = frame.len() as u64 * 8;
        let mut at = 0u64;
        while self.bits_to_error < bits - at {
            at += self.bits_to_error;
            frame[(at / 8) as usize] ^= 1 << (at % 8);
            self.stats.bits_flipped += 1;
            at += 1;
            self.draw_gap();
        }
        self.bits_to_error -= bits - at;
        let mut t = now + self.latency_us;
        if f.delay > 0.0 && self.rng.random::<f64>() < f.delay {
            t += f.delay_us;
            self.stats.delayed += 1;
        }
        if f.duplicate > 0.0 && self.rng.random::<f64>() < f.duplicate {
            self.stats.duplicated += 1;
            self.schedule(t, frame.clone());
        }
        self.schedule(t, frame);
    }

    fn schedule(&mut self, t: u64, frame: Vec<u8>) {
        let i = self
            .in_flight
            .iter()
            .rposition(|(u, _)| *u <= t)
            .map_or(0, |i| i + 1);
        self.in_flight.insert(i, (t, frame));
    }

    /// Moves frames due by `now` to the receive buffer.
    pub fn deliver(&mut self, now: u64) {
        while let Some((t, _)) = self.in_flight.front() {
            if *t > now {
                break;
            }
            if let Some((_, f)) = self.in_flight.pop_front() {
                self.ready.extend(f);
            }
        }
    }

    /// Bytes ready to read.
    pub fn available(&self) -> usize {
        self.ready.len()
    }

    /// Reads received bytes into `buf`.
    pub fn read(&mut self, buf: &mut [u8]) -> usize {
        let n = buf.len().min(self.ready.len());
        for (d, s) in buf.iter_mut().zip(self.ready.drain(..n)) {
            *d = s;
        }
        n
    }
}
