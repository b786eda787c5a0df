//! `hexaglide plan FILE`: plan a program with the time-optimal, joint-aware planner and report
//! its figures; optionally write the trajectory at the servo period (`--out`), verify it
//! (`--verify`), print one JSON object (`--json`), and plan without the bound and baseline as
//! the controller does (`--no-figures`, for its planning time).
//!
//! Owns the command only: G-code → steps is `controller::moves`, planning and verification are
//! `planner`. A tool length change (at rest) starts a new planner with the new tool, as the
//! controller does; times and figures run on across it. The wall clock is read here, around
//! planner calls, for `planning_s` (the planner itself never reads one).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use controller::moves::{Step, Steps, planner_config, planner_limits};
use controller::program::{self, Program};
use gcode::Interpreter;
use kinematics::{Hexaglide, Joints, Kinematics, Pose, Tool};
use miette::{LabeledSpan, MietteDiagnostic, NamedSource, Report};
use planner::{Config, JointSegment, Knot, PlanError, Planner, Stats, Verifier, VerifyReport};

use crate::program_arg::ProgramArg;

/// Arguments of `plan`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    program: ProgramArg,
    /// Write the trajectory sampled at the servo period: t,q1..q6,x,y,z,a,b,c (s, mm, degrees).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Print one JSON object with the figures (implies --verify).
    #[arg(long)]
    json: bool,
    /// Sample the output at the servo period, FK it back, and check it against every limit.
    #[arg(long)]
    verify: bool,
    /// Plan as the controller does: without the bound and the derated baseline (their figures
    /// are then 0).
    #[arg(long)]
    no_figures: bool,
}

/// Figures summed over the planners of one program (one per tool).
#[derive(Default)]
struct Totals {
    stats: Stats,
    rep: VerifyReport,
    t0: f64,
    planning: f64,
}

impl Totals {
    fn add(&mut self, s: &Stats) {
        let t = &mut self.stats;
        t.blocks += s.blocks;
        t.segments += s.segments;
        t.grid_points += s.grid_points;
        t.knots += s.knots;
        t.windows += s.windows;
        t.repairs += s.repairs;
        t.unrepaired += s.unrepaired;
        t.duration_s += s.duration_s;
        t.bound_s += s.bound_s;
        t.bound_jerk_s += s.bound_jerk_s;
        t.dwell_s += s.dwell_s;
        // The baseline derates each section by its own factor: add derated durations.
        t.cartesian_s += s.derated_cartesian_s();
        t.cartesian_joint_velocity_ratio = t
            .cartesian_joint_velocity_ratio
            .max(s.cartesian_joint_velocity_ratio);
        t.cartesian_joint_accel_ratio = t
            .cartesian_joint_accel_ratio
            .max(s.cartesian_joint_accel_ratio);
    }
    fn merge(&mut self, r: &VerifyReport) {
        let m = &mut self.rep;
        m.samples += r.samples;
        m.fk_failures += r.fk_failures;
        m.max_feed_ratio = m.max_feed_ratio.max(r.max_feed_ratio);
        m.max_cart_accel_ratio = m.max_cart_accel_ratio.max(r.max_cart_accel_ratio);
        m.max_joint_velocity_ratio = m.max_joint_velocity_ratio.max(r.max_joint_velocity_ratio);
        m.max_joint_accel_ratio = m.max_joint_accel_ratio.max(r.max_joint_accel_ratio);
        if r.max_joint_jerk_ratio > m.max_joint_jerk_ratio {
            m.max_joint_jerk_ratio = r.max_joint_jerk_ratio;
            // A section's times start at its own first knot; the program's at its first.
            m.worst_jerk_t = self.t0 + r.worst_jerk_t;
        }
        m.max_cart_jerk_ratio = m.max_cart_jerk_ratio.max(r.max_cart_jerk_ratio);
        if r.max_path_deviation_mm > m.max_path_deviation_mm {
            m.max_path_deviation_mm = r.max_path_deviation_mm;
            m.worst_deviation_line = r.worst_deviation_line;
        }
    }
}

/// One planner section (one tool) with its verifier and CSV sampler.
struct Section<'k> {
    planner: Planner<'k>,
    verifier: Option<Verifier<'k>>,
    tool: Tool,
    last: Option<Knot>,
    next_sample: u64,
    guess: Pose,
}

/// Everything `run` carries through the program.
struct Run<'k> {
    kin: &'k Hexaglide,
    lim: planner::Limits,
    cfg: Config,
    verify: bool,
    out: Option<std::io::BufWriter<std::fs::File>>,
    totals: Totals,
}

impl<'k> Run<'k> {
    fn section(&self, tool: Tool, start: Pose) -> Result<Section<'k>, PlanError> {
        Ok(Section {
            planner: Planner::new(self.kin, tool, start, self.lim, self.cfg)?,
            verifier: self
                .verify
                .then(|| Verifier::new(self.kin, tool, start, self.lim, self.cfg.servo_period)),
            tool,
            last: None,
            next_sample: 0,
            guess: start.tcp_to_platform(tool),
        })
    }

    /// Pulls every ready knot into the verifier and the CSV.
    fn drain(&mut self, sec: &mut Section<'k>) -> miette::Result<()> {
        while let Some(k) = sec.planner.pop() {
            if let Some(v) = &mut sec.verifier {
                v.push_knot(&k);
            }
            if let (Some(out), Some(a)) = (&mut self.out, sec.last) {
                write_samples(
                    out,
                    self.kin,
                    sec,
                    &a,
                    &k,
                    self.totals.t0,
                    self.cfg.servo_period,
                )?;
            }
            sec.last = Some(k);
        }
        Ok(())
    }

    /// Finishes a section; returns the TCP pose where it ended.
    fn close(&mut self, mut sec: Section<'k>) -> miette::Result<Result<Pose, PlanError>> {
        let t = Instant::now();
        let r = sec.planner.finish();
        self.totals.planning += t.elapsed().as_secs_f64();
        if let Err(e) = r {
            return Ok(Err(e));
        }
        self.drain(&mut sec)?;
        self.totals.add(sec.planner.stats());
        if let Some(v) = &sec.verifier {
            self.totals.merge(&v.report());
        }
        self.totals.t0 += sec.planner.stats().duration_s;
        let end = sec
            .last
            .map_or(sec.guess.platform_to_tcp(sec.tool), |k| k.tcp);
        Ok(Ok(end))
    }
}

fn io(e: std::io::Error) -> Report {
    miette::miette!("cannot write the trajectory: {e}")
}

/// Samples of the joint segment a → b at the servo period, with FK'd TCP poses.
fn write_samples(
    out: &mut impl Write,
    kin: &Hexaglide,
    sec: &mut Section,
    a: &Knot,
    b: &Knot,
    t0: f64,
    h: f64,
) -> miette::Result<()> {
    let Some(seg) = JointSegment::hermite(a, b) else {
        return Ok(());
    };
    loop {
        let t = sec.next_sample as f64 * h;
        if t > b.t {
            return Ok(());
        }
        sec.next_sample += 1;
        let (q, _, _): (Joints, _, _) = seg.eval(t);
        let tcp = match kin.forward(&q, &sec.guess) {
            Ok(s) => {
                sec.guess = s.pose;
                s.pose.platform_to_tcp(sec.tool)
            }
            Err(_) => a.tcp,
        };
        let c = tcp.to_mm_deg();
        writeln!(
            out,
            "{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
            t0 + t,
            q[0],
            q[1],
            q[2],
            q[3],
            q[4],
            q[5],
            c[0],
            c[1],
            c[2],
            c[3],
            c[4],
            c[5]
        )
        .map_err(io)?;
    }
}

/// A planner error as a diagnostic at its source line.
fn plan_report(e: &PlanError, prog: &Program) -> Report {
    let line = match e {
        PlanError::Workspace { line, .. }
        | PlanError::BadArc { line, .. }
        | PlanError::BadFeed { line, .. }
        | PlanError::NotFinite { line, .. }
        | PlanError::Finished { line } => Some(*line),
        _ => None,
    };
    let mut diag =
        MietteDiagnostic::new(format!("{}: {e}", prog.name)).with_code("hexaglide::plan");
    if let Some(line) = line {
        let mut start = 0;
        for (i, l) in prog.text.split_inclusive('\n').enumerate() {
            if i + 1 == line as usize {
                let len = l.trim_end().len().max(1);
                diag = diag.with_labels([LabeledSpan::at(start..start + len, e.to_string())]);
                return Report::new(diag)
                    .with_source_code(NamedSource::new(prog.name.clone(), prog.text.clone()));
            }
            start += l.len();
        }
    }
    Report::new(diag)
}

/// Plans the program and prints its figures.
pub fn run(args: Args) -> miette::Result<ExitCode> {
    let (m, prog, setup) = args.program.load()?;
    let cfg = Config {
        figures: !args.no_figures,
        ..planner_config(&m)
    };
    let out = match &args.out {
        None => None,
        Some(p) => {
            let f = std::fs::File::create(p)
                .map_err(|e| miette::miette!("cannot create {}: {e}", p.display()))?;
            let mut w = std::io::BufWriter::new(f);
            writeln!(w, "t,q1,q2,q3,q4,q5,q6,x,y,z,a,b,c").map_err(io)?;
            Some(w)
        }
    };
    let mut run = Run {
        kin: &m.kinematics,
        lim: planner_limits(&m),
        cfg,
        verify: args.verify || args.json,
        out,
        totals: Totals::default(),
    };
    let start = Pose::from_mm_deg(program::start_pose(&m));
    let mut sec = run
        .section(Tool::NONE, start)
        .map_err(|e| plan_report(&e, &prog))?;
    for step in Steps::new(Interpreter::new(&prog.name, &prog.text, setup)) {
        let step = step.map_err(|e| miette::miette!("{}: {e}", prog.name))?;
        match step {
            Step::Move(mv) => {
                if let Some(v) = &mut sec.verifier {
                    v.push_move(&mv);
                }
                let t = Instant::now();
                let r = sec.planner.push(&mv);
                run.totals.planning += t.elapsed().as_secs_f64();
                if let Err(e) = r {
                    eprintln!("{:?}", plan_report(&e, &prog));
                    return Ok(ExitCode::from(1));
                }
                run.drain(&mut sec)?;
            }
            Step::Tool(tool) if tool != sec.tool => {
                let old = sec.tool;
                let end = match run.close(sec)? {
                    Ok(p) => p,
                    Err(e) => {
                        eprintln!("{:?}", plan_report(&e, &prog));
                        return Ok(ExitCode::from(1));
                    }
                };
                // At rest the platform stays put; the tool tip moves with the new length.
                let platform = end.tcp_to_platform(old);
                sec = run
                    .section(tool, platform.platform_to_tcp(tool))
                    .map_err(|e| plan_report(&e, &prog))?;
            }
            Step::Tool(_) | Step::Event { .. } => {}
        }
    }
    if let Err(e) = run.close(sec)? {
        eprintln!("{:?}", plan_report(&e, &prog));
        return Ok(ExitCode::from(1));
    }
    if let Some(out) = &mut run.out {
        out.flush().map_err(io)?;
    }
    let t = &run.totals;
    let s = &t.stats;
    let r = &t.rep;
    let eff = if s.duration_s > 0.0 {
        s.bound_s / s.duration_s
    } else {
        1.0
    };
    if args.json {
        let v = serde_json::json!({
            "program": prog.name,
            "duration_s": s.duration_s,
            "bound_s": s.bound_s,
            "efficiency": eff,
            "bound_jerk_s": s.bound_jerk_s,
            "jerk_ceiling": s.jerk_ceiling(),
            "derated_cartesian_s": s.cartesian_s,
            "speedup_over_derated": if s.duration_s > 0.0 { s.cartesian_s / s.duration_s } else { 1.0 },
            "max_path_deviation_mm": r.max_path_deviation_mm,
            "worst_deviation_line": r.worst_deviation_line,
            "max_feed_ratio": r.max_feed_ratio,
            "max_cart_accel_ratio": r.max_cart_accel_ratio,
            "max_joint_velocity_ratio": r.max_joint_velocity_ratio,
            "max_joint_accel_ratio": r.max_joint_accel_ratio,
            "max_joint_jerk_ratio": r.max_joint_jerk_ratio,
            "max_cart_jerk_ratio": r.max_cart_jerk_ratio,
            "fk_failures": r.fk_failures,
            "samples": r.samples,
            "blocks": s.blocks,
            "segments": s.segments,
            "grid_points": s.grid_points,
            "knots": s.knots,
            "repairs": s.repairs,
            "unrepaired": s.unrepaired,
            "planning_s": t.planning,
        });
        println!("{v}");
    } else {
        println!(
            "{}: {} blocks, {:.3} s (bound {:.3} s, efficiency {:.3}; jerk-aware bound {:.3} s, ceiling {:.3}; derated Cartesian {:.3} s), planned in {:.3} s",
            prog.name,
            s.blocks,
            s.duration_s,
            s.bound_s,
            eff,
            s.bound_jerk_s,
            s.jerk_ceiling(),
            s.cartesian_s,
            t.planning
        );
        if args.verify {
            println!(
                "verify: {} samples, deviation {:.4} mm (line {}), feed {:.6}, joint v {:.6} a {:.6} j {:.4} (at {:.3} s), TCP a {:.6} j {:.4}, FK failures {}",
                r.samples,
                r.max_path_deviation_mm,
                r.worst_deviation_line,
                r.max_feed_ratio,
                r.max_joint_velocity_ratio,
                r.max_joint_accel_ratio,
                r.max_joint_jerk_ratio,
                r.worst_jerk_t,
                r.max_cart_accel_ratio,
                r.max_cart_jerk_ratio,
                r.fk_failures
            );
        }
    }
    let clean = !run.verify
        || (r.fk_failures == 0
            && r.max_feed_ratio <= 1.0 + 1e-6
            && r.max_joint_velocity_ratio <= 1.0 + 1e-6
            && r.max_joint_accel_ratio <= 1.0 + 1e-6
            && r.max_joint_jerk_ratio <= 1.01
            && r.max_cart_accel_ratio <= 1.0 + 1e-6);
    Ok(if clean {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
