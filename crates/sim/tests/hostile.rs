//! Hostile wire input: random (but CRC-valid) frames of every message type,
//! any sequence numbers and field values, interleaved with servo ticks and
//! an optional machine fault. The MCU never panics, and whenever its drives
//! are disabled every DAC channel is at mid-scale.

use mcu::DacCode;
use proptest::prelude::*;
use protocol::*;
use sim::{Injection, LinkFaults, Rig, SimConfig};

fn arb_msg() -> impl Strategy<Value = Msg> {
    let knot = (-2_000_000i32..2_000_000, -1_000_000i32..1_000_000)
        .prop_map(|(pos, vel)| Knot { pos, vel });
    let axis_cfg = (
        any::<f32>(),
        any::<f32>(),
        -5i32..5,
        any::<u16>(),
        any::<i32>(),
        any::<i32>(),
        any::<u32>(),
    )
        .prop_map(|(kp, ki, k, mid, lo, hi, v)| AxisConfig {
            kp,
            ki,
            kvff: k as f32,
            kaff: 0.0,
            counts_per_volt: (k as f32) * 20_000.0,
            dac_mid: mid,
            min_pos: lo,
            max_pos: hi,
            v_max: v,
            ferror_min: v / 7,
            ferror_max: v / 3,
        });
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
        (0u8..9, any::<u16>(), any::<u16>(), 0u16..200).prop_map(
            |(axes, watchdog_ms, stop_ms, telemetry_every)| {
                Msg::Configure(Config {
                    axes,
                    watchdog_ms,
                    stop_ms,
                    telemetry_every,
                })
            }
        ),
        (0u8..8, axis_cfg).prop_map(|(axis, cfg)| Msg::ConfigureAxis { axis, cfg }),
        (
            0u32..20_000,
            prop_oneof![1u32..20_000, any::<u32>()],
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
        (0u8..8, 0u8..=8, any::<f32>()).prop_map(|(axis, p, value)| Msg::SetParam {
            axis,
            param: Param::from_code(p).unwrap(),
            value
        }),
        prop::collection::vec(any::<i32>(), 1..=6)
            .prop_map(|p| Msg::SetPosition(PerAxis::from_slice(&p))),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn random_commands_never_panic_and_idle_outputs_stay_safe(
        script in prop::collection::vec((any::<u8>(), arb_msg(), 0u64..20), 1..60),
        glitch in prop::option::of(0usize..6),
        configured in any::<bool>(),
    ) {
        let cfg = SimConfig::default();
        let mut rig = Rig::new(cfg.clone(), LinkFaults::NONE, 4);
        rig.record_trace();
        let mut buf = [0u8; MAX_FRAME];
        // Half the scripts start from a valid configuration, so random
        // segments and Start really move the machine (and fault it).
        let mut prefix = Vec::new();
        if configured {
            let (c, axes) = cfg.link_config();
            prefix.push(Msg::Configure(c));
            prefix.extend(axes.iter().enumerate().map(|(i, a)| Msg::ConfigureAxis { axis: i as u8, cfg: *a }));
            let home: Vec<i32> = cfg.start_mm.iter().map(|&mm| cfg.counts(mm)).collect();
            prefix.push(Msg::SetPosition(PerAxis::from_slice(&home)));
            // A valid 160 ms start of a move, then Start: the script runs on a moving machine.
            let m = sim::trajectory::CosineMoves::new(&cfg, 50.0, 10.0);
            prefix.extend((1..=40).map(|k| {
                let mut seg = m.segment(&cfg, 4_000, k);
                seg.flags = 0;
                Msg::Segment(seg)
            }));
            prefix.push(Msg::Start);
        }
        let n = prefix.len();
        let home: Vec<i32> = cfg.start_mm.iter().map(|&mm| cfg.counts(mm)).collect();
        let mut next_start = if configured { 40 * 4_000 } else { 0 };
        let script: Vec<_> = prefix.into_iter().map(|m| (1u8, m, 1u64)).chain(script).collect();
        for (i, (seq, msg, ticks)) in script.iter().enumerate() {
            let seq = &if i < n { i as u8 } else { *seq };
            let mut msg = *msg;
            if let (true, Msg::Segment(seg)) = (configured && i >= n, &mut msg) {
                // Continue the queue near home, so segments are accepted and run.
                seg.start = next_start;
                next_start = next_start.wrapping_add(seg.duration);
                for (k, h) in seg.end.as_mut_slice().iter_mut().zip(&home) {
                    k.pos = h + k.pos % 20_000;
                    k.vel %= 100_000;
                }
            }
            let msg = &msg;
            // Mostly in-order seqs (so commands execute), sometimes anything.
            let seq = if seq % 4 == 0 { *seq } else { i as u8 };
            rig.host_write(encode_frame(Seq(seq), msg, &mut buf).unwrap());
            if glitch == Some(i % 6) && i == 10 {
                rig.inject(Injection::Stuck(i % 6, true));
            }
            for _ in 0..*ticks {
                rig.step();
            }
            let mut sink = [0u8; 4096];
            while rig.host_read(&mut sink) > 0 {}
        }
        for r in rig.trace() {
            if !r.enabled {
                prop_assert!(r.dac.iter().all(|&c| c == DacCode::MID.0), "{r:?}");
            }
        }
    }
}
