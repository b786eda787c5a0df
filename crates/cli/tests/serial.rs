//! `hexaglide run --port` over a real serial link: the simulated MCU on a pseudo-terminal
//! (`hexaglide mcu-sim --pty`), paced to the wall clock as a board on USB would be. A test
//! binary of its own, so that no sibling test competes for the CPU while it runs in real time
//! (the MCU's link watchdog stops the machine after 100 ms without the host).

mod common;

use std::process::Command;

use common::{hexaglide, num, tmp};

#[test]
fn runs_over_a_real_serial_port_to_the_simulated_mcu() {
    use std::io::BufRead;
    // The simulated MCU on a pseudo-terminal, paced to the wall clock, as a board on USB.
    let mut mcu = Command::new(env!("CARGO_BIN_EXE_hexaglide"))
        .args(["mcu-sim", "--pty", "--seconds", "60"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut path = String::new();
    std::io::BufReader::new(mcu.stdout.take().unwrap())
        .read_line(&mut path)
        .unwrap();
    let path = path.trim().to_string();
    assert!(path.starts_with("/dev/"), "{path:?}");
    let prog = tmp("serial.ngc");
    std::fs::write(
        &prog,
        "G21 G90 G54\nG0 X10 Y10 Z5\nG1 X40 F3000\nG1 Y40\nG1 X10 Y10\nM2\n",
    )
    .unwrap();
    let report = tmp("serial.json");
    let o = hexaglide(&[
        "run",
        prog.to_str().unwrap(),
        "--port",
        &path,
        "--quiet",
        "--report",
        report.to_str().unwrap(),
    ]);
    mcu.kill().ok();
    mcu.wait().ok();
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["completed"], true, "{r}");
    assert!(num(&r, "contour_error_max_um") <= 10.0, "{r}");
}
