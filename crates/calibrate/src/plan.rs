//! Pose planning: choose N measurement poses inside the workspace that maximise the
//! observability index O1.
//!
//! Owns the candidate pool (random poses of `simulate::random_poses`: every check of
//! `check_pose` passes, each paired with every tool length) and the selection. O1 =
//! (σ₁⋯σ_n)^{1/n}/√N is a monotone function of det(JᵀJ) for fixed N, so maximising O1 is
//! D-optimal design (O1 of Borm & Menq 1991 is det(JᵀJ)^{1/2n}/√N): a greedy sequential
//! build-up with the matrix determinant lemma, det(A + J_kᵀJ_k) = det(A)·det(I + J_k·A⁻¹·J_kᵀ),
//! then Fedorov exchange passes that swap a chosen pose for a candidate while log det rises. Rejected: random restarts, which need many
//! SVDs for a smaller gain. Tests: `tests/calibration.rs` (planned O1 beats random poses).

use kinematics::{Hexaglide, Pose, Tool};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::CalibError;
use crate::identify::{Identifiability, analyse};
use crate::model::{Frame, Measurement, Model, Observed, Setup};
use crate::problem::Problem;
use crate::simulate::{Envelope, random_poses};

/// Planning options.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// The model the poses are for (pose or position).
    pub model: Model,
    /// The frame of the observations.
    pub frame: Frame,
    /// Poses wanted.
    pub poses: usize,
    /// Candidate poses drawn (each with every tool length).
    pub candidates: usize,
    /// Tool lengths (mm).
    pub tools: Vec<f64>,
    /// Where candidates are drawn.
    pub envelope: Envelope,
    /// Exchange passes after the greedy build-up.
    pub passes: usize,
    /// RNG seed.
    pub seed: u64,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            model: Model::Position,
            frame: Frame::Instrument,
            poses: 60,
            candidates: 600,
            tools: vec![0.0],
            envelope: Envelope::calibration(),
            passes: 2,
            seed: 1,
        }
    }
}

/// A plan.
#[derive(Debug, Clone)]
pub struct Plan {
    /// TCP poses (machine frame) with their tool lengths.
    pub poses: Vec<(Pose, f64)>,
    /// Identifiability of the plan at the nominal geometry.
    pub identifiability: Identifiability,
    /// O1 of the first N candidates (random poses), for comparison.
    pub random_o1: f64,
}

fn row(m: &Hexaglide, model: Model, p: &Pose, tool: f64) -> Option<Measurement> {
    let q = m.ik(p).ok()?.joints;
    let tcp = p.platform_to_tcp(Tool::new(tool));
    let observed = match model {
        Model::Pose => Observed::Pose(tcp),
        _ => Observed::Point(tcp.pos),
    };
    Some(Measurement {
        q,
        observed,
        tool,
        line: 0,
    })
}

/// log det of a symmetric positive definite matrix, `None` if it is not.
fn log_det(a: &DMatrix<f64>) -> Option<f64> {
    let c = a.clone().cholesky()?;
    Some(2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>())
}

fn inverse(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    Some(a.clone().cholesky()?.inverse())
}

/// ln det(I + J_k·A⁻¹·J_kᵀ) of every candidate k at once, from `jt` = Jᵀ (columns: the
/// candidates' rows, `b` per candidate, contiguous): one product P = A⁻¹·Jᵀ, then a b×b
/// determinant per candidate.
fn gains(jt: &DMatrix<f64>, ainv: &DMatrix<f64>, b: usize) -> Vec<f64> {
    let p = ainv * jt;
    (0..jt.ncols() / b)
        .map(|k| {
            let m = DMatrix::from_fn(b, b, |r, c| {
                let d = p.column(k * b + r).dot(&jt.column(k * b + c));
                if r == c { 1.0 + d } else { d }
            });
            log_det(&m).unwrap_or(f64::NEG_INFINITY)
        })
        .collect()
}

/// Plans `opt.poses` poses for `base` (nominal geometry).
pub fn plan(base: &Hexaglide, opt: &PlanOptions) -> Result<Plan, CalibError> {
    if opt.model == Model::Constraint {
        return Err(CalibError::Option(
            "pose planning supports the pose and position models",
        ));
    }
    if opt.tools.is_empty() || opt.poses == 0 || opt.candidates < opt.poses {
        return Err(CalibError::Option(
            "planning needs a tool length, at least one pose and candidates ≥ poses",
        ));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(opt.seed);
    let per_tool = opt.candidates.div_ceil(opt.tools.len());
    let poses = random_poses(&[base], &opt.envelope, per_tool, &mut rng)?;
    let mut cand = Vec::new();
    let mut rows = Vec::new();
    for p in &poses {
        for &l in &opt.tools {
            if let Some(r) = row(base, opt.model, p, l) {
                cand.push((p.platform_to_tcp(Tool::new(l)), l));
                rows.push(r);
            }
        }
    }
    let setup = Setup::new(opt.model, opt.frame, &rows);
    let problem = Problem::new(base, setup.clone(), &rows)?;
    let ev = problem
        .evaluate(&DVector::zeros(problem.n))
        .ok_or(CalibError::Option(
            "the nominal kinematics failed on a candidate",
        ))?;
    let b = ev.j.nrows() / rows.len();
    let n = problem.n;
    let block = |k: usize| ev.j.rows(k * b, b).into_owned();
    let info = |k: usize| {
        let j = block(k);
        j.transpose() * j
    };
    let jt = ev.j.transpose();
    let total = &jt * &ev.j;
    let eps = 1e-8 * total.trace() / n as f64;
    let mut a = DMatrix::identity(n, n) * eps;
    let mut chosen: Vec<usize> = Vec::with_capacity(opt.poses);
    let mut used = vec![false; rows.len()];
    for _ in 0..opt.poses {
        let Some(ainv) = inverse(&a) else { break };
        let g = gains(&jt, &ainv, b);
        let best = (0..rows.len())
            .filter(|&k| !used[k])
            .map(|k| (k, g[k]))
            .max_by(|x, y| x.1.total_cmp(&y.1));
        let Some((k, _)) = best else { break };
        used[k] = true;
        chosen.push(k);
        a += info(k);
    }
    // Fedorov exchange: swap a chosen pose for the candidate that raises log det the most.
    for _ in 0..opt.passes {
        let mut improved = false;
        for slot in chosen.iter_mut() {
            let Some(current) = log_det(&a) else { break };
            let i = *slot;
            let without = &a - info(i);
            let (Some(wl), Some(winv)) = (log_det(&without), inverse(&without)) else {
                continue;
            };
            let g = gains(&jt, &winv, b);
            let best = (0..rows.len())
                .filter(|&k| !used[k])
                .map(|k| (k, wl + g[k]))
                .max_by(|x, y| x.1.total_cmp(&y.1));
            if let Some((k, v)) = best
                && v > current + 1e-9
            {
                used[i] = false;
                used[k] = true;
                *slot = k;
                a = without + info(k);
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    chosen.sort_unstable();
    let sel: Vec<Measurement> = chosen.iter().map(|&k| rows[k]).collect();
    let setup = Setup::new(opt.model, opt.frame, &sel);
    let identifiability = analyse(base, &setup, &sel)?;
    // The comparison: the first N random poses, cycling through the tools.
    let nt = opt.tools.len();
    let first: Vec<Measurement> = (0..opt.poses)
        .filter_map(|k| rows.get(k * nt + k % nt).copied())
        .collect();
    let random_o1 = analyse(base, &Setup::new(opt.model, opt.frame, &first), &first)
        .map(|i| i.o1)
        .unwrap_or(0.0);
    Ok(Plan {
        poses: chosen.iter().map(|&k| cand[k]).collect(),
        identifiability,
        random_o1,
    })
}
