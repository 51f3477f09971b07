//! The load generator against the real server in-process (both transports), and its
//! refusal to send load anywhere but loopback.

use std::process::Command;
use std::time::Duration;

use zonoplan::loadtest::{self, Config, Report};

use crate::support::TestServer;

/// The real server in-process, with its targets as the load generator names them.
struct Server {
    inner: TestServer,
    http: String,
    grpc: String,
}

async fn start() -> Server {
    let inner = TestServer::default().await;
    Server {
        http: format!("http://{}", inner.http),
        grpc: format!("grpc://{}", inner.grpc),
        inner,
    }
}

impl Server {
    async fn stop(self) {
        self.inner.stop().await;
    }
}

/// Every request was answered 200 / OK, and the counts add up.
fn assert_all_ok(r: &Report, ok_name: &str) {
    let text = r.text();
    assert!(r.outcomes.errors.is_empty(), "{text}");
    assert_eq!(r.outcomes.statuses.len(), 1, "{text}");
    assert_eq!(
        r.outcomes.statuses.get(ok_name),
        Some(&r.head.sent),
        "{text}"
    );
    assert_eq!(r.ok(), r.head.sent, "{text}");
    assert_eq!(r.head.issued, r.head.sent + r.head.dropped, "{text}");
    assert!(r.latency_ok.p50_us > 0, "{text}");
    assert!(r.latency_ok.p50_us <= r.latency_ok.p99_us, "{text}");
    assert!(r.latency_ok.p99_us <= r.latency_ok.max_us, "{text}");
    let json = r.json();
    assert_eq!(json["sent"], r.head.sent, "{json}");
    assert_eq!(json["statuses"][ok_name], r.head.sent, "{json}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn open_loop_over_both_transports() {
    let server = start().await;
    for (target, ok_name) in [(&server.http, "200"), (&server.grpc, "OK")] {
        let cfg = Config::new(target.as_str(), 100.0, Duration::from_secs(1), 4);
        let r = loadtest::execute(&cfg).await.expect("runs");
        println!("{}", r.text());
        // 100 requests are due in 1 s at 100/s; a busy machine may drop a few.
        assert_eq!(r.head.issued, 100, "{}", r.text());
        assert!(r.head.sent >= 50, "{}", r.text());
        assert_all_ok(&r, ok_name);
        assert!(r.head.elapsed >= Duration::from_millis(980), "{}", r.text());
        assert!(r.head.elapsed < Duration::from_secs(5), "{}", r.text());
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn closed_loop_stops_at_the_request_count() {
    let server = start().await;
    for (target, ok_name, http2) in [
        (&server.http, "200", false),
        (&server.http, "200", true),
        (&server.grpc, "OK", false),
    ] {
        let mut cfg = Config::new(target.as_str(), 0.0, Duration::from_secs(30), 3);
        cfg.requests = Some(40);
        cfg.http2 = http2;
        let r = loadtest::execute(&cfg).await.expect("runs");
        println!("{}", r.text());
        assert_eq!(r.head.sent, 40, "{}", r.text());
        assert_eq!(r.head.dropped, 0);
        assert_all_ok(&r, ok_name);
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_custom_body_is_sent_over_grpc_and_rest() {
    let server = start().await;
    let mut wire = loadtest::default_plan_request();
    wire.config.as_mut().unwrap().horizon = Some(6);
    let body = loadtest::RequestBody {
        json: serde_json::to_vec(&wire).unwrap().into(),
        source: "test".into(),
    };
    for (target, ok_name) in [(&server.http, "200"), (&server.grpc, "OK")] {
        let mut cfg = Config::new(target.as_str(), 0.0, Duration::from_secs(30), 2);
        cfg.requests = Some(10);
        cfg.body = Some(body.clone());
        let r = loadtest::execute(&cfg).await.expect("runs");
        assert_eq!(r.head.sent, 10, "{}", r.text());
        assert_all_ok(&r, ok_name);
    }
    // An invalid body reaches the server as is over REST (and is refused there) ...
    let bad = loadtest::RequestBody {
        json: br#"{"state": {"center": [0, 0]}, "reference": [0, 0]}"#
            .to_vec()
            .into(),
        source: "bad.json".into(),
    };
    let mut cfg = Config::new(server.http.as_str(), 0.0, Duration::from_secs(30), 1);
    cfg.requests = Some(3);
    cfg.body = Some(bad.clone());
    let r = loadtest::execute(&cfg).await.expect("runs");
    assert_eq!(r.ok(), 0, "{}", r.text());
    assert_eq!(r.responses(), 3, "{}", r.text());
    assert!(
        r.outcomes.statuses.keys().all(|k| k.starts_with('4')),
        "{}",
        r.text()
    );
    // ... and is refused before sending over gRPC when it is not even a plan request.
    cfg.target = server.grpc.clone();
    cfg.body = Some(loadtest::RequestBody {
        json: br#"{"state": 1}"#.to_vec().into(),
        source: "bad.json".into(),
    });
    let e = loadtest::execute(&cfg).await.unwrap_err();
    assert!(e.contains("bad.json: at /state"), "{e}");
    server.stop().await;
}

#[tokio::test]
async fn refuses_non_loopback_and_bad_targets() {
    for target in [
        "http://192.0.2.1:8080",
        "grpc://10.0.0.1:50051",
        "http://[2001:db8::1]:80",
        "grpc://0.0.0.0:50051",
    ] {
        let cfg = Config::new(target, 10.0, Duration::from_secs(1), 1);
        let e = loadtest::execute(&cfg).await.unwrap_err();
        assert!(e.contains("not loopback"), "{target}: {e}");
    }
    for (target, expect) in [
        ("https://127.0.0.1:8080", "expected http://"),
        ("http://127.0.0.1", "needs a port"),
        ("http://127.0.0.1:8080/v1/plan", "only the scheme"),
    ] {
        let cfg = Config::new(target, 10.0, Duration::from_secs(1), 1);
        let e = loadtest::execute(&cfg).await.unwrap_err();
        assert!(e.contains(expect), "{target}: {e}");
    }
    // Loopback but nothing listening: an error, not a run full of connect failures.
    let free = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = free.local_addr().unwrap().port();
    drop(free);
    let cfg = Config::new(
        format!("http://127.0.0.1:{port}"),
        10.0,
        Duration::from_secs(1),
        1,
    );
    let e = loadtest::execute(&cfg).await.unwrap_err();
    assert!(e.contains("cannot connect"), "{e}");
    let mut cfg = Config::new("http://127.0.0.1:1", 10.0, Duration::from_secs(7200), 1);
    assert!(loadtest::execute(&cfg)
        .await
        .unwrap_err()
        .contains("duration"));
    cfg.duration = Duration::from_secs(1);
    cfg.concurrency = 0;
    assert!(loadtest::execute(&cfg)
        .await
        .unwrap_err()
        .contains("concurrency"));
}

#[test]
fn the_cli_refuses_with_one_line() {
    for line in [
        "loadtest --target http://192.0.2.1:8080 --rate 10 --duration 1",
        "loadtest --target http://127.0.0.1:8080 --rate 10 --duration 7200",
        "loadtest --target http://127.0.0.1:8080 --rate -1 --duration 1",
        "loadtest --target http://127.0.0.1:8080 --rate 10",
        "loadtest --target ftp://127.0.0.1:8080 --rate 10 --duration 1",
    ] {
        let args: Vec<&str> = line.split_whitespace().collect();
        let out = Command::new(env!("CARGO_BIN_EXE_zonoplan"))
            .args(&args)
            .output()
            .expect("binary runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}
