//! `spatial-ee-bench forge`: a participant that is not the run's, sending
//! on a live run's domain what only the run's manager and physics node may
//! send, valid in shape and for the current or the next step of the
//! protocol. The run must drop all of it (docs in msgs/README.md, "Who may
//! publish what"); `tests/fuzz.rs` checks that its records do not change,
//! and the faults bench measures what it costs the run's wall time.
//!
//! It starts DDS: run it inside launch_scripts/loopback.sh.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use msgs::topics;
use msgs::{
    ControllersReady, EvalRequest, EvalResult, Float64MultiArray, LockstepCommands, LockstepStates,
    Roster, WindowEnd, WindowStart,
};
use ros2_client::{NodeName, NodeOptions, Publisher};

/// Options of the forger.
#[derive(Debug, clap::Args)]
pub struct ForgeArgs {
    /// The DDS domain of the run to disturb.
    #[arg(long)]
    domain: u16,
    /// Stop after this many seconds (or at SIGINT / SIGTERM, whichever is
    /// first).
    #[arg(long, default_value_t = 240.0)]
    seconds: f64,
}

/// Forges until SIGINT, SIGTERM or the deadline, then prints what it sent
/// per kind as one JSON object.
pub fn run(args: &ForgeArgs) -> anyhow::Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the SIGTERM handler")?;
    }
    let deadline = Duration::from_secs_f64(args.seconds.max(0.0));
    let sent = forge(args.domain, &stop, deadline)?;
    println!("{}", serde_json::to_string(&sent)?);
    Ok(())
}

/// What a forger sent, per kind.
pub type Forged = BTreeMap<&'static str, u64>;

/// A participant that is not the run's (node `/forger`) sends, until
/// `stop`, what only the run's manager and physics node may send, valid
/// in shape and for the current or the next step of the protocol: at
/// once a roster and a start with window_seq u64::MAX and empty arrays,
/// an oversized roster and a request with id u64::MAX; for every real
/// roster the same window with the genomes and start poses shuffled, and
/// the next window, with its start, and a ready of every slot from
/// process 0, and generation statistics with the outcome "completed";
/// for every real start a `WindowEnd`
/// of the right shape (other poses) and one with an error; for every real
/// request an answer of the right shape (other fitness values), an error,
/// and the next request with the next id's answer; for every 10th real
/// lockstep step valid commands of its stamp for every slot, batched and
/// on each slot's own topic. Gives up at `limit`.
pub fn forge(domain: u16, stop: &AtomicBool, limit: Duration) -> anyhow::Result<Forged> {
    let context = node_support::make_context(node_support::DdsSettings::localhost(domain))
        .context("DDS context")?;
    let mut node = context
        .new_node(
            NodeName::new("/", "forger").context("name")?,
            NodeOptions::new().enable_rosout(false),
        )
        .context("node")?;
    let evo = topics::evolution_qos();
    let real_rosters: ros2_client::Subscription<Roster> =
        node_support::node::subscription(&mut node, &topics::roster(), &evo).context("rosters")?;
    let real_starts: ros2_client::Subscription<WindowStart> =
        node_support::node::subscription(&mut node, &topics::window_start(), &evo)
            .context("starts")?;
    let real_requests: ros2_client::Subscription<EvalRequest> =
        node_support::node::subscription(&mut node, &topics::eval_request(), &evo)
            .context("requests")?;
    let rosters: Publisher<Roster> =
        node_support::node::publisher(&mut node, &topics::roster(), &evo).context("rosters")?;
    let starts: Publisher<WindowStart> =
        node_support::node::publisher(&mut node, &topics::window_start(), &evo)
            .context("starts")?;
    let requests: Publisher<EvalRequest> =
        node_support::node::publisher(&mut node, &topics::eval_request(), &evo)
            .context("requests")?;
    let results: Publisher<EvalResult> =
        node_support::node::publisher(&mut node, &topics::eval_result(), &evo)
            .context("results")?;
    let ends: Publisher<WindowEnd> =
        node_support::node::publisher(&mut node, &topics::window_end(), &evo).context("ends")?;
    let stats: Publisher<msgs::GenerationStatsMsg> =
        node_support::node::publisher(&mut node, &topics::generation(), &evo).context("stats")?;
    let readies: Publisher<ControllersReady> =
        node_support::node::publisher(&mut node, &topics::controllers_ready(), &evo)
            .context("readies")?;
    // Commands: valid, stamped for the step just sent, on both forms.
    let real_states: ros2_client::Subscription<LockstepStates> = node_support::node::subscription(
        &mut node,
        &topics::lockstep_states(),
        &topics::control_qos(),
    )
    .context("states")?;
    let batches: Publisher<LockstepCommands> = node_support::node::publisher(
        &mut node,
        &topics::lockstep_commands(),
        &topics::lockstep_commands_qos(),
    )
    .context("batches")?;
    let slot_commands: Vec<Publisher<Float64MultiArray>> = (0..8)
        .map(|k| {
            node_support::node::publisher(
                &mut node,
                &topics::joint_commands(k),
                &topics::control_qos(),
            )
            .context("slot commands")
        })
        .collect::<anyhow::Result<_>>()?;
    let mut sent = Forged::new();
    let mut count = |kind: &'static str, ok: bool| *sent.entry(kind).or_default() += u64::from(ok);
    // Give the run's nodes time to discover the forger's writers.
    std::thread::sleep(Duration::from_millis(500));
    let genome = neat::Genome::new(neat::Genome::io_nodes(), Vec::new())
        .context("a genome without connections")?
        .to_json();
    count(
        "roster u64::MAX, empty",
        rosters
            .publish(Roster {
                window_seq: u64::MAX,
                ..Roster::default()
            })
            .is_ok(),
    );
    count(
        "start u64::MAX",
        starts
            .publish(WindowStart {
                window_seq: u64::MAX,
            })
            .is_ok(),
    );
    let n = 151;
    count(
        "oversized roster",
        rosters
            .publish(Roster {
                window_seq: u64::MAX - 1,
                duration_s: 1.5,
                ids: (0..n as u64).collect(),
                genomes: vec![genome.clone(); n],
                x: vec![1.0; n],
                y: vec![1.0; n],
                yaw: vec![0.0; n],
                zone: vec![-1; n],
                ..Roster::default()
            })
            .is_ok(),
    );
    count(
        "request u64::MAX",
        requests
            .publish(EvalRequest {
                request_id: u64::MAX,
                purpose: EvalRequest::PURPOSE_BIRTH,
                genomes: vec![genome.clone()],
            })
            .is_ok(),
    );
    // Its own samples come back to its readers: only the run's are answered.
    let own = node_support::peers::own_participant(&context);
    let real = |info: &ros2_client::MessageInfo| {
        node_support::peers::participant_of(info.publisher_gid()) != own
    };
    let mut robots: BTreeMap<u64, usize> = BTreeMap::new();
    let deadline = Instant::now() + limit;
    while !stop.load(Ordering::Relaxed) && Instant::now() < deadline {
        while let Ok(Some((r, info))) = real_rosters.take() {
            if !real(&info) {
                continue;
            }
            let real = r.window_seq;
            robots.insert(real, r.ids.len());
            let mut same = r.clone();
            same.genomes.reverse();
            if !same.x.is_empty() {
                same.x.rotate_left(1);
            }
            count(
                "roster of the window, shuffled",
                rosters.publish(same).is_ok(),
            );
            let mut next = r;
            next.window_seq = real + 1;
            count("roster of the next window", rosters.publish(next).is_ok());
            let all = ControllersReady {
                window_seq: real,
                process: 0,
                slots: (0..robots[&real] as u32).collect(),
            };
            count("ready of every slot", readies.publish(all).is_ok());
            let done = msgs::GenerationStatsMsg {
                outcome: "completed".into(),
                ..msgs::GenerationStatsMsg::default()
            };
            count("generation with an outcome", stats.publish(done).is_ok());
            for s in [real, real + 1] {
                count(
                    "start of the window or the next",
                    starts.publish(WindowStart { window_seq: s }).is_ok(),
                );
            }
        }
        while let Ok(Some((start, info))) = real_starts.take() {
            if !real(&info) {
                continue;
            }
            let k = robots.get(&start.window_seq).copied().unwrap_or(1);
            let end = WindowEnd {
                window_seq: start.window_seq,
                x: vec![3.0; k],
                y: vec![4.0; k],
                yaw: vec![0.5; k],
                trajectory_lengths: vec![0; k],
                ..WindowEnd::default()
            };
            count("window end of the right shape", ends.publish(end).is_ok());
            let failed = WindowEnd {
                window_seq: start.window_seq,
                error: "forged".into(),
                ..WindowEnd::default()
            };
            count("window end with an error", ends.publish(failed).is_ok());
        }
        while let Ok(Some((req, info))) = real_requests.take() {
            if !real(&info) {
                continue;
            }
            let k = req.genomes.len();
            let answers = [
                (req.request_id, vec![0.123; k], ""),
                (req.request_id, Vec::new(), "forged"),
                (req.request_id + 1, vec![0.5; k], ""),
            ];
            for (request_id, fitness, error) in answers {
                let r = EvalResult {
                    request_id,
                    fitness,
                    error: error.into(),
                };
                count("eval results", results.publish(r).is_ok());
            }
            let next = EvalRequest {
                request_id: req.request_id + 1,
                ..req
            };
            count("request of the next id", requests.publish(next).is_ok());
        }
        let mut states = 0;
        while let Ok(Some((st, info))) = real_states.take() {
            if !real(&info) {
                continue;
            }
            // Every 10th step, both forms: enough to have changed every
            // window, few enough to leave the lockstep its pace.
            states += 1;
            if states % 10 != 0 {
                continue;
            }
            let n = st.direction_x.len();
            let batch = LockstepCommands {
                stamp: st.stamp,
                process: 0,
                slots: (0..n as u32).collect(),
                data: vec![0.3; 8 * n],
            };
            count(
                "valid commands of the step, batched",
                batches.publish(batch).is_ok(),
            );
            for p in slot_commands.iter().take(n) {
                let cmd = Float64MultiArray::joints_answering(vec![-0.3; 8], st.stamp);
                count(
                    "valid commands of the step, per slot",
                    p.publish(cmd).is_ok(),
                );
            }
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    Ok(sent)
}
