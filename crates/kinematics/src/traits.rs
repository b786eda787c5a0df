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

/// R, ω and ω′ of R = Rx(α)·Ry(β)·Rz(γ) along a path with angle derivatives θ′ = `d1`,
/// θ″ = `d2`, where R′ = [ω]×R and R″ = [ω′]×R + [ω]×[ω]×R. With F_k = exp(K_k·θ_k),
/// R′ = [e_x α′]×R + [Rx·e_y β′]×R + [RxRy·e_z γ′]×R (Q[v]×Qᵀ = [Qv]×), so
/// ω = e_x α′ + Rx·e_y β′ + RxRy·e_z γ′ and, as each axis turns with the factors before it,
/// ω′ = e_x α″ + Rx·e_y β″ + RxRy·e_z γ″ + (e_x α′)×(Rx·e_y) β′ + (e_x α′ + Rx·e_y β′)×(RxRy·e_z) γ′.
/// Three cross products per arm instead of the 20 matrix products of differentiating the
/// factors (callgrind: path derivatives were 14 % of the planner's instructions on dense CAM).
pub(crate) fn angular_rates(ang: &Vec3, d1: &Vec3, d2: &Vec3) -> (Mat3, Vec3, Vec3) {
    let (rx, rxy, r) = if *ang == Vec3::zeros() {
        (Mat3::identity(), Mat3::identity(), Mat3::identity())
    } else {
        let rx = elementary(0, ang[0]);
        let rxy = rx * elementary(1, ang[1]);
        (rx, rxy, rxy * elementary(2, ang[2]))
    };
    let ex = Vec3::x();
    let ey: Vec3 = rx.column(1).into_owned();
    let ez: Vec3 = rxy.column(2).into_owned();
    let wa = ex * d1[0];
    let wab = wa + ey * d1[1];
    let w = wab + ez * d1[2];
    let dw = ex * d2[0] + ey * d2[1] + ez * d2[2] + wa.cross(&ey) * d1[1] + wab.cross(&ez) * d1[2];
    (r, w, dw)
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
        if !pose.is_finite() {
            return Err(IkError::NotFinite);
        }
        let v1 = Vec3::new(d1[0], d1[1], d1[2]);
        let v2 = Vec3::new(d2[0], d2[1], d2[2]);
        let w1 = Vec3::new(d1[3], d1[4], d1[5]);
        let w2 = Vec3::new(d2[3], d2[4], d2[5]);
        let (r, w, dw) = angular_rates(&pose.angles, &w1, &w2);
        let sol = self.ik_rot(&pose.pos, &r)?;
        let mut out = PathDerivatives {
            q: sol.joints,
            dq: Joints::zeros(),
            ddq: Joints::zeros(),
        };
        for arm in Arm::ALL {
            let i = arm.index();
            let g = &self.geometry.arms[i];
            let rb = r * g.b;
            let b = pose.pos + rb - g.s;
            let wrb = w.cross(&rb);
            let b1 = v1 + wrb; // b′ = P′ + R′·B
            let b2 = v2 + dw.cross(&rb) + w.cross(&wrb); // b″ = P″ + R″·B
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
