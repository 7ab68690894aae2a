//! The ROS 2 ecosystem end to end: physics_node, controller_node processes
//! and evolution_manager as separate processes over real DDS give the same
//! records as `spatial-ee run` for one seed and config. Needs the release
//! binaries (launch_scripts/test.sh builds them) and runs inside the
//! loopback-only namespace that test.sh sets up.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

mod support;

use support::root;

fn bin_dir() -> PathBuf {
    support::bin_dir(&[
        "spatial-ee",
        "physics_node",
        "controller_node",
        "evolution_manager",
    ])
}

fn tmp(name: &str) -> PathBuf {
    support::tmp("eco", name)
}

/// A short experiment with zones, a bias and energy, so that every part of
/// the window (bias vectors, heading frame, zone pairing) is exercised.
const SHORT: &str = "name: eco\nseed: 11\ngenerations: 2\npopulation: {initial: 6, min: 2, max: 60}\n\
    evaluation: {duration_s: 0.5}\nwindow: {duration_s: 0.6, bias: nearest_neighbor, decimation: 2}\n\
    pairing: {method: proximity, radius: 30}\nreproduction: {spawn_radius: 2}\n\
    energy: {enabled: true}\ndeath: {method: fitness}\n";

fn rows_without_wall(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("generations.csv"))
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn dds_run_equals_the_in_process_run() {
    support::require_loopback_only();
    let bins = bin_dir();
    let dir = tmp("equal");
    let cfg = dir.join("short.yaml");
    std::fs::write(&cfg, SHORT).expect("config");
    let local = dir.join("local");
    let out = support::output(
        Command::new(bins.join("spatial-ee")).args([
            "run",
            cfg.to_str().expect("utf-8"),
            "--out",
            local.to_str().expect("utf-8"),
        ]),
        Duration::from_secs(120),
        &[],
    );
    support::ok(&out, "spatial-ee run");

    let dds = dir.join("dds");
    let domain = 10 + std::process::id() % 100;
    let logs = dds.join("logs");
    let out = support::output(
        Command::new("bash")
            .arg(root().join("launch_scripts/ecosystem.sh"))
            .args([
                cfg.to_str().expect("utf-8"),
                "--out",
                dds.to_str().expect("utf-8"),
                "--controllers",
                "2",
            ])
            .env("SPATIAL_EE_BIN_DIR", &bins)
            .env("ROS_DOMAIN_ID", domain.to_string()),
        Duration::from_secs(180),
        &[&logs],
    );
    let logs = support::log_tails(&[logs]);
    support::ok(&out, &format!("ecosystem.sh\n{logs}"));

    assert_eq!(
        rows_without_wall(&local),
        rows_without_wall(&dds),
        "generations.csv differs\n{logs}"
    );
    for f in [
        "genomes.jsonl",
        "matings.jsonl",
        "trajectories.jsonl",
        "events.jsonl",
    ] {
        let a = std::fs::read(local.join(f)).expect("local record");
        let b = std::fs::read(dds.join(f)).expect("dds record");
        assert!(a == b, "{f} differs between the in-process and the DDS run");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
