//! A run spread over machines: three simulated hosts (network namespaces
//! on one bridge, made by `launch_scripts/subnet.sh` inside the
//! loopback-only namespace the suite runs in) hold the physics node, the
//! controller processes and the manager, each started by
//! `ecosystem.sh --only` with subnet discovery; the run's records equal its
//! in-process twin, over clean links and over links that lose 5% of the
//! packets and hold each for 2 ms (iptables, NFQUEUE), and
//! the hosts without the manager stop by themselves at the run's end; on a
//! subnet that carries no multicast, `ROS_STATIC_PEERS` alone finds them.
//! Secured by an SROS2 keystore (`ecosystem.sh --secure`), the run still
//! equals its twin while a participant without credentials on a fourth
//! host sees nothing of it and its forged samples change nothing, and a
//! capture of the links holds no genome JSON or joint name (which the
//! capture of the plain run holds); a node whose permissions lack a topic,
//! or that has no enclave, refuses to start and says why.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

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

/// A short experiment with zones, a bias and energy (as the ecosystem
/// test's), so that every message kind crosses the links.
const SHORT: &str = "name: hosts\nseed: 12\ngenerations: 2\npopulation: {initial: 6, min: 2, max: 60}\n\
    evaluation: {duration_s: 0.5}\nwindow: {duration_s: 0.6, bias: nearest_neighbor, decimation: 2}\n\
    pairing: {method: proximity, radius: 30}\nreproduction: {spawn_radius: 2}\n\
    energy: {enabled: true}\ndeath: {method: fitness}\n";

/// The namespaces of one simulated subnet, removed on drop.
struct Subnet {
    name: String,
}

impl Subnet {
    fn up(name: &str, hosts: usize, extra: &[&str]) -> Self {
        let out = support::output(
            Command::new("bash")
                .arg(root().join("launch_scripts/subnet.sh"))
                .args(["up", name, &hosts.to_string()])
                .args(extra)
                .env("SPATIAL_EE_BIN_DIR", bin_dir()),
            Duration::from_secs(60),
            &[],
        );
        let subnet = Self { name: name.into() };
        support::ok(&out, "subnet.sh up");
        subnet
    }

    /// `ip netns exec HOST bash ecosystem.sh ARGS...` with subnet discovery.
    fn ecosystem(
        &self,
        host: usize,
        args: &[String],
        domain: u32,
        env: &[(&str, &str)],
        log: &Path,
    ) -> Proc {
        let f = std::fs::File::create(log).expect("log");
        Proc::spawn(
            Command::new("ip")
                .envs(env.iter().copied())
                .args(["netns", "exec", &format!("{}-h{host}", self.name)])
                .arg("bash")
                .arg(root().join("launch_scripts/ecosystem.sh"))
                .args(args)
                .env("SPATIAL_EE_BIN_DIR", bin_dir())
                .env("ROS_DOMAIN_ID", domain.to_string())
                .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
                .env_remove("ROS_LOCALHOST_ONLY")
                .stdout(f.try_clone().expect("log"))
                .stderr(f),
            &[log],
        )
    }
}

impl Subnet {
    /// Packets the lossy link dropped on their way into `host`.
    fn dropped(&self, host: usize) -> u64 {
        let out = support::output(
            Command::new("ip")
                .args(["netns", "exec", &format!("{}-h{host}", self.name)])
                .args(["iptables", "-L", "INPUT", "-v", "-n", "-x"]),
            Duration::from_secs(20),
            &[],
        );
        support::ok(&out, "iptables -L");
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|l| l.contains("DROP") && l.contains("statistic"))
            .filter_map(|l| l.split_whitespace().next()?.parse::<u64>().ok())
            .sum()
    }
}

impl Subnet {
    /// Packets host `host` queued for its link delayer (`subnet.sh
    /// --delay-ms`), and whether that delayer still runs: with
    /// `--queue-bypass`, packets pass undelayed once it is gone.
    fn delayed(&self, host: usize) -> (u64, bool) {
        let out = support::output(
            Command::new("ip")
                .args(["netns", "exec", &format!("{}-h{host}", self.name)])
                .args(["iptables", "-L", "OUTPUT", "-v", "-n", "-x"]),
            Duration::from_secs(20),
            &[],
        );
        support::ok(&out, "iptables -L OUTPUT");
        let queued = String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|l| l.contains("NFQUEUE"))
            .filter_map(|l| l.split_whitespace().next()?.parse::<u64>().ok())
            .sum();
        let pid_file = std::env::temp_dir()
            .join(format!("spatial-ee-subnet-{}", self.name))
            .join(format!("h{host}.pid"));
        let alive = std::fs::read_to_string(pid_file)
            .ok()
            .and_then(|p| p.trim().parse::<u32>().ok())
            .is_some_and(support::alive);
        (queued, alive)
    }
}

impl Drop for Subnet {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(root().join("launch_scripts/subnet.sh"))
            .args(["down", &self.name])
            .status();
    }
}

/// The hosts of a run spread over the subnet, and their consoles.
struct Split {
    physics: Proc,
    controllers: Proc,
    manager: Proc,
    consoles: [PathBuf; 3],
    out: PathBuf,
}

impl Split {
    /// The run of `cfg` spread over hosts 1 (physics), 2 (two controller
    /// processes) and 3 (the manager, writing `out/run`), started in the
    /// order the README gives.
    /// `extra`: more options of every host's `ecosystem.sh`.
    fn start(
        subnet: &Subnet,
        cfg: &Path,
        out: &Path,
        domain: u32,
        env: &[(&str, &str)],
        extra: &[&str],
    ) -> Self {
        let cfg = cfg.to_str().expect("utf-8");
        let dir = |d: &str| out.join(d).display().to_string();
        let consoles = [out.join("h1.log"), out.join("h2.log"), out.join("h3.log")];
        let common = |only: &'static str, d: String| -> Vec<String> {
            [cfg, "--controllers", "2", "--only", only, "--out"]
                .iter()
                .map(|s| s.to_string())
                .chain([d])
                .chain(extra.iter().map(|s| s.to_string()))
                .collect()
        };
        let a = common("physics", dir("physics-host"));
        let mut physics = subnet.ecosystem(1, &a, domain, env, &consoles[0]);
        let physics_log = out.join("physics-host/logs/physics.log");
        let up = support::poll(Duration::from_secs(60), Duration::from_millis(100), || {
            std::fs::read_to_string(&physics_log)
                .ok()
                .filter(|t| t.contains("serving evaluations and windows"))
        });
        if up.is_none() {
            physics.assert_running();
            panic!("physics not up in 60 s\n{}", physics.report());
        }
        let b = common("controllers", dir("controller-host"));
        let controllers = subnet.ecosystem(2, &b, domain, env, &consoles[1]);
        let c = common("manager", dir("run"));
        let manager = subnet.ecosystem(3, &c, domain, env, &consoles[2]);
        Self {
            physics,
            controllers,
            manager,
            consoles,
            out: out.to_path_buf(),
        }
    }

    /// The tails of every node's log.
    fn logs(&self) -> String {
        support::log_tails(&[
            self.out.join("physics-host/logs"),
            self.out.join("controller-host/logs"),
            self.out.join("run/logs"),
        ])
    }

    fn console(&self, host: usize) -> String {
        std::fs::read_to_string(&self.consoles[host - 1]).unwrap_or_default()
    }
}

impl Split {
    /// The run to its end: every host exits 0 (the ones without the
    /// manager by themselves); each host's console.
    fn finish(mut self) -> [String; 3] {
        let status = self.manager.wait(Duration::from_secs(300));
        assert!(
            status.success(),
            "the manager's host: {status}\n{}",
            self.logs()
        );
        // The others saw the run's end and stopped by themselves.
        for what in ["physics", "controllers"] {
            let p = if what == "physics" {
                &mut self.physics
            } else {
                &mut self.controllers
            };
            let status = p.wait(Duration::from_secs(60));
            assert!(
                status.success(),
                "the {what} host: {status}\n{}",
                self.logs()
            );
        }
        [self.console(1), self.console(2), self.console(3)]
    }
}

fn in_process(cfg: &Path, out: &Path) {
    let result = support::output(
        Command::new(bin_dir().join("spatial-ee")).args([
            "run",
            cfg.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ]),
        Duration::from_secs(120),
        &[],
    );
    support::ok(&result, "spatial-ee run");
}

fn healthy(console: &str, host: &str) {
    for line in console.lines() {
        assert!(
            !line.contains("ERROR") && !line.contains("WARN"),
            "the {host} host printed an alarming line: {line}\n{console}"
        );
    }
}

/// The test's folder, holding the config and its in-process twin `twin/`.
fn setup(name: &str) -> (PathBuf, PathBuf) {
    support::require_loopback_only();
    let dir = support::tmp("hosts", name);
    let cfg = dir.join("short.yaml");
    std::fs::write(&cfg, SHORT).expect("config");
    in_process(&cfg, &dir.join("twin"));
    (dir, cfg)
}

#[test]
fn a_run_over_three_hosts_equals_its_in_process_twin() {
    let (dir, cfg) = setup("clean");
    let subnet = Subnet::up(&format!("see{}c", std::process::id()), 3, &[]);
    let domain = 20 + std::process::id() % 100;
    let capture = Capture::start(&subnet, 1, &dir.join("plain.pcap"));
    let split = Split::start(
        &subnet,
        &cfg,
        &dir,
        domain,
        &[],
        &["--lockstep", "per-robot"],
    );
    // What the secured run hides from it, this one shows it.
    let peer_log = dir.join("listener.log");
    let mut peer = intruder(&subnet, 3, domain, 8, true, &peer_log);
    let consoles = split.finish();
    let status = peer.wait(Duration::from_secs(120));
    let report = std::fs::read_to_string(&peer_log).unwrap_or_default();
    assert!(status.success(), "the listener: {status}\n{report}");
    let seen = intruder_report(&report);
    for topic in ["/evolution/roster", "/robot_0/joint_states"] {
        assert!(
            seen["topics_seen"]
                .as_array()
                .is_some_and(|t| t.iter().any(|x| x == topic)),
            "the listener did not see {topic}: {seen}"
        );
    }
    assert!(
        seen["received"]["/robot_0/joint_states"]
            .as_u64()
            .unwrap_or(0)
            > 0,
        "{seen}"
    );
    records::assert_same_records(&dir.join("twin"), &dir.join("run"), "");
    for (console, host) in consoles.iter().zip(["physics", "controllers", "manager"]) {
        healthy(console, host);
    }
    // What the secured run's capture must not hold is there in the clear.
    let bytes = capture.stop();
    for plain in PLAINTEXT {
        assert!(
            contains(&bytes, plain),
            "the plain run's capture ({} bytes) lacks {plain:?}",
            bytes.len()
        );
    }
    assert!(consoles[0].contains("the run ended"), "{}", consoles[0]);
    assert!(consoles[1].contains("the run ended"), "{}", consoles[1]);
    // The nodes ran where they were told to, and only there.
    assert!(!dir.join("physics-host/logs/evolution_manager.log").exists());
    assert!(!dir.join("run/logs/physics.log").exists());
    assert!(dir.join("controller-host/logs/controller_1.log").exists());
    drop(subnet);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_over_links_that_lose_five_percent_and_delay_2_ms_equals_its_in_process_twin() {
    let (dir, cfg) = setup("lossy");
    let subnet = Subnet::up(
        &format!("see{}l", std::process::id()),
        3,
        &["--loss", "5", "--delay-ms", "2"],
    );
    let domain = 140 + std::process::id() % 80;
    let consoles = Split::start(&subnet, &cfg, &dir, domain, &[], &[]).finish();
    records::assert_same_records(&dir.join("twin"), &dir.join("run"), "");
    healthy(&consoles[2], "manager");
    for host in 1..=3 {
        assert!(
            subnet.dropped(host) > 0,
            "the link into host {host} lost nothing"
        );
        let (queued, alive) = subnet.delayed(host);
        assert!(
            queued > 0 && alive,
            "host {host}'s link delayer: {queued} packets queued, running: {alive}"
        );
    }
    drop(subnet);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn on_a_subnet_without_multicast_static_peers_alone_find_the_nodes() {
    let (dir, cfg) = setup("static");
    let subnet = Subnet::up(
        &format!("see{}s", std::process::id()),
        3,
        &["--no-multicast"],
    );
    let domain = 60 + std::process::id() % 80;
    let peers = [("ROS_STATIC_PEERS", "10.77.0.1;10.77.0.2;10.77.0.3")];
    let consoles = Split::start(&subnet, &cfg, &dir, domain, &peers, &[]).finish();
    records::assert_same_records(&dir.join("twin"), &dir.join("run"), "");
    healthy(&consoles[2], "manager");
    drop(subnet);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn static_peers_on_another_host_with_localhost_discovery_are_refused_by_name() {
    support::require_loopback_only();
    let out = support::output(
        Command::new(bin_dir().join("physics_node"))
            .args(["--config", "configs/quickstart.yaml"])
            .current_dir(root())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env("ROS_STATIC_PEERS", "10.77.0.9"),
        Duration::from_secs(30),
        &[],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(
        stderr.contains("ROS_STATIC_PEERS")
            && stderr.contains("10.77.0.9")
            && stderr.contains("SUBNET"),
        "{stderr}"
    );
}

#[test]
fn when_the_manager_dies_the_other_hosts_stop_with_an_error() {
    let (dir, _) = setup("gone");
    // Long enough to be running when its manager is killed.
    let cfg = dir.join("long.yaml");
    std::fs::write(&cfg, SHORT.replace("generations: 2", "generations: 200")).expect("config");
    let subnet = Subnet::up(&format!("see{}g", std::process::id()), 3, &[]);
    let domain = 100 + std::process::id() % 80;
    let mut split = Split::start(&subnet, &cfg, &dir, domain, &[], &[]);
    support::wait_rows(
        &dir.join("run"),
        1,
        &mut split.manager,
        Duration::from_secs(120),
    );
    let victim = support::node_pid(&split.manager, "evolution_manager");
    support::signal(&[victim], "KILL");
    // Discovery forgets a participant that stopped talking after its
    // lease (50 s); then the nodes elsewhere give up.
    for (host, what) in [(1, "physics"), (2, "controllers")] {
        let p = if host == 1 {
            &mut split.physics
        } else {
            &mut split.controllers
        };
        let status = p.wait(Duration::from_secs(120));
        assert!(
            !status.success(),
            "the {what} host exited 0 without the run's end\n{}",
            split.logs()
        );
    }
    let logs = split.logs();
    assert!(
        logs.contains("is gone without the run's outcome"),
        "the nodes say why they stop:\n{logs}"
    );
    drop(split);
    drop(subnet);
    let _ = std::fs::remove_dir_all(&dir);
}

/// What a capture of a run's links holds in the clear unless the run is
/// secured: genome JSON (the roster's and the requests' genomes) and a
/// joint name (every `/robot_<k>/joint_states` of the per-robot lockstep).
const PLAINTEXT: [&str; 3] = ["\"src\":", "\"inn\":", "fl_flipper"];

fn contains(hay: &[u8], needle: &str) -> bool {
    hay.windows(needle.len()).any(|w| w == needle.as_bytes())
}

/// `tcpdump` on every interface of one simulated host, to a file.
struct Capture {
    proc: Proc,
    file: PathBuf,
}

impl Capture {
    fn start(subnet: &Subnet, host: usize, file: &Path) -> Self {
        let log = file.with_extension("log");
        let f = std::fs::File::create(&log).expect("log");
        let proc = Proc::spawn(
            Command::new("ip")
                .args(["netns", "exec", &format!("{}-h{host}", subnet.name)])
                .args(["tcpdump", "-i", "any", "-U", "-s", "0", "-Z", "root", "-w"])
                .arg(file)
                .stdout(f.try_clone().expect("log"))
                .stderr(f),
            &[&log],
        );
        let listening = support::poll(Duration::from_secs(20), Duration::from_millis(50), || {
            std::fs::read_to_string(&log)
                .ok()
                .filter(|t| t.contains("listening on"))
        });
        assert!(
            listening.is_some(),
            "tcpdump did not start\n{}",
            proc.report()
        );
        Self {
            proc,
            file: file.to_path_buf(),
        }
    }

    /// Stops it (SIGINT, so it flushes) and gives the capture's bytes.
    fn stop(mut self) -> Vec<u8> {
        self.proc.signal("INT");
        let status = self.proc.wait(Duration::from_secs(20));
        assert!(
            status.success(),
            "tcpdump: {status}\n{}",
            self.proc.report()
        );
        std::fs::read(&self.file).expect("capture")
    }
}

/// What the intruder printed: received samples, topics and nodes seen.
fn intruder_report(report: &str) -> serde_json::Value {
    let line = report
        .lines()
        .find(|l| l.starts_with('{'))
        .unwrap_or_else(|| panic!("no JSON from the intruder\n{report}"));
    serde_json::from_str(line).expect("intruder JSON")
}

/// A keystore for the node set made by `keystore.sh` in `dir`.
fn keystore(dir: &Path, extra: &[&str]) -> PathBuf {
    let ks = dir.join("keystore");
    let out = support::output(
        Command::new("bash")
            .arg(root().join("launch_scripts/keystore.sh"))
            .arg(&ks)
            .args(["--controllers", "2"])
            .args(extra),
        Duration::from_secs(120),
        &[],
    );
    support::ok(&out, "keystore.sh");
    ks
}

/// The rclpy peer (Fast DDS from PyPI, which has no security plugins) on
/// host `host`, in its mode `intrude`.
/// With `listen`, it only listens (no forged samples).
fn intruder(
    subnet: &Subnet,
    host: usize,
    domain: u32,
    seconds: u32,
    listen: bool,
    log: &Path,
) -> Proc {
    let install = root().join("target/colcon/install/spatial_ee_msgs");
    let f = std::fs::File::create(log).expect("log");
    Proc::spawn(
        Command::new("ip")
            .args(["netns", "exec", &format!("{}-h{host}", subnet.name)])
            .arg(support::venv_python())
            .arg(root().join("tests/interop/rclpy_peer.py"))
            .args(["intrude", "--slots", "6", "--seconds", &seconds.to_string()])
            .args(["--timeout", "120"])
            .args(listen.then_some("--listen-only"))
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
            .env_remove("ROS_LOCALHOST_ONLY")
            .env("PYTHONPATH", install.join("lib/python3.11/site-packages"))
            .env("LD_LIBRARY_PATH", install.join("lib"))
            .stdout(f.try_clone().expect("log"))
            .stderr(f),
        &[log],
    )
}

#[test]
fn a_secured_run_over_three_hosts_equals_its_twin_hides_from_an_intruder_and_its_links_hold_no_plaintext()
 {
    let (dir, cfg) = setup("secured");
    let ks = keystore(&dir, &[]);
    let subnet = Subnet::up(&format!("see{}k", std::process::id()), 4, &[]);
    let domain = 180 + std::process::id() % 50;
    let capture = Capture::start(&subnet, 1, &dir.join("secured.pcap"));
    let secure = [
        "--lockstep",
        "per-robot",
        "--secure",
        ks.to_str().expect("utf-8"),
    ];
    let split = Split::start(&subnet, &cfg, &dir, domain, &[], &secure);
    // On a fourth host, without credentials, while the run goes on.
    let peer_log = dir.join("intruder.log");
    let mut peer = intruder(&subnet, 4, domain, 15, false, &peer_log);
    let consoles = split.finish();
    let status = peer.wait(Duration::from_secs(120));
    let report = std::fs::read_to_string(&peer_log).unwrap_or_default();
    assert!(status.success(), "the intruder: {status}\n{report}");
    let bytes = capture.stop();
    records::assert_same_records(&dir.join("twin"), &dir.join("run"), "");
    for (console, host) in consoles.iter().zip(["physics", "controllers", "manager"]) {
        healthy(console, host);
        assert!(console.contains("secured by the keystore"), "{console}");
    }
    let seen = intruder_report(&report);
    let line = seen.to_string();
    assert!(seen["sent"].as_u64().unwrap_or(0) > 100, "{line}");
    assert_eq!(seen["received"], serde_json::json!({}), "{line}");
    assert_eq!(seen["topics_seen"], serde_json::json!([]), "{line}");
    assert_eq!(seen["nodes_seen"], serde_json::json!([]), "{line}");
    assert!(bytes.len() > 100_000, "a capture of {} bytes", bytes.len());
    for plain in PLAINTEXT {
        assert!(
            !contains(&bytes, plain),
            "the secured run's links carried {plain:?} in the clear"
        );
    }
    drop(subnet);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_node_without_its_enclave_or_a_permission_refuses_to_start_and_says_why() {
    support::require_loopback_only();
    let dir = support::tmp("hosts", "refused");
    let ks = keystore(&dir, &["--without", "/spatial_ee/physics:/arena/poses"]);
    let physics = |enclave: Option<&str>| {
        let mut c = Command::new(bin_dir().join("physics_node"));
        c.args(["--config", "configs/quickstart.yaml"])
            .current_dir(root())
            .env("ROS_DOMAIN_ID", (60 + std::process::id() % 100).to_string())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env("ROS_SECURITY_ENABLE", "true")
            .env("ROS_SECURITY_STRATEGY", "Enforce")
            .env("ROS_SECURITY_KEYSTORE", &ks);
        if let Some(e) = enclave {
            c.env("ROS_SECURITY_ENCLAVE_OVERRIDE", e);
        }
        let out = support::output(&mut c, Duration::from_secs(60), &[]);
        assert!(!out.status.success(), "physics_node started");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    // Its permissions lack a topic it publishes.
    let e = physics(None);
    assert!(
        e.contains("rt/arena/poses") && e.contains("not allowed"),
        "{e}"
    );
    // No enclave of that name.
    let e = physics(Some("/spatial_ee/nobody"));
    assert!(
        e.contains("Enforce")
            && e.contains("no enclave /spatial_ee/nobody")
            && e.contains("keystore.sh"),
        "{e}"
    );
    // ecosystem.sh --secure names the enclave a controller process lacks.
    let out = support::output(
        Command::new("bash")
            .arg(root().join("launch_scripts/ecosystem.sh"))
            .args(["configs/quickstart.yaml", "--controllers", "3", "--secure"])
            .arg(&ks)
            .current_dir(root())
            .env("SPATIAL_EE_BIN_DIR", bin_dir()),
        Duration::from_secs(60),
        &[],
    );
    let e = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{e}");
    assert!(
        e.contains("/spatial_ee/controller_2") && e.contains("--controllers 3"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
