//! End-to-end runs of `spatial-ee run`: shipped configs validate, records
//! are deterministic whatever the thread count, a killed run resumes to
//! exactly the records of an uninterrupted one, bad input is refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

#[path = "support/provenance.rs"]
mod provenance;
#[path = "support/records.rs"]
mod records;
mod support;

use support::Proc;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spatial-ee"))
}

/// The release binary, for the tests that run many or long runs (the
/// debug build's controllers are several times slower).
fn release_bin() -> Command {
    Command::new(support::bin_dir(&["spatial-ee"]).join("spatial-ee"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("spatial-ee-run-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir
}

/// A small, fast experiment exercising zones, energy and a bias.
const TINY: &str = "name: tiny\nseed: 7\ngenerations: GENS\npopulation: {initial: 8, min: 2, max: 60}\n\
    evaluation: {duration_s: 1.0}\nwindow: {duration_s: WINDOW, bias: nearest_zone, trajectory_interval_s: 0.5}\n\
    pairing: {method: zones, radius: 10}\nzones: {count: 2, radius: 8, relocation: event}\n\
    energy: {enabled: true, mating_cost: 10}\ndeath: {method: probabilistic_age, age_max: 4}\n";

fn tiny_config(dir: &Path, generations: u32, window_s: f64) -> PathBuf {
    let path = dir.join("tiny.yaml");
    let text = TINY
        .replace("GENS", &generations.to_string())
        .replace("WINDOW", &format!("{window_s:?}"));
    std::fs::write(&path, text).expect("write config");
    path
}

/// `spatial-ee ARGS` to its end, bounded in time.
fn run(args: &[&str]) -> Output {
    support::output(bin().args(args), Duration::from_secs(300), &[])
}

fn run_ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "spatial-ee {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

#[test]
fn every_shipped_config_validates() {
    let mut seen = 0;
    for entry in std::fs::read_dir(root().join("configs")).expect("configs/") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "yaml") {
            let out = run_ok(&["run", path.to_str().expect("utf-8"), "--check"]);
            assert!(out.contains("is valid; fully resolved"), "{out}");
            seen += 1;
        }
    }
    assert!(
        seen >= 7,
        "expected the quickstart and every experiment family, found {seen}"
    );
}

#[test]
fn records_do_not_depend_on_the_thread_count() {
    let dir = tmp("threads");
    let cfg = tiny_config(&dir, 3, 2.0);
    let (one, two) = (dir.join("one"), dir.join("two"));
    for (out, t) in [(&one, "1"), (&two, "2")] {
        run_ok(&[
            "run",
            cfg.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
            "--threads",
            t,
        ]);
    }
    records::assert_same_records(&one, &two, "");
    let matings = std::fs::read_to_string(one.join("matings.jsonl")).expect("matings");
    assert!(
        !matings.is_empty(),
        "no mating happened: the test would prove little"
    );
    // The run really did something: matings happened, genomes were born.
    let genomes = std::fs::read_to_string(one.join("genomes.jsonl")).expect("genomes");
    assert!(genomes.lines().count() > 6, "{genomes}");
    let header = std::fs::read_to_string(one.join("generations.csv")).expect("csv");
    assert!(header.starts_with(
        "generation,population,births,deaths,matings,mean_pair_distance,fitness_min,fitness_mean,fitness_max,fitness_std,energy_mean"
    ));
    assert_eq!(
        header.lines().count(),
        1 + 4,
        "header + generations 0..=3 (or fewer on extinction)"
    );
}

#[test]
fn a_killed_run_resumes_to_the_records_of_an_uninterrupted_one() {
    let dir = tmp("resume");
    let cfg = tiny_config(&dir, 12, 4.0);
    let (full, killed) = (dir.join("full"), dir.join("killed"));
    // Fitness death keeps 8 robots for all 12 generations: the run is long
    // enough to be killed in the middle.
    let c = cfg.to_str().expect("utf-8");
    run_ok(&[
        "run",
        c,
        "--set",
        "death.method=fitness",
        "--out",
        full.to_str().expect("utf-8"),
    ]);

    let mut child = Proc::spawn(
        bin()
            .args([
                "run",
                c,
                "--set",
                "death.method=fitness",
                "--out",
                killed.to_str().expect("utf-8"),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
        &[],
    );
    // Kill it once at least two generations are on disk (bounded wait).
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let rows = std::fs::read_to_string(killed.join("generations.csv"))
            .map_or(0, |s| s.lines().count());
        if rows >= 3 {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the run never reached generation 2"
        );
        assert!(
            child.exited().is_none(),
            "the run ended before it could be killed"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill();
    assert!(
        !killed.join("summary.json").exists(),
        "killed before the end"
    );
    // Every finished generation is readable as it stands: the records of
    // the killed run are a prefix of the whole run's, rows 0 and 1 at least.
    let rows = std::fs::read_to_string(killed.join("generations.csv")).expect("csv");
    assert!(rows.lines().count() >= 3, "{rows}");
    assert_prefix_records(&full, &killed, "after the kill");

    let out = run_ok(&["run", "--resume", killed.to_str().expect("utf-8")]);
    let resumed: serde_json::Value = serde_json::from_str(&out).expect("summary JSON");
    let whole: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(full.join("summary.json")).expect("summary"))
            .expect("summary JSON");
    assert_eq!(resumed["outcome"], whole["outcome"], "{out}");
    records::assert_same_records(&full, &killed, "");
    let rows = std::fs::read_to_string(killed.join("generations.csv")).expect("csv");
    assert_eq!(rows.lines().count(), 1 + 13, "generations 0..=12");
    // Provenance: the uninterrupted run has its one session; the killed
    // run its start, which never ended, and the resume, which did.
    let session = provenance::Expect::in_process;
    let start = ["run", c, "--set", "death.method=fitness", "--out"];
    provenance::check(&full, &[session(record::Action::Start, true, &start)]);
    let resume = ["run", "--resume", killed.to_str().expect("utf-8")];
    let p = provenance::check(
        &killed,
        &[
            session(record::Action::Start, false, &start),
            session(record::Action::Resume, true, &resume),
        ],
    );
    assert!(
        p.sessions[1].process.started >= p.sessions[0].process.started,
        "{p:#?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each record file of `part` is a byte prefix of the one in `whole`
/// (generations.csv without its wall-time column): what a killed run left
/// is exactly the uninterrupted run's beginning.
fn assert_prefix_records(whole: &Path, part: &Path, what: &str) {
    if part.join("generations.csv").exists() {
        let (w, p) = (
            support::rows_without_wall(whole),
            support::rows_without_wall(part),
        );
        assert!(
            w.starts_with(&p),
            "{what}: generations.csv is not a prefix:\n{p}"
        );
    }
    for f in [
        "genomes.jsonl",
        "matings.jsonl",
        "trajectories.jsonl",
        "events.jsonl",
    ] {
        let Ok(p) = std::fs::read(part.join(f)) else {
            continue;
        };
        let w = std::fs::read(whole.join(f)).expect("reference stream");
        assert!(w.starts_with(&p), "{what}: {f} is not a prefix");
    }
}

#[test]
fn an_abort_after_any_record_write_leaves_a_prefix_and_resumes_to_the_same_bytes() {
    // The durability promise at every kill point, not one: the run aborts
    // (as after kill -9) right after its 1st, 2nd, ... durable write
    // (each stream's sync, the CSV row, the checkpoint and its previous
    // copy, the summary); what it leaves is a prefix of the uninterrupted
    // run's records, and `--resume` ends with the uninterrupted bytes.
    let dir = tmp("abort");
    let cfg = tiny_config(&dir, 2, 1.0);
    let c = cfg.to_str().expect("utf-8");
    let sets = [
        "--set",
        "death.method=fitness",
        "--set",
        "evaluation.duration_s=0.5",
    ];
    let full = dir.join("full");
    let mut args = vec!["run", c];
    args.extend(sets);
    let full_s = full.to_str().expect("utf-8").to_string();
    support::ok(
        &support::output(
            release_bin().args([args.as_slice(), &["--out", &full_s]].concat()),
            Duration::from_secs(300),
            &[],
        ),
        "the uninterrupted run",
    );
    let mut points = 0;
    for n in 1..=200u32 {
        let out = dir.join(format!("abort-{n}"));
        let out_s = out.to_str().expect("utf-8").to_string();
        let o = support::output(
            release_bin()
                .args([args.as_slice(), &["--out", &out_s]].concat())
                .env(record::ABORT_AFTER_WRITE_ENV, n.to_string()),
            Duration::from_secs(300),
            &[],
        );
        if o.status.success() {
            // Fewer than n durable writes: every point has been tried.
            break;
        }
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!("aborting after durable write {n} (")),
            "abort {n}: the run failed otherwise:\n{err}"
        );
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(o.status.signal(), Some(6), "abort {n}: SIGABRT");
        assert_prefix_records(&full, &out, &format!("after write {n}"));
        let resumed = support::output(
            release_bin().args(["run", "--resume", &out_s]),
            Duration::from_secs(300),
            &[],
        );
        assert!(
            resumed.status.success(),
            "resume after write {n}: {}",
            String::from_utf8_lossy(&resumed.stderr)
        );
        records::assert_same_records(&full, &out, "");
        points = n;
        let _ = std::fs::remove_dir_all(&out);
    }
    eprintln!("{points} kill points tried");
    // 3 generations (0..=2), each: 4 streams, the row, the checkpoint (and
    // from the second on its previous copy); then the summary's syncs.
    assert!(points >= 20, "only {points} kill points");
    assert!(points < 200, "the run never finished without an abort");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_quickstarts_mean_fitness_climbs() {
    // The README's "climbs several-fold over the 30 generations", cheaply:
    // the quickstart as shipped (seed 1), 6 generations. Fitness death
    // keeps the best, so the mean never falls; by generation 6 it is more
    // than twice generation 0's (0.078 -> 0.199 m when this was written).
    let dir = tmp("climbs");
    let out = dir.join("run");
    support::ok(
        &support::output(
            release_bin().args([
                "run",
                root()
                    .join("configs/quickstart.yaml")
                    .to_str()
                    .expect("utf-8"),
                "--set",
                "generations=6",
                "--out",
                out.to_str().expect("utf-8"),
            ]),
            Duration::from_secs(600),
            &[],
        ),
        "the quickstart, 6 generations",
    );
    let rows = record::read_generations(&out).expect("generations.csv");
    assert_eq!(rows.len(), 7, "generations 0..=6");
    let means: Vec<f64> = rows.iter().map(|r| r.fitness_mean).collect();
    for w in means.windows(2) {
        assert!(w[1] >= w[0], "the mean fell: {means:?}");
    }
    assert!(
        means[6] >= 2.0 * means[0],
        "mean fitness {:.3} -> {:.3}: not doubled ({means:?})",
        means[0],
        means[6]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn pictures_are_written_on_request() {
    let dir = tmp("pictures");
    let cfg = tiny_config(&dir, 1, 2.0);
    let out = dir.join("out");
    run_ok(&[
        "run",
        cfg.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "--pictures",
    ]);
    let svg = std::fs::read_to_string(out.join("pictures/gen_00001.svg")).expect("picture");
    assert!(svg.starts_with("<svg"), "{svg}");
    assert!(svg.trim_end().ends_with("</svg>"));
    // Generation 1's window: the 8 initial robots, each once by its id,
    // and the 2 zones as dashed circles (and their periodic copies).
    let ids: Vec<&str> = svg
        .split(r#"<circle class="robot" data-robot=""#)
        .skip(1)
        .filter_map(|rest| rest.split('"').next())
        .collect();
    assert_eq!(ids, ["0", "1", "2", "3", "4", "5", "6", "7"], "{svg}");
    assert!(svg.contains("stroke-dasharray"), "zones as dashed circles");
    assert!(svg.matches(r#"<circle class="zone""#).count() >= 2, "{svg}");
}

#[test]
fn bad_input_is_refused_with_a_clear_message() {
    let dir = tmp("bad");
    let cfg = tiny_config(&dir, 1, 2.0);
    let err = |args: &[&str]| {
        let out = run(args);
        assert!(!out.status.success(), "{args:?} succeeded");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let c = cfg.to_str().expect("utf-8");
    let e = err(&["run", c, "--set", "window.bais=none", "--check"]);
    assert!(
        e.contains("unknown key `window.bais`, did you mean `window.bias`?"),
        "{e}"
    );
    let e = err(&["run", c, "--set", "death.method=sudden", "--check"]);
    assert!(e.contains("expected one of `fitness`, `age`, `probabilistic_age`, `energy`, `density`, `parents_die`"), "{e}");
    let e = err(&["run", dir.join("missing.yaml").to_str().expect("utf-8")]);
    assert!(
        e.contains("reading config") && e.contains("missing.yaml"),
        "{e}"
    );
    // An output folder that already holds a run is not overwritten.
    let out = dir.join("out");
    run_ok(&["run", c, "--out", out.to_str().expect("utf-8")]);
    let before = std::fs::read(out.join("generations.csv")).expect("csv");
    let e = err(&["run", c, "--out", out.to_str().expect("utf-8")]);
    assert!(e.contains("--resume"), "{e}");
    assert_eq!(
        std::fs::read(out.join("generations.csv")).expect("csv"),
        before
    );
    let e = err(&[
        "run",
        "--resume",
        dir.join("nothing").to_str().expect("utf-8"),
    ]);
    assert!(e.contains("resuming the run in"), "{e}");
}

#[test]
fn family_configs_resolve_to_the_papers_rules() {
    for entry in std::fs::read_dir(root().join("configs")).expect("configs/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "yaml") {
            continue;
        }
        let c = config::load_file(&path, &[]).expect("valid config");
        let name = path.display();
        assert_eq!(
            c.population.min, 1,
            "{name}: extinction is an empty population"
        );
        assert_eq!(c.population.max, 100, "{name}: explosion at 100");
        assert_eq!(c.window.frame, config::DirectionFrame::World, "{name}");
        if c.name != "quickstart" {
            assert_eq!(
                c.evaluation.duration_s, c.window.duration_s,
                "{name}: the evaluation is as long as the window"
            );
            let want = if c.name.starts_with("baseline") {
                30.0
            } else {
                60.0
            };
            assert_eq!(c.window.duration_s, want, "{name}");
        }
        if c.zones.count > 0 {
            assert_eq!(c.zones.relocation, config::Relocation::Event, "{name}");
        }
    }
}

#[test]
fn a_diverging_evaluation_scores_zero_and_the_run_goes_on() {
    let dir = tmp("diverge");
    let cfg = tiny_config(&dir, 2, 1.0);
    let out = dir.join("run");
    let status = support::output(
        bin()
            .args(["run", cfg.to_str().expect("utf-8"), "--out"])
            .arg(&out)
            .env(runner::FAULT_DIVERGE_ENV, "3"),
        Duration::from_secs(300),
        &[],
    );
    let stderr = String::from_utf8_lossy(&status.stderr);
    assert!(status.status.success(), "{stderr}");
    // Every diverged genome is logged with its id, listed in events.jsonl,
    // scored 0 in genomes.jsonl and counted in its generation's row.
    let events = std::fs::read_to_string(out.join("events.jsonl")).expect("events");
    let mut diverged: Vec<(u64, u64)> = Vec::new();
    for line in events.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("json");
        if v["kind"] == "diverged" {
            let g = v["generation"].as_u64().expect("generation");
            for id in v["ids"].as_array().expect("ids") {
                diverged.push((g, id.as_u64().expect("id")));
            }
        }
    }
    assert!(
        !diverged.is_empty(),
        "no evaluation diverged: the hook did nothing"
    );
    let genomes = std::fs::read_to_string(out.join("genomes.jsonl")).expect("genomes");
    let fitness: std::collections::BTreeMap<u64, f64> = genomes
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("json");
            (
                v["id"].as_u64().expect("id"),
                v["fitness"].as_f64().expect("fitness"),
            )
        })
        .collect();
    for &(g, id) in &diverged {
        assert_eq!(fitness[&id], 0.0, "genome {id}");
        assert!(
            stderr.contains(&format!("genome={id}")) && stderr.contains("diverged"),
            "genome {id} of generation {g} not logged:\n{stderr}"
        );
    }
    let csv = std::fs::read_to_string(out.join("generations.csv")).expect("csv");
    let header: Vec<&str> = csv.lines().next().expect("header").split(',').collect();
    let col = header
        .iter()
        .position(|&h| h == "diverged")
        .expect("diverged column");
    let counted: usize = csv
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .nth(col)
                .expect("field")
                .parse::<usize>()
                .expect("count")
        })
        .sum();
    assert_eq!(counted, diverged.len());
    // Without the hook the same run has none.
    let clean = dir.join("clean");
    run_ok(&[
        "run",
        cfg.to_str().expect("utf-8"),
        "--out",
        clean.to_str().expect("utf-8"),
    ]);
    let clean_events = std::fs::read_to_string(clean.join("events.jsonl")).expect("events");
    assert!(!clean_events.contains("\"diverged\""));
    let summary = std::fs::read_to_string(out.join("summary.json")).expect("summary");
    assert!(summary.contains("\"outcome\""), "{summary}");
}

#[test]
fn the_zone_count_leaves_the_initial_population_unchanged() {
    // Common random numbers (docs/method.md, Revisions): for one seed the initial
    // genomes, their fitness and their places do not depend on zones.count.
    let dir = tmp("streams");
    let cfg = tiny_config(&dir, 1, 0.5);
    let mut initial = Vec::new();
    for zones in ["2", "5"] {
        let out = dir.join(format!("z{zones}"));
        run_ok(&[
            "run",
            cfg.to_str().expect("utf-8"),
            "--set",
            &format!("zones.count={zones}"),
            "--out",
            out.to_str().expect("utf-8"),
        ]);
        let genomes = std::fs::read_to_string(out.join("genomes.jsonl")).expect("genomes");
        let gen0: Vec<String> = genomes
            .lines()
            .filter(|l| l.contains("\"birth_generation\":0"))
            .map(str::to_string)
            .collect();
        assert_eq!(gen0.len(), 8);
        let checkpoint: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("checkpoint.json")).expect("checkpoint"),
        )
        .expect("json");
        let zones_now = checkpoint.to_string();
        initial.push((gen0, zones_now));
    }
    assert_eq!(initial[0].0, initial[1].0, "generation-0 genomes differ");
    assert_ne!(initial[0].1, initial[1].1);
}

/// Foraging pays for, and the contest compares, the metres walked along
/// the path: small robots, a strong gain and a tight contest, so any
/// change in the measured metres shows in energy, deaths and genomes.
const WALKED: &str = "name: walked\nseed: 5\ngenerations: 3\npopulation: {initial: 8, min: 1, max: 60}\n\
    evaluation: {duration_s: 1.0}\nwindow: {duration_s: 2.0, bias: nearest_neighbor, trajectory_interval_s: 0.25}\n\
    pairing: {method: proximity, radius: 10}\nenergy: {enabled: true, initial: 20, depletion: 5, mating_cost: 5}\n\
    death: {method: energy, density: {sigma: 3.0}}\n\
    regulation:\n  foraging: {enabled: true, gain_per_m: 100, max_gain: 10, mating_threshold: 0}\n  \
    contest: {enabled: true, capacity: 1.0, by: walked}\n";

#[test]
fn records_settings_never_change_the_dynamics() {
    // With `records.trajectories: false` the window used to keep no path,
    // so the metres walked fell back to the net displacement.
    let dir = tmp("records-independence");
    let cfg = dir.join("walked.yaml");
    std::fs::write(&cfg, WALKED).expect("write config");
    let (on, off) = (dir.join("on"), dir.join("off"));
    for (out, flag) in [(&on, "true"), (&off, "false")] {
        run_ok(&[
            "run",
            cfg.to_str().expect("utf-8"),
            "--set",
            &format!("records.trajectories={flag}"),
            "--out",
            out.to_str().expect("utf-8"),
        ]);
    }
    assert_eq!(
        support::rows_without_wall(&on),
        support::rows_without_wall(&off),
        "generations.csv depends on records.trajectories"
    );
    for f in ["genomes.jsonl", "matings.jsonl", "events.jsonl"] {
        let a = std::fs::read(on.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        let b = std::fs::read(off.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(a == b, "{f} depends on records.trajectories");
    }
    // The setting did take effect, and the runs did what the test needs.
    let paths =
        |d: &Path| std::fs::read_to_string(d.join("trajectories.jsonl")).unwrap_or_default();
    assert!(paths(&off).is_empty(), "trajectories written while off");
    assert!(!paths(&on).is_empty(), "no trajectories while on");
    let rows = support::rows_without_wall(&on);
    assert!(rows.lines().count() >= 3, "{rows}");
    let matings = std::fs::read_to_string(on.join("matings.jsonl")).expect("matings");
    assert!(
        !matings.is_empty(),
        "no mating: the energies would prove little"
    );
}

/// The sets every case of tests/golden/cases.txt gets: 3 generations of 10
/// robots, 3 s windows, 2 s evaluations, one thread.
const GOLDEN_COMMON: [&str; 10] = [
    "--set",
    "generations=3",
    "--set",
    "population.initial=10",
    "--set",
    "window.duration_s=3",
    "--set",
    "evaluation.duration_s=2",
    "--set",
    "threads=1",
];

/// `config.yaml` without its comment header (the provenance).
fn config_body(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("config.yaml"))
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .lines()
        .filter(|l| !l.starts_with('#'))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_shipped_configs_keep_the_records_of_the_build_before_the_authors_keys() {
    // Each case of tests/golden/cases.txt, run again, writes exactly the
    // records stored beside it (made by the build before the keys of the
    // authors' code existed): keys at their defaults change nothing.
    let golden = root().join("tests/golden");
    let cases = std::fs::read_to_string(golden.join("cases.txt")).expect("cases.txt");
    let dir = tmp("golden");
    let mut n = 0;
    for line in cases
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let words: Vec<&str> = line.split_whitespace().collect();
        let (name, config) = (words[0], root().join(words[1]));
        let out = dir.join(name);
        let mut args: Vec<String> = vec![
            "run".into(),
            config.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ];
        args.extend(GOLDEN_COMMON.iter().map(|s| s.to_string()));
        args.extend(words[2..].iter().map(|s| s.to_string()));
        let output = support::output(release_bin().args(&args), Duration::from_secs(300), &[]);
        assert!(output.status.success(), "{name}: {output:?}");
        let want = golden.join(name);
        records::assert_same_records(&want, &out, name);
        assert_eq!(config_body(&want), config_body(&out), "{name}: config.yaml");
        n += 1;
    }
    assert_eq!(n, 15);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_prints_what_the_authors_profile_resolved_to() {
    let dir = tmp("profile-check");
    let path = dir.join("p.yaml");
    std::fs::write(
        &path,
        "compat: {profile: authors, reference_loop: false}\nzones: {count: 3}\n",
    )
    .expect("config");
    let out = run_ok(&["run", path.to_str().expect("utf-8"), "--check"]);
    assert!(
        out.contains("# compat.profile: authors resolved to:"),
        "{out}"
    );
    for (key, value, _) in config::AUTHORS_PROFILE {
        if *key == "compat.reference_loop" {
            assert!(
                out.contains("#   compat.reference_loop: false (the config's own value)"),
                "{out}"
            );
        } else {
            assert!(
                out.contains(&format!("#   {key}: {value}\n")),
                "{key}: {out}"
            );
        }
    }
    // The resolved YAML below holds every key, so it runs as it reads.
    assert!(out.contains("placement: box"), "{out}");
    assert!(out.contains("window_yaw_zero: true"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}
