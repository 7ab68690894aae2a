//! A test hook for the durability promise: with
//! `SPATIAL_EE_FAULT_ABORT_AFTER_WRITE=N` in the environment, the process
//! aborts (SIGABRT: no destructor runs, no buffer is flushed, as after a
//! kill -9) right after the N-th durable write of its run records: a
//! stream synced, a CSV row, a checkpoint or its previous copy, the
//! summary. A test runs N = 1, 2, ... in turn, each followed by a resume,
//! so every kill point between two writes is tried. Never set in a real
//! run.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

/// The variable that arms the hook.
pub const ABORT_AFTER_WRITE_ENV: &str = "SPATIAL_EE_FAULT_ABORT_AFTER_WRITE";

static WRITES: AtomicU64 = AtomicU64::new(0);

fn limit() -> Option<u64> {
    static LIMIT: OnceLock<Option<u64>> = OnceLock::new();
    *LIMIT.get_or_init(|| {
        std::env::var(ABORT_AFTER_WRITE_ENV)
            .ok()
            .and_then(|v| v.trim().parse().ok())
    })
}

/// Called after each durable write, naming what was written.
pub(crate) fn wrote(what: &str) {
    let Some(n) = limit() else { return };
    let k = WRITES.fetch_add(1, Ordering::SeqCst) + 1;
    if k == n {
        // stderr is unbuffered: the line is out before the abort.
        eprintln!("fault injection: aborting after durable write {k} ({what})");
        std::process::abort();
    }
}
