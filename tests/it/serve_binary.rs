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
