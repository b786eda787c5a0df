//! `hexaglide check FILE`: the whole-program preflight, with each problem shown at its file,
//! line and column with the source line, a caret and what is violated. Exit 1 when anything
//! fails, 0 otherwise.

use std::process::ExitCode;

use controller::preflight::{self, Problem, ProblemKind};
use miette::{LabeledSpan, MietteDiagnostic, NamedSource, Report};

use crate::program_arg::ProgramArg;

/// Arguments of `check`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    program: ProgramArg,
}

/// A preflight problem as a diagnostic pointing into the program.
pub fn problem_report(p: &Problem, text: &str) -> Report {
    let (code, label) = match &p.kind {
        ProblemKind::Interpreter(e) => ("hexaglide::gcode", e.kind.to_string()),
        ProblemKind::Pose { violation, .. } => ("hexaglide::workspace", violation.to_string()),
    };
    let len = p.span.len.max(1);
    let diag = MietteDiagnostic::new(p.to_string())
        .with_code(code)
        .with_labels([LabeledSpan::at(p.span.start..p.span.start + len, label)]);
    let report = Report::new(diag);
    // Spans of the main program point into `text`; others into subroutine files.
    if p.span.file == 0 && p.span.start + len <= text.len() {
        report.with_source_code(NamedSource::new(p.file.clone(), text.to_string()))
    } else {
        report
    }
}

/// Runs the preflight and prints its result.
pub fn run(args: Args) -> miette::Result<ExitCode> {
    let (m, prog, setup) = args.program.load()?;
    let rep = preflight::check_machine(&m, &prog.name, &prog.text, setup);
    for p in &rep.problems {
        eprintln!("{:?}", problem_report(p, &prog.text));
    }
    if rep.more > 0 {
        eprintln!("… and {} more problems", rep.more);
    }
    if rep.ok() {
        println!(
            "{}: ok — {} operations, {} motions, {:.1} mm of path, {} poses checked",
            prog.name, rep.ops, rep.motions, rep.path_mm, rep.poses_checked
        );
        Ok(ExitCode::SUCCESS)
    } else {
        println!(
            "{}: {} problem(s); nothing will move",
            prog.name,
            rep.problems.len() + rep.more
        );
        Ok(ExitCode::from(1))
    }
}
