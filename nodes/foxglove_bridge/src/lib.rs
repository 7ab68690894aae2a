//! `foxglove_bridge`: the ROS 2 node that shows the running ecosystem live
//! in Foxglove. It subscribes over DDS to `/arena/poses`, `/clock`,
//! `/evolution/roster`, `/evolution/genomes` and `/evolution/generation`
//! and serves, with the official Foxglove SDK's WebSocket server on
//! localhost, Foxglove's own schemas: `/arena/scene` (SceneUpdate: robots
//! with id and fitness, zones as discs, the periodic box), `/arena/poses`
//! (PosesInFrame), `/tf` (FrameTransforms, `arena` -> `robot_<id>`),
//! `/evolution/generation` (population, births, deaths, matings, fitness
//! min/mean/max: plottable) and `/clock`. It only reads DDS: the run is the
//! same with or without it.

mod scene;

use std::cell::RefCell;
use std::process::ExitCode;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::Context as _;
use clap::Parser;
use foxglove::schemas::{FrameTransforms, PosesInFrame, SceneUpdate, Timestamp};
use foxglove::{Channel, WebSocketServer};
use futures::StreamExt;
use msgs::{Clock, GenerationStatsMsg, GenomeMsg, PoseArray, Roster};
use ros2_client::{NodeName, NodeOptions};
use tokio::sync::mpsc;

use scene::{ArenaState, GenerationPlot, Planar, SimClock, yaw_of};

/// Serve the running ecosystem to Foxglove over WebSocket (localhost).
#[derive(Debug, Parser)]
#[command(name = "foxglove_bridge", version)]
struct Args {
    /// The port on 127.0.0.1 (0: any free port; the log line says which).
    #[arg(long, default_value_t = 8765)]
    port: u16,
    /// The run's config (world size, zone radius).
    #[arg(long)]
    config: std::path::PathBuf,
    /// Overrides of the config, as the ecosystem's nodes take them.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

/// What the DDS side hands the publishing loop.
enum Event {
    Poses(PoseArray),
    Clock(Clock),
    Roster(Roster),
    Genome(GenomeMsg),
    Generation(GenerationStatsMsg),
}

struct Channels {
    scene: Channel<SceneUpdate>,
    poses: Channel<PosesInFrame>,
    tf: Channel<FrameTransforms>,
    generation: Channel<GenerationPlot>,
    clock: Channel<SimClock>,
}

/// `/clock` is forwarded every this many ns of simulation time.
const CLOCK_EVERY_NS: u64 = 10_000_000;

/// The physics step, ns (what the arena's steps stamp `/arena/poses` with).
fn arena_timestep_ns() -> u64 {
    2_000_000
}

fn stamp(t: &msgs::Time) -> Timestamp {
    Timestamp::new(t.sec.max(0) as u32, t.nanosec)
}

fn handle(event: Event, state: &mut ArenaState, ch: &Channels) {
    match event {
        Event::Roster(r) => {
            state.generation = r.generation;
            state.ids = r.ids;
            state.zones = r
                .zones_x
                .iter()
                .zip(&r.zones_y)
                .map(|(&x, &y)| [x, y])
                .collect();
            let poses: Vec<Planar> =
                r.x.iter()
                    .zip(&r.y)
                    .zip(&r.yaw)
                    .map(|((&x, &y), &yaw)| [x, y, yaw])
                    .collect();
            ch.scene
                .log(&scene::scene(state, &poses, Timestamp::new(0, 0)));
        }
        Event::Genome(g) => {
            state.fitness.insert(g.id, g.fitness);
        }
        Event::Poses(p) => {
            let t = stamp(&p.header.stamp);
            let poses: Vec<Planar> = p
                .poses
                .iter()
                .map(|q| {
                    [
                        q.position.x,
                        q.position.y,
                        yaw_of(q.orientation.z, q.orientation.w),
                    ]
                })
                .collect();
            ch.poses.log(&scene::poses_in_frame(&poses, t));
            ch.tf.log(&scene::transforms(state, &poses, t));
            ch.scene.log(&scene::scene(state, &poses, t));
        }
        Event::Clock(c) => {
            let ns =
                u64::from(c.clock.sec.max(0) as u32) * 1_000_000_000 + u64::from(c.clock.nanosec);
            // 100 Hz of simulation time is plenty for a viewer.
            if !ns.is_multiple_of(CLOCK_EVERY_NS) {
                return;
            }
            ch.clock.log(&SimClock {
                sec: c.clock.sec.max(0) as u32,
                nanosec: c.clock.nanosec,
                seconds: ns as f64 / 1e9,
            });
        }
        Event::Generation(g) => ch.generation.log(&GenerationPlot {
            generation: g.generation,
            population: g.population,
            births: g.births,
            deaths: g.deaths,
            matings: g.matings,
            fitness_min: g.fitness_min,
            fitness_mean: g.fitness_mean,
            fitness_max: g.fitness_max,
            mean_pair_distance: g.mean_pair_distance,
            dispersion: g.dispersion,
        }),
    }
}

/// The run's node a topic comes from (msgs/README.md, "Who may publish
/// what"): the physics node's arena view, the manager's evolution topics.
/// Samples of any other participant are dropped and counted, so a stray
/// publisher shows nothing in Foxglove; while no participant publishes the
/// kind's topic (a bag played back), every writer is shown.
struct Source {
    context: ros2_client::Context,
    kind: &'static str,
    peer: RefCell<node_support::RunPeer>,
    drops: RefCell<node_support::Drops>,
}

impl Source {
    fn new(
        context: &ros2_client::Context,
        kind: &'static str,
        topic: &msgs::topics::TopicSpec,
    ) -> Rc<Self> {
        Rc::new(Self {
            context: context.clone(),
            kind,
            peer: RefCell::new(node_support::RunPeer::new(kind, topic)),
            drops: RefCell::new(node_support::Drops::default()),
        })
    }

    fn admits(&self, topic: &'static str, writer: ros2_client::Gid) -> bool {
        let admitted = {
            let mut peer = self.peer.borrow_mut();
            // While nobody publishes the kind's topic (a bag played back),
            // there is no run's node to tell apart: everyone is shown
            // (`Admit::Unclaimed`).
            peer.admit(&self.context, writer).admitted()
        };
        if !admitted {
            let who = node_support::peers::hex(&node_support::peers::participant_of(writer));
            self.drops.borrow_mut().foreign(topic, &who, self.kind);
        }
        admitted
    }
}

/// Subscribe to `name` (with the QoS its publisher offers) and forward
/// every sample of the run's `from` as `wrap(sample)`.
fn tap<M: 'static + serde::de::DeserializeOwned>(
    node: &mut ros2_client::Node,
    name: &'static str,
    from: &Rc<Source>,
    tx: &mpsc::UnboundedSender<Event>,
    wrap: fn(M) -> Event,
) -> anyhow::Result<()> {
    let entry = msgs::catalog::lookup(name).with_context(|| format!("topic {name}"))?;
    // /clock goes out every physics step of a window: read best-effort (as
    // rclcpp's clock subscribers do), so the physics node never waits for
    // this reader's acknowledgements.
    let qos = if name == "/clock" {
        entry.qos.clone().reliability_best_effort()
    } else {
        entry.qos.clone()
    };
    let sub = node_support::node::subscription::<M>(node, &entry.spec, &qos)?;
    let tx = tx.clone();
    let from = Rc::clone(from);
    tokio::task::spawn_local(async move {
        let stream = sub.async_stream();
        futures::pin_mut!(stream);
        let mut bad = 0u64;
        while let Some(r) = stream.next().await {
            match r {
                Ok((_, info)) if !from.admits(name, info.publisher_gid()) => {}
                Ok((msg, _)) => {
                    if tx.send(wrap(msg)).is_err() {
                        return;
                    }
                }
                Err(e) => {
                    bad += 1;
                    if bad.is_power_of_two() {
                        tracing::info!(topic = %name, bad, error = ?e, "undecodable samples dropped");
                    }
                }
            }
        }
    });
    Ok(())
}

async fn bridge(
    context: &ros2_client::Context,
    mut state: ArenaState,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<()> {
    let mut node = context
        .new_node(
            {
                let (ns, name) = node_support::ros_args::node_name("foxglove_bridge");
                NodeName::new(&ns, &name).context("node name")?
            },
            NodeOptions::new().enable_rosout(true),
        )
        .map_err(|e| anyhow::anyhow!("creating node /foxglove_bridge: {e:?}"))?;
    let _spinner = node_support::node::spin(&mut node)?;
    let ch = Channels {
        scene: Channel::new("/arena/scene"),
        poses: foxglove::ChannelBuilder::new("/arena/poses")
            .add_metadata(
                "rate_hz",
                &(1e9 / (msgs::topics::ARENA_POSES_EVERY_STEPS * arena_timestep_ns()) as f64)
                    .to_string(),
            )
            .add_metadata(
                "clock",
                "simulation time of the window (restarts every window)",
            )
            .build(),
        tf: Channel::new("/tf"),
        generation: Channel::new("/evolution/generation"),
        clock: Channel::new("/clock"),
    };
    let (tx, mut rx) = mpsc::unbounded_channel();
    let physics = Source::new(context, "physics node", &msgs::topics::lockstep_states());
    let manager = Source::new(context, "evolution manager", &msgs::topics::roster());
    tap::<PoseArray>(&mut node, "/arena/poses", &physics, &tx, Event::Poses)?;
    tap::<Clock>(&mut node, "/clock", &physics, &tx, Event::Clock)?;
    tap::<Roster>(&mut node, "/evolution/roster", &manager, &tx, Event::Roster)?;
    tap::<GenomeMsg>(
        &mut node,
        "/evolution/genomes",
        &manager,
        &tx,
        Event::Genome,
    )?;
    tap::<GenerationStatsMsg>(
        &mut node,
        "/evolution/generation",
        &manager,
        &tx,
        Event::Generation,
    )?;
    drop(tx);
    let mut tick = tokio::time::interval(Duration::from_millis(100));
    loop {
        tokio::select! {
            e = rx.recv() => match e {
                Some(e) => handle(e, &mut state, &ch),
                None => break,
            },
            _ = tick.tick() => {
                if stop.load(Ordering::SeqCst) {
                    break;
                }
            }
        }
    }
    Ok(())
}

fn run(args: Args) -> anyhow::Result<()> {
    let config = config::load_file(&args.config, &args.sets)
        .with_context(|| format!("loading {}", args.config.display()))?;
    let state = ArenaState {
        width: config.world.width,
        height: config.world.height,
        zone_radius: config.zones.radius,
        ..Default::default()
    };
    // Localhost only: Foxglove on this machine connects to it.
    let server = WebSocketServer::new()
        .name("spatial-ee")
        .bind("127.0.0.1", args.port)
        .start_blocking()
        .with_context(|| {
            format!(
                "starting the Foxglove WebSocket server on 127.0.0.1:{}",
                args.port
            )
        })?;
    tracing::info!(url = %format!("ws://127.0.0.1:{}", server.port()), "foxglove_bridge: serving");
    eprintln!(
        "foxglove_bridge: listening on ws://127.0.0.1:{}",
        server.port()
    );
    let stop = node_support::stop_on_signals(None)?;
    let dds = node_support::DdsSettings::from_env()?;
    let context = node_support::make_context(dds)?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the bridge runtime")?;
    let local = tokio::task::LocalSet::new();
    let result = local.block_on(&runtime, bridge(&context, state, stop));
    let _ = server.stop();
    result
}

/// What `--ros-args` may set: `/foxglove_bridge` reports no parameters.
const ROS_ARGS: node_support::ros_args::NodeSpec = node_support::ros_args::NodeSpec {
    name: "foxglove_bridge",
    fixed_name: None,
    params: &[],
};

/// The `foxglove_bridge` program: parses its command line (and `--ros-args`), runs
/// the node until it is done or signalled, and returns its exit status. The
/// executable of the `spatial_ee` ROS 2 package calls it.
pub fn main() -> ExitCode {
    let argv = node_support::ros_args::take_or_exit(&ROS_ARGS, "foxglove_bridge");
    node_support::security::set_default_enclave("/spatial_ee/foxglove_bridge");
    node_support::init_logging();
    node_support::exit_when_orphaned("foxglove_bridge");
    match run(Args::parse_from(argv)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("foxglove_bridge: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
