//! Harness code shared by the benches and examples.

pub mod stream;
