//! Calibration errors: typed, with the measurement-file line where one row is to blame.

use kinematics::{FkError, IkError};

use crate::identify::Identifiability;
use crate::model::Model;

/// Why a calibration (fit, plan or simulation) failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CalibError {
    /// Fewer equations than unknowns, or no rows at all.
    #[error(
        "too few measurements for the {model} model: {rows} rows give {equations} equations for \
         {unknowns} unknowns (at least {needed} rows needed)"
    )]
    TooFewMeasurements {
        /// The model.
        model: &'static str,
        /// Rows given.
        rows: usize,
        /// Scalar equations they give.
        equations: usize,
        /// Unknowns to identify.
        unknowns: usize,
        /// The minimum number of rows.
        needed: usize,
    },
    /// Rows of different models in one data set.
    #[error("line {line}: a {found} row in a {expected} data set")]
    MixedModels {
        /// The offending row's line.
        line: usize,
        /// Its model.
        found: &'static str,
        /// The data set's model.
        expected: &'static str,
    },
    /// A measured pose has no inverse kinematics with the nominal geometry.
    #[error("line {line}: the measured pose is unreachable with the nominal geometry: {source}")]
    Unreachable {
        /// The row's line.
        line: usize,
        /// Why.
        source: IkError,
    },
    /// The joint readings of a row have no forward kinematics with the nominal geometry.
    #[error("line {line}: no forward kinematics for these joint readings: {source}")]
    Fk {
        /// The row's line.
        line: usize,
        /// Why.
        source: FkError,
    },
    /// The identification Jacobian is rank-deficient: the data cannot identify the unknowns.
    #[error("{}", .0.summary())]
    Unidentifiable(Box<Identifiability>),
    /// The optimiser stopped without convergence.
    #[error("Levenberg-Marquardt did not converge ({reason}) after {evaluations} evaluations")]
    NoConvergence {
        /// The optimiser's termination reason.
        reason: String,
        /// Residual evaluations used.
        evaluations: usize,
    },
    /// The identified geometry does not give a machine (home pose unreachable).
    #[error("the identified geometry cannot reach the home pose: {0}")]
    BadGeometry(IkError),
    /// The workspace gave too few poses that pass every check.
    #[error("found only {found} of {wanted} poses inside the workspace after {tries} tries")]
    Workspace {
        /// Poses found.
        found: usize,
        /// Poses wanted.
        wanted: usize,
        /// Samples drawn.
        tries: usize,
    },
    /// An option out of its range.
    #[error("{0}")]
    Option(&'static str),
}

impl CalibError {
    pub(crate) fn mixed(line: usize, found: Model, expected: Model) -> CalibError {
        CalibError::MixedModels {
            line,
            found: found.name(),
            expected: expected.name(),
        }
    }
}
