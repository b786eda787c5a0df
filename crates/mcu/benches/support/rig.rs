//! A minimal board for timing the servo tick: an ideal integrator plant in
//! f32 (the mcu crate bans f64) and an endless 6-axis sine trajectory, so
//! the core stays Running with a full queue. Shared by `benches/tick.rs`
//! and `examples/servo_ticks.rs` (the callgrind instruction count).
#![allow(dead_code)]

use mcu::{Core, CoreParams, DacCode, InputState};
use protocol::{AxisConfig, Config, Knot, Msg, PerAxis, Segment};

const TICK_HZ: u32 = 1_000_000;
const PERIOD: u32 = 200;
const SEG: u32 = 2_000;

/// Integrator plant: v = (code − 2048)/204.8 V · 60 000 counts/s/V.
pub struct FakeBoard {
    t: u32,
    dac: [u16; 6],
    pos: [f32; 6],
}

impl mcu::Clock for FakeBoard {
    fn now(&self) -> u32 {
        self.t
    }
}
impl mcu::Encoders for FakeBoard {
    fn read(&mut self, axis: usize) -> u16 {
        self.pos[axis] as i32 as u16
    }
}
impl mcu::AnalogOut for FakeBoard {
    fn write(&mut self, axis: usize, code: DacCode) {
        self.dac[axis] = code.0;
    }
}
impl mcu::DriveEnable for FakeBoard {
    fn set_enabled(&mut self, _on: bool) {}
}
impl mcu::Inputs for FakeBoard {
    fn read_inputs(&mut self) -> InputState {
        InputState::default()
    }
}

/// Core + board + trajectory source.
pub struct Bench {
    pub core: Core,
    pub board: FakeBoard,
    k: u32,
}

fn knot(axis: usize, k: u32) -> Knot {
    // From rest: A·(1 − cos ωt), A = 50 mm scaled per axis, 0.5 Hz (157 mm/s peak).
    let w = core::f32::consts::TAU * 0.5;
    let t = ((k % (2 * TICK_HZ / SEG)) * SEG) as f32 / TICK_HZ as f32; // period 2 s, no overflow
    let a = 50_000.0 * (1.0 - 0.1 * axis as f32);
    Knot {
        pos: (a * (1.0 - libm::cosf(w * t))) as i32,
        vel: (a * w * libm::sinf(w * t)) as i32,
    }
}

impl Default for Bench {
    fn default() -> Self {
        Self::new()
    }
}

impl Bench {
    pub fn new() -> Self {
        let mut board = FakeBoard {
            t: 0,
            dac: [2048; 6],
            pos: [0.0; 6],
        };
        let mut core = Core::boot(
            CoreParams {
                tick_hz: TICK_HZ,
                servo_period: PERIOD,
            },
            &mut board,
        );
        let cfg = Config {
            axes: 6,
            watchdog_ms: 100,
            stop_ms: 200,
            telemetry_every: 50,
        };
        assert_eq!(
            core.handle(&Msg::Configure(cfg), 0),
            mcu::core::Handled::Done
        );
        let axis = AxisConfig {
            kp: 100.0,
            ki: 1000.0,
            kvff: 1.0,
            kaff: 0.002,
            counts_per_volt: 60_000.0,
            dac_mid: 2048,
            min_pos: -1_000_000,
            max_pos: 1_000_000,
            v_max: 500_000,
            ferror_min: 1000,
            ferror_max: 5000,
        };
        for i in 0..6 {
            let ok = core.handle(&Msg::ConfigureAxis { axis: i, cfg: axis }, 0);
            assert_eq!(ok, mcu::core::Handled::Done);
        }
        let home: [i32; 6] = core::array::from_fn(|i| knot(i, 0).pos);
        assert_eq!(
            core.handle(&Msg::SetPosition(PerAxis::from_slice(&home)), 0),
            mcu::core::Handled::Done
        );
        for (i, p) in board.pos.iter_mut().enumerate() {
            *p = home[i] as f32 + 0.5;
        }
        let mut b = Bench { core, board, k: 0 };
        b.refill();
        assert_eq!(b.core.handle(&Msg::Start, 0), mcu::core::Handled::Done);
        b
    }

    /// Tops the queue up (main-loop work, not part of the tick).
    pub fn refill(&mut self) {
        while !self.core.queue_full() {
            self.k += 1;
            let end: [Knot; 6] = core::array::from_fn(|i| knot(i, self.k));
            let seg = Segment {
                start: (self.k - 1).wrapping_mul(SEG), // τ wraps like the MCU clock
                duration: SEG,
                flags: 0,
                end: PerAxis::from_slice(&end),
            };
            let r = self.core.handle(&Msg::Segment(seg), self.board.t);
            assert_eq!(
                r,
                mcu::core::Handled::Done,
                "segment {} refused in {:?}",
                self.k,
                self.core.fault()
            );
        }
        self.core.link_alive(self.board.t);
        let _ = self.core.take_telemetry();
    }

    /// Moves the plant one period under the DAC codes written.
    pub fn plant(&mut self) {
        self.board.t = self.board.t.wrapping_add(PERIOD);
        let dt = PERIOD as f32 / TICK_HZ as f32;
        for i in 0..6 {
            self.board.pos[i] += (self.board.dac[i] as f32 - 2048.0) / 204.8 * 60_000.0 * dt;
        }
    }
}
