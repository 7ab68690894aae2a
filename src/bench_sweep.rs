//! `spatial-ee bench sweep`: runs per hour of the local backend with 2
//! workers against 1 on the same small grid, side by side in interleaved
//! rounds (each run on one evaluation thread, so 2 workers use 2 cores).

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use anyhow::Context;
use serde_json::json;
use sweep::{Driver, Launcher, Plan, Quiet, Sweep};

/// Options of the sweep benchmark.
#[derive(Debug, clap::Args)]
pub struct SweepBenchArgs {
    /// The grid both arms sweep (small: every round runs it twice).
    #[arg(long, default_value = "configs/sweeps/smoke.yaml")]
    grid: PathBuf,
    /// Interleaved rounds (1 worker, 2 workers; then the other order).
    #[arg(long, default_value_t = 2)]
    rounds: usize,
    /// Keep the sweep folders (under the temp dir) instead of removing them.
    #[arg(long)]
    keep: bool,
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
        binary: std::env::current_exe().context("the path of this binary")?,
        driver: Driver::InProcess,
        threads: Some(1),
        grace: Duration::from_secs(10),
    };
    let scratch =
        std::env::temp_dir().join(format!("spatial-ee-bench-sweep-{}", std::process::id()));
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
    if !args.keep {
        let _ = std::fs::remove_dir_all(&scratch);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (w1, w2) = (mean(&walls[0]), mean(&walls[1]));
    let rph = |w: f64| runs as f64 * 3600.0 / w;
    let out = json!({
        "grid": args.grid.display().to_string(),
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
    crate::emit(&serde_json::to_string_pretty(&out)?)
}
