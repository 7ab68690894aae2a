//! `/arena/markers` of the real `physics_node` binary (demo mode, 3 robots,
//! real time), received over DDS: the arena view for RViz / Foxglove.
//! Checks its layout (a DELETEALL, a torso CUBE and a TEXT_VIEW_FACING id
//! label per slot, the world box LINE_STRIP, frame `arena`), its rate
//! (every 0.5 s simulated), and passes a received array through PyPI
//! `rosbags`' Jazzy decoder (`support`). Bounded in time; the child is
//! killed at the end, also when an assertion fails. Run inside
//! `launch_scripts/loopback.sh`.

/// What every process test shares (deadlines, loopback check): the
/// workspace's `tests/support`.
#[path = "../../../tests/support/mod.rs"]
mod e2e;

mod support;

mod node;

use std::time::{Duration, Instant};

use msgs::topics::{self, stream_qos};
use msgs::{Marker, MarkerArray};
use ros2_client::NodeOptions;
use support::{case, rosbags};

const ROBOTS: usize = 3;

fn check_layout(a: &MarkerArray) {
    let m = &a.markers;
    assert_eq!(m.len(), 1 + 2 * ROBOTS + 1, "{m:#?}");
    assert_eq!(m[0].action, Marker::DELETEALL);
    for x in m {
        assert_eq!(x.header.frame_id, "arena");
        assert_eq!(x.header.stamp, m[0].header.stamp);
    }
    for k in 0..ROBOTS {
        let cube = &m[1 + k];
        assert_eq!(
            (cube.kind, cube.ns.as_str(), cube.id),
            (Marker::CUBE, "robots", k as i32)
        );
        assert_eq!(cube.action, Marker::ADD);
        assert_eq!((cube.scale.x, cube.scale.y, cube.scale.z), (0.3, 0.4, 0.1));
        assert_eq!(cube.color.a, 1.0);
        let p = cube.pose.position;
        assert!(
            (0.0..25.0).contains(&p.x) && (0.0..25.0).contains(&p.y) && p.z > 0.0 && p.z < 1.0,
            "torso {k} at {p:?}"
        );
        let q = cube.pose.orientation;
        let norm = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
        assert!((norm - 1.0).abs() < 1e-9, "{q:?}");
        let label = &m[1 + ROBOTS + k];
        assert_eq!(
            (label.kind, label.ns.as_str(), label.id),
            (Marker::TEXT_VIEW_FACING, "labels", k as i32)
        );
        // Demo robots are the individuals 0..N on a grid.
        assert_eq!(label.text, k.to_string());
        assert!(label.pose.position.z > p.z);
        assert_eq!((label.pose.position.x, label.pose.position.y), (p.x, p.y));
    }
    assert_ne!(m[1].color, m[2].color, "one colour per slot");
    let world = m.last().expect("world box");
    assert_eq!(
        (world.kind, world.ns.as_str()),
        (Marker::LINE_STRIP, "world")
    );
    let corners: Vec<(f64, f64)> = world.points.iter().map(|p| (p.x, p.y)).collect();
    assert_eq!(
        corners,
        vec![
            (0.0, 0.0),
            (25.0, 0.0),
            (25.0, 25.0),
            (0.0, 25.0),
            (0.0, 0.0)
        ]
    );
}

#[test]
fn arena_markers_show_every_robot_and_the_world() {
    e2e::require_loopback_only();
    let domain = 80 + (std::process::id() % 40) as u16;
    let mut child = node::start(
        domain,
        &[
            "--demo-robots",
            &ROBOTS.to_string(),
            "--demo-seconds",
            "30",
            "--realtime",
        ],
    );

    let (_context, mut node) = node::client(
        domain,
        "markers_test",
        NodeOptions::new().start_parameter_services(false),
    );
    let sub = node_support::node::subscription::<MarkerArray>(
        &mut node,
        &topics::arena_markers(),
        &stream_qos(),
    )
    .expect("markers subscription");

    let deadline = Instant::now() + Duration::from_secs(20);
    let mut got: Vec<MarkerArray> = Vec::new();
    while got.len() < 3 {
        assert!(
            Instant::now() < deadline,
            "only {} marker arrays in 20 s",
            got.len()
        );
        assert!(
            child.0.try_wait().expect("wait").is_none(),
            "physics_node exited early"
        );
        match sub.take() {
            Ok(Some((a, _))) => got.push(a),
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => panic!("unreadable /arena/markers: {e:?}"),
        }
    }
    for a in &got {
        check_layout(a);
    }
    // Every 250 steps of 2 ms (the first, at step 1, may be missed).
    let stamps: Vec<u64> = got
        .iter()
        .map(|a| a.markers[0].header.stamp.nanos())
        .collect();
    for w in stamps.windows(2) {
        let d = w[1] - w[0];
        assert!(
            d == 500_000_000 || d == 498_000_000,
            "stamps {stamps:?}: markers every 0.5 s"
        );
    }
    // What the node sent, as rosbags decodes it.
    let answers = rosbags(&[case("visualization_msgs/msg/MarkerArray", &got[1])]);
    let texts: Vec<&str> = answers[0]["msg"]["markers"]
        .as_array()
        .expect("markers")
        .iter()
        .filter_map(|m| m["text"].as_str().filter(|t| !t.is_empty()))
        .collect();
    assert_eq!(texts, vec!["0", "1", "2"]);
}
