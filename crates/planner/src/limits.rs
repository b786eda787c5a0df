//! The limits the planner must respect and the knobs of the method.
//!
//! Owns [`Limits`] (joint and Cartesian velocity, acceleration and jerk; plain numbers the
//! caller fills, e.g. from the machine file) and [`Config`] (grid, look-ahead, servo and knot
//! periods, safety margins). Does not know the machine file: `Default` is DESIGN.md §3.

use kinematics::units::rad;

/// Velocity, acceleration and jerk limits. Millimetres, radians and seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Joint (slider) speed, mm/s.
    pub joint_velocity: [f64; 6],
    /// Joint acceleration, mm/s².
    pub joint_accel: [f64; 6],
    /// Joint jerk, mm/s³.
    pub joint_jerk: [f64; 6],
    /// Largest TCP speed (mm/s); also the speed of rapids.
    pub max_feed: f64,
    /// Cartesian TCP acceleration per axis X, Y, Z (mm/s²).
    pub cart_accel: f64,
    /// Cartesian TCP jerk per axis (mm/s³).
    pub cart_jerk: f64,
    /// Angular rate of each of A, B, C (rad/s).
    pub angular_velocity: f64,
    /// Angular acceleration of each of A, B, C (rad/s²).
    pub angular_accel: f64,
    /// Corner tolerance of `G64` without `P` (mm).
    pub default_tolerance: f64,
}

impl Default for Limits {
    /// The default machine of DESIGN.md §3.
    fn default() -> Limits {
        Limits {
            joint_velocity: [500.0; 6],
            joint_accel: [5000.0; 6],
            joint_jerk: [100_000.0; 6],
            max_feed: 20_000.0 / 60.0,
            cart_accel: 3000.0,
            cart_jerk: 50_000.0,
            angular_velocity: rad(90.0),
            angular_accel: rad(900.0),
            default_tolerance: 0.01,
        }
    }
}

impl Limits {
    /// The jerk-filter window T = factor·A/J (s) for the tightest axis: a moving average of
    /// width T bounds s⃛ by the spread of s̈ over T divided by T, so factor 2 covers a full
    /// swing −A…+A and factor 1 a swing 0…A (profile.rs; the planner's check covers the rest).
    pub fn fir_window(&self, factor: f64) -> f64 {
        let mut t = self.cart_accel / self.cart_jerk;
        for j in 0..6 {
            t = t.max(self.joint_accel[j] / self.joint_jerk[j]);
        }
        factor * t
    }

    /// Whether every limit is a positive finite number.
    pub fn is_valid(&self) -> bool {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        self.joint_velocity.iter().all(|&x| pos(x))
            && self.joint_accel.iter().all(|&x| pos(x))
            && self.joint_jerk.iter().all(|&x| pos(x))
            && [
                self.max_feed,
                self.cart_accel,
                self.cart_jerk,
                self.angular_velocity,
                self.angular_accel,
            ]
            .into_iter()
            .all(pos)
            && self.default_tolerance.is_finite()
            && self.default_tolerance >= 0.0
    }
}

/// Method parameters. `Default` is what the tests and benchmarks use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// Largest path-grid step (mm of path parameter).
    pub grid_step: f64,
    /// Look-ahead: a window is planned once this much path (mm) is queued. The window always
    /// ends at a stop, so any value is safe; shorter is slower.
    pub lookahead: f64,
    /// Path (mm) at the end of a window that is planned again with the next one (at least
    /// half the window is committed, then back to the last stop in the later half of that):
    /// ≥ the stopping distance keeps the commit time-optimal (37.5 mm at the default joint
    /// limits, notes-planning.md §6).
    pub reserve: f64,
    /// Most grid points in one window (bounds memory on dense programs).
    pub max_window_points: usize,
    /// Time between output knots (s).
    pub knot_period: f64,
    /// Servo period used by `verify` and for the discrete-jerk cap at curvature steps (s).
    pub servo_period: f64,
    /// Share of the velocity limits the envelope may use (covers interpolation between knots).
    pub velocity_margin: f64,
    /// Share of the acceleration limits the envelope may use.
    pub accel_margin: f64,
    /// Share of the jerk limits the profile may use (finite-difference jerk is noisier).
    pub jerk_margin: f64,
    /// Orientation tolerance of corner blends (rad), the angular twin of `G64 P`.
    pub orientation_tolerance: f64,
    /// Longest line (mm) that joins a run of short lines fitted as one curvature-continuous
    /// spline within `G64 P` (`fit.rs`); 0 blends every corner on its own.
    pub fit_max_chord: f64,
    /// Distance (mm) between full workspace checks along the path (IK runs at every point).
    pub check_step: f64,
    /// Most repair rounds per window before giving up on a residual violation.
    pub max_repairs: usize,
    /// Compute the bound T*₂ and the derated Cartesian baseline in the same windows (two more
    /// TOPP-RA passes per window; the controller can switch them off).
    pub figures: bool,
    /// Jerk-filter window in units of A/J (`Limits::fir_window`): each stop or sharp corner
    /// costs about this window over the bound. 2 covers a full −A…+A swing of the raw s̈ a
    /// priori. 1.5 (a stop or a corner swings A; the knot checks repair the rest) gained
    /// +0.01…+0.06 efficiency on the tests and the corpus, but left a joint jerk of 1.13× on a
    /// corpus program and knots the repair could not fix on others: rejected.
    /// 1.05 (5 % of the jerk limit left for the geometric terms) with every crest of the raw
    /// profile (where s̈ flips from +u to −u) flattened for T, crests too narrow for that
    /// climbed at half the acceleration, dip holds reaching the first grid point beyond
    /// ±0.55·ṡ·T, spline ends gridded finely so that point is near, and each window committed
    /// where its raw profile has been flat for T (a commit inside a crest's flat top, followed
    /// by a window that braked at once, was a full swing within T again): the 74 corpus
    /// programs took 0.17 % less time in all (56 of them ≥ 0.80; corner-dense and G61
    /// programs 2–8 % less, enclosure.nc 3.8 % and a stress test 13 % more), but 13 knots of
    /// one program stayed unrepaired (dips a repair made, which `topp::erode` does not hold)
    /// and the feed between knots reached 1.0002 of its limit on another. Not kept.
    pub filter_factor: f64,
    /// Share k of the acceleration limits the raw profile (the envelope the filter averages)
    /// may use; the filter window shrinks with it, T = `filter_factor`·k·A/J, so the jerk bound
    /// is the same. The trade: every change of speed Δv takes Δv/(k·A) + T, which is least at
    /// k = √(Δv·J/2)/A — 1 for a rapid from rest, 0.5 at Δv ≈ 90 mm/s, 0.25 for the 20 mm/s
    /// dips of a corner-dense program (default machine, A = 3 m/s², J = 50 m/s³); a
    /// jerk-limited optimum takes 2√(Δv/J) there, the full-A filter 2.5× that. Measured on
    /// 74 corpus programs (Σbound/Σduration) and the test programs: 1 → 0.900, 0.7 → 0.916,
    /// 0.5 → 0.923, 0.35 → 0.929; at 0.5 the test programs gain up to +0.10 efficiency, rapids
    /// lose 0.03 and the pass at the workspace edge 1.46× → 1.43× over the derated baseline; at
    /// 0.35 that pass drops to 1.34×. Knots are still checked against the full limits. The
    /// largest share: a stretch between stops that no window commits whole may take 0.35–1
    /// of it with its window shrunk alike, and one that a window commits whole its own
    /// (`Planner::open_stretches`, `Planner::stretch_windows`).
    pub accel_share: f64,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            grid_step: 1.0,
            lookahead: 150.0,
            reserve: 50.0,
            max_window_points: 4096,
            knot_period: 0.002,
            servo_period: 0.001,
            velocity_margin: 0.999,
            accel_margin: 0.995,
            jerk_margin: 0.95,
            orientation_tolerance: 0.002,
            fit_max_chord: 5.0,
            check_step: 5.0,
            max_repairs: 16,
            filter_factor: 2.0,
            accel_share: 0.5,
            figures: true,
        }
    }
}
