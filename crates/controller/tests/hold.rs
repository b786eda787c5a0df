//! Feed hold, resume and feed override act on the MCU's own time base: the
//! joints slow down along the held path, hold with the servo active, and the
//! job still executes every segment once.

mod common;

use common::*;
use protocol::{Msg, State};
use sim::{LinkFaults, SimConfig};

#[test]
fn feed_hold_stops_on_the_path_holds_and_resumes() {
    let cfg = SimConfig::default();
    let (m, segs) = moves(&cfg, 150.0, 3.0, 1);
    let mut s = session(cfg.clone(), LinkFaults::NONE, 21);
    s.link_mut().rig_mut().record_trace();
    let t0 = s.now().0;
    let mut step = 0;
    let report = s
        .run_job(&segs, 20_000_000, |s| {
            let t = s.now().0 - t0;
            let plan = [
                (1_000_000, Msg::FeedHold),
                (1_600_000, Msg::Resume),
                (2_200_000, Msg::FeedOverride { permille: 500 }),
            ];
            if let Some((at, msg)) = plan.get(step)
                && t >= *at
            {
                s.send(*msg);
                step += 1;
            }
        })
        .expect("job completes after hold and override");
    assert_eq!(report.mcu_executed as usize, segs.len());
    let trace = s.link().rig().trace();
    let hold = trace
        .iter()
        .position(|r| r.state == State::Holding)
        .expect("held");
    let still = trace[hold..]
        .iter()
        .position(|r| r.scale == 0.0)
        .expect("came to rest")
        + hold;
    let resumed = trace[still..]
        .iter()
        .position(|r| r.state == State::Running)
        .expect("resumed")
        + still;
    // Braking takes the configured stop time (200 ms) and stays on the path.
    let brake_ms = (trace[still].t_us - trace[hold].t_us) as f64 / 1000.0;
    assert!((brake_ms - 200.0).abs() <= 5.0, "braked in {brake_ms} ms");
    let mut worst_um = 0.0f64;
    for r in &trace[hold..=still] {
        let q: Vec<f64> = r.encoder[..cfg.axes]
            .iter()
            .map(|&c| c as f64 * 1e-3)
            .collect();
        worst_um =
            worst_um.max(m.distance_to_path_mm(&q, r.traj_time as f64 * 1e-6, 0.005) * 1000.0);
    }
    assert!(
        worst_um <= 10.0,
        "left the path by {worst_um:.2} µm while braking"
    );
    // Held: drives on, commanded position frozen, measured within a few counts.
    for r in &trace[still..resumed] {
        assert!(r.enabled);
        assert_eq!(r.commanded, trace[still].commanded);
        for i in 0..cfg.axes {
            assert!(
                (r.encoder[i] - r.commanded[i]).abs() <= 3,
                "axis {i} drifts while held"
            );
        }
    }
    // Override: the time scale settles at one half.
    assert!(
        trace[resumed..].iter().any(|r| r.scale == 0.5),
        "override reached 50 %"
    );
    eprintln!(
        "hold: braked in {brake_ms} ms, worst deviation {worst_um:.2} µm; held {} ms",
        (trace[resumed].t_us - trace[still].t_us) / 1000
    );
}

#[test]
fn m0_stops_the_machine_there_until_resume_and_m1_only_with_the_switch() {
    let text = "G21 G90 G54\nG1 X10 F3000\nM0\nG1 X20\nM1\nG1 X30\nM2\n";
    let m = machine::default_machine();
    // With the optional-stop switch on: two stops, each at rest on the programmed point, held
    // until the hook resumes 0.5 s (host time) later.
    let mut stops: Vec<(u64, [i32; 6])> = Vec::new();
    let mut held_since: Option<u64> = None;
    let (_, o) = run_program(text, true, |s, mon| {
        let Some(t) = mon.last else { return };
        let now = s.now().0;
        if t.held_at_rest() {
            let since = *held_since.get_or_insert_with(|| {
                stops.push((now, std::array::from_fn(|i| t.axes.as_slice()[i].commanded)));
                now
            });
            if now - since > 500_000 {
                s.send(Msg::Resume);
            }
        } else if t.state == State::Running {
            held_since = None;
        }
    });
    assert!(o.completed, "{o:?}");
    assert_eq!(stops.len(), 2, "M0 and M1 each stop once");
    for ((_, counts), x) in stops.iter().zip([10.0, 20.0]) {
        let q = kinematics::Joints::from_fn(|i, _| counts[i] as f64 * m.encoder.resolution);
        let p = kinematics::Kinematics::forward(&m.kinematics, &q, &m.kinematics.home_pose())
            .unwrap()
            .pose;
        assert!(
            (p.pos.x - x).abs() < 0.005,
            "stopped at X{:.4}, not X{x}",
            p.pos.x
        );
    }
    // With the switch off, M1 passes; M0 still stops.
    let mut count = 0;
    let mut was_held = false;
    let (_, o) = run_program(text, false, |s, mon| {
        let Some(t) = mon.last else { return };
        let held = t.held_at_rest();
        if held && !was_held {
            count += 1;
        }
        was_held = held;
        if held {
            s.send(Msg::Resume);
        }
    });
    assert!(o.completed, "{o:?}");
    assert_eq!(count, 1, "only M0 stops");
}
