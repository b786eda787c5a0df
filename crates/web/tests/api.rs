//! The JSON API and the WebSocket feed of `docs/web.md`, end to end on the simulated machine
//! (run 10× faster than real time): a program opened, checked, started, held, resumed and
//! finished; MDI and jogs, refused outside the workspace; parameters; override; e-stop and
//! reset; the WebSocket's hello, status rate and events; the Host/Origin rule; bad requests.

mod common;

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::{Ws, get, idle, ok, post, refused, request, status, wait_for, wait_fresh};
use serde_json::Value;

fn examples() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn server(scale: f64) -> web::Running {
    let mut opt = web::Options::new(machine::default_machine(), "127.0.0.1:0".parse().unwrap());
    opt.programs = Some(examples());
    opt.time_scale = scale;
    web::spawn(opt).expect("server starts")
}

/// Collects every WebSocket message in a background thread.
fn listen(addr: SocketAddr) -> Arc<Mutex<Vec<(Instant, Value)>>> {
    let mut ws = Ws::open(addr, "/api/ws", &[]).expect("WebSocket opens");
    let log = Arc::new(Mutex::new(Vec::new()));
    let l = log.clone();
    std::thread::spawn(move || {
        while let Some(m) = ws.next_text() {
            let v: Value = serde_json::from_str(&m).expect("JSON message");
            l.lock().unwrap().push((Instant::now(), v));
        }
    });
    log
}

#[test]
fn a_program_runs_with_hold_and_resume_and_the_feed_reports_it() {
    let srv = server(10.0);
    let a = srv.addr();
    let log = listen(a);
    let s = wait_for(a, 10.0, "the first sample", |s| s["seq"].as_u64() > Some(0));
    assert_eq!(s["state"], "idle");
    let home = s["tcp"].clone();

    let m = get(a, "/api/machine").json();
    assert_eq!(m["arms"].as_array().unwrap().len(), 6);
    assert_eq!(m["rails"].as_array().unwrap().len(), 3);
    let files = get(a, "/api/programs").json();
    assert!(
        files["files"]
            .as_array()
            .unwrap()
            .contains(&"circle_r100_f5000.ngc".into())
    );
    assert_eq!(get(a, "/api/program").code, 404);
    refused(&post(a, "/api/start", "{}"), 409, "no program");

    let p = post(
        a,
        "/api/program/open",
        r#"{"path":"circle_r100_f5000.ngc"}"#,
    );
    ok(&p);
    let p = p.json();
    assert!(p["toolpath"].as_array().unwrap().len() > 100);
    assert_eq!(
        p["toolpath"].as_array().unwrap().len(),
        p["rapid"].as_array().unwrap().len()
    );
    let c = post(a, "/api/check", "{}");
    ok(&c);
    assert_eq!(c.json()["ok"], true, "{}", c.body);

    ok(&post(a, "/api/start", "{}"));
    let running = wait_for(a, 10.0, "running", |s| s["state"] == "running");
    assert_eq!(running["job"]["kind"], "program");
    refused(&post(a, "/api/start", "{}"), 409, "");
    refused(&post(a, "/api/mdi", r#"{"line":"G0 X1"}"#), 409, "");
    // Wait until the tool is cutting (the circle is fed at 5000 mm/min), then hold.
    wait_for(a, 20.0, "cutting", |s| {
        s["feed_mm_min"].as_f64() > Some(3000.0)
    });
    ok(&post(a, "/api/hold", "{}"));
    let held = wait_for(a, 10.0, "standing in the hold", |s| {
        s["state"] == "holding" && s["feed_mm_min"].as_f64() < Some(1.0)
    });
    std::thread::sleep(Duration::from_millis(300));
    let still = status(a);
    for i in 0..3 {
        let d = still["tcp"][i].as_f64().unwrap() - held["tcp"][i].as_f64().unwrap();
        assert!(d.abs() < 0.005, "moved {d} mm in a hold");
    }
    ok(&post(a, "/api/resume", "{}"));
    wait_for(a, 10.0, "running again", |s| s["state"] == "running");
    let done = wait_for(a, 60.0, "the end of the program", idle);
    assert_ne!(done["tcp"], home, "the machine moved");

    std::thread::sleep(Duration::from_millis(200));
    let msgs = log.lock().unwrap().clone();
    assert_eq!(msgs[0].1["type"], "hello", "the first message is hello");
    assert_eq!(msgs[1].1["type"], "status", "then the current status");
    let events: Vec<String> = msgs
        .iter()
        .filter(|(_, m)| m["type"] == "event")
        .map(|(_, m)| m["text"].as_str().unwrap_or_default().to_string())
        .collect();
    assert!(
        events
            .iter()
            .any(|e| e.contains("circle_r100_f5000.ngc: completed")),
        "{events:?}"
    );
    assert!(events.iter().any(|e| e == "feed hold"), "{events:?}");
    // Status samples arrive at ≥ 30 Hz while the machine moves (the feed sends at 50 Hz).
    let statuses: Vec<&(Instant, Value)> =
        msgs.iter().filter(|(_, m)| m["type"] == "status").collect();
    let span = statuses.last().unwrap().0 - statuses[1].0;
    let rate = (statuses.len() - 2) as f64 / span.as_secs_f64();
    println!(
        "WebSocket status rate {rate:.1} Hz over {:.1} s",
        span.as_secs_f64()
    );
    // The figure (≥ 30 Hz in real time) is measured by the browser test and the example
    // `ws_feed`; here 6 servers share 2 cores at 10× speed, so only a floor is checked.
    assert!(rate >= 10.0, "status rate {rate:.1} Hz");
    // A reconnecting browser gets hello and the current state at once.
    let mut again = Ws::open(a, "/api/ws", &[]).unwrap();
    let hello: Value = serde_json::from_str(&again.next_text().unwrap()).unwrap();
    assert_eq!(hello["program"], "circle_r100_f5000.ngc");
    let now: Value = serde_json::from_str(&again.next_text().unwrap()).unwrap();
    assert_eq!(now["state"], "idle");
    srv.stop();
}

#[test]
fn mdi_and_jogs_move_only_inside_the_workspace() {
    let srv = server(10.0);
    let a = srv.addr();
    wait_for(a, 10.0, "idle", |s| s["seq"].as_u64() > Some(0) && idle(s));
    let r = post(a, "/api/mdi", r#"{"line":"G0 X5000"}"#);
    refused(&r, 422, "outside its travel");
    assert!(!r.json()["problems"].as_array().unwrap().is_empty());
    refused(
        &post(a, "/api/mdi", r#"{"line":"G1 X10 Q"}"#),
        422,
        "MDI refused",
    );
    refused(
        &post(a, "/api/mdi", r#"{"line":"G1 X1\nG1 X2"}"#),
        422,
        "one line",
    );

    let offset = machine::default_machine().work_offset;
    ok(&post(a, "/api/mdi", r#"{"line":"G1 X25 Y-10 Z5 F6000"}"#));
    let s = wait_for(a, 30.0, "the MDI move done", |s| {
        idle(s) && (s["tcp"][0].as_f64().unwrap() - (25.0 + offset.x)).abs() < 0.01
    });
    assert!(
        (s["tcp"][1].as_f64().unwrap() - (-10.0 + offset.y)).abs() < 0.01,
        "{s}"
    );
    assert!(
        (s["tcp"][2].as_f64().unwrap() - (5.0 + offset.z)).abs() < 0.01,
        "{s}"
    );

    // Modal words carry from one MDI line to the next, as in LinuxCNC: G91, then a move.
    let x0 = s["tcp"][0].as_f64().unwrap();
    let r = post(a, "/api/mdi", r#"{"line":"G91"}"#);
    ok(&r);
    assert!(
        r.json()["modes"].as_str().unwrap().contains("G91 "),
        "{}",
        r.body
    );
    wait_fresh(a, 30.0, "the G91 line done", idle);
    ok(&post(a, "/api/mdi", r#"{"line":"G1 X2 F3000"}"#));
    let s = wait_for(a, 30.0, "the incremental move", |s| {
        idle(s) && (s["tcp"][0].as_f64().unwrap() - (x0 + 2.0)).abs() < 0.01
    });
    let r = post(a, "/api/mdi", r#"{"line":"G90"}"#);
    ok(&r);
    assert!(
        r.json()["modes"].as_str().unwrap().contains("G90 "),
        "{}",
        r.body
    );
    wait_fresh(a, 30.0, "the G90 line done", idle);

    let z0 = s["tcp"][2].as_f64().unwrap();
    ok(&post(
        a,
        "/api/jog",
        r#"{"mode":"cartesian","axis":"z","distance":-5,"feed":1200}"#,
    ));
    let s = wait_for(a, 30.0, "the Z jog", |s| {
        idle(s) && (s["tcp"][2].as_f64().unwrap() - (z0 - 5.0)).abs() < 0.01
    });
    let q2 = s["joints"][2].as_f64().unwrap();
    ok(&post(
        a,
        "/api/jog",
        r#"{"mode":"joint","axis":3,"distance":4,"feed":1200}"#,
    ));
    let s = wait_for(a, 30.0, "the slider jog", |s| {
        idle(s) && (s["joints"][2].as_f64().unwrap() - (q2 + 4.0)).abs() < 0.01
    });
    assert!(
        (s["joints"][0].as_f64().unwrap() - status(a)["joints"][0].as_f64().unwrap()).abs() < 0.01
    );
    refused(
        &post(
            a,
            "/api/jog",
            r#"{"mode":"joint","axis":3,"distance":3000,"feed":1200}"#,
        ),
        422,
        "jog refused",
    );
    refused(
        &post(
            a,
            "/api/jog",
            r#"{"mode":"cartesian","axis":"x","distance":3000,"feed":1200}"#,
        ),
        422,
        "jog refused",
    );
    refused(
        &post(
            a,
            "/api/jog",
            r#"{"mode":"cartesian","axis":"q","distance":1}"#,
        ),
        422,
        "axis",
    );
    refused(
        &post(a, "/api/jog", r#"{"mode":"joint","axis":7,"distance":1}"#),
        422,
        "slider",
    );
    srv.stop();
}

#[test]
fn parameters_override_estop_and_reset() {
    let srv = server(10.0);
    let a = srv.addr();
    wait_for(a, 10.0, "idle", |s| s["seq"].as_u64() > Some(0) && idle(s));
    let p = get(a, "/api/params");
    ok(&p);
    let kp = p.json()["params"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == "kp")
        .unwrap()["values"][0]
        .as_f64()
        .unwrap();
    let r = post(
        a,
        "/api/params",
        &format!(r#"{{"axis":null,"name":"kp","value":{}}}"#, kp * 0.9),
    );
    ok(&r);
    let row = r.json()["params"][0].clone();
    assert!(
        (row["values"][5].as_f64().unwrap() - kp * 0.9).abs() < 1e-3,
        "{row}"
    );
    refused(
        &post(
            a,
            "/api/params",
            r#"{"axis":1,"name":"max_pos","value":99999}"#,
        ),
        422,
        "travel",
    );
    refused(
        &post(a, "/api/params", r#"{"axis":1,"name":"nope","value":1}"#),
        422,
        "no parameter",
    );
    refused(
        &post(a, "/api/params", r#"{"axis":9,"name":"kp","value":1}"#),
        422,
        "axis",
    );
    // The machine still runs with the new gains.
    ok(&post(a, "/api/mdi", r#"{"line":"G1 X5 F3000"}"#));
    wait_for(a, 30.0, "the move", |s| {
        idle(s) && s["tcp"][0].as_f64().unwrap() > 4.99
    });

    let r = post(a, "/api/override", r#"{"percent":150}"#);
    ok(&r);
    wait_for(a, 5.0, "the override shown", |s| s["override_pct"] == 150.0);
    refused(
        &post(a, "/api/override", r#"{"percent":250}"#),
        422,
        "0 … 200",
    );

    ok(&post(a, "/api/estop", "{}"));
    wait_for(a, 10.0, "e-stop", |s| s["state"] == "estop");
    refused(
        &post(a, "/api/mdi", r#"{"line":"G1 X6 F3000"}"#),
        409,
        "not standing",
    );
    refused(&post(a, "/api/hold", "{}"), 409, "no job");
    ok(&post(a, "/api/reset", "{}"));
    wait_for(a, 10.0, "idle after the reset", idle);
    ok(&post(a, "/api/mdi", r#"{"line":"G1 X6 F3000"}"#));
    wait_for(a, 30.0, "a move after the reset", |s| {
        idle(s) && s["tcp"][0].as_f64().unwrap() > 5.99
    });
    srv.stop();
}

#[test]
fn foreign_origins_hosts_and_bad_requests_are_refused() {
    let srv = server(1.0);
    let a = srv.addr();
    let r = request(
        a,
        "POST",
        "/api/estop",
        Some("{}"),
        &["Origin: http://evil.example"],
    );
    assert_eq!(r.code, 403, "{}", r.body);
    let r = request(a, "GET", "/api/status", None, &["Host: evil.example"]);
    assert_eq!(r.code, 403, "{}", r.body);
    let own = format!("Origin: http://{a}");
    let r = request(a, "GET", "/api/status", None, &[&own]);
    assert_eq!(r.code, 200, "{}", r.body);
    assert!(
        !r.head
            .to_ascii_lowercase()
            .contains("access-control-allow-origin")
    );
    assert!(
        r.head
            .to_ascii_lowercase()
            .contains("x-frame-options: deny")
    );
    assert_eq!(status(a)["state"], "idle", "the refused e-stop did nothing");

    refused(&post(a, "/api/mdi", "not json"), 400, "bad request body");
    refused(
        &post(a, "/api/program/open", r#"{"path":"../Cargo.toml"}"#),
        422,
        "not a file",
    );
    refused(
        &post(a, "/api/program/open", r#"{"path":"/etc/passwd"}"#),
        422,
        "not a file",
    );
    refused(
        &post(a, "/api/program/open", r#"{"path":"nope.ngc"}"#),
        422,
        "nope.ngc",
    );
    assert_eq!(get(a, "/api/nothing").code, 404);

    // A program with problems is refused at start with its lines.
    let r = post(
        a,
        "/api/program/upload",
        r#"{"name":"bad.ngc","text":"G21 G90\nG1 X10 F100\nG0 X4000\nM2\n"}"#,
    );
    ok(&r);
    let r = post(a, "/api/start", "{}");
    refused(&r, 422, "cannot run");
    let c = &r.json()["check"];
    assert_eq!(c["ok"], false);
    assert_eq!(c["problems"][0]["line"], 3, "{c}");

    // The page and its assets are served.
    let page = get(a, "/");
    ok(&page);
    assert!(page.head.contains("text/html"));
    assert!(page.body.contains("/ui/"));
    srv.stop();
}

#[test]
fn a_program_stop_waits_for_resume_at_its_line() {
    let srv = server(10.0);
    let a = srv.addr();
    wait_for(a, 10.0, "idle", |s| s["seq"].as_u64() > Some(0) && idle(s));
    let text = "G21 G90 G54\nG1 X10 F3000\nM0\nG1 X20\nM1\nG1 X30\nM2\n";
    let body = serde_json::json!({"name": "stops.ngc", "text": text}).to_string();
    ok(&post(a, "/api/program/upload", &body));
    ok(&post(a, "/api/optional-stop", r#"{"on":false}"#));
    ok(&post(a, "/api/start", "{}"));
    let s = wait_for(a, 20.0, "the M0", |s| s["program_stop"] == 3);
    assert_eq!(s["state"], "holding");
    assert!((s["tcp"][0].as_f64().unwrap() - 10.0).abs() < 0.01, "{s}");
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(status(a)["program_stop"], 3, "still waiting");
    ok(&post(a, "/api/resume", "{}"));
    // M1 passes with the switch off: the program runs to its end.
    let s = wait_for(a, 20.0, "the end", idle);
    assert!((s["tcp"][0].as_f64().unwrap() - 30.0).abs() < 0.01, "{s}");
    assert!(s["program_stop"].is_null());
    srv.stop();
}
