//! The jerk-limited profile: a moving average in time of the envelope's profile.
//!
//! Owns the raw profile s_r(t) (constant s̈ on each grid interval of the TOPP-RA solution, plus
//! a standstill of T at every stop) and its filtered version
//!
//!   s(t) = (1/T)·∫_{t−T}^{t} s_r(τ) dτ,  ṡ = (s_r(t) − s_r(t−T))/T,  s̈ = (ṡ_r(t) − ṡ_r(t−T))/T,
//!
//! so s⃛ = (s̈_r(t) − s̈_r(t−T))/T is bounded by the spread of s̈_r over T: with T = 2·A/J a
//! full swing −A…+A gives exactly J (FIR kinematic smoothing, Tajima & Sencer, IJMTM 2016;
//! Biagiotti & Melchiorri, "FIR filters for online trajectory planning with time- and
//! frequency-domain specifications", Control Eng. Practice 2012). The filtered s is a
//! reparameterisation of the same path, so the path is never left; a standstill of T in s_r at
//! every stop makes s reach the stop exactly with ṡ = 0. Averaging can lift ṡ above a dip of
//! the envelope; `planner.rs` checks the filtered profile and lowers the envelope there.
//!
//! The window may differ between stretches of the path between stops (`Raw::switch`): it
//! changes only at the end of a standstill at least as long as both windows, where raw and
//! filtered motion rest, so the filtered state is continuous there.
//!
//! Integrals are kept relative to a base (t_b, s_b) that moves with the window, so values stay
//! small and the filtered s keeps ~1e-12 mm precision on long programs.

use std::cell::Cell;

/// One piece of s_r: s = s0 + v0·τ + a·τ²/2 for τ ∈ [0, dt).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Piece {
    pub t0: f64,
    pub dt: f64,
    pub s0: f64,
    pub v0: f64,
    pub a: f64,
    /// ∫_{t_b}^{t0} (s_r − s_b) dτ.
    pub i0: f64,
}

/// The raw profile history and the filter.
#[derive(Debug)]
pub(crate) struct Raw {
    /// A `Vec`, not a `VecDeque`: `find` indexes it several times per knot, and the deque's
    /// wrapped indexing was half the cost of a lookup; `trim` drops the front once per window.
    pub pieces: Vec<Piece>,
    /// Filter window T (s) by default, and the longest.
    pub window: f64,
    t_b: f64,
    s_b: f64,
    /// End of the last piece.
    pub t_end: f64,
    pub s_end: f64,
    /// Where the last two `filtered` lookups (at t and t − T) found their pieces.
    hints: [Cell<usize>; 2],
    /// (time, window): from that time on the filter's window (each at the end of a standstill).
    switches: Vec<(f64, f64)>,
}

/// Filtered state at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct State {
    pub s: f64,
    pub v: f64,
    pub a: f64,
    /// s⃛ = (s̈_r(t) − s̈_r(t−T))/T.
    pub j: f64,
}

impl Raw {
    pub fn new(window: f64) -> Raw {
        Raw {
            pieces: Vec::new(),
            window,
            t_b: 0.0,
            s_b: 0.0,
            t_end: 0.0,
            s_end: 0.0,
            hints: [Cell::new(0), Cell::new(0)],
            switches: Vec::new(),
        }
    }

    /// From `t` on (the end of a standstill), the window is `w`; replaces later switches.
    pub fn switch(&mut self, t: f64, w: f64) {
        while self.switches.last().is_some_and(|s| s.0 >= t) {
            self.switches.pop();
        }
        if self.window_at(t) != w {
            self.switches.push((t, w));
        }
    }

    /// The filter's window at t.
    #[inline]
    pub fn window_at(&self, t: f64) -> f64 {
        match self.switches.last() {
            None => self.window,
            Some(l) if l.0 <= t => l.1,
            _ => {
                let k = self.switches.partition_point(|s| s.0 <= t);
                if k == 0 {
                    self.window
                } else {
                    self.switches[k - 1].1
                }
            }
        }
    }

    /// Appends a piece starting at the current end.
    pub fn push(&mut self, dt: f64, v0: f64, a: f64) {
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        let i0 = match self.pieces.last() {
            Some(p) => p.i0 + self.integral_in(p, p.dt),
            None => (self.s_end - self.s_b) * (self.t_end - self.t_b),
        };
        let p = Piece {
            t0: self.t_end,
            dt,
            s0: self.s_end,
            v0,
            a,
            i0,
        };
        self.t_end += dt;
        self.s_end = p.s0 + v0 * dt + 0.5 * a * dt * dt;
        self.pieces.push(p);
    }

    /// ∫_0^τ (s_r − s_b) over piece `p`.
    #[inline]
    fn integral_in(&self, p: &Piece, tau: f64) -> f64 {
        (p.s0 - self.s_b) * tau + p.v0 * tau * tau / 2.0 + p.a * tau * tau * tau / 6.0
    }

    /// Index of the piece containing t (clamped to the history): the last piece with t0 ≤ t.
    /// `hint` is where the previous query of the same caller ended; knots query increasing
    /// times, so the answer is almost always that piece or the next one (the binary search
    /// was 6 % of the planner's instructions).
    #[inline]
    fn find(&self, t: f64, hint: &Cell<usize>) -> Option<usize> {
        let n = self.pieces.len();
        if n == 0 {
            return None;
        }
        let h = hint.get();
        for i in h..(h + 3).min(n) {
            let starts = self.pieces[i].t0 <= t || i == 0;
            if starts && (i + 1 == n || self.pieces[i + 1].t0 > t) {
                hint.set(i);
                return Some(i);
            }
            if !starts {
                break;
            }
        }
        let i = self.pieces.partition_point(|p| p.t0 <= t).saturating_sub(1);
        hint.set(i);
        Some(i)
    }

    /// (s_r, ṡ_r, s̈_r, ∫(s_r − s_b)) at t. Before the history the machine rests at its start;
    /// after it, at its end.
    fn raw(&self, t: f64, hint: &Cell<usize>) -> (f64, f64, f64, f64) {
        let Some(i) = self.find(t, hint) else {
            return (
                self.s_end,
                0.0,
                0.0,
                (self.s_end - self.s_b) * (t - self.t_b),
            );
        };
        let p = &self.pieces[i];
        if t < p.t0 {
            return (p.s0, 0.0, 0.0, (p.s0 - self.s_b) * (t - self.t_b));
        }
        let tau = t - p.t0;
        if tau >= p.dt {
            let s = p.s0 + p.v0 * p.dt + 0.5 * p.a * p.dt * p.dt;
            let int = p.i0 + self.integral_in(p, p.dt) + (s - self.s_b) * (tau - p.dt);
            return (s, 0.0, 0.0, int);
        }
        (
            p.s0 + p.v0 * tau + 0.5 * p.a * tau * tau,
            p.v0 + p.a * tau,
            p.a,
            p.i0 + self.integral_in(p, tau),
        )
    }

    /// The raw position at t.
    pub fn raw_s(&self, t: f64) -> f64 {
        self.raw(t, &Cell::new(0)).0
    }

    /// The filtered state at t (needs the history back to t − T).
    pub fn filtered(&self, t: f64) -> State {
        let w = self.window_at(t);
        let (s1, v1, a1, i1) = self.raw(t, &self.hints[0]);
        let (s0, v0, a0, i0) = self.raw(t - w, &self.hints[1]);
        State {
            s: self.s_b + (i1 - i0) / w,
            v: (s1 - s0) / w,
            a: (v1 - v0) / w,
            j: (a1 - a0) / w,
        }
    }

    /// Drops pieces ending before `t` and moves the base to the first kept piece.
    pub fn trim(&mut self, t: f64) {
        let k = self.switches.partition_point(|s| s.0 <= t);
        if k > 1 {
            self.switches.drain(..k - 1);
        }
        let done = self.pieces.partition_point(|p| p.t0 + p.dt < t);
        self.pieces
            .drain(..done.min(self.pieces.len().saturating_sub(1)));
        let Some(first) = self.pieces.first().copied() else {
            return;
        };
        // I_new(τ) = I_old(τ) − I_old(t_b′) − (s_b′ − s_b)·(τ − t_b′).
        let (t_nb, s_nb, base_i) = (first.t0, first.s0, first.i0);
        let ds = s_nb - self.s_b;
        for p in &mut self.pieces {
            p.i0 = p.i0 - base_i - ds * (p.t0 - t_nb);
        }
        self.t_b = t_nb;
        self.s_b = s_nb;
    }

    /// Removes pieces appended after `len` pieces were present (undo of a tentative window).
    pub fn truncate(&mut self, len: usize, t_end: f64, s_end: f64) {
        self.pieces.truncate(len);
        while self.switches.last().is_some_and(|s| s.0 > t_end) {
            self.switches.pop();
        }
        self.t_end = t_end;
        self.s_end = s_end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A window switched at the end of a standstill of the longer window: the filtered state
    /// is the rest on both sides of the switch, the next move is filtered with the new window,
    /// and undoing the pieces undoes the switch.
    #[test]
    fn a_window_switched_in_a_standstill_keeps_the_filtered_motion_continuous() {
        let mut r = Raw::new(0.1);
        r.push(0.5, 0.0, 40.0); // 0 → 20 mm/s
        r.push(0.5, 20.0, -40.0); // back to rest at s = 10
        r.push(0.1, 0.0, 0.0); // the standstill of T
        let (t_sw, s_sw) = (r.t_end, r.s_end);
        r.switch(t_sw, 0.03);
        r.push(0.2, 0.0, 50.0);
        for t in [t_sw - 1e-6, t_sw, t_sw + 1e-6] {
            let st = r.filtered(t);
            assert!(
                (st.s - 10.0).abs() < 1e-9 && st.v.abs() < 1e-3 && st.a.abs() < 1.0,
                "{st:?}"
            );
        }
        assert_eq!((r.window_at(t_sw - 1e-9), r.window_at(t_sw)), (0.1, 0.03));
        // 0.03 s into the move the filter averages exactly it: v = A·T′/2.
        let st = r.filtered(t_sw + 0.03);
        assert!((st.v - 50.0 * 0.03 / 2.0).abs() < 1e-9, "{st:?}");
        assert!((st.a - 50.0).abs() < 1e-9, "{st:?}");
        r.truncate(3, t_sw, s_sw);
        assert_eq!(r.window_at(t_sw + 1.0), 0.03);
        r.truncate(2, 1.0, 10.0);
        assert_eq!(r.window_at(t_sw + 1.0), 0.1);
    }

    #[test]
    fn filter_of_a_constant_speed_is_exact_and_of_a_stop_is_a_stop() {
        let mut r = Raw::new(0.1);
        r.push(1.0, 10.0, 0.0); // 10 mm at 10 mm/s, from rest (a speed step)
        r.push(0.1, 0.0, 0.0); // the standstill of T at the stop
        let mid = r.filtered(0.5);
        assert!((mid.v - 10.0).abs() < 1e-12 && mid.a.abs() < 1e-12);
        assert!((mid.s - (0.5 * 10.0 - 0.5 * 10.0 * 0.1)).abs() < 1e-12);
        let end = r.filtered(1.1);
        assert!((end.s - 10.0).abs() < 1e-12 && end.v.abs() < 1e-12);
        // The speed step becomes a ramp of T: bounded acceleration 10/T.
        assert!((r.filtered(0.05).a - 100.0).abs() < 1e-9);
    }

    #[test]
    fn rebasing_does_not_change_the_filtered_state() {
        let mut r = Raw::new(0.12);
        for i in 0..200 {
            r.push(0.01, 100.0 + i as f64, 100.0);
        }
        let before: Vec<State> = (0..50).map(|k| r.filtered(1.0 + 0.01 * k as f64)).collect();
        r.trim(0.8);
        let after: Vec<State> = (0..50).map(|k| r.filtered(1.0 + 0.01 * k as f64)).collect();
        for (a, b) in before.iter().zip(&after) {
            assert!(
                (a.s - b.s).abs() < 1e-9 && (a.v - b.v).abs() < 1e-9,
                "{a:?} {b:?}"
            );
        }
    }
}
