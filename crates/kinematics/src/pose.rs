//! Poses: platform pose χ = [P, α, β, γ] with R = Rx(α)·Ry(β)·Rz(γ) (DESIGN.md §2, the
//! paper's eq. 7 with its matrix labels corrected), and the tool-centre-point conversion.
//!
//! Owns the Euler convention in both directions (angles → R, R → angles near a reference) and
//! TCP = P + R·[0, 0, −L_tool]. Angles are radians; degrees live in `units.rs`.

use crate::{Mat3, Vec3, math};

/// A pose: position in mm, Euler angles (α, β, γ) in radians, R = Rx(α)·Ry(β)·Rz(γ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position (mm).
    pub pos: Vec3,
    /// Euler angles α, β, γ (rad).
    pub angles: Vec3,
}

/// Rx(a), Ry(b), Rz(c) from their sines and cosines.
#[inline]
fn rot_xyz(sa: f64, ca: f64, sb: f64, cb: f64, sc: f64, cc: f64) -> Mat3 {
    // Rx·Ry·Rz multiplied out by hand: one matrix, no temporaries.
    Mat3::new(
        cb * cc,
        -cb * sc,
        sb,
        ca * sc + sa * sb * cc,
        ca * cc - sa * sb * sc,
        -sa * cb,
        sa * sc - ca * sb * cc,
        sa * cc + ca * sb * sc,
        ca * cb,
    )
}

impl Pose {
    /// A pose from x y z (mm) and α β γ (rad).
    pub const fn new(x: f64, y: f64, z: f64, a: f64, b: f64, c: f64) -> Pose {
        Pose {
            pos: Vec3::new(x, y, z),
            angles: Vec3::new(a, b, c),
        }
    }

    /// The pose as a 6-vector χ = [x, y, z, α, β, γ].
    pub fn to_vector(&self) -> nalgebra::Vector6<f64> {
        nalgebra::Vector6::new(
            self.pos.x,
            self.pos.y,
            self.pos.z,
            self.angles.x,
            self.angles.y,
            self.angles.z,
        )
    }

    /// The pose from χ = [x, y, z, α, β, γ].
    pub fn from_vector(v: &nalgebra::Vector6<f64>) -> Pose {
        Pose::new(v[0], v[1], v[2], v[3], v[4], v[5])
    }

    /// Whether every coordinate is a finite number. (Six plain tests: the chained nalgebra
    /// iterators were left as a loop of calls in some builds, 100 instructions of every IK.)
    #[inline]
    pub fn is_finite(&self) -> bool {
        let (p, a) = (&self.pos, &self.angles);
        [p.x, p.y, p.z, a.x, a.y, a.z].iter().all(|v| v.is_finite())
    }

    /// R = Rx(α)·Ry(β)·Rz(γ).
    pub fn rotation(&self) -> Mat3 {
        if self.angles == Vec3::zeros() {
            // A 3-axis program's every pose: three sin_cos calls spared (a third of the IK).
            return Mat3::identity();
        }
        let (sa, ca) = math::sin_cos(self.angles.x);
        let (sb, cb) = math::sin_cos(self.angles.y);
        let (sc, cc) = math::sin_cos(self.angles.z);
        rot_xyz(sa, ca, sb, cb, sc, cc)
    }

    /// The pose of rotation `r` at `pos`, with Euler angles chosen 2π-close to `near`.
    ///
    /// From R = Rx·Ry·Rz: R02 = sin β, R12 = −sin α cos β, R22 = cos α cos β,
    /// R01 = −cos β sin γ, R00 = cos β cos γ (valid for |β| < 90°, where E is regular).
    pub fn from_rotation(pos: Vec3, r: &Mat3, near: &Vec3) -> Pose {
        let b = math::atan2(
            r[(0, 2)],
            math::sqrt(r[(0, 0)] * r[(0, 0)] + r[(0, 1)] * r[(0, 1)]),
        );
        let a = math::atan2(-r[(1, 2)], r[(2, 2)]);
        let c = math::atan2(-r[(0, 1)], r[(0, 0)]);
        Pose {
            pos,
            angles: Vec3::new(unwrap_near(a, near.x), b, unwrap_near(c, near.z)),
        }
    }

    /// The largest absolute difference of position (mm) or angle (rad) between two poses.
    pub fn max_error(&self, other: &Pose) -> f64 {
        (self.pos - other.pos)
            .amax()
            .max((self.angles - other.angles).amax())
    }

    /// The platform pose whose tool tip (at `tool.length` along the platform's −z) is this pose.
    pub fn tcp_to_platform(&self, tool: Tool) -> Pose {
        let r = self.rotation();
        Pose {
            pos: self.pos + r.column(2) * tool.length,
            angles: self.angles,
        }
    }

    /// The tool-tip pose of this platform pose: TCP = P + R·[0, 0, −L_tool] (DESIGN.md §2).
    pub fn platform_to_tcp(&self, tool: Tool) -> Pose {
        let r = self.rotation();
        Pose {
            pos: self.pos - r.column(2) * tool.length,
            angles: self.angles,
        }
    }
}

/// `a` shifted by a multiple of 2π to lie within π of `near`.
fn unwrap_near(a: f64, near: f64) -> f64 {
    use core::f64::consts::{PI, TAU};
    let k = math::floor((near - a + PI) / TAU);
    a + k * TAU
}

/// The tool: its length along the platform's −z axis from the platform origin (mm).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tool {
    /// Tool length (mm), ≥ 0 for a real tool.
    pub length: f64,
}

impl Tool {
    /// No tool: the TCP is the platform origin.
    pub const NONE: Tool = Tool { length: 0.0 };

    /// A tool of `length` mm.
    pub const fn new(length: f64) -> Tool {
        Tool { length }
    }
}

/// The rotation matrix of the elementary rotation about `axis` (0 = x, 1 = y, 2 = z).
pub(crate) fn elementary(axis: usize, angle: f64) -> Mat3 {
    let (s, c) = math::sin_cos(angle);
    match axis {
        0 => Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        1 => Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        _ => Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_rx_ry_rz() {
        let p = Pose::new(0.0, 0.0, 0.0, 0.3, -0.2, 0.7);
        let want = elementary(0, 0.3) * elementary(1, -0.2) * elementary(2, 0.7);
        assert!((p.rotation() - want).amax() < 1e-15);
    }

    #[test]
    fn euler_extraction_round_trips() {
        for &(a, b, c) in &[
            (0.3, -0.2, 0.7),
            (-1.0, 1.2, -2.9),
            (0.0, 0.0, 0.0),
            (3.0, 0.1, -3.0),
        ] {
            let p = Pose::new(1.0, 2.0, 3.0, a, b, c);
            let back = Pose::from_rotation(p.pos, &p.rotation(), &p.angles);
            assert!(back.max_error(&p) < 1e-12, "{p:?} → {back:?}");
        }
    }

    #[test]
    fn tcp_round_trip() {
        let p = Pose::new(10.0, -20.0, -500.0, 0.1, 0.2, -0.3);
        let t = Tool::new(120.0);
        let platform = p.tcp_to_platform(t);
        assert!(platform.platform_to_tcp(t).max_error(&p) < 1e-12);
        // Untilted: the platform sits exactly one tool length above the tip.
        let up = Pose::new(0.0, 0.0, -500.0, 0.0, 0.0, 0.0).tcp_to_platform(t);
        assert!((up.pos.z + 380.0).abs() < 1e-12);
    }
}
