//! `hexaglide calibrate plan|fit|simulate`: kinematic calibration (issue 8).
//!
//! Owns the command line, the report text and the diagnostics (miette, pointing at the bad
//! line and column of a measurement file); every capability is the `calibrate` crate's.
//!
//! - `plan --poses N` writes N TCP poses (`x y z a b c L`, machine frame) that maximise the
//!   observability index O1 for the chosen model;
//! - `fit --model pose|position|constraint --measurements FILE` identifies the geometry,
//!   prints parameter changes with uncertainties and TCP errors before/after (fit and
//!   `--validation` rows), and with `-o FILE` writes the machine file with the new geometry
//!   (`Machine::toml_with_geometry`: comments and layout kept);
//! - `simulate --perturb MM --noise UM` measures a randomly perturbed machine, for demos and tests.
//!
//! Exit status: 0 success, 1 the data cannot identify the machine or the fit did not converge,
//! 2 bad input.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use calibrate::io::{ParseError, ParseErrors};
use calibrate::simulate::{Envelope, SimOptions};
use calibrate::{CalibError, Fit, Frame, Model, PlanOptions, RowErrors};
use miette::{IntoDiagnostic, LabeledSpan, MietteDiagnostic, NamedSource, Report, WrapErr, miette};

use crate::machine_arg::MachineArg;

/// Arguments of `calibrate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(clap::Subcommand, Debug)]
enum Action {
    /// Choose measurement poses inside the workspace that maximise the observability index O1.
    Plan(PlanArgs),
    /// Identify the geometry from a measurement file and write a calibrated machine file.
    Fit(FitArgs),
    /// Make a measurement file from a randomly perturbed machine (demos and tests).
    Simulate(SimArgs),
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum ModelArg {
    /// `q1 … q6 x y z a b c [L]`: full TCP pose (mm, degrees); IK residual.
    Pose,
    /// `q1 … q6 x y z [L]`: TCP position in the instrument frame; FK residual.
    Position,
    /// `q1 … q6 F [L]`: joint readings with the TCP in cup `cK` or on plane `pK`.
    Constraint,
}

impl ModelArg {
    fn model(self) -> Model {
        match self {
            ModelArg::Pose => Model::Pose,
            ModelArg::Position => Model::Position,
            ModelArg::Constraint => Model::Constraint,
        }
    }

    /// Pose data come from a machine-frame device by default, positions from a tracker.
    fn default_frame(self) -> Frame {
        match self {
            ModelArg::Pose | ModelArg::Constraint => Frame::Machine,
            ModelArg::Position => Frame::Instrument,
        }
    }
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum FrameArg {
    /// Observations already in the machine frame.
    Machine,
    /// Observations in the instrument's frame: 6 registration parameters are identified too.
    Instrument,
}

fn frame(arg: Option<FrameArg>, model: ModelArg) -> Frame {
    match arg {
        Some(FrameArg::Machine) => Frame::Machine,
        Some(FrameArg::Instrument) => Frame::Instrument,
        None => model.default_frame(),
    }
}

#[derive(clap::Args, Debug)]
struct PlanArgs {
    #[command(flatten)]
    machine: MachineArg,
    /// Number of poses to plan.
    #[arg(long, value_name = "N")]
    poses: usize,
    /// Measurement model the poses are for.
    #[arg(long, value_enum, default_value = "position")]
    model: ModelArg,
    /// Frame of the observations (default: machine for pose, instrument for position).
    #[arg(long, value_enum)]
    frame: Option<FrameArg>,
    /// Tool length (mm); give it twice (e.g. 0 and 200) to plan for two tool lengths.
    #[arg(long, value_name = "MM", default_values_t = [0.0], allow_negative_numbers = true)]
    tool_length: Vec<f64>,
    /// Random candidate poses to choose from.
    #[arg(long, value_name = "N", default_value_t = 600)]
    candidates: usize,
    /// Largest tilt of the candidates (degrees).
    #[arg(long, value_name = "DEG", default_value_t = 20.0)]
    tilt: f64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output file (default: standard output).
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
struct FitArgs {
    #[command(flatten)]
    machine: MachineArg,
    /// Measurement model.
    #[arg(long, value_enum)]
    model: ModelArg,
    /// Measurement file.
    #[arg(long, value_name = "FILE")]
    measurements: PathBuf,
    /// Further measurements of the same kind, not fitted: the validation figures.
    #[arg(long, value_name = "FILE")]
    validation: Option<PathBuf>,
    /// Frame of the observations (default: machine for pose, instrument for position).
    #[arg(long, value_enum)]
    frame: Option<FrameArg>,
    /// Tool length (mm) of rows without a tool-length column (as in `hexaglide ik`).
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    tool_length: f64,
    /// Write the calibrated machine file here.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
struct SimArgs {
    #[command(flatten)]
    machine: MachineArg,
    /// Amplitude (mm) of the uniform random error added to every one of the 42 parameters.
    #[arg(long, value_name = "MM")]
    perturb: f64,
    /// Instrument noise σ (µm) on each coordinate (6-DOF angles: σ over 200 mm).
    #[arg(long, value_name = "UM")]
    noise: f64,
    /// Encoder noise σ (µm).
    #[arg(long, value_name = "UM", default_value_t = 1.0)]
    encoder_noise: f64,
    /// Measurement model.
    #[arg(long, value_enum, default_value = "position")]
    model: ModelArg,
    /// Frame of the observations (default: machine for pose, instrument for position).
    #[arg(long, value_enum)]
    frame: Option<FrameArg>,
    /// Rows to simulate.
    #[arg(long, value_name = "N", default_value_t = 60)]
    poses: usize,
    /// Poses to measure, from `calibrate plan` (instead of random ones).
    #[arg(long, value_name = "FILE")]
    plan: Option<PathBuf>,
    /// Tool length (mm), used in turn; give it twice for two tool lengths.
    #[arg(long, value_name = "MM", default_values_t = [0.0], allow_negative_numbers = true)]
    tool_length: Vec<f64>,
    /// Constraint model: number of cups (0: use planes).
    #[arg(long, value_name = "N", default_value_t = 6)]
    cups: usize,
    /// Constraint model: number of planes when `--cups 0`.
    #[arg(long, value_name = "N", default_value_t = 3)]
    planes: usize,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Measurement file to write (default: standard output).
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Also write this many validation rows (other poses) to `--validation-output`.
    #[arg(long, value_name = "N", default_value_t = 200)]
    validation_poses: usize,
    /// File for the validation rows.
    #[arg(long, value_name = "FILE")]
    validation_output: Option<PathBuf>,
    /// Also write the true (perturbed) machine file here.
    #[arg(long, value_name = "FILE")]
    truth_output: Option<PathBuf>,
}

/// Runs `calibrate`.
pub fn run(args: Args) -> miette::Result<ExitCode> {
    match args.action {
        Action::Plan(a) => plan(a),
        Action::Fit(a) => fit(a),
        Action::Simulate(a) => simulate(a),
    }
}

fn write_out(path: Option<&Path>, text: &str) -> miette::Result<()> {
    match path {
        Some(p) => std::fs::write(p, text)
            .into_diagnostic()
            .wrap_err_with(|| format!("writing {}", p.display())),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

fn read(path: &Path) -> miette::Result<String> {
    std::fs::read_to_string(path)
        .into_diagnostic()
        .wrap_err_with(|| format!("reading {}", path.display()))
}

/// Every parse error as a diagnostic on its line; exit status 2.
fn report_parse(file: &Path, text: &str, errors: ParseErrors) -> ExitCode {
    for e in errors.0 {
        eprintln!("{:?}", parse_report(file, text, &e));
    }
    ExitCode::from(2)
}

fn parse_report(file: &Path, text: &str, e: &ParseError) -> Report {
    let name = file.display().to_string();
    let diag = MietteDiagnostic::new(format!("{name}:{}:{}: {}", e.line, e.column, e.kind))
        .with_code("hexaglide::calibrate")
        .with_labels([LabeledSpan::at(e.span.clone(), e.kind.to_string())]);
    Report::new(diag).with_source_code(NamedSource::new(name, text.to_string()))
}

/// The byte range of 1-based line `line` in `text`.
fn line_span(text: &str, line: usize) -> std::ops::Range<usize> {
    let mut start = 0;
    for (k, l) in text.split_inclusive('\n').enumerate() {
        if k + 1 == line {
            return start..start + l.trim_end().len();
        }
        start += l.len();
    }
    0..0
}

/// A calibration error; one that names a line points at it in the file.
fn calib_report(file: &Path, text: &str, e: &CalibError) -> Report {
    let line = match e {
        CalibError::Unreachable { line, .. }
        | CalibError::Fk { line, .. }
        | CalibError::MixedModels { line, .. } => Some(*line),
        _ => None,
    };
    match line {
        Some(l) if l > 0 => {
            let name = file.display().to_string();
            let diag = MietteDiagnostic::new(format!("{name}:{l}: {e}"))
                .with_code("hexaglide::calibrate")
                .with_labels([LabeledSpan::at(line_span(text, l), "this row")]);
            Report::new(diag).with_source_code(NamedSource::new(name, text.to_string()))
        }
        _ => miette!("{}: {e}", file.display()),
    }
}

fn plan(a: PlanArgs) -> miette::Result<ExitCode> {
    let m = a.machine.load()?;
    let opt = PlanOptions {
        model: a.model.model(),
        frame: frame(a.frame, a.model),
        poses: a.poses,
        candidates: a.candidates,
        tools: a.tool_length.clone(),
        envelope: Envelope {
            tilt: kinematics::units::rad(a.tilt),
            ..Envelope::calibration()
        },
        passes: 2,
        seed: a.seed,
    };
    let p = match calibrate::plan(&m.kinematics, &opt) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let id = &p.identifiability;
    let header = format!(
        "hexaglide calibrate plan: {} poses for the {} model, tool lengths {:?} mm, machine {}\n\
         {}\nO1 of random poses: {:.4}",
        p.poses.len(),
        a.model.model().name(),
        a.tool_length,
        m.file,
        id.summary(),
        p.random_o1
    );
    write_out(
        a.output.as_deref(),
        &calibrate::io::write_poses(&p.poses, &header),
    )?;
    eprintln!("{}", id.summary());
    Ok(ExitCode::SUCCESS)
}

fn fmt_errors(label: &str, e: &RowErrors) -> String {
    format!(
        "  {label:<24} {:>9.1} {:>9.1} {:>9.1}\n",
        e.mean() * 1e3,
        e.rms() * 1e3,
        e.max() * 1e3
    )
}

/// The fit report.
fn report(f: &Fit, file: &Path, validation: Option<&(RowErrors, RowErrors)>) -> String {
    let id = &f.identifiability;
    let mut s = format!(
        "calibration: {} model, {} rows from {}, {} frame\n",
        id.model,
        id.poses,
        file.display(),
        format!("{:?}", f.setup.frame).to_lowercase()
    );
    s += &format!(
        "identifiability: rank {} of {} unknowns ({} structural + {} extras); O1 {:.4}; \
         condition {:.3e}\n",
        id.rank,
        id.unknowns,
        id.unknowns - id.extras,
        id.extras,
        id.o1,
        id.condition
    );
    s += &format!(
        "  with all 42 free: rank {} of {}, {} structural parameters identifiable\n",
        id.all_free.1, id.all_free.0, id.all_free.2
    );
    if !id.held.is_empty() {
        s += &format!("  held at nominal (gauge): {}\n", id.held.join(" "));
    }
    for m in &id.gauge {
        s += &format!("  these data cannot see {}\n", m.describe());
    }
    s += &format!(
        "optimiser: Levenberg-Marquardt, {} evaluations, {}; residual RMS {:.2} → {:.2} µm\n",
        f.evaluations,
        f.termination,
        f.residual_rms.0 * 1e3,
        f.residual_rms.1 * 1e3
    );
    s += "parameter      nominal     identified       change      ±σ (mm)\n";
    for c in &f.changes {
        let sigma = c.sigma.map_or("held".to_string(), |v| format!("{v:.6}"));
        s += &format!(
            "  {:<6} {:>12.6} {:>14.6} {:>12.6} {:>12}\n",
            c.name,
            c.nominal,
            c.identified,
            c.identified - c.nominal,
            sigma
        );
    }
    s += "TCP error (µm)                  mean       rms       max\n";
    s += &fmt_errors("fit, nominal", &f.before);
    s += &fmt_errors("fit, identified", &f.after);
    if let Some((b, a)) = validation {
        s += &fmt_errors("validation, nominal", b);
        s += &fmt_errors("validation, identified", a);
    }
    s
}

fn fit(a: FitArgs) -> miette::Result<ExitCode> {
    let m = a.machine.load()?;
    let model = a.model.model();
    let text = read(&a.measurements)?;
    let rows = match calibrate::io::parse(&text, model, a.tool_length) {
        Ok(r) => r,
        Err(e) => return Ok(report_parse(&a.measurements, &text, e)),
    };
    let validation = match &a.validation {
        Some(path) => {
            let vtext = read(path)?;
            match calibrate::io::parse(&vtext, model, a.tool_length) {
                Ok(r) => Some((path.clone(), vtext, r)),
                Err(e) => return Ok(report_parse(path, &vtext, e)),
            }
        }
        None => None,
    };
    let f = match calibrate::fit(&m.kinematics, &rows, frame(a.frame, a.model)) {
        Ok(f) => f,
        Err(CalibError::Unidentifiable(id)) => {
            eprintln!("error: {}", id.summary());
            for m in &id.gauge {
                eprintln!(
                    "  with all 42 parameters free the data cannot see {}",
                    m.describe()
                );
            }
            return Ok(ExitCode::from(1));
        }
        Err(e @ CalibError::NoConvergence { .. }) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(1));
        }
        Err(e) => {
            eprintln!("{:?}", calib_report(&a.measurements, &text, &e));
            return Ok(ExitCode::from(2));
        }
    };
    let val = match &validation {
        Some((path, vtext, vrows)) => match f.validate(&m.kinematics, vrows) {
            Ok(v) => Some(v),
            Err(e) => {
                eprintln!("{:?}", calib_report(path, vtext, &e));
                return Ok(ExitCode::from(2));
            }
        },
        None => None,
    };
    print!("{}", report(&f, &a.measurements, val.as_ref()));
    if let Some(out) = &a.output {
        write_out(Some(out), &m.toml_with_geometry(&f.geometry))?;
        println!("wrote {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn simulate(a: SimArgs) -> miette::Result<ExitCode> {
    let m = a.machine.load()?;
    let planned = match &a.plan {
        Some(path) => {
            let text = read(path)?;
            let first = a.tool_length.first().copied().unwrap_or(0.0);
            match calibrate::io::parse_poses(&text, first) {
                Ok(p) => Some(p),
                Err(e) => return Ok(report_parse(path, &text, e)),
            }
        }
        None => None,
    };
    let opt = SimOptions {
        model: a.model.model(),
        frame: frame(a.frame, a.model),
        poses: planned.as_ref().map_or(a.poses, Vec::len),
        validation: a.validation_poses.max(1),
        perturb: a.perturb,
        noise: a.noise * 1e-3,
        encoder_noise: a.encoder_noise * 1e-3,
        angle_noise: None,
        tools: a.tool_length.clone(),
        cups: a.cups,
        planes: a.planes,
        envelope: Envelope::default(),
        planned,
        seed: a.seed,
    };
    let sim = match calibrate::simulate::simulate(&m.kinematics, &opt) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let header = format!(
        "hexaglide calibrate simulate: {} model, {} frame, perturbation ±{} mm on every \
         parameter, noise σ {} µm (encoders {} µm), seed {}, machine {}\n\
         columns: q1 … q6 (mm), observation, tool length (mm)",
        a.model.model().name(),
        format!("{:?}", opt.frame).to_lowercase(),
        a.perturb,
        a.noise,
        a.encoder_noise,
        a.seed,
        m.file
    );
    write_out(
        a.output.as_deref(),
        &calibrate::io::write(&sim.fit, &header),
    )?;
    if let Some(p) = &a.validation_output {
        write_out(Some(p), &calibrate::io::write(&sim.validation, &header))?;
    }
    if let Some(p) = &a.truth_output {
        write_out(Some(p), &m.toml_with_geometry(sim.truth.geometry()))?;
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct T {
        #[command(flatten)]
        args: Args,
    }

    fn run_args(argv: &[&str]) -> ExitCode {
        let t = T::try_parse_from(std::iter::once("calibrate").chain(argv.iter().copied()))
            .expect("arguments parse");
        run(t.args).expect("runs")
    }

    fn tmp(name: &str) -> crate::scratch::Scratch {
        crate::scratch::Scratch::new(name)
    }

    /// simulate → fit -o → the calibrated machine file loads and is closer to the truth.
    #[test]
    fn simulate_fit_round_trip_improves_the_machine() {
        let (meas, val, truth, out) = (
            tmp("m.tsv"),
            tmp("v.tsv"),
            tmp("truth.toml"),
            tmp("calibrated.toml"),
        );
        let s = |p: &crate::scratch::Scratch| p.display().to_string();
        let code = run_args(&[
            "simulate",
            "--perturb",
            "0.5",
            "--noise",
            "10",
            "--poses",
            "50",
            "--validation-poses",
            "40",
            "--seed",
            "3",
            "-o",
            &s(&meas),
            "--validation-output",
            &s(&val),
            "--truth-output",
            &s(&truth),
        ]);
        assert_eq!(code, ExitCode::SUCCESS);
        let code = run_args(&[
            "fit",
            "--model",
            "position",
            "--measurements",
            &s(&meas),
            "--validation",
            &s(&val),
            "-o",
            &s(&out),
        ]);
        assert_eq!(code, ExitCode::SUCCESS);
        let nominal = machine::default_machine();
        let calibrated = machine::Machine::load(&out).expect("calibrated.toml loads");
        let truth = machine::Machine::load(&truth).expect("truth loads");
        // Same structure: the file differs from the default only in geometry numbers.
        assert_eq!(calibrated.name, nominal.name);
        let rows = calibrate::io::parse(&read(&val).unwrap(), Model::Position, 0.0).unwrap();
        let poses: Vec<_> = rows
            .iter()
            .map(|r| {
                let p = truth
                    .kinematics
                    .fk(&r.q, &truth.kinematics.home_pose())
                    .unwrap();
                (p.pose, r.tool)
            })
            .collect();
        let err = |m: &machine::Machine| {
            calibrate::simulate::truth_errors(&truth.kinematics, &m.kinematics, &poses, 0.0, true)
                .unwrap()
                .tcp
        };
        let (before, after) = (err(&nominal), err(&calibrated));
        assert!(
            after.1 < before.1 / 5.0,
            "before {before:?}, after {after:?}"
        );
    }

    #[test]
    fn bad_measurement_files_name_the_line() {
        let bad = tmp("bad.tsv");
        std::fs::write(
            &bad,
            "# header\n1 2 3 4 5 6 7 8 9\n1 2 3 4 5 6 7 8\n1 2 x 4 5 6 7 8 9\n",
        )
        .unwrap();
        let text = read(&bad).unwrap();
        let e = calibrate::io::parse(&text, Model::Position, 0.0).unwrap_err();
        let shown: Vec<String> =
            e.0.iter()
                .map(|e| format!("{:?}", parse_report(&bad, &text, e)))
                .collect();
        assert!(
            shown[0].contains(":3:1:") && shown[0].contains("8 columns"),
            "{}",
            shown[0]
        );
        assert!(
            shown[1].contains(":4:5:") && shown[1].contains("`x`"),
            "{}",
            shown[1]
        );
        let code = run_args(&[
            "fit",
            "--model",
            "position",
            "--measurements",
            &bad.display().to_string(),
        ]);
        assert_eq!(code, ExitCode::from(2));
        // Too few rows for the model: a clear error, exit status 2.
        let few = tmp("few.tsv");
        std::fs::write(&few, "-864.2 -853.7 -783.8 864.2 853.7 783.8 1 2 3\n").unwrap();
        let code = run_args(&[
            "fit",
            "--model",
            "position",
            "--measurements",
            &few.display().to_string(),
        ]);
        assert_eq!(code, ExitCode::from(2));
    }
}
