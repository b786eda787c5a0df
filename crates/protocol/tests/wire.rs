//! Exact bytes of every message (the same bytes as `docs/protocol.md`, and as
//! the independent Python encoder `gen_examples.py` prints), round trips of
//! random messages, and decoder rejections.

use proptest::prelude::*;
use protocol::*;

fn unhex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).unwrap())
        .collect()
}

#[track_caller]
fn wire(seq: u8, msg: Msg, hex: &str) {
    let (bytes, mut buf) = (unhex(hex), [0u8; MAX_FRAME]);
    let frame = encode_frame(Seq(seq), &msg, &mut buf).unwrap();
    assert_eq!(frame, &bytes[..], "bytes of {msg:?}");
    assert_eq!(decode_frame(&bytes), Ok((Seq(seq), msg)));
}

fn axis_cfg() -> AxisConfig {
    AxisConfig {
        kp: 50.0,
        ki: 200.0,
        kvff: 1.0,
        kaff: 0.0,
        counts_per_volt: 60000.0,
        dac_mid: 2048,
        min_pos: -1_300_000,
        max_pos: 1_300_000,
        v_max: 500_000,
        ferror_min: 200,
        ferror_max: 2000,
    }
}

#[test]
fn identify() {
    wire(0, Msg::Identify, "02 01 02 01 05 38 89 e3 80 00");
}
#[test]
fn heartbeat() {
    wire(7, Msg::Heartbeat, "04 01 07 02 05 7e cc 81 ae 00");
}
#[test]
fn configure() {
    let c = Config {
        axes: 6,
        watchdog_ms: 100,
        stop_ms: 200,
        telemetry_every: 50,
    };
    wire(
        1,
        Msg::Configure(c),
        "07 01 01 03 07 06 64 02 c8 02 32 05 20 da bf d8 00",
    );
}
#[test]
fn configure_axis() {
    wire(
        2,
        Msg::ConfigureAxis {
            axis: 2,
            cfg: axis_cfg(),
        },
        "06 01 02 04 2b 02 01 03 48 42 01 03 48 43 01 03 80 3f 01 01 01 01 04 60 6a 47 09 08 e0 29 ec ff 20 d6 13 \
         04 20 a1 07 02 c8 01 01 03 d0 07 01 05 1a 2a 9e 43 00",
    );
}
#[test]
fn segment() {
    let end = PerAxis::from_slice(&[
        Knot {
            pos: 1000,
            vel: 250_000,
        },
        Knot {
            pos: -500,
            vel: -125_000,
        },
    ]);
    wire(
        3,
        Msg::Segment(Segment {
            start: 4000,
            duration: 2000,
            flags: 0,
            end,
        }),
        "07 01 03 05 1a a0 0f 01 03 d0 07 01 01 04 02 e8 03 01 04 90 d0 03 0d 0c fe ff ff b8 17 fe ff ce 51 9d d5 00",
    );
}
#[test]
fn segment_end() {
    let end = PerAxis::from_slice(&[Knot { pos: 1500, vel: 0 }]);
    wire(
        4,
        Msg::Segment(Segment {
            start: 6000,
            duration: 2000,
            flags: Segment::END,
            end,
        }),
        "07 01 04 05 12 70 17 01 03 d0 07 01 05 01 01 dc 05 01 01 01 01 01 05 af 5c 17 3d 00",
    );
}
#[test]
fn start() {
    wire(5, Msg::Start, "04 01 05 06 05 14 dd 69 c9 00");
}
#[test]
fn feed_hold() {
    wire(6, Msg::FeedHold, "04 01 06 07 05 0c 52 34 d2 00");
}
#[test]
fn resume() {
    wire(8, Msg::Resume, "04 01 08 08 05 c9 63 32 5f 00");
}
#[test]
fn feed_override() {
    wire(
        9,
        Msg::FeedOverride { permille: 500 },
        "0b 01 09 09 02 f4 01 bc 9f d5 0e 00",
    );
}
#[test]
fn abort() {
    wire(10, Msg::Abort, "04 01 0a 0a 05 25 d5 80 6e 00");
}
#[test]
fn estop() {
    wire(11, Msg::EStop, "04 01 0b 0b 05 53 8e 59 76 00");
}
#[test]
fn clear_fault() {
    wire(12, Msg::ClearFault, "04 01 0c 0c 05 11 0e 57 3c 00");
}
#[test]
fn set_param() {
    wire(
        13,
        Msg::SetParam {
            axis: 1,
            param: Param::Kp,
            value: 80.0,
        },
        "06 01 0d 0d 06 01 01 01 07 a0 42 04 8b 5b f8 00",
    );
}
#[test]
fn set_position() {
    wire(
        14,
        Msg::SetPosition(PerAxis::from_slice(&[0, -864_200])),
        "06 01 0e 0e 09 02 01 01 01 09 38 d0 f2 ff 9f ed d8 08 00",
    );
}
#[test]
fn ack() {
    wire(4, Msg::Ack, "04 01 04 81 05 af b9 69 bc 00");
}
#[test]
fn nak() {
    wire(4, Msg::Nak, "04 01 04 82 05 6c ea 44 97 00");
}
#[test]
fn identity() {
    let id = Identity {
        protocol: 1,
        max_axes: 6,
        tick_hz: 1_000_000,
        servo_period: 200,
        queue_capacity: 128,
    };
    wire(
        1,
        Msg::Identity(id),
        "0a 01 01 83 0c 01 06 40 42 0f 02 c8 01 01 02 80 05 dd ce 56 9c 00",
    );
}
#[test]
fn telemetry() {
    let axes = PerAxis::from_slice(&[
        AxisTelemetry {
            encoder: 1000,
            commanded: 1003,
            ferror: 3,
            dac: 2100,
        },
        AxisTelemetry {
            encoder: -20,
            commanded: -22,
            ferror: -2,
            dac: 2040,
        },
    ]);
    let t = Telemetry {
        clock: 123_456,
        traj_time: 4200,
        state: State::Running,
        fault: Fault::None,
        fault_axis: 0xFF,
        scale_permille: 1000,
        queue_ticks: 200_000,
        queue_len: 100,
        received: 150,
        executed: 50,
        enabled: true,
        axes,
    };
    wire(
        5,
        Msg::Telemetry(t),
        "08 01 05 84 39 40 e2 01 03 68 10 01 02 01 07 ff e8 03 40 0d 03 02 64 02 96 01 01 02 32 01 01 05 01 02 e8 03 \
         01 03 eb 03 01 02 03 01 01 15 34 08 ec ff ff ff ea ff ff ff fe ff ff ff f8 07 60 38 7a 1b 00",
    );
}
#[test]
fn rejected() {
    wire(
        6,
        Msg::Rejected {
            seq: 5,
            reason: RejectReason::Gap,
        },
        "0b 01 06 85 02 05 03 3e b0 a3 c8 00",
    );
}

/// Fault, state and reject codes are part of the wire format: pinned.
#[test]
fn codes_are_stable() {
    let faults = [
        (Fault::None, 0),
        (Fault::LinkLost, 1),
        (Fault::QueueLow, 2),
        (Fault::QueueEmpty, 3),
        (Fault::FollowingError, 4),
        (Fault::LimitSwitch, 5),
        (Fault::EStopInput, 6),
        (Fault::EStopCommand, 7),
        (Fault::DriveFault, 8),
    ];
    for (f, c) in faults {
        assert_eq!(f as u8, c);
        assert_eq!(Fault::from_code(c), Some(f));
    }
    assert_eq!(Fault::from_code(9), None);
    for c in 0..=5 {
        assert_eq!(State::from_code(c).map(|s| s as u8), Some(c));
    }
    assert_eq!(State::from_code(6), None);
    for c in 1..=7 {
        assert_eq!(RejectReason::from_code(c).map(|r| r as u8), Some(c));
    }
    for c in 0..=8 {
        assert_eq!(Param::from_code(c).map(|p| p as u8), Some(c));
    }
}

#[test]
fn rejects_wrong_version_length_and_type() {
    // Same as `identify` but version 2 (CRC recomputed by zlib.crc32 in Python).
    let mut raw = vec![2u8, 0, 1, 0];
    raw.extend_from_slice(&crc32(&raw).to_le_bytes());
    assert_eq!(decode_frame(&stuff(&raw)), Err(FrameError::Version(2)));
    let mut raw = vec![1u8, 0, 1, 1, 9];
    raw.extend_from_slice(&crc32(&raw).to_le_bytes());
    assert!(matches!(
        decode_frame(&stuff(&raw)),
        Err(FrameError::Payload(_))
    ));
    let mut raw = vec![1u8, 0, 0x40, 0];
    raw.extend_from_slice(&crc32(&raw).to_le_bytes());
    assert!(matches!(
        decode_frame(&stuff(&raw)),
        Err(FrameError::Payload(_))
    ));
    let mut raw = vec![1u8, 0, 1, 3];
    raw.extend_from_slice(&crc32(&raw).to_le_bytes());
    assert_eq!(
        decode_frame(&stuff(&raw)),
        Err(FrameError::Length {
            declared: 3,
            actual: 0
        })
    );
    assert_eq!(decode_frame(&[0x01, 0x00]), Err(FrameError::TooShort(0)));
}

/// Bitwise CRC-32/ISO-HDLC, written from its definition (a second implementation).
fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0xEDB8_8320
            } else {
                c >> 1
            };
        }
    }
    !c
}

fn stuff(raw: &[u8]) -> Vec<u8> {
    let mut out = vec![0u8; cobs::max_encoded_len(raw.len()) + 1];
    let n = cobs::encode(raw, &mut out).unwrap();
    out.truncate(n);
    out.push(0);
    out
}

#[test]
fn crc_check_value() {
    // The catalogue check value of CRC-32/ISO-HDLC over "123456789".
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
}

pub fn arb_msg() -> impl Strategy<Value = Msg> {
    let knot = (any::<i32>(), any::<i32>()).prop_map(|(pos, vel)| Knot { pos, vel });
    let cfg = (
        any::<f32>(),
        any::<f32>(),
        any::<f32>(),
        any::<f32>(),
        any::<f32>(),
        any::<u16>(),
        any::<i32>(),
        any::<i32>(),
        any::<u32>(),
        any::<u32>(),
        any::<u32>(),
    )
        .prop_filter("NaN != NaN", |t| {
            [t.0, t.1, t.2, t.3, t.4].iter().all(|v| !v.is_nan())
        })
        .prop_map(|t| AxisConfig {
            kp: t.0,
            ki: t.1,
            kvff: t.2,
            kaff: t.3,
            counts_per_volt: t.4,
            dac_mid: t.5,
            min_pos: t.6,
            max_pos: t.7,
            v_max: t.8,
            ferror_min: t.9,
            ferror_max: t.10,
        });
    let tel_axis = (any::<i32>(), any::<i32>(), any::<i32>(), any::<u16>()).prop_map(
        |(encoder, commanded, ferror, dac)| AxisTelemetry {
            encoder,
            commanded,
            ferror,
            dac,
        },
    );
    prop_oneof![
        Just(Msg::Identify),
        Just(Msg::Heartbeat),
        Just(Msg::Start),
        Just(Msg::FeedHold),
        Just(Msg::Resume),
        Just(Msg::Abort),
        Just(Msg::EStop),
        Just(Msg::ClearFault),
        Just(Msg::Ack),
        Just(Msg::Nak),
        (any::<u8>(), any::<u16>(), any::<u16>(), any::<u16>()).prop_map(
            |(axes, watchdog_ms, stop_ms, t)| {
                Msg::Configure(Config {
                    axes,
                    watchdog_ms,
                    stop_ms,
                    telemetry_every: t,
                })
            }
        ),
        (any::<u8>(), cfg).prop_map(|(axis, cfg)| Msg::ConfigureAxis { axis, cfg }),
        (
            any::<u32>(),
            any::<u32>(),
            any::<u8>(),
            prop::collection::vec(knot, 1..=6)
        )
            .prop_map(|(start, duration, flags, k)| Msg::Segment(Segment {
                start,
                duration,
                flags,
                end: PerAxis::from_slice(&k)
            })),
        any::<u16>().prop_map(|permille| Msg::FeedOverride { permille }),
        (
            any::<u8>(),
            0u8..=8,
            any::<f32>().prop_filter("NaN", |v| !v.is_nan())
        )
            .prop_map(|(axis, p, value)| {
                Msg::SetParam {
                    axis,
                    param: Param::from_code(p).unwrap(),
                    value,
                }
            }),
        prop::collection::vec(any::<i32>(), 1..=6)
            .prop_map(|p| Msg::SetPosition(PerAxis::from_slice(&p))),
        (
            any::<u8>(),
            any::<u8>(),
            any::<u32>(),
            any::<u32>(),
            any::<u16>()
        )
            .prop_map(|t| Msg::Identity(Identity {
                protocol: t.0,
                max_axes: t.1,
                tick_hz: t.2,
                servo_period: t.3,
                queue_capacity: t.4
            })),
        (
            (
                any::<u32>(),
                any::<u32>(),
                0u8..=5,
                0u8..=8,
                any::<u8>(),
                any::<u16>()
            ),
            (
                any::<u32>(),
                any::<u16>(),
                any::<u32>(),
                any::<u32>(),
                any::<bool>()
            ),
            prop::collection::vec(tel_axis, 1..=6)
        )
            .prop_map(|(a, b, ax)| Msg::Telemetry(Telemetry {
                clock: a.0,
                traj_time: a.1,
                state: State::from_code(a.2).unwrap(),
                fault: Fault::from_code(a.3).unwrap(),
                fault_axis: a.4,
                scale_permille: a.5,
                queue_ticks: b.0,
                queue_len: b.1,
                received: b.2,
                executed: b.3,
                enabled: b.4,
                axes: PerAxis::from_slice(&ax),
            })),
        (any::<u8>(), 1u8..=7).prop_map(|(seq, r)| Msg::Rejected {
            seq,
            reason: RejectReason::from_code(r).unwrap()
        }),
    ]
}

proptest! {
    #[test]
    fn round_trip(seq in any::<u8>(), msg in arb_msg()) {
        let mut buf = [0u8; MAX_FRAME];
        let frame = encode_frame(Seq(seq), &msg, &mut buf).unwrap();
        prop_assert_eq!(*frame.last().unwrap(), 0);
        prop_assert!(!frame[..frame.len() - 1].contains(&0), "COBS leaves no zero inside");
        prop_assert_eq!(decode_frame(frame), Ok((Seq(seq), msg)));
    }

    #[test]
    fn cobs_round_trip(data in prop::collection::vec(any::<u8>(), 0..600)) {
        let mut enc = vec![0u8; cobs::max_encoded_len(data.len())];
        let n = cobs::encode(&data, &mut enc).unwrap();
        prop_assert!(!enc[..n].contains(&0));
        let mut dec = vec![0u8; data.len() + 1];
        let m = cobs::decode(&enc[..n], &mut dec).unwrap();
        prop_assert_eq!(&dec[..m], &data[..]);
    }

    #[test]
    fn decode_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = decode_frame(&bytes);
    }
}

/// `docs/protocol.md` shows the same bytes as these tests.
#[test]
fn spec_shows_these_bytes() {
    let spec = include_str!("../../../docs/protocol.md");
    for hex in [
        "02 01 02 01 05 38 89 e3 80 00",
        "07 01 03 05 1a a0 0f 01 03 d0 07 01 01 04 02 e8 03 01 04 90 d0 03 0d 0c fe ff ff b8 17 fe ff ce 51 9d d5 00",
        "04 01 06 07 05 0c 52 34 d2 00",
        "0b 01 06 85 02 05 03 3e b0 a3 c8 00",
    ] {
        assert!(spec.contains(hex), "spec lacks {hex}");
    }
}
