//! The real serial path: a simulated MCU on a pseudo-terminal, paced to real
//! time, and the host session over `serialport` carrying a whole move.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use controller::link::pty::{Pty, serve};
use controller::link::{SerialLink, Session};
use protocol::{Msg, PerAxis, State};
use sim::trajectory::CosineMoves;
use sim::{LinkFaults, Rig, SimConfig};

#[test]
fn a_whole_move_over_a_pty() {
    let cfg = SimConfig::default();
    let pty = Pty::open().expect("pty");
    let path = pty.path.clone();
    let stop = Arc::new(AtomicBool::new(false));
    let rig = Rig::new(cfg.clone(), LinkFaults::NONE, 1);
    let server = {
        let stop = stop.clone();
        std::thread::spawn(move || serve(rig, pty, stop))
    };
    let mut s =
        Session::new(SerialLink::open(&path, 115_200).expect("open the pty as a serial port"));
    s.connect(2_000_000).expect("connect");
    let (mut mcu_cfg, axes) = cfg.link_config();
    // Both ends are threads on a shared, loaded machine: allow half a second
    // of scheduling stall before the watchdog calls the link dead.
    mcu_cfg.watchdog_ms = 500;
    s.configure(mcu_cfg, &axes, 2_000_000).expect("configure");
    let home: Vec<i32> = cfg.start_mm.iter().map(|&mm| cfg.counts(mm)).collect();
    s.send(Msg::SetPosition(PerAxis::from_slice(&home)));
    s.pump_until(1_000_000, "home", Session::settled)
        .expect("home");
    // 1 s of motion, 40 mm strokes (peak 251 mm/s, 3160 mm/s²).
    let m = CosineMoves::new(&cfg, 40.0, 1.0);
    let segs = m.segments(&cfg, 4_000);
    let report = s
        .run_job(&segs, 10_000_000, |_| {})
        .expect("job over the pty");
    stop.store(true, Ordering::Relaxed);
    let rig = server.join().expect("server thread").expect("server");
    assert_eq!(report.mcu_executed as usize, segs.len());
    assert_eq!(rig.core().state(), State::Idle);
    for i in 0..cfg.axes {
        let end = cfg.counts(m.position_mm(i, m.duration_s));
        assert!(
            (rig.core().position(i) - end).abs() <= 3,
            "axis {i}: {} vs {end}",
            rig.core().position(i)
        );
    }
    eprintln!("pty {path}: {report:?}");
}
