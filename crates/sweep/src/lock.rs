//! `DIR/sweep.lock`: one sweep process per folder.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::SweepError;
use crate::folder::pid_alive;

/// The lock file's name.
pub const LOCK_FILE: &str = "sweep.lock";

/// Held while this process runs the sweep; removed on drop.
#[derive(Debug)]
pub struct SweepLock {
    path: PathBuf,
}

/// A file holding its owner's pid, created exclusively: `Ok(Ok(path))`
/// when taken, `Ok(Err(pid))` while the live process `pid` holds it. A
/// file whose owner is gone is cleared and taken; one naming this process
/// counts as held when `own_holds` (a second lease of one process), as
/// stale otherwise (a pid reused after a reboot).
fn take_pid_file(path: &Path, own_holds: bool) -> Result<Result<PathBuf, u32>, SweepError> {
    let me = std::process::id();
    for _ in 0..3 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
        {
            Ok(mut f) => {
                f.write_all(format!("{me}\n").as_bytes())
                    .and_then(|()| f.sync_all())
                    .map_err(SweepError::io(path))?;
                return Ok(Ok(path.to_path_buf()));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let owner = std::fs::read_to_string(path)
                    .ok()
                    .and_then(|t| t.trim().parse::<u32>().ok());
                match owner {
                    Some(pid) if (pid != me || own_holds) && pid_alive(pid) => {
                        return Ok(Err(pid));
                    }
                    _ => {
                        tracing::debug!(lock = %path.display(), ?owner, "clearing a stale lock");
                        match std::fs::remove_file(path) {
                            Ok(()) => {}
                            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                            Err(e) => return Err(SweepError::io(path)(e)),
                        }
                    }
                }
            }
            Err(e) => return Err(SweepError::io(path)(e)),
        }
    }
    Err(SweepError::Folder {
        dir: path.parent().unwrap_or(path).to_path_buf(),
        message: format!("could not take {} (it keeps reappearing)", path.display()),
    })
}

impl SweepLock {
    /// Take the lock of the sweep folder `dir`. Refused while another live
    /// process holds it; a lock whose owner is gone is cleared.
    pub fn acquire(dir: &Path) -> Result<Self, SweepError> {
        match take_pid_file(&dir.join(LOCK_FILE), false)? {
            Ok(path) => Ok(Self { path }),
            Err(pid) => Err(SweepError::Locked {
                dir: dir.to_path_buf(),
                lock: dir.join(LOCK_FILE),
                pid,
            }),
        }
    }
}

/// A ROS_DOMAIN_ID this process holds on this machine, so that concurrent
/// ecosystems (SLURM array tasks on one node, two sweeps) never share one:
/// a pid file per domain in `lease_dir` (the temp dir), removed on drop.
#[derive(Debug)]
pub struct DomainLease {
    /// The domain.
    pub domain: u32,
    path: PathBuf,
}

/// The highest ROS_DOMAIN_ID (ROS 2's port mapping allows 0..=232 on Linux).
pub const MAX_DOMAIN: u32 = 232;

impl DomainLease {
    /// The first free domain of `base..=MAX_DOMAIN`.
    pub fn acquire(lease_dir: &Path, base: u32) -> Result<Self, SweepError> {
        for domain in base..=MAX_DOMAIN {
            let file = lease_dir.join(format!("spatial-ee-domain-{domain}.lock"));
            if let Ok(path) = take_pid_file(&file, true)? {
                return Ok(Self { domain, path });
            }
        }
        Err(SweepError::Folder {
            dir: lease_dir.to_path_buf(),
            message: format!(
                "every ROS_DOMAIN_ID from {base} to {MAX_DOMAIN} is held by a running ecosystem (spatial-ee-domain-*.lock)"
            ),
        })
    }
}

impl Drop for DomainLease {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

impl Drop for SweepLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdir::TestDir;

    #[test]
    fn domain_leases_are_distinct_while_held_and_freed_on_drop() {
        let d = TestDir::new("lease");
        let a = DomainLease::acquire(d.path(), 230).unwrap();
        let b = DomainLease::acquire(d.path(), 230).unwrap();
        assert_eq!((a.domain, b.domain), (230, 231));
        // A lease of a dead process is taken over.
        std::fs::write(d.path().join("spatial-ee-domain-232.lock"), "999999999\n").unwrap();
        let c = DomainLease::acquire(d.path(), 230).unwrap();
        assert_eq!(c.domain, 232);
        let e = DomainLease::acquire(d.path(), 230).unwrap_err().to_string();
        assert!(e.contains("230") && e.contains("232"), "{e}");
        drop(b);
        assert_eq!(DomainLease::acquire(d.path(), 230).unwrap().domain, 231);
    }

    #[test]
    fn a_live_owner_refuses_a_second_sweep_and_a_stale_lock_is_cleared() {
        let d = TestDir::new("lock");
        let path = d.path().join(LOCK_FILE);
        // pid 1 always lives.
        std::fs::write(&path, "1\n").unwrap();
        let e = SweepLock::acquire(d.path()).unwrap_err().chain();
        assert!(e.contains("in use by the sweep of process 1"), "{e}");
        // A pid that cannot exist (above pid_max) is stale.
        std::fs::write(&path, "2147483647\n").unwrap();
        let lock = SweepLock::acquire(d.path()).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap().trim(),
            std::process::id().to_string()
        );
        drop(lock);
        assert!(!path.exists(), "the lock goes with its owner");
        // Garbage is stale too.
        std::fs::write(&path, "not a pid").unwrap();
        SweepLock::acquire(d.path()).unwrap();
    }
}
