//! Per-axis position loop: PID with velocity and acceleration feed-forward,
//! anti-windup and bumpless gain changes; output is a velocity command.
//!
//! Owns u = kvff·v_ref + kaff·a_ref + kp·e + I, I ← I + ki·e·dt (LinuxCNC
//! `pid.9` without the D term: a velocity-mode drive already damps the
//! axis). The integrator stores ki·∫e rather than ∫e, so changing ki does not
//! step the output; kp and the feed-forwards move to a new value by a
//! first-order blend over `GAIN_BLEND_S` (about 5 time constants to settle),
//! so a gain change never jumps the DAC (the paper's on-the-fly
//! adjustment). Anti-windup by clamping: the integrator stops while the DAC
//! is saturated in the direction the error pushes.

use protocol::AxisConfig;

/// Time constant of the gain blend, seconds.
pub const GAIN_BLEND_S: f32 = 0.01;

/// The gains a PID uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Proportional, 1/s.
    pub kp: f32,
    /// Integral, 1/s².
    pub ki: f32,
    /// Velocity feed-forward.
    pub kvff: f32,
    /// Acceleration feed-forward, s.
    pub kaff: f32,
}

impl Gains {
    /// The gains of an axis configuration.
    pub fn of(cfg: &AxisConfig) -> Self {
        Gains {
            kp: cfg.kp,
            ki: cfg.ki,
            kvff: cfg.kvff,
            kaff: cfg.kaff,
        }
    }
}

/// One axis's controller state.
#[derive(Debug, Clone, Copy)]
pub struct Pid {
    now: Gains,
    target: Gains,
    blending: bool,
    integ: f32,
}

impl Pid {
    /// A controller at `gains`, integrator empty.
    pub fn new(gains: Gains) -> Self {
        Pid {
            now: gains,
            target: gains,
            blending: false,
            integ: 0.0,
        }
    }
    /// Gains in use this tick.
    pub fn gains(&self) -> Gains {
        self.now
    }
    /// New gains, blended in from the next tick.
    pub fn set_target(&mut self, g: Gains) {
        self.target = g;
        self.blending = g != self.now;
    }
    /// New gains at once (configuration while idle).
    pub fn set_now(&mut self, g: Gains) {
        self.now = g;
        self.target = g;
        self.blending = false;
    }
    /// Empty the integrator (start of a job).
    pub fn reset(&mut self) {
        self.integ = 0.0;
    }
    /// Velocity command (counts/s) for following error `e` (counts), reference
    /// velocity `v` (counts/s) and acceleration `a` (counts/s²).
    #[inline]
    pub fn output(&mut self, e: f32, v: f32, a: f32, dt: f32) -> f32 {
        if self.blending {
            self.blend(dt / GAIN_BLEND_S);
        }
        let g = &self.now;
        g.kvff * v + g.kaff * a + g.kp * e + self.integ
    }
    /// Integrate after the DAC mapping reported saturation `sat` (−1, 0, +1).
    #[inline]
    pub fn integrate(&mut self, e: f32, sat: i8, dt: f32) {
        let push = self.now.ki * e;
        if (sat > 0 && push > 0.0) || (sat < 0 && push < 0.0) {
            return; // clamping anti-windup
        }
        self.integ += push * dt;
    }
    fn blend(&mut self, alpha: f32) {
        let step = |now: &mut f32, to: f32| {
            let d = to - *now;
            if d.abs() <= 1e-4 * to.abs().max(1e-3) {
                *now = to;
            } else {
                *now += d * alpha;
            }
        };
        step(&mut self.now.kp, self.target.kp);
        step(&mut self.now.ki, self.target.ki);
        step(&mut self.now.kvff, self.target.kvff);
        step(&mut self.now.kaff, self.target.kaff);
        self.blending = self.now != self.target;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(kp: f32) -> Gains {
        Gains {
            kp,
            ki: 10.0,
            kvff: 1.0,
            kaff: 0.0,
        }
    }

    #[test]
    fn gain_change_blends_without_a_step() {
        let mut pid = Pid::new(g(50.0));
        let dt = 2e-4;
        let before = pid.output(10.0, 1000.0, 0.0, dt);
        pid.set_target(g(100.0));
        let mut last = before;
        for _ in 0..500 {
            let u = pid.output(10.0, 1000.0, 0.0, dt);
            // kp·e goes 500 → 1000 over ~10 ms: no tick moves it by more than 2 %.
            assert!((u - last).abs() <= 0.021 * 500.0, "step {} → {}", last, u);
            last = u;
        }
        assert_eq!(pid.gains().kp, 100.0);
        assert!((last - (1000.0 + 1000.0)).abs() < 1e-2);
    }

    #[test]
    fn integrator_holds_while_saturated() {
        let mut pid = Pid::new(g(1.0));
        pid.integrate(5.0, 1, 0.1);
        assert_eq!(pid.output(0.0, 0.0, 0.0, 0.1), 0.0);
        pid.integrate(-5.0, 1, 0.1); // unwinding is allowed
        assert!(pid.output(0.0, 0.0, 0.0, 0.1) < 0.0);
    }
}
