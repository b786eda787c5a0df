//! Simulator speed (plain timing loop; the criterion bench is `benches/realtime.rs`): simulated seconds per wall second with 6 axes at 5 kHz,
//! the real MCU core, and a host streaming 4 ms segments as real bytes.
//! One iteration = 1 simulated second; ×real-time = 1 s / (time per iteration).
//! Run: `cargo bench -p sim --bench realtime`.

use protocol::{MAX_FRAME, Msg, PerAxis, Seq, encode_frame};
use sim::trajectory::CosineMoves;
use sim::{LinkFaults, Rig, SimConfig};
use std::time::Instant;

const SEG_US: u32 = 4_000;

struct Stream {
    rig: Rig,
    cfg: SimConfig,
    moves: CosineMoves,
    seq: Seq,
    k: u32,
    sink: Vec<u8>,
}

impl Stream {
    fn send(&mut self, msg: Msg) {
        let mut buf = [0u8; MAX_FRAME];
        self.rig
            .host_write(encode_frame(self.seq, &msg, &mut buf).expect("encodes"));
        self.seq = self.seq.next();
    }
    fn next_segment(&mut self) {
        self.k += 1;
        let s = self.moves.segment(&self.cfg, SEG_US, self.k);
        self.send(Msg::Segment(s));
    }
    fn new() -> Self {
        let cfg = SimConfig::default();
        // A ten-hour move: 150 mm strokes, 0.5–1 Hz; never ends during the bench.
        let moves = CosineMoves::new(&cfg, 150.0, 36_000.0).with_cycles(18_000);
        let rig = Rig::new(cfg.clone(), LinkFaults::NONE, 1);
        let mut s = Stream {
            rig,
            cfg,
            moves,
            seq: Seq(0),
            k: 0,
            sink: vec![0; 4096],
        };
        let (c, axes) = s.cfg.link_config();
        s.send(Msg::Identify);
        s.send(Msg::Configure(c));
        for (i, a) in axes.iter().enumerate() {
            s.send(Msg::ConfigureAxis {
                axis: i as u8,
                cfg: *a,
            });
        }
        let home: Vec<i32> = s.cfg.start_mm.iter().map(|&mm| s.cfg.counts(mm)).collect();
        s.send(Msg::SetPosition(PerAxis::from_slice(&home)));
        s.rig.advance_us(2_000);
        for _ in 0..100 {
            s.next_segment();
            s.rig.advance_us(200);
        }
        s.send(Msg::Start);
        s
    }
    /// One simulated second: one segment per 4 ms, replies drained.
    fn second(&mut self) {
        for _ in 0..(1_000_000 / SEG_US) {
            self.next_segment();
            self.rig.advance_us(SEG_US as u64);
            while self.rig.host_read(&mut self.sink) > 0 {}
        }
    }
}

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
