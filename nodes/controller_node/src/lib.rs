//! `controller_node`: one controller process of the ROS 2 ecosystem. It
//! hosts the CPG controllers of every arena slot k with k % M == P: on each
//! `/evolution/roster` it decodes its slots' genomes and answers
//! `/evolution/controllers_ready`; in the mating window it answers every
//! `/lockstep/states` (every slot's joint states and direction of a control
//! step) with one `/lockstep/commands` for its slots, computed exactly as
//! the in-process runner does, and copies each slot's command to
//! `/robot_<k>/joint_commands` while someone else subscribes there.
//!
//! It does not simulate, select or record anything. This file parses and
//! validates the arguments, installs logging and the signal handlers and
//! calls [`ros::run`]; the slot bookkeeping is plain code in `host.rs` and
//! `slots.rs`, the timing decisions in `pacing.rs`.

mod host;
mod pacing;
mod ros;
mod slots;

use std::path::PathBuf;

use anyhow::{Context as _, Result, bail};
use clap::Parser;

use crate::host::ControllerHost;
use crate::slots::Ownership;

/// Host the controllers of the arena slots k with k % PROCESSES == PROCESS.
#[derive(Debug, Parser)]
#[command(name = "controller_node", version)]
struct Args {
    /// The experiment config (YAML); only `substrate` is used here.
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
    /// Override a config key, e.g. `--set substrate.cpg_omega=2` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// This process's index P, in [0, PROCESSES).
    #[arg(long, value_name = "P")]
    process: u32,
    /// Number of controller processes M, >= 1.
    #[arg(long, value_name = "M")]
    processes: u32,
    /// The form of the lockstep, as physics_node's `--lockstep`: `batched`
    /// (`/lockstep/states` in, `/lockstep/commands` out) or `per-robot`
    /// (each slot's node on its own `/robot_<k>/` topics).
    #[arg(long, value_name = "MODE", default_value = "batched")]
    lockstep: msgs::LockstepMode,
    /// Before answering a roster ready, wait (at most 10 s) until these
    /// slots' `joint_commands` have a subscriber besides the physics node:
    /// `all`, `none` or `0,3` (ecosystem.sh --record passes its
    /// --record-robots, so the bag holds every step's commands).
    #[arg(long, value_name = "SLOTS", default_value = "none")]
    await_observers: msgs::Robots,
    /// Exit (status 0) once the run's manager has published the run's
    /// outcome on `/evolution/generation`: for a host that runs no manager
    /// (`ecosystem.sh --only`).
    #[arg(long)]
    until_run_end: bool,
    /// Validate the arguments and the config, then exit without joining DDS.
    #[arg(long)]
    check: bool,
}

/// What `--ros-args` may set: every parameter `/controller_process_<p>`
/// reports, as its own option.
pub(crate) const ROS_ARGS: node_support::ros_args::NodeSpec = {
    use node_support::ros_args::Param::Flag;
    node_support::ros_args::NodeSpec {
        name: "controller_process",
        fixed_name: Some(
            "the manager and the physics node know a controller process and its slots by their \
             node names (/controller_process_<p>, /controller_<k>)",
        ),
        params: &[
            ("config", Flag("--config")),
            ("process", Flag("--process")),
            ("processes", Flag("--processes")),
            ("lockstep", Flag("--lockstep")),
        ],
    }
};

/// The `controller_node` program: parses its command line (and `--ros-args`), runs
/// the node until it is done or signalled, and returns its exit status. The
/// executable of the `spatial_ee` ROS 2 package calls it.
pub fn main() -> std::process::ExitCode {
    let argv = node_support::ros_args::take_or_exit(&ROS_ARGS, "controller_node");
    node_support::init_logging();
    node_support::exit_when_orphaned("controller_node");
    match run(Args::parse_from(argv)) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("controller_node: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<()> {
    if args.processes == 0 {
        bail!("--processes must be >= 1, got 0");
    }
    if args.process >= args.processes {
        bail!(
            "--process must be in [0, --processes = {}), got {}",
            args.processes,
            args.process
        );
    }
    let config = config::load_file(&args.config, &args.set)
        .with_context(|| format!("loading the config {}", args.config.display()))?;
    let substrate = config
        .substrate
        .validate()
        .context("the config's substrate")?;
    node_support::security::set_default_enclave(format!("/spatial_ee/controller_{}", args.process));
    let settings = node_support::DdsSettings::from_env().context("the ROS 2 environment")?;
    if args.check {
        println!(
            "ok: process {} of {}, {} joints, domain {}",
            args.process,
            args.processes,
            substrate.n_joints(),
            settings.domain_id
        );
        return Ok(());
    }
    let ownership = Ownership {
        process: args.process,
        processes: args.processes,
    };
    let host = ControllerHost::new(
        ownership,
        substrate,
        // No window of this run holds more robots than its population's
        // bound (the run ends at it).
        config.population.max.min(config::MAX_ROBOTS),
        config.slots.clone(),
    );
    let stop = node_support::stop_on_signals(None)?;
    let params = ros::NodeParams {
        config: args.config.display().to_string(),
        process: args.process,
        processes: args.processes,
        lockstep: args.lockstep,
        await_observers: args.await_observers.clone(),
        until_run_end: args.until_run_end,
    };
    tracing::info!(
        process = args.process,
        processes = args.processes,
        lockstep = %args.lockstep,
        config = %args.config.display(),
        "starting"
    );
    ros::run(settings, &params, host, &stop)
}
