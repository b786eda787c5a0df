//! `hexaglide mcu-sim --pty`: a simulated MCU (the real `mcu` core against
//! the machine simulator) served on a pseudo-terminal, paced to real time,
//! so any host — this program's own controller, or a terminal tool — can
//! talk to it through a real serial port. Prints the pty path on stdout.
//!
//! Owns argument handling only; the serving loop is `controller::link::pty`.

use std::io::Write;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use controller::link::pty::{Pty, serve};
use miette::{IntoDiagnostic, miette};
use sim::{LinkFaults, Rig, SimConfig};

/// Arguments of `mcu-sim`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Serve on a new pseudo-terminal (the only transport so far).
    #[arg(long)]
    pty: bool,
    /// Stop after this many seconds (default: run until killed).
    #[arg(long, value_name = "S")]
    seconds: Option<f64>,
    /// Seed of every random choice of the simulation (faults, noise).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Bit-error rate injected on the simulated link (both directions).
    #[arg(long, value_name = "P", default_value_t = 0.0)]
    fault_ber: f64,
    /// Probability of dropping a frame on the simulated link.
    #[arg(long, value_name = "P", default_value_t = 0.0)]
    fault_drop: f64,
}

/// Runs the simulated MCU until killed or `--seconds` elapse.
pub fn run(args: Args) -> miette::Result<ExitCode> {
    if !args.pty {
        return Err(miette!("nothing to serve on: pass --pty"));
    }
    let probability = |p: f64, what: &str| {
        if (0.0..=1.0).contains(&p) {
            Ok(p)
        } else {
            Err(miette!("{what} must be within 0…1, not {p}"))
        }
    };
    let faults = LinkFaults::NONE
        .bit_error_rate(probability(args.fault_ber, "--fault-ber")?)
        .drop(probability(args.fault_drop, "--fault-drop")?);
    let cfg = SimConfig::default();
    let rig = Rig::new(cfg.clone(), faults, args.seed);
    let pty = Pty::open().into_diagnostic()?;
    println!("{}", pty.path);
    eprintln!(
        "simulated MCU: {} axes, servo {} Hz, 1 tick = 1 µs; Ctrl-C stops",
        cfg.axes, cfg.servo_hz
    );
    std::io::stdout().flush().into_diagnostic()?;
    let stop = Arc::new(AtomicBool::new(false));
    if let Some(s) = args.seconds {
        if !(s.is_finite() && s >= 0.0) {
            return Err(miette!("--seconds must be a non-negative number, not {s}"));
        }
        let stop = stop.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs_f64(s));
            stop.store(true, Ordering::Relaxed);
        });
    }
    let rig = serve(rig, pty, stop).into_diagnostic()?;
    let (received, executed) = rig.core().segment_counts();
    eprintln!(
        "stopped at {:.3} s simulated: state {:?}, fault {:?}, segments received {received}, executed {executed}",
        rig.now_us() as f64 * 1e-6,
        rig.core().state(),
        rig.core().fault().0
    );
    Ok(ExitCode::SUCCESS)
}
