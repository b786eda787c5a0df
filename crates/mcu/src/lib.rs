//! The Hexaglide MCU firmware core: everything the motion board does, behind
//! small hardware traits, with no heap and no `f64` (`clippy.toml` bans it:
//! a Cortex-M4F has a single-precision FPU).
//!
//! Owns the segment queue and cubic Hermite interpolation (`queue`), the
//! path-preserving time base (`timebase`), per-axis PID with velocity and
//! acceleration feed-forward and anti-windup (`pid`), the op-amp DAC mapping
//! (`dac`), the safety state machine with latched faults (`core`) and the
//! MCU side of the link (`link`). Knows nothing of kinematics, G-code or
//! planning: it runs time-stamped joint segments in integer encoder counts
//! and clock ticks.
//!
//! Decision: the host sends a time-stamped joint trajectory and the MCU
//! closes the loop locally (notes-link.md §4, option B). Rejected: a host PID
//! with the MCU as remote I/O (LinuxCNC + Mesa style): USB and a non-RT host
//! give millisecond jitter, which a 5 kHz loop cannot tolerate.
//!
//! Calling context: [`Core::tick`] runs in the servo timer interrupt;
//! [`link::McuLink::poll`] runs in the main loop. On hardware the two share
//! the `Core` under a critical section; the simulator calls them in turn.
//! Tests: unit tests per module; `sim/tests/safety.rs` (boot/reset/fault outputs)
//! and the closed-loop tests in `sim` and `controller`.
#![no_std]

pub mod core;
pub mod dac;
pub mod hal;
pub mod link;
pub mod pid;
pub mod queue;
pub mod timebase;

pub use crate::core::{Core, CoreParams};
pub use dac::DacCode;
pub use hal::{AnalogOut, Board, Clock, DriveEnable, Encoders, InputState, Inputs, Serial};
pub use link::McuLink;
