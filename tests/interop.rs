//! Interoperability with an independent DDS: a Python peer on PyPI's
//! `cyclonedds` (the Cyclone DDS that rmw_cyclonedds uses) echoes
//! /robot_0/joint_states and /clock from a running physics_node, sends a
//! std_msgs/Float64MultiArray command that the node applies, and lists the
//! node names of the ROS graph: what `ros2 topic echo`, `ros2 topic pub` and
//! `ros2 node list` see under rmw_cyclonedds. Runs inside the loopback-only
//! namespace of launch_scripts/test.sh, bounded in time.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod support;

use support::{Proc, root};

#[test]
fn cyclonedds_peer_talks_to_the_physics_node() {
    support::require_loopback_only();
    let physics = support::bin_dir(&["physics_node"]).join("physics_node");
    let python = root().join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} missing: run launch_scripts/setup.sh",
        python.display()
    );
    let domain = (120 + std::process::id() % 100).to_string();
    let dir = support::tmp("interop", "peer");
    let log = dir.join("physics.log");

    let mut node = Proc::spawn(
        Command::new(&physics)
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
            .stderr(std::fs::File::create(&log).expect("log")),
        &[&log],
    );
    let started = Instant::now();
    let peer = support::output(
        Command::new(&python)
            .arg(root().join("tests/interop/cyclonedds_peer.py"))
            .args(["--domain", &domain, "--timeout", "40"])
            // The peer's own loopback-only Cyclone config, not the caller's.
            .env_remove("CYCLONEDDS_URI"),
        Duration::from_secs(60),
        &[&log],
    );
    let still_running = node.exited().is_none();
    node.kill();
    let stdout = String::from_utf8_lossy(&peer.stdout);
    assert!(
        peer.status.success(),
        "python peer failed after {:?}:\n{stdout}\n{}\n{}",
        started.elapsed(),
        String::from_utf8_lossy(&peer.stderr),
        node.report()
    );
    assert!(
        still_running,
        "physics_node died during the test (a malformed command must not crash it)"
    );
    for line in [
        "cyclonedds config: loopback-only",
        "joint_states:",
        "clock:",
        "command applied:",
        "nodes:",
        "ok",
    ] {
        assert!(stdout.contains(line), "missing `{line}` in:\n{stdout}");
    }
    assert!(started.elapsed() < Duration::from_secs(90));
    let _ = std::fs::remove_dir_all(&dir);
}
