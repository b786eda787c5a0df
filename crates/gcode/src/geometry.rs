//! The geometry of canonical motions: the point at a fraction of a straight or circular move.
//!
//! Owns the meaning of `ArcFeed`'s fields as a curve (shared by the preflight, `convert` and
//! reports, so that no consumer re-derives it): the start and end are projected on the plane
//! through `centre` normal to `normal`; the arc turns about `normal` (counter-clockwise for a
//! positive `rotation`) from the start angle to the end angle, plus |rotation| − 1 full turns;
//! the radius changes linearly from start to end (LinuxCNC spirals a mismatched radius) and
//! the axial component and A/B/C move linearly (a helix). Lengths mm, angles degrees.
//! Does not know kinematics, time or feed.

use crate::canon::{Op, Pose};

/// A straight or circular move from a start pose, in machine coordinates (mm, degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// A straight line (traverse or feed).
    Line {
        /// Start.
        from: Pose,
        /// End.
        to: Pose,
    },
    /// An arc or helix.
    Arc {
        /// Start.
        from: Pose,
        /// End.
        to: Pose,
        /// The centre projected onto the start's plane (mm).
        centre: [f64; 3],
        /// Unit axis.
        normal: [f64; 3],
        /// Orthonormal in-plane basis: `e1` points from the centre to the start.
        e1: [f64; 3],
        /// `normal × e1`.
        e2: [f64; 3],
        /// Start and end radius (mm).
        r0: f64,
        /// End radius (mm).
        r1: f64,
        /// Signed swept angle (rad): positive counter-clockwise about `normal`.
        sweep: f64,
    },
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn scale(a: [f64; 3], k: f64) -> [f64; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn xyz(p: &Pose) -> [f64; 3] {
    [p.0[0], p.0[1], p.0[2]]
}

impl Motion {
    /// The motion of `op` starting at `from`, if `op` moves the tool.
    pub fn of(op: &Op, from: Pose) -> Option<Motion> {
        match *op {
            Op::StraightTraverse(to) | Op::StraightFeed(to) => Some(Motion::Line { from, to }),
            Op::ArcFeed {
                end,
                centre,
                normal,
                rotation,
                ..
            } => Some(Motion::arc(from, end, centre, normal, rotation)),
            _ => None,
        }
    }

    /// An arc from `from` to `to` about `centre`/`normal` with LinuxCNC's signed turn count.
    pub fn arc(from: Pose, to: Pose, centre: [f64; 3], normal: [f64; 3], rotation: i32) -> Motion {
        let nl = dot(normal, normal).sqrt();
        let n = if nl > 0.0 {
            scale(normal, 1.0 / nl)
        } else {
            [0.0, 0.0, 1.0]
        };
        let s = sub(xyz(&from), centre);
        let u = sub(s, scale(n, dot(s, n)));
        let r0 = dot(u, u).sqrt();
        // A degenerate start (on the axis) has no direction: take any in-plane one.
        let e1 = if r0 > 1e-12 {
            scale(u, 1.0 / r0)
        } else {
            let t = if n[0].abs() < 0.9 {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            };
            let v = sub(t, scale(n, dot(t, n)));
            scale(v, 1.0 / dot(v, v).sqrt())
        };
        let e2 = cross(n, e1);
        let w = sub(xyz(&to), centre);
        let w = sub(w, scale(n, dot(w, n)));
        let r1 = dot(w, w).sqrt();
        let theta = dot(w, e2).atan2(dot(w, e1)); // (−π, π]
        let tau = std::f64::consts::TAU;
        let extra = (rotation.unsigned_abs().max(1) - 1) as f64 * tau;
        // Same start and end angle is a full circle, as in LinuxCNC.
        let sweep = if rotation >= 0 {
            let a = theta.rem_euclid(tau);
            (if a < 1e-12 { tau } else { a }) + extra
        } else {
            let a = (-theta).rem_euclid(tau);
            -((if a < 1e-12 { tau } else { a }) + extra)
        };
        // The centre moved into the start's plane, so the axial motion is from → to.
        let c = sub(centre, scale(n, dot(sub(centre, xyz(&from)), n)));
        Motion::Arc {
            from,
            to,
            centre: c,
            normal: n,
            e1,
            e2,
            r0,
            r1,
            sweep,
        }
    }

    /// Start pose.
    pub fn from(&self) -> Pose {
        match *self {
            Motion::Line { from, .. } | Motion::Arc { from, .. } => from,
        }
    }

    /// End pose.
    pub fn to(&self) -> Pose {
        match *self {
            Motion::Line { to, .. } | Motion::Arc { to, .. } => to,
        }
    }

    /// The pose at fraction `t` ∈ [0, 1] of the move.
    pub fn at(&self, t: f64) -> Pose {
        match *self {
            Motion::Line { from, to } => Pose(std::array::from_fn(|i| {
                from.0[i] + (to.0[i] - from.0[i]) * t
            })),
            Motion::Arc {
                from,
                to,
                centre,
                normal,
                e1,
                e2,
                r0,
                r1,
                sweep,
            } => {
                let (s, c) = (sweep * t).sin_cos();
                let r = r0 + (r1 - r0) * t;
                let axial = dot(sub(xyz(&to), xyz(&from)), normal) * t;
                let mut p = Pose(std::array::from_fn(|i| {
                    from.0[i] + (to.0[i] - from.0[i]) * t
                }));
                for k in 0..3 {
                    p.0[k] = centre[k] + r * (c * e1[k] + s * e2[k]) + normal[k] * axial;
                }
                p
            }
        }
    }

    /// Length of the tool-tip path (mm): exact for a line, the helix length for an arc
    /// (with the mean radius when start and end radii differ).
    pub fn length(&self) -> f64 {
        match *self {
            Motion::Line { from, to } => {
                let d = sub(xyz(&to), xyz(&from));
                dot(d, d).sqrt()
            }
            Motion::Arc {
                from,
                to,
                normal,
                r0,
                r1,
                sweep,
                ..
            } => {
                let axial = dot(sub(xyz(&to), xyz(&from)), normal);
                let arc = sweep.abs() * (r0 + r1) / 2.0;
                arc.hypot(axial)
            }
        }
    }

    /// The largest change of A, B or C over the move (degrees).
    pub fn angle_change(&self) -> f64 {
        let (f, t) = (self.from(), self.to());
        (3..6).map(|i| (t.0[i] - f.0[i]).abs()).fold(0.0, f64::max)
    }

    /// The number of equal parts that keep every part within `step_mm` of path length and
    /// `step_deg` of angle change (at least 1), for sampling the move.
    pub fn parts(&self, step_mm: f64, step_deg: f64) -> usize {
        let n = (self.length() / step_mm)
            .max(self.angle_change() / step_deg)
            .ceil();
        if n.is_finite() {
            (n as usize).clamp(1, 10_000_000)
        } else {
            1
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64, z: f64) -> Pose {
        Pose([x, y, z, 0.0, 0.0, 0.0])
    }

    fn close(a: Pose, b: Pose) -> bool {
        a.0.iter().zip(b.0).all(|(x, y)| (x - y).abs() < 1e-9)
    }

    #[test]
    fn quarter_circle_ccw_and_cw() {
        let ccw = Motion::arc(
            p(10.0, 0.0, 0.0),
            p(0.0, 10.0, 0.0),
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            1,
        );
        assert!(close(
            ccw.at(0.5),
            p(10.0 * 0.5f64.sqrt(), 10.0 * 0.5f64.sqrt(), 0.0)
        ));
        assert!((ccw.length() - 5.0 * std::f64::consts::PI).abs() < 1e-9);
        let cw = Motion::arc(
            p(10.0, 0.0, 0.0),
            p(0.0, 10.0, 0.0),
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            -1,
        );
        // Clockwise the long way round: through (−10, 0)'s opposite side, (0, −10) first.
        assert!(close(cw.at(1.0 / 3.0), p(0.0, -10.0, 0.0)));
        assert!(close(cw.at(1.0), p(0.0, 10.0, 0.0)));
    }

    #[test]
    fn full_circle_and_helix_turns() {
        let full = Motion::arc(
            p(5.0, 0.0, 0.0),
            p(5.0, 0.0, -4.0),
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            2,
        );
        // Two turns, 4 mm down: halfway is one full turn, 2 mm down.
        assert!(close(full.at(0.5), p(5.0, 0.0, -2.0)));
        assert!(close(full.at(0.25), p(-5.0, 0.0, -1.0)));
        let l = (4.0 * std::f64::consts::PI * 5.0f64).hypot(4.0);
        assert!((full.length() - l).abs() < 1e-9);
    }

    #[test]
    fn line_interpolates_angles() {
        let m = Motion::of(
            &Op::StraightFeed(Pose([10.0, 0.0, 0.0, 20.0, 0.0, 0.0])),
            Pose::default(),
        )
        .unwrap();
        assert!(close(m.at(0.5), Pose([5.0, 0.0, 0.0, 10.0, 0.0, 0.0])));
        assert_eq!(m.parts(1.0, 1.0), 20);
        assert_eq!(Motion::of(&Op::Dwell(1.0), Pose::default()), None);
    }
}
