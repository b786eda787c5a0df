//! The Hexaglide machine simulator: the real `mcu` core at its servo rate
//! against a model of drives, sliders and encoders, reached through real
//! encoded bytes over a fault-injecting in-process link.
//!
//! Owns the virtual clock ([`clock`]), the per-axis plant ([`plant`]), the
//! board that implements `mcu`'s HAL over it ([`board`]), the byte link with
//! fault injection ([`link`]), the rig that runs it all ([`rig`]) and the
//! configuration with the default machine's numbers ([`config`]). Knows no
//! host code (`controller` drives it), planner or G-code; never reads the
//! wall clock: time moves only in [`Rig::advance_us`] and [`Rig::step`].
//! Every random choice comes from one `ChaCha8Rng` seeded by the caller, so a
//! run is a pure function of (config, faults, seed, host bytes).
//!
//! Decision: one plant step per servo period with the exact zero-order-hold
//! solution of the first-order drive lag. Rejected: sub-stepping with Euler,
//! which costs the ≥ 200× real-time budget and is less exact.
//! Tests: `tests/plant.rs`, `tests/safety.rs`; closed loop through the real
//! host session in `controller/tests`.

pub mod board;
pub mod clock;
pub mod config;
pub mod link;
pub mod plant;
pub mod rig;
pub mod trajectory;

pub use board::SimBoard;
pub use clock::SimClock;
pub use config::{PlantOptions, SimConfig};
pub use link::{LinkFaults, Pipe};
pub use plant::AxisPlant;
pub use rig::{Injection, Rig, TickRecord};
