//! `spatial-ee-bench dds`: the lockstep over real DDS against in-process.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Instant;

use anyhow::Context;
use arena::Spawn;
use config::ExperimentConfig;
use evolution::{MatingWindow, WindowRobot, WindowSpec};
use evolution_manager::ros::{Bus, DdsSettings, Settings};
use neat::{Genome, InnovationTracker};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use runner::LocalWindow;
use serde_json::json;

/// Options of the DDS benchmark.
#[derive(Debug, clap::Args)]
pub struct DdsArgs {
    /// Robots in the window.
    #[arg(long, default_value_t = 30)]
    robots: usize,
    /// Simulated seconds of the timed window.
    #[arg(long, default_value_t = 4.0)]
    window_s: f64,
    /// Controller processes.
    #[arg(long, default_value_t = 2)]
    controllers: u32,
    /// Timed windows of each batched arm and of its in-process twin,
    /// alternating; the ratios are of the medians.
    #[arg(long, default_value_t = 3)]
    rounds: usize,
    /// Folder of physics_node and controller_node (default: next to this
    /// binary).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
    /// Python with rclpy (launch_scripts/requirements-ros.txt) for the arm
    /// with a stock ROS 2 observer; skipped when it is not there.
    #[arg(long, default_value = ".venv/bin/python")]
    rclpy_python: PathBuf,
    /// The rclpy peer script of that arm.
    #[arg(long, default_value = "tests/interop/rclpy_peer.py")]
    rclpy_peer: PathBuf,
    /// The Foxglove WebSocket client of the arm with one Foxglove client
    /// connected (run with the same Python); skipped when it, the Python
    /// or foxglove_bridge is not there.
    #[arg(long, default_value = "tests/interop/foxglove_client.py")]
    foxglove_client: PathBuf,
    /// Only the batched arms (`decimation_1`, `decimation_1_delayed`,
    /// `decimation_10`): no per-robot, rclpy or Foxglove arm. A quicker
    /// call when only the lockstep's ratios are wanted.
    #[arg(long)]
    batched_only: bool,
    /// Rounds of the subnet arms (a whole 2-generation run at decimation
    /// 10 over three simulated hosts, clean and lossy, against the same run
    /// on loopback; needs root for `ip netns`); 0 skips them.
    #[arg(long, default_value_t = 1)]
    subnet_rounds: usize,
}

/// An rclpy node subscribed to every `/robot_<k>/joint_states` (what
/// `ros2 topic echo` or RViz would be), started and ready.
struct RclpyObserver {
    child: Child,
    lines: std::sync::mpsc::Receiver<String>,
}

impl RclpyObserver {
    fn start(args: &DdsArgs, domain: u32) -> anyhow::Result<Self> {
        let mut child = Command::new(&args.rclpy_python)
            .arg(&args.rclpy_peer)
            .args(["bench", "--slots", &args.robots.to_string()])
            .args(["--seconds", "600", "--timeout", "120"])
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .env_remove("ROS_LOCALHOST_ONLY")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .context("starting the rclpy observer")?;
        let out = child.stdout.take().context("observer stdout")?;
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            use std::io::BufRead as _;
            for line in std::io::BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let observer = Self { child, lines };
        observer.expect("ready", std::time::Duration::from_secs(60))?;
        Ok(observer)
    }

    fn expect(&self, start: &str, limit: std::time::Duration) -> anyhow::Result<String> {
        let deadline = Instant::now() + limit;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let line = self
                .lines
                .recv_timeout(left)
                .with_context(|| format!("the rclpy observer did not print `{start}` in time"))?;
            if line.starts_with(start) {
                return Ok(line);
            }
        }
    }

    /// The messages it has received so far (`command`: `mark`, or `stop`
    /// to end it).
    fn count(&mut self, command: &str) -> anyhow::Result<u64> {
        use std::io::Write as _;
        let stdin = self.child.stdin.as_mut().context("observer stdin")?;
        stdin.write_all(format!("{command}\n").as_bytes())?;
        stdin.flush()?;
        let line = self.expect("{", std::time::Duration::from_secs(30))?;
        let v: serde_json::Value = serde_json::from_str(&line)?;
        v["received"].as_u64().context("observer report")
    }
}

impl Drop for RclpyObserver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Child processes killed when dropped, whatever happens.
pub(crate) struct Children(pub(crate) Vec<Child>);

impl Drop for Children {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// physics_node and `controllers` controller processes for `config` on
/// `domain` (localhost); with `keystore`, secured (Enforce) by its
/// enclaves.
pub(crate) fn spawn_nodes(
    bins: &Path,
    config: &Path,
    domain: u32,
    controllers: u32,
    lockstep: msgs::LockstepMode,
    keystore: Option<&Path>,
) -> anyhow::Result<Children> {
    let mut children = Children(Vec::new());
    // SPATIAL_EE_BENCH_NODE_LOGS=DIR keeps each node's log (at the bench's
    // filter) as DIR/<node>-<domain>-<n>.log, to see why an arm is slow.
    let logs = std::env::var_os("SPATIAL_EE_BENCH_NODE_LOGS").map(PathBuf::from);
    let mut started = 0;
    let mut node = |name: &str| {
        let mut c = Command::new(bins.join(name));
        c.env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_LOCALHOST_ONLY", "1")
            .env("RUST_LOG", node_support::BENCH_NODE_FILTER)
            .stdout(Stdio::null());
        if let Some(ks) = keystore {
            c.env("ROS_SECURITY_ENABLE", "true")
                .env("ROS_SECURITY_STRATEGY", "Enforce")
                .env("ROS_SECURITY_KEYSTORE", ks);
        }
        started += 1;
        match logs.as_ref().and_then(|d| {
            std::fs::File::create(d.join(format!("{name}-{domain}-{started}.log"))).ok()
        }) {
            Some(f) => c.stderr(f),
            None => c.stderr(Stdio::null()),
        };
        c
    };
    children.0.push(
        node("physics_node")
            .args(["--config", &config.display().to_string()])
            .args(["--lockstep", lockstep.name()])
            .spawn()
            .context("starting physics_node")?,
    );
    for p in 0..controllers {
        children.0.push(
            node("controller_node")
                .args(["--config", &config.display().to_string()])
                .args([
                    "--process",
                    &p.to_string(),
                    "--processes",
                    &controllers.to_string(),
                ])
                .args(["--lockstep", lockstep.name()])
                .spawn()
                .context("starting controller_node")?,
        );
    }
    Ok(children)
}

/// Windows with and without a Foxglove client, alternating.
const FOXGLOVE_ROUNDS: usize = 3;

fn robot_steps_per_s(config: &ExperimentConfig, robots: usize, wall: f64) -> f64 {
    (config.window.duration_s / arena::TIMESTEP).round() * robots as f64 / wall
}

/// An arm's rates and end-pose check as `ARM`, its ratio as `ratio_ARM`.
fn insert_arm(
    results: &mut serde_json::Map<String, serde_json::Value>,
    arm: &str,
    dds_rate: f64,
    local_rate: f64,
    identical_end_poses: bool,
) {
    results.insert(
        arm.to_owned(),
        json!({
            "dds_robot_steps_per_s": dds_rate,
            "inprocess_robot_steps_per_s": local_rate,
            "identical_end_poses": identical_end_poses,
        }),
    );
    results.insert(format!("ratio_{arm}"), json!(dds_rate / local_rate));
}

/// `rounds` more windows each of `local` and over `bus`, alternating
/// (this machine is shared and noisy), their rates added to `local_rates`
/// and `dds_rates`; whether every DDS window ended where the in-process
/// one does.
#[allow(clippy::too_many_arguments)]
fn alternate(
    config: &ExperimentConfig,
    spec: &WindowSpec<'_>,
    robots: usize,
    rounds: usize,
    local: &mut LocalWindow,
    bus: &mut Bus,
    local_rates: &mut Vec<f64>,
    dds_rates: &mut Vec<f64>,
) -> anyhow::Result<bool> {
    let mut identical = true;
    for _ in 0..rounds {
        let t = Instant::now();
        let local_out = local.run(spec)?;
        local_rates.push(robot_steps_per_s(config, robots, t.elapsed().as_secs_f64()));
        let t = Instant::now();
        let out = bus.window(spec)?;
        dds_rates.push(robot_steps_per_s(config, robots, t.elapsed().as_secs_f64()));
        identical &= out.positions == local_out.positions;
    }
    Ok(identical)
}

/// The in-process twin: a new window, its first run's outcome and rate.
fn first_local_window(
    config: &ExperimentConfig,
    spec: &WindowSpec<'_>,
    robots: usize,
) -> anyhow::Result<(LocalWindow, evolution::WindowOutcome, f64)> {
    let mut local = LocalWindow::new(config)?;
    let t = Instant::now();
    let out = local.run(spec)?;
    let rate = robot_steps_per_s(config, robots, t.elapsed().as_secs_f64());
    Ok((local, out, rate))
}

/// What a batched arm measured, with its nodes and bus still up.
struct BatchedArm {
    _children: Children,
    bus: Bus,
    /// Whether every DDS window ended where the in-process one does.
    identical: bool,
    /// Every window's rate, in the order they ran (alternating).
    dds_rounds: Vec<f64>,
    local_rounds: Vec<f64>,
}

impl BatchedArm {
    /// The median rates over the arm's windows: over DDS, in process.
    fn rates(&self) -> (f64, f64) {
        (
            crate::median(&self.dds_rounds),
            crate::median(&self.local_rounds),
        )
    }

    /// The arm as `ARM` (with every window's rate) and `ratio_ARM`.
    fn insert(&self, results: &mut serde_json::Map<String, serde_json::Value>, arm: &str) {
        let (dds_rate, local_rate) = self.rates();
        insert_arm(results, arm, dds_rate, local_rate, self.identical);
        if let Some(serde_json::Value::Object(o)) = results.get_mut(arm) {
            o.insert("dds_rounds".into(), json!(self.dds_rounds));
            o.insert("inprocess_rounds".into(), json!(self.local_rounds));
        }
    }
}

/// A batched arm: the nodes for `path` on `domain`, a timed window, then
/// `--rounds` - 1 more alternating with `local` (whose first window is
/// `first`: its rate and outcome); every window's rate of both.
#[allow(clippy::too_many_arguments)]
fn batched_arm(
    bins: &Path,
    path: &Path,
    config: &ExperimentConfig,
    settings: &Settings,
    domain: u32,
    spec: &WindowSpec<'_>,
    args: &DdsArgs,
    local: &mut LocalWindow,
    first: (f64, &evolution::WindowOutcome),
) -> anyhow::Result<BatchedArm> {
    let children = spawn_nodes(
        bins,
        path,
        domain,
        args.controllers,
        msgs::LockstepMode::Batched,
        None,
    )?;
    let dds = DdsSettings::localhost(domain as u16);
    let (dds_rate, dds_out, mut bus) = timed_window(config, settings, dds, spec, args.robots)?;
    let (mut local_rates, mut dds_rates) = (vec![first.0], vec![dds_rate]);
    let identical = alternate(
        config,
        spec,
        args.robots,
        args.rounds.saturating_sub(1),
        local,
        &mut bus,
        &mut local_rates,
        &mut dds_rates,
    )? && dds_out.positions == first.1.positions;
    Ok(BatchedArm {
        _children: children,
        bus,
        identical,
        dds_rounds: dds_rates,
        local_rounds: local_rates,
    })
}

/// A first window over the nodes of `dds` (it matches every endpoint),
/// then a timed one: its rate and outcome, and the manager's bus.
fn timed_window(
    config: &ExperimentConfig,
    settings: &Settings,
    dds: DdsSettings,
    spec: &WindowSpec<'_>,
    robots: usize,
) -> anyhow::Result<(f64, evolution::WindowOutcome, Bus)> {
    let mut bus = Bus::new(config, settings, dds)?;
    bus.spin()?;
    bus.wait_for_physics()?;
    bus.window(spec)?;
    let t = Instant::now();
    let out = bus.window(spec)?;
    Ok((
        robot_steps_per_s(config, robots, t.elapsed().as_secs_f64()),
        out,
        bus,
    ))
}

pub fn run(args: &DdsArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.robots >= 1 && args.robots <= config::MAX_ROBOTS,
        "--robots must be in [1, 150]"
    );
    anyhow::ensure!(args.window_s > 0.0, "--window-s must be positive");
    let bins = crate::node_bins(
        args.bin_dir.as_deref(),
        &["physics_node", "controller_node"],
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut tracker = InnovationTracker::new();
    let variation = neat::VariationConfig::default();
    let genomes: Vec<Genome> = (0..args.robots)
        .map(|_| Genome::random(&variation, &mut tracker, &mut rng))
        .collect();
    let torus = world::Torus::default();
    let roster = Spawn::grid(args.robots, &torus);
    let spec = WindowSpec {
        generation: 1,
        robots: roster
            .iter()
            .zip(&genomes)
            .map(|(s, g)| WindowRobot {
                id: s.id as u64,
                genome: g,
                position: s.pose.xy(),
                yaw: s.pose.yaw,
                zone: None,
            })
            .collect(),
        zones: &[],
    };
    let dir = std::env::temp_dir().join(format!("spatial-ee-bench-dds-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let mut results = serde_json::Map::new();
    // The keystore of the secured arms, made by launch_scripts/keystore.sh
    // (the ros2 security tool of .venv); they are skipped without it.
    let keystore = make_keystore(&dir.join("keystore"), args.controllers);
    for decimation in [1u32, 10] {
        let mut config = ExperimentConfig::default();
        config.population.initial = args.robots;
        config.population.max = config::MAX_ROBOTS;
        config.window.duration_s = args.window_s;
        config.window.decimation = decimation;
        config.window.bias = config::Bias::NearestNeighbor;
        config.validate()?;
        let path = dir.join(format!("bench-d{decimation}.yaml"));
        std::fs::write(&path, config::to_yaml(&config))?;

        let (mut local, local_out, local_rate) = first_local_window(&config, &spec, args.robots)?;

        let settings = crate::manager_settings(args.controllers);
        // The per-robot lockstep first, on its own domain, then the
        // batched one (whose nodes the rclpy arm below reuses).
        let per_robot_domain = 150 + std::process::id() % 40 + decimation + 2;
        if !args.batched_only {
            let (per_robot_rate, per_robot_out, _) = {
                let _children = spawn_nodes(
                    &bins,
                    &path,
                    per_robot_domain,
                    args.controllers,
                    msgs::LockstepMode::PerRobot,
                    None,
                )?;
                let dds = DdsSettings::localhost(per_robot_domain as u16);
                timed_window(&config, &settings, dds, &spec, args.robots)?
            };
            insert_arm(
                &mut results,
                &format!("per_robot_decimation_{decimation}"),
                per_robot_rate,
                local_rate,
                per_robot_out.positions == local_out.positions,
            );
        }
        if decimation == 1 {
            // With the one-step actuation delay: physics steps while the
            // controllers answer. Its own nodes (the config differs) and
            // its own in-process window, next to it.
            let mut delayed = config.clone();
            delayed.window.actuation_delay_steps = 1;
            let delayed_path = dir.join("bench-d1-delayed.yaml");
            std::fs::write(&delayed_path, config::to_yaml(&delayed))?;
            let (mut local, local_out, local_rate) =
                first_local_window(&delayed, &spec, args.robots)?;
            let arm = batched_arm(
                &bins,
                &delayed_path,
                &delayed,
                &settings,
                150 + std::process::id() % 40 + 5,
                &spec,
                args,
                &mut local,
                (local_rate, &local_out),
            )?;
            arm.insert(&mut results, "decimation_1_delayed");
        }
        let domain = 150 + std::process::id() % 40 + decimation;
        // Its nodes and bus stay up for the rclpy and Foxglove arms.
        let mut arm = batched_arm(
            &bins,
            &path,
            &config,
            &settings,
            domain,
            &spec,
            args,
            &mut local,
            (local_rate, &local_out),
        )?;
        arm.insert(&mut results, &format!("decimation_{decimation}"));
        let (dds_rate, local_rate) = arm.rates();
        let bus = &mut arm.bus;
        match &keystore {
            Ok(ks) => {
                let domain = 150 + std::process::id() % 40 + decimation + 30;
                let arm = Window {
                    config: &config,
                    settings: &settings,
                    spec: &spec,
                    expected: &local_out,
                };
                let secured = secured_arm(&bins, &path, &arm, domain, args, ks, bus)?;
                let identical = secured.identical;
                let (s, p) = (
                    crate::median(&secured.secured),
                    crate::median(&secured.plain),
                );
                results.insert(
                    format!("secured_decimation_{decimation}"),
                    json!({
                        "secured_robot_steps_per_s": s,
                        "plain_robot_steps_per_s": p,
                        "secured_rounds": secured.secured,
                        "plain_rounds": secured.plain,
                        "identical_end_poses": identical,
                    }),
                );
                results.insert(
                    format!("ratio_secured_decimation_{decimation}"),
                    json!(s / p),
                );
            }
            Err(why) => {
                results.insert(
                    format!("secured_decimation_{decimation}"),
                    json!({ "skipped": why }),
                );
            }
        }
        if !args.batched_only && args.rclpy_python.exists() && args.rclpy_peer.exists() {
            let mut observer = RclpyObserver::start(args, domain)?;
            // An untimed window matches the observer's subscriptions.
            bus.window(&spec)?;
            let before = observer.count("mark")?;
            let t = Instant::now();
            let observed_out = bus.window(&spec)?;
            let wall = t.elapsed().as_secs_f64();
            let received = observer.count("stop")? - before;
            let observed_rate = robot_steps_per_s(&config, args.robots, wall);
            let published = (config.window.duration_s / arena::TIMESTEP).round() as u64
                / u64::from(decimation)
                * args.robots as u64;
            results.insert(
                format!("rclpy_observer_decimation_{decimation}"),
                json!({
                    "dds_robot_steps_per_s": observed_rate,
                    "ratio_vs_inprocess": observed_rate / local_rate,
                    "ratio_vs_dds_unobserved": observed_rate / dds_rate,
                    "joint_states_received": received,
                    "joint_states_published": published,
                    "joint_states_per_s": received as f64 / wall,
                    "identical_end_poses": observed_out.positions == local_out.positions,
                }),
            );
        }
        if !args.batched_only
            && args.rclpy_python.exists()
            && args.foxglove_client.exists()
            && bins.join("foxglove_bridge").exists()
        {
            let mut view = crate::foxglove::FoxgloveView::start(&bins, &path, domain)?;
            // Untimed: the bridge's subscriptions match. Then, side by side
            // and alternating (this machine is shared and noisy), windows
            // with one client connected and windows without; medians.
            bus.window(&spec)?;
            let (mut with, mut none) = (Vec::new(), Vec::new());
            let mut connected = true;
            let mut identical = true;
            for _ in 0..FOXGLOVE_ROUNDS {
                view.connect(&args.rclpy_python, &args.foxglove_client, &dir)?;
                let t = Instant::now();
                let out = bus.window(&spec)?;
                with.push(robot_steps_per_s(
                    &config,
                    args.robots,
                    t.elapsed().as_secs_f64(),
                ));
                connected &= view.client_alive();
                identical &= out.positions == local_out.positions;
                view.disconnect();
                let t = Instant::now();
                let out = bus.window(&spec)?;
                none.push(robot_steps_per_s(
                    &config,
                    args.robots,
                    t.elapsed().as_secs_f64(),
                ));
                identical &= out.positions == local_out.positions;
            }
            drop(view);
            let (with_rate, none_rate) = (crate::median(&with), crate::median(&none));
            results.insert(
                format!("foxglove_decimation_{decimation}"),
                json!({
                    "one_client_robot_steps_per_s": with_rate,
                    "no_client_robot_steps_per_s": none_rate,
                    "one_client_rounds": with,
                    "no_client_rounds": none,
                    "client_connected_throughout": connected,
                    "one_client_vs_no_bridge": with_rate / dds_rate,
                    "identical_end_poses": identical,
                }),
            );
            results.insert(
                format!("foxglove_ratio_decimation_{decimation}"),
                json!(with_rate / none_rate),
            );
        }
    }
    if args.subnet_rounds > 0 {
        let mut config = ExperimentConfig {
            generations: 2,
            ..ExperimentConfig::default()
        };
        config.population.initial = args.robots;
        config.population.max = config::MAX_ROBOTS;
        config.evaluation.duration_s = 0.5;
        config.window.duration_s = args.window_s;
        config.window.decimation = 10;
        config.validate()?;
        let path = dir.join("bench-subnet.yaml");
        std::fs::write(&path, config::to_yaml(&config))?;
        let scratch = crate::subnet::scratch(&dir);
        std::fs::create_dir_all(&scratch)?;
        let bench = crate::subnet::SubnetBench {
            bins: &bins,
            config: &path,
            controllers: args.controllers,
            dir: &scratch,
        };
        let domain = 150 + std::process::id() % 40 + 20;
        results.insert("subnet".into(), bench.arms(args.subnet_rounds, domain)?);
    }
    let _ = std::fs::remove_dir_all(&dir);
    results.insert("bench".into(), json!("dds"));
    results.insert("robots".into(), json!(args.robots));
    results.insert("window_simulated_s".into(), json!(args.window_s));
    results.insert("controller_processes".into(), json!(args.controllers));
    results.insert("rounds".into(), json!(args.rounds));
    results.insert(
        "load_average".into(),
        json!(
            std::fs::read_to_string("/proc/loadavg")
                .unwrap_or_default()
                .trim()
        ),
    );
    results.insert(
        "arms".into(),
        json!({
            "dds": "one mating window run by physics_node in lockstep with controller_node processes over DDS (after a first, untimed window that matches every endpoint), timed from WindowStart to WindowEnd",
            "decimation_1_delayed": "the dds arm at decimation 1 with window.actuation_delay_steps = 1 (physics_node steps the arena while the controllers answer), against the same delayed window in process",
            "per_robot": "the dds arm with --lockstep per-robot: each controller_<k> node on its own /robot_<k>/ topics (3 messages per robot and control step) instead of the batched /lockstep/* topics, on fresh nodes",
            "inprocess": "the same window (same genomes, poses and settings) run by LocalWindow in this process; for the batched arms (decimation_*) --rounds windows each, alternating with the DDS ones, and the ratio of the medians",
            "foxglove": "the dds arm with foxglove_bridge on the domain and one Foxglove WebSocket client (tests/interop/foxglove_client.py, receiving and counting every message without decoding it) connected and subscribed to every channel, alternating 3 times with windows where that client is gone (the bridge still there): foxglove_ratio = median with one client / median with none; one_client_vs_no_bridge compares with the dds arm's window (no bridge, measured earlier)",
            "subnet": "a whole run (2 generations, decimation 10, the window above) spread over three simulated hosts made by launch_scripts/subnet.sh (physics, the controller processes and the manager, each started by ecosystem.sh --only, subnet discovery), over clean links and over links that lose 5% of the packets and hold each one 2 ms (lossy_subnet), against the same run by ecosystem.sh on this host's loopback; --subnet-rounds rounds in rotating order, wall time from the first node's start to the manager's end, ratios of the medians",
            "secured": "the batched dds arm with DDS Security (launch_scripts/keystore.sh: every node and the manager authenticated by its SROS2 enclave, access control, submessages encrypted and signed; ROS_SECURITY_STRATEGY=Enforce), on fresh nodes of its own domain, alternating --rounds windows with the plain dds arm's nodes: ratio_secured = median secured / median plain",
            "rclpy_observer": "the dds arm again with an rclpy (ROS 2 Jazzy, rmw_fastrtps_cpp) node subscribed to every /robot_<k>/joint_states, as a stock ROS 2 tool would be (after an untimed window that matches it): lockstep rate, ratios and the joint states it received per wall second of the timed window (counted over the timed window only)",
        }),
    );
    crate::emit(&serde_json::to_string_pretty(&serde_json::Value::Object(
        results,
    ))?)?;
    Ok(())
}

/// The keystore of the secured arms in `dir`, for `controllers` controller
/// processes; why not, when it cannot be made.
fn make_keystore(dir: &Path, controllers: u32) -> Result<&'static Path, String> {
    let script = crate::launch_script("keystore.sh").map_err(|e| e.to_string())?;
    let out = Command::new("bash")
        .arg(script)
        .arg(dir)
        .args(["--controllers", &controllers.to_string()])
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("running keystore.sh: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "keystore.sh failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    // Lives as long as the bench: the secured participants read it.
    Ok(Box::leak(dir.to_path_buf().into_boxed_path()))
}

/// Every window's rate of a secured arm and of the plain one beside it.
struct SecuredArm {
    secured: Vec<f64>,
    plain: Vec<f64>,
    /// Whether every secured window ended where the plain one does.
    identical: bool,
}

/// The window an arm runs, and where it must end.
struct Window<'a> {
    config: &'a ExperimentConfig,
    settings: &'a Settings,
    spec: &'a WindowSpec<'a>,
    /// The in-process outcome of the same window.
    expected: &'a evolution::WindowOutcome,
}

/// The secured arm: secured nodes for `path` on `domain` and a secured
/// manager bus, a first and a timed window, then `--rounds` - 1 more, each
/// after a window of the plain arm's `plain` bus.
fn secured_arm(
    bins: &Path,
    path: &Path,
    w: &Window<'_>,
    domain: u32,
    args: &DdsArgs,
    keystore: &'static Path,
    plain: &mut Bus,
) -> anyhow::Result<SecuredArm> {
    let (config, spec) = (w.config, w.spec);
    let _nodes = spawn_nodes(
        bins,
        path,
        domain,
        args.controllers,
        msgs::LockstepMode::Batched,
        Some(keystore),
    )?;
    let dds = DdsSettings {
        security: node_support::Security::Enforce {
            keystore,
            enclave: "/spatial_ee/evolution_manager",
        },
        ..DdsSettings::localhost(domain as u16)
    };
    let (rate, first, mut bus) = timed_window(config, w.settings, dds, spec, args.robots)?;
    let mut arm = SecuredArm {
        secured: vec![rate],
        plain: Vec::new(),
        identical: first.positions == w.expected.positions,
    };
    // One timed window over `bus`: its rate, and whether it ended in place.
    let timed = |bus: &mut Bus| -> anyhow::Result<(f64, bool)> {
        let t = Instant::now();
        let out = bus.window(spec)?;
        let rate = robot_steps_per_s(config, args.robots, t.elapsed().as_secs_f64());
        Ok((rate, out.positions == w.expected.positions))
    };
    for round in 0..args.rounds {
        let (rate, same) = timed(plain)?;
        arm.plain.push(rate);
        arm.identical &= same;
        if round + 1 < args.rounds {
            let (rate, same) = timed(&mut bus)?;
            arm.secured.push(rate);
            arm.identical &= same;
        }
    }
    Ok(arm)
}
