//! Running a program: preflight, plan while streaming, execute over a [`Link`], and measure
//! what the machine did.
//!
//! Owns the joint trajectory on its way to the wire ([`Trajectory`]: steps → planner →
//! knots → time-stamped Hermite segments in encoder counts and MCU ticks, one planner per tool
//! length, sections joined at rest), the live monitor (forward kinematics of every telemetry
//! frame's encoder positions, warm-started from the previous solution, into the executed TCP
//! path) and the [`Outcome`] the summary and `--report` show. The trajectory is produced lazily:
//! the session pulls segments only as the MCU queue has room, so motion starts after the
//! prefill and memory does not grow with the plan ahead of the machine.
//!
//! The reference and executed paths are kept for the accuracy figures and plots (they grow
//! with program time, ≈ 50 bytes per 4 ms knot and per telemetry frame).

use std::cell::Cell;
use std::rc::Rc;

use gcode::Interpreter;
use kinematics::{Joints, Kinematics, Pose, Tool};
use machine::Machine;
use planner::{Config, Limits, PlanError, Planner};
use protocol::{Fault, Knot as WireKnot, PerAxis, Segment, State, Telemetry};

use crate::evaluate::{self, Sample};
use crate::link::{Link, Session, SessionError};
use crate::moves::{Event, Step, Steps};
use crate::preflight;

/// Why a run did not complete.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The preflight refused the program; nothing moved.
    #[error("the program cannot run ({} problems); nothing moved", .0.problems.len() + .0.more)]
    Preflight(Box<preflight::Report>),
    /// The interpreter failed while streaming (the preflight passed, so this is a bug or a
    /// changed file).
    #[error("{0}")]
    Interpreter(gcode::GcodeError),
    /// The planner refused a move.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The link or the MCU failed.
    #[error(transparent)]
    Session(#[from] SessionError),
}

/// A piece of the program planned with one tool.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Section {
    /// Program time at which it starts (s).
    t0: f64,
    tool: Tool,
}

/// What the trajectory recorded on its way to the wire.
#[derive(Debug, Clone, Default)]
pub struct Record {
    /// Commanded TCP positions at the knots (program time).
    pub reference: Vec<Sample>,
    /// Knot times, joint positions and velocities (for plots).
    pub joints: Vec<(f64, Joints, Joints)>,
    /// Events with their line and program time.
    pub events: Vec<(u32, f64, Event)>,
    /// Largest joint speed / limit over all knots.
    pub joint_velocity_ratio: f64,
    /// Largest TCP feed / allowed feed over all knots.
    pub feed_ratio: f64,
    /// Planner figures summed over sections: duration, bound, derated baseline (s).
    pub planned_s: f64,
    /// Time-optimal bound without jerk (s).
    pub bound_s: f64,
    /// Jerk-aware lower bound (s): no plan within the jerk limits is shorter.
    pub bound_jerk_s: f64,
    /// Derated Cartesian baseline (s).
    pub derated_s: f64,
    /// Moves planned.
    pub blocks: u64,
    /// Segments produced.
    pub segments: u64,
}

/// The joint trajectory of a program as protocol segments, produced on demand.
pub struct Trajectory<'a, 'k> {
    steps: Steps<'a>,
    kin: &'k dyn Kinematics,
    lim: Limits,
    cfg: Config,
    planner: Option<Planner<'k>>,
    finishing: bool,
    steps_done: bool,
    sections: Vec<Section>,
    /// Commanded TCP at the last knot (program coordinates of the current tool).
    tcp: Pose,
    /// Program time of the last knot (s) and its tick.
    last_t: f64,
    last_tick: u64,
    tick_hz: f64,
    counts_per_mm: f64,
    held: Option<Segment>,
    /// A tool length change waiting for the current planner to drain.
    pending_tool: Option<Tool>,
    /// A program stop (its line) waiting for the current planner to drain (its last segment
    /// gets PAUSE).
    pending_pause: Option<u32>,
    /// (MCU tick, source line) of every program stop the MCU will hold at, oldest first: a
    /// user interface shows the line the machine waits at ([`stop_line`]).
    pub stops: Rc<std::cell::RefCell<std::collections::VecDeque<(u64, u32)>>>,
    /// Whether M1 stops (the operator's optional-stop switch); shared like `feed_scale`.
    pub optional_stop: Rc<Cell<bool>>,
    /// (Program time at the segment's end, its source line) of the segments produced and not
    /// yet known to be executed: a user interface pops the ones the machine has passed to
    /// show the line being executed (the progress is the newest planned, up to a look-ahead
    /// ahead). Bounded: entries older than 10 s of program time are dropped.
    pub lines: Rc<std::cell::RefCell<std::collections::VecDeque<(f64, u32)>>>,
    /// Line and program time of the newest segment, shared with the progress display.
    pub progress: Rc<Cell<Progress>>,
    /// Factor on the programmed feed of the moves planned from now on (a feed override above
    /// 100 %: the limits still hold, so it only speeds up where the feed was binding). 1.0 by
    /// default; shared so a user interface can change it while the job runs.
    pub feed_scale: Rc<Cell<f64>>,
    /// The current source line (of the last knot emitted).
    pub line: u32,
    /// The first error, if planning failed; the stream then ends (the MCU stops on the path
    /// when its queue runs dry).
    pub error: Option<RunError>,
    /// What was recorded.
    pub record: Record,
}

impl<'a, 'k> Trajectory<'a, 'k> {
    /// The trajectory of `text` on `machine` for an MCU clocked at `tick_hz`, from home.
    pub fn new(
        machine: &'k Machine,
        name: &str,
        text: &'a str,
        setup: gcode::Setup,
        tick_hz: u32,
    ) -> Result<Trajectory<'a, 'k>, RunError> {
        let start = Pose::from_mm_deg(crate::program::start_pose(machine));
        Trajectory::starting_at(machine, name, text, setup, tick_hz, start)
    }

    /// As [`Trajectory::new`], from the platform pose `start` (where the machine stands; no
    /// tool length offset active). `setup.start_position` should say the same pose, so that
    /// a first incremental move starts there.
    pub fn starting_at(
        machine: &'k Machine,
        name: &str,
        text: &'a str,
        setup: gcode::Setup,
        tick_hz: u32,
        start: Pose,
    ) -> Result<Trajectory<'a, 'k>, RunError> {
        let kin: &dyn Kinematics = &machine.kinematics;
        let lim = crate::moves::planner_limits(machine);
        let cfg = crate::moves::planner_config(machine);
        let planner = Planner::new(kin, Tool::NONE, start, lim, cfg)?;
        Ok(Trajectory {
            steps: Steps::new(Interpreter::new(name, text, setup)),
            kin,
            lim,
            cfg,
            planner: Some(planner),
            finishing: false,
            steps_done: false,
            sections: vec![Section {
                t0: 0.0,
                tool: Tool::NONE,
            }],
            tcp: start,
            last_t: 0.0,
            last_tick: 0,
            tick_hz: tick_hz as f64,
            counts_per_mm: 1.0 / machine.encoder.resolution,
            held: None,
            pending_tool: None,
            pending_pause: None,
            stops: Rc::default(),
            optional_stop: Rc::new(Cell::new(true)),
            lines: Rc::default(),
            progress: Rc::new(Cell::new(Progress::default())),
            feed_scale: Rc::new(Cell::new(1.0)),
            line: 0,
            error: None,
            record: Record::default(),
        })
    }

    /// The tool in use at program time `t`.
    pub fn tool_at(&self, t: f64) -> Tool {
        self.sections
            .iter()
            .rev()
            .find(|s| s.t0 <= t)
            .map_or(Tool::NONE, |s| s.tool)
    }

    fn fail(&mut self, e: RunError) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        self.planner = None;
        self.held = None;
    }

    /// Turns a knot into the segment that ends at it (None if it adds no time).
    fn segment(&mut self, k: &planner::Knot) -> Option<Segment> {
        let t = self.sections.last().map_or(0.0, |s| s.t0) + k.t;
        let tick = (t * self.tick_hz).round() as u64;
        let duration = tick.checked_sub(self.last_tick)?;
        if duration == 0 {
            return None;
        }
        let cpm = self.counts_per_mm;
        let ends: [WireKnot; 6] = std::array::from_fn(|i| WireKnot {
            pos: (k.q[i] * cpm).round() as i32,
            vel: (k.qd[i] * cpm).round() as i32,
        });
        let seg = Segment {
            start: self.last_tick as u32,
            duration: duration as u32,
            flags: 0,
            end: PerAxis::from_slice(&ends),
        };
        self.last_tick = tick;
        self.last_t = t;
        {
            let mut lines = self.lines.borrow_mut();
            while lines.front().is_some_and(|&(t0, _)| t0 < t - 10.0) {
                lines.pop_front();
            }
            lines.push_back((t, k.line));
        }
        self.tcp = k.tcp;
        self.line = k.line;
        let section = self.sections.last().copied().unwrap_or(Section {
            t0: 0.0,
            tool: Tool::NONE,
        });
        self.progress.set(Progress {
            line: k.line,
            planned_t: t,
            feed: k.feed,
            tool_length: section.tool.length,
            section_t0: section.t0,
        });
        let r = &mut self.record;
        r.reference.push(Sample {
            t,
            p: [k.tcp.pos.x, k.tcp.pos.y, k.tcp.pos.z],
        });
        r.joints.push((t, k.q, k.qd));
        for i in 0..6 {
            r.joint_velocity_ratio = r
                .joint_velocity_ratio
                .max(k.qd[i].abs() / self.lim.joint_velocity[i]);
        }
        if k.feed_limit > 0.0 {
            r.feed_ratio = r.feed_ratio.max(k.feed / k.feed_limit);
        }
        r.segments += 1;
        Some(seg)
    }

    /// Closes the current planner's figures into the record.
    fn close_section(&mut self) {
        if let Some(p) = &self.planner {
            let s = p.stats();
            self.record.planned_s += s.duration_s;
            self.record.bound_s += s.bound_s;
            self.record.bound_jerk_s += s.bound_jerk_s;
            self.record.derated_s += s.derated_cartesian_s();
            self.record.blocks += s.blocks;
        }
    }

    /// The next segment of the trajectory (without the END flag logic).
    fn next_raw(&mut self) -> Option<Segment> {
        loop {
            let planner = self.planner.as_mut()?;
            if let Some(k) = planner.pop() {
                if let Some(seg) = self.segment(&k) {
                    return Some(seg);
                }
                continue;
            }
            if self.finishing {
                // This planner is drained.
                self.close_section();
                self.planner = None;
                self.finishing = false;
                let old = self.sections.last().map_or(Tool::NONE, |s| s.tool);
                if let Some(line) = self.pending_pause.take() {
                    // The section ended at rest at a program stop: its last segment (held by
                    // `next`) tells the MCU to hold there.
                    if let Some(h) = self.held.as_mut() {
                        h.flags |= Segment::PAUSE;
                        self.stops.borrow_mut().push_back((self.last_tick, line));
                    }
                    self.pending_tool.get_or_insert(old);
                }
                let tool = self.pending_tool.take()?;
                if self.steps_done {
                    return None;
                }
                let start = self.tcp.tcp_to_platform(old).platform_to_tcp(tool);
                match Planner::new(self.kin, tool, start, self.lim, self.cfg) {
                    Ok(p) => self.planner = Some(p),
                    Err(e) => {
                        self.fail(e.into());
                        return None;
                    }
                }
                self.sections.push(Section {
                    t0: self.last_t,
                    tool,
                });
                self.tcp = start;
                continue;
            }
            match self.steps.next() {
                None => {
                    self.steps_done = true;
                    self.finish_planner();
                }
                Some(Err(e)) => {
                    self.fail(RunError::Interpreter(e));
                    return None;
                }
                Some(Ok(Step::Move(mut m))) => {
                    m.feed = scaled(m.feed, self.feed_scale.get());
                    if let Err(e) = planner.push(&m) {
                        self.fail(e.into());
                        return None;
                    }
                }
                Some(Ok(Step::Tool(tool))) => {
                    // Plan to a stop with the old tool, then go on from the same platform pose
                    // with the new one: the TCP moves by the difference of the tool lengths.
                    let old = self.sections.last().map_or(Tool::NONE, |s| s.tool);
                    if tool != old {
                        self.finish_planner();
                        self.pending_tool = Some(tool);
                    }
                }
                Some(Ok(Step::Event { line, event })) => {
                    let end = matches!(event, Event::ProgramEnd);
                    let stop = match event {
                        Event::ProgramStop => true,
                        Event::OptionalStop => self.optional_stop.get(),
                        _ => false,
                    };
                    self.record.events.push((line, self.last_t, event));
                    if end {
                        self.steps_done = true;
                        self.finish_planner();
                    } else if stop {
                        // Plan to rest here, hold, then go on from the same pose and tool.
                        self.finish_planner();
                        self.pending_pause = Some(line);
                    }
                }
            }
            self.planner.as_ref()?;
        }
    }

    fn finish_planner(&mut self) {
        if let Some(p) = self.planner.as_mut() {
            if let Err(e) = p.finish() {
                self.fail(e.into());
                return;
            }
            self.finishing = true;
        }
    }
}

/// `feed` raised by `scale` (≥ 1; rapids already run at the limits).
fn scaled(feed: planner::Feed, scale: f64) -> planner::Feed {
    use planner::Feed::*;
    if !(scale > 1.0 && scale.is_finite()) {
        return feed;
    }
    match feed {
        Rapid => Rapid,
        PerMinute(f) => PerMinute(f * scale),
        InverseTime(f) => InverseTime(f * scale),
    }
}

/// Where the trajectory has got to (for the progress bar).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Progress {
    /// Source line of the newest segment.
    pub line: u32,
    /// Its program time (s).
    pub planned_t: f64,
    /// Its TCP feed (mm/s).
    pub feed: f64,
    /// The tool length of its section (mm) …
    pub tool_length: f64,
    /// … and the program time the section starts at (s): the machine executes the section's
    /// segments from then on, with that tool.
    pub section_t0: f64,
}

impl Iterator for Trajectory<'_, '_> {
    type Item = Segment;

    /// Segments in order; the last one of a complete program carries [`Segment::END`].
    fn next(&mut self) -> Option<Segment> {
        if self.held.is_none() {
            self.held = self.next_raw();
        }
        let before = self.held?;
        // `next_raw` may flag the held segment (PAUSE at the end of a section) or drop it.
        let n = self.next_raw();
        let held = self.held.take().unwrap_or(before);
        match n {
            Some(n) => {
                self.held = Some(n);
                Some(held)
            }
            None => {
                let mut last = held;
                // After an error the stream just ends: the MCU sees its queue run low and
                // stops along the path it holds.
                if self.error.is_none() {
                    last.flags |= Segment::END;
                }
                Some(last)
            }
        }
    }
}

/// What the machine did, as measured from its telemetry.
#[derive(Debug, Clone, Default)]
pub struct Monitor {
    /// Executed platform poses (FK of the encoder feedback) at MCU trajectory time (s).
    pub platform: Vec<(f64, Pose)>,
    /// Largest |following error| per axis while moving (mm).
    pub following_error_max: [f64; 6],
    /// FK failures (each one a telemetry frame whose pose could not be solved).
    pub fk_failures: u64,
    /// The newest telemetry frame.
    pub last: Option<Telemetry>,
    /// Trajectory time of the newest frame, MCU ticks, unwrapped: the MCU's counter is 32 bits
    /// (71.6 min at 1 MHz) and a job may run longer.
    pub ticks: u64,
    tick_hz: f64,
    guess: Option<Pose>,
}

impl Monitor {
    /// A monitor starting from `home` (the FK warm start).
    pub fn new(home: Pose) -> Monitor {
        Monitor {
            guess: Some(home),
            ..Monitor::default()
        }
    }

    /// Trajectory time of the newest frame (s).
    pub fn traj_s(&self) -> f64 {
        if self.tick_hz > 0.0 {
            self.ticks as f64 / self.tick_hz
        } else {
            0.0
        }
    }

    /// Takes one telemetry frame (duplicates, by MCU clock, are ignored).
    pub fn observe(
        &mut self,
        t: &Telemetry,
        kin: &dyn Kinematics,
        mm_per_count: f64,
        tick_hz: f64,
    ) {
        if self.last.is_some_and(|l| l.clock == t.clock) {
            return;
        }
        let moving = matches!(t.state, State::Running | State::Holding | State::Stopping);
        let was_moving = self
            .last
            .is_some_and(|l| matches!(l.state, State::Running | State::Holding | State::Stopping));
        self.ticks = match self.last {
            // Within a job τ only grows: add the 32-bit difference.
            Some(l) if was_moving => self.ticks + t.traj_time.wrapping_sub(l.traj_time) as u64,
            // Before the start (or the first frame) the counter is what it is: `Start` resets it.
            _ => t.traj_time as u64,
        };
        self.tick_hz = tick_hz;
        self.last = Some(*t);
        let q = Joints::from_fn(|i, _| {
            t.axes
                .as_slice()
                .get(i)
                .map_or(0.0, |a| a.encoder as f64 * mm_per_count)
        });
        for i in 0..6 {
            if moving && let Some(a) = t.axes.as_slice().get(i) {
                self.following_error_max[i] =
                    self.following_error_max[i].max((a.ferror as f64 * mm_per_count).abs());
            }
        }
        let guess = self.guess.unwrap_or_else(|| kin.home());
        match kin.forward(&q, &guess) {
            Ok(sol) => {
                self.guess = Some(sol.pose);
                if moving {
                    self.platform.push((self.ticks as f64 / tick_hz, sol.pose));
                }
            }
            Err(_) => self.fk_failures += 1,
        }
    }
}

/// The result of a run, as the summary and `--report` show it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Outcome {
    /// Whether every segment was executed and the machine ended at rest without a fault.
    pub completed: bool,
    /// Trajectory time executed (s).
    pub cycle_time_s: f64,
    /// Planned duration (s).
    pub planned_time_s: f64,
    /// Time-optimal bound without jerk (s) and efficiency = bound / planned.
    pub bound_s: f64,
    /// bound / planned.
    pub efficiency: f64,
    /// Jerk-aware lower bound (s; the planner's `Stats::bound_jerk_s`).
    pub bound_jerk_s: f64,
    /// bound / jerk-aware bound: the highest efficiency a plan within the jerk limits can
    /// reach on this path.
    pub jerk_ceiling: f64,
    /// A Cartesian-only planner derated to respect every joint limit (s).
    pub derated_cartesian_s: f64,
    /// Contour error of the executed path (µm).
    pub contour_error_max_um: f64,
    /// RMS contour error (µm).
    pub contour_error_rms_um: f64,
    /// Largest following error per axis (µm).
    pub following_error_max_um: [f64; 6],
    /// Largest joint speed / limit.
    pub joint_velocity_utilisation: f64,
    /// Largest TCP feed / allowed feed.
    pub feed_utilisation: f64,
    /// Faults, latched or of the link.
    pub faults: Vec<String>,
    /// Segments streamed and executed.
    pub segments: u64,
    /// Moves planned.
    pub blocks: u64,
    /// Telemetry frames whose FK failed.
    pub fk_failures: u64,
    /// Wall-clock seconds from the end of the preflight to the first motion (filled in by the
    /// caller, which owns the clock).
    pub first_motion_s: Option<f64>,
}

/// Joins what was planned and what was measured into the outcome.
pub fn outcome(
    record: &Record,
    monitor: &Monitor,
    executed_tcp: &[Sample],
    result: &Result<crate::link::JobReport, RunError>,
) -> (Outcome, Vec<f64>) {
    let contour = evaluate::contour_errors(&record.reference, executed_tcp, 0.05);
    let (max, rms) = evaluate::max_rms(&contour);
    let mut faults = Vec::new();
    if let Err(e) = result {
        faults.push(e.to_string());
    }
    if let Some(t) = monitor.last
        && t.fault != Fault::None
    {
        let f = format!("MCU fault {:?} (axis {})", t.fault, t.fault_axis);
        if !faults.contains(&f) {
            faults.push(f);
        }
    }
    let cycle = monitor.traj_s();
    let o = Outcome {
        completed: result.is_ok() && faults.is_empty(),
        cycle_time_s: cycle,
        planned_time_s: record.planned_s,
        bound_s: record.bound_s,
        efficiency: if record.planned_s > 0.0 {
            record.bound_s / record.planned_s
        } else {
            1.0
        },
        bound_jerk_s: record.bound_jerk_s,
        jerk_ceiling: if record.bound_jerk_s > 0.0 {
            record.bound_s / record.bound_jerk_s
        } else {
            1.0
        },
        derated_cartesian_s: record.derated_s,
        contour_error_max_um: max * 1000.0,
        contour_error_rms_um: rms * 1000.0,
        following_error_max_um: monitor.following_error_max.map(|x| x * 1000.0),
        joint_velocity_utilisation: record.joint_velocity_ratio,
        feed_utilisation: record.feed_ratio,
        faults,
        segments: record.segments,
        blocks: record.blocks,
        fk_failures: monitor.fk_failures,
        first_motion_s: None,
    };
    (o, contour)
}

/// Streams `traj` through `session`, feeding every telemetry frame to `monitor`; `hook` runs
/// after every pump round (progress display, fault injection, feed hold).
pub fn execute<L: Link>(
    session: &mut Session<L>,
    traj: &mut Trajectory<'_, '_>,
    monitor: &mut Monitor,
    kin: &dyn Kinematics,
    mm_per_count: f64,
    timeout_us: u64,
    mut hook: impl FnMut(&mut Session<L>, &Monitor),
) -> Result<crate::link::JobReport, RunError> {
    let tick_hz = traj.tick_hz;
    let result = session.run_stream(traj.by_ref(), timeout_us, |s| {
        if let Some(t) = s.latest() {
            let t = *t;
            monitor.observe(&t, kin, mm_per_count, tick_hz);
        }
        hook(s, monitor);
    });
    let result = result.map_err(RunError::from);
    match traj.error.take() {
        Some(e) => Err(e),
        None => result,
    }
}

/// The source line of the segment executing at program time `t` (from
/// [`Trajectory::lines`]), dropping the entries the machine has passed.
pub fn executing_line(
    lines: &std::cell::RefCell<std::collections::VecDeque<(f64, u32)>>,
    t: f64,
) -> Option<u32> {
    let mut l = lines.borrow_mut();
    while l.len() > 1 && l[0].0 <= t {
        l.pop_front();
    }
    l.front().map(|x| x.1)
}

/// The line of the program stop the MCU holds at when its trajectory time is `tick` (from
/// [`Trajectory::stops`]), dropping the stops passed before it.
pub fn stop_line(
    stops: &std::cell::RefCell<std::collections::VecDeque<(u64, u32)>>,
    tick: u64,
) -> Option<u32> {
    let mut s = stops.borrow_mut();
    while s.len() > 1 && s[1].0 <= tick {
        s.pop_front();
    }
    s.front().filter(|x| x.0 <= tick).map(|x| x.1)
}

/// The executed TCP path: the monitor's platform poses through the tool of their section.
pub fn executed_tcp(traj: &Trajectory<'_, '_>, monitor: &Monitor) -> Vec<Sample> {
    monitor
        .platform
        .iter()
        .map(|(t, p)| {
            let tcp = p.platform_to_tcp(traj.tool_at(*t));
            Sample {
                t: *t,
                p: [tcp.pos.x, tcp.pos.y, tcp.pos.z],
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::AxisTelemetry;

    #[test]
    fn trajectory_time_is_unwrapped_past_the_32_bit_counter() {
        let m = machine::default_machine();
        let home = m.kinematics.home_joints();
        let axes: Vec<AxisTelemetry> = (0..6)
            .map(|i| AxisTelemetry {
                encoder: (home[i] / m.encoder.resolution).round() as i32,
                ..AxisTelemetry::default()
            })
            .collect();
        let frame = |clock: u32, traj_time: u32, state: State| Telemetry {
            clock,
            traj_time,
            state,
            fault: Fault::None,
            fault_axis: 0xFF,
            scale_permille: 1000,
            queue_ticks: 0,
            queue_len: 0,
            received: 0,
            executed: 0,
            enabled: true,
            axes: PerAxis::from_slice(&axes),
        };
        let mut mon = Monitor::new(m.kinematics.home_pose());
        let r = m.encoder.resolution;
        // Idle with the previous job's τ, then the start resets it.
        mon.observe(&frame(1, 3_000_000_000, State::Idle), &m.kinematics, r, 1e6);
        assert_eq!(mon.ticks, 3_000_000_000);
        mon.observe(&frame(2, 10, State::Running), &m.kinematics, r, 1e6);
        assert_eq!(mon.ticks, 10);
        mon.observe(
            &frame(3, u32::MAX - 5, State::Running),
            &m.kinematics,
            r,
            1e6,
        );
        mon.observe(&frame(4, 20, State::Holding), &m.kinematics, r, 1e6);
        assert_eq!(mon.ticks, u32::MAX as u64 + 21);
        assert!(
            (mon.traj_s() - 4_294.967_317).abs() < 1e-6,
            "{}",
            mon.traj_s()
        );
        let (_, p) = mon.platform.last().unwrap();
        assert!(p.max_error(&m.kinematics.home_pose()) < 1e-3);
        assert!((mon.platform.last().unwrap().0 - mon.traj_s()).abs() < 1e-9);
    }
}
