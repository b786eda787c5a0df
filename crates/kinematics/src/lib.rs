//! Hexaglide kinematics: pure maths from a platform pose to six slider positions and back.
//!
//! Owns the pose type (radians inside), the geometry D (42 numbers + branch signs), closed-form
//! inverse kinematics with each arm's Type-I margin, the analytic Jacobians J_x, J_q and ∂q/∂χ,
//! damped-Newton forward kinematics, the workspace check that lists every violated limit of a
//! pose, and the [`Kinematics`] trait through which the planner and the controller see a machine.
//! Does not know the machine file, G-code, time or I/O (architecture invariant 2).
//!
//! Decision: FK works on the rotation matrix with a multiplicative update R ← exp([δω]×)·R and
//! converts to Euler angles only at the end. Rejected: Newton on the Euler angles with the
//! twist Jacobian used as if it were ∂q/∂χ, which is what loses LinuxCNC's `genhexkins` its
//! quadratic convergence once the platform is tilted.
//!
//! `no_std`: build with `--no-default-features --features libm`.
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!("enable the `std` feature or the `libm` feature");

mod cartesian;
mod fk;
mod geometry;
mod ik;
mod jacobian;
pub(crate) mod math;
mod pose;
mod traits;
pub mod units;
mod workspace;

pub use cartesian::Cartesian;
pub use fk::{FkError, FkOptions, FkSolution};
pub use geometry::{Arm, ArmGeometry, Geometry, Hexaglide};
pub use ik::{IkError, IkSolution};
pub use jacobian::Jacobians;
pub use pose::{Pose, Tool};
pub use traits::{Kinematics, PathDerivatives};
pub use workspace::{ConeJoint, Limits, Violation};

/// Six joint values (slider positions in mm for a Hexaglide).
pub type Joints = nalgebra::Vector6<f64>;
/// A 6×6 matrix (Jacobians).
pub type Matrix6 = nalgebra::Matrix6<f64>;
/// A 3-vector (positions in mm).
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 3×3 rotation matrix.
pub type Mat3 = nalgebra::Matrix3<f64>;
