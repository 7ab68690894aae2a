//! A real ROS 2 Jazzy client against the ecosystem: PyPI's rclpy (on
//! rmw_fastrtps_cpp, the Fast DDS of a default Jazzy install; what the
//! `ros2` command-line tools are built on) in `tests/interop/rclpy_peer.py`
//! sees the graph with one documented type per topic and the documented QoS,
//! echoes the arena and robot topics with the values of the run's records,
//! follows `/clock` with `use_sim_time`, uses the parameter services, decodes
//! `/evolution/*` and `/lockstep/*` with the types `colcon build` generates
//! from `msgs/`, and drives the demo. Also: a healthy main job prints no
//! ERROR or WARN line, rosidl's type hashes equal the project's, and
//! `bench dds` measures the lockstep with an rclpy observer attached.
//!
//! Needs the release binaries, `.venv` with requirements-ros.txt and the
//! colcon build of msgs/ (launch_scripts/setup.sh makes both) and runs
//! inside the loopback-only namespace of launch_scripts/test.sh. Every child
//! has a deadline; the tests run one at a time (they share 2 cores).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

mod support;

use support::root;

/// One of these tests at a time: each starts a set of DDS processes.
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn python() -> PathBuf {
    support::venv_python()
}

/// The colcon install of spatial_ee_msgs (launch_scripts/setup.sh builds it).
fn colcon_install() -> PathBuf {
    let p = root().join("target/colcon/install/spatial_ee_msgs");
    assert!(
        p.join("share/spatial_ee_msgs/msg").exists(),
        "{} missing: run launch_scripts/setup.sh (it runs `colcon build` of msgs/)",
        p.display()
    );
    p
}

/// A child whose stdout and stderr go to files, killed when dropped.
struct Proc {
    child: Option<Child>,
    log: PathBuf,
    what: String,
}

impl Proc {
    fn start(what: &str, cmd: &mut Command, log: &Path) -> Self {
        let out = std::fs::File::create(log).expect("log file");
        let err = out.try_clone().expect("log file");
        let child = cmd
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .spawn()
            .unwrap_or_else(|e| panic!("starting {what}: {e}"));
        Self {
            child: Some(child),
            log: log.to_path_buf(),
            what: what.into(),
        }
    }

    fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    fn tail(&self) -> String {
        let text = self.log_text();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(40)..].join("\n")
    }

    fn running(&mut self) -> bool {
        self.child
            .as_mut()
            .is_some_and(|c| c.try_wait().expect("try_wait").is_none())
    }

    /// Wait for the exit within `limit`; on timeout kill it and fail with
    /// the log's tail.
    fn wait(&mut self, limit: Duration) -> std::process::ExitStatus {
        let started = Instant::now();
        let child = self.child.as_mut().expect("a child");
        loop {
            if let Some(status) = child.try_wait().expect("try_wait") {
                self.child = None;
                return status;
            }
            if started.elapsed() > limit {
                let _ = child.kill();
                let _ = child.wait();
                self.child = None;
                panic!(
                    "{} still running after {limit:?}; killed. Log tail:\n{}",
                    self.what,
                    self.tail()
                );
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// SIGTERM (ecosystem.sh then stops every node it started), then wait.
    fn stop(&mut self, limit: Duration) -> std::process::ExitStatus {
        if let Some(c) = &self.child {
            let _ = Command::new("kill")
                .args(["-TERM", &c.id().to_string()])
                .status();
        }
        self.wait(limit)
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Some(c) = &mut self.child {
            let _ = Command::new("kill")
                .args(["-TERM", &c.id().to_string()])
                .status();
            std::thread::sleep(Duration::from_millis(1500));
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn domain(offset: u32) -> String {
    (20 + (std::process::id() + offset) % 200).to_string()
}

/// Lines of `text` that a healthy run must not print.
fn bad_lines(text: &str) -> Vec<String> {
    text.lines()
        .filter(|l| l.contains("ERROR") || l.contains("WARN"))
        .map(str::to_owned)
        .collect()
}

#[test]
fn healthy_main_job_prints_no_error_or_warn_line() {
    support::require_loopback_only();
    let _one = serial();
    let dir = support::tmp("rclpy", "healthy");
    let out = dir.join("run");
    let mut run = Proc::start(
        "launch_scripts/run.sh",
        Command::new("bash")
            .arg(root().join("launch_scripts/run.sh"))
            .args(["--set", "generations=1", "--out"])
            .arg(&out)
            .env("ROS_DOMAIN_ID", domain(0))
            .env_remove("RUST_LOG")
            .env_remove("ROS_DISTRO"),
        &dir.join("console.txt"),
    );
    let status = run.wait(Duration::from_secs(600));
    let console = run.log_text();
    assert!(status.success(), "run.sh failed:\n{}", run.tail());
    assert!(
        console.contains("\"outcome\": \"completed\""),
        "no summary:\n{console}"
    );
    let bad = bad_lines(&console);
    assert!(bad.is_empty(), "the console shows:\n{}", bad.join("\n"));
    let logs: Vec<PathBuf> = std::fs::read_dir(out.join("logs"))
        .expect("OUT/logs")
        .map(|e| e.expect("entry").path())
        .collect();
    assert!(logs.len() >= 3, "node logs: {logs:?}");
    for log in logs {
        let text = std::fs::read_to_string(&log).expect("log");
        let bad = bad_lines(&text);
        assert!(
            bad.is_empty(),
            "{} shows:\n{}",
            log.display(),
            bad.join("\n")
        );
    }
}

/// The test config: short windows so that several pass during the echo;
/// many generations so the run outlives the peer (it is stopped after).
const SETS: &[&str] = &[
    "generations=500",
    "evaluation.duration_s=0.5",
    "window.duration_s=2",
    "window.trajectory_interval_s=0.5",
];

#[test]
fn rclpy_sees_echoes_and_queries_the_ecosystem() {
    support::require_loopback_only();
    let _one = serial();
    let py = python();
    let install = colcon_install();
    let dir = support::tmp("rclpy", "eco");
    let out = dir.join("run");
    let dom = domain(1);
    let mut eco_cmd = Command::new("bash");
    eco_cmd
        .arg(root().join("launch_scripts/ecosystem.sh"))
        .arg(root().join("configs/quickstart.yaml"))
        .arg("--out")
        .arg(&out)
        .args(["--controllers", "2", "--record"])
        .arg(dir.join("bag"))
        .env("SPATIAL_EE_BIN_DIR", support::bin_dir(&["physics_node"]))
        .env("ROS_DOMAIN_ID", &dom);
    for s in SETS {
        eco_cmd.args(["--set", s]);
    }
    let mut eco = Proc::start("ecosystem.sh", &mut eco_cmd, &dir.join("ecosystem.txt"));
    let started = Instant::now();
    let site = install.join("lib/python3.11/site-packages");
    let lib = install.join("lib");
    let mut peer = Proc::start(
        "rclpy_peer.py ecosystem",
        Command::new(&py)
            .arg(root().join("tests/interop/rclpy_peer.py"))
            .args(["ecosystem", "--timeout", "240", "--slots", "8"])
            .args(["--processes", "2", "--seed", "1", "--window-s", "2"])
            .args(["--interval-s", "0.5", "--echo-s", "8", "--generated"])
            .arg("--readme")
            .arg(root().join("msgs/README.md"))
            .arg("--run")
            .arg(&out)
            .current_dir(root())
            .env("ROS_DOMAIN_ID", &dom)
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env_remove("ROS_LOCALHOST_ONLY")
            .env("PYTHONPATH", &site)
            .env("LD_LIBRARY_PATH", &lib),
        &dir.join("peer.txt"),
    );
    let status = peer.wait(Duration::from_secs(300));
    let report = peer.log_text();
    let eco_alive = eco.running();
    let eco_status = eco.stop(Duration::from_secs(30));
    assert!(
        status.success(),
        "rclpy peer failed after {:?}:\n{report}\necosystem:\n{}\nphysics log:\n{}",
        started.elapsed(),
        eco.tail(),
        std::fs::read_to_string(out.join("logs/physics.log")).unwrap_or_default()
    );
    assert!(eco_alive, "the ecosystem ended early:\n{}", eco.tail());
    // 143: stopped by the SIGTERM above, as ecosystem.sh documents.
    assert_eq!(eco_status.code(), Some(143), "{}", eco.tail());
    for line in [
        "nodes:",
        "graph:",
        "parameters /physics",
        "parameters /evolution_manager",
        "generated types:",
        "clock:",
        "poses:",
        "markers:",
        "robot_0:",
        "sim time:",
        "ok",
    ] {
        assert!(report.contains(line), "missing `{line}` in:\n{report}");
    }
    println!("{report}");
}

#[test]
fn rclpy_drives_the_demo() {
    support::require_loopback_only();
    let _one = serial();
    let py = python();
    let dir = support::tmp("rclpy", "drive");
    let dom = domain(2);
    let bins = support::bin_dir(&["physics_node"]);
    let mut node = Proc::start(
        "physics_node --demo-robots 2",
        Command::new(bins.join("physics_node"))
            .arg("--config")
            .arg(root().join("configs/quickstart.yaml"))
            .args(["--demo-robots", "2", "--demo-seconds", "120", "--realtime"])
            .env("ROS_DOMAIN_ID", &dom)
            .env("ROS_LOCALHOST_ONLY", "1"),
        &dir.join("physics.txt"),
    );
    let mut peer = Proc::start(
        "rclpy_peer.py drive",
        Command::new(&py)
            .arg(root().join("tests/interop/rclpy_peer.py"))
            .args(["drive", "--timeout", "60"])
            .env("ROS_DOMAIN_ID", &dom)
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env_remove("ROS_LOCALHOST_ONLY"),
        &dir.join("peer.txt"),
    );
    let status = peer.wait(Duration::from_secs(90));
    let report = peer.log_text();
    std::thread::sleep(Duration::from_millis(300));
    let alive = node.running();
    let log = node.log_text();
    node.stop(Duration::from_secs(10));
    assert!(
        status.success(),
        "rclpy peer failed:\n{report}\nphysics_node:\n{log}"
    );
    assert!(
        alive,
        "physics_node died (a malformed command must not crash it):\n{log}"
    );
    assert!(report.contains("command applied:"), "{report}");
    assert!(
        log.contains("command dropped") && log.contains("dropped="),
        "the wrong-length command was not refused and counted:\n{log}"
    );
    println!("{report}");
}

#[test]
fn rosidl_type_hashes_equal_the_projects() {
    let install = colcon_install();
    let dir = install.join("share/spatial_ee_msgs/msg");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("msg folder") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).expect("json")).expect("json");
        let first = &doc["type_hashes"][0];
        let name = first["type_name"].as_str().expect("type_name");
        let hash = first["hash_string"].as_str().expect("hash_string");
        assert_eq!(
            msgs::type_hash(name).as_deref(),
            Some(hash),
            "{name}: rosidl's hash differs from msgs/src/type_hash.rs"
        );
        n += 1;
    }
    assert_eq!(n, 11, "one .json per message of msgs/msg/");
}

#[test]
fn bench_dds_measures_an_rclpy_observer() {
    support::require_loopback_only();
    let _one = serial();
    let py = python();
    let dir = support::tmp("rclpy", "bench");
    let bins = support::bin_dir(&["spatial-ee-bench", "physics_node", "controller_node"]);
    let mut bench = Proc::start(
        "spatial-ee-bench dds",
        Command::new(bins.join("spatial-ee-bench"))
            .args([
                "dds",
                "--robots",
                "4",
                "--window-s",
                "1",
                "--subnet-rounds",
                "0",
            ])
            .arg("--rclpy-python")
            .arg(&py)
            .arg("--rclpy-peer")
            .arg(root().join("tests/interop/rclpy_peer.py")),
        &dir.join("bench.txt"),
    );
    let status = bench.wait(Duration::from_secs(300));
    let text = bench.log_text();
    assert!(status.success(), "bench dds failed:\n{}", bench.tail());
    // The JSON object (pretty-printed, `{` and `}` alone on their lines)
    // among the log lines on stderr.
    let lines: Vec<&str> = text.lines().collect();
    let open = lines.iter().position(|l| *l == "{").expect("a JSON object");
    let close = open
        + lines[open..]
            .iter()
            .position(|l| *l == "}")
            .expect("its end");
    let v: serde_json::Value =
        serde_json::from_str(&lines[open..=close].join("\n")).expect("one JSON object");
    for d in [1, 10] {
        let arm = &v[format!("rclpy_observer_decimation_{d}")];
        let received = arm["joint_states_received"].as_u64().expect("received");
        let published = arm["joint_states_published"].as_u64().expect("published");
        assert!(
            received > 0 && received <= published,
            "decimation {d}: {received} of {published} joint states:\n{text}"
        );
        assert!(arm["ratio_vs_dds_unobserved"].as_f64().expect("ratio") > 0.0);
        assert_eq!(arm["identical_end_poses"], true, "{text}");
    }
}

/// An external slot: `ecosystem.sh --external-slot 1` starts no
/// controller for slot 1 and an rclpy node (`examples/external_controller.py`,
/// the documented minimal example) drives it in lockstep with a fixed sine
/// gait, stamped answers; the records equal, byte for byte, those of
/// `spatial-ee run` with `slots.open_loop: [1]` (the same gait in process),
/// but for who drove the slot; and the gait really moved the robot (its
/// path differs from the genome-driven run's).
#[test]
fn an_rclpy_node_drives_an_external_slot_as_the_open_loop_gait_does() {
    support::require_loopback_only();
    let _one = serial();
    let py = python();
    let dir = support::tmp("rclpy", "external");
    let bins = support::bin_dir(&[
        "spatial-ee",
        "physics_node",
        "controller_node",
        "evolution_manager",
    ]);
    let cfg = dir.join("external.yaml");
    std::fs::write(
        &cfg,
        "name: external\nseed: 5\ngenerations: 2\npopulation: {initial: 5, min: 2, max: 60}\n\
         evaluation: {duration_s: 0.5}\n\
         window: {duration_s: 1.5, bias: nearest_neighbor, decimation: 2, trajectory_interval_s: 0.25}\n\
         pairing: {method: proximity, radius: 30}\nreproduction: {spawn_radius: 2}\n\
         death: {method: fitness}\n",
    )
    .expect("config");
    let in_process = |out: &Path, sets: &[&str]| {
        let mut cmd = Command::new(bins.join("spatial-ee"));
        cmd.arg("run").arg(&cfg).arg("--out").arg(out);
        for s in sets {
            cmd.args(["--set", s]);
        }
        let o = support::output(&mut cmd, Duration::from_secs(120), &[]);
        support::ok(&o, "spatial-ee run");
    };
    let open_loop = dir.join("open-loop");
    in_process(&open_loop, &["slots.open_loop=[1]"]);
    let genome_driven = dir.join("genome");
    in_process(&genome_driven, &[]);

    let dom = domain(3);
    let mut gait = Proc::start(
        "external_controller.py --slot 1",
        Command::new(&py)
            .arg(root().join("examples/external_controller.py"))
            .args(["--slot", "1", "--timeout", "200"])
            .env("ROS_DOMAIN_ID", &dom)
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env_remove("ROS_LOCALHOST_ONLY"),
        &dir.join("gait.txt"),
    );
    // Barrier: its endpoints exist before the ecosystem starts (the
    // physics node then matches them at once).
    let ready = support::poll(Duration::from_secs(60), Duration::from_millis(50), || {
        gait.log_text().contains("ready").then_some(())
    });
    assert!(
        ready.is_some(),
        "the gait node never got ready:\n{}",
        gait.tail()
    );
    let dds = dir.join("external");
    let logs = dds.join("logs");
    let out = support::output(
        Command::new("bash")
            .arg(root().join("launch_scripts/ecosystem.sh"))
            .arg(&cfg)
            .arg("--out")
            .arg(&dds)
            .args(["--controllers", "2", "--external-slot", "1"])
            .env("SPATIAL_EE_BIN_DIR", &bins)
            .env("ROS_DOMAIN_ID", &dom),
        Duration::from_secs(180),
        &[&logs],
    );
    let log_text = support::log_tails(std::slice::from_ref(&logs));
    support::ok(
        &out,
        &format!("ecosystem.sh\n{log_text}\ngait node:\n{}", gait.tail()),
    );
    let status = gait.stop(Duration::from_secs(20));
    let report = gait.log_text();
    assert!(status.success(), "the gait node failed:\n{report}");
    assert!(
        report.contains("window start answered") && report.contains("commands sent:"),
        "{report}"
    );

    assert_eq!(
        support::rows_without_wall(&open_loop),
        support::rows_without_wall(&dds),
        "generations.csv differs\n{log_text}"
    );
    for f in ["genomes.jsonl", "matings.jsonl", "trajectories.jsonl"] {
        let a = std::fs::read(open_loop.join(f)).expect("in-process record");
        let b = std::fs::read(dds.join(f)).expect("ecosystem record");
        assert!(a == b, "{f} differs from the open-loop run's\n{log_text}");
    }
    // The records say who drove the slot: the only difference.
    let events = |d: &Path| std::fs::read_to_string(d.join("events.jsonl")).expect("events");
    assert_eq!(
        events(&open_loop).replace(r#""driver":"open_loop""#, r#""driver":"external""#),
        events(&dds)
    );
    assert!(
        events(&dds).contains(r#""driver":"external","id":"#),
        "{}",
        events(&dds)
    );
    assert!(
        std::fs::read(genome_driven.join("trajectories.jsonl")).expect("records")
            != std::fs::read(dds.join("trajectories.jsonl")).expect("records"),
        "the external gait changed nothing: the slot's robot walked as its genome does"
    );
    // A healthy run: no late command, no WARN or ERROR in any node log, and
    // no controller node for slot 1.
    for entry in std::fs::read_dir(&logs).expect("logs") {
        let path = entry.expect("entry").path();
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        let bad = bad_lines(&text);
        assert!(bad.is_empty(), "{}:\n{}", path.display(), bad.join("\n"));
    }
    // Process 1 of 2 owns slots 1 and 3 of the 5; it hosts only 3.
    let c1 = std::fs::read_to_string(logs.join("controller_1.log")).expect("controller log");
    assert!(
        c1.contains("controllers ready") && c1.contains("slots=[3]") && !c1.contains("slots=[1"),
        "{c1}"
    );
    let physics = std::fs::read_to_string(logs.join("physics.log")).expect("physics log");
    assert!(physics.contains("external slots"), "{physics}");
    let _ = std::fs::remove_dir_all(&dir);
}
