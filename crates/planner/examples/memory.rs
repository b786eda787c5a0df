//! Peak memory (VmHWM) while streaming a generated program of N lines through the planner,
//! knots discarded as the controller would send them: `cargo run --release -p planner
//! --example memory -- 1000000`. Run it twice with different N to see that it does not grow.

use kinematics::{Hexaglide, Pose, Tool};
use planner::{Config, Limits, Planner};

include!("common/gen.rs");

fn vm_hwm_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let before = vm_hwm_kb();
    let m = Hexaglide::default_machine();
    let start = Pose::new(0.0, 0.0, -560.0, 0.0, 0.0, 0.0);
    let mut p = Planner::new(&m, Tool::NONE, start, Limits::default(), Config::default()).unwrap();
    let mut peak = (0, 0, 0, 0);
    for i in 0..n {
        p.push(&cam_move(i)).unwrap();
        while p.pop().is_some() {}
        let b = p.buffered();
        peak = (
            peak.0.max(b.0),
            peak.1.max(b.1),
            peak.2.max(b.2),
            peak.3.max(b.3),
        );
    }
    p.finish().unwrap();
    while p.pop().is_some() {}
    let s = p.stats();
    println!(
        "{n} lines: program {:.0} s, {} knots; peak VmHWM {} kB (at start {} kB); most buffered: {} segments, {} grid points, {} raw pieces, {} knots",
        s.duration_s,
        s.knots,
        vm_hwm_kb().unwrap_or(0),
        before.unwrap_or(0),
        peak.0,
        peak.1,
        peak.2,
        peak.3
    );
}
