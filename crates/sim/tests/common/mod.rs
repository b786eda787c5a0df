//! A scripted host for `sim`'s own tests: real encoded frames, numbered in
//! order, over a clean link (the reliable host session lives in
//! `controller`, which `sim` must not depend on; its tests cover faulty links).
#![allow(dead_code)]

use protocol::{MAX_FRAME, Msg, PerAxis, Segment, Seq, encode_frame};
use sim::trajectory::CosineMoves;
use sim::{LinkFaults, Rig, SimConfig};

pub struct Host {
    pub seq: Seq,
    pub segs: Vec<Segment>,
    pub next: usize,
    pub moves: CosineMoves,
}

impl Host {
    pub fn send(&mut self, rig: &mut Rig, msg: Msg) {
        let mut buf = [0u8; MAX_FRAME];
        rig.host_write(encode_frame(self.seq, &msg, &mut buf).unwrap());
        self.seq = self.seq.next();
        let mut sink = [0u8; 4096];
        while rig.host_read(&mut sink) > 0 {}
    }

    /// Keeps ~100 segments queued ahead of execution, for `us` of sim time.
    pub fn run(&mut self, rig: &mut Rig, us: u64) {
        let end = rig.now_us() + us;
        while rig.now_us() < end {
            let executed = rig.core().segment_counts().1 as usize;
            while self.next < self.segs.len() && self.next < executed + 100 {
                let s = self.segs[self.next];
                self.send(rig, Msg::Segment(s));
                self.next += 1;
            }
            if self.next >= self.segs.len() {
                self.send(rig, Msg::Heartbeat);
            }
            rig.advance_us(2_000);
        }
    }
}

/// A configured, homed, started rig running a cosine move (stroke `mm`,
/// `secs` long) on the default machine.
pub fn running(mm: f64, secs: f64) -> (Rig, Host) {
    let cfg = SimConfig::default();
    let mut rig = Rig::new(cfg.clone(), LinkFaults::NONE, 3);
    rig.record_trace();
    let moves = CosineMoves::new(&cfg, mm, secs);
    assert!(
        moves.peak_speed_mm_s() <= cfg.v_max_mm_s,
        "test trajectory too fast"
    );
    let segs = moves.segments(&cfg, 4_000);
    let mut h = Host {
        seq: Seq(0),
        segs,
        next: 0,
        moves,
    };
    let (c, axes) = cfg.link_config();
    h.send(&mut rig, Msg::Identify);
    h.send(&mut rig, Msg::Configure(c));
    for (i, a) in axes.iter().enumerate() {
        h.send(
            &mut rig,
            Msg::ConfigureAxis {
                axis: i as u8,
                cfg: *a,
            },
        );
    }
    let home: Vec<i32> = cfg.start_mm[..cfg.axes]
        .iter()
        .map(|&mm| cfg.counts(mm))
        .collect();
    h.send(&mut rig, Msg::SetPosition(PerAxis::from_slice(&home)));
    rig.advance_us(2_000);
    for _ in 0..100.min(h.segs.len()) {
        let s = h.segs[h.next];
        h.send(&mut rig, Msg::Segment(s));
        h.next += 1;
    }
    rig.advance_us(2_000);
    h.send(&mut rig, Msg::Start);
    rig.advance_us(2_000);
    assert_eq!(
        rig.core().state(),
        protocol::State::Running,
        "{:?}",
        rig.core().fault()
    );
    (rig, h)
}
