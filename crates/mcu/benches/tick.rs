//! Cost of one MCU servo tick, 6 axes Running with a full queue.
//! Run: `cargo bench -p mcu --bench tick`. Instruction count: see
//! `examples/servo_ticks.rs`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

#[path = "support/rig.rs"]
mod rig;

fn tick(c: &mut Criterion) {
    let mut b = rig::Bench::new();
    let mut n = 0u32;
    c.bench_function("servo_tick_6_axes", |bench| {
        bench.iter(|| {
            b.core.tick(black_box(&mut b.board));
            b.plant();
            n += 1;
            if n & 15 == 0 {
                b.refill();
            }
        })
    });
    assert_eq!(
        b.core.state(),
        protocol::State::Running,
        "stayed running: {:?}",
        b.core.fault()
    );
}

criterion_group!(benches, tick);
criterion_main!(benches);
