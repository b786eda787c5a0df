//! A clock that moves only when told (cf. embassy's `MockDriver::advance`).
//!
//! Owns simulated time in MCU ticks (1 tick = 1 µs in the simulator).

use std::cell::Cell;

/// Simulated time; `mcu::Clock` reads its low 32 bits.
#[derive(Debug, Default, Clone)]
pub struct SimClock {
    ticks: Cell<u64>,
}

impl SimClock {
    /// A clock at 0.
    pub fn new() -> Self {
        Self::default()
    }
    /// Ticks since the start (64-bit, never wraps in practice).
    pub fn ticks(&self) -> u64 {
        self.ticks.get()
    }
    /// Move time forward by `dt` ticks.
    pub fn advance(&self, dt: u64) {
        self.ticks.set(self.ticks.get() + dt);
    }
}

impl mcu::Clock for SimClock {
    fn now(&self) -> u32 {
        self.ticks.get() as u32 // the MCU's free-running 32-bit timer wraps
    }
}
