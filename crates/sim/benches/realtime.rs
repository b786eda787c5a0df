//! Simulator speed: simulated seconds per wall second with 6 axes at 5 kHz,
//! the real MCU core, and a host streaming 4 ms segments as real bytes.
//! One iteration = 1 simulated second; ×real-time = 1 s / (time per iteration).
//! Run: `cargo bench -p sim --bench realtime`. (Also `examples/realtime.rs`, a plain timing loop
//! sharing `support/stream.rs`.)

use criterion::{Criterion, criterion_group, criterion_main};

mod support;
use support::stream::Stream;

fn realtime(c: &mut Criterion) {
    let mut s = Stream::new();
    let mut g = c.benchmark_group("sim");
    g.sample_size(20);
    g.bench_function("one_simulated_second_6_axes_5khz", |b| {
        b.iter(|| s.second())
    });
    g.finish();
    assert_eq!(
        s.rig.core().state(),
        protocol::State::Running,
        "{:?}",
        s.rig.core().fault()
    );
}

criterion_group!(benches, realtime);
criterion_main!(benches);
