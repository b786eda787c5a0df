//! The page in a real headless browser, and the token off loopback.
//!
//! `browser_walkthrough` starts the server in-process (simulator, real time, the repository's
//! `examples/` as the programs folder) and runs `tests/browser.mjs` in Node.js with
//! playwright-core driving Debian's Chromium: load, open an example, check, start, DRO moving,
//! feed hold, resume, finish, an unreachable MDI move refused, a jog, a screenshot kept at
//! `target/web/screenshot.png`. Without node, chromium or the npm packages it prints what to
//! install and skips; under `CI` it fails instead.
//!
//! `browser_with_token` opens the page with `?token=` from a server on 127.0.0.2 that requires
//! it (assets, three.js, API and WebSocket all authorised), kept at `target/web/screenshot-token.png`.
//!
//! `token_required_off_loopback` binds 127.0.0.2 (a loopback address the server treats as not
//! loopback) with a token and checks, with hand-written HTTP/1.1, that the page, the API, a
//! command and the WebSocket upgrade are refused with 401 without it and served with it.

mod common;

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use common::request_head;

/// Debian's Chromium; `CHROMIUM=PATH` points elsewhere (tests/browser.mjs reads it too).
fn chromium() -> PathBuf {
    std::env::var_os("CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"))
}
/// The whole walk-through: ≈ 18 s of program in real time plus loading, hold, MDI, jog.
const BROWSER_TIMEOUT: Duration = Duration::from_secs(240);

fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn workspace_dir() -> PathBuf {
    manifest_dir().join("..").join("..")
}

fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) if Path::new(&d).is_absolute() => PathBuf::from(d),
        Some(d) => workspace_dir().join(d),
        None => workspace_dir().join("target"),
    }
}

/// What the browser test lacks, as install commands; empty when everything is there.
fn missing_tools() -> Vec<String> {
    let mut missing = Vec::new();
    let node = Command::new("node")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !node {
        missing.push("node (Node.js ≥ 20 with npm)".to_string());
    }
    if !chromium().exists() {
        missing.push(format!(
            "{}: apt-get install -y chromium",
            chromium().display()
        ));
    }
    if !manifest_dir()
        .join("node_modules/playwright-core/package.json")
        .exists()
    {
        missing.push(
            "crates/web/node_modules (playwright-core, three): npm ci --prefix crates/web"
                .to_string(),
        );
    }
    missing
}

/// Skips (prints a notice) when a tool is missing; panics instead when `CI` is set.
fn tools_or_skip(test: &str) -> bool {
    let missing = missing_tools();
    if missing.is_empty() {
        return true;
    }
    let msg = format!(
        "{test}: the browser test needs {} — or run `bash crates/web/ci-setup.sh` as root from the repository root",
        missing.join("; ")
    );
    if std::env::var_os("CI").is_some() {
        panic!("{msg}");
    }
    eprintln!("notice: SKIPPED {msg}");
    false
}

fn options(listen: &str) -> web::Options {
    let listen: SocketAddr = listen.parse().unwrap();
    let mut opt = web::Options::new(machine::default_machine(), listen);
    opt.programs = Some(workspace_dir().join("examples"));
    opt
}

/// One browser at a time: the walk-through's timings should not pay for another Chromium.
static BROWSER: Mutex<()> = Mutex::new(());

/// Runs `tests/browser.mjs URL SHOT [extra]` with its output in `target/web/NAME.log`; returns
/// the output, or panics with it when the script fails or overruns.
fn run_browser(name: &str, url: &str, extra: &[&str]) -> String {
    let _one = BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let out_dir = target_dir().join("web");
    std::fs::create_dir_all(&out_dir).unwrap();
    let shot = out_dir.join(format!("{name}.png"));
    let log_path = out_dir.join(format!("{name}.log"));
    let _ = std::fs::remove_file(&shot);
    println!(
        "{name}: server at {url}; browser log {}",
        log_path.display()
    );

    let log = std::fs::File::create(&log_path).unwrap();
    let start = Instant::now();
    let mut child = Command::new("node")
        .arg("tests/browser.mjs")
        .arg(url)
        .arg(&shot)
        .args(extra)
        .current_dir(manifest_dir())
        .stdin(Stdio::null())
        .stdout(log.try_clone().unwrap())
        .stderr(log)
        .spawn()
        .expect("node starts");
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > BROWSER_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let elapsed = start.elapsed();
    let output = std::fs::read_to_string(&log_path).unwrap_or_default();
    println!("{output}");
    let usable = output
        .lines()
        .find_map(|l| l.strip_prefix("PAGE_USABLE_MS="))
        .unwrap_or("?");
    println!(
        "{name}: {:.1} s, page usable after {usable} ms, screenshot {}",
        elapsed.as_secs_f64(),
        shot.display()
    );
    match status {
        None => panic!(
            "{name}: tests/browser.mjs did not finish within {} s:\n{output}",
            BROWSER_TIMEOUT.as_secs()
        ),
        Some(s) => assert!(
            s.success(),
            "{name}: tests/browser.mjs failed ({s}):\n{output}"
        ),
    }
    assert!(shot.exists(), "{name}: no screenshot at {}", shot.display());
    output
}

#[test]
fn browser_walkthrough() {
    if !tools_or_skip("browser_walkthrough") {
        return;
    }
    let server = web::spawn(options("127.0.0.1:0")).expect("server starts on 127.0.0.1:0");
    let url = server.url();
    // Stop the server whatever the browser did, then report.
    let result = std::panic::catch_unwind(|| run_browser("screenshot", &url, &[]));
    server.stop();
    if let Err(e) = result {
        std::panic::resume_unwind(e);
    }
}

/// The page opened with `?token=` from a server that requires one: the assets and three.js
/// come through the cookie, the API through the bearer header, the WebSocket with the query.
#[test]
fn browser_with_token() {
    if !tools_or_skip("browser_with_token") {
        return;
    }
    let mut opt = options("127.0.0.2:0");
    opt.token = Some("browser-token-7d2e".to_string());
    let server = web::spawn(opt).expect("server starts on 127.0.0.2:0");
    let url = server.url();
    assert!(url.contains("?token="), "url {url} carries the token");
    let result = std::panic::catch_unwind(|| run_browser("screenshot-token", &url, &["--quick"]));
    server.stop();
    if let Err(e) = result {
        std::panic::resume_unwind(e);
    }
}

#[test]
fn token_required_off_loopback() {
    const TOKEN: &str = "t0k3n-for-the-test-5f1c";
    let mut opt = options("127.0.0.2:0");
    opt.token = Some(TOKEN.to_string());
    let server = web::spawn(opt).expect("server starts on 127.0.0.2:0");
    let addr = server.addr();
    assert_eq!(addr.ip().to_string(), "127.0.0.2");
    assert_eq!(server.token(), Some(TOKEN));
    assert!(
        server.url().contains(&format!("token={TOKEN}")),
        "url {} carries the token",
        server.url()
    );

    let ws = [
        "Upgrade: websocket",
        "Connection: Upgrade",
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==",
        "Sec-WebSocket-Version: 13",
    ];
    let wrong = "Authorization: Bearer not-the-token";
    let cases: [(&str, &str, Vec<&str>); 8] = [
        ("GET", "/api/status", vec![]),
        ("GET", "/", vec![]),
        ("GET", "/ui/app.js", vec![]),
        ("POST", "/api/start", vec![]),
        ("POST", "/api/estop", vec![]),
        ("GET", "/api/ws", ws.to_vec()),
        ("GET", "/api/status", vec![wrong]),
        ("GET", "/api/status?token=not-the-token", vec![]),
    ];
    let mut failures = Vec::new();
    for (method, path, headers) in &cases {
        let (code, head) = request_head(addr, method, path, headers);
        println!("{method} {path} {headers:?} without the token → {code}");
        if code != 401 {
            failures.push(format!(
                "{method} {path} without the token: {code}, expected 401\n{head}"
            ));
        }
    }

    let bearer = format!("Authorization: Bearer {TOKEN}");
    let (code, head) = request_head(addr, "GET", "/api/status", &[&bearer]);
    println!("GET /api/status with the bearer token → {code}");
    if code != 200 {
        failures.push(format!(
            "GET /api/status with the token: {code}, expected 200\n{head}"
        ));
    }
    let (code, head) = request_head(addr, "GET", &format!("/api/status?token={TOKEN}"), &[]);
    println!("GET /api/status?token=… → {code}");
    if code != 200 {
        failures.push(format!(
            "GET /api/status?token=: {code}, expected 200\n{head}"
        ));
    }
    let mut ws_ok: Vec<&str> = ws.to_vec();
    ws_ok.push(&bearer);
    let (code, head) = request_head(addr, "GET", "/api/ws", &ws_ok);
    println!("GET /api/ws upgrade with the token → {code}");
    if code != 101 {
        failures.push(format!(
            "WebSocket upgrade with the token: {code}, expected 101\n{head}"
        ));
    }
    server.stop();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
