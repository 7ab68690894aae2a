//! Fuzzing the nodes over DDS: during a short ecosystem run, a test peer
//! (`spatial-ee-bench forge --mode junk`, another process) sends every
//! topic any node subscribes to random bytes, truncated CDR and
//! well-formed CDR with absurd values (NaN, huge arrays, wrong slot and
//! value counts, negative stamps, stale window and request ids), at a high
//! rate on the lockstep topics and 20 Hz on each evolution topic, for a
//! few seconds. No node may crash, every node must count what it dropped
//! in its log, and the run's records must equal those of the undisturbed
//! in-process run. Real processes, inside the loopback-only namespace of
//! launch_scripts/test.sh, bounded in time.
//!
//! The peers print what they sent per topic and kind, which the tests
//! assert on (the faults bench starts the same peers for their cost in
//! wall time).
//!
//! A second peer (`--mode wrong-shape`) answers every request and window
//! first, with the right id and the wrong shape: the manager drops those
//! (as foreign, since the peer is not the run's physics node; the shape
//! checks of the physics node's own replies are unit tests of `msgs` and
//! the manager) and waits for the real answer. A third, the forger
//! (`--mode forged`), sends what only the run's manager and physics node
//! may, valid for the current or the next step of the protocol (rosters
//! with other genomes, window starts, requests, answers with other fitness
//! values, window ends with other poses, errors) and far-future ids: every
//! node takes those messages from the run's own participants alone
//! (msgs/README.md, "Who may publish what"), so they are dropped as
//! foreign, and valid commands of the current step, which the physics node
//! takes only from the participant hosting the slot's controller node.
//! Last, another run's bag is played into the live domain with
//! `spatial-ee replay`.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[path = "support/records.rs"]
mod records;
mod support;

const CONFIG: &str = "name: fuzz\nseed: 17\ngenerations: 20\npopulation: {initial: 6, min: 2, max: 60}\n\
    evaluation: {duration_s: 0.3}\nwindow: {duration_s: 1.5, decimation: 5}\ndeath: {method: fitness}\n";

/// What the junk peer sent to one topic: per kind of junk.
#[derive(Debug, Default, Clone, serde::Deserialize)]
struct Sent {
    random: u64,
    truncated: u64,
    absurd: u64,
}

impl Sent {
    fn total(&self) -> u64 {
        self.random + self.truncated + self.absurd
    }
}

/// `spatial-ee-bench forge --mode MODE` on `domain` (with `extra`
/// arguments) until `stop`: a participant that is not the run's, another
/// process (its doc comment lists what each mode sends). What it sent.
fn disturb<T: serde::de::DeserializeOwned>(
    mode: &str,
    extra: &[&str],
    domain: u16,
    stop: &AtomicBool,
) -> T {
    let bench = support::bin_dir(&["spatial-ee-bench"]).join("spatial-ee-bench");
    // Its own limit outlasts the runs' (300 s); this one keeps it from
    // outliving a test that failed before `stop`.
    let forger = support::Proc::spawn_captured(
        Command::new(bench)
            .args(["forge", "--mode", mode, "--domain", &domain.to_string()])
            .args(["--seconds", "330"])
            .args(extra),
        &[],
    );
    let t0 = Instant::now();
    while !stop.load(Ordering::Relaxed) && t0.elapsed() < Duration::from_secs(330) {
        std::thread::sleep(Duration::from_millis(20));
    }
    forger.signal("TERM");
    let o = forger.output(Duration::from_secs(30));
    support::ok(&o, &format!("spatial-ee-bench forge --mode {mode}"));
    serde_json::from_slice(&o.stdout).expect("the forger's JSON")
}

/// The value of `key=` in `line` (a tracing field), if a number.
fn field(line: &str, key: &str) -> Option<u64> {
    let rest = line.split(&format!(" {key}=")).nth(1)?;
    rest.split(|c: char| !c.is_ascii_digit())
        .next()?
        .parse()
        .ok()
}

/// The last value of `key` on the log lines holding `marker`.
fn last(log: &str, marker: &str, key: &str) -> u64 {
    log.lines()
        .rev()
        .filter(|l| l.contains(marker))
        .find_map(|l| field(l, key))
        .unwrap_or(0)
}

/// The sum of `key` over the log lines holding `marker`.
fn sum(log: &str, marker: &str, key: &str) -> u64 {
    log.lines()
        .filter(|l| l.contains(marker))
        .filter_map(|l| field(l, key))
        .sum()
}

/// One ecosystem test at a time: each runs a whole ecosystem on the 2
/// cores, and the timing of the lockstep is part of what they check.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static ONE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    ONE.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The fuzz config's undisturbed in-process run, and its ecosystem run on
/// `domain` (2 controller processes), started and past generation 0 (so
/// every real window id is known).
struct Runs {
    dir: PathBuf,
    reference: PathBuf,
    out: PathBuf,
    eco: support::Proc,
    domain: u16,
}

impl Runs {
    fn start(name: &str, domain: u16) -> Self {
        Self::start_with(name, domain, &[])
    }

    /// With more `ecosystem.sh` arguments.
    fn start_with(name: &str, domain: u16, extra: &[&str]) -> Self {
        support::require_loopback_only();
        let bins = support::bin_dir(&[
            "spatial-ee",
            "physics_node",
            "controller_node",
            "evolution_manager",
            "bag_recorder",
        ]);
        let dir = support::tmp("fuzz", name);
        let cfg = dir.join("fuzz.yaml");
        std::fs::write(&cfg, CONFIG).expect("config");
        let reference = dir.join("reference");
        let o = support::output(
            Command::new(bins.join("spatial-ee"))
                .arg("run")
                .arg(&cfg)
                .arg("--out")
                .arg(&reference),
            Duration::from_secs(180),
            &[],
        );
        support::ok(&o, "spatial-ee run (reference)");
        let out: PathBuf = dir.join("fuzzed");
        let mut eco = support::Proc::spawn_captured(
            Command::new("bash")
                .arg(support::root().join("launch_scripts/ecosystem.sh"))
                .arg(&cfg)
                .arg("--out")
                .arg(&out)
                .args(["--controllers", "2"])
                .args(extra)
                .env("SPATIAL_EE_BIN_DIR", &bins)
                .env("ROS_DOMAIN_ID", domain.to_string()),
            &[&out.join("logs")],
        );
        support::wait_rows(&out, 1, &mut eco, Duration::from_secs(120));
        Self {
            dir,
            reference,
            out,
            eco,
            domain,
        }
    }
}

#[test]
fn junk_on_every_subscribed_topic_is_dropped_counted_and_changes_nothing() {
    let _one = serial();
    let Runs {
        dir,
        reference,
        out,
        mut eco,
        domain,
    } = Runs::start("run", 100 + (std::process::id() % 20) as u16);
    let stop = Arc::new(AtomicBool::new(false));
    // A new seed per run, or the one to replay; printed first, so that any
    // failure below shows it.
    let seed = match std::env::var("SPATIAL_EE_FUZZ_SEED") {
        Ok(v) if !v.is_empty() => v
            .parse()
            .unwrap_or_else(|_| panic!("SPATIAL_EE_FUZZ_SEED={v:?} is not a u64")),
        _ => support::now_s().to_bits(),
    };
    eprintln!("fuzz: seed {seed} (replay: SPATIAL_EE_FUZZ_SEED={seed})");
    let peer = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            disturb::<BTreeMap<String, Sent>>("junk", &["--seed", &seed.to_string()], domain, &stop)
        })
    };
    let fuzz_s = 6.0;
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs_f64(fuzz_s) && eco.exited().is_none() {
        std::thread::sleep(Duration::from_millis(50));
    }
    stop.store(true, Ordering::Relaxed);
    let fuzzed_s = t0.elapsed().as_secs_f64();
    let sent = peer.join().expect("the fuzz peer");
    let result = eco.output(Duration::from_secs(240));
    let stderr = String::from_utf8_lossy(&result.stderr);
    let logs = support::log_tails(&[out.join("logs")]);
    assert!(
        result.status.success() && !stderr.contains("died"),
        "a node crashed or the run failed ({}):\n{stderr}\n{logs}",
        result.status
    );

    records::assert_same_records(&reference, &out, &logs);

    // Every node counted what it dropped.
    let read = |f: &str| std::fs::read_to_string(out.join("logs").join(f)).unwrap_or_default();
    let physics = read("physics.log");
    let manager = read("evolution_manager.log");
    let physics_lockstep =
        sum(&physics, "window end", "dropped") + sum(&physics, "window end", "stale");
    let physics_evo = last(
        &physics,
        "bad samples on the evolution topics",
        "bad_samples",
    )
    .max(last(&physics, "stopped", "bad_samples"));
    let manager_bad = last(&manager, "generation done", "bad_samples");
    let mut controllers = 0;
    for p in 0..2 {
        let c = read(&format!("controller_{p}.log"));
        let dropped = [
            "read_errors",
            "malformed_states",
            "malformed_rosters",
            "non_finite_states",
            "foreign_states",
            "foreign_rosters",
        ]
        .iter()
        .map(|k| last(&c, "stopping", k).max(last(&c, "roster applied", k)))
        .sum::<u64>();
        assert!(dropped > 0, "controller {p} counted no junk:\n{c}");
        controllers += dropped;
    }
    assert!(
        physics_lockstep > 0,
        "physics counted no junk commands:\n{physics}"
    );
    assert!(
        physics_evo > 0,
        "physics counted no junk evolution samples:\n{physics}"
    );
    assert!(manager_bad > 0, "the manager counted no junk:\n{manager}");
    let total: u64 = sent.values().map(Sent::total).sum();
    let counted = physics_lockstep + physics_evo + manager_bad + controllers;
    eprintln!(
        "fuzz: {total} junk samples sent in {fuzzed_s:.1} s ({:?}); counted dropped: physics lockstep {physics_lockstep}, \
         physics evolution topics {physics_evo}, manager {manager_bad}, controllers {controllers} \
         (total {counted}; keep-last readers may overwrite junk before it is read); 0 crashes, records equal",
        sent
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A peer that answers every evaluation request and every window of the
/// run first, with the right id and the wrong shape (too few and too many
/// fitness values, an infinite one, an error carrying values; a window end
/// with a pose missing, with one not finite), until `stop`: what it sent.
fn answer_wrongly(domain: u16, stop: &AtomicBool) -> u64 {
    disturb("wrong-shape", &[], domain, stop)
}

/// The fuzz run (on `domain`) with `peer` sending beside it from
/// generation 1 to the run's end, which must succeed with the undisturbed
/// run's records: what the peer returned, the run's folder and its logs'
/// tails (the temporary folder `dir` is the caller's to remove).
struct Beside<T> {
    sent: T,
    dir: PathBuf,
    out: PathBuf,
    logs: String,
}

fn beside<T: Send + 'static>(
    name: &str,
    domain: u16,
    extra: &[&str],
    peer: fn(u16, &AtomicBool) -> T,
) -> Beside<T> {
    let Runs {
        dir,
        reference,
        out,
        eco,
        domain,
    } = Runs::start_with(name, domain, extra);
    let stop = Arc::new(AtomicBool::new(false));
    let sender = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || peer(domain, &stop))
    };
    // Until the run ends: every request and window after generation 0.
    let result = eco.output(Duration::from_secs(300));
    stop.store(true, Ordering::Relaxed);
    let sent = sender.join().expect("the peer");
    let stderr = String::from_utf8_lossy(&result.stderr);
    let logs = support::log_tails(&[out.join("logs")]);
    assert!(
        result.status.success(),
        "the run failed ({}):\n{stderr}\n{logs}",
        result.status
    );
    records::assert_same_records(&reference, &out, &logs);
    Beside {
        sent,
        dir,
        out,
        logs,
    }
}

#[test]
fn replies_with_the_right_id_and_the_wrong_shape_are_dropped_and_waited_past() {
    let _one = serial();
    let Beside { sent, dir, out, .. } = beside(
        "wrong-answers",
        120 + (std::process::id() % 20) as u16,
        &[],
        answer_wrongly,
    );
    let manager =
        std::fs::read_to_string(out.join("logs/evolution_manager.log")).unwrap_or_default();
    let dropped = last(&manager, "generation done", "bad_samples");
    assert!(
        sent > 0 && dropped > 0,
        "sent {sent}, the manager dropped {dropped}:\n{manager}"
    );
    eprintln!(
        "fuzz: {sent} replies of the wrong shape sent; the manager dropped {dropped}, records equal"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// What a forger sent, per kind.
type Forged = BTreeMap<String, u64>;

/// Until `stop`, what only the run's manager and physics node may send,
/// valid in shape and for the current or the next step of the protocol,
/// and far-future ids: what it sent, per kind.
fn forge(domain: u16, stop: &AtomicBool) -> Forged {
    disturb("forged", &[], domain, stop)
}

#[test]
fn forged_messages_from_another_participant_are_dropped_counted_and_change_nothing() {
    let _one = serial();
    let (
        Beside {
            sent,
            dir,
            out,
            logs,
        },
        reported,
    ) = {
        let domain = 140 + (std::process::id() % 20) as u16;
        let bag = support::tmp("fuzz", "forged-bag").join("bag");
        let b = beside(
            "forged",
            domain,
            &["--record", bag.to_str().expect("utf-8")],
            forge,
        );
        // The recorder stored the run's evolution messages alone, and its
        // recording ended with the run's outcome, not a forged one.
        let info = support::output(
            Command::new(support::bin_dir(&["spatial-ee"]).join("spatial-ee"))
                .args(["bag", "info"])
                .arg(&bag),
            Duration::from_secs(60),
            &[],
        );
        support::ok(&info, "spatial-ee bag info");
        let info: serde_json::Value = serde_json::from_slice(&info.stdout).expect("bag info JSON");
        let count = |topic: &str| {
            info["topics"]
                .as_array()
                .into_iter()
                .flatten()
                .find(|t| t["name"] == topic)
                .and_then(|t| t["messages"].as_u64())
                .unwrap_or(0)
        };
        // A window and its statistics per generation after generation 0
        // (generations.csv: a header, then generations 0, 1, ...).
        let windows = support::rows_without_wall(&b.out).lines().count() as u64 - 2;
        assert_eq!(
            count("/evolution/generation"),
            windows,
            "{info}\n{}",
            b.logs
        );
        assert_eq!(count("/evolution/roster"), windows, "{info}\n{}", b.logs);
        // The statistics carried the manager's drops, per topic and reason.
        let recorded = bag::Bag::open(&bag).expect("the bag");
        let topic = recorded.topic("/evolution/generation").expect("statistics");
        let mut foreign = BTreeMap::<String, u64>::new();
        for m in recorded.messages() {
            let m = m.expect("a bag message");
            if m.topic != topic {
                continue;
            }
            let g: msgs::GenerationStatsMsg =
                bag_recorder::types::decode(&m.data).expect("GenerationStats");
            assert!(
                g.dropped_topics.len() == g.dropped_foreign.len()
                    && g.dropped_topics.len() == g.dropped_malformed.len(),
                "{g:?}"
            );
            for (t, n) in g.dropped_topics.iter().zip(&g.dropped_foreign) {
                *foreign.entry(t.clone()).or_default() += n;
            }
        }
        let _ = std::fs::remove_dir_all(bag.parent().expect("the bag's folder"));
        (b, foreign)
    };
    // Nothing wedged: no slot's command ever came late.
    let faults = std::fs::read_to_string(out.join("faults.jsonl")).unwrap_or_default();
    let late: u64 = faults
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter_map(|v| v["timeouts"].as_u64())
        .sum();
    assert_eq!(late, 0, "windows had timeouts:\n{faults}\n{logs}");
    let read = |f: &str| std::fs::read_to_string(out.join("logs").join(f)).unwrap_or_default();
    let manager = read("evolution_manager.log");
    let physics = read("physics.log");
    let manager_foreign = last(&manager, "generation done", "foreign");
    let physics_foreign = last(&physics, "bad samples on the evolution topics", "foreign")
        .max(last(&physics, "stopped", "foreign"));
    let commands_foreign = sum(&physics, "window end", "foreign_commands");
    let controllers_foreign: u64 = (0..2)
        .map(|p| {
            let c = read(&format!("controller_{p}.log"));
            last(&c, "stopping", "foreign_rosters").max(last(
                &c,
                "roster applied",
                "foreign_rosters",
            ))
        })
        .sum();
    let total: u64 = sent.values().sum();
    // What the statistics reported per generation adds up to the manager's
    // count of its run.
    assert_eq!(
        reported.values().sum::<u64>(),
        manager_foreign,
        "foreign samples per topic in /evolution/generation: {reported:?}\n{logs}"
    );
    assert!(
        manager_foreign > 0
            && physics_foreign > 0
            && controllers_foreign > 0
            && commands_foreign > 0,
        "forged {total} ({sent:?}); dropped as foreign: manager {manager_foreign}, physics \
         {physics_foreign} (commands {commands_foreign}), controllers {controllers_foreign}\n{logs}"
    );
    eprintln!(
        "fuzz: {total} forged samples ({sent:?}); dropped as foreign: manager {manager_foreign} \
         ({reported:?}), physics {physics_foreign} and {commands_foreign} commands, controllers \
         {controllers_foreign}; records equal, no timeouts"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The bag the replay peer plays (set once by its test).
static REPLAYED_BAG: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// Plays [`REPLAYED_BAG`] into `domain` with `spatial-ee replay` at the
/// pace it was recorded, again and again until `stop`: how many replays
/// started.
fn replay_another_run(domain: u16, stop: &AtomicBool) -> u64 {
    let bag = REPLAYED_BAG.get().expect("the bag to replay");
    let bins = support::bin_dir(&["spatial-ee"]);
    let mut started = 0;
    let deadline = Instant::now() + Duration::from_secs(240);
    while !stop.load(Ordering::Relaxed) && Instant::now() < deadline {
        started += 1;
        let mut replay = support::Proc::spawn_captured(
            Command::new(bins.join("spatial-ee"))
                .arg("replay")
                .arg(bag)
                .args(["--delay-s", "0"])
                .env("ROS_DOMAIN_ID", domain.to_string())
                .env("ROS_LOCALHOST_ONLY", "1"),
            &[],
        );
        while replay.exited().is_none() && !stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(50));
        }
        if replay.exited().is_none() {
            replay.signal("TERM");
        }
        let out = replay.output(Duration::from_secs(30));
        let code = out.status.code();
        assert!(
            out.status.success() || code.is_none() || code == Some(143),
            "spatial-ee replay failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    started
}

#[test]
fn another_runs_bag_replayed_into_the_live_domain_changes_nothing() {
    let _one = serial();
    support::require_loopback_only();
    // Another run (another seed), recorded on a domain of its own.
    let bins = support::bin_dir(&[
        "spatial-ee",
        "physics_node",
        "controller_node",
        "evolution_manager",
        "bag_recorder",
    ]);
    let dir = support::tmp("fuzz", "bag");
    let cfg = dir.join("other.yaml");
    std::fs::write(&cfg, CONFIG.replace("seed: 17", "seed: 18")).expect("config");
    let bag = dir.join("bag");
    let o = support::output(
        Command::new("bash")
            .arg(support::root().join("launch_scripts/ecosystem.sh"))
            .arg(&cfg)
            .arg("--out")
            .arg(dir.join("other"))
            .arg("--record")
            .arg(&bag)
            .env("SPATIAL_EE_BIN_DIR", &bins)
            .env("ROS_DOMAIN_ID", (160 + std::process::id() % 20).to_string()),
        Duration::from_secs(180),
        &[],
    );
    support::ok(&o, "ecosystem.sh --record (the other run)");
    REPLAYED_BAG.set(bag).expect("one bag");
    let Beside {
        sent,
        dir: live,
        out,
        logs,
    } = beside(
        "replayed",
        180 + (std::process::id() % 20) as u16,
        &[],
        replay_another_run,
    );
    let read = |f: &str| std::fs::read_to_string(out.join("logs").join(f)).unwrap_or_default();
    let physics = read("physics.log");
    let foreign = last(&physics, "bad samples on the evolution topics", "foreign")
        .max(last(&physics, "stopped", "foreign"))
        + sum(&physics, "window end", "foreign_commands");
    assert!(
        sent > 0 && foreign > 0,
        "{sent} replays; the physics node dropped {foreign} samples as foreign\n{logs}"
    );
    eprintln!(
        "fuzz: another run's bag replayed {sent} times into the live domain; the physics node \
         dropped {foreign} samples as foreign; records equal"
    );
    let _ = std::fs::remove_dir_all(&live);
    let _ = std::fs::remove_dir_all(&dir);
}
