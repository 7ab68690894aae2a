//! The real `physics_node` binary serving the protocol of msgs/README.md,
//! with this test process as the evolution manager and as the controllers
//! of every slot (decoded with the same `controller` crate the controller
//! nodes use, answering each joint state in lockstep):
//!
//! - `EvalRequest`s are answered once each, with the fitness the
//!   in-process `LocalEvaluator` gives (bit for bit), or with `error` for
//!   an invalid genome;
//! - a malformed roster is dropped, and a window runs when its
//!   `WindowStart` comes; its `WindowEnd` equals the in-process
//!   `LocalWindow` outcome bit for bit, with no timeouts or drops;
//! - a second window reuses the slots and adds one;
//! - a third window is driven over the batched `/lockstep/states` and
//!   `/lockstep/commands` (the answers split over two "processes"), with a
//!   malformed sample, a NaN command and a command for a slot outside the
//!   roster dropped and counted, and ends like the in-process run.
//!
//! `PHYSICS_TEST_SLOTS` (default 4) and `PHYSICS_TEST_WINDOW_S` (default 2)
//! resize it for measurements (the lockstep rate is printed);
//! `PHYSICS_NODE_LOG` is the node's `RUST_LOG`. Bounded in
//! time; the child is killed at the end. Run inside
//! `launch_scripts/loopback.sh`.

/// What every process test shares (deadlines, loopback check): the
/// workspace's `tests/support`.
#[path = "../../../tests/support/mod.rs"]
mod e2e;

mod node;

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use evolution::{EvalPurpose, Evaluate, MatingWindow, WindowRobot, WindowSpec};
use msgs::topics::{self, control_qos, evolution_qos};
use msgs::{
    EvalRequest, EvalResult, Float64MultiArray, JointState, LockstepCommands, LockstepStates,
    Roster, Vector3Stamped, WindowEnd, WindowStart,
};
use neat::{Genome, InnovationTracker, VariationConfig};
use rand::SeedableRng;
use ros2_client::{Node, NodeOptions, Publisher, Subscription};

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

struct SlotPeer {
    states: Subscription<JointState>,
    direction: Subscription<Vector3Stamped>,
    commands: Publisher<Float64MultiArray>,
}

fn slot_peer(node: &mut Node, k: usize) -> SlotPeer {
    let q = control_qos();
    SlotPeer {
        states: node_support::node::subscription(node, &topics::joint_states(k), &q)
            .expect("states"),
        direction: node_support::node::subscription(node, &topics::direction(k), &q).expect("dir"),
        commands: node_support::node::publisher(node, &topics::joint_commands(k), &q).expect("cmd"),
    }
}

fn roster(seq: u64, genomes: &[Genome], config: &config::ExperimentConfig) -> Roster {
    let n = genomes.len();
    let w = config.world.width;
    Roster {
        generation: seq as u32,
        window_seq: seq,
        duration_s: config.window.duration_s,
        ids: (0..n as u64).map(|i| 100 + i).collect(),
        genomes: genomes.iter().map(Genome::to_json).collect(),
        // Close together, so nearest-neighbour directions matter.
        x: (0..n).map(|i| (1.0 + 0.7 * i as f64) % w).collect(),
        y: (0..n).map(|i| 2.0 + 0.3 * (i % 3) as f64).collect(),
        yaw: (0..n).map(|i| 0.4 * i as f64 - 1.0).collect(),
        zone: (0..n).map(|i| if i % 2 == 0 { -1 } else { 0 }).collect(),
        zones_x: vec![5.0],
        zones_y: vec![5.0],
    }
}

/// Answer the lockstep of one window until its `WindowEnd` comes.
fn drive_window(
    peers: &[SlotPeer],
    genomes: &[Genome],
    substrate: &controller::Substrate,
    ends: &Subscription<WindowEnd>,
    seq: u64,
    deadline: Instant,
) -> (WindowEnd, u64, f64) {
    let mut controllers: Vec<_> = genomes.iter().map(|g| substrate.decode(g)).collect();
    let n = genomes.len();
    let mut dirs: Vec<HashMap<u64, [f64; 2]>> = vec![HashMap::new(); n];
    let mut states: Vec<HashMap<u64, Vec<f64>>> = vec![HashMap::new(); n];
    let mut answered = 0u64;
    let mut first: Option<Instant> = None;
    let mut out = [0.0; 8];
    loop {
        assert!(
            Instant::now() < deadline,
            "window {seq} did not end in time"
        );
        let mut idle = true;
        for k in 0..n {
            while let Ok(Some((d, _))) = peers[k].direction.take() {
                dirs[k].insert(d.header.stamp.nanos(), [d.vector.x, d.vector.y]);
            }
            while let Ok(Some((s, _))) = peers[k].states.take() {
                states[k].insert(s.header.stamp.nanos(), s.position);
            }
            let ready: Vec<u64> = states[k]
                .keys()
                .filter(|ns| dirs[k].contains_key(ns))
                .copied()
                .collect();
            for ns in ready {
                let q = states[k].remove(&ns).expect("state present");
                let d = dirs[k].remove(&ns).expect("direction present");
                let t = msgs::Time::from_nanos(ns).seconds();
                controllers[k]
                    .step(&q, t, d, &mut out)
                    .expect("controller step");
                peers[k]
                    .commands
                    .publish(Float64MultiArray::joints(out.to_vec()))
                    .expect("publish command");
                answered += 1;
                first.get_or_insert_with(Instant::now);
                idle = false;
            }
        }
        if let Ok(Some((end, _))) = ends.take() {
            if end.window_seq == seq {
                let wall = first.map_or(0.0, |f| f.elapsed().as_secs_f64());
                return (end, answered, wall);
            }
            panic!("unexpected window end {end:?}");
        }
        if idle {
            std::thread::yield_now();
        }
    }
}

/// Answer the lockstep of one window over `/lockstep/states` and
/// `/lockstep/commands` until its `WindowEnd` comes: even slots as
/// "process" 0, odd slots as "process" 1. At the first step, three bad
/// samples go first: slots and values that disagree, a NaN command for
/// slot 0, and a command for slot `n` (outside the roster).
fn drive_batch_window(
    states: &Subscription<LockstepStates>,
    commands: &Publisher<LockstepCommands>,
    genomes: &[Genome],
    substrate: &controller::Substrate,
    ends: &Subscription<WindowEnd>,
    seq: u64,
    deadline: Instant,
) -> (WindowEnd, u64) {
    let mut controllers: Vec<_> = genomes.iter().map(|g| substrate.decode(g)).collect();
    let n = genomes.len();
    let mut answered = 0u64;
    let mut out = [0.0; 8];
    loop {
        assert!(
            Instant::now() < deadline,
            "window {seq} did not end in time"
        );
        let mut idle = true;
        while let Ok(Some((msg, _))) = states.take() {
            idle = false;
            assert_eq!(msg.slots(), Ok(n), "one entry per slot");
            if answered == 0 {
                let bad = |slots: Vec<u32>, data: Vec<f64>| LockstepCommands {
                    stamp: msg.stamp,
                    process: 7,
                    slots,
                    data,
                };
                for b in [
                    bad(vec![0, 1], vec![0.0; 8]),
                    bad(vec![0], vec![f64::NAN; 8]),
                    bad(vec![n as u32], vec![0.0; 8]),
                ] {
                    commands.publish(b).expect("publish a bad sample");
                }
            }
            for process in 0..2u32 {
                let mut answer = LockstepCommands {
                    stamp: msg.stamp,
                    process,
                    ..LockstepCommands::default()
                };
                for k in (process as usize..n).step_by(2) {
                    controllers[k]
                        .step(
                            msg.position_of(k),
                            msg.stamp.seconds(),
                            [msg.direction_x[k], msg.direction_y[k]],
                            &mut out,
                        )
                        .expect("controller step");
                    answer.slots.push(k as u32);
                    answer.data.extend_from_slice(&out);
                    answered += 1;
                }
                commands.publish(answer).expect("publish commands");
            }
        }
        if let Ok(Some((end, _))) = ends.take() {
            if end.window_seq == seq {
                return (end, answered);
            }
            panic!("unexpected window end {end:?}");
        }
        if idle {
            std::thread::yield_now();
        }
    }
}

fn wait_for<T>(sub: &Subscription<T>, deadline: Instant, what: &str) -> T
where
    T: 'static + serde::de::DeserializeOwned,
{
    loop {
        assert!(Instant::now() < deadline, "no {what} in time");
        if let Ok(Some((m, _))) = sub.take() {
            return m;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn serves_evaluations_and_windows_like_the_in_process_run() {
    e2e::require_loopback_only();
    let slots: usize = env_or("PHYSICS_TEST_SLOTS", 4);
    let window_s: f64 = env_or("PHYSICS_TEST_WINDOW_S", 2.0);
    let config_path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs/quickstart.yaml");
    let overrides = vec![
        format!("window.duration_s={window_s}"),
        "evaluation.duration_s=0.5".to_string(),
        "threads=1".to_string(),
    ];
    let config = config::load_file(&config_path, &overrides).expect("config");
    let domain = 1 + (std::process::id() % 99) as u16;
    let mut cmd = Command::new(crate::e2e::bin_dir(&["physics_node"]).join("physics_node"));
    cmd.arg("--config").arg(&config_path);
    for o in &overrides {
        cmd.arg("--set").arg(o);
    }
    let child = cmd
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env(
            "RUST_LOG",
            std::env::var("PHYSICS_NODE_LOG")
                .unwrap_or_else(|_| "info,rustdds=warn,ros2_client=warn".into()),
        )
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start physics_node");
    let _child = node::Killed(child);

    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut tracker = InnovationTracker::new();
    let vcfg = VariationConfig::default();
    let genomes: Vec<Genome> = (0..slots + 1)
        .map(|_| Genome::random(&vcfg, &mut tracker, &mut rng))
        .collect();

    let (context, mut node) = node::client(domain, "fake_manager", NodeOptions::new());
    // This process also answers for the slots, as a controller process:
    // the physics node takes a slot's commands from a participant hosting
    // one (msgs/README.md, "Who may publish what").
    let _process = context
        .new_node(
            ros2_client::NodeName::new("/", "controller_process_0").expect("name"),
            NodeOptions::new().enable_rosout(false),
        )
        .expect("the controller process node");
    let q = evolution_qos();
    let rosters: Publisher<Roster> =
        node_support::node::publisher(&mut node, &topics::roster(), &q).expect("roster pub");
    let starts: Publisher<WindowStart> =
        node_support::node::publisher(&mut node, &topics::window_start(), &q).expect("start pub");
    let requests: Publisher<EvalRequest> =
        node_support::node::publisher(&mut node, &topics::eval_request(), &q).expect("request pub");
    let ends: Subscription<WindowEnd> =
        node_support::node::subscription(&mut node, &topics::window_end(), &q).expect("end sub");
    let results: Subscription<EvalResult> =
        node_support::node::subscription(&mut node, &topics::eval_result(), &q)
            .expect("result sub");
    let peers: Vec<SlotPeer> = (0..slots + 1).map(|k| slot_peer(&mut node, k)).collect();
    let deadline = Instant::now() + Duration::from_secs(60 + (window_s * 20.0) as u64);

    // Evaluations (transient local: published before the node is up).
    requests
        .publish(EvalRequest {
            request_id: 1,
            purpose: EvalRequest::PURPOSE_BIRTH,
            genomes: genomes[..2].iter().map(Genome::to_json).collect(),
        })
        .expect("request 1");
    requests
        .publish(EvalRequest {
            request_id: 2,
            purpose: EvalRequest::PURPOSE_INCUBATION,
            genomes: vec!["{\"nodes\": 3}".into()],
        })
        .expect("request 2");
    let mut got: HashMap<u64, EvalResult> = HashMap::new();
    while got.len() < 2 {
        let r = wait_for(&results, deadline, "eval result");
        assert!(got.insert(r.request_id, r).is_none(), "answered twice");
    }
    let mut local = runner::LocalEvaluator::new(&config, 1).expect("local evaluator");
    let refs: Vec<&Genome> = genomes[..2].iter().collect();
    let expected = local
        .evaluate(&refs, EvalPurpose::Birth)
        .expect("local fitness");
    let r1 = &got[&1];
    assert!(r1.error.is_empty(), "{r1:?}");
    assert_eq!(
        r1.fitness.iter().map(|f| f.to_bits()).collect::<Vec<_>>(),
        expected.iter().map(|f| f.to_bits()).collect::<Vec<_>>(),
        "DDS fitness {:?} vs in-process {expected:?}",
        r1.fitness
    );
    assert!(!got[&2].error.is_empty() && got[&2].fitness.is_empty());

    // A malformed roster first: dropped, the node carries on.
    let mut bad = roster(1, &genomes[..slots], &config);
    bad.x.pop();
    rosters.publish(bad).expect("bad roster");

    let substrate = config.substrate.validate().expect("substrate");
    let mut local_window = runner::LocalWindow::new(&config).expect("local window");
    let mut batch: Option<(Subscription<LockstepStates>, Publisher<LockstepCommands>)> = None;
    for (seq, n) in [(1u64, slots), (2, slots + 1), (3, slots)] {
        if seq == 3 {
            // The batched topics, once they have matched the node's.
            let states: Subscription<LockstepStates> = node_support::node::subscription(
                &mut node,
                &topics::lockstep_states(),
                &control_qos(),
            )
            .expect("states sub");
            let commands: Publisher<LockstepCommands> = node_support::node::publisher(
                &mut node,
                &topics::lockstep_commands(),
                &topics::lockstep_commands_qos(),
            )
            .expect("commands pub");
            while states.get_publisher_count(&node) == 0
                || commands.get_subscription_count(&node) == 0
            {
                assert!(Instant::now() < deadline, "batched topics did not match");
                std::thread::sleep(Duration::from_millis(10));
            }
            batch = Some((states, commands));
        }
        let msg = roster(seq, &genomes[..n], &config);
        rosters.publish(msg.clone()).expect("roster");
        std::thread::sleep(Duration::from_millis(100));
        starts
            .publish(WindowStart { window_seq: seq })
            .expect("start");
        let end = if let Some((states, commands)) = &batch {
            let (end, answered) = drive_batch_window(
                states,
                commands,
                &genomes[..n],
                &substrate,
                &ends,
                seq,
                deadline,
            );
            eprintln!(
                "window {seq} (batched): {n} slots, {answered} commands, timeouts {}, dropped {}",
                end.timeouts, end.dropped
            );
            assert!(end.error.is_empty(), "{}", end.error);
            assert_eq!((end.timeouts, end.dropped), (0, 3));
            end
        } else {
            let (end, answered, wall) =
                drive_window(&peers, &genomes[..n], &substrate, &ends, seq, deadline);
            let steps = (window_s / arena::TIMESTEP).round();
            eprintln!(
                "window {seq}: {n} slots, {answered} commands, {:.0} lockstep steps/s ({:.0} robot-steps/s), timeouts {}, dropped {}",
                steps / wall,
                steps * n as f64 / wall,
                end.timeouts,
                end.dropped
            );
            assert!(end.error.is_empty(), "{}", end.error);
            assert_eq!((end.timeouts, end.dropped), (0, 0));
            end
        };
        assert_eq!(end.generation, seq as u32);

        let zones = [[5.0, 5.0]];
        let spec = WindowSpec {
            generation: msg.generation,
            robots: (0..n)
                .map(|k| WindowRobot {
                    id: msg.ids[k],
                    genome: &genomes[k],
                    position: [msg.x[k], msg.y[k]],
                    yaw: msg.yaw[k],
                    zone: (msg.zone[k] >= 0).then_some(0),
                })
                .collect(),
            zones: &zones,
        };
        let want = local_window.run(&spec).expect("in-process window");
        let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        let want_x: Vec<f64> = want.positions.iter().map(|p| p[0]).collect();
        let want_y: Vec<f64> = want.positions.iter().map(|p| p[1]).collect();
        assert_eq!(bits(&end.x), bits(&want_x), "x: DDS vs in-process");
        assert_eq!(bits(&end.y), bits(&want_y), "y: DDS vs in-process");
        assert_eq!(bits(&end.yaw), bits(&want.yaws), "yaw: DDS vs in-process");
        let want_len: Vec<u32> = want.trajectories.iter().map(|t| t.len() as u32).collect();
        assert_eq!(end.trajectory_lengths, want_len);
        let want_tx: Vec<f64> = want.trajectories.iter().flatten().map(|p| p[0]).collect();
        assert_eq!(bits(&end.trajectory_x), bits(&want_tx));
    }
}
