//! `spatial-ee-bench faults`: the kill rows of the fault matrix, repeated
//! at random moments, as one JSON object. Each repeat runs a small
//! experiment (6 robots) through `launch_scripts/ecosystem.sh`, kills
//! `physics_node` or `evolution_manager` with SIGKILL once generation 1
//! is recorded plus a random delay, checks that the script stops, exits
//! non-zero and names the dead node, resumes with `ecosystem.sh --resume`
//! and compares the records with an uninterrupted in-process run
//! (generations.csv and summary.json without `wall_s`, every JSON Lines
//! stream byte for byte). A last phase kills `ecosystem.sh` itself and
//! counts the nodes still alive 8 s later (orphans). The forged row runs
//! the config undisturbed and with a forger on its domain
//! (`spatial-ee-bench forge`), side by side, for the wall-time ratio and
//! the records. Junk on the topics is measured by `tests/fuzz.rs` (bad
//! samples sent and dropped).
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
    /// Rounds of the forged row: each runs the config undisturbed and with
    /// a forger on its domain (`spatial-ee-bench forge`, from generation 1
    /// on), alternating which goes first; the ratio is of the medians.
    #[arg(long, default_value_t = 3)]
    forged_rounds: usize,
}

/// The programs ecosystem.sh starts.
const NODES: [&str; 3] = ["physics_node", "controller_node", "evolution_manager"];

fn config(generations: u32) -> String {
    format!(
        "name: bench-faults\nseed: 21\ngenerations: {generations}\npopulation: {{initial: 6, min: 2, max: 60}}\n\
         evaluation: {{duration_s: 0.3}}\nwindow: {{duration_s: 1.5, decimation: 5}}\ndeath: {{method: fitness}}\n"
    )
}

/// `launch_scripts/ecosystem.sh` of the checkout this binary was built in
/// (or of the current folder).
fn script() -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe()?;
    let here = std::env::current_dir()?;
    exe.ancestors()
        .chain(here.ancestors())
        .map(|d| d.join("launch_scripts/ecosystem.sh"))
        .find(|p| p.exists())
        .context("launch_scripts/ecosystem.sh not found above this binary or the current folder")
}

fn rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("generations.csv"))
        .map_or(0, |s| s.lines().count().saturating_sub(1))
}

/// The rows of generations.csv without their last column (wall_s).
fn rows_without_wall(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("generations.csv"))
        .unwrap_or_default()
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string())
        .collect()
}

fn summary_without_wall(dir: &Path) -> Option<Value> {
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).ok()?).ok()?;
    v.as_object_mut()?.remove("wall_s");
    Some(v)
}

/// Generations of `reference` that `run` does not hold identically (0:
/// same records; a JSON Lines file or the summary that differs counts as
/// every generation lost).
fn generations_lost(reference: &Path, run: &Path) -> usize {
    let (a, b) = (rows_without_wall(reference), rows_without_wall(run));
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
            .arg(script()?)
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

/// One run of `cfg` through ecosystem.sh, with a forger on its domain from
/// generation 1 on when `forged`: its wall time, the generations of the
/// in-process run it does not hold identically, and what the forger sent.
fn timed_run(forged: bool, dir: &Path, setup: &Setup) -> anyhow::Result<(f64, usize, u64)> {
    let domain = setup.domain;
    let out = dir.join(if forged { "forged" } else { "undisturbed" });
    let _ = std::fs::remove_dir_all(&out);
    let t0 = Instant::now();
    let mut eco = Eco::run(setup.cfg, &out, setup.bins, domain, dir)?;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let forger = if forged {
        wait_rows(&out, 2, &mut eco, Duration::from_secs(120))?;
        let stop = std::sync::Arc::clone(&stop);
        Some(std::thread::spawn(move || {
            crate::forge::forge(domain, &stop, Duration::from_secs(600))
        }))
    } else {
        None
    };
    let status = eco.wait(Duration::from_secs(600));
    let wall = t0.elapsed().as_secs_f64();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let sent = match forger {
        Some(f) => f
            .join()
            .map_err(|_| anyhow::anyhow!("the forger panicked"))??
            .values()
            .sum(),
        None => 0,
    };
    if !status.is_some_and(|s| s.success()) {
        bail!(
            "the {} run failed:\n{}",
            if forged { "forged" } else { "undisturbed" },
            eco.stderr()
        );
    }
    Ok((wall, generations_lost(setup.reference, &out), sent))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The forged row: `rounds` pairs of runs side by side.
fn forged_row(rounds: usize, dir: &Path, setup: &Setup) -> anyhow::Result<Value> {
    let (mut calm, mut disturbed, mut lost, mut sent) = (Vec::new(), Vec::new(), 0, 0);
    for r in 0..rounds {
        for forged in [r % 2 == 1, r % 2 == 0] {
            let (wall, l, s) = timed_run(forged, dir, setup)?;
            lost += l;
            sent += s;
            if forged {
                disturbed.push(wall);
            } else {
                calm.push(wall);
            }
        }
    }
    let ratio = median(disturbed.clone()) / median(calm.clone());
    Ok(json!({
        "fault": "a forger on the run's domain",
        "rounds": rounds,
        "undisturbed_wall_s": calm,
        "forged_wall_s": disturbed,
        "forged_samples_sent": sent,
        "generations_lost": lost,
        "wall_ratio_forged_to_undisturbed": ratio,
    }))
}

/// Kills ecosystem.sh itself; the nodes alive 8 s later.
fn kill_the_script(dir: &Path, bins: &Path, domain: u16) -> anyhow::Result<Value> {
    let cfg = dir.join("long.yaml");
    std::fs::write(&cfg, config(100))?;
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
    std::fs::write(&cfg, config(args.generations))?;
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
    let forged = if args.forged_rounds > 0 {
        let dir = root.join("forged");
        std::fs::create_dir_all(&dir)?;
        forged_row(args.forged_rounds, &dir, &setup)?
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
        "forged": forged,
        "wall_s": t0.elapsed().as_secs_f64(),
        "bad_samples": "see tests/fuzz.rs (its `fuzz:` line)",
    });
    println!("{}", serde_json::to_string_pretty(&report)?);
    let _ = std::fs::remove_dir_all(&root);
    Ok(())
}
