//! What the end-to-end tests that start real processes share: the
//! repository root, the folder of fresh release binaries, fresh temporary
//! folders, the loopback-only check of every DDS test, and children that
//! are bounded in time (a deadline on every wait, the process and every
//! process it started killed by pid on timeout or drop, the tails of its
//! output and logs in the panic message). Each test crate uses a part of
//! it; the node crates include this file as `e2e`
//! (`#[path = ".../tests/support/mod.rs"]`).
#![allow(dead_code)]

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime};

/// How often a waiting test looks at its child.
const POLL: Duration = Duration::from_millis(50);
/// How much of each output or log file a timeout or failure message shows.
const TAIL_BYTES: usize = 4000;

/// The repository (workspace) root: the nearest folder above this crate's
/// manifest that holds `Cargo.lock`.
pub fn root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest
        .ancestors()
        .find(|d| d.join("Cargo.lock").exists())
        .unwrap_or(&manifest)
        .to_path_buf()
}

/// `SPATIAL_EE_BIN_DIR` (launch_scripts/test.sh sets it) or
/// `target/release`, after checking that each of `needed` is there and was
/// built from the current sources (see [`check_fresh`]).
pub fn bin_dir(needed: &[&str]) -> PathBuf {
    let dir = std::env::var_os("SPATIAL_EE_BIN_DIR")
        .map_or_else(|| root().join("target/release"), PathBuf::from);
    for b in needed {
        check_fresh(&dir.join(b));
    }
    dir
}

const BUILD: &str =
    "build them with `cargo build --release --workspace --bins` (launch_scripts/test.sh does)";

/// Panics unless `bin` exists and is newer than every file of this
/// checkout it was built from. Those files are the ones cargo's dep-info
/// `BIN.d` beside the binary lists (only the sources the binary really
/// depends on, so another crate's edit does not count); without a `.d`
/// file, every `*.rs`, `*.toml` and `*.msg` under `src/`, `crates/`,
/// `nodes/` and `msgs/`. A binary whose `.d` names no file of this
/// checkout was built from another one: refused too. (`cargo test` cannot
/// build release binaries itself: it holds the build lock while the
/// tests run.)
pub fn check_fresh(bin: &Path) {
    let built = std::fs::metadata(bin)
        .and_then(|m| m.modified())
        .unwrap_or_else(|_| panic!("{} missing: {BUILD}", bin.display()));
    let root = root();
    let sources = match std::fs::read_to_string(bin.with_extension("d")) {
        Ok(text) => {
            let listed = dep_info_sources(&text);
            let ours: Vec<PathBuf> = listed
                .into_iter()
                .filter(|p| p.starts_with(&root))
                .collect();
            assert!(
                !ours.is_empty(),
                "{} was built from another checkout than {}: {BUILD}",
                bin.display(),
                root.display()
            );
            ours
        }
        Err(_) => ["src", "crates", "nodes", "msgs"]
            .iter()
            .flat_map(|d| source_files(&root.join(d)))
            .collect(),
    };
    if let Some((newer, _)) = sources
        .iter()
        .filter_map(|p| Some((p, std::fs::metadata(p).ok()?.modified().ok()?)))
        .filter(|(_, t)| *t > built)
        .max_by_key(|(_, t)| *t)
    {
        panic!(
            "{} is older than {} (stale): {BUILD}",
            bin.display(),
            newer.display()
        );
    }
}

/// The prerequisites of the first rule of a make-style dep-info file
/// (`target: a.rs b\ c.rs ...`, spaces escaped with a backslash).
pub fn dep_info_sources(text: &str) -> Vec<PathBuf> {
    let Some(first) = text.lines().next() else {
        return Vec::new();
    };
    let Some((_, deps)) = first.split_once(": ") else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = deps.chars();
    while let Some(c) = chars.next() {
        match c {
            '\\' => cur.extend(chars.next()),
            ' ' => {
                if !cur.is_empty() {
                    out.push(PathBuf::from(std::mem::take(&mut cur)));
                }
            }
            c => cur.push(c),
        }
    }
    if !cur.is_empty() {
        out.push(PathBuf::from(cur));
    }
    out
}

fn source_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n != "target") {
                out.extend(source_files(&p));
            }
        } else if p
            .extension()
            .is_some_and(|x| x == "rs" || x == "toml" || x == "msg")
        {
            out.push(p);
        }
    }
    out
}

/// The Python of `.venv` (the tests' independent peers), which
/// `launch_scripts/setup.sh` installs.
pub fn venv_python() -> PathBuf {
    let p = root().join(".venv/bin/python");
    assert!(
        p.exists(),
        "{} missing: run launch_scripts/setup.sh",
        p.display()
    );
    p
}

/// A new, empty folder `spatial-ee-<test>-<pid>-<name>` in the temp dir.
pub fn tmp(test: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("spatial-ee-{test}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("tmp dir");
    dir
}

/// Panics at once unless `lo` is the only network interface that is up:
/// called first by every test that starts DDS, so that a plain `cargo
/// test` outside `launch_scripts/loopback.sh` cannot send discovery
/// traffic off the machine.
pub fn require_loopback_only() {
    let up = interfaces_up();
    assert!(
        up.iter().all(|i| i == "lo"),
        "network interfaces other than lo are up ({}): this test starts DDS, whose \
         discovery may leave the machine; run it inside a loopback-only network namespace: \
         `bash launch_scripts/loopback.sh cargo test ...` or `bash launch_scripts/test.sh`",
        up.join(", ")
    );
}

/// The network interfaces of this process's network namespace that are
/// up. The interfaces are those of `/proc/self/net/dev` (always this
/// namespace's); an interface is up when the IFF_UP bit of
/// `/sys/class/net/<if>/flags` is set. `/sys` shows the namespace it was
/// mounted in, which after `unshare --net` is another one: when its
/// interfaces are not this namespace's, every interface counts as up.
pub fn interfaces_up() -> Vec<String> {
    let dev = std::fs::read_to_string("/proc/self/net/dev").expect("/proc/self/net/dev");
    let mut names: Vec<String> = dev
        .lines()
        .skip(2)
        .filter_map(|l| Some(l.split_once(':')?.0.trim().to_string()))
        .collect();
    names.sort();
    let mut sys: Vec<String> = std::fs::read_dir("/sys/class/net")
        .map(|r| {
            r.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    sys.sort();
    let sysfs_is_ours = sys == names;
    names
        .into_iter()
        .filter(|n| {
            !sysfs_is_ours || {
                let flags = std::fs::read_to_string(format!("/sys/class/net/{n}/flags"))
                    .unwrap_or_default();
                u32::from_str_radix(flags.trim().trim_start_matches("0x"), 16).unwrap_or(1) & 0x1
                    != 0
            }
        })
        .collect()
}

/// The last [`TAIL_BYTES`] of `bytes`, as text.
pub fn tail(bytes: &[u8]) -> String {
    let from = bytes.len().saturating_sub(TAIL_BYTES);
    let s = String::from_utf8_lossy(&bytes[from..]);
    if from > 0 {
        format!("[...]{s}")
    } else {
        s.into_owned()
    }
}

/// The tails of the files `logs` names (a folder: each file in it).
pub fn log_tails(logs: &[PathBuf]) -> String {
    let mut files = Vec::new();
    for l in logs {
        if l.is_dir() {
            let mut inside: Vec<PathBuf> = std::fs::read_dir(l)
                .map(|r| r.flatten().map(|e| e.path()).collect())
                .unwrap_or_default();
            inside.sort();
            files.extend(inside);
        } else {
            files.push(l.clone());
        }
    }
    files
        .iter()
        .map(|f| match std::fs::read(f) {
            Ok(b) => format!("--- {}\n{}\n", f.display(), tail(&b)),
            Err(e) => format!("--- {}: {e}\n", f.display()),
        })
        .collect()
}

/// The pids of every living descendant of `pid` (children, their
/// children, ...), from the parent pid field of `/proc/<p>/stat`.
pub fn descendants(pid: u32) -> Vec<u32> {
    let mut parents: Vec<(u32, u32)> = Vec::new();
    if let Ok(entries) = std::fs::read_dir("/proc") {
        for e in entries.flatten() {
            let Some(p) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
                continue;
            };
            let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else {
                continue;
            };
            // pid (comm) state ppid ...: comm may hold spaces and parens.
            let Some(ppid) = stat
                .rsplit_once(')')
                .and_then(|(_, rest)| rest.split_whitespace().nth(1))
                .and_then(|s| s.parse::<u32>().ok())
            else {
                continue;
            };
            parents.push((p, ppid));
        }
    }
    let mut out = Vec::new();
    let mut frontier = vec![pid];
    while let Some(q) = frontier.pop() {
        for &(p, pp) in &parents {
            if pp == q && !out.contains(&p) {
                out.push(p);
                frontier.push(p);
            }
        }
    }
    out
}

/// The command line of `pid` (empty once it is gone).
pub fn cmdline(pid: u32) -> Vec<String> {
    std::fs::read(format!("/proc/{pid}/cmdline"))
        .map(|b| {
            b.split(|&c| c == 0)
                .filter(|a| !a.is_empty())
                .map(|a| String::from_utf8_lossy(a).into_owned())
                .collect()
        })
        .unwrap_or_default()
}

/// The living descendants of `pid` whose program (the file name of their
/// first argument) is `program`, with their arguments.
pub fn descendants_named(pid: u32, program: &str) -> Vec<(u32, Vec<String>)> {
    descendants(pid)
        .into_iter()
        .filter(|&p| alive(p))
        .map(|p| (p, cmdline(p)))
        .filter(|(_, args)| {
            args.first()
                .and_then(|a| Path::new(a).file_name())
                .is_some_and(|n| n == program)
        })
        .collect()
}

/// The pid of the first living `program` below `p` (a node that a script
/// started); panics with `p`'s output when there is none.
pub fn node_pid(p: &Proc, program: &str) -> u32 {
    descendants_named(p.id(), program)
        .first()
        .map(|(pid, _)| *pid)
        .unwrap_or_else(|| panic!("no {program} running\n{}", p.report()))
}

/// The node programs `ecosystem.sh` starts.
pub const ECOSYSTEM_NODES: [&str; 3] = ["physics_node", "controller_node", "evolution_manager"];

/// Every node process the `ecosystem.sh` of `eco` runs now: (pid,
/// arguments).
pub fn ecosystem_nodes(eco: &Proc) -> Vec<(u32, Vec<String>)> {
    ECOSYSTEM_NODES
        .iter()
        .flat_map(|n| descendants_named(eco.id(), n))
        .collect()
}

/// Waits (bounded) until none of `pids` is alive; returns those left,
/// killed here so that nothing outlives the test.
pub fn all_gone(pids: &[u32], limit: Duration) -> Vec<u32> {
    let t0 = Instant::now();
    loop {
        let left: Vec<u32> = pids.iter().copied().filter(|&p| alive(p)).collect();
        if left.is_empty() {
            return left;
        }
        if t0.elapsed() > limit {
            signal(&left, "KILL");
            return left;
        }
        std::thread::sleep(POLL);
    }
}

/// Finished generations in the run folder `dir` (rows of its
/// generations.csv below the header; 0 before the file exists).
pub fn generation_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("generations.csv"))
        .map_or(0, |s| s.lines().count().saturating_sub(1))
}

/// Waits at most `limit` until the run folder `out` holds `n`
/// generations' rows, failing at once (with its report) if `eco` ends.
pub fn wait_rows(out: &Path, n: usize, eco: &mut Proc, limit: Duration) {
    let t0 = Instant::now();
    while generation_rows(out) < n {
        assert!(
            t0.elapsed() < limit,
            "stuck before generation {n}\n{}",
            eco.report()
        );
        eco.assert_running();
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A message count of the bag folder `bag` as its metadata.yaml says it
/// (the recorder rewrites it at every flush): the bag's own
/// `message_count`, or with `topic` that topic's; None while it is not
/// there.
pub fn bag_metadata_count(bag: &Path, topic: Option<&str>) -> Option<u64> {
    let text = std::fs::read_to_string(bag.join("metadata.yaml")).ok()?;
    let mut lines = text.lines();
    if let Some(t) = topic {
        let name = format!("name: {t}");
        lines.find(|l| l.trim() == name)?;
    }
    lines
        .find_map(|l| l.trim().strip_prefix("message_count: "))
        .and_then(|n| n.parse().ok())
}

/// Whether `pid` is a living (not zombie) process.
pub fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| {
        s.rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X")
    })
}

/// Sends `signal` (a name such as `TERM`, `INT`, `KILL`) to each of
/// `pids` (with the `kill` utility, itself bounded).
pub fn signal(pids: &[u32], signal: &str) {
    if pids.is_empty() {
        return;
    }
    let mut cmd = Command::new("kill");
    cmd.arg("-s")
        .arg(signal)
        .args(pids.iter().map(u32::to_string))
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    if let Ok(mut c) = cmd.spawn() {
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(5) {
            if let Ok(Some(_)) = c.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        let _ = c.kill();
        let _ = c.wait();
    }
}

/// Kills `child` and every process it started (SIGKILL, by pid; the
/// descendants are listed first, so none is missed when they are
/// reparented), and reaps `child`.
fn kill_tree(child: &mut Child) {
    let mut pids = vec![child.id()];
    pids.extend(descendants(child.id()));
    if let Ok(Some(_)) = child.try_wait() {
        pids.remove(0);
    }
    signal(&pids, "KILL");
    let _ = child.wait();
}

/// Buffers filled by a thread per output pipe, readable while the child
/// runs (so a timeout message can show what it printed).
#[derive(Clone, Default)]
struct Captured(Arc<Mutex<Vec<u8>>>);

impl Captured {
    fn reader(&self, mut pipe: impl Read + Send + 'static) -> std::thread::JoinHandle<()> {
        let buf = self.0.clone();
        std::thread::spawn(move || {
            let mut chunk = [0u8; 8192];
            while let Ok(n) = pipe.read(&mut chunk) {
                if n == 0 {
                    break;
                }
                buf.lock()
                    .expect("capture lock")
                    .extend_from_slice(&chunk[..n]);
            }
        })
    }

    fn take(&self) -> Vec<u8> {
        std::mem::take(&mut *self.0.lock().expect("capture lock"))
    }

    fn peek(&self) -> Vec<u8> {
        self.0.lock().expect("capture lock").clone()
    }
}

fn describe(cmd: &Command) -> String {
    let mut s = cmd.get_program().to_string_lossy().into_owned();
    for a in cmd.get_args() {
        s.push(' ');
        s.push_str(&a.to_string_lossy());
    }
    s
}

/// A child process with a name, its log files and a deadline on every
/// wait; it and every process it started are killed by pid when it is
/// dropped (a failing assertion leaves nothing running).
pub struct Proc {
    child: Child,
    what: String,
    logs: Vec<PathBuf>,
    stdout: Option<Captured>,
    stderr: Option<Captured>,
    readers: Vec<std::thread::JoinHandle<()>>,
    status: Option<ExitStatus>,
}

impl Proc {
    /// Starts `cmd` as it is set up (its stdin from /dev/null); `logs`
    /// (files or folders) are shown when a wait times out or fails.
    pub fn spawn(cmd: &mut Command, logs: &[&Path]) -> Self {
        let what = describe(cmd);
        let child = cmd
            .stdin(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("starting `{what}`: {e}"));
        Self {
            child,
            what,
            logs: logs.iter().map(|p| p.to_path_buf()).collect(),
            stdout: None,
            stderr: None,
            readers: Vec::new(),
            status: None,
        }
    }

    /// Starts `cmd` with its stdout and stderr captured (read while it
    /// runs); [`Proc::output`] returns them.
    pub fn spawn_captured(cmd: &mut Command, logs: &[&Path]) -> Self {
        cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
        let mut p = Self::spawn(cmd, logs);
        let (out, err) = (Captured::default(), Captured::default());
        if let Some(pipe) = p.child.stdout.take() {
            p.readers.push(out.reader(pipe));
        }
        if let Some(pipe) = p.child.stderr.take() {
            p.readers.push(err.reader(pipe));
        }
        p.stdout = Some(out);
        p.stderr = Some(err);
        p
    }

    /// The child's pid.
    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// What was started (program and arguments).
    pub fn what(&self) -> &str {
        &self.what
    }

    /// Its exit status if it has exited (reaped), else `None`.
    pub fn exited(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.child.try_wait().expect("try_wait");
        }
        self.status
    }

    /// Panics (with the tails) if it has exited.
    pub fn assert_running(&mut self) {
        if let Some(s) = self.exited() {
            panic!("`{}` exited early ({s})\n{}", self.what, self.report());
        }
    }

    /// What it printed so far (when captured) and the tails of its logs.
    pub fn report(&self) -> String {
        let mut s = String::new();
        if let Some(o) = &self.stdout {
            s += &format!("--- stdout\n{}\n", tail(&o.peek()));
        }
        if let Some(e) = &self.stderr {
            s += &format!("--- stderr\n{}\n", tail(&e.peek()));
        }
        s + &log_tails(&self.logs)
    }

    /// Waits at most `limit` for it to exit; on timeout kills it and every
    /// process it started and panics with the tails of its output and logs.
    pub fn wait(&mut self, limit: Duration) -> ExitStatus {
        let t0 = Instant::now();
        loop {
            if let Some(s) = self.exited() {
                return s;
            }
            if t0.elapsed() >= limit {
                kill_tree(&mut self.child);
                self.status = self.child.try_wait().ok().flatten();
                panic!(
                    "`{}` did not finish within {limit:?}: killed it and its children\n{}",
                    self.what,
                    self.report()
                );
            }
            std::thread::sleep(POLL);
        }
    }

    /// [`Proc::wait`], then its captured output.
    pub fn output(mut self, limit: Duration) -> Output {
        let status = self.wait(limit);
        // The pipes close when the child and whatever inherited them exit;
        // a grandchild that outlives it must not hold the test.
        let t0 = Instant::now();
        while self.readers.iter().any(|r| !r.is_finished()) && t0.elapsed() < Duration::from_secs(5)
        {
            std::thread::sleep(Duration::from_millis(10));
        }
        Output {
            status,
            stdout: self.stdout.as_ref().map(Captured::take).unwrap_or_default(),
            stderr: self.stderr.as_ref().map(Captured::take).unwrap_or_default(),
        }
    }

    /// Sends `sig` (e.g. `TERM`) to the child only.
    pub fn signal(&self, sig: &str) {
        signal(&[self.child.id()], sig);
    }

    /// Kills it and every process it started, and reaps it.
    pub fn kill(&mut self) {
        if self.status.is_none() {
            kill_tree(&mut self.child);
            self.status = self.child.try_wait().ok().flatten();
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Runs `cmd` to completion with its output captured, bounded by `limit`
/// (on timeout: killed with its children, and a panic with the tails of
/// its output and of `logs`).
pub fn output(cmd: &mut Command, limit: Duration, logs: &[&Path]) -> Output {
    Proc::spawn_captured(cmd, logs).output(limit)
}

/// Panics with `what`, the status and the output unless `out` succeeded.
pub fn ok(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what} failed ({}):\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        tail(&out.stdout),
        tail(&out.stderr)
    );
}

/// Waits at most `limit` for `f` to give a value, polling every `every`.
pub fn poll<T>(limit: Duration, every: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let t0 = Instant::now();
    loop {
        if let Some(v) = f() {
            return Some(v);
        }
        if t0.elapsed() >= limit {
            return None;
        }
        std::thread::sleep(every);
    }
}

/// Seconds since the Unix epoch (for stamps compared across processes).
pub fn now_s() -> f64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// `generations.csv` of the run in `dir` without its last column (`wall_s`,
/// the one non-deterministic number), for comparing two runs' records.
pub fn rows_without_wall(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("generations.csv"))
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string())
        .collect::<Vec<_>>()
        .join("\n")
}
