//! `spatial-ee-bench forge`: a participant that is not the run's,
//! disturbing a live run on its domain in one of three ways (`--mode`):
//! - `forged`: what only the run's manager and physics node may send,
//!   valid in shape and for the current or the next step of the protocol,
//!   and far-future ids;
//! - `junk`: random bytes, truncated CDR and well-formed CDR with absurd
//!   values on every topic any node subscribes to;
//! - `wrong-shape`: an answer to every request and window of the run,
//!   first, with the right id and the wrong shape.
//!
//! The run must drop all of it (msgs/README.md, "Who may publish what");
//! `tests/fuzz.rs` checks that its records do not change and that every
//! node counted the drops, and the faults bench measures what each mode
//! costs the run's wall time. It prints what it sent as one JSON object.
//!
//! It starts DDS: run it inside launch_scripts/loopback.sh.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use msgs::topics::{self, TopicSpec};
use msgs::{
    ControllersReady, EvalRequest, EvalResult, Float64MultiArray, LockstepCommands, LockstepStates,
    Roster, Time, WindowEnd, WindowStart,
};
use rand::{Rng, SeedableRng};
use ros2_client::{NodeName, NodeOptions, Publisher, QosProfile};
use serde::Serialize;
use serde::ser::SerializeTuple;
use serde_json::Value;

/// How the forger disturbs the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// Valid messages of the run's manager and physics node, from another
    /// participant.
    Forged,
    /// Junk on every subscribed topic.
    Junk,
    /// Right-id replies of the wrong shape, first.
    WrongShape,
}

/// Options of the forger.
#[derive(Debug, clap::Args)]
pub struct ForgeArgs {
    /// The DDS domain of the run to disturb.
    #[arg(long)]
    domain: u16,
    /// What to send.
    #[arg(long, value_enum, default_value_t = Mode::Forged)]
    mode: Mode,
    /// Seed of the junk (mode `junk`).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Stop after this many seconds (or at SIGINT / SIGTERM, whichever is
    /// first).
    #[arg(long, default_value_t = 240.0)]
    seconds: f64,
}

/// Disturbs until SIGINT, SIGTERM or the deadline, then prints what it
/// sent as one JSON object.
pub fn run(args: &ForgeArgs) -> anyhow::Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the SIGTERM handler")?;
    }
    let limit = Duration::from_secs_f64(args.seconds.max(0.0));
    let sent = disturb(args.mode, args.domain, &stop, limit, args.seed)?;
    println!("{}", serde_json::to_string(&sent)?);
    Ok(())
}

/// Disturbs the run on `domain` the `mode` way until `stop` or `limit`:
/// what it sent (forged: samples per kind; junk: per topic, per kind of
/// junk; wrong-shape: replies).
pub fn disturb(
    mode: Mode,
    domain: u16,
    stop: &AtomicBool,
    limit: Duration,
    seed: u64,
) -> anyhow::Result<Value> {
    Ok(match mode {
        Mode::Forged => serde_json::to_value(forge(domain, stop, limit)?)?,
        Mode::Junk => serde_json::to_value(junk(domain, stop, limit, seed)?)?,
        Mode::WrongShape => Value::from(answer_wrongly(domain, stop, limit)?),
    })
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

/// Bytes that go on the wire as they are (after the encapsulation header
/// the writer adds): a tuple of u8 is written by CDR without a length.
struct Raw(Vec<u8>);

impl Serialize for Raw {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(self.0.len())?;
        for b in &self.0 {
            t.serialize_element(b)?;
        }
        t.end()
    }
}

/// What the peer sent: per kind of junk.
#[derive(Debug, Default, Clone, serde::Serialize)]
pub struct Sent {
    random: u64,
    truncated: u64,
    absurd: u64,
}

/// CDR body (no header) of `m`.
fn cdr<M: Serialize>(m: &M) -> Vec<u8> {
    bag_recorder::types::encode(m).map_or_else(|_| Vec::new(), |b| b[4..].to_vec())
}

/// The junk publishers of one topic: raw bytes, and the topic's own type
/// for well-formed absurd samples.
struct Target<M: Serialize> {
    raw: Publisher<Raw>,
    typed: Publisher<M>,
    /// A well-formed sample to truncate.
    valid: Vec<u8>,
    absurd: Box<dyn Fn(&mut rand_chacha::ChaCha8Rng) -> M + Send>,
}

impl<M: Serialize> Target<M> {
    fn new(
        node: &mut ros2_client::Node,
        spec: &TopicSpec,
        qos: &QosProfile,
        valid: &M,
        absurd: impl Fn(&mut rand_chacha::ChaCha8Rng) -> M + Send + 'static,
    ) -> anyhow::Result<Self> {
        Ok(Self {
            raw: node_support::node::publisher(node, spec, qos).context("raw publisher")?,
            typed: node_support::node::publisher(node, spec, qos).context("typed publisher")?,
            valid: cdr(valid),
            absurd: Box::new(absurd),
        })
    }

    /// One sample of the kind `i` picks.
    fn send(&self, i: u64, rng: &mut rand_chacha::ChaCha8Rng, sent: &mut Sent) {
        match i % 3 {
            0 => {
                let n = rng.random_range(0..96);
                let bytes: Vec<u8> = (0..n).map(|_| rng.random()).collect();
                if self.raw.publish(Raw(bytes)).is_ok() {
                    sent.random += 1;
                }
            }
            1 => {
                let n = rng.random_range(0..self.valid.len().max(1));
                if self.raw.publish(Raw(self.valid[..n].to_vec())).is_ok() {
                    sent.truncated += 1;
                }
            }
            _ => {
                if self.typed.publish((self.absurd)(rng)).is_ok() {
                    sent.absurd += 1;
                }
            }
        }
    }
}

/// A stamp no step has: negative seconds.
fn bad_stamp(rng: &mut rand_chacha::ChaCha8Rng) -> Time {
    Time {
        sec: -rng.random_range(1..1000),
        nanosec: rng.random(),
    }
}

/// A window or request id far below any real one (those start from the
/// manager's pid << 32).
fn stale_id(rng: &mut rand_chacha::ChaCha8Rng) -> u64 {
    rng.random_range(0..1000)
}

fn weird_f64(rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
    match rng.random_range(0..5) {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => -1e308,
        3 => f64::MIN_POSITIVE,
        _ => rng.random_range(-1e6..1e6),
    }
}

/// Mostly short, one in ten huge.
fn huge_sometimes(rng: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    let huge = rng.random_range(0..10) == 0;
    vec_of(rng, huge)
}

fn vec_of(rng: &mut rand_chacha::ChaCha8Rng, huge: bool) -> Vec<f64> {
    let n = if huge {
        rng.random_range(10_000..40_000)
    } else {
        rng.random_range(0..20)
    };
    (0..n).map(|_| weird_f64(rng)).collect()
}

/// Sends junk to every subscribed topic of every node until `stop`. The
/// samples truncated are themselves invalid (stale ids, negative stamps,
/// a NaN), since the writer pads a payload to 4 bytes with zeros and a
/// cut inside the last field can come back whole.
pub fn junk(
    domain: u16,
    stop: &AtomicBool,
    limit: Duration,
    seed: u64,
) -> anyhow::Result<BTreeMap<String, Sent>> {
    let context = node_support::make_context(node_support::DdsSettings::localhost(domain))
        .context("DDS context")?;
    let mut node = context
        .new_node(
            NodeName::new("/", "fuzz_peer").context("name")?,
            NodeOptions::new().enable_rosout(false),
        )
        .context("node")?;
    let control = topics::control_qos();
    let batch = topics::lockstep_commands_qos();
    let evo = topics::evolution_qos();
    let commands = Target::new(
        &mut node,
        &topics::lockstep_commands(),
        &batch,
        &LockstepCommands {
            stamp: Time {
                sec: -1,
                nanosec: 0,
            },
            process: 0,
            slots: vec![0],
            data: vec![0.1; 8],
        },
        |rng| {
            let slots: Vec<u32> = match rng.random_range(0..4) {
                0 => vec![0, 1, 2],
                1 => vec![1000, u32::MAX],
                2 => (0..rng.random_range(0..200)).collect(),
                _ => vec![0],
            };
            let huge = rng.random_range(0..10) == 0;
            LockstepCommands {
                stamp: bad_stamp(rng),
                process: rng.random(),
                data: if rng.random() {
                    vec_of(rng, huge)
                } else {
                    vec![f64::NAN; slots.len() * 8]
                },
                slots,
            }
        },
    )?;
    let states = Target::new(
        &mut node,
        &topics::lockstep_states(),
        &control,
        &LockstepStates {
            stamp: Time {
                sec: -1,
                nanosec: 0,
            },
            joints: 8,
            position: vec![0.0; 48],
            direction_x: vec![0.0; 6],
            direction_y: vec![0.0; 6],
        },
        |rng| {
            let huge = rng.random_range(0..10) == 0;
            LockstepStates {
                stamp: bad_stamp(rng),
                joints: [0, 8, 7, u32::MAX][rng.random_range(0..4)],
                position: vec_of(rng, huge),
                direction_x: vec_of(rng, false),
                direction_y: vec_of(rng, false),
            }
        },
    )?;
    let joint_commands: Vec<Target<Float64MultiArray>> = (0..6)
        .map(|k| {
            Target::new(
                &mut node,
                &topics::joint_commands(k),
                &control,
                // A NaN in it: a truncation that the writer's zero
                // padding completes (a cut inside the last value) must
                // still not be a valid command, which the physics node
                // takes from any peer on a slot's own topic.
                &Float64MultiArray::joints(vec![0.0, 0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]),
                |rng| {
                    let mut v = huge_sometimes(rng);
                    if v.len() == 8 {
                        v[3] = f64::NAN;
                    }
                    Float64MultiArray::joints(v)
                },
            )
        })
        .collect::<anyhow::Result<_>>()?;
    let roster = Target::new(
        &mut node,
        &topics::roster(),
        &evo,
        &Roster {
            window_seq: 3,
            ids: vec![1],
            genomes: vec!["{}".into()],
            x: vec![0.0],
            y: vec![0.0],
            yaw: vec![0.0],
            zone: vec![-1],
            ..Roster::default()
        },
        |rng| {
            let n = rng.random_range(0..8);
            Roster {
                generation: rng.random(),
                window_seq: stale_id(rng),
                duration_s: weird_f64(rng),
                ids: (0..n).map(|_| rng.random()).collect(),
                genomes: (0..n).map(|_| "{\"nodes\": [".to_string()).collect(),
                x: vec_of(rng, false),
                y: vec_of(rng, false),
                yaw: vec_of(rng, false),
                zone: vec![i32::MIN; n as usize],
                zones_x: vec_of(rng, false),
                zones_y: vec![],
            }
        },
    )?;
    let window_start = Target::new(
        &mut node,
        &topics::window_start(),
        &evo,
        &WindowStart { window_seq: 3 },
        |rng| WindowStart {
            window_seq: stale_id(rng),
        },
    )?;
    let eval_request = Target::new(
        &mut node,
        &topics::eval_request(),
        &evo,
        &EvalRequest {
            request_id: 3,
            purpose: 0,
            genomes: vec!["{}".into()],
        },
        |rng| EvalRequest {
            request_id: stale_id(rng),
            purpose: rng.random_range(2..=255),
            genomes: (0..rng.random_range(0..4))
                .map(|_| "not a genome".to_string())
                .collect(),
        },
    )?;
    let eval_result = Target::new(
        &mut node,
        &topics::eval_result(),
        &evo,
        &EvalResult {
            request_id: 3,
            fitness: vec![1.0],
            error: String::new(),
        },
        |rng| EvalResult {
            request_id: stale_id(rng),
            fitness: huge_sometimes(rng),
            error: String::new(),
        },
    )?;
    let ready = Target::new(
        &mut node,
        &topics::controllers_ready(),
        &evo,
        &ControllersReady {
            window_seq: 3,
            process: 0,
            slots: vec![0, 2, 4],
        },
        |rng| ControllersReady {
            window_seq: stale_id(rng),
            process: rng.random(),
            slots: (0..rng.random_range(0..100))
                .map(|_| rng.random())
                .collect(),
        },
    )?;
    let window_end = Target::new(
        &mut node,
        &topics::window_end(),
        &evo,
        &WindowEnd {
            window_seq: 3,
            x: vec![0.0],
            y: vec![0.0],
            yaw: vec![0.0],
            ..WindowEnd::default()
        },
        |rng| WindowEnd {
            window_seq: stale_id(rng),
            x: vec_of(rng, false),
            y: huge_sometimes(rng),
            trajectory_lengths: vec![u32::MAX, 3],
            ..WindowEnd::default()
        },
    )?;

    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut sent: BTreeMap<String, Sent> = BTreeMap::new();
    let mut tick = |name: &str,
                    i: u64,
                    f: &dyn Fn(u64, &mut rand_chacha::ChaCha8Rng, &mut Sent),
                    rng: &mut rand_chacha::ChaCha8Rng| {
        f(i, rng, sent.entry(name.to_string()).or_default());
    };
    let mut i = 0u64;
    let deadline = Instant::now() + limit;
    while !stop.load(Ordering::Relaxed) && Instant::now() < deadline {
        // Lockstep topics: every millisecond or so; evolution topics: one
        // sample each every 25 loops (20-40 Hz, below their keep-last 64
        // per window: see msgs/README.md).
        tick(
            "/lockstep/commands",
            i,
            &|i, r, s| commands.send(i, r, s),
            &mut rng,
        );
        tick(
            "/lockstep/states",
            i,
            &|i, r, s| states.send(i, r, s),
            &mut rng,
        );
        let k = (i % 6) as usize;
        tick(
            "/robot_k/joint_commands",
            i,
            &|i, r, s| joint_commands[k].send(i / 6, r, s),
            &mut rng,
        );
        if i.is_multiple_of(25) {
            let j = i / 25;
            tick(
                "/evolution/roster",
                j,
                &|i, r, s| roster.send(i, r, s),
                &mut rng,
            );
            tick(
                "/evolution/window_start",
                j,
                &|i, r, s| window_start.send(i, r, s),
                &mut rng,
            );
            tick(
                "/evolution/eval_request",
                j,
                &|i, r, s| eval_request.send(i, r, s),
                &mut rng,
            );
            tick(
                "/evolution/eval_result",
                j,
                &|i, r, s| eval_result.send(i, r, s),
                &mut rng,
            );
            tick(
                "/evolution/controllers_ready",
                j,
                &|i, r, s| ready.send(i, r, s),
                &mut rng,
            );
            tick(
                "/evolution/window_end",
                j,
                &|i, r, s| window_end.send(i, r, s),
                &mut rng,
            );
        }
        i += 1;
        std::thread::sleep(Duration::from_millis(1));
    }
    Ok(sent)
}

/// A peer that answers every evaluation request and every window of the
/// run first, with the right id and the wrong shape (too few and too many
/// fitness values, an infinite one, an error carrying values; a window end
/// with a pose missing, with one not finite), until `stop`: what it sent.
pub fn answer_wrongly(domain: u16, stop: &AtomicBool, limit: Duration) -> anyhow::Result<u64> {
    let context = node_support::make_context(node_support::DdsSettings::localhost(domain))
        .context("DDS context")?;
    let mut node = context
        .new_node(
            NodeName::new("/", "wrong_answers").context("name")?,
            NodeOptions::new().enable_rosout(false),
        )
        .context("node")?;
    let evo = topics::evolution_qos();
    let requests: ros2_client::Subscription<EvalRequest> =
        node_support::node::subscription(&mut node, &topics::eval_request(), &evo)
            .context("requests")?;
    let starts: ros2_client::Subscription<WindowStart> =
        node_support::node::subscription(&mut node, &topics::window_start(), &evo)
            .context("window starts")?;
    let rosters: ros2_client::Subscription<Roster> =
        node_support::node::subscription(&mut node, &topics::roster(), &evo).context("rosters")?;
    let results: Publisher<EvalResult> =
        node_support::node::publisher(&mut node, &topics::eval_result(), &evo)
            .context("results")?;
    let ends: Publisher<WindowEnd> =
        node_support::node::publisher(&mut node, &topics::window_end(), &evo).context("ends")?;
    let mut robots: BTreeMap<u64, usize> = BTreeMap::new();
    let mut sent = 0;
    let deadline = Instant::now() + limit;
    while !stop.load(Ordering::Relaxed) && Instant::now() < deadline {
        while let Ok(Some((req, _))) = requests.take() {
            let n = req.genomes.len();
            for (fitness, error) in [
                (vec![0.5; n.saturating_sub(1)], ""),
                (vec![0.5; n + 1], ""),
                (vec![f64::INFINITY; n], ""),
                (vec![0.5; n], "forged"),
            ] {
                let r = EvalResult {
                    request_id: req.request_id,
                    fitness,
                    error: error.into(),
                };
                sent += u64::from(results.publish(r).is_ok());
            }
        }
        while let Ok(Some((r, _))) = rosters.take() {
            robots.insert(r.window_seq, r.ids.len());
        }
        while let Ok(Some((start, _))) = starts.take() {
            let n = robots.get(&start.window_seq).copied().unwrap_or(1);
            for (x, y) in [
                (vec![1.0; n.saturating_sub(1)], vec![1.0; n]),
                (vec![f64::NAN; n], vec![1.0; n]),
            ] {
                let end = WindowEnd {
                    window_seq: start.window_seq,
                    yaw: vec![0.0; n],
                    x,
                    y,
                    ..WindowEnd::default()
                };
                sent += u64::from(ends.publish(end).is_ok());
            }
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    Ok(sent)
}
