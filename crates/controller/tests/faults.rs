//! The closed loop under faults, through the real host session and real
//! bytes: a noisy link loses and doubles nothing, a disconnect stops on the
//! path and latches LinkLost, a stuck axis trips in one servo period, the
//! e-stop command cuts drives, a gain change mid-move does not jump.

mod common;

use common::*;
use controller::link::SessionError;
use protocol::{Fault, Msg, Param, State};
use sim::{Injection, LinkFaults, SimConfig, TickRecord};

fn running(trace: &[TickRecord]) -> Vec<&TickRecord> {
    trace.iter().filter(|r| r.state == State::Running).collect()
}

#[test]
fn noisy_link_loses_and_doubles_nothing() {
    let cfg = SimConfig::default();
    let (_, segs) = moves(&cfg, 200.0, 60.0, 15);
    let mut result = Vec::new();
    for faults in [
        LinkFaults::NONE,
        LinkFaults::NONE.bit_error_rate(1e-4).drop(0.01),
    ] {
        let mut s = session(cfg.clone(), faults, 7);
        s.link_mut().rig_mut().record_trace();
        let report = s
            .run_job(&segs, 120_000_000, |_| {})
            .expect("job completes");
        let (to_mcu, to_host) = s.link().rig().pipe_stats();
        eprintln!(
            "{faults:?}: {report:?}\n  to MCU {to_mcu:?}\n  to host {to_host:?}\n  MCU {:?}",
            s.link().rig().mcu_link_stats()
        );
        // Each segment accepted once and executed once: a lost one would
        // leave a gap, a doubled one a repeated start stamp, both refused
        // (`Rejected { Gap }` fails the job).
        assert_eq!(report.mcu_received as usize, segs.len());
        assert_eq!(report.mcu_executed as usize, segs.len());
        assert_eq!(s.stats().segments_sent as usize, segs.len());
        result.push((s.link_mut().rig_mut().trace().to_vec(), report, to_mcu));
    }
    let (clean, noisy) = (&result[0], &result[1]);
    assert!(
        noisy.2.dropped > 100 && noisy.2.bits_flipped > 100,
        "faults happened: {:?}",
        noisy.2
    );
    assert!(noisy.1.sender.retransmitted > 0);
    let (a, b) = (running(&clean.0), running(&noisy.0));
    assert_eq!(a.len(), b.len(), "same number of running ticks");
    assert!(a.len() >= 60 * 5000 - 2, "{} running ticks", a.len());
    let mut worst = 0;
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.traj_time, y.traj_time);
        for i in 0..cfg.axes {
            worst = worst.max((x.encoder[i] - y.encoder[i]).abs());
        }
    }
    eprintln!("largest encoder difference noisy vs clean: {worst} counts");
    assert!(worst <= 1, "{worst} counts");
}

#[test]
fn disconnect_stops_on_the_path_then_latches_link_lost() {
    let cfg = SimConfig::default();
    let (m, segs) = moves(&cfg, 300.0, 4.0, 1);
    let mut s = session(cfg.clone(), LinkFaults::NONE, 11);
    s.link_mut().rig_mut().record_trace();
    let cut_at = s.now().0 + 1_500_000;
    let err = s
        .run_job(&segs, 3_000_000, |s| {
            if s.now().0 >= cut_at && !s.link().rig().board().estop {
                let rig = s.link_mut().rig_mut();
                if rig.pipe_stats().0.frames > 0
                    && !matches!(rig.core().state(), State::Stopping | State::Faulted)
                {
                    rig.inject(Injection::Disconnect(true));
                }
            }
        })
        .expect_err("the job cannot finish without a link");
    // The host notices the silence itself, well after the MCU has stopped on its own.
    assert!(matches!(err, SessionError::LinkSilent { .. }), "{err}");
    let rig = s.link().rig();
    let trace = rig.trace();
    let stop = trace
        .iter()
        .position(|r| r.state == State::Stopping)
        .expect("stopped");
    let latched = trace
        .iter()
        .position(|r| r.fault != Fault::None)
        .expect("latched");
    assert_eq!(trace[latched].fault, Fault::LinkLost);
    // Stopping distance: from the time scale's ramp, at most v·T/2 (T = stop_ms).
    let t_stop = trace[stop].traj_time as f64 * 1e-6;
    let t_end = trace[latched - 1].traj_time as f64 * 1e-6;
    let stop_s = cfg.link_config().0.stop_ms as f64 / 1000.0;
    assert!(
        t_end - t_stop <= stop_s / 2.0 + 0.001,
        "ran {} s of trajectory while stopping",
        t_end - t_stop
    );
    // Every tick of the stop: measured joints on the programmed path.
    let mut worst_um = 0.0f64;
    for r in &trace[stop..latched] {
        let q: Vec<f64> = r.encoder[..cfg.axes]
            .iter()
            .map(|&c| c as f64 * 1e-3)
            .collect();
        worst_um =
            worst_um.max(m.distance_to_path_mm(&q, r.traj_time as f64 * 1e-6, 0.005) * 1000.0);
    }
    let travelled: f64 = (0..cfg.axes)
        .map(|i| (trace[latched].encoder[i] - trace[stop].encoder[i]) as f64 * 1e-3)
        .map(|d| d * d)
        .sum::<f64>()
        .sqrt();
    eprintln!(
        "stop: {:.1} ms of trajectory, {travelled:.2} mm in joint space, worst deviation from path {worst_um:.2} µm",
        (t_end - t_stop) * 1e3
    );
    assert!(worst_um <= 10.0, "left the path by {worst_um:.2} µm");
    assert!(!trace[latched].enabled);
    // Reconnected, the host reads the latched fault; it stays until cleared.
    s.link_mut().rig_mut().inject(Injection::Disconnect(false));
    let faulted = |s: &controller::link::Session<_>| {
        s.latest()
            .is_some_and(|t| t.state == State::Faulted && t.fault == Fault::LinkLost)
    };
    while !(faulted(&s) && s.settled()) {
        assert!(
            s.now().0 < cut_at + 10_000_000,
            "no fault report after reconnecting"
        );
        s.pump(1_000).expect("pump");
    }
    // Segments that were in flight at the cut arrive now and are refused.
    let refused = s.take_rejected();
    assert!(
        refused
            .iter()
            .all(|(_, r)| *r == protocol::RejectReason::WrongState),
        "{refused:?}"
    );
    s.send(Msg::ClearFault);
    s.pump_until(1_000_000, "cleared", |s| {
        s.latest()
            .is_some_and(|t| t.state == State::Idle && t.fault == Fault::None)
    })
    .expect("cleared");
}

#[test]
fn stuck_axis_trips_following_error_and_cuts_all_drives_within_one_period() {
    let cfg = SimConfig::default();
    let (m, segs) = moves(&cfg, 200.0, 3.0, 1);
    let mut s = session(cfg.clone(), LinkFaults::NONE, 5);
    s.link_mut().rig_mut().record_trace();
    let at_us = s.now().0 + 1_000_000;
    let err = s
        .run_job(&segs, 5_000_000, |s| {
            if s.now().0 >= at_us && !s.link().rig().board().axes[3].stuck {
                s.link_mut().rig_mut().inject(Injection::Stuck(3, true));
            }
        })
        .expect_err("fault");
    assert!(
        matches!(
            err,
            SessionError::Fault {
                fault: Fault::FollowingError,
                axis: 3,
                ..
            }
        ),
        "{err}"
    );
    let (_, axes) = cfg.link_config();
    let a = &axes[3];
    let trace = s.link().rig().trace();
    let k = trace
        .iter()
        .position(|r| r.fault != Fault::None)
        .expect("tripped");
    // LinuxCNC's limit at the reference speed of each tick.
    let limit = |r: &TickRecord| {
        let v = m.velocity_mm_s(3, r.traj_time as f64 * 1e-6).abs() * 1000.0;
        (a.ferror_max as f64 * v / a.v_max as f64).max(a.ferror_min as f64)
    };
    let ferr = |r: &TickRecord| (r.commanded[3] - r.encoder[3]).abs() as f64;
    assert!(
        ferr(&trace[k - 1]) <= limit(&trace[k - 1]) + 1.0,
        "not detected late"
    );
    assert!(
        trace[k - 1].enabled && !trace[k].enabled,
        "all drives cut in the detecting tick"
    );
    assert!(trace[k].dac.iter().all(|&c| c == mcu::DacCode::MID.0));
    let stuck_from = trace.iter().position(|r| r.t_us >= at_us).unwrap_or(0);
    eprintln!(
        "stuck at tick {stuck_from}, tripped at tick {k} ({} µs later) with ferror {} > limit {:.0} counts; drives off in the same tick",
        trace[k].t_us - trace[stuck_from].t_us,
        ferr(&trace[k]),
        limit(&trace[k])
    );
}

#[test]
fn estop_command_cuts_drives_and_is_reported() {
    let cfg = SimConfig::default();
    let (_, segs) = moves(&cfg, 200.0, 3.0, 1);
    let mut s = session(cfg, LinkFaults::NONE, 9);
    let at_us = s.now().0 + 800_000;
    let mut sent = false;
    let err = s
        .run_job(&segs, 5_000_000, |s| {
            if s.now().0 >= at_us && !sent {
                s.send(Msg::EStop);
                sent = true;
            }
        })
        .expect_err("e-stop");
    assert!(
        matches!(
            err,
            SessionError::Fault {
                fault: Fault::EStopCommand,
                state: State::EStop,
                ..
            }
        ),
        "{err}"
    );
    let rig = s.link().rig();
    assert!(!rig.board().enabled);
    assert!(rig.board().dac.iter().all(|&c| c == mcu::DacCode::MID));
}

#[test]
fn gain_change_mid_move_does_not_jump() {
    let cfg = SimConfig::default();
    let (_, segs) = moves(&cfg, 150.0, 2.0, 1);
    let (_, axes) = cfg.link_config();
    let mut runs = Vec::new();
    for change in [false, true] {
        let mut s = session(cfg.clone(), LinkFaults::NONE, 13);
        s.link_mut().rig_mut().record_trace();
        let at_us = s.now().0 + 1_000_000;
        let mut sent = false;
        s.run_job(&segs, 5_000_000, |s| {
            if change && !sent && s.now().0 >= at_us {
                for axis in 0..6 {
                    s.send(Msg::SetParam {
                        axis,
                        param: Param::Kp,
                        value: axes[0].kp * 1.5,
                    });
                    s.send(Msg::SetParam {
                        axis,
                        param: Param::Ki,
                        value: axes[0].ki * 1.5,
                    });
                }
                sent = true;
            }
        })
        .expect("job");
        if change {
            assert_eq!(
                s.link().rig().core().gains(0).kp,
                axes[0].kp * 1.5,
                "the new gain is in force"
            );
        }
        runs.push(
            running(s.link().rig().trace())
                .into_iter()
                .copied()
                .collect::<Vec<_>>(),
        );
    }
    // Largest tick-to-tick DAC step of any axis, with and without the change.
    let max_step = |t: &[TickRecord]| {
        t.windows(2)
            .flat_map(|w| (0..6).map(move |i| (w[1].dac[i] as i32 - w[0].dac[i] as i32).abs()))
            .max()
            .unwrap_or(0)
    };
    let (base, changed) = (max_step(&runs[0]), max_step(&runs[1]));
    let pos_diff = runs[0]
        .iter()
        .zip(&runs[1])
        .flat_map(|(a, b)| (0..6).map(move |i| (a.encoder[i] - b.encoder[i]).abs()))
        .max()
        .unwrap_or(0);
    eprintln!(
        "max DAC step per tick: {base} codes without, {changed} with the gain change; max position difference {pos_diff} counts"
    );
    assert!(
        changed <= base + 2,
        "DAC jumped: {changed} vs {base} codes per tick"
    );
    assert!(pos_diff <= 3, "position differs by {pos_diff} counts");
}

#[test]
fn duplicated_and_reordered_frames_change_nothing_and_runs_repeat_by_seed() {
    let cfg = SimConfig::default();
    let (_, segs) = moves(&cfg, 150.0, 5.0, 2);
    let faults = LinkFaults::NONE
        .duplicate(0.02)
        .delay(0.02, 3_000)
        .drop(0.01);
    let run = |faults| {
        let mut s = session(cfg.clone(), faults, 17);
        s.link_mut().rig_mut().record_trace();
        let report = s.run_job(&segs, 30_000_000, |_| {}).expect("job");
        let (to_mcu, _) = s.link().rig().pipe_stats();
        let trace = running(s.link().rig().trace())
            .into_iter()
            .copied()
            .collect::<Vec<_>>();
        (report, to_mcu, trace, s.link().rig().mcu_link_stats())
    };
    let (clean, _, clean_trace, _) = run(LinkFaults::NONE);
    let (a, pipe, a_trace, mcu) = run(faults);
    assert!(pipe.duplicated > 0 && pipe.delayed > 0, "{pipe:?}");
    assert!(mcu.duplicates > 0 && mcu.out_of_order > 0, "{mcu:?}");
    assert_eq!(
        (a.mcu_received as usize, a.mcu_executed as usize),
        (segs.len(), segs.len())
    );
    assert_eq!(clean.mcu_executed, a.mcu_executed);
    assert_eq!(a_trace.len(), clean_trace.len());
    for (x, y) in a_trace.iter().zip(&clean_trace) {
        assert_eq!((x.traj_time, &x.encoder), (y.traj_time, &y.encoder));
    }
    // Same seed, same faults: the same run, frame for frame.
    let (b, pipe_b, b_trace, _) = run(faults);
    assert_eq!((a.sender, pipe), (b.sender, pipe_b));
    assert_eq!(a_trace, b_trace);
}
