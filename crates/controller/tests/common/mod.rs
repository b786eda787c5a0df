//! Shared set-up for the closed-loop tests: a simulated machine behind the
//! real host session, configured as `SimConfig::link_config` says.
#![allow(dead_code)] // each test binary uses a different subset

use controller::link::{Session, SimLink};
use protocol::{Msg, PerAxis, Segment};
use sim::trajectory::CosineMoves;
use sim::{LinkFaults, Rig, SimConfig};

/// Segment length used by the tests, µs (notes-link.md: 1–4 ms knots).
pub const SEGMENT_US: u32 = 4_000;

/// A connected, configured session over a simulated machine.
pub fn session(cfg: SimConfig, faults: LinkFaults, seed: u64) -> Session<SimLink> {
    let (mcu_cfg, axes) = cfg.link_config();
    let mut s = Session::new(SimLink::new(Rig::new(cfg.clone(), faults, seed)));
    s.connect(2_000_000).expect("connect");
    s.configure(mcu_cfg, &axes, 2_000_000).expect("configure");
    // Homing: the encoders are incremental, so declare where the sliders are.
    let home: Vec<i32> = cfg.start_mm[..cfg.axes]
        .iter()
        .map(|&mm| cfg.counts(mm))
        .collect();
    s.send(Msg::SetPosition(PerAxis::from_slice(&home)));
    s.pump_until(1_000_000, "homing ack", Session::settled)
        .expect("home");
    s
}

/// A cosine move of every axis and its segments.
/// `cycles`·(1, 2, 1, …) cycles per axis; must respect the joint speed limit.
pub fn moves(
    cfg: &SimConfig,
    amplitude_mm: f64,
    duration_s: f64,
    cycles: u32,
) -> (CosineMoves, Vec<Segment>) {
    let m = CosineMoves::new(cfg, amplitude_mm, duration_s).with_cycles(cycles);
    assert!(
        m.peak_speed_mm_s() <= cfg.v_max_mm_s,
        "test trajectory too fast: {} mm/s",
        m.peak_speed_mm_s()
    );
    let segs = m.segments(cfg, SEGMENT_US);
    (m, segs)
}

/// Runs `text` on the simulated default machine as `hexaglide run` does (brought up with
/// `hardware::bring_up`, streamed by `job::execute`), the optional-stop switch set to
/// `optional_stop`; `hook` sees every pump round. Returns the executed TCP path and outcome.
pub fn run_program(
    text: &str,
    optional_stop: bool,
    mut hook: impl FnMut(&mut Session<SimLink>, &controller::job::Monitor),
) -> (Vec<controller::evaluate::Sample>, controller::job::Outcome) {
    use controller::job::{self, Monitor, Trajectory};
    use controller::{hardware, program};
    let m = machine::default_machine();
    let setup = program::setup(&m, program::DEFAULT_TOOL_TABLE).unwrap();
    let pre = controller::preflight::check_machine(&m, "t.ngc", text, setup.clone());
    assert!(pre.ok(), "{:?}", pre.problems);
    let rig = Rig::new(hardware::sim_config(&m), LinkFaults::NONE, 3);
    let mut s = Session::new(SimLink::new(rig));
    let tick = hardware::bring_up(&mut s, &m).unwrap();
    let mut traj = Trajectory::new(&m, "t.ngc", text, setup, tick).unwrap();
    traj.optional_stop.set(optional_stop);
    let mut mon = Monitor::new(m.kinematics.home_pose());
    let r = job::execute(
        &mut s,
        &mut traj,
        &mut mon,
        &m.kinematics,
        m.encoder.resolution,
        600_000_000,
        |s, mon| hook(s, mon),
    );
    let exec = job::executed_tcp(&traj, &mon);
    let (o, _) = job::outcome(&traj.record, &mon, &exec, &r);
    (exec, o)
}
