//! `spatial-ee sweep`: an experiment family as a grid of runs, on a local
//! worker pool or as a SLURM job array (the `sweep` crate), with progress
//! on the terminal and Ctrl-C leaving a resumable folder.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use sweep::slurm::{self, SlurmOptions};
use sweep::{Driver, Launcher, Plan, RunResult, RunState, Sweep, SweepLock, SweepStatus};
use sweep::{SlurmFailure, SweepError};

/// How runs are executed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DriverArg {
    /// `spatial-ee run`: one process per run, no DDS.
    Inprocess,
    /// `launch_scripts/ecosystem.sh`: the ROS 2 ecosystem per run, each
    /// worker on its own ROS_DOMAIN_ID (start the sweep inside
    /// launch_scripts/loopback.sh).
    Ecosystem,
}

/// Where runs are executed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendArg {
    /// A pool of worker processes on this machine.
    Local,
    /// A SLURM job array (DIR/slurm/sweep.sbatch; --submit calls sbatch).
    Slurm,
}

/// Options of `spatial-ee sweep`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    cmd: Option<SweepCommand>,
    /// The grid file (YAML; see configs/sweeps/); not with --resume.
    #[arg(required_unless_present = "resume")]
    grid: Option<PathBuf>,
    /// Finish the sweep in DIR: resume interrupted runs from their
    /// checkpoints, rerun failed ones, skip finished ones (on a SLURM
    /// sweep: write and with --submit submit an array of the missing runs).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["grid", "out"])]
    resume: Option<PathBuf>,
    /// The sweep folder (default sweeps/<grid name>); must be new or empty.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    exec: ExecArgs,
    /// Local worker pool or SLURM job array (default: local; on --resume,
    /// slurm when DIR/slurm/sweep.sbatch exists).
    #[arg(long, value_enum)]
    backend: Option<BackendArg>,
    /// Worker processes of the local backend (default: available cores).
    #[arg(long)]
    workers: Option<usize>,
    /// Check the grid and print the run table and commands; write nothing.
    #[arg(long)]
    dry_run: bool,
    #[command(flatten)]
    slurm: SlurmArgs,
}

/// How each run is started (shared by the sweep and `sweep task`).
#[derive(Debug, Clone, clap::Args)]
struct ExecArgs {
    /// Run each run in one process or as the ROS 2 ecosystem (default
    /// inprocess; on --resume, the driver the sweep was started with).
    #[arg(long, value_enum)]
    driver: Option<DriverArg>,
    /// Evaluation threads of each run (default: cores / workers, at least 1).
    #[arg(long)]
    threads: Option<usize>,
    /// The spatial-ee binary the runs use (default: this one).
    #[arg(long, value_name = "PATH")]
    binary: Option<PathBuf>,
    /// Controller processes per run with --driver ecosystem.
    #[arg(long, default_value_t = 2)]
    controllers: usize,
    /// With --driver ecosystem, each worker (or SLURM task) leases the
    /// first ROS_DOMAIN_ID from this one up that no other ecosystem of this
    /// machine holds (a locked file in the temp dir per domain).
    #[arg(long, default_value_t = 20)]
    domain_base: u32,
    /// launch_scripts/ecosystem.sh (default: found from the current
    /// folder or next to the binary's checkout).
    #[arg(long, value_name = "PATH")]
    ecosystem_script: Option<PathBuf>,
}

/// SLURM resources.
#[derive(Debug, Clone, clap::Args)]
struct SlurmArgs {
    /// Submit the written array with sbatch and record the job id.
    #[arg(long)]
    submit: bool,
    /// Runs per array task (they run one after the other).
    #[arg(long, default_value_t = 1)]
    runs_per_task: usize,
    /// SLURM partition.
    #[arg(long)]
    partition: Option<String>,
    /// SLURM time limit per task (e.g. 04:00:00).
    #[arg(long)]
    time: Option<String>,
    /// CPUs per task (also each run's evaluation threads).
    #[arg(long, default_value_t = 1)]
    cpus_per_task: usize,
    /// Memory per task (e.g. 2G).
    #[arg(long)]
    mem: Option<String>,
}

#[derive(Debug, clap::Subcommand)]
enum SweepCommand {
    /// A table of the sweep in DIR: per cell done/running/failed/pending
    /// and the outcomes so far, plus SLURM job states when recorded.
    Status {
        /// The sweep folder.
        dir: PathBuf,
    },
    /// Run the runs INDEX... of the sweep in DIR, one after the other (the
    /// entry of a SLURM array task); finished runs are skipped.
    Task {
        /// The sweep folder.
        dir: PathBuf,
        /// Run indices (rows of DIR/sweep.yaml `runs`).
        #[arg(required = true)]
        indices: Vec<usize>,
        #[command(flatten)]
        exec: ExecArgs,
    },
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// Ctrl-C and SIGTERM set the returned flag; a second one exits at once
/// (the children still go: they get SIGTERM when their parent dies).
fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let presses = AtomicUsize::new(0);
    let flag = stop.clone();
    ctrlc::set_handler(move || {
        flag.store(true, Ordering::SeqCst);
        if presses.fetch_add(1, Ordering::SeqCst) >= 1 {
            std::process::exit(130);
        }
    })
    .context("installing the Ctrl-C handler")?;
    Ok(stop)
}

fn ecosystem_script(given: Option<&Path>, binary: &Path) -> anyhow::Result<PathBuf> {
    if let Some(p) = given {
        return std::fs::canonicalize(p).with_context(|| format!("{}", p.display()));
    }
    let mut candidates = vec![PathBuf::from("launch_scripts/ecosystem.sh")];
    // target/release/spatial-ee -> the checkout's launch_scripts/.
    if let Some(root) = binary
        .parent()
        .and_then(Path::parent)
        .and_then(Path::parent)
    {
        candidates.push(root.join("launch_scripts/ecosystem.sh"));
    }
    for c in &candidates {
        if c.is_file() {
            return Ok(std::fs::canonicalize(c)?);
        }
    }
    bail!(
        "launch_scripts/ecosystem.sh not found (run from the checkout or pass --ecosystem-script)"
    )
}

impl DriverArg {
    fn name(self) -> &'static str {
        match self {
            Self::Inprocess => "inprocess",
            Self::Ecosystem => "ecosystem",
        }
    }

    /// The driver given, else the one the sweep recorded, else in process.
    fn resolve(given: Option<Self>, sweep: &Sweep) -> Self {
        given.unwrap_or(match sweep.file().driver.as_deref() {
            Some("ecosystem") => Self::Ecosystem,
            _ => Self::Inprocess,
        })
    }
}

/// The launcher of `workers` worker slots, and with --driver ecosystem the
/// ROS_DOMAIN_IDs it leased for them (held until dropped: no other
/// ecosystem on this machine, another sweep's or another SLURM task's,
/// takes them meanwhile).
fn launcher(
    exec: &ExecArgs,
    driver: DriverArg,
    workers: usize,
) -> anyhow::Result<(Launcher, Vec<sweep::DomainLease>)> {
    let binary = match &exec.binary {
        Some(b) => std::fs::canonicalize(b).with_context(|| format!("--binary {}", b.display()))?,
        None => std::env::current_exe().context("the path of this binary")?,
    };
    let mut leases = Vec::new();
    let driver = match driver {
        DriverArg::Inprocess => Driver::InProcess,
        DriverArg::Ecosystem => {
            anyhow::ensure!(exec.controllers >= 1, "--controllers must be at least 1");
            anyhow::ensure!(
                exec.domain_base <= sweep::MAX_DOMAIN,
                "--domain-base must be at most {}, got {}",
                sweep::MAX_DOMAIN,
                exec.domain_base
            );
            let script = ecosystem_script(exec.ecosystem_script.as_deref(), &binary)?;
            for _ in 0..workers.max(1) {
                leases.push(sweep::DomainLease::acquire(
                    &std::env::temp_dir(),
                    exec.domain_base,
                )?);
            }
            Driver::Ecosystem {
                script,
                controllers: exec.controllers,
                domains: leases.iter().map(|l| l.domain).collect(),
            }
        }
    };
    let threads = exec
        .threads
        .unwrap_or_else(|| (cores() / workers.max(1)).max(1));
    Ok((
        Launcher {
            binary,
            driver,
            threads: Some(threads),
            grace: Duration::from_secs(10),
        },
        leases,
    ))
}

pub fn run(args: &SweepArgs) -> anyhow::Result<()> {
    match &args.cmd {
        Some(SweepCommand::Status { dir }) => status(dir),
        Some(SweepCommand::Task { dir, indices, exec }) => task(dir, indices, exec),
        None => start(args),
    }
}

fn status(dir: &Path) -> anyhow::Result<()> {
    let sweep = Sweep::open(dir)?;
    let st = SweepStatus::of(&sweep);
    let mut text = format!(
        "sweep `{}` in {}: {} of {} runs done\n{}",
        st.name,
        sweep.dir().display(),
        st.total.done,
        st.total.runs,
        st.table()
    );
    for job in slurm::read_jobs(&sweep) {
        let runs: usize = job.tasks.iter().map(Vec::len).sum();
        let states = slurm::job_states(&job.job_id);
        let states = if states.is_empty() {
            if slurm::on_path("squeue") || slurm::on_path("sacct") {
                "no longer known to squeue/sacct".to_string()
            } else {
                "squeue/sacct not found".to_string()
            }
        } else {
            slurm::summarize_states(&states)
        };
        text.push_str(&format!(
            "slurm job {} ({} tasks, {runs} runs): {states}\n",
            job.job_id,
            job.tasks.len()
        ));
    }
    crate::emit(text.trim_end())
}

fn task(dir: &Path, indices: &[usize], exec: &ExecArgs) -> anyhow::Result<()> {
    let sweep = Sweep::open(dir)?;
    let (launcher, _domains) = launcher(exec, DriverArg::resolve(exec.driver, &sweep), 1)?;
    let stop = stop_flag()?;
    let mut failed = 0;
    for &index in indices {
        let run = sweep.run(index)?;
        if stop.load(Ordering::SeqCst) {
            break;
        }
        tracing::info!(run = %run.dir, index, "task: run starting");
        let result = launcher.run_one(&sweep, run, 0, &stop, &mut |_, _| {})?;
        match &result {
            RunResult::Done { wall_s } => {
                tracing::info!(run = %run.dir, wall_s = format!("{wall_s:.1}"), "task: run done");
            }
            RunResult::Skipped => tracing::info!(run = %run.dir, "task: run finished already"),
            RunResult::Stopped => tracing::info!(run = %run.dir, "task: stopped, resumable"),
            RunResult::Failed(f) => {
                failed += 1;
                tracing::error!(run = %run.dir, exit_code = ?f.exit_code, signal = ?f.signal, "task: run failed: {}", f.stderr_tail.lines().last().unwrap_or(""));
            }
        }
    }
    if stop.load(Ordering::SeqCst) {
        bail!("stopped; the runs are resumable");
    }
    anyhow::ensure!(failed == 0, "{failed} run(s) failed");
    Ok(())
}

/// The driver settings a SLURM task needs to run as this command would
/// (the driver itself is in sweep.yaml).
fn task_args(exec: &ExecArgs, driver: DriverArg) -> Vec<String> {
    let mut a = Vec::new();
    if driver == DriverArg::Ecosystem {
        a.extend([
            "--controllers".to_string(),
            exec.controllers.to_string(),
            "--domain-base".to_string(),
            exec.domain_base.to_string(),
        ]);
        if let Some(script) = &exec.ecosystem_script {
            let script = std::fs::canonicalize(script).unwrap_or_else(|_| script.clone());
            a.extend([
                "--ecosystem-script".to_string(),
                script.display().to_string(),
            ]);
        }
    }
    a
}

fn default_out(plan: &Plan) -> PathBuf {
    PathBuf::from("sweeps").join(&plan.name)
}

fn start(args: &SweepArgs) -> anyhow::Result<()> {
    let (sweep, lock) = if let Some(dir) = &args.resume {
        if args.dry_run {
            let sweep = Sweep::open(dir)?;
            return print_dry_run_resume(&sweep);
        }
        let sweep = Sweep::open(dir)?;
        let lock = SweepLock::acquire(sweep.dir())?;
        (sweep, lock)
    } else {
        let grid = args.grid.as_deref().context("a grid file is required")?;
        let plan = Plan::load(grid)?;
        let out = args.out.clone().unwrap_or_else(|| default_out(&plan));
        if args.dry_run {
            return print_dry_run(&plan, &out);
        }
        let mut sweep = Sweep::create(&plan, &out)?;
        let lock = SweepLock::acquire(sweep.dir())?;
        sweep.set_driver(args.exec.driver.unwrap_or(DriverArg::Inprocess).name())?;
        tracing::info!(
            sweep = %plan.name,
            dir = %sweep.dir().display(),
            cells = plan.cells.len(),
            seeds = plan.seeds.len(),
            runs = plan.run_count(),
            "sweep folder created"
        );
        (sweep, lock)
    };
    let backend = args.backend.unwrap_or_else(|| {
        let slurm_sweep = sweep
            .dir()
            .join(slurm::SLURM_DIR)
            .join(slurm::SCRIPT_FILE)
            .exists();
        if args.resume.is_some() && slurm_sweep {
            BackendArg::Slurm
        } else {
            BackendArg::Local
        }
    });
    let result = match backend {
        BackendArg::Local => {
            anyhow::ensure!(!args.slurm.submit, "--submit needs --backend slurm");
            local(&sweep, args)
        }
        BackendArg::Slurm => slurm_backend(&sweep, args),
    };
    drop(lock);
    result
}

fn print_dry_run(plan: &Plan, out: &Path) -> anyhow::Result<()> {
    let mut text = format!(
        "# grid {} is valid: sweep `{}` into {}\n# base {}{}\n# {} cells x {} seeds = {} runs\n",
        plan.grid_file.display(),
        plan.name,
        out.display(),
        plan.base.display(),
        if plan.fixed_sets.is_empty() {
            String::new()
        } else {
            format!(" with --set {}", plan.fixed_sets.join(" --set "))
        },
        plan.cells.len(),
        plan.seeds.len(),
        plan.run_count()
    );
    for a in &plan.axes {
        let values: Vec<String> = a.values.iter().map(sweep::grid::value_text).collect();
        text.push_str(&format!("# axis {}: {}\n", a.key, values.join(", ")));
    }
    let mut index = 0;
    for cell in &plan.cells {
        for &seed in &plan.seeds {
            let sets: String = cell.sets.iter().map(|s| format!(" --set {s}")).collect();
            text.push_str(&format!(
                "{index:>5}  {}/{}  run BASE --seed {seed}{sets} ({} generations)\n",
                cell.dir,
                sweep::grid::seed_dir(seed),
                cell.generations
            ));
            index += 1;
        }
    }
    crate::emit(text.trim_end())
}

fn print_dry_run_resume(sweep: &Sweep) -> anyhow::Result<()> {
    let mut text = format!("# sweep `{}`: what --resume would do\n", sweep.file().name);
    for run in sweep.runs() {
        let action = match sweep.state(run) {
            RunState::Done { .. } => continue,
            RunState::Running(_) => "leave (running elsewhere)",
            RunState::Failed(_) => "rerun (failed)",
            RunState::Interrupted => "resume from its checkpoint",
            RunState::Pending => "start",
        };
        text.push_str(&format!("{:>5}  {}  {action}\n", run.index, run.dir));
    }
    crate::emit(text.trim_end())
}

fn local(sweep: &Sweep, args: &SweepArgs) -> anyhow::Result<()> {
    let workers = args.workers.unwrap_or_else(cores).max(1);
    let driver = DriverArg::resolve(args.exec.driver, sweep);
    let (launcher, _domains) = launcher(&args.exec, driver, workers)?;
    let stop = stop_flag()?;
    let mut progress = crate::sweep_progress::Progress::new(workers);
    let t0 = Instant::now();
    let report = sweep::run_local(sweep, &launcher, workers, &stop, &mut progress)?;
    progress.finish();
    let dir = sweep.dir().display();
    tracing::info!(
        done = report.already_done + report.done,
        total = report.total,
        failed = report.failed,
        wall_s = format!("{:.1}", t0.elapsed().as_secs_f64()),
        "sweep ended"
    );
    if stop.load(Ordering::SeqCst) {
        bail!(
            "sweep stopped: {} of {} runs done; `spatial-ee sweep --resume {dir}` continues it",
            report.already_done + report.done,
            report.total
        );
    }
    anyhow::ensure!(
        report.failed == 0,
        "{} run(s) failed (see `spatial-ee sweep status {dir}`); `spatial-ee sweep --resume {dir}` reruns them",
        report.failed
    );
    anyhow::ensure!(
        report.stopped == 0,
        "{} run(s) were left to other processes; `spatial-ee sweep status {dir}`",
        report.stopped
    );
    let st = SweepStatus::of(sweep);
    crate::emit(&format!(
        "sweep `{}` done: {} runs in {dir}\n{}",
        st.name,
        st.total.runs,
        st.table().trim_end()
    ))
}

fn slurm_backend(sweep: &Sweep, args: &SweepArgs) -> anyhow::Result<()> {
    let binary = match &args.exec.binary {
        Some(b) => std::fs::canonicalize(b).with_context(|| format!("--binary {}", b.display()))?,
        None => std::env::current_exe().context("the path of this binary")?,
    };
    let missing: Vec<usize> = sweep
        .runs()
        .iter()
        .filter(|r| !matches!(sweep.state(r), RunState::Done { .. } | RunState::Running(_)))
        .map(|r| r.index)
        .collect();
    if missing.is_empty() {
        return crate::emit(&format!(
            "sweep `{}`: every run is done or running; nothing to submit",
            sweep.file().name
        ));
    }
    let opts = SlurmOptions {
        binary,
        runs_per_task: args.slurm.runs_per_task.max(1),
        partition: args.slurm.partition.clone(),
        time: args.slurm.time.clone(),
        cpus_per_task: args.slurm.cpus_per_task.max(1),
        mem: args.slurm.mem.clone(),
        task_args: task_args(&args.exec, DriverArg::resolve(args.exec.driver, sweep)),
    };
    let (script, tasks) = slurm::write_script(sweep, &missing, &opts)?;
    if !args.slurm.submit {
        return crate::emit(&format!(
            "wrote {} ({} tasks for {} runs); submit it with `sbatch {}` or rerun with --submit",
            script.display(),
            tasks.len(),
            missing.len(),
            script.display()
        ));
    }
    let n = tasks.len();
    let job = slurm::submit(sweep, &script, tasks).map_err(|e| {
        // What the user does next depends on how sbatch failed; the
        // script stays written either way.
        let next = match &e {
            SweepError::Slurm {
                failure: SlurmFailure::NotInstalled,
                ..
            } => format!(
                "the script is written: submit it on a SLURM login node with `sbatch {}`, or run \
                 the sweep on this machine with `spatial-ee sweep --resume {} --backend local`",
                script.display(),
                sweep.dir().display()
            ),
            SweepError::Slurm {
                failure: SlurmFailure::NoAnswer(_),
                ..
            } => "the job may have been queued all the same: look with `squeue --me` before \
                  submitting again"
                .to_string(),
            _ => format!("the script stays in {}", script.display()),
        };
        anyhow::anyhow!("{}; {next}", e.chain())
    })?;
    tracing::info!(job = %job.job_id, tasks = n, runs = missing.len(), "submitted");
    crate::emit(&format!(
        "submitted job array {} ({n} tasks, {} runs); `spatial-ee sweep status {}` follows it",
        job.job_id,
        missing.len(),
        sweep.dir().display()
    ))
}
