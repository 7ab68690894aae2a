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
