//! Prints the `rs274 -g` transcript of a program: `transcript [-t TOOLS] [-v VARS] [--v29] [--count [--repeat N]] FILE`.
//! A dependency-free stand-in for `hexaglide canon` when working on this crate alone.

use std::process::ExitCode;

fn main() -> ExitCode {
    let mut setup = gcode::Setup::default();
    let mut file = None;
    let mut count = false;
    let mut repeat: usize = 1;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "-t" | "-v" => {
                let Some(path) = args.next() else {
                    eprintln!("{a} needs a file");
                    return ExitCode::from(2);
                };
                let text = match std::fs::read_to_string(&path) {
                    Ok(t) => t,
                    Err(e) => {
                        eprintln!("{path}: {e}");
                        return ExitCode::from(2);
                    }
                };
                if a == "-t" {
                    if let Err(e) = setup.load_tool_table(&text) {
                        eprintln!("{path}: {e}");
                        return ExitCode::from(2);
                    }
                } else {
                    setup.var_file = Some(text);
                }
            }
            "--v29" => setup.compat = gcode::Compat::V2_9,
            "--count" => count = true,
            "--repeat" => repeat = args.next().and_then(|n| n.parse().ok()).unwrap_or(1),
            _ => file = Some(a),
        }
    }
    let Some(file) = file else {
        eprintln!("usage: transcript [-t TOOLS] [-v VARS] [--v29] FILE");
        return ExitCode::from(2);
    };
    let src = match std::fs::read(&file) {
        Ok(b) => String::from_utf8_lossy(&b).into_owned(),
        Err(e) => {
            eprintln!("{file}: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(dir) = std::path::Path::new(&file).parent() {
        setup.subroutine_path.push(dir.to_path_buf());
    }
    if count {
        // Interpretation only, for profiling: count the operations.
        let mut n = 0;
        for _ in 0..repeat {
            n = gcode::Interpreter::new(&file, &src, setup.clone())
                .take_while(Result::is_ok)
                .count();
        }
        println!("{n} operations");
        return ExitCode::SUCCESS;
    }
    let t = gcode::transcript(&file, &src, &setup);
    print!("{}", t.text);
    match t.error {
        None => ExitCode::SUCCESS,
        Some(e) => {
            eprintln!("{file}:{}:{}: {e}", e.span.line, e.span.col);
            ExitCode::from(1)
        }
    }
}
