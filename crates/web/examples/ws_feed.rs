//! Measures the WebSocket feed against the simulated machine in real time: status samples per
//! second and their latency (browser-side receipt minus the moment the sample was taken from
//! the machine), while a program runs. The figures of issue #7 ("telemetry ≥ 30 Hz", "DRO
//! latency ≤ 100 ms").
//!
//! `cargo run --release -p web --example ws_feed [SECONDS]`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

fn main() {
    let secs: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let mut opt = web::Options::new(machine::default_machine(), "127.0.0.1:0".parse().unwrap());
    opt.programs = Some(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples"));
    let srv = web::spawn(opt).expect("server");
    let a = srv.addr();
    let r = common::post(
        a,
        "/api/program/open",
        r#"{"path":"circle_r100_f1000.ngc"}"#,
    );
    assert_eq!(r.code, 200, "{}", r.body);
    let mut ws = common::Ws::open(a, "/api/ws", &[]).expect("WebSocket");
    let r = common::post(a, "/api/start", "{}");
    assert_eq!(r.code, 200, "{}", r.body);
    let t0 = Instant::now();
    let (mut n, mut lat) = (0usize, Vec::new());
    let mut first: Option<Instant> = None;
    while t0.elapsed() < Duration::from_secs_f64(secs) {
        let Some(m) = ws.next_text() else { break };
        let now_ms = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap()
            .as_secs_f64()
            * 1000.0;
        let v: serde_json::Value = serde_json::from_str(&m).unwrap();
        if v["type"] != "status" || v["state"] != "running" {
            continue;
        }
        first.get_or_insert_with(Instant::now);
        n += 1;
        lat.push(now_ms - v["stamp_ms"].as_f64().unwrap());
    }
    let span = first.map_or(0.0, |f| f.elapsed().as_secs_f64());
    lat.sort_by(f64::total_cmp);
    let q = |p: f64| lat[((lat.len() - 1) as f64 * p).round() as usize];
    println!(
        "{n} status samples while running in {span:.1} s: {:.1} Hz; latency median {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        n as f64 / span,
        q(0.5),
        q(0.99),
        q(1.0)
    );
    srv.stop();
}
