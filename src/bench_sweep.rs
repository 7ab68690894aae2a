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
    for round in 0..args.rounds.max(1) {
        let order: [usize; 2] = if round % 2 == 0 { [1, 2] } else { [2, 1] };
        for workers in order {
            let dir = scratch.join(format!("round{round}-w{workers}"));
            let sweep = Sweep::create(&plan, &dir)?;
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
    });
    crate::emit(&serde_json::to_string_pretty(&out)?)
}
