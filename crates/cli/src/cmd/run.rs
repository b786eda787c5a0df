//! `hexaglide run FILE`: preflight, then machine the program on the simulated Hexaglide (or a
//! real one with `--port`), with a progress bar and a summary; `--report` writes the summary
//! as JSON, `--plot` draws programmed against executed path.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use controller::job::{self, Monitor, Outcome, Trajectory};
use controller::link::{Link, SerialLink, Session, SimLink};
use controller::program::Program;
use controller::{hardware, preflight};
use indicatif::{ProgressBar, ProgressStyle};
use machine::Machine;
use protocol::{Msg, State};
use sim::{Injection, LinkFaults, Rig};

use crate::cmd::check::problem_report;
use crate::program_arg::ProgramArg;

/// Arguments of `run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    program: ProgramArg,
    /// Serial port of a real MCU (default: the built-in simulator).
    #[arg(long, value_name = "DEV")]
    port: Option<String>,
    /// Write the summary as JSON.
    #[arg(long, value_name = "FILE.json")]
    report: Option<PathBuf>,
    /// Plot programmed vs executed path, contour error and slider motion (.svg or .png).
    #[arg(long, value_name = "FILE.svg|FILE.png")]
    plot: Option<PathBuf>,
    /// Pace the simulator to the wall clock.
    #[arg(long)]
    realtime: bool,
    /// Simulated link: bit-error rate.
    #[arg(long, value_name = "P", default_value_t = 0.0)]
    fault_ber: f64,
    /// Simulated link: probability that a frame is dropped.
    #[arg(long, value_name = "P", default_value_t = 0.0)]
    fault_drop: f64,
    /// Simulated link: pull the cable this many seconds into the program.
    #[arg(long, value_name = "S")]
    fault_disconnect_at: Option<f64>,
    /// Seed of the simulator's noise and faults.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

/// Ctrl-C presses since the run started (the handler only counts; the run loop acts).
static INTERRUPTS: AtomicU32 = AtomicU32::new(0);

/// Ctrl-C: the first press is a feed hold — the MCU decelerates along the path — and once the
/// machine stands the job is aborted; a second press aborts at once (also on the path).
fn on_interrupt<L: Link>(s: &mut Session<L>, held: &mut bool, pb: &ProgressBar) {
    let presses = INTERRUPTS.load(Ordering::Relaxed);
    if presses == 0 {
        return;
    }
    if !*held {
        *held = true;
        s.send(Msg::FeedHold);
        pb.println("feed hold: stopping on the path, then aborting (Ctrl-C again aborts now)");
    }
    let standing = s.latest().is_some_and(|t| t.held_at_rest());
    if presses > 1 || standing {
        s.abort();
    }
}

/// Connects, configures and homes the MCU behind `session` (its tick rate).
pub(crate) fn bring_up<L: Link>(session: &mut Session<L>, m: &Machine) -> miette::Result<u32> {
    hardware::bring_up(session, m).map_err(|e| miette::miette!("{e}"))
}

pub(crate) fn bar(quiet: bool, planned_hint: u64) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(planned_hint.max(1));
    pb.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] line {prefix:>6} {wide_bar} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb
}

/// Streams the program and measures it; generic over the link.
#[allow(clippy::too_many_arguments)]
pub(crate) fn machine_it<L: Link>(
    session: &mut Session<L>,
    m: &Machine,
    prog: &Program,
    setup: gcode::Setup,
    tick_hz: u32,
    pb: &ProgressBar,
    realtime: bool,
    mut inject: impl FnMut(&mut Session<L>, f64),
) -> miette::Result<(
    Outcome,
    job::Record,
    Vec<controller::evaluate::Sample>,
    Vec<f64>,
)> {
    let mut traj = Trajectory::new(m, &prog.name, &prog.text, setup, tick_hz)
        .map_err(|e| miette::miette!("{e}"))?;
    let progress = traj.progress.clone();
    let stops = traj.stops.clone();
    let mut monitor = Monitor::new(m.kinematics.home_pose());
    let wall = Instant::now();
    let sim_t0 = session.now().0;
    let mut held = false;
    let mut first_motion: Option<f64> = None;
    let mut resuming = false;
    let result = job::execute(
        session,
        &mut traj,
        &mut monitor,
        &m.kinematics,
        m.encoder.resolution,
        24 * 3600 * 1_000_000,
        |s, mon| {
            let t = mon.traj_s();
            inject(s, t);
            on_interrupt(s, &mut held, pb);
            // A program stop (M0/M1) holds the MCU at rest; `run` has no operator to press
            // Resume, so it goes on at once (`serve` waits for the button).
            if mon.last.is_some_and(|t| t.state == State::Running) {
                resuming = false;
            }
            if !held && !resuming && mon.last.is_some_and(|t| t.held_at_rest()) {
                resuming = true;
                let line = job::stop_line(&stops, mon.ticks).unwrap_or(0);
                // Through `suspend`: shown also when the bar is hidden (`-q`, no terminal).
                pb.suspend(|| {
                    eprintln!("program stop at line {line}: resuming (no operator in `run`)")
                });
                s.send(Msg::Resume);
            }
            if first_motion.is_none() && mon.last.is_some_and(|t| t.state == State::Running) {
                first_motion = Some(wall.elapsed().as_secs_f64());
            }
            let p = progress.get();
            if let Some(tel) = mon.last {
                let fe = tel
                    .axes
                    .as_slice()
                    .iter()
                    .map(|a| a.ferror.unsigned_abs())
                    .max()
                    .unwrap_or(0);
                pb.set_prefix(p.line.to_string());
                pb.set_position((t * 1000.0) as u64);
                pb.set_length(((p.planned_t * 1000.0) as u64).max(1));
                pb.set_message(format!(
                    "{t:7.2}/{:.2} s  F{:6.0}  ferr {:5.1} µm",
                    p.planned_t,
                    p.feed * 60.0,
                    fe as f64 * m.encoder.resolution * 1000.0
                ));
            }
            if realtime {
                let ahead = (s.now().0 - sim_t0) as f64 * 1e-6 - wall.elapsed().as_secs_f64();
                if ahead > 0.002 {
                    std::thread::sleep(Duration::from_secs_f64(ahead));
                }
            }
        },
    );
    pb.finish_and_clear();
    let executed = job::executed_tcp(&traj, &monitor);
    let (mut outcome, contour) = job::outcome(&traj.record, &monitor, &executed, &result);
    outcome.first_motion_s = first_motion;
    Ok((outcome, std::mem::take(&mut traj.record), executed, contour))
}

/// Runs the program.
pub fn run(args: Args) -> miette::Result<ExitCode> {
    if let Some(path) = &args.plot {
        crate::plot::check_path(path).map_err(|e| miette::miette!("{e}"))?;
    }
    let (m, prog, setup) = args.program.load()?;

    let rep = preflight::check_machine(&m, &prog.name, &prog.text, setup.clone());
    if !rep.ok() {
        for p in &rep.problems {
            eprintln!("{:?}", problem_report(p, &prog.text));
        }
        eprintln!(
            "{}: {} problem(s); nothing moved",
            prog.name,
            rep.problems.len() + rep.more
        );
        return Ok(ExitCode::from(1));
    }
    if !args.quiet {
        eprintln!(
            "{}: preflight ok ({} motions, {:.1} mm); machining on {}",
            prog.name,
            rep.motions,
            rep.path_mm,
            args.port.as_deref().unwrap_or("the simulator")
        );
    }
    let pb = bar(args.quiet, 1);
    // Without a handler (another one installed, or no terminal) Ctrl-C just ends the process;
    // the MCU's link watchdog then stops the machine on the path.
    let _ = ctrlc::set_handler(|| {
        INTERRUPTS.fetch_add(1, Ordering::Relaxed);
    });
    let (outcome, record, executed, contour) = match &args.port {
        Some(dev) => {
            let link = SerialLink::open(dev, 115_200).map_err(|e| miette::miette!("{dev}: {e}"))?;
            let mut s = Session::new(link);
            let tick = bring_up(&mut s, &m)?;
            machine_it(&mut s, &m, &prog, setup, tick, &pb, false, |_, _| {})?
        }
        None => {
            let faults = LinkFaults::NONE
                .bit_error_rate(args.fault_ber)
                .drop(args.fault_drop);
            let rig = Rig::new(hardware::sim_config(&m), faults, args.seed);
            let mut s = Session::new(SimLink::new(rig));
            let tick = bring_up(&mut s, &m)?;
            let mut pulled = false;
            let at = args.fault_disconnect_at;
            machine_it(
                &mut s,
                &m,
                &prog,
                setup,
                tick,
                &pb,
                args.realtime,
                |s, t| {
                    if let Some(at) = at
                        && !pulled
                        && t >= at
                    {
                        s.link_mut().rig_mut().inject(Injection::Disconnect(true));
                        pulled = true;
                    }
                },
            )?
        }
    };
    print_summary(&prog.name, &outcome);
    if let Some(path) = &args.report {
        let json = serde_json::to_string_pretty(&outcome).map_err(|e| miette::miette!("{e}"))?;
        std::fs::write(path, json + "\n")
            .map_err(|e| miette::miette!("writing {}: {e}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        crate::plot::write_plots(path, &record, &executed, &contour)
            .map_err(|e| miette::miette!("{e}"))?;
    }
    Ok(if outcome.completed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn print_summary(name: &str, o: &Outcome) {
    println!(
        "{name}: {}",
        if o.completed {
            "completed"
        } else {
            "NOT completed"
        }
    );
    println!(
        "  cycle time        {:.3} s (planned {:.3} s; time-optimal bound {:.3} s, efficiency {:.3}; derated Cartesian {:.3} s)",
        o.cycle_time_s, o.planned_time_s, o.bound_s, o.efficiency, o.derated_cartesian_s
    );
    println!(
        "  jerk-aware bound  {:.3} s (no jerk-limited plan is shorter; efficiency ceiling {:.3})",
        o.bound_jerk_s, o.jerk_ceiling
    );
    println!(
        "  contour error     max {:.2} µm, RMS {:.2} µm",
        o.contour_error_max_um, o.contour_error_rms_um
    );
    let fe: Vec<String> = o
        .following_error_max_um
        .iter()
        .map(|x| format!("{x:.1}"))
        .collect();
    println!("  following error   max per slider [{}] µm", fe.join(", "));
    println!(
        "  utilisation       joint speed {:.1} %, feed {:.1} %",
        o.joint_velocity_utilisation * 100.0,
        o.feed_utilisation * 100.0
    );
    println!("  segments          {} ({} blocks)", o.segments, o.blocks);
    if let Some(t) = o.first_motion_s {
        println!(
            "  first motion      {:.3} s after the preflight (wall clock)",
            t
        );
    }
    if o.faults.is_empty() {
        println!("  faults            none");
    } else {
        for f in &o.faults {
            println!("  fault             {f}");
        }
    }
}
