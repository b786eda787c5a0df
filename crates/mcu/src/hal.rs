//! Hardware abstraction: the few things the core needs from the board.
//!
//! Owns the trait definitions and their calling contexts only. Real boards
//! implement them over timers, DACs and GPIO; `sim::SimBoard` over the plant
//! model. Every method is non-blocking.

use crate::dac::DacCode;

/// A free-running clock in ticks (`CoreParams::tick_hz` per second).
pub trait Clock {
    /// Ticks now; wraps at 2³², so compare with `wrapping_sub`.
    ///
    /// # Context
    /// Any; must be cheap (a timer register read).
    fn now(&self) -> u32;
}

/// Quadrature encoder counters.
pub trait Encoders {
    /// The raw 16-bit hardware counter of `axis` (an STM32 timer in encoder
    /// mode). The core extends it to 32 bits by the wrapped difference each
    /// tick, valid while an axis moves < 32768 counts per servo period
    /// (at 1 µm/count and 5 kHz: 163 m/s).
    ///
    /// # Context
    /// Servo interrupt, once per axis per tick.
    fn read(&mut self, axis: usize) -> u16;
}

/// The analog outputs feeding the ±10 V velocity inputs through the op-amp.
pub trait AnalogOut {
    /// Set `axis` to a 12-bit code. `DacCode::MID` is 0 V; code 0 is −10 V,
    /// full speed in reverse, so boot, reset and every fault write `MID`.
    ///
    /// # Context
    /// Servo interrupt, once per axis per tick: must not block.
    fn write(&mut self, axis: usize, code: DacCode);
}

/// The drive-enable chain (one output for all drives: a fault stops all six
/// joints together; the hardware must fail safe, i.e. disabled, when the pin floats).
pub trait DriveEnable {
    /// Enable (`true`) or disable all drives.
    ///
    /// # Context
    /// Servo interrupt.
    fn set_enabled(&mut self, on: bool);
}

/// Digital inputs sampled once per servo tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct InputState {
    /// Bit `i`: a travel-end limit switch of axis `i` is open.
    pub limits: u8,
    /// Bit `i`: drive `i` reports a fault.
    pub drive_faults: u8,
    /// The e-stop chain is open.
    pub estop: bool,
}

/// Limit switches, e-stop and drive-fault inputs.
pub trait Inputs {
    /// Current input levels (already debounced by hardware or the caller).
    ///
    /// # Context
    /// Servo interrupt, once per tick.
    fn read_inputs(&mut self) -> InputState;
}

/// Everything the servo tick touches.
pub trait Board: Clock + Encoders + AnalogOut + DriveEnable + Inputs {}
impl<T: Clock + Encoders + AnalogOut + DriveEnable + Inputs> Board for T {}

/// The serial byte stream to the host (USB CDC or UART).
pub trait Serial {
    /// Copies received bytes into `buf`; returns how many (0 if none).
    ///
    /// # Context
    /// Main loop; must not block.
    fn read(&mut self, buf: &mut [u8]) -> usize;
    /// Queues `bytes` for sending; returns how many were taken.
    ///
    /// # Context
    /// Main loop; must not block.
    fn write(&mut self, bytes: &[u8]) -> usize;
}
