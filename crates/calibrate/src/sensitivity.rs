//! Analytic derivatives of the kinematics with respect to the 42 parameters D.
//!
//! Owns ∂q/∂D of the inverse kinematics and ∂x_TCP/∂D of the forward kinematics; does not know
//! measurements or the optimiser. From DESIGN.md §2, with b_i = P + R·B_i − S_i and
//! s_i = √(l_i² − b_iy² − b_iz²), q_i = b_ix + h_i·s_i, so with g_i = ∂q_i/∂b_i =
//! (1, −h_i·b_iy/s_i, −h_i·b_iz/s_i) = d_i / d_ix:
//!
//!   ∂q_i/∂S_i = −g_i,   ∂q_i/∂B_i = g_iᵀ·R,   ∂q_i/∂l_i = h_i·l_i/s_i
//!
//! (the IK residual of Zhuang, Yan & Masory 1998). For the FK residual, q_meas = IK(χ; D) holds
//! along the solution, so J·[v; ω] + G·δD = 0 with J = J_q⁻¹·J_x (twist → joints) and G = ∂q/∂D:
//! the platform twist is −J_x⁻¹·J_q·G·δD (notes-mechanism.md §7.1, "∂χ/∂D = −J⁻¹·∂IK/∂D"), and
//! the TCP c = P + R·[0, 0, −L] moves by v − [R·c_p]×·ω. Tests: the unit tests of `problem.rs`
//! compare every model's residual Jacobian, built from these, with central finite differences.

use kinematics::{Geometry, Joints, Mat3, Matrix6, Vec3};
use nalgebra::SMatrix;

/// 6×42: joints by parameters.
pub type ParamJacobian = SMatrix<f64, 6, 42>;
/// 3×42: TCP position by parameters.
pub type TcpParamJacobian = SMatrix<f64, 3, 42>;

/// The IK at platform position `p`, rotation `r`, with its derivatives.
#[derive(Debug, Clone)]
pub struct IkSensitivity {
    /// Slider positions q_i (mm).
    pub q: Joints,
    /// J_tw = J_q⁻¹·J_x: slider rates from the platform twist [v; ω] (ω in the base frame).
    pub twist: Matrix6,
    /// J_x (rows [d_iᵀ, ((R·B_i) × d_i)ᵀ]).
    pub jx: Matrix6,
    /// The diagonal of J_q, d_ix.
    pub jq: [f64; 6],
    /// ∂q/∂D (6×42).
    pub dq_dp: ParamJacobian,
}

/// IK and its derivatives; `None` when an arm cannot reach (negative radicand) or the arm
/// is perpendicular to its rail (s_i = 0, where ∂q/∂D is infinite).
pub fn ik_sensitivity(g: &Geometry, p: &Vec3, r: &Mat3) -> Option<IkSensitivity> {
    let mut q = Joints::zeros();
    let mut jx = Matrix6::zeros();
    let mut jq = [0.0; 6];
    let mut dq_dp = ParamJacobian::zeros();
    for (i, a) in g.arms.iter().enumerate() {
        let rb = r * a.b;
        let b = p + rb - a.s; // b_i = P + R·B_i − S_i
        let rad = a.l * a.l - b.y * b.y - b.z * b.z; // s_i²
        // Also rejects NaN (a non-finite pose or geometry).
        if rad.is_nan() || rad <= 0.0 {
            return None;
        }
        let s = rad.sqrt();
        q[i] = b.x + a.h * s; // q_i = b_ix + h_i·s_i
        let d = Vec3::new(b.x - q[i], b.y, b.z); // d_i = b_i − q_i·e_x
        let m = rb.cross(&d);
        for c in 0..3 {
            jx[(i, c)] = d[c];
            jx[(i, c + 3)] = m[c];
        }
        jq[i] = d.x;
        let gi = Vec3::new(1.0, -a.h * b.y / s, -a.h * b.z / s); // ∂q_i/∂b_i
        let gb = r.transpose() * gi; // ∂q_i/∂B_i = g_iᵀ·R
        let c0 = 7 * i;
        for c in 0..3 {
            dq_dp[(i, c0 + c)] = -gi[c];
            dq_dp[(i, c0 + 3 + c)] = gb[c];
        }
        dq_dp[(i, c0 + 6)] = a.h * a.l / s; // ∂q_i/∂l_i
    }
    let mut twist = jx;
    for i in 0..6 {
        for c in 0..6 {
            twist[(i, c)] /= jq[i];
        }
    }
    Some(IkSensitivity {
        q,
        twist,
        jx,
        jq,
        dq_dp,
    })
}

/// ∂x_TCP/∂D at a forward-kinematics solution (P, R) with the joints held: the TCP at
/// `tcp_offset` = R·[0, 0, −L] from the platform origin. `None` when J_x is singular.
pub fn fk_tcp_sensitivity(s: &IkSensitivity, tcp_offset: &Vec3) -> Option<TcpParamJacobian> {
    // Twist per parameter: [v; ω] = −J_x⁻¹·J_q·G (J_q diagonal, applied row-wise).
    let mut rhs = s.dq_dp;
    for i in 0..6 {
        for c in 0..42 {
            rhs[(i, c)] *= -s.jq[i];
        }
    }
    let tw = s.jx.lu().solve(&rhs)?;
    let v = tw.fixed_view::<3, 42>(0, 0);
    let w = tw.fixed_view::<3, 42>(3, 0);
    // δx = v + ω × c = v − [c]×·ω
    Some(v - skew(tcp_offset) * w)
}

/// [a]×, the cross-product matrix: [a]×·b = a × b.
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// E(θ) of R = Rx(θ0)·Ry(θ1)·Rz(θ2): ω = E·θ̇ with ω in the fixed frame (DESIGN.md §2).
pub fn euler_rate_matrix(theta: &Vec3) -> Mat3 {
    let (sa, ca) = theta.x.sin_cos();
    let (sb, cb) = theta.y.sin_cos();
    // Columns: e_x, Rx(α)·e_y, Rx(α)·Ry(β)·e_z.
    Mat3::new(1.0, 0.0, sb, 0.0, ca, -sa * cb, 0.0, sa, ca * cb)
}

/// R = Rx(θ0)·Ry(θ1)·Rz(θ2).
pub fn rotation(theta: &Vec3) -> Mat3 {
    kinematics::Pose::new(0.0, 0.0, 0.0, theta.x, theta.y, theta.z).rotation()
}

/// Forward kinematics that does not give up where a cold start from home fails: the
/// kinematics crate's damped Newton accepts a step only if the largest joint residual falls,
/// which a far pose (hundreds of mm from home) can defeat. Then follow a homotopy from the
/// home joints to `q` in 4, then 16 steps, each warm-started from the last solution.
pub(crate) fn fk_robust(
    m: &kinematics::Hexaglide,
    q: &Joints,
    guess: &kinematics::Pose,
) -> Result<kinematics::FkSolution, kinematics::FkError> {
    if let Ok(s) = m.fk(q, guess) {
        return Ok(s);
    }
    let home = m.home_pose();
    let first = match m.fk(q, &home) {
        Ok(s) => return Ok(s),
        Err(e) => e,
    };
    let q0 = m.home_joints();
    'steps: for steps in [4u32, 16] {
        let mut p = home;
        for k in 1..=steps {
            let qk = q0 + (q - q0) * (f64::from(k) / f64::from(steps));
            match m.fk(&qk, &p) {
                Ok(s) => p = s.pose,
                Err(_) => continue 'steps,
            }
        }
        return m.fk(q, &p);
    }
    Err(first)
}
