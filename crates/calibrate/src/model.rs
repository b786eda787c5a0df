//! Measurements and the measurement models: what was measured, in which frame, and which
//! parameters a set-up leaves to identify.
//!
//! Owns the data types (a row: joint readings, the observation, the tool length, its file
//! line), the three models of notes-mechanism.md §7.1 (full pose → IK residual; TCP position →
//! FK residual; fixture constraint with joint readings only, after Abtahi et al. 2009/2010 at
//! Sharif) and the rule that picks the gauge parameters (`params.rs`) from the data.

use std::collections::BTreeSet;

use kinematics::{Joints, Pose, Vec3};

use crate::params::{
    GAUGE_BASE_ROTATION_X, GAUGE_BASE_TRANSLATION, GAUGE_PLATFORM_SPIN, GAUGE_PLATFORM_TILT,
};

/// The measurement model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Model {
    /// Full 6-DOF TCP pose; residual q_meas − IK(χ_meas; D) (Zhuang, Yan & Masory 1998).
    Pose,
    /// TCP position; residual y_meas − T·FK(q_meas; D) with registration T.
    Position,
    /// Joint readings only, the TCP held in fixed cups or touching planes.
    Constraint,
}

impl Model {
    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Model::Pose => "pose",
            Model::Position => "position",
            Model::Constraint => "constraint",
        }
    }
}

/// Where the observations are expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Frame {
    /// Already in the machine (base) frame.
    Machine,
    /// In the instrument's own frame: 6 registration parameters are identified as well.
    Instrument,
}

/// A fixture of the constraint model; rows naming the same fixture share its unknowns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Fixture {
    /// A ball cup: the TCP sits at one unknown fixed point (3 unknowns).
    Cup(u32),
    /// A plane the TCP touches: n·x = d with n and d unknown (3 unknowns).
    Plane(u32),
}

impl std::fmt::Display for Fixture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fixture::Cup(k) => write!(f, "c{k}"),
            Fixture::Plane(k) => write!(f, "p{k}"),
        }
    }
}

/// What one row observed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Observed {
    /// The TCP pose (radians inside).
    Pose(Pose),
    /// The TCP position (mm).
    Point(Vec3),
    /// The fixture the TCP was held at.
    Fixture(Fixture),
}

/// One measurement row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Joint readings (mm).
    pub q: Joints,
    /// The observation.
    pub observed: Observed,
    /// Tool length (mm) along the platform's −z: TCP = P + R·[0, 0, −L] (DESIGN.md §2).
    pub tool: f64,
    /// The 1-based line in the measurement file (0 for generated data).
    pub line: usize,
}

impl Measurement {
    /// The model this row belongs to.
    pub fn model(&self) -> Model {
        match self.observed {
            Observed::Pose(_) => Model::Pose,
            Observed::Point(_) => Model::Position,
            Observed::Fixture(_) => Model::Constraint,
        }
    }
}

/// The noise the pose model weights its residuals by (standard deviations).
///
/// The IK residual of a noisy pose is J·ε (ε the pose noise, J = ∂q/∂χ): correlated and of
/// pose-dependent size. Weighting each pose's 6 residuals by Cov^{-1/2}, Cov = J·Σ_χ·Jᵀ +
/// σ_q²·I, makes the least squares the Gauss–Markov (minimum-variance) estimate (Wampler,
/// Hollerbach & Arai 1995 weight their implicit-loop residuals the same way). Only the ratios
/// matter for the estimate; the residuals are scaled back to mm of `position`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// TCP position (mm, each coordinate).
    pub position: f64,
    /// Orientation (rad, about each axis).
    pub angle: f64,
    /// Joint readings (mm).
    pub joint: f64,
}

impl Default for Noise {
    /// A laser tracker with a 6-DOF probe: 10 µm, 10 µm over 200 mm, 1 µm encoders
    /// (notes-mechanism.md §7.3).
    fn default() -> Self {
        Noise {
            position: 0.010,
            angle: 0.010 / 200.0,
            joint: 0.001,
        }
    }
}

/// What to identify from a data set.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    /// The model.
    pub model: Model,
    /// The frame of the observations (constraints have none).
    pub frame: Frame,
    /// Parameters held at nominal (indices into the 42), ascending.
    pub held: Vec<usize>,
    /// The noise that weights pose rows.
    pub noise: Noise,
}

impl Setup {
    /// The set-up with the gauge parameters that the data leave free (notes-mechanism.md §7.2):
    /// an instrument frame or fixtures hide the base translation and its rotation about X;
    /// position-type data with one tool length hide the platform orientation (with two or more
    /// tool lengths only its spin about the tool axis).
    pub fn new(model: Model, frame: Frame, rows: &[Measurement]) -> Setup {
        let mut held = BTreeSet::new();
        let external = model == Model::Constraint || frame == Frame::Instrument;
        if external {
            held.extend(GAUGE_BASE_TRANSLATION);
            held.insert(GAUGE_BASE_ROTATION_X);
        }
        if model != Model::Pose {
            held.insert(GAUGE_PLATFORM_SPIN);
            if distinct_tools(rows) < 2 {
                held.extend(GAUGE_PLATFORM_TILT);
            }
        }
        Setup {
            model,
            frame: if model == Model::Constraint {
                Frame::Machine
            } else {
                frame
            },
            held: held.into_iter().collect(),
            noise: Noise::default(),
        }
    }

    /// The same set-up with every parameter free (for the gauge analysis).
    pub fn all_free(&self) -> Setup {
        Setup {
            held: Vec::new(),
            ..self.clone()
        }
    }

    /// The free parameter indices, ascending.
    pub fn free(&self) -> Vec<usize> {
        (0..crate::PARAMS)
            .filter(|i| !self.held.contains(i))
            .collect()
    }

    /// Whether 6 registration parameters are identified.
    pub fn registered(&self) -> bool {
        self.frame == Frame::Instrument && self.model != Model::Constraint
    }
}

/// The number of distinct tool lengths (1 µm apart or more).
pub fn distinct_tools(rows: &[Measurement]) -> usize {
    let mut t: Vec<f64> = rows.iter().map(|m| m.tool).collect();
    t.sort_by(f64::total_cmp);
    t.dedup_by(|a, b| (*a - *b).abs() < 1e-3);
    t.len()
}
