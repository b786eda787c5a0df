//! The MCU's own time base: trajectory time τ advances at rate `s` per clock
//! tick, and feed hold, path stops and override ramp `s`, so the joints slow
//! down *along the path they hold* (DESIGN.md §5).
//!
//! Owns the ramp of s. With q(t) = p(τ(t)), τ̇ = s:
//! q̇ = p′s, q̈ = p″s² + p′ṡ, q⃛ = p‴s³ + 3p″sṡ + p′s̈.
//! The ramp bounds |s̈| ≤ S2 (so q⃛ is bounded: jerk-limited) with ṡ
//! continuous: each tick ṡ moves by at most a = S2·dt towards the discrete
//! braking curve ṡ* = sign(d)·a·m, m = (√(1 + 8|d|/(a·dt)) − 1)/2 (the m
//! steps of −a that cover d = target − s exactly; the continuous curve
//! √(2·S2·|d|) overshoots by half a step and needs a large final snap). The
//! final tick may change ṡ by up to 2a (|s̈| ≤ 2·S2 once, when q̇ ≈ 0). From s = 1 the
//! stop is a triangular ṡ profile of duration T = 2/√S2 that covers T/2 of
//! trajectory time; `stop_time` sets T, so S2 = 4/T².
//! For the default joint limits (v 500 mm/s) and T = 0.2 s: peak q̈ = v·2/T =
//! 5000 mm/s², q⃛ from s̈ = v·4/T² = 50 000 mm/s³, stop distance v·T/2 = 50 mm.

/// Ramp state of the time scale.
#[derive(Debug, Clone, Copy)]
pub struct TimeScale {
    s: f32,
    sdot: f32,
    target: f32,
    s2: f32,
}

impl TimeScale {
    /// At `s`, no ramp, with a full stop taking `stop_time` seconds.
    pub fn new(s: f32, stop_time: f32) -> Self {
        let mut t = TimeScale {
            s,
            sdot: 0.0,
            target: s,
            s2: 0.0,
        };
        t.set_stop_time(stop_time);
        t
    }
    /// Sets the full-stop duration (s); floors at 1 ms.
    pub fn set_stop_time(&mut self, stop_time: f32) {
        let t = if stop_time > 0.001 { stop_time } else { 0.001 };
        self.s2 = 4.0 / (t * t);
    }
    /// Current scale (0 = stopped, 1 = programmed speed).
    pub fn s(&self) -> f32 {
        self.s
    }
    /// Current ṡ (1/s).
    pub fn sdot(&self) -> f32 {
        self.sdot
    }
    /// Where the ramp is heading.
    pub fn target(&self) -> f32 {
        self.target
    }
    /// Ramp towards `target` (clamped to 0…1).
    pub fn ramp_to(&mut self, target: f32) {
        self.target = target.clamp(0.0, 1.0);
    }
    /// Jump to `s` at rest (used at Start, when the trajectory is at rest).
    pub fn set(&mut self, s: f32) {
        self.s = s.clamp(0.0, 1.0);
        self.target = self.s;
        self.sdot = 0.0;
    }
    /// True when stopped (s = 0 and not ramping up).
    pub fn stopped(&self) -> bool {
        self.s == 0.0 && self.target == 0.0
    }
    /// Trajectory time needed to stop from here, in units of `stop_time`
    /// seconds × s: ∫s dt ≤ s·T(s)/2 with T(s) = 2√(s/S2) (conservative
    /// when already braking).
    pub fn stop_horizon_s(&self) -> f32 {
        self.s * libm::sqrtf(self.s / self.s2)
    }
    /// Advance one servo period `dt` (seconds).
    #[inline]
    pub fn step(&mut self, dt: f32) {
        if self.s == self.target && self.sdot == 0.0 {
            return;
        }
        let d = self.target - self.s;
        let dv = self.s2 * dt;
        let m = (libm::sqrtf(1.0 + 8.0 * d.abs() / (dv * dt)) - 1.0) * 0.5;
        let want = if d >= 0.0 { m * dv } else { -m * dv };
        self.sdot += (want - self.sdot).clamp(-dv, dv);
        let next = self.s + self.sdot * dt;
        // Arrived (or crossed): snap; ṡ is ≈ 0 here since the braking curve ends at 0.
        if (d >= 0.0 && next >= self.target) || (d < 0.0 && next <= self.target) {
            self.s = self.target;
            self.sdot = 0.0;
        } else {
            self.s = next.clamp(0.0, 1.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stop_takes_stop_time_and_covers_half_of_it() {
        let dt = 1.0 / 5000.0;
        let mut t = TimeScale::new(1.0, 0.2);
        t.ramp_to(0.0);
        let (mut n, mut tau, mut max_sddot, mut last_sdot) = (0, 0.0f32, 0.0f32, 0.0f32);
        while !t.stopped() {
            t.step(dt);
            tau += t.s() * dt;
            max_sddot = max_sddot.max(((t.sdot() - last_sdot) / dt).abs());
            last_sdot = t.sdot();
            n += 1;
            assert!(n < 5000, "never stops");
        }
        let time = n as f32 * dt;
        assert!((time - 0.2).abs() < 0.01, "stop took {time} s");
        assert!((tau - 0.1).abs() < 0.005, "covered τ {tau} s");
        assert!(
            max_sddot <= 2.0 * 4.0 / 0.04 * 1.01,
            "s̈ {max_sddot} exceeds 2·S2"
        );
        assert!(t.stop_horizon_s() == 0.0);
    }

    #[test]
    fn resume_ramps_back_up() {
        let mut t = TimeScale::new(0.0, 0.1);
        t.ramp_to(1.0);
        for _ in 0..600 {
            t.step(1.0 / 5000.0);
        }
        assert_eq!(t.s(), 1.0);
    }
}
