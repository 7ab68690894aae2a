//! `bag_recorder`: the ROS 2 node that records the ecosystem's topics into
//! a rosbag2 bag (MCAP storage, Jazzy layout) until SIGINT/SIGTERM or
//! `--duration-s`, then finishes the bag.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use crate::record::{RecordOptions, Robots, record};
use clap::Parser;

/// Chunk compression choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum CompressionArg {
    /// Plain chunks.
    None,
    /// zstd chunks.
    Zstd,
}

/// Record the ecosystem's topics into a rosbag2 bag (MCAP).
#[derive(Debug, Parser)]
#[command(name = "bag_recorder", version)]
struct Args {
    /// The bag folder to create (must not exist, or be empty).
    #[arg(long, short)]
    out: PathBuf,
    /// Global or per-robot topics to record, by name (repeat or comma
    /// separate); default: /clock, /arena/poses, /arena/markers and every
    /// /evolution/ topic.
    #[arg(long, value_delimiter = ',')]
    topics: Vec<String>,
    /// Whose per-robot topics: all (every slot of every roster), none, or
    /// slots like 0,3,7.
    #[arg(long, default_value = "all")]
    robots: Robots,
    /// Which per-robot topics.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "joint_states,joint_commands"
    )]
    robot_topics: Vec<String>,
    /// Chunk compression.
    #[arg(long, value_enum, default_value_t = CompressionArg::None)]
    compression: CompressionArg,
    /// MCAP chunk size, bytes (uncompressed).
    #[arg(long, default_value_t = bag::DEFAULT_CHUNK_SIZE)]
    chunk_size: u64,
    /// Close the open chunk this often, s: a kill loses at most this much.
    #[arg(long, default_value_t = 1.0)]
    flush_every_s: f64,
    /// Stop after this many seconds (default: at SIGINT/SIGTERM).
    #[arg(long)]
    duration_s: Option<f64>,
    /// Stop by itself once the run ended: after storing the
    /// `/evolution/generation` sample with the run's outcome (the
    /// manager's last publication) and what arrived before it.
    #[arg(long)]
    until_outcome: bool,
    /// Only check the arguments, then exit.
    #[arg(long)]
    check: bool,
}

fn positive(name: &str, v: f64) -> anyhow::Result<Duration> {
    anyhow::ensure!(
        v.is_finite() && v > 0.0,
        "{name} must be a positive number of seconds, not {v}"
    );
    Ok(Duration::from_secs_f64(v))
}

fn run(args: Args, build: record::BuildInfo) -> anyhow::Result<()> {
    let options = RecordOptions {
        out: args.out,
        topics: args.topics,
        robots: args.robots,
        robot_topics: args.robot_topics,
        bag: bag::WriterOptions {
            compression: match args.compression {
                CompressionArg::None => bag::Compression::None,
                CompressionArg::Zstd => bag::Compression::Zstd,
            },
            chunk_size: args.chunk_size,
        },
        flush_every: positive("--flush-every-s", args.flush_every_s)?,
        duration: args
            .duration_s
            .map(|d| positive("--duration-s", d))
            .transpose()?,
        until_outcome: args.until_outcome,
        build: Some(build),
    };
    options.check()?;
    bag::ensure_new_folder(&options.out)?;
    if args.check {
        return Ok(());
    }
    let stop = node_support::stop_on_signals(None)?;
    let dds = node_support::DdsSettings::from_env()?;
    let context = node_support::make_context(dds)?;
    let report = record(&options, &context, &stop)?;
    eprintln!(
        "bag_recorder: {} messages on {} topics, {} bytes in {}",
        report.metadata.message_count,
        report.metadata.topics_with_message_count.len(),
        report.bytes,
        options.out.display()
    );
    Ok(())
}

/// What `--ros-args` may set: the parameters `/bag_recorder` reports, as
/// its own options.
pub(crate) const ROS_ARGS: node_support::ros_args::NodeSpec = {
    use node_support::ros_args::Param::{Derived, Flag};
    node_support::ros_args::NodeSpec {
        name: "bag_recorder",
        fixed_name: None,
        params: &[
            ("out", Flag("--out")),
            ("robots", Flag("--robots")),
            ("compression", Flag("--compression")),
            ("flush_every_s", Flag("--flush-every-s")),
            (
                "topics",
                Derived("the topics follow from --topics and --robots"),
            ),
            (
                "robot_topics",
                Derived("the robot topics follow from --robots"),
            ),
        ],
    }
};

/// The `bag_recorder` program: parses its command line (and `--ros-args`), runs
/// the node until it is done or signalled, and returns its exit status. The
/// executable of the `spatial_ee` ROS 2 package calls it with its build
/// (`record::build_info!`), which the bag's metadata records.
pub fn main(build: record::BuildInfo) -> ExitCode {
    let argv = node_support::ros_args::take_or_exit(&ROS_ARGS, "bag_recorder");
    node_support::security::set_default_enclave("/spatial_ee/bag_recorder");
    node_support::init_logging();
    node_support::exit_when_orphaned("bag_recorder");
    match run(Args::parse_from(argv), build) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bag_recorder: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
