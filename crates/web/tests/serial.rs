//! The server over a real serial link: the simulated MCU behind a pseudo-terminal, reached
//! through `serialport` as a board on USB would be, in real time. A test binary of its own, so
//! that no sibling test competes for the CPU (the MCU's link watchdog stops the machine after
//! 100 ms without the host).

mod common;

use std::sync::Arc;

use common::{idle, ok, post, wait_for};

#[test]
fn serves_a_machine_on_a_serial_port() {
    use controller::link::pty::{Pty, serve};
    use std::sync::atomic::{AtomicBool, Ordering};
    // The simulated MCU behind a pseudo-terminal: the server reaches it through `serialport`,
    // as it would a board on USB.
    let m = machine::default_machine();
    let pty = Pty::open().expect("a pseudo-terminal");
    let path = pty.path.clone();
    let stop = Arc::new(AtomicBool::new(false));
    let rig = sim::Rig::new(
        controller::hardware::sim_config(&m),
        sim::LinkFaults::NONE,
        1,
    );
    let s = stop.clone();
    let mcu = std::thread::spawn(move || serve(rig, pty, s));
    let mut opt = web::Options::new(m, "127.0.0.1:0".parse().unwrap());
    opt.port = Some(path);
    let srv = web::spawn(opt).expect("server over the serial port");
    let a = srv.addr();
    wait_for(a, 10.0, "idle", |s| s["seq"].as_u64() > Some(0) && idle(s));
    ok(&post(a, "/api/mdi", r#"{"line":"G1 X5 F3000"}"#));
    wait_for(a, 30.0, "the move over the serial link", |s| {
        idle(s) && (s["tcp"][0].as_f64().unwrap() - 5.0).abs() < 0.01
    });
    srv.stop();
    stop.store(true, Ordering::Relaxed);
    mcu.join()
        .unwrap()
        .expect("the simulated MCU served to the end");
}
