//! A trivial 6-axis Cartesian machine (identity kinematics): q = χ, angles in radians.
//!
//! Exists so that a second machine type plugs in behind [`Kinematics`] without touching the
//! callers, and as the conformance suite's reference implementation.

use crate::{
    Arm, FkError, FkSolution, IkError, Joints, Kinematics, Matrix6, PathDerivatives, Pose,
    Violation,
};

/// Identity kinematics with per-axis travel limits (mm for X Y Z, rad for A B C).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cartesian {
    /// Travel (min, max) per axis.
    pub travel: [(f64, f64); 6],
    /// The home pose.
    pub home: Pose,
}

impl Cartesian {
    /// A machine with unlimited travel, home at the origin.
    pub fn unlimited() -> Cartesian {
        Cartesian {
            travel: [(f64::NEG_INFINITY, f64::INFINITY); 6],
            home: Pose::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        }
    }
}

impl Kinematics for Cartesian {
    fn name(&self) -> &'static str {
        "cartesian"
    }

    fn home(&self) -> Pose {
        self.home
    }

    fn inverse(&self, pose: &Pose) -> Result<Joints, IkError> {
        let v = pose.to_vector();
        if v.iter().all(|x| x.is_finite()) {
            Ok(v)
        } else {
            Err(IkError::NotFinite)
        }
    }

    fn forward(&self, q: &Joints, _guess: &Pose) -> Result<FkSolution, FkError> {
        if !q.iter().all(|x| x.is_finite()) {
            return Err(FkError::NotFinite);
        }
        Ok(FkSolution {
            pose: Pose::from_vector(q),
            iterations: 0,
            residual: 0.0,
        })
    }

    fn pose_jacobian(&self, _pose: &Pose) -> Result<Matrix6, IkError> {
        Ok(Matrix6::identity())
    }

    fn path_derivatives(
        &self,
        pose: &Pose,
        d1: &nalgebra::Vector6<f64>,
        d2: &nalgebra::Vector6<f64>,
    ) -> Result<PathDerivatives, IkError> {
        Ok(PathDerivatives {
            q: self.inverse(pose)?,
            dq: *d1,
            ddq: *d2,
        })
    }

    fn check(&self, pose: &Pose, sink: &mut dyn FnMut(Violation)) -> Option<Joints> {
        let q = match self.inverse(pose) {
            Ok(q) => q,
            Err(e) => {
                sink(Violation::Ik(e));
                return None;
            }
        };
        for arm in Arm::ALL {
            let (min, max) = self.travel[arm.index()];
            let v = q[arm.index()];
            if !(v >= min && v <= max) {
                sink(Violation::Travel {
                    arm,
                    q: v,
                    min,
                    max,
                });
            }
        }
        Some(q)
    }
}
