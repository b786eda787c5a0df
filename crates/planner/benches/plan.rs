//! Criterion benchmarks: planning 2 000 blocks of dense CAM and 50 long lines (time per
//! program; divide by the block count for µs per block). Per-block percentiles and the
//! real-time factor: `examples/throughput.rs`; peak memory: `examples/memory.rs`.

use criterion::{Criterion, criterion_group, criterion_main};
use kinematics::{Hexaglide, Pose, Tool};
use planner::{Config, Limits, Planner};
use std::hint::black_box;

include!("../examples/common/gen.rs");

fn plan_program(n: u64, make: fn(u64) -> planner::Move) -> f64 {
    let m = Hexaglide::default_machine();
    let start = Pose::new(0.0, 0.0, -560.0, 0.0, 0.0, 0.0);
    let mut p = Planner::new(&m, Tool::NONE, start, Limits::default(), Config::default()).unwrap();
    let mut last = 0.0;
    for i in 0..n {
        p.push(&make(i)).unwrap();
        while let Some(k) = p.pop() {
            last = k.t;
        }
    }
    p.finish().unwrap();
    while let Some(k) = p.pop() {
        last = k.t;
    }
    last
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("plan");
    g.sample_size(10);
    g.bench_function("dense_cam_2000_blocks", |b| {
        b.iter(|| black_box(plan_program(2000, cam_move)))
    });
    g.bench_function("long_lines_50_blocks", |b| {
        b.iter(|| black_box(plan_program(50, long_move)))
    });
    g.finish();
}

criterion_group!(planner_benches, benches);
criterion_main!(planner_benches);
