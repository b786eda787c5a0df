//! The firmware core: safety state machine, servo tick and command handling.
//!
//! Owns the states (Idle, Running, Holding, Stopping, Faulted, EStop), the
//! latched fault and every output decision. Rules (DESIGN.md §5):
//! - Boot, reset, Idle, Faulted and EStop write `DacCode::MID` to every
//!   channel and disable the drives, every tick.
//! - Hard faults (following error, limit switch, drive fault, e-stop input or
//!   command, queue empty) cut the drives in the tick that detects them.
//! - Soft stops (feed hold, abort, link watchdog, queue low) ramp the time
//!   base to zero over the held trajectory (`timebase`), so all joints
//!   decelerate together along the path; link loss and queue low then latch
//!   their fault and disable the drives.
//! - Following-error limit per axis: max(ferror_min, ferror_max·|v_ref|/v_max)
//!   (LinuxCNC `motion` joint ferror).
//!
//! Tests: `sim/tests/safety.rs`; closed-loop behaviour in `controller/tests`.

use protocol::{
    AxisConfig, AxisTelemetry, Config, Fault, Identity, Knot, MAX_AXES, Msg, Param, PerAxis,
    RejectReason, State, Telemetry,
};

use crate::dac::{CODES_PER_VOLT, DacCode, velocity_to_code};
use crate::hal::{Board, InputState};
use crate::pid::{Gains, Pid};
use crate::queue::{CAPACITY, Cubic, QueueError, Queued, SegmentQueue};
use crate::timebase::TimeScale;

/// Fixed properties of the board the core runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CoreParams {
    /// Clock ticks per second.
    pub tick_hz: u32,
    /// Clock ticks per servo period (tick_hz / servo rate).
    pub servo_period: u32,
}

/// What handling a command did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handled {
    /// Executed.
    Done,
    /// Refused; the host is told why.
    Rejected(RejectReason),
    /// Cannot take it now (queue full): leave it unacknowledged.
    Busy,
}

const NO_AXIS: u8 = 0xFF;

#[derive(Debug, Clone, Copy)]
struct AxisRt {
    cfg: AxisConfig,
    /// DAC codes per count/s: CODES_PER_VOLT / counts_per_volt.
    codes_per_cps: f32,
    inv_vmax: f32,
    pid: Pid,
    raw_last: u16,
    pos: i32,
    from: Knot,
    cubic: Cubic,
    cmd_off: f32,
    v_ref: f32,
    a_ref: f32,
    ferror: f32,
    dac: DacCode,
}

const DEFAULT_AXIS: AxisConfig = AxisConfig {
    kp: 0.0,
    ki: 0.0,
    kvff: 0.0,
    kaff: 0.0,
    counts_per_volt: 60_000.0,
    dac_mid: DacCode::MID.0,
    min_pos: i32::MIN,
    max_pos: i32::MAX,
    v_max: 1,
    ferror_min: 0,
    ferror_max: 0,
};

impl AxisRt {
    fn new(cfg: AxisConfig) -> Self {
        let mut a = AxisRt {
            cfg,
            codes_per_cps: 0.0,
            inv_vmax: 0.0,
            pid: Pid::new(Gains::of(&cfg)),
            raw_last: 0,
            pos: 0,
            from: Knot::default(),
            cubic: Cubic::default(),
            cmd_off: 0.0,
            v_ref: 0.0,
            a_ref: 0.0,
            ferror: 0.0,
            dac: DacCode::MID,
        };
        a.derive();
        a
    }
    fn derive(&mut self) {
        self.codes_per_cps = CODES_PER_VOLT / self.cfg.counts_per_volt;
        self.inv_vmax = 1.0 / self.cfg.v_max.max(1) as f32;
    }
    fn commanded(&self) -> i32 {
        self.cubic
            .p0
            .wrapping_add(libm::roundf(self.cmd_off) as i32)
    }
}

/// The executing segment.
#[derive(Debug, Clone, Copy)]
struct Current {
    duration: f32,
    inv_duration: f32,
    /// 1 / (duration in seconds).
    inv_t: f32,
    duration_ticks: u32,
    end_of_job: bool,
    pause: bool,
}

/// The MCU core (one per board).
pub struct Core {
    params: CoreParams,
    dt: f32,
    cfg: Config,
    configured: bool,
    axes_configured: u8,
    axes: usize,
    ax: [AxisRt; MAX_AXES],
    queue: SegmentQueue,
    cur: Option<Current>,
    phase: f32,
    seg_tau: u32,
    ts: TimeScale,
    feed: f32,
    state: State,
    fault: Fault,
    fault_axis: u8,
    pending: Fault,
    enabled: bool,
    last_rx: u32,
    watchdog_ticks: u32,
    inputs: InputState,
    received: u32,
    executed: u32,
    telemetry_in: u16,
    telemetry: Option<Telemetry>,
}

impl Core {
    /// Boots the core: safe outputs first (every DAC at MID, drives off),
    /// then the encoder counters are sampled as the zero reference.
    pub fn boot<B: Board>(params: CoreParams, hw: &mut B) -> Self {
        let cfg = Config {
            axes: MAX_AXES as u8,
            watchdog_ms: 100,
            stop_ms: 200,
            telemetry_every: 50,
        };
        let mut core = Core {
            params,
            dt: params.servo_period as f32 / params.tick_hz as f32,
            cfg,
            configured: false,
            axes_configured: 0,
            axes: MAX_AXES,
            ax: [AxisRt::new(DEFAULT_AXIS); MAX_AXES],
            queue: SegmentQueue::new(),
            cur: None,
            phase: 0.0,
            seg_tau: 0,
            ts: TimeScale::new(1.0, 0.2),
            feed: 1.0,
            state: State::Idle,
            fault: Fault::None,
            fault_axis: NO_AXIS,
            pending: Fault::None,
            enabled: false,
            last_rx: hw.now(),
            watchdog_ticks: 0,
            inputs: InputState::default(),
            received: 0,
            executed: 0,
            telemetry_in: 1,
            telemetry: None,
        };
        core.safe_outputs(hw);
        for i in 0..MAX_AXES {
            core.ax[i].raw_last = hw.read(i);
        }
        core.apply_config(cfg);
        core
    }

    /// Properties given at boot.
    pub fn params(&self) -> CoreParams {
        self.params
    }
    /// Safety state.
    pub fn state(&self) -> State {
        self.state
    }
    /// Latched fault and the axis it concerns (0xFF: none or all).
    pub fn fault(&self) -> (Fault, u8) {
        (self.fault, self.fault_axis)
    }
    /// Drives enabled.
    pub fn enabled(&self) -> bool {
        self.enabled
    }
    /// Current global configuration.
    pub fn config(&self) -> Config {
        self.cfg
    }
    /// Segments accepted and completed since boot.
    pub fn segment_counts(&self) -> (u32, u32) {
        (self.received, self.executed)
    }
    /// Encoder position of `axis`, counts.
    pub fn position(&self, axis: usize) -> i32 {
        self.ax[axis].pos
    }
    /// Commanded position of `axis`, counts.
    pub fn commanded(&self, axis: usize) -> i32 {
        self.ax[axis].commanded()
    }
    /// Gains in use on `axis` (blending towards a `SetParam` target).
    pub fn gains(&self, axis: usize) -> Gains {
        self.ax[axis].pid.gains()
    }
    /// Time scale now.
    pub fn time_scale(&self) -> f32 {
        self.ts.s()
    }
    /// Trajectory time τ now, ticks.
    pub fn traj_time(&self) -> u32 {
        self.seg_tau.wrapping_add(self.phase as u32)
    }
    /// What the MCU reports on `Identify`.
    pub fn identity(&self) -> Identity {
        Identity {
            protocol: protocol::PROTOCOL_VERSION,
            max_axes: MAX_AXES as u8,
            tick_hz: self.params.tick_hz,
            servo_period: self.params.servo_period,
            queue_capacity: CAPACITY as u16,
        }
    }
    /// True if a segment would be refused for lack of room.
    pub fn queue_full(&self) -> bool {
        self.queue.is_full()
    }
    /// A valid frame arrived at `now`: feeds the link watchdog.
    pub fn link_alive(&mut self, now: u32) {
        self.last_rx = now;
    }
    /// The telemetry sample taken since the last call, if any.
    pub fn take_telemetry(&mut self) -> Option<Telemetry> {
        self.telemetry.take()
    }

    fn moving(&self) -> bool {
        matches!(
            self.state,
            State::Running | State::Holding | State::Stopping
        )
    }

    fn safe_outputs<B: Board>(&mut self, hw: &mut B) {
        hw.set_enabled(false);
        for i in 0..MAX_AXES {
            hw.write(i, DacCode::MID);
            self.ax[i].dac = DacCode::MID;
        }
    }

    /// Hard fault: latch (the first fault stays), cut drives now.
    fn hard(&mut self, fault: Fault, axis: u8) {
        if self.fault == Fault::None {
            self.fault = fault;
            self.fault_axis = axis;
        }
        self.state = if matches!(fault, Fault::EStopInput | Fault::EStopCommand) {
            State::EStop
        } else {
            State::Faulted
        };
        self.enabled = false;
        self.drop_job();
    }

    /// Soft stop along the path; `fault` is latched when it completes
    /// (`Fault::None`: an abort, ends in Idle).
    fn soft_stop(&mut self, fault: Fault) {
        match self.state {
            State::Running | State::Holding => {
                self.state = State::Stopping;
                self.pending = fault;
                self.ts.ramp_to(0.0);
            }
            State::Stopping if self.pending == Fault::None => self.pending = fault,
            _ => {}
        }
    }

    fn drop_job(&mut self) {
        // τ stays where the job ended (telemetry shows where it stopped);
        // `Start` resets it.
        self.queue.clear();
        self.cur = None;
        self.pending = Fault::None;
        for a in &mut self.ax[..self.axes] {
            a.v_ref = 0.0;
            a.a_ref = 0.0;
        }
    }

    fn go_idle(&mut self) {
        self.state = State::Idle;
        self.enabled = false;
        self.drop_job();
    }

    /// Loads `next` as the executing segment, starting from the previous end knots.
    fn load(&mut self, next: &Queued) {
        let t = next.duration as f32 / self.params.tick_hz as f32;
        for (a, end) in self.ax[..self.axes].iter_mut().zip(&next.end) {
            a.cubic = Cubic::hermite(a.from, *end, t);
            a.from = *end;
        }
        let d = next.duration as f32;
        self.cur = Some(Current {
            duration: d,
            inv_duration: 1.0 / d,
            inv_t: 1.0 / t,
            duration_ticks: next.duration,
            end_of_job: next.end_of_job,
            pause: next.pause,
        });
    }

    /// One servo period. Call from the servo timer interrupt.
    /// Never inlined: it is the ISR body, and a symbol of its own lets
    /// callgrind count exactly its instructions.
    #[inline(never)]
    pub fn tick<B: Board>(&mut self, hw: &mut B) {
        let now = hw.now();
        let n = self.axes;
        // Encoders: extend the 16-bit counters by their wrapped difference.
        for (i, a) in self.ax[..n].iter_mut().enumerate() {
            let raw = hw.read(i);
            a.pos = a
                .pos
                .wrapping_add(raw.wrapping_sub(a.raw_last) as i16 as i32);
            a.raw_last = raw;
        }
        let inp = hw.read_inputs();
        self.inputs = inp;
        let mask = ((1u16 << n) - 1) as u8;
        if inp.estop && self.state != State::EStop {
            self.hard(Fault::EStopInput, NO_AXIS);
        }
        if self.enabled {
            if inp.limits & mask != 0 {
                self.hard(Fault::LimitSwitch, inp.limits.trailing_zeros() as u8);
            } else if inp.drive_faults & mask != 0 {
                self.hard(Fault::DriveFault, inp.drive_faults.trailing_zeros() as u8);
            }
        }
        if self.moving()
            && self.watchdog_ticks > 0
            && now.wrapping_sub(self.last_rx) > self.watchdog_ticks
        {
            self.soft_stop(Fault::LinkLost);
        }
        if self.moving() {
            self.advance();
        }
        if self.enabled {
            self.servo(hw);
        } else {
            self.safe_outputs(hw);
        }
        self.telemetry_in -= 1;
        if self.telemetry_in == 0 {
            self.telemetry_in = self.cfg.telemetry_every;
            self.telemetry = Some(self.sample(now));
        }
    }

    /// Advances trajectory time and interpolates every axis.
    fn advance(&mut self) {
        self.ts.step(self.dt);
        let s = self.ts.s();
        let Some(mut cur) = self.cur else { return };
        self.phase += s * self.params.servo_period as f32;
        while self.phase >= cur.duration {
            self.phase -= cur.duration;
            self.seg_tau = self.seg_tau.wrapping_add(cur.duration_ticks);
            self.executed = self.executed.wrapping_add(1);
            let pause = cur.pause && !cur.end_of_job;
            match self.queue.pop() {
                Some(next) => {
                    self.load(&next);
                    cur = self.cur.unwrap_or(cur);
                    if pause && self.state == State::Running {
                        // A program stop: the trajectory is at rest on this knot, so the
                        // time scale may drop to 0 at once; `Resume` ramps it up again.
                        self.phase = 0.0;
                        self.ts.set(0.0);
                        self.state = State::Holding;
                        break;
                    }
                }
                None if cur.end_of_job => {
                    // Job done: it ended at rest on its last knot.
                    self.go_idle();
                    return;
                }
                None => {
                    self.hard(Fault::QueueEmpty, NO_AXIS);
                    return;
                }
            }
        }
        let u = self.phase * cur.inv_duration;
        let sdot = self.ts.sdot();
        let (k1, k2) = (cur.inv_t * s, cur.inv_t * cur.inv_t * s * s);
        for a in &mut self.ax[..self.axes] {
            let (p, dp, ddp) = a.cubic.eval(u);
            a.cmd_off = p;
            a.v_ref = dp * k1; // dp/du · du/dτ · s
            a.a_ref = ddp * k2 + dp * cur.inv_t * sdot; // p″s² + p′ṡ
        }
        // Queue low: less trajectory ahead than a stop needs (and no END to stop at).
        if self.state == State::Running && !self.queue.end_queued() {
            let ahead = (cur.duration - self.phase) + self.queue.queued_ticks() as f32;
            let need = self.ts.stop_horizon_s() * self.params.tick_hz as f32
                + 2.0 * self.params.servo_period as f32;
            if ahead < need {
                self.soft_stop(Fault::QueueLow);
            }
        }
        if self.state == State::Stopping && self.ts.stopped() {
            match self.pending {
                Fault::None => self.go_idle(),
                f => {
                    self.fault = f;
                    self.fault_axis = NO_AXIS;
                    self.state = State::Faulted;
                    self.enabled = false;
                    self.drop_job();
                }
            }
        }
    }

    /// PID per axis; a following-error trip cuts every drive in this tick.
    fn servo<B: Board>(&mut self, hw: &mut B) {
        let n = self.axes;
        for (i, a) in self.ax[..n].iter_mut().enumerate() {
            a.ferror = a.cubic.p0.wrapping_sub(a.pos) as f32 + a.cmd_off;
            let limit =
                (a.cfg.ferror_max as f32 * a.v_ref.abs() * a.inv_vmax).max(a.cfg.ferror_min as f32);
            if a.ferror.abs() > limit {
                self.hard(Fault::FollowingError, i as u8);
                self.safe_outputs(hw);
                return;
            }
        }
        hw.set_enabled(true);
        let dt = self.dt;
        for (i, a) in self.ax[..n].iter_mut().enumerate() {
            let u = a.pid.output(a.ferror, a.v_ref, a.a_ref, dt);
            let (code, sat) = velocity_to_code(u, a.cfg.dac_mid, a.codes_per_cps);
            a.pid.integrate(a.ferror, sat, dt);
            a.dac = code;
            hw.write(i, code);
        }
    }

    fn sample(&self, now: u32) -> Telemetry {
        let mut axes = [AxisTelemetry::default(); MAX_AXES];
        for (t, a) in axes.iter_mut().zip(&self.ax[..self.axes]) {
            let commanded = a.commanded();
            *t = AxisTelemetry {
                encoder: a.pos,
                commanded,
                ferror: commanded.wrapping_sub(a.pos),
                dac: a.dac.0,
            };
        }
        let (ahead, len) = match self.cur {
            Some(c) if self.moving() => (
                (c.duration - self.phase) as u32 + self.queue.queued_ticks(),
                self.queue.len() + 1,
            ),
            _ => (self.queue.queued_ticks(), self.queue.len()),
        };
        Telemetry {
            clock: now,
            traj_time: self.traj_time(),
            state: self.state,
            fault: self.fault,
            fault_axis: self.fault_axis,
            scale_permille: libm::roundf(self.ts.s() * 1000.0) as u16,
            queue_ticks: ahead,
            queue_len: len as u16,
            received: self.received,
            executed: self.executed,
            enabled: self.enabled,
            axes: PerAxis::from_slice(&axes[..self.axes]),
        }
    }

    fn apply_config(&mut self, c: Config) {
        self.cfg = c;
        self.axes = c.axes as usize;
        self.watchdog_ticks = (c.watchdog_ms as u64 * self.params.tick_hz as u64 / 1000) as u32;
        self.ts.set_stop_time(c.stop_ms as f32 / 1000.0);
        self.cfg.telemetry_every = c.telemetry_every.max(1);
        self.telemetry_in = self.cfg.telemetry_every;
    }

    /// Executes one delivered command (main-loop context; `now` from the clock).
    pub fn handle(&mut self, msg: &Msg, now: u32) -> Handled {
        use Handled::*;
        let reject = Rejected;
        let all_axes = self.axes_configured.count_ones() as usize >= self.axes
            && self.axes_configured & (((1u16 << self.axes) - 1) as u8)
                == ((1u16 << self.axes) - 1) as u8;
        match *msg {
            Msg::Identify | Msg::Heartbeat => Done,
            Msg::Configure(c) => {
                if self.state != State::Idle {
                    return reject(RejectReason::WrongState);
                }
                if c.axes == 0 || c.axes as usize > MAX_AXES {
                    return reject(RejectReason::BadAxis);
                }
                if c.watchdog_ms == 0 || c.stop_ms == 0 {
                    return reject(RejectReason::BadValue); // the watchdog cannot be switched off
                }
                self.apply_config(c);
                self.configured = true;
                Done
            }
            Msg::ConfigureAxis { axis, cfg } => {
                if self.state != State::Idle {
                    return reject(RejectReason::WrongState);
                }
                if axis as usize >= MAX_AXES {
                    return reject(RejectReason::BadAxis);
                }
                let finite = [cfg.kp, cfg.ki, cfg.kvff, cfg.kaff]
                    .iter()
                    .all(|g| g.is_finite());
                if !finite
                    || cfg.counts_per_volt.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater)
                    || cfg.min_pos >= cfg.max_pos
                    || cfg.v_max == 0
                {
                    return reject(RejectReason::BadValue);
                }
                let a = &mut self.ax[axis as usize];
                a.cfg = cfg;
                a.pid.set_now(Gains::of(&cfg));
                a.derive();
                self.axes_configured |= 1 << axis;
                Done
            }
            Msg::Segment(seg) => {
                if !(self.configured && all_axes) {
                    return reject(RejectReason::NotConfigured);
                }
                if !matches!(self.state, State::Idle | State::Running | State::Holding) {
                    return reject(RejectReason::WrongState);
                }
                let mut limits = [(0, 0); MAX_AXES];
                for (l, a) in limits.iter_mut().zip(&self.ax) {
                    *l = (a.cfg.min_pos, a.cfg.max_pos);
                }
                match self.queue.push(&seg, self.axes, &limits[..self.axes]) {
                    Ok(()) => {
                        self.received = self.received.wrapping_add(1);
                        Done
                    }
                    Err(QueueError::Full) => Busy,
                    Err(QueueError::Gap) => reject(RejectReason::Gap),
                    Err(QueueError::SoftLimit) => reject(RejectReason::SoftLimit),
                    Err(QueueError::Bad) => reject(RejectReason::BadValue),
                    Err(QueueError::AfterEnd) => reject(RejectReason::WrongState),
                }
            }
            Msg::Start => {
                if !(self.configured && all_axes) {
                    return reject(RejectReason::NotConfigured);
                }
                if self.state != State::Idle {
                    return reject(RejectReason::WrongState);
                }
                let Some(first) = self.queue.pop() else {
                    return reject(RejectReason::BadValue);
                };
                for a in &mut self.ax[..self.axes] {
                    a.from = Knot { pos: a.pos, vel: 0 };
                    a.pid.reset();
                }
                self.load(&first);
                self.phase = 0.0;
                self.seg_tau = 0;
                self.ts.set(self.feed);
                self.state = State::Running;
                self.enabled = true;
                self.last_rx = now;
                Done
            }
            Msg::FeedHold => match self.state {
                State::Running => {
                    self.state = State::Holding;
                    self.ts.ramp_to(0.0);
                    Done
                }
                State::Holding => Done,
                _ => reject(RejectReason::WrongState),
            },
            Msg::Resume => match self.state {
                State::Holding => {
                    self.state = State::Running;
                    self.ts.ramp_to(self.feed);
                    Done
                }
                State::Running => Done,
                _ => reject(RejectReason::WrongState),
            },
            Msg::FeedOverride { permille } => {
                // ≤ 100 %: above it the planned joint limits would be exceeded;
                // faster feeds are the planner's business.
                self.feed = permille.min(1000) as f32 / 1000.0;
                if self.state == State::Running {
                    self.ts.ramp_to(self.feed);
                }
                Done
            }
            Msg::Abort => {
                match self.state {
                    State::Running | State::Holding => self.soft_stop(Fault::None),
                    State::Idle => self.drop_job(),
                    _ => {}
                }
                Done
            }
            Msg::EStop => {
                self.hard(Fault::EStopCommand, NO_AXIS);
                Done
            }
            Msg::ClearFault => match self.state {
                State::Faulted | State::EStop if !self.inputs.estop => {
                    self.fault = Fault::None;
                    self.fault_axis = NO_AXIS;
                    self.go_idle();
                    Done
                }
                State::Faulted | State::EStop => reject(RejectReason::WrongState),
                _ => Done,
            },
            Msg::SetParam { axis, param, value } => {
                if axis as usize >= self.axes {
                    return reject(RejectReason::BadAxis);
                }
                if !value.is_finite() {
                    return reject(RejectReason::BadValue);
                }
                let a = &mut self.ax[axis as usize];
                if !set_param(&mut a.cfg, param, value) {
                    return reject(RejectReason::BadValue);
                }
                a.pid.set_target(Gains::of(&a.cfg));
                a.derive();
                Done
            }
            Msg::SetPosition(p) => {
                if self.state != State::Idle {
                    return reject(RejectReason::WrongState);
                }
                if p.len() != self.axes {
                    return reject(RejectReason::BadAxis);
                }
                for (a, &v) in self.ax.iter_mut().zip(p.as_slice()) {
                    a.pos = v;
                    a.cubic = Cubic::hermite(Knot { pos: v, vel: 0 }, Knot { pos: v, vel: 0 }, 1.0);
                    a.cmd_off = 0.0;
                }
                Done
            }
            Msg::Ack | Msg::Nak | Msg::Identity(_) | Msg::Telemetry(_) | Msg::Rejected { .. } => {
                reject(RejectReason::Unexpected)
            }
        }
    }
}

/// Writes `value` into `cfg`'s `param`; false if out of range for it.
fn set_param(cfg: &mut AxisConfig, param: Param, value: f32) -> bool {
    let count = (0.0..4.0e9).contains(&value).then_some(value as u32);
    let pos = (-2.0e9..2.0e9).contains(&value).then_some(value as i32);
    match param {
        Param::Kp => cfg.kp = value,
        Param::Ki => cfg.ki = value,
        Param::Kvff => cfg.kvff = value,
        Param::Kaff => cfg.kaff = value,
        Param::FerrorMin => match count {
            Some(v) => cfg.ferror_min = v,
            None => return false,
        },
        Param::FerrorMax => match count {
            Some(v) => cfg.ferror_max = v,
            None => return false,
        },
        Param::VMax => match count.filter(|&v| v > 0) {
            Some(v) => cfg.v_max = v,
            None => return false,
        },
        Param::MinPos => match pos.filter(|&v| v < cfg.max_pos) {
            Some(v) => cfg.min_pos = v,
            None => return false,
        },
        Param::MaxPos => match pos.filter(|&v| v > cfg.min_pos) {
            Some(v) => cfg.max_pos = v,
            None => return false,
        },
    }
    true
}
