//! The stop flag of a node: SIGINT or SIGTERM sets it, and the node's loop
//! ends at its next look. The handlers are registered before
//! [`stop_on_signals`] returns, so a signal sent right after start is not
//! missed; a thread of its own with a small tokio runtime waits for them.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::Context as _;

/// A flag that SIGINT or SIGTERM sets. With `grace`, a process still
/// running that long after the signal exits with status 130 (for a node
/// whose work cannot be interrupted, such as an evaluation batch).
pub fn stop_on_signals(grace: Option<Duration>) -> anyhow::Result<Arc<AtomicBool>> {
    use tokio::signal::unix::{SignalKind, signal};
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("building the signal runtime")?;
    let (mut term, mut int) = runtime
        .block_on(async {
            Ok::<_, std::io::Error>((
                signal(SignalKind::terminate())?,
                signal(SignalKind::interrupt())?,
            ))
        })
        .context("installing the SIGINT/SIGTERM handlers")?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            runtime.block_on(async {
                tokio::select! {
                    _ = term.recv() => tracing::info!("SIGTERM: stopping"),
                    _ = int.recv() => tracing::info!("SIGINT: stopping"),
                }
            });
            flag.store(true, Ordering::SeqCst);
            if let Some(grace) = grace {
                std::thread::sleep(grace);
                tracing::warn!("still busy {grace:?} after the signal: exiting now");
                std::process::exit(130);
            }
        })
        .context("starting the signal thread")?;
    Ok(stop)
}
