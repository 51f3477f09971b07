//! The real `zonoplan serve` process: JSON logs on request, addresses from flags and the
//! environment, a real signal, a clean exit.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

pub(crate) fn spawn(args: &[&str], env: &[(&str, &str)]) -> Child {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_zonoplan"));
    cmd.args(args).stdout(Stdio::null()).stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.spawn().expect("binary starts")
}

/// Reads JSON log lines until the "serving" event, returning it and the remaining reader.
pub(crate) fn serving_event(child: &mut Child) -> (Value, BufReader<std::process::ChildStderr>) {
    let mut reader = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        assert!(
            reader.read_line(&mut line).unwrap() > 0,
            "server exited before serving"
        );
        let v: Value = serde_json::from_str(&line)
            .unwrap_or_else(|e| panic!("not a JSON log line ({e}): {line}"));
        if v["message"] == "zonoplan serving" {
            return (v, reader);
        }
    }
}

pub(crate) fn sigterm(child: &Child) {
    let ok = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
}

pub(crate) fn wait_exit(child: &mut Child, timeout: Duration) -> std::process::ExitStatus {
    let end = Instant::now() + timeout;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if Instant::now() > end {
            let _ = child.kill();
            panic!("server did not exit after SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[tokio::test]
async fn serve_logs_json_answers_and_exits_cleanly_on_sigterm() {
    let mut child = spawn(
        &["serve", "--log-format", "json"],
        &[
            ("ZONOPLAN_HTTP_ADDR", "127.0.0.1:0"),
            ("ZONOPLAN_GRPC_ADDR", "127.0.0.1:0"),
        ],
    );
    let (event, mut reader) = serving_event(&mut child);
    let http = event["http_addr"].as_str().unwrap().to_string();
    assert!(event["grpc_addr"]
        .as_str()
        .unwrap()
        .starts_with("127.0.0.1:"));
    let client = reqwest::Client::new();
    let res = client
        .get(format!("http://{http}/healthz"))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    let plan = client
        .post(format!("http://{http}/v1/plan"))
        .body(r#"{"state": {"center": [0, 0, 1.2566370614359172], "generators": [[0.01,0,0],[0,0.01,0],[0,0,0.01]]}, "reference": [0.15, 2], "walls": {"x_max": 0.22}}"#)
        .send()
        .await
        .unwrap();
    assert_eq!(plan.status(), 200);
    // The request was logged as JSON with its route, status and latency.
    let mut line = String::new();
    let mut seen = false;
    for _ in 0..20 {
        line.clear();
        if reader.read_line(&mut line).unwrap() == 0 {
            break;
        }
        let v: Value = serde_json::from_str(&line).unwrap();
        if v["message"] == "request" && v["span"]["route"] == "/v1/plan" {
            assert_eq!(v["status"], 200);
            assert!(v["latency_us"].as_u64().is_some());
            seen = true;
            break;
        }
    }
    assert!(seen, "no JSON request log line for /v1/plan");
    let probe = Command::new(env!("CARGO_BIN_EXE_zonoplan"))
        .args(["healthcheck", "--url", &format!("http://{http}/healthz")])
        .status()
        .unwrap();
    assert!(probe.success());
    sigterm(&child);
    let status = wait_exit(&mut child, Duration::from_secs(10));
    let probe = Command::new(env!("CARGO_BIN_EXE_zonoplan"))
        .args([
            "healthcheck",
            "--url",
            &format!("http://{http}/healthz"),
            "--timeout-ms",
            "500",
        ])
        .output()
        .unwrap();
    assert!(
        !probe.status.success(),
        "the probe fails once the server is gone"
    );
    assert!(status.success(), "{status:?}");
}

#[test]
fn serve_refuses_an_address_it_cannot_bind() {
    let out = Command::new(env!("CARGO_BIN_EXE_zonoplan"))
        .args(["serve", "--http", "256.0.0.1:80"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--http"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// The value of one unlabelled or labelled sample in a /metrics text.
fn sample(text: &str, series: &str) -> f64 {
    text.lines()
        .find_map(|l| l.strip_prefix(series)?.strip_prefix(' ')?.parse().ok())
        .unwrap_or(0.0)
}

async fn metrics_text(http: &str) -> String {
    reqwest::get(format!("http://{http}/metrics"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap()
}

/// A serving binary with JSON logs on free ports, its addresses, and its log lines (read on a
/// thread, so the pipe never fills).
fn serve_json(extra: &[&str]) -> (Child, String, String, std::sync::mpsc::Receiver<Value>) {
    let mut args = vec![
        "serve",
        "--log-format",
        "json",
        "--http",
        "127.0.0.1:0",
        "--grpc",
        "127.0.0.1:0",
    ];
    args.extend_from_slice(extra);
    let mut child = spawn(&args, &[("RUST_LOG", "info")]);
    let (event, reader) = serving_event(&mut child);
    let http = event["http_addr"].as_str().unwrap().to_string();
    let grpc = event["grpc_addr"].as_str().unwrap().to_string();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in reader.lines().map_while(Result::ok) {
            if let Ok(v) = serde_json::from_str::<Value>(&line) {
                let _ = tx.send(v);
            }
        }
    });
    (child, http, grpc, rx)
}

/// A load of plans across SIGTERM: during the drain pause every plan is served (readiness
/// alone says no), then the listeners close; every request gets a 200, or a refused
/// connection once the listener is gone. No 503, no connection closed without an answer.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_load_across_sigterm_gets_answers_and_no_503() {
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    use std::sync::Arc;
    let (mut child, http, _grpc, _logs) = serve_json(&["--drain-ms", "1500"]);
    let url = format!("http://{http}/v1/plan");
    let body = crate::support::plan_request().to_string();
    let ok = Arc::new(AtomicU64::new(0));
    let ok_after_sigterm = Arc::new(AtomicU64::new(0));
    let signalled = Arc::new(AtomicBool::new(false));
    let mut workers = Vec::new();
    for _ in 0..8 {
        let (url, body, ok, ok_after, signalled) = (
            url.clone(),
            body.clone(),
            ok.clone(),
            ok_after_sigterm.clone(),
            signalled.clone(),
        );
        workers.push(tokio::spawn(async move {
            let client = reqwest::Client::builder()
                .timeout(Duration::from_secs(30))
                .build()
                .unwrap();
            let end = Instant::now() + Duration::from_secs(60);
            let mut other = Vec::new();
            while Instant::now() < end {
                let sent_after = signalled.load(Ordering::SeqCst);
                match client.post(&url).body(body.clone()).send().await {
                    Ok(res) if res.status() == 200 => {
                        res.bytes().await.unwrap();
                        ok.fetch_add(1, Ordering::SeqCst);
                        if sent_after {
                            ok_after.fetch_add(1, Ordering::SeqCst);
                        }
                    }
                    Ok(res) => other.push(format!("status {}", res.status())),
                    // The listener is closed: this worker is done.
                    Err(e) if e.is_connect() => return other,
                    Err(e) => other.push(format!("{e:?}")),
                }
            }
            other.push("the listener never closed".into());
            other
        }));
    }
    // Plans flow: then SIGTERM, and readiness turns 503 while plans are still served.
    while ok.load(Ordering::SeqCst) < 100 {
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    signalled.store(true, Ordering::SeqCst);
    sigterm(&child);
    let ready_url = format!("http://{http}/readyz");
    let mut not_ready = false;
    for _ in 0..100 {
        match reqwest::get(&ready_url).await {
            Ok(r) if r.status() == 503 => {
                not_ready = true;
                break;
            }
            _ => tokio::time::sleep(Duration::from_millis(10)).await,
        }
    }
    assert!(not_ready, "readiness says no during the pause");
    let mut failures = Vec::new();
    for w in workers {
        failures.extend(w.await.unwrap());
    }
    let status = wait_exit(&mut child, Duration::from_secs(30));
    let (ok, after) = (
        ok.load(Ordering::SeqCst),
        ok_after_sigterm.load(Ordering::SeqCst),
    );
    eprintln!("{ok} plans answered 200, {after} of them sent after SIGTERM");
    assert!(failures.is_empty(), "requests without a 200: {failures:?}");
    assert!(
        after >= 8,
        "plans are served during the drain pause ({after})"
    );
    assert!(status.success(), "{status:?}");
}

/// Stalled readers, REST and gRPC, held open across SIGTERM with a write timeout longer than
/// the shutdown timeout: the process still exits 0 within the bound, and logs how many
/// connections it closed.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn stalled_readers_do_not_outlive_the_shutdown_timeout() {
    let (mut child, http, grpc, logs) = serve_json(&[
        "--write-timeout-ms",
        "600000",
        "--shutdown-timeout-ms",
        "2000",
    ]);
    let (rest, streams) = stall_readers(&http, &grpc, 2).await;
    let started = Instant::now();
    sigterm(&child);
    let status = wait_exit(&mut child, Duration::from_secs(30));
    let took = started.elapsed();
    eprintln!("exited {took:?} after SIGTERM with 4 stalled readers");
    assert!(status.success(), "{status:?}");
    assert!(took < Duration::from_secs(10), "took {took:?}");
    let mut closed = std::collections::BTreeMap::new();
    while let Ok(v) = logs.recv_timeout(Duration::from_secs(5)) {
        if v["message"] == "shutdown timeout: closing the connections left" {
            closed.insert(
                v["listener"].as_str().unwrap().to_string(),
                v["connections"].as_i64().unwrap(),
            );
        }
    }
    assert_eq!(closed.get("http"), Some(&2), "{closed:?}");
    assert_eq!(closed.get("grpc"), Some(&2), "{closed:?}");
    drop((rest, streams));
}

/// A gRPC reader that stops reading: HTTP/2 flow control holds the data back before the
/// socket, and the write timeout still closes its connection (as REST closes its own), so
/// SIGTERM then finds nothing to wait for.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_stalled_http2_reader_is_closed_by_the_write_timeout() {
    let (mut child, http, grpc, _logs) = serve_json(&["--write-timeout-ms", "1000"]);
    let (rest, streams) = stall_readers(&http, &grpc, 2).await;
    let series = "zonoplan_connections_closed_total{listener=\"grpc\",reason=\"write_timeout\"}";
    let end = Instant::now() + Duration::from_secs(60);
    let mut closed = 0.0;
    while Instant::now() < end {
        let text = metrics_text(&http).await;
        closed = sample(&text, series);
        if closed >= 2.0 && sample(&text, "zonoplan_connections_open{listener=\"grpc\"}") == 0.0 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert_eq!(closed, 2.0, "both stalled HTTP/2 connections closed");
    let started = Instant::now();
    sigterm(&child);
    let status = wait_exit(&mut child, Duration::from_secs(30));
    assert!(status.success(), "{status:?}");
    assert!(started.elapsed() < Duration::from_secs(10));
    drop((rest, streams));
}

/// `n` REST NDJSON sessions and `n` gRPC RunSession streams (each on its own connection) whose
/// readers never read, once all 2n hold an admission.
async fn stall_readers(
    http: &str,
    grpc: &str,
    n: usize,
) -> (
    Vec<std::net::TcpStream>,
    Vec<(
        zonoplan::grpc::pb::planner_client::PlannerClient<tonic::transport::Channel>,
        tonic::Streaming<zonoplan::grpc::pb::SessionEvent>,
    )>,
) {
    use std::io::Write;
    use zonoplan::grpc::pb;
    let body = serde_json::json!({"duration": 1000, "include_plans": true}).to_string();
    let mut rest = Vec::new();
    for _ in 0..n {
        let mut tcp = std::net::TcpStream::connect(http).unwrap();
        write!(
            tcp,
            "POST /v1/sessions HTTP/1.1\r\nHost: z\r\nAccept: application/x-ndjson\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
            body.len()
        )
        .unwrap();
        rest.push(tcp); // and never read
    }
    let mut streams = Vec::new();
    for _ in 0..n {
        let mut client = pb::planner_client::PlannerClient::connect(format!("http://{grpc}"))
            .await
            .unwrap();
        let stream = client
            .run_session(pb::SessionRequest {
                duration: Some(1000.0),
                include_plans: Some(true),
                ..Default::default()
            })
            .await
            .unwrap()
            .into_inner();
        streams.push((client, stream)); // and never polled
    }
    let end = Instant::now() + Duration::from_secs(30);
    while sample(&metrics_text(http).await, "zonoplan_requests_in_flight") < (2 * n) as f64 {
        assert!(
            Instant::now() < end,
            "the stalled sessions never all started"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    (rest, streams)
}
