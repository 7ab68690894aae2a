//! `spatial-ee-bench sweep`: runs per hour of the local backend with 2
//! workers against 1 on the same small grid, side by side in interleaved
//! rounds (each run on one evaluation thread, so 2 workers use 2 cores).

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use serde_json::json;
use sweep::{Driver, Launcher, Plan, Quiet, Sweep};

/// Options of the sweep benchmark.
#[derive(Debug, clap::Args)]
pub struct SweepBenchArgs {
    /// The grid both arms sweep (small: every round runs it twice).
    #[arg(long, default_value = "configs/sweeps/bench.yaml")]
    grid: PathBuf,
    /// Interleaved rounds (1 worker, 2 workers; then the other order).
    #[arg(long, default_value_t = 2)]
    rounds: usize,
    /// Keep the sweep folders instead of removing them.
    #[arg(long)]
    keep: bool,
    /// Where the sweep folders go (default the temp dir). Every run syncs
    /// its records each generation, so on a slow disk a grid of short
    /// generations measures the disk's sync rate; /dev/shm takes it out.
    #[arg(long, value_name = "DIR")]
    scratch: Option<PathBuf>,
    /// Also submit the grid as a SLURM job array (sbatch must reach a
    /// cluster, e.g. launch_scripts/slurm.sh's) and compare it with the
    /// local backend on 2 workers: `slurm_overhead_s`.
    #[arg(long)]
    slurm: bool,
}

/// Seconds from `t0` until each run of `sweep` finished its generation 0,
/// and until every run finished; polled every 50 ms for at most `limit`.
fn watch(sweep: &Sweep, t0: Instant, limit: Duration) -> anyhow::Result<(Vec<f64>, f64)> {
    let runs = sweep.runs();
    let mut first: Vec<Option<f64>> = vec![None; runs.len()];
    loop {
        let now = t0.elapsed().as_secs_f64();
        for (slot, run) in first.iter_mut().zip(runs) {
            if slot.is_none() && sweep.progress(run).is_some() {
                *slot = Some(now);
            }
        }
        let done = runs
            .iter()
            .all(|r| sweep.run_dir(r).join(record::SUMMARY_FILE).exists());
        if done {
            let first = first.iter().map(|f| f.unwrap_or(now)).collect();
            return Ok((first, now));
        }
        anyhow::ensure!(
            t0.elapsed() < limit,
            "the sweep in {} did not finish within {} s",
            sweep.dir().display(),
            limit.as_secs()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The SLURM arm against a local 2-worker arm, both watched the same way.
fn slurm_arm(
    plan: &Plan,
    launcher: &Launcher,
    scratch: &std::path::Path,
) -> anyhow::Result<serde_json::Value> {
    anyhow::ensure!(
        sweep::slurm::on_path("sbatch"),
        "--slurm: sbatch not found (SETUP_SLURM=1 bash launch_scripts/setup.sh; launch_scripts/slurm.sh starts a cluster)"
    );
    let limit = Duration::from_secs(1800);
    let local = Sweep::create(plan, &scratch.join("slurm-local"))?;
    let stop = AtomicBool::new(false);
    let t0 = Instant::now();
    let (local_first, local_total) = std::thread::scope(|scope| {
        let watcher = scope.spawn(|| watch(&local, t0, limit));
        let r = sweep::run_local(&local, launcher, 2, &stop, &mut Quiet);
        let w = watcher
            .join()
            .map_err(|_| anyhow::anyhow!("the watcher thread panicked"))?;
        r?;
        w
    })?;
    let remote = Sweep::create(plan, &scratch.join("slurm-array"))?;
    let indices: Vec<usize> = (0..remote.runs().len()).collect();
    let opts = sweep::slurm::SlurmOptions {
        binary: launcher.binary.clone(),
        runs_per_task: 1,
        partition: None,
        time: None,
        cpus_per_task: 1,
        mem: None,
        task_args: Vec::new(),
    };
    let (script, tasks) = sweep::slurm::write_script(&remote, &indices, &opts)?;
    let t0 = Instant::now();
    let job = sweep::slurm::submit(&remote, &script, tasks)?;
    let (slurm_first, slurm_total) = watch(&remote, t0, limit)?;
    Ok(json!({
        "job_id": job.job_id,
        // Median seconds from submission to a task's first generation
        // (queueing, task start, generation 0), and the same from the start
        // of the local sweep on 2 workers.
        "slurm_overhead_s": crate::median(&slurm_first),
        "local_first_generation_median_s": crate::median(&local_first),
        "slurm_total_wall_s": slurm_total,
        "local_2_workers_total_wall_s": local_total,
        "slurm_vs_local_wall": slurm_total / local_total,
    }))
}

/// CPU seconds of this process's reaped children (user + system), from
/// /proc/self/stat; the runs are those children.
fn children_cpu_s() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the command name (which may hold spaces) in parentheses.
    let Some((_, rest)) = stat.rsplit_once(')') else {
        return f64::NAN;
    };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // cutime and cstime are fields 16 and 17 of the whole line.
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (ticks(13) + ticks(14)) / 100.0
}

/// The 1-minute load average: how busy the machine was besides this.
fn loadavg() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|t| t.split_whitespace().next().and_then(|f| f.parse().ok()))
        .unwrap_or(f64::NAN)
}

pub fn run(args: &SweepBenchArgs) -> anyhow::Result<()> {
    let plan = Plan::load(&args.grid)?;
    let runs = plan.run_count();
    let launcher = Launcher {
        binary: crate::spatial_ee()?,
        driver: Driver::InProcess,
        threads: Some(1),
        grace: Duration::from_secs(10),
    };
    let scratch = args
        .scratch
        .clone()
        .unwrap_or_else(std::env::temp_dir)
        .join(format!("spatial-ee-bench-sweep-{}", std::process::id()));
    let stop = AtomicBool::new(false);
    let mut walls = [Vec::new(), Vec::new()];
    let mut busy = [Vec::new(), Vec::new()];
    let load_start = loadavg();
    for round in 0..args.rounds.max(1) {
        let order: [usize; 2] = if round % 2 == 0 { [1, 2] } else { [2, 1] };
        for workers in order {
            let dir = scratch.join(format!("round{round}-w{workers}"));
            let sweep = Sweep::create(&plan, &dir)?;
            let cpu0 = children_cpu_s();
            let t0 = Instant::now();
            let report = sweep::run_local(&sweep, &launcher, workers, &stop, &mut Quiet)?;
            let wall = t0.elapsed().as_secs_f64();
            anyhow::ensure!(
                report.done == runs,
                "round {round} with {workers} worker(s): {} of {runs} runs finished ({} failed); see {}",
                report.done,
                report.failed,
                dir.display()
            );
            tracing::info!(
                round,
                workers,
                wall_s = format!("{wall:.1}"),
                "bench sweep arm done"
            );
            walls[workers - 1].push(wall);
            busy[workers - 1].push((children_cpu_s() - cpu0) / wall);
        }
    }
    let slurm = if args.slurm {
        Some(slurm_arm(&plan, &launcher, &scratch)?)
    } else {
        None
    };
    if !args.keep {
        let _ = std::fs::remove_dir_all(&scratch);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (w1, w2) = (mean(&walls[0]), mean(&walls[1]));
    let rph = |w: f64| runs as f64 * 3600.0 / w;
    let out = json!({
        "grid": args.grid.display().to_string(),
        "scratch": scratch.display().to_string(),
        "runs_per_sweep": runs,
        "rounds": args.rounds.max(1),
        "cores": std::thread::available_parallelism().map_or(1, usize::from),
        "wall_s_1_worker": walls[0],
        "wall_s_2_workers": walls[1],
        "runs_per_hour_1_worker": rph(w1),
        "runs_per_hour_2_workers": rph(w2),
        "speedup_2_workers": w1 / w2,
        "mean_run_wall_s_1_worker": w1 / runs as f64,
        // Cores the runs kept busy (CPU s / wall s): 1 and 2 when the
        // machine had two free cores; less means others used them.
        "cores_busy_1_worker": mean(&busy[0]),
        "cores_busy_2_workers": mean(&busy[1]),
        "loadavg_1min_start": load_start,
        "loadavg_1min_end": loadavg(),
    });
    let mut out = out;
    if let (Some(s), Some(o)) = (slurm, out.as_object_mut()) {
        o.insert("slurm_overhead_s".into(), s["slurm_overhead_s"].clone());
        o.insert("slurm".into(), s);
    }
    crate::emit(&serde_json::to_string_pretty(&out)?)
}
