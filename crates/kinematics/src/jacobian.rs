//! Analytic Jacobians of the Hexaglide (DESIGN.md §2, notes-mechanism.md §5).
//!
//! Owns J_x, J_q, J = J_q⁻¹·J_x (twist → slider rates), ∂q/∂χ (Euler-angle rates through E),
//! sign(det J_x) and the homogenised condition number κ. Differentiating
//! |b_i − q_i·e_x|² = l_i² gives d_i·v + ((R·B_i) × d_i)·ω = d_ix·q̇_i, with the arm vector
//! d_i = b_i − q_i·e_x = (−h_i·s_i, b_iy, b_iz). Tests: `tests/kinematics.rs` compares every
//! matrix with central finite differences of the IK.

use crate::{
    Arm, Hexaglide, IkError, IkSolution, Mat3, Matrix6, Pose, Vec3, math, pose::elementary,
};

/// The Jacobians at one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jacobians {
    /// J_x: row i = [d_iᵀ, ((R·B_i) × d_i)ᵀ].
    pub jx: Matrix6,
    /// The diagonal of J_q: d_ix = −h_i·s_i.
    pub jq: [f64; 6],
    /// The arm vectors d_i (slider → platform joint, base frame, mm).
    pub arms: [Vec3; 6],
    /// E: ω = E·[α̇, β̇, γ̇], E = [e_x, Rx(α)·e_y, Rx(α)·Ry(β)·e_z].
    pub e: Mat3,
}

impl Jacobians {
    /// det J_x.
    pub fn det_jx(&self) -> f64 {
        self.jx.determinant()
    }

    /// J = J_q⁻¹·J_x: slider rates from the platform twist [v; ω] (ω in the base frame).
    pub fn twist_to_joint(&self) -> Matrix6 {
        let mut j = self.jx;
        for i in 0..6 {
            let inv = 1.0 / self.jq[i];
            for c in 0..6 {
                j[(i, c)] *= inv;
            }
        }
        j
    }

    /// ∂q/∂χ = J·blkdiag(I, E): slider rates from [ẋ, ẏ, ż, α̇, β̇, γ̇].
    pub fn pose_to_joint(&self) -> Matrix6 {
        let j = self.twist_to_joint();
        let mut out = j;
        let ang = j.fixed_view::<6, 3>(0, 3) * self.e;
        out.fixed_view_mut::<6, 3>(0, 3).copy_from(&ang);
        out
    }

    /// J with its angular columns divided by `length` (the matrix whose κ `condition` is).
    fn homogenised(&self, length: f64) -> Matrix6 {
        let mut j = self.twist_to_joint();
        for c in 3..6 {
            for r in 0..6 {
                j[(r, c)] /= length;
            }
        }
        j
    }

    /// Whether `condition(length)` is certainly ≤ `max`, from the bound κ ≤ ‖J‖·‖J⁻¹‖ with
    /// ‖·‖₂ ≤ min(‖·‖_F, √(‖·‖₁‖·‖∞)) (an LU inverse; the SVD of `condition` cost 12 000
    /// instructions, a twelfth of planning a raster program, where the planner checks the
    /// workspace every 5 mm). `false` is no answer: ask `condition`. The margin covers the
    /// rounding of the inverse and of the SVD (relative errors ~κ·10⁻¹⁵).
    pub fn condition_below(&self, length: f64, max: f64) -> bool {
        let j = self.homogenised(length);
        if !j.iter().all(|v| v.is_finite()) {
            return false;
        }
        let Some(inv) = j.try_inverse() else {
            return false;
        };
        let norm = |m: &Matrix6| {
            let abs = m.map(|v| if v < 0.0 { -v } else { v });
            let one = (0..6).map(|c| abs.column(c).sum()).fold(0.0, f64::max);
            let inf = (0..6).map(|r| abs.row(r).sum()).fold(0.0, f64::max);
            m.norm().min(math::sqrt(one * inf))
        };
        let bound = norm(&j) * norm(&inv);
        bound.is_finite() && bound <= max * (1.0 - 1e-6)
    }

    /// κ of J with its angular columns divided by `length` (mm), i.e. rotations measured as
    /// the arc length at `length` from the centre (notes-mechanism.md §5; 150 mm by default).
    pub fn condition(&self, length: f64) -> f64 {
        let j = self.homogenised(length);
        // A non-finite entry (an arm exactly perpendicular to its rail, d_ix = 0) would make the
        // SVD iterate forever; so would some pathological finite inputs without a cap.
        if !j.iter().all(|v| v.is_finite()) {
            return f64::INFINITY;
        }
        let Some(svd) = nalgebra::SVD::try_new(j, false, false, f64::EPSILON, 200) else {
            return f64::INFINITY;
        };
        let sv = svd.singular_values;
        let max = sv.max();
        let min = sv.min();
        if min > 0.0 { max / min } else { f64::INFINITY }
    }

    /// The arm vector d_i of `arm`.
    pub fn arm_vector(&self, arm: Arm) -> Vec3 {
        self.arms[arm.index()]
    }
}

impl Hexaglide {
    /// The Jacobians at a platform pose (fails where the IK does).
    pub fn jacobians(&self, pose: &Pose) -> Result<Jacobians, IkError> {
        let r = pose.rotation();
        let mut jac = self.jacobians_rot(&pose.pos, &r)?;
        let rx = elementary(0, pose.angles.x);
        let ry = elementary(1, pose.angles.y);
        let ey = rx.column(1).into_owned();
        let ez = (rx * ry).column(2).into_owned();
        jac.e = Mat3::from_columns(&[Vec3::x(), ey, ez]);
        Ok(jac)
    }

    /// J_x and J_q at a platform at `p` with rotation `r` (E left as the identity).
    pub(crate) fn jacobians_rot(&self, p: &Vec3, r: &Mat3) -> Result<Jacobians, IkError> {
        Ok(self.jacobians_at(p, r, &self.ik_rot(p, r)?))
    }

    /// J_x and J_q from an IK solution already computed at (`p`, `r`).
    pub(crate) fn jacobians_at(&self, p: &Vec3, r: &Mat3, sol: &IkSolution) -> Jacobians {
        let mut jx = Matrix6::zeros();
        let mut arms = [Vec3::zeros(); 6];
        let mut jq = [0.0; 6];
        for arm in Arm::ALL {
            let i = arm.index();
            let g = &self.geometry.arms[i];
            let rb = r * g.b;
            let b = p + rb - g.s;
            let d = Vec3::new(b.x - sol.joints[i], b.y, b.z); // d_i = b_i − q_i·e_x
            let m = rb.cross(&d);
            jx.fixed_view_mut::<1, 3>(i, 0).copy_from(&d.transpose());
            jx.fixed_view_mut::<1, 3>(i, 3).copy_from(&m.transpose());
            arms[i] = d;
            jq[i] = d.x;
        }
        Jacobians {
            jx,
            jq,
            arms,
            e: Mat3::identity(),
        }
    }
}
