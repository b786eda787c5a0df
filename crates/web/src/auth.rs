//! Who may talk to the server: the token rule, the `Host` and `Origin` checks (docs/web.md,
//! "Security").
//!
//! Owns the decision for every request, before any handler runs. On 127.0.0.1 / ::1 no token
//! is needed, but the `Host` header must name a loopback host (a page on another site cannot
//! reach the server through DNS rebinding). Anywhere else every request needs the token (header,
//! query or cookie). In both cases a request whose `Origin` is not the server's own origin is
//! refused: no other web page can drive the machine from the operator's browser, and no CORS
//! headers are ever sent, so no other origin can read an answer.

use std::net::{IpAddr, SocketAddr};

use axum::http::{HeaderMap, HeaderValue, StatusCode, header};

/// The cookie the page's token is kept in.
pub const COOKIE: &str = "hexaglide_token";

/// The access rule of one server.
#[derive(Debug, Clone)]
pub struct Access {
    /// The token, when one is required.
    pub token: Option<String>,
    /// The listen address.
    pub addr: SocketAddr,
}

/// True for the addresses that need no token.
pub fn is_local(ip: IpAddr) -> bool {
    match ip {
        IpAddr::V4(v) => v == std::net::Ipv4Addr::LOCALHOST,
        IpAddr::V6(v) => v == std::net::Ipv6Addr::LOCALHOST,
    }
}

/// A fresh random token (128 bits, hex).
pub fn generate() -> String {
    let x: u128 = rand::random();
    format!("{x:032x}")
}

/// Equality that takes the same time wherever the strings differ.
fn same(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// The value of `name` in a query string.
fn query_param<'a>(query: &'a str, name: &str) -> Option<&'a str> {
    query
        .split('&')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == name)
        .map(|(_, v)| v)
}

/// The token a request carries: bearer header, `token=` query parameter, or the cookie.
fn carried<'a>(headers: &'a HeaderMap, query: Option<&'a str>) -> Vec<&'a str> {
    let mut v = Vec::new();
    if let Some(h) = headers
        .get(header::AUTHORIZATION)
        .and_then(|h| h.to_str().ok())
        && let Some(t) = h.strip_prefix("Bearer ")
    {
        v.push(t.trim());
    }
    if let Some(t) = query.and_then(|q| query_param(q, "token")) {
        v.push(t);
    }
    for c in headers.get_all(header::COOKIE) {
        if let Ok(c) = c.to_str() {
            for kv in c.split(';') {
                if let Some((k, t)) = kv.trim().split_once('=')
                    && k == COOKIE
                {
                    v.push(t);
                }
            }
        }
    }
    v
}

/// What the rule says about one request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verdict {
    /// Go on; `Some(cookie)` when the response should set the token cookie.
    Pass(Option<HeaderValue>),
    /// Refuse with this status and reason.
    Refuse(StatusCode, &'static str),
}

impl Access {
    /// Judges a request from its headers and query string.
    pub fn judge(&self, headers: &HeaderMap, query: Option<&str>) -> Verdict {
        let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
        if let Some(token) = &self.token {
            let tokens = carried(headers, query);
            if !tokens.iter().any(|t| same(t, token)) {
                return Verdict::Refuse(StatusCode::UNAUTHORIZED, "a token is required");
            }
        } else if !host.is_some_and(|h| self.host_is_loopback(h)) {
            return Verdict::Refuse(StatusCode::FORBIDDEN, "Host is not this server");
        }
        if let Some(origin) = headers.get(header::ORIGIN) {
            let ok = host.is_some_and(|h| {
                origin
                    .to_str()
                    .is_ok_and(|o| o == format!("http://{h}") || o == format!("https://{h}"))
            });
            if !ok {
                return Verdict::Refuse(StatusCode::FORBIDDEN, "cross-origin requests are refused");
            }
        }
        // A page opened with ?token= keeps it in a cookie for its assets and WebSocket.
        let cookie = match (&self.token, query.and_then(|q| query_param(q, "token"))) {
            (Some(t), Some(q)) if same(q, t) => {
                HeaderValue::from_str(&format!("{COOKIE}={t}; HttpOnly; SameSite=Strict; Path=/"))
                    .ok()
            }
            _ => None,
        };
        Verdict::Pass(cookie)
    }

    /// `Host` names this server on a loopback name or address, with its port.
    fn host_is_loopback(&self, host: &str) -> bool {
        let port = self.addr.port();
        ["127.0.0.1", "localhost", "[::1]"]
            .iter()
            .any(|h| host == format!("{h}:{port}") || (port == 80 && host == *h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(pairs: &[(&'static str, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.append(*k, HeaderValue::from_str(v).unwrap());
        }
        h
    }

    #[test]
    fn loopback_needs_a_loopback_host_and_no_foreign_origin() {
        let a = Access {
            token: None,
            addr: "127.0.0.1:8080".parse().unwrap(),
        };
        let ok = headers(&[("host", "127.0.0.1:8080")]);
        assert_eq!(a.judge(&ok, None), Verdict::Pass(None));
        let ok = headers(&[
            ("host", "localhost:8080"),
            ("origin", "http://localhost:8080"),
        ]);
        assert_eq!(a.judge(&ok, None), Verdict::Pass(None));
        let rebinding = headers(&[("host", "evil.example:8080")]);
        assert!(matches!(
            a.judge(&rebinding, None),
            Verdict::Refuse(StatusCode::FORBIDDEN, _)
        ));
        let csrf = headers(&[
            ("host", "127.0.0.1:8080"),
            ("origin", "http://evil.example"),
        ]);
        assert!(matches!(
            a.judge(&csrf, None),
            Verdict::Refuse(StatusCode::FORBIDDEN, _)
        ));
    }

    #[test]
    fn elsewhere_every_request_needs_the_token() {
        let a = Access {
            token: Some("s3cret".into()),
            addr: "10.0.0.5:8080".parse().unwrap(),
        };
        let host = ("host", "10.0.0.5:8080");
        assert!(matches!(
            a.judge(&headers(&[host]), None),
            Verdict::Refuse(StatusCode::UNAUTHORIZED, _)
        ));
        assert!(matches!(
            a.judge(&headers(&[host, ("authorization", "Bearer wrong!")]), None),
            Verdict::Refuse(StatusCode::UNAUTHORIZED, _)
        ));
        assert_eq!(
            a.judge(&headers(&[host, ("authorization", "Bearer s3cret")]), None),
            Verdict::Pass(None)
        );
        assert_eq!(
            a.judge(
                &headers(&[host, ("cookie", "a=b; hexaglide_token=s3cret")]),
                None
            ),
            Verdict::Pass(None)
        );
        let Verdict::Pass(Some(cookie)) = a.judge(&headers(&[host]), Some("x=1&token=s3cret"))
        else {
            panic!("query token")
        };
        assert!(cookie.to_str().unwrap().contains("SameSite=Strict"));
        assert!(is_local("127.0.0.1".parse().unwrap()));
        assert!(!is_local("127.0.0.2".parse().unwrap()));
        assert!(!is_local("0.0.0.0".parse().unwrap()));
        assert_eq!(generate().len(), 32);
        assert_ne!(generate(), generate());
    }
}
