//! `hexaglide convert FILE --tolerance MM [-o OUT.ngc] [--axes XYZABC|XYZUVW]`: joint-space
//! G-code for a 6-axis Cartesian controller (`controller::convert`), after the preflight.
//! Owns the arguments, the diagnostics and the summary (segments, segments per mm, deviation);
//! `--verify` reads the output back by forward kinematics and reports what it measured.
//! Exit 0 converted, 1 the program is refused (with its line), 2 bad input or options.

use std::path::PathBuf;
use std::process::ExitCode;

use controller::convert::{self, Axes, ConvertError, Options};
use controller::program::Program;
use miette::{LabeledSpan, MietteDiagnostic, NamedSource, Report};

use crate::cmd::check::problem_report;
use crate::program_arg::ProgramArg;

/// Axis words of the output.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum AxesArg {
    /// q1…q6 on X Y Z A B C.
    #[value(name = "XYZABC", alias = "xyzabc")]
    Xyzabc,
    /// q1…q6 on X Y Z U V W.
    #[value(name = "XYZUVW", alias = "xyzuvw")]
    Xyzuvw,
}

/// Arguments of `convert`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    program: ProgramArg,
    /// Largest TCP deviation from the programmed path (mm).
    #[arg(long, value_name = "MM")]
    tolerance: f64,
    /// Output file. Default: standard output.
    #[arg(short, long, value_name = "OUT.ngc")]
    output: Option<PathBuf>,
    /// Axis words carrying the six slider positions.
    #[arg(long, value_enum, default_value = "XYZABC")]
    axes: AxesArg,
    /// Lever (mm) turning an orientation error into a length checked against the tolerance.
    #[arg(long, value_name = "MM", default_value_t = 100.0)]
    angle_length: f64,
    /// Read the output back by forward kinematics (64 points per segment) and report the
    /// deviation measured; exit 1 if it exceeds the tolerance.
    #[arg(long)]
    verify: bool,
}

/// A conversion error pointing at its block in the program, when it has one.
fn convert_report(e: &ConvertError, prog: &Program) -> Report {
    let span = match e {
        ConvertError::Interpreter(g) => Some(g.span),
        ConvertError::NoFeed { span, .. }
        | ConvertError::Unreachable { span, .. }
        | ConvertError::CannotSegment { span, .. } => Some(*span),
        _ => None,
    };
    let diag = MietteDiagnostic::new(format!("{}: {e}", prog.name)).with_code("hexaglide::convert");
    match span {
        Some(s) if s.file == 0 && s.start + s.len.max(1) <= prog.text.len() => {
            let diag = diag.with_labels([LabeledSpan::at(
                s.start..s.start + s.len.max(1),
                "this block",
            )]);
            Report::new(diag)
                .with_source_code(NamedSource::new(prog.name.clone(), prog.text.clone()))
        }
        _ => Report::new(diag),
    }
}

/// Converts and prints the summary on standard error.
pub fn run(args: Args) -> miette::Result<ExitCode> {
    let (m, prog, setup) = args.program.load()?;
    let opt = Options {
        tolerance: args.tolerance,
        axes: match args.axes {
            AxesArg::Xyzabc => Axes::Xyzabc,
            AxesArg::Xyzuvw => Axes::Xyzuvw,
        },
        angle_length: args.angle_length,
        ..Options::default()
    };
    let conv = match convert::convert(&m, &prog.name, &prog.text, setup.clone(), &opt) {
        Ok(c) => c,
        Err(ConvertError::Refused(rep)) => {
            for p in &rep.problems {
                eprintln!("{:?}", problem_report(p, &prog.text));
            }
            if rep.more > 0 {
                eprintln!("… and {} more problems", rep.more);
            }
            eprintln!(
                "{}: {} problem(s); nothing converted",
                prog.name,
                rep.problems.len() + rep.more
            );
            return Ok(ExitCode::from(1));
        }
        Err(e @ ConvertError::BadOption(_)) => return Err(miette::miette!("{e}")),
        Err(e) => {
            eprintln!("{:?}", convert_report(&e, &prog));
            return Ok(ExitCode::from(1));
        }
    };
    match &args.output {
        Some(path) => std::fs::write(path, &conv.text)
            .map_err(|e| miette::miette!("cannot write {}: {e}", path.display()))?,
        None => print!("{}", conv.text),
    }
    let s = conv.stats;
    eprintln!(
        "{}: {} segments ({} rapid) over {:.1} mm of path ({:.1} mm feed), {:.3} segments/mm, \
         max deviation {:.2} µm at the check points (tolerance {} µm), fastest slider {:.1} mm/s",
        prog.name,
        s.segments,
        s.rapid_segments,
        s.feed_mm + s.rapid_mm,
        s.feed_mm,
        s.segments_per_mm(),
        s.max_deviation * 1000.0,
        opt.tolerance * 1000.0,
        s.max_joint_speed
    );
    let vmax = m.joint_limits.velocity;
    if s.max_joint_speed > vmax {
        eprintln!(
            "warning: the output asks for {:.1} mm/s of slider speed, above the {vmax:.1} mm/s \
             limit: the controller will slow down there",
            s.max_joint_speed
        );
    }
    if !args.verify {
        return Ok(ExitCode::SUCCESS);
    }
    let v = convert::verify(&m, &prog.name, &prog.text, setup, &conv.text, &opt, 64)
        .map_err(|e| miette::miette!("verify: {e}"))?;
    eprintln!(
        "verified by FK at {} points: max deviation {:.2} µm (line {}), position {:.2} µm, \
         angle {:.2} µrad; motion time {:.4} min (programmed {:.4} min)",
        v.points,
        v.max_deviation * 1000.0,
        v.worst_line,
        v.max_position * 1000.0,
        v.max_angle * 1e6,
        v.output_minutes,
        v.programmed_minutes
    );
    if v.max_deviation > opt.tolerance {
        eprintln!("deviation exceeds the tolerance");
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
