//! Planner errors: each names the source line and the reason (which arm, which limit).
//!
//! Owns [`PlanError`]. A workspace violation carries every violated limit of the first
//! offending pose (notes-style.md §2.5) and the pose itself (mm, radians).

use kinematics::{Pose, Violation};

/// Why a program cannot be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The path leaves the workspace.
    #[error("line {line}: the path leaves the workspace at s = {s:.3} mm: {}", list(.violations))]
    Workspace {
        /// Source line of the move.
        line: u32,
        /// Path parameter (mm from program start) of the first offending point.
        s: f64,
        /// TCP pose there.
        pose: Pose,
        /// Every violated limit there.
        violations: Vec<Violation>,
    },
    /// An arc whose end is not on its circle, or of zero radius.
    #[error("line {line}: bad arc: {reason}")]
    BadArc {
        /// Source line.
        line: u32,
        /// What is wrong.
        reason: ArcProblem,
    },
    /// A feed that is zero, negative or not finite.
    #[error("line {line}: feed {feed} is not a positive number")]
    BadFeed {
        /// Source line.
        line: u32,
        /// The feed as given.
        feed: f64,
    },
    /// A pose, centre, tolerance or dwell that is not finite (or a negative dwell/tolerance).
    #[error("line {line}: {what} is not a finite, non-negative number")]
    NotFinite {
        /// Source line.
        line: u32,
        /// Which value.
        what: &'static str,
    },
    /// The limits are not all positive and finite (or the configuration's filter factor and
    /// acceleration share are out of range).
    #[error("limits must be positive finite numbers")]
    BadLimits,
    /// A move after `finish`.
    #[error("line {line}: move pushed after finish")]
    Finished {
        /// Source line.
        line: u32,
    },
}

/// What is wrong with an arc.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ArcProblem {
    /// Start and centre coincide.
    #[error("radius {radius:.6} mm is too small")]
    ZeroRadius {
        /// Start radius.
        radius: f64,
    },
    /// End radius differs from start radius.
    #[error("end radius {end:.6} mm differs from start radius {start:.6} mm")]
    RadiusMismatch {
        /// Start radius (mm).
        start: f64,
        /// End radius (mm).
        end: f64,
    },
    /// The normal is zero or not finite.
    #[error("normal is not a unit vector")]
    BadNormal,
    /// `turns` is 0.
    #[error("turns must be at least 1")]
    ZeroTurns,
}

fn list(v: &[Violation]) -> String {
    let parts: Vec<String> = v.iter().map(|x| x.to_string()).collect();
    parts.join("; ")
}
