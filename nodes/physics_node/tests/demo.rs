//! The real `physics_node` binary in demo mode (2 robots, real time),
//! driven from this process over DDS: robot 0 gets commands of 0.6 rad on
//! every joint (answered to each of its joint states, as a controller
//! would), robot 1 gets none; robot 0's joints must move toward 0.6 and
//! robot 1's must not, `/clock` must tick, and malformed commands (7
//! values, a NaN) must not stop the node. Bounded in time; the child is
//! killed at the end, also when an assertion fails. Run inside
//! `launch_scripts/loopback.sh`.

/// What every process test shares (deadlines, loopback check): the
/// workspace's `tests/support`.
#[path = "../../../tests/support/mod.rs"]
mod e2e;

mod node;

use std::time::{Duration, Instant};

use msgs::topics::{self, control_qos, stream_qos};
use msgs::{Clock, Float64MultiArray, JointState};
use ros2_client::NodeOptions;

const TARGET: f64 = 0.6;

/// Mean distance of the 8 joint angles to the commanded target.
fn off_target(q: &[f64]) -> f64 {
    q.iter().map(|v| (v - TARGET).abs()).sum::<f64>() / q.len() as f64
}

#[test]
fn demo_applies_commands_and_survives_malformed_ones() {
    e2e::require_loopback_only();
    let domain = 100 + (std::process::id() % 100) as u16;
    let mut child = node::start(
        domain,
        &["--demo-robots", "2", "--demo-seconds", "30", "--realtime"],
    );

    let (_context, mut node) = node::client(domain, "demo_test", NodeOptions::new());
    let states0 = node_support::node::subscription::<JointState>(
        &mut node,
        &topics::joint_states(0),
        &control_qos(),
    )
    .expect("sub 0");
    let states1 = node_support::node::subscription::<JointState>(
        &mut node,
        &topics::joint_states(1),
        &control_qos(),
    )
    .expect("sub 1");
    let clock =
        node_support::node::subscription::<Clock>(&mut node, &topics::clock(), &stream_qos())
            .expect("clock sub");
    let commands = node_support::node::publisher::<Float64MultiArray>(
        &mut node,
        &topics::joint_commands(0),
        &control_qos(),
    )
    .expect("command pub");

    let t0 = Instant::now();
    let deadline = t0 + Duration::from_secs(40);
    let mut last0: Option<JointState> = None;
    let mut last1: Option<JointState> = None;
    let mut first0_ns: Option<u64> = None;
    let mut clocks = 0usize;
    let mut last_clock_ns = 0u64;
    let mut malformed_sent_at: Option<(Instant, u64)> = None;
    let mut states_after_malformed = 0usize;
    let mut last_send = Instant::now();
    let good = Float64MultiArray::joints(vec![TARGET; 8]);
    loop {
        assert!(
            Instant::now() < deadline,
            "timed out: state0 {last0:?} state1 {last1:?} clocks {clocks}"
        );
        assert!(
            child.0.try_wait().expect("child status").is_none(),
            "physics_node exited early"
        );
        let mut answered = false;
        while let Ok(Some((s, _))) = states0.take() {
            let ns = s.header.stamp.nanos();
            first0_ns.get_or_insert(ns);
            if let Some((_, at_ns)) = malformed_sent_at
                && ns > at_ns
            {
                states_after_malformed += 1;
            }
            assert_eq!(s.name.len(), 8);
            assert_eq!(s.position.len(), 8);
            assert_eq!(s.name[2], "fl_leg");
            last0 = Some(s);
            answered = true;
        }
        while let Ok(Some((s, _))) = states1.take() {
            last1 = Some(s);
        }
        while let Ok(Some((c, _))) = clock.take() {
            clocks += 1;
            assert!(c.clock.nanos() >= last_clock_ns, "clock went back");
            last_clock_ns = c.clock.nanos();
        }
        // Answer each state (lockstep), and keep sending besides in case a
        // command was published before the node's reader matched.
        if answered || last_send.elapsed() > Duration::from_millis(20) {
            commands.publish(good.clone()).expect("publish command");
            last_send = Instant::now();
        }
        let sim_s = match (&last0, first0_ns) {
            (Some(s), Some(f)) => (s.header.stamp.nanos() - f) as f64 / 1e9,
            _ => 0.0,
        };
        // After a second of simulated time, send two malformed commands.
        if sim_s > 1.0 && malformed_sent_at.is_none() {
            let mut nan = vec![TARGET; 8];
            nan[4] = f64::NAN;
            commands
                .publish(Float64MultiArray::joints(vec![TARGET; 7]))
                .expect("publish short command");
            std::thread::sleep(Duration::from_millis(5));
            commands
                .publish(Float64MultiArray::joints(nan))
                .expect("publish NaN command");
            let at = last0.as_ref().map_or(0, |s| s.header.stamp.nanos());
            malformed_sent_at = Some((Instant::now(), at));
        }
        if sim_s > 3.0 && states_after_malformed > 50 {
            break;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    let q0 = last0.expect("robot 0 states").position;
    let q1 = last1.expect("robot 1 states").position;
    eprintln!(
        "robot 0 {q0:?} off {:.3}; robot 1 {q1:?} off {:.3}; clocks {clocks}",
        off_target(&q0),
        off_target(&q1)
    );
    assert!(clocks > 10, "only {clocks} /clock messages");
    // The legs carry the body, so they lag; the flippers swing freely.
    for j in [3, 5] {
        assert!(
            (q0[j] - TARGET).abs() < 0.1,
            "robot 0 joint {j} did not follow its commands: {q0:?}"
        );
    }
    assert!(
        off_target(&q0) < off_target(&q1) - 0.25,
        "robot 0 is not nearer the targets than robot 1: {q0:?} vs {q1:?}"
    );
    assert!(
        off_target(&q1) > 0.55,
        "robot 1 moved toward targets it never got: {q1:?}"
    );
    assert!(
        child.0.try_wait().expect("child status").is_none(),
        "physics_node stopped after the malformed commands"
    );
}
