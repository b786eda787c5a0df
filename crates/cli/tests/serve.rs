//! `hexaglide serve` as a user starts it: it prints the URL to open, answers the API there with
//! the examples folder listed, refuses a bad `--programs`, and stops on Ctrl-C (SIGINT).

mod common;

use std::io::{BufRead, Read, Write};
use std::process::{Command, Stdio};

use common::{hexaglide, root};

fn get(addr: &str, path: &str) -> String {
    let mut s = std::net::TcpStream::connect(addr).expect("connect");
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    out
}

#[test]
fn serve_prints_its_url_answers_and_stops_on_ctrl_c() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hexaglide"))
        .current_dir(root())
        .args(["serve", "--listen", "127.0.0.1:0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("serve starts");
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line
        .trim()
        .strip_prefix("hexaglide serve: open ")
        .unwrap_or_else(|| panic!("{line:?}"));
    let addr = url
        .strip_prefix("http://")
        .and_then(|u| u.strip_suffix('/'))
        .unwrap_or_else(|| panic!("{url}"));
    let status = get(addr, "/api/status");
    assert!(status.starts_with("HTTP/1.1 200"), "{status}");
    let programs = get(addr, "/api/programs");
    assert!(programs.contains("circle_r100_f1000.ngc"), "{programs}");
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(kill.success());
    let code = child.wait().unwrap();
    assert!(code.success(), "serve ended with {code}");
}

#[test]
fn a_missing_program_folder_is_an_error() {
    let o = hexaglide(&[
        "serve",
        "--listen",
        "127.0.0.1:0",
        "--programs",
        "no/such/dir",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no/such/dir"), "{err}");
}
