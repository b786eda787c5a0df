//! Test helpers: hand-written HTTP/1.1 requests and a minimal WebSocket reader, so the tests
//! see exactly what crosses the wire (no client library between them and the server).

#![allow(dead_code)]

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use serde_json::Value;

/// An answer: status code, head, body.
pub struct Answer {
    /// Status code.
    pub code: u16,
    /// Status line and headers.
    pub head: String,
    /// Body (de-chunked).
    pub body: String,
}

impl Answer {
    /// The body as JSON (panics with the body if it is not).
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {} {}", self.code, self.body))
    }
}

/// Connects and writes one request: `Host` naming `addr` unless `extra` has one, the `extra`
/// header lines, a JSON body for POST, and `Connection: close` unless `extra` has a
/// `Connection` header (an upgrade).
fn send(
    addr: SocketAddr,
    method: &str,
    path: &str,
    body: Option<&str>,
    extra: &[&str],
) -> std::io::Result<TcpStream> {
    let mut s = TcpStream::connect(addr)?;
    s.set_read_timeout(Some(Duration::from_secs(20)))?;
    let has = |name: &str| {
        extra
            .iter()
            .any(|h| h.to_ascii_lowercase().starts_with(name))
    };
    let mut req = format!("{method} {path} HTTP/1.1\r\n");
    if !has("host:") {
        req += &format!("Host: {addr}\r\n");
    }
    for h in extra {
        req += h;
        req += "\r\n";
    }
    let body = body.unwrap_or("");
    if method == "POST" {
        req += &format!(
            "Content-Type: application/json\r\nContent-Length: {}\r\n",
            body.len()
        );
    }
    if !has("connection:") {
        req += "Connection: close\r\n";
    }
    req += "\r\n";
    req += body;
    s.write_all(req.as_bytes())?;
    Ok(s)
}

/// Reads up to the end of the answer's head; returns the head and what followed it.
fn read_head(s: &mut TcpStream) -> Result<(String, Vec<u8>), String> {
    let mut buf = Vec::new();
    let mut chunk = [0u8; 4096];
    loop {
        if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            let head = String::from_utf8_lossy(&buf[..i + 4]).into_owned();
            return Ok((head, buf[i + 4..].to_vec()));
        }
        match s.read(&mut chunk) {
            Ok(0) | Err(_) => return Err(String::from_utf8_lossy(&buf).into_owned()),
            Ok(n) => buf.extend_from_slice(&chunk[..n]),
        }
    }
}

/// The status code of an answer head.
fn code_of(head: &str, method: &str, path: &str) -> u16 {
    head.split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("{method} {path}: not an HTTP answer: {head:?}"))
}

/// Sends one request (`{}` as the body of a POST) and reads only the answer's head: for
/// answers that need not close the connection (an upgrade). Returns the code and the head.
pub fn request_head(addr: SocketAddr, method: &str, path: &str, extra: &[&str]) -> (u16, String) {
    let mut s = send(
        addr,
        method,
        path,
        (method == "POST").then_some("{}"),
        extra,
    )
    .unwrap_or_else(|e| panic!("{method} {path}: {e}"));
    let (head, _) = read_head(&mut s).unwrap_or_else(|h| panic!("{method} {path}: {h:?}"));
    (code_of(&head, method, path), head)
}

/// Sends one request (`Connection: close`) and reads the whole answer; `extra` are header
/// lines. A `Host` header naming `addr` is added unless `extra` has one.
pub fn request(
    addr: SocketAddr,
    method: &str,
    path: &str,
    body: Option<&str>,
    extra: &[&str],
) -> Answer {
    let mut s = send(addr, method, path, body, extra).expect("connect and send");
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).expect("reading the answer");
    let text = String::from_utf8_lossy(&raw).into_owned();
    let (head, rest) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    let code = code_of(head, method, path);
    let chunked = head
        .to_ascii_lowercase()
        .contains("transfer-encoding: chunked");
    Answer {
        code,
        head: head.to_string(),
        body: if chunked {
            dechunk(rest)
        } else {
            rest.to_string()
        },
    }
}

fn dechunk(mut s: &str) -> String {
    let mut out = String::new();
    while let Some((size, rest)) = s.split_once("\r\n") {
        let n = usize::from_str_radix(size.trim(), 16).unwrap_or(0);
        if n == 0 || rest.len() < n {
            break;
        }
        out += &rest[..n];
        s = rest[n..].trim_start_matches("\r\n");
    }
    out
}

/// GET.
pub fn get(addr: SocketAddr, path: &str) -> Answer {
    request(addr, "GET", path, None, &[])
}

/// POST with a JSON body.
pub fn post(addr: SocketAddr, path: &str, body: &str) -> Answer {
    request(addr, "POST", path, Some(body), &[])
}

/// A WebSocket opened by hand: the upgrade, then text frames from the server.
pub struct Ws {
    s: TcpStream,
    buf: Vec<u8>,
}

impl Ws {
    /// Opens `path`; returns the answer head if the server does not switch protocols.
    pub fn open(addr: SocketAddr, path: &str, extra: &[&str]) -> Result<Ws, String> {
        let mut headers = vec![
            "Upgrade: websocket",
            "Connection: Upgrade",
            "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==",
            "Sec-WebSocket-Version: 13",
        ];
        headers.extend_from_slice(extra);
        let mut s = send(addr, "GET", path, None, &headers).map_err(|e| e.to_string())?;
        s.set_read_timeout(Some(Duration::from_secs(10)))
            .map_err(|e| e.to_string())?;
        let (head, rest) = read_head(&mut s)?;
        if !head.starts_with("HTTP/1.1 101") {
            return Err(head);
        }
        Ok(Ws { s, buf: rest })
    }

    fn fill(&mut self, n: usize) -> bool {
        let mut chunk = [0u8; 16384];
        while self.buf.len() < n {
            match self.s.read(&mut chunk) {
                Ok(0) | Err(_) => return false,
                Ok(k) => self.buf.extend_from_slice(&chunk[..k]),
            }
        }
        true
    }

    /// The next text message (None when the socket ends). Server frames are never masked.
    pub fn next_text(&mut self) -> Option<String> {
        loop {
            if !self.fill(2) {
                return None;
            }
            let op = self.buf[0] & 0x0F;
            let (len, at) = match self.buf[1] & 0x7F {
                126 => {
                    if !self.fill(4) {
                        return None;
                    }
                    (u16::from_be_bytes([self.buf[2], self.buf[3]]) as usize, 4)
                }
                127 => {
                    if !self.fill(10) {
                        return None;
                    }
                    let b: [u8; 8] = self.buf[2..10].try_into().unwrap();
                    (u64::from_be_bytes(b) as usize, 10)
                }
                n => (n as usize, 2),
            };
            if !self.fill(at + len) {
                return None;
            }
            let payload: Vec<u8> = self.buf[at..at + len].to_vec();
            self.buf.drain(..at + len);
            match op {
                1 => return Some(String::from_utf8_lossy(&payload).into_owned()),
                8 => return None,
                _ => continue,
            }
        }
    }
}

pub fn status(addr: SocketAddr) -> Value {
    get(addr, "/api/status").json()
}

/// `wait_for` on samples taken after this call: a command's reply comes before the machine
/// thread publishes the job it started, so the sample current at the reply can still show
/// the machine idle (a move-less MDI line such as `G91` was then "done" before it ran).
pub fn wait_fresh(addr: SocketAddr, secs: f64, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
    let seq0 = status(addr)["seq"].as_u64();
    wait_for(addr, secs, what, |s| s["seq"].as_u64() > seq0 && pred(s))
}

/// Polls the status until `pred` holds (panics after `secs` with the last status).
pub fn wait_for(addr: SocketAddr, secs: f64, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
    let t0 = Instant::now();
    loop {
        let s = status(addr);
        if pred(&s) {
            return s;
        }
        assert!(
            t0.elapsed().as_secs_f64() < secs,
            "waiting for {what}: last status {s}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub fn idle(s: &Value) -> bool {
    s["state"] == "idle" && s["job"].is_null()
}

pub fn ok(a: &Answer) {
    assert_eq!(a.code, 200, "{}", a.body);
}

pub fn refused(a: &Answer, code: u16, needle: &str) {
    assert_eq!(a.code, code, "{}", a.body);
    let e = a.json()["error"].as_str().unwrap_or_default().to_string();
    assert!(e.contains(needle), "error {e:?} should mention {needle:?}");
}
