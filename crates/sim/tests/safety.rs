//! Boot, reset and every fault hold every DAC at mid-scale with the drives
//! disabled, from the tick the fault is detected on; soft faults first stop
//! on the path.

mod common;

use common::*;
use mcu::DacCode;
use protocol::{Fault, Msg, State};
use sim::{Injection, LinkFaults, Rig, SimConfig};

/// Every tick from `from` on: drives off and all six DAC channels at MID.
#[track_caller]
fn safe_from(rig: &Rig, from: usize, what: &str) {
    let trace = rig.trace();
    assert!(
        from < trace.len(),
        "{what}: nothing recorded after the fault"
    );
    for r in &trace[from..] {
        assert!(!r.enabled, "{what}: drives enabled at {} µs", r.t_us);
        assert!(
            r.dac.iter().all(|&c| c == DacCode::MID.0),
            "{what}: DAC {:?} at {} µs",
            r.dac,
            r.t_us
        );
    }
}

#[test]
fn boot_holds_mid_scale_with_drives_off() {
    let mut rig = Rig::new(SimConfig::default(), LinkFaults::NONE, 1);
    // Before the first tick: the boot routine already wrote MID to every channel.
    assert!(rig.board().dac_writes.iter().all(|&n| n >= 1));
    assert!(rig.board().dac.iter().all(|&c| c == DacCode::MID) && !rig.board().enabled);
    rig.record_trace();
    rig.advance_us(50_000);
    safe_from(&rig, 0, "boot");
    assert_eq!(rig.core().state(), State::Idle);
}

#[test]
fn reset_mid_move_holds_mid_scale() {
    let (mut rig, mut h) = running(150.0, 2.0);
    h.run(&mut rig, 300_000);
    assert!(rig.board().enabled);
    rig.reset_mcu();
    // The boot routine itself wrote the safe outputs, before any tick.
    assert!(rig.board().dac.iter().all(|&c| c == DacCode::MID) && !rig.board().enabled);
    let from = rig.trace().len();
    rig.advance_us(100_000);
    safe_from(&rig, from, "reset");
    assert_eq!(rig.core().state(), State::Idle);
}

/// Runs a move, injects `what` at 0.5 s, and returns the rig and the index of
/// the first tick the fault was latched on.
fn fault_mid_move(inject: impl FnOnce(&mut Rig, &mut Host)) -> (Rig, usize) {
    let (mut rig, mut h) = running(200.0, 3.0);
    h.run(&mut rig, 500_000);
    inject(&mut rig, &mut h);
    h.run(&mut rig, 600_000);
    let at = rig
        .trace()
        .iter()
        .position(|r| r.fault != Fault::None)
        .expect("fault latched");
    (rig, at)
}

/// A fault injection step.
type Inject = dyn FnOnce(&mut Rig, &mut Host);

#[test]
fn every_hard_fault_cuts_drives_in_the_detecting_tick() {
    let cases: [(&str, Fault, Box<Inject>); 5] = [
        (
            "drive fault",
            Fault::DriveFault,
            Box::new(|r, _| r.inject(Injection::DriveFault(2, true))),
        ),
        (
            "e-stop input",
            Fault::EStopInput,
            Box::new(|r, _| r.inject(Injection::EStop(true))),
        ),
        (
            "e-stop command",
            Fault::EStopCommand,
            Box::new(|r, h| h.send(r, Msg::EStop)),
        ),
        (
            "stuck axis",
            Fault::FollowingError,
            Box::new(|r, _| r.inject(Injection::Stuck(4, true))),
        ),
        (
            "encoder glitch",
            Fault::FollowingError,
            Box::new(|r, _| r.inject(Injection::EncoderGlitch(1, 5_000))),
        ),
    ];
    for (what, fault, inject) in cases {
        let (rig, at) = fault_mid_move(inject);
        assert_eq!(rig.trace()[at].fault, fault, "{what}");
        assert!(rig.trace()[at - 1].enabled, "{what}: was moving");
        safe_from(&rig, at, what);
        let state = if what.starts_with("e-stop") {
            State::EStop
        } else {
            State::Faulted
        };
        assert_eq!(rig.core().state(), state, "{what}");
    }
}

#[test]
fn limit_switch_is_a_hard_fault() {
    // Home axis 0 so its move runs into the −1300 mm switch: the sliders
    // really sit at −864 mm, but the MCU believes +600 mm would be fine.
    let cfg = SimConfig {
        start_mm: [-1250.0, -853.7, -783.8, 864.2, 853.7, 783.8],
        ..SimConfig::default()
    };
    let mut rig = Rig::new(cfg.clone(), LinkFaults::NONE, 2);
    rig.record_trace();
    let mut moves = sim::trajectory::CosineMoves::new(&cfg, 0.0, 2.0);
    moves.amplitude_mm[0] = -100.0; // towards and past the −1300 mm end
    let segs = moves.segments(&cfg, 4_000);
    let mut h = Host {
        seq: protocol::Seq(0),
        segs,
        next: 0,
        moves,
    };
    let (c, mut axes) = cfg.link_config();
    axes[0].min_pos = -1_400_000; // soft limit set wrongly: the switch is the last line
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
    let home: Vec<i32> = cfg.start_mm.iter().map(|&mm| cfg.counts(mm)).collect();
    h.send(
        &mut rig,
        Msg::SetPosition(protocol::PerAxis::from_slice(&home)),
    );
    h.run(&mut rig, 10_000);
    h.send(&mut rig, Msg::Start);
    h.run(&mut rig, 1_500_000);
    let at = rig
        .trace()
        .iter()
        .position(|r| r.fault != Fault::None)
        .expect("fault latched");
    assert_eq!(rig.core().fault(), (Fault::LimitSwitch, 0));
    safe_from(&rig, at, "limit switch");
    assert!(
        rig.trace()[at].plant_mm[0] <= -1300.0 + 0.2,
        "tripped at the switch"
    );
}

#[test]
fn link_loss_and_queue_low_stop_on_the_path_then_latch() {
    // Link loss: the host goes silent (no segments, no heartbeat).
    let (mut rig, mut h) = running(200.0, 3.0);
    h.run(&mut rig, 500_000);
    let silent_from = rig.trace().len();
    rig.advance_us(800_000);
    let trace = rig.trace();
    let stop = trace[silent_from..]
        .iter()
        .position(|r| r.state == State::Stopping)
        .expect("stopping")
        + silent_from;
    let at = trace
        .iter()
        .position(|r| r.fault != Fault::None)
        .expect("latched");
    assert_eq!(trace[at].fault, Fault::LinkLost);
    // The time scale ramped down while the drives stayed on, then they were cut.
    assert!(trace[stop..at].iter().all(|r| r.enabled));
    assert!(trace[at - 1].scale == 0.0 || trace[at].scale == 0.0);
    safe_from(&rig, at, "link lost");

    // Queue low: the host keeps the link alive but stops sending segments.
    let (mut rig, mut h) = running(200.0, 3.0);
    h.segs.truncate(h.next + 10);
    let last = h.segs.len() - 1;
    h.segs[last].flags = 0; // no END: the queue just runs dry
    h.run(&mut rig, 800_000);
    let at = rig
        .trace()
        .iter()
        .position(|r| r.fault != Fault::None)
        .expect("latched");
    assert_eq!(rig.trace()[at].fault, Fault::QueueLow);
    safe_from(&rig, at, "queue low");
}

#[test]
fn clear_fault_returns_to_idle_only_when_safe() {
    let (mut rig, mut h) = running(200.0, 3.0);
    h.run(&mut rig, 300_000);
    rig.inject(Injection::EStop(true));
    h.run(&mut rig, 10_000);
    h.send(&mut rig, Msg::ClearFault);
    h.run(&mut rig, 10_000);
    assert_eq!(rig.core().state(), State::EStop, "e-stop chain still open");
    rig.inject(Injection::EStop(false));
    h.run(&mut rig, 10_000);
    h.send(&mut rig, Msg::ClearFault);
    h.run(&mut rig, 10_000);
    assert_eq!(rig.core().state(), State::Idle);
    assert_eq!(rig.core().fault().0, Fault::None);
}
