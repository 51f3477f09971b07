//! A stop flag raised by Ctrl-C (SIGINT) or SIGTERM (a Kubernetes pod being stopped), so the
//! sweep ends cleanly with its finished runs journaled.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The flag, and a thread that raises it on the first signal.
///
/// # Errors
/// The signal handler could not be installed.
pub fn on_signal() -> Result<Arc<AtomicBool>, String> {
    let flag = Arc::new(AtomicBool::new(false));
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .build()
        .map_err(|e| format!("starting the signal handler: {e}"))?;
    // Registered here, before any run starts, so that an early signal is not missed.
    #[cfg(unix)]
    let mut term = {
        let _guard = runtime.enter();
        tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
            .map_err(|e| format!("installing the SIGTERM handler: {e}"))?
    };
    let raised = flag.clone();
    std::thread::Builder::new()
        .name("sweep-signal".into())
        .spawn(move || {
            runtime.block_on(async move {
                #[cfg(unix)]
                let term = term.recv();
                #[cfg(not(unix))]
                let term = std::future::pending::<Option<()>>();
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term => {}
                }
            });
            raised.store(true, Ordering::Relaxed);
        })
        .map_err(|e| format!("starting the signal handler: {e}"))?;
    Ok(flag)
}
