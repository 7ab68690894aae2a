//! Faults in the ecosystem: a controller process killed mid-run is
//! survived (its robots time out and hold their targets, the manager logs
//! it, the run completes, every finished generation stays readable), and a
//! restarted process rejoins; a held slot's joints go to its last targets.
//! Through `ecosystem.sh` at its defaults: a killed controller is named and
//! restarted and the run completes; a dead physics_node (or a controller
//! with restarts used up) is named with its log and every node stops. Real
//! processes over DDS, inside the loopback-only namespace of
//! launch_scripts/test.sh, bounded in time.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod support;

use support::Proc;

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
    // One deadline for the whole run.
    let left = || deadline.saturating_duration_since(Instant::now());
    // Generations 0 and 1 done: kill controller process 1 (slots 1, 3, 5).
    support::wait_rows(&out, 2, &mut manager, left());
    let killed_at = support::generation_rows(&out);
    c1.kill();
    // Two more generations without it.
    support::wait_rows(&out, killed_at + 2, &mut manager, left());
    let restarted_at = support::generation_rows(&out);
    let _c1 = controller(1, "c1-restarted.log");
    let status = manager.wait(left());
    let log = std::fs::read_to_string(dir.join("manager.log")).unwrap_or_default();
    assert!(status.success(), "manager failed:\n{log}");
    let summary = std::fs::read_to_string(out.join("summary.json")).expect("summary");
    assert!(summary.contains("\"completed\""), "{summary}");
    assert_eq!(
        support::generation_rows(&out),
        9,
        "generations 0..=8 recorded"
    );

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

/// Programs ecosystem.sh starts for a run without a recorder.
/// A run of `generations` through `ecosystem.sh` with 2 controller
/// processes and `extra` flags, its stdout and stderr captured.
fn ecosystem(
    name: &str,
    generations: u32,
    domain: u32,
    extra: &[&str],
) -> (std::path::PathBuf, Proc) {
    let bins = support::bin_dir(&support::ECOSYSTEM_NODES);
    let dir = support::tmp("faults", name);
    let cfg = dir.join("eco.yaml");
    std::fs::write(
        &cfg,
        format!(
            "name: eco-faults\nseed: 9\ngenerations: {generations}\npopulation: {{initial: 6, min: 2, max: 60}}\n\
             evaluation: {{duration_s: 0.3}}\nwindow: {{duration_s: 1.5, decimation: 5}}\ndeath: {{method: fitness}}\n"
        ),
    )
    .expect("config");
    let out = dir.join("run");
    let proc = Proc::spawn_captured(
        Command::new("bash")
            .arg(support::root().join("launch_scripts/ecosystem.sh"))
            .arg(&cfg)
            .arg("--out")
            .arg(&out)
            .args(["--controllers", "2"])
            .args(extra)
            .env("SPATIAL_EE_BIN_DIR", &bins)
            .env(
                "ROS_DOMAIN_ID",
                (domain + std::process::id() % 20).to_string(),
            ),
        &[&out.join("logs")],
    );
    (out, proc)
}

#[test]
fn ecosystem_sh_stops_everything_when_physics_node_dies_and_names_it() {
    support::require_loopback_only();
    let (out, mut eco) = ecosystem("physics-dies", 30, 0, &[]);
    support::wait_rows(&out, 2, &mut eco, Duration::from_secs(120));
    let running = support::ecosystem_nodes(&eco);
    assert_eq!(
        running.len(),
        4,
        "physics, 2 controllers, manager: {running:?}"
    );
    let physics = support::descendants_named(eco.id(), "physics_node")[0].0;
    let killed = Instant::now();
    support::signal(&[physics], "KILL");
    let result = eco.output(Duration::from_secs(60));
    let took = killed.elapsed();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        !result.status.success(),
        "exit status {}: {stderr}",
        result.status
    );
    assert!(
        stderr.contains(&format!("physics_node (pid {physics}) died"))
            && stderr.contains("logs/physics.log")
            && stderr.contains("stopping the others"),
        "the dead node and its log are named:\n{stderr}"
    );
    let pids: Vec<u32> = running.iter().map(|(p, _)| *p).collect();
    assert_eq!(
        support::all_gone(&pids, Duration::from_secs(10)),
        Vec::<u32>::new(),
        "left running"
    );
    // The manager's liveness check or the script's watch; not an hour.
    assert!(
        took < Duration::from_secs(20),
        "ecosystem.sh took {took:?} to stop"
    );
    assert!(support::generation_rows(&out) < 31, "the run did not go on");
}

#[test]
fn ecosystem_sh_at_defaults_restarts_a_killed_controller_and_the_run_completes() {
    support::require_loopback_only();
    let (out, mut eco) = ecosystem("controller-restarted", 5, 20, &[]);
    support::wait_rows(&out, 2, &mut eco, Duration::from_secs(120));
    let (victim, _) = support::descendants_named(eco.id(), "controller_node")
        .into_iter()
        .find(|(_, args)| args.windows(2).any(|w| w[0] == "--process" && w[1] == "1"))
        .expect("controller process 1");
    support::signal(&[victim], "KILL");
    let result = eco.output(Duration::from_secs(300));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        result.status.success(),
        "exit status {}: {stderr}",
        result.status
    );
    assert!(
        stderr.contains(&format!("controller_node 1 (pid {victim}) died"))
            && stderr.contains("logs/controller_1.log")
            && stderr.contains("restarting it (restart 1 of 3"),
        "the dead controller is named, with its log, and restarted:\n{stderr}"
    );
    assert_eq!(
        support::generation_rows(&out),
        6,
        "generations 0..=5 recorded"
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).expect("summary");
    assert!(summary.contains("\"completed\""), "{summary}");
    // The restarted process joined the last window: no late commands there.
    let log = std::fs::read_to_string(out.join("logs/evolution_manager.log")).unwrap_or_default();
    assert!(
        !log.lines()
            .any(|l| l.contains("late or malformed commands") && l.contains("generation=5")),
        "the restarted process did not rejoin:\n{log}"
    );
    // Its log holds both processes' lines (appended, not overwritten).
    let c1 = std::fs::read_to_string(out.join("logs/controller_1.log")).unwrap_or_default();
    let starts = c1
        .lines()
        .filter(|l| l.contains("starting") && l.contains("process=1"))
        .count();
    assert!(starts >= 2, "two starts in controller_1.log:\n{c1}");
}

#[test]
fn ecosystem_sh_without_restarts_stops_when_a_controller_dies() {
    support::require_loopback_only();
    let (out, mut eco) = ecosystem("controller-fatal", 30, 40, &["--controller-restarts", "0"]);
    support::wait_rows(&out, 2, &mut eco, Duration::from_secs(120));
    let running = support::ecosystem_nodes(&eco);
    let (victim, _) = support::descendants_named(eco.id(), "controller_node")[0].clone();
    support::signal(&[victim], "KILL");
    let result = eco.output(Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        !result.status.success(),
        "exit status {}: {stderr}",
        result.status
    );
    assert!(
        stderr.contains(&format!("(pid {victim}) died")) && stderr.contains("restart(s) used up"),
        "{stderr}"
    );
    let pids: Vec<u32> = running.iter().map(|(p, _)| *p).collect();
    assert_eq!(
        support::all_gone(&pids, Duration::from_secs(10)),
        Vec::<u32>::new(),
        "left running"
    );
}

/// The messages of `topic` in the bag at `dir`: (log time ns, CDR bytes).
fn bag_messages(dir: &std::path::Path, topic: &str) -> Vec<(u64, Vec<u8>)> {
    let bag = bag::Bag::open(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let Some(t) = bag.topic(topic) else {
        return Vec::new();
    };
    let mut out: Vec<(u64, Vec<u8>)> = bag
        .messages()
        .map(|m| m.expect("a readable message"))
        .filter(|m| m.topic == t)
        .map(|m| (m.log_time, m.data))
        .collect();
    out.sort_by_key(|m| m.0);
    out
}

#[test]
fn a_held_slot_holds_its_last_targets() {
    support::require_loopback_only();
    let bins = support::bin_dir(&[
        "physics_node",
        "controller_node",
        "evolution_manager",
        "bag_recorder",
    ]);
    let dir = support::tmp("faults", "held");
    let cfg = dir.join("held.yaml");
    // One long window at full control rate: the kill lands early in it.
    std::fs::write(
        &cfg,
        "name: held\nseed: 5\ngenerations: 1\npopulation: {initial: 6, min: 2, max: 60}\n\
         evaluation: {duration_s: 0.3}\nwindow: {duration_s: 6.0, decimation: 1}\ndeath: {method: fitness}\n",
    )
    .expect("config");
    let out = dir.join("run");
    let bag = dir.join("bag");
    // Domains: 0..60 and 130..150 the ecosystem.sh tests, 60..110 the first.
    let domain = (110 + std::process::id() % 20).to_string();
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
    let mut recorder = node(
        "bag_recorder",
        "recorder.log",
        &[
            "--out",
            bag.to_str().expect("utf-8"),
            "--robots",
            "1",
            "--flush-every-s",
            "0.1",
        ],
    );
    let physics_log = dir.join("physics.log");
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
    let _c0 = node(
        "controller_node",
        "c0.log",
        &["--config", &c, "--process", "0", "--processes", "2"],
    );
    let mut c1 = node(
        "controller_node",
        "c1.log",
        &["--config", &c, "--process", "1", "--processes", "2"],
    );
    let mut manager = node(
        "evolution_manager",
        "manager.log",
        &[
            &c,
            "--out",
            out.to_str().expect("utf-8"),
            "--processes",
            "2",
        ],
    );
    // Kill controller process 1 (slots 1, 3, 5) early in the window, by
    // simulated time, whatever the machine's speed: once the bag (flushed
    // every 0.1 s) holds 200 of slot 1's commands, 0.4 s of the 6 s.
    let t0 = Instant::now();
    while support::bag_metadata_count(&bag, Some("/robot_1/joint_commands")).unwrap_or(0) < 200 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "slot 1 was not commanded 200 times\n{}",
            manager.report()
        );
        manager.assert_running();
        std::thread::sleep(Duration::from_millis(10));
    }
    c1.kill();
    let status = manager.wait(Duration::from_secs(120));
    assert!(status.success(), "manager failed\n{}", manager.report());
    recorder.signal("TERM");
    let status = recorder.wait(Duration::from_secs(20));
    assert!(status.success(), "recorder failed\n{}", recorder.report());

    let commands: Vec<(u64, Vec<f64>)> = bag_messages(&bag, "/robot_1/joint_commands")
        .into_iter()
        .map(|(t, b)| {
            let m: msgs::Float64MultiArray = bag_recorder::types::decode(&b).expect("command");
            (t, m.data)
        })
        .collect();
    let states: Vec<(u64, u64, Vec<f64>)> = bag_messages(&bag, "/robot_1/joint_states")
        .into_iter()
        .map(|(t, b)| {
            let m: msgs::JointState = bag_recorder::types::decode(&b).expect("state");
            (t, m.header.stamp.nanos(), m.position)
        })
        .collect();
    let (killed_at, last) = commands.last().cloned().expect("slot 1 was commanded");
    assert!(
        commands.len() > 100,
        "{} commands before the kill",
        commands.len()
    );
    // The states of the window after its last command.
    let held: Vec<&(u64, u64, Vec<f64>)> = states.iter().filter(|s| s.0 > killed_at).collect();
    let first = held.first().expect("states after the kill").1;
    let span_s = (held.last().expect("states").1 - first) as f64 / 1e9;
    assert!(
        span_s > 3.0,
        "the kill did not land in the window's middle: {span_s} s held"
    );
    // What the physics holds, within its actuators' range.
    let limit = std::f64::consts::FRAC_PI_2;
    let target: Vec<f64> = last.iter().map(|v| v.clamp(-limit, limit)).collect();
    // The servos are weak (kp = 1 against the body's weight), so the
    // joints creep toward what they hold: the mean distance to the last
    // targets shrinks over the held seconds and never grows, while that to
    // any other targets (here: zero, a reset) would not.
    let off = |q: &[f64], t: &[f64]| q.iter().zip(t).map(|(a, b)| (a - b).abs()).sum::<f64>() / 8.0;
    let zero = [0.0; 8];
    let start = off(&held[0].2, &target);
    let end = off(&held[held.len() - 1].2, &target);
    let worst = held.iter().map(|s| off(&s.2, &target)).fold(0.0, f64::max);
    let (zero_start, zero_end) = (off(&held[0].2, &zero), off(&held[held.len() - 1].2, &zero));
    eprintln!(
        "held {span_s:.2} s: off the last targets {start:.3} -> {end:.3} (worst {worst:.3}), off zero {zero_start:.3} -> {zero_end:.3}"
    );
    assert!(
        end < start - 0.05 && worst < start + 0.02,
        "the held slot does not approach its last targets {target:.3?}: {start:.3} -> {end:.3}, worst {worst:.3}"
    );
    // And it holds those targets, not a reset: the joints do not approach
    // zero meanwhile, and end nearer the targets than zero (told apart
    // only when the targets are not near zero themselves).
    let apart = off(&target, &zero);
    if apart > 0.2 {
        assert!(
            zero_end > zero_start - 0.02 && end < zero_end,
            "the held slot approaches zero (a reset), not its last targets {target:.3?} ({apart:.3} \
             from zero): off zero {zero_start:.3} -> {zero_end:.3}, off the targets {end:.3}"
        );
    } else {
        eprintln!("the last targets are {apart:.3} from zero: a hold and a reset look alike");
    }
    let log = std::fs::read_to_string(&physics_log).unwrap_or_default();
    assert!(
        log.contains("holding the last targets"),
        "the physics node logs the hold:\n{log}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ecosystem_sh_passes_the_reply_timeout_and_names_a_failed_manager() {
    support::require_loopback_only();
    let (out, eco) = ecosystem("reply-timeout", 30, 130, &["--reply-timeout-s", "0"]);
    let result = eco.output(Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(!result.status.success(), "{stderr}");
    assert!(
        stderr.contains("--reply-timeout-s = 0 is not allowed")
            && stderr.contains("evolution_manager (pid ")
            && stderr.contains("logs/evolution_manager.log"),
        "the manager refuses the value and ecosystem.sh names it:\n{stderr}"
    );
    assert_eq!(support::generation_rows(&out), 0, "no generation ran");
}
