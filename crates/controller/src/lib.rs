//! The Hexaglide host runtime: the link to the MCU ([`link`]), the preflight, the program's
//! trajectory on its way to the wire and the monitor of what the machine did ([`job`]), jogs
//! ([`jog`]), the machine file as the hardware sees it ([`hardware`]), accuracy figures and the
//! joint-space G-code converter.
//!
//! Architecture invariant: host and MCU meet only as bytes. This crate does
//! not depend on `mcu`; it reaches the simulator through `sim::Rig`'s byte
//! ports and real hardware through a serial port, both behind one
//! [`link::Link`] trait.

pub mod convert;
pub mod evaluate;
pub mod hardware;
pub mod job;
pub mod jog;
pub mod link;
pub mod moves;
pub mod preflight;
pub mod program;
