//! Closed-form inverse kinematics: platform pose → six slider positions.
//!
//! Owns the IK equation and each arm's Type-I margin s_i/l_i. Does not know tool length
//! (`pose.rs`), slider travel or the machine file.
//!
//! q_i = b_ix + h_i·√(l_i² − b_iy² − b_iz²),  b_i = P + R·B_i − S_i
//! (DESIGN.md §2; the source paper's eq. 13 also subtracts q_i, wrongly.)
//! Tests: `tests/kinematics.rs` (golden home joints, round trips).

use crate::{Arm, Hexaglide, Joints, Mat3, Pose, Vec3, math};

/// Why a pose has no inverse kinematics.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// The arm cannot reach: l_i² − b_iy² − b_iz² < 0 (outside the workspace).
    #[error("arm {arm} cannot reach: radicand l² − b_y² − b_z² = {radicand:.6} mm² < 0")]
    Unreachable {
        /// The first arm that cannot reach.
        arm: Arm,
        /// Its radicand (mm²), negative.
        radicand: f64,
    },
    /// A pose component is NaN or infinite.
    #[error("pose is not finite")]
    NotFinite,
}

/// The IK of one pose: joints and, per arm, s_i = √radicand (the arm's reach along its rail).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Slider positions q_i (mm).
    pub joints: Joints,
    /// s_i (mm): the arm's projection on the rail; s_i/l_i is the Type-I margin.
    pub reach: [f64; 6],
}

impl IkSolution {
    /// The Type-I margin s_i/l_i of every arm (|cos| of the arm–rail angle).
    pub fn margins(&self, m: &Hexaglide) -> [f64; 6] {
        core::array::from_fn(|i| self.reach[i] / m.geometry.arms[i].l)
    }
}

impl Hexaglide {
    /// IK of a platform pose.
    pub fn ik(&self, pose: &Pose) -> Result<IkSolution, IkError> {
        if !pose.is_finite() {
            return Err(IkError::NotFinite);
        }
        self.ik_rot(&pose.pos, &pose.rotation())
    }

    /// IK of a platform at `p` with rotation `r` (FK iterates on R directly).
    pub(crate) fn ik_rot(&self, p: &Vec3, r: &Mat3) -> Result<IkSolution, IkError> {
        if *r == Mat3::identity() {
            // Every pose of a 3-axis program: R·B = B exactly, six matrix products spared.
            self.ik_with(p, |b| *b)
        } else {
            self.ik_with(p, |b| r * b)
        }
    }

    fn ik_with(&self, p: &Vec3, rotate: impl Fn(&Vec3) -> Vec3) -> Result<IkSolution, IkError> {
        let mut joints = Joints::zeros();
        let mut reach = [0.0; 6];
        for arm in Arm::ALL {
            let g = &self.geometry.arms[arm.index()];
            let b = p + rotate(&g.b) - g.s; // b_i = P + R·B_i − S_i
            let radicand = g.l * g.l - b.y * b.y - b.z * b.z; // s_i²; negative: out of reach
            // `!(>= 0)` also rejects NaN from a non-finite rotation.
            if radicand.is_nan() || radicand < 0.0 {
                return Err(IkError::Unreachable { arm, radicand });
            }
            let s = math::sqrt(radicand);
            reach[arm.index()] = s;
            joints[arm.index()] = b.x + g.h * s; // q_i = b_ix + h_i·s_i
        }
        Ok(IkSolution { joints, reach })
    }
}
