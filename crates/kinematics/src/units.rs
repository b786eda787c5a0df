//! Degrees at the edge, radians inside (architecture invariant 8): the only place in the
//! kinematics that converts.

use crate::Pose;

/// Degrees → radians.
#[inline]
pub fn rad(deg: f64) -> f64 {
    deg.to_radians()
}

/// Radians → degrees.
#[inline]
pub fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// Radians → degrees wrapped into [−180, 180).
pub fn deg_wrapped(rad: f64) -> f64 {
    let d = rad.to_degrees();
    let w = d - 360.0 * crate::math::floor((d + 180.0) / 360.0);
    if w >= 180.0 { w - 360.0 } else { w }
}

impl Pose {
    /// A pose from G-code style numbers: x y z in mm, a b c in degrees.
    pub fn from_mm_deg(v: [f64; 6]) -> Pose {
        Pose::new(v[0], v[1], v[2], rad(v[3]), rad(v[4]), rad(v[5]))
    }

    /// The pose as x y z in mm and a b c in degrees wrapped into [−180, 180).
    pub fn to_mm_deg(&self) -> [f64; 6] {
        [
            self.pos.x,
            self.pos.y,
            self.pos.z,
            deg_wrapped(self.angles.x),
            deg_wrapped(self.angles.y),
            deg_wrapped(self.angles.z),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_is_half_open() {
        assert_eq!(deg_wrapped(core::f64::consts::PI), -180.0);
        assert!((deg_wrapped(rad(190.0)) + 170.0).abs() < 1e-12);
        assert!((deg_wrapped(rad(-190.0)) - 170.0).abs() < 1e-12);
        assert!((deg_wrapped(rad(10.0)) - 10.0).abs() < 1e-12);
    }
}
