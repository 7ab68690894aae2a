//! Bags of the running ecosystem: the `bag_recorder` node's recorder
//! ([`record`]), and what `spatial-ee` does with a bag: republish it over
//! DDS ([`replay`]), draw the per-generation arena pictures from it
//! ([`render`]) and read what a video of a window needs ([`windows`]). The bag format itself is the transport-free `bag` crate;
//! [`types`] maps ROS type names to the message types.

pub mod record;
pub mod render;
pub mod replay;
pub mod types;
pub mod windows;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A flag that SIGINT or SIGTERM sets (watched by a thread of its own), so
/// the recorder finishes its bag and replay stops between messages.
pub fn stop_on_signal() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let mut term = runtime.block_on(async {
        tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
    })?;
    std::thread::spawn(move || {
        runtime.block_on(async move {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
            tracing::info!("signal: stopping");
            flag.store(true, Ordering::SeqCst);
        });
    });
    Ok(stop)
}
