//! `spatial-ee analyze` and `spatial-ee report` end to end: synthetic sweep
//! folders written here with outcomes chosen so every table cell, phi and
//! the critical value are known exactly (a crossing between two values, no
//! crossing, all runs unfinished, one corrupt run); bad input; the page in
//! headless Chromium (no console error, every figure present with a
//! non-zero size, a screenshot that is not blank); and the report of a real
//! short quickstart run.

#[path = "support/provenance.rs"]
mod provenance;
mod support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spatial-ee"))
}

/// Runs `cmd` with a deadline: killed and the test failed past it. Its
/// output is read while it runs (a full pipe would block it).
fn run_with_deadline(mut cmd: Command, deadline: Duration) -> Output {
    use std::io::Read;
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            let _ = r.read_to_end(&mut buf);
            buf
        })
    };
    let out = drain(Box::new(child.stdout.take().expect("stdout")));
    let err = drain(Box::new(child.stderr.take().expect("stderr")));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            break status;
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            let err = err.join().unwrap_or_default();
            panic!(
                "{cmd:?} did not finish within {deadline:?}; stderr: {}",
                String::from_utf8_lossy(&err)
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    Output {
        status,
        stdout: out.join().unwrap_or_default(),
        stderr: err.join().unwrap_or_default(),
    }
}

fn spatial_ee(args: &[&str]) -> Output {
    let mut cmd = bin();
    cmd.args(args);
    run_with_deadline(cmd, Duration::from_secs(120))
}

fn ok(args: &[&str]) -> String {
    let out = spatial_ee(args);
    assert!(
        out.status.success(),
        "spatial-ee {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

/// A header with the columns another branch adds (`diverged`,
/// `arena_resets`) before `wall_s`: the analysis reads by name.
const HEADER: &str = "generation,population,births,deaths,matings,mean_pair_distance,fitness_min,fitness_mean,fitness_max,fitness_std,energy_mean,energy_min,energy_max,dispersion,zone_occupancy,diverged,arena_resets,wall_s";

#[derive(Clone, Copy)]
struct RunSpec {
    outcome: &'static str,
    last: u64,
    final_pop: usize,
    best: f64,
    /// fitness_mean of the last generation with a population.
    fitness: f64,
    /// fitness_max of the last two generations (None: 1 in every row).
    final_max: Option<f64>,
}

const fn r(outcome: &'static str, last: u64, final_pop: usize, best: f64, fitness: f64) -> RunSpec {
    RunSpec {
        outcome,
        last,
        final_pop,
        best,
        fitness,
        final_max: None,
    }
}

impl RunSpec {
    /// The final generation's best fitness (an extinct run's: of the
    /// generation before its empty last one, whose fitness_max is empty).
    const fn final_max(self, max: f64) -> Self {
        RunSpec {
            final_max: Some(max),
            ..self
        }
    }
}

/// A minimal, valid finished run folder.
fn write_run(dir: &Path, seed: u64, s: RunSpec) {
    std::fs::create_dir_all(dir).expect("run dir");
    std::fs::write(
        dir.join("config.yaml"),
        format!("name: synthetic\nseed: {seed}\ngenerations: 10\n"),
    )
    .expect("config");
    let mut csv = format!("{HEADER}\n");
    for g in 0..=s.last {
        let extinct_end = s.outcome == "extinct" && g == s.last;
        let pop = if g == s.last { s.final_pop } else { 10 };
        let fit = if extinct_end {
            String::new()
        } else if g + 1 >= s.last {
            s.fitness.to_string()
        } else {
            "0.1".to_owned()
        };
        let max = match s.final_max {
            Some(_) if extinct_end => String::new(),
            Some(m) if g + 1 >= s.last => m.to_string(),
            _ => "1".to_owned(),
        };
        csv.push_str(&format!(
            "{g},{pop},2,2,1,1.5,0,{fit},{max},0.1,,,,8,,0,0,0.5\n"
        ));
    }
    std::fs::write(dir.join("generations.csv"), csv).expect("csv");
    let genome = |w: f64| {
        format!(
            "{{\"conns\":[{{\"dst\":5,\"inn\":0,\"on\":true,\"src\":0,\"w\":{w}}}],\"nodes\":[]}}"
        )
    };
    std::fs::write(
        dir.join("genomes.jsonl"),
        format!(
            "{{\"id\":0,\"parents\":[],\"birth_generation\":0,\"fitness\":0.1,\"genome\":{}}}\n{{\"id\":1,\"parents\":[],\"birth_generation\":0,\"fitness\":null,\"genome\":{}}}\n",
            genome(0.0),
            genome(10.0)
        ),
    )
    .expect("genomes");
    std::fs::write(
        dir.join("events.jsonl"),
        format!(
            "{{\"generation\":{},\"kind\":\"deaths\",\"ids\":[0]}}\n",
            s.last
        ),
    )
    .expect("events");
    std::fs::write(
        dir.join("summary.json"),
        format!(
            "{{\"outcome\":\"{}\",\"last_generation\":{},\"seed\":{seed},\"best_fitness\":{},\"best_genome_id\":0,\"wall_s\":1.0,\"generations_planned\":10,\"final_population\":{}}}",
            s.outcome, s.last, s.best, s.final_pop
        ),
    )
    .expect("summary");
}

/// Writes `sweep.yaml` for `axes` and `runs` (values, seed, folder).
fn write_sweep(
    dir: &Path,
    axes: &[(&str, &[&str])],
    seeds: &[u64],
    runs: &[(Vec<&str>, u64)],
) -> Vec<PathBuf> {
    let mut y = String::from(
        "version: 1\nname: test-grid\ngrid_file: grid.yaml\nbase: /x/base.yaml\nbase_config: {name: base, seed: 1}\nsomething_new: [1, 2]\naxes:\n",
    );
    if axes.is_empty() {
        y = y.replace("axes:\n", "axes: []\n");
    }
    for (k, v) in axes {
        y.push_str(&format!("  - key: {k}\n    values: [{}]\n", v.join(", ")));
    }
    y.push_str(&format!(
        "seeds: [{}]\nruns:\n",
        seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let mut dirs = Vec::new();
    for (i, (values, seed)) in runs.iter().enumerate() {
        let sets: Vec<String> = axes
            .iter()
            .zip(values)
            .map(|((k, _), v)| format!("{k}={v}"))
            .collect();
        let rel = format!(
            "{}/seed-{seed:03}",
            if sets.is_empty() {
                "base".to_owned()
            } else {
                sets.join(",")
            }
        );
        y.push_str(&format!(
            "  - index: {i}\n    dir: \"{rel}\"\n    seed: {seed}\n    values: [{}]\n    sets: [{}]\n",
            values.join(", "),
            sets.iter().map(|s| format!("\"{s}\"")).collect::<Vec<_>>().join(", ")
        ));
        dirs.push(dir.join(rel));
    }
    std::fs::create_dir_all(dir).expect("sweep dir");
    std::fs::write(dir.join("sweep.yaml"), y).expect("sweep.yaml");
    dirs
}

/// A CSV file as rows of header -> field.
fn read_csv(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    lines
        .map(|l| {
            // test data has no quoted commas except in the `held` column,
            // which has none with a single other axis
            header
                .iter()
                .map(|h| h.to_string())
                .zip(l.split(',').map(str::to_owned))
                .collect()
        })
        .collect()
}

fn num(row: &BTreeMap<String, String>, key: &str) -> f64 {
    let v = row
        .get(key)
        .unwrap_or_else(|| panic!("no column {key} in {row:?}"));
    if v.is_empty() {
        f64::NAN
    } else {
        v.parse().unwrap_or_else(|e| panic!("{key}={v}: {e}"))
    }
}

fn assert_close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() < 1e-9 || (a.is_nan() && b.is_nan()),
        "{what}: {a} != {b}"
    );
}

/// zones.count {9, 11, 13} x energy.mating_cost {10, 25}, seeds {1, 2}:
/// at cost 10, phi = -1, +1, +0.5 (crossing at exactly 10, every resample
/// too); at cost 25 every run goes extinct (no crossing).
fn crossing_sweep(dir: &Path) {
    let cost10 = [
        (
            "9",
            [r("extinct", 4, 0, 0.5, 0.2), r("extinct", 6, 0, 0.7, 0.4)],
        ),
        (
            "11",
            [
                r("exploded", 8, 100, 1.0, 0.6),
                r("exploded", 10, 100, 1.5, 0.8),
            ],
        ),
        (
            "13",
            [
                r("exploded", 5, 100, 2.0, 0.9),
                r("completed", 10, 12, 1.2, 0.5),
            ],
        ),
    ];
    let mut runs = Vec::new();
    let mut specs = Vec::new();
    for (z, pair) in &cost10 {
        for (k, s) in pair.iter().enumerate() {
            runs.push((vec![*z, "10"], k as u64 + 1));
            specs.push(*s);
        }
    }
    for z in ["9", "11", "13"] {
        for seed in [1, 2] {
            runs.push((vec![z, "25"], seed));
            specs.push(r("extinct", 3, 0, 0.3, 0.1));
        }
    }
    let dirs = write_sweep(
        dir,
        &[
            ("zones.count", &["9", "11", "13"]),
            ("energy.mating_cost", &["10", "25"]),
        ],
        &[1, 2],
        &runs,
    );
    for ((d, s), (_, seed)) in dirs.iter().zip(specs).zip(&runs) {
        write_run(d, *seed, s);
    }
}

#[test]
fn a_crossing_between_two_values_and_every_table_cell_is_exact() {
    let dir = support::tmp("analyze", "crossing");
    crossing_sweep(&dir);
    let out = ok(&["analyze", dir.to_str().expect("utf-8")]);
    let report = dir.join("report");
    assert_eq!(out.trim(), report.join("index.html").display().to_string());

    let cells = read_csv(&report.join("cells.csv"));
    assert_eq!(cells.len(), 6, "one row per cell");
    let cell = |z: &str, c: &str| {
        cells
            .iter()
            .find(|row| row["zones.count"] == z && row["energy.mating_cost"] == c)
            .unwrap_or_else(|| panic!("cell {z},{c}"))
    };
    let a = cell("9", "10");
    for (k, v) in [
        ("listed", 2.0),
        ("runs", 2.0),
        ("unfinished", 0.0),
        ("unreadable", 0.0),
        ("completed", 0.0),
        ("completed_pct", 0.0),
        ("extinct", 2.0),
        ("extinct_pct", 100.0),
        ("exploded", 0.0),
        ("exploded_pct", 0.0),
        ("generations_mean", 5.0),
        ("generations_max", 6.0),
        ("best_fitness_max", 0.7),
        ("final_fitness_mean", 0.3),
        ("final_fitness_sd", 0.02f64.sqrt()),
        ("final_population_mean", 0.0),
        ("final_population_sd", 0.0),
        ("final_population_min", 0.0),
        ("final_population_max", 0.0),
    ] {
        assert_close(num(a, k), v, &format!("9,10 {k}"));
    }
    let b = cell("13", "10");
    for (k, v) in [
        ("runs", 2.0),
        ("completed", 1.0),
        ("completed_pct", 50.0),
        ("extinct", 0.0),
        ("exploded", 1.0),
        ("exploded_pct", 50.0),
        ("generations_mean", 7.5),
        ("generations_max", 10.0),
        ("best_fitness_max", 2.0),
        ("final_fitness_mean", 0.7),
        ("final_fitness_sd", 0.08f64.sqrt()),
        ("final_population_mean", 56.0),
        ("final_population_sd", (2.0 * 44.0f64 * 44.0).sqrt()),
        ("final_population_min", 12.0),
        ("final_population_max", 100.0),
    ] {
        assert_close(num(b, k), v, &format!("13,10 {k}"));
    }
    assert_close(num(cell("11", "25"), "extinct_pct"), 100.0, "11,25 extinct");

    let phi = read_csv(&report.join("phi.csv"));
    assert_eq!(phi.len(), 6);
    let at = |held: &str, z: &str| {
        phi.iter()
            .find(|r| r["held"] == held && r["zones.count"] == z)
            .unwrap_or_else(|| panic!("{held} {z}"))
    };
    for (z, p, lo, hi) in [
        ("9", -1.0, -1.0, -1.0),
        ("11", 1.0, 1.0, 1.0),
        ("13", 0.5, 0.0, 1.0),
    ] {
        let row = at("energy.mating_cost=10", z);
        assert_close(num(row, "phi"), p, "phi");
        assert_close(num(row, "phi_lo95"), lo, "phi lo");
        assert_close(num(row, "phi_hi95"), hi, "phi hi");
        assert_close(num(row, "critical_value"), 10.0, "critical value");
        assert_close(num(row, "critical_lo95"), 10.0, "critical lo");
        assert_close(num(row, "critical_hi95"), 10.0, "critical hi");
    }
    for z in ["9", "11", "13"] {
        let row = at("energy.mating_cost=25", z);
        assert_close(num(row, "phi"), -1.0, "phi at cost 25");
        assert_eq!(row["critical_value"], "no crossing");
    }
    let md = std::fs::read_to_string(report.join("phi.md")).expect("phi.md");
    assert!(md.starts_with("| held | zones.count |"), "{md}");
    let html = std::fs::read_to_string(report.join("index.html")).expect("index.html");
    assert!(
        html.contains("phi crosses 0 at zones.count = 10.00"),
        "critical sentence"
    );
    assert!(
        html.contains("phi does not cross 0 in the grid of zones.count"),
        "no-crossing sentence"
    );
    for fig in [
        "outcomes",
        "phi",
        "heatmap_completion_0_1",
        "heatmap_extinction_0_1",
        "heatmap_explosion_0_1",
        "heatmap_final_fitness_0_1",
        "heatmap_final_population_0_1",
        "heatmap_final_best_fitness_0_1",
        "final_population_histogram",
        "final_population_vs_final_best_fitness",
        "final_population_vs_best_fitness",
        "diversity",
        "curves_cell000",
    ] {
        assert!(
            html.contains(&format!("id=\"fig-{fig}\"")),
            "figure {fig} on the page"
        );
        assert!(
            report.join("figures").join(format!("{fig}.svg")).exists(),
            "figures/{fig}.svg"
        );
    }
    assert!(
        !html.contains("<script")
            && !html.contains("http://www.w3.org/1999/xlink\" href")
            && !html.contains("src=\"http"),
        "self-contained"
    );

    // Same result with the other axis for phi: mating cost at zones 9 is
    // -1 at both costs.
    let out2 = dir.join("report-cost");
    ok(&[
        "analyze",
        dir.to_str().expect("utf-8"),
        "--axis",
        "energy.mating_cost",
        "--out",
        out2.to_str().expect("utf-8"),
    ]);
    let phi2 = read_csv(&out2.join("phi.csv"));
    assert_eq!(phi2.len(), 6);
    assert!(
        phi2.iter()
            .any(|r| r["held"] == "zones.count=11" && r["critical_value"] != "no crossing")
    );
    // An unknown axis is refused with the known ones named.
    let bad = spatial_ee(&[
        "analyze",
        dir.to_str().expect("utf-8"),
        "--axis",
        "zones.cont",
    ]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success() && err.contains("zones.count, energy.mating_cost"),
        "{err}"
    );
}

/// zones.count {9, 11, 13} x energy.mating_cost {10, 25, 50}, seeds {1,
/// 2}. Pooled over the cost, per zone count 6 runs: 9: 3 extinct (phi
/// -0.5); 11: 3 exploded (+0.5); 13: 4 exploded (+2/3): the critical value
/// is exactly 10. Pooled over the zone count instead, phi per cost is
/// +1/3, +1/6, +1/6 (no crossing). The runs of cell (9, 10) end with
/// best fitness 0.617 (extinct: its last generation with a population)
/// and 0.821.
fn pooled_sweep(dir: &Path) {
    let costs = ["10", "25", "50"];
    let e = r("extinct", 4, 0, 0.5, 0.2);
    let c = r("completed", 10, 12, 1.0, 0.5);
    let x = r("exploded", 6, 100, 2.0, 0.9);
    let plan: [(&str, [[RunSpec; 2]; 3]); 3] = [
        (
            "9",
            [[e.final_max(0.617), c.final_max(0.821)], [e, c], [e, c]],
        ),
        ("11", [[x, c], [x, c], [x, c]]),
        ("13", [[x, x], [x, c], [x, c]]),
    ];
    let mut runs = Vec::new();
    let mut specs = Vec::new();
    for (z, per_cost) in &plan {
        for (cost, pair) in costs.iter().zip(per_cost) {
            for (k, s) in pair.iter().enumerate() {
                runs.push((vec![*z, *cost], k as u64 + 1));
                specs.push(*s);
            }
        }
    }
    let dirs = write_sweep(
        dir,
        &[
            ("zones.count", &["9", "11", "13"]),
            ("energy.mating_cost", &costs),
        ],
        &[1, 2],
        &runs,
    );
    for ((d, s), (_, seed)) in dirs.iter().zip(specs).zip(&runs) {
        write_run(d, *seed, s);
    }
}

#[test]
fn pooling_over_the_mating_cost_puts_the_pooled_phi_first() {
    let dir = support::tmp("analyze", "pooled");
    pooled_sweep(&dir);
    let d = dir.to_str().expect("utf-8");
    let out = spatial_ee(&[
        "analyze",
        d,
        "--no-diversity",
        "--pool",
        "energy.mating_cost",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let report = dir.join("report");

    let phi = read_csv(&report.join("pooled_phi.csv"));
    assert_eq!(phi.len(), 3, "one slice over the zone counts");
    for (row, (z, ext, exp, p)) in phi.iter().zip([
        ("9", 3.0, 0.0, -0.5),
        ("11", 0.0, 3.0, 0.5),
        ("13", 0.0, 4.0, 2.0 / 3.0),
    ]) {
        assert_eq!(
            (row["held"].as_str(), row["zones.count"].as_str()),
            ("all", z)
        );
        assert_close(num(row, "runs"), 6.0, "runs over the 3 costs");
        assert_close(num(row, "extinctions"), ext, "extinctions");
        assert_close(num(row, "explosions"), exp, "explosions");
        assert_close(num(row, "phi"), p, &format!("pooled phi at {z}"));
        assert_close(num(row, "critical_value"), 10.0, "n_c");
    }
    let cells = read_csv(&report.join("pooled_cells.csv"));
    assert_eq!(cells.len(), 3);
    assert!(
        !cells[0].contains_key("energy.mating_cost"),
        "{:?}",
        cells[0]
    );
    assert_eq!(
        (cells[0]["zones.count"].as_str(), cells[0]["runs"].as_str()),
        ("9", "6")
    );
    assert_close(num(&cells[0], "extinct_pct"), 50.0, "9: extinct %");
    assert!(report.join("pooled_phi.md").exists() && report.join("pooled_cells.md").exists());
    // The unpooled tables are there as before: 3 cost slices x 3 counts.
    assert_eq!(read_csv(&report.join("phi.csv")).len(), 9);
    assert_eq!(read_csv(&report.join("cells.csv")).len(), 9);

    let pooled_line = err
        .find("pooled over energy.mating_cost: phi crosses 0 at zones.count = 10.00")
        .unwrap_or_else(|| panic!("pooled critical sentence: {err}"));
    let slice_line = err
        .find("energy.mating_cost=10: phi")
        .unwrap_or_else(|| panic!("per-slice sentence: {err}"));
    assert!(pooled_line < slice_line, "pooled first: {err}");

    let html = std::fs::read_to_string(report.join("index.html")).expect("html");
    let at = |needle: &str| {
        html.find(needle)
            .unwrap_or_else(|| panic!("{needle:?} not on the page"))
    };
    let pooled = at("<h2>Pooled over energy.mating_cost</h2>");
    assert!(pooled < at("<h2>Grid</h2>"), "the pooled section first");
    assert!(pooled < at("<h2>Outcomes per cell</h2>"));
    assert!(pooled < at("<h2>Order parameter phi over zones.count</h2>"));
    assert!(pooled < at("id=\"pooled_cells\"") && at("id=\"pooled_phi\"") < at("id=\"cells\""));
    assert!(at("id=\"fig-phi_pooled\"") < at("<h2>Grid</h2>"));
    assert_eq!(html.matches("id=\"fig-phi_pooled\"").count(), 1);
    assert!(
        at("pooled over energy.mating_cost: phi crosses 0 at zones.count = 10.00")
            < at("<h2>Grid</h2>")
    );
    assert!(report.join("figures/phi_pooled.svg").exists());

    // The figures stay unpooled: the final best fitness heatmap's cell
    // (9, 10) is the mean of 0.617 and 0.821; the final-generation scatter.
    let heat = std::fs::read_to_string(report.join("figures/heatmap_final_best_fitness_0_1.svg"))
        .expect("heatmap");
    assert!(
        heat.contains(">\n0.719\n<"),
        "mean final best of cell (9, 10)"
    );
    assert!(
        report
            .join("figures/final_population_vs_final_best_fitness.svg")
            .exists()
    );
    assert!(html.contains("best fitness of its final generation"));
    assert!(html.contains("best fitness reached over the whole run"));

    // Pooled over the zone count: phi over the cost is +1/3, +1/6, +1/6: no
    // crossing, said on stderr and the page, and no n_c.
    let out2 = dir.join("report-zones");
    let o = out2.to_str().expect("utf-8");
    let res = spatial_ee(&[
        "analyze",
        d,
        "--no-diversity",
        "--pool",
        "zones.count",
        "--out",
        o,
    ]);
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(res.status.success(), "{err}");
    assert!(
        err.contains(
            "pooled over zones.count: phi does not cross 0 in the grid of energy.mating_cost"
        ),
        "{err}"
    );
    let phi = read_csv(&out2.join("pooled_phi.csv"));
    for (row, p) in phi.iter().zip([1.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0]) {
        assert_close(num(row, "phi"), p, "pooled phi over the cost");
        assert_eq!(row["critical_value"], "no crossing");
    }
    let html = std::fs::read_to_string(out2.join("index.html")).expect("html");
    assert!(html.contains("<h2>Pooled over zones.count</h2>"));

    // Bad input: refused before anything is written.
    for (args, want) in [
        (
            vec!["--pool", "nope"],
            "--pool nope: the sweep has no such axis (its axes: zones.count, energy.mating_cost)",
        ),
        (
            vec!["--pool", "energy.mating_cost", "--pool", "zones.count"],
            "--pool energy.mating_cost, zones.count pools every axis of the sweep: nothing is left to compare; keep at least one axis",
        ),
        (
            vec![
                "--axis",
                "energy.mating_cost",
                "--pool",
                "energy.mating_cost",
            ],
            "--axis energy.mating_cost is also pooled",
        ),
    ] {
        let bad_out = dir.join("report-bad");
        let mut a = vec![
            "analyze",
            d,
            "--no-diversity",
            "--out",
            bad_out.to_str().expect("utf-8"),
        ];
        a.extend(args.iter().copied());
        let res = spatial_ee(&a);
        let err = String::from_utf8_lossy(&res.stderr);
        assert!(
            !res.status.success() && err.contains(want),
            "{args:?}: {err}"
        );
        assert!(!bad_out.exists(), "{args:?}: nothing written");
    }
}

#[test]
fn no_crossing_in_a_one_axis_grid() {
    let dir = support::tmp("analyze", "nocross");
    let runs: Vec<(Vec<&str>, u64)> = ["1.5", "2.0"]
        .iter()
        .flat_map(|v| [(vec![*v], 1), (vec![*v], 2)])
        .collect();
    let dirs = write_sweep(&dir, &[("pairing.radius", &["1.5", "2.0"])], &[1, 2], &runs);
    for (i, d) in dirs.iter().enumerate() {
        let s = if i % 2 == 0 {
            r("exploded", 7, 100, 1.0, 0.5)
        } else {
            r("completed", 10, 40, 1.0, 0.5)
        };
        write_run(d, runs[i].1, s);
    }
    ok(&["analyze", dir.to_str().expect("utf-8")]);
    let phi = read_csv(&dir.join("report/phi.csv"));
    assert_eq!(phi.len(), 2);
    for row in &phi {
        assert_eq!(row["held"], "all");
        assert_close(num(row, "phi"), 0.5, "phi");
        assert_eq!(row["critical_value"], "no crossing");
    }
    let html = std::fs::read_to_string(dir.join("report/index.html")).expect("html");
    assert!(html.contains("phi does not cross 0 in the grid of pairing.radius"));
    assert!(!html.contains("fig-heatmap"), "no heatmap with one axis");
}

#[test]
fn all_runs_unfinished_are_listed_and_never_counted() {
    let dir = support::tmp("analyze", "unfinished");
    let runs = vec![(vec!["9"], 1), (vec!["9"], 2), (vec!["11"], 1)];
    let dirs = write_sweep(&dir, &[("zones.count", &["9", "11"])], &[1, 2], &runs);
    // running, with some generations; failed; never started (no folder).
    std::fs::create_dir_all(&dirs[0]).expect("dir");
    std::fs::write(dirs[0].join("sweep-running.json"), "{}").expect("marker");
    std::fs::write(
        dirs[0].join("generations.csv"),
        format!("{HEADER}\n0,10,10,0,0,,0,0.1,1,0.1,,,,8,,0,0,0.5\n"),
    )
    .expect("csv");
    std::fs::create_dir_all(&dirs[1]).expect("dir");
    std::fs::write(dirs[1].join("sweep-failed.json"), "{\"error\":\"killed\"}").expect("marker");
    ok(&["analyze", dir.to_str().expect("utf-8")]);
    let cells = read_csv(&dir.join("report/cells.csv"));
    assert_eq!(cells.len(), 2);
    for row in &cells {
        assert_eq!(row["runs"], "0");
        assert_eq!(row["completed_pct"], "", "no percentage without runs");
        assert_eq!(row["generations_mean"], "");
    }
    assert_eq!(cells[0]["listed"], "2");
    assert_eq!(cells[0]["unfinished"], "2");
    assert_eq!(cells[1]["unfinished"], "1");
    let runs = read_csv(&dir.join("report/runs.csv"));
    let status: Vec<&str> = runs.iter().map(|r| r["status"].as_str()).collect();
    assert_eq!(status, ["running", "failed", "not started"]);
    let phi = std::fs::read_to_string(dir.join("report/phi.csv")).expect("phi.csv");
    assert_eq!(
        phi.lines().count(),
        1,
        "header only: no value has a finished run"
    );
    let html = std::fs::read_to_string(dir.join("report/index.html")).expect("html");
    assert!(html.contains("0 finished and counted, 3 not finished"));
    assert!(html.contains("No finished run"));
}

#[test]
fn one_corrupt_run_is_listed_as_unreadable_and_left_out() {
    let dir = support::tmp("analyze", "corrupt");
    let runs = vec![(vec!["9"], 1), (vec!["9"], 2), (vec!["9"], 3)];
    let dirs = write_sweep(&dir, &[("zones.count", &["9"])], &[1, 2, 3], &runs);
    write_run(&dirs[0], 1, r("extinct", 4, 0, 0.5, 0.2));
    write_run(&dirs[1], 2, r("exploded", 4, 100, 0.9, 0.3));
    write_run(&dirs[2], 3, r("exploded", 4, 100, 5.0, 9.0));
    // seed 3: a corrupt line 3 (and a huge best fitness that must not show).
    let csv = dirs[2].join("generations.csv");
    let text = std::fs::read_to_string(&csv).expect("csv");
    let mut lines: Vec<&str> = text.lines().collect();
    lines[2] = "1,10,2,2,1,1.5,0,zzz,1,0.1,,,,8,,0,0,0.5";
    std::fs::write(&csv, lines.join("\n") + "\n").expect("csv");
    ok(&["analyze", dir.to_str().expect("utf-8")]);
    let cells = read_csv(&dir.join("report/cells.csv"));
    let c = &cells[0];
    assert_eq!(
        (
            c["listed"].as_str(),
            c["runs"].as_str(),
            c["unreadable"].as_str()
        ),
        ("3", "2", "1")
    );
    assert_close(num(c, "exploded_pct"), 50.0, "exploded %");
    assert_close(
        num(c, "best_fitness_max"),
        0.9,
        "the corrupt run's fitness is left out",
    );
    let phi = read_csv(&dir.join("report/phi.csv"));
    assert_close(num(&phi[0], "phi"), 0.0, "phi over the two readable runs");
    let runs = std::fs::read_to_string(dir.join("report/runs.csv")).expect("runs.csv");
    let bad = runs
        .lines()
        .find(|l| l.starts_with("2,"))
        .expect("row of run 2");
    assert!(
        bad.contains("unreadable")
            && bad.contains("generations.csv line 3")
            && bad.contains("fitness_mean"),
        "{bad}"
    );
    let html = std::fs::read_to_string(dir.join("report/index.html")).expect("html");
    assert!(html.contains("Unreadable runs, left out of every number"));
}

#[test]
fn a_grid_without_axes_is_one_cell() {
    let dir = support::tmp("analyze", "noaxes");
    let runs = vec![(vec![], 1), (vec![], 2)];
    let dirs = write_sweep(&dir, &[], &[1, 2], &runs);
    write_run(&dirs[0], 1, r("completed", 10, 20, 1.0, 0.5));
    write_run(&dirs[1], 2, r("extinct", 5, 0, 1.0, 0.5));
    ok(&["analyze", dir.to_str().expect("utf-8")]);
    let cells = read_csv(&dir.join("report/cells.csv"));
    assert_eq!(cells.len(), 1);
    assert_eq!(cells[0]["cell"], "all runs");
    assert_close(num(&cells[0], "completed_pct"), 50.0, "completed %");
    let html = std::fs::read_to_string(dir.join("report/index.html")).expect("html");
    assert!(html.contains("phi over all 2 finished runs is -0.500"));
}

/// The regulation success test (`--target`, `--reference`): 5 of 6 runs
/// in band, climbing and near the reference pass; one more failing run
/// (a low gain) fails the cell; `--target` alone is refused.
#[test]
fn the_regulation_test_counts_runs_and_needs_five_of_six() {
    let root = support::tmp("analyze", "regulation");
    let seeds = [1, 2, 3, 4, 5, 6];
    let runs: Vec<(Vec<&str>, u64)> = seeds.iter().map(|&s| (vec![], s)).collect();
    let reference = root.join("reference");
    for (d, &s) in write_sweep(&reference, &[], &seeds, &runs)
        .iter()
        .zip(&seeds)
    {
        write_run(d, s, r("completed", 10, 10, 1.0, 0.2));
    }
    let subject = |name: &str, last_gain: f64| {
        let dir = root.join(name);
        let dirs = write_sweep(&dir, &[], &seeds, &runs);
        for (i, (d, &s)) in dirs.iter().zip(&seeds).enumerate() {
            let spec = match i {
                0 => r("extinct", 6, 0, 1.0, 0.5),
                1 => r("completed", 10, 10, 1.0, last_gain),
                _ => r("completed", 10, 10, 1.0, 0.5),
            };
            write_run(d, s, spec);
        }
        let out = spatial_ee(&[
            "analyze",
            dir.to_str().expect("utf-8"),
            "--no-diversity",
            "--target",
            "10",
            "--reference",
            reference.to_str().expect("utf-8"),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let row = read_csv(&dir.join("report/regulation.csv")).remove(0);
        let runs = read_csv(&dir.join("report/regulation_runs.csv"));
        let html = std::fs::read_to_string(dir.join("report/index.html")).expect("html");
        assert!(html.contains("Population regulation: the success test"));
        (row, runs, String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (row, runs, err) = subject("one_fails", 0.5);
    assert_eq!(row["extinct"], "1");
    assert_eq!(row["in_band"], "5");
    assert_eq!(row["passing"], "5");
    assert_eq!(row["needed"], "5");
    assert_eq!(row["verdict"], "pass");
    assert_close(
        num(&runs[2], "gain"),
        5.0,
        "gain: 0.5 over generation 1's 0.1",
    );
    assert_close(
        num(&runs[2], "best_ratio"),
        1.0,
        "best over the reference's",
    );
    assert!(
        err.contains("regulation test, all runs: pass (5 of 6 runs pass, 5 needed)"),
        "{err}"
    );
    let (row, runs, err) = subject("two_fail", 0.15);
    assert_eq!(row["gain_ok"], "4");
    assert_eq!(row["verdict"], "fail");
    assert_eq!(runs[1]["passes"], "false");
    assert!(err.contains("fail (4 of 6 runs pass, 5 needed)"), "{err}");
    let out = spatial_ee(&[
        "analyze",
        reference.to_str().expect("utf-8"),
        "--target",
        "10",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("--reference"),
        "{err}"
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let empty = support::tmp("analyze", "empty");
    for cmd in ["analyze", "report"] {
        let out = spatial_ee(&[cmd, empty.to_str().expect("utf-8")]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains("holds no sweep (no sweep.yaml) and no run"),
            "{cmd}: {err}"
        );
    }
    // A corrupt genome line: report names the file and line.
    let run = support::tmp("analyze", "badrun");
    write_run(&run, 1, r("completed", 3, 10, 1.0, 0.5));
    let g = run.join("genomes.jsonl");
    let text = std::fs::read_to_string(&g).expect("genomes");
    std::fs::write(&g, text.replace("\"id\":1,", "\"id\":\"one\",")).expect("genomes");
    let out = spatial_ee(&["report", run.to_str().expect("utf-8")]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("genomes.jsonl line 2"),
        "{err}"
    );
    // A cut summary.json.
    std::fs::write(&g, text).expect("genomes");
    std::fs::write(
        run.join("summary.json"),
        "{\"outcome\":\"completed\",\"last_gen",
    )
    .expect("summary");
    let out = spatial_ee(&["report", run.to_str().expect("utf-8")]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("summary.json line 1"),
        "{err}"
    );
    // A torn last CSV row (a killed run) is not an error: the run is
    // reported as unfinished.
    std::fs::remove_file(run.join("summary.json")).expect("rm");
    let csv = run.join("generations.csv");
    let mut text = std::fs::read_to_string(&csv).expect("csv");
    text.push_str("4,10,2");
    std::fs::write(&csv, text).expect("csv");
    ok(&["report", run.to_str().expect("utf-8")]);
    let html = std::fs::read_to_string(run.join("report/index.html")).expect("html");
    assert!(html.contains("Unfinished: summary.json is missing"));
}

/// Debian's headless browser, or `None` (with a note) where it is not
/// installed, except under CI, where launch_scripts/setup.sh installs it.
fn chromium() -> Option<&'static str> {
    let found = ["chromium", "chromium-browser"].into_iter().find(|c| {
        Command::new(c)
            .arg("--version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    });
    if found.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "chromium is missing: launch_scripts/setup.sh installs it"
        );
        eprintln!("skipped: chromium is not installed (launch_scripts/setup.sh installs it)");
    }
    found
}

/// Headless `chromium` with its own profile folder `profile`, nothing
/// fetched in the background: what every page test starts.
fn headless(chromium: &str, profile: &Path) -> Command {
    let mut cmd = Command::new(chromium);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
    ])
    .arg(format!("--user-data-dir={}", profile.display()));
    cmd
}

/// Headless Chromium on the sweep page: loads with no console error, every
/// figure is there with a non-zero size, the screenshot is not blank.
/// Skipped (with a note) where Debian's `chromium` is not installed, except
/// under CI, where launch_scripts/setup.sh installs it.
#[test]
fn the_page_renders_in_headless_chromium() {
    let Some(chromium) = chromium() else {
        return;
    };
    let dir = support::tmp("analyze", "chromium");
    crossing_sweep(&dir);
    ok(&["analyze", dir.to_str().expect("utf-8")]);
    let index = dir.join("report/index.html");
    let html = std::fs::read_to_string(&index).expect("html");
    let figures = html.matches("<figure ").count();
    assert!(figures >= 10, "{figures} figures");

    let browser = |args: &[String], profile: &str| {
        let mut cmd = headless(chromium, &dir.join(profile));
        cmd.args([
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1280,2000",
        ]);
        cmd.args(args);
        run_with_deadline(cmd, Duration::from_secs(90))
    };
    // 1. The page as it is: screenshot, no console message.
    let png_path = dir.join("page.png");
    let out = browser(
        &[
            format!("--screenshot={}", png_path.display()),
            format!("file://{}", index.display()),
        ],
        "profile-shot",
    );
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "chromium: {log}");
    // Chromium's own pages (chrome://, e.g. a "slow network" notice of its
    // start page on a loaded machine) may log too; only ours count.
    let console: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("CONSOLE") && !l.contains("source: chrome://"))
        .collect();
    assert!(console.is_empty(), "console messages: {console:?}");
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png_path).expect("screenshot written"),
    ));
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("png frame");
    assert_eq!((info.width, info.height), (1280, 2000));
    let px = &buf[..info.buffer_size()];
    let channels = info.line_size / info.width as usize;
    let mut distinct = std::collections::BTreeSet::new();
    let mut dark = 0usize;
    for p in px.chunks(channels) {
        distinct.insert((p[0] / 16, p[1] / 16, p[2] / 16));
        if p[0] < 128 && p[1] < 128 && p[2] < 128 {
            dark += 1;
        }
    }
    assert!(
        distinct.len() > 20 && dark > 1000,
        "blank screenshot: {} colours, {dark} dark pixels",
        distinct.len()
    );

    // 2. A copy with a measuring script added (the page itself has none):
    // the DOM after load says each figure's size.
    let probe = "<script>window.addEventListener('load',()=>{const f=[...document.querySelectorAll('figure')];\
        const bad=f.filter(e=>{const r=e.querySelector('svg').getBoundingClientRect();return !(r.width>0&&r.height>0)});\
        const p=document.createElement('pre');p.id='probe';p.textContent='figures='+f.length+' zero='+bad.length;document.body.appendChild(p);});</script>";
    let probed = dir.join("report/probe.html");
    std::fs::write(&probed, html.replace("</body>", &format!("{probe}</body>")))
        .expect("probe page");
    let out = browser(
        &[
            "--dump-dom".to_owned(),
            format!("file://{}", probed.display()),
        ],
        "profile-dom",
    );
    let dom = String::from_utf8_lossy(&out.stdout);
    assert!(
        dom.contains(&format!("figures={figures} zero=0")),
        "figure sizes: {}",
        dom.lines()
            .filter(|l| l.contains("probe"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(
        !log.lines().any(|l| l.contains("CONSOLE")),
        "console: {log}"
    );
}

/// A real short quickstart run (2 generations, short windows, pictures),
/// reported end to end; then it and a second real run (another pairing
/// radius) analyzed as a one-axis sweep.
#[test]
fn report_of_a_real_quickstart_run() {
    let bins = support::bin_dir(&["spatial-ee"]);
    let dir = support::tmp("analyze", "quickstart");
    let config = support::root().join("configs/quickstart.yaml");
    let real_run = |out: &Path, extra: &[&str]| {
        let mut cmd = Command::new(bins.join("spatial-ee"));
        cmd.args([
            "run",
            config.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ])
        .args([
            "--set",
            "generations=2",
            "--set",
            "window.duration_s=4",
            "--set",
            "evaluation.duration_s=2",
        ])
        .args(extra);
        let out = run_with_deadline(cmd, Duration::from_secs(300));
        assert!(
            out.status.success(),
            "run: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let dirs = write_sweep(
        &dir,
        &[("pairing.radius", &["5", "10"])],
        &[1],
        &[(vec!["5"], 1), (vec!["10"], 1)],
    );
    let run = dirs[1].clone();
    real_run(&run, &["--pictures"]);
    real_run(&dirs[0], &["--set", "pairing.radius=5"]);
    let stdout = ok(&["report", run.to_str().expect("utf-8")]);
    let index = run.join("report/index.html");
    assert_eq!(stdout.trim(), index.display().to_string());
    let html = std::fs::read_to_string(&index).expect("html");
    for fig in ["population", "fitness", "space_energy", "diversity"] {
        assert!(html.contains(&format!("id=\"fig-{fig}\"")), "figure {fig}");
    }
    assert!(
        html.contains("id=\"fig-arena_00001\""),
        "the first pictured generation"
    );
    assert!(
        html.contains("id=\"fig-arena_00002\""),
        "the last pictured generation"
    );
    assert!(html.contains("<td>completed</td>"));
    assert!(html.contains("name: quickstart"), "the config");
    // What made the run: in config.yaml, summary.json and on the page.
    let args = ["run", config.to_str().expect("utf-8"), "--pictures"];
    let sessions = provenance::check(
        &run,
        &[provenance::Expect::in_process(
            record::Action::Start,
            true,
            &args,
        )],
    );
    assert!(
        html.contains("<table id=\"provenance\">"),
        "the provenance table"
    );
    let label = sessions.sessions[0].process.commit_label();
    assert!(
        html.contains(&format!("<td>{label}</td>")),
        "the commit {label}"
    );
    assert!(
        !html.contains(record::HEADER_MARKER),
        "the config block shows the config, not the header"
    );
    assert!(!html.contains("<script"));
    // The arena of the last window: start and end, every robot drawn, and
    // how to make its video.
    for fig in ["arena_last_start", "arena_last_end"] {
        let at = html
            .find(&format!("id=\"fig-{fig}\""))
            .unwrap_or_else(|| panic!("figure {fig}"));
        let svg = &html[at..at + html[at..].find("</figure>").expect("figure end")];
        assert_eq!(
            svg.matches("class=\"robot\"").count(),
            16,
            "{fig}: one dot per robot"
        );
    }
    assert!(
        html.contains("generation 2, end of the mating window"),
        "the last window"
    );
    assert!(
        html.contains("No video of this window yet"),
        "how to make its video"
    );
    arena_renders_in_chromium(&dir, &index);
    // With the window's video where the page looks for it, a link to it.
    std::fs::create_dir_all(run.join("videos")).expect("videos");
    std::fs::write(run.join("videos/gen_00002.mp4"), b"not checked").expect("video");
    ok(&["report", run.to_str().expect("utf-8")]);
    let html = std::fs::read_to_string(&index).expect("html");
    assert!(
        html.contains("href=\"../videos/gen_00002.mp4\""),
        "the video's link"
    );
    // analyze on a run folder writes its run report too.
    let out2 = dir.join("r2");
    ok(&[
        "analyze",
        run.to_str().expect("utf-8"),
        "--out",
        out2.to_str().expect("utf-8"),
    ]);
    assert!(out2.join("index.html").exists());
    // The two real runs as a sweep.
    ok(&["analyze", dir.to_str().expect("utf-8")]);
    let cells = read_csv(&dir.join("report/cells.csv"));
    assert_eq!(cells.len(), 2);
    for c in &cells {
        assert_eq!((c["runs"].as_str(), c["completed"].as_str()), ("1", "1"));
        assert_close(num(c, "generations_max"), 2.0, "generations reached");
        assert_close(
            num(c, "final_population_mean"),
            16.0,
            "quickstart keeps 16 robots",
        );
    }
    let html = std::fs::read_to_string(dir.join("report/index.html")).expect("html");
    assert!(
        html.contains(&format!(
            "builds (the commit each run&#39;s provenance names): {label} (2 runs, version {})",
            env!("CARGO_PKG_VERSION")
        )),
        "the one build of both runs"
    );
    assert!(!html.contains("different builds"), "one build: no warning");
    for fig in [
        "outcomes",
        "phi",
        "diversity",
        "curves_cell000",
        "curves_cell001",
    ] {
        assert!(html.contains(&format!("id=\"fig-{fig}\"")), "figure {fig}");
    }
}

/// The run report's arena figures in headless Chromium: both are laid out
/// with a size and hold their robots (skipped, with a note, without
/// Chromium outside CI, as the page test).
fn arena_renders_in_chromium(dir: &Path, index: &Path) {
    let Some(chromium) = chromium() else {
        return;
    };
    let probe = "<script>window.addEventListener('load',()=>{const out=[];for(const id of ['fig-arena_last_start','fig-arena_last_end']){\
        const svg=document.querySelector('#'+id+' svg');const r=svg.getBoundingClientRect();\
        out.push(id+' '+Math.round(r.width)+'x'+Math.round(r.height)+' robots='+svg.querySelectorAll('circle.robot').length);}\
        const p=document.createElement('pre');p.id='probe';p.textContent=out.join(';');document.body.appendChild(p);});</script>";
    let html = std::fs::read_to_string(index).expect("html");
    let probed = index.with_file_name("probe.html");
    std::fs::write(&probed, html.replace("</body>", &format!("{probe}</body>")))
        .expect("probe page");
    let mut cmd = headless(chromium, &dir.join("profile-arena"));
    cmd.arg("--dump-dom")
        .arg(format!("file://{}", probed.display()));
    let out = run_with_deadline(cmd, Duration::from_secs(90));
    let dom = String::from_utf8_lossy(&out.stdout);
    let line = dom
        .lines()
        .find(|l| l.contains("id=\"probe\""))
        .unwrap_or_else(|| {
            panic!(
                "no probe in the DOM: {}",
                String::from_utf8_lossy(&out.stderr)
            )
        });
    let text = line
        .split("id=\"probe\">")
        .nth(1)
        .and_then(|t| t.split('<').next())
        .unwrap_or("");
    for part in text.split(';') {
        let words: Vec<&str> = part.split_whitespace().collect();
        let size: Vec<u32> = words
            .iter()
            .find(|w| w.contains('x') && w.chars().next().is_some_and(|c| c.is_ascii_digit()))
            .map(|w| w.split('x').filter_map(|n| n.parse().ok()).collect())
            .unwrap_or_default();
        assert!(
            size.len() == 2 && size[0] > 300 && size[1] > 300,
            "laid out blank: {line}"
        );
        assert!(part.trim().ends_with("robots=16"), "robots drawn: {line}");
    }
}

/// Runs made by different builds: `analyze` lists each commit with its
/// runs, warns on the console and on the page; one run resumed by another
/// build counts under both, a run without a header is "not recorded".
#[test]
fn analyze_lists_the_builds_and_warns_when_they_differ() {
    let dir = support::tmp("analyze", "builds");
    let dirs = write_sweep(
        &dir,
        &[("zones.count", &["0", "1"])],
        &[1, 2],
        &[
            (vec!["0"], 1),
            (vec!["0"], 2),
            (vec!["1"], 1),
            (vec!["1"], 2),
        ],
    );
    let session = |commit: &str, action: &str| {
        serde_json::json!({
            "action": action, "program": "spatial-ee", "version": "0.1.0",
            "commit": commit, "dirty": false, "mujoco": "3.17.0", "host": "h",
            "threads": 2, "driver": "in-process", "lockstep": null,
            "command": ["spatial-ee", "run"], "started": "2026-12-24T10:00:00Z",
            "ended": "2026-12-24T10:01:00Z",
        })
    };
    for (i, d) in dirs.iter().enumerate() {
        write_run(d, i as u64 % 2 + 1, r("completed", 10, 10, 1.0, 0.5));
    }
    let a = "aaaaaaaaaaaa0000000000000000000000000000";
    let b = "bbbbbbbbbbbb0000000000000000000000000000";
    let sessions = [
        vec![session(a, "start")],
        vec![session(a, "start")],
        vec![session(a, "start"), session(b, "resume")],
    ];
    for (d, s) in dirs.iter().zip(&sessions) {
        let p: record::Provenance =
            serde_json::from_value(serde_json::json!({ "sessions": s })).expect("provenance");
        let config = std::fs::read_to_string(d.join("config.yaml")).expect("config");
        std::fs::write(d.join("config.yaml"), p.header_on(&config)).expect("header");
    }
    let out = spatial_ee(&["analyze", dir.to_str().expect("utf-8")]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let builds = "aaaaaaaaaaaa (3 runs, version 0.1.0); bbbbbbbbbbbb (1 run, version 0.1.0); not recorded (1 run)";
    let warn = err
        .lines()
        .find(|l| l.contains("WARN"))
        .unwrap_or_else(|| panic!("no warning: {err}"));
    assert!(
        warn.contains("3 different builds") && warn.contains(builds),
        "{warn}"
    );
    let html = std::fs::read_to_string(dir.join("report/index.html")).expect("html");
    assert!(
        html.contains(&format!("The runs come from 3 different builds ({builds})")),
        "the page's warning"
    );
}

/// `spatial-ee-bench analyze` on a small synthetic sweep prints its numbers as JSON.
#[test]
fn bench_analyze_prints_its_numbers() {
    let dir = support::tmp("analyze", "bench");
    let sweep = dir.join("sweep");
    let out = run_with_deadline(
        {
            let mut cmd = Command::new(env!("CARGO_BIN_EXE_spatial-ee-bench"));
            cmd.args(["analyze", "--seeds", "2", "--generations", "6", "--dir"])
                .arg(&sweep);
            cmd
        },
        Duration::from_secs(300),
    );
    assert!(
        out.status.success(),
        "spatial-ee-bench analyze: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["runs"], 30);
    assert!(v["analyze_s"].as_f64().is_some_and(|s| s > 0.0), "{v}");
    assert!(sweep.join("report/index.html").exists());
    let phi = read_csv(&sweep.join("report/phi.csv"));
    assert_eq!(phi.len(), 15, "3 slices x 5 zone counts");
}
