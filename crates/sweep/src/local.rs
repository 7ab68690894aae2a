//! The local backend: a pool of worker threads, each running one child
//! process per run (a fresh process per run keeps memory flat), fed from
//! the run table in order; a failed run is marked and the pool goes on.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, mpsc};
use std::time::Duration;

use crate::error::SweepError;
use crate::folder::{RunEntry, RunState, Sweep};
use crate::launch::{Launcher, RunResult};

/// A run a worker is running, for progress lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Running {
    /// Its index in the run table.
    pub index: usize,
    /// The worker slot.
    pub slot: usize,
    /// The last finished generation, if any.
    pub generation: Option<u64>,
    /// The population after it.
    pub population: Option<u64>,
    /// Whether it resumed a checkpoint.
    pub resumed: bool,
}

/// What a local sweep reports as it goes (called from the calling thread).
pub trait Observer {
    /// Before the first run: runs in the table, finished already, to run.
    fn begin(&mut self, total: usize, done: usize, todo: usize);
    /// A run started in a worker.
    fn run_started(&mut self, run: &RunEntry, slot: usize, resumed: bool);
    /// A run's attempt ended.
    fn run_ended(&mut self, run: &RunEntry, result: &RunResult);
    /// About once a second: the runs in progress.
    fn tick(&mut self, running: &[Running]);
}

/// An observer that reports nothing.
#[derive(Debug, Default)]
pub struct Quiet;

impl Observer for Quiet {
    fn begin(&mut self, _: usize, _: usize, _: usize) {}
    fn run_started(&mut self, _: &RunEntry, _: usize, _: bool) {}
    fn run_ended(&mut self, _: &RunEntry, _: &RunResult) {}
    fn tick(&mut self, _: &[Running]) {}
}

/// What a local sweep did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LocalReport {
    /// Runs in the table.
    pub total: usize,
    /// Finished before this call.
    pub already_done: usize,
    /// Finished during this call.
    pub done: usize,
    /// Failed during this call.
    pub failed: usize,
    /// Left unfinished because the sweep was stopped.
    pub stopped: usize,
    /// Wall seconds of each run finished during this call.
    pub walls: Vec<f64>,
}

enum Event {
    Started {
        index: usize,
        slot: usize,
        resumed: bool,
    },
    Ended {
        index: usize,
        slot: usize,
        result: Result<RunResult, SweepError>,
    },
}

/// Run every unfinished run of `sweep` (resuming interrupted ones,
/// rerunning failed ones) on `workers` workers, until all ended or `stop`
/// is set. Errors of the sweep machinery itself (a folder not writable, a
/// binary missing) stop the pool and are returned; a run's own failure is
/// not an error.
pub fn run_local(
    sweep: &Sweep,
    launcher: &Launcher,
    workers: usize,
    stop: &AtomicBool,
    observer: &mut dyn Observer,
) -> Result<LocalReport, SweepError> {
    let mut report = LocalReport {
        total: sweep.runs().len(),
        ..LocalReport::default()
    };
    let mut todo = VecDeque::new();
    for run in sweep.runs() {
        match sweep.state(run) {
            RunState::Done { .. } => report.already_done += 1,
            RunState::Running(m) => {
                tracing::warn!(run = %run.dir, pid = m.pid, host = %m.host, "run is being run by another process; left to it");
                report.stopped += 1;
            }
            _ => todo.push_back(run.index),
        }
    }
    observer.begin(report.total, report.already_done, todo.len());
    let queued = todo.len();
    let queue = Mutex::new(todo);
    let workers = workers.clamp(1, queued.max(1));
    // Set on a machinery error so the other workers take no new runs.
    let abort = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<Event>();
    let mut first_error = None;

    std::thread::scope(|scope| {
        for slot in 0..workers {
            let tx = tx.clone();
            let queue = &queue;
            let abort = &abort;
            scope.spawn(move || {
                loop {
                    if stop.load(Ordering::SeqCst) || abort.load(Ordering::SeqCst) {
                        break;
                    }
                    let next = queue.lock().ok().and_then(|mut q| q.pop_front());
                    let Some(index) = next else { break };
                    let run = &sweep.runs()[index];
                    let result = launcher.run_one(sweep, run, slot, stop, &mut |_, resumed| {
                        let _ = tx.send(Event::Started {
                            index,
                            slot,
                            resumed,
                        });
                    });
                    if result.is_err() {
                        abort.store(true, Ordering::SeqCst);
                    }
                    let _ = tx.send(Event::Ended {
                        index,
                        slot,
                        result,
                    });
                }
            });
        }
        drop(tx);

        let mut running: Vec<Running> = Vec::new();
        let mut last_tick = std::time::Instant::now();
        loop {
            match rx.recv_timeout(Duration::from_millis(250)) {
                Ok(Event::Started {
                    index,
                    slot,
                    resumed,
                }) => {
                    observer.run_started(&sweep.runs()[index], slot, resumed);
                    running.push(Running {
                        index,
                        slot,
                        generation: None,
                        population: None,
                        resumed,
                    });
                }
                Ok(Event::Ended {
                    index,
                    slot,
                    result,
                }) => {
                    running.retain(|r| !(r.index == index && r.slot == slot));
                    match result {
                        Ok(result) => {
                            match &result {
                                RunResult::Done { wall_s } => {
                                    report.done += 1;
                                    report.walls.push(*wall_s);
                                }
                                RunResult::Failed(_) => report.failed += 1,
                                RunResult::Stopped => report.stopped += 1,
                                RunResult::Skipped => report.already_done += 1,
                            }
                            observer.run_ended(&sweep.runs()[index], &result);
                        }
                        Err(e) => {
                            report.stopped += 1;
                            if first_error.is_none() {
                                first_error = Some(e);
                            }
                        }
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            if last_tick.elapsed() >= Duration::from_secs(1) {
                last_tick = std::time::Instant::now();
                for r in &mut running {
                    if let Some((g, p)) = sweep.progress(&sweep.runs()[r.index]) {
                        r.generation = Some(g);
                        r.population = Some(p);
                    }
                }
                observer.tick(&running);
            }
        }
    });
    // Runs never started because of a stop stay pending.
    report.stopped += queue.lock().map_or(0, |q| q.len());
    match first_error {
        Some(e) => Err(e),
        None => Ok(report),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::launch::Driver;
    use crate::testdir::TestDir;
    use std::path::Path;
    use std::time::Instant;

    /// A stand-in for `spatial-ee run`: seed 1 finishes, seed 2 fails,
    /// seed 3 hangs with a grandchild in its process group.
    const FAKE: &str = r#"#!/bin/bash
out="" seed="" resume=""
while [ "$#" -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --resume) resume="$2"; out="$2"; shift 2 ;;
    *) shift ;;
  esac
done
case "$seed" in
  2) echo "thread main panicked: boom" >&2; exit 3 ;;
  3) sleep 300 & echo $! > "$out/grandchild.pid"; echo "generation,population" > "$out/generations.csv"; wait ;;
esac
printf 'generation,population\n0,4\n' > "$out/generations.csv"
printf '{"outcome":"completed","last_generation":0,"wall_s":0.1,"resumed":"%s"}' "$resume" > "$out/summary.json"
"#;

    fn fake_launcher(d: &TestDir) -> Launcher {
        use std::os::unix::fs::PermissionsExt;
        let bin = d.path().join("fake-spatial-ee");
        std::fs::write(&bin, FAKE).unwrap();
        std::fs::set_permissions(&bin, std::fs::Permissions::from_mode(0o755)).unwrap();
        Launcher {
            binary: bin,
            driver: Driver::InProcess,
            threads: Some(1),
            grace: Duration::from_secs(2),
        }
    }

    fn sweep(d: &TestDir, seeds: &str) -> Sweep {
        let path = d.path().join("grid.yaml");
        std::fs::write(
            &path,
            format!("base: base.yaml\naxes: {{zones.count: [2, 3]}}\nseeds: {seeds}\n"),
        )
        .unwrap();
        Sweep::create(&crate::Plan::load(&path).unwrap(), &d.path().join("out")).unwrap()
    }

    fn read(p: &Path) -> String {
        std::fs::read_to_string(p).unwrap_or_default()
    }

    #[test]
    fn a_failed_run_is_marked_and_the_pool_goes_on() {
        let d = TestDir::with_base("pool");
        let s = sweep(&d, "[1, 2]");
        let l = fake_launcher(&d);
        let stop = AtomicBool::new(false);
        let r = run_local(&s, &l, 2, &stop, &mut Quiet).unwrap();
        assert_eq!((r.total, r.done, r.failed, r.stopped), (4, 2, 2, 0));
        for run in s.runs() {
            let dir = s.run_dir(run);
            assert!(!dir.join(crate::folder::RUNNING_FILE).exists());
            match run.seed {
                1 => assert!(matches!(s.state(run), RunState::Done { .. })),
                _ => {
                    let RunState::Failed(f) = s.state(run) else {
                        panic!("{:?}", s.state(run))
                    };
                    assert_eq!((f.exit_code, f.signal, f.attempt), (Some(3), None, 1));
                    assert!(f.stderr_tail.contains("boom"), "{f:?}");
                    assert!(
                        read(&dir.join(crate::folder::STDERR_FILE)).contains("sweep attempt 1")
                    );
                }
            }
        }
        // Again: finished runs are skipped, failed ones rerun (attempt 2).
        let r = run_local(&s, &l, 2, &stop, &mut Quiet).unwrap();
        assert_eq!((r.already_done, r.done, r.failed), (2, 0, 2));
        let RunState::Failed(f) = s.state(&s.runs()[1]) else {
            panic!()
        };
        assert_eq!(f.attempt, 2);
    }

    #[test]
    fn a_stop_kills_the_whole_process_group_and_leaves_the_run_resumable() {
        let d = TestDir::with_base("stop");
        let s = sweep(&d, "[3]");
        let l = fake_launcher(&d);
        let stop = AtomicBool::new(false);
        let t0 = Instant::now();
        let r = std::thread::scope(|scope| {
            scope.spawn(|| {
                std::thread::sleep(Duration::from_millis(1500));
                stop.store(true, Ordering::SeqCst);
            });
            run_local(&s, &l, 1, &stop, &mut Quiet).unwrap()
        });
        assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
        assert_eq!((r.done, r.failed, r.stopped), (0, 0, 2), "{r:?}");
        let dir = s.run_dir(&s.runs()[0]);
        assert!(!dir.join(crate::folder::RUNNING_FILE).exists());
        assert!(!dir.join(crate::folder::FAILED_FILE).exists());
        let pid: u32 = read(&dir.join("grandchild.pid")).trim().parse().unwrap();
        let deadline = Instant::now() + Duration::from_secs(5);
        while crate::pid_alive(pid) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(50));
        }
        assert!(
            !crate::pid_alive(pid),
            "the run's grandchild {pid} survived"
        );
        // The second run never started.
        assert_eq!(s.state(&s.runs()[1]), RunState::Pending);
    }

    #[test]
    fn a_checkpointed_run_resumes_and_a_half_started_one_starts_over() {
        let d = TestDir::with_base("resume");
        let s = sweep(&d, "[1]");
        let l = fake_launcher(&d);
        let (a, b) = (s.run_dir(&s.runs()[0]), s.run_dir(&s.runs()[1]));
        std::fs::create_dir_all(&a).unwrap();
        std::fs::write(a.join(record::CHECKPOINT_FILE), "{}").unwrap();
        std::fs::create_dir_all(b.join("pictures")).unwrap();
        std::fs::write(b.join(record::GENERATIONS_FILE), "partial").unwrap();
        std::fs::write(b.join(crate::folder::STDERR_FILE), "old log\n").unwrap();
        let stop = AtomicBool::new(false);
        let r = run_local(&s, &l, 1, &stop, &mut Quiet).unwrap();
        assert_eq!(r.done, 2);
        assert!(
            read(&a.join(record::SUMMARY_FILE))
                .contains(&format!("\"resumed\":\"{}\"", a.display()))
        );
        assert!(read(&b.join(record::SUMMARY_FILE)).contains("\"resumed\":\"\""));
        assert!(!b.join("pictures").exists(), "partial records are cleared");
        assert!(read(&b.join(crate::folder::STDERR_FILE)).starts_with("old log\n"));
    }
}
