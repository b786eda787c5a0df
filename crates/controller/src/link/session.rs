//! One host session with one MCU: reliable command delivery, segment
//! streaming with flow control, telemetry in.
//!
//! Owns the host's protocol behaviour (protocol.md §3): every command goes
//! through `protocol::Sender` (window 16, retransmit on timeout or NAK);
//! every MCU frame's seq byte acks; a `Heartbeat` goes out after 20 ms of
//! silence so the MCU's 100 ms watchdog only bites on a real loss.
//! Streaming keeps the MCU queue near full: segments are released while
//! `sent − executed` (executed from the latest telemetry) is below the
//! MCU's queue capacity, so a lost telemetry frame only delays sending.
//! The session never reads a clock; its [`Link`] supplies time.

use std::collections::VecDeque;

use protocol::reliable::SenderStats;
use protocol::{
    Accumulator, AxisConfig, Config, Fault, Feed, Identity, Micros, Msg, RejectReason, Segment,
    Sender, State, Telemetry,
};

use super::{Link, LinkError};

/// Commands in flight at most.
pub const WINDOW: usize = 16;
/// Silence after which a heartbeat is sent, µs.
pub const HEARTBEAT_US: u64 = 20_000;
/// Silence from the MCU (no valid frame) after which a running job is given up as a lost link,
/// µs. The MCU sends telemetry every few ms and its own watchdog stops the machine on the path
/// after 100 ms without the host, so by then it stands.
pub const LINK_SILENCE_US: u64 = 500_000;
/// Trajectory time queued before `Start`, µs (> the 100 ms stop horizon).
pub const PREFILL_US: u64 = 300_000;

/// Why a session operation failed.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The link failed.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// No answer in time.
    #[error("timed out waiting for {what}")]
    Timeout {
        /// What was awaited.
        what: &'static str,
    },
    /// The MCU refused a command.
    #[error("MCU rejected command seq {seq}: {reason:?}")]
    Rejected {
        /// Seq of the command.
        seq: u8,
        /// Why.
        reason: RejectReason,
    },
    /// The MCU latched a fault.
    #[error("MCU fault {fault:?} (axis {axis}) in state {state:?}")]
    Fault {
        /// The fault.
        fault: Fault,
        /// Axis (0xFF: none).
        axis: u8,
        /// MCU state.
        state: State,
    },
    /// The job was aborted on request ([`Session::abort`]): the MCU stopped on the path and
    /// dropped the rest of its queue.
    #[error("aborted: stopped on the path, the rest of the program dropped")]
    Aborted,
    /// Nothing valid arrived from the MCU for too long while a job ran.
    #[error(
        "link lost: nothing from the MCU for {ms} ms (its watchdog stops the machine on the path)"
    )]
    LinkSilent {
        /// Silence, ms.
        ms: u64,
    },
    /// The MCU speaks another protocol version.
    #[error("MCU speaks protocol {mcu}, host {host}")]
    Version {
        /// MCU's version.
        mcu: u8,
        /// Ours.
        host: u8,
    },
}

/// Counters of the host side.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SessionStats {
    /// Valid frames received.
    pub frames_in: u64,
    /// Received frames dropped (CRC, stuffing, ...).
    pub corrupt_in: u64,
    /// Telemetry frames received.
    pub telemetry_in: u64,
    /// Segments handed to the sender.
    pub segments_sent: u64,
}

/// Outcome of a streamed job.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JobReport {
    /// Segments in the job.
    pub segments: usize,
    /// Segments the MCU accepted during the job (from telemetry).
    pub mcu_received: u32,
    /// Segments the MCU completed during the job (from telemetry).
    pub mcu_executed: u32,
    /// Sender counters at the end.
    pub sender: SenderStats,
    /// Host time the job took, µs.
    pub duration_us: u64,
}

/// A protocol session over a [`Link`].
pub struct Session<L: Link> {
    link: L,
    tx: Sender<WINDOW>,
    acc: Accumulator,
    outbox: VecDeque<Msg>,
    identity: Option<Identity>,
    latest: Option<Telemetry>,
    log: Option<Vec<Telemetry>>,
    rejected: VecDeque<(u8, RejectReason)>,
    last_tx: Micros,
    pumped_at: Micros,
    stats: SessionStats,
    aborting: bool,
    last_rx: Micros,
}

impl<L: Link> Session<L> {
    /// A session over `link` (call [`Session::connect`] first).
    pub fn new(link: L) -> Self {
        Session {
            link,
            tx: Sender::new(),
            acc: Accumulator::new(),
            outbox: VecDeque::new(),
            identity: None,
            latest: None,
            log: None,
            rejected: VecDeque::new(),
            last_tx: Micros(0),
            pumped_at: Micros(0),
            stats: SessionStats::default(),
            aborting: false,
            last_rx: Micros(0),
        }
    }

    /// The link.
    pub fn link(&self) -> &L {
        &self.link
    }
    /// The link, mutable (the simulator's rig for fault injection).
    pub fn link_mut(&mut self) -> &mut L {
        &mut self.link
    }
    /// The MCU's identity, once connected.
    pub fn identity(&self) -> Option<Identity> {
        self.identity
    }
    /// Latest telemetry received.
    pub fn latest(&self) -> Option<&Telemetry> {
        self.latest.as_ref()
    }
    /// Keep every telemetry frame received from now on.
    pub fn record_telemetry(&mut self) {
        self.log = Some(Vec::new());
    }
    /// Telemetry recorded since [`Session::record_telemetry`].
    pub fn telemetry_log(&self) -> &[Telemetry] {
        self.log.as_deref().unwrap_or(&[])
    }
    /// Host-side counters.
    pub fn stats(&self) -> SessionStats {
        self.stats
    }
    /// Reliable-sender counters.
    pub fn sender_stats(&self) -> SenderStats {
        self.tx.stats()
    }
    /// Host time now.
    pub fn now(&mut self) -> Micros {
        self.link.now()
    }

    /// Queues a command for reliable delivery (sent by later `pump`s).
    pub fn send(&mut self, msg: Msg) {
        if matches!(msg, Msg::Segment(_)) {
            self.stats.segments_sent += 1;
        }
        self.outbox.push_back(msg);
    }

    /// True when every queued command has been acknowledged.
    pub fn settled(&self) -> bool {
        self.outbox.is_empty() && self.tx.in_flight() == 0
    }

    /// One round: hand queued commands to the sender, transmit what it
    /// releases, then wait up to `wait_us` for and handle incoming frames.
    pub fn pump(&mut self, wait_us: u64) -> Result<(), SessionError> {
        let now = self.link.now();
        if self.settled() && now.since(self.last_tx) >= HEARTBEAT_US {
            self.outbox.push_back(Msg::Heartbeat);
        }
        while self.tx.has_room() {
            let Some(msg) = self.outbox.pop_front() else {
                break;
            };
            // Only host commands reach `send`; a push error would be a bug in this file.
            if self.tx.push(&msg).is_err() {
                break;
            }
        }
        while let Some(frame) = self.tx.poll_transmit(now) {
            self.link.send(frame)?;
            self.last_tx = now;
        }
        let mut buf = [0u8; 512];
        let n = self.link.recv(&mut buf, wait_us)?;
        let now = self.link.now();
        self.pumped_at = now;
        let mut input = &buf[..n];
        loop {
            match self.acc.feed(input) {
                Feed::Pending => break,
                Feed::Dropped { rest, .. } => {
                    self.stats.corrupt_in += 1;
                    input = rest;
                }
                Feed::Frame { seq, msg, rest } => {
                    input = rest;
                    self.stats.frames_in += 1;
                    self.last_rx = now;
                    match msg {
                        Msg::Nak => self.tx.on_nak(seq, now),
                        _ => self.tx.on_ack(seq, now),
                    }
                    match msg {
                        Msg::Identity(id) => self.identity = Some(id),
                        Msg::Telemetry(t) => {
                            self.stats.telemetry_in += 1;
                            if let Some(log) = self.log.as_mut() {
                                log.push(t);
                            }
                            self.latest = Some(t);
                        }
                        Msg::Rejected { seq, reason } => self.rejected.push_back((seq, reason)),
                        _ => {}
                    }
                }
            }
        }
        Ok(())
    }

    /// Pumps until `done(self)` or `timeout_us` of link time passes.
    pub fn pump_until(
        &mut self,
        timeout_us: u64,
        what: &'static str,
        mut done: impl FnMut(&Self) -> bool,
    ) -> Result<(), SessionError> {
        let start = self.link.now();
        while !done(self) {
            if self.link.now().since(start) > timeout_us {
                return Err(SessionError::Timeout { what });
            }
            self.pump(1_000)?;
            self.check_rejected()?;
        }
        Ok(())
    }

    /// Link time since `t`, µs, as of the last pump (callable from `&self`).
    fn link_now_since(&self, t: Micros) -> u64 {
        self.pumped_at.since(t)
    }

    /// Rejections received and not yet reported, oldest first.
    pub fn take_rejected(&mut self) -> Vec<(u8, RejectReason)> {
        self.rejected.drain(..).collect()
    }

    /// The error for a command the MCU refused during a job. A refusal is most often the
    /// consequence of a fault the MCU latched meanwhile (in its fault state it refuses what is
    /// still in flight), and its telemetry may trail the refusal: wait briefly for it, and report
    /// the fault — the cause — when there is one.
    fn rejection_cause(&mut self, seq: u8, reason: RejectReason) -> SessionError {
        let faulted = |s: &Self| {
            s.latest
                .is_some_and(|t| matches!(t.state, State::Faulted | State::EStop))
        };
        // A soft stop (queue low, link lost) latches its fault when the machine stands, after
        // the stop time; a refusal with nothing pending has its answer in one round trip.
        let stopping = |s: &Self| s.latest.is_some_and(|t| t.state == State::Stopping);
        let start = self.link.now();
        while !faulted(self)
            && (stopping(self) || self.link.now().since(start) < 50_000)
            && self.link.now().since(start) < 2_000_000
        {
            if self.pump(1_000).is_err() {
                break;
            }
        }
        self.rejected.clear();
        match self.latest {
            Some(t) if faulted(self) => SessionError::Fault {
                fault: t.fault,
                axis: t.fault_axis,
                state: t.state,
            },
            _ => SessionError::Rejected { seq, reason },
        }
    }

    fn check_rejected(&mut self) -> Result<(), SessionError> {
        match self.rejected.pop_front() {
            Some((seq, reason)) => Err(SessionError::Rejected { seq, reason }),
            None => Ok(()),
        }
    }

    /// Starts a session: `Identify` (restarting sequence numbers), waits for
    /// the MCU's identity and first telemetry.
    pub fn connect(&mut self, timeout_us: u64) -> Result<Identity, SessionError> {
        self.tx = Sender::new();
        self.identity = None;
        let start = self.link.now();
        // The reply is best-effort: if `Identity` is lost after `Identify`
        // was acked, ask again (every 50 ms).
        while self.identity.is_none() {
            self.send(Msg::Identify);
            let asked = self.link.now();
            self.pump_until(timeout_us, "identity", |s| {
                s.identity.is_some() || (s.settled() && s.link_now_since(asked) > 50_000)
            })?;
            if self.link.now().since(start) > timeout_us {
                return Err(SessionError::Timeout { what: "identity" });
            }
        }
        self.pump_until(timeout_us, "telemetry", |s| s.latest.is_some())?;
        let id = self
            .identity
            .ok_or(SessionError::Timeout { what: "identity" })?;
        if id.protocol != protocol::PROTOCOL_VERSION {
            return Err(SessionError::Version {
                mcu: id.protocol,
                host: protocol::PROTOCOL_VERSION,
            });
        }
        Ok(id)
    }

    /// Sends the configuration and waits until it is acknowledged.
    pub fn configure(
        &mut self,
        cfg: Config,
        axes: &[AxisConfig],
        timeout_us: u64,
    ) -> Result<(), SessionError> {
        self.send(Msg::Configure(cfg));
        for (i, a) in axes.iter().enumerate() {
            self.send(Msg::ConfigureAxis {
                axis: i as u8,
                cfg: *a,
            });
        }
        self.pump_until(timeout_us, "configuration acks", Self::settled)
    }

    /// Streams a job: prefills at least [`PREFILL_US`] of trajectory, sends
    /// `Start`, keeps the MCU queue full, and returns when the MCU has
    /// executed every segment and is idle again. `observe` sees the session
    /// after every round (tests inject faults from it). On failure, commands
    /// not yet handed to the sender are dropped (those in flight still
    /// arrive, and the MCU refuses them in its fault state).
    pub fn run_job(
        &mut self,
        segments: &[Segment],
        timeout_us: u64,
        observe: impl FnMut(&mut Self),
    ) -> Result<JobReport, SessionError> {
        self.run_stream(segments.iter().copied(), timeout_us, observe)
    }

    /// Ends the running job: the MCU stops on the path (its own jerk-limited ramp), drops the
    /// rest of its queue and goes idle; the streaming call then returns
    /// [`SessionError::Aborted`] and sends nothing more.
    pub fn abort(&mut self) {
        if !self.aborting {
            self.aborting = true;
            self.send(Msg::Abort);
        }
    }

    /// As [`Session::run_job`], but pulls segments from `source` only as the MCU queue has
    /// room for them, so a program streams while it is still being planned: memory stays
    /// bounded and motion starts after the prefill, not after the whole program.
    pub fn run_stream(
        &mut self,
        source: impl Iterator<Item = Segment>,
        timeout_us: u64,
        observe: impl FnMut(&mut Self),
    ) -> Result<JobReport, SessionError> {
        self.aborting = false;
        let result = self.stream(source, timeout_us, observe);
        if result.is_err() {
            self.outbox.clear();
        }
        self.aborting = false;
        result
    }

    fn stream(
        &mut self,
        source: impl Iterator<Item = Segment>,
        timeout_us: u64,
        mut observe: impl FnMut(&mut Self),
    ) -> Result<JobReport, SessionError> {
        let mut source = source.peekable();
        let t0 = self.link.now();
        self.last_rx = t0;
        self.pump_until(timeout_us, "telemetry", |s| s.latest.is_some())?;
        let base = self
            .latest
            .map(|t| (t.received, t.executed))
            .unwrap_or_default();
        let capacity = self.identity.map_or(64, |i| i.queue_capacity as u64);
        let tick_hz = self.identity.map_or(1_000_000, |i| i.tick_hz as u64);
        let prefill_ticks = PREFILL_US * tick_hz / 1_000_000;
        let (mut next, mut queued_ticks, mut started) = (0usize, 0u64, false);
        loop {
            let executed = self.latest.map_or(0, |t| t.executed.wrapping_sub(base.1)) as u64;
            // Release segments while the MCU has room for them (2 spare).
            while !self.aborting
                && source.peek().is_some()
                && self.outbox.is_empty()
                && (next as u64) < executed + capacity - 2
            {
                if !started && queued_ticks >= prefill_ticks {
                    break;
                }
                let Some(seg) = source.next() else { break };
                queued_ticks += seg.duration as u64;
                self.send(Msg::Segment(seg));
                next += 1;
            }
            let exhausted = source.peek().is_none();
            if !started
                && (exhausted || queued_ticks >= prefill_ticks || next as u64 >= capacity - 2)
            {
                self.pump_until(timeout_us, "prefill acks", Self::settled)?;
                self.send(Msg::Start);
                started = true;
            }
            self.pump(1_000)?;
            let silent = self.link.now().since(self.last_rx);
            if started && silent > LINK_SILENCE_US {
                return Err(SessionError::LinkSilent { ms: silent / 1000 });
            }
            if let Some((seq, reason)) = self.rejected.pop_front() {
                return Err(self.rejection_cause(seq, reason));
            }
            observe(self);
            if let Some(t) = self.latest {
                if matches!(t.state, State::Faulted | State::EStop) {
                    return Err(SessionError::Fault {
                        fault: t.fault,
                        axis: t.fault_axis,
                        state: t.state,
                    });
                }
                if self.aborting && started && t.state == State::Idle && self.settled() {
                    return Err(SessionError::Aborted);
                }
                let done = t.executed.wrapping_sub(base.1) as usize >= next;
                if started
                    && source.peek().is_none()
                    && done
                    && t.state == State::Idle
                    && self.settled()
                {
                    return Ok(JobReport {
                        segments: next,
                        mcu_received: t.received.wrapping_sub(base.0),
                        mcu_executed: t.executed.wrapping_sub(base.1),
                        sender: self.tx.stats(),
                        duration_us: self.link.now().since(t0),
                    });
                }
            }
            if self.link.now().since(t0) > timeout_us {
                return Err(SessionError::Timeout {
                    what: "job completion",
                });
            }
        }
    }
}
