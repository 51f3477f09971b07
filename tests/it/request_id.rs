//! Request IDs: a caller's `x-request-id` (REST header, gRPC metadata) is honoured when it is
//! 1 to 128 visible ASCII characters, else replaced by a fresh one; the ID is echoed in the
//! response headers (gRPC: metadata and trailers), in every problem+json body, and in the log
//! lines the request causes (the real binary's JSON logs).

use std::io::{BufRead, Read, Write};
use std::net::TcpStream;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use tonic::metadata::MetadataValue;
use zonoplan::grpc::pb;

use crate::serve_binary::{serving_event, sigterm, spawn, wait_exit};
use crate::support::grpc::{default_plan, planner};
use crate::support::http::client;
use crate::support::{plan_request, TestServer};

/// A fresh ID as the server makes them: 32 lowercase hex digits.
#[track_caller]
fn assert_fresh(id: &str) {
    assert_eq!(id.len(), 32, "{id:?}");
    assert!(
        id.bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b)),
        "{id:?}"
    );
}

fn header(res: &reqwest::Response) -> String {
    res.headers()["x-request-id"].to_str().unwrap().to_string()
}

#[tokio::test]
async fn rest_echoes_a_valid_id_in_the_header_and_every_problem() {
    let server = TestServer::default().await;
    let id = "req-0123456789_ABC.xyz~!#$%&'*+^`|:/?=@[]{}";
    // A reply that is not a problem: the header only.
    let res = client()
        .post(server.url("/v1/plan"))
        .header("x-request-id", id)
        .json(&plan_request())
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    assert_eq!(header(&res), id);
    // Problems of every origin: a handler's 400 and 422, the router's 404 and 405.
    let bad_json = client()
        .post(server.url("/v1/plan"))
        .header("x-request-id", id)
        .body("{")
        .send();
    let invalid = client()
        .post(server.url("/v1/plan"))
        .header("x-request-id", id)
        .json(&json!({"state": {"center": [0, 0]}, "reference": [0, 1]}))
        .send();
    let not_found = client()
        .get(server.url("/v1/nowhere"))
        .header("x-request-id", id)
        .send();
    let not_allowed = client()
        .delete(server.url("/v1/plan"))
        .header("x-request-id", id)
        .send();
    for (want, res) in [
        (400, bad_json),
        (422, invalid),
        (404, not_found),
        (405, not_allowed),
    ] {
        let res = res.await.unwrap();
        assert_eq!(res.status(), want);
        assert_eq!(header(&res), id);
        let v: Value = res.json().await.unwrap();
        assert_eq!(v["request_id"], id, "{v}");
        assert_eq!(v["status"], want, "the problem is otherwise unchanged: {v}");
    }
    // The longest ID honoured: 128 characters.
    let longest = "x".repeat(128);
    let res = client()
        .get(server.url("/healthz"))
        .header("x-request-id", &longest)
        .send()
        .await
        .unwrap();
    assert_eq!(header(&res), longest);
    server.stop().await;
}

#[tokio::test]
async fn rest_makes_an_id_when_there_is_none_or_it_is_bad() {
    let server = TestServer::default().await;
    let send = |value: Option<Vec<u8>>| {
        let mut req = client().get(server.url("/v1/nowhere"));
        if let Some(v) = value {
            req = req.header(
                "x-request-id",
                reqwest::header::HeaderValue::from_bytes(&v).unwrap(),
            );
        }
        req.send()
    };
    let none = send(None).await.unwrap();
    let first = header(&none);
    assert_fresh(&first);
    let v: Value = none.json().await.unwrap();
    assert_eq!(v["request_id"], first.as_str());
    let again = header(&send(None).await.unwrap());
    assert_fresh(&again);
    assert_ne!(first, again, "a fresh ID per request");

    let ten_kb = vec![b'a'; 10 * 1024];
    for bad in [
        b"tab\there".to_vec(),
        b"with space".to_vec(),
        "caf\u{e9}".as_bytes().to_vec(),
        vec![b'b'; 129],
        ten_kb,
    ] {
        let res = send(Some(bad.clone())).await.unwrap();
        assert_eq!(res.status(), 404);
        let id = header(&res);
        assert_fresh(&id);
        let text = res.text().await.unwrap();
        let v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["request_id"], id.as_str());
        let shown = String::from_utf8_lossy(&bad);
        assert!(!text.contains(shown.as_ref()), "the bad ID is never echoed");
    }

    // Control characters a client library refuses to send, on a raw connection: the request
    // is either refused by the HTTP parser (the connection closed) or answered with a fresh
    // ID, and the bad value is never echoed.
    for bad in [&b"a\x01b"[..], b"a\x1bb", b"a\x7fb", b"a\x00b"] {
        let mut s = TcpStream::connect(server.http).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        let mut head =
            b"GET /healthz HTTP/1.1\r\nhost: x\r\nconnection: close\r\nx-request-id: ".to_vec();
        head.extend_from_slice(bad);
        head.extend_from_slice(b"\r\n\r\n");
        s.write_all(&head).unwrap();
        let mut reply = Vec::new();
        let _ = s.read_to_end(&mut reply);
        let reply = String::from_utf8_lossy(&reply).to_string();
        // hyper's parser closes the connection without a reply, or answers.
        assert!(
            reply.is_empty() || reply.starts_with("HTTP/1.1 "),
            "{reply:?}"
        );
        assert!(
            !reply.contains(&*String::from_utf8_lossy(bad)),
            "the bad ID is never echoed: {reply:?}"
        );
        if let Some(line) = reply
            .lines()
            .find(|l| l.to_ascii_lowercase().starts_with("x-request-id:"))
        {
            assert_fresh(line["x-request-id:".len()..].trim());
        }
    }

    // Two IDs: neither is trusted.
    let res = client()
        .get(server.url("/healthz"))
        .header("x-request-id", "one")
        .header("x-request-id", "two")
        .send()
        .await
        .unwrap();
    assert_fresh(&header(&res));
    server.stop().await;
}

fn grpc_request<T>(msg: T, id: Option<&[u8]>) -> tonic::Request<T> {
    let mut req = tonic::Request::new(msg);
    if let Some(id) = id {
        req.metadata_mut()
            .insert("x-request-id", MetadataValue::try_from(id).unwrap());
    }
    req
}

fn metadata_id(m: &tonic::metadata::MetadataMap) -> String {
    m.get("x-request-id")
        .expect("x-request-id in the metadata")
        .to_str()
        .unwrap()
        .to_string()
}

#[tokio::test]
async fn grpc_echoes_the_id_in_metadata_and_trailers_and_replaces_bad_ones() {
    let server = TestServer::default().await;
    let mut c = planner(&server).await;
    // Unary: the response metadata (tonic merges the trailers in), and an error status.
    let res = c
        .plan(grpc_request(default_plan(), Some(b"grpc-id-1")))
        .await
        .unwrap();
    assert_eq!(metadata_id(res.metadata()), "grpc-id-1");
    let bad_plan = pb::PlanRequest::default();
    let status = c
        .plan(grpc_request(bad_plan, Some(b"grpc-id-2")))
        .await
        .unwrap_err();
    assert_eq!(status.code(), tonic::Code::InvalidArgument);
    assert_eq!(metadata_id(status.metadata()), "grpc-id-2");

    // A stream: the headers, then the trailers after the last message.
    let session = pb::SessionRequest {
        scenario: Some("wall-0.15".into()),
        duration: Some(0.5),
        ..Default::default()
    };
    let res = c
        .run_session(grpc_request(session.clone(), Some(b"grpc-stream-3")))
        .await
        .unwrap();
    assert_eq!(metadata_id(res.metadata()), "grpc-stream-3");
    let mut stream = res.into_inner();
    let mut messages = 0;
    while stream.message().await.unwrap().is_some() {
        messages += 1;
    }
    assert!(messages > 1);
    let trailers = stream.trailers().await.unwrap().expect("trailers");
    assert_eq!(metadata_id(&trailers), "grpc-stream-3");

    // None, or bad: a fresh ID, in the headers and in the trailers alike.
    let ten_kb = vec![b'z'; 10 * 1024];
    let bads: [Option<&[u8]>; 5] = [
        None,
        Some(b"tab\tin"),
        Some(b"sp ace"),
        Some(&[b'q'; 129]),
        Some(&ten_kb),
    ];
    let mut seen = Vec::new();
    for bad in bads {
        let res = c
            .run_session(grpc_request(session.clone(), bad))
            .await
            .unwrap();
        let id = metadata_id(res.metadata());
        assert_fresh(&id);
        let mut stream = res.into_inner();
        while stream.message().await.unwrap().is_some() {}
        let trailers = stream.trailers().await.unwrap().expect("trailers");
        assert_eq!(metadata_id(&trailers), id);
        seen.push(id);
    }
    seen.sort();
    seen.dedup();
    assert_eq!(seen.len(), 5, "a fresh ID per call");
    server.stop().await;
}

/// The JSON log lines of the real binary carry the ID in their `span`: a REST request, a gRPC
/// call, and a session stream's own warning (logged by the session's task when its reader
/// stalls).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn log_lines_carry_the_request_id() {
    let mut child = spawn(
        &[
            "serve",
            "--log-format",
            "json",
            "--http",
            "127.0.0.1:0",
            "--grpc",
            "127.0.0.1:0",
            "--write-timeout-ms",
            "300",
        ],
        &[("RUST_LOG", "info")],
    );
    let (event, reader) = serving_event(&mut child);
    let http = event["http_addr"].as_str().unwrap().to_string();
    let grpc = event["grpc_addr"].as_str().unwrap().to_string();
    let (tx, rx) = mpsc::channel::<Value>();
    std::thread::spawn(move || {
        for line in reader.lines().map_while(Result::ok) {
            if let Ok(v) = serde_json::from_str(&line) {
                if tx.send(v).is_err() {
                    break;
                }
            }
        }
    });

    let res = client()
        .post(format!("http://{http}/v1/plan"))
        .header("x-request-id", "log-rest-1")
        .json(&plan_request())
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    let mut c =
        zonoplan::grpc::pb::planner_client::PlannerClient::connect(format!("http://{grpc}"))
            .await
            .unwrap();
    c.plan(grpc_request(default_plan(), Some(b"log-grpc-2")))
        .await
        .unwrap();
    // A streamed session whose reader never reads: the session's task ends it after the
    // write timeout and says so in a warning.
    let stalled = c
        .run_session(grpc_request(
            pb::SessionRequest {
                duration: Some(1000.0),
                include_plans: Some(true),
                ..Default::default()
            },
            Some(b"log-stall-3"),
        ))
        .await
        .unwrap()
        .into_inner(); // and never polled
    let mut want = vec![
        ("request", "log-rest-1"),
        ("grpc request", "log-grpc-2"),
        (
            "session stream ended: the reader took no data within the write timeout",
            "log-stall-3",
        ),
    ];
    let end = Instant::now() + Duration::from_secs(60);
    while !want.is_empty() && Instant::now() < end {
        let Ok(v) = rx.recv_timeout(Duration::from_millis(200)) else {
            continue;
        };
        want.retain(|(message, id)| !(v["message"] == *message && v["span"]["request_id"] == *id));
    }
    assert!(want.is_empty(), "log lines not seen: {want:?}");
    drop((stalled, c));
    sigterm(&child);
    assert!(wait_exit(&mut child, Duration::from_secs(30)).success());
}
