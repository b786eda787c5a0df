//! The identification problem: unknown vector, residuals and their analytic Jacobian.
//!
//! Owns the layout of the unknowns (free structural parameters, then 6 registration parameters,
//! then 3 per fixture), their column scaling and start values, and one evaluation of every
//! row's residual and Jacobian row block (equations in `sensitivity.rs`):
//!
//! - pose:     r = q_meas − IK(T·χ_meas; D)                       (6 rows)
//! - position: r = y_meas − T·x_TCP(FK(q_meas; D))                 (3 rows)
//! - cup:      r = x_TCP(FK(q_meas; D)) − c_k                      (3 rows)
//! - plane:    r = n_k·x_TCP(FK(q_meas; D)) − d_k, |n_k| = 1       (1 row)
//!
//! T is the registration: T = (R_c(θ)·R₀, t), R_c = Rx·Ry·Rz of three small angles, R₀ and the
//! start of t from a closed-form rigid fit (`align.rs`); a plane's normal is
//! n = (n₀ + u·t₁ + v·t₂)/|·|. Column scaling: lengths in mm, angles multiplied by
//! [`ANGLE_SCALE`] mm so that every column has the units of a displacement and comparable norms
//! (Hollerbach & Wampler 1996 on scaling). Does not know the optimiser (`fit.rs`).

use std::cell::RefCell;
use std::collections::BTreeMap;

use kinematics::{Geometry, Hexaglide, Mat3, Pose, Tool, Vec3};
use nalgebra::{DMatrix, DVector};

use crate::align::{Rigid, best_plane, best_rigid};
use crate::error::CalibError;
use crate::model::{Fixture, Measurement, Observed, Setup};
use crate::sensitivity::{
    euler_rate_matrix, fk_robust, fk_tcp_sensitivity, ik_sensitivity, rotation, skew,
};

/// Angles (registration, plane normals) are scaled by this length (mm): one unit of the scaled
/// unknown is a rotation that moves a point 1 mm at 1 m.
pub const ANGLE_SCALE: f64 = 1000.0;

/// The extras' start values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Start {
    /// Registration: pose model machine ← instrument; position model instrument ← machine.
    pub reg: Rigid,
    /// Cup centres (machine frame, mm).
    pub cups: BTreeMap<u32, Vec3>,
    /// Planes: n₀, t₁, t₂, d₀.
    pub planes: BTreeMap<u32, [Vec3; 3]>,
    /// Plane offsets d₀ (mm).
    pub plane_d: BTreeMap<u32, f64>,
}

/// The current values of the extras.
#[derive(Debug, Clone, PartialEq)]
pub struct Extras {
    /// The registration (identity in the machine frame).
    pub registration: Rigid,
    /// Cup centres.
    pub cups: BTreeMap<u32, Vec3>,
    /// Planes (unit normal, offset).
    pub planes: BTreeMap<u32, (Vec3, f64)>,
}

/// Residuals and Jacobian at one point.
#[derive(Debug, Clone)]
pub(crate) struct Evaluation {
    pub r: DVector<f64>,
    pub j: DMatrix<f64>,
}

/// The problem for one data set and set-up.
pub(crate) struct Problem<'a> {
    pub base: &'a Hexaglide,
    pub rows: &'a [Measurement],
    pub free: Vec<usize>,
    pub reg: Option<usize>,
    pub fixtures: BTreeMap<Fixture, usize>,
    pub n: usize,
    pub m: usize,
    pub start: Start,
    pub x: DVector<f64>,
    pub last: Option<Evaluation>,
    /// Pose rows: the whitening σ_p·Cov^{-1/2} of their residuals (`model::Noise`).
    weights: Vec<Option<kinematics::Matrix6>>,
    /// FK warm starts, one per row.
    warm: RefCell<Vec<Pose>>,
    /// Residual evaluations done.
    pub evaluations: usize,
}

fn rows_of(m: &Measurement) -> usize {
    match m.observed {
        Observed::Pose(_) => 6,
        Observed::Point(_) | Observed::Fixture(Fixture::Cup(_)) => 3,
        Observed::Fixture(Fixture::Plane(_)) => 1,
    }
}

/// Two unit vectors completing `n` to an orthonormal basis.
fn tangents(n: &Vec3) -> (Vec3, Vec3) {
    let a = if n.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let t1 = n.cross(&a).normalize();
    (t1, n.cross(&t1))
}

impl<'a> Problem<'a> {
    /// Lays out the unknowns and finds start values with the nominal geometry of `base`.
    pub fn new(
        base: &'a Hexaglide,
        setup: Setup,
        rows: &'a [Measurement],
    ) -> Result<Problem<'a>, CalibError> {
        let Some(first) = rows.first() else {
            return Err(CalibError::TooFewMeasurements {
                model: setup.model.name(),
                rows: 0,
                equations: 0,
                unknowns: 0,
                needed: 1,
            });
        };
        for r in rows {
            if r.model() != setup.model {
                return Err(CalibError::mixed(r.line, r.model(), first.model()));
            }
        }
        let free = setup.free();
        let mut n = free.len();
        let reg = setup.registered().then(|| {
            n += 6;
            n - 6
        });
        let mut fixtures = BTreeMap::new();
        for r in rows {
            if let Observed::Fixture(f) = r.observed {
                fixtures.entry(f).or_insert_with(|| {
                    n += 3;
                    n - 3
                });
            }
        }
        let m: usize = rows.iter().map(rows_of).sum();
        if m < n {
            let per = rows_of(first);
            return Err(CalibError::TooFewMeasurements {
                model: setup.model.name(),
                rows: rows.len(),
                equations: m,
                unknowns: n,
                needed: n.div_ceil(per),
            });
        }
        // Nominal platform poses: IK-side rows check reachability, FK-side rows solve FK.
        let home = base.home_pose();
        let mut warm = Vec::with_capacity(rows.len());
        let mut tcp = Vec::with_capacity(rows.len());
        for r in rows {
            match r.observed {
                Observed::Pose(p) => {
                    let plat = p.tcp_to_platform(Tool::new(r.tool));
                    warm.push(plat);
                    tcp.push(p.pos);
                }
                _ => {
                    let guess = warm.last().copied().unwrap_or(home);
                    let sol = fk_robust(base, &r.q, &guess).map_err(|source| CalibError::Fk {
                        line: r.line,
                        source,
                    })?;
                    warm.push(sol.pose);
                    tcp.push(sol.pose.platform_to_tcp(Tool::new(r.tool)).pos);
                }
            }
        }
        let mut start = Start {
            reg: Rigid::identity(),
            cups: BTreeMap::new(),
            planes: BTreeMap::new(),
            plane_d: BTreeMap::new(),
        };
        if setup.registered() {
            match setup.model {
                crate::Model::Pose => {
                    // Machine ← instrument, fitted on the platform origins: the nominal FK of
                    // the joint readings gives the machine-frame side.
                    let mut inst = Vec::new();
                    let mut mach = Vec::new();
                    for (r, w) in rows.iter().zip(&warm) {
                        let sol = fk_robust(base, &r.q, w).map_err(|source| CalibError::Fk {
                            line: r.line,
                            source,
                        })?;
                        inst.push(w.pos);
                        mach.push(sol.pose.pos);
                    }
                    start.reg = best_rigid(&inst, &mach);
                    for (w, r) in warm.iter_mut().zip(rows) {
                        if let Ok(sol) = fk_robust(base, &r.q, w) {
                            *w = sol.pose;
                        }
                    }
                }
                _ => {
                    let y: Vec<Vec3> = rows
                        .iter()
                        .map(|r| match r.observed {
                            Observed::Point(p) => p,
                            _ => Vec3::zeros(),
                        })
                        .collect();
                    start.reg = best_rigid(&tcp, &y);
                }
            }
        }
        for f in fixtures.keys() {
            let pts: Vec<Vec3> = rows
                .iter()
                .zip(&tcp)
                .filter(|(r, _)| r.observed == Observed::Fixture(*f))
                .map(|(_, x)| *x)
                .collect();
            match *f {
                Fixture::Cup(k) => {
                    let c = pts.iter().fold(Vec3::zeros(), |a, b| a + b) / pts.len() as f64;
                    start.cups.insert(k, c);
                }
                Fixture::Plane(k) => {
                    let (nrm, d) = best_plane(&pts, &Vec3::z());
                    let (t1, t2) = tangents(&nrm);
                    start.planes.insert(k, [nrm, t1, t2]);
                    start.plane_d.insert(k, d);
                }
            }
        }
        // Pose rows: the measured pose (in the machine frame) must be reachable.
        for r in rows {
            if let Observed::Pose(p) = r.observed {
                let plat = p.tcp_to_platform(Tool::new(r.tool));
                let pose = if setup.registered() {
                    let rot = start.reg.r * plat.rotation();
                    Pose::from_rotation(start.reg.apply(&plat.pos), &rot, &plat.angles)
                } else {
                    plat
                };
                base.ik(&pose).map_err(|source| CalibError::Unreachable {
                    line: r.line,
                    source,
                })?;
            }
        }
        let mut weights = Vec::with_capacity(rows.len());
        for r in rows {
            weights.push(match r.observed {
                Observed::Pose(tcp) => Some(pose_weight(base, &setup, &start, &tcp, r.tool)),
                _ => None,
            });
        }
        let mut p = Problem {
            base,
            rows,
            free,
            reg,
            fixtures,
            n,
            m,
            start,
            x: DVector::zeros(n),
            last: None,
            warm: RefCell::new(warm),
            weights,
            evaluations: 0,
        };
        // The optimiser asks for residuals and Jacobian at the start without `set_params`.
        p.last = p.evaluate(&p.x);
        Ok(p)
    }

    /// The physical change per unit of scaled unknown j.
    pub fn scale(&self, j: usize) -> f64 {
        match self.reg {
            Some(o) if (o + 3..o + 6).contains(&j) => 1.0 / ANGLE_SCALE,
            _ => {
                let plane_angle = self
                    .fixtures
                    .iter()
                    .any(|(f, &o)| matches!(f, Fixture::Plane(_)) && (j == o || j == o + 1));
                if plane_angle { 1.0 / ANGLE_SCALE } else { 1.0 }
            }
        }
    }

    /// The 42 parameters at scaled unknowns `x`.
    pub fn params_at(&self, x: &DVector<f64>) -> [f64; 42] {
        let mut p = self.base.geometry().to_params();
        for (j, &i) in self.free.iter().enumerate() {
            p[i] += x[j];
        }
        p
    }

    /// The geometry at `x`.
    pub fn geometry_at(&self, x: &DVector<f64>) -> Geometry {
        self.base.geometry().with_params(&self.params_at(x))
    }

    /// The registration rotation parts at `x`: (θ, R = R_c(θ)·R₀, t).
    fn registration_at(&self, x: &DVector<f64>) -> (Vec3, Mat3, Vec3) {
        match self.reg {
            Some(o) => {
                let theta = Vec3::new(x[o + 3], x[o + 4], x[o + 5]) / ANGLE_SCALE;
                let t = self.start.reg.t + Vec3::new(x[o], x[o + 1], x[o + 2]);
                (theta, rotation(&theta) * self.start.reg.r, t)
            }
            None => (Vec3::zeros(), Mat3::identity(), Vec3::zeros()),
        }
    }

    /// Plane k at `x`: (m = n₀ + u·t₁ + v·t₂, n = m/|m|, d).
    fn plane_at(&self, x: &DVector<f64>, k: u32, o: usize) -> (Vec3, Vec3, f64) {
        let [n0, t1, t2] = self.start.planes[&k];
        let m = n0 + t1 * (x[o] / ANGLE_SCALE) + t2 * (x[o + 1] / ANGLE_SCALE);
        (m, m.normalize(), self.start.plane_d[&k] + x[o + 2])
    }

    /// The extras at `x`.
    pub fn extras_at(&self, x: &DVector<f64>) -> Extras {
        let (_, r, t) = self.registration_at(x);
        let mut cups = BTreeMap::new();
        let mut planes = BTreeMap::new();
        for (f, &o) in &self.fixtures {
            match *f {
                Fixture::Cup(k) => {
                    cups.insert(k, self.start.cups[&k] + Vec3::new(x[o], x[o + 1], x[o + 2]));
                }
                Fixture::Plane(k) => {
                    let (_, n, d) = self.plane_at(x, k, o);
                    planes.insert(k, (n, d));
                }
            }
        }
        Extras {
            registration: Rigid { r, t },
            cups,
            planes,
        }
    }

    /// Residuals and Jacobian at `x`; `None` when the geometry stops being a machine or a row's
    /// kinematics fails (the optimiser then rejects the step).
    pub fn evaluate(&self, x: &DVector<f64>) -> Option<Evaluation> {
        let g = self.geometry_at(x);
        let fk_side = self
            .rows
            .iter()
            .any(|r| !matches!(r.observed, Observed::Pose(_)));
        let machine = if fk_side {
            Some(self.base.with_geometry(g).ok()?)
        } else {
            None
        };
        let (theta, rr, t) = self.registration_at(x);
        let e = euler_rate_matrix(&theta) / ANGLE_SCALE;
        let mut r = DVector::zeros(self.m);
        let mut j = DMatrix::zeros(self.m, self.n);
        let mut warm = self.warm.borrow_mut();
        let mut at = 0;
        for (k, row) in self.rows.iter().enumerate() {
            match row.observed {
                Observed::Pose(tcp) => {
                    let plat = tcp.tcp_to_platform(Tool::new(row.tool));
                    let (p, rot) = if self.reg.is_some() {
                        (rr * plat.pos + t, rr * plat.rotation())
                    } else {
                        (plat.pos, plat.rotation())
                    };
                    let s = ik_sensitivity(&g, &p, &rot)?;
                    let w = self.weights[k].unwrap_or_else(kinematics::Matrix6::identity);
                    let rq = w * (row.q - s.q);
                    let dq = w * s.dq_dp;
                    for i in 0..6 {
                        r[at + i] = rq[i];
                        for (c, &pi) in self.free.iter().enumerate() {
                            j[(at + i, c)] = -dq[(i, pi)];
                        }
                    }
                    if let Some(o) = self.reg {
                        // dq = J_v·dt + (J_ω − J_v·[P − t]×)·ω, ω = E·dθ.
                        let jv = s.twist.fixed_view::<6, 3>(0, 0).into_owned();
                        let jw = s.twist.fixed_view::<6, 3>(0, 3).into_owned();
                        let dth = w * (jw - jv * skew(&(p - t))) * e;
                        let jv = w * jv;
                        for i in 0..6 {
                            for c in 0..3 {
                                j[(at + i, o + c)] = -jv[(i, c)];
                                j[(at + i, o + 3 + c)] = -dth[(i, c)];
                            }
                        }
                    }
                    at += 6;
                }
                obs => {
                    let machine = machine.as_ref()?;
                    let sol = fk_robust(machine, &row.q, &warm[k]).ok()?;
                    warm[k] = sol.pose;
                    let rot = sol.pose.rotation();
                    let c = rot * Vec3::new(0.0, 0.0, -row.tool);
                    let xt = sol.pose.pos + c;
                    let s = ik_sensitivity(&g, &sol.pose.pos, &rot)?;
                    let dx = fk_tcp_sensitivity(&s, &c)?;
                    match obs {
                        // Pose rows took the first arm; nothing to add for them here.
                        Observed::Pose(_) => {}
                        Observed::Point(y) => {
                            let (pred, dxr) = (rr * xt + t, rr * dx);
                            for i in 0..3 {
                                r[at + i] = y[i] - pred[i];
                                for (cc, &pi) in self.free.iter().enumerate() {
                                    j[(at + i, cc)] = -dxr[(i, pi)];
                                }
                            }
                            if let Some(o) = self.reg {
                                // d(R·x) = ω × (R·x): ∂r/∂ω = [R·x]×.
                                let dth = skew(&(pred - t)) * e;
                                for i in 0..3 {
                                    j[(at + i, o + i)] = -1.0;
                                    for c in 0..3 {
                                        j[(at + i, o + 3 + c)] = dth[(i, c)];
                                    }
                                }
                            }
                            at += 3;
                        }
                        Observed::Fixture(f @ Fixture::Cup(cup)) => {
                            let o = self.fixtures[&f];
                            let cc = self.start.cups[&cup] + Vec3::new(x[o], x[o + 1], x[o + 2]);
                            for i in 0..3 {
                                r[at + i] = xt[i] - cc[i];
                                for (col, &pi) in self.free.iter().enumerate() {
                                    j[(at + i, col)] = dx[(i, pi)];
                                }
                                j[(at + i, o + i)] = -1.0;
                            }
                            at += 3;
                        }
                        Observed::Fixture(f @ Fixture::Plane(pl)) => {
                            let o = self.fixtures[&f];
                            let (m, n, d) = self.plane_at(x, pl, o);
                            let [_, t1, t2] = self.start.planes[&pl];
                            r[at] = n.dot(&xt) - d;
                            let dn = dx.transpose() * n; // 42-vector
                            for (col, &pi) in self.free.iter().enumerate() {
                                j[(at, col)] = dn[pi];
                            }
                            // ∂n/∂m = (I − n·nᵀ)/|m|
                            let proj = (Mat3::identity() - n * n.transpose()) / m.norm();
                            let gx = proj * xt;
                            j[(at, o)] = gx.dot(&t1) / ANGLE_SCALE;
                            j[(at, o + 1)] = gx.dot(&t2) / ANGLE_SCALE;
                            j[(at, o + 2)] = -1.0;
                            at += 1;
                        }
                    }
                }
            }
        }
        Some(Evaluation { r, j })
    }
}

/// σ_p·Cov^{-1/2} of a pose row's IK residual at the nominal geometry (`model::Noise`): the
/// TCP noise (δp, δφ) moves the platform by v = δp − [u]×·δφ, ω = δφ with u = R·[0, 0, L], so
/// Cov = J·T·Σ·Tᵀ·Jᵀ + σ_q²·I. Fixed during the fit, so the Jacobian stays exact.
fn pose_weight(
    base: &Hexaglide,
    setup: &Setup,
    start: &Start,
    tcp: &Pose,
    tool: f64,
) -> kinematics::Matrix6 {
    let plat = tcp.tcp_to_platform(Tool::new(tool));
    let (p, rot) = if setup.registered() {
        (start.reg.apply(&plat.pos), start.reg.r * plat.rotation())
    } else {
        (plat.pos, plat.rotation())
    };
    let nz = setup.noise;
    let Some(s) = ik_sensitivity(base.geometry(), &p, &rot) else {
        return kinematics::Matrix6::identity();
    };
    let u = rot * Vec3::new(0.0, 0.0, tool);
    let mut t = kinematics::Matrix6::identity();
    t.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&u)));
    let sigma = kinematics::Matrix6::from_diagonal(&nalgebra::Vector6::new(
        nz.position.powi(2),
        nz.position.powi(2),
        nz.position.powi(2),
        nz.angle.powi(2),
        nz.angle.powi(2),
        nz.angle.powi(2),
    ));
    let jt = s.twist * t;
    let cov =
        jt * sigma * jt.transpose() + kinematics::Matrix6::identity() * nz.joint.powi(2).max(1e-18);
    match cov.cholesky() {
        Some(c) => match c.l().try_inverse() {
            Some(li) => li * nz.position,
            None => kinematics::Matrix6::identity(),
        },
        None => kinematics::Matrix6::identity(),
    }
}

impl levenberg_marquardt::LeastSquaresProblem<f64, nalgebra::Dyn, nalgebra::Dyn> for Problem<'_> {
    type ResidualStorage = nalgebra::VecStorage<f64, nalgebra::Dyn, nalgebra::U1>;
    type JacobianStorage = nalgebra::VecStorage<f64, nalgebra::Dyn, nalgebra::Dyn>;
    type ParameterStorage = nalgebra::VecStorage<f64, nalgebra::Dyn, nalgebra::U1>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
        self.evaluations += 1;
        self.last = self.evaluate(x);
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        // A trial step outside the kinematics' domain (an arm that cannot reach, an FK that
        // fails) gets a huge residual, so that the optimiser rejects it and shrinks its trust
        // region; returning `None` would abort the whole minimisation.
        Some(match &self.last {
            Some(e) => e.r.clone(),
            None => DVector::from_element(self.m, 1e12),
        })
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        self.last.as_ref().map(|e| e.j.clone())
    }
}

#[cfg(test)]
mod tests {
    //! The analytic Jacobian of every residual model against central finite differences.
    use super::*;
    use crate::model::{Frame, Model};
    use crate::simulate::{SimOptions, simulate};

    fn check(model: Model, frame: Frame, cups: usize, planes: usize, tools: Vec<f64>) {
        let base = Hexaglide::default_machine();
        let opt = SimOptions {
            model,
            frame,
            poses: 60,
            validation: 1,
            cups,
            planes,
            tools,
            seed: 7,
            ..SimOptions::default()
        };
        let sim = simulate(&base, &opt).expect("simulation");
        let setup = Setup::new(model, frame, &sim.fit).all_free();
        let p = Problem::new(&base, setup, &sim.fit).expect("problem");
        // A point away from the start, so that every term of the derivative is exercised.
        let x = DVector::from_fn(p.n, |j, _| 0.3 * ((j as f64) * 1.7).sin());
        let ev = p.evaluate(&x).expect("evaluation");
        let h = 1e-5;
        let mut worst: f64 = 0.0;
        for c in 0..p.n {
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[c] += h;
            xm[c] -= h;
            let (rp, rm) = (p.evaluate(&xp).unwrap().r, p.evaluate(&xm).unwrap().r);
            let fd = (rp - rm) / (2.0 * h);
            let err = (fd - ev.j.column(c)).amax();
            worst = worst.max(err / (1.0 + ev.j.column(c).amax()));
        }
        assert!(
            worst < 1e-6,
            "{model:?} {frame:?}: worst relative error {worst:.2e}"
        );
    }

    #[test]
    fn pose_jacobian_matches_finite_differences() {
        check(Model::Pose, Frame::Machine, 0, 0, vec![0.0]);
        check(Model::Pose, Frame::Instrument, 0, 0, vec![150.0]);
    }

    #[test]
    fn position_jacobian_matches_finite_differences() {
        check(Model::Position, Frame::Instrument, 0, 0, vec![0.0, 200.0]);
        check(Model::Position, Frame::Machine, 0, 0, vec![100.0]);
    }

    #[test]
    fn constraint_jacobian_matches_finite_differences() {
        check(Model::Constraint, Frame::Machine, 2, 0, vec![100.0]);
        check(Model::Constraint, Frame::Machine, 0, 3, vec![50.0]);
    }
}
