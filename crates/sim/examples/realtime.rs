//! Simulator speed (plain timing loop; the criterion bench is `benches/realtime.rs`): simulated seconds per wall second with 6 axes at 5 kHz,
//! the real MCU core, and a host streaming 4 ms segments as real bytes.
//! One iteration = 1 simulated second; ×real-time = 1 s / (time per iteration).
//! Run: `cargo bench -p sim --bench realtime`.

use std::time::Instant;

#[path = "../benches/support/stream.rs"]
mod stream;
use stream::Stream;

/// `cargo run --release -p sim --example realtime [seconds]`: prints the
/// simulated-seconds-per-wall-second factor of each simulated second and the median.
fn main() {
    let secs: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let mut s = Stream::new();
    let mut factors: Vec<f64> = (0..secs)
        .map(|_| {
            let t = Instant::now();
            s.second();
            1.0 / t.elapsed().as_secs_f64()
        })
        .collect();
    assert_eq!(
        s.rig.core().state(),
        protocol::State::Running,
        "{:?}",
        s.rig.core().fault()
    );
    factors.sort_by(f64::total_cmp);
    println!(
        "{secs} simulated s, 6 axes at 5 kHz: ×{:.0} real time median (min ×{:.0}, max ×{:.0})",
        factors[secs / 2],
        factors[0],
        factors[secs - 1]
    );
}
