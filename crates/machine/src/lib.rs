//! The machine file: a Hexaglide's geometry, limits, drives, encoders and MCU data in TOML
//! (millimetres and degrees), loaded into a validated [`Machine`].
//!
//! Owns the file format (`machines/default.toml` is the reference and is embedded here as the
//! default), validation with the file, line and column of every problem, the report on the
//! source paper's frame conventions, and writing a machine file back with a new geometry
//! (calibration) without disturbing its comments or layout. Degrees become radians here, through
//! `kinematics::units`; everything this crate hands out is in mm, radians and seconds.
//!
//! Decision: validation runs on a raw, span-carrying parse (`toml::Spanned`) and then builds
//! plain structs, so an error can point at the offending value. Rejected: deserialising straight
//! into the final types, which leaves semantic errors (a duplicated joint, a negative arm length)
//! without a location.

// A load error carries the file text for diagnostics; it happens once per load, so its size
// does not matter and boxing it would only make matching on it clumsier.
#![allow(clippy::result_large_err)]

mod error;
mod model;
mod raw;

pub use error::{LoadError, LoadErrorKind};
pub use model::{
    CartesianLimits, Convention, Drive, Encoder, JointLimits, Machine, Mcu, Pid, PlannerSettings,
};

/// The default machine file's text, as embedded in the binary.
pub const DEFAULT_TOML: &str = include_str!("../../../machines/default.toml");

/// The default machine (DESIGN.md §3).
pub fn default_machine() -> Machine {
    Machine::from_toml(DEFAULT_TOML, "machines/default.toml")
        .expect("the embedded default machine file is valid")
}
