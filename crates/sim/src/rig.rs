//! The simulation rig: board + plant + the real MCU core + both link pipes,
//! stepped one servo period at a time on the virtual clock.
//!
//! Owns the order of events in a servo period (bytes due arrive, the MCU's
//! main loop polls the link, the servo interrupt ticks, the plant moves
//! under the new outputs for one period, the MCU's bytes go out), fault
//! injection into plant and link, and an optional per-tick trace.

use mcu::{Core, CoreParams, McuLink};
use protocol::{Fault, MAX_AXES, State};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::board::SimBoard;
use crate::config::SimConfig;
use crate::link::{LinkFaults, Pipe, PipeStats};

/// A fault injected into the machine or the link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Injection {
    /// Drive `axis` reports a fault (true) or recovers.
    DriveFault(usize, bool),
    /// Axis blocked mechanically (true) or freed.
    Stuck(usize, bool),
    /// Encoder of `axis` jumps by `counts` (stays offset).
    EncoderGlitch(usize, i64),
    /// E-stop chain opened (true) or closed.
    EStop(bool),
    /// Link cable pulled (true) or reconnected.
    Disconnect(bool),
}

/// One servo period as the trace records it (after the tick).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickRecord {
    /// Time of the tick, µs.
    pub t_us: u64,
    /// MCU state after the tick.
    pub state: State,
    /// Latched fault after the tick.
    pub fault: Fault,
    /// Enable output after the tick.
    pub enabled: bool,
    /// DAC codes after the tick.
    pub dac: [u16; MAX_AXES],
    /// Encoder positions the MCU read this tick, counts.
    pub encoder: [i32; MAX_AXES],
    /// Commanded positions this tick, counts.
    pub commanded: [i32; MAX_AXES],
    /// True slider positions at the tick, mm.
    pub plant_mm: [f64; MAX_AXES],
    /// Trajectory time, ticks.
    pub traj_time: u32,
    /// Time scale.
    pub scale: f32,
}

/// The simulated machine with its MCU.
pub struct Rig {
    cfg: SimConfig,
    board: SimBoard,
    core: Core,
    mcu_link: McuLink,
    to_mcu: Pipe,
    to_host: Pipe,
    rng: ChaCha8Rng,
    carry_us: u64,
    trace: Option<Vec<TickRecord>>,
}

struct McuPort<'a> {
    rx: &'a mut Pipe,
    tx: &'a mut Pipe,
    now: u64,
}

impl mcu::Serial for McuPort<'_> {
    fn read(&mut self, buf: &mut [u8]) -> usize {
        self.rx.read(buf)
    }
    fn write(&mut self, bytes: &[u8]) -> usize {
        self.tx.write(bytes, self.now);
        bytes.len()
    }
}

impl Rig {
    /// A machine at power-on with faults `faults` on both link directions;
    /// every random choice derives from `seed`.
    pub fn new(cfg: SimConfig, faults: LinkFaults, seed: u64) -> Self {
        let mut board = SimBoard::new(&cfg);
        let params = CoreParams {
            tick_hz: SimConfig::TICK_HZ,
            servo_period: cfg.servo_period(),
        };
        let core = Core::boot(params, &mut board);
        let mut seeds = ChaCha8Rng::seed_from_u64(seed);
        Rig {
            to_mcu: Pipe::new(faults, cfg.link_latency_us, seeds.random()),
            to_host: Pipe::new(faults, cfg.link_latency_us, seeds.random()),
            rng: ChaCha8Rng::seed_from_u64(seeds.random()),
            cfg,
            board,
            core,
            mcu_link: McuLink::new(),
            carry_us: 0,
            trace: None,
        }
    }

    /// Configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }
    /// Simulated time, µs (= MCU ticks).
    pub fn now_us(&self) -> u64 {
        self.board.clock.ticks()
    }
    /// Servo period, µs.
    pub fn servo_period_us(&self) -> u64 {
        self.cfg.servo_period() as u64
    }
    /// The MCU core (read-only: the host reaches it only through bytes).
    pub fn core(&self) -> &Core {
        &self.core
    }
    /// The board: plant state and outputs.
    pub fn board(&self) -> &SimBoard {
        &self.board
    }
    /// MCU link counters.
    pub fn mcu_link_stats(&self) -> mcu::link::LinkStats {
        self.mcu_link.stats()
    }
    /// Pipe counters (host → MCU, MCU → host).
    pub fn pipe_stats(&self) -> (PipeStats, PipeStats) {
        (self.to_mcu.stats(), self.to_host.stats())
    }

    /// Host side: send bytes towards the MCU.
    pub fn host_write(&mut self, bytes: &[u8]) {
        let now = self.now_us();
        self.to_mcu.write(bytes, now);
    }
    /// Host side: read bytes that have arrived from the MCU.
    pub fn host_read(&mut self, buf: &mut [u8]) -> usize {
        self.to_host.deliver(self.now_us());
        self.to_host.read(buf)
    }
    /// Host side: bytes waiting to be read.
    pub fn host_available(&mut self) -> usize {
        self.to_host.deliver(self.now_us());
        self.to_host.available()
    }

    /// Sets the faults of both link directions.
    pub fn set_link_faults(&mut self, faults: LinkFaults) {
        self.to_mcu.set_faults(faults);
        self.to_host.set_faults(faults);
    }

    /// Injects a machine or link fault now.
    pub fn inject(&mut self, what: Injection) {
        match what {
            Injection::DriveFault(i, on) => {
                if let Some(a) = self.board.axes.get_mut(i) {
                    a.drive_fault = on;
                }
            }
            Injection::Stuck(i, on) => {
                if let Some(a) = self.board.axes.get_mut(i) {
                    a.stuck = on;
                }
            }
            Injection::EncoderGlitch(i, counts) => {
                if let Some(a) = self.board.axes.get_mut(i) {
                    a.glitch_counts += counts;
                }
            }
            Injection::EStop(on) => self.board.estop = on,
            Injection::Disconnect(on) => {
                let f = LinkFaults {
                    disconnected: on,
                    ..self.to_mcu.faults()
                };
                self.set_link_faults(f);
            }
        }
    }

    /// Power-cycles the MCU (the plant keeps moving under a dead board).
    pub fn reset_mcu(&mut self) {
        let params = self.core.params();
        self.core = Core::boot(params, &mut self.board);
        self.mcu_link = McuLink::new();
    }

    /// Starts recording a [`TickRecord`] per servo period.
    pub fn record_trace(&mut self) {
        self.trace = Some(Vec::new());
    }
    /// The recorded trace.
    pub fn trace(&self) -> &[TickRecord] {
        self.trace.as_deref().unwrap_or(&[])
    }

    /// Runs for `us` microseconds (whole servo periods; the rest carries over).
    pub fn advance_us(&mut self, us: u64) {
        self.carry_us += us;
        let p = self.servo_period_us();
        while self.carry_us >= p {
            self.carry_us -= p;
            self.step();
        }
    }

    /// Runs one servo period.
    pub fn step(&mut self) {
        self.board.clock.advance(self.servo_period_us());
        let now = self.now_us();
        self.to_mcu.deliver(now);
        let mut port = McuPort {
            rx: &mut self.to_mcu,
            tx: &mut self.to_host,
            now,
        };
        self.mcu_link.poll(&mut self.core, &mut port, now as u32);
        self.core.tick(&mut self.board);
        let h = 1.0 / self.cfg.servo_hz as f64;
        let enabled = self.board.enabled;
        for (i, a) in self.board.axes.iter_mut().enumerate() {
            let noise = if a.options.velocity_noise_mm_s > 0.0 {
                normal(&mut self.rng)
            } else {
                0.0
            };
            a.step(&self.cfg, self.board.dac[i].0, enabled, noise, h);
        }
        if let Some(trace) = self.trace.as_mut() {
            let mut r = TickRecord {
                t_us: now,
                state: self.core.state(),
                fault: self.core.fault().0,
                enabled,
                dac: [0; MAX_AXES],
                encoder: [0; MAX_AXES],
                commanded: [0; MAX_AXES],
                plant_mm: [0.0; MAX_AXES],
                traj_time: self.core.traj_time(),
                scale: self.core.time_scale(),
            };
            for i in 0..MAX_AXES {
                r.dac[i] = self.board.dac[i].0;
            }
            for i in 0..self.cfg.axes {
                r.encoder[i] = self.core.position(i);
                r.commanded[i] = self.core.commanded(i);
                r.plant_mm[i] = self.board.axes[i].x_mm;
            }
            trace.push(r);
        }
    }
}

/// A standard-normal sample (Box–Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
