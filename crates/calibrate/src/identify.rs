//! Identifiability: SVD of the scaled identification Jacobian, rank, singular values, the
//! observability index O1, and in words what the data cannot see.
//!
//! Owns the rank decision (σ_k > 1e-9·σ_max, as in notes-mechanism.md §7.2), O1 =
//! (σ₁⋯σ_n)^{1/n}/√N (Borm & Menq 1991), the count of identifiable structural parameters
//! rank([J_D J_E]) − rank(J_E) (the extras — registration, fixtures — eliminated by projecting
//! J_D onto the orthogonal complement of range(J_E)), and the test of named frame motions
//! against the null space of that projected Jacobian: a base-frame translation or rotation, a
//! platform-frame rotation about the TCP or translation. A motion lying (≥ 99 %) in the null
//! space is invisible to the data: e.g. with position-only data the platform tilt, i.e. the
//! spindle-axis direction (§7.2 "Interpretation"). Tests: `tests/calibration.rs` (ranks 42 / 38 /
//! 39 / 35 / 37 and the constraint set-ups).

use kinematics::{Hexaglide, Vec3};
use nalgebra::DMatrix;

use crate::error::CalibError;
use crate::model::{Fixture, Measurement, Setup};
use crate::params::{PARAMS, param_name};
use crate::problem::Problem;

/// Relative rank threshold on the singular values.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// Practical identifiability: a parameter combination whose standard uncertainty σ_noise/σ_k
/// exceeds this (mm) counts as not identified, though the rank is full. The rank test alone is
/// evaluated at the nominal model's FK poses, which the geometry error tilts by ~1e-3 rad: an
/// exact deficiency of the true poses (e.g. untilted poses cannot separate B_i from S_i)
/// appears there as a singular value far above 1e-9·σ_max. 20 mm is 40× the ±0.5 mm errors
/// calibration looks for and 3× the weakest direction of the useful set-ups simulated here.
pub const MAX_UNCERTAINTY: f64 = 20.0;

/// A frame motion that a data set may be blind to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Motion {
    /// A translation of the base frame along axis 0/1/2 (X/Y/Z).
    BaseTranslation(usize),
    /// A rotation of the base frame about axis 0/1/2.
    BaseRotation(usize),
    /// A rotation of the platform frame about the TCP, about its axis 0/1/2.
    PlatformRotation(usize),
    /// A translation of the platform frame along its axis 0/1/2.
    PlatformTranslation(usize),
}

impl Motion {
    /// All named motions.
    pub const ALL: [Motion; 12] = [
        Motion::BaseTranslation(0),
        Motion::BaseTranslation(1),
        Motion::BaseTranslation(2),
        Motion::BaseRotation(0),
        Motion::BaseRotation(1),
        Motion::BaseRotation(2),
        Motion::PlatformRotation(0),
        Motion::PlatformRotation(1),
        Motion::PlatformRotation(2),
        Motion::PlatformTranslation(0),
        Motion::PlatformTranslation(1),
        Motion::PlatformTranslation(2),
    ];

    /// In words.
    pub fn describe(self) -> String {
        const BIG: [&str; 3] = ["X", "Y", "Z"];
        const SMALL: [&str; 3] = ["x", "y", "z"];
        match self {
            Motion::BaseTranslation(a) => {
                format!("a translation of the base frame along {}", BIG[a])
            }
            Motion::BaseRotation(0) => "a rotation of the base frame about the rail axis X".into(),
            Motion::BaseRotation(a) => format!("a rotation of the base frame about {}", BIG[a]),
            Motion::PlatformRotation(2) => {
                "a rotation of the platform frame about the tool axis z".into()
            }
            Motion::PlatformRotation(a) => format!(
                "a tilt of the platform frame about its {} axis (the spindle-axis direction)",
                SMALL[a]
            ),
            Motion::PlatformTranslation(a) => {
                format!(
                    "a translation of the platform frame along its {} axis",
                    SMALL[a]
                )
            }
        }
    }

    /// The motion as a change of the 42 parameters; `tcp` is the TCP in the platform frame.
    fn direction(self, base: &Hexaglide, tcp: &Vec3) -> [f64; PARAMS] {
        let mut g = [0.0; PARAMS];
        for (i, a) in base.geometry().arms.iter().enumerate() {
            let (ds, db) = match self {
                Motion::BaseTranslation(k) => (axis(k), Vec3::zeros()),
                Motion::BaseRotation(k) => (axis(k).cross(&a.s), Vec3::zeros()),
                Motion::PlatformRotation(k) => (Vec3::zeros(), axis(k).cross(&(a.b - tcp))),
                Motion::PlatformTranslation(k) => (Vec3::zeros(), axis(k)),
            };
            for c in 0..3 {
                g[7 * i + c] = ds[c];
                g[7 * i + 3 + c] = db[c];
            }
        }
        g
    }
}

fn axis(k: usize) -> Vec3 {
    let mut v = Vec3::zeros();
    v[k] = 1.0;
    v
}

/// The identifiability of a set-up with a data set.
#[derive(Debug, Clone, PartialEq)]
pub struct Identifiability {
    /// The model's name.
    pub model: &'static str,
    /// Measurement rows (poses).
    pub poses: usize,
    /// Scalar equations.
    pub equations: usize,
    /// Unknowns of the gauge-fixed set-up (free structural parameters + extras).
    pub unknowns: usize,
    /// Of which extras (registration, fixtures).
    pub extras: usize,
    /// Names of the parameters held at nominal.
    pub held: Vec<String>,
    /// Numerical rank of the gauge-fixed Jacobian.
    pub rank: usize,
    /// Its singular values, descending (scaled units).
    pub singular_values: Vec<f64>,
    /// O1 = (σ₁⋯σ_n)^{1/n}/√N (0 when rank-deficient).
    pub o1: f64,
    /// σ_max/σ_min.
    pub condition: f64,
    /// With all 42 parameters free: unknowns, rank, and how many structural parameters the
    /// data identify (rank([J_D J_E]) − rank(J_E)).
    pub all_free: (usize, usize, usize),
    /// Named motions invisible with all 42 free: the gauge freedoms of these data.
    pub gauge: Vec<Motion>,
    /// Standard uncertainty (mm) of the weakest parameter combination for the noise of the
    /// set-up (`Setup::noise`): σ_noise/σ_min.
    pub weakest: f64,
    /// If rank-deficient or too weak after gauge fixing: what cannot be identified, in words.
    pub deficient: Vec<String>,
}

impl Identifiability {
    /// Whether every unknown of the gauge-fixed set-up is identifiable.
    pub fn full_rank(&self) -> bool {
        self.rank == self.unknowns && self.weakest <= MAX_UNCERTAINTY
    }

    /// A one-paragraph summary.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{} model, {} poses: rank {} of {} unknowns",
            self.model, self.poses, self.rank, self.unknowns
        );
        if self.full_rank() {
            s += &format!(
                " (identifiable; O1 = {:.4}, condition {:.3e}, weakest combination ±{:.3} mm)",
                self.o1, self.condition, self.weakest
            );
        } else {
            s += " — NOT identifiable: ";
            s += &self.deficient.join("; ");
        }
        s
    }
}

/// Null space (columns) of `j` at relative tolerance `tol` of `smax`, and the rank.
fn null_space(j: &DMatrix<f64>, smax: f64) -> (usize, Vec<nalgebra::DVector<f64>>) {
    let n = j.ncols();
    if n == 0 {
        return (0, Vec::new());
    }
    let svd = j.clone().svd(false, true);
    let Some(vt) = svd.v_t else {
        return (0, Vec::new());
    };
    let mut rank = 0;
    let mut null = Vec::new();
    for (k, &s) in svd.singular_values.iter().enumerate() {
        if s > RANK_TOLERANCE * smax {
            rank += 1;
        } else {
            null.push(vt.row(k).transpose());
        }
    }
    // A wide matrix has n − min(m, n) extra null directions that the thin SVD omits.
    if svd.singular_values.len() < n {
        let full = (j.transpose() * j).svd(false, true);
        if let Some(vt2) = full.v_t {
            for k in svd.singular_values.len()..n {
                null.push(vt2.row(k).transpose());
            }
        }
    }
    (rank, null)
}

/// J_D projected onto the orthogonal complement of range(J_E), J = [J_D | J_E] split at `nd`.
fn eliminate_extras(j: &DMatrix<f64>, nd: usize, smax: f64) -> (DMatrix<f64>, usize) {
    let jd = j.columns(0, nd).into_owned();
    let ne = j.ncols() - nd;
    if ne == 0 {
        return (jd, 0);
    }
    let je = j.columns(nd, ne).into_owned();
    let svd = je.svd(true, false);
    let Some(u) = svd.u else { return (jd, 0) };
    let mut out = jd.clone();
    let mut rank_e = 0;
    for (k, &s) in svd.singular_values.iter().enumerate() {
        if s > RANK_TOLERANCE * smax {
            rank_e += 1;
            let uk = u.column(k);
            let proj = uk.transpose() * &jd; // 1×nd
            out -= uk * proj;
        }
    }
    (out, rank_e)
}

/// Names of the unknowns of a problem, in column order.
pub(crate) fn unknown_names(p: &Problem<'_>) -> Vec<String> {
    let mut names: Vec<String> = p.free.iter().map(|&i| param_name(i)).collect();
    if p.reg.is_some() {
        for s in ["t_x", "t_y", "t_z", "θ_x", "θ_y", "θ_z"] {
            names.push(format!("registration {s}"));
        }
    }
    for f in p.fixtures.keys() {
        let parts: [&str; 3] = match f {
            Fixture::Cup(_) => ["x", "y", "z"],
            Fixture::Plane(_) => ["u", "v", "d"],
        };
        for s in parts {
            names.push(format!("fixture {f}.{s}"));
        }
    }
    names
}

/// A null vector as its dominant terms, e.g. `0.71·S1x − 0.71·B1x`.
fn combination(v: &nalgebra::DVector<f64>, names: &[String]) -> String {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[b].abs().total_cmp(&v[a].abs()));
    let mut s = String::new();
    for &k in idx.iter().take(4) {
        if v[k].abs() < 0.05 {
            break;
        }
        let sign = if v[k] < 0.0 {
            "−"
        } else if s.is_empty() {
            ""
        } else {
            "+"
        };
        if !s.is_empty() {
            s.push(' ');
        }
        s += &format!("{sign}{:.2}·{}", v[k].abs(), names[k]);
    }
    s
}

/// The named motions lying in the null space of `jd` (columns: the free parameters `free`).
fn invisible_motions(
    jd: &DMatrix<f64>,
    free: &[usize],
    smax: f64,
    base: &Hexaglide,
    tcp: &Vec3,
) -> (usize, Vec<Motion>, Vec<nalgebra::DVector<f64>>) {
    let (rank, null) = null_space(jd, smax);
    let mut out = Vec::new();
    for m in Motion::ALL {
        let g = m.direction(base, tcp);
        let v = nalgebra::DVector::from_iterator(free.len(), free.iter().map(|&i| g[i]));
        let norm = v.norm();
        if norm < 1e-12 {
            continue; // the motion only moves held parameters: fixed by the gauge choice
        }
        let inside: f64 = null.iter().map(|u| (u.dot(&v) / norm).powi(2)).sum();
        if inside.sqrt() > 0.99 {
            out.push(m);
        }
    }
    (rank, out, null)
}

/// Cup rows moved onto their cups. A base rotation turns the residual x_k − c of a cup row
/// instead of cancelling it, so the Jacobian at inconsistent data (the nominal model's TCPs
/// scatter by the geometry error around each cup) sees that gauge freedom at a level of
/// scatter/lever ≈ 1e-4 — above the rank threshold. Identifiability is a property of the poses:
/// analyse at the nominal model's own consistent data, the platform shifted so that the TCP
/// sits at the cup's centroid, joints from the nominal IK. `None` when there are no cups.
fn consistent_cups(
    base: &Hexaglide,
    rows: &[Measurement],
) -> Result<Option<Vec<Measurement>>, CalibError> {
    use crate::model::Observed;
    use kinematics::Tool;
    if !rows
        .iter()
        .any(|r| matches!(r.observed, Observed::Fixture(Fixture::Cup(_))))
    {
        return Ok(None);
    }
    let home = base.home_pose();
    let mut poses = Vec::with_capacity(rows.len());
    for r in rows {
        let sol =
            crate::sensitivity::fk_robust(base, &r.q, &home).map_err(|source| CalibError::Fk {
                line: r.line,
                source,
            })?;
        poses.push(sol.pose);
    }
    let mut out = rows.to_vec();
    for (k, r) in rows.iter().enumerate() {
        let Observed::Fixture(f @ Fixture::Cup(_)) = r.observed else {
            continue;
        };
        let tcps: Vec<Vec3> = rows
            .iter()
            .zip(&poses)
            .filter(|(o, _)| o.observed == Observed::Fixture(f))
            .map(|(o, p)| p.platform_to_tcp(Tool::new(o.tool)).pos)
            .collect();
        let c = tcps.iter().fold(Vec3::zeros(), |a, b| a + b) / tcps.len() as f64;
        let mut p = poses[k];
        p.pos += c - p.platform_to_tcp(Tool::new(r.tool)).pos;
        out[k].q = base
            .ik(&p)
            .map_err(|source| CalibError::Unreachable {
                line: r.line,
                source,
            })?
            .joints;
    }
    Ok(Some(out))
}

/// The identifiability of `setup` with `rows` at the nominal geometry of `base`.
pub fn analyse(
    base: &Hexaglide,
    setup: &Setup,
    rows: &[Measurement],
) -> Result<Identifiability, CalibError> {
    let consistent = consistent_cups(base, rows)?;
    let rows = consistent.as_deref().unwrap_or(rows);
    let fixed = Problem::new(base, setup.clone(), rows)?;
    let free_all = Problem::new(base, setup.all_free(), rows)?;
    let x0 = nalgebra::DVector::zeros(fixed.n);
    let bad = |p: &Problem<'_>| {
        // Evaluation fails only where the nominal kinematics of a row fails, which
        // `Problem::new` has ruled out; report it against the first row anyway.
        CalibError::Fk {
            line: p.rows.first().map_or(0, |r| r.line),
            source: kinematics::FkError::NotFinite,
        }
    };
    let ev = fixed.evaluate(&x0).ok_or_else(|| bad(&fixed))?;
    let ev_all = free_all
        .evaluate(&nalgebra::DVector::zeros(free_all.n))
        .ok_or_else(|| bad(&free_all))?;
    let tool = rows.iter().map(|r| r.tool).sum::<f64>() / rows.len() as f64;
    let tcp = Vec3::new(0.0, 0.0, -tool);

    // Gauge-fixed set-up.
    let sv = ev.j.singular_values();
    let smax = sv.max();
    let mut values: Vec<f64> = sv.iter().copied().collect();
    values.sort_by(|a, b| b.total_cmp(a));
    let rank = values
        .iter()
        .filter(|&&s| s > RANK_TOLERANCE * smax)
        .count();
    let n = fixed.n;
    let full = rank == n && values.len() == n;
    let o1 = if full {
        (values.iter().map(|s| s.ln()).sum::<f64>() / n as f64).exp() / (rows.len() as f64).sqrt()
    } else {
        0.0
    };
    let condition = match values.last() {
        Some(&s) if full && s > 0.0 => smax / s,
        _ => f64::INFINITY,
    };

    // All 42 free: eliminate the extras, find the structural rank and the gauge motions.
    let sv_all = ev_all.j.singular_values().max();
    let rank_all = {
        let s = ev_all.j.singular_values();
        s.iter().filter(|&&v| v > RANK_TOLERANCE * sv_all).count()
    };
    let (jred, _) = eliminate_extras(&ev_all.j, free_all.free.len(), sv_all);
    let all: Vec<usize> = (0..PARAMS).collect();
    let (structural, gauge, _) = invisible_motions(&jred, &all, sv_all, base, &tcp);

    let noise = setup.noise.position;
    let weakest = match values.last() {
        Some(&s) if values.len() == n && s > 0.0 => noise / s,
        _ => f64::INFINITY,
    };
    let mut deficient = Vec::new();
    if full && weakest > MAX_UNCERTAINTY {
        let names = unknown_names(&fixed);
        let svd = ev.j.clone().svd(false, true);
        if let Some(vt) = svd.v_t {
            let mut weak: Vec<(f64, String)> = svd
                .singular_values
                .iter()
                .enumerate()
                .filter(|(_, s)| noise / **s > MAX_UNCERTAINTY)
                .map(|(k, s)| (noise / s, combination(&vt.row(k).transpose(), &names)))
                .collect();
            weak.sort_by(|a, b| b.0.total_cmp(&a.0));
            for (u, c) in weak.iter().take(8) {
                deficient.push(format!(
                    "combination {c} is known only to ±{u:.0} mm (noise σ {:.0} µm)",
                    noise * 1e3
                ));
            }
        }
    }
    if !full {
        let (jred_fixed, _) = eliminate_extras(&ev.j, fixed.free.len(), smax);
        let (_, named, _) = invisible_motions(&jred_fixed, &fixed.free, smax, base, &tcp);
        for m in &named {
            deficient.push(format!("the data cannot see {}", m.describe()));
        }
        let names = unknown_names(&fixed);
        let (_, null) = null_space(&ev.j, smax);
        for v in null.iter().take(8) {
            deficient.push(format!(
                "unidentifiable combination {}",
                combination(v, &names)
            ));
        }
        if null.len() > 8 {
            deficient.push(format!("and {} more combinations", null.len() - 8));
        }
    }
    Ok(Identifiability {
        model: setup.model.name(),
        poses: rows.len(),
        equations: fixed.m,
        unknowns: n,
        extras: n - fixed.free.len(),
        held: setup.held.iter().map(|&i| param_name(i)).collect(),
        rank,
        singular_values: values,
        o1,
        condition,
        all_free: (free_all.n, rank_all, structural),
        gauge,
        weakest,
        deficient,
    })
}
