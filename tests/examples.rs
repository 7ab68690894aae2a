//! The examples of `examples/` run as a newcomer would run them: the
//! plotting script on a real run and on a real (tiny) sweep after
//! `analyze`, each figure a PNG that is not blank; the bag reader on the bag
//! of an `ecosystem.sh --record` run, its numbers those of the run's
//! records. (The external controller, `examples/external_controller.py`,
//! drives a slot in `tests/rclpy.rs`, whose records equal the in-process
//! run's.)

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

mod support;

use support::root;

fn bin() -> PathBuf {
    support::bin_dir(&[
        "spatial-ee",
        "physics_node",
        "controller_node",
        "evolution_manager",
        "bag_recorder",
    ])
}

/// A short experiment: 6 robots, 3 generations, short windows.
const TINY: &str = "name: tiny\nseed: 5\ngenerations: 3\npopulation: {initial: 6, min: 2, max: 60}\n\
    evaluation: {duration_s: 0.5}\nwindow: {duration_s: 0.6, decimation: 2}\n\
    pairing: {method: proximity, radius: 30}\nreproduction: {spawn_radius: 2}\n";

fn spatial_ee(args: &[&str], what: &str) {
    let out = support::output(
        Command::new(bin().join("spatial-ee"))
            .args(args)
            .current_dir(root()),
        Duration::from_secs(300),
        &[],
    );
    support::ok(&out, what);
}

/// `python examples/SCRIPT ARGS`, with the venv's Python; its stdout.
fn example(script: &str, args: &[&str]) -> String {
    let out = support::output(
        Command::new(support::venv_python())
            .arg(root().join("examples").join(script))
            .args(args)
            .current_dir(root()),
        Duration::from_secs(120),
        &[],
    );
    support::ok(&out, script);
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Panics unless `path` is a PNG with more than a few colours and some
/// dark pixels (lines, labels): a figure, not an empty canvas.
fn assert_a_figure(path: &Path) {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    ));
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("png frame");
    let channels = info.line_size / info.width as usize;
    let mut colours = std::collections::BTreeSet::new();
    let mut dark = 0usize;
    for p in buf[..info.buffer_size()].chunks(channels) {
        colours.insert((p[0] / 16, p[1] / 16, p[2] / 16));
        if p[0] < 100 && p[1] < 100 && p[2] < 100 {
            dark += 1;
        }
    }
    assert!(
        colours.len() > 5 && dark > 500,
        "{} looks blank: {} colours, {dark} dark pixels",
        path.display(),
        colours.len()
    );
}

#[test]
fn the_plotting_example_draws_a_run_and_a_sweep() {
    let dir = support::tmp("examples", "plot");
    let cfg = dir.join("tiny.yaml");
    std::fs::write(&cfg, TINY).expect("config");
    let run = dir.join("run");
    spatial_ee(
        &[
            "run",
            cfg.to_str().expect("utf-8"),
            "--out",
            run.to_str().expect("utf-8"),
        ],
        "spatial-ee run",
    );
    let png = dir.join("run.png");
    let printed = example(
        "plot_run.py",
        &[
            run.to_str().expect("utf-8"),
            "--out",
            png.to_str().expect("utf-8"),
        ],
    );
    assert_eq!(printed.trim(), png.display().to_string());
    assert_a_figure(&png);

    // A sweep of 2 cells x 1 seed, analysed, then plotted.
    let grid = dir.join("grid.yaml");
    std::fs::write(
        &grid,
        "name: tiny-sweep\nbase: tiny.yaml\naxes:\n  pairing.radius: [1.0, 30.0]\nseeds: 1\n",
    )
    .expect("grid");
    let sweep = dir.join("sweep");
    let s = sweep.to_str().expect("utf-8");
    spatial_ee(
        &[
            "sweep",
            grid.to_str().expect("utf-8"),
            "--out",
            s,
            "--workers",
            "2",
        ],
        "spatial-ee sweep",
    );
    spatial_ee(&["analyze", s], "spatial-ee analyze");
    let png = dir.join("sweep.png");
    example("plot_run.py", &[s, "--out", png.to_str().expect("utf-8")]);
    assert_a_figure(&png);

    // Neither a run nor a sweep: said, not a traceback.
    let out = support::output(
        Command::new(support::venv_python())
            .arg(root().join("examples/plot_run.py"))
            .arg(&dir),
        Duration::from_secs(60),
        &[],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("neither a run folder"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_bag_example_reads_what_the_run_recorded() {
    support::require_loopback_only();
    let dir = support::tmp("examples", "bag");
    let cfg = dir.join("tiny.yaml");
    std::fs::write(&cfg, TINY).expect("config");
    let (run, bag) = (dir.join("run"), dir.join("bag"));
    let out = support::output(
        Command::new("bash")
            .arg(root().join("launch_scripts/ecosystem.sh"))
            .arg(&cfg)
            .arg("--out")
            .arg(&run)
            .arg("--record")
            .arg(&bag)
            .env("SPATIAL_EE_BIN_DIR", bin())
            .env("ROS_DOMAIN_ID", (30 + std::process::id() % 60).to_string()),
        Duration::from_secs(300),
        &[&run.join("logs")],
    );
    support::ok(&out, "ecosystem.sh --record");
    let printed = example("read_bag.py", &[bag.to_str().expect("utf-8"), "--json"]);
    let got: serde_json::Value = serde_json::from_str(printed.trim()).expect("read_bag.py JSON");
    // Every generation the run recorded, with its population.
    let csv = std::fs::read_to_string(run.join("generations.csv")).expect("generations.csv");
    let rows: Vec<(u64, u64)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let mut f = l.split(',');
            let g = f.next().expect("generation").parse().expect("generation");
            let p = f.next().expect("population").parse().expect("population");
            (g, p)
        })
        .filter(|(g, _)| *g > 0)
        .collect();
    let from_bag: Vec<(u64, u64)> = got["generations"]
        .as_array()
        .expect("generations")
        .iter()
        .map(|g| {
            (
                g["generation"].as_u64().unwrap(),
                g["population"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(from_bag, rows, "{printed}");
    assert_eq!(got["generations"][2]["outcome"], "completed", "{printed}");
    assert_eq!(
        got["window_ends"].as_array().map(Vec::len),
        Some(3),
        "{printed}"
    );
    assert_eq!(got["topics"]["/evolution/config"], 1, "{printed}");
    let _ = std::fs::remove_dir_all(&dir);
}
