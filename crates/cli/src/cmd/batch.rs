//! Line-oriented batch input shared by `ik` and `fk`: numbers separated by whitespace, blank
//! lines and `#` lines skipped, a malformed line reported with its number (exit status 2).

use std::io::{BufRead, Write};
use std::process::ExitCode;

use crate::machine_arg::MachineArg;

/// The options `ik` and `fk` share.
#[derive(clap::Args, Debug)]
pub struct KinArgs {
    #[command(flatten)]
    pub machine: MachineArg,
    /// Tool length (mm) along the platform's −z: poses are tool-tip poses.
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub tool_length: f64,
}

/// Reads `input` line by line, parses each data line into `N` numbers and writes `answer`'s
/// line for it. Stops at the first malformed line with a message on stderr and exit status 2.
pub fn run<const N: usize>(
    input: impl BufRead,
    mut out: impl Write,
    what: &str,
    mut answer: impl FnMut([f64; N]) -> String,
) -> miette::Result<ExitCode> {
    for (n, line) in input.lines().enumerate() {
        let line = line.map_err(|e| miette::miette!("reading standard input: {e}"))?;
        let text = line.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        match parse::<N>(text) {
            Ok(v) => writeln!(out, "{}", answer(v)).map_err(|e| miette::miette!("writing: {e}"))?,
            Err(why) => {
                out.flush().ok();
                eprintln!("error: line {}: {why}; expected {N} numbers: {what}", n + 1);
                return Ok(ExitCode::from(2));
            }
        }
    }
    out.flush().map_err(|e| miette::miette!("writing: {e}"))?;
    Ok(ExitCode::SUCCESS)
}

fn parse<const N: usize>(text: &str) -> Result<[f64; N], String> {
    let mut v = [0.0; N];
    let mut words = text.split_whitespace();
    for (i, slot) in v.iter_mut().enumerate() {
        let Some(w) = words.next() else {
            return Err(format!("found {i} numbers"));
        };
        *slot = match w.parse::<f64>() {
            Ok(x) if x.is_finite() => x,
            _ => return Err(format!("`{w}` is not a finite number")),
        };
    }
    if let Some(extra) = words.next() {
        return Err(format!("unexpected `{extra}` after {N} numbers"));
    }
    Ok(v)
}

/// Numbers with 9 decimals, space-separated, with −0 printed as 0.
pub fn fixed9(v: &[f64]) -> String {
    v.iter()
        .map(|x| {
            let s = format!("{x:.9}");
            if s.trim_start_matches('-')
                .bytes()
                .all(|b| b == b'0' || b == b'.')
            {
                s.trim_start_matches('-').to_string()
            } else {
                s
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_rejects() {
        assert_eq!(parse::<3>("1 -2.5\t3e2"), Ok([1.0, -2.5, 300.0]));
        assert!(parse::<3>("1 2").unwrap_err().contains("found 2"));
        assert!(parse::<3>("1 2 x").unwrap_err().contains("`x`"));
        assert!(parse::<3>("1 2 3 4").unwrap_err().contains("`4`"));
        assert!(parse::<1>("nan").is_err());
    }

    #[test]
    fn negative_zero_prints_as_zero() {
        assert_eq!(
            fixed9(&[-0.0, -1e-12, -1.5]),
            "0.000000000 0.000000000 -1.500000000"
        );
    }
}
