//! `spatial-ee-bench faults`: the kill rows of the fault matrix, repeated
//! at random moments, as one JSON object. Each repeat runs a small
//! experiment (6 robots) through `launch_scripts/ecosystem.sh`, kills
//! `physics_node` or `evolution_manager` with SIGKILL once generation 1
//! is recorded plus a random delay, checks that the script stops, exits
//! non-zero and names the dead node, resumes with `ecosystem.sh --resume`
//! and compares the records with an uninterrupted in-process run
//! (generations.csv and summary.json without `wall_s` and `provenance`, every JSON Lines
//! stream byte for byte). A last phase kills `ecosystem.sh` itself and
//! counts the nodes still alive 8 s later (orphans). The disturbed rows
//! run the config undisturbed and with another participant on its domain
//! (junk, right-id replies of the wrong shape, forged messages of the
//! run's manager and physics node: `spatial-ee-bench forge`; another
//! run's bag replayed), side by side, for the wall-time ratios and the
//! records. What each node counted dropped is checked by `tests/fuzz.rs`.
//!
//! It starts DDS processes: run it inside `launch_scripts/loopback.sh`.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use serde_json::{Value, json};

/// Options of the faults benchmark.
#[derive(Debug, clap::Args)]
pub struct FaultsArgs {
    /// Kills of each of physics_node and evolution_manager.
    #[arg(long, default_value_t = 2)]
    repeats: usize,
    /// Generations of each run.
    #[arg(long, default_value_t = 10)]
    generations: u32,
    /// Folder of the node binaries (default: next to this binary).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
    /// The DDS domain of the runs (default: one of 200..=229 by process id).
    #[arg(long)]
    domain: Option<u16>,
    /// Rounds of the disturbed rows: each runs the config undisturbed and
    /// once under each disturbance from generation 1 on (the three modes
    /// of `spatial-ee-bench forge`, another run's bag replayed), in an
    /// order rotating by round; the ratios are of the medians.
    #[arg(long, default_value_t = 3)]
    disturbed_rounds: usize,
}

/// The seed of the bench's config.
const SEED: u64 = 21;

/// The programs ecosystem.sh starts.
const NODES: [&str; 3] = ["physics_node", "controller_node", "evolution_manager"];

fn config(generations: u32, seed: u64) -> String {
    format!(
        "name: bench-faults\nseed: {seed}\ngenerations: {generations}\npopulation: {{initial: 6, min: 2, max: 60}}\n\
         evaluation: {{duration_s: 0.3}}\nwindow: {{duration_s: 1.5, decimation: 5}}\ndeath: {{method: fitness}}\n"
    )
}

fn rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("generations.csv"))
        .map_or(0, |s| s.lines().count().saturating_sub(1))
}

fn summary_without_wall(dir: &Path) -> Option<Value> {
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).ok()?).ok()?;
    let o = v.as_object_mut()?;
    o.remove("wall_s");
    o.remove("provenance");
    Some(v)
}

/// Generations of `reference` that `run` does not hold identically (0:
/// same records; a JSON Lines file or the summary that differs counts as
/// every generation lost).
fn generations_lost(reference: &Path, run: &Path) -> usize {
    let (a, b) = (
        crate::rows_without_wall(reference),
        crate::rows_without_wall(run),
    );
    let total = a.len().saturating_sub(1);
    let same_streams = [
        "genomes.jsonl",
        "matings.jsonl",
        "trajectories.jsonl",
        "events.jsonl",
    ]
    .iter()
    .all(|f| std::fs::read(reference.join(f)).ok() == std::fs::read(run.join(f)).ok());
    if !same_streams || summary_without_wall(reference) != summary_without_wall(run) {
        return total;
    }
    a.iter()
        .skip(1)
        .zip(b.iter().skip(1).chain(std::iter::repeat(&String::new())))
        .filter(|(x, y)| x != y)
        .count()
}

/// (pid, parent pid, first argument's file name) of every process.
fn processes() -> Vec<(u32, u32, String)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else {
            continue;
        };
        let mut rest = stat
            .rsplit_once(')')
            .map_or("", |(_, r)| r)
            .split_whitespace();
        let state = rest.next().unwrap_or("X");
        if state == "Z" || state == "X" {
            continue;
        }
        let ppid = rest.next().and_then(|s| s.parse().ok()).unwrap_or(0);
        let argv0 = std::fs::read(e.path().join("cmdline"))
            .ok()
            .and_then(|b| {
                let first = b.split(|&c| c == 0).next()?.to_vec();
                let s = String::from_utf8_lossy(&first).into_owned();
                Some(Path::new(&s).file_name()?.to_string_lossy().into_owned())
            })
            .unwrap_or_default();
        out.push((pid, ppid, argv0));
    }
    out
}

/// The living node processes started by `parent`: (pid, program).
fn nodes_of(parent: u32) -> Vec<(u32, String)> {
    processes()
        .into_iter()
        .filter(|(_, pp, name)| *pp == parent && NODES.contains(&name.as_str()))
        .map(|(p, _, name)| (p, name))
        .collect()
}

fn alive(pid: u32) -> bool {
    processes().iter().any(|(p, _, _)| *p == pid)
}

fn kill(pids: &[u32], signal: &str) {
    if pids.is_empty() {
        return;
    }
    let _ = Command::new("kill")
        .arg("-s")
        .arg(signal)
        .args(pids.iter().map(u32::to_string))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
}

/// A started ecosystem.sh, killed with its nodes when dropped.
struct Eco {
    child: Child,
    stderr: PathBuf,
}

impl Eco {
    /// `ecosystem.sh CFG --out OUT`, its log `DIR/ecosystem.log`.
    fn run(cfg: &Path, out: &Path, bins: &Path, domain: u16, dir: &Path) -> anyhow::Result<Self> {
        Self::start(
            &[cfg.as_os_str(), "--out".as_ref(), out.as_os_str()],
            bins,
            domain,
            dir.join("ecosystem.log"),
        )
    }

    fn start(
        args: &[&std::ffi::OsStr],
        bins: &Path,
        domain: u16,
        log: PathBuf,
    ) -> anyhow::Result<Self> {
        let child = Command::new("bash")
            .arg(crate::launch_script("ecosystem.sh")?)
            .args(args)
            .args(["--controllers", "2"])
            .env("SPATIAL_EE_BIN_DIR", bins)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log)?)
            .spawn()
            .context("starting ecosystem.sh")?;
        Ok(Self { child, stderr: log })
    }

    /// Waits at most `limit` for the script; `None` on timeout (then it
    /// and its nodes are killed).
    fn wait(&mut self, limit: Duration) -> Option<std::process::ExitStatus> {
        let t0 = Instant::now();
        loop {
            if let Ok(Some(s)) = self.child.try_wait() {
                return Some(s);
            }
            if t0.elapsed() > limit {
                self.kill();
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn kill(&mut self) {
        let mut pids: Vec<u32> = nodes_of(self.child.id()).into_iter().map(|n| n.0).collect();
        pids.push(self.child.id());
        kill(&pids, "KILL");
        let _ = self.child.wait();
    }

    fn stderr(&self) -> String {
        std::fs::read_to_string(&self.stderr).unwrap_or_default()
    }
}

impl Drop for Eco {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            self.kill();
        }
    }
}

/// Waits (at most `limit`) until `out` holds `n` rows while `eco` runs.
fn wait_rows(out: &Path, n: usize, eco: &mut Eco, limit: Duration) -> anyhow::Result<()> {
    let t0 = Instant::now();
    while rows(out) < n {
        if let Ok(Some(s)) = eco.child.try_wait() {
            bail!(
                "ecosystem.sh ended ({s}) before generation {n}:\n{}",
                eco.stderr()
            );
        }
        if t0.elapsed() > limit {
            bail!("no generation {n} within {limit:?}:\n{}", eco.stderr());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    Ok(())
}

/// A pseudo-random delay below `max_ms`.
fn random_ms(max_ms: u64) -> u64 {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::from(d.subsec_nanos()));
    (t ^ (t >> 13)).wrapping_mul(0x9e37_79b9_7f4a_7c15) % max_ms.max(1)
}

/// What every run of the bench shares: its config, the uninterrupted
/// in-process run of it, the node binaries and the DDS domain.
struct Setup<'a> {
    cfg: &'a Path,
    reference: &'a Path,
    bins: &'a Path,
    domain: u16,
}

/// One kill of `program` and the resume after it.
fn kill_and_resume(program: &str, dir: &Path, setup: &Setup) -> anyhow::Result<Value> {
    let &Setup {
        cfg,
        reference,
        bins,
        domain,
    } = setup;
    let out = dir.join("run");
    let mut eco = Eco::run(cfg, &out, bins, domain, dir)?;
    wait_rows(&out, 2, &mut eco, Duration::from_secs(120))?;
    let delay = random_ms(300);
    std::thread::sleep(Duration::from_millis(delay));
    let at = rows(&out);
    let victim = nodes_of(eco.child.id())
        .into_iter()
        .find(|(_, name)| name == program)
        .map(|(p, _)| p)
        .with_context(|| format!("no {program} running:\n{}", eco.stderr()))?;
    let killed = Instant::now();
    kill(&[victim], "KILL");
    let status = eco.wait(Duration::from_secs(60));
    let stop_s = killed.elapsed().as_secs_f64();
    let stderr = eco.stderr();
    let named = stderr.contains(&format!("{program} (pid {victim})"));
    let stopped = status.is_some_and(|s| !s.success());
    let mut resumed = Eco::start(
        &["--resume".as_ref(), out.as_os_str()],
        bins,
        domain,
        dir.join("resume.log"),
    )?;
    let completed = resumed
        .wait(Duration::from_secs(300))
        .is_some_and(|s| s.success());
    let lost = generations_lost(reference, &out);
    Ok(json!({
        "fault": format!("kill -9 {program}"),
        "delay_ms": delay,
        "at_row": at,
        "stopped_nonzero": stopped,
        "named_with_log": named,
        "stop_s": stop_s,
        "resumed": completed,
        "generations_lost": lost,
    }))
}

/// What disturbs a run of the disturbed rows, from generation 1 to its end.
#[derive(Debug, Clone)]
enum Disturbance {
    /// `spatial-ee-bench forge --mode MODE` (run in this process).
    Forge(crate::forge::Mode),
    /// Another run's bag played into the live domain with `spatial-ee
    /// replay`, again and again.
    Replay(PathBuf),
}

impl Disturbance {
    fn name(&self) -> String {
        match self {
            Self::Forge(mode) => {
                let v = clap::ValueEnum::to_possible_value(mode);
                format!("forge --mode {}", v.as_ref().map_or("?", |v| v.get_name()))
            }
            Self::Replay(_) => "replay of another run's bag".into(),
        }
    }

    /// Disturbs the run on `domain` until `stop`: samples sent (forge) or
    /// replays started.
    fn disturb(
        &self,
        domain: u16,
        stop: &std::sync::atomic::AtomicBool,
        seed: u64,
    ) -> anyhow::Result<u64> {
        use std::sync::atomic::Ordering;
        match self {
            Self::Forge(mode) => {
                let sent =
                    crate::forge::disturb(*mode, domain, stop, Duration::from_secs(600), seed)?;
                Ok(numbers_in(&sent))
            }
            Self::Replay(bag) => {
                let mut started = 0;
                let deadline = Instant::now() + Duration::from_secs(600);
                while !stop.load(Ordering::Relaxed) && Instant::now() < deadline {
                    started += 1;
                    let mut replay = Command::new(crate::spatial_ee()?)
                        .arg("replay")
                        .arg(bag)
                        .args(["--delay-s", "0"])
                        .env("ROS_DOMAIN_ID", domain.to_string())
                        .env("ROS_LOCALHOST_ONLY", "1")
                        .stdin(Stdio::null())
                        .stdout(Stdio::null())
                        .stderr(Stdio::null())
                        .spawn()
                        .context("starting spatial-ee replay")?;
                    let t0 = Instant::now();
                    while !stop.load(Ordering::Relaxed) && matches!(replay.try_wait(), Ok(None)) {
                        std::thread::sleep(Duration::from_millis(20));
                    }
                    if matches!(replay.try_wait(), Ok(None)) {
                        kill(&[replay.id()], "TERM");
                    }
                    let status = replay.wait()?;
                    // One that fails at once would fail again: say so
                    // rather than start it in a loop.
                    if !status.success() && t0.elapsed() < Duration::from_secs(1) {
                        bail!(
                            "spatial-ee replay {} failed at once ({status})",
                            bag.display()
                        );
                    }
                }
                Ok(started)
            }
        }
    }
}

/// The sum of every number in `v` (a forger's counts).
fn numbers_in(v: &Value) -> u64 {
    match v {
        Value::Number(n) => n.as_u64().unwrap_or(0),
        Value::Array(a) => a.iter().map(numbers_in).sum(),
        Value::Object(o) => o.values().map(numbers_in).sum(),
        _ => 0,
    }
}

/// One run of `cfg` through ecosystem.sh, disturbed from generation 1 on
/// when `disturbance` is given: its wall time, the generations of the
/// in-process run it does not hold identically, and what the disturbance
/// sent.
fn timed_run(
    disturbance: Option<&Disturbance>,
    dir: &Path,
    setup: &Setup,
    seed: u64,
) -> anyhow::Result<(f64, usize, u64)> {
    let domain = setup.domain;
    let out = dir.join("run");
    let _ = std::fs::remove_dir_all(&out);
    let t0 = Instant::now();
    let mut eco = Eco::run(setup.cfg, &out, setup.bins, domain, dir)?;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let peer = match disturbance {
        Some(d) => {
            wait_rows(&out, 2, &mut eco, Duration::from_secs(120))?;
            let (stop, d) = (std::sync::Arc::clone(&stop), d.clone());
            Some(std::thread::spawn(move || d.disturb(domain, &stop, seed)))
        }
        None => None,
    };
    let status = eco.wait(Duration::from_secs(600));
    let wall = t0.elapsed().as_secs_f64();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let sent = match peer {
        Some(p) => p
            .join()
            .map_err(|_| anyhow::anyhow!("the disturbing peer panicked"))??,
        None => 0,
    };
    if !status.is_some_and(|s| s.success()) {
        bail!(
            "a run ({}) failed:\n{}",
            disturbance.map_or("undisturbed".into(), Disturbance::name),
            eco.stderr()
        );
    }
    Ok((wall, generations_lost(setup.reference, &out), sent))
}

/// The disturbed rows: `rounds` rounds, each of one undisturbed run and one
/// run under every disturbance, in an order that rotates by round (so
/// drifting load falls on every arm); ratios of the medians.
fn disturbed_rows(
    rounds: usize,
    dir: &Path,
    setup: &Setup,
    disturbances: &[Disturbance],
) -> anyhow::Result<Value> {
    let arms = disturbances.len() + 1;
    let mut walls = vec![Vec::new(); arms];
    let mut lost = vec![0; arms];
    let mut sent = vec![0; arms];
    for r in 0..rounds {
        for k in 0..arms {
            let arm = (k + r) % arms;
            let d = arm.checked_sub(1).map(|i| &disturbances[i]);
            let (wall, l, s) = timed_run(d, dir, setup, r as u64 + 1)?;
            walls[arm].push(wall);
            lost[arm] += l;
            sent[arm] += s;
        }
    }
    let calm = crate::median(&walls[0]);
    let rows: Vec<Value> = disturbances
        .iter()
        .enumerate()
        .map(|(i, d)| {
            json!({
                "disturbance": d.name(),
                "wall_s": walls[i + 1],
                "sent": sent[i + 1],
                "generations_lost": lost[i + 1],
                "wall_ratio_to_undisturbed": crate::median(&walls[i + 1]) / calm,
            })
        })
        .collect();
    Ok(json!({
        "rounds": rounds,
        "undisturbed_wall_s": walls[0],
        "undisturbed_generations_lost": lost[0],
        "disturbed": rows,
    }))
}

/// The bag of another run (the bench's config with another seed),
/// recorded by ecosystem.sh.
fn other_runs_bag(
    dir: &Path,
    generations: u32,
    bins: &Path,
    domain: u16,
) -> anyhow::Result<PathBuf> {
    let other = dir.join("other.yaml");
    std::fs::write(&other, config(generations, SEED + 1))?;
    let bag = dir.join("bag");
    let mut eco = Eco::start(
        &[
            other.as_os_str(),
            "--out".as_ref(),
            dir.join("other").as_os_str(),
            "--record".as_ref(),
            bag.as_os_str(),
        ],
        bins,
        domain,
        dir.join("other.log"),
    )?;
    if !eco
        .wait(Duration::from_secs(300))
        .is_some_and(|s| s.success())
    {
        bail!("the recorded run failed:\n{}", eco.stderr());
    }
    Ok(bag)
}

/// Kills ecosystem.sh itself; the nodes alive 8 s later.
fn kill_the_script(dir: &Path, bins: &Path, domain: u16) -> anyhow::Result<Value> {
    let cfg = dir.join("long.yaml");
    std::fs::write(&cfg, config(100, SEED))?;
    let out = dir.join("run");
    let mut eco = Eco::run(&cfg, &out, bins, domain, dir)?;
    wait_rows(&out, 1, &mut eco, Duration::from_secs(120))?;
    let nodes: Vec<u32> = nodes_of(eco.child.id()).into_iter().map(|n| n.0).collect();
    let killed = Instant::now();
    kill(&[eco.child.id()], "KILL");
    let _ = eco.child.wait();
    let mut left = nodes.clone();
    while !left.is_empty() && killed.elapsed() < Duration::from_secs(8) {
        std::thread::sleep(Duration::from_millis(50));
        left.retain(|&p| alive(p));
    }
    let gone_s = killed.elapsed().as_secs_f64();
    kill(&left, "KILL");
    Ok(json!({
        "fault": "kill -9 ecosystem.sh",
        "nodes": nodes.len(),
        "orphans": left.len(),
        "all_gone_s": gone_s,
    }))
}

pub fn run(args: &FaultsArgs) -> anyhow::Result<()> {
    let bins = crate::node_bins(args.bin_dir.as_deref(), &NODES)?;
    let domain = args
        .domain
        .unwrap_or(200 + (std::process::id() % 30) as u16);
    let root = std::env::temp_dir().join(format!("spatial-ee-bench-faults-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root)?;
    let cfg = root.join("bench.yaml");
    std::fs::write(&cfg, config(args.generations, SEED))?;
    let reference = root.join("reference");
    let t0 = Instant::now();
    let o = Command::new(crate::spatial_ee()?)
        .arg("run")
        .arg(&cfg)
        .arg("--out")
        .arg(&reference)
        .stdin(Stdio::null())
        .output()
        .context("the reference run")?;
    if !o.status.success() {
        bail!(
            "the reference run failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let setup = Setup {
        cfg: &cfg,
        reference: &reference,
        bins: &bins,
        domain,
    };
    let mut faults = Vec::new();
    for program in ["physics_node", "evolution_manager"] {
        for r in 0..args.repeats {
            let dir = root.join(format!("{program}-{r}"));
            std::fs::create_dir_all(&dir)?;
            faults.push(kill_and_resume(program, &dir, &setup)?);
        }
    }
    let dir = root.join("script");
    std::fs::create_dir_all(&dir)?;
    let script = kill_the_script(&dir, &bins, domain)?;
    let disturbed = if args.disturbed_rounds > 0 {
        let dir = root.join("disturbed");
        std::fs::create_dir_all(&dir)?;
        let bag = other_runs_bag(&dir, args.generations, &bins, domain)?;
        let disturbances = [
            Disturbance::Forge(crate::forge::Mode::Junk),
            Disturbance::Forge(crate::forge::Mode::WrongShape),
            Disturbance::Forge(crate::forge::Mode::Forged),
            Disturbance::Replay(bag),
        ];
        disturbed_rows(args.disturbed_rounds, &dir, &setup, &disturbances)?
    } else {
        Value::Null
    };
    let injected = faults.len() + 1;
    let completed = faults.iter().filter(|f| f["resumed"] == true).count();
    let lost: u64 = faults
        .iter()
        .filter_map(|f| f["generations_lost"].as_u64())
        .sum();
    let named = faults
        .iter()
        .filter(|f| f["named_with_log"] == true)
        .count();
    let report = json!({
        "bench": "faults",
        "generations_per_run": args.generations,
        "faults_injected": injected,
        "runs_completed_after_resume": completed,
        "runs_resumable": faults.len(),
        "generations_lost": lost,
        "dead_node_named": named,
        "orphans": script["orphans"],
        "kills": faults,
        "script_kill": script,
        "disturbed": disturbed,
        "wall_s": t0.elapsed().as_secs_f64(),
        "bad_samples": "see tests/fuzz.rs (its `fuzz:` line)",
    });
    println!("{}", serde_json::to_string_pretty(&report)?);
    let _ = std::fs::remove_dir_all(&root);
    Ok(())
}
