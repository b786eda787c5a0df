//! The [`Kinematics`] trait: how the planner, the preflight and the controller see a machine.
//!
//! Owns the machine-independent interface and the second-order path derivatives the planner
//! needs: along a path χ(s), q′ = ∂q/∂χ·χ′ and q″ = ∂q/∂χ·χ″ + (χ′ᵀ·∂²q/∂χ²·χ′), computed
//! exactly per arm. Every implementation must pass `tests/conformance.rs`.

use crate::{
    Arm, FkError, FkSolution, Hexaglide, IkError, Joints, Mat3, Matrix6, Pose, Vec3, Violation,
    pose::elementary,
};

/// Joint values and their first and second derivatives along a path parameter s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathDerivatives {
    /// q(s).
    pub q: Joints,
    /// dq/ds.
    pub dq: Joints,
    /// d²q/ds².
    pub ddq: Joints,
}

/// A machine's kinematics. Object-safe: callers hold `&dyn Kinematics`.
pub trait Kinematics {
    /// A short name for reports ("hexaglide", "cartesian").
    fn name(&self) -> &'static str;
    /// The home pose (platform).
    fn home(&self) -> Pose;
    /// Inverse kinematics of a platform pose.
    fn inverse(&self, pose: &Pose) -> Result<Joints, IkError>;
    /// Forward kinematics from `guess` (warm start).
    fn forward(&self, q: &Joints, guess: &Pose) -> Result<FkSolution, FkError>;
    /// ∂q/∂χ at a pose, χ = [x, y, z, α, β, γ].
    fn pose_jacobian(&self, pose: &Pose) -> Result<Matrix6, IkError>;
    /// q, q′, q″ at a point of a path χ(s) with χ′ = `d1`, χ″ = `d2`.
    fn path_derivatives(
        &self,
        pose: &Pose,
        d1: &nalgebra::Vector6<f64>,
        d2: &nalgebra::Vector6<f64>,
    ) -> Result<PathDerivatives, IkError>;
    /// Calls `sink` for every violated limit; returns the joints if the IK exists.
    fn check(&self, pose: &Pose, sink: &mut dyn FnMut(Violation)) -> Option<Joints>;
}

/// [u_axis]× for the elementary rotation axes.
fn hat(axis: usize) -> Mat3 {
    match axis {
        0 => Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
        1 => Mat3::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0),
        _ => Mat3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    }
}

/// R, R′, R″ of R = Rx(α)·Ry(β)·Rz(γ) along a path, from F(θ) = exp(K·θ):
/// F′ = F·K·θ′, F″ = F·(K·θ″ + K²·θ′²), and the product rule for three factors.
pub(crate) fn rotation_derivatives(ang: &Vec3, d1: &Vec3, d2: &Vec3) -> (Mat3, Mat3, Mat3) {
    let f: [Mat3; 3] = core::array::from_fn(|k| elementary(k, ang[k]));
    let f1: [Mat3; 3] = core::array::from_fn(|k| f[k] * hat(k) * d1[k]);
    let f2: [Mat3; 3] = core::array::from_fn(|k| {
        let h = hat(k);
        f[k] * (h * d2[k] + h * h * (d1[k] * d1[k]))
    });
    let [a, b, c] = f;
    let [a1, b1, c1] = f1;
    let [a2, b2, c2] = f2;
    let r = a * b * c;
    let r1 = a1 * b * c + a * b1 * c + a * b * c1;
    let r2 = a2 * b * c + a * b2 * c + a * b * c2 + (a1 * b1 * c + a1 * b * c1 + a * b1 * c1) * 2.0;
    (r, r1, r2)
}

impl Kinematics for Hexaglide {
    fn name(&self) -> &'static str {
        "hexaglide"
    }

    fn home(&self) -> Pose {
        self.home
    }

    fn inverse(&self, pose: &Pose) -> Result<Joints, IkError> {
        self.ik(pose).map(|s| s.joints)
    }

    fn forward(&self, q: &Joints, guess: &Pose) -> Result<FkSolution, FkError> {
        self.fk(q, guess)
    }

    fn pose_jacobian(&self, pose: &Pose) -> Result<Matrix6, IkError> {
        self.jacobians(pose).map(|j| j.pose_to_joint())
    }

    fn path_derivatives(
        &self,
        pose: &Pose,
        d1: &nalgebra::Vector6<f64>,
        d2: &nalgebra::Vector6<f64>,
    ) -> Result<PathDerivatives, IkError> {
        let sol = self.ik(pose)?;
        let v1 = Vec3::new(d1[0], d1[1], d1[2]);
        let v2 = Vec3::new(d2[0], d2[1], d2[2]);
        let w1 = Vec3::new(d1[3], d1[4], d1[5]);
        let w2 = Vec3::new(d2[3], d2[4], d2[5]);
        let (r, r1, r2) = rotation_derivatives(&pose.angles, &w1, &w2);
        let mut out = PathDerivatives {
            q: sol.joints,
            dq: Joints::zeros(),
            ddq: Joints::zeros(),
        };
        for arm in Arm::ALL {
            let i = arm.index();
            let g = &self.geometry.arms[i];
            let b = pose.pos + r * g.b - g.s;
            let b1 = v1 + r1 * g.b; // b′ = P′ + R′·B
            let b2 = v2 + r2 * g.b; // b″ = P″ + R″·B
            let s = sol.reach[i];
            // s² = l² − b_y² − b_z²  ⇒  s′ = −(b_y b_y′ + b_z b_z′)/s,
            // s″ = −(b_y′² + b_y b_y″ + b_z′² + b_z b_z″ + s′²)/s.
            let s1 = -(b.y * b1.y + b.z * b1.z) / s;
            let s2 = -(b1.y * b1.y + b.y * b2.y + b1.z * b1.z + b.z * b2.z + s1 * s1) / s;
            out.dq[i] = b1.x + g.h * s1;
            out.ddq[i] = b2.x + g.h * s2;
        }
        Ok(out)
    }

    fn check(&self, pose: &Pose, sink: &mut dyn FnMut(Violation)) -> Option<Joints> {
        self.check_pose_with(pose, sink)
    }
}
