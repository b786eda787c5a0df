//! The fit: Levenberg–Marquardt on the identification problem, with an identifiability check
//! before it and uncertainties and residual figures after it.
//!
//! Owns the optimiser settings (the `levenberg-marquardt` crate, a MINPACK port: trust region
//! with its own adaptive column scaling on top of the physical scaling of `problem.rs`), the
//! refusal to fit an unidentifiable set-up (CalibError::Unidentifiable, never "converged"), the
//! covariance σ̂²·(JᵀJ)⁻¹ with σ̂² = ‖r‖²/(m − n) (from the SVD at the solution), and the
//! per-row TCP errors before and after, on the fit data and on validation data. Tests:
//! `tests/calibration.rs`.

use kinematics::{Geometry, Hexaglide, Tool, Vec3};
use levenberg_marquardt::LevenbergMarquardt;
use nalgebra::DVector;

use crate::align::{Rigid, best_plane};
use crate::error::CalibError;
use crate::identify::{Identifiability, analyse};
use crate::model::{Fixture, Frame, Measurement, Model, Observed, Setup};
use crate::params::param_name;
use crate::problem::{Extras, Problem};

/// One parameter's change.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterChange {
    /// Index into the 42.
    pub index: usize,
    /// Name (`S2x`).
    pub name: String,
    /// Nominal value (mm).
    pub nominal: f64,
    /// Identified value (mm).
    pub identified: f64,
    /// Standard uncertainty (mm); `None` for a parameter held at nominal.
    pub sigma: Option<f64>,
}

/// Per-row TCP errors (mm): the distance between the measured and the modelled TCP.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RowErrors {
    /// One per row.
    pub rows: Vec<f64>,
}

impl RowErrors {
    /// Mean (mm).
    pub fn mean(&self) -> f64 {
        self.rows.iter().sum::<f64>() / self.rows.len().max(1) as f64
    }

    /// Maximum (mm).
    pub fn max(&self) -> f64 {
        self.rows.iter().copied().fold(0.0, f64::max)
    }

    /// Root mean square (mm).
    pub fn rms(&self) -> f64 {
        (self.rows.iter().map(|e| e * e).sum::<f64>() / self.rows.len().max(1) as f64).sqrt()
    }
}

/// The result of a fit.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The set-up fitted.
    pub setup: Setup,
    /// The identified geometry.
    pub geometry: Geometry,
    /// The nominal machine with the identified geometry.
    pub machine: Hexaglide,
    /// The identified extras (registration, fixtures).
    pub extras: Extras,
    /// The registration the nominal geometry fits best (closed form), for "before" figures.
    pub nominal_registration: Rigid,
    /// Every parameter, with its change and uncertainty.
    pub changes: Vec<ParameterChange>,
    /// Identifiability at the nominal geometry.
    pub identifiability: Identifiability,
    /// TCP errors on the fit data, nominal geometry.
    pub before: RowErrors,
    /// TCP errors on the fit data, identified geometry.
    pub after: RowErrors,
    /// RMS of the optimiser's residual vector before and after (mm).
    pub residual_rms: (f64, f64),
    /// Residual evaluations of the optimiser.
    pub evaluations: usize,
    /// The optimiser's termination reason.
    pub termination: String,
}

/// Fits `rows` (one model) with the gauge choice of [`Setup::new`]; `frame` says where the
/// observations of pose and position rows are expressed.
pub fn fit(base: &Hexaglide, rows: &[Measurement], frame: Frame) -> Result<Fit, CalibError> {
    let model = rows.first().map_or(Model::Position, Measurement::model);
    fit_setup(base, Setup::new(model, frame, rows), rows)
}

/// Fits with an explicit set-up.
pub fn fit_setup(base: &Hexaglide, setup: Setup, rows: &[Measurement]) -> Result<Fit, CalibError> {
    let problem = Problem::new(base, setup.clone(), rows)?;
    let identifiability = analyse(base, &setup, rows)?;
    if !identifiability.full_rank() {
        return Err(CalibError::Unidentifiable(Box::new(identifiability)));
    }
    let nominal_registration = problem.extras_at(&DVector::zeros(problem.n)).registration;
    let start = problem.evaluate(&DVector::zeros(problem.n));
    let rms0 = start.as_ref().map_or(f64::NAN, |e| rms(&e.r));
    let (problem, report) = LevenbergMarquardt::new()
        .with_ftol(1e-12)
        .with_xtol(1e-12)
        .with_gtol(1e-12)
        .minimize(problem);
    let termination = format!("{:?}", report.termination);
    let ok = report.termination.was_successful()
        || matches!(
            report.termination,
            levenberg_marquardt::TerminationReason::NoImprovementPossible(_)
        );
    let Some(last) = problem.last.as_ref().filter(|_| ok) else {
        return Err(CalibError::NoConvergence {
            reason: termination,
            evaluations: problem.evaluations,
        });
    };
    let x = problem.x.clone();
    let geometry = problem.geometry_at(&x);
    let machine = base
        .with_geometry(geometry)
        .map_err(CalibError::BadGeometry)?;
    let extras = problem.extras_at(&x);

    // Covariance in scaled units from the SVD at the solution: V·Σ⁻²·Vᵀ·σ̂².
    let (m, n) = (problem.m, problem.n);
    let dof = (m - n).max(1) as f64;
    let s2 = last.r.norm_squared() / dof;
    let svd = last.j.clone().svd(false, true);
    let mut var = vec![f64::INFINITY; n];
    if let Some(vt) = svd.v_t.as_ref() {
        for (j, v) in var.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (k, &s) in svd.singular_values.iter().enumerate() {
                acc += (vt[(k, j)] / s).powi(2);
            }
            *v = acc * s2;
        }
    }
    let nominal = base.geometry().to_params();
    let identified = geometry.to_params();
    let changes = (0..crate::PARAMS)
        .map(|i| ParameterChange {
            index: i,
            name: param_name(i),
            nominal: nominal[i],
            identified: identified[i],
            sigma: problem
                .free
                .iter()
                .position(|&f| f == i)
                .map(|j| var[j].sqrt() * problem.scale(j)),
        })
        .collect();
    let before = row_errors(base, rows, &nominal_registration, model_frame(&setup))?;
    let after = row_errors(&machine, rows, &extras.registration, model_frame(&setup))?;
    Ok(Fit {
        setup,
        geometry,
        machine,
        nominal_registration,
        extras,
        changes,
        identifiability,
        before,
        after,
        residual_rms: (rms0, rms(&last.r)),
        evaluations: problem.evaluations,
        termination,
    })
}

fn rms(r: &DVector<f64>) -> f64 {
    (r.norm_squared() / r.len().max(1) as f64).sqrt()
}

fn model_frame(setup: &Setup) -> bool {
    setup.registered()
}

impl Fit {
    /// TCP errors on further rows of the same model (validation), (nominal, identified): with
    /// the registration of the fit; fixtures of the validation rows are fitted in closed form.
    pub fn validate(
        &self,
        base: &Hexaglide,
        rows: &[Measurement],
    ) -> Result<(RowErrors, RowErrors), CalibError> {
        for r in rows {
            if r.model() != self.setup.model {
                return Err(CalibError::mixed(r.line, r.model(), self.setup.model));
            }
        }
        let reg = model_frame(&self.setup);
        Ok((
            row_errors(base, rows, &self.nominal_registration, reg)?,
            row_errors(&self.machine, rows, &self.extras.registration, reg)?,
        ))
    }
}

/// Per-row TCP errors of `machine` on `rows`. Pose rows: |TCP of FK(q) − measured TCP| (the
/// measurement mapped machine ← instrument when registered); position rows: |y − T·TCP|;
/// fixtures: distance to the cup centre or plane fitted in closed form to these rows.
pub fn row_errors(
    machine: &Hexaglide,
    rows: &[Measurement],
    registration: &Rigid,
    registered: bool,
) -> Result<RowErrors, CalibError> {
    let mut guess = machine.home_pose();
    let mut tcp = Vec::with_capacity(rows.len());
    for r in rows {
        let sol = crate::sensitivity::fk_robust(machine, &r.q, &guess).map_err(|source| {
            CalibError::Fk {
                line: r.line,
                source,
            }
        })?;
        guess = sol.pose;
        tcp.push(sol.pose.platform_to_tcp(Tool::new(r.tool)).pos);
    }
    let mut out = Vec::with_capacity(rows.len());
    for (r, x) in rows.iter().zip(&tcp) {
        let e = match r.observed {
            Observed::Pose(p) => {
                let meas = if registered {
                    registration.apply(&p.pos)
                } else {
                    p.pos
                };
                (x - meas).norm()
            }
            Observed::Point(y) => {
                let pred = if registered {
                    registration.apply(x)
                } else {
                    *x
                };
                (y - pred).norm()
            }
            Observed::Fixture(f) => {
                let pts: Vec<Vec3> = rows
                    .iter()
                    .zip(&tcp)
                    .filter(|(o, _)| o.observed == Observed::Fixture(f))
                    .map(|(_, p)| *p)
                    .collect();
                match f {
                    Fixture::Cup(_) => {
                        let c = pts.iter().fold(Vec3::zeros(), |a, b| a + b) / pts.len() as f64;
                        (x - c).norm()
                    }
                    Fixture::Plane(_) => {
                        let (n, d) = best_plane(&pts, &Vec3::z());
                        (n.dot(x) - d).abs()
                    }
                }
            }
        };
        out.push(e);
    }
    Ok(RowErrors { rows: out })
}
