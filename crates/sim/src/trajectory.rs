//! Hand-made joint trajectories for tests and benchmarks (the planner is a
//! separate crate; `sim` must not depend on it), and the distance of a
//! measured joint position from such a path.
//!
//! Owns [`CosineMoves`]: every axis runs q_i(t) = q0_i + A_i·(1 − cos(2π t/P_i))/2
//! with P_i = duration/k_i, so each axis starts and ends at rest; sampled
//! exactly at the knots into cubic Hermite segments (position and velocity
//! rounded to counts and counts/s).

use protocol::{Knot, PerAxis, Segment};

use crate::config::SimConfig;

/// A smooth periodic move of every axis.
#[derive(Debug, Clone, PartialEq)]
pub struct CosineMoves {
    /// Start positions, mm.
    pub start_mm: Vec<f64>,
    /// Stroke per axis, mm.
    pub amplitude_mm: Vec<f64>,
    /// Whole cycles per axis over the duration.
    pub cycles: Vec<u32>,
    /// Duration, s.
    pub duration_s: f64,
}

impl CosineMoves {
    /// Every configured axis from its start position, stroke `amplitude_mm`
    /// scaled per axis (1, 0.9, 0.8, …) and 1, 2, 1, 2, … cycles.
    pub fn new(cfg: &SimConfig, amplitude_mm: f64, duration_s: f64) -> Self {
        let n = cfg.axes;
        CosineMoves {
            start_mm: cfg.start_mm[..n].to_vec(),
            amplitude_mm: (0..n)
                .map(|i| amplitude_mm * (1.0 - 0.1 * i as f64))
                .collect(),
            cycles: (0..n).map(|i| 1 + (i as u32 % 2)).collect(),
            duration_s,
        }
    }

    /// The same strokes with `base`·(1, 2, 1, 2, …) cycles.
    pub fn with_cycles(mut self, base: u32) -> Self {
        for (i, c) in self.cycles.iter_mut().enumerate() {
            *c = base * (1 + (i as u32 % 2));
        }
        self
    }

    /// Position of `axis` at `t` (clamped to the duration), mm.
    pub fn position_mm(&self, axis: usize, t: f64) -> f64 {
        let t = t.clamp(0.0, self.duration_s);
        let w = std::f64::consts::TAU * self.cycles[axis] as f64 / self.duration_s;
        self.start_mm[axis] + self.amplitude_mm[axis] * (1.0 - (w * t).cos()) / 2.0
    }

    /// Velocity of `axis` at `t`, mm/s.
    pub fn velocity_mm_s(&self, axis: usize, t: f64) -> f64 {
        let w = std::f64::consts::TAU * self.cycles[axis] as f64 / self.duration_s;
        self.amplitude_mm[axis] * w * (w * t).sin() / 2.0
    }

    /// Largest axis speed, mm/s.
    pub fn peak_speed_mm_s(&self) -> f64 {
        (0..self.start_mm.len())
            .map(|i| {
                self.amplitude_mm[i].abs() * std::f64::consts::PI * self.cycles[i] as f64
                    / self.duration_s
            })
            .fold(0.0, f64::max)
    }

    /// Segments of `segment_us` each (the last one flagged END), in the
    /// simulator's ticks (µs) and counts.
    pub fn segments(&self, cfg: &SimConfig, segment_us: u32) -> Vec<Segment> {
        let n = self.segment_count(segment_us);
        (1..=n).map(|k| self.segment(cfg, segment_us, k)).collect()
    }

    /// Number of segments of `segment_us` in the move.
    pub fn segment_count(&self, segment_us: u32) -> u32 {
        (self.duration_s * 1e6 / segment_us as f64).round() as u32
    }

    /// Segment `k` (1-based) of `segment_us`.
    pub fn segment(&self, cfg: &SimConfig, segment_us: u32, k: u32) -> Segment {
        let n = self.segment_count(segment_us);
        let cpm = cfg.counts_per_mm();
        let t = k as f64 * segment_us as f64 * 1e-6;
        let knots: Vec<Knot> = (0..self.start_mm.len())
            .map(|i| {
                let v = if k == n {
                    0.0
                } else {
                    self.velocity_mm_s(i, t)
                };
                Knot {
                    pos: (self.position_mm(i, t) * cpm).round() as i32,
                    vel: (v * cpm).round() as i32,
                }
            })
            .collect();
        Segment {
            start: (k - 1).wrapping_mul(segment_us), // τ wraps like the MCU clock
            duration: segment_us,
            flags: if k == n { Segment::END } else { 0 },
            end: PerAxis::from_slice(&knots),
        }
    }

    /// Euclidean joint-space distance (mm) from `q_mm` to the path, searched
    /// over trajectory time within ±`window_s` of `t_guess` (1 µs grid,
    /// then the best sample refined by golden-section search).
    pub fn distance_to_path_mm(&self, q_mm: &[f64], t_guess: f64, window_s: f64) -> f64 {
        let d = |t: f64| -> f64 {
            q_mm.iter()
                .enumerate()
                .map(|(i, q)| (q - self.position_mm(i, t)).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let (lo, hi) = (
            (t_guess - window_s).max(0.0),
            (t_guess + window_s).min(self.duration_s),
        );
        let steps = ((hi - lo) / 1e-5).ceil().max(1.0) as usize;
        let (mut best_t, mut best) = (lo, d(lo));
        for k in 0..=steps {
            let t = lo + (hi - lo) * k as f64 / steps as f64;
            let v = d(t);
            if v < best {
                (best_t, best) = (t, v);
            }
        }
        let (mut a, mut b) = ((best_t - 1e-5).max(lo), (best_t + 1e-5).min(hi));
        let g = 0.618_033_988_749_895;
        for _ in 0..40 {
            let (c, e) = (b - g * (b - a), a + g * (b - a));
            if d(c) < d(e) { b = e } else { a = c }
        }
        best.min(d((a + b) / 2.0))
    }
}
