//! `hexaglide serve`: the browser UI and its API (`docs/web.md`) on the simulated machine in
//! real time, or on a real MCU with `--port`. Runs until Ctrl-C, which stops a running job on
//! the path before the server exits.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::machine_arg::MachineArg;
use crate::program_arg::tool_table;

/// Arguments of `serve`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    machine: MachineArg,
    /// Serial port of a real MCU (default: the built-in simulator, in real time).
    #[arg(long, value_name = "DEV")]
    port: Option<String>,
    /// Address to listen on. Any address but 127.0.0.1 / [::1] requires a token.
    #[arg(long, value_name = "ADDR:PORT", default_value = "127.0.0.1:8080")]
    listen: SocketAddr,
    /// The access token (default off loopback: a random one, printed).
    #[arg(long, value_name = "TOKEN")]
    token: Option<String>,
    /// Folder of programs the page offers (default: `examples`, if it exists).
    #[arg(long, value_name = "DIR")]
    programs: Option<PathBuf>,
    /// Tool table (LinuxCNC format, mm). Default: the built-in `machines/tools.tbl`.
    #[arg(long, value_name = "FILE")]
    tool_table: Option<PathBuf>,
    /// Simulator speed against the wall clock.
    #[arg(long, value_name = "X", default_value_t = 1.0)]
    time_scale: f64,
}

/// Serves until Ctrl-C.
pub fn run(args: Args) -> miette::Result<ExitCode> {
    if !(args.time_scale.is_finite() && args.time_scale > 0.0) {
        miette::bail!("--time-scale {}: must be > 0", args.time_scale);
    }
    let m = args.machine.load()?;
    let mut opt = web::Options::new(m, args.listen);
    opt.port = args.port;
    opt.token = args.token;
    opt.tools = tool_table(&args.tool_table)?;
    opt.time_scale = args.time_scale;
    opt.programs = match args.programs {
        Some(dir) if !dir.is_dir() => miette::bail!("--programs {}: not a folder", dir.display()),
        Some(dir) => Some(dir),
        None => Some(PathBuf::from("examples")).filter(|d| d.is_dir()),
    };
    if !opt.vendor.join("three").is_dir() {
        eprintln!(
            "note: three.js is not installed ({}): the page works without its 3D view; run `npm ci --prefix crates/web`",
            opt.vendor.display()
        );
    }
    let running = web::spawn(opt).map_err(|e| miette::miette!("{e}"))?;
    println!("hexaglide serve: open {}", running.url());
    let (tx, rx) = std::sync::mpsc::channel();
    ctrlc::set_handler(move || {
        let _ = tx.send(());
    })
    .map_err(|e| miette::miette!("installing the Ctrl-C handler: {e}"))?;
    let _ = rx.recv();
    eprintln!("stopping (a running job stops on the path)");
    running.stop();
    Ok(ExitCode::SUCCESS)
}
