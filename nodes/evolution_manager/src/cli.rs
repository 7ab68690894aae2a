//! `evolution_manager`: the ROS 2 node that runs the generation loop of
//! the engine, driving the physics node and the controller processes only
//! through DDS (rosters, genomes, window start and end, evaluations), and
//! writes the same run records as `spatial-ee run`.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::ros;
use anyhow::Context;
use clap::Parser;

/// Run an experiment as the evolution manager of the ROS 2 ecosystem.
#[derive(Debug, Parser)]
#[command(name = "evolution_manager", version, about)]
struct Args {
    /// The experiment config (YAML); not needed with --resume.
    #[arg(required_unless_present = "resume")]
    config: Option<PathBuf>,
    /// Override the config's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Output folder (default runs/<config name>-seed<seed>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a config key (repeatable), e.g. --set window.bias=nearest_zone.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Continue the run recorded in DIR.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "seed", "out", "overrides"])]
    resume: Option<PathBuf>,
    /// Controller processes (slot k belongs to process k mod M).
    #[arg(long, default_value_t = 1)]
    processes: u32,
    /// How long to wait for every slot's controller to be ready, s; then
    /// the window starts anyway (missing slots time out in the physics node).
    #[arg(long, default_value_t = 30.0)]
    ready_timeout_s: f64,
    /// How long to wait for the physics node to appear, s.
    #[arg(long, default_value_t = 60.0)]
    physics_timeout_s: f64,
    /// The longest wait for one physics reply (an evaluation batch, a
    /// window), s; default 60 s plus 0.1 s per simulated robot-second of
    /// the request (100 robots x 60 s: 660 s). The run fails when it passes
    /// (and at once when the physics node's endpoints disappear).
    #[arg(long, value_name = "S")]
    reply_timeout_s: Option<f64>,
    /// Write a top-down SVG of the arena every generation.
    #[arg(long)]
    pictures: bool,
    /// The lockstep form the physics node and the controllers were started
    /// with (`batched`, `per-robot`; ecosystem.sh passes its own). The
    /// manager's exchanges are the same in both; the run's provenance
    /// records it.
    #[arg(long, default_value_t = msgs::LockstepMode::Batched)]
    lockstep: msgs::LockstepMode,
}

/// What `--ros-args` may set: every parameter `/evolution_manager` reports,
/// as its own option or config key.
pub(crate) const ROS_ARGS: node_support::ros_args::NodeSpec = {
    use node_support::ros_args::Param::{Flag, Set};
    node_support::ros_args::NodeSpec {
        name: "evolution_manager",
        fixed_name: None,
        params: &[
            ("seed", Flag("--seed")),
            ("generations", Set("generations")),
            ("population", Set("population.initial")),
            ("processes", Flag("--processes")),
            ("experiment", Set("name")),
        ],
    }
};

/// The `evolution_manager` program: parses its command line (and `--ros-args`), runs
/// the node until it is done or signalled, and returns its exit status. The
/// executable of the `spatial_ee` ROS 2 package calls it with its build
/// (`record::build_info!`), which the run's provenance records.
pub fn main(build: record::BuildInfo) -> ExitCode {
    let argv = node_support::ros_args::take_or_exit(&ROS_ARGS, "evolution_manager");
    node_support::security::set_default_enclave("/spatial_ee/evolution_manager");
    node_support::init_logging();
    node_support::exit_when_orphaned("evolution_manager");
    match run(&Args::parse_from(argv), build) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args, build: record::BuildInfo) -> anyhow::Result<()> {
    anyhow::ensure!(args.processes >= 1, "--processes must be at least 1");
    anyhow::ensure!(
        args.ready_timeout_s.is_finite() && args.ready_timeout_s > 0.0,
        "--ready-timeout-s must be a positive number"
    );
    if let Some(s) = args.reply_timeout_s {
        anyhow::ensure!(
            s.is_finite() && s > 0.0,
            "--reply-timeout-s = {s} is not allowed: must be a positive number of seconds"
        );
    }
    let settings = ros::Settings {
        processes: args.processes,
        ready_timeout: std::time::Duration::from_secs_f64(args.ready_timeout_s),
        physics_timeout: std::time::Duration::from_secs_f64(args.physics_timeout_s.max(0.1)),
        reply_timeout: args.reply_timeout_s.map(std::time::Duration::from_secs_f64),
        pictures: args.pictures,
        build: Some(build),
        lockstep: args.lockstep,
    };
    let summary = if let Some(dir) = &args.resume {
        ros::resume(dir, &settings)
            .with_context(|| format!("resuming the run in {}", dir.display()))?
    } else {
        let path = args
            .config
            .as_deref()
            .context("a config file is required")?;
        let mut overrides = args.overrides.clone();
        if let Some(seed) = args.seed {
            overrides.push(format!("seed={seed}"));
        }
        let config = config::load_file(path, &overrides)?;
        let out = args
            .out
            .clone()
            .unwrap_or_else(|| runner::default_out_dir(path, config.seed));
        ros::start(config, &out, &settings)
            .with_context(|| format!("running into {}", out.display()))?
    };
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}
