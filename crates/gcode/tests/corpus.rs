//! Every program in the shared corpus either interprets to its end or stops
//! with a specific diagnostic (a message and a line) — never a panic, never
//! silence. Prints one row per file
//! (`cargo test -p gcode --test corpus -- --nocapture`).

mod common;

use std::panic::{AssertUnwindSafe, catch_unwind};

use gcode::{Op, Setup};

#[test]
fn every_program_interprets_or_fails_specifically() {
    let Some(corpus) = common::corpus() else {
        return;
    };
    let manifest = std::fs::read_to_string(corpus.join("MANIFEST.tsv")).expect("MANIFEST.tsv");
    let (mut ok, mut failed, mut panicked) = (0, 0, Vec::new());
    let mut reasons: std::collections::BTreeMap<String, usize> = Default::default();
    let mut table = String::new();
    for row in manifest.lines().skip(1) {
        let cols: Vec<&str> = row.split('\t').collect();
        if !matches!(cols.get(7), Some(&"program") | Some(&"test_input")) {
            continue;
        }
        let rel = cols[0];
        let path = corpus.join(rel);
        let Ok(bytes) = std::fs::read(&path) else {
            continue;
        };
        let src = String::from_utf8_lossy(&bytes).into_owned();
        let mut setup = Setup::default();
        // Tools 1-99, so tool changes are not what stops a program.
        let tools: String = (1..100).map(|n| format!("T{n} P{n} Z0 D0\n")).collect();
        setup.load_tool_table(&tools).expect("tool table");
        if let Some(dir) = path.parent() {
            setup.subroutine_path.push(dir.to_path_buf());
        }
        let result = catch_unwind(AssertUnwindSafe(|| {
            let mut ops = 0usize;
            let mut ended = false;
            for item in gcode::Interpreter::new(rel, &src, setup) {
                match item {
                    Ok(c) => {
                        ops += 1;
                        ended |= matches!(c.op, Op::ProgramEnd | Op::Finish);
                    }
                    Err(e) => return (ops, Some(e)),
                }
            }
            assert!(
                ended,
                "{rel}: stream ended without program end and without error"
            );
            (ops, None)
        }));
        match result {
            Ok((ops, None)) => {
                ok += 1;
                table.push_str(&format!("ok      {ops:>8} ops  {rel}\n"));
            }
            Ok((ops, Some(e))) => {
                failed += 1;
                assert!(e.span.line >= 1, "{rel}: error without a line: {e}");
                assert!(!e.to_string().is_empty(), "{rel}: empty error message");
                let class: String = e
                    .to_string()
                    .chars()
                    .take_while(|c| !c.is_ascii_digit() && *c != ':')
                    .collect();
                *reasons.entry(class.trim().to_owned()).or_default() += 1;
                table.push_str(&format!(
                    "error   {ops:>8} ops  {rel}:{}:{}: {e}\n",
                    e.span.line, e.span.col
                ));
            }
            Err(_) => panicked.push(rel.to_owned()),
        }
    }
    println!("{table}");
    println!("reasons:");
    for (r, n) in &reasons {
        println!("  {n:>4}  {r}");
    }
    println!(
        "corpus programs: {ok} interpreted to the end, {failed} stopped with a diagnostic, {} panicked",
        panicked.len()
    );
    assert!(panicked.is_empty(), "panics on: {panicked:?}");
    assert!(ok > 0);
}
