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

impl SweepLock {
    /// Take the lock of the sweep folder `dir`. Refused while another live
    /// process holds it; a lock whose owner is gone is cleared.
    pub fn acquire(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join(LOCK_FILE);
        let me = std::process::id();
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    f.write_all(format!("{me}\n").as_bytes())
                        .and_then(|()| f.sync_all())
                        .map_err(SweepError::io(&path))?;
                    return Ok(Self { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let owner = std::fs::read_to_string(&path)
                        .ok()
                        .and_then(|t| t.trim().parse::<u32>().ok());
                    match owner {
                        Some(pid) if pid != me && pid_alive(pid) => {
                            return Err(SweepError::Locked {
                                dir: dir.to_path_buf(),
                                lock: path,
                                pid,
                            });
                        }
                        _ => {
                            tracing::debug!(lock = %path.display(), ?owner, "clearing a stale sweep lock");
                            match std::fs::remove_file(&path) {
                                Ok(()) => {}
                                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                                Err(e) => return Err(SweepError::io(&path)(e)),
                            }
                        }
                    }
                }
                Err(e) => return Err(SweepError::io(&path)(e)),
            }
        }
        Err(SweepError::Folder {
            dir: dir.to_path_buf(),
            message: format!("could not take {} (it keeps reappearing)", path.display()),
        })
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
