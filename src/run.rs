//! `spatial-ee run`: an experiment in one process, with records.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::Context;
use config::ExperimentConfig;
use evolution::GenerationStats;
use runner::{LocalEvaluator, LocalWindow, Run, RunOptions};

/// Options of `spatial-ee run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The experiment config (YAML); not needed with --resume.
    #[arg(required_unless_present = "resume")]
    config: Option<PathBuf>,
    /// Override the config's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Output folder (default runs/<config name>-seed<seed>); must not hold
    /// a run already.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a config key, e.g. --set window.bias=nearest_zone (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Validate the config, print it fully resolved, and exit.
    #[arg(long)]
    check: bool,
    /// Continue the run recorded in DIR from its last checkpoint.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "seed", "out", "overrides", "check"])]
    resume: Option<PathBuf>,
    /// Write a top-down SVG of the arena every generation (pictures/).
    #[arg(long)]
    pictures: bool,
    /// Evaluation threads (overrides the config's `threads`; 0 = every core).
    #[arg(long)]
    threads: Option<usize>,
}

fn load(args: &RunArgs, path: &Path) -> anyhow::Result<ExperimentConfig> {
    let mut overrides = args.overrides.clone();
    if let Some(seed) = args.seed {
        overrides.push(format!("seed={seed}"));
    }
    if let Some(t) = args.threads {
        overrides.push(format!("threads={t}"));
    }
    Ok(config::load_file(path, &overrides)?)
}

/// Progress on a terminal: a bar; elsewhere: one log line per generation.
struct Reporter {
    bar: Option<indicatif::ProgressBar>,
}

impl Reporter {
    fn new(planned: u32, done: u32) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(planned as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "gen {pos}/{len} [{bar:30}] {msg} (eta {eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            bar.set_position(done as u64);
            bar
        });
        Self { bar }
    }
}

impl runner::Progress for Reporter {
    fn generation(&mut self, s: &GenerationStats, _planned: u32, wall_s: f64) {
        match &self.bar {
            Some(bar) => {
                bar.set_position(s.generation as u64);
                bar.set_message(format!(
                    "pop {} best {:.3} m matings {}",
                    s.population, s.fitness_max, s.matings
                ));
            }
            None => tracing::info!(
                generation = s.generation,
                population = s.population,
                births = s.births,
                deaths = s.deaths,
                matings = s.matings,
                fitness_best = %format_args!("{:.3}", s.fitness_max),
                fitness_mean = %format_args!("{:.3}", s.fitness_mean),
                wall_s = format!("{wall_s:.1}"),
                "generation done"
            ),
        }
    }
}

fn ports(config: &ExperimentConfig) -> Result<(LocalEvaluator, LocalWindow), runner::RunError> {
    Ok((
        LocalEvaluator::new(config, config.threads)?,
        LocalWindow::new(config)?,
    ))
}

/// Who drives a `spatial-ee run`: this binary, in process.
const DRIVER: record::Origin<'static> = record::Origin {
    build: record::build_info!("spatial-ee"),
    driver: record::Driver::InProcess,
    lockstep: None,
};

pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let mut run = if let Some(dir) = &args.resume {
        let stored = config::load_file(&dir.join(record::CONFIG_FILE), &[])
            .with_context(|| format!("resuming the run in {}", dir.display()))?;
        let options = RunOptions {
            pictures: args.pictures,
            provenance: Some(runner::provenance_of_resume(dir, &stored, &DRIVER)),
        };
        Run::resume(dir, &options, ports)
            .with_context(|| format!("resuming the run in {}", dir.display()))?
    } else {
        let path = args
            .config
            .as_deref()
            .context("a config file is required")?;
        let config = load(args, path)?;
        if args.check {
            crate::emit(&format!(
                "# {} is valid; fully resolved:\n{}{}",
                path.display(),
                profile_lines(&config),
                config::to_yaml(&config)
            ))?;
            return Ok(());
        }
        let out = args
            .out
            .clone()
            .unwrap_or_else(|| runner::default_out_dir(path, config.seed));
        tracing::info!(out = %out.display(), seed = config.seed, generations = config.generations, population = config.population.initial, "starting run");
        let options = RunOptions {
            pictures: args.pictures,
            provenance: Some(runner::provenance_of_start(&config, &DRIVER)),
        };
        let (eval, window) = ports(&config)?;
        Run::create(config, &out, &options, eval, window)
            .with_context(|| format!("starting the run in {}", out.display()))?
    };
    let planned = run.engine().config().generations;
    let mut reporter = Reporter::new(planned, run.engine().state().generation);
    let summary = run.run_to_end(&mut reporter)?;
    if let Some(bar) = &reporter.bar {
        bar.finish();
    }
    crate::emit(&serde_json::to_string_pretty(&summary)?)?;
    Ok(())
}

/// What `compat.profile` resolved to, as comment lines for `--check`: each
/// key of the profile with its value in the resolved config, and which of
/// them the config set itself.
fn profile_lines(config: &config::ExperimentConfig) -> String {
    let Some(resolved) = config::profile_resolution(config) else {
        return String::new();
    };
    let mut out = String::from("# compat.profile: authors resolved to:\n");
    for (key, value, own) in resolved {
        let note = if own { " (the config's own value)" } else { "" };
        out.push_str(&format!("#   {key}: {value}{note}\n"));
    }
    out
}
