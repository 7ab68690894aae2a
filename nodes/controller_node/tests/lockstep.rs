//! The real `controller_node` binary against a fake physics node and
//! manager in this test process, over DDS on loopback: roster in, ready
//! out, lockstep commands (`/lockstep/states` in, `/lockstep/commands`
//! out) bit-identical to a locally decoded controller, copied to
//! `/robot_<k>/joint_commands` for an observer in another participant, a
//! malformed state survived, kill and rejoin, clean exit on SIGTERM.
//!
//! Run inside `launch_scripts/loopback.sh` (the test refuses to start DDS
//! on a machine whose traffic could leave it only by convention: it sets
//! localhost-only discovery itself). Every wait is bounded.

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use msgs::topics;
use msgs::{ControllersReady, Float64MultiArray, LockstepCommands, LockstepStates, Roster, Time};
use node_support::DdsSettings;
use node_support::node::{publisher, spin, subscription};
use rand::SeedableRng;
use ros2_client::dds::{Node, NodeEvent, Publisher, Subscription};
use ros2_client::{NodeName, NodeOptions};

/// What every process test shares (deadlines, loopback check): the
/// workspace's `tests/support`.
#[path = "../../../tests/support/mod.rs"]
mod e2e;

const SLOTS: usize = 2;

fn domain() -> u16 {
    100 + (std::process::id() % 100) as u16
}

fn tmp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("controller-node-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir
}

/// The child process, killed when dropped (a failing test leaves nothing).
struct NodeProcess {
    child: Child,
    log: PathBuf,
}

impl NodeProcess {
    fn start(config: &Path, log: PathBuf) -> Self {
        let err = std::fs::File::create(&log).expect("log file");
        let child = Command::new(crate::e2e::bin_dir(&["controller_node"]).join("controller_node"))
            .args(["--config"])
            .arg(config)
            .args(["--process", "0", "--processes", "1"])
            .env("ROS_DOMAIN_ID", domain().to_string())
            .env("ROS_LOCALHOST_ONLY", "1")
            .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .env_remove("RUST_LOG")
            .stdout(Stdio::null())
            .stderr(err)
            .spawn()
            .expect("spawn controller_node");
        Self { child, log }
    }

    fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for NodeProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Poll `f` every 100 us until it gives a value or `timeout` passes.
fn poll<T>(timeout: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let start = Instant::now();
    loop {
        if let Some(v) = f() {
            return Some(v);
        }
        if start.elapsed() >= timeout {
            return None;
        }
        std::thread::sleep(Duration::from_micros(100));
    }
}

/// The fake physics node and manager.
struct Peer {
    node: Node,
    roster: Publisher<Roster>,
    ready: Subscription<ControllersReady>,
    states: Publisher<LockstepStates>,
    commands: Subscription<LockstepCommands>,
}

impl Peer {
    fn new() -> Self {
        let context =
            node_support::make_context(DdsSettings::localhost(domain())).expect("DDS context");
        let mut node = context
            .new_node(
                NodeName::new("/", "fake_physics_manager").expect("name"),
                NodeOptions::new().start_parameter_services(false),
            )
            .expect("node");
        let evo = topics::evolution_qos();
        let roster = publisher(&mut node, &topics::roster(), &evo).expect("roster pub");
        let ready = subscription(&mut node, &topics::controllers_ready(), &evo).expect("ready sub");
        let states = publisher(
            &mut node,
            &topics::lockstep_states(),
            &topics::control_qos(),
        )
        .expect("states pub");
        let commands = subscription(
            &mut node,
            &topics::lockstep_commands(),
            &topics::lockstep_commands_qos(),
        )
        .expect("commands sub");
        spin(&mut node).expect("spinner");
        // The context lives as long as the node holds it.
        Self {
            node,
            roster,
            ready,
            states,
            commands,
        }
    }

    fn matched(&self) -> bool {
        self.states.get_subscription_count(&self.node) > 0
            && self.commands.get_publisher_count(&self.node) > 0
    }

    fn drain_commands(&self) {
        while let Ok(Some(_)) = self.commands.take() {}
    }

    /// The states of step `step` for every slot; `joints` positions of
    /// slot 0 only when `short` (a malformed message).
    fn send(&self, step: u64, short: bool) -> Time {
        let mut msg = LockstepStates {
            stamp: inputs(step, 0).0,
            joints: 8,
            ..LockstepStates::default()
        };
        for k in 0..SLOTS {
            let (_, direction, position) = inputs(step, k);
            msg.position.extend_from_slice(&position);
            msg.direction_x.push(direction[0]);
            msg.direction_y.push(direction[1]);
        }
        if short {
            msg.position.truncate(3);
        }
        let stamp = msg.stamp;
        self.states.publish(msg).expect("publish states");
        stamp
    }

    /// The process's answer to the states stamped `stamp`, per slot,
    /// within `timeout`.
    fn commands(&self, stamp: Time, timeout: Duration) -> Option<Vec<Vec<f64>>> {
        poll(timeout, || {
            let (msg, _) = self.commands.take().ok().flatten()?;
            if msg.stamp != stamp {
                return None;
            }
            assert_eq!(msg.process, 0);
            assert_eq!(msg.slots, (0..SLOTS as u32).collect::<Vec<_>>());
            assert_eq!(msg.data.len(), 8 * SLOTS);
            Some(msg.data.chunks(8).map(<[f64]>::to_vec).collect())
        })
    }

    /// ControllersReady of `window_seq`, calling `pump` on every poll.
    fn wait_ready(
        &self,
        window_seq: u64,
        timeout: Duration,
        pump: &mut dyn FnMut(),
    ) -> Option<ControllersReady> {
        poll(timeout, || {
            pump();
            match self.ready.take() {
                Ok(Some((msg, _))) if msg.window_seq == window_seq => Some(msg),
                _ => None,
            }
        })
    }
}

fn genomes() -> Vec<neat::Genome> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let mut tracker = neat::InnovationTracker::new();
    // Hidden CPPN nodes make the weights less trivial.
    let cfg = neat::VariationConfig {
        init_hidden_prob: 1.0,
        ..Default::default()
    };
    (0..SLOTS)
        .map(|_| neat::Genome::random(&cfg, &mut tracker, &mut rng))
        .collect()
}

fn roster(window_seq: u64, genomes: &[neat::Genome]) -> Roster {
    let n = genomes.len();
    Roster {
        generation: 0,
        window_seq,
        duration_s: 1.0,
        ids: (10..10 + n as u64).collect(),
        genomes: genomes.iter().map(neat::Genome::to_json).collect(),
        x: vec![0.0; n],
        y: vec![0.0; n],
        yaw: vec![0.0; n],
        zone: vec![-1; n],
        zones_x: Vec::new(),
        zones_y: Vec::new(),
    }
}

fn inputs(step: u64, k: usize) -> (Time, [f64; 2], Vec<f64>) {
    let stamp = Time::from_nanos(step * 2_000_000);
    let s = step as f64 * 0.01 + k as f64;
    let direction = [s.cos(), s.sin()];
    let position = (0..8).map(|j| (s + j as f64).sin() * 0.7).collect();
    (stamp, direction, position)
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn lockstep_against_the_real_binary() {
    e2e::require_loopback_only();
    let dir = tmp_dir();
    let config = dir.join("config.yaml");
    std::fs::write(
        &config,
        "name: controller-node-test\nseed: 3\nsubstrate: {cpg_omega: 2.5}\n",
    )
    .expect("write config");
    let substrate = config::load_file(&config, &[])
        .expect("config")
        .substrate
        .validate()
        .expect("substrate");
    let genomes = genomes();
    let mut local: Vec<controller::Controller> =
        genomes.iter().map(|g| substrate.decode(g)).collect();
    let mut expected = |step: u64, k: usize| {
        let (stamp, direction, position) = inputs(step, k);
        let mut out = vec![0.0; 8];
        local[k]
            .step(&position, stamp.seconds(), direction, &mut out)
            .expect("8 joints");
        out
    };

    let peer = Peer::new();
    // An observer in a participant of its own, on slot 1's joint_commands.
    let observer_context =
        node_support::make_context(DdsSettings::localhost(domain())).expect("observer context");
    let mut observer_node = observer_context
        .new_node(
            NodeName::new("/", "observer").expect("name"),
            NodeOptions::new().start_parameter_services(false),
        )
        .expect("observer node");
    let observed: Subscription<Float64MultiArray> = subscription(
        &mut observer_node,
        &topics::joint_commands(1),
        &topics::control_qos(),
    )
    .expect("observer sub");
    // Node names seen in `ros_discovery_info` updates; the event channel
    // holds 8, so it is drained on every poll.
    let graph = peer.node.status_receiver().expect("a spinner runs");
    let seen_nodes = RefCell::new(BTreeSet::new());
    let mut pump = || {
        while let Ok(event) = graph.try_recv() {
            if let NodeEvent::ParticipantEntities(info) = event {
                for n in info.nodes() {
                    seen_nodes.borrow_mut().insert(n.name().to_string());
                }
            }
        }
    };
    // Transient local: published before the node exists, delivered anyway.
    peer.roster
        .publish(roster(1, &genomes))
        .expect("publish roster");
    let t_roster = Instant::now();
    let node = NodeProcess::start(&config, dir.join("node1.log"));
    let ready = peer
        .wait_ready(1, Duration::from_secs(20), &mut pump)
        .unwrap_or_else(|| panic!("no ControllersReady within 20 s; node log:\n{}", node.log()));
    eprintln!("start to ControllersReady: {:?}", t_roster.elapsed());
    assert_eq!(ready.process, 0);
    assert_eq!(ready.slots, vec![0, 1]);
    let names = ["controller_process_0", "controller_0", "controller_1"];
    let in_graph = poll(Duration::from_secs(5), || {
        pump();
        let seen = seen_nodes.borrow();
        names.iter().all(|n| seen.contains(*n)).then_some(())
    });
    assert!(
        in_graph.is_some(),
        "nodes missing from the ROS graph: saw {:?}",
        seen_nodes.borrow()
    );
    let t_ready = Instant::now();
    assert!(
        poll(Duration::from_secs(5), || peer.matched().then_some(())).is_some(),
        "endpoints did not match; node log:\n{}",
        node.log()
    );

    eprintln!(
        "ControllersReady to the peer's own match: {:?}",
        t_ready.elapsed()
    );
    // Lockstep steps: every command bit-identical to the local controller.
    let mut latencies = Vec::new();
    let mut copies = 0;
    for step in 0..300u64 {
        peer.drain_commands();
        let t0 = Instant::now();
        let stamp = peer.send(step, false);
        let got = peer
            .commands(stamp, Duration::from_secs(5))
            .unwrap_or_else(|| panic!("no commands for step {step}; node log:\n{}", node.log()));
        latencies.push(t0.elapsed());
        let want: Vec<Vec<f64>> = (0..SLOTS).map(|k| expected(step, k)).collect();
        for (k, cmd) in got.iter().enumerate() {
            assert_eq!(bits(cmd), bits(&want[k]), "step {step} slot {k}");
        }
        // The observer's copy, once it is seen, is the same command.
        if let Some((copy, _)) = poll(
            Duration::from_millis(if copies == 0 { 5 } else { 500 }),
            || observed.take().ok().flatten(),
        ) {
            copies += 1;
            assert_eq!(bits(&copy.data), bits(&want[1]), "copy of step {step}");
        }
    }
    assert!(copies > 0, "no copy on /robot_1/joint_commands");
    latencies.sort();
    eprintln!(
        "states->commands round trip, 2 slots: median {:?}, p90 {:?}, max {:?}; {copies} copies",
        latencies[latencies.len() / 2],
        latencies[latencies.len() * 9 / 10],
        latencies[latencies.len() - 1]
    );

    // A malformed step is dropped; the next valid one is answered.
    peer.drain_commands();
    let step = 1000;
    let stamp = peer.send(step, true);
    assert!(
        peer.commands(stamp, Duration::from_millis(300)).is_none(),
        "a malformed step was answered"
    );
    let stamp = peer.send(step, false);
    let cmd = peer
        .commands(stamp, Duration::from_secs(5))
        .expect("the valid step after a malformed one is answered");
    for (k, c) in cmd.iter().enumerate() {
        assert_eq!(bits(c), bits(&expected(step, k)), "slot {k}");
    }

    // Killed and restarted with the same index: rejoins from the
    // transient-local roster and answers again.
    let first_log = node.log();
    assert!(
        first_log.contains("malformed lockstep states dropped"),
        "log:\n{first_log}"
    );
    drop(node);
    let t_restart = Instant::now();
    let node = NodeProcess::start(&config, dir.join("node2.log"));
    let ready = peer
        .wait_ready(1, Duration::from_secs(20), &mut pump)
        .unwrap_or_else(|| {
            panic!(
                "no ControllersReady after the restart; node log:\n{}",
                node.log()
            )
        });
    eprintln!("restart to ControllersReady: {:?}", t_restart.elapsed());
    assert_eq!(ready.slots, vec![0, 1]);
    let step = 2000;
    let answered = poll(Duration::from_secs(10), || {
        peer.drain_commands();
        let stamp = peer.send(step, false);
        peer.commands(stamp, Duration::from_millis(300))
    })
    .unwrap_or_else(|| panic!("no commands after the restart; node log:\n{}", node.log()));
    for (k, cmd) in answered.iter().enumerate() {
        assert_eq!(
            bits(cmd),
            bits(&expected(step, k)),
            "after restart, slot {k}"
        );
    }

    // SIGTERM: a clean exit within a second.
    let mut node = node;
    let pid = node.child.id();
    let t0 = Instant::now();
    e2e::signal(&[pid], "TERM");
    let exit = poll(Duration::from_secs(3), || {
        node.child.try_wait().ok().flatten()
    })
    .unwrap_or_else(|| panic!("no exit within 3 s of SIGTERM; log:\n{}", node.log()));
    let took = t0.elapsed();
    eprintln!("exit after SIGTERM took {took:?}");
    assert!(exit.success(), "exit status {exit:?}; log:\n{}", node.log());
    assert!(took < Duration::from_secs(1), "exit took {took:?}");
    let log = node.log();
    assert!(log.contains("stopping"), "log:\n{log}");
}
