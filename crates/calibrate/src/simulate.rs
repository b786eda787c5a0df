//! Simulated calibration: a randomly perturbed "true" machine, measurements of it with noise,
//! and the TCP error of an identified model against the truth.
//!
//! Owns the sampling of workspace poses (uniform in the recommended box of DESIGN.md §3 —
//! x ±250, y −170…+230, z −680…−380 mm — with tilts within ±15°, kept only when every check of
//! `Hexaglide::check_pose` passes on the nominal and the true machine), the perturbation
//! (uniform ±a on every one of the 42 parameters), the noise model of notes-mechanism.md §7.3
//! (instrument σ on each coordinate, encoder σ = 1 µm on each joint; a 6-DOF probe's angles get
//! σ/200 mm, a probe whose targets are 200 mm apart), and the truth comparison "after a
//! best-fit rigid alignment" for the gauge-fixed models. Deterministic: seeded ChaCha.

use kinematics::{Geometry, Hexaglide, Pose, Tool, Vec3, units};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::align::{Rigid, best_rigid};
use crate::error::CalibError;
use crate::model::{Fixture, Frame, Measurement, Model, Observed};
use crate::sensitivity::rotation;

/// Lever arm (mm) that turns the position noise of a 6-DOF probe into its angle noise.
pub const PROBE_LEVER: f64 = 200.0;

/// The sampling box for the platform origin (DESIGN.md §3 recommended envelope).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Envelope {
    /// (min, max) of x, y, z (mm).
    pub bounds: [(f64, f64); 3],
    /// Largest |α|, |β|, |γ| (rad).
    pub tilt: f64,
}

impl Envelope {
    /// Where calibration poses are planned: beyond the working box (x ±300, y −300…+350,
    /// z −800…−320 mm, tilts ±20°), so that the working box is interpolated, not extrapolated
    /// (full-pose model, 60 poses: validation max 9.5 µm against 10.4 µm when planned inside
    /// the box; `examples/pose_study.rs`). Every pose still passes every workspace check.
    pub fn calibration() -> Envelope {
        Envelope {
            bounds: [(-300.0, 300.0), (-300.0, 350.0), (-800.0, -320.0)],
            tilt: units::rad(20.0),
        }
    }
}

impl Default for Envelope {
    fn default() -> Self {
        Envelope {
            bounds: [(-250.0, 250.0), (-170.0, 230.0), (-680.0, -380.0)],
            tilt: units::rad(15.0),
        }
    }
}

/// Options of a simulated measurement campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// The model measured.
    pub model: Model,
    /// The frame of pose/position observations.
    pub frame: Frame,
    /// Rows to fit (for cups: per cup; for planes: per plane).
    pub poses: usize,
    /// Validation rows (same model, other poses).
    pub validation: usize,
    /// Amplitude of the uniform perturbation of every parameter (mm).
    pub perturb: f64,
    /// Instrument noise σ (mm).
    pub noise: f64,
    /// Encoder noise σ (mm).
    pub encoder_noise: f64,
    /// Angle noise σ of a 6-DOF measurement (rad); `None`: `noise` / [`PROBE_LEVER`].
    pub angle_noise: Option<f64>,
    /// Tool lengths, used in turn (mm).
    pub tools: Vec<f64>,
    /// Number of cups (constraint model; 0: planes).
    pub cups: usize,
    /// Number of planes (constraint model, when `cups` is 0).
    pub planes: usize,
    /// Where poses are drawn.
    pub envelope: Envelope,
    /// Fit poses to use instead of random ones (TCP poses, machine frame).
    pub planned: Option<Vec<(Pose, f64)>>,
    /// RNG seed.
    pub seed: u64,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            model: Model::Position,
            frame: Frame::Instrument,
            poses: 60,
            validation: 200,
            perturb: 0.5,
            noise: 0.010,
            encoder_noise: 0.001,
            angle_noise: None,
            tools: vec![0.0],
            cups: 6,
            planes: 0,
            envelope: Envelope::default(),
            planned: None,
            seed: 1,
        }
    }
}

/// A simulated campaign.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The true machine.
    pub truth: Hexaglide,
    /// Rows to fit.
    pub fit: Vec<Measurement>,
    /// Validation rows.
    pub validation: Vec<Measurement>,
    /// True platform poses of the validation rows, with their tool lengths.
    pub validation_poses: Vec<(Pose, f64)>,
    /// The instrument's registration (instrument ← machine).
    pub registration: Rigid,
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller; rand's `StandardNormal` lives in rand_distr, which the workspace lacks.
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn gauss3(rng: &mut ChaCha8Rng, s: f64) -> Vec3 {
    Vec3::new(gauss(rng) * s, gauss(rng) * s, gauss(rng) * s)
}

/// `g` with every parameter moved by a uniform amount in [−a, a].
pub fn perturb(g: &Geometry, a: f64, seed: u64) -> Geometry {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut p = g.to_params();
    for v in p.iter_mut() {
        *v += rng.random_range(-1.0..=1.0) * a;
    }
    g.with_params(&p)
}

/// Whether `pose` (platform) passes every workspace check of every machine in `machines`.
pub fn allowed(machines: &[&Hexaglide], pose: &Pose) -> bool {
    machines.iter().all(|m| m.check_pose(pose).is_empty())
}

/// `n` random platform poses in `env` allowed on all `machines`.
pub fn random_poses(
    machines: &[&Hexaglide],
    env: &Envelope,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Pose>, CalibError> {
    let sane = |(lo, hi): (f64, f64)| lo.is_finite() && hi.is_finite() && lo <= hi;
    if !(env.tilt.is_finite() && env.tilt >= 0.0 && env.bounds.iter().all(|&b| sane(b))) {
        // rand's ranges panic on reversed or NaN bounds: refuse them here instead.
        return Err(CalibError::Option(
            "the pose envelope needs finite bounds (min ≤ max) and a finite tilt ≥ 0",
        ));
    }
    let mut out = Vec::with_capacity(n);
    let tries = 200 * n + 1000;
    for _ in 0..tries {
        if out.len() == n {
            break;
        }
        let c = |(lo, hi): (f64, f64), rng: &mut ChaCha8Rng| rng.random_range(lo..=hi);
        let pos = Vec3::new(
            c(env.bounds[0], rng),
            c(env.bounds[1], rng),
            c(env.bounds[2], rng),
        );
        let t = env.tilt;
        let ang = Vec3::new(
            rng.random_range(-t..=t),
            rng.random_range(-t..=t),
            rng.random_range(-t..=t),
        );
        let pose = Pose { pos, angles: ang };
        if allowed(machines, &pose) {
            out.push(pose);
        }
    }
    if out.len() < n {
        return Err(CalibError::Workspace {
            found: out.len(),
            wanted: n,
            tries,
        });
    }
    Ok(out)
}

/// Runs a simulated campaign on a perturbation of `nominal`.
pub fn simulate(nominal: &Hexaglide, opt: &SimOptions) -> Result<Simulation, CalibError> {
    if opt.tools.is_empty() || !(opt.noise >= 0.0 && opt.encoder_noise >= 0.0) {
        return Err(CalibError::Option(
            "need a tool length and non-negative noise",
        ));
    }
    let truth_geometry = perturb(nominal.geometry(), opt.perturb, opt.seed);
    let truth = nominal
        .with_geometry(truth_geometry)
        .map_err(CalibError::BadGeometry)?;
    let mut rng = ChaCha8Rng::seed_from_u64(opt.seed);
    let machines = [nominal, &truth];
    let registration = match opt.frame {
        Frame::Instrument => Rigid {
            r: rotation(&Vec3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(-3.0..3.0),
            )),
            t: Vec3::new(
                rng.random_range(-3000.0..3000.0),
                rng.random_range(-3000.0..3000.0),
                rng.random_range(-500.0..500.0),
            ),
        },
        Frame::Machine => Rigid::identity(),
    };
    let tool = |k: usize| opt.tools[k % opt.tools.len()];
    let (fit, validation, validation_poses) = if opt.model == Model::Constraint {
        let f = constraint_rows(&machines, &truth, opt, &mut rng, opt.poses)?;
        let v = constraint_rows(&machines, &truth, opt, &mut rng, opt.validation)?;
        let vp = v.1;
        (f.0, v.0, vp)
    } else {
        let fit_poses: Vec<(Pose, f64)> = match &opt.planned {
            Some(p) => p
                .iter()
                .map(|(tcp, l)| (tcp.tcp_to_platform(Tool::new(*l)), *l))
                .collect(),
            None => random_poses(&machines, &opt.envelope, opt.poses, &mut rng)?
                .into_iter()
                .enumerate()
                .map(|(k, p)| (p, tool(k)))
                .collect(),
        };
        let val_poses: Vec<(Pose, f64)> =
            random_poses(&machines, &opt.envelope, opt.validation, &mut rng)?
                .into_iter()
                .enumerate()
                .map(|(k, p)| (p, tool(k)))
                .collect();
        let mut make = |poses: &[(Pose, f64)]| -> Result<Vec<Measurement>, CalibError> {
            poses
                .iter()
                .map(|&(p, l)| measure(&truth, opt, &registration, p, l, &mut rng))
                .collect()
        };
        let f = make(&fit_poses)?;
        let v = make(&val_poses)?;
        (f, v, val_poses)
    };
    Ok(Simulation {
        truth,
        fit,
        validation,
        validation_poses,
        registration,
    })
}

/// One pose or position row of the true machine at platform pose `p` with tool `l`.
fn measure(
    truth: &Hexaglide,
    opt: &SimOptions,
    reg: &Rigid,
    p: Pose,
    l: f64,
    rng: &mut ChaCha8Rng,
) -> Result<Measurement, CalibError> {
    let q = truth
        .ik(&p)
        .map_err(|source| CalibError::Unreachable { line: 0, source })?
        .joints;
    let q = q + kinematics::Joints::from_fn(|_, _| gauss(rng) * opt.encoder_noise);
    let tcp = p.platform_to_tcp(Tool::new(l));
    let observed = match opt.model {
        Model::Pose => {
            // Instrument frame: the pose as seen by the instrument, T·χ.
            let r = reg.r * tcp.rotation();
            let pos = reg.apply(&tcp.pos) + gauss3(rng, opt.noise);
            let sa = opt.angle_noise.unwrap_or(opt.noise / PROBE_LEVER);
            let noisy = crate::sensitivity::rotation(&gauss3(rng, sa)) * r;
            Observed::Pose(Pose::from_rotation(pos, &noisy, &tcp.angles))
        }
        _ => Observed::Point(reg.apply(&tcp.pos) + gauss3(rng, opt.noise)),
    };
    Ok(Measurement {
        q,
        observed,
        tool: l,
        line: 0,
    })
}

/// True platform poses with their tool lengths (mm).
pub type PosesWithTools = Vec<(Pose, f64)>;

/// Constraint rows: `per` rows at each of `opt.cups` cups, or on each of `opt.planes` planes.
/// Returns the rows and the true platform poses.
fn constraint_rows(
    machines: &[&Hexaglide],
    truth: &Hexaglide,
    opt: &SimOptions,
    rng: &mut ChaCha8Rng,
    total: usize,
) -> Result<(Vec<Measurement>, PosesWithTools), CalibError> {
    let fixtures = if opt.cups > 0 { opt.cups } else { opt.planes };
    if fixtures == 0 {
        return Err(CalibError::Option(
            "the constraint model needs cups or planes",
        ));
    }
    let per = total.div_ceil(fixtures);
    let mut rows = Vec::new();
    let mut poses = Vec::new();
    for k in 0..fixtures {
        let l = opt.tools[k % opt.tools.len()];
        let centre = random_poses(machines, &opt.envelope, 1, rng)?[0];
        let anchor = Pose::new(centre.pos.x, centre.pos.y, centre.pos.z, 0.0, 0.0, 0.0)
            .platform_to_tcp(Tool::new(l))
            .pos;
        // A plane through the anchor, its normal within ~35° of one of the base axes in turn.
        let normal =
            (rotation(&gauss3(rng, 0.35)) * [Vec3::z(), Vec3::x(), Vec3::y()][k % 3]).normalize();
        let mut found = 0;
        for _ in 0..400 * per {
            if found == per {
                break;
            }
            let t = opt.envelope.tilt;
            let ang = Vec3::new(
                rng.random_range(-t..=t),
                rng.random_range(-t..=t),
                rng.random_range(-t..=t),
            );
            let tcp = if opt.cups > 0 {
                anchor + gauss3(rng, opt.noise)
            } else {
                let b = &opt.envelope.bounds;
                let mut x = Vec3::new(
                    rng.random_range(b[0].0..=b[0].1),
                    rng.random_range(b[1].0..=b[1].1),
                    rng.random_range(b[2].0..=b[2].1) - l,
                );
                x -= normal * normal.dot(&(x - anchor)); // onto the plane
                x + normal * (gauss(rng) * opt.noise)
            };
            let p = Pose {
                pos: tcp,
                angles: ang,
            }
            .tcp_to_platform(Tool::new(l));
            if !allowed(machines, &p) {
                continue;
            }
            let q = truth
                .ik(&p)
                .map_err(|source| CalibError::Unreachable { line: 0, source })?
                .joints
                + kinematics::Joints::from_fn(|_, _| gauss(rng) * opt.encoder_noise);
            let fixture = if opt.cups > 0 {
                Fixture::Cup(k as u32 + 1)
            } else {
                Fixture::Plane(k as u32 + 1)
            };
            rows.push(Measurement {
                q,
                observed: Observed::Fixture(fixture),
                tool: l,
                line: 0,
            });
            poses.push((p, l));
            found += 1;
        }
        if found < per {
            return Err(CalibError::Workspace {
                found,
                wanted: per,
                tries: 400 * per,
            });
        }
    }
    Ok((rows, poses))
}

/// TCP error statistics against the truth: (mean, max) in mm at the TCP and at a point
/// `down` mm further along the tool axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthErrors {
    /// Mean and max TCP error (mm).
    pub tcp: (f64, f64),
    /// Mean and max error of the point `down` mm further down the tool axis (mm).
    pub down: (f64, f64),
}

/// The TCP errors of `model` against `truth` at the true platform poses `poses`: the joints the
/// true machine needs there, forward kinematics of `model`, and — when `align` is set, for the
/// gauge-fixed models whose frames are only defined up to the gauge — the best rigid
/// alignment of the model's TCPs to the true ones (notes-mechanism.md §7.3).
pub fn truth_errors(
    truth: &Hexaglide,
    model: &Hexaglide,
    poses: &[(Pose, f64)],
    down: f64,
    align: bool,
) -> Result<TruthErrors, CalibError> {
    let mut want = Vec::new();
    let mut got = Vec::new();
    let mut want_down = Vec::new();
    let mut got_down = Vec::new();
    for &(p, l) in poses {
        let q = truth
            .ik(&p)
            .map_err(|source| CalibError::Unreachable { line: 0, source })?
            .joints;
        let sol = crate::sensitivity::fk_robust(model, &q, &p)
            .map_err(|source| CalibError::Fk { line: 0, source })?;
        want.push(p.platform_to_tcp(Tool::new(l)).pos);
        got.push(sol.pose.platform_to_tcp(Tool::new(l)).pos);
        want_down.push(p.platform_to_tcp(Tool::new(l + down)).pos);
        got_down.push(sol.pose.platform_to_tcp(Tool::new(l + down)).pos);
    }
    let t = if align {
        best_rigid(&got, &want)
    } else {
        Rigid::identity()
    };
    let stats = |a: &[Vec3], b: &[Vec3]| {
        let e: Vec<f64> = a
            .iter()
            .zip(b)
            .map(|(x, y)| (t.apply(x) - y).norm())
            .collect();
        let mean = e.iter().sum::<f64>() / e.len().max(1) as f64;
        (mean, e.iter().copied().fold(0.0, f64::max))
    };
    Ok(TruthErrors {
        tcp: stats(&got, &want),
        down: stats(&got_down, &want_down),
    })
}
