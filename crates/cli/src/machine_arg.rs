//! `--machine FILE`, shared by every subcommand: the embedded default or a file, with errors
//! shown at their line and column.

use std::path::PathBuf;

use machine::{LoadError, Machine};
use miette::{LabeledSpan, MietteDiagnostic, NamedSource, Report};

/// The machine-file option.
#[derive(clap::Args, Debug, Clone)]
pub struct MachineArg {
    /// Machine file (TOML). Default: the built-in `machines/default.toml`.
    #[arg(long, value_name = "FILE")]
    pub machine: Option<PathBuf>,
}

impl MachineArg {
    /// Loads the machine, or a diagnostic pointing into the file.
    pub fn load(&self) -> miette::Result<Machine> {
        match &self.machine {
            None => Ok(machine::default_machine()),
            Some(path) => Machine::load(path).map_err(load_report),
        }
    }
}

/// A machine-file error as a diagnostic with the source line and a caret.
pub fn load_report(e: LoadError) -> Report {
    let diag = MietteDiagnostic::new(format!(
        "machine file {}:{}:{}: {}",
        e.file, e.line, e.column, e.kind
    ))
    .with_code("hexaglide::machine")
    .with_labels([LabeledSpan::at(e.span.clone(), e.kind.to_string())]);
    Report::new(diag).with_source_code(NamedSource::new(e.file.clone(), e.text.clone()))
}
