//! `spatial-ee-bench ecosystem`: whole generations as the ROS 2 ecosystem
//! against `spatial-ee run`, side by side on the same config.
//!
//! Both arms run the same experiment to the same records (checked): the
//! in-process one with `LocalEvaluator` and `LocalWindow`, the ecosystem
//! with a real `physics_node` and `controller_node` processes and the
//! manager's own code over DDS (`evolution_manager::ros::start_on`, in
//! this process, as the `evolution_manager` binary runs it). Each
//! generation's time is its `wall_s` in `generations.csv`: generation 0 is
//! the initial population's isolated evaluations, every later one a mating
//! window, selection and the newborns' evaluations.

use std::path::{Path, PathBuf};

use anyhow::Context;
use config::ExperimentConfig;
use evolution_manager::ros::DdsSettings;
use runner::{LocalEvaluator, LocalWindow, Run, RunOptions};
use serde_json::json;

/// Options of the ecosystem generation benchmark.
#[derive(Debug, clap::Args)]
pub struct EcosystemArgs {
    /// Robots (everyone pairs, so each generation has as many newborns).
    #[arg(long, default_value_t = 30)]
    robots: usize,
    /// Mating window, simulated s.
    #[arg(long, default_value_t = 10.0)]
    window_s: f64,
    /// Isolated evaluation, simulated s.
    #[arg(long, default_value_t = 10.0)]
    eval_s: f64,
    /// Control decimation of the window and the evaluations.
    #[arg(long, default_value_t = 1)]
    decimation: u32,
    /// `window.actuation_delay_steps` (0 or 1).
    #[arg(long, default_value_t = 0)]
    actuation_delay_steps: u32,
    /// Timed generations after generation 0, per arm and round.
    #[arg(long, default_value_t = 1)]
    generations: u32,
    /// Rounds, each in process then as the ecosystem.
    #[arg(long, default_value_t = 1)]
    rounds: u32,
    /// Controller processes.
    #[arg(long, default_value_t = 2)]
    controllers: u32,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Folder of physics_node and controller_node (default: next to this
    /// binary).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
}

fn experiment(args: &EcosystemArgs) -> anyhow::Result<ExperimentConfig> {
    let mut c = ExperimentConfig {
        name: "bench-ecosystem".into(),
        seed: args.seed,
        generations: args.generations,
        ..ExperimentConfig::default()
    };
    c.population.initial = args.robots;
    c.population.max = config::MAX_ROBOTS;
    c.window.duration_s = args.window_s;
    c.window.decimation = args.decimation;
    c.window.actuation_delay_steps = args.actuation_delay_steps;
    c.window.bias = config::Bias::NearestNeighbor;
    c.evaluation.duration_s = args.eval_s;
    c.evaluation.decimation = args.decimation;
    // Everyone within reach pairs: robots / 2 pairs, `robots` newborns.
    c.pairing.radius = 100.0;
    c.validate()?;
    Ok(c)
}

/// `generations.csv` of `dir`: each row's `wall_s`, and the rows without it.
fn rows(dir: &Path) -> anyhow::Result<(Vec<f64>, Vec<String>)> {
    let path = dir.join("generations.csv");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .context("empty generations.csv")?
        .split(',')
        .collect();
    let wall = header
        .iter()
        .position(|h| *h == "wall_s")
        .context("no wall_s column")?;
    let (mut walls, mut rest) = (Vec::new(), Vec::new());
    for line in lines {
        let mut cells: Vec<&str> = line.split(',').collect();
        anyhow::ensure!(
            cells.len() == header.len(),
            "short row in {}",
            path.display()
        );
        walls.push(cells.remove(wall).parse()?);
        rest.push(cells.join(","));
    }
    Ok((walls, rest))
}

fn in_process(config: &ExperimentConfig, out: &Path) -> anyhow::Result<()> {
    let mut run = Run::create(
        config.clone(),
        out,
        &RunOptions::default(),
        LocalEvaluator::new(config, config.threads)?,
        LocalWindow::new(config)?,
    )?;
    while run.engine().outcome().is_none() {
        run.step()?;
    }
    run.finish()?;
    Ok(())
}

fn ecosystem(
    args: &EcosystemArgs,
    bins: &Path,
    config: &ExperimentConfig,
    config_path: &Path,
    out: &Path,
    domain: u32,
) -> anyhow::Result<()> {
    let _nodes = crate::dds::spawn_nodes(
        bins,
        config_path,
        domain,
        args.controllers,
        msgs::LockstepMode::Batched,
        None,
    )?;
    let settings = crate::manager_settings(args.controllers);
    let dds = DdsSettings::localhost(domain as u16);
    evolution_manager::ros::start_on(config.clone(), out, &settings, dds)?;
    Ok(())
}

fn sum(v: &[f64]) -> f64 {
    v.iter().sum()
}

pub fn run(args: &EcosystemArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        (2..=config::MAX_ROBOTS / 2).contains(&args.robots),
        "--robots must be in [2, 75] (everyone pairs, so the population doubles before death)"
    );
    anyhow::ensure!(args.generations >= 1, "--generations must be >= 1");
    anyhow::ensure!(args.rounds >= 1, "--rounds must be >= 1");
    let config = experiment(args)?;
    let bins = crate::node_bins(
        args.bin_dir.as_deref(),
        &["physics_node", "controller_node"],
    )?;
    let dir =
        std::env::temp_dir().join(format!("spatial-ee-bench-ecosystem-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)?;
    let config_path = dir.join("config.yaml");
    std::fs::write(&config_path, config::to_yaml(&config))?;

    let (mut local_gen0, mut dds_gen0) = (Vec::new(), Vec::new());
    let (mut local_gens, mut dds_gens) = (Vec::new(), Vec::new());
    let mut identical = true;
    for round in 0..args.rounds {
        let local = dir.join(format!("local-{round}"));
        in_process(&config, &local)?;
        // Its own domain per round: the last round's nodes may linger in
        // discovery for a while.
        let domain = 140 + std::process::id() % 10 + round;
        let dds = dir.join(format!("dds-{round}"));
        ecosystem(args, &bins, &config, &config_path, &dds, domain)?;
        let (lw, lr) = rows(&local)?;
        let (dw, dr) = rows(&dds)?;
        identical &= lr == dr
            && std::fs::read(local.join("genomes.jsonl"))?
                == std::fs::read(dds.join("genomes.jsonl"))?;
        local_gen0.push(lw[0]);
        dds_gen0.push(dw[0]);
        local_gens.extend_from_slice(&lw[1..]);
        dds_gens.extend_from_slice(&dw[1..]);
    }
    let _ = std::fs::remove_dir_all(&dir);
    let results = json!({
        "bench": "ecosystem",
        "robots": args.robots,
        "window_simulated_s": args.window_s,
        "evaluation_simulated_s": args.eval_s,
        "decimation": args.decimation,
        "actuation_delay_steps": args.actuation_delay_steps,
        "controller_processes": args.controllers,
        "rounds": args.rounds,
        "inprocess_generation_s": local_gens,
        "ecosystem_generation_s": dds_gens,
        "generation_ratio": sum(&local_gens) / sum(&dds_gens),
        "inprocess_generation_0_s": local_gen0,
        "ecosystem_generation_0_s": dds_gen0,
        "generation_0_ratio": sum(&local_gen0) / sum(&dds_gen0),
        "identical_records": identical,
        "load_average": std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim(),
        "arms": {
            "inprocess": "spatial-ee run's ports (LocalEvaluator on config.threads = every core, LocalWindow) driving the engine with records",
            "ecosystem": "physics_node and controller_node processes over DDS (batched lockstep) with the evolution manager's code in this process, the same config and seed",
            "generation_s": "wall_s of each generation after generation 0 (the mating window, selection, the newborns' isolated evaluations, the records); generation_ratio = in-process seconds / ecosystem seconds",
            "generation_0_s": "wall_s of generation 0: the initial population's isolated evaluations and records",
        },
    });
    crate::emit(&serde_json::to_string_pretty(&results)?)
}
