//! End-to-end sweeps with the release binary: the smoke grid on 2 workers
//! gives every run the records of a direct `spatial-ee run` with the same
//! seed and sets; a sweep stopped by Ctrl-C and one killed outright leave
//! no process behind and resume to the same records; bad input and a
//! second sweep on a running sweep's folder are refused.
//!
//! Every child gets a deadline; on timeout it is killed and its log tail
//! printed.

#[path = "support/records.rs"]
mod records;
mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use support::{Proc, bin_dir, require_loopback_only, root, tmp};

fn exe() -> PathBuf {
    bin_dir(&["spatial-ee"]).join("spatial-ee")
}

fn tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(40)..].join("\n")
}

/// Start `spatial-ee ARGS` with stdout and stderr into `log`; it and its
/// children are killed when the handle drops.
fn start(args: &[&str], log: &Path) -> Proc {
    let f = std::fs::File::create(log).expect("log file");
    Proc::spawn(
        Command::new(exe())
            .args(args)
            .current_dir(root())
            .stdout(f.try_clone().expect("log clone"))
            .stderr(f),
        &[log],
    )
}

/// Wait for `child` at most `limit` (on timeout it is killed and the test
/// fails with its log tail); whether it succeeded.
fn wait(child: &mut Proc, limit: Duration) -> bool {
    child.wait(limit).success()
}

/// Run `spatial-ee ARGS` to its end within `limit`: (success, log text).
fn run(args: &[&str], log: &Path, limit: Duration) -> (bool, String) {
    let mut child = start(args, log);
    let ok = wait(&mut child, limit);
    (ok, std::fs::read_to_string(log).unwrap_or_default())
}

/// `DIR/sweep.yaml` as JSON values.
fn sweep_yaml(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("sweep.yaml")).expect("sweep.yaml");
    let yaml: serde_yaml::Value = serde_yaml::from_str(&text).expect("sweep.yaml is YAML");
    serde_json::to_value(yaml).expect("as JSON")
}

/// Every run of the sweep in `dir` equals a direct `spatial-ee run` of the
/// family config with the same seed and sets (two at a time).
fn assert_runs_equal_direct_runs(dir: &Path, work: &Path) {
    let table = sweep_yaml(dir);
    let runs = table["runs"].as_array().expect("runs").clone();
    assert_eq!(runs.len(), 4, "the smoke grid has 4 runs");
    let fixed: Vec<String> = table["set"]
        .as_array()
        .expect("set")
        .iter()
        .map(|s| s.as_str().expect("set str").to_string())
        .collect();
    assert!(!fixed.is_empty());
    let base = root().join("configs/event_zones_assigned_energy.yaml");
    for pair in runs.chunks(2) {
        let mut children = Vec::new();
        let mut logs = Vec::new();
        for r in pair {
            let index = r["index"].as_u64().expect("index");
            let out = work.join(format!("direct-{index}"));
            let log = work.join(format!("direct-{index}.log"));
            let mut args: Vec<String> = vec![
                "run".into(),
                base.display().to_string(),
                "--seed".into(),
                r["seed"].as_u64().expect("seed").to_string(),
                "--threads".into(),
                "1".into(),
            ];
            let sets = r["sets"].as_array().expect("sets");
            for s in fixed
                .iter()
                .cloned()
                .chain(sets.iter().map(|v| v.as_str().expect("set").to_string()))
            {
                args.push("--set".into());
                args.push(s);
            }
            args.push("--out".into());
            args.push(out.display().to_string());
            let refs: Vec<&str> = args.iter().map(String::as_str).collect();
            children.push(start(&refs, &log));
            logs.push((out, log, r["dir"].as_str().expect("dir").to_string()));
        }
        for (c, (_, log, _)) in children.iter_mut().zip(&logs) {
            assert!(wait(c, Duration::from_secs(300)), "{}", tail(log));
        }
        for (out, _, rel) in &logs {
            records::assert_same_records(&dir.join(rel), out, "");
        }
    }
}

/// Processes whose command line names `dir` (the sweep's children).
fn processes_naming(dir: &Path) -> Vec<String> {
    let needle = dir.display().to_string();
    let mut found = Vec::new();
    for e in std::fs::read_dir("/proc").expect("/proc").flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if !name.chars().all(|c| c.is_ascii_digit()) {
            continue;
        }
        if let Ok(cmd) = std::fs::read(e.path().join("cmdline")) {
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            if cmd.contains(&needle) {
                found.push(format!("{name}: {cmd}"));
            }
        }
    }
    found
}

fn wait_until(limit: Duration, what: &str, mut ok: impl FnMut() -> bool) {
    let deadline = Instant::now() + limit;
    while !ok() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn checkpoints(dir: &Path) -> usize {
    let mut n = 0;
    for cell in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        for run in std::fs::read_dir(cell.path())
            .into_iter()
            .flatten()
            .flatten()
        {
            if run.path().join("checkpoint.json").exists() {
                n += 1;
            }
        }
    }
    n
}

fn no_warnings(log: &str) {
    for l in log.lines() {
        assert!(
            !l.contains(" WARN ") && !l.contains(" ERROR ") && !l.starts_with("error"),
            "a healthy sweep printed: {l}\n{log}"
        );
    }
}

#[test]
fn the_smoke_sweep_on_two_workers_equals_direct_runs() {
    let work = tmp("sweep", "smoke");
    let dir = work.join("sweep");
    let log = work.join("sweep.log");
    let d = dir.display().to_string();
    let t0 = Instant::now();
    let (ok, text) = run(
        &[
            "sweep",
            "configs/sweeps/smoke.yaml",
            "--out",
            &d,
            "--workers",
            "2",
        ],
        &log,
        Duration::from_secs(600),
    );
    assert!(ok, "{text}");
    eprintln!("smoke sweep: {:.1} s", t0.elapsed().as_secs_f64());
    no_warnings(&text);
    assert!(text.contains("sweep `smoke` done: 4 runs"), "{text}");
    assert!(!dir.join("sweep.lock").exists());
    assert!(dir.join("base.yaml").exists());

    let (ok, status) = run(
        &["sweep", "status", &d],
        &work.join("status.log"),
        Duration::from_secs(60),
    );
    assert!(ok, "{status}");
    assert!(status.contains("4 of 4 runs done"), "{status}");
    assert!(status.contains("zones.count=2"), "{status}");

    assert_runs_equal_direct_runs(&dir, &work);

    // The folder is what `spatial-ee analyze` reads (the contract between
    // the two): every run counts, one row per cell.
    let (ok, text) = run(
        &["analyze", &d],
        &work.join("analyze.log"),
        Duration::from_secs(300),
    );
    assert!(ok, "{text}");
    assert!(text.contains("finished=4"), "{text}");
    let cells = std::fs::read_to_string(dir.join("report/cells.csv")).expect("cells.csv");
    assert_eq!(cells.lines().count(), 1 + 2, "{cells}");
    assert!(dir.join("report/index.html").exists());

    // A second sweep into the same folder is refused, naming it.
    let (ok, text) = run(
        &["sweep", "configs/sweeps/smoke.yaml", "--out", &d],
        &work.join("again.log"),
        Duration::from_secs(60),
    );
    assert!(!ok && text.contains("holds a sweep already"), "{text}");
    // Resuming a finished sweep does nothing and succeeds.
    let (ok, text) = run(
        &["sweep", "--resume", &d],
        &work.join("resume.log"),
        Duration::from_secs(60),
    );
    assert!(ok && text.contains("done: 4 runs"), "{text}");
    let _ = std::fs::remove_dir_all(&work);
}

#[test]
fn a_stopped_and_a_killed_sweep_leave_nothing_running_and_resume_to_the_same_records() {
    let work = tmp("sweep", "resume");
    let dir = work.join("sweep");
    let d = dir.display().to_string();

    // 1. Ctrl-C (SIGINT) in the middle of the first runs.
    let log = work.join("first.log");
    let mut sweep = start(
        &[
            "sweep",
            "configs/sweeps/smoke.yaml",
            "--out",
            &d,
            "--workers",
            "2",
        ],
        &log,
    );
    wait_until(Duration::from_secs(120), "a first checkpoint", || {
        checkpoints(&dir) >= 1
    });
    // A second sweep on the running sweep's folder is refused.
    let (ok, text) = run(
        &["sweep", "--resume", &d],
        &work.join("second.log"),
        Duration::from_secs(60),
    );
    assert!(
        !ok && text.contains("in use by the sweep of process"),
        "{text}"
    );
    let (ok, status) = run(
        &["sweep", "status", &d],
        &work.join("status1.log"),
        Duration::from_secs(60),
    );
    assert!(ok && status.contains("running"), "{status}");

    sweep.signal("INT");
    let ok = wait(&mut sweep, Duration::from_secs(60));
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(!ok, "a stopped sweep exits non-zero:\n{text}");
    assert!(text.contains("sweep --resume"), "{text}");
    wait_until(Duration::from_secs(10), "the children to go", || {
        processes_naming(&dir).is_empty()
    });
    assert!(
        !dir.join("sweep.lock").exists(),
        "the lock goes with the sweep"
    );
    let (_, status) = run(
        &["sweep", "status", &d],
        &work.join("status2.log"),
        Duration::from_secs(60),
    );
    assert!(
        !status.contains("4 of 4 runs done"),
        "stopped too late to prove anything:\n{status}"
    );

    // 2. SIGKILL: no handler runs; the children still go (parent-death
    // signal), and the stale lock and markers do not block the resume.
    let log = work.join("killed.log");
    let mut sweep = start(&["sweep", "--resume", &d, "--workers", "2"], &log);
    let before = checkpoints(&dir);
    wait_until(Duration::from_secs(120), "progress after resuming", || {
        checkpoints(&dir) > before || sweep.exited().is_some()
    });
    // SIGKILL to the sweep alone (Proc::kill would take its children too).
    sweep.signal("KILL");
    wait(&mut sweep, Duration::from_secs(10));
    wait_until(
        Duration::from_secs(15),
        "the orphaned children to die",
        || processes_naming(&dir).is_empty(),
    );

    // 3. Resume to the end.
    let log = work.join("resumed.log");
    let (ok, text) = run(
        &["sweep", "--resume", &d, "--workers", "2"],
        &log,
        Duration::from_secs(600),
    );
    assert!(ok, "{text}");
    no_warnings(&text);
    assert!(text.contains("done: 4 runs"), "{text}");
    assert_runs_equal_direct_runs(&dir, &work);
    let _ = std::fs::remove_dir_all(&work);
}

#[test]
fn bad_grids_are_refused_before_anything_starts() {
    let work = tmp("sweep", "bad");
    let base = root().join("configs/quickstart.yaml");
    let cases = [
        (
            "axes:\n  zones.cont: [1, 2]\nseeds: 2\n",
            "did you mean `zones.count`",
        ),
        (
            "axes:\n  pairing.method: [random, teleport]\nseeds: 2\n",
            "cell `pairing.method=teleport`",
        ),
        ("axes:\n  zones.count: []\nseeds: 2\n", "has no values"),
        (
            "axes:\n  zones.count: [1]\nseed: 2\n",
            "unknown field `seed`",
        ),
    ];
    for (i, (body, want)) in cases.iter().enumerate() {
        let grid = work.join(format!("grid{i}.yaml"));
        std::fs::write(&grid, format!("base: {}\n{body}", base.display())).expect("grid");
        let out = work.join(format!("out{i}"));
        let (ok, text) = run(
            &[
                "sweep",
                &grid.display().to_string(),
                "--out",
                &out.display().to_string(),
            ],
            &work.join(format!("bad{i}.log")),
            Duration::from_secs(60),
        );
        assert!(!ok && text.contains(want), "{body}: {text}");
        assert!(!out.exists(), "nothing is written for a bad grid");
    }
    let _ = std::fs::remove_dir_all(&work);
}

/// `--submit` where sbatch is not on PATH: refused, saying so, with the
/// written script named and how to go on; no job recorded.
#[test]
fn a_submit_without_sbatch_says_what_to_do_with_the_written_script() {
    let work = tmp("sweep", "no-sbatch");
    let dir = work.join("sweep");
    let out = support::output(
        Command::new(exe())
            .args(["sweep", "configs/sweeps/smoke.yaml", "--out"])
            .arg(&dir)
            .args(["--backend", "slurm", "--submit"])
            .env("PATH", work.join("no-bin"))
            .current_dir(root()),
        Duration::from_secs(60),
        &[],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    let script = dir.join("slurm/sweep.sbatch");
    assert!(script.is_file(), "the script is written: {err}");
    for part in [
        "sbatch --parsable",
        "not found on PATH",
        &format!("sbatch {}", script.display()),
        &format!(
            "spatial-ee sweep --resume {} --backend local",
            dir.display()
        ),
    ] {
        assert!(err.contains(part), "{part:?} missing in: {err}");
    }
    assert!(!dir.join("slurm/jobs.json").exists(), "no job recorded");
    let _ = std::fs::remove_dir_all(&work);
}

/// A one-node SLURM cluster (launch_scripts/slurm.sh), stopped on drop.
struct Cluster {
    state: PathBuf,
    conf: String,
}

impl Cluster {
    /// None (the test is skipped, saying why) without Debian's SLURM
    /// packages, unless SPATIAL_EE_REQUIRE_SLURM is set (test.sh sets it).
    fn start(work: &Path) -> Option<Self> {
        for b in ["slurmctld", "slurmd", "sbatch", "munged"] {
            let found = std::env::var_os("PATH")
                .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(b).is_file()));
            if !found {
                // launch_scripts/test.sh installs SLURM and requires it: in
                // CI the cluster path is never skipped.
                assert!(
                    std::env::var_os("SPATIAL_EE_REQUIRE_SLURM").is_none(),
                    "{b} not found, and SPATIAL_EE_REQUIRE_SLURM is set: run SETUP_SLURM=1 bash launch_scripts/setup.sh"
                );
                eprintln!(
                    "skipped: {b} not found (SETUP_SLURM=1 bash launch_scripts/setup.sh installs SLURM)"
                );
                return None;
            }
        }
        // slurm.sh adds an address to lo: only in a namespace of our own.
        require_loopback_only();
        let state = work.join("slurm-state");
        let script = root().join("launch_scripts/slurm.sh");
        let log = work.join("slurm-start.log");
        let out = support::output(
            Command::new("bash").arg(&script).arg("start").arg(&state),
            Duration::from_secs(60),
            &[&log, &state],
        );
        let ok = out.status.success();
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        std::fs::write(&log, &out.stderr).expect("log");
        let cluster = Self {
            state,
            conf: text
                .trim()
                .strip_prefix("export SLURM_CONF=")
                .unwrap_or("")
                .to_string(),
        };
        assert!(
            ok && !cluster.conf.is_empty(),
            "slurm.sh start: {text}\n{}",
            tail(&log)
        );
        Some(cluster)
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(root().join("launch_scripts/slurm.sh"))
            .arg("stop")
            .arg(&self.state)
            .status();
    }
}

fn summaries(dir: &Path) -> usize {
    let mut n = 0;
    for cell in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        for run in std::fs::read_dir(cell.path())
            .into_iter()
            .flatten()
            .flatten()
        {
            if run.path().join("summary.json").exists() {
                n += 1;
            }
            // A run of an array task that failed never writes its summary:
            // say why now rather than wait out the limit.
            if let Ok(failed) = std::fs::read_to_string(run.path().join("sweep-failed.json")) {
                panic!("{} failed:\n{failed}", run.path().display());
            }
        }
    }
    n
}

#[test]
fn the_smoke_sweep_as_a_slurm_job_array_equals_direct_runs() {
    let work = tmp("sweep", "slurm");
    let Some(cluster) = Cluster::start(&work) else {
        return;
    };
    // SLURM_CONF goes to this test's children only.
    let with_conf = |args: &[&str], log: &Path, limit: Duration| -> (bool, String) {
        let f = std::fs::File::create(log).expect("log");
        let mut child = Proc::spawn(
            Command::new(exe())
                .args(args)
                .current_dir(root())
                .env("SLURM_CONF", &cluster.conf)
                .stdout(f.try_clone().expect("clone"))
                .stderr(f),
            &[log],
        );
        let ok = wait(&mut child, limit);
        (ok, std::fs::read_to_string(log).unwrap_or_default())
    };
    let dir = work.join("sweep");
    let d = dir.display().to_string();
    let (ok, text) = with_conf(
        &[
            "sweep",
            "configs/sweeps/smoke.yaml",
            "--out",
            &d,
            "--backend",
            "slurm",
            "--submit",
            "--cpus-per-task",
            "1",
        ],
        &work.join("submit.log"),
        Duration::from_secs(120),
    );
    assert!(ok && text.contains("submitted job array"), "{text}");
    let script = std::fs::read_to_string(dir.join("slurm/sweep.sbatch")).expect("script");
    assert!(script.contains("#SBATCH --array=0-3"), "{script}");
    wait_until(Duration::from_secs(600), "the array's 4 runs", || {
        summaries(&dir) == 4
    });
    let (ok, status) = with_conf(
        &["sweep", "status", &d],
        &work.join("status.log"),
        Duration::from_secs(60),
    );
    assert!(
        ok && status.contains("4 of 4 runs done") && status.contains("slurm job"),
        "{status}"
    );
    assert_runs_equal_direct_runs(&dir, &work);

    // Two missing runs: --resume on the SLURM sweep submits an array of
    // them alone, here both in one task (--runs-per-task 2).
    let table = sweep_yaml(&dir);
    let lost = table["runs"][2]["dir"].as_str().expect("dir").to_string();
    let lost_too = table["runs"][1]["dir"].as_str().expect("dir").to_string();
    std::fs::remove_dir_all(dir.join(&lost)).expect("remove a run");
    std::fs::remove_dir_all(dir.join(&lost_too)).expect("remove a run");

    // On a shared file system a run's marker may name another host, whose
    // pids cannot be checked from here: its SLURM job decides. The first
    // array's task 2 has ended, so run 2 is not running; run 1's marker
    // names a job held in the queue, so it is running elsewhere until that
    // job is cancelled.
    let first_job = std::fs::read_to_string(dir.join("slurm/jobs.json")).expect("jobs.json");
    let first_job: serde_json::Value = serde_json::from_str(&first_job).expect("json");
    let first_job = first_job[0]["job_id"].as_str().expect("job id").to_string();
    // A SLURM command of the cluster's, which must succeed; its stdout.
    let slurm = |program: &str, args: &[&str]| -> String {
        let out = support::output(
            Command::new(program)
                .args(args)
                .env("SLURM_CONF", &cluster.conf),
            Duration::from_secs(30),
            &[],
        );
        assert!(
            out.status.success(),
            "{program} {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    };
    let held = slurm("sbatch", &["--parsable", "--hold", "--wrap", "sleep 1"]);
    let marker = |run: &str, host: &str, job: &str| {
        std::fs::create_dir_all(dir.join(run)).expect("run folder");
        std::fs::write(
            dir.join(run).join("sweep-running.json"),
            serde_json::json!({"pid": 4_000_000, "started": 1, "host": host, "attempt": 1, "slurm_job": job})
                .to_string(),
        )
        .expect("marker");
    };
    marker(&lost, "node-that-left", &format!("{first_job}_2"));
    marker(&lost_too, "busy-node", &held);
    let (ok, plan) = with_conf(
        &["sweep", "--resume", &d, "--dry-run"],
        &work.join("dry-run.log"),
        Duration::from_secs(60),
    );
    let line_of = |index: usize| {
        plan.lines()
            .find(|l| l.split_whitespace().next() == Some(&index.to_string()))
            .unwrap_or_default()
            .to_string()
    };
    assert!(
        ok && line_of(2).ends_with("start") && line_of(1).ends_with("leave (running elsewhere)"),
        "{plan}"
    );
    slurm("scancel", &[&held]);
    wait_until(
        Duration::from_secs(60),
        "the held job's end in squeue",
        || {
            let (ok, plan) = with_conf(
                &["sweep", "--resume", &d, "--dry-run"],
                &work.join("dry-run.log"),
                Duration::from_secs(60),
            );
            ok && plan.lines().filter(|l| l.ends_with("start")).count() == 2
        },
    );
    let (ok, text) = with_conf(
        &["sweep", "--resume", &d, "--submit", "--runs-per-task", "2"],
        &work.join("resubmit.log"),
        Duration::from_secs(120),
    );
    assert!(ok && text.contains("(1 tasks, 2 runs)"), "{text}");
    let script = std::fs::read_to_string(dir.join("slurm/sweep.sbatch")).expect("script");
    assert!(
        script.contains("#SBATCH --array=0-0") && script.contains("  \"1 2\"\n"),
        "{script}"
    );
    wait_until(Duration::from_secs(300), "the resubmitted run", || {
        summaries(&dir) == 4
    });
    let jobs: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("slurm/jobs.json")).expect("jobs.json"),
    )
    .expect("json");
    assert_eq!(jobs.as_array().expect("jobs").len(), 2);
    records::assert_same_records(&dir.join(&lost), &work.join("direct-2"), "");
    records::assert_same_records(&dir.join(&lost_too), &work.join("direct-1"), "");

    // --driver ecosystem on SLURM: the two array tasks run at once on the
    // one node, each ecosystem on a ROS_DOMAIN_ID it leased, and their
    // records equal the in-process runs.
    bin_dir(&["physics_node", "controller_node", "evolution_manager"]);
    let grid = write_eco_grid(&work);
    let eco = work.join("eco");
    let (ok, text) = with_conf(
        &[
            "sweep",
            &grid,
            "--out",
            &eco.display().to_string(),
            "--driver",
            "ecosystem",
            "--controllers",
            "1",
            "--domain-base",
            "60",
            "--backend",
            "slurm",
            "--submit",
            "--cpus-per-task",
            "1",
        ],
        &work.join("eco-submit.log"),
        Duration::from_secs(120),
    );
    assert!(ok && text.contains("(2 tasks, 2 runs)"), "{text}");
    let script = std::fs::read_to_string(eco.join("slurm/sweep.sbatch")).expect("script");
    assert!(
        script.contains("--controllers 1 --domain-base 60"),
        "{script}"
    );
    wait_until(
        Duration::from_secs(600),
        "the ecosystem array's 2 runs",
        || summaries(&eco) == 2,
    );
    let domains = assert_eco_equals_in_process(&grid, &eco, &work);
    // The node has 2 CPUs and each task asks for 1: both ran at once, so
    // their ecosystems needed (and leased) two domains.
    assert_ne!(
        domains[0], domains[1],
        "both tasks' ecosystems on one domain"
    );
    drop(cluster);
    let _ = std::fs::remove_dir_all(&work);
}

/// A short config with a bias, energy and two regulation operators that
/// read the window's trajectories (foraging, a contest by metres walked),
/// quick over DDS.
const ECO_BASE: &str = "name: eco\ngenerations: 2\npopulation: {initial: 6, min: 2, max: 60}\n\
    evaluation: {duration_s: 0.5}\nwindow: {duration_s: 0.6, bias: nearest_neighbor, decimation: 2}\n\
    pairing: {method: proximity, radius: 30}\nreproduction: {spawn_radius: 2}\n\
    energy: {enabled: true}\ndeath: {method: fitness}\n\
    regulation: {foraging: {enabled: true, gain_per_m: 20, max_gain: 10, mating_threshold: 0},\n\
    contest: {enabled: true, capacity: 1.0, by: walked}}\n";

/// Writes a grid of two ecosystem runs (ECO_BASE, seeds 11 and 12) into
/// `work`; returns its path.
fn write_eco_grid(work: &Path) -> String {
    std::fs::write(work.join("eco-base.yaml"), ECO_BASE).expect("base");
    std::fs::write(
        work.join("eco-grid.yaml"),
        "name: eco\nbase: eco-base.yaml\naxes:\n  energy.mating_cost: [10]\nseeds: [11, 12]\n",
    )
    .expect("grid");
    work.join("eco-grid.yaml").display().to_string()
}

/// Runs `grid` in process (2 workers) and checks that each of its runs
/// equals the same run of the ecosystem sweep `eco`; returns the
/// ROS_DOMAIN_ID each ecosystem run's log names.
fn assert_eco_equals_in_process(grid: &str, eco: &Path, work: &Path) -> Vec<u32> {
    let local = work.join("eco-local");
    let (ok, text) = run(
        &[
            "sweep",
            grid,
            "--out",
            &local.display().to_string(),
            "--workers",
            "2",
        ],
        &work.join("eco-local.log"),
        Duration::from_secs(600),
    );
    assert!(ok, "{text}");
    let mut domains = Vec::new();
    for s in ["seed-011", "seed-012"] {
        let rel = Path::new("energy.mating_cost=10").join(s);
        records::assert_same_records(&eco.join(&rel), &local.join(&rel), "");
        // Fitness death keeps 6: fewer after it means the contest acted.
        let csv = std::fs::read_to_string(local.join(&rel).join("generations.csv")).expect("csv");
        assert!(
            csv.lines()
                .skip(1)
                .filter_map(|l| l.split(',').nth(1)?.parse::<usize>().ok())
                .any(|p| p < 6),
            "no contest death in {s}:\n{csv}"
        );
        let log =
            std::fs::read_to_string(eco.join(&rel).join("sweep-stderr.log")).expect("stderr log");
        let domain = log
            .split("(domain ")
            .nth(1)
            .and_then(|t| t.split(')').next())
            .and_then(|d| d.parse().ok())
            .unwrap_or_else(|| panic!("no domain in\n{log}"));
        domains.push(domain);
    }
    domains
}

#[test]
fn two_concurrent_ecosystems_on_their_own_domains_equal_their_in_process_twins() {
    require_loopback_only();
    bin_dir(&[
        "spatial-ee",
        "physics_node",
        "controller_node",
        "evolution_manager",
    ]);
    let work = tmp("sweep", "eco");
    let grid = write_eco_grid(&work);
    let eco = work.join("eco");
    let (ok, text) = run(
        &[
            "sweep",
            &grid,
            "--out",
            &eco.display().to_string(),
            "--workers",
            "2",
            "--driver",
            "ecosystem",
            "--controllers",
            "1",
            "--domain-base",
            "40",
        ],
        &work.join("eco.log"),
        Duration::from_secs(600),
    );
    assert!(ok, "{text}");
    no_warnings(&text);
    // Both ran at once, each on its own domain.
    let mut domains = assert_eco_equals_in_process(&grid, &eco, &work);
    domains.sort_unstable();
    assert_eq!(domains, [40, 41]);
    let _ = std::fs::remove_dir_all(&work);
}
