//! `FILE [--machine FILE] [--tool-table FILE]`, shared by the subcommands that take a program
//! (`check`, `plan`, `run`, `convert`): the program, the machine and the interpreter setup made
//! from both, with every failure a diagnostic naming the file.

use std::path::PathBuf;

use controller::program::{self, Program};
use machine::Machine;

use crate::machine_arg::MachineArg;

/// The program options.
#[derive(clap::Args, Debug)]
pub struct ProgramArg {
    /// The G-code program.
    pub file: PathBuf,
    #[command(flatten)]
    pub machine: MachineArg,
    /// Tool table (LinuxCNC format, mm). Default: the built-in `machines/tools.tbl`.
    #[arg(long, value_name = "FILE")]
    pub tool_table: Option<PathBuf>,
}

impl ProgramArg {
    /// The machine, the program and the interpreter setup (G54, tool table) for it.
    pub fn load(&self) -> miette::Result<(Machine, Program, gcode::Setup)> {
        let m = self.machine.load()?;
        let prog = Program::load(&self.file)
            .map_err(|e| miette::miette!("cannot read {}: {e}", self.file.display()))?;
        let setup = program::setup(&m, &tool_table(&self.tool_table)?)
            .map_err(|e| miette::miette!("tool table: {e}"))?;
        Ok((m, prog, setup))
    }
}

/// The tool table text: the file given, or the built-in default.
pub fn tool_table(path: &Option<PathBuf>) -> miette::Result<String> {
    match path {
        None => Ok(program::DEFAULT_TOOL_TABLE.to_string()),
        Some(p) => std::fs::read_to_string(p)
            .map_err(|e| miette::miette!("cannot read tool table {}: {e}", p.display())),
    }
}
