//! The host's reliable sender and the MCU's receiver, driven with invented
//! times over a lossy in-test channel: exactly-once, in order, bounded window.

use protocol::reliable::{RTO_MIN_US, Sender};
use protocol::*;

fn hb_frame_seq(bytes: &[u8]) -> Seq {
    decode_frame(bytes).unwrap().0
}

#[test]
fn window_is_bounded() {
    let mut s: Sender<4> = Sender::new();
    for _ in 0..4 {
        s.push(&Msg::Heartbeat).unwrap();
    }
    assert_eq!(
        s.push(&Msg::Heartbeat),
        Err(reliable::SendError::WindowFull)
    );
    assert_eq!(
        s.push(&Msg::Ack),
        Err(reliable::SendError::NotACommand(0x81))
    );
}

#[test]
fn ack_frees_window_and_timeout_resends_from_oldest() {
    let mut s: Sender<4> = Sender::new();
    for _ in 0..3 {
        s.push(&Msg::Heartbeat).unwrap();
    }
    let t0 = Micros(1_000);
    let sent: Vec<Seq> = (0..3)
        .map(|_| hb_frame_seq(s.poll_transmit(t0).unwrap()))
        .collect();
    assert_eq!(sent, [Seq(0), Seq(1), Seq(2)]);
    assert!(s.poll_transmit(t0).is_none());
    s.on_ack(Seq(1), Micros(3_000)); // frame 0 arrived
    assert_eq!(s.in_flight(), 2);
    // Before the RTO nothing goes out; at the RTO frames 1 and 2 go again.
    let rto = s.rto_us();
    assert!(rto >= RTO_MIN_US);
    assert!(s.poll_transmit(Micros(t0.0 + rto - 1)).is_none());
    let t1 = Micros(t0.0 + rto);
    assert_eq!(hb_frame_seq(s.poll_transmit(t1).unwrap()), Seq(1));
    assert_eq!(hb_frame_seq(s.poll_transmit(t1).unwrap()), Seq(2));
    assert!(s.poll_transmit(t1).is_none());
    assert_eq!(
        s.rto_us(),
        (2 * rto).min(reliable::RTO_MAX_US),
        "backoff doubles the RTO"
    );
    s.on_ack(Seq(3), Micros(t1.0 + 2_000));
    assert_eq!(s.in_flight(), 0);
    assert_eq!(s.stats().retransmitted, 2);
}

#[test]
fn nak_resends_at_once_and_bogus_acks_are_ignored() {
    let mut s: Sender<8> = Sender::new();
    for _ in 0..3 {
        s.push(&Msg::Start).unwrap();
        s.poll_transmit(Micros(0)).unwrap();
    }
    s.on_ack(Seq(200), Micros(10)); // outside the window: ignored
    assert_eq!(s.in_flight(), 3);
    s.on_nak(Seq(1), Micros(500));
    assert_eq!(s.in_flight(), 2);
    assert_eq!(hb_frame_seq(s.poll_transmit(Micros(600)).unwrap()), Seq(1));
}

/// A lossy channel (xorshift-chosen: about 1 frame in 7 lost towards the MCU,
/// 1 in 5 back) with 2 ms latency each way.
#[test]
fn exactly_once_in_order_over_a_lossy_channel() {
    let mut s: Sender<8> = Sender::new();
    let mut r = Receiver::new();
    let total = 500u32;
    let (mut queued, mut delivered, mut now, mut n) =
        (0u32, Vec::new(), 0u64, 0x9E37_79B9_7F4A_7C15u64);
    let mut to_mcu: Vec<(u64, Vec<u8>)> = Vec::new();
    let mut to_host: Vec<(u64, Msg, Seq)> = Vec::new();
    while delivered.len() < total as usize {
        now += 100;
        assert!(
            now < 60_000_000,
            "stalled at {} delivered, {:?} rto {} inflight {}",
            delivered.len(),
            s.stats(),
            s.rto_us(),
            s.in_flight()
        );
        while queued < total && s.has_room() {
            s.push(&Msg::FeedOverride {
                permille: queued as u16,
            })
            .unwrap();
            queued += 1;
        }
        while let Some(f) = s.poll_transmit(Micros(now)) {
            if keep(&mut n, 7) {
                to_mcu.push((now + 2_000, f.to_vec()));
            }
        }
        let (due, later): (Vec<_>, Vec<_>) = to_mcu.drain(..).partition(|(t, _)| *t <= now);
        to_mcu = later;
        for (_, f) in due {
            let (seq, msg) = decode_frame(&f).unwrap();
            let reply = match r.classify(seq, &msg) {
                Verdict::Deliver => {
                    delivered.push(msg);
                    r.accept();
                    Some(Msg::Ack)
                }
                Verdict::Duplicate => Some(Msg::Ack),
                Verdict::OutOfOrder { nak } => nak.then_some(Msg::Nak),
            };
            if let Some(m) = reply.filter(|_| keep(&mut n, 5)) {
                to_host.push((now + 2_000, m, r.expected()));
            }
        }
        let (due, later): (Vec<_>, Vec<_>) = to_host.drain(..).partition(|(t, _, _)| *t <= now);
        to_host = later;
        for (_, m, seq) in due {
            match m {
                Msg::Nak => s.on_nak(seq, Micros(now)),
                _ => s.on_ack(seq, Micros(now)),
            }
        }
    }
    let expect: Vec<Msg> = (0..total)
        .map(|i| Msg::FeedOverride { permille: i as u16 })
        .collect();
    assert_eq!(delivered, expect, "every command once, in order");
    assert!(s.stats().retransmitted > 0);
}

#[test]
fn receiver_discards_duplicates_and_naks_once() {
    let mut r = Receiver::new();
    assert_eq!(r.classify(Seq(0), &Msg::Start), Verdict::Deliver);
    r.accept();
    assert_eq!(r.classify(Seq(0), &Msg::Start), Verdict::Duplicate);
    assert_eq!(
        r.classify(Seq(2), &Msg::Start),
        Verdict::OutOfOrder { nak: true }
    );
    assert_eq!(
        r.classify(Seq(3), &Msg::Start),
        Verdict::OutOfOrder { nak: false }
    );
    assert!(!r.on_corrupt());
    assert_eq!(r.classify(Seq(1), &Msg::Start), Verdict::Deliver);
    r.accept();
    assert!(r.on_corrupt(), "a good frame re-arms the NAK");
    // Identify restarts numbering for a new host session.
    assert_eq!(r.classify(Seq(77), &Msg::Identify), Verdict::Deliver);
    r.accept();
    assert_eq!(r.expected(), Seq(78));
}

/// xorshift64: true (keep) except with probability about 1/k.
fn keep(state: &mut u64, k: u64) -> bool {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state % k >= 1
}
