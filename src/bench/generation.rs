//! `spatial-ee-bench generation`: where the time of one generation goes.

use std::time::Instant;

use anyhow::Context;
use config::ExperimentConfig;
use evolution::{EngineError, EvalPurpose, Evaluate, MatingWindow, WindowOutcome, WindowSpec};
use mujoco_rs::prelude::*;
use neat::Genome;
use runner::{LocalEvaluator, LocalWindow, Run, RunOptions};
use serde_json::json;

/// Options of the generation benchmark.
#[derive(Debug, clap::Args)]
pub struct GenerationArgs {
    /// Robots.
    #[arg(long, default_value_t = 30)]
    robots: usize,
    /// Mating window, simulated s.
    #[arg(long, default_value_t = 60.0)]
    window_s: f64,
    /// Isolated evaluation, simulated s.
    #[arg(long, default_value_t = 30.0)]
    eval_s: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// An evaluator that adds up the time spent in it.
struct Timed<T> {
    inner: T,
    seconds: f64,
}

impl<T: Evaluate> Evaluate for Timed<T> {
    fn evaluate(
        &mut self,
        genomes: &[&Genome],
        purpose: EvalPurpose,
    ) -> Result<Vec<f64>, EngineError> {
        let t = Instant::now();
        let r = self.inner.evaluate(genomes, purpose);
        self.seconds += t.elapsed().as_secs_f64();
        r
    }
}

impl<T: MatingWindow> MatingWindow for Timed<T> {
    fn run(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError> {
        let t = Instant::now();
        let r = self.inner.run(spec);
        self.seconds += t.elapsed().as_secs_f64();
        r
    }
}

/// Seconds for bare mj_step on a fresh data of `model` (the window's start
/// state) replaying the window's logged ctrl, so that both arms simulate
/// the same motion: the ratio then measures the window's own overhead.
fn bare_replay(model: &std::sync::Arc<MjModel>, ctrl_log: &[f64]) -> f64 {
    let mut data = MjData::new(model.clone());
    let nu = data.ctrl().len().max(1);
    let t = Instant::now();
    for ctrl in ctrl_log.chunks_exact(nu) {
        data.ctrl_mut().copy_from_slice(ctrl);
        data.step();
    }
    t.elapsed().as_secs_f64()
}

pub fn run(args: &GenerationArgs) -> anyhow::Result<()> {
    let mut config = ExperimentConfig {
        seed: args.seed,
        generations: 2,
        threads: 2,
        ..ExperimentConfig::default()
    };
    config.population.initial = args.robots;
    config.population.max = config::MAX_ROBOTS;
    config.window.duration_s = args.window_s;
    config.evaluation.duration_s = args.eval_s;
    // Everyone within reach pairs, so that the generation has births.
    config.pairing.radius = 100.0;
    config.validate()?;

    // Evaluation speed-up: the same batch on 1 and on 2 threads.
    let genomes: Vec<Genome> = {
        let (engine, _) = evolution::Engine::new(config.clone(), &mut ZeroEval)?;
        engine
            .state()
            .population
            .iter()
            .map(|i| i.genome.clone())
            .collect()
    };
    let refs: Vec<&Genome> = genomes.iter().collect();
    let mut one = LocalEvaluator::new(&config, 1)?;
    let mut two = LocalEvaluator::new(&config, 2)?;
    let t = Instant::now();
    let f1 = one.evaluate(&refs, EvalPurpose::Birth)?;
    let eval_1 = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let f2 = two.evaluate(&refs, EvalPurpose::Birth)?;
    let eval_2 = t.elapsed().as_secs_f64();
    anyhow::ensure!(f1 == f2, "fitness differs between 1 and 2 threads");

    // One generation with records, each phase timed.
    let dir = std::env::temp_dir().join(format!(
        "spatial-ee-bench-generation-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let eval = Timed {
        inner: LocalEvaluator::new(&config, 2)?,
        seconds: 0.0,
    };
    let mut inner = LocalWindow::new(&config)?;
    inner.runner.ctrl_log = Some(Vec::new());
    let window = Timed {
        inner,
        seconds: 0.0,
    };
    let t = Instant::now();
    let mut run = Run::create(config.clone(), &dir, &RunOptions::default(), eval, window)
        .context("bench run")?;
    let create_s = t.elapsed().as_secs_f64();
    let init_eval_s = run.evaluator().seconds;
    let t = Instant::now();
    let report = run.step()?;
    let step_s = t.elapsed().as_secs_f64();
    let eval_s = run.evaluator().seconds;
    let window_s = run.window().seconds;
    let engine_s = run.last_engine_s();
    let records_s = (create_s - init_eval_s) + (step_s - engine_s);
    let selection_s = engine_s - window_s - (eval_s - init_eval_s);
    let window_steps = run.window().inner.runner.last_steps;

    // Bare mj_step on the world of that window, replaying its controls,
    // right after it in the same process.
    let model = run.window().inner.runner.arena().model().clone();
    let log = run.window().inner.runner.ctrl_log.as_deref().unwrap_or(&[]);
    let bare_rate = window_steps as f64 / bare_replay(&model, log);
    let window_rate = window_steps as f64 / window_s;
    let _ = std::fs::remove_dir_all(&dir);

    let out = json!({
        "bench": "generation",
        "robots": args.robots,
        "window_simulated_s": args.window_s,
        "eval_simulated_s": args.eval_s,
        "births": report.stats.births,
        "wall_s": {
            "evaluation": eval_s,
            "mating_window": window_s,
            "selection": selection_s,
            "records": records_s,
        },
        "arms": {
            "mating_window": "LocalWindow::run: rebuild, decode, controllers + bias every step, arena step with wrap, trajectories",
            "bare_mj_step": "mj_step alone on the same compiled world from the same start, replaying the window's logged ctrl",
            "eval": "the same 30 genomes' isolated evaluations on 1 and on 2 threads"
        },
        "window_steps_per_s": window_rate,
        "bare_mj_step_steps_per_s": bare_rate,
        "window_robot_steps_per_s": window_rate * args.robots as f64,
        "mating_ratio": window_rate / bare_rate,
        "eval_1_thread_s": eval_1,
        "eval_2_threads_s": eval_2,
        "eval_speedup_2_threads": eval_1 / eval_2,
    });
    crate::emit(&serde_json::to_string_pretty(&out)?)?;
    Ok(())
}

/// Fitness 0 for everyone: only used to draw the initial genomes.
struct ZeroEval;

impl Evaluate for ZeroEval {
    fn evaluate(
        &mut self,
        genomes: &[&Genome],
        _purpose: EvalPurpose,
    ) -> Result<Vec<f64>, EngineError> {
        Ok(vec![0.0; genomes.len()])
    }
}
