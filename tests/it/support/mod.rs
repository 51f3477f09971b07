//! Starts the real server in-process on port 0 (listeners bound first, addresses read
//! back), for tests that talk to it with real HTTP and gRPC clients.
#![allow(dead_code)]

use std::net::SocketAddr;
use std::time::Duration;

use tokio::net::TcpListener;
use tokio::task::JoinHandle;
use zonoplan::server;
use zonoplan::service::runner::RunnerLimits;
use zonoplan::service::AppState;
use zonoplan::service::PlannerService;

pub struct TestServer {
    pub http: SocketAddr,
    pub grpc: SocketAddr,
    pub state: AppState,
    pub task: JoinHandle<Result<(), Box<dyn std::error::Error + Send + Sync>>>,
}

impl TestServer {
    pub async fn start(limits: RunnerLimits, drain: Duration) -> Self {
        let http_listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let grpc_listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let (http, grpc) = (
            http_listener.local_addr().unwrap(),
            grpc_listener.local_addr().unwrap(),
        );
        let state = AppState::new(PlannerService::default(), limits);
        let task = tokio::spawn(server::run(
            state.clone(),
            http_listener,
            grpc_listener,
            drain,
        ));
        Self {
            http,
            grpc,
            state,
            task,
        }
    }

    pub async fn default() -> Self {
        Self::start(RunnerLimits::default(), Duration::ZERO).await
    }

    pub fn url(&self, path: &str) -> String {
        format!("http://{}{}", self.http, path)
    }

    pub fn grpc_url(&self) -> String {
        format!("http://{}", self.grpc)
    }

    /// Begins shutdown and waits for both transports to finish.
    pub async fn stop(self) {
        self.state.begin_shutdown();
        tokio::time::timeout(Duration::from_secs(20), self.task)
            .await
            .expect("server stops in time")
            .expect("server task joins")
            .expect("server exits cleanly");
    }
}

/// The default scenario's state as a plan request.
pub fn plan_request() -> serde_json::Value {
    serde_json::json!({
        "state": {"center": [0.0, 0.0, 1.2566370614359172],
                  "generators": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]},
        "reference": [0.15, 2.0],
        "walls": {"x_min": null, "x_max": 0.22, "y_min": null, "y_max": null},
        "config": {"horizon": 4}
    })
}

/// Polls until `cond` holds or the timeout passes.
pub async fn eventually(timeout: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let end = tokio::time::Instant::now() + timeout;
    while tokio::time::Instant::now() < end {
        if cond() {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    cond()
}
