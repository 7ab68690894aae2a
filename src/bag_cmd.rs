//! `spatial-ee bag reindex|info` and `spatial-ee replay`: what a user does
//! with a recorded bag.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use bag_recorder::replay::{ReplayOptions, replay};
use serde_json::json;

/// Bag tools.
#[derive(Debug, clap::Subcommand)]
pub enum BagCommand {
    /// Recover a bag whose recorder did not finish (killed): rewrites a cut
    /// MCAP file with every message of its complete chunks and rebuilds
    /// metadata.yaml, as `ros2 bag reindex` does. Prints a JSON report.
    Reindex {
        /// The bag folder.
        dir: PathBuf,
    },
    /// Print a JSON summary of a bag: topics, types, counts, times.
    Info {
        /// The bag folder.
        dir: PathBuf,
    },
}

/// `spatial-ee bag ...`.
pub fn run(cmd: &BagCommand) -> anyhow::Result<()> {
    match cmd {
        BagCommand::Reindex { dir } => {
            let report =
                bag::reindex(dir).with_context(|| format!("reindexing {}", dir.display()))?;
            let files: Vec<_> = report
                .files
                .iter()
                .map(|f| json!({"path": f.path, "messages": f.messages, "rewritten": f.rewritten, "cut": f.cut}))
                .collect();
            crate::emit(&json!({"bag": dir, "messages": report.metadata.message_count, "topics": report.metadata.topics_with_message_count.len(), "files": files}).to_string())
        }
        BagCommand::Info { dir } => {
            let b = bag::Bag::open(dir).with_context(|| format!("opening {}", dir.display()))?;
            let m = b.metadata();
            let topics: Vec<_> = b
                .topics()
                .iter()
                .map(|t| json!({"name": t.name, "type": t.type_name, "messages": t.message_count}))
                .collect();
            crate::emit(
                &json!({
                    "bag": dir,
                    "storage": m.storage_identifier,
                    "files": m.relative_file_paths,
                    "messages": m.message_count,
                    "starting_time_ns": m.starting_time.nanoseconds_since_epoch,
                    "duration_s": m.duration.nanoseconds as f64 / 1e9,
                    "topics": topics,
                })
                .to_string(),
            )
        }
    }
}

/// Options of `spatial-ee replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The bag folder.
    bag: PathBuf,
    /// Speed factor (2 = twice as fast as recorded).
    #[arg(long, default_value_t = 1.0)]
    rate: f64,
    /// Seconds to wait after the publishers are created (so subscribers
    /// discover them) before the first message.
    #[arg(long, default_value_t = 1.0)]
    delay_s: f64,
    /// Then wait at most S seconds until every replayed topic has a matched
    /// subscriber (default 0: do not wait); topics still without one are
    /// listed as `unmatched_topics`.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    wait_subscribers_s: f64,
    /// Only these topics (repeat or comma separate; default all).
    #[arg(long, value_delimiter = ',')]
    topics: Vec<String>,
    /// Do not publish: draw the per-generation arena pictures of the run
    /// from the bag into DIR/pictures/ instead.
    #[arg(long, value_name = "DIR")]
    render: Option<PathBuf>,
    /// Do not publish: write an MP4 of one generation's mating window,
    /// simulated again from the bag's /evolution/config, roster and genomes
    /// as `spatial-ee video` does from a run folder (prints its JSON
    /// report).
    #[arg(long, value_name = "OUT.mp4", conflicts_with = "render")]
    video: Option<PathBuf>,
    /// With --video: the generation whose window is shown (default: the
    /// last the bag holds).
    #[arg(long, requires = "video")]
    generation: Option<u64>,
    #[command(flatten)]
    look: crate::video_cmd::VideoLook,
}

/// `spatial-ee replay`.
pub fn replay_cmd(args: &ReplayArgs) -> anyhow::Result<()> {
    if let Some(out) = &args.video {
        return crate::video_cmd::from_bag(&args.bag, args.generation, &args.look, out);
    }
    anyhow::ensure!(
        !args.look.any(),
        "--seconds, --fps, --size, --camera and --colour are options of --video OUT.mp4"
    );
    if let Some(dir) = &args.render {
        let files = bag_recorder::render::render(&args.bag, dir)
            .with_context(|| format!("drawing the pictures of {}", args.bag.display()))?;
        return crate::emit(&json!({"bag": args.bag, "pictures": files}).to_string());
    }
    anyhow::ensure!(
        args.delay_s.is_finite() && args.delay_s >= 0.0,
        "--delay-s must be a non-negative number of seconds, not {}",
        args.delay_s
    );
    anyhow::ensure!(
        args.wait_subscribers_s.is_finite() && args.wait_subscribers_s >= 0.0,
        "--wait-subscribers-s must be a non-negative number of seconds, not {}",
        args.wait_subscribers_s
    );
    let options = ReplayOptions {
        bag: args.bag.clone(),
        rate: args.rate,
        delay: Duration::from_secs_f64(args.delay_s),
        wait_subscribers: Duration::from_secs_f64(args.wait_subscribers_s),
        topics: args.topics.clone(),
    };
    let stop = node_support::stop_on_signals(None)?;
    let dds = node_support::DdsSettings::from_env()?;
    let context = node_support::make_context(dds)?;
    let report = replay(&options, &context, &stop)?;
    crate::emit(
        &json!({
            "bag": args.bag,
            "published": report.published,
            "failed": report.failed,
            "skipped_topics": report.skipped_topics,
            "own_clock": report.own_clock,
            "unmatched_topics": report.unmatched_topics,
            "unacknowledged_topics": report.unacknowledged_topics,
        })
        .to_string(),
    )
}
