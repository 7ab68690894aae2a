//! Faults in the ecosystem: a controller process killed mid-run is
//! survived (its robots time out and hold their targets, the manager logs
//! it, the run completes, every finished generation stays readable), and a
//! restarted process rejoins. Real processes over DDS, inside the
//! loopback-only namespace of launch_scripts/test.sh, bounded in time.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod support;

use support::Proc;

fn rows(dir: &std::path::Path) -> usize {
    std::fs::read_to_string(dir.join("generations.csv"))
        .map_or(0, |s| s.lines().count().saturating_sub(1))
}

#[test]
fn a_killed_controller_is_survived_and_a_restarted_one_rejoins() {
    support::require_loopback_only();
    let bins = support::bin_dir(&["physics_node", "controller_node", "evolution_manager"]);
    let dir = support::tmp("faults", "run");
    let cfg = dir.join("faults.yaml");
    std::fs::write(
        &cfg,
        "name: faults\nseed: 5\ngenerations: 8\npopulation: {initial: 6, min: 2, max: 60}\n\
         evaluation: {duration_s: 0.3}\nwindow: {duration_s: 1.5, decimation: 5}\ndeath: {method: fitness}\n",
    )
    .expect("config");
    let out = dir.join("run");
    let domain = (60 + std::process::id() % 50).to_string();
    let c = cfg.to_str().expect("utf-8").to_string();
    let node = |bin: &str, log: &str, args: &[&str]| {
        let path = dir.join(log);
        Proc::spawn(
            Command::new(bins.join(bin))
                .args(args)
                .env("ROS_DOMAIN_ID", &domain)
                .env("ROS_LOCALHOST_ONLY", "1")
                .stdout(Stdio::null())
                .stderr(std::fs::File::create(&path).expect("log")),
            &[&path],
        )
    };
    let controller = |p: u32, log: &str| {
        node(
            "controller_node",
            log,
            &[
                "--config",
                &c,
                "--process",
                &p.to_string(),
                "--processes",
                "2",
            ],
        )
    };
    let _physics = node(
        "physics_node",
        "physics.log",
        &[
            "--config",
            &c,
            "--timeout-policy",
            "hold",
            "--command-timeout-ms",
            "300",
        ],
    );
    let _c0 = controller(0, "c0.log");
    let mut c1 = controller(1, "c1.log");
    let mut manager = node(
        "evolution_manager",
        "manager.log",
        &[
            &c,
            "--out",
            out.to_str().expect("utf-8"),
            "--processes",
            "2",
            "--ready-timeout-s",
            "2",
        ],
    );

    let deadline = Instant::now() + Duration::from_secs(240);
    let wait_rows = |n: usize, manager: &mut Proc| {
        while rows(&out) < n {
            assert!(
                Instant::now() < deadline,
                "stuck before generation {n}\n{}",
                manager.report()
            );
            manager.assert_running();
            std::thread::sleep(Duration::from_millis(20));
        }
    };
    // Generations 0 and 1 done: kill controller process 1 (slots 1, 3, 5).
    wait_rows(2, &mut manager);
    let killed_at = rows(&out);
    c1.kill();
    // Two more generations without it.
    wait_rows(killed_at + 2, &mut manager);
    let restarted_at = rows(&out);
    let _c1 = controller(1, "c1-restarted.log");
    let status = manager.wait(deadline.saturating_duration_since(Instant::now()));
    let log = std::fs::read_to_string(dir.join("manager.log")).unwrap_or_default();
    assert!(status.success(), "manager failed:\n{log}");
    let summary = std::fs::read_to_string(out.join("summary.json")).expect("summary");
    assert!(summary.contains("\"completed\""), "{summary}");
    assert_eq!(rows(&out), 9, "generations 0..=8 recorded");

    // The manager logged the late commands of the generations without the
    // process, and the last generations (after the restart) had none.
    let late: Vec<usize> = log
        .lines()
        .filter(|l| l.contains("late or malformed commands"))
        .filter_map(|l| {
            l.split("generation=")
                .nth(1)?
                .split_whitespace()
                .next()?
                .parse()
                .ok()
        })
        .collect();
    assert!(
        late.iter().any(|&g| g >= killed_at && g <= restarted_at),
        "no timeouts logged while process 1 was down (killed after {killed_at}, restarted after {restarted_at}): {late:?}\n{log}"
    );
    assert!(
        !late.contains(&8),
        "the restarted process did not rejoin: late in {late:?}\n{log}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
