//! The Hexaglide host runtime. For now only its link to the MCU ([`link`]);
//! the planner-driven runtime builds on it later.
//!
//! Architecture invariant: host and MCU meet only as bytes. This crate does
//! not depend on `mcu`; it reaches the simulator through `sim::Rig`'s byte
//! ports and real hardware through a serial port, both behind one
//! [`link::Link`] trait.

pub mod convert;
pub mod evaluate;
pub mod hardware;
pub mod job;
pub mod link;
pub mod moves;
pub mod preflight;
pub mod program;
