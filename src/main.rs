//! `spatial-ee`: spatially embedded embodied evolution of ARIEL geckos in
//! MuJoCo. This binary parses arguments, sets up logging and calls into the
//! transport-free libraries; it holds no method logic of its own. The
//! benchmarks are the separate binary `spatial-ee-bench` (`src/bench/`).

mod analyze;
mod bag_cmd;
mod demo;
mod emit;
mod model;
mod run;
mod sweep;
mod sweep_progress;
mod video_cmd;

pub(crate) use emit::emit;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Spatially embedded embodied evolution of ARIEL geckos (MuJoCo, ROS 2).
#[derive(Debug, Parser)]
#[command(name = "spatial-ee", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print a JSON summary of a compiled N-gecko world (bodies, joints,
    /// actuators, robot_mass_kg); optionally save it as standalone MJCF.
    Model {
        /// Number of robots, placed on an even grid.
        #[arg(long, default_value_t = 1)]
        robots: usize,
        /// Also write the world as an MJCF file MuJoCo's tools load as it is.
        #[arg(long, value_name = "FILE")]
        save_xml: Option<PathBuf>,
    },
    /// Short arena demo: N geckos with seeded open-loop gaits walk in the
    /// shared periodic arena; prints what each did and how fast it ran.
    Demo(demo::DemoArgs),
    /// Run an experiment in one process (MuJoCo, no DDS) and write its
    /// records; `--resume DIR` continues a killed run.
    Run(run::RunArgs),
    /// Sweeps: a grid file's cells x seeds as a folder of runs, on a local
    /// worker pool or a SLURM job array; `--resume DIR`, `status DIR`.
    Sweep(Box<sweep::SweepArgs>),
    /// Bag tools: `reindex` a bag whose recorder was killed, `info`.
    Bag {
        #[command(subcommand)]
        cmd: bag_cmd::BagCommand,
    },
    /// Republish a recorded bag on its original topics (with /clock) over
    /// DDS, or draw the run's arena pictures from it (`--render DIR`), or
    /// make an MP4 of one generation's window from it (`--video OUT.mp4`).
    Replay(bag_cmd::ReplayArgs),
    /// Analyze a sweep folder: outcome tables per cell, the order parameter
    /// phi and its critical value, figures, and DIR/report/index.html.
    Analyze(analyze::AnalyzeArgs),
    /// Report one run folder: its curves, arena pictures, outcome and
    /// config in RUN_DIR/report/index.html.
    Report(analyze::ReportArgs),
    /// An MP4 of one generation's mating window: simulated again from the
    /// run's records, rendered offscreen by MuJoCo, encoded by ffmpeg.
    Video(Box<video_cmd::VideoArgs>),
}

fn main() -> ExitCode {
    node_support::init_logging();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model { robots, save_xml } => model::run(robots, save_xml.as_deref()),
        Command::Demo(args) => demo::run(&args),
        Command::Run(args) => run::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Bag { cmd } => bag_cmd::run(&cmd),
        Command::Replay(args) => bag_cmd::replay_cmd(&args),
        Command::Analyze(args) => analyze::analyze(&args),
        Command::Report(args) => analyze::report(&args),
        Command::Video(args) => video_cmd::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
