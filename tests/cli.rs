//! End-to-end checks of the `spatial-ee` binary (model, demo, what `--help`
//! lists) and of `spatial-ee-bench` (arena, controller, generation).

use std::path::PathBuf;
use std::process::{Command, Output};
use std::time::Duration;

mod support;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spatial-ee"))
}

/// `spatial-ee ARGS` to its end, bounded in time.
fn run(args: &[&str]) -> Output {
    support::output(bin().args(args), Duration::from_secs(180), &[])
}

fn run_ok(args: &[&str]) -> String {
    succeeded(run(args), "spatial-ee", args)
}

/// `spatial-ee-bench ARGS` to its end, bounded in time; its stdout.
fn bench_ok(args: &[&str]) -> String {
    let out = support::output(
        Command::new(env!("CARGO_BIN_EXE_spatial-ee-bench")).args(args),
        Duration::from_secs(180),
        &[],
    );
    succeeded(out, "spatial-ee-bench", args)
}

fn succeeded(out: Output, what: &str, args: &[&str]) -> String {
    assert!(
        out.status.success(),
        "{what} {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 stdout")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("spatial-ee-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir.join(name)
}

#[test]
fn model_prints_names_and_mass() {
    let v: serde_json::Value =
        serde_json::from_str(&run_ok(&["model", "--robots", "3"])).expect("json");
    let names = |k: &str| -> Vec<String> {
        v[k].as_array()
            .unwrap_or_else(|| panic!("{k} is not a list: {v}"))
            .iter()
            .map(|x| x.as_str().expect("name").to_string())
            .collect()
    };
    let actuators = names("actuators");
    assert_eq!(actuators.len(), 24);
    assert_eq!(actuators[0], "r0_neck");
    assert_eq!(actuators[23], "r2_br_leg");
    assert_eq!(
        names("joints").len(),
        27,
        "8 hinges + 1 free joint per robot"
    );
    let bodies = names("bodies");
    assert_eq!(bodies[0], "world");
    assert!(bodies.contains(&"r2_core".to_string()));
    let mass = v["robot_mass_kg"].as_f64().expect("robot_mass_kg");
    assert!((mass - 2.29).abs() <= 0.02, "{mass}");
}

#[test]
fn model_zero_robots_still_reports_the_robot_mass() {
    let v: serde_json::Value =
        serde_json::from_str(&run_ok(&["model", "--robots", "0"])).expect("json");
    assert_eq!(v["actuators"].as_array().map(Vec::len), Some(0));
    assert!((v["robot_mass_kg"].as_f64().expect("mass") - 2.29).abs() <= 0.02);
}

#[test]
fn saved_xml_loads_and_steps_in_mujoco_and_its_python_bindings() {
    let path = tmp("world.xml");
    run_ok(&[
        "model",
        "--robots",
        "4",
        "--save-xml",
        path.to_str().expect("utf-8 path"),
    ]);
    // MuJoCo itself (through the Rust bindings) from the file alone.
    let model = mujoco_rs::prelude::MjModel::from_xml(&path).expect("MuJoCo loads the saved world");
    assert_eq!(model.ffi().nu, 32);
    let mut data = mujoco_rs::prelude::MjData::new(&model);
    for _ in 0..200 {
        data.step();
    }
    assert!(data.qpos().iter().all(|q| q.is_finite()));
    // MuJoCo's own Python bindings, installed by launch_scripts/setup.sh.
    let python = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} missing: run `bash launch_scripts/setup.sh`",
        python.display()
    );
    let script = "import sys, mujoco\n\
        m = mujoco.MjModel.from_xml_path(sys.argv[1])\n\
        d = mujoco.MjData(m)\n\
        [mujoco.mj_step(m, d) for _ in range(200)]\n\
        print(mujoco.__version__, m.nu, m.nbody, round(float(d.time), 3))\n";
    let out = support::output(
        Command::new(&python).args(["-c", script, path.to_str().expect("utf-8 path")]),
        Duration::from_secs(60),
        &[],
    );
    assert!(
        out.status.success(),
        "python: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "3.17.0 32 61 0.4"
    );
}

#[test]
fn too_many_robots_is_a_clear_error() {
    let out = run(&["model", "--robots", "151"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("151 robots requested, the arena holds at most 150"),
        "{err}"
    );
}

#[test]
fn demo_runs_and_reports() {
    let out = run_ok(&["demo", "--robots", "3", "--seconds", "0.5", "--seed", "4"]);
    assert!(out.contains("3 robots, 0.5 simulated s"), "{out}");
    assert!(out.contains("mean net displacement"), "{out}");
    // Same seed, same numbers (the wall-clock line aside).
    let again = run_ok(&["demo", "--robots", "3", "--seconds", "0.5", "--seed", "4"]);
    let table = |s: &str| {
        s.lines()
            .filter(|l| !l.contains("wall s"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(table(&out), table(&again));
    let bad = run(&["demo", "--seconds=-1"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--seconds must be a positive number"));
}

#[test]
fn bench_arena_prints_one_json_object_with_the_ratio() {
    let out = bench_ok(&["arena", "--robots", "2", "--steps", "80", "--rebuilds", "3"]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    for key in [
        "ratio",
        "bare_mj_step_steps_per_s",
        "arena_steps_per_s",
        "rss_growth_mib",
    ] {
        assert!(
            v[key].as_f64().is_some_and(f64::is_finite),
            "{key} missing in {v}"
        );
    }
    assert!(v["ratio"].as_f64().expect("ratio") > 0.0);
}

#[test]
fn bench_controller_prints_the_ratio_to_physics() {
    let out = bench_ok(&[
        "controller",
        "--robots",
        "3",
        "--steps",
        "40",
        "--genomes",
        "5",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    for key in [
        "ratio_to_physics",
        "controller_ns_per_robot_step",
        "decode_us_per_genome",
        "controller_us_per_step_100_robots",
    ] {
        assert!(
            v[key].as_f64().is_some_and(|x| x.is_finite() && x > 0.0),
            "{key} missing in {v}"
        );
    }
}

#[test]
fn bench_generation_splits_the_time_and_prints_the_ratios() {
    let out = bench_ok(&[
        "generation",
        "--robots",
        "4",
        "--window-s",
        "0.5",
        "--eval-s",
        "0.2",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    for key in [
        "mating_ratio",
        "eval_speedup_2_threads",
        "window_steps_per_s",
        "bare_mj_step_steps_per_s",
    ] {
        assert!(
            v[key].as_f64().is_some_and(|x| x.is_finite() && x > 0.0),
            "{key} missing in {v}"
        );
    }
    for phase in ["evaluation", "mating_window", "selection", "records"] {
        assert!(
            v["wall_s"][phase].as_f64().is_some_and(f64::is_finite),
            "{phase} missing in {v}"
        );
    }
}

#[test]
fn bench_arena_memory_does_not_grow_with_rebuilds() {
    // A leaked world per rebuild (a 30-robot MjModel + MjData) would add
    // megabytes per rebuild; what grows is the allocator's first pools.
    let growth = |rebuilds: u32| {
        let out = bench_ok(&[
            "arena",
            "--robots",
            "2",
            "--steps",
            "40",
            "--rebuilds",
            &rebuilds.to_string(),
        ]);
        let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
        v["rss_growth_mib"].as_f64().expect("rss_growth_mib")
    };
    let (few, many) = (growth(10), growth(60));
    eprintln!("RSS growth: {few:.2} MiB over 10 rebuilds, {many:.2} MiB over 60");
    assert!(few < 32.0, "{few} MiB over 10 rebuilds");
    assert!(
        many - few < 5.0,
        "50 more rebuilds of a 30-robot world grew the RSS by {:.2} MiB: a leak",
        many - few
    );
}

#[test]
fn help_lists_what_users_run_and_the_benches_are_their_own_binary() {
    let help = run_ok(&["--help"]);
    for cmd in [
        "run", "sweep", "analyze", "report", "replay", "video", "demo",
    ] {
        assert!(
            help.contains(&format!("  {cmd} ")),
            "{cmd} missing in\n{help}"
        );
    }
    assert!(
        !help.contains("bench"),
        "the user binary lists a bench:\n{help}"
    );
    let old = run(&["bench", "arena"]);
    assert_eq!(
        old.status.code(),
        Some(2),
        "`spatial-ee bench` is no command"
    );
    let benches = bench_ok(&["--help"]);
    for b in [
        "arena",
        "controller",
        "generation",
        "dds",
        "ecosystem",
        "record",
        "sweep",
        "faults",
        "analyze",
        "forge",
    ] {
        assert!(
            benches.contains(&format!("  {b} ")),
            "{b} missing in\n{benches}"
        );
    }
}
