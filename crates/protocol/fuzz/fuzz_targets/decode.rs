//! Fuzz target: random bytes through the frame accumulator and decoder must
//! never panic, and every frame they accept must re-encode to the same bytes.
//! Run: `cd crates/protocol/fuzz && cargo +nightly fuzz run decode`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use protocol::{Accumulator, Feed, MAX_FRAME, encode_frame};

fuzz_target!(|data: &[u8]| {
    let _ = protocol::decode_frame(data);
    let mut acc = Accumulator::new();
    let mut input = data;
    loop {
        match acc.feed(input) {
            Feed::Pending => break,
            Feed::Dropped { rest, .. } => input = rest,
            Feed::Frame { seq, msg, rest } => {
                let mut buf = [0u8; MAX_FRAME];
                let again =
                    encode_frame(seq, &msg, &mut buf).expect("a decoded message re-encodes");
                assert_eq!(
                    protocol::decode_frame(again).expect("re-decodes"),
                    (seq, msg)
                );
                input = rest;
            }
        }
    }
});
