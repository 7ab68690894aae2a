//! The SLURM backend: a job array whose tasks each run
//! `spatial-ee sweep task DIR INDEX...`, written to `DIR/slurm/sweep.sbatch`;
//! submission records the job in `DIR/slurm/jobs.json`; job states from
//! `squeue`/`sacct` when they exist. Nothing assumes a shared home: the
//! script names the binary and the sweep folder by absolute path, and each
//! task reads and writes only inside DIR.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::error::{SlurmFailure, SweepError};
use crate::folder::{Sweep, unix_now, write_atomic};

/// The backend's folder inside the sweep folder.
pub const SLURM_DIR: &str = "slurm";
/// The job array script.
pub const SCRIPT_FILE: &str = "sweep.sbatch";
/// The submitted jobs.
pub const JOBS_FILE: &str = "jobs.json";

/// Resources and layout of the job array.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmOptions {
    /// The `spatial-ee` binary as the compute nodes see it (absolute).
    pub binary: PathBuf,
    /// Runs per array task (1: one task per run).
    pub runs_per_task: usize,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time` (e.g. `04:00:00`).
    pub time: Option<String>,
    /// `--cpus-per-task`; also each run's evaluation threads.
    pub cpus_per_task: usize,
    /// `--mem` (e.g. `2G`).
    pub mem: Option<String>,
    /// More arguments of `spatial-ee sweep task` (the driver's settings,
    /// e.g. `--controllers 1 --domain-base 40`).
    pub task_args: Vec<String>,
}

/// One submitted array, in `jobs.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobRecord {
    /// The SLURM job id of the array.
    pub job_id: String,
    /// Unix seconds of the submission.
    pub submitted: u64,
    /// The run indices of each array task.
    pub tasks: Vec<Vec<usize>>,
    /// The script submitted.
    pub script: PathBuf,
}

/// Quote `s` for bash.
fn sh(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-=+,:@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// Group `indices` into tasks of `per_task` runs.
pub fn tasks_of(indices: &[usize], per_task: usize) -> Vec<Vec<usize>> {
    indices
        .chunks(per_task.max(1))
        .map(<[usize]>::to_vec)
        .collect()
}

/// Write `DIR/slurm/sweep.sbatch` for the runs `indices`; returns its path
/// and the task table.
pub fn write_script(
    sweep: &Sweep,
    indices: &[usize],
    opts: &SlurmOptions,
) -> Result<(PathBuf, Vec<Vec<usize>>), SweepError> {
    let dir = sweep.dir().join(SLURM_DIR);
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(SweepError::io(&logs))?;
    let tasks = tasks_of(indices, opts.runs_per_task);
    if tasks.is_empty() {
        return Err(SweepError::Folder {
            dir: sweep.dir().to_path_buf(),
            message: "no run is missing: nothing to submit".into(),
        });
    }
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "#SBATCH --job-name={}\n",
        sh(&format!("sweep-{}", sweep.file().name))
    ));
    s.push_str(&format!("#SBATCH --array=0-{}\n", tasks.len() - 1));
    s.push_str(&format!("#SBATCH --output={}/%A_%a.out\n", logs.display()));
    s.push_str(&format!("#SBATCH --cpus-per-task={}\n", opts.cpus_per_task));
    if let Some(p) = &opts.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &opts.time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    if let Some(m) = &opts.mem {
        s.push_str(&format!("#SBATCH --mem={m}\n"));
    }
    s.push_str(&format!(
        "# Written by `spatial-ee sweep` for {} runs of sweep `{}`: array task t runs\n# the run indices tasks[t] of {}/sweep.yaml, one after the other.\n",
        indices.len(),
        sweep.file().name,
        sweep.dir().display()
    ));
    s.push_str("set -euo pipefail\ntasks=(\n");
    for t in &tasks {
        let list: Vec<String> = t.iter().map(ToString::to_string).collect();
        s.push_str(&format!("  \"{}\"\n", list.join(" ")));
    }
    s.push_str(")\n");
    s.push_str(&format!(
        "exec {} sweep task {} ${{tasks[$SLURM_ARRAY_TASK_ID]}} --threads {}{}\n",
        sh(&opts.binary.display().to_string()),
        sh(&sweep.dir().display().to_string()),
        opts.cpus_per_task,
        opts.task_args
            .iter()
            .map(|a| format!(" {}", sh(a)))
            .collect::<String>()
    ));
    let path = dir.join(SCRIPT_FILE);
    write_atomic(&path, s.as_bytes())?;
    Ok((path, tasks))
}

/// What a command printed, run with a deadline.
struct Output {
    success: bool,
    stdout: String,
    stderr: String,
}

fn run_with_deadline(mut cmd: Command, timeout: Duration) -> Result<Output, SweepError> {
    let line = format!("{cmd:?}");
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|source| SweepError::Spawn {
            program: line.clone(),
            source,
        })?;
    // Read both pipes while waiting, so a long answer cannot block it.
    fn drain(pipe: Option<impl Read + Send + 'static>) -> std::thread::JoinHandle<String> {
        std::thread::spawn(move || {
            let mut s = String::new();
            if let Some(mut p) = pipe {
                let _ = p.read_to_string(&mut s);
            }
            s
        })
    }
    let out_t = drain(child.stdout.take());
    let err_t = drain(child.stderr.take());
    let deadline = Instant::now() + timeout;
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(20)),
            Ok(None) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(SweepError::Slurm {
                    command: line,
                    failure: SlurmFailure::NoAnswer(timeout.as_secs()),
                });
            }
            Err(e) => {
                return Err(SweepError::Slurm {
                    command: line,
                    failure: SlurmFailure::Wait(e),
                });
            }
        }
    };
    Ok(Output {
        success: status.success(),
        stdout: out_t.join().unwrap_or_default(),
        stderr: err_t.join().unwrap_or_default(),
    })
}

/// Whether `program` is on PATH.
pub fn on_path(program: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join(program).is_file()))
}

/// Submit `script` with `sbatch --parsable`; record the job in `jobs.json`.
pub fn submit(
    sweep: &Sweep,
    script: &Path,
    tasks: Vec<Vec<usize>>,
) -> Result<JobRecord, SweepError> {
    let command = format!("sbatch --parsable {}", script.display());
    if !on_path("sbatch") {
        return Err(SweepError::Slurm {
            command,
            failure: SlurmFailure::NotInstalled,
        });
    }
    let mut cmd = Command::new("sbatch");
    cmd.arg("--parsable").arg(script);
    let out = run_with_deadline(cmd, Duration::from_secs(60))?;
    if !out.success {
        return Err(SweepError::Slurm {
            command,
            failure: SlurmFailure::Refused(out.stderr.trim().to_string()),
        });
    }
    let job_id = out
        .stdout
        .trim()
        .split(';')
        .next()
        .unwrap_or("")
        .to_string();
    if job_id.is_empty() || !job_id.chars().all(|c| c.is_ascii_digit()) {
        return Err(SweepError::Slurm {
            command,
            failure: SlurmFailure::Unexpected(out.stdout.trim().to_string()),
        });
    }
    let record = JobRecord {
        job_id,
        submitted: unix_now(),
        tasks,
        script: script.to_path_buf(),
    };
    let mut jobs = read_jobs(sweep);
    jobs.push(record.clone());
    let path = sweep.dir().join(SLURM_DIR).join(JOBS_FILE);
    let text = serde_json::to_string_pretty(&jobs).unwrap_or_default();
    write_atomic(&path, text.as_bytes())?;
    Ok(record)
}

/// The jobs recorded in `DIR/slurm/jobs.json` (none if absent).
pub fn read_jobs(sweep: &Sweep) -> Vec<JobRecord> {
    std::fs::read_to_string(sweep.dir().join(SLURM_DIR).join(JOBS_FILE))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default()
}

/// The states of the array tasks of `job_id` (`(task id, state)`), from
/// `squeue` while queued or running, else from `sacct`; empty when neither
/// tool exists or knows the job.
pub fn job_states(job_id: &str) -> Vec<(String, String)> {
    let mut states = Vec::new();
    if on_path("squeue") {
        let mut cmd = Command::new("squeue");
        cmd.args(["-h", "-r", "-j", job_id, "-o", "%i|%T"]);
        if let Ok(out) = run_with_deadline(cmd, Duration::from_secs(20)) {
            states.extend(parse_pairs(&out.stdout));
        }
    }
    if on_path("sacct") {
        let mut cmd = Command::new("sacct");
        cmd.args(["-n", "-X", "-P", "-j", job_id, "-o", "JobID,State"]);
        if let Ok(out) = run_with_deadline(cmd, Duration::from_secs(20)) {
            for (id, state) in parse_pairs(&out.stdout) {
                if !states.iter().any(|(i, _)| *i == id) {
                    states.push((id, state));
                }
            }
        }
    }
    states
}

/// The SLURM job this process runs in, as `squeue -j` names it: the
/// array task (`JOB_TASK`) or the job; None outside SLURM.
pub fn own_job() -> Option<String> {
    let var = |k: &str| std::env::var(k).ok().filter(|v| !v.trim().is_empty());
    match (var("SLURM_ARRAY_JOB_ID"), var("SLURM_ARRAY_TASK_ID")) {
        (Some(job), Some(task)) => Some(format!("{job}_{task}")),
        _ => var("SLURM_JOB_ID"),
    }
}

/// Whether SLURM job `job` is still queued or running, by `squeue`:
/// `Some(false)` when the controller lists it in no live state or no
/// longer knows it, None when that cannot be told (no `squeue`, no answer
/// from the controller in 20 s).
pub fn job_alive(job: &str) -> Option<bool> {
    if !on_path("squeue") {
        return None;
    }
    let mut cmd = Command::new("squeue");
    cmd.args(["-h", "-j", job, "-o", "%T"]);
    let out = run_with_deadline(cmd, Duration::from_secs(20)).ok()?;
    alive_from_squeue(&out)
}

/// The reading of `squeue -h -j JOB -o %T`: a state line is a live job
/// (squeue lists pending, running, suspended and completing jobs, and
/// finished ones briefly as COMPLETED, FAILED, ...); nothing, or "Invalid
/// job id" once the controller forgot it, is a job that ended.
fn alive_from_squeue(out: &Output) -> Option<bool> {
    const ENDED: [&str; 8] = [
        "COMPLETED",
        "FAILED",
        "CANCELLED",
        "TIMEOUT",
        "NODE_FAIL",
        "PREEMPTED",
        "OUT_OF_MEMORY",
        "BOOT_FAIL",
    ];
    if !out.success {
        return out
            .stderr
            .to_ascii_lowercase()
            .contains("invalid job id")
            .then_some(false);
    }
    let live = out
        .stdout
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .any(|state| !ENDED.contains(&state));
    Some(live)
}

fn parse_pairs(text: &str) -> Vec<(String, String)> {
    text.lines()
        .filter_map(|l| {
            let (id, state) = l.trim().split_once('|')?;
            Some((id.to_string(), state.split_whitespace().next()?.to_string()))
        })
        .collect()
}

/// Count `states` by state name: `RUNNING 2, PENDING 4`.
pub fn summarize_states(states: &[(String, String)]) -> String {
    let mut counts: Vec<(String, usize)> = Vec::new();
    for (_, s) in states {
        match counts.iter_mut().find(|(n, _)| n == s) {
            Some((_, c)) => *c += 1,
            None => counts.push((s.clone(), 1)),
        }
    }
    counts
        .iter()
        .map(|(n, c)| format!("{n} {c}"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdir::TestDir;

    #[test]
    fn squeue_answers_tell_live_jobs_from_ended_ones() {
        let out = |success: bool, stdout: &str, stderr: &str| Output {
            success,
            stdout: stdout.into(),
            stderr: stderr.into(),
        };
        assert_eq!(alive_from_squeue(&out(true, "RUNNING\n", "")), Some(true));
        assert_eq!(alive_from_squeue(&out(true, "PENDING\n", "")), Some(true));
        assert_eq!(
            alive_from_squeue(&out(true, "COMPLETING\n", "")),
            Some(true)
        );
        assert_eq!(
            alive_from_squeue(&out(true, "COMPLETED\n", "")),
            Some(false)
        );
        assert_eq!(alive_from_squeue(&out(true, "", "")), Some(false));
        assert_eq!(
            alive_from_squeue(&out(
                false,
                "",
                "slurm_load_jobs error: Invalid job id specified"
            )),
            Some(false)
        );
        assert_eq!(
            alive_from_squeue(&out(
                false,
                "",
                "slurm_load_jobs error: Unable to contact slurm controller"
            )),
            None,
            "an unreachable controller says nothing of the job"
        );
    }

    #[test]
    fn the_array_script_names_every_missing_run_by_absolute_path() {
        let d = TestDir::with_base("slurm");
        let path = d.path().join("grid.yaml");
        std::fs::write(
            &path,
            "base: base.yaml\naxes: {zones.count: [2, 3]}\nseeds: 3\n",
        )
        .unwrap();
        let s = Sweep::create(&crate::Plan::load(&path).unwrap(), &d.path().join("out")).unwrap();
        assert_eq!(
            tasks_of(&[0, 1, 2, 5, 9], 2),
            vec![vec![0, 1], vec![2, 5], vec![9]]
        );
        let opts = SlurmOptions {
            task_args: vec!["--controllers".into(), "1".into()],
            binary: PathBuf::from("/opt/spatial ee/bin/spatial-ee"),
            runs_per_task: 2,
            partition: Some("short".into()),
            time: Some("01:00:00".into()),
            cpus_per_task: 4,
            mem: Some("2G".into()),
        };
        let (script, tasks) = write_script(&s, &[1, 2, 4], &opts).unwrap();
        assert_eq!(script, s.dir().join("slurm/sweep.sbatch"));
        assert_eq!(tasks, vec![vec![1, 2], vec![4]]);
        let text = std::fs::read_to_string(&script).unwrap();
        for want in [
            "#SBATCH --array=0-1\n",
            "#SBATCH --partition=short\n",
            "#SBATCH --time=01:00:00\n",
            "#SBATCH --cpus-per-task=4\n",
            "#SBATCH --mem=2G\n",
            "  \"1 2\"\n  \"4\"\n",
            "exec '/opt/spatial ee/bin/spatial-ee' sweep task ",
            "${tasks[$SLURM_ARRAY_TASK_ID]} --threads 4 --controllers 1\n",
        ] {
            assert!(text.contains(want), "{want:?} not in\n{text}");
        }
        assert!(text.contains(&format!("sweep task {} ", s.dir().display())));
        assert!(s.dir().join("slurm/logs").is_dir());
        let e = write_script(&s, &[], &opts).unwrap_err().chain();
        assert!(e.contains("nothing to submit"), "{e}");
        assert!(read_jobs(&s).is_empty());
        assert_eq!(
            parse_pairs("12_0|RUNNING\n12_1|PENDING\n12_[2-3]|PENDING\n"),
            vec![
                ("12_0".to_string(), "RUNNING".to_string()),
                ("12_1".into(), "PENDING".into()),
                ("12_[2-3]".into(), "PENDING".into())
            ]
        );
        assert_eq!(
            summarize_states(&parse_pairs("1_0|COMPLETED\n1_1|FAILED\n1_2|COMPLETED\n")),
            "COMPLETED 2, FAILED 1"
        );
    }
}
