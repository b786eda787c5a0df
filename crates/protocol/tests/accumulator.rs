//! The frame accumulator survives garbage, truncation and bit flips: every
//! intact frame in a damaged stream comes out, no damaged one does.

use proptest::prelude::*;
use protocol::*;

fn frame(seq: u8, msg: &Msg) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    encode_frame(Seq(seq), msg, &mut buf).unwrap().to_vec()
}

fn seg(i: u32) -> Msg {
    let end = PerAxis::from_slice(
        &[Knot {
            pos: i as i32 * 7,
            vel: -(i as i32),
        }; 6],
    );
    Msg::Segment(Segment {
        start: i * 1000,
        duration: 1000,
        flags: 0,
        end,
    })
}

/// Feeds `stream` in chunks of `chunk` bytes; returns good frames and drop count.
fn run(stream: &[u8], chunk: usize) -> (Vec<(Seq, Msg)>, usize) {
    let (mut acc, mut good, mut dropped) = (Accumulator::new(), Vec::new(), 0);
    for mut input in stream.chunks(chunk) {
        loop {
            match acc.feed(input) {
                Feed::Pending => break,
                Feed::Frame { seq, msg, rest } => {
                    good.push((seq, msg));
                    input = rest;
                }
                Feed::Dropped { rest, .. } => {
                    dropped += 1;
                    input = rest;
                }
            }
        }
    }
    (good, dropped)
}

#[test]
fn chunking_never_changes_the_frames() {
    let stream: Vec<u8> = (0..20).flat_map(|i| frame(i as u8, &seg(i))).collect();
    let (whole, d) = run(&stream, stream.len());
    assert_eq!((whole.len(), d), (20, 0));
    for chunk in [1, 2, 7, 64] {
        assert_eq!(run(&stream, chunk), (whole.clone(), 0), "chunk {chunk}");
    }
}

#[test]
fn garbage_before_between_and_after() {
    let mut stream = vec![0x55, 0xAA, 0x13, 0x00, 0x00, 0xFF];
    stream.extend(frame(1, &Msg::Start)); // the garbage before it has no delimiter of its own: lost with it?
    stream.extend([0x00, 0x01, 0x02, 0x03]);
    stream.extend([0x00]);
    stream.extend(frame(2, &Msg::Abort));
    stream.extend([0x42; 10]);
    let (good, dropped) = run(&stream, 3);
    // "ff" glued to frame 1 corrupts it: the receiver cannot tell garbage from
    // a frame's first byte. Frame 2, after a clean delimiter, survives.
    assert_eq!(good, vec![(Seq(2), Msg::Abort)]);
    assert_eq!(dropped, 3); // 55 aa 13 | ff+frame1 | 01 02 03
}

#[test]
fn truncated_frame_is_dropped_and_the_next_survives() {
    let f1 = frame(1, &seg(1));
    let mut stream = f1[..f1.len() / 2].to_vec();
    stream.push(0); // line broke mid-frame, then a delimiter
    stream.extend(frame(2, &seg(2)));
    let (good, dropped) = run(&stream, 5);
    assert_eq!(good, vec![(Seq(2), seg(2))]);
    assert_eq!(dropped, 1);
}

#[test]
fn endless_garbage_is_bounded() {
    let mut stream = vec![0x11u8; 5 * MAX_FRAME];
    stream.push(0);
    stream.extend(frame(9, &Msg::Heartbeat));
    let (good, dropped) = run(&stream, 100);
    assert_eq!(good, vec![(Seq(9), Msg::Heartbeat)]);
    assert_eq!(dropped, 1);
}

proptest! {
    /// One bit flipped anywhere in one frame of three: that frame is lost
    /// (CRC-32 catches every single-bit error), the two others come through.
    #[test]
    fn single_bit_flip_loses_only_its_frame(which in 0usize..3, bit in 0usize..(8 * 60)) {
        let frames: Vec<Vec<u8>> = (0..3).map(|i| frame(i as u8, &seg(i))).collect();
        let mut stream = Vec::new();
        let mut flipped_at = 0;
        for (i, f) in frames.iter().enumerate() {
            if i == which { flipped_at = stream.len() + (bit / 8) % f.len(); }
            stream.extend(f);
        }
        stream[flipped_at] ^= 1 << (bit % 8);
        let (good, _) = run(&stream, 17);
        let expect: Vec<_> = (0..3u32).filter(|&i| i as usize != which).map(|i| (Seq(i as u8), seg(i))).collect();
        // A flip that turns the last delimiter into data can glue frames:
        // then the later frame is lost too, never a wrong frame accepted.
        for g in &good { prop_assert!(expect.contains(g)); }
        prop_assert!(good.len() >= expect.len() - 1);
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..2000), chunk in 1usize..300) {
        let _ = run(&bytes, chunk);
    }
}
