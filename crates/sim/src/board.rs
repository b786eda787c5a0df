//! The simulated motion board: implements every `mcu::hal` trait over the
//! plant, the virtual clock and injected input faults.
//!
//! Owns what the MCU's pins see: DAC codes written, the enable output, the
//! 16-bit encoder counters, limit/e-stop/drive-fault inputs.

use mcu::{DacCode, InputState};
use protocol::MAX_AXES;

use crate::clock::SimClock;
use crate::config::SimConfig;
use crate::plant::AxisPlant;

/// The board: plant state plus the last outputs the MCU wrote.
#[derive(Debug, Clone)]
pub struct SimBoard {
    /// Time.
    pub clock: SimClock,
    /// One plant per axis.
    pub axes: Vec<AxisPlant>,
    /// Last DAC code per channel (all `MAX_AXES` channels exist on the board).
    pub dac: [DacCode; MAX_AXES],
    /// Enable output.
    pub enabled: bool,
    /// E-stop chain open.
    pub estop: bool,
    /// DAC writes since boot, per channel (tests check they happen).
    pub dac_writes: [u64; MAX_AXES],
    cfg: SimConfig,
}

impl SimBoard {
    /// A board at power-on: outputs as a real board's reset state would
    /// leave them (enable off, DACs at mid-scale by the pull network).
    pub fn new(cfg: &SimConfig) -> Self {
        let axes = (0..cfg.axes)
            .map(|i| AxisPlant::new(cfg, cfg.start_mm[i], cfg.options[i]))
            .collect();
        SimBoard {
            clock: SimClock::new(),
            axes,
            dac: [DacCode::MID; MAX_AXES],
            enabled: false,
            estop: false,
            dac_writes: [0; MAX_AXES],
            cfg: cfg.clone(),
        }
    }

    /// Configuration the board was built with.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }
}

impl mcu::Clock for SimBoard {
    fn now(&self) -> u32 {
        mcu::Clock::now(&self.clock)
    }
}

impl mcu::Encoders for SimBoard {
    fn read(&mut self, axis: usize) -> u16 {
        match self.axes.get(axis) {
            Some(a) => a.encoder(&self.cfg) as u16, // the hardware counter's low 16 bits
            None => 0,
        }
    }
}

impl mcu::AnalogOut for SimBoard {
    fn write(&mut self, axis: usize, code: DacCode) {
        if axis < MAX_AXES {
            self.dac[axis] = code;
            self.dac_writes[axis] += 1;
        }
    }
}

impl mcu::DriveEnable for SimBoard {
    fn set_enabled(&mut self, on: bool) {
        self.enabled = on;
    }
}

impl mcu::Inputs for SimBoard {
    fn read_inputs(&mut self) -> InputState {
        let mut s = InputState {
            estop: self.estop,
            ..InputState::default()
        };
        for (i, a) in self.axes.iter().enumerate() {
            s.limits |= (a.at_limit(&self.cfg) as u8) << i;
            s.drive_faults |= (a.drive_fault as u8) << i;
        }
        s
    }
}
