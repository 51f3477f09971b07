//! The target URL: which transport, and where it resolves. Load goes to loopback only unless
//! the caller says otherwise; the addresses checked here are the ones connected to (no
//! second lookup that could answer differently).

use std::net::{IpAddr, SocketAddr};
use std::time::Duration;

/// How the requests travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    /// `POST /v1/plan`.
    Http,
    /// `zonoplan.v1.Planner/Plan`.
    Grpc,
}

/// A parsed, resolved and reachable target.
#[derive(Debug, Clone)]
pub struct Target {
    pub transport: Transport,
    /// As given (for the report).
    pub url: String,
    /// The address that accepted a connection.
    pub addr: SocketAddr,
}

/// 127.0.0.0/8, ::1, or ::ffff:127.x.y.z.
pub fn is_loopback(ip: IpAddr) -> bool {
    match ip {
        IpAddr::V4(v4) => v4.is_loopback(),
        IpAddr::V6(v6) => {
            v6.is_loopback() || v6.to_ipv4_mapped().is_some_and(|v4| v4.is_loopback())
        }
    }
}

/// Splits `http://HOST:PORT[/]` or `grpc://HOST:PORT[/]` into the transport and `HOST:PORT`.
///
/// # Errors
/// Another scheme, a path, user info, or a missing port.
pub fn parse(url: &str) -> Result<(Transport, String), String> {
    let (transport, rest) = if let Some(rest) = url.strip_prefix("http://") {
        (Transport::Http, rest)
    } else if let Some(rest) = url.strip_prefix("grpc://") {
        (Transport::Grpc, rest)
    } else {
        return Err(format!(
            "--target {url:?}: expected http://HOST:PORT or grpc://HOST:PORT (no TLS)"
        ));
    };
    let authority = rest.strip_suffix('/').unwrap_or(rest);
    if authority.is_empty() || authority.contains(['/', '?', '#', '@']) || authority.contains(' ') {
        return Err(format!(
            "--target {url:?}: give only the scheme, host and port (the path is /v1/plan)"
        ));
    }
    let port = authority
        .rsplit_once(':')
        .map(|(_, p)| p)
        .filter(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()));
    match port.map(str::parse::<u16>) {
        Some(Ok(p)) if p != 0 => Ok((transport, authority.to_string())),
        _ => Err(format!(
            "--target {url:?}: needs a port between 1 and 65535 (HOST:PORT)"
        )),
    }
}

/// Parses `url`, resolves it, refuses non-loopback addresses unless `allow_non_loopback`,
/// and returns the first address that accepts a TCP connection within `connect_timeout`.
///
/// # Errors
/// A malformed URL, a failed lookup, a non-loopback address, or nothing listening.
pub async fn resolve(
    url: &str,
    allow_non_loopback: bool,
    connect_timeout: Duration,
) -> Result<Target, String> {
    let (transport, authority) = parse(url)?;
    let addrs: Vec<SocketAddr> = tokio::net::lookup_host(authority.as_str())
        .await
        .map_err(|e| format!("--target {url:?}: cannot resolve {authority}: {e}"))?
        .collect();
    if addrs.is_empty() {
        return Err(format!("--target {url:?}: {authority} resolves to nothing"));
    }
    if !allow_non_loopback {
        if let Some(bad) = addrs.iter().find(|a| !is_loopback(a.ip())) {
            return Err(format!(
                "--target {url:?} resolves to {}, which is not loopback (127.0.0.0/8 or ::1); \
                 pass --allow-non-loopback to send load there",
                bad.ip()
            ));
        }
    }
    let mut last = String::new();
    for addr in addrs {
        match tokio::time::timeout(connect_timeout, tokio::net::TcpStream::connect(addr)).await {
            Ok(Ok(_)) => {
                return Ok(Target {
                    transport,
                    url: url.to_string(),
                    addr,
                })
            }
            Ok(Err(e)) => last = format!("{addr}: {e}"),
            Err(_) => last = format!("{addr}: no answer within {connect_timeout:?}"),
        }
    }
    Err(format!("--target {url:?}: cannot connect ({last})"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls() {
        assert_eq!(
            parse("http://127.0.0.1:8080").unwrap(),
            (Transport::Http, "127.0.0.1:8080".into())
        );
        assert_eq!(
            parse("grpc://[::1]:50051/").unwrap(),
            (Transport::Grpc, "[::1]:50051".into())
        );
        for bad in [
            "https://127.0.0.1:8080",
            "127.0.0.1:8080",
            "http://127.0.0.1",
            "http://127.0.0.1:0",
            "http://127.0.0.1:99999",
            "http://127.0.0.1:8080/v1/plan",
            "http://u@127.0.0.1:8080",
            "grpc://",
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn loopback() {
        for ok in ["127.0.0.1", "127.255.0.3", "::1", "::ffff:127.0.0.1"] {
            assert!(is_loopback(ok.parse().unwrap()), "{ok}");
        }
        for bad in [
            "10.0.0.1",
            "0.0.0.0",
            "192.0.2.1",
            "::",
            "2001:db8::1",
            "::ffff:10.0.0.1",
        ] {
            assert!(!is_loopback(bad.parse().unwrap()), "{bad}");
        }
    }
}
