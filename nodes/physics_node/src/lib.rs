//! `physics_node`: the ROS 2 node `/physics` that owns the MuJoCo arena.
//!
//! It answers `EvalRequest`s with isolated evaluations (the same code as
//! `spatial-ee run`) and runs each mating window of a `Roster` once its
//! `WindowStart` comes, stepping every slot in lockstep with the
//! controller nodes over `/robot_<k>/{direction,joint_states,joint_commands}`
//! and reporting a `WindowEnd` (protocol: msgs/README.md). A demo mode
//! (`--demo-robots N --demo-seconds T`) runs one window of N robots without
//! a manager, every slot holding its last command, so any DDS peer can
//! drive `/robot_<k>/joint_commands`.
//!
//! This file parses and validates the command line, installs logging
//! (stderr), traps SIGINT/SIGTERM and hands over to `ros::run`; the `ros`
//! folder is the one that touches DDS. The lockstep bookkeeping (`lockstep`), the
//! message conversions (`protocol`) and the arena view of `/arena/markers`
//! (`markers`) are plain, unit-tested code.

mod lockstep;
mod markers;
mod protocol;
mod ros;

use std::path::PathBuf;
use std::time::Duration;

use anyhow::bail;
use clap::Parser;

use crate::lockstep::{TimeoutPolicy, WaitRules};

/// The MuJoCo arena of the spatial-EE ecosystem as a ROS 2 node.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Experiment config (YAML), the same file the evolution manager gets,
    /// so window and evaluation settings agree. Optional in demo mode.
    #[arg(long, value_name = "FILE", required_unless_present = "demo_robots")]
    config: Option<PathBuf>,
    /// Config override `key.path=value`, as for the manager (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Override the config's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// A command later than this is counted as a timeout, ms (default 2000;
    /// 20 in demo mode).
    #[arg(long, value_name = "MS")]
    command_timeout_ms: Option<u64>,
    /// What a late command leads to: `wait` (keep waiting up to
    /// --wait-limit-s, then hold) or `hold` (keep the slot's last targets).
    #[arg(long, value_enum, default_value = "wait")]
    timeout_policy: TimeoutPolicy,
    /// `wait` policy: the longest wait for one command, s.
    #[arg(long, value_name = "S", default_value_t = 30.0)]
    wait_limit_s: f64,
    /// Before a window's first step, wait at most this long for every
    /// slot's controller endpoints to match, s.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    match_timeout_s: f64,
    /// Before a window's first step, also wait (as long) until these
    /// slots' `joint_states` have a subscriber: `all`, `none` or `0,3`
    /// (ecosystem.sh --record passes its --record-robots, so the bag holds
    /// every step).
    #[arg(long, value_name = "SLOTS", default_value = "none")]
    await_observers: msgs::Robots,
    /// Before joining, look this long for another physics node on the
    /// same ROS_DOMAIN_ID and refuse to start if one is there, s (0: do
    /// not look).
    #[arg(long, value_name = "S", default_value_t = 1.5)]
    clash_wait_s: f64,
    /// Demo: run one window of N robots on a grid, no manager; every slot
    /// holds its last command when none comes.
    #[arg(long, value_name = "N", requires = "demo_seconds")]
    demo_robots: Option<usize>,
    /// Demo: window length, simulated seconds.
    #[arg(long, value_name = "T", requires = "demo_robots")]
    demo_seconds: Option<f64>,
    /// Demo: sleep so that simulated time tracks wall time.
    #[arg(long, requires = "demo_robots")]
    realtime: bool,
    /// The form of the lockstep: `batched` (one `/lockstep/states` out,
    /// one `/lockstep/commands` back per controller process; the default)
    /// or `per-robot` (every slot over its own `/robot_<k>/` topics, each
    /// command stamped with the step it answers). The controller nodes
    /// must be started with the same. The config's `slots.external` are
    /// served over their own topics in either.
    #[arg(long, value_name = "MODE", default_value = "batched")]
    lockstep: msgs::LockstepMode,
    /// Exit (status 0) once the run's manager has published the run's
    /// outcome on `/evolution/generation`: for a host that runs no manager
    /// (`ecosystem.sh --only`).
    #[arg(long, conflicts_with = "demo_robots")]
    until_run_end: bool,
    /// Validate the arguments and the config, then exit.
    #[arg(long)]
    check: bool,
}

/// A demo window without a manager.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demo {
    /// Robots on the grid.
    pub robots: usize,
    /// Window length, simulated s.
    pub seconds: f64,
    /// Pace simulated time to wall time.
    pub realtime: bool,
}

/// Everything the node runs with, checked.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The experiment config (overrides and seed applied, validated).
    pub config: config::ExperimentConfig,
    /// Where it came from (empty in a demo without --config).
    pub config_path: String,
    /// The lockstep wait.
    pub rules: WaitRules,
    /// Longest wait for endpoint matching before a window.
    pub match_timeout: Duration,
    /// Slots whose observers a window waits for.
    pub await_observers: msgs::Robots,
    /// How long to look for another physics node on the domain at start.
    pub clash_wait: Duration,
    /// Demo mode.
    pub demo: Option<Demo>,
    /// The form of the lockstep.
    pub lockstep: msgs::LockstepMode,
    /// Stop once the run's manager published the run's outcome (a host
    /// without the manager: `ecosystem.sh --only`).
    pub until_run_end: bool,
}

fn settings(args: &Args) -> anyhow::Result<Settings> {
    let mut overrides = args.overrides.clone();
    if let Some(seed) = args.seed {
        overrides.push(format!("seed={seed}"));
    }
    let mut config = match &args.config {
        Some(path) => config::load_file(path, &overrides)?,
        None => config::from_yaml("demo defaults", "{}", &overrides)?,
    };
    let positive = |name: &str, v: f64| -> anyhow::Result<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            bail!("--{name} = {v} is not allowed: must be a finite number > 0")
        }
    };
    let demo = match (args.demo_robots, args.demo_seconds) {
        (Some(robots), Some(seconds)) => {
            if robots == 0 || robots > config::MAX_ROBOTS {
                bail!(
                    "--demo-robots = {robots} is not allowed: must be in 1..={}",
                    config::MAX_ROBOTS
                );
            }
            let seconds = positive("demo-seconds", seconds)?;
            config.window.duration_s = seconds;
            Some(Demo {
                robots,
                seconds,
                realtime: args.realtime,
            })
        }
        _ => None,
    };
    let timeout_ms = args
        .command_timeout_ms
        .unwrap_or(if demo.is_some() { 20 } else { 2000 });
    if timeout_ms == 0 {
        bail!("--command-timeout-ms = 0 is not allowed: must be >= 1");
    }
    let wait_limit = Duration::from_secs_f64(positive("wait-limit-s", args.wait_limit_s)?);
    let timeout = Duration::from_millis(timeout_ms);
    if args.timeout_policy == TimeoutPolicy::Wait && wait_limit < timeout {
        bail!(
            "--wait-limit-s = {} is shorter than --command-timeout-ms = {timeout_ms}",
            args.wait_limit_s
        );
    }
    Ok(Settings {
        config,
        config_path: args
            .config
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default(),
        rules: WaitRules {
            timeout,
            // Demo: no manager to wait for, so every slot holds.
            policy: if demo.is_some() {
                TimeoutPolicy::Hold
            } else {
                args.timeout_policy
            },
            wait_limit,
        },
        match_timeout: Duration::from_secs_f64(positive("match-timeout-s", args.match_timeout_s)?),
        await_observers: args.await_observers.clone(),
        clash_wait: if args.clash_wait_s == 0.0 {
            Duration::ZERO
        } else {
            Duration::from_secs_f64(positive("clash-wait-s", args.clash_wait_s)?)
        },
        demo,
        lockstep: args.lockstep,
        until_run_end: args.until_run_end,
    })
}

/// What `--ros-args` may set: every parameter `/physics` reports, as its
/// own option or config key.
pub(crate) const ROS_ARGS: node_support::ros_args::NodeSpec = {
    use node_support::ros_args::Param::{Flag, Set, Switch};
    node_support::ros_args::NodeSpec {
        name: "physics",
        fixed_name: None,
        params: &[
            ("config", Flag("--config")),
            ("seed", Flag("--seed")),
            ("command_timeout_ms", Flag("--command-timeout-ms")),
            ("timeout_policy", Flag("--timeout-policy")),
            ("wait_limit_s", Flag("--wait-limit-s")),
            ("match_timeout_s", Flag("--match-timeout-s")),
            ("await_observers", Flag("--await-observers")),
            ("decimation", Set("window.decimation")),
            ("actuation_delay_steps", Set("window.actuation_delay_steps")),
            ("lockstep", Flag("--lockstep")),
            ("external_slots", Set("slots.external")),
            ("window_duration_s", Set("window.duration_s")),
            ("demo_robots", Flag("--demo-robots")),
            ("demo_seconds", Flag("--demo-seconds")),
            ("realtime", Switch("--realtime")),
        ],
    }
};

/// The `physics_node` program: parses its command line (and `--ros-args`), runs
/// the node until it is done or signalled, and returns its exit status. The
/// executable of the `spatial_ee` ROS 2 package calls it.
pub fn main() -> std::process::ExitCode {
    let argv = node_support::ros_args::take_or_exit(&ROS_ARGS, "physics_node");
    node_support::security::set_default_enclave("/spatial_ee/physics");
    node_support::init_logging();
    node_support::exit_when_orphaned("physics_node");
    let args = Args::parse_from(argv);
    match run(&args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("physics_node: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> anyhow::Result<()> {
    let settings = settings(args)?;
    if args.check {
        println!("physics_node: arguments and config are valid");
        return Ok(());
    }
    // SIGINT/SIGTERM set `stop`; the node then finishes within a second,
    // or is ended (an isolated evaluation batch cannot be interrupted).
    let stop = node_support::stop_on_signals(Some(Duration::from_millis(900)))?;
    ros::run(&settings, &stop)
}
