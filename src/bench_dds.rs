//! `spatial-ee bench dds`: the lockstep over real DDS against in-process.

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
    /// Folder of physics_node and controller_node (default: next to this
    /// binary).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
}

/// Child processes killed when dropped, whatever happens.
struct Children(Vec<Child>);

impl Drop for Children {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn spawn_nodes(
    bins: &Path,
    config: &Path,
    domain: u32,
    controllers: u32,
) -> anyhow::Result<Children> {
    let mut children = Children(Vec::new());
    let node = |name: &str| {
        let mut c = Command::new(bins.join(name));
        c.env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_LOCALHOST_ONLY", "1")
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        c
    };
    children.0.push(
        node("physics_node")
            .args(["--config", &config.display().to_string()])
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
                .spawn()
                .context("starting controller_node")?,
        );
    }
    Ok(children)
}

fn robot_steps_per_s(config: &ExperimentConfig, robots: usize, wall: f64) -> f64 {
    (config.window.duration_s / arena::TIMESTEP).round() * robots as f64 / wall
}

pub fn run(args: &DdsArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.robots >= 1 && args.robots <= config::MAX_ROBOTS,
        "--robots must be in [1, 150]"
    );
    anyhow::ensure!(args.window_s > 0.0, "--window-s must be positive");
    let bins = crate::bench::node_bins(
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

        let mut local = LocalWindow::new(&config)?;
        let t = Instant::now();
        let local_out = local.run(&spec)?;
        let local_rate = robot_steps_per_s(&config, args.robots, t.elapsed().as_secs_f64());

        let domain = 150 + std::process::id() % 40 + decimation;
        let _children = spawn_nodes(&bins, &path, domain, args.controllers)?;
        let settings = Settings {
            processes: args.controllers,
            ready_timeout: std::time::Duration::from_secs(30),
            physics_timeout: std::time::Duration::from_secs(30),
            reply_timeout: None,
            pictures: false,
        };
        let dds = DdsSettings {
            domain_id: domain as u16,
            localhost_only: true,
        };
        let mut bus = Bus::new(&config, &settings, dds)?;
        bus.spin()?;
        bus.wait_for_physics()?;
        // A first window matches every endpoint; the second is timed.
        bus.window(&spec)?;
        let t = Instant::now();
        let dds_out = bus.window(&spec)?;
        let dds_rate = robot_steps_per_s(&config, args.robots, t.elapsed().as_secs_f64());
        results.insert(
            format!("decimation_{decimation}"),
            json!({
                "dds_robot_steps_per_s": dds_rate,
                "inprocess_robot_steps_per_s": local_rate,
                "identical_end_poses": dds_out.positions == local_out.positions,
            }),
        );
        results.insert(
            format!("ratio_decimation_{decimation}"),
            json!(dds_rate / local_rate),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    results.insert("bench".into(), json!("dds"));
    results.insert("robots".into(), json!(args.robots));
    results.insert("window_simulated_s".into(), json!(args.window_s));
    results.insert("controller_processes".into(), json!(args.controllers));
    results.insert(
        "arms".into(),
        json!({
            "dds": "one mating window run by physics_node in lockstep with controller_node processes over DDS (after a first, untimed window that matches every endpoint), timed from WindowStart to WindowEnd",
            "inprocess": "the same window (same genomes, poses and settings) run by LocalWindow in this process",
        }),
    );
    crate::emit(&serde_json::to_string_pretty(&serde_json::Value::Object(
        results,
    ))?)?;
    Ok(())
}
