//! The plant model against its closed-form solution, and the link's
//! fault injection against its configured rates and its seed.

use mcu::{AnalogOut, DacCode, DriveEnable, Encoders};
use sim::link::{LinkFaults, Pipe};
use sim::{Rig, SimBoard, SimConfig};

#[test]
fn drive_is_a_saturating_first_order_lag() {
    let cfg = SimConfig::default();
    let mut b = SimBoard::new(&cfg);
    b.set_enabled(true);
    b.write(0, DacCode(3072)); // +5 V → 300 mm/s
    let h = 1.0 / cfg.servo_hz as f64;
    let x0 = b.axes[0].x_mm;
    for _ in 0..10 {
        // 2 ms = one lag time constant.
        let (code, en) = (b.dac[0].0, b.enabled);
        b.axes[0].step(&cfg, code, en, 0.0, h);
    }
    let v = b.axes[0].v_mm_s;
    assert!(
        (v - 300.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-9,
        "v(τ) = {v}"
    );
    // x(t) = v_c·(t − τ(1 − e^(−t/τ))) for a step from rest.
    let x = b.axes[0].x_mm - x0;
    let expect = 300.0 * (0.002 - 0.002 * (1.0 - (-1.0f64).exp()));
    assert!((x - expect).abs() < 1e-9, "x(τ) = {x} vs {expect}");
    // Code 4095 is just under +10 V; the op-amp saturates at ±10 V.
    assert!((b.axes[0].drive_volts(&cfg, 4095) - 9.995).abs() < 1e-3);
    assert_eq!(b.axes[0].drive_volts(&cfg, 0), -10.0);
    assert_eq!(b.axes[0].drive_volts(&cfg, 2048), 0.0);
}

#[test]
fn encoder_quantises_to_one_micron_and_wraps_at_16_bits() {
    let cfg = SimConfig {
        start_mm: [0.0012, -0.0004, 65.536, 0.0, 0.0, 0.0],
        ..SimConfig::default()
    };
    let mut b = SimBoard::new(&cfg);
    assert_eq!(b.read(0), 1);
    assert_eq!(b.read(1), (-1i16) as u16);
    assert_eq!(b.read(2), 0, "65 536 counts wrap the 16-bit counter");
}

#[test]
fn bit_errors_and_drops_match_their_rates_and_the_seed() {
    let frame = [0x55u8; 99].iter().copied().chain([0]).collect::<Vec<u8>>();
    let run = |seed| {
        let mut p = Pipe::new(LinkFaults::NONE.bit_error_rate(1e-3).drop(0.05), 100, seed);
        for i in 0..10_000 {
            p.write(&frame, i);
        }
        p.stats()
    };
    let s = run(5);
    assert_eq!(s, run(5), "same seed, same faults");
    assert_ne!(s, run(6));
    assert!(
        (s.dropped as f64 - 500.0).abs() < 5.0 * 500f64.sqrt(),
        "dropped {}",
        s.dropped
    );
    let bits = (s.frames - s.dropped) as f64 * 800.0;
    let expect = bits * 1e-3;
    assert!(
        (s.bits_flipped as f64 - expect).abs() < 5.0 * expect.sqrt(),
        "flipped {} of ~{expect}",
        s.bits_flipped
    );
}

#[test]
fn delays_reorder_and_disconnect_loses_everything() {
    let mut p = Pipe::new(LinkFaults::NONE, 100, 1);
    p.set_faults(LinkFaults::NONE.delay(1.0, 1_000));
    p.write(&[1, 0], 0);
    p.set_faults(LinkFaults::NONE);
    p.write(&[2, 0], 10);
    p.deliver(2_000);
    let mut buf = [0u8; 8];
    let n = p.read(&mut buf);
    assert_eq!(&buf[..n], &[2, 0, 1, 0], "the delayed frame arrives last");
    p.write(&[3, 0], 3_000);
    p.set_faults(LinkFaults {
        disconnected: true,
        ..LinkFaults::NONE
    });
    p.write(&[4, 0], 3_001);
    p.deliver(10_000);
    assert_eq!(p.read(&mut buf), 0);
}

#[test]
fn time_moves_only_when_told() {
    let mut rig = Rig::new(SimConfig::default(), LinkFaults::NONE, 1);
    assert_eq!(rig.now_us(), 0);
    rig.advance_us(150); // less than a servo period: carried over
    assert_eq!(rig.now_us(), 0);
    rig.advance_us(50);
    assert_eq!(rig.now_us(), 200);
    rig.step();
    assert_eq!(rig.now_us(), 400);
}
