//! Connection-level defences of the real `zonoplan serve` binary: slow clients (a partial
//! request head, a body trickled a byte a second, half an HTTP/2 preface) are closed by the
//! read timeout, stalled stream readers by the write timeout, idle connections by the idle
//! timeout, and connections beyond the cap at once; ordinary plan requests from another
//! client keep succeeding throughout.

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use zonoplan::grpc::pb::{self, planner_client::PlannerClient};

use crate::support::requests::plan_request;

/// The real binary on free ports, stopped when dropped.
struct Server {
    child: Child,
    http: SocketAddr,
    grpc: SocketAddr,
}

impl Server {
    fn start(args: &[&str]) -> Self {
        use std::io::BufRead;
        let mut child = Command::new(env!("CARGO_BIN_EXE_zonoplan"))
            .args(["serve", "--log-format", "json", "--http", "127.0.0.1:0"])
            .args(["--grpc", "127.0.0.1:0"])
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("binary starts");
        let mut reader = std::io::BufReader::new(child.stderr.take().unwrap());
        let mut line = String::new();
        let event: Value = loop {
            line.clear();
            assert!(reader.read_line(&mut line).unwrap() > 0, "server exited");
            let v: Value = serde_json::from_str(&line).unwrap();
            if v["message"] == "zonoplan serving" {
                break v;
            }
        };
        // Keep draining the log so the server never blocks on a full pipe.
        std::thread::spawn(move || {
            let mut sink = String::new();
            while reader.read_line(&mut sink).map(|n| n > 0).unwrap_or(false) {
                sink.clear();
            }
        });
        let addr = |k: &str| event[k].as_str().unwrap().parse().unwrap();
        Self {
            http: addr("http_addr"),
            grpc: addr("grpc_addr"),
            child,
        }
    }

    fn url(&self, path: &str) -> String {
        format!("http://{}{}", self.http, path)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The value of one metric sample, e.g. `zonoplan_connections_refused_total{listener="http"}`.
fn metric(text: &str, sample: &str) -> f64 {
    text.lines()
        .find_map(|l| l.strip_prefix(sample)?.trim().parse().ok())
        .unwrap_or(0.0)
}

async fn metrics(server: &Server) -> String {
    reqwest::get(server.url("/metrics"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap()
}

/// Plans from another client while `busy` runs: every one must be 200. Returns the number
/// made and the slowest latency.
async fn plans_meanwhile(server: &Server, until: Instant) -> (usize, Duration) {
    let client = reqwest::Client::new();
    let (mut count, mut worst) = (0, Duration::ZERO);
    while Instant::now() < until {
        let started = Instant::now();
        let res = client
            .post(server.url("/v1/plan"))
            .json(&plan_request())
            .timeout(Duration::from_secs(20))
            .send()
            .await
            .expect("a plan request is answered");
        assert_eq!(
            res.status(),
            200,
            "{}",
            res.text().await.unwrap_or_default()
        );
        worst = worst.max(started.elapsed());
        count += 1;
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    (count, worst)
}

/// A socket that sent something and waits; `closed` is when the server closed it.
struct Slow {
    tcp: TcpStream,
    last_write: Instant,
    closed: Option<Instant>,
    trickle: bool,
}

impl Slow {
    fn open(addr: SocketAddr, first: &[u8], trickle: bool) -> Self {
        let mut tcp = TcpStream::connect(addr).unwrap();
        tcp.write_all(first).unwrap();
        tcp.set_nonblocking(true).unwrap();
        Self {
            tcp,
            last_write: Instant::now(),
            closed: None,
            trickle,
        }
    }

    /// Reads what is there (a 408 reply, say); notes the close.
    fn poll(&mut self) {
        if self.closed.is_some() {
            return;
        }
        let mut buf = [0u8; 4096];
        loop {
            match self.tcp.read(&mut buf) {
                Ok(0) => {
                    self.closed = Some(Instant::now());
                    return;
                }
                Ok(_) => continue,
                Err(e) if e.kind() == ErrorKind::WouldBlock => return,
                Err(_) => {
                    self.closed = Some(Instant::now());
                    return;
                }
            }
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_clients_are_closed_by_the_read_timeout_while_plans_succeed() {
    let server = Server::start(&["--read-timeout-ms", "1000", "--idle-timeout-ms", "30000"]);
    let (http, grpc) = (server.http, server.grpc);
    let slow = tokio::task::spawn_blocking(move || {
        let mut conns = Vec::new();
        for _ in 0..200 {
            conns.push(Slow::open(
                http,
                b"POST /v1/plan HTTP/1.1\r\nHost: zonoplan\r\nContent-Ty",
                false,
            ));
        }
        for _ in 0..20 {
            conns.push(Slow::open(
                http,
                b"POST /v1/plan HTTP/1.1\r\nHost: zonoplan\r\nContent-Type: application/json\r\nContent-Length: 400\r\n\r\n{",
                true,
            ));
        }
        for _ in 0..100 {
            // Half of the 24-byte HTTP/2 client preface.
            conns.push(Slow::open(grpc, b"PRI * HTTP/2", false));
        }
        let end = Instant::now() + Duration::from_secs(8);
        let mut next_trickle = Instant::now() + Duration::from_secs(1);
        while Instant::now() < end && conns.iter().any(|c| c.closed.is_none()) {
            let trickle_now = Instant::now() >= next_trickle;
            for c in &mut conns {
                c.poll();
                if trickle_now && c.trickle && c.closed.is_none() && c.tcp.write_all(b" ").is_ok() {
                    c.last_write = Instant::now();
                }
            }
            if trickle_now {
                next_trickle += Duration::from_secs(1);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        conns
    });
    let (plans, worst) = plans_meanwhile(&server, Instant::now() + Duration::from_secs(4)).await;
    let conns = slow.await.unwrap();
    let mut open = 0;
    for c in &conns {
        match c.closed {
            // A trickled body keeps writing, so its deadline runs from its head, not its last
            // byte: closed within the read timeout plus a second of the first write.
            Some(at) if !c.trickle => assert!(
                at.duration_since(c.last_write) <= Duration::from_millis(2000),
                "closed {:?} after the last write",
                at.duration_since(c.last_write)
            ),
            Some(_) => {}
            None => open += 1,
        }
    }
    assert_eq!(
        open,
        0,
        "{open} of {} slow connections still open",
        conns.len()
    );
    assert!(plans >= 20, "only {plans} plans");
    eprintln!("{plans} plans meanwhile, slowest {worst:?}");
    let text = metrics(&server).await;
    let closed_http = metric(
        &text,
        "zonoplan_connections_closed_total{listener=\"http\",reason=\"read_timeout\"}",
    );
    let closed_grpc = metric(
        &text,
        "zonoplan_connections_closed_total{listener=\"grpc\",reason=\"read_timeout\"}",
    );
    assert!(closed_http >= 200.0, "{closed_http}");
    assert!(closed_grpc >= 100.0, "{closed_grpc}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_trickled_body_is_cut_off_at_the_read_timeout() {
    let server = Server::start(&["--read-timeout-ms", "1000"]);
    let http = server.http;
    let (reply, elapsed) = tokio::task::spawn_blocking(move || {
        let mut tcp = TcpStream::connect(http).unwrap();
        let started = Instant::now();
        tcp.write_all(b"POST /v1/plan HTTP/1.1\r\nHost: z\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{").unwrap();
        tcp.set_read_timeout(Some(Duration::from_millis(200))).unwrap();
        let mut reply = Vec::new();
        let mut buf = [0u8; 1024];
        while started.elapsed() < Duration::from_secs(6) {
            let _ = tcp.write_all(b" ");
            match tcp.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => reply.extend_from_slice(&buf[..n]),
                Err(e) if e.kind() == ErrorKind::WouldBlock || e.kind() == ErrorKind::TimedOut => {}
                Err(_) => break,
            }
        }
        (String::from_utf8_lossy(&reply).into_owned(), started.elapsed())
    })
    .await
    .unwrap();
    assert!(reply.starts_with("HTTP/1.1 408"), "{reply}");
    assert!(reply.contains("problem+json"), "{reply}");
    assert!(elapsed <= Duration::from_millis(2500), "{elapsed:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idle_connections_are_closed_by_the_idle_timeout() {
    let server = Server::start(&["--idle-timeout-ms", "800"]);
    let http = server.http;
    let (reply, idle_for) = tokio::task::spawn_blocking(move || {
        let mut tcp = TcpStream::connect(http).unwrap();
        tcp.write_all(b"GET /healthz HTTP/1.1\r\nHost: z\r\n\r\n")
            .unwrap();
        tcp.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let mut buf = [0u8; 1024];
        let n = tcp.read(&mut buf).unwrap();
        let answered = Instant::now();
        // Then nothing: the server closes the kept-alive connection.
        let closed = tcp.read(&mut buf).map(|n| n == 0).unwrap_or(true);
        assert!(closed);
        (
            String::from_utf8_lossy(&buf[..n]).into_owned(),
            answered.elapsed(),
        )
    })
    .await
    .unwrap();
    assert!(reply.starts_with("HTTP/1.1 200"), "{reply}");
    assert!(
        idle_for >= Duration::from_millis(700) && idle_for <= Duration::from_millis(1800),
        "closed after {idle_for:?} idle"
    );
    let text = metrics(&server).await;
    assert!(
        metric(
            &text,
            "zonoplan_connections_closed_total{listener=\"http\",reason=\"idle_timeout\"}"
        ) >= 1.0
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_connection_cap_closes_the_next_connection_at_once() {
    let server = Server::start(&["--max-connections", "64"]);
    let http = server.http;
    let text = tokio::task::spawn_blocking(move || {
        let get = |tcp: &mut TcpStream, path: &str| -> String {
            write!(tcp, "GET {path} HTTP/1.1\r\nHost: z\r\n\r\n").unwrap();
            let mut reply = Vec::new();
            let mut buf = [0u8; 65536];
            // Read to the end of the (Content-Length) body.
            loop {
                let n = tcp.read(&mut buf).unwrap();
                assert!(n > 0, "closed");
                reply.extend_from_slice(&buf[..n]);
                let text = String::from_utf8_lossy(&reply);
                if let Some((head, body)) = text.split_once("\r\n\r\n") {
                    let len: usize = head
                        .lines()
                        .find_map(|l| {
                            l.to_ascii_lowercase()
                                .strip_prefix("content-length:")
                                .map(|v| v.trim().parse().unwrap())
                        })
                        .unwrap();
                    if body.len() >= len {
                        return text.into_owned();
                    }
                }
            }
        };
        let mut first: Vec<TcpStream> = (0..64)
            .map(|_| {
                let mut tcp = TcpStream::connect(http).unwrap();
                tcp.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
                assert!(get(&mut tcp, "/healthz").starts_with("HTTP/1.1 200"));
                tcp
            })
            .collect();
        // The 65th: accepted by the kernel, then closed by the server before any byte.
        let mut extra = TcpStream::connect(http).unwrap();
        extra
            .set_read_timeout(Some(Duration::from_secs(2)))
            .unwrap();
        let started = Instant::now();
        let mut buf = [0u8; 16];
        let _ = extra.write_all(b"GET /healthz HTTP/1.1\r\nHost: z\r\n\r\n");
        let closed = matches!(extra.read(&mut buf), Ok(0) | Err(_));
        assert!(closed, "the 65th connection was served");
        assert!(started.elapsed() < Duration::from_millis(1500));
        // The first 64 are still served normally.
        for tcp in &mut first {
            assert!(get(tcp, "/healthz").starts_with("HTTP/1.1 200"));
        }
        get(&mut first[0], "/metrics")
    })
    .await
    .unwrap();
    assert_eq!(
        metric(
            &text,
            "zonoplan_connections_refused_total{listener=\"http\"}"
        ),
        1.0
    );
    assert_eq!(
        metric(&text, "zonoplan_connections_open{listener=\"http\"}"),
        64.0
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn stalled_stream_readers_never_hold_the_compute_slots() {
    // Two compute slots; three stalled readers per transport, more than the slots.
    let server = Server::start(&["--compute-threads", "2", "--write-timeout-ms", "1500"]);
    let body = json!({"duration": 1000, "include_plans": true}).to_string();
    let mut rest = Vec::new();
    for _ in 0..3 {
        let mut tcp = TcpStream::connect(server.http).unwrap();
        write!(
            tcp,
            "POST /v1/sessions HTTP/1.1\r\nHost: z\r\nAccept: application/x-ndjson\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
            body.len()
        )
        .unwrap();
        rest.push(tcp); // and never read
    }
    let mut grpc = Vec::new();
    for _ in 0..3 {
        let mut client = PlannerClient::connect(format!("http://{}", server.grpc))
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
        grpc.push((client, stream)); // and never polled
    }
    // Plans keep answering while the six readers stall (their sessions fill the socket and
    // HTTP/2 buffers first, several MB each) and past their write timeout.
    let started = Instant::now();
    let (mut plans, mut worst) = (0, Duration::ZERO);
    let (rest_closed, grpc_ended) = loop {
        let (n, w) = plans_meanwhile(&server, Instant::now() + Duration::from_secs(2)).await;
        plans += n;
        worst = worst.max(w);
        let text = metrics(&server).await;
        let rest_closed = metric(
            &text,
            "zonoplan_connections_closed_total{listener=\"http\",reason=\"write_timeout\"}",
        );
        let grpc_ended = metric(
            &text,
            "zonoplan_stream_write_timeouts_total{transport=\"grpc\"}",
        );
        if (rest_closed >= 3.0 && grpc_ended >= 3.0) || started.elapsed() > Duration::from_secs(60)
        {
            for line in text
                .lines()
                .filter(|l| l.contains("timeout") && !l.starts_with('#'))
            {
                eprintln!("{line}");
            }
            break (rest_closed, grpc_ended);
        }
    };
    eprintln!(
        "{plans} plans in {:?} while 6 readers stalled, slowest {worst:?}",
        started.elapsed()
    );
    // Every stalled REST reader's connection was closed by the write timeout (its stream
    // may have noticed first and counted too), every gRPC stream was ended by it.
    assert_eq!(rest_closed, 3.0);
    assert_eq!(grpc_ended, 3.0);
    assert!(worst < Duration::from_secs(2), "a plan took {worst:?}");
    // A stalled gRPC reader that reads again gets what was buffered, then an error: the
    // write timeout closed its HTTP/2 connection, as it closes a stalled REST one.
    let (_client, mut stream) = grpc.pop().unwrap();
    let mut steps = 0;
    let status = loop {
        match stream.message().await {
            Ok(Some(_)) => steps += 1,
            Ok(None) => panic!("the stream ended without a status after {steps} steps"),
            Err(status) => break status,
        }
    };
    assert_ne!(status.code(), tonic::Code::Ok, "{status:?}");
    assert!(steps < 10_000, "{steps}");
    let text = metrics(&server).await;
    assert_eq!(
        metric(
            &text,
            "zonoplan_connections_closed_total{listener=\"grpc\",reason=\"write_timeout\"}"
        ),
        3.0
    );
    drop(rest);
}
