//! Nodes die with the process that started them.
//!
//! `launch_scripts/ecosystem.sh` stops its nodes on exit, Ctrl-C and TERM,
//! but a `kill -9` of the script (a preempted cluster job, an OOM kill)
//! runs no trap: its nodes would be reparented and run on, holding the DDS
//! domain (the next ecosystem on it then refuses to start, seeing their
//! `/physics`). The workspace forbids `unsafe`, so `PR_SET_PDEATHSIG` is
//! out; instead every node watches its parent pid on a thread and, once it
//! changes (the parent died and the process was reparented), stops itself
//! as on SIGTERM: a `SIGTERM` to itself, so each node's own shutdown path
//! runs (the bag recorder finishes its bag), then a hard exit after a
//! grace period. A node started by pid 1 (a container's init, `setsid`
//! daemons) has no parent to lose and is not watched.

use std::time::Duration;

/// How often the parent pid is looked at.
const EVERY: Duration = Duration::from_millis(200);
/// How long the node's SIGTERM path has before the process exits anyway.
const GRACE: Duration = Duration::from_secs(3);

/// Starts the watch thread of this process (see the module docs); `node`
/// names it in the log line. Returns whether a watch was started.
pub fn exit_when_orphaned(node: &'static str) -> bool {
    let parent = std::os::unix::process::parent_id();
    if parent <= 1 {
        return false;
    }
    std::thread::Builder::new()
        .name("parent-watch".into())
        .spawn(move || {
            loop {
                std::thread::sleep(EVERY);
                let now = std::os::unix::process::parent_id();
                if now != parent {
                    tracing::error!(
                        node,
                        parent,
                        now,
                        "the process that started this node (pid {parent}) is gone: stopping"
                    );
                    break;
                }
            }
            let me = std::process::id().to_string();
            let _ = std::process::Command::new("kill")
                .args(["-s", "TERM", &me])
                .stdin(std::process::Stdio::null())
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .status();
            std::thread::sleep(GRACE);
            tracing::error!(
                node,
                "still running {GRACE:?} after the parent died: exiting"
            );
            std::process::exit(1);
        })
        .is_ok()
}
