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
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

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
    /// Before answering a roster ready, wait (at most 10 s) until these
    /// slots' `joint_commands` have a subscriber besides the physics node:
    /// `all`, `none` or `0,3` (ecosystem.sh --record passes its
    /// --record-robots, so the bag holds every step's commands).
    #[arg(long, value_name = "SLOTS", default_value = "none")]
    await_observers: msgs::Robots,
    /// Validate the arguments and the config, then exit without joining DDS.
    #[arg(long)]
    check: bool,
}

fn main() -> std::process::ExitCode {
    msgs::init_logging();
    msgs::exit_when_orphaned("controller_node");
    match run(Args::parse()) {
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
    let settings = msgs::DdsSettings::from_env().context("the ROS 2 environment")?;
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
    let host = ControllerHost::new(ownership, substrate, config::MAX_ROBOTS);
    let stop = Arc::new(AtomicBool::new(false));
    install_stop_on_signals(Arc::clone(&stop))?;
    let params = ros::NodeParams {
        config: args.config.display().to_string(),
        process: args.process,
        processes: args.processes,
        await_observers: args.await_observers.clone(),
    };
    tracing::info!(
        process = args.process,
        processes = args.processes,
        config = %args.config.display(),
        "starting"
    );
    ros::run(settings, &params, host, &stop)
}

/// Set `stop` on SIGINT or SIGTERM. The handlers are registered before
/// this returns, so a signal sent right after start is not missed.
fn install_stop_on_signals(stop: Arc<AtomicBool>) -> Result<()> {
    use tokio::signal::unix::{SignalKind, signal};
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("building the signal runtime")?;
    let (mut term, mut int) = runtime
        .block_on(async {
            Ok::<_, std::io::Error>((
                signal(SignalKind::terminate())?,
                signal(SignalKind::interrupt())?,
            ))
        })
        .context("installing the SIGINT/SIGTERM handlers")?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            runtime.block_on(async {
                tokio::select! {
                    _ = term.recv() => tracing::info!("SIGTERM: stopping"),
                    _ = int.recv() => tracing::info!("SIGINT: stopping"),
                }
            });
            stop.store(true, Ordering::Relaxed);
        })
        .context("starting the signal thread")?;
    Ok(())
}
