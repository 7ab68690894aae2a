//! The sweep folder: `sweep.yaml` (the resolved grid and the run table),
//! `base.yaml` (the resolved base config every run starts from), one
//! ordinary run folder per run, and the sweep's markers in each run folder.
//!
//! ```text
//! DIR/sweep.yaml                     version, name, grid_file, base, base_config, axes, seeds, runs
//! DIR/base.yaml                      the base config with the grid's `set`, fully resolved
//! DIR/sweep.lock                     held (flock) by the process running the sweep; its pid inside
//! DIR/<cell>/seed-007/               a run folder of `spatial-ee run`
//!     summary.json                   the run finished (the only "done" test)
//!     sweep-running.json             {pid, started, host, attempt} while a worker runs it
//!     sweep-failed.json              {exit_code, signal, stderr_tail, attempt} after a failure
//!     sweep-stderr.log               the child's stderr, every attempt appended
//! DIR/slurm/                         SLURM backend: sweep.sbatch, jobs.json, logs/
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_yaml::Value;

use crate::error::SweepError;
use crate::grid::{Axis, Plan, seed_dir};

/// `sweep.yaml` version this crate writes and reads.
pub const SWEEP_VERSION: u32 = 1;
/// The run table of a sweep folder.
pub const SWEEP_FILE: &str = "sweep.yaml";
/// The resolved base config every run starts from.
pub const BASE_FILE: &str = "base.yaml";
/// Marker of a run a worker is running.
pub const RUNNING_FILE: &str = "sweep-running.json";
/// Marker of a run whose last attempt failed.
pub const FAILED_FILE: &str = "sweep-failed.json";
/// The child's stderr, every attempt appended.
pub const STDERR_FILE: &str = "sweep-stderr.log";

/// One run of the table in `sweep.yaml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunEntry {
    /// Position in the table (cell-major, seeds inside).
    pub index: usize,
    /// Run folder relative to the sweep folder: `<cell>/seed-007`.
    pub dir: String,
    /// The run's seed.
    pub seed: u64,
    /// The cell's values, in axes order.
    pub values: Vec<Value>,
    /// The cell's `key=value` overrides, in axes order (the grid's fixed
    /// `set` is in `base.yaml` and `set` of `sweep.yaml`).
    pub sets: Vec<String>,
    /// Index of the run's cell in cell order.
    #[serde(default)]
    pub cell: usize,
    /// Generations the run's config plans.
    #[serde(default)]
    pub generations: u32,
}

impl RunEntry {
    /// The cell's folder name (the part of `dir` before the seed).
    pub fn cell_dir(&self) -> &str {
        self.dir.rsplit_once('/').map_or(&self.dir, |(c, _)| c)
    }
}

/// `DIR/sweep.yaml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepFile {
    /// Format version ([`SWEEP_VERSION`]).
    pub version: u32,
    /// The sweep's name.
    pub name: String,
    /// The grid file as given on the command line.
    pub grid_file: String,
    /// The base config, absolute.
    pub base: PathBuf,
    /// The fully resolved base config (with the grid's `set`).
    pub base_config: Value,
    /// The grid's fixed overrides, already in `base_config`.
    #[serde(default)]
    pub set: Vec<String>,
    /// The axes, in order.
    pub axes: Vec<Axis>,
    /// The seeds, in order.
    pub seeds: Vec<u64>,
    /// Unix seconds the folder was created.
    #[serde(default)]
    pub created: u64,
    /// How the sweep runs its runs (`inprocess`, `ecosystem`), so that
    /// `--resume` goes on the same way; absent: in process.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driver: Option<String>,
    /// The run table.
    pub runs: Vec<RunEntry>,
}

/// What a worker is running, in `RUNDIR/sweep-running.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunningMarker {
    /// The child's pid (on `host`).
    pub pid: u32,
    /// Unix seconds it started.
    pub started: u64,
    /// The machine it runs on.
    #[serde(default)]
    pub host: String,
    /// Attempt number, 1 for the first.
    #[serde(default)]
    pub attempt: u32,
    /// The SLURM job (or `JOB_TASK` array task) it runs in, if any: on a
    /// shared file system, another host's run whose job `squeue` no longer
    /// lists is not running.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slurm_job: Option<String>,
}

/// A failed attempt, in `RUNDIR/sweep-failed.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailedMarker {
    /// The child's exit code, if it exited.
    pub exit_code: Option<i32>,
    /// The signal that killed it, if one did.
    pub signal: Option<i32>,
    /// The end of its stderr.
    pub stderr_tail: String,
    /// Attempt number, 1 for the first.
    pub attempt: u32,
}

/// Where a run stands, from its folder alone.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// `summary.json` exists; the outcome it names (`completed`, ...).
    Done {
        /// The summary's `outcome`.
        outcome: String,
        /// The summary's `last_generation`.
        last_generation: u64,
        /// The summary's `wall_s`.
        wall_s: f64,
    },
    /// A live worker runs it.
    Running(RunningMarker),
    /// Its last attempt failed.
    Failed(FailedMarker),
    /// Started before and stopped with a checkpoint: resumable.
    Interrupted,
    /// Never started, or stopped before its first checkpoint.
    Pending,
}

impl RunState {
    /// `done`, `running`, `failed`, `interrupted`, `pending`.
    pub fn label(&self) -> &'static str {
        match self {
            Self::Done { .. } => "done",
            Self::Running(_) => "running",
            Self::Failed(_) => "failed",
            Self::Interrupted => "interrupted",
            Self::Pending => "pending",
        }
    }
}

/// An open sweep folder.
#[derive(Debug, Clone)]
pub struct Sweep {
    dir: PathBuf,
    file: SweepFile,
}

/// Unix seconds now.
pub fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// This machine's host name (for markers of runs on cluster nodes).
pub use record::host_name;

/// Whether process `pid` lives on this machine.
pub fn pid_alive(pid: u32) -> bool {
    let Ok(raw) = i32::try_from(pid) else {
        return false;
    };
    if raw <= 0 {
        return false;
    }
    match nix::sys::signal::kill(nix::unistd::Pid::from_raw(raw), None) {
        Ok(()) => true,
        Err(e) => e == nix::errno::Errno::EPERM,
    }
}

/// Whether process `pid` lives and is the run in `run_dir` (its command
/// line names the folder), so a recycled pid is not taken for the run.
fn runs_this(pid: u32, run_dir: &str) -> bool {
    if !pid_alive(pid) {
        return false;
    }
    match std::fs::read(format!("/proc/{pid}/cmdline")) {
        Ok(bytes) => String::from_utf8_lossy(&bytes).contains(run_dir),
        // No /proc: trust the pid.
        Err(_) => true,
    }
}

/// Write `bytes` to `path` atomically (temporary file, sync, rename).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    let tmp = path.with_extension("tmp");
    let mut f = std::fs::File::create(&tmp).map_err(SweepError::io(&tmp))?;
    f.write_all(bytes)
        .and_then(|()| f.sync_all())
        .map_err(SweepError::io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(SweepError::io(path))
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Option<T> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

impl Sweep {
    /// Create the sweep folder `dir` for `plan`: refused if `dir` holds a
    /// sweep already or any other file. `grid_file` is recorded as given.
    pub fn create(plan: &Plan, dir: &Path) -> Result<Self, SweepError> {
        if dir.join(SWEEP_FILE).exists() {
            return Err(SweepError::Folder {
                dir: dir.to_path_buf(),
                message: format!(
                    "holds a sweep already ({SWEEP_FILE} exists); `spatial-ee sweep --resume {}` continues it, or choose another --out",
                    dir.display()
                ),
            });
        }
        if let Some(Ok(e)) = std::fs::read_dir(dir).ok().and_then(|mut d| d.next()) {
            return Err(SweepError::Folder {
                dir: dir.to_path_buf(),
                message: format!(
                    "is not empty (it holds {}); a sweep starts in a new or empty folder",
                    e.file_name().to_string_lossy()
                ),
            });
        }
        std::fs::create_dir_all(dir).map_err(SweepError::io(dir))?;
        let dir = std::fs::canonicalize(dir).map_err(SweepError::io(dir))?;

        let base_yaml = config::to_yaml(&plan.base_config);
        let base_config: Value =
            serde_yaml::from_str(&base_yaml).map_err(|e| SweepError::SweepFile {
                path: dir.join(BASE_FILE),
                message: e.to_string(),
            })?;
        let mut runs = Vec::with_capacity(plan.run_count());
        for (c, cell) in plan.cells.iter().enumerate() {
            for &seed in &plan.seeds {
                runs.push(RunEntry {
                    index: runs.len(),
                    dir: format!("{}/{}", cell.dir, seed_dir(seed)),
                    seed,
                    values: cell.values.clone(),
                    sets: cell.sets.clone(),
                    cell: c,
                    generations: cell.generations,
                });
            }
        }
        let file = SweepFile {
            version: SWEEP_VERSION,
            name: plan.name.clone(),
            grid_file: plan.grid_file.display().to_string(),
            base: plan.base.clone(),
            base_config,
            set: plan.fixed_sets.clone(),
            axes: plan.axes.clone(),
            seeds: plan.seeds.clone(),
            created: unix_now(),
            driver: None,
            runs,
        };
        let header = format!(
            "# {BASE_FILE}: the base config of sweep `{}` ({}) with the grid's `set`,\n# fully resolved; every run of the sweep starts from it.\n",
            plan.name,
            plan.base.display()
        );
        write_atomic(
            &dir.join(BASE_FILE),
            format!("{header}{base_yaml}").as_bytes(),
        )?;
        let yaml = serde_yaml::to_string(&file).map_err(|e| SweepError::SweepFile {
            path: dir.join(SWEEP_FILE),
            message: e.to_string(),
        })?;
        // Written last: its existence makes the folder a sweep.
        write_atomic(&dir.join(SWEEP_FILE), yaml.as_bytes())?;
        Ok(Self { dir, file })
    }

    /// Record how the sweep runs its runs (rewrites `sweep.yaml`).
    pub fn set_driver(&mut self, driver: &str) -> Result<(), SweepError> {
        self.file.driver = Some(driver.to_string());
        let path = self.dir.join(SWEEP_FILE);
        let yaml = serde_yaml::to_string(&self.file).map_err(|e| SweepError::SweepFile {
            path: path.clone(),
            message: e.to_string(),
        })?;
        write_atomic(&path, yaml.as_bytes())
    }

    /// Open the sweep folder `dir`.
    pub fn open(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join(SWEEP_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| {
            if source.kind() == std::io::ErrorKind::NotFound {
                SweepError::Folder {
                    dir: dir.to_path_buf(),
                    message: format!("holds no sweep ({SWEEP_FILE} not found)"),
                }
            } else {
                SweepError::Io {
                    path: path.clone(),
                    source,
                }
            }
        })?;
        let file: SweepFile = serde_yaml::from_str(&text).map_err(|e| SweepError::SweepFile {
            path: path.clone(),
            message: e.to_string(),
        })?;
        if file.version != SWEEP_VERSION {
            return Err(SweepError::SweepFile {
                path,
                message: format!(
                    "version {} (this program reads version {SWEEP_VERSION})",
                    file.version
                ),
            });
        }
        let dir = std::fs::canonicalize(dir).map_err(SweepError::io(dir))?;
        Ok(Self { dir, file })
    }

    /// The sweep folder (absolute).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// What `sweep.yaml` holds.
    pub fn file(&self) -> &SweepFile {
        &self.file
    }

    /// The run table.
    pub fn runs(&self) -> &[RunEntry] {
        &self.file.runs
    }

    /// Run `index` of the table.
    pub fn run(&self, index: usize) -> Result<&RunEntry, SweepError> {
        self.file.runs.get(index).ok_or(SweepError::NoSuchRun {
            index,
            runs: self.file.runs.len(),
        })
    }

    /// `DIR/base.yaml`.
    pub fn base_file(&self) -> PathBuf {
        self.dir.join(BASE_FILE)
    }

    /// The folder of `run`.
    pub fn run_dir(&self, run: &RunEntry) -> PathBuf {
        self.dir.join(&run.dir)
    }

    /// Where `run` stands, from its folder.
    pub fn state(&self, run: &RunEntry) -> RunState {
        let dir = self.run_dir(run);
        if let Some(s) = read_json::<serde_json::Value>(&dir.join(record::SUMMARY_FILE)) {
            return RunState::Done {
                outcome: s
                    .get("outcome")
                    .and_then(|o| o.as_str())
                    .unwrap_or("unknown")
                    .to_string(),
                last_generation: s
                    .get("last_generation")
                    .and_then(serde_json::Value::as_u64)
                    .unwrap_or(0),
                wall_s: s
                    .get("wall_s")
                    .and_then(serde_json::Value::as_f64)
                    .unwrap_or(f64::NAN),
            };
        }
        if let Some(m) = read_json::<RunningMarker>(&dir.join(RUNNING_FILE)) {
            let here = m.host.is_empty() || m.host == host_name();
            let live = if here {
                runs_this(m.pid, &run.dir)
            } else {
                elsewhere_live(&m, crate::slurm::job_alive)
            };
            if live {
                return RunState::Running(m);
            }
        }
        if let Some(f) = read_json::<FailedMarker>(&dir.join(FAILED_FILE)) {
            return RunState::Failed(f);
        }
        if dir.join(record::CHECKPOINT_FILE).exists() {
            RunState::Interrupted
        } else {
            RunState::Pending
        }
    }

    /// The last finished generation and its population, from the run's
    /// `generations.csv` (None before generation 0 finished).
    pub fn progress(&self, run: &RunEntry) -> Option<(u64, u64)> {
        let text =
            std::fs::read_to_string(self.run_dir(run).join(record::GENERATIONS_FILE)).ok()?;
        // A row is complete once its newline is written.
        let complete = &text[..text.rfind('\n')?];
        let last = complete.rsplit('\n').next()?;
        let mut fields = last.split(',');
        let generation = fields.next()?.parse().ok()?;
        let population = fields.next()?.parse().ok()?;
        Some((generation, population))
    }
}

/// Whether another host's marker `m` names a live run. A pid there
/// cannot be checked from here, so the run counts as running unless its
/// SLURM job is known to have ended (`job_alive` says `Some(false)`); with
/// no job named, or `squeue` unreachable, it stays "running elsewhere".
fn elsewhere_live(m: &RunningMarker, job_alive: impl Fn(&str) -> Option<bool>) -> bool {
    match &m.slurm_job {
        Some(job) => job_alive(job) != Some(false),
        None => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdir::TestDir;

    pub(crate) fn sweep_in(d: &TestDir, grid: &str) -> Sweep {
        let path = d.path().join("grid.yaml");
        std::fs::write(&path, grid).unwrap();
        let plan = Plan::load(&path).unwrap();
        Sweep::create(&plan, &d.path().join("out")).unwrap()
    }

    #[test]
    fn sweep_yaml_holds_the_contract_fields() {
        let d = TestDir::with_base("contract");
        let s = sweep_in(
            &d,
            "name: c\nbase: base.yaml\naxes:\n  zones.count: [9, 11]\n  energy.mating_cost: [10, 25]\nseeds: 2\n",
        );
        let v: Value =
            serde_yaml::from_str(&std::fs::read_to_string(s.dir().join(SWEEP_FILE)).unwrap())
                .unwrap();
        assert_eq!(v["version"], Value::from(1));
        assert_eq!(v["name"], Value::from("c"));
        assert!(v["grid_file"].as_str().unwrap().ends_with("grid.yaml"));
        assert!(Path::new(v["base"].as_str().unwrap()).is_absolute());
        assert_eq!(v["base_config"]["generations"], Value::from(2));
        assert_eq!(v["axes"][0]["key"], Value::from("zones.count"));
        assert_eq!(v["axes"][1]["values"].as_sequence().unwrap().len(), 2);
        assert_eq!(v["seeds"][1], Value::from(2));
        let runs = v["runs"].as_sequence().unwrap();
        assert_eq!(runs.len(), 8);
        assert_eq!(runs[5]["index"], Value::from(5));
        assert_eq!(
            runs[5]["dir"],
            Value::from("zones.count=11,energy.mating_cost=10/seed-002")
        );
        assert_eq!(runs[5]["seed"], Value::from(2));
        assert_eq!(runs[5]["values"][0], Value::from(11));
        assert_eq!(runs[5]["sets"][1], Value::from("energy.mating_cost=10"));
        // base.yaml is a config the config crate loads as the base.
        let base = config::load_file(&s.base_file(), &[]).unwrap();
        assert_eq!(base.generations, 2);
        // It round-trips.
        let again = Sweep::open(s.dir()).unwrap();
        assert_eq!(again.file(), s.file());
    }

    #[test]
    fn a_folder_holding_a_sweep_or_other_files_is_refused() {
        let d = TestDir::with_base("refuse");
        let grid = "base: base.yaml\nseeds: 1\n";
        let s = sweep_in(&d, grid);
        let plan = Plan::load(&d.path().join("grid.yaml")).unwrap();
        let e = Sweep::create(&plan, s.dir()).unwrap_err().chain();
        assert!(e.contains("holds a sweep already"), "{e}");
        assert!(e.contains("--resume"), "{e}");
        let other = d.path().join("other");
        std::fs::create_dir_all(&other).unwrap();
        std::fs::write(other.join("notes.txt"), "x").unwrap();
        let e = Sweep::create(&plan, &other).unwrap_err().chain();
        assert!(e.contains("is not empty") && e.contains("notes.txt"), "{e}");
        let e = Sweep::open(&other).unwrap_err().chain();
        assert!(e.contains("holds no sweep"), "{e}");
        // An empty folder is fine.
        let empty = d.path().join("empty");
        std::fs::create_dir_all(&empty).unwrap();
        Sweep::create(&plan, &empty).unwrap();
    }

    #[test]
    fn run_states_come_from_the_run_folder() {
        let d = TestDir::with_base("states");
        let s = sweep_in(&d, "base: base.yaml\nseeds: 5\n");
        let runs = s.runs().to_vec();
        let dir = |i: usize| {
            let p = s.run_dir(&runs[i]);
            std::fs::create_dir_all(&p).unwrap();
            p
        };
        assert_eq!(s.state(&runs[0]), RunState::Pending);
        std::fs::write(
            dir(1).join(record::SUMMARY_FILE),
            r#"{"outcome":"extinct","last_generation":7,"wall_s":3.5}"#,
        )
        .unwrap();
        assert_eq!(
            s.state(&runs[1]),
            RunState::Done {
                outcome: "extinct".into(),
                last_generation: 7,
                wall_s: 3.5
            }
        );
        std::fs::write(dir(2).join(record::CHECKPOINT_FILE), "{}").unwrap();
        assert_eq!(s.state(&runs[2]), RunState::Interrupted);
        let failed = FailedMarker {
            exit_code: Some(3),
            signal: None,
            stderr_tail: "boom".into(),
            attempt: 2,
        };
        std::fs::write(
            dir(3).join(FAILED_FILE),
            serde_json::to_string(&failed).unwrap(),
        )
        .unwrap();
        assert_eq!(s.state(&runs[3]), RunState::Failed(failed));
        // A running marker of a dead (or unrelated) process is ignored; one
        // from another host is trusted while its SLURM job may live.
        let mut m = RunningMarker {
            pid: std::process::id(),
            started: 0,
            host: host_name(),
            attempt: 1,
            slurm_job: None,
        };
        std::fs::write(
            dir(4).join(RUNNING_FILE),
            serde_json::to_string(&m).unwrap(),
        )
        .unwrap();
        assert_eq!(
            s.state(&runs[4]),
            RunState::Pending,
            "this test is not the run"
        );
        m.host = "some-other-node".into();
        std::fs::write(
            dir(4).join(RUNNING_FILE),
            serde_json::to_string(&m).unwrap(),
        )
        .unwrap();
        assert_eq!(s.state(&runs[4]), RunState::Running(m.clone()));
        // Another host's marker: its SLURM job decides, when one is named.
        assert!(elsewhere_live(&m, |_| Some(false)), "no job named");
        m.slurm_job = Some("77_3".into());
        assert!(elsewhere_live(&m, |j| Some(j == "77_3")));
        assert!(!elsewhere_live(&m, |_| Some(false)), "its job ended");
        assert!(elsewhere_live(&m, |_| None), "squeue cannot tell");
        // Progress: the last complete row.
        std::fs::write(
            dir(0).join(record::GENERATIONS_FILE),
            "generation,population\n0,8\n1,10\n2,1",
        )
        .unwrap();
        assert_eq!(s.progress(&runs[0]), Some((1, 10)));
        let st = crate::SweepStatus::of(&s);
        assert_eq!(st.total.runs, 5);
        assert_eq!((st.total.done, st.total.extinct), (1, 1));
        assert_eq!((st.total.failed, st.total.interrupted), (1, 1));
        assert_eq!((st.total.running, st.total.pending), (1, 1));
        assert!(
            st.table().contains("failed: base/seed-004: boom"),
            "{}",
            st.table()
        );
    }
}
