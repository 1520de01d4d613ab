//! Who may talk to the station: every request passes here first.
//!
//! - Bound to loopback (the default), no token: only this machine reaches the port. A web
//!   page from elsewhere open in the same browser still could, so the `Host` header must
//!   name the loopback address we are bound to (no DNS rebinding) and a state-changing
//!   request or WebSocket upgrade must come from our own origin (no cross-site request).
//! - Bound beyond loopback, a random token printed at start: `/?token=…` once sets it as
//!   an HttpOnly, SameSite=Strict cookie; every request needs that cookie or an
//!   `Authorization: Bearer …` header. The origin check still applies.
//! - Rates: a token bucket per kind of request, so that a runaway script or a hostile page
//!   cannot keep the link busy; aborts have their own bucket, never shared with anything.

use std::io::Read;
use std::sync::Mutex;
use std::time::Instant;

use axum::http::{HeaderMap, Method, StatusCode, header};

/// The cookie the token travels in.
pub const COOKIE: &str = "sepiida_token";

/// How requests are let in.
#[derive(Debug, Clone)]
pub struct Access {
    /// The login token; None on loopback.
    pub token: Option<String>,
    /// `Host` values accepted without a token (the bound loopback address under its
    /// names); empty when a token is required (the token is the check then).
    pub hosts: Vec<String>,
}

/// Why a request was turned away.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refusal {
    /// `Host` is not ours.
    Host(String),
    /// A cross-site state change or WebSocket.
    Origin(String),
    /// No valid token.
    Token,
}

impl Refusal {
    /// The status and the text the browser gets.
    pub fn answer(&self) -> (StatusCode, String) {
        match self {
            Refusal::Host(h) => (
                StatusCode::MISDIRECTED_REQUEST,
                format!("Host `{h}` is not this ground station's address; open the address sepiida gcs serve printed"),
            ),
            Refusal::Origin(o) => (
                StatusCode::FORBIDDEN,
                format!("requests from origin `{o}` are refused: only this ground station's own page may send commands"),
            ),
            Refusal::Token => (
                StatusCode::UNAUTHORIZED,
                "this ground station needs its login token: open the address with ?token=… that sepiida gcs serve printed".into(),
            ),
        }
    }
}

/// A random token: 128 bits from the operating system, as 32 hex digits.
pub fn new_token() -> std::io::Result<String> {
    let mut bytes = [0u8; 16];
    std::fs::File::open("/dev/urandom")?.read_exact(&mut bytes)?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Equal, in time that does not depend on where the first difference is.
fn same(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

/// The token a request carries, from the cookie or the Authorization header.
fn presented(headers: &HeaderMap) -> Option<String> {
    if let Some(v) = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        && let Some(t) = v.strip_prefix("Bearer ")
    {
        return Some(t.trim().to_string());
    }
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|kv| kv.trim().split_once('='))
        .find(|(k, _)| *k == COOKIE)
        .map(|(_, v)| v.to_string())
}

impl Access {
    /// True when `token` is the login token.
    pub fn token_matches(&self, token: &str) -> bool {
        self.token
            .as_deref()
            .is_some_and(|t| same(t.as_bytes(), token.as_bytes()))
    }

    /// Let the request in, or say why not.
    pub fn check(&self, method: &Method, headers: &HeaderMap) -> Result<(), Refusal> {
        let host = headers
            .get(header::HOST)
            .and_then(|h| h.to_str().ok())
            .unwrap_or("")
            .to_string();
        if self.token.is_none() && !self.hosts.iter().any(|h| h.eq_ignore_ascii_case(&host)) {
            return Err(Refusal::Host(host));
        }
        let upgrade = headers.contains_key(header::UPGRADE);
        let changes = !matches!(*method, Method::GET | Method::HEAD) || upgrade;
        if changes && let Some(origin) = headers.get(header::ORIGIN) {
            let origin = origin.to_str().unwrap_or("");
            let ours = format!("http://{host}");
            if !origin.eq_ignore_ascii_case(&ours) {
                return Err(Refusal::Origin(origin.to_string()));
            }
        }
        if self.token.is_some() {
            match presented(headers) {
                Some(t) if self.token_matches(&t) => {}
                _ => return Err(Refusal::Token),
            }
        }
        Ok(())
    }
}

/// A token bucket: `rate_per_s` sustained, `burst` at once.
#[derive(Debug)]
pub struct Bucket {
    rate_per_s: f64,
    burst: f64,
    state: Mutex<(f64, Instant)>,
}

impl Bucket {
    /// A full bucket.
    pub fn new(rate_per_s: f64, burst: f64) -> Self {
        Self {
            rate_per_s,
            burst,
            state: Mutex::new((burst, Instant::now())),
        }
    }

    /// Take one token; false when the rate is exceeded.
    pub fn take(&self) -> bool {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let now = Instant::now();
        let refill = now.duration_since(s.1).as_secs_f64() * self.rate_per_s;
        s.0 = (s.0 + refill).min(self.burst);
        s.1 = now;
        if s.0 >= 1.0 {
            s.0 -= 1.0;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    fn headers(pairs: &[(header::HeaderName, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.append(k.clone(), HeaderValue::from_str(v).unwrap());
        }
        h
    }

    fn loopback() -> Access {
        Access {
            token: None,
            hosts: vec!["127.0.0.1:8080".into(), "localhost:8080".into()],
        }
    }

    #[test]
    fn loopback_checks_the_host_and_the_origin() {
        let a = loopback();
        let get = Method::GET;
        let post = Method::POST;
        assert!(
            a.check(&get, &headers(&[(header::HOST, "127.0.0.1:8080")]))
                .is_ok()
        );
        assert!(
            a.check(&get, &headers(&[(header::HOST, "LOCALHOST:8080")]))
                .is_ok()
        );
        assert_eq!(
            a.check(&get, &headers(&[(header::HOST, "evil.example:8080")])),
            Err(Refusal::Host("evil.example:8080".into()))
        );
        assert!(a.check(&get, &HeaderMap::new()).is_err());
        let ours = headers(&[
            (header::HOST, "127.0.0.1:8080"),
            (header::ORIGIN, "http://127.0.0.1:8080"),
        ]);
        assert!(a.check(&post, &ours).is_ok());
        let theirs = headers(&[
            (header::HOST, "127.0.0.1:8080"),
            (header::ORIGIN, "http://evil.example"),
        ]);
        assert!(matches!(a.check(&post, &theirs), Err(Refusal::Origin(_))));
        // A GET from elsewhere reads nothing secret and changes nothing (the browser's
        // same-origin rule keeps the answer from the other page), but an upgrade to a
        // WebSocket would read the live data: refused.
        assert!(a.check(&get, &theirs).is_ok());
        let mut ws = theirs.clone();
        ws.insert(header::UPGRADE, HeaderValue::from_static("websocket"));
        assert!(matches!(a.check(&get, &ws), Err(Refusal::Origin(_))));
    }

    #[test]
    fn beyond_loopback_the_token_is_needed() {
        let a = Access {
            token: Some("0123456789abcdef0123456789abcdef".into()),
            hosts: vec![],
        };
        let host = (header::HOST, "192.168.1.5:8080");
        assert_eq!(
            a.check(&Method::GET, &headers(std::slice::from_ref(&host))),
            Err(Refusal::Token)
        );
        let cookie = headers(&[
            host.clone(),
            (
                header::COOKIE,
                "a=b; sepiida_token=0123456789abcdef0123456789abcdef",
            ),
        ]);
        assert!(a.check(&Method::GET, &cookie).is_ok());
        let bearer = headers(&[
            host.clone(),
            (
                header::AUTHORIZATION,
                "Bearer 0123456789abcdef0123456789abcdef",
            ),
        ]);
        assert!(a.check(&Method::POST, &bearer).is_ok());
        for wrong in [
            "",
            "0123456789abcdef0123456789abcdee",
            "0123",
            "x".repeat(200).as_str(),
        ] {
            let h = headers(&[
                host.clone(),
                (header::AUTHORIZATION, &format!("Bearer {wrong}")),
            ]);
            assert_eq!(a.check(&Method::GET, &h), Err(Refusal::Token), "{wrong}");
        }
    }

    #[test]
    fn tokens_are_random_hex() {
        let (a, b) = (new_token().unwrap(), new_token().unwrap());
        assert_eq!(a.len(), 32);
        assert!(a.chars().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
    }

    #[test]
    fn the_bucket_limits_the_rate() {
        let b = Bucket::new(1.0, 3.0);
        assert!(b.take() && b.take() && b.take());
        assert!(!b.take());
    }
}
