//! Built-in verification of a plan, as the MCU would execute it.
//!
//! Owns [`Verifier`]: it samples the joint segments (cubic Hermite between knots) at the servo
//! period, maps every sample back to a TCP pose with forward kinematics, and measures the
//! deviation from the *programmed* path (the unblended lines and arcs of the input moves), the
//! feed and per-axis Cartesian acceleration and jerk (finite differences of the FK poses), and every
//! joint's velocity and acceleration (analytic, of the polynomials) and jerk (third finite
//! difference of the sampled positions), each against its limit. Streaming like the planner:
//! memory does not grow with the program. Used by the tests and by `hexaglide plan --verify`.

use std::collections::VecDeque;

use kinematics::{Joints, Kinematics, Pose, Tool, Vec3};

use crate::geom::{Shape, V6, vec6};
use crate::limits::Limits;
use crate::moves::Move;
use crate::output::{JointSegment, Knot};
use crate::path::programmed;

/// What verification measured. Ratios are measured maximum / limit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VerifyReport {
    /// Servo-period samples taken.
    pub samples: u64,
    /// Largest distance of the FK'd TCP from the programmed path (mm).
    pub max_path_deviation_mm: f64,
    /// Largest TCP speed / allowed feed.
    pub max_feed_ratio: f64,
    /// Largest per-axis TCP acceleration / Cartesian limit.
    pub max_cart_accel_ratio: f64,
    /// Largest joint speed / limit.
    pub max_joint_velocity_ratio: f64,
    /// Largest joint acceleration / limit.
    pub max_joint_accel_ratio: f64,
    /// Largest finite-difference joint jerk / limit.
    pub max_joint_jerk_ratio: f64,
    /// Largest per-axis finite-difference TCP jerk / Cartesian limit (third differences of
    /// the FK positions). Reported, not held: the planner holds the TCP jerk at its knots
    /// (`Config::knot_period` apart), and the joints' cubic Hermite segments between them step
    /// in acceleration at every knot, which third differences at the servo period see as
    /// jerk (up to 2.6× the limit on DXF473 with knots every 2 ms; bear.nc 1.0 with knots
    /// every 1 ms, which took 31 % more instructions). The joints' own servo-rate jerk is held
    /// (`max_joint_jerk_ratio`).
    pub max_cart_jerk_ratio: f64,
    /// Samples where forward kinematics failed.
    pub fk_failures: u64,
    /// Source line of the largest path deviation.
    pub worst_deviation_line: u32,
    /// Time (s) of the largest joint jerk ratio.
    pub worst_jerk_t: f64,
    /// Time (s) of the largest path deviation.
    pub worst_deviation_t: f64,
}

/// Streaming verifier: push the moves and the knots, read the report.
pub struct Verifier<'k> {
    kin: &'k dyn Kinematics,
    tool: Tool,
    lim: Limits,
    period: f64,
    progs: VecDeque<(u64, Shape, f64)>,
    cur: V6,
    next_idx: u64,
    prev: Option<Knot>,
    next_sample: u64,
    hist: VecDeque<(Joints, Vec3)>,
    guess: Pose,
    report: VerifyReport,
}

impl<'k> Verifier<'k> {
    /// A verifier sampling every `period` s, for a program starting at TCP pose `start`.
    pub fn new(
        kin: &'k dyn Kinematics,
        tool: Tool,
        start: Pose,
        lim: Limits,
        period: f64,
    ) -> Verifier<'k> {
        Verifier {
            kin,
            tool,
            lim,
            period,
            progs: VecDeque::new(),
            cur: vec6(&start),
            next_idx: 0,
            prev: None,
            next_sample: 0,
            hist: VecDeque::new(),
            guess: start.tcp_to_platform(tool),
            report: VerifyReport::default(),
        }
    }

    /// Records the programmed geometry of the next move (push every move the planner got).
    pub fn push_move(&mut self, m: &Move) {
        let idx = self.next_idx;
        self.next_idx += 1;
        if let Some((shape, len, end)) = programmed(m, &self.cur) {
            self.progs.push_back((idx, shape, len));
            self.cur = end;
        }
    }

    /// Verifies the joint segment ending at `k`.
    pub fn push_knot(&mut self, k: &Knot) {
        let Some(a) = self.prev.replace(*k) else {
            return;
        };
        let Some(seg) = JointSegment::hermite(&a, k) else {
            return;
        };
        let lo = a.moves.0.min(k.moves.0);
        let hi = a.moves.1.max(k.moves.1);
        while self.progs.len() > 1 && self.progs[0].0 + 1 < lo {
            self.progs.pop_front();
        }
        let feed_limit = a.feed_limit.max(k.feed_limit);
        let h = self.period;
        loop {
            let t = self.next_sample as f64 * h;
            if t > k.t {
                break;
            }
            self.next_sample += 1;
            let (q, v, acc) = seg.eval(t);
            self.sample(t, q, v, acc, lo, hi, feed_limit, k.line);
        }
    }

    /// The report so far.
    pub fn report(&self) -> VerifyReport {
        self.report
    }

    #[allow(clippy::too_many_arguments)]
    fn sample(
        &mut self,
        t: f64,
        q: Joints,
        v: Joints,
        acc: Joints,
        lo: u64,
        hi: u64,
        feed_limit: f64,
        line: u32,
    ) {
        let r = &mut self.report;
        r.samples += 1;
        for j in 0..6 {
            r.max_joint_velocity_ratio = r
                .max_joint_velocity_ratio
                .max(v[j].abs() / self.lim.joint_velocity[j]);
            r.max_joint_accel_ratio = r
                .max_joint_accel_ratio
                .max(acc[j].abs() / self.lim.joint_accel[j]);
        }
        let tcp = match self.kin.forward(&q, &self.guess) {
            Ok(sol) => {
                self.guess = sol.pose;
                sol.pose.platform_to_tcp(self.tool)
            }
            Err(_) => {
                r.fk_failures += 1;
                self.hist.clear();
                return;
            }
        };
        let p = tcp.pos;
        let mut dev = f64::INFINITY;
        for (idx, shape, len) in &self.progs {
            if *idx + 1 >= lo && *idx <= hi + 1 {
                dev = dev.min(distance(shape, *len, &p));
            }
        }
        if dev.is_finite() && dev > r.max_path_deviation_mm {
            r.max_path_deviation_mm = dev;
            r.worst_deviation_line = line;
            r.worst_deviation_t = t;
        }
        self.hist.push_back((q, p));
        if self.hist.len() > 4 {
            self.hist.pop_front();
        }
        let h = self.period;
        let n = self.hist.len();
        if n >= 3 {
            let (p0, p1, p2) = (self.hist[n - 3].1, self.hist[n - 2].1, self.hist[n - 1].1);
            let feed = (p2 - p0).norm() / (2.0 * h);
            if feed_limit > 0.0 {
                r.max_feed_ratio = r.max_feed_ratio.max(feed / feed_limit);
            }
            let a = (p2 - p1 * 2.0 + p0) / (h * h);
            r.max_cart_accel_ratio = r.max_cart_accel_ratio.max(a.amax() / self.lim.cart_accel);
        }
        if n == 4 {
            let d3p = self.hist[3].1 - self.hist[2].1 * 3.0 + self.hist[1].1 * 3.0 - self.hist[0].1;
            let jp = d3p / (h * h * h);
            r.max_cart_jerk_ratio = r.max_cart_jerk_ratio.max(jp.amax() / self.lim.cart_jerk);
            let d3 = self.hist[3].0 - self.hist[2].0 * 3.0 + self.hist[1].0 * 3.0 - self.hist[0].0;
            for j in 0..6 {
                let ratio = d3[j].abs() / (h * h * h) / self.lim.joint_jerk[j];
                if ratio > r.max_joint_jerk_ratio {
                    r.max_joint_jerk_ratio = ratio;
                    r.worst_jerk_t = t - 1.5 * h; // the centre of the four samples
                }
            }
        }
    }
}

/// Distance from `p` to the position part of a programmed primitive.
fn distance(shape: &Shape, len: f64, p: &Vec3) -> f64 {
    let pos = |s: f64| -> Vec3 { shape.eval(s).x.fixed_rows::<3>(0).into_owned() };
    match shape {
        Shape::Line { c0, d } => {
            let a: Vec3 = c0.fixed_rows::<3>(0).into_owned();
            let dir: Vec3 = d.fixed_rows::<3>(0).into_owned();
            let dd = dir.norm_squared();
            let s = if dd > 0.0 {
                ((p - a).dot(&dir) / dd).clamp(0.0, len)
            } else {
                0.0
            };
            (a + dir * s - p).norm()
        }
        Shape::Helix {
            c, u, v, n, k, w, ..
        } => {
            // Candidates: the angle of p about the axis, on every turn whose height fits,
            // then a golden-section refinement of ±0.2 rad around the best.
            let rel = p - c;
            let phi_p = rel.dot(v).atan2(rel.dot(u));
            let total = w * len;
            let tau = std::f64::consts::TAU;
            let mut best = (f64::INFINITY, 0.0);
            let turns = (total / tau).ceil() as i64 + 1;
            for kk in -1..=turns {
                let phi = (phi_p + tau * kk as f64).clamp(0.0, total);
                let d = (pos(phi / w) - p).norm();
                if d < best.0 {
                    best = (d, phi);
                }
            }
            let _ = (n, k);
            let (mut a, mut b) = ((best.1 - 0.2).max(0.0), (best.1 + 0.2).min(total));
            let g = 0.5 * (5f64.sqrt() - 1.0);
            for _ in 0..40 {
                let c1 = b - g * (b - a);
                let d1 = a + g * (b - a);
                if (pos(c1 / w) - p).norm() < (pos(d1 / w) - p).norm() {
                    b = d1;
                } else {
                    a = c1;
                }
            }
            (pos(0.5 * (a + b) / w) - p).norm().min(best.0)
        }
        Shape::Corner { .. } | Shape::Cubic { .. } | Shape::Quintic { .. } => {
            // Not a programmed primitive; a coarse scan for completeness.
            (0..=64)
                .map(|i| (pos(len * i as f64 / 64.0) - p).norm())
                .fold(f64::INFINITY, f64::min)
        }
    }
}

/// Verifies a whole plan (convenience for tests and the CLI).
pub fn verify_plan(
    kin: &dyn Kinematics,
    tool: Tool,
    start: Pose,
    moves: &[Move],
    knots: &[Knot],
    lim: &Limits,
    period: f64,
) -> VerifyReport {
    let mut v = Verifier::new(kin, tool, start, *lim, period);
    for m in moves {
        v.push_move(m);
    }
    for k in knots {
        v.push_knot(k);
    }
    v.report()
}
