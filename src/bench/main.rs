//! `spatial-ee-bench`: the project's speed measurements, each printed as
//! one JSON object on stdout. Every ratio compares two arms measured side
//! by side in one run, in interleaved rounds, because these machines are
//! noisy. A binary of its own so that `spatial-ee --help` lists what users
//! run; it sits beside `spatial-ee` and the node binaries, and the benches
//! that need them start them from its folder.

#[path = "../emit.rs"]
mod emit;

mod analyze;
mod arena;
mod dds;
mod ecosystem;
mod faults;
mod forge;
mod foxglove;
mod generation;
mod link;
mod record;
mod subnet;
mod sweep;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
pub(crate) use emit::emit;

/// Speed measurements of spatial-ee; each prints one JSON object.
#[derive(Debug, Parser)]
#[command(name = "spatial-ee-bench", version)]
struct Cli {
    #[command(subcommand)]
    which: Bench,
}

fn main() -> ExitCode {
    node_support::init_logging();
    let cli = Cli::parse();
    match run(&cli.which) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Which benchmark.
#[derive(Debug, Subcommand)]
enum Bench {
    /// Arena stepping (targets, step, wrap, observations) against bare
    /// mj_step on the same compiled world; RSS growth over rebuilds.
    Arena {
        /// Robots in the world.
        #[arg(long, default_value_t = 30)]
        robots: usize,
        /// Physics steps per arm (split over interleaved rounds).
        #[arg(long, default_value_t = 4000)]
        steps: usize,
        /// Rebuilds of a 30-robot world for the memory check.
        #[arg(long, default_value_t = 200)]
        rebuilds: usize,
    },
    /// Controller step and genome decode cost, and the controller's cost
    /// relative to physics per robot-step in the same world.
    Controller {
        /// Robots in the physics world, and controllers in the ratio arm.
        #[arg(long, default_value_t = 30)]
        robots: usize,
        /// Steps per arm (split over interleaved rounds).
        #[arg(long, default_value_t = 2000)]
        steps: usize,
        /// Random genomes decoded for the decode cost.
        #[arg(long, default_value_t = 200)]
        genomes: usize,
        /// Seed of the random genomes.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// One 30-robot generation split into evaluation, mating window,
    /// selection and records; the window against bare mj_step on the same
    /// world; evaluation on 2 threads against 1.
    Generation(generation::GenerationArgs),
    /// Lockstep over DDS (physics_node + controller_node processes) against
    /// the in-process window at control decimation 1 and 10. Starts DDS
    /// processes: run it inside launch_scripts/loopback.sh.
    Dds(dds::DdsArgs),
    /// Whole generations as the ecosystem (physics_node, controller_node
    /// processes, the manager over DDS) against `spatial-ee run` on the
    /// same config, side by side: `generation_ratio`. Starts DDS
    /// processes: run it inside launch_scripts/loopback.sh.
    Ecosystem(ecosystem::EcosystemArgs),
    /// The bag recorder (a real bag_recorder process) under 30 robots'
    /// joint topics at full rate: messages per second stored, bytes per
    /// robot-second with and without zstd, and messages lost. Starts DDS:
    /// run it inside launch_scripts/loopback.sh.
    Record(record::RecordArgs),
    /// The local sweep backend: runs per hour with 2 workers against 1 on
    /// the same small grid (default the smoke grid), side by side.
    Sweep(sweep::SweepBenchArgs),
    /// The kill rows of the fault matrix at random moments (kill -9
    /// physics_node and evolution_manager, then --resume, compared with an
    /// uninterrupted run; kill -9 ecosystem.sh, orphans counted). Starts
    /// DDS: run it inside launch_scripts/loopback.sh.
    Faults(faults::FaultsArgs),
    /// `analyze` over a synthetic sweep (by default 720 runs x 100
    /// generations, with genomes): seconds to analyze, with and without
    /// genotype diversity.
    Analyze(analyze::BenchAnalyzeArgs),
    /// A participant that is not the run's, disturbing the run on DOMAIN
    /// (`--mode junk`: junk on every subscribed topic; `wrong-shape`:
    /// right-id replies of the wrong shape; `forged`, the default: what
    /// only the run's manager and physics node may send) until SIGINT,
    /// SIGTERM or `--seconds`; prints what it sent. Used by `faults` and
    /// tests/fuzz.rs. Starts DDS: run it inside launch_scripts/loopback.sh.
    Forge(forge::ForgeArgs),
    /// Hold every packet iptables queues to NFQUEUE `--queue` for
    /// `--delay-ms`, then let it through: the delay of a slow link, for
    /// `launch_scripts/subnet.sh --delay-ms` (run inside a host's network
    /// namespace, as root), until SIGINT or SIGTERM.
    LinkDelay(link::LinkDelayArgs),
}

/// The median of `v` (the mean of the middle two for an even count; NaN
/// for none): what every bench reports of its rounds.
pub(crate) fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// `launch_scripts/NAME` of the repository above this binary or the
/// current folder.
pub(crate) fn launch_script(name: &str) -> anyhow::Result<std::path::PathBuf> {
    use anyhow::Context as _;
    let exe = std::env::current_exe()?;
    let here = std::env::current_dir()?;
    exe.ancestors()
        .chain(here.ancestors())
        .map(|d| d.join("launch_scripts").join(name))
        .find(|p| p.exists())
        .with_context(|| {
            format!("launch_scripts/{name} not found above this binary or the current folder")
        })
}

/// The rows of a run's `generations.csv` without their last column
/// (`wall_s`, the one number that differs between equal runs).
pub(crate) fn rows_without_wall(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("generations.csv"))
        .unwrap_or_default()
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string())
        .collect()
}

/// The evolution manager's settings in a DDS bench: `processes`
/// controller processes, 30 s for them and the physics node to come up,
/// reply limits scaled by the work, no pictures, no provenance.
pub(crate) fn manager_settings(processes: u32) -> evolution_manager::ros::Settings {
    evolution_manager::ros::Settings {
        processes,
        ready_timeout: std::time::Duration::from_secs(30),
        physics_timeout: std::time::Duration::from_secs(30),
        reply_timeout: None,
        pictures: false,
        // Scratch runs: no provenance header (as the in-process arms).
        build: None,
        lockstep: msgs::LockstepMode::Batched,
    }
}

/// The folder of the binaries a bench starts (the nodes, `spatial-ee`):
/// `dir`, or the one this binary is in; each of `needed` must be there.
pub(crate) fn node_bins(
    dir: Option<&std::path::Path>,
    needed: &[&str],
) -> anyhow::Result<std::path::PathBuf> {
    let bins = match dir {
        Some(d) => d.to_path_buf(),
        None => std::env::current_exe()?
            .parent()
            .ok_or_else(|| anyhow::anyhow!("the folder of this binary"))?
            .to_path_buf(),
    };
    for b in needed {
        anyhow::ensure!(
            bins.join(b).exists(),
            "{} missing: cargo build --release --workspace --bins",
            bins.join(b).display()
        );
    }
    Ok(bins)
}

fn run(which: &Bench) -> anyhow::Result<()> {
    match *which {
        Bench::Generation(ref args) => generation::run(args),
        Bench::Dds(ref args) => dds::run(args),
        Bench::Ecosystem(ref args) => ecosystem::run(args),
        Bench::Record(ref args) => record::run(args),
        Bench::Sweep(ref args) => sweep::run(args),
        Bench::Faults(ref args) => faults::run(args),
        Bench::Analyze(ref args) => analyze::run(args),
        Bench::Forge(ref args) => forge::run(args),
        Bench::LinkDelay(ref args) => link::run(args),
        Bench::Arena {
            robots,
            steps,
            rebuilds,
        } => arena::bench_arena(robots, steps, rebuilds),
        Bench::Controller {
            robots,
            steps,
            genomes,
            seed,
        } => {
            let out = arena::measure_controller(robots, steps, genomes, seed)?;
            crate::emit(&serde_json::to_string_pretty(&out)?)
        }
    }
}

/// The `spatial-ee` binary beside this one, which the sweep and fault
/// benches run as a user would.
pub(crate) fn spatial_ee() -> anyhow::Result<std::path::PathBuf> {
    Ok(node_bins(None, &["spatial-ee"])?.join("spatial-ee"))
}
