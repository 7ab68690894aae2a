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
