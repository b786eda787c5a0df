//! LinuxCNC's own interpreter tests (`TESTS.tsv` in the shared corpus, suites
//! `linuxcnc-rs274*`), run through `gcode::transcript` and compared with the
//! expected transcripts numerically (5e-5), after the same filter the upstream
//! `test.sh` applies. `bad/` cases must fail with the expected message.
//!
//! Prints a table (`cargo test -p gcode --test conformance -- --nocapture`):
//! every case is PASS, FAIL, or SKIP with its reason. Fails when fewer than 90 %
//! of the cases in scope pass. Cases whose only problem is a feature this crate
//! rejects by design (`unsupported: …`) are listed as SKIP with that message.

mod common;

use std::path::Path;

use common::{Case, awk_drop_first, compare, run};
use gcode::Compat;

enum Outcome {
    Pass,
    Fail(String),
    Skip(String),
}

/// One `rs274` command line of an invocation.
struct Cmd {
    file: String,
    tools: Option<String>,
    ini: Option<String>,
    var: Option<String>,
    merged: bool,
    awk: bool,
    sed: bool,
}

fn parse_cmd(text: &str) -> Result<Cmd, String> {
    let text = text
        .trim()
        .trim_start_matches("if ")
        .trim_start_matches("! ")
        .trim_start_matches('{')
        .trim();
    let (cmd, pipe) = text.split_once('|').map_or((text, ""), |(a, b)| (a, b));
    let toks: Vec<&str> = cmd.split_whitespace().collect();
    if toks.first() != Some(&"rs274") {
        return Err(format!("not an rs274 run: {text}"));
    }
    let mut c = Cmd {
        file: String::new(),
        tools: None,
        ini: None,
        var: None,
        merged: cmd.contains("2>&1"),
        awk: pipe.contains("awk"),
        sed: pipe.contains("sed") || text.contains("sed 's/-0"),
    };
    let mut i = 1;
    while i < toks.len() {
        match toks[i] {
            "-t" => c.tools = toks.get(i + 1).map(|s| s.to_string()),
            "-i" => c.ini = toks.get(i + 1).map(|s| s.to_string()),
            "-v" => c.var = toks.get(i + 1).map(|s| s.to_string()),
            "-n" => {
                if toks.get(i + 1) != Some(&"2") {
                    return Err("`rs274 -n 0` (carry on after errors) is not offered: an error ends the program".into());
                }
            }
            "-g" | "2>&1" => {
                i += 1;
                continue;
            }
            t if t.ends_with(".ngc") => {
                c.file = t.trim_matches('"').to_owned();
                i += 1;
                continue;
            }
            t => return Err(format!("unknown rs274 argument {t}")),
        }
        i += 2;
    }
    if c.file.is_empty() {
        return Err("no program in invocation".into());
    }
    Ok(c)
}

/// What the upstream shell pipeline would have printed for our interpreter.
fn produce(dir: &Path, cmd: &Cmd) -> (String, Option<String>) {
    let r = run(
        dir,
        &cmd.file,
        cmd.tools.as_deref(),
        cmd.ini.as_deref(),
        cmd.var.as_deref(),
        Compat::V2_10,
    );
    let failed = r.error.as_ref().map(|(m, _, _)| m.clone());
    let mut out = String::new();
    if cmd.merged {
        out.push_str("executing\n");
        let mut lines: Vec<&str> = r.stdout.lines().collect();
        let tail = lines.pop();
        for l in lines {
            out.push_str(l);
            out.push('\n');
        }
        if let Some((msg, text, _)) = &r.error {
            out.push_str(msg);
            out.push('\n');
            out.push_str(text);
            out.push('\n');
        }
        if let Some(t) = tail {
            out.push_str(t);
            out.push('\n');
        }
    } else {
        out = r.stdout;
    }
    if cmd.awk {
        out = awk_drop_first(&out);
    }
    if cmd.sed {
        out = out.replace("-0.0000", "0.0000");
    }
    (out, failed)
}

/// Cases whose expected output pins a LinuxCNC bug we do not reproduce.
const KNOWN_LINUXCNC_BUGS: &[(&str, &str)] = &[("g84/g18/", G84_BUG), ("g84/g19/", G84_BUG)];
const G84_BUG: &str = "expected output pins a LinuxCNC bug: G84 in G18/G19 feeds with its axes permuted \
     (sideways into the part); we tap along the plane normal like G81-G89";

fn linuxcnc_case(corpus: &Path, case: &Case) -> Outcome {
    let inv = &case.invocation;
    if let Some((_, why)) = KNOWN_LINUXCNC_BUGS
        .iter()
        .find(|(k, _)| case.group.contains(k))
    {
        return Outcome::Skip((*why).to_owned());
    }
    if ["echo", "${", "trim", "result &"]
        .iter()
        .any(|w| inv.contains(w))
    {
        return Outcome::Skip(
            "multi-step shell script (loops, echo, background runs): not a plain rs274 run".into(),
        );
    }
    if case.group.contains("g92-offset-persistence") {
        return Outcome::Skip(
            "needs rs274 to write the var file between runs (G92 persistence)".into(),
        );
    }
    // The upstream test runs in the directory holding `expected`.
    let first = Path::new(&case.expected[0]);
    let dir = corpus.join(first.parent().unwrap_or(Path::new("")));
    let mut ours = String::new();
    let mut unsupported = None;
    for part in inv.split(" ; ") {
        let part = part
            .trim()
            .trim_end_matches("|| exit 1")
            .trim()
            .trim_end_matches("; then")
            .trim();
        let cmd = match parse_cmd(part) {
            Ok(c) => c,
            Err(e) => return Outcome::Skip(e),
        };
        let (text, failed) = produce(&dir, &cmd);
        if let Some(m) = failed.filter(|m| m.starts_with("unsupported: ")) {
            unsupported.get_or_insert(m);
        }
        ours.push_str(&text);
    }
    let expected_path = corpus.join(&case.expected[0]);
    let expected = std::fs::read_to_string(&expected_path).unwrap_or_default();
    match compare(&ours, &expected) {
        Ok(()) => Outcome::Pass,
        Err(diff) => {
            if let Some(msg) = unsupported {
                return Outcome::Skip(msg);
            }
            Outcome::Fail(diff)
        }
    }
}

fn bad_case(corpus: &Path, case: &Case) -> Outcome {
    let path = corpus.join(&case.inputs[0]);
    let src = std::fs::read_to_string(&path).unwrap_or_default();
    let first = src.lines().next().unwrap_or("").trim();
    let want = first
        .strip_prefix(';')
        .map(str::trim)
        .unwrap_or_else(|| first.trim_start_matches('(').trim_end_matches(')'));
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default();
    let r = run(dir, name, None, None, None, Compat::V2_10);
    match r.error {
        None => Outcome::Fail("expected an error, program ran to the end".into()),
        Some((msg, _, _)) if msg.starts_with("unsupported: ") => Outcome::Skip(msg),
        Some((msg, _, line)) if msg == want && line > 1 => Outcome::Pass,
        Some((msg, _, line)) => {
            Outcome::Fail(format!("error on line {line}: {msg:?}, expected {want:?}"))
        }
    }
}

fn good_case(corpus: &Path, case: &Case) -> Outcome {
    let path = corpus.join(&case.inputs[0]);
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default();
    let r = run(dir, name, None, None, None, Compat::V2_10);
    let expected = std::fs::read_to_string(corpus.join(&case.expected[0])).unwrap_or_default();
    match compare(&r.stdout, &expected) {
        Ok(()) if r.error.is_none() => Outcome::Pass,
        Ok(()) => Outcome::Fail(format!("unexpected error {:?}", r.error)),
        Err(d) => Outcome::Fail(d),
    }
}

#[test]
fn linuxcnc_suite() {
    let Some(corpus) = common::corpus() else {
        return;
    };
    let (mut pass, mut fail, mut skip) = (0, 0, 0);
    let mut table = String::new();
    for case in common::cases(&corpus) {
        let outcome = match case.suite.as_str() {
            "linuxcnc-rs274" => linuxcnc_case(&corpus, &case),
            "linuxcnc-rs274-bad" => bad_case(&corpus, &case),
            "linuxcnc-rs274-good" => good_case(&corpus, &case),
            _ => continue, // other tools' formats: covered by the corpus sweep
        };
        let (tag, detail) = match &outcome {
            Outcome::Pass => {
                pass += 1;
                ("PASS", String::new())
            }
            Outcome::Fail(d) => {
                fail += 1;
                ("FAIL", d.clone())
            }
            Outcome::Skip(r) => {
                skip += 1;
                ("SKIP", r.clone())
            }
        };
        table.push_str(&format!(
            "{tag}  {}  {}\n",
            case.group,
            detail.replace('\n', "\n        ")
        ));
    }
    let in_scope = pass + fail;
    println!(
        "{table}\nLinuxCNC cases: {pass} passed / {in_scope} in scope ({fail} failed), {skip} skipped"
    );
    assert!(in_scope > 0, "no LinuxCNC case ran");
    assert!(
        pass * 10 >= in_scope * 9,
        "only {pass}/{in_scope} LinuxCNC cases pass (target 90 %):\n{table}"
    );
}
