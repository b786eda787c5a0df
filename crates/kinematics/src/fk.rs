//! Forward kinematics: six slider positions → platform pose, by damped Newton (paper §III-D,
//! made robust as DESIGN.md §2 and notes-mechanism.md §6 describe).
//!
//! Owns the solver: warm start from a guess, the Newton step J_x·δx = −J_q·(q(x) − q_meas)
//! solved by LU (never an explicit inverse), step halving until every radicand stays positive
//! and the residual falls, the multiplicative rotation update R ← exp([δω]×)·R (quadratic at
//! any tilt, unlike Newton on Euler angles), and the assembly-mode check
//! sign(det J_x) = sign at home. Tests: `tests/kinematics.rs` (round trips, cold convergence).

use crate::{Hexaglide, IkError, Joints, Mat3, Pose, Vec3, geometry::sign, math};

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkOptions {
    /// Converged when every |q_i(x) − q_meas,i| ≤ this (mm).
    pub tolerance: f64,
    /// Newton iterations before giving up.
    pub max_iterations: u32,
}

impl Default for FkOptions {
    fn default() -> Self {
        FkOptions {
            tolerance: 1e-10,
            max_iterations: 40,
        }
    }
}

/// A solved pose with the solver's effort.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkSolution {
    /// The platform pose.
    pub pose: Pose,
    /// Newton iterations taken (0: the guess already fitted).
    pub iterations: u32,
    /// max_i |q_i(pose) − q_meas,i| at the solution (mm).
    pub residual: f64,
}

/// Why the forward kinematics found no pose.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FkError {
    /// The iteration did not reach the tolerance.
    #[error("no convergence after {iterations} iterations, residual {residual:.2e} mm")]
    NoConvergence {
        /// Iterations taken.
        iterations: u32,
        /// Residual reached (mm).
        residual: f64,
    },
    /// The solution lies in another assembly mode than home.
    #[error("assembly mode changed: sign(det J_x) {found:+}, at home {home:+}")]
    AssemblyModeChanged {
        /// The sign at home.
        home: i8,
        /// The sign found.
        found: i8,
    },
    /// J_x cannot be factorised.
    #[error("singular Jacobian (condition number {kappa:.1e})")]
    Singular {
        /// κ of the homogenised Jacobian where it failed.
        kappa: f64,
    },
    /// The starting pose is itself outside the workspace.
    #[error("start pose unreachable: {0}")]
    BadStart(IkError),
    /// A joint value is NaN or infinite.
    #[error("joint values are not finite")]
    NotFinite,
}

/// Largest joint step of the continuation fallback of [`Hexaglide::fk`] (mm).
pub const CONTINUATION_STEP_MM: f64 = 20.0;

/// exp([w]×) by Rodrigues' formula, with the series near zero.
fn exp_so3(w: &Vec3) -> Mat3 {
    let t2 = w.norm_squared();
    let k = Mat3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0);
    let (a, b) = if t2 < 1e-12 {
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        let t = math::sqrt(t2);
        let (s, c) = math::sin_cos(t);
        (s / t, (1.0 - c) / t2)
    };
    Mat3::identity() + k * a + k * k * b
}

impl Hexaglide {
    /// FK with default options, starting at `guess` (the last pose in a servo loop, home cold).
    ///
    /// From a far guess Newton's method can converge to another assembly mode (refused) or
    /// not at all; then it is retried by continuation: the joints are moved from the guess's
    /// to `q` in steps of at most [`CONTINUATION_STEP_MM`], each solved from the last. A target
    /// truly in another assembly mode cannot be reached that way without crossing a singularity,
    /// so it is still refused, with the first error.
    pub fn fk(&self, q: &Joints, guess: &Pose) -> Result<FkSolution, FkError> {
        let opt = FkOptions::default();
        let first = match self.fk_with(q, guess, opt) {
            Ok(sol) => return Ok(sol),
            Err(e @ (FkError::NotFinite | FkError::BadStart(_))) => return Err(e),
            Err(e) => e,
        };
        let Ok(start) = self.ik(guess) else {
            return Err(first);
        };
        let q0 = start.joints;
        let span = (q - q0).amax();
        let n = (math::floor(span / CONTINUATION_STEP_MM) + 1.0).clamp(2.0, 64.0) as usize;
        let mut at = *guess;
        let mut iterations = 0;
        for k in 1..=n {
            let qk = q0 + (q - q0) * (k as f64 / n as f64);
            match self.fk_with(&qk, &at, opt) {
                Ok(sol) => {
                    iterations += sol.iterations;
                    at = sol.pose;
                    if k == n {
                        return Ok(FkSolution { iterations, ..sol });
                    }
                }
                Err(_) => return Err(first),
            }
        }
        Err(first)
    }

    /// FK with explicit options.
    pub fn fk_with(&self, q: &Joints, guess: &Pose, opt: FkOptions) -> Result<FkSolution, FkError> {
        if !q.iter().all(|v| v.is_finite()) {
            return Err(FkError::NotFinite);
        }
        let mut p = guess.pos;
        let mut r = guess.rotation();
        let mut sol = self.ik_rot(&p, &r).map_err(FkError::BadStart)?;
        let mut f = sol.joints - q;
        let mut fnorm = f.amax();
        let mut iterations = 0;
        // det J_x of the last factorisation and the size of the step taken after it.
        let mut last_det = None;
        while fnorm > opt.tolerance {
            if iterations >= opt.max_iterations {
                return Err(FkError::NoConvergence {
                    iterations,
                    residual: fnorm,
                });
            }
            iterations += 1;
            let jac = self.jacobians_at(&p, &r, &sol);
            // J·δx = −f with J = J_q⁻¹·J_x  ⇔  J_x·δx = −J_q·f: no division by d_ix.
            let rhs = nalgebra::Vector6::from_fn(|i, _| -jac.jq[i] * f[i]);
            let lu = jac.jx.lu();
            let Some(dx) = lu.solve(&rhs) else {
                return Err(FkError::Singular {
                    kappa: jac.condition(150.0),
                });
            };
            let dv = Vec3::new(dx[0], dx[1], dx[2]);
            let dw = Vec3::new(dx[3], dx[4], dx[5]);
            // Damping: halve until the step stays in the IK domain and the residual falls.
            let mut lambda = 1.0;
            let mut accepted = false;
            for _ in 0..30 {
                let p1 = p + dv * lambda;
                let r1 = exp_so3(&(dw * lambda)) * r;
                if let Ok(s1) = self.ik_rot(&p1, &r1) {
                    let f1 = s1.joints - q;
                    let n1 = f1.amax();
                    if n1 < fnorm {
                        (p, r, sol, f, fnorm) = (p1, r1, s1, f1, n1);
                        accepted = true;
                        break;
                    }
                }
                lambda *= 0.5;
            }
            last_det = Some((lu.determinant(), dx.amax() * lambda));
            if !accepted {
                // At the rounding floor no step can lower the residual: that is convergence.
                if fnorm <= 100.0 * opt.tolerance {
                    break;
                }
                return Err(FkError::NoConvergence {
                    iterations,
                    residual: fnorm,
                });
            }
        }
        // Re-orthonormalise: repeated products drift from SO(3) by rounding only, but the
        // Euler extraction assumes an exact rotation.
        let r = orthonormalise(&r);
        // Assembly mode. The last factorised J_x lies one (final, tiny) Newton step from the
        // solution, so its determinant's sign is the solution's unless that step was large;
        // then factorise again at the solution.
        let det = match last_det {
            Some((det, step)) if step < 1e-3 => det,
            _ => self.jacobians_at(&p, &r, &sol).jx.determinant(),
        };
        let found = sign(det);
        if found != self.home_det_sign {
            return Err(FkError::AssemblyModeChanged {
                home: self.home_det_sign,
                found,
            });
        }
        Ok(FkSolution {
            pose: Pose::from_rotation(p, &r, &guess.angles),
            iterations,
            residual: fnorm,
        })
    }
}

/// The nearest rotation by one Gram–Schmidt pass (the drift is at the rounding level).
fn orthonormalise(r: &Mat3) -> Mat3 {
    let x = r.column(0).normalize();
    let y0 = r.column(1);
    let y = (y0 - x * x.dot(&y0)).normalize();
    let z = x.cross(&y);
    Mat3::from_columns(&[x, y, z])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn another_assembly_mode_is_refused() {
        // Pretend home was in the other mode: every correct solution must now be refused.
        let mut m = Hexaglide::default_machine();
        m.home_det_sign = -m.home_det_sign;
        let q = m.home_joints();
        assert_eq!(
            m.fk(&q, &m.home_pose()),
            Err(FkError::AssemblyModeChanged { home: 1, found: -1 })
        );
    }

    #[test]
    fn exp_so3_matches_elementary_rotation() {
        let r = exp_so3(&Vec3::new(0.0, 0.0, 0.4));
        let want = crate::pose::elementary(2, 0.4);
        assert!((r - want).amax() < 1e-15);
        let tiny = exp_so3(&Vec3::new(1e-8, 0.0, 0.0));
        assert!((tiny - crate::pose::elementary(0, 1e-8)).amax() < 1e-20);
    }
}
