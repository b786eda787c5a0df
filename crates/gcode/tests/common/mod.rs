//! Shared by the corpus tests: locating `../shared/corpus`, reading
//! `TESTS.tsv`, running one `rs274`-style invocation, comparing transcripts.
#![allow(dead_code)] // each test binary uses a different part

use std::path::{Path, PathBuf};

use gcode::{Compat, Setup};

/// The shared corpus, or `None` (with a notice) when it is absent. Under CI
/// (`CI` set) a missing corpus is a failure, not a skip.
pub fn corpus() -> Option<PathBuf> {
    let dir = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/corpus"
    ));
    if dir.join("TESTS.tsv").is_file() {
        return Some(dir.to_path_buf());
    }
    if std::env::var_os("CI").is_some() {
        panic!("corpus not found at {} (required under CI)", dir.display());
    }
    eprintln!("notice: corpus not found at {}; skipping", dir.display());
    None
}

/// One row of `TESTS.tsv`.
#[derive(Debug, Clone)]
pub struct Case {
    pub suite: String,
    pub group: String,
    pub inputs: Vec<String>,
    pub expected: Vec<String>,
    pub aux: Vec<String>,
    pub invocation: String,
    pub filter: String,
    pub notes: String,
}

/// Splits one TSV line; fields may be `"`-quoted with `""` escapes.
fn split_tsv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    for raw in line.split('\t') {
        let f = if raw.len() >= 2 && raw.starts_with('"') && raw.ends_with('"') {
            raw[1..raw.len() - 1].replace("\"\"", "\"")
        } else {
            raw.to_owned()
        };
        out.push(f);
    }
    out
}

pub fn cases(corpus: &Path) -> Vec<Case> {
    let text = std::fs::read_to_string(corpus.join("TESTS.tsv")).expect("TESTS.tsv readable");
    let list = |s: &str| -> Vec<String> {
        s.split(',')
            .filter(|x| !x.is_empty())
            .map(str::to_owned)
            .collect()
    };
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f = split_tsv(l);
            let g = |i: usize| f.get(i).cloned().unwrap_or_default();
            Case {
                suite: g(0),
                group: g(1),
                inputs: list(&g(2)),
                expected: list(&g(3)),
                aux: list(&g(4)),
                invocation: g(5),
                filter: g(6),
                notes: g(7),
            }
        })
        .collect()
}

/// What one interpreter run printed, split like `rs274`'s streams.
pub struct Run {
    pub stdout: String,
    pub error: Option<(String, String, u32)>, // message, failing line text, line number
}

/// Runs a program the way `rs274 -g [-t T] [-i I] [-v V] FILE` would.
pub fn run(
    dir: &Path,
    file: &str,
    tools: Option<&str>,
    ini: Option<&str>,
    var: Option<&str>,
    compat: Compat,
) -> Run {
    let path = dir.join(file);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let src = String::from_utf8_lossy(&bytes).into_owned();
    let mut setup = Setup {
        compat,
        ..Setup::default()
    };
    setup.subroutine_path.push(dir.to_path_buf());
    if let Some(t) = tools {
        let text = std::fs::read_to_string(dir.join(t)).expect("tool table");
        setup.load_tool_table(&text).expect("tool table parses");
    }
    if let Some(i) = ini {
        let text = std::fs::read_to_string(dir.join(i)).expect("ini");
        setup.subroutine_path.clear();
        setup.load_ini(&text, dir).expect("ini parses");
        if setup.subroutine_path.is_empty() {
            setup.subroutine_path.push(dir.to_path_buf());
        }
    }
    if let Some(v) = var {
        setup.var_file = std::fs::read_to_string(dir.join(v)).ok();
    }
    let t = gcode::transcript(file, &src, &setup);
    let line_text = t.error_line.map(|(_, l)| l).unwrap_or_default();
    let error = t
        .error
        .map(|e| (e.kind.to_string(), line_text, e.span.line));
    Run {
        stdout: t.text,
        error,
    }
}

/// `awk '{$1=""; print}'`: drop the first field, single spaces, leading space.
pub fn awk_drop_first(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        out.push(' ');
        if fields.len() > 1 {
            out.push_str(&fields[1..].join(" "));
        }
        out.push('\n');
    }
    out
}

/// Compares two transcripts line by line, numbers within 5e-5. Returns the
/// first difference.
pub fn compare(ours: &str, expected: &str) -> Result<(), String> {
    let a: Vec<&str> = ours.lines().collect();
    let b: Vec<&str> = expected.lines().collect();
    for i in 0..a.len().max(b.len()) {
        let (x, y) = (
            a.get(i).copied().unwrap_or("<end>"),
            b.get(i).copied().unwrap_or("<end>"),
        );
        if !same_line(x, y) {
            return Err(format!("line {}:\n  ours:     {x}\n  expected: {y}", i + 1));
        }
    }
    Ok(())
}

/// Splits a line into text and numbers.
fn tokens(s: &str) -> (Vec<String>, Vec<f64>) {
    let mut text = Vec::new();
    let mut nums = Vec::new();
    let b = s.as_bytes();
    let mut cur = String::new();
    let mut i = 0;
    while i < b.len() {
        let starts_num = b[i].is_ascii_digit()
            || (b[i] == b'-'
                && b.get(i + 1).is_some_and(u8::is_ascii_digit)
                && !cur.ends_with(|c: char| c.is_ascii_alphanumeric()));
        if starts_num && !cur.ends_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
            let j = i
                + 1
                + b[i + 1..]
                    .iter()
                    .take_while(|c| c.is_ascii_digit() || **c == b'.')
                    .count();
            if let Ok(v) = s[i..j].parse::<f64>() {
                text.push(std::mem::take(&mut cur));
                nums.push(v);
                i = j;
                continue;
            }
        }
        cur.push(b[i] as char);
        i += 1;
    }
    text.push(cur);
    (text, nums)
}

pub fn same_line(a: &str, b: &str) -> bool {
    if a == b {
        return true;
    }
    let (ta, na) = tokens(a);
    let (tb, nb) = tokens(b);
    ta == tb
        && na.len() == nb.len()
        && na
            .iter()
            .zip(&nb)
            .all(|(x, y)| (x - y).abs() <= 5e-5 + 1e-9 * x.abs())
}
