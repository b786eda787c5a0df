//! The workspace check: every reason a pose is not allowed, as data the preflight reports.
//!
//! Owns the per-pose limits (slider travel, carriage distance on a rail, joint cones, Type-I
//! margin s_i/l_i, κ limit, assembly mode) and their evaluation. Checks return every violation,
//! not the first (notes-style.md §2.5). Cone axes are the home arm directions (DESIGN.md §3).

use crate::{Arm, Hexaglide, IkError, Joints, Pose, Vec3, geometry::sign, math};

/// The per-pose limits of a Hexaglide.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Slider travel per arm: (min, max) in mm.
    pub travel: [(f64, f64); 6],
    /// The rails: which two arms share one (−X slider, +X slider), with the minimum distance
    /// between their carriages (mm).
    pub rails: [(Arm, Arm, f64); 3],
    /// Half-angle of the spherical joint cone at the slider (rad), about the home arm direction.
    pub spherical_cone: f64,
    /// Half-angle of the universal joint cone at the platform (rad), about the home arm
    /// direction seen in the platform frame.
    pub universal_cone: f64,
    /// Minimum Type-I margin s_i/l_i.
    pub min_margin: f64,
    /// Maximum condition number κ of the homogenised Jacobian.
    pub max_condition: f64,
    /// The length (mm) by which angular columns are homogenised for κ.
    pub condition_length: f64,
}

impl Limits {
    /// The default machine's limits (DESIGN.md §3).
    pub fn default_machine() -> Limits {
        let a = |i| Arm::ALL[i];
        Limits {
            travel: [(-1300.0, 1300.0); 6],
            rails: [
                (a(0), a(3), 200.0),
                (a(1), a(4), 200.0),
                (a(2), a(5), 200.0),
            ],
            spherical_cone: crate::units::rad(40.0),
            universal_cone: crate::units::rad(40.0),
            min_margin: 0.25,
            max_condition: 10.0,
            condition_length: 150.0,
        }
    }
}

/// Which end of an arm a cone limit applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConeJoint {
    /// The spherical joint on the slider.
    Spherical,
    /// The universal joint on the platform.
    Universal,
}

/// One violated limit.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Violation {
    /// An arm cannot reach at all.
    #[error(transparent)]
    Ik(IkError),
    /// A slider is outside its travel.
    #[error("arm {arm}: slider at {q:.3} mm outside its travel {min:.1} … {max:.1} mm")]
    Travel {
        /// The arm.
        arm: Arm,
        /// Its slider position (mm).
        q: f64,
        /// Travel minimum (mm).
        min: f64,
        /// Travel maximum (mm).
        max: f64,
    },
    /// Two carriages on one rail are too close (or have crossed).
    #[error("rail of arms {a} and {b}: carriages {distance:.3} mm apart, minimum {min:.1} mm")]
    Carriage {
        /// The −X slider.
        a: Arm,
        /// The +X slider.
        b: Arm,
        /// q_b − q_a (mm); negative when they crossed.
        distance: f64,
        /// The minimum (mm).
        min: f64,
    },
    /// A joint is beyond its cone.
    #[error("arm {arm}: {joint:?} joint at {angle_deg:.2}° from its axis, limit {max_deg:.2}°")]
    Cone {
        /// The arm.
        arm: Arm,
        /// Which joint.
        joint: ConeJoint,
        /// Angle from the cone axis (degrees, for the report).
        angle_deg: f64,
        /// The half-angle limit (degrees).
        max_deg: f64,
    },
    /// An arm is too close to perpendicular to its rail (Type-I singularity).
    #[error("arm {arm}: Type-I margin s/l = {margin:.4} below {min:.4}")]
    TypeI {
        /// The arm.
        arm: Arm,
        /// s_i/l_i.
        margin: f64,
        /// The minimum.
        min: f64,
    },
    /// The Jacobian is too ill-conditioned (near a Type-II singularity).
    #[error("condition number κ = {kappa:.2} above {max:.2} (near a Type-II singularity)")]
    Condition {
        /// κ.
        kappa: f64,
        /// The limit.
        max: f64,
    },
    /// The pose lies in another assembly mode than home.
    #[error("assembly mode: sign(det J_x) is {found:+}, at home {home:+}")]
    AssemblyMode {
        /// The sign at home.
        home: i8,
        /// The sign here.
        found: i8,
    },
}

impl Hexaglide {
    /// Calls `sink` with every limit `pose` (platform) violates; returns the joints if the IK
    /// exists. Allocation-free, for the servo-side monitor and `no_std`.
    pub fn check_pose_with(&self, pose: &Pose, mut sink: impl FnMut(Violation)) -> Option<Joints> {
        let sol = match self.ik(pose) {
            Ok(s) => s,
            Err(e) => {
                sink(Violation::Ik(e));
                return None;
            }
        };
        let lim = &self.limits;
        let q = sol.joints;
        for arm in Arm::ALL {
            let i = arm.index();
            let (min, max) = lim.travel[i];
            if !(q[i] >= min && q[i] <= max) {
                sink(Violation::Travel {
                    arm,
                    q: q[i],
                    min,
                    max,
                });
            }
            let margin = sol.reach[i] / self.geometry.arms[i].l;
            if margin < lim.min_margin {
                sink(Violation::TypeI {
                    arm,
                    margin,
                    min: lim.min_margin,
                });
            }
        }
        for &(a, b, min) in &lim.rails {
            let distance = q[b.index()] - q[a.index()];
            if distance < min {
                sink(Violation::Carriage {
                    a,
                    b,
                    distance,
                    min,
                });
            }
        }
        let Ok(jac) = self.jacobians(pose) else {
            return Some(q);
        };
        let r = pose.rotation();
        for arm in Arm::ALL {
            let i = arm.index();
            let d = jac.arms[i] / jac.arms[i].norm();
            let axis = self.home_dirs[i];
            // The spherical joint sees the arm in the base frame; the universal joint sees it
            // in the platform frame (home R = I, so both axes are the home direction).
            let checks = [
                (ConeJoint::Spherical, d, lim.spherical_cone),
                (ConeJoint::Universal, r.transpose() * d, lim.universal_cone),
            ];
            for (joint, dir, max) in checks {
                let angle = angle_between(&dir, &axis);
                if angle > max {
                    sink(Violation::Cone {
                        arm,
                        joint,
                        angle_deg: crate::units::deg(angle),
                        max_deg: crate::units::deg(max),
                    });
                }
            }
        }
        let found = sign(jac.det_jx());
        if found != self.home_det_sign {
            sink(Violation::AssemblyMode {
                home: self.home_det_sign,
                found,
            });
        }
        if !jac.condition_below(lim.condition_length, lim.max_condition) {
            let kappa = jac.condition(lim.condition_length);
            if kappa.is_nan() || kappa > lim.max_condition {
                sink(Violation::Condition {
                    kappa,
                    max: lim.max_condition,
                });
            }
        }
        Some(q)
    }

    /// Every reason `pose` (platform) is not allowed; empty means allowed.
    #[cfg(feature = "std")]
    pub fn check_pose(&self, pose: &Pose) -> Vec<Violation> {
        let mut out = Vec::new();
        self.check_pose_with(pose, |v| out.push(v));
        out
    }
}

/// The angle between two unit vectors, robust near 0 and π.
fn angle_between(a: &Vec3, b: &Vec3) -> f64 {
    let c = a.dot(b).clamp(-1.0, 1.0);
    if c > 0.99 {
        // acos loses precision near 1: use the cross product instead.
        let s = a.cross(b).norm();
        math::atan2(s, c)
    } else {
        math::acos(c)
    }
}
