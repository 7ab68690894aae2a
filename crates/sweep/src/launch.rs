//! One run of a sweep as a child process: the command line, the run
//! folder's markers, stopping it with everything it started.
//!
//! Each child is the leader of its own process group, so stopping it
//! (`killpg`) also stops what it started (ecosystem.sh's nodes), and a
//! Ctrl-C on the terminal reaches the sweep only, which then stops its
//! children in order. When `setpriv` (util-linux) is there, the child is
//! started through `setpriv --pdeathsig TERM`, so even a sweep killed with
//! SIGKILL takes its children down (a parent-death signal without
//! `unsafe` in this process).

use std::io::{Read, Seek, SeekFrom, Write};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nix::sys::signal::{Signal, killpg};
use nix::unistd::Pid;

use crate::error::SweepError;
use crate::folder::{
    FAILED_FILE, FailedMarker, RUNNING_FILE, RunEntry, RunningMarker, STDERR_FILE, Sweep,
    host_name, unix_now, write_atomic,
};

/// How a run is executed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Driver {
    /// `spatial-ee run` in one process.
    InProcess,
    /// `bash ecosystem.sh`: the ROS 2 ecosystem over DDS, each worker slot
    /// on its own `ROS_DOMAIN_ID` (`domains[slot]`, leased with
    /// [`crate::DomainLease`] so no other ecosystem on the machine has it).
    Ecosystem {
        /// `launch_scripts/ecosystem.sh`.
        script: PathBuf,
        /// Controller processes per run.
        controllers: usize,
        /// ROS_DOMAIN_ID of each worker slot.
        domains: Vec<u32>,
    },
}

/// What starts the runs of a sweep.
#[derive(Debug, Clone)]
pub struct Launcher {
    /// The `spatial-ee` binary (absolute; its folder also holds the node
    /// binaries the ecosystem driver starts).
    pub binary: PathBuf,
    /// In process or as the ecosystem.
    pub driver: Driver,
    /// Evaluation threads per run (None: the config's).
    pub threads: Option<usize>,
    /// Seconds a stopped child gets between SIGTERM and SIGKILL.
    pub grace: Duration,
}

/// How one attempt of a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunResult {
    /// `summary.json` was written.
    Done {
        /// Wall seconds of this attempt.
        wall_s: f64,
    },
    /// It failed; the marker was written.
    Failed(FailedMarker),
    /// The sweep was stopped while it ran; it stays resumable.
    Stopped,
    /// It had finished already; nothing was started.
    Skipped,
}

/// Lines of the child's stderr kept in `sweep-failed.json`.
const TAIL_LINES: usize = 30;
/// At most this many bytes of stderr are read for the tail.
const TAIL_BYTES: u64 = 16 * 1024;

fn setpriv() -> Option<&'static Path> {
    let p = Path::new("/usr/bin/setpriv");
    p.exists().then_some(p)
}

impl Launcher {
    /// The command of one attempt of `run` in worker slot `slot`.
    pub fn command(&self, sweep: &Sweep, run: &RunEntry, resume: bool, slot: usize) -> Command {
        let run_dir = sweep.run_dir(run);
        let mut args: Vec<std::ffi::OsString> = Vec::new();
        let program: PathBuf = match &self.driver {
            Driver::InProcess => {
                args.push("run".into());
                if resume {
                    args.push("--resume".into());
                    args.push(run_dir.clone().into());
                } else {
                    args.push(sweep.base_file().into());
                    args.push("--seed".into());
                    args.push(run.seed.to_string().into());
                    for s in &run.sets {
                        args.push("--set".into());
                        args.push(s.into());
                    }
                    args.push("--out".into());
                    args.push(run_dir.clone().into());
                }
                if let Some(t) = self.threads {
                    args.push("--threads".into());
                    args.push(t.to_string().into());
                }
                self.binary.clone()
            }
            Driver::Ecosystem {
                script,
                controllers,
                ..
            } => {
                args.push(script.clone().into());
                if resume {
                    args.push("--resume".into());
                    args.push(run_dir.clone().into());
                } else {
                    args.push(sweep.base_file().into());
                    args.push("--seed".into());
                    args.push(run.seed.to_string().into());
                    for s in &run.sets {
                        args.push("--set".into());
                        args.push(s.into());
                    }
                    if let Some(t) = self.threads {
                        args.push("--set".into());
                        args.push(format!("threads={t}").into());
                    }
                    args.push("--out".into());
                    args.push(run_dir.clone().into());
                }
                args.push("--controllers".into());
                args.push(controllers.to_string().into());
                PathBuf::from("bash")
            }
        };
        let mut cmd = match setpriv() {
            Some(sp) => {
                let mut c = Command::new(sp);
                c.arg("--pdeathsig").arg("TERM").arg(&program);
                c
            }
            None => Command::new(&program),
        };
        cmd.args(&args);
        if let Driver::Ecosystem { domains, .. } = &self.driver {
            // One domain per worker slot: the pool's slots are 0..workers.
            cmd.env("ROS_DOMAIN_ID", domains[slot].to_string());
            if let Some(bins) = self.binary.parent() {
                cmd.env("SPATIAL_EE_BIN_DIR", bins);
            }
        }
        cmd.process_group(0)
            .stdin(Stdio::null())
            .stdout(Stdio::null());
        cmd
    }

    /// Run one attempt of `run` in worker slot `slot` to its end, or until
    /// `stop` is set. `started` is called once the child runs, with its
    /// pid and whether it resumes a checkpoint.
    pub fn run_one(
        &self,
        sweep: &Sweep,
        run: &RunEntry,
        slot: usize,
        stop: &AtomicBool,
        started: &mut dyn FnMut(u32, bool),
    ) -> Result<RunResult, SweepError> {
        let dir = sweep.run_dir(run);
        if dir.join(record::SUMMARY_FILE).exists() {
            return Ok(RunResult::Skipped);
        }
        let attempt = previous_attempts(&dir) + 1;
        let resume = dir.join(record::CHECKPOINT_FILE).exists();
        if !resume {
            clear_run_dir(&dir)?;
        }
        std::fs::create_dir_all(&dir).map_err(SweepError::io(&dir))?;
        remove_if_present(&dir.join(FAILED_FILE))?;

        let log_path = dir.join(STDERR_FILE);
        let mut log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .map_err(SweepError::io(&log_path))?;
        let log_start = log
            .seek(SeekFrom::End(0))
            .map_err(SweepError::io(&log_path))?;
        let mut cmd = self.command(sweep, run, resume, slot);
        writeln!(
            log,
            "=== sweep attempt {attempt} at unix {}: {cmd:?}",
            unix_now()
        )
        .map_err(SweepError::io(&log_path))?;
        let child_log = log.try_clone().map_err(SweepError::io(&log_path))?;
        cmd.stderr(child_log);

        let t0 = Instant::now();
        let mut child = cmd.spawn().map_err(|source| SweepError::Spawn {
            program: format!("{:?}", cmd.get_program()),
            source,
        })?;
        let pid = child.id();
        let marker = RunningMarker {
            pid,
            started: unix_now(),
            host: host_name(),
            attempt,
            slurm_job: crate::slurm::own_job(),
        };
        let running = dir.join(RUNNING_FILE);
        let text = serde_json::to_string(&marker).unwrap_or_default();
        if let Err(e) = write_atomic(&running, text.as_bytes()) {
            stop_group(&mut child, self.grace);
            return Err(e);
        }
        started(pid, resume);

        let status = loop {
            match child.try_wait() {
                Ok(Some(status)) => break Some(status),
                Ok(None) => {}
                Err(e) => {
                    tracing::debug!(pid, error = %e, "try_wait failed");
                    break None;
                }
            }
            if stop.load(Ordering::SeqCst) {
                stop_group(&mut child, self.grace);
                remove_if_present(&running)?;
                return Ok(RunResult::Stopped);
            }
            std::thread::sleep(Duration::from_millis(100));
        };
        // The leader is gone; whatever it left in its group goes too.
        let _ = killpg(group_of(pid), Signal::SIGKILL);
        let wall_s = t0.elapsed().as_secs_f64();
        remove_if_present(&running)?;

        if dir.join(record::SUMMARY_FILE).exists() {
            return Ok(RunResult::Done { wall_s });
        }
        if stop.load(Ordering::SeqCst) {
            // Killed by the same Ctrl-C that stops the sweep.
            return Ok(RunResult::Stopped);
        }
        let mut tail = stderr_tail(&log_path, log_start);
        if status.is_some_and(|s| s.success()) {
            tail.push_str("\n(the run exited 0 but wrote no summary.json)");
        }
        let failed = FailedMarker {
            exit_code: status.and_then(|s| s.code()),
            signal: status.and_then(|s| s.signal()),
            stderr_tail: tail,
            attempt,
        };
        let text = serde_json::to_string_pretty(&failed).unwrap_or_default();
        write_atomic(&dir.join(FAILED_FILE), text.as_bytes())?;
        Ok(RunResult::Failed(failed))
    }
}

fn group_of(pid: u32) -> Pid {
    Pid::from_raw(i32::try_from(pid).unwrap_or(i32::MAX))
}

/// SIGTERM to the child's process group, SIGKILL after `grace`; reaped.
pub fn stop_group(child: &mut Child, grace: Duration) {
    let pgid = group_of(child.id());
    let _ = killpg(pgid, Signal::SIGTERM);
    let deadline = Instant::now() + grace;
    while Instant::now() < deadline {
        if let Ok(Some(_)) = child.try_wait() {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = killpg(pgid, Signal::SIGKILL);
    let _ = child.kill();
    let _ = child.wait();
}

fn previous_attempts(dir: &Path) -> u32 {
    let marker = |name: &str| -> u32 {
        std::fs::read_to_string(dir.join(name))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v.get("attempt").and_then(serde_json::Value::as_u64))
            .map_or(0, |a| u32::try_from(a).unwrap_or(u32::MAX))
    };
    marker(FAILED_FILE).max(marker(RUNNING_FILE))
}

fn remove_if_present(path: &Path) -> Result<(), SweepError> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(SweepError::io(path)(e)),
    }
}

/// Remove a run folder's partial records (a run killed before its first
/// checkpoint cannot resume), keeping the sweep's own log and markers.
fn clear_run_dir(dir: &Path) -> Result<(), SweepError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries {
        let e = e.map_err(SweepError::io(dir))?;
        let name = e.file_name();
        if name.to_string_lossy().starts_with("sweep-") {
            continue;
        }
        let path = e.path();
        let result = if e.file_type().is_ok_and(|t| t.is_dir()) {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        result.map_err(SweepError::io(&path))?;
    }
    Ok(())
}

/// The last lines the child wrote to `log` after `from`.
fn stderr_tail(log: &Path, from: u64) -> String {
    let Ok(mut f) = std::fs::File::open(log) else {
        return String::new();
    };
    let len = f.metadata().map_or(0, |m| m.len());
    let start = from.max(len.saturating_sub(TAIL_BYTES));
    if f.seek(SeekFrom::Start(start)).is_err() {
        return String::new();
    }
    let mut bytes = Vec::new();
    let _ = f.read_to_end(&mut bytes);
    let text = String::from_utf8_lossy(&bytes);
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with("=== sweep attempt"))
        .collect();
    lines[lines.len().saturating_sub(TAIL_LINES)..].join("\n")
}
