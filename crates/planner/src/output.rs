//! What the planner emits: time-stamped knots and the joint segments between them.
//!
//! Owns [`Knot`] (exact IK position and velocity of every joint at one time, with the
//! commanded TCP pose as the Cartesian reference) and [`JointSegment`], the cubic Hermite
//! polynomial per joint between two knots: what goes on the wire to the MCU. Does not know
//! how knots are planned.

use kinematics::{Joints, Pose};

/// One output knot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knot {
    /// Time since program start (s).
    pub t: f64,
    /// Joint positions (exact IK of the commanded pose).
    pub q: Joints,
    /// Joint velocities q′·ṡ.
    pub qd: Joints,
    /// Commanded TCP pose.
    pub tcp: Pose,
    /// Path parameter (mm).
    pub s: f64,
    /// Path speed ṡ (mm/s of path parameter).
    pub sd: f64,
    /// TCP speed |p′|·ṡ (mm/s).
    pub feed: f64,
    /// The TCP speed allowed here (programmed feed or the rapid speed, mm/s).
    pub feed_limit: f64,
    /// Source line of the move being executed.
    pub line: u32,
    /// Range of input-move indices whose programmed geometry the TCP follows here.
    pub moves: (u64, u64),
}

/// The cubic Hermite segment of every joint between two knots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSegment {
    /// Start time (s).
    pub t0: f64,
    /// Duration (s), > 0.
    pub dt: f64,
    /// Coefficients per joint: q(τ) = c0 + c1·τ + c2·τ² + c3·τ³, τ = t − t0.
    pub c: [Joints; 4],
}

impl JointSegment {
    /// The Hermite cubic through (q, q̇) at both knots; `None` if `b` is not later than `a`.
    pub fn hermite(a: &Knot, b: &Knot) -> Option<JointSegment> {
        let dt = b.t - a.t;
        if dt.is_nan() || dt <= 0.0 {
            return None;
        }
        let dq = b.q - a.q;
        let c2 = (dq * 3.0 / dt - a.qd * 2.0 - b.qd) / dt;
        let c3 = (a.qd + b.qd - dq * 2.0 / dt) / (dt * dt);
        Some(JointSegment {
            t0: a.t,
            dt,
            c: [a.q, a.qd, c2, c3],
        })
    }

    /// Position, velocity and acceleration at time t.
    pub fn eval(&self, t: f64) -> (Joints, Joints, Joints) {
        let x = t - self.t0;
        let [c0, c1, c2, c3] = self.c;
        let q = c0 + (c1 + (c2 + c3 * x) * x) * x;
        let v = c1 + (c2 * 2.0 + c3 * (3.0 * x)) * x;
        let a = c2 * 2.0 + c3 * (6.0 * x);
        (q, v, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn knot(t: f64, q: f64, qd: f64) -> Knot {
        Knot {
            t,
            q: Joints::repeat(q),
            qd: Joints::repeat(qd),
            tcp: Pose::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            s: 0.0,
            sd: 0.0,
            feed: 0.0,
            feed_limit: 0.0,
            line: 0,
            moves: (0, 0),
        }
    }

    #[test]
    fn hermite_meets_both_knots() {
        let (a, b) = (knot(1.0, 2.0, 3.0), knot(1.5, 4.0, -1.0));
        let seg = JointSegment::hermite(&a, &b).unwrap();
        let (q0, v0, _) = seg.eval(1.0);
        let (q1, v1, _) = seg.eval(1.5);
        assert!((q0 - a.q).amax() < 1e-12 && (v0 - a.qd).amax() < 1e-12);
        assert!((q1 - b.q).amax() < 1e-12 && (v1 - b.qd).amax() < 1e-12);
        assert!(JointSegment::hermite(&b, &a).is_none());
    }
}
