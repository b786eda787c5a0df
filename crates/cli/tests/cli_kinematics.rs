//! `hexaglide ik`, `fk` and `machine` as a user runs them: stdin in, stdout and exit status out.

use std::io::Write;
use std::process::{Command, Output, Stdio};

fn hexaglide(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hexaglide"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    // A program that fails early (a broken machine file) exits without reading its input:
    // the pipe may then be closed under us, which is not the test's concern.
    let _ = child.stdin.take().unwrap().write_all(stdin.as_bytes());
    child.wait_with_output().unwrap()
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

const HOME_Q: &str =
    "-864.198926982 -853.725393319 -783.757453114 864.198926982 853.725393319 783.757453114";

#[test]
fn ik_of_home_is_golden() {
    let o = hexaglide(&["ik"], "# home\n\n0 0 -560 0 0 0\n");
    assert!(o.status.success());
    assert_eq!(stdout(&o), format!("{HOME_Q}\n"));
}

#[test]
fn ik_reports_the_unreachable_arm_and_goes_on() {
    let o = hexaglide(&["ik"], "0 0 -1100 0 0 0\n0 0 -560 0 0 0\n");
    assert_eq!(
        o.status.code(),
        Some(0),
        "unreachable is an answer, not an error"
    );
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines[0].starts_with("unreachable 1 "), "{out}");
    assert!(lines[0].contains("radicand"), "{out}");
    assert_eq!(lines[1], HOME_Q);
}

#[test]
fn ik_with_tool_length_lifts_the_platform() {
    // A 100 mm tool with its tip at z = −660 puts the platform at home.
    let o = hexaglide(&["ik", "--tool-length", "100"], "0 0 -660 0 0 0\n");
    assert_eq!(stdout(&o), format!("{HOME_Q}\n"));
}

#[test]
fn malformed_line_names_its_number() {
    let o = hexaglide(&["ik"], "0 0 -560 0 0 0\n\n0 0 -560 zero 0 0\n");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("line 3"), "{err}");
    assert!(err.contains("`zero`"), "{err}");
    assert_eq!(
        stdout(&o),
        format!("{HOME_Q}\n"),
        "lines before the bad one are answered"
    );
    let o = hexaglide(&["fk"], "1 2 3 4 5\n");
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn fk_inverts_ik() {
    let poses = "10 20 -500 5 -5 10\n-200 150 -650 -15 12 -19\n";
    let q = stdout(&hexaglide(&["ik", "--tool-length", "50"], poses));
    let back = stdout(&hexaglide(&["fk", "--tool-length", "50"], &q));
    for (want, got) in poses.lines().zip(back.lines()) {
        let w: Vec<f64> = want
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        let g: Vec<f64> = got.split_whitespace().map(|x| x.parse().unwrap()).collect();
        assert_eq!(g.len(), 6, "{got}");
        for (a, b) in w.iter().zip(&g) {
            assert!((a - b).abs() < 1e-8, "{want} → {got}");
        }
    }
}

#[test]
fn fk_without_solution_prints_error() {
    let o = hexaglide(&["fk"], "-4000 0 0 0 0 0\n");
    assert!(o.status.success());
    assert!(stdout(&o).starts_with("error "), "{}", stdout(&o));
}

#[test]
fn broken_machine_file_is_located() {
    let dir = std::env::temp_dir().join(format!("hexaglide-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    let text = machine::DEFAULT_TOML.replacen("arm_length = 1000.0", "arm_length = 0.0", 1);
    std::fs::write(&path, &text).unwrap();
    let line = text
        .lines()
        .position(|l| l.contains("arm_length = 0.0"))
        .unwrap()
        + 1;
    let o = hexaglide(
        &["ik", "--machine", path.to_str().unwrap()],
        "0 0 -560 0 0 0\n",
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("bad.toml:{line}:14")), "{err}");
    assert!(err.contains("arm_length"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn machine_summary_reports_conventions() {
    let o = hexaglide(&["machine"], "");
    assert!(o.status.success());
    let out = stdout(&o);
    assert!(out.contains("valid"), "{out}");
    assert!(out.contains("B2z = B3z = B5z  no"), "{out}");
    assert!(out.contains(HOME_Q), "{out}");
}
