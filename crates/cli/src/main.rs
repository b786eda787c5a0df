//! The `hexaglide` binary: one subcommand per module under `cmd/`.
//!
//! Owns argument parsing, diagnostics (miette) and exit codes only; every
//! capability lives in a library crate. Exit codes: 0 success, 1 a check or
//! run failed, 2 bad input (malformed line, bad arguments, broken files).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;
mod machine_arg;
mod plot;
mod program_arg;
#[cfg(test)]
mod scratch;

#[derive(Parser)]
#[command(
    name = "hexaglide",
    version,
    about = "CNC controller for Hexaglide parallel-kinematic machine tools"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inverse kinematics: TCP poses (x y z a b c) on stdin → slider positions.
    Ik(cmd::ik::Args),
    /// Forward kinematics: slider positions (q1 … q6) on stdin → TCP poses.
    Fk(cmd::fk::Args),
    /// Validate a machine file and print home joints, conditioning and frame conventions.
    Machine(cmd::machine_info::Args),
    /// Preflight a G-code program: every error and every limit violated, with its line.
    Check(cmd::check::Args),
    /// Joint-space G-code for a 6-axis Cartesian controller, within a TCP tolerance.
    Convert(cmd::convert::Args),
    /// Plan a G-code program: time-optimal feed under joint and Cartesian limits, with figures.
    Plan(cmd::plan::Args),
    /// Machine a G-code program on the simulated Hexaglide (or a real one with --port).
    Run(cmd::run::Args),
    /// Machine programs on the simulator and print the README's results table.
    Results(cmd::results::Args),
    /// Interpret a G-code program and print its canonical calls as LinuxCNC's `rs274 -g` does.
    Canon(cmd::canon::Args),
    /// The browser UI: live 3D view, DRO, program, controls, jog, MDI, plots, parameters.
    Serve(cmd::serve::Args),
    /// Serve a simulated MCU on a pseudo-terminal (prints its path).
    McuSim(cmd::mcu_sim::Args),
    /// Kinematic calibration: plan measurement poses, fit the geometry, simulate measurements.
    Calibrate(cmd::calibrate::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Ik(args) => cmd::ik::run(args),
        Command::Fk(args) => cmd::fk::run(args),
        Command::Machine(args) => cmd::machine_info::run(args),
        Command::Check(args) => cmd::check::run(args),
        Command::Convert(args) => cmd::convert::run(args),
        Command::Run(args) => cmd::run::run(args),
        Command::Results(args) => cmd::results::run(args),
        Command::Plan(args) => cmd::plan::run(args),
        Command::Canon(args) => cmd::canon::run(args),
        Command::Serve(args) => cmd::serve::run(args),
        Command::McuSim(args) => cmd::mcu_sim::run(args),
        Command::Calibrate(args) => cmd::calibrate::run(args),
    };
    match result {
        Ok(code) => code,
        Err(report) => {
            eprintln!("{report:?}");
            ExitCode::from(2)
        }
    }
}
