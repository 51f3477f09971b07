//! The listeners of the running service and its graceful shutdown: readiness flips first
//! while work is still served (the drain pause), then the listeners close, connections
//! drain (HTTP/1 `Connection: close`, HTTP/2 GOAWAY) and in-flight requests finish, all
//! within the shutdown timeout; then exit. The state both transports share is
//! [`crate::service::AppState`].

use std::net::SocketAddr;

use std::time::Duration;

use tokio::net::TcpListener;

use crate::service::AppState;

/// Where to listen.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    pub http: SocketAddr,
    pub grpc: SocketAddr,
    /// Pause between readiness flipping and the listeners closing, so load balancers see
    /// the 503 before connections are refused; requests are served as usual meanwhile.
    pub drain_delay: Duration,
}

/// Runs both transports on bound listeners until shutdown has begun and in-flight work has
/// finished. Tests bind 127.0.0.1:0 and pass the listeners in.
///
/// # Errors
/// If a listener fails.
pub async fn run(
    state: AppState,
    http: TcpListener,
    grpc: TcpListener,
    drain_delay: Duration,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    // The whole shutdown, from the signal to the last connection closed, is bounded by the
    // shutdown timeout: the drain pause takes its part of it first.
    let conn = state.conn_limits();
    let pause = drain_delay.min(conn.shutdown_timeout);
    let conn = crate::net::ConnLimits {
        shutdown_timeout: conn.shutdown_timeout.saturating_sub(pause),
        ..conn
    };
    let http_addr = http.local_addr()?;
    let grpc_addr = grpc.local_addr()?;
    tracing::info!(%http_addr, %grpc_addr, "zonoplan serving");
    let drained = {
        let signal = state.shutdown_signal();
        async move {
            signal.await;
            // Readiness already says no; work is still served as before, so that balancers
            // that go by readiness see it before the listeners close.
            tokio::time::sleep(pause).await;
            tracing::info!("drain pause over: closing the listeners");
        }
    };
    let (tx, _) = tokio::sync::broadcast::channel::<()>(1);
    let mut rx_http = tx.subscribe();
    let mut rx_grpc = tx.subscribe();
    let http_task = tokio::spawn(crate::http::serve(state.clone(), http, conn, async move {
        let _ = rx_http.recv().await;
    }));
    let grpc_task = tokio::spawn(crate::grpc::serve(state.clone(), grpc, conn, async move {
        let _ = rx_grpc.recv().await;
    }));
    drained.await;
    let _ = tx.send(());
    http_task.await??;
    grpc_task.await??;
    tracing::info!("zonoplan stopped");
    Ok(())
}

/// Waits for SIGTERM or SIGINT, then begins the shutdown of `state`.
pub async fn shutdown_on_signal(state: AppState) {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
    tracing::info!("shutdown signal received: readiness off, draining");
    state.begin_shutdown();
}

/// Binds both addresses (port 0 picks a free port).
///
/// # Errors
/// If an address cannot be bound.
pub async fn bind(cfg: &ServeConfig) -> std::io::Result<(TcpListener, TcpListener)> {
    Ok((
        TcpListener::bind(cfg.http).await?,
        TcpListener::bind(cfg.grpc).await?,
    ))
}
