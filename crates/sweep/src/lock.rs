//! `DIR/sweep.lock`: one sweep process per folder.

use std::io::Write;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use crate::error::SweepError;

/// The lock file's name.
pub const LOCK_FILE: &str = "sweep.lock";

/// Held while this process runs the sweep; removed on drop.
#[derive(Debug)]
pub struct SweepLock {
    _held: HeldFile,
}

/// A lock file this process holds: an exclusive `flock` on it (the kernel
/// drops it when the process dies, however it dies), and the holder's pid
/// inside for the messages of whoever is refused.
#[derive(Debug)]
struct HeldFile {
    path: PathBuf,
    /// Open while held: closing it releases the lock.
    file: std::fs::File,
}

/// What taking a lock file found.
enum Take {
    /// Taken (locked, or a plain marker where the file system has no
    /// `flock` and the caller allows it).
    Taken(HeldFile),
    /// Another open file (another process, or another lease of this one)
    /// holds it; the pid its holder wrote, 0 if not (yet) readable.
    Held(u32),
}

/// Take the lock file `path`.
///
/// Liveness is the lock itself, never the pid in the file: two processes
/// starting together cannot both take it (a pid file written after its
/// creation can be read empty and cleared by the second), and a file left
/// by a killed owner is simply free. After locking, the file must still be
/// the one at `path` (a holder removes it on release, and a file opened
/// just before that removal is locked in vain), else it is tried again.
/// `unlocked_ok`: on a file system without `flock` (Lustre mounted without
/// it, some NFS setups) the file is taken as a plain marker instead of
/// failing.
fn take_lock_file(path: &Path, unlocked_ok: bool) -> std::io::Result<Take> {
    for _ in 0..10 {
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let owner = std::fs::read_to_string(path)
                    .ok()
                    .and_then(|t| t.trim().parse::<u32>().ok())
                    .unwrap_or(0);
                return Ok(Take::Held(owner));
            }
            Err(std::fs::TryLockError::Error(e)) if unlocked_ok && no_flock(&e) => {
                tracing::info!(
                    lock = %path.display(),
                    "this file system has no flock: the lock file is a marker only, so keep a second sweep off this folder yourself"
                );
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(e),
        }
        let held = file.metadata()?;
        let now = match std::fs::metadata(path) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(e),
        };
        if held.dev() != now.dev() || held.ino() != now.ino() {
            continue;
        }
        file.set_len(0)?;
        file.write_all(format!("{}\n", std::process::id()).as_bytes())?;
        file.sync_all()?;
        return Ok(Take::Taken(HeldFile {
            path: path.to_path_buf(),
            file,
        }));
    }
    Err(std::io::Error::other(format!(
        "could not take {} (it keeps being replaced)",
        path.display()
    )))
}

/// Whether `e` says the file system cannot `flock` (ENOSYS, EOPNOTSUPP,
/// ENOLCK).
fn no_flock(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::Unsupported
        || e.raw_os_error() == Some(nix::errno::Errno::ENOLCK as i32)
}

impl Drop for HeldFile {
    fn drop(&mut self) {
        // Removed while still locked, then unlocked by the close: a
        // process that opened it meanwhile finds it gone and tries again.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

impl SweepLock {
    /// Take the lock of the sweep folder `dir`. Refused while another
    /// process holds it; a lock file left by a process that is gone is free.
    pub fn acquire(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join(LOCK_FILE);
        match take_lock_file(&path, true).map_err(SweepError::io(&path))? {
            Take::Taken(held) => Ok(Self { _held: held }),
            Take::Held(pid) => Err(SweepError::Locked {
                dir: dir.to_path_buf(),
                lock: path,
                pid,
            }),
        }
    }
}

/// A ROS_DOMAIN_ID this process holds on this machine, so that concurrent
/// ecosystems (SLURM array tasks on one node, two sweeps) never share one:
/// a locked file per domain in `lease_dir` (the temp dir), removed on drop.
#[derive(Debug)]
pub struct DomainLease {
    /// The domain.
    pub domain: u32,
    _held: HeldFile,
}

/// The highest ROS_DOMAIN_ID (ROS 2's port mapping allows 0..=232 on Linux).
pub const MAX_DOMAIN: u32 = 232;

impl DomainLease {
    /// The first free domain of `base..=MAX_DOMAIN`. A lease file this
    /// process may not open (another user's, in a shared temp dir) counts
    /// as held.
    pub fn acquire(lease_dir: &Path, base: u32) -> Result<Self, SweepError> {
        for domain in base..=MAX_DOMAIN {
            let file = lease_dir.join(format!("spatial-ee-domain-{domain}.lock"));
            match take_lock_file(&file, false) {
                Ok(Take::Taken(held)) => {
                    return Ok(Self {
                        domain,
                        _held: held,
                    });
                }
                Ok(Take::Held(_)) => {}
                Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied => {}
                Err(e) => return Err(SweepError::io(&file)(e)),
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
        // A file left by a killed owner (no lock on it) is free.
        std::fs::write(d.path().join("spatial-ee-domain-232.lock"), "1\n").unwrap();
        let c = DomainLease::acquire(d.path(), 230).unwrap();
        assert_eq!(c.domain, 232);
        let e = DomainLease::acquire(d.path(), 230).unwrap_err().to_string();
        assert!(e.contains("230") && e.contains("232"), "{e}");
        drop(b);
        assert!(!d.path().join("spatial-ee-domain-231.lock").exists());
        assert_eq!(DomainLease::acquire(d.path(), 230).unwrap().domain, 231);
    }

    #[test]
    fn leases_taken_at_the_same_moment_are_all_distinct() {
        // The SLURM array's tasks start together: with the pid written
        // after the file's creation, a second task read it empty, cleared
        // it and took the same domain.
        let d = TestDir::new("lease-race");
        for _ in 0..20 {
            let start = std::sync::Barrier::new(8);
            let mut domains: Vec<u32> = std::thread::scope(|s| {
                let hands: Vec<_> = (0..8)
                    .map(|_| {
                        s.spawn(|| {
                            start.wait();
                            DomainLease::acquire(d.path(), 100).unwrap()
                        })
                    })
                    .collect();
                let leases: Vec<DomainLease> =
                    hands.into_iter().map(|h| h.join().unwrap()).collect();
                leases.iter().map(|l| l.domain).collect()
            });
            domains.sort_unstable();
            assert_eq!(domains, (100..108).collect::<Vec<_>>());
        }
    }

    #[test]
    fn leases_taken_and_released_over_and_over_are_never_shared() {
        // Releasing removes the file while others open it: a lease
        // locked on a file just removed must not count (the inode check).
        let d = TestDir::new("lease-churn");
        let in_use = std::sync::Mutex::new(std::collections::HashSet::new());
        std::thread::scope(|s| {
            for _ in 0..6 {
                s.spawn(|| {
                    for _ in 0..200 {
                        let lease = DomainLease::acquire(d.path(), 100).unwrap();
                        assert!(
                            in_use.lock().unwrap().insert(lease.domain),
                            "domain {} taken twice",
                            lease.domain
                        );
                        std::thread::yield_now();
                        in_use.lock().unwrap().remove(&lease.domain);
                        drop(lease);
                    }
                });
            }
        });
    }

    #[test]
    fn a_held_lock_refuses_a_second_sweep_and_a_left_file_is_free() {
        let d = TestDir::new("lock");
        let path = d.path().join(LOCK_FILE);
        let lock = SweepLock::acquire(d.path()).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap().trim(),
            std::process::id().to_string()
        );
        let e = SweepLock::acquire(d.path()).unwrap_err().chain();
        let me = format!("in use by the sweep of process {}", std::process::id());
        assert!(e.contains(&me), "{e}");
        drop(lock);
        assert!(!path.exists(), "the lock goes with its owner");
        // What a killed sweep leaves (its pid, or garbage) holds nothing.
        std::fs::write(&path, "1\n").unwrap();
        drop(SweepLock::acquire(d.path()).unwrap());
        std::fs::write(&path, "not a pid").unwrap();
        SweepLock::acquire(d.path()).unwrap();
    }
}
