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
