//! Progress of `spatial-ee sweep` on the local backend: on a terminal an
//! indicatif bar for the sweep (runs done / total, ETA from the finished
//! runs' wall time) and a line per running run (generation, population);
//! elsewhere plain log lines.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use sweep::{Observer, RunEntry, RunResult, Running};

/// Progress: on a terminal a bar for the sweep and a line per running run;
/// elsewhere a log line per run start and end and every 30 s.
pub struct Progress {
    workers: usize,
    multi: Option<indicatif::MultiProgress>,
    overall: Option<indicatif::ProgressBar>,
    /// Per worker slot: the run index and its line.
    lines: Vec<Option<(usize, indicatif::ProgressBar)>>,
    total: usize,
    done: usize,
    failed: usize,
    walls: Vec<f64>,
    last_log: Instant,
}

impl Progress {
    pub fn new(workers: usize) -> Self {
        let multi = std::io::stderr()
            .is_terminal()
            .then(indicatif::MultiProgress::new);
        Self {
            workers,
            multi,
            overall: None,
            lines: vec![None; workers],
            total: 0,
            done: 0,
            failed: 0,
            walls: Vec::new(),
            last_log: Instant::now(),
        }
    }

    /// Seconds left: the mean wall time of the runs finished here, times
    /// the runs left, over the workers.
    fn eta(&self) -> Option<Duration> {
        if self.walls.is_empty() {
            return None;
        }
        let mean = self.walls.iter().sum::<f64>() / self.walls.len() as f64;
        let left = self.total.saturating_sub(self.done) as f64;
        let secs = mean * left / self.workers.min(self.total.max(1)) as f64;
        Some(Duration::from_secs_f64(secs.max(0.0)))
    }

    fn eta_text(&self) -> String {
        match self.eta() {
            Some(d) => indicatif::HumanDuration(d).to_string(),
            None => "?".into(),
        }
    }

    fn overall_message(&self) -> String {
        let failed = if self.failed > 0 {
            format!("{} failed, ", self.failed)
        } else {
            String::new()
        };
        format!("{failed}eta {}", self.eta_text())
    }

    pub fn finish(&mut self) {
        for (_, l) in self.lines.iter_mut().flatten() {
            l.finish_and_clear();
        }
        if let Some(o) = &self.overall {
            o.finish();
        }
    }
}

fn style(template: &str) -> indicatif::ProgressStyle {
    indicatif::ProgressStyle::with_template(template)
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> ")
}

impl Observer for Progress {
    fn begin(&mut self, total: usize, done: usize, todo: usize) {
        self.total = total;
        self.done = done;
        if let Some(m) = &self.multi {
            let bar = m.add(indicatif::ProgressBar::new(total as u64));
            bar.set_style(style("sweep {pos}/{len} runs [{bar:30}] {msg}"));
            bar.set_position(done as u64);
            bar.set_message(self.overall_message());
            self.overall = Some(bar);
        }
        tracing::info!(total, done, todo, workers = self.workers, "sweep starting");
    }

    fn run_started(&mut self, run: &RunEntry, slot: usize, resumed: bool) {
        match &self.multi {
            Some(m) => {
                let line = m.add(indicatif::ProgressBar::new(u64::from(run.generations)));
                line.set_style(style("  {prefix} gen {pos}/{len} {msg}"));
                line.set_prefix(run.dir.clone());
                line.set_message(if resumed { "resumed" } else { "starting" });
                if let Some((_, old)) = self.lines.get_mut(slot).and_then(Option::take) {
                    old.finish_and_clear();
                }
                if let Some(s) = self.lines.get_mut(slot) {
                    *s = Some((run.index, line));
                }
            }
            None => tracing::info!(run = %run.dir, worker = slot, resumed, "run started"),
        }
    }

    fn run_ended(&mut self, run: &RunEntry, result: &RunResult) {
        for slot in &mut self.lines {
            if slot.as_ref().is_some_and(|(i, _)| *i == run.index)
                && let Some((_, line)) = slot.take()
            {
                line.finish_and_clear();
            }
        }
        match result {
            RunResult::Done { wall_s } => {
                self.done += 1;
                self.walls.push(*wall_s);
                if self.multi.is_none() {
                    tracing::info!(run = %run.dir, wall_s = format!("{wall_s:.1}"), done = self.done, total = self.total, "run done");
                }
            }
            RunResult::Skipped => self.done += 1,
            RunResult::Failed(f) => {
                self.failed += 1;
                let last = f.stderr_tail.lines().last().unwrap_or("");
                let text = format!(
                    "run {} failed (exit code {:?}, signal {:?}): {last}",
                    run.dir, f.exit_code, f.signal
                );
                match &self.multi {
                    Some(m) => {
                        let _ = m.println(format!("WARN {text}"));
                    }
                    None => tracing::warn!("{text}"),
                }
            }
            RunResult::Stopped => {}
        }
        if let Some(o) = &self.overall {
            o.set_position(self.done as u64);
            o.set_message(self.overall_message());
        }
    }

    fn tick(&mut self, running: &[Running]) {
        if self.multi.is_some() {
            for r in running {
                if let Some(Some((_, line))) = self.lines.get(r.slot) {
                    if let Some(g) = r.generation {
                        line.set_position(g);
                    }
                    if let Some(p) = r.population {
                        line.set_message(format!("pop {p}"));
                    }
                }
            }
            if let Some(o) = &self.overall {
                o.set_message(self.overall_message());
            }
            return;
        }
        if self.last_log.elapsed() >= Duration::from_secs(30) {
            self.last_log = Instant::now();
            let runs: Vec<String> = running
                .iter()
                .map(|r| {
                    format!(
                        "{}@gen{}",
                        r.index,
                        r.generation.map_or("-".into(), |g| g.to_string())
                    )
                })
                .collect();
            tracing::info!(
                done = self.done,
                total = self.total,
                failed = self.failed,
                running = %runs.join(" "),
                eta = %self.eta_text(),
                "sweep progress"
            );
        }
    }
}
