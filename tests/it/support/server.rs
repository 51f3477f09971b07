//! The real server in-process on port 0 (listeners bound first, addresses read back), for
//! tests that talk to it with real HTTP and gRPC clients.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use tokio::net::TcpListener;
use tokio::task::JoinHandle;
use zonoplan::server;
use zonoplan::service::gate::StepGate;
use zonoplan::service::runner::RunnerLimits;
use zonoplan::service::AppState;
use zonoplan::service::PlannerService;

pub struct TestServer {
    pub http: SocketAddr,
    pub grpc: SocketAddr,
    pub state: AppState,
    /// Open unless a test closes it: session steps wait here while it is closed.
    pub gate: Arc<StepGate>,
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
        let gate = StepGate::open();
        let state = AppState::new(PlannerService::default(), limits).with_step_gate(gate.clone());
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
            gate,
            task,
        }
    }

    pub async fn default() -> Self {
        Self::start(RunnerLimits::default(), Duration::ZERO).await
    }

    /// A server that runs one request at a time (one slot, one compute thread, 30 s
    /// budget), for tests of shedding.
    pub async fn one_slot() -> Self {
        let limits = RunnerLimits {
            max_in_flight: 1,
            compute_threads: 1,
            budget: Duration::from_secs(30),
        };
        Self::start(limits, Duration::ZERO).await
    }

    pub fn url(&self, path: &str) -> String {
        format!("http://{}{}", self.http, path)
    }

    pub fn grpc_url(&self) -> String {
        format!("http://{}", self.grpc)
    }

    /// Whether the number of requests in flight reaches `n` within 5 s.
    pub async fn in_flight_reaches(&self, n: usize) -> bool {
        eventually(Duration::from_secs(5), || {
            self.state.runner.in_flight() == n
        })
        .await
    }

    /// Whether `n` session steps are waiting at the gate within 5 s.
    pub async fn steps_held(&self, n: usize) -> bool {
        eventually(Duration::from_secs(5), || self.gate.held() == n).await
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
