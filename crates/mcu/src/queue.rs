//! The segment queue and cubic Hermite interpolation of the executing segment.
//!
//! Owns continuity checks on queued segments (start stamp, soft limits) and
//! the segment polynomial. For a segment of duration T seconds from knot
//! (p0, v0) to (p1, v1), with u = τ/T ∈ [0, 1] and Δ = p1 − p0:
//! p(u) = p0 + c1·u + c2·u² + c3·u³, c1 = T·v0, c2 = 3Δ − 2T·v0 − T·v1,
//! c3 = −2Δ + T·v0 + T·v1 (the Hermite basis h00, h10, h01, h11 expanded).
//! Offsets from p0 are f32 (a segment moves < 2²⁴ counts), positions i32.

use heapless::Deque;
use protocol::{Knot, MAX_AXES, Segment};

/// Segments the MCU can hold (at 1–4 ms per segment: 128–512 ms ahead).
pub const CAPACITY: usize = 128;

/// A queued segment (end knots only; the start is the previous end).
#[derive(Debug, Clone, Copy)]
pub struct Queued {
    /// Duration, ticks.
    pub duration: u32,
    /// END flag.
    pub end_of_job: bool,
    /// PAUSE flag: hold at its end until `Resume`.
    pub pause: bool,
    /// End knot per axis.
    pub end: [Knot; MAX_AXES],
}

/// Why a segment was not queued.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QueueError {
    /// Queue full (the link does not acknowledge it; the host resends).
    Full,
    /// `start` does not continue the queue.
    Gap,
    /// Zero duration or wrong axis count.
    Bad,
    /// An end position outside the soft limits.
    SoftLimit,
    /// A job's END segment is already queued.
    AfterEnd,
}

/// FIFO of segments plus their total duration.
pub struct SegmentQueue {
    q: Deque<Queued, CAPACITY>,
    next_start: u32,
    queued_ticks: u32,
    end_queued: bool,
}

impl Default for SegmentQueue {
    fn default() -> Self {
        Self::new()
    }
}

impl SegmentQueue {
    /// An empty queue for a new job (next start stamp 0).
    pub const fn new() -> Self {
        SegmentQueue {
            q: Deque::new(),
            next_start: 0,
            queued_ticks: 0,
            end_queued: false,
        }
    }
    /// Drop everything; the next job starts at τ = 0.
    pub fn clear(&mut self) {
        self.q.clear();
        self.next_start = 0;
        self.queued_ticks = 0;
        self.end_queued = false;
    }
    /// Segments queued (not counting the executing one).
    pub fn len(&self) -> usize {
        self.q.len()
    }
    /// True if none queued.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
    /// True if no more can be queued.
    pub fn is_full(&self) -> bool {
        self.q.is_full()
    }
    /// Sum of queued durations, ticks.
    pub fn queued_ticks(&self) -> u32 {
        self.queued_ticks
    }
    /// The job's END segment has been queued (maybe executed already).
    pub fn end_queued(&self) -> bool {
        self.end_queued
    }
    /// Appends `seg` after checks; `axes` in use, soft limits per axis.
    pub fn push(
        &mut self,
        seg: &Segment,
        axes: usize,
        limits: &[(i32, i32)],
    ) -> Result<(), QueueError> {
        if self.end_queued {
            return Err(QueueError::AfterEnd);
        }
        if seg.duration == 0 || seg.end.len() != axes {
            return Err(QueueError::Bad);
        }
        if seg.start != self.next_start {
            return Err(QueueError::Gap);
        }
        if seg
            .end
            .as_slice()
            .iter()
            .zip(limits)
            .any(|(k, &(lo, hi))| k.pos < lo || k.pos > hi)
        {
            return Err(QueueError::SoftLimit);
        }
        if self.q.is_full() {
            return Err(QueueError::Full);
        }
        let mut end = [Knot::default(); MAX_AXES];
        end[..axes].copy_from_slice(seg.end.as_slice());
        let end_of_job = seg.flags & Segment::END != 0;
        let queued = Queued {
            duration: seg.duration,
            end_of_job,
            pause: seg.flags & Segment::PAUSE != 0,
            end,
        };
        self.q.push_back(queued).map_err(|_| QueueError::Full)?;
        self.next_start = seg.start.wrapping_add(seg.duration);
        self.queued_ticks = self.queued_ticks.saturating_add(seg.duration);
        self.end_queued = end_of_job;
        Ok(())
    }
    /// Takes the oldest segment.
    pub fn pop(&mut self) -> Option<Queued> {
        let s = self.q.pop_front()?;
        self.queued_ticks = self.queued_ticks.saturating_sub(s.duration); // the sum saturates on absurd durations
        Some(s)
    }
}

/// Polynomial of one axis on the executing segment.
#[derive(Debug, Clone, Copy, Default)]
pub struct Cubic {
    /// Start position, counts.
    pub p0: i32,
    c1: f32,
    c2: f32,
    c3: f32,
}

impl Cubic {
    /// The Hermite cubic from `a` to `b` over `t` seconds.
    pub fn hermite(a: Knot, b: Knot, t: f32) -> Self {
        let d = b.pos.wrapping_sub(a.pos) as f32;
        let (tv0, tv1) = (t * a.vel as f32, t * b.vel as f32);
        Cubic {
            p0: a.pos,
            c1: tv0,
            c2: 3.0 * d - 2.0 * tv0 - tv1,
            c3: -2.0 * d + tv0 + tv1,
        }
    }
    /// Offset from `p0` (counts), dp/du and d²p/du² at `u`.
    #[inline]
    pub fn eval(&self, u: f32) -> (f32, f32, f32) {
        let p = ((self.c3 * u + self.c2) * u + self.c1) * u;
        let dp = (3.0 * self.c3 * u + 2.0 * self.c2) * u + self.c1;
        let ddp = 6.0 * self.c3 * u + 2.0 * self.c2;
        (p, dp, ddp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::PerAxis;

    #[test]
    fn hermite_meets_its_knots() {
        let (a, b) = (
            Knot {
                pos: 100,
                vel: 5000,
            },
            Knot {
                pos: 150,
                vel: -2000,
            },
        );
        let c = Cubic::hermite(a, b, 0.004);
        let (p0, dp0, _) = c.eval(0.0);
        let (p1, dp1, _) = c.eval(1.0);
        assert_eq!((p0, c.p0), (0.0, 100));
        assert!((p1 - 50.0).abs() < 1e-4);
        assert!((dp0 / 0.004 - 5000.0).abs() < 1e-2);
        assert!((dp1 / 0.004 + 2000.0).abs() < 1e-2);
    }

    #[test]
    fn queue_refuses_gaps_limits_and_overflow() {
        let mut q = SegmentQueue::new();
        let lim = [(-10, 10)];
        let seg = |start, pos, flags| Segment {
            start,
            duration: 100,
            flags,
            end: PerAxis::from_slice(&[Knot { pos, vel: 0 }]),
        };
        assert_eq!(q.push(&seg(5, 0, 0), 1, &lim), Err(QueueError::Gap));
        assert_eq!(q.push(&seg(0, 11, 0), 1, &lim), Err(QueueError::SoftLimit));
        assert_eq!(q.push(&seg(0, 1, 0), 2, &lim), Err(QueueError::Bad));
        q.push(&seg(0, 1, 0), 1, &lim).unwrap();
        assert_eq!(
            q.push(&seg(0, 1, 0), 1, &lim),
            Err(QueueError::Gap),
            "a doubled segment"
        );
        for i in 1..CAPACITY as u32 {
            q.push(&seg(i * 100, 1, 0), 1, &lim).unwrap();
        }
        assert_eq!(
            q.push(&seg(CAPACITY as u32 * 100, 1, 0), 1, &lim),
            Err(QueueError::Full)
        );
        assert_eq!(q.queued_ticks(), 100 * CAPACITY as u32);
        q.pop().unwrap();
        q.push(&seg(CAPACITY as u32 * 100, 1, Segment::END), 1, &lim)
            .unwrap();
        assert!(q.end_queued());
        assert_eq!(
            q.push(&seg(CAPACITY as u32 * 100 + 100, 1, 0), 1, &lim),
            Err(QueueError::AfterEnd)
        );
    }
}
