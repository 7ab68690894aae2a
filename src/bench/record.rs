//! `spatial-ee-bench record`: how many messages per second the real
//! `bag_recorder` process stores from 30 robots' joint topics
//! (`/robot_<k>/joint_states` and `/robot_<k>/joint_commands`, their real
//! message layouts and QoS), how many bytes a robot-second costs in the
//! bag with and without zstd, and `lost` (published minus stored).
//!
//! Three offered rates, each with a plain and a zstd recorder: `full`
//! (one state and one command per robot every physics step, 2 ms, in real
//! time: 500 Hz a topic; the ecosystem's default, decimation 1, which the
//! DDS lockstep runs at about this speed), `quickstart` (every 10 physics
//! steps, configs/quickstart.yaml's decimation, in real time), and `max`
//! (published as fast as this process can, to find where the recorder
//! stops keeping up). Each phase has a DDS domain of its own, so a
//! recorder of an earlier phase never counts as matched.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use msgs::{Float64MultiArray, Header, JointState, Time};
use ros2_client::{NodeName, NodeOptions, Publisher};
use serde_json::{Value, json};

/// Options of the record benchmark.
#[derive(Debug, clap::Args)]
pub struct RecordArgs {
    /// Robots publishing.
    #[arg(long, default_value_t = 30)]
    robots: usize,
    /// Seconds each paced phase publishes for.
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    /// Folder of bag_recorder (default: next to this binary).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
    /// The first of the six DDS domains the phases use (default: one of
    /// 200..=226 picked by process id).
    #[arg(long)]
    domain_base: Option<u16>,
}

struct Recorder(Child);

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn state(k: usize, step: u64) -> JointState {
    let t = step as f64 * 0.002;
    let wave = |j: usize| (t * 6.0 + k as f64 + j as f64).sin() * 0.8;
    JointState {
        header: Header {
            stamp: Time::from_nanos(step * arena::TIMESTEP_NS),
            frame_id: String::new(),
        },
        name: arena::JOINT_NAMES.iter().map(|n| (*n).to_owned()).collect(),
        position: (0..8).map(wave).collect(),
        velocity: (0..8).map(|j| wave(j + 3) * 4.0).collect(),
        effort: Vec::new(),
    }
}

fn command(k: usize, step: u64) -> Float64MultiArray {
    let t = step as f64 * 0.002;
    Float64MultiArray::joints(
        (0..8)
            .map(|j| (t * 5.0 + (k * 8 + j) as f64).cos())
            .collect(),
    )
}

/// Offered pace: a round (one message per topic) every `period`, or
/// unpaced when None.
struct Phase {
    name: &'static str,
    period: Option<Duration>,
}

type Publishers = Vec<(Publisher<JointState>, Publisher<Float64MultiArray>)>;

fn publishers(robots: usize, domain: u16) -> anyhow::Result<(ros2_client::Node, Publishers)> {
    let context = node_support::make_context(node_support::DdsSettings::localhost(domain))?;
    let mut node = context
        .new_node(
            NodeName::new("/", "bench_record_publisher")?,
            NodeOptions::new(),
        )
        .map_err(|e| anyhow::anyhow!("creating the publisher node: {e:?}"))?;
    // The spinner keeps the node's view of matched readers.
    node_support::node::spin(&mut node)?;
    let qos = msgs::topics::control_qos();
    let publishers = (0..robots)
        .map(|k| {
            Ok((
                node_support::node::publisher(&mut node, &msgs::topics::joint_states(k), &qos)?,
                node_support::node::publisher(&mut node, &msgs::topics::joint_commands(k), &qos)?,
            ))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok((node, publishers))
}

fn run_phase(
    args: &RecordArgs,
    bins: &Path,
    dir: &Path,
    phase: &Phase,
    zstd: bool,
    domain: u16,
) -> anyhow::Result<Value> {
    let (node, publishers) = publishers(args.robots, domain)?;
    let domain = domain.to_string();
    let tag = format!("{}-{}", phase.name, if zstd { "zstd" } else { "plain" });
    let bag = dir.join(&tag);
    let topics: Vec<String> = (0..args.robots)
        .flat_map(|k| {
            [
                format!("/robot_{k}/joint_states"),
                format!("/robot_{k}/joint_commands"),
            ]
        })
        .collect();
    let mut rec = Recorder(
        Command::new(bins.join("bag_recorder"))
            .args(["--out", &bag.display().to_string(), "--robots", "none"])
            .args(["--topics", &topics.join(",")])
            .args(["--compression", if zstd { "zstd" } else { "none" }])
            .env("ROS_DOMAIN_ID", domain)
            .env("ROS_LOCALHOST_ONLY", "1")
            .env("RUST_LOG", node_support::BENCH_NODE_FILTER)
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(dir.join(format!("{tag}.log")))?)
            .spawn()
            .context("starting bag_recorder")?,
    );
    // Discovery: its subscriptions must match before anything is sent
    // (volatile topics lose what is sent before).
    std::thread::sleep(Duration::from_millis(500));
    let t0 = Instant::now();
    while publishers
        .iter()
        .any(|(s, c)| s.get_subscription_count(&node) == 0 || c.get_subscription_count(&node) == 0)
    {
        anyhow::ensure!(
            t0.elapsed() < Duration::from_secs(20),
            "bag_recorder did not match"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    let duration = Duration::from_secs_f64(args.seconds);
    let steps_per_round: u64 = match phase.period {
        Some(p) => (p.as_nanos() as u64 / arena::TIMESTEP_NS).max(1),
        None => 1,
    };
    let mut published = 0u64;
    let mut rounds = 0u64;
    let started = Instant::now();
    loop {
        let due = phase.period.map(|p| p * rounds as u32);
        if let Some(due) = due {
            if due >= duration {
                break;
            }
            let now = started.elapsed();
            if due > now {
                std::thread::sleep(due - now);
            }
        } else if started.elapsed() >= duration {
            break;
        }
        let step = rounds * steps_per_round;
        for (k, (s, c)) in publishers.iter().enumerate() {
            if s.publish(state(k, step)).is_ok() {
                published += 1;
            }
            if c.publish(command(k, step)).is_ok() {
                published += 1;
            }
        }
        rounds += 1;
    }
    let wall = started.elapsed().as_secs_f64();
    // Let the last messages arrive, then have the recorder finish the bag.
    std::thread::sleep(Duration::from_millis(500));
    let pid = rec.0.id().to_string();
    Command::new("kill").args(["-TERM", &pid]).status()?;
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = rec.0.try_wait()? {
            break s;
        }
        anyhow::ensure!(
            t0.elapsed() < Duration::from_secs(30),
            "bag_recorder did not finish"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    anyhow::ensure!(
        status.success(),
        "bag_recorder failed: see {}",
        dir.join(format!("{tag}.log")).display()
    );
    let meta = bag::Metadata::read(&bag)?;
    let bytes: u64 = meta
        .relative_file_paths
        .iter()
        .map(|f| std::fs::metadata(bag.join(f)).map_or(0, |m| m.len()))
        .sum();
    let sim_seconds = (rounds * steps_per_round) as f64 * arena::TIMESTEP;
    let stored = meta.message_count;
    let _ = std::fs::remove_dir_all(&bag);
    Ok(json!({
        "published": published,
        "stored": stored,
        "lost": published.saturating_sub(stored),
        "offered_msgs_per_s": published as f64 / wall,
        "stored_msgs_per_s": stored as f64 / wall,
        "bytes": bytes,
        "bytes_per_robot_second": bytes as f64 / (args.robots as f64 * sim_seconds),
    }))
}

/// Runs the benchmark and prints one JSON object.
pub fn run(args: &RecordArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        (1..=config::MAX_ROBOTS).contains(&args.robots),
        "--robots must be in [1, {}]",
        config::MAX_ROBOTS
    );
    anyhow::ensure!(
        args.seconds.is_finite() && args.seconds > 0.0,
        "--seconds must be positive"
    );
    let bins = crate::node_bins(args.bin_dir.as_deref(), &["bag_recorder"])?;
    let base = args
        .domain_base
        .unwrap_or(200 + (std::process::id() % 5) as u16 * 6);
    anyhow::ensure!(
        base <= 227,
        "--domain-base must be at most 227 (six domains, ROS allows 0..=232)"
    );
    let dir = std::env::temp_dir().join(format!("spatial-ee-bench-record-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)?;
    let phases = [
        Phase {
            name: "full",
            period: Some(Duration::from_nanos(arena::TIMESTEP_NS)),
        },
        Phase {
            name: "quickstart",
            period: Some(Duration::from_nanos(arena::TIMESTEP_NS * 10)),
        },
        Phase {
            name: "max",
            period: None,
        },
    ];
    let mut out = serde_json::Map::new();
    out.insert("robots".into(), json!(args.robots));
    out.insert("seconds".into(), json!(args.seconds));
    let mut domain = base;
    for phase in &phases {
        let mut p = serde_json::Map::new();
        for zstd in [false, true] {
            let r = run_phase(args, &bins, &dir, phase, zstd, domain)?;
            domain += 1;
            p.insert(if zstd { "zstd" } else { "plain" }.into(), r);
        }
        out.insert(phase.name.into(), Value::Object(p));
    }
    let lost = |phase: &str| {
        out[phase]["plain"]["lost"].as_u64().unwrap_or(0)
            + out[phase]["zstd"]["lost"].as_u64().unwrap_or(0)
    };
    let summary = json!({
        "messages_per_s": out["full"]["plain"]["stored_msgs_per_s"],
        "messages_per_s_zstd": out["full"]["zstd"]["stored_msgs_per_s"],
        "max_messages_per_s": out["max"]["plain"]["stored_msgs_per_s"],
        "bytes_per_robot_second": out["full"]["plain"]["bytes_per_robot_second"],
        "bytes_per_robot_second_zstd": out["full"]["zstd"]["bytes_per_robot_second"],
        "lost": lost("full"),
        "lost_quickstart": lost("quickstart"),
        "lost_max": lost("max"),
    });
    for (k, v) in summary.as_object().into_iter().flatten() {
        out.insert(k.clone(), v.clone());
    }
    let _ = std::fs::remove_dir_all(&dir);
    crate::emit(&Value::Object(out).to_string())
}
