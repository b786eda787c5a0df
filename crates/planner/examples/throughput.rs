//! Planning speed: µs per block (mean, p99, max) and real-time factor (program seconds per
//! planning second) for a dense CAM program and a program of long lines.
//!
//! `cargo run --release -p planner --example throughput [blocks]`
//! The wall clock is read here, around `push`; the planner never reads one.
#![allow(clippy::disallowed_methods)] // timing the planner from outside is the point

use std::time::Instant;

use kinematics::{Hexaglide, Pose, Tool};
use planner::{Config, Limits, Planner};

include!("common/gen.rs");

/// CPU time of this process (user + system, s) from /proc/self/stat: the machine may be shared.
fn cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let f: Vec<&str> = s
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let tick = 100.0; // USER_HZ on Linux
    let u: f64 = f.get(11).and_then(|x| x.parse().ok()).unwrap_or(0.0);
    let k: f64 = f.get(12).and_then(|x| x.parse().ok()).unwrap_or(0.0);
    (u + k) / tick
}

fn measure(name: &str, n: u64, make: fn(u64) -> planner::Move, figures: bool) {
    let m = Hexaglide::default_machine();
    let start = Pose::new(0.0, 0.0, -560.0, 0.0, 0.0, 0.0);
    let cfg = Config {
        figures,
        ..Config::default()
    };
    let mut p = Planner::new(&m, Tool::NONE, start, Limits::default(), cfg).unwrap();
    let mut times = Vec::with_capacity(n as usize);
    let total = Instant::now();
    let cpu0 = cpu_s();
    let mut knots = 0u64;
    for i in 0..n {
        let mv = make(i);
        let t = Instant::now();
        p.push(&mv).unwrap();
        while p.pop().is_some() {
            knots += 1;
        }
        times.push(t.elapsed().as_secs_f64() * 1e6);
    }
    p.finish().unwrap();
    while p.pop().is_some() {
        knots += 1;
    }
    let wall = total.elapsed().as_secs_f64();
    let cpu = cpu_s() - cpu0;
    times.sort_by(f64::total_cmp);
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    let p99 = times[(times.len() as f64 * 0.99) as usize];
    let s = p.stats();
    println!(
        "{name}: {n} blocks, {knots} knots, {} grid points, {} windows, {} repairs; program {:.1} s, planned in {:.3} s wall ({:.2} s CPU): {:.2} µs/block mean, p99 {:.1} µs, max {:.0} µs (wall), real-time factor {:.0}× wall, {:.0}× CPU, efficiency {:.3}, unrepaired {}",
        s.grid_points,
        s.windows,
        s.repairs,
        s.duration_s,
        wall,
        cpu,
        mean,
        p99,
        times[times.len() - 1],
        s.duration_s / wall,
        s.duration_s / cpu.max(1e-3),
        s.efficiency(),
        s.unrepaired
    );
}

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    let lines = (n / 100).max(50);
    measure(
        "dense CAM (0.4 mm chords, F3000, G64 P0.01)",
        n,
        cam_move,
        true,
    );
    measure(
        "dense CAM, no bound/baseline (controller)",
        n,
        cam_move,
        false,
    );
    measure("long lines (80-150 mm, F6000)", lines, long_move, true);
    measure(
        "long lines, no bound/baseline (controller)",
        lines,
        long_move,
        false,
    );
}
