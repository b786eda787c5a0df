//! The machine thread: the one owner of the session with the MCU (simulated or on a serial
//! port). It pumps the link, runs jobs (programs, MDI lines, jogs) through
//! `controller::job`, takes commands from the HTTP side, and publishes a status sample at
//! ≤ 10 ms intervals.
//!
//! Owns the machine's state as the server sees it and the rule that commands which move the
//! machine are accepted only when it stands where the request was checked from (so a check
//! never goes stale between the click and the start). Everything slow — interpreting, the
//! preflight, jog checks — happens on the HTTP side before a command arrives here; this thread
//! only streams. The simulator's virtual clock is paced to the wall clock (times the
//! configured scale), so the simulated machine runs in real time.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use controller::hardware;
use controller::job::{self, Monitor, Trajectory};
use controller::link::{Link, Session, SessionError};
use kinematics::{Joints, Kinematics, Pose, Tool};
use machine::Machine;
use protocol::{AxisConfig, Msg, Segment, State, Telemetry};
use serde_json::{Value, json};
use tokio::sync::{broadcast, oneshot, watch};

use crate::params;
use crate::status::{Event, JobKind, JobStatus, Standing, Status, points};

/// A failed command: HTTP status and message.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    /// HTTP status.
    pub status: u16,
    /// What the page shows.
    pub error: String,
}

impl Refusal {
    /// 409: the machine is not in a state for this.
    pub fn state(msg: impl Into<String>) -> Refusal {
        Refusal {
            status: 409,
            error: msg.into(),
        }
    }
    /// 422: the input is refused.
    pub fn input(msg: impl Into<String>) -> Refusal {
        Refusal {
            status: 422,
            error: msg.into(),
        }
    }
}

/// A command's answer.
pub type Reply = Result<Value, Refusal>;

/// What the HTTP side asks of the machine.
#[derive(Debug)]
pub enum Command {
    /// Run a program (already checked from `from`).
    Run {
        /// Program, MDI or jog.
        kind: JobKind,
        /// Its name.
        name: String,
        /// Its text.
        text: Arc<str>,
        /// The commanded counts it was checked from.
        from: [i32; 6],
    },
    /// Run prepared segments (a slider jog computed from `from`).
    Segments {
        /// Its name.
        name: String,
        /// The segments.
        segments: Vec<Segment>,
        /// The commanded counts it was computed from.
        from: [i32; 6],
    },
    /// Feed hold.
    Hold,
    /// Resume.
    Resume,
    /// Abort the job.
    Abort,
    /// Emergency stop.
    EStop,
    /// Clear a fault.
    Reset,
    /// Feed override, %.
    Override(f64),
    /// The optional-stop switch (M1 stops when on).
    OptionalStop(bool),
    /// The parameter panel.
    Params,
    /// Set a parameter on one axis or all.
    SetParam {
        /// Axis (None: all).
        axis: Option<usize>,
        /// Name.
        name: String,
        /// Value (page units).
        value: f64,
    },
}

/// A command with its answer channel.
pub struct Request {
    /// The command.
    pub cmd: Command,
    /// Where the answer goes.
    pub reply: oneshot::Sender<Reply>,
}

/// Where the station publishes.
#[derive(Clone)]
pub struct Outputs {
    /// Latest status.
    pub status: watch::Sender<Arc<Status>>,
    /// Events.
    pub events: broadcast::Sender<Event>,
}

impl Outputs {
    fn event(&self, e: Event) {
        // No receiver (no browser open) is fine.
        let _ = self.events.send(e);
    }
}

/// Paces a simulated clock to the wall clock.
struct Pacer {
    wall0: Instant,
    sim0_us: u64,
    scale: f64,
}

impl Pacer {
    /// Sleeps while the simulation is ahead of the wall clock; re-bases after a stall, so the
    /// simulation never races to catch up.
    fn pace(&mut self, sim_now_us: u64) {
        let sim = (sim_now_us - self.sim0_us) as f64 * 1e-6 / self.scale;
        let wall = self.wall0.elapsed().as_secs_f64();
        if sim - wall > 0.002 {
            std::thread::sleep(Duration::from_secs_f64(sim - wall));
        } else if wall - sim > 0.1 {
            self.wall0 = Instant::now();
            self.sim0_us = sim_now_us;
        }
    }
}

/// Everything but the session (the job hooks borrow it while the session streams).
struct Ctx {
    machine: Arc<Machine>,
    setup: gcode::Setup,
    rx: mpsc::Receiver<Request>,
    out: Outputs,
    pacer: Option<Pacer>,
    tick_hz: u32,
    mm_per_count: f64,
    override_pct: f64,
    axes: Vec<AxisConfig>,
    guess: Pose,
    seq: u64,
    last_clock: Option<u32>,
    /// The MCU clock unwrapped (its counter is 32 bits: 71.6 min at 1 MHz).
    clock_ticks: u64,
    last_pub: Option<Instant>,
    job: Option<JobStatus>,
    line: Option<u32>,
    feed_cmd: f64,
    tool: Tool,
    /// Recent tool-tip positions (machine time s, mm) for the measured feed.
    trail: std::collections::VecDeque<(f64, [f64; 3])>,
    fault: Option<String>,
    connected: bool,
    optional_stop: bool,
    /// The operator asked for the hold the machine is in (else it is a program stop).
    hold_requested: bool,
    program_stop: Option<u32>,
    stop: Arc<AtomicBool>,
}

/// The machine thread's state.
pub struct Station<L: Link> {
    session: Session<L>,
    ctx: Ctx,
}

/// How the station starts.
pub struct Setup {
    /// The machine.
    pub machine: Arc<Machine>,
    /// Interpreter setup (tool table, G54) for programs.
    pub setup: gcode::Setup,
    /// Commands in.
    pub rx: mpsc::Receiver<Request>,
    /// Status and events out.
    pub out: Outputs,
    /// Simulator speed vs the wall clock (None: a real MCU, no pacing).
    pub pace: Option<f64>,
    /// Set to end the thread.
    pub stop: Arc<AtomicBool>,
}

impl<L: Link> Station<L> {
    /// Brings the MCU up (connect, configure, home) and makes the station.
    pub fn new(mut session: Session<L>, s: Setup) -> Result<Station<L>, hardware::BringUpError> {
        let tick_hz = hardware::bring_up(&mut session, &s.machine)?;
        let (_, axes) = hardware::mcu_config(&s.machine);
        let now = session.now().0;
        let guess = s.machine.kinematics.home_pose();
        Ok(Station {
            ctx: Ctx {
                mm_per_count: s.machine.encoder.resolution,
                machine: s.machine,
                setup: s.setup,
                rx: s.rx,
                out: s.out,
                pacer: s.pace.map(|scale| Pacer {
                    wall0: Instant::now(),
                    sim0_us: now,
                    scale: scale.max(1e-3),
                }),
                tick_hz,
                override_pct: 100.0,
                axes,
                guess,
                seq: 0,
                last_clock: None,
                clock_ticks: 0,
                last_pub: None,
                job: None,
                line: None,
                feed_cmd: 0.0,
                tool: Tool::NONE,
                trail: Default::default(),
                fault: None,
                connected: true,
                optional_stop: true,
                hold_requested: false,
                program_stop: None,
                stop: s.stop,
            },
            session,
        })
    }

    /// The MCU's tick rate (Hz).
    pub fn tick_hz(&self) -> u32 {
        self.ctx.tick_hz
    }

    /// Runs until the stop flag is set (or every sender is gone).
    pub fn run(mut self) {
        let Station { session, ctx } = &mut self;
        ctx.out.event(Event::info(format!(
            "machine ready: {} ({})",
            ctx.machine.name,
            if ctx.pacer.is_some() {
                "simulated"
            } else {
                "MCU on a serial port"
            }
        )));
        while !ctx.stop.load(Ordering::Relaxed) {
            if let Err(e) = session.pump(1_000) {
                ctx.lost(session, &e);
                continue;
            }
            for (seq, reason) in session.take_rejected() {
                ctx.out.event(Event::warn(format!(
                    "the MCU refused command {seq}: {reason:?}"
                )));
            }
            ctx.observe(session);
            loop {
                match ctx.rx.try_recv() {
                    Ok(req) => ctx.idle_command(session, req),
                    Err(mpsc::TryRecvError::Empty) => break,
                    Err(mpsc::TryRecvError::Disconnected) => return,
                }
            }
            ctx.pace(session);
        }
    }
}

/// The state name the page shows.
fn state_name(s: State) -> &'static str {
    match s {
        State::Idle => "idle",
        State::Running => "running",
        State::Holding => "holding",
        State::Stopping => "stopping",
        State::Faulted => "faulted",
        State::EStop => "estop",
    }
}

impl Ctx {
    fn pace<L: Link>(&mut self, session: &mut Session<L>) {
        if let Some(p) = self.pacer.as_mut() {
            let now = session.now().0;
            p.pace(now);
        }
    }

    /// The link failed while idle: say so, then try to reconnect once a second (positions are
    /// kept: the MCU's encoders still count; a power-cycled MCU needs homing, not done here).
    fn lost<L: Link>(&mut self, session: &mut Session<L>, e: &SessionError) {
        if self.connected {
            self.connected = false;
            self.out.event(Event::error(format!("link lost: {e}")));
            let mut st = (*self.out.status.borrow().clone()).clone();
            st.state = "disconnected".into();
            st.standing = None;
            self.out.status.send_replace(Arc::new(st));
        }
        // Answer what arrives meanwhile instead of letting it time out.
        let until = Instant::now() + Duration::from_secs(1);
        while let Some(left) = until.checked_duration_since(Instant::now()) {
            match self.rx.recv_timeout(left) {
                Ok(req) => {
                    let _ = req.reply.send(Err(Refusal::state(
                        "the link to the MCU is down; reconnecting",
                    )));
                }
                Err(mpsc::RecvTimeoutError::Timeout) => break,
                Err(mpsc::RecvTimeoutError::Disconnected) => return,
            }
        }
        if session.connect(500_000).is_ok() {
            let (cfg, axes) = hardware::mcu_config(&self.machine);
            if session.configure(cfg, &axes, 500_000).is_ok() {
                self.axes = axes;
                self.connected = true;
                self.out
                    .event(Event::info("link back; configuration sent again"));
            }
        }
    }

    /// Publishes a status sample from the newest telemetry (at most every 10 ms of wall time).
    fn observe<L: Link>(&mut self, session: &Session<L>) {
        let Some(t) = session.latest().copied() else {
            return;
        };
        if self.last_clock == Some(t.clock)
            || self
                .last_pub
                .is_some_and(|p| p.elapsed() < Duration::from_millis(10))
        {
            return;
        }
        self.clock_ticks = match self.last_clock {
            Some(prev) => self.clock_ticks + t.clock.wrapping_sub(prev) as u64,
            None => t.clock as u64,
        };
        self.last_clock = Some(t.clock);
        self.last_pub = Some(Instant::now());
        self.publish(&t);
    }

    fn publish(&mut self, t: &Telemetry) {
        let m = self.machine.clone();
        let mpc = self.mm_per_count;
        let axes = t.axes.as_slice();
        let q = Joints::from_fn(|i, _| axes.get(i).map_or(0.0, |a| a.encoder as f64 * mpc));
        let time_s = self.clock_ticks as f64 / self.tick_hz as f64;
        let pose = match m.kinematics.forward(&q, &self.guess) {
            Ok(sol) => {
                self.guess = sol.pose;
                sol.pose
            }
            Err(_) => self.guess,
        };
        let tcp = pose.platform_to_tcp(self.tool);
        let p = [tcp.pos.x, tcp.pos.y, tcp.pos.z];
        self.trail.push_back((time_s, p));
        while self.trail.len() > 2 && self.trail[0].0 < time_s - 0.05 {
            self.trail.pop_front();
        }
        let feed = match (self.trail.front(), self.trail.back()) {
            (Some(a), Some(b)) if b.0 - a.0 > 0.005 => {
                let d: f64 = (0..3)
                    .map(|i| (b.1[i] - a.1[i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                d / (b.0 - a.0) * 60.0
            }
            _ => 0.0,
        };
        // At rest the commanded counts do not change (heartbeats in flight do not matter).
        let standing = (t.state == State::Idle && self.job.is_none()).then(|| {
            let counts: [i32; 6] = std::array::from_fn(|i| axes.get(i).map_or(0, |a| a.commanded));
            let cq = Joints::from_fn(|i, _| counts[i] as f64 * mpc);
            let cpose = m.kinematics.forward(&cq, &pose).map_or(pose, |s| s.pose);
            Standing {
                counts,
                joints: std::array::from_fn(|i| cq[i]),
                pose: cpose.to_mm_deg(),
            }
        });
        if t.fault != protocol::Fault::None {
            self.fault = Some(format!(
                "{:?} (slider {})",
                t.fault,
                t.fault_axis as u32 + 1
            ));
        } else if t.state == State::Idle {
            self.fault = None;
        }
        self.seq += 1;
        let st = Status {
            seq: self.seq,
            time_s,
            stamp_ms: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64() * 1000.0),
            state: state_name(t.state).into(),
            fault: self.fault.clone(),
            job: self.job.clone(),
            line: self.line,
            tcp: tcp.to_mm_deg(),
            joints: std::array::from_fn(|i| q[i]),
            ferror_um: std::array::from_fn(|i| {
                axes.get(i).map_or(0.0, |a| a.ferror as f64 * mpc * 1000.0)
            }),
            feed_mm_min: feed,
            feed_cmd_mm_min: if self.job.is_some() {
                self.feed_cmd
            } else {
                0.0
            },
            override_pct: self.override_pct,
            optional_stop: self.optional_stop,
            program_stop: self.program_stop,
            points: points(&m, &q, &pose, self.tool),
            standing,
        };
        self.out.status.send_replace(Arc::new(st));
    }

    /// The counts the machine stands at, if it stands.
    fn standing(&self) -> Option<Standing> {
        self.out.status.borrow().standing
    }

    /// A command while no job runs.
    fn idle_command<L: Link>(&mut self, s: &mut Session<L>, req: Request) {
        let reply = match req.cmd {
            Command::Run {
                kind,
                name,
                text,
                from,
            } => match self.may_move(from) {
                Err(e) => Err(e),
                Ok(stand) => {
                    let _ = req.reply.send(Ok(json!({"ok": true})));
                    self.run_program(s, kind, &name, &text, stand);
                    return;
                }
            },
            Command::Segments {
                name,
                segments,
                from,
            } => match self.may_move(from) {
                Err(e) => Err(e),
                Ok(_) => {
                    let _ = req.reply.send(Ok(json!({"ok": true})));
                    self.run_segments(s, &name, segments);
                    return;
                }
            },
            Command::Hold | Command::Resume => Err(Refusal::state("no job is running")),
            Command::Abort => Ok(json!({"ok": true})),
            cmd => self.any_time(s, cmd),
        };
        let _ = req.reply.send(reply);
    }

    /// A move may start if the machine stands where the request was prepared.
    fn may_move(&self, from: [i32; 6]) -> Result<Standing, Refusal> {
        match self.standing() {
            None => Err(Refusal::state(
                "the machine is not standing idle (fault, e-stop or motion): reset or wait",
            )),
            Some(st) if st.counts != from => Err(Refusal::state(
                "the machine moved since this was checked: check again",
            )),
            Some(st) => Ok(st),
        }
    }

    /// Commands accepted whether or not a job runs.
    fn any_time<L: Link>(&mut self, s: &mut Session<L>, cmd: Command) -> Reply {
        match cmd {
            Command::EStop => {
                s.send(Msg::EStop);
                self.out.event(Event::error("E-STOP"));
                Ok(json!({"ok": true}))
            }
            Command::Reset => {
                s.send(Msg::ClearFault);
                self.out.event(Event::info("reset: fault cleared"));
                Ok(json!({"ok": true}))
            }
            Command::Override(p) => {
                if !(0.0..=200.0).contains(&p) {
                    return Err(Refusal::input(format!(
                        "feed override {p} %: must be 0 … 200 %"
                    )));
                }
                self.override_pct = p;
                // ≤ 100 %: the MCU's time scale, at once. Above: full time scale, and the
                // trajectory raises the feed of the moves it plans from now on.
                s.send(Msg::FeedOverride {
                    permille: (p.min(100.0) * 10.0).round() as u16,
                });
                Ok(json!({"ok": true, "percent": p}))
            }
            Command::OptionalStop(on) => {
                // Takes effect for the M1s planned from now on (the look-ahead is short).
                self.optional_stop = on;
                Ok(json!({"ok": true, "optional_stop": on}))
            }
            Command::Params => Ok(self.panel()),
            Command::SetParam { axis, name, value } => self.set_param(s, axis, &name, value),
            Command::Run { .. } | Command::Segments { .. } => {
                Err(Refusal::state("a job is running"))
            }
            Command::Hold | Command::Resume | Command::Abort => {
                Err(Refusal::state("no job is running"))
            }
        }
    }

    fn panel(&self) -> Value {
        serde_json::to_value(params::panel(&self.axes, self.mm_per_count)).unwrap_or(Value::Null)
    }

    fn set_param<L: Link>(
        &mut self,
        s: &mut Session<L>,
        axis: Option<usize>,
        name: &str,
        value: f64,
    ) -> Reply {
        let d = params::find(name).ok_or_else(|| Refusal::input(format!("no parameter {name}")))?;
        let targets: Vec<usize> = match axis {
            Some(a) if a < self.axes.len() => vec![a],
            Some(a) => return Err(Refusal::input(format!("no axis {a}"))),
            None => (0..self.axes.len()).collect(),
        };
        let travel = self.machine.kinematics.limits().travel;
        // All or none: check every axis first.
        let values = targets
            .iter()
            .map(|&a| params::to_mcu(d, value, &self.axes[a], travel[a], self.mm_per_count))
            .collect::<Result<Vec<f32>, String>>()
            .map_err(Refusal::input)?;
        for (&a, &v) in targets.iter().zip(&values) {
            s.send(Msg::SetParam {
                axis: a as u8,
                param: d.param,
                value: v,
            });
            params::apply(&mut self.axes[a], d, v);
        }
        self.out.event(Event::info(format!(
            "{} = {value} {} on {}",
            d.name,
            d.unit,
            match axis {
                Some(a) => format!("slider {}", a + 1),
                None => "all sliders".into(),
            }
        )));
        Ok(self.panel())
    }

    /// A command while a job runs (from the job's hook).
    fn busy_command<L: Link>(&mut self, s: &mut Session<L>, req: Request) {
        let state = s.latest().map(|t| t.state);
        let reply = match req.cmd {
            // Only in the states the MCU accepts them: a refused command would end the job.
            Command::Hold => match state {
                Some(State::Running) => {
                    s.send(Msg::FeedHold);
                    self.hold_requested = true;
                    self.out.event(Event::info("feed hold"));
                    Ok(json!({"ok": true}))
                }
                Some(State::Holding) => Ok(json!({"ok": true})),
                _ => Err(Refusal::state("not running (starting or stopping)")),
            },
            Command::Resume => match state {
                Some(State::Holding) => {
                    s.send(Msg::Resume);
                    self.out.event(Event::info("resume"));
                    Ok(json!({"ok": true}))
                }
                Some(State::Running) => Ok(json!({"ok": true})),
                _ => Err(Refusal::state("not holding")),
            },
            Command::Abort => {
                s.abort();
                self.out.event(Event::warn("abort: stopping on the path"));
                Ok(json!({"ok": true}))
            }
            Command::Reset => Err(Refusal::state("a job is running: abort it first")),
            cmd => self.any_time(s, cmd),
        };
        let _ = req.reply.send(reply);
    }

    /// The hook every job runs after each pump round.
    fn job_round<L: Link>(&mut self, s: &mut Session<L>) {
        if self.stop.load(Ordering::Relaxed) {
            // The server is stopping: stop on the path, the job ends as aborted.
            s.abort();
        }
        self.observe(s);
        while let Ok(req) = self.rx.try_recv() {
            self.busy_command(s, req);
        }
        self.pace(s);
    }

    fn run_program<L: Link>(
        &mut self,
        s: &mut Session<L>,
        kind: JobKind,
        name: &str,
        text: &str,
        stand: Standing,
    ) {
        let machine = self.machine.clone();
        let start = Pose::from_mm_deg(stand.pose);
        let mut setup = self.setup.clone();
        setup.start_position = Some(stand.pose);
        let mut traj =
            match Trajectory::starting_at(&machine, name, text, setup, self.tick_hz, start) {
                Ok(t) => t,
                Err(e) => {
                    self.out.event(Event::error(format!("{name}: {e}")));
                    return;
                }
            };
        let progress = traj.progress.clone();
        let lines = traj.lines.clone();
        let stops = traj.stops.clone();
        let optional = traj.optional_stop.clone();
        optional.set(self.optional_stop);
        let scale = traj.feed_scale.clone();
        scale.set((self.override_pct / 100.0).max(1.0));
        self.job = Some(JobStatus {
            kind,
            name: name.into(),
            t: 0.0,
            planned_t: 0.0,
        });
        self.out.event(Event::info(format!("{name}: started")));
        let mut monitor = Monitor::new(start);
        let mut tools: Vec<(f64, f64)> = vec![(0.0, 0.0)];
        let result = job::execute(
            s,
            &mut traj,
            &mut monitor,
            &machine.kinematics,
            self.mm_per_count,
            u64::MAX / 4,
            |s, mon| {
                let p = progress.get();
                if let Some(j) = self.job.as_mut() {
                    j.planned_t = p.planned_t;
                    j.t = mon.traj_s();
                }
                let now = mon.traj_s();
                self.line = job::executing_line(&lines, now).filter(|&l| l > 0);
                self.feed_cmd = p.feed * 60.0;
                optional.set(self.optional_stop);
                if let Some(t) = mon.last {
                    if t.state == State::Running {
                        self.hold_requested = false;
                        self.program_stop = None;
                    } else if t.held_at_rest()
                        && !self.hold_requested
                        && self.program_stop.is_none()
                    {
                        // Not our hold: the MCU reached a PAUSE segment (M0, or M1 with the
                        // switch on) and waits for Resume.
                        let line = job::stop_line(&stops, mon.ticks).unwrap_or(0);
                        self.program_stop = Some(line);
                        self.out.event(Event::warn(format!(
                            "program stop at line {line}: press Resume to go on"
                        )));
                    }
                }
                if self.program_stop.is_some() {
                    self.line = self.program_stop;
                }
                // The tool of the section the machine executes (sections are planned ahead).
                if tools.last().is_none_or(|&(_, l)| l != p.tool_length) {
                    tools.push((p.section_t0, p.tool_length));
                }
                let length = tools
                    .iter()
                    .rev()
                    .find(|&&(t0, _)| t0 <= now)
                    .map_or(0.0, |x| x.1);
                self.tool = Tool::new(length);
                scale.set((self.override_pct / 100.0).max(1.0));
                self.job_round(s);
            },
        );
        let executed = job::executed_tcp(&traj, &monitor);
        let (o, _) = job::outcome(&traj.record, &monitor, &executed, &result);
        self.job = None;
        self.line = None;
        self.tool = Tool::NONE;
        self.hold_requested = false;
        self.program_stop = None;
        let msg = match &result {
            Ok(_) if o.completed => Event::info(format!(
                "{name}: completed in {:.2} s (planned {:.2} s, efficiency {:.3}), contour error max {:.2} µm, following error max {:.1} µm",
                o.cycle_time_s,
                o.planned_time_s,
                o.efficiency,
                o.contour_error_max_um,
                o.following_error_max_um.iter().copied().fold(0.0, f64::max)
            )),
            Err(job::RunError::Session(SessionError::Aborted)) => {
                Event::warn(format!("{name}: aborted at {:.2} s", o.cycle_time_s))
            }
            _ => Event::error(format!("{name}: NOT completed: {}", o.faults.join("; "))),
        };
        self.out.event(msg);
        self.settle(s);
    }

    fn run_segments<L: Link>(&mut self, s: &mut Session<L>, name: &str, segs: Vec<Segment>) {
        self.job = Some(JobStatus {
            kind: JobKind::Jog,
            name: name.into(),
            t: 0.0,
            planned_t: segs.iter().map(|g| g.duration as f64).sum::<f64>() / self.tick_hz as f64,
        });
        let tick = self.tick_hz as f64;
        let result = s.run_job(&segs, u64::MAX / 4, |s| {
            if let (Some(j), Some(t)) = (self.job.as_mut(), s.latest()) {
                j.t = t.traj_time as f64 / tick;
            }
            self.job_round(s);
        });
        self.job = None;
        match result {
            Ok(_) => self.out.event(Event::info(format!("{name}: done"))),
            Err(SessionError::Aborted) => self.out.event(Event::warn(format!("{name}: aborted"))),
            Err(e) => self.out.event(Event::error(format!("{name}: {e}"))),
        }
        self.settle(s);
    }

    /// After a job: pump until the command queue is acknowledged, so the next status says
    /// where the machine stands.
    fn settle<L: Link>(&mut self, s: &mut Session<L>) {
        let _ = s.pump_until(200_000, "settling", Session::settled);
        self.last_pub = None;
        self.observe(s);
    }
}
