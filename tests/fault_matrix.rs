//! The fault matrix of the ecosystem (docs/faults.md), a test per row, with
//! real processes over DDS inside the loopback-only namespace of
//! launch_scripts/test.sh, each bounded in time:
//! - kill -9 `physics_node` or `evolution_manager` at a random moment:
//!   `ecosystem.sh` stops the others, exits non-zero and names the dead
//!   process and its log; `ecosystem.sh --resume` then ends with the
//!   records of an uninterrupted run;
//! - kill -9 `ecosystem.sh` itself: no node stays behind;
//! - a node stopped (SIGSTOP) past `--stall-timeout-s`: physics, the
//!   manager and the recorder each stop the run resumably; a 15 s stop below
//!   it is ridden out with the same records;
//! - SIGSTOP a controller process past the command timeout, then SIGCONT:
//!   its slots time out and hold, it rejoins, the run completes;
//! - a second ecosystem on the same ROS_DOMAIN_ID refuses to start and the
//!   first one's records are those of an undisturbed run;
//! - the disk fills (a small tmpfs): a clear error naming the file, every
//!   finished generation readable, and resumable to the same records once
//!   there is space again;
//! - kill -9 the bag recorder: the run goes on, the death is named, the
//!   bag is reindexed up to its last chunk.
//!
//! Each test prints a `fault-matrix:` line (what was injected, what came
//! out) for the table in docs/faults.md. One file past 600 lines on
//! purpose: it is one table, its rows share the run, kill and compare
//! helpers.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

#[path = "support/provenance.rs"]
mod provenance;
#[path = "support/records.rs"]
mod records;
mod support;

use support::Proc;

/// Programs ecosystem.sh starts for a run without a recorder.
/// The experiment of every test: 6 robots, short evaluations and windows.
fn config(generations: u32) -> String {
    format!(
        "name: matrix\nseed: 21\ngenerations: {generations}\npopulation: {{initial: 6, min: 2, max: 60}}\n\
         evaluation: {{duration_s: 0.3}}\nwindow: {{duration_s: 1.5, decimation: 5}}\ndeath: {{method: fitness}}\n"
    )
}

/// Generations of the runs compared with the reference.
const GENERATIONS: u32 = 12;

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

/// A domain of its own per test (`slot` 0..8) and test process.
fn domain(slot: u32) -> String {
    (150 + slot * 10 + std::process::id() % 10).to_string()
}

/// The environment variable that replays a kill moment: its value, in
/// milliseconds, instead of a random one.
const KILL_DELAY_VAR: &str = "SPATIAL_EE_KILL_DELAY_MS";

/// A pseudo-random number in [0, n) from the clock, or the value of
/// [`KILL_DELAY_VAR`] when set (to replay a failure, whose message names
/// the moment and the variable).
fn random_below(n: u64) -> u64 {
    if let Some(v) = std::env::var(KILL_DELAY_VAR).ok().filter(|v| !v.is_empty()) {
        return v
            .parse()
            .unwrap_or_else(|_| panic!("{KILL_DELAY_VAR}={v:?} is not a number of milliseconds"));
    }
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos() as u64);
    (t ^ u64::from(std::process::id()).wrapping_mul(0x9e37_79b9)) % n.max(1)
}

fn write_config(dir: &Path, generations: u32) -> PathBuf {
    let cfg = dir.join("matrix.yaml");
    std::fs::write(&cfg, config(generations)).expect("config");
    cfg
}

/// The records of the uninterrupted in-process run of [`config`]
/// (`spatial-ee run`, whose records equal the ecosystem's), made once.
fn reference() -> &'static Path {
    static REF: OnceLock<PathBuf> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = support::tmp("matrix", "reference");
        let cfg = write_config(&dir, GENERATIONS);
        let out = dir.join("run");
        let o = support::output(
            Command::new(bins().join("spatial-ee"))
                .arg("run")
                .arg(&cfg)
                .arg("--out")
                .arg(&out),
            Duration::from_secs(180),
            &[],
        );
        support::ok(&o, "spatial-ee run (reference)");
        out
    })
}

/// `ecosystem.sh ARGS` with 2 controller processes on `domain`, output
/// captured.
fn ecosystem(args: &[&std::ffi::OsStr], domain: &str, logs: &Path) -> Proc {
    Proc::spawn_captured(
        Command::new("bash")
            .arg(support::root().join("launch_scripts/ecosystem.sh"))
            .args(args)
            .args(["--controllers", "2"])
            .env("SPATIAL_EE_BIN_DIR", bins())
            .env("ROS_DOMAIN_ID", domain),
        &[logs],
    )
}

/// A new ecosystem run of `cfg` into `out`.
fn start(cfg: &Path, out: &Path, domain: &str, extra: &[&str]) -> Proc {
    let mut args: Vec<&std::ffi::OsStr> = vec![cfg.as_os_str(), "--out".as_ref(), out.as_os_str()];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    ecosystem(&args, domain, &out.join("logs"))
}

/// Kill -9 `program` (one of ecosystem.sh's nodes) once generation 1 is
/// recorded plus a random part of a generation, check that ecosystem.sh
/// stops everything and names it, then resume and compare with the
/// reference.
fn kill_and_resume(program: &str, slot: u32) {
    support::require_loopback_only();
    let reference = reference();
    let dir = support::tmp("matrix", program);
    let cfg = write_config(&dir, GENERATIONS);
    let out = dir.join("run");
    let d = domain(slot);
    let mut eco = start(&cfg, &out, &d, &[]);
    support::wait_rows(&out, 2, &mut eco, Duration::from_secs(150));
    // A generation takes about 0.2 s here.
    let delay = random_below(300);
    // Printed first, so that any failure below shows how to replay it.
    eprintln!(
        "fault-matrix: kill -9 {program} {delay} ms after generation 1 (replay: {KILL_DELAY_VAR}={delay})"
    );
    std::thread::sleep(Duration::from_millis(delay));
    let at = support::generation_rows(&out);
    let running = support::ecosystem_nodes(&eco);
    let victim = support::node_pid(&eco, program);
    let killed = Instant::now();
    support::signal(&[victim], "KILL");
    let result = eco.output(Duration::from_secs(60));
    let took = killed.elapsed();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        !result.status.success(),
        "exit status {}: {stderr}",
        result.status
    );
    let log = if program == "physics_node" {
        "logs/physics.log"
    } else {
        "logs/evolution_manager.log"
    };
    assert!(
        stderr.contains(&format!("{program} (pid {victim})"))
            && stderr.contains(log)
            && stderr.contains("stopping the others"),
        "the dead node and its log are named:\n{stderr}"
    );
    let pids: Vec<u32> = running.iter().map(|(p, _)| *p).collect();
    assert_eq!(
        support::all_gone(&pids, Duration::from_secs(10)),
        Vec::<u32>::new(),
        "left running"
    );
    assert!(
        took < Duration::from_secs(20),
        "ecosystem.sh took {took:?} to stop"
    );
    let lost = support::generation_rows(&out);
    assert!(
        lost <= GENERATIONS as usize,
        "the run ended before the kill"
    );

    let resumed = ecosystem(
        &["--resume".as_ref(), out.as_os_str()],
        &d,
        &out.join("logs"),
    )
    .output(Duration::from_secs(240));
    let logs = support::log_tails(&[out.join("logs")]);
    support::ok(&resumed, &format!("ecosystem.sh --resume\n{logs}"));
    records::assert_same_records(reference, &out, &logs);
    // The provenance: the start, which never ended, and the resume.
    use provenance::Expect;
    let resume = ["--resume", out.to_str().expect("utf-8")];
    provenance::check(
        &out,
        &[
            Expect::ecosystem(record::Action::Start, "batched", false, &[]),
            Expect::ecosystem(record::Action::Resume, "batched", true, &resume),
        ],
    );
    eprintln!(
        "fault-matrix: kill -9 {program} {delay} ms after generation 1 (at row {at}): \
         stopped in {:.1} s, {lost} rows kept, resumed to the uninterrupted records, 0 generations lost",
        took.as_secs_f64()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn kill_9_physics_node_then_resume_gives_the_uninterrupted_records() {
    kill_and_resume("physics_node", 0);
}

#[test]
fn kill_9_evolution_manager_then_resume_gives_the_uninterrupted_records() {
    kill_and_resume("evolution_manager", 1);
}

#[test]
fn kill_9_ecosystem_sh_leaves_no_orphan() {
    support::require_loopback_only();
    let dir = support::tmp("matrix", "orphans");
    let cfg = write_config(&dir, 30);
    let out = dir.join("run");
    let mut eco = start(&cfg, &out, &domain(2), &[]);
    support::wait_rows(&out, 1, &mut eco, Duration::from_secs(150));
    let running = support::ecosystem_nodes(&eco);
    assert_eq!(
        running.len(),
        4,
        "physics, 2 controllers, manager: {running:?}"
    );
    let pids: Vec<u32> = running.iter().map(|(p, _)| *p).collect();
    let killed = Instant::now();
    eco.signal("KILL");
    let left = support::all_gone(&pids, Duration::from_secs(8));
    assert_eq!(
        left,
        Vec::<u32>::new(),
        "nodes outlived ecosystem.sh (killed now)"
    );
    let took = killed.elapsed();
    eprintln!(
        "fault-matrix: kill -9 ecosystem.sh: its {} nodes gone {:.1} s later, 0 orphans",
        pids.len(),
        took.as_secs_f64()
    );
    let log = std::fs::read_to_string(out.join("logs/physics.log")).unwrap_or_default();
    assert!(
        log.contains("is gone: stopping"),
        "the node says why it stops:\n{log}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_stopped_controller_times_out_holds_and_rejoins() {
    support::require_loopback_only();
    let dir = support::tmp("matrix", "sigstop");
    let cfg = write_config(&dir, GENERATIONS);
    let out = dir.join("run");
    let mut eco = start(
        &cfg,
        &out,
        &domain(3),
        &[
            "--timeout-policy",
            "hold",
            "--command-timeout-ms",
            "300",
            "--ready-timeout-s",
            "1",
        ],
    );
    support::wait_rows(&out, 2, &mut eco, Duration::from_secs(150));
    let (victim, _) = support::descendants_named(eco.id(), "controller_node")
        .into_iter()
        .find(|(_, args)| args.windows(2).any(|w| w[0] == "--process" && w[1] == "1"))
        .expect("controller process 1");
    let at = support::generation_rows(&out);
    let stopped = Instant::now();
    support::signal(&[victim], "STOP");
    // Stopped until the manager has seen a window with its slots timed
    // out (the 300 ms command timeout passed), and at least a second.
    let manager_log = out.join("logs/evolution_manager.log");
    let seen = support::poll(Duration::from_secs(60), Duration::from_millis(20), || {
        std::fs::read_to_string(&manager_log)
            .unwrap_or_default()
            .contains("late or malformed commands")
            .then_some(())
    });
    std::thread::sleep(Duration::from_secs(1).saturating_sub(stopped.elapsed()));
    let held_s = stopped.elapsed().as_secs_f64();
    support::signal(&[victim], "CONT");
    assert!(
        seen.is_some(),
        "no timeouts while stopped\n{}",
        eco.report()
    );
    let back = support::generation_rows(&out);
    assert!(
        back < GENERATIONS as usize,
        "the run ended while the controller was stopped"
    );
    let result = eco.output(Duration::from_secs(240));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        result.status.success(),
        "exit status {}: {stderr}",
        result.status
    );
    assert!(!stderr.contains("died"), "no node died:\n{stderr}");
    assert!(
        support::alive(victim) || !stderr.contains("restarting"),
        "not restarted"
    );
    assert_eq!(
        support::generation_rows(&out),
        GENERATIONS as usize + 1,
        "every generation recorded"
    );
    let log = std::fs::read_to_string(out.join("logs/evolution_manager.log")).unwrap_or_default();
    let late: Vec<(usize, usize)> = log
        .lines()
        .filter(|l| l.contains("late or malformed commands"))
        .filter_map(|l| {
            let field = |k: &str| l.split(k).nth(1)?.split_whitespace().next()?.parse().ok();
            Some((field("generation=")?, field("timeouts=")?))
        })
        .collect();
    assert!(
        late.iter()
            .any(|&(g, t)| g + 1 >= at && g <= back + 1 && t > 0),
        "timeouts logged while process 1 was stopped (rows {at}..{back}): {late:?}\n{log}"
    );
    assert!(
        !late.iter().any(|&(g, _)| g == GENERATIONS as usize),
        "the stopped process did not rejoin: {late:?}\n{log}"
    );
    let physics = std::fs::read_to_string(out.join("logs/physics.log")).unwrap_or_default();
    assert!(
        physics.contains("holding the last targets"),
        "holds logged:\n{physics}"
    );
    // The counts are also in the run's folder, one line per window.
    let faults: Vec<serde_json::Value> = std::fs::read_to_string(out.join("faults.jsonl"))
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    let counted: u64 = faults.iter().filter_map(|f| f["timeouts"].as_u64()).sum();
    assert_eq!(
        counted,
        late.iter().map(|&(_, t)| t as u64).sum::<u64>(),
        "faults.jsonl holds the logged timeouts: {faults:?}"
    );
    eprintln!(
        "fault-matrix: SIGSTOP controller 1 for {held_s:.1} s at row {at} (SIGCONT at row {back}): \
         timeouts {late:?} (generation, timeouts), rejoined, run completed"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_second_ecosystem_on_the_same_domain_refuses_to_start() {
    support::require_loopback_only();
    let reference = reference();
    let dir = support::tmp("matrix", "clash");
    let cfg = write_config(&dir, GENERATIONS);
    let first_out = dir.join("first");
    let second_out = dir.join("second");
    let d = domain(4);
    let mut first = start(&cfg, &first_out, &d, &[]);
    support::wait_rows(&first_out, 1, &mut first, Duration::from_secs(150));
    let t0 = Instant::now();
    let second = start(&cfg, &second_out, &d, &[]).output(Duration::from_secs(60));
    let took = t0.elapsed();
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(!second.status.success(), "the second ran: {stderr}");
    assert!(
        stderr.contains("another physics node already runs on ROS_DOMAIN_ID=")
            && stderr.contains("logs/physics.log"),
        "a clear message:\n{stderr}"
    );
    assert_eq!(
        support::generation_rows(&second_out),
        0,
        "the second wrote no records"
    );
    let status = first.wait(Duration::from_secs(240));
    let logs = support::log_tails(&[first_out.join("logs")]);
    assert!(status.success(), "the first run failed\n{logs}");
    records::assert_same_records(reference, &first_out, &logs);
    eprintln!(
        "fault-matrix: second ecosystem on domain {d}: refused in {:.1} s, the first's records undisturbed",
        took.as_secs_f64()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A tmpfs mounted on a folder, unmounted on drop.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, bytes: u64) -> Option<Self> {
        let o = support::output(
            Command::new("mount")
                .args(["-t", "tmpfs", "-o"])
                .arg(format!("size={bytes}"))
                .arg("tmpfs")
                .arg(dir),
            Duration::from_secs(10),
            &[],
        );
        o.status.success().then(|| Self(dir.to_path_buf()))
    }

    fn resize(&self, bytes: u64) {
        let o = support::output(
            Command::new("mount")
                .arg("-o")
                .arg(format!("remount,size={bytes}"))
                .arg(&self.0),
            Duration::from_secs(10),
            &[],
        );
        support::ok(&o, "mount -o remount");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = support::output(
            Command::new("umount").arg(&self.0),
            Duration::from_secs(10),
            &[],
        );
    }
}

fn dir_bytes(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .map(|r| {
            r.flatten()
                .filter_map(|e| e.metadata().ok())
                .filter(|m| m.is_file())
                .map(|m| m.len())
                .sum()
        })
        .unwrap_or(0)
}

#[test]
fn a_full_disk_stops_the_run_naming_the_file_and_it_resumes_once_there_is_space() {
    let reference = reference();
    let dir = support::tmp("matrix", "diskfull");
    let cfg = write_config(&dir, GENERATIONS);
    let mnt = dir.join("mnt");
    std::fs::create_dir_all(&mnt).expect("mount point");
    // About half of what the whole run writes.
    let full = dir_bytes(reference);
    let size = (full / 2).div_ceil(4096) * 4096;
    let Some(fs) = Tmpfs::mount(&mnt, size) else {
        eprintln!("skipped: cannot mount a tmpfs here (needs root)");
        return;
    };
    let out = mnt.join("run");
    let run = |args: &[&std::ffi::OsStr]| {
        support::output(
            Command::new(bins().join("spatial-ee")).args(args),
            Duration::from_secs(180),
            &[],
        )
    };
    let o = run(&[
        "run".as_ref(),
        cfg.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success(),
        "the run fit in {size} bytes of {full}: {stderr}"
    );
    assert!(
        stderr.contains("No space left on device") && stderr.contains(&out.display().to_string()),
        "the error names the file and the cause:\n{stderr}"
    );
    let kept = record::read_generations(&out)
        .unwrap_or_else(|e| panic!("finished generations unreadable: {e}"));
    assert!(
        !kept.is_empty() && kept.len() <= GENERATIONS as usize,
        "{} rows",
        kept.len()
    );
    fs.resize(64 << 20);
    let o = run(&["run".as_ref(), "--resume".as_ref(), out.as_os_str()]);
    support::ok(&o, "spatial-ee run --resume after the disk was full");
    records::assert_same_records(reference, &out, "");
    let first_line = stderr
        .lines()
        .find(|l| l.contains("No space"))
        .unwrap_or("");
    eprintln!(
        "fault-matrix: disk full ({size} of {full} bytes): `{}`; {} generations kept, resumed to the uninterrupted records",
        first_line.trim(),
        kept.len()
    );
    drop(fs);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn kill_9_the_bag_recorder_the_run_goes_on_and_the_bag_is_reindexed() {
    support::require_loopback_only();
    let dir = support::tmp("matrix", "recorder");
    let out = dir.join("run");
    let bag = dir.join("bag");
    let cfg = write_config(&dir, 40);
    let mut eco = start(
        &cfg,
        &out,
        &domain(5),
        &[
            "--record",
            bag.to_str().expect("utf-8"),
            "--record-robots",
            "0",
        ],
    );
    support::wait_rows(&out, 2, &mut eco, Duration::from_secs(150));
    let victim = support::node_pid(&eco, "bag_recorder");
    // Once the bag's metadata.yaml (rewritten at every chunk boundary,
    // each second) counts two generations.
    let in_bag =
        || support::bag_metadata_count(&bag, Some("/evolution/generation")).filter(|&n| n >= 2);
    let chunked = support::poll(Duration::from_secs(60), Duration::from_millis(20), in_bag);
    assert!(
        chunked.is_some(),
        "no chunk with two generations\n{}",
        eco.report()
    );
    let at = support::generation_rows(&out);
    support::signal(&[victim], "KILL");
    let result = eco.output(Duration::from_secs(240));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "the run stopped: {stderr}");
    assert!(
        stderr.contains(&format!("bag_recorder (pid {victim}) died"))
            && stderr.contains("the run goes on unrecorded"),
        "the recorder's death is named:\n{stderr}"
    );
    assert_eq!(support::generation_rows(&out), 41);
    let o = support::output(
        Command::new(bins().join("spatial-ee"))
            .arg("bag")
            .arg("reindex")
            .arg(&bag),
        Duration::from_secs(60),
        &[],
    );
    support::ok(&o, "spatial-ee bag reindex");
    let b = bag::Bag::open(&bag).unwrap_or_else(|e| panic!("{}: {e}", bag.display()));
    let generation = b.topic("/evolution/generation").expect("generation topic");
    let n = b
        .messages()
        .map(|m| m.expect("a readable message"))
        .filter(|m| m.topic == generation)
        .count();
    assert!((2..41).contains(&n), "{n} generations in the recovered bag");
    eprintln!(
        "fault-matrix: kill -9 bag_recorder at row {at}: run completed, bag reindexed with {n} generations"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_faults_prints_the_kill_rows_as_json() {
    support::require_loopback_only();
    let o = support::output(
        Command::new(bins().join("spatial-ee-bench"))
            .args(["faults", "--repeats", "1", "--generations", "6"])
            .arg("--domain")
            .arg(domain(7)),
        Duration::from_secs(240),
        &[],
    );
    support::ok(&o, "spatial-ee-bench faults");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["faults_injected"], 3, "{v}");
    assert_eq!(v["runs_completed_after_resume"], 2, "{v}");
    assert_eq!(v["generations_lost"], 0, "{v}");
    assert_eq!(v["dead_node_named"], 2, "{v}");
    assert_eq!(v["orphans"], 0, "{v}");
    eprintln!("fault-matrix: bench faults: {v}");
}

/// Copies the run folder `from`, with its subfolders, into a new folder `to`.
fn copy_run(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("copy folder");
    for e in std::fs::read_dir(from).expect("run folder").flatten() {
        if e.path().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).expect("copy");
        } else if e.path().is_dir() {
            // windows/ (and pictures/, logs/ if any): a whole run folder.
            copy_run(&e.path(), &to.join(e.file_name()));
        }
    }
}

#[test]
fn a_corrupted_checkpoint_is_refused_and_the_previous_generation_resumes() {
    let reference = reference();
    let dir = support::tmp("matrix", "corrupt");
    let run = dir.join("run");
    copy_run(reference, &run);
    // One bit flipped inside the state: still JSON, but not what was written.
    let path = run.join("checkpoint.json");
    let mut bytes = std::fs::read(&path).expect("checkpoint");
    let at = bytes.len() / 2;
    bytes[at] ^= 0x01;
    std::fs::write(&path, &bytes).expect("corrupt it");
    std::fs::remove_file(run.join("summary.json")).expect("summary");
    let resume = |d: &Path| {
        support::output(
            Command::new(bins().join("spatial-ee"))
                .args(["run", "--resume"])
                .arg(d),
            Duration::from_secs(120),
            &[],
        )
    };
    let o = resume(&run);
    support::ok(&o, "spatial-ee run --resume with a corrupted checkpoint");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("checkpoint.json: corrupted") && stderr.contains("checkpoint.prev.json"),
        "the refused checkpoint and the one used are named:\n{stderr}"
    );
    assert!(
        run.join("checkpoint.json.corrupt").exists(),
        "kept for inspection"
    );
    records::assert_same_records(reference, &run, &stderr);
    // Both broken: refused, naming both.
    let both = dir.join("both");
    copy_run(reference, &both);
    std::fs::write(both.join("checkpoint.json"), &bytes).expect("corrupt");
    std::fs::write(both.join("checkpoint.prev.json"), b"{\"sha256\":\"00\"").expect("corrupt");
    let o = resume(&both);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "resumed from nothing: {stderr}");
    assert!(
        stderr.contains("checkpoint.json: corrupted")
            && stderr.contains("checkpoint.prev.json")
            && stderr.contains("not usable either"),
        "{stderr}"
    );
    eprintln!(
        "fault-matrix: bit-flipped checkpoint.json: refused, resumed from checkpoint.prev.json to the same records"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_second_evolution_manager_on_the_same_domain_refuses_to_start() {
    support::require_loopback_only();
    let dir = support::tmp("matrix", "manager-clash");
    let cfg = write_config(&dir, 60);
    let out = dir.join("run");
    let d = domain(6);
    let mut eco = start(&cfg, &out, &d, &[]);
    support::wait_rows(&out, 1, &mut eco, Duration::from_secs(150));
    let o = support::output(
        Command::new(bins().join("evolution_manager"))
            .arg(&cfg)
            .arg("--out")
            .arg(dir.join("second"))
            .env("ROS_DOMAIN_ID", &d)
            .env("ROS_LOCALHOST_ONLY", "1"),
        Duration::from_secs(60),
        &[],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "a second manager ran: {stderr}");
    assert!(
        stderr.contains("another evolution manager already runs on ROS_DOMAIN_ID="),
        "a clear message:\n{stderr}"
    );
    eco.assert_running();
    eco.kill();
    eprintln!("fault-matrix: a second evolution_manager on domain {d}: refused");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A domain per stall test (`k` 0..4), apart from [`domain`]'s.
fn stall_domain(k: u32) -> String {
    (100 + k * 10 + std::process::id() % 10).to_string()
}

/// SIGSTOP `program` (one of ecosystem.sh's nodes) once generation 1 is
/// recorded, past `--stall-timeout-s 2`: ecosystem.sh names it, stops every
/// node and exits 3; the run then resumes to the uninterrupted records.
fn stall_then_resume(program: &str, k: u32, extra: &[&str]) {
    support::require_loopback_only();
    let reference = reference();
    let dir = support::tmp("matrix", &format!("stall-{program}"));
    let cfg = write_config(&dir, GENERATIONS);
    let out = dir.join("run");
    let d = stall_domain(k);
    let mut args = vec!["--stall-timeout-s", "2"];
    args.extend_from_slice(extra);
    let mut eco = start(&cfg, &out, &d, &args);
    support::wait_rows(&out, 2, &mut eco, Duration::from_secs(150));
    let running = support::ecosystem_nodes(&eco);
    let victim = support::node_pid(&eco, program);
    let stopped = Instant::now();
    support::signal(&[victim], "STOP");
    let result = eco.output(Duration::from_secs(60));
    let took = stopped.elapsed();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(3), "exit status: {stderr}");
    assert!(
        stderr.contains(&format!(
            "{program} (pid {victim}) has been stopped for more than 2 s"
        )) && (stderr.contains("--resume") || stderr.contains("the run is complete")),
        "the stopped node is named:\n{stderr}"
    );
    assert!(
        took >= Duration::from_secs(2) && took < Duration::from_secs(20),
        "stopped the run {took:?} after the stop"
    );
    let pids: Vec<u32> = running.iter().map(|(p, _)| *p).collect();
    let left = support::all_gone(&pids, Duration::from_secs(10));
    assert_eq!(left, Vec::<u32>::new(), "left running");
    // A stopped recorder holds no node back: the run may have ended.
    if !out.join("summary.json").exists() {
        let resumed = ecosystem(
            &["--resume".as_ref(), out.as_os_str()],
            &d,
            &out.join("logs"),
        )
        .output(Duration::from_secs(240));
        let logs = support::log_tails(&[out.join("logs")]);
        support::ok(&resumed, &format!("ecosystem.sh --resume\n{logs}"));
    }
    let logs = support::log_tails(&[out.join("logs")]);
    records::assert_same_records(reference, &out, &logs);
    eprintln!(
        "fault-matrix: SIGSTOP {program} past --stall-timeout-s 2: run stopped {:.1} s later, resumed to the uninterrupted records",
        took.as_secs_f64()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_physics_node_stopped_past_the_stall_timeout_stops_the_run_resumably() {
    stall_then_resume("physics_node", 0, &[]);
}

#[test]
fn an_evolution_manager_stopped_past_the_stall_timeout_stops_the_run_resumably() {
    stall_then_resume("evolution_manager", 1, &[]);
}

#[test]
fn a_bag_recorder_stopped_past_the_stall_timeout_stops_the_run_resumably() {
    let bag = support::tmp("matrix", "stall-bag").join("bag");
    stall_then_resume(
        "bag_recorder",
        2,
        &["--record", bag.to_str().expect("utf-8")],
    );
}

#[test]
fn a_15_s_stop_below_the_stall_timeout_is_ridden_out() {
    support::require_loopback_only();
    let reference = reference();
    let dir = support::tmp("matrix", "stall-short");
    let cfg = write_config(&dir, GENERATIONS);
    let out = dir.join("run");
    // The default --stall-timeout-s (60).
    let mut eco = start(&cfg, &out, &stall_domain(3), &[]);
    support::wait_rows(&out, 2, &mut eco, Duration::from_secs(150));
    let victim = support::node_pid(&eco, "physics_node");
    support::signal(&[victim], "STOP");
    std::thread::sleep(Duration::from_secs(15));
    eco.assert_running();
    support::signal(&[victim], "CONT");
    let result = eco.output(Duration::from_secs(240));
    let logs = support::log_tails(&[out.join("logs")]);
    support::ok(&result, &format!("ecosystem.sh\n{logs}"));
    records::assert_same_records(reference, &out, &logs);
    let _ = std::fs::remove_dir_all(&dir);
}
