//! Kinematic calibration of a Hexaglide: identify the machine's real geometry D (42 numbers)
//! from measurements (issue 8; notes-mechanism.md §7).
//!
//! Owns the three measurement models of §7.1 — full 6-DOF pose with the inverse-kinematics
//! residual q_meas − IK(χ_meas; D) (Zhuang, Yan & Masory 1998: closed form, 42 identifiable),
//! TCP position in the instrument's frame with the forward-kinematics residual and 6
//! registration parameters (35 identifiable, 37 with two tool lengths), and fixture
//! constraints with joint readings only (ball cups, planes; after Abtahi et al. 2009/2010) —
//! their analytic parameter Jacobians, Levenberg–Marquardt identification with column scaling,
//! the identifiability analysis (SVD, rank, O1 of Borm & Menq 1991, the invisible frame motions
//! in words), D-optimal pose planning, simulated campaigns, and the measurement-file format.
//! Does not know the command line (`cli`) or the machine-file syntax beyond `machine`'s API.
//!
//! Decision: gauge freedoms are removed by holding parameters at their nominal values (S2x,
//! S2y, S2z, S3z, B2x, B3z, B5z as DESIGN.md §2 says), and the SVD then *checks* that the rest
//! is identifiable. Rejected: eliminating unidentifiable directions automatically inside the
//! optimiser (a truncated SVD, or the QR elimination of Besnard & Khalil 2001 run unattended),
//! which would call an unidentifiable set-up "converged"; here it is an error that says what
//! cannot be seen.

mod align;
mod error;
mod fit;
mod identify;
pub mod io;
mod model;
mod params;
mod plan;
mod problem;
mod sensitivity;
pub mod simulate;

pub use align::{Rigid, best_plane, best_rigid};
pub use error::CalibError;
pub use fit::{Fit, ParameterChange, RowErrors, fit, fit_setup, row_errors};
pub use identify::{Identifiability, MAX_UNCERTAINTY, Motion, RANK_TOLERANCE, analyse};
pub use model::{Fixture, Frame, Measurement, Model, Noise, Observed, Setup, distinct_tools};
pub use params::{PARAMS, param_index, param_name};
pub use plan::{Plan, PlanOptions, plan};
pub use problem::{ANGLE_SCALE, Extras};
pub use sensitivity::{
    IkSensitivity, ParamJacobian, TcpParamJacobian, fk_tcp_sensitivity, ik_sensitivity,
};
