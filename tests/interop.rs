//! Interoperability with an independent DDS: a Python peer on PyPI's
//! `cyclonedds` (the Cyclone DDS that rmw_cyclonedds uses) echoes
//! /robot_0/joint_states and /clock from a running physics_node, sends a
//! std_msgs/Float64MultiArray command that the node applies, and lists the
//! node names of the ROS graph: what `ros2 topic echo`, `ros2 topic pub` and
//! `ros2 node list` see under rmw_cyclonedds. Runs inside the loopback-only
//! namespace of launch_scripts/test.sh, bounded in time.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod support;

use support::root;

#[test]
fn cyclonedds_peer_talks_to_the_physics_node() {
    let bins = std::env::var_os("SPATIAL_EE_BIN_DIR")
        .map_or_else(|| root().join("target/release"), PathBuf::from);
    let physics = bins.join("physics_node");
    assert!(
        physics.exists(),
        "{} missing: run launch_scripts/test.sh",
        physics.display()
    );
    let python = root().join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} missing: run launch_scripts/setup.sh",
        python.display()
    );
    let domain = (120 + std::process::id() % 100).to_string();

    let mut node = Command::new(&physics)
        .args([
            "--config",
            root()
                .join("configs/quickstart.yaml")
                .to_str()
                .expect("utf-8"),
        ])
        .args(["--demo-robots", "2", "--demo-seconds", "60", "--realtime"])
        .env("ROS_DOMAIN_ID", &domain)
        .env("ROS_LOCALHOST_ONLY", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start physics_node");
    let started = Instant::now();
    let peer = Command::new(&python)
        .arg(root().join("tests/interop/cyclonedds_peer.py"))
        .args(["--domain", &domain, "--timeout", "40"])
        .output()
        .expect("run the python peer");
    let still_running = node.try_wait().expect("wait").is_none();
    let _ = node.kill();
    let node_out = node.wait_with_output().expect("reap physics_node");
    let stdout = String::from_utf8_lossy(&peer.stdout);
    assert!(
        peer.status.success(),
        "python peer failed after {:?}:\n{stdout}\n{}\nphysics_node:\n{}",
        started.elapsed(),
        String::from_utf8_lossy(&peer.stderr),
        String::from_utf8_lossy(&node_out.stderr)
    );
    assert!(
        still_running,
        "physics_node died during the test (a malformed command must not crash it)"
    );
    for line in [
        "joint_states:",
        "clock:",
        "command applied:",
        "nodes:",
        "ok",
    ] {
        assert!(stdout.contains(line), "missing `{line}` in:\n{stdout}");
    }
    assert!(started.elapsed() < Duration::from_secs(90));
}
