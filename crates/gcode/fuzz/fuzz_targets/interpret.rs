//! Any bytes as a program: the interpreter must end (op, error or program
//! end) without panicking, and the transcript must format whatever it gives.
//! `cargo +nightly fuzz run interpret` in `crates/gcode`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let src = String::from_utf8_lossy(data);
    let mut setup = gcode::Setup::default();
    // Endless O-word loops are valid G-code; bound them so a run always ends.
    setup.line_limit = Some(20_000);
    setup.load_tool_table("T1 P1 Z0.1 D0\nT2 P2 Z0.2 D0.25\n").expect("tool table");
    let mut printer = gcode::transcript::Printer::new(setup.compat);
    let mut out = String::new();
    for (i, item) in gcode::Interpreter::new("fuzz.ngc", &src, setup).enumerate() {
        match item {
            Ok(op) => {
                out.clear();
                printer.line(&mut out, &op);
            }
            Err(_) => break,
        }
        // Canned cycles with huge L repeat counts are bounded too.
        if i > 200_000 {
            break;
        }
    }
});
