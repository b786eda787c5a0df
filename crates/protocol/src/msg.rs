//! The message set, both directions, and each message's payload codec.
//!
//! Owns message type ids, field order and units (stable within a protocol
//! version; `docs/protocol.md` is the table). Units on the wire: positions in
//! encoder counts (i32), velocities in counts/s (i32), times in MCU clock
//! ticks (u32, `Identity::tick_hz` per second), gains as f32. Does not know
//! framing (`frame.rs`) or what the MCU does with a command.

use crate::wire::{Full, Reader, Writer};

/// Most axes a message can carry (the Hexaglide has six sliders).
pub const MAX_AXES: usize = 6;

/// Up to [`MAX_AXES`] values, one per configured axis; only the first `len`
/// count (equality ignores the rest).
#[derive(Debug, Clone, Copy)]
pub struct PerAxis<T> {
    len: u8,
    items: [T; MAX_AXES],
}

impl<T: Copy + Default> PerAxis<T> {
    /// The first `MAX_AXES` items of `items`.
    pub fn from_slice(items: &[T]) -> Self {
        let mut a = [T::default(); MAX_AXES];
        let n = items.len().min(MAX_AXES);
        a[..n].copy_from_slice(&items[..n]);
        PerAxis {
            len: n as u8,
            items: a,
        }
    }
}

impl<T> PerAxis<T> {
    /// The values, one per axis.
    pub fn as_slice(&self) -> &[T] {
        &self.items[..self.len as usize]
    }
    /// Mutable values, one per axis.
    pub fn as_mut_slice(&mut self) -> &mut [T] {
        &mut self.items[..self.len as usize]
    }
    /// Number of axes.
    pub fn len(&self) -> usize {
        self.len as usize
    }
    /// True when no axis is present.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl<T: PartialEq> PartialEq for PerAxis<T> {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

/// One joint's end knot of a cubic Hermite segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Knot {
    /// Position at the knot (encoder counts).
    pub pos: i32,
    /// Velocity at the knot (counts/s of trajectory time).
    pub vel: i32,
}

/// A time-stamped joint segment: from the previous segment's end knot (or,
/// for a job's first segment, the position held at `Start`) to `end`, a cubic
/// Hermite in trajectory time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Trajectory time at the segment's start (ticks); must equal the previous
    /// segment's `start + duration` (0 for a job's first), so a lost or doubled
    /// segment is detected even past the link layer.
    pub start: u32,
    /// Duration in trajectory ticks (> 0).
    pub duration: u32,
    /// Bit 0 ([`Segment::END`]): the job's last segment; it ends at rest. Bit 1
    /// ([`Segment::PAUSE`]): a program stop (M0/M1) at its end, at rest.
    pub flags: u8,
    /// End knot per axis.
    pub end: PerAxis<Knot>,
}

impl Segment {
    /// Flag: the last segment of a job (the queue may empty after it).
    pub const END: u8 = 0x01;
    /// Flag: the segment ends at rest at a program stop (M0, M1): the MCU holds there (state
    /// Holding, time scale 0) until `Resume`, with the rest of the job queued behind.
    pub const PAUSE: u8 = 0x02;
}

/// Global MCU configuration (sent in Idle before any motion).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Config {
    /// Number of axes in use (1..=MAX_AXES).
    pub axes: u8,
    /// Link watchdog: longest silence (no valid frame) while moving, ms.
    pub watchdog_ms: u16,
    /// Duration of a path-preserving stop from full speed, ms (time-scale ramp 1 → 0).
    pub stop_ms: u16,
    /// Servo periods between telemetry frames.
    pub telemetry_every: u16,
}

/// Per-axis servo configuration: gains, DAC scaling and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisConfig {
    /// Proportional gain, (counts/s) per count of following error.
    pub kp: f32,
    /// Integral gain, (counts/s) per count·s.
    pub ki: f32,
    /// Velocity feed-forward (dimensionless, 1.0 = ideal).
    pub kvff: f32,
    /// Acceleration feed-forward, s.
    pub kaff: f32,
    /// Drive scaling: counts/s per volt at the drive's ±10 V input.
    pub counts_per_volt: f32,
    /// DAC code for 0 V at the drive (2048 nominal; calibrates the op-amp offset).
    pub dac_mid: u16,
    /// Soft limits, counts.
    pub min_pos: i32,
    /// Soft limits, counts.
    pub max_pos: i32,
    /// Velocity limit, counts/s (also the denominator of the following-error scale).
    pub v_max: u32,
    /// Following-error limit at rest, counts.
    pub ferror_min: u32,
    /// Following-error limit at `v_max`, counts (LinuxCNC: max(min, max·|v|/v_max)).
    pub ferror_max: u32,
}

/// A parameter that `SetParam` may change while running.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Param {
    /// `AxisConfig::kp`.
    Kp = 0,
    /// `AxisConfig::ki`.
    Ki = 1,
    /// `AxisConfig::kvff`.
    Kvff = 2,
    /// `AxisConfig::kaff`.
    Kaff = 3,
    /// `AxisConfig::ferror_min` (value in counts).
    FerrorMin = 4,
    /// `AxisConfig::ferror_max` (value in counts).
    FerrorMax = 5,
    /// `AxisConfig::v_max` (counts/s).
    VMax = 6,
    /// `AxisConfig::min_pos` (counts).
    MinPos = 7,
    /// `AxisConfig::max_pos` (counts).
    MaxPos = 8,
}

impl Param {
    /// The parameter with wire code `c`.
    pub fn from_code(c: u8) -> Option<Param> {
        use Param::*;
        Some(match c {
            0 => Kp,
            1 => Ki,
            2 => Kvff,
            3 => Kaff,
            4 => FerrorMin,
            5 => FerrorMax,
            6 => VMax,
            7 => MinPos,
            8 => MaxPos,
            _ => return None,
        })
    }
}

/// The MCU's safety state (telemetry byte).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum State {
    /// Drives disabled, DAC at mid-scale; accepts configuration and segments.
    #[default]
    Idle = 0,
    /// Executing the segment queue.
    Running = 1,
    /// Feed hold: time base ramped to zero on the path, servo holding.
    Holding = 2,
    /// Path-preserving stop in progress (abort, link loss, low queue).
    Stopping = 3,
    /// A latched fault: drives disabled, DAC at mid-scale until `ClearFault`.
    Faulted = 4,
    /// Emergency stop: drives disabled, DAC at mid-scale until `ClearFault`.
    EStop = 5,
}

impl State {
    /// The state with wire code `c`.
    pub fn from_code(c: u8) -> Option<State> {
        use State::*;
        Some(match c {
            0 => Idle,
            1 => Running,
            2 => Holding,
            3 => Stopping,
            4 => Faulted,
            5 => EStop,
            _ => return None,
        })
    }
}

/// Latched fault codes (stable numbers; telemetry byte).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Fault {
    /// No fault latched.
    #[default]
    None = 0,
    /// No valid frame for longer than the link watchdog while moving.
    LinkLost = 1,
    /// Queued trajectory time fell below the stopping horizon.
    QueueLow = 2,
    /// The queue ran dry without an END segment.
    QueueEmpty = 3,
    /// Following error above its limit (hard: drives cut in the same tick).
    FollowingError = 4,
    /// A travel-end limit switch opened (hard).
    LimitSwitch = 5,
    /// The e-stop input opened (hard).
    EStopInput = 6,
    /// The host sent `EStop` (hard).
    EStopCommand = 7,
    /// A drive reported a fault (hard).
    DriveFault = 8,
}

impl Fault {
    /// The fault with wire code `c`.
    pub fn from_code(c: u8) -> Option<Fault> {
        use Fault::*;
        Some(match c {
            0 => None,
            1 => LinkLost,
            2 => QueueLow,
            3 => QueueEmpty,
            4 => FollowingError,
            5 => LimitSwitch,
            6 => EStopInput,
            7 => EStopCommand,
            8 => DriveFault,
            _ => return Option::None,
        })
    }
    /// Hard faults cut the drives at once; the others stop on the path first.
    pub fn is_hard(self) -> bool {
        matches!(
            self,
            Fault::FollowingError
                | Fault::LimitSwitch
                | Fault::EStopInput
                | Fault::EStopCommand
                | Fault::DriveFault
        )
    }
}

/// Why the MCU refused a delivered command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum RejectReason {
    /// Motion or axis command before `Configure`.
    NotConfigured = 1,
    /// Axis index or axis count out of range.
    BadAxis = 2,
    /// Segment start does not continue the queue (lost or doubled segment).
    Gap = 3,
    /// Segment end knot outside the soft limits.
    SoftLimit = 4,
    /// Not allowed in the current state.
    WrongState = 5,
    /// A value out of range (zero duration, NaN gain, ...).
    BadValue = 6,
    /// A message the MCU never accepts (an MCU → host type).
    Unexpected = 7,
}

impl RejectReason {
    /// The reason with wire code `c`.
    pub fn from_code(c: u8) -> Option<RejectReason> {
        use RejectReason::*;
        Some(match c {
            1 => NotConfigured,
            2 => BadAxis,
            3 => Gap,
            4 => SoftLimit,
            5 => WrongState,
            6 => BadValue,
            7 => Unexpected,
            _ => return None,
        })
    }
}

/// What the MCU is (reply to `Identify`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Identity {
    /// Protocol version the MCU speaks.
    pub protocol: u8,
    /// Axes the firmware supports.
    pub max_axes: u8,
    /// MCU clock ticks per second.
    pub tick_hz: u32,
    /// Clock ticks per servo period.
    pub servo_period: u32,
    /// Segment queue capacity.
    pub queue_capacity: u16,
}

/// One axis in a telemetry frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AxisTelemetry {
    /// Encoder position, counts.
    pub encoder: i32,
    /// Commanded (interpolated) position, counts.
    pub commanded: i32,
    /// Following error commanded − encoder, counts.
    pub ferror: i32,
    /// DAC code written this tick.
    pub dac: u16,
}

/// Periodic MCU status (best-effort, never retransmitted).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    /// MCU clock at the sample, ticks.
    pub clock: u32,
    /// Trajectory time at the sample, ticks.
    pub traj_time: u32,
    /// Safety state.
    pub state: State,
    /// Latched fault (`Fault::None` if none).
    pub fault: Fault,
    /// Axis the fault concerns (0xFF: none or all).
    pub fault_axis: u8,
    /// Time-scale (feed hold / stop ramp / override), per mille.
    pub scale_permille: u16,
    /// Queued trajectory time ahead, ticks.
    pub queue_ticks: u32,
    /// Segments in the queue.
    pub queue_len: u16,
    /// Segments accepted since boot.
    pub received: u32,
    /// Segments completed since boot.
    pub executed: u32,
    /// Drives enabled.
    pub enabled: bool,
    /// Per-axis data.
    pub axes: PerAxis<AxisTelemetry>,
}

impl Telemetry {
    /// Held and standing still (time scale 0): after a feed hold has braked, or at a program
    /// stop (a PAUSE segment), waiting for `Resume`.
    pub fn held_at_rest(&self) -> bool {
        self.state == State::Holding && self.scale_permille == 0
    }
}

/// Every message, both directions. Host → MCU ids 0x01–0x0E, MCU → host
/// 0x81–0x85 (the top bit is the direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Msg {
    /// 0x01: ask for `Identity`; also restarts the MCU's sequence numbering.
    Identify,
    /// 0x02: keep the link watchdog fed while nothing else is sent.
    Heartbeat,
    /// 0x03: global configuration.
    Configure(Config),
    /// 0x04: one axis's configuration.
    ConfigureAxis {
        /// Axis index.
        axis: u8,
        /// Its configuration.
        cfg: AxisConfig,
    },
    /// 0x05: queue a joint segment.
    Segment(Segment),
    /// 0x06: start executing the queue from the positions now held.
    Start,
    /// 0x07: feed hold (ramp the time base to zero on the path).
    FeedHold,
    /// 0x08: resume after a feed hold.
    Resume,
    /// 0x09: feed override, per mille of programmed speed (0..=1000).
    FeedOverride {
        /// Per mille.
        permille: u16,
    },
    /// 0x0A: stop on the path, then drop the queue and go Idle.
    Abort,
    /// 0x0B: emergency stop (cut drives now).
    EStop,
    /// 0x0C: clear a latched fault (back to Idle, queue dropped).
    ClearFault,
    /// 0x0D: change a gain or limit, also while running.
    SetParam {
        /// Axis index.
        axis: u8,
        /// Which parameter.
        param: Param,
        /// New value (units of the parameter).
        value: f32,
    },
    /// 0x0E: home: declare the current encoder positions (Idle only).
    SetPosition(PerAxis<i32>),
    /// 0x81: acknowledgement; the frame's seq is the next expected.
    Ack,
    /// 0x82: negative acknowledgement (corrupt or out-of-order frame seen).
    Nak,
    /// 0x83: reply to `Identify`.
    Identity(Identity),
    /// 0x84: periodic status.
    Telemetry(Telemetry),
    /// 0x85: a delivered command was refused.
    Rejected {
        /// Seq of the refused command.
        seq: u8,
        /// Why.
        reason: RejectReason,
    },
}

/// Why a payload does not decode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PayloadError {
    /// Type byte unknown.
    #[error("unknown message type 0x{0:02x}")]
    UnknownType(u8),
    /// Payload shorter or longer than the type requires.
    #[error("payload length wrong for message type 0x{0:02x}")]
    Length(u8),
    /// An enum code or axis count out of range.
    #[error("field out of range in message type 0x{0:02x}")]
    Field(u8),
}

impl Msg {
    /// The message type byte.
    pub fn type_id(&self) -> u8 {
        match self {
            Msg::Identify => 0x01,
            Msg::Heartbeat => 0x02,
            Msg::Configure(_) => 0x03,
            Msg::ConfigureAxis { .. } => 0x04,
            Msg::Segment(_) => 0x05,
            Msg::Start => 0x06,
            Msg::FeedHold => 0x07,
            Msg::Resume => 0x08,
            Msg::FeedOverride { .. } => 0x09,
            Msg::Abort => 0x0A,
            Msg::EStop => 0x0B,
            Msg::ClearFault => 0x0C,
            Msg::SetParam { .. } => 0x0D,
            Msg::SetPosition(_) => 0x0E,
            Msg::Ack => 0x81,
            Msg::Nak => 0x82,
            Msg::Identity(_) => 0x83,
            Msg::Telemetry(_) => 0x84,
            Msg::Rejected { .. } => 0x85,
        }
    }

    /// True for MCU → host messages.
    pub fn is_from_mcu(&self) -> bool {
        self.type_id() & 0x80 != 0
    }

    /// Writes the payload; returns its length.
    pub(crate) fn write_payload(&self, buf: &mut [u8]) -> Result<usize, Full> {
        let mut w = Writer::new(buf);
        match self {
            Msg::Identify
            | Msg::Heartbeat
            | Msg::Start
            | Msg::FeedHold
            | Msg::Resume
            | Msg::Abort
            | Msg::EStop
            | Msg::ClearFault
            | Msg::Ack
            | Msg::Nak => {}
            Msg::Configure(c) => {
                w.u8(c.axes)?;
                w.u16(c.watchdog_ms)?;
                w.u16(c.stop_ms)?;
                w.u16(c.telemetry_every)?;
            }
            Msg::ConfigureAxis { axis, cfg } => {
                w.u8(*axis)?;
                w.f32(cfg.kp)?;
                w.f32(cfg.ki)?;
                w.f32(cfg.kvff)?;
                w.f32(cfg.kaff)?;
                w.f32(cfg.counts_per_volt)?;
                w.u16(cfg.dac_mid)?;
                w.i32(cfg.min_pos)?;
                w.i32(cfg.max_pos)?;
                w.u32(cfg.v_max)?;
                w.u32(cfg.ferror_min)?;
                w.u32(cfg.ferror_max)?;
            }
            Msg::Segment(s) => {
                w.u32(s.start)?;
                w.u32(s.duration)?;
                w.u8(s.flags)?;
                w.u8(s.end.len)?;
                for k in s.end.as_slice() {
                    w.i32(k.pos)?;
                    w.i32(k.vel)?;
                }
            }
            Msg::FeedOverride { permille } => w.u16(*permille)?,
            Msg::SetParam { axis, param, value } => {
                w.u8(*axis)?;
                w.u8(*param as u8)?;
                w.f32(*value)?;
            }
            Msg::SetPosition(p) => {
                w.u8(p.len)?;
                for &v in p.as_slice() {
                    w.i32(v)?;
                }
            }
            Msg::Identity(id) => {
                w.u8(id.protocol)?;
                w.u8(id.max_axes)?;
                w.u32(id.tick_hz)?;
                w.u32(id.servo_period)?;
                w.u16(id.queue_capacity)?;
            }
            Msg::Telemetry(t) => {
                w.u32(t.clock)?;
                w.u32(t.traj_time)?;
                w.u8(t.state as u8)?;
                w.u8(t.fault as u8)?;
                w.u8(t.fault_axis)?;
                w.u16(t.scale_permille)?;
                w.u32(t.queue_ticks)?;
                w.u16(t.queue_len)?;
                w.u32(t.received)?;
                w.u32(t.executed)?;
                w.u8(t.enabled as u8)?;
                w.u8(t.axes.len)?;
                for a in t.axes.as_slice() {
                    w.i32(a.encoder)?;
                    w.i32(a.commanded)?;
                    w.i32(a.ferror)?;
                    w.u16(a.dac)?;
                }
            }
            Msg::Rejected { seq, reason } => {
                w.u8(*seq)?;
                w.u8(*reason as u8)?;
            }
        }
        Ok(w.len())
    }

    /// Decodes a payload of message type `ty`.
    pub(crate) fn read_payload(ty: u8, payload: &[u8]) -> Result<Msg, PayloadError> {
        let mut r = Reader::new(payload);
        let short = PayloadError::Length(ty);
        let field = PayloadError::Field(ty);
        let axes_count = |r: &mut Reader| -> Result<usize, PayloadError> {
            let n = r.u8().ok_or(short)? as usize;
            if n == 0 || n > MAX_AXES {
                Err(field)
            } else {
                Ok(n)
            }
        };
        let msg = match ty {
            0x01 => Msg::Identify,
            0x02 => Msg::Heartbeat,
            0x03 => Msg::Configure(Config {
                axes: r.u8().ok_or(short)?,
                watchdog_ms: r.u16().ok_or(short)?,
                stop_ms: r.u16().ok_or(short)?,
                telemetry_every: r.u16().ok_or(short)?,
            }),
            0x04 => {
                let axis = r.u8().ok_or(short)?;
                let cfg = (|| {
                    Some(AxisConfig {
                        kp: r.f32()?,
                        ki: r.f32()?,
                        kvff: r.f32()?,
                        kaff: r.f32()?,
                        counts_per_volt: r.f32()?,
                        dac_mid: r.u16()?,
                        min_pos: r.i32()?,
                        max_pos: r.i32()?,
                        v_max: r.u32()?,
                        ferror_min: r.u32()?,
                        ferror_max: r.u32()?,
                    })
                })()
                .ok_or(short)?;
                Msg::ConfigureAxis { axis, cfg }
            }
            0x05 => {
                let start = r.u32().ok_or(short)?;
                let duration = r.u32().ok_or(short)?;
                let flags = r.u8().ok_or(short)?;
                let n = axes_count(&mut r)?;
                let mut end = PerAxis {
                    len: n as u8,
                    items: [Knot::default(); MAX_AXES],
                };
                for k in end.as_mut_slice() {
                    *k = Knot {
                        pos: r.i32().ok_or(short)?,
                        vel: r.i32().ok_or(short)?,
                    };
                }
                Msg::Segment(Segment {
                    start,
                    duration,
                    flags,
                    end,
                })
            }
            0x06 => Msg::Start,
            0x07 => Msg::FeedHold,
            0x08 => Msg::Resume,
            0x09 => Msg::FeedOverride {
                permille: r.u16().ok_or(short)?,
            },
            0x0A => Msg::Abort,
            0x0B => Msg::EStop,
            0x0C => Msg::ClearFault,
            0x0D => Msg::SetParam {
                axis: r.u8().ok_or(short)?,
                param: Param::from_code(r.u8().ok_or(short)?).ok_or(field)?,
                value: r.f32().ok_or(short)?,
            },
            0x0E => {
                let n = axes_count(&mut r)?;
                let mut p = PerAxis {
                    len: n as u8,
                    items: [0; MAX_AXES],
                };
                for v in p.as_mut_slice() {
                    *v = r.i32().ok_or(short)?;
                }
                Msg::SetPosition(p)
            }
            0x81 => Msg::Ack,
            0x82 => Msg::Nak,
            0x83 => Msg::Identity(Identity {
                protocol: r.u8().ok_or(short)?,
                max_axes: r.u8().ok_or(short)?,
                tick_hz: r.u32().ok_or(short)?,
                servo_period: r.u32().ok_or(short)?,
                queue_capacity: r.u16().ok_or(short)?,
            }),
            0x84 => {
                let clock = r.u32().ok_or(short)?;
                let traj_time = r.u32().ok_or(short)?;
                let state = State::from_code(r.u8().ok_or(short)?).ok_or(field)?;
                let fault = Fault::from_code(r.u8().ok_or(short)?).ok_or(field)?;
                let fault_axis = r.u8().ok_or(short)?;
                let scale_permille = r.u16().ok_or(short)?;
                let queue_ticks = r.u32().ok_or(short)?;
                let queue_len = r.u16().ok_or(short)?;
                let received = r.u32().ok_or(short)?;
                let executed = r.u32().ok_or(short)?;
                let enabled = match r.u8().ok_or(short)? {
                    0 => false,
                    1 => true,
                    _ => return Err(field),
                };
                let n = axes_count(&mut r)?;
                let mut axes = PerAxis {
                    len: n as u8,
                    items: [AxisTelemetry::default(); MAX_AXES],
                };
                for a in axes.as_mut_slice() {
                    *a = AxisTelemetry {
                        encoder: r.i32().ok_or(short)?,
                        commanded: r.i32().ok_or(short)?,
                        ferror: r.i32().ok_or(short)?,
                        dac: r.u16().ok_or(short)?,
                    };
                }
                Msg::Telemetry(Telemetry {
                    clock,
                    traj_time,
                    state,
                    fault,
                    fault_axis,
                    scale_permille,
                    queue_ticks,
                    queue_len,
                    received,
                    executed,
                    enabled,
                    axes,
                })
            }
            0x85 => Msg::Rejected {
                seq: r.u8().ok_or(short)?,
                reason: RejectReason::from_code(r.u8().ok_or(short)?).ok_or(field)?,
            },
            other => return Err(PayloadError::UnknownType(other)),
        };
        if r.remaining() != 0 {
            return Err(short);
        }
        Ok(msg)
    }
}
