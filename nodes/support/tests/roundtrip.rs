//! Real DDS: a JointState and a Float64MultiArray travel between two ROS 2
//! nodes (run inside a loopback-only namespace; bounded in time).

use std::time::{Duration, Instant};

use msgs::{Float64MultiArray, Header, JointState, Time, topics};
use node_support::{DdsSettings, make_context};
use ros2_client::{NodeName, NodeOptions};

/// What every process test shares (deadlines, loopback check): the
/// workspace's `tests/support`.
#[path = "../../../tests/support/mod.rs"]
mod e2e;

#[test]
fn joint_state_and_command_round_trip() {
    e2e::require_loopback_only();
    let settings = DdsSettings::localhost(77);
    let ctx = make_context(settings).expect("context");
    let mut a = ctx
        .new_node(
            NodeName::new("/", "rt_physics").expect("name"),
            NodeOptions::new(),
        )
        .expect("node a");
    let ctx_b = make_context(settings).expect("context b");
    let mut b = ctx_b
        .new_node(
            NodeName::new("/", "rt_controller").expect("name"),
            NodeOptions::new(),
        )
        .expect("node b");

    let js = topics::joint_states(0);
    let t_a = a
        .create_topic(
            &js.name().expect("n"),
            js.message_type(),
            &topics::control_qos(),
        )
        .expect("topic");
    let t_b = b
        .create_topic(
            &js.name().expect("n"),
            js.message_type(),
            &topics::control_qos(),
        )
        .expect("topic");
    let publisher = a.create_publisher::<JointState>(&t_a, None).expect("pub");
    let subscription = b
        .create_subscription::<JointState>(&t_b, None)
        .expect("sub");
    let cmd = topics::joint_commands(0);
    let c_b = b
        .create_topic(
            &cmd.name().expect("n"),
            cmd.message_type(),
            &topics::control_qos(),
        )
        .expect("topic");
    let c_a = a
        .create_topic(
            &cmd.name().expect("n"),
            cmd.message_type(),
            &topics::control_qos(),
        )
        .expect("topic");
    let cmd_pub = b
        .create_publisher::<Float64MultiArray>(&c_b, None)
        .expect("pub");
    let cmd_sub = a
        .create_subscription::<Float64MultiArray>(&c_a, None)
        .expect("sub");

    let start = Instant::now();
    let deadline = start + Duration::from_secs(10);
    let state = JointState {
        header: Header {
            stamp: Time::from_nanos(2_000_000),
            frame_id: String::new(),
        },
        name: vec!["neck".into()],
        position: vec![0.125],
        velocity: vec![],
        effort: vec![],
    };
    // Publish until it arrives (volatile QoS loses what is sent before the
    // endpoints match).
    let got = loop {
        assert!(Instant::now() < deadline, "no JointState within 10 s");
        publisher.publish(state.clone()).expect("publish");
        std::thread::sleep(Duration::from_millis(20));
        if let Some((m, _)) = subscription.take().expect("take") {
            break m;
        }
    };
    let matched = start.elapsed();
    assert_eq!(got, state);
    let command = Float64MultiArray::joints(vec![0.5; 8]);
    let back = loop {
        assert!(Instant::now() < deadline, "no command within 10 s");
        cmd_pub.publish(command.clone()).expect("publish");
        std::thread::sleep(Duration::from_millis(5));
        if let Some((m, _)) = cmd_sub.take().expect("take") {
            break m;
        }
    };
    assert_eq!(back, command);
    eprintln!("matched after {matched:?}");
}
