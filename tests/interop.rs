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
    let said = |prefix: &str| {
        stdout
            .lines()
            .find_map(|l| l.strip_prefix(prefix))
            .unwrap_or_else(|| panic!("missing `{prefix}` in:\n{stdout}"))
            .trim()
            .to_owned()
    };
    assert_eq!(said("cyclonedds config:"), "loopback-only");
    // The joint names, all eight in the arena's order, as Cyclone decoded
    // them from the node's sensor_msgs/JointState.
    let names = said("joint_states:");
    let names = names.split(" at t=").next().expect("names");
    let want: Vec<String> = arena::JOINT_NAMES
        .iter()
        .map(|n| format!("'{n}'"))
        .collect();
    assert_eq!(names, format!("[{}]", want.join(", ")), "{stdout}");
    // /clock advanced over the peer's 0.3 s wait (the demo runs in real
    // time: simulated time moves with the wall clock, never faster).
    let clock = said("clock:");
    let ts: Vec<f64> = clock
        .split(" s")
        .filter_map(|t| t.trim_start_matches(" ->").trim().parse().ok())
        .collect();
    assert!(
        ts.len() == 2 && ts[1] - ts[0] >= 0.25 && ts[1] - ts[0] <= 0.3 + 15.0,
        "/clock {clock}"
    );
    // The command moved robot 0's spine toward 0.6; robot 1 stayed.
    let applied = said("command applied:");
    let spines: Vec<f64> = applied
        .split(", ")
        .filter_map(|p| p.rsplit(" = ").next()?.parse().ok())
        .collect();
    assert!(
        spines.len() == 2 && spines[0] >= 0.18 && spines[1].abs() < 0.1,
        "{applied}"
    );
    assert!(said("nodes:").contains("'/physics'"), "{stdout}");
    assert!(stdout.lines().any(|l| l == "ok"), "{stdout}");
    // The malformed command before it was dropped and logged, not applied.
    let log = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        log.contains("command dropped: command has 7 values, expected 8"),
        "physics_node log:\n{log}"
    );
    assert!(started.elapsed() < Duration::from_secs(90));
    let _ = std::fs::remove_dir_all(&dir);
}
