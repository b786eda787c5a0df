//! The streaming harness shared by the simulator-speed bench (`benches/realtime.rs`) and its
//! plain timing loop (`examples/realtime.rs`): the real MCU core in the rig, a host writing
//! 4 ms segments as real encoded frames.

use protocol::{MAX_FRAME, Msg, PerAxis, Seq, encode_frame};
use sim::trajectory::CosineMoves;
use sim::{LinkFaults, Rig, SimConfig};

const SEG_US: u32 = 4_000;

pub struct Stream {
    pub rig: Rig,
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
    pub fn new() -> Self {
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
    pub fn second(&mut self) {
        for _ in 0..(1_000_000 / SEG_US) {
            self.next_segment();
            self.rig.advance_us(SEG_US as u64);
            while self.rig.host_read(&mut self.sink) > 0 {}
        }
    }
}
