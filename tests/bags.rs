//! Bags of a running ecosystem, end to end: `ecosystem.sh --record` writes
//! a rosbag2 (MCAP) bag that two independent readers (PyPI `rosbags` and
//! Foxglove's `mcap` with its ROS 2 decoder, `tests/interop/bag_check.py`)
//! open and decode; the run's pictures drawn from the bag alone equal the
//! run's own; replay republishes the bag so a second recorder stores the
//! same messages; a recorder killed mid-run leaves a bag that `spatial-ee
//! bag reindex` recovers. Real processes over DDS, inside the loopback-only
//! namespace of launch_scripts/test.sh, bounded in time.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

#[path = "support/provenance.rs"]
mod provenance;
mod support;

use support::{Proc, ok, root};

fn bins() -> PathBuf {
    support::bin_dir(&[
        "spatial-ee",
        "spatial-ee-bench",
        "physics_node",
        "controller_node",
        "evolution_manager",
        "bag_recorder",
    ])
}

fn tmp(name: &str) -> PathBuf {
    support::tmp("bags", name)
}

/// A DDS domain of its own per test (tests of one binary run in parallel):
/// `test` in 0..10.
fn domain(test: u32) -> String {
    (120 + (std::process::id() % 10) * 10 + test).to_string()
}

/// Zones (so the pictures have them), a bias, energy: every evolution topic
/// carries something.
const SHORT: &str = "name: bags\nseed: 21\ngenerations: 3\npopulation: {initial: 6, min: 2, max: 60}\n\
    evaluation: {duration_s: 0.4}\nwindow: {duration_s: 1.0, bias: nearest_zone, decimation: 2}\n\
    zones: {count: 2}\npairing: {method: proximity, radius: 30}\nreproduction: {spawn_radius: 2}\n\
    energy: {enabled: true}\ndeath: {method: fitness}\n";

/// `ecosystem.sh CONFIG --out OUT EXTRA...` run to its end (at most 180 s;
/// on timeout the panic shows the tails of OUT/logs/).
fn ecosystem(cfg: &Path, out: &Path, domain: &str, extra: &[&str]) -> Output {
    support::output(
        Command::new("bash")
            .arg(root().join("launch_scripts/ecosystem.sh"))
            .arg(cfg)
            .arg("--out")
            .arg(out)
            .args(extra)
            .env("SPATIAL_EE_BIN_DIR", bins())
            .env("ROS_DOMAIN_ID", domain),
        Duration::from_secs(180),
        &[&out.join("logs")],
    )
}

/// bag_check.py's JSON (it fails the test if either reader objects).
fn check(bag: &Path) -> Value {
    let python = root().join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} missing: run launch_scripts/setup.sh",
        python.display()
    );
    let out = support::output(
        Command::new(python)
            .arg(root().join("tests/interop/bag_check.py"))
            .arg(bag),
        Duration::from_secs(120),
        &[],
    );
    ok(&out, "bag_check.py");
    serde_json::from_slice(&out.stdout).expect("bag_check.py JSON")
}

fn count(report: &Value, topic: &str) -> u64 {
    report["topics"][topic]["count"].as_u64().unwrap_or(0)
}

fn spatial_ee(args: &[&str], domain: &str) -> Output {
    support::output(
        Command::new(bins().join("spatial-ee"))
            .args(args)
            .env("ROS_DOMAIN_ID", domain)
            .env("ROS_LOCALHOST_ONLY", "1"),
        Duration::from_secs(120),
        &[],
    )
}

fn recorder(args: &[&str], domain: &str, log: &Path) -> Proc {
    Proc::spawn(
        Command::new(bins().join("bag_recorder"))
            .args(args)
            .env("ROS_DOMAIN_ID", domain)
            .env("ROS_LOCALHOST_ONLY", "1")
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(log).expect("log")),
        &[log],
    )
}

/// Waits (bounded) for `path` to exist.
fn wait_for(path: &Path, limit: Duration) {
    let t0 = Instant::now();
    while !path.exists() {
        assert!(t0.elapsed() < limit, "{} did not appear", path.display());
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// SIGTERM, then a clean exit within 20 s.
fn terminate(child: &mut Proc) {
    child.signal("TERM");
    let status = child.wait(Duration::from_secs(20));
    assert!(
        status.success(),
        "bag_recorder exited with {status}\n{}",
        child.report()
    );
}

#[test]
fn a_recorded_run_reads_back_draws_its_pictures_and_replays() {
    support::require_loopback_only();
    let dir = tmp("record");
    let cfg = dir.join("short.yaml");
    std::fs::write(&cfg, SHORT).expect("config");
    let run = dir.join("run");
    let bag = dir.join("bag");
    let d = domain(0);
    let out = ecosystem(
        &cfg,
        &run,
        &d,
        &["--pictures", "--record", bag.to_str().expect("utf-8")],
    );
    ok(&out, "ecosystem.sh --record");

    // Both independent readers open and decode everything.
    let report = check(&bag);
    // 3 windows of 1 s at a control step of 2 x 2 ms: 250 control steps
    // each, and /clock once per control step plus the window's end time.
    let steps = 750;
    assert_eq!(count(&report, "/clock"), steps + 3, "{}", report["topics"]);
    for k in 0..6 {
        for kind in ["joint_states", "joint_commands"] {
            assert_eq!(
                count(&report, &format!("/robot_{k}/{kind}")),
                steps,
                "/robot_{k}/{kind}: every control step is in the bag"
            );
        }
    }
    for t in ["roster", "window_start", "window_end", "generation"] {
        assert_eq!(
            count(&report, &format!("/evolution/{t}")),
            3,
            "/evolution/{t}"
        );
    }
    assert!(count(&report, "/arena/poses") > 0 && count(&report, "/arena/markers") > 0);
    assert_eq!(
        report["topics"]["/evolution/roster"]["qos"][0], "reliable/transient_local/64",
        "offered QoS stored"
    );
    assert_eq!(
        report["topics"]["/robot_0/joint_states"]["type"],
        "sensor_msgs/msg/JointState"
    );
    let last = &report["last"]["/evolution/generation"];
    let csv = std::fs::read_to_string(run.join("generations.csv")).expect("csv");
    let last_row = csv.lines().last().expect("a row");
    assert_eq!(
        last_row.split(',').next(),
        Some(last["generation"].to_string().as_str()),
        "the bag's last generation is the run's"
    );
    assert_eq!(last["generation"], 3);
    assert_eq!(last["outcome"], "completed");
    assert_eq!(report["first"]["/robot_0/joint_states"]["name"][0], "neck");

    // The bag's metadata carries the recorder's provenance and the run's
    // (as the manager published it at the start: no session ended yet).
    let args = ["--lockstep", "batched"];
    let sessions = provenance::check(
        &run,
        &[provenance::Expect::ecosystem(
            record::Action::Start,
            "batched",
            true,
            &args,
        )],
    );
    let (by, in_bag) = bag_provenance(&bag);
    let mut at_start = sessions.clone();
    at_start.sessions[0].process.ended = None;
    assert_eq!(in_bag, Some(at_start), "the run's provenance in the bag");
    assert_eq!(by["program"], "bag_recorder", "{by}");
    assert_eq!(
        by["commit"],
        serde_json::json!(sessions.sessions[0].process.commit),
        "{by}"
    );
    assert_eq!(by["host"], record::host_name(), "{by}");
    assert!(by["ended"].is_string(), "a finished bag: {by}");
    assert!(
        by["command"][0]
            .as_str()
            .is_some_and(|c| c.ends_with("bag_recorder")),
        "{by}"
    );

    // The pictures from the bag alone are the run's pictures.
    let drawn = dir.join("drawn");
    let out = spatial_ee(
        &[
            "replay",
            bag.to_str().expect("utf-8"),
            "--render",
            drawn.to_str().expect("utf-8"),
        ],
        &d,
    );
    ok(&out, "spatial-ee replay --render");
    for g in 1..=3 {
        let name = format!("pictures/gen_{g:05}.svg");
        let a = std::fs::read(run.join(&name)).expect("run picture");
        let b = std::fs::read(drawn.join(&name)).expect("drawn picture");
        assert!(a == b, "{name} drawn from the bag differs from the run's");
    }

    // Replay: a second recorder sees the run again, message for message.
    let again = dir.join("again");
    let log = dir.join("again.log");
    let slots: Vec<String> = (0..6).map(|k| k.to_string()).collect();
    let mut rec = recorder(
        &[
            "--out",
            again.to_str().expect("utf-8"),
            "--robots",
            &slots.join(","),
        ],
        &d,
        &log,
    );
    wait_for(&again.join("metadata.yaml"), Duration::from_secs(10));
    // Barriers, not sleeps: replay starts once every topic has matched the
    // recorder; the recorder stops once it has stored what replay sent.
    let out = spatial_ee(
        &[
            "replay",
            bag.to_str().expect("utf-8"),
            "--delay-s",
            "0",
            "--wait-subscribers-s",
            "30",
        ],
        &d,
    );
    ok(&out, "spatial-ee replay");
    let replayed: Value = serde_json::from_slice(&out.stdout).expect("replay JSON");
    assert_eq!(replayed["published"], report["messages"], "{replayed}");
    assert_eq!(replayed["own_clock"], false);
    assert_eq!(
        replayed["unmatched_topics"],
        serde_json::json!([]),
        "every replayed topic had the recorder"
    );
    assert_eq!(
        replayed["unacknowledged_topics"],
        serde_json::json!([]),
        "the recorder acknowledged everything before replay exited"
    );
    let sent = replayed["published"].as_u64().expect("published");
    wait_stored(&mut rec, &again, sent);
    terminate(&mut rec);
    let second = check(&again);
    let log = std::fs::read_to_string(&log).unwrap_or_default();
    for (topic, v) in report["topics"].as_object().expect("topics") {
        assert_eq!(
            second["topics"][topic]["count"], v["count"],
            "{topic}: replayed and re-recorded count differs\n{log}"
        );
        assert_eq!(
            second["first"][topic], report["first"][topic],
            "{topic} first message"
        );
        assert_eq!(
            second["last"][topic], report["last"][topic],
            "{topic} last message"
        );
    }
    // At the recorded pace: /clock spans as long as in the run.
    let (run_span, replay_span) = (span(&report, "/clock"), span(&second, "/clock"));
    assert_pace(run_span, replay_span, 1.0);

    // --rate 4 --topics: only the chosen topics, all of them, 4x as fast.
    let fast = dir.join("fast");
    let log = dir.join("fast.log");
    let mut rec = recorder(
        &["--out", fast.to_str().expect("utf-8"), "--robots", "none"],
        &d,
        &log,
    );
    wait_for(&fast.join("metadata.yaml"), Duration::from_secs(10));
    let chosen = ["/clock", "/evolution/generation"];
    let out = spatial_ee(
        &[
            "replay",
            bag.to_str().expect("utf-8"),
            "--rate",
            "4",
            "--topics",
            &chosen.join(","),
            "--delay-s",
            "0",
            "--wait-subscribers-s",
            "30",
        ],
        &d,
    );
    ok(&out, "spatial-ee replay --rate 4 --topics");
    let replayed: Value = serde_json::from_slice(&out.stdout).expect("replay JSON");
    let sent: u64 = chosen.iter().map(|t| count(&report, t)).sum();
    assert_eq!(replayed["published"], sent, "{replayed}");
    assert_eq!(replayed["unacknowledged_topics"], serde_json::json!([]));
    wait_stored(&mut rec, &fast, sent);
    terminate(&mut rec);
    let third = check(&fast);
    for (topic, v) in third["topics"].as_object().expect("topics") {
        let want = if chosen.contains(&topic.as_str()) {
            count(&report, topic)
        } else {
            0
        };
        assert_eq!(v["count"], want, "{topic} after --topics {chosen:?}");
    }
    assert_pace(run_span, span(&third, "/clock"), 4.0);
}

/// Seconds from a topic's first to its last log time in a bag_check.py
/// report.
fn span(report: &Value, topic: &str) -> f64 {
    let t = &report["topics"][topic];
    let ns = |k: &str| {
        t[k].as_u64()
            .unwrap_or_else(|| panic!("{topic}: no {k} in {t}"))
    };
    (ns("last_ns") - ns("first_ns")) as f64 / 1e9
}

/// A replay at `rate` spans the run's span divided by `rate`: never less
/// (replay waits for each message's time), and not much more (a loaded
/// machine delays deliveries). The bounds tell rates apart: the upper one
/// stays below the span at half this rate's speed and the lower one above
/// the span at twice it (both a factor sqrt 2 from the expected span at
/// most), so a replay that ignored the rate fails at any rate but 1. The
/// run must span a measurable time: its 3 windows take 0.8-1.2 s of wall
/// time on these 2 cores (750 control steps of 6 robots over DDS, and the
/// generations between them), so more than 0.5 s.
fn assert_pace(run_s: f64, replay_s: f64, rate: f64) {
    let want = run_s / rate;
    let apart = std::f64::consts::SQRT_2;
    let (low, high) = (
        (want * 0.97 - 0.02).max(want / apart),
        (want * 1.25 + 0.1).min(want * apart),
    );
    assert!(
        run_s > 0.5 && (low..=high).contains(&replay_s),
        "replay at rate {rate} spans {replay_s:.3} s, outside [{low:.3}, {high:.3}]; the run spans \
         {run_s:.3} s, so about {want:.3} s"
    );
}

/// Waits (bounded) until the recorder writing `bag` has stored `sent`
/// messages (its metadata.yaml is rewritten at every flush, 1 s).
fn wait_stored(rec: &mut Proc, bag: &Path, sent: u64) {
    let stored = || support::bag_metadata_count(bag, None).unwrap_or(0);
    let t0 = Instant::now();
    while stored() < sent && t0.elapsed() < Duration::from_secs(20) {
        rec.assert_running();
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        stored() >= sent,
        "{} holds {} of the {sent} messages replay sent",
        bag.display(),
        stored()
    );
}

#[test]
fn zstd_chunks_and_chosen_robots() {
    support::require_loopback_only();
    let dir = tmp("zstd");
    let cfg = dir.join("short.yaml");
    std::fs::write(&cfg, SHORT).expect("config");
    let bag = dir.join("bag");
    let out = ecosystem(
        &cfg,
        &dir.join("run"),
        &domain(1),
        &[
            "--record",
            bag.to_str().expect("utf-8"),
            "--record-robots",
            "0,4",
            "--record-compression",
            "zstd",
        ],
    );
    ok(&out, "ecosystem.sh --record (zstd)");
    let report = check(&bag);
    assert_eq!(report["chunk_compression"], serde_json::json!(["zstd"]));
    let robots: Vec<&String> = report["topics"]
        .as_object()
        .expect("topics")
        .keys()
        .filter(|t| t.starts_with("/robot_"))
        .collect();
    assert_eq!(
        robots,
        [
            "/robot_0/joint_commands",
            "/robot_0/joint_states",
            "/robot_4/joint_commands",
            "/robot_4/joint_states"
        ]
    );
    for t in ["/robot_4/joint_states", "/robot_0/joint_commands"] {
        assert_eq!(count(&report, t), 750, "{t}: every control step");
    }
}

#[test]
fn a_killed_recorder_leaves_a_bag_that_reindex_recovers() {
    support::require_loopback_only();
    let dir = tmp("kill");
    let cfg = dir.join("long.yaml");
    std::fs::write(
        &cfg,
        SHORT
            .replace("generations: 3", "generations: 6")
            .replace("duration_s: 1.0", "duration_s: 2.0"),
    )
    .expect("config");
    let bag = dir.join("bag");
    let d = domain(2);
    let mut rec = recorder(
        &[
            "--out",
            bag.to_str().expect("utf-8"),
            "--flush-every-s",
            "0.25",
        ],
        &d,
        &dir.join("recorder.log"),
    );
    wait_for(&bag.join("metadata.yaml"), Duration::from_secs(10));
    // A witness records the same global topics to the end: what the killed
    // recorder should have stored.
    let witness = dir.join("witness");
    let mut wit = recorder(
        &[
            "--out",
            witness.to_str().expect("utf-8"),
            "--robots",
            "none",
        ],
        &d,
        &dir.join("witness.log"),
    );
    wait_for(&witness.join("metadata.yaml"), Duration::from_secs(10));
    let run = dir.join("run");
    let mut eco = Proc::spawn(
        Command::new("bash")
            .arg(root().join("launch_scripts/ecosystem.sh"))
            .arg(&cfg)
            .arg("--out")
            .arg(&run)
            .env("SPATIAL_EE_BIN_DIR", bins())
            .env("ROS_DOMAIN_ID", &d)
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
        &[&run.join("logs")],
    );
    // Kill the recorder (no chance to finish) once its bag holds two
    // generations' ends (its metadata.yaml is rewritten at every chunk
    // boundary).
    let t0 = Instant::now();
    let generations_in_bag =
        || support::bag_metadata_count(&bag, Some("/evolution/generation")).unwrap_or(0);
    while generations_in_bag() < 2 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the run did not get going\n{}",
            eco.report()
        );
        eco.assert_running();
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(100));
    let killed_at = now_ns();
    rec.kill();
    // What metadata.yaml said at the last chunk boundary before the kill.
    let stale_count =
        support::bag_metadata_count(&bag, None).expect("message_count in metadata.yaml");
    assert!(stale_count > 0, "chunks were closed before the kill");
    let status = eco.wait(Duration::from_secs(180));
    assert!(
        status.success(),
        "the run itself is not affected by the recorder's death\n{}",
        eco.report()
    );

    let info = spatial_ee(&["bag", "info", bag.to_str().expect("utf-8")], &d);
    assert!(
        !info.status.success(),
        "a cut bag does not open before reindex"
    );
    assert!(
        String::from_utf8_lossy(&info.stderr).contains("bag reindex"),
        "the error says what to do"
    );
    let out = spatial_ee(&["bag", "reindex", bag.to_str().expect("utf-8")], &d);
    ok(&out, "spatial-ee bag reindex");
    let reindexed: Value = serde_json::from_slice(&out.stdout).expect("reindex JSON");
    assert_eq!(reindexed["files"][0]["rewritten"], true, "{reindexed}");
    let report = check(&bag);
    let recovered = report["messages"].as_u64().expect("count");
    assert!(
        recovered >= stale_count,
        "recovered {recovered} messages, but {stale_count} were in closed chunks"
    );
    // The provenance in metadata.yaml survives the reindex: the killed
    // recorder's, which never ended, and the run's.
    let (by, run_provenance) = bag_provenance(&bag);
    assert_eq!(by["program"], "bag_recorder", "{by}");
    assert!(by["ended"].is_null(), "killed before its end: {by}");
    assert!(
        run_provenance.is_some_and(|p| p.sessions.len() == 1),
        "the run's provenance is in the reindexed bag"
    );
    // Two generations were complete before the kill; their ends are in.
    assert!(
        count(&report, "/evolution/generation") >= 2,
        "{}",
        report["topics"]
    );
    assert!(
        count(&report, "/evolution/generation") < 6,
        "the recorder died mid-run"
    );
    // It lost at most the last flush interval: every message the witness
    // stored that was published more than 0.25 s (the interval) before the
    // kill is in the recovered bag, bytes and stamp. A second 0.25 s allows
    // for a flush tick delayed on a loaded machine.
    terminate(&mut wit);
    let cutoff = killed_at - 500_000_000;
    let recovered: std::collections::HashSet<_> = global_messages(&bag).into_iter().collect();
    let before: Vec<_> = global_messages(&witness)
        .into_iter()
        .filter(|m| m.1 <= cutoff)
        .collect();
    assert!(
        before.len() > 100,
        "only {} messages before the kill",
        before.len()
    );
    let lost: Vec<_> = before.iter().filter(|m| !recovered.contains(*m)).collect();
    assert!(
        lost.is_empty(),
        "{} of {} messages published up to 0.5 s before the kill are not in the recovered bag, e.g. {} at {}",
        lost.len(),
        before.len(),
        lost[0].0,
        lost[0].1
    );
}

/// The provenance in `bag`'s metadata.yaml: the recorder's (JSON) and the
/// run's sessions.
fn bag_provenance(bag: &Path) -> (Value, Option<record::Provenance>) {
    let meta = bag::Metadata::read(bag).unwrap_or_else(|e| panic!("{}: {e}", bag.display()));
    let custom = meta.custom_data.unwrap_or_default();
    let recorder: Value = serde_json::from_str(
        custom
            .get("spatial_ee.recorder")
            .unwrap_or_else(|| panic!("no spatial_ee.recorder in custom_data: {custom:?}")),
    )
    .expect("the recorder's provenance is JSON");
    let run = custom
        .get("spatial_ee.run")
        .map(|t| serde_json::from_str(t).expect("the run's provenance is JSON"));
    (recorder, run)
}

fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .expect("clock after 1970")
        .as_nanos() as u64
}

/// (topic, publish time, bytes) of every message of a bag on a topic that
/// is not a robot's (those are subscribed when a roster names the slot, so
/// two recorders may start them at different messages).
fn global_messages(bag: &Path) -> Vec<(String, u64, Vec<u8>)> {
    let b = bag::Bag::open(bag).unwrap_or_else(|e| panic!("{}: {e}", bag.display()));
    b.messages()
        .map(|m| m.unwrap_or_else(|e| panic!("{}: {e}", bag.display())))
        .map(|m| (b.topics()[m.topic].name.clone(), m.publish_time, m.data))
        .filter(|m| !m.0.starts_with("/robot_"))
        .collect()
}

#[test]
fn bad_input_is_named_and_refused() {
    let dir = tmp("bad");
    let d = domain(3);
    let run = |args: &[&str]| {
        support::output(
            Command::new(bins().join("bag_recorder"))
                .args(args)
                .env("ROS_DOMAIN_ID", &d),
            Duration::from_secs(30),
            &[],
        )
    };
    let bag = dir.join("b");
    let b = bag.to_str().expect("utf-8");
    let out = run(&["--out", b, "--topics", "/clock,/nope", "--check"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("/nope") && err.contains("/robot_<k>/joint_states"),
        "{err}"
    );
    let out = run(&["--out", b, "--robots", "1,x", "--check"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("all, none"), "{err}");
    let out = run(&["--out", b, "--robot-topics", "legs", "--check"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("joint_states, direction, joint_commands"),
        "{err}"
    );
    std::fs::create_dir_all(&bag).expect("dir");
    std::fs::write(bag.join("precious.txt"), "x").expect("file");
    let out = run(&["--out", b, "--check"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("not empty"));
    assert!(bag.join("precious.txt").exists(), "nothing is written over");
    let out = spatial_ee(&["replay", b], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("metadata.yaml"),
        "{err}"
    );
    let out = spatial_ee(&["bag", "reindex", b], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("no .mcap"), "{err}");
    let cfg = dir.join("c.yaml");
    std::fs::write(&cfg, SHORT).expect("config");
    let out = ecosystem(&cfg, &dir.join("run"), &d, &["--record", b]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let fresh = dir.join("fresh-bag");
    let out = ecosystem(
        &cfg,
        &dir.join("run2"),
        &d,
        &[
            "--record",
            fresh.to_str().expect("utf-8"),
            "--record-robots",
            "1,x",
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.code() == Some(2) && err.contains("all, none"),
        "{err}"
    );
    assert!(!dir.join("run2").exists(), "nothing started or written");
}

#[test]
fn bench_record_prints_rates_sizes_and_losses() {
    // Domains 4..=9 of this test binary's block are the bench's.
    support::require_loopback_only();
    let out = support::output(
        Command::new(bins().join("spatial-ee-bench"))
            .args([
                "record",
                "--robots",
                "3",
                "--seconds",
                "0.5",
                "--domain-base",
                &domain(4),
            ])
            .arg("--bin-dir")
            .arg(bins()),
        Duration::from_secs(240),
        &[],
    );
    ok(&out, "spatial-ee-bench record");
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in [
        "messages_per_s",
        "bytes_per_robot_second",
        "bytes_per_robot_second_zstd",
        "max_messages_per_s",
    ] {
        assert!(
            v[key].as_f64().is_some_and(|x| x.is_finite() && x > 0.0),
            "{key} in {v}"
        );
    }
    for phase in ["full", "quickstart", "max"] {
        for c in ["plain", "zstd"] {
            let p = &v[phase][c];
            assert_eq!(
                p["lost"].as_u64(),
                Some(
                    p["published"]
                        .as_u64()
                        .unwrap_or(0)
                        .saturating_sub(p["stored"].as_u64().unwrap_or(0))
                ),
                "{phase}/{c}: {p}"
            );
        }
    }
    // 300 messages a second are far below what the recorder keeps up with.
    assert_eq!(v["lost_quickstart"], 0, "{v}");
    assert!(
        v["bytes_per_robot_second_zstd"].as_f64() < v["bytes_per_robot_second"].as_f64(),
        "zstd makes the bag smaller: {v}"
    );
}
