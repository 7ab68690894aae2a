//! The ROS 2 ecosystem end to end: physics_node, controller_node processes
//! and evolution_manager as separate processes over real DDS give the same
//! records as `spatial-ee run` for one seed and config, with every node's
//! log in OUT/logs/; `ecosystem.sh` stops every process it started on
//! SIGINT (Ctrl-C) and SIGTERM. Needs the release binaries
//! (launch_scripts/test.sh builds them) and runs inside the loopback-only
//! namespace that test.sh sets up.

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

#[path = "support/provenance.rs"]
mod provenance;
#[path = "support/records.rs"]
mod records;
mod support;

use support::{Proc, root};

fn bin_dir() -> PathBuf {
    support::bin_dir(&[
        "spatial-ee",
        "spatial-ee-bench",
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

/// `spatial-ee run CFG --out DIR SETS...`, which must succeed.
fn run_in_process(
    bins: &std::path::Path,
    cfg: &std::path::Path,
    out: &std::path::Path,
    sets: &[&str],
) {
    let mut cmd = Command::new(bins.join("spatial-ee"));
    cmd.args([
        "run",
        cfg.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let out = support::output(&mut cmd, Duration::from_secs(120), &[]);
    support::ok(&out, "spatial-ee run");
}

/// `ecosystem.sh CFG --out DIR --controllers 2 ARGS...` on its own domain,
/// which must succeed; its stderr and the tails of the node logs.
fn run_ecosystem(
    bins: &std::path::Path,
    cfg: &std::path::Path,
    out: &std::path::Path,
    args: &[&str],
    domain: u32,
) -> (String, String) {
    let logs = out.join("logs");
    let result = support::output(
        Command::new("bash")
            .arg(root().join("launch_scripts/ecosystem.sh"))
            .args([
                cfg.to_str().expect("utf-8"),
                "--out",
                out.to_str().expect("utf-8"),
                "--controllers",
                "2",
            ])
            .args(args)
            .env("SPATIAL_EE_BIN_DIR", bins)
            .env("ROS_DOMAIN_ID", domain.to_string()),
        Duration::from_secs(180),
        &[&logs],
    );
    let log_text = support::log_tails(std::slice::from_ref(&logs));
    support::ok(&result, &format!("ecosystem.sh\n{log_text}"));
    (
        String::from_utf8_lossy(&result.stderr).into_owned(),
        log_text,
    )
}

#[test]
fn dds_run_equals_the_in_process_run() {
    support::require_loopback_only();
    let bins = bin_dir();
    let dir = tmp("equal");
    let cfg = dir.join("short.yaml");
    std::fs::write(&cfg, SHORT).expect("config");
    let local = dir.join("local");
    run_in_process(&bins, &cfg, &local, &[]);
    let dds = dir.join("dds");
    let domain = 10 + std::process::id() % 100;
    let (stderr, log_text) = run_ecosystem(&bins, &cfg, &dds, &[], domain);

    // Every node's log is in OUT/logs/, the manager's also on stderr.
    let logs = dds.join("logs");
    for (f, line) in [
        ("physics.log", "window end"),
        ("controller_0.log", "controllers ready"),
        ("controller_1.log", "controllers ready"),
        ("evolution_manager.log", "generation done"),
    ] {
        let text = std::fs::read_to_string(logs.join(f)).unwrap_or_default();
        assert!(text.contains(line), "no `{line}` in {f}:\n{log_text}");
    }
    assert!(
        stderr.contains("generation done"),
        "the manager's progress on stderr"
    );
    records::assert_same_records(&local, &dds, &log_text);

    // With the one-step actuation delay (the physics node steps while the
    // controllers compute), at the paper's control rate: still the same.
    let delayed = [
        "window.actuation_delay_steps=1",
        "window.decimation=1",
        "generations=1",
    ];
    let local = dir.join("local-delayed");
    run_in_process(&bins, &cfg, &local, &delayed);
    let dds = dir.join("dds-delayed");
    let sets: Vec<&str> = delayed.iter().flat_map(|s| ["--set", s]).collect();
    let (_, log_text) = run_ecosystem(&bins, &cfg, &dds, &sets, domain);
    records::assert_same_records(&local, &dds, &log_text);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--lockstep per-robot`: every controller node on its own robot's topics
/// (no `/lockstep/*` traffic), with an open-loop slot hosted by a
/// controller process as well; the records equal the in-process run's.
#[test]
fn per_robot_lockstep_run_equals_the_in_process_run() {
    support::require_loopback_only();
    let bins = bin_dir();
    let dir = tmp("per-robot");
    let cfg = dir.join("short.yaml");
    std::fs::write(&cfg, SHORT).expect("config");
    let open_loop = "slots.open_loop=[2]";
    let local = dir.join("local");
    run_in_process(&bins, &cfg, &local, &[open_loop]);
    let dds = dir.join("dds");
    // Free of the other tests' domains (10-139 and the bench's 151-201).
    let domain = 202 + std::process::id() % 30;
    let (_, log_text) = run_ecosystem(
        &bins,
        &cfg,
        &dds,
        &["--lockstep", "per-robot", "--set", open_loop],
        domain,
    );
    let physics = std::fs::read_to_string(dds.join("logs/physics.log")).unwrap_or_default();
    assert!(
        physics.contains("lockstep=per-robot") && physics.contains("stale=0"),
        "physics ran another lockstep or had stale answers:\n{log_text}"
    );
    records::assert_same_records(&local, &dds, &log_text);
    let events = std::fs::read_to_string(dds.join("events.jsonl")).expect("events");
    assert!(
        events.contains(r#""kind":"slot_drivers","slots":[{"driver":"open_loop","id":"#),
        "the open-loop slot is not in the records:\n{events}"
    );
    // What made each run: the manager over the ecosystem in per-robot
    // lockstep, and `spatial-ee run`.
    use provenance::Expect;
    let start = record::Action::Start;
    let args = ["--lockstep", "per-robot"];
    provenance::check(&dds, &[Expect::ecosystem(start, "per-robot", true, &args)]);
    provenance::check(&local, &[Expect::in_process(start, true, &["run"])]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The authors' profile (configs/README.md): zones in a box, yaw 0, the
/// core-box position, the drop, reassignment, qpos-ordered inputs (which
/// the controller nodes decode with from the config file), the drop
/// evaluation in the physics node, the authors' loop and the last
/// generation a window alone: over DDS, batched and per robot, the records
/// equal the in-process run's.
#[test]
fn the_authors_profile_over_dds_equals_the_in_process_run() {
    support::require_loopback_only();
    let bins = bin_dir();
    let dir = tmp("profile");
    let cfg = dir.join("profile.yaml");
    std::fs::write(
        &cfg,
        "name: profile\nseed: 1\ngenerations: 4\npopulation: {initial: 8, min: 1, max: 60}\n\
         evaluation: {duration_s: 1.0}\nwindow: {duration_s: 1.0, bias: assigned_zone}\n\
         pairing: {method: zones, radius: 10}\n\
         zones: {count: 3, radius: 5.0, min_distance: 0.0, relocation: event}\n\
         energy: {enabled: true, initial: 12, depletion: 5, mating_cost: 5}\n\
         death: {method: energy}\ncompat: {profile: authors}\n",
    )
    .expect("config");
    let local = dir.join("local");
    run_in_process(&bins, &cfg, &local, &[]);
    // Matings and deaths, so that relocation, reassignment, offspring and
    // the authors' loop (survivors driving the bodies of the dead) all run.
    let matings = std::fs::read_to_string(local.join("matings.jsonl")).expect("matings");
    assert!(!matings.is_empty(), "the profile's test run mates");
    let rows = support::rows_without_wall(&local);
    assert!(
        rows.lines()
            .skip(1)
            .any(|r| r.split(',').nth(3) != Some("0")),
        "the profile's test run has deaths:\n{rows}"
    );
    // Free of the other tests' domains (10-139, 151-231).
    let domain = 140 + std::process::id() % 11;
    for (name, args) in [
        ("batched", &[][..]),
        ("per-robot", &["--lockstep", "per-robot"][..]),
    ] {
        let dds = dir.join(name);
        let (_, log_text) = run_ecosystem(&bins, &cfg, &dds, args, domain);
        records::assert_same_records(&local, &dds, &log_text);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// An external slot whose node never answers (here: none is started) is a
/// dead controller to the lockstep: the physics node warns that its
/// endpoints did not match, the first command times out and, with `hold`,
/// the slot keeps its targets; the run completes and `faults.jsonl` counts
/// the timeout.
#[test]
fn an_external_slot_nobody_answers_follows_the_timeout_rules() {
    support::require_loopback_only();
    let bins = bin_dir();
    let dir = tmp("external-silent");
    let cfg = dir.join("short.yaml");
    std::fs::write(&cfg, SHORT.replace("generations: 2", "generations: 1")).expect("config");
    let dds = dir.join("dds");
    // Free of the other tests' domains (10-139, 151-231).
    let domain = 1 + std::process::id() % 9;
    let (_, log_text) = run_ecosystem(
        &bins,
        &cfg,
        &dds,
        &[
            "--external-slot",
            "1",
            "--command-timeout-ms",
            "50",
            "--timeout-policy",
            "hold",
        ],
        domain,
    );
    let physics = std::fs::read_to_string(dds.join("logs/physics.log")).unwrap_or_default();
    for line in [
        "slot endpoints did not match",
        "no command in time: holding the last targets",
    ] {
        assert!(physics.contains(line), "no `{line}`:\n{log_text}");
    }
    let faults = std::fs::read_to_string(dds.join("faults.jsonl")).unwrap_or_default();
    assert!(
        faults.contains("\"timeouts\":1"),
        "faults.jsonl: {faults}\n{log_text}"
    );
    assert!(dds.join("summary.json").exists(), "{log_text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ecosystem_sh_on_sigint_and_sigterm_stops_every_process_it_started() {
    support::require_loopback_only();
    let bins = bin_dir();
    let dir = tmp("signals");
    let cfg = dir.join("long.yaml");
    std::fs::write(&cfg, SHORT.replace("generations: 2", "generations: 50")).expect("config");
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let out = dir.join(signal);
        // As from a terminal: SIGINT not ignored. (A shell starts its
        // background jobs with SIGINT ignored, and a script cannot trap a
        // signal ignored on entry; this test may itself run under one.)
        let mut eco = Proc::spawn_captured(
            Command::new("env")
                .args(["--default-signal=INT", "bash"])
                .arg(root().join("launch_scripts/ecosystem.sh"))
                .arg(&cfg)
                .arg("--out")
                .arg(&out)
                .args(["--controllers", "2"])
                .env("SPATIAL_EE_BIN_DIR", &bins)
                .env("ROS_DOMAIN_ID", (110 + std::process::id() % 30).to_string()),
            &[&out.join("logs")],
        );
        // Mid-run: generation 0 recorded, the nodes busy.
        let t0 = Instant::now();
        while std::fs::read_to_string(out.join("generations.csv")).map_or(0, |s| s.lines().count())
            < 2
        {
            assert!(
                t0.elapsed() < Duration::from_secs(120),
                "no generation\n{}",
                eco.report()
            );
            eco.assert_running();
            std::thread::sleep(Duration::from_millis(20));
        }
        let started: Vec<u32> = ["physics_node", "controller_node", "evolution_manager"]
            .iter()
            .flat_map(|n| support::descendants_named(eco.id(), n))
            .map(|(p, _)| p)
            .collect();
        assert_eq!(started.len(), 4, "physics, 2 controllers, manager");
        let sent = Instant::now();
        eco.signal(signal);
        let result = eco.output(Duration::from_secs(30));
        let took = sent.elapsed();
        assert_eq!(
            result.status.code(),
            Some(code),
            "SIG{signal}: {}",
            String::from_utf8_lossy(&result.stderr)
        );
        let t0 = Instant::now();
        let mut left: Vec<u32> = started.clone();
        while !left.is_empty() && t0.elapsed() < Duration::from_secs(10) {
            left.retain(|&p| support::alive(p));
            std::thread::sleep(Duration::from_millis(50));
        }
        assert!(left.is_empty(), "SIG{signal}: still running: {left:?}");
        assert!(
            took < Duration::from_secs(10),
            "SIG{signal}: stopping took {took:?}"
        );
        assert!(
            !out.join("summary.json").exists(),
            "SIG{signal}: the run was interrupted"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_dds_runs_the_same_window_over_dds_as_in_process() {
    support::require_loopback_only();
    // Its DDS domains: 150 + pid % 40 + decimation (1, 10), + 2 per robot,
    // 155 + pid % 40 delayed.
    let bins = bin_dir();
    let out = support::output(
        Command::new(bins.join("spatial-ee-bench"))
            .args(["dds", "--robots", "3", "--window-s", "0.5"])
            .arg("--bin-dir")
            .arg(&bins),
        Duration::from_secs(300),
        &[],
    );
    support::ok(&out, "spatial-ee-bench dds");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    // The subnet arms: the same records over three simulated hosts, clean
    // and lossy, as on loopback; ratios printed, not judged.
    assert_eq!(v["subnet"]["identical_records"], true, "{v}");
    for arm in ["ratio_subnet_to_loopback", "ratio_lossy_subnet_to_loopback"] {
        assert!(
            v["subnet"][arm]
                .as_f64()
                .is_some_and(|x| x.is_finite() && x > 0.0),
            "subnet.{arm} in {v}"
        );
    }
    for d in [
        "decimation_1",
        "decimation_1_delayed",
        "decimation_10",
        "per_robot_decimation_1",
        "per_robot_decimation_10",
    ] {
        assert_eq!(
            v[d]["identical_end_poses"], true,
            "{d}: the DDS window ends where the in-process one does: {v}"
        );
        for arm in ["dds_robot_steps_per_s", "inprocess_robot_steps_per_s"] {
            assert!(
                v[d][arm].as_f64().is_some_and(|x| x.is_finite() && x > 0.0),
                "{d}.{arm} in {v}"
            );
        }
        assert!(
            v[format!("ratio_{d}")].as_f64().is_some_and(|x| x > 0.0),
            "ratio_{d} in {v}"
        );
    }
}

#[test]
fn bench_ecosystem_runs_the_same_generations_over_dds_as_in_process() {
    support::require_loopback_only();
    // Its DDS domains: 140 + pid % 10 + round.
    let bins = bin_dir();
    let out = support::output(
        Command::new(bins.join("spatial-ee-bench"))
            .args(["ecosystem", "--robots", "4"])
            .args(["--window-s", "0.3", "--eval-s", "0.3"])
            .args(["--actuation-delay-steps", "1"])
            .arg("--bin-dir")
            .arg(&bins),
        Duration::from_secs(120),
        &[],
    );
    support::ok(&out, "spatial-ee-bench ecosystem");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["identical_records"], true, "{v}");
    for key in ["generation_ratio", "generation_0_ratio"] {
        assert!(
            v[key].as_f64().is_some_and(|x| x.is_finite() && x > 0.0),
            "{key} in {v}"
        );
    }
}
