//! `hexaglide canon FILE`: the canonical-call transcript of a G-code program,
//! exactly as LinuxCNC's stand-alone interpreter `rs274 -g` prints it.
//!
//! Owns only file reading, argument handling and diagnostics; interpretation
//! and formatting are `gcode`'s. Output is streamed line by line, so memory
//! stays flat on long programs. An interpreter error is reported with file,
//! line, column, the source line and a caret (miette), exit code 2.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use miette::{IntoDiagnostic, LabeledSpan, NamedSource, WrapErr, miette};

#[derive(clap::Args)]
pub struct Args {
    /// G-code program (RS274/NGC, LinuxCNC dialect).
    file: PathBuf,
    /// LinuxCNC tool table (`T1 P1 Z0.5 D0.125`); values in inches, as `rs274` reads them.
    #[arg(long)]
    tool_table: Option<PathBuf>,
    /// LinuxCNC parameter (var) file to start from.
    #[arg(long)]
    var_file: Option<PathBuf>,
    /// LinuxCNC INI file: `[RS274NGC] SUBROUTINE_PATH`, `INI_VARS`.
    #[arg(long)]
    ini: Option<PathBuf>,
    /// Print LinuxCNC 2.9's variant of the transcript (`START_CHANGE()`, `CHANGE_TOOL(n)`).
    #[arg(long)]
    linuxcnc_2_9: bool,
}

fn read(path: &PathBuf, what: &str) -> miette::Result<String> {
    let bytes = std::fs::read(path)
        .into_diagnostic()
        .wrap_err_with(|| format!("reading {what} {}", path.display()))?;
    // rs274 reads bytes; non-UTF-8 bytes can only sit in comments, so replace them.
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

pub fn run(args: Args) -> miette::Result<ExitCode> {
    let src = read(&args.file, "program")?;
    let mut setup = gcode::Setup::default();
    if args.linuxcnc_2_9 {
        setup.compat = gcode::Compat::V2_9;
    }
    let dir = args.file.parent().map(PathBuf::from).unwrap_or_default();
    setup.subroutine_path.push(dir.clone());
    if let Some(t) = &args.tool_table {
        let text = read(t, "tool table")?;
        setup
            .load_tool_table(&text)
            .map_err(|e| miette!("{}: {e}", t.display()))?;
    }
    if let Some(v) = &args.var_file {
        setup.var_file = Some(read(v, "var file")?);
    }
    if let Some(i) = &args.ini {
        let text = read(i, "INI file")?;
        let ini_dir = i.parent().map(PathBuf::from).unwrap_or_default();
        setup
            .load_ini(&text, &ini_dir)
            .map_err(|e| miette!("{}: {e}", i.display()))?;
    }
    let name = args.file.display().to_string();
    let mut printer = gcode::transcript::Printer::new(setup.compat);
    let ini = setup.ini_loaded;
    let mut it = gcode::Interpreter::new(&name, &src, setup);
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut line = String::new();
    let mut failure = None;
    for item in it.by_ref() {
        match item {
            Ok(op) => {
                line.clear();
                printer.line(&mut line, &op);
                out.write_all(line.as_bytes()).into_diagnostic()?;
            }
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
    }
    line.clear();
    printer.exit(&mut line, failure.is_some(), ini);
    out.write_all(line.as_bytes()).into_diagnostic()?;
    out.flush().into_diagnostic()?;
    let Some(e) = failure else {
        return Ok(ExitCode::SUCCESS);
    };
    let file = usize::from(e.span.file);
    let fname = it.file_name(file).unwrap_or(&name).to_owned();
    let text = it.file_text(file).unwrap_or(&src).to_owned();
    let label = LabeledSpan::at(e.span.start..e.span.start + e.span.len.max(1), "here");
    Err(miette!(
        labels = vec![label],
        "{fname}:{}:{}: {e}",
        e.span.line,
        e.span.col
    )
    .with_source_code(NamedSource::new(fname, text)))
}
