//! The DDS side of the manager, one concern a file: the settings and a
//! run's start and resume over DDS (this file: the engine's two ports are
//! the manager's [`Bus`]), the bus itself with its endpoints and
//! parameters (`bus.rs`), the ports' exchanges with the physics node and
//! the controllers (`exchange.rs`: evaluation requests and replies,
//! rosters, ready controllers, window starts and ends, the faults of a
//! window), and the publication of generation statistics, matings and
//! genomes (`publish.rs`).

mod bus;
mod exchange;
mod publish;

use std::cell::RefCell;
use std::path::Path;
use std::rc::Rc;
use std::time::Duration;

use config::ExperimentConfig;
use evolution::{EngineError, EvalPurpose, Evaluate, MatingWindow, WindowOutcome, WindowSpec};
use neat::Genome;
use record::Summary;
use runner::{Run, RunError, RunOptions};

pub use node_support::DdsSettings;

pub use bus::Bus;

/// Manager settings beyond the experiment config.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Controller processes.
    pub processes: u32,
    /// Wait for ready controllers at most this long per window.
    pub ready_timeout: Duration,
    /// Wait for the physics node at most this long at start.
    pub physics_timeout: Duration,
    /// The limit on one physics reply (an evaluation batch's results, a
    /// window's end); `None`: [`ReplyLimit::Scaled`], by the work.
    pub reply_timeout: Option<Duration>,
    /// Pictures per generation.
    pub pictures: bool,
    /// The manager binary's build, for the run's provenance; `None`
    /// (benchmarks' scratch runs): the records carry no provenance.
    pub build: Option<record::BuildInfo>,
    /// The lockstep form of the ecosystem, for the provenance.
    pub lockstep: msgs::LockstepMode,
}

impl Settings {
    fn driver(&self) -> Option<record::Origin<'static>> {
        self.build.map(|build| record::Origin {
            build,
            driver: record::Driver::Ecosystem,
            lockstep: Some(self.lockstep.name()),
        })
    }
}

/// How long the manager waits for one physics reply before it gives up on
/// the physics node: a fixed limit (`--reply-timeout-s`), or by default
/// [`ReplyLimit::BASE`] plus [`ReplyLimit::PER_ROBOT_S`] per simulated
/// robot-second of the request (an evaluation batch: genomes x
/// `evaluation.duration_s`; a window: robots x `window.duration_s`).
///
/// Measured on a 2-core machine (release, one thread, ARIEL gecko):
/// isolated evaluations take 0.0075 s of wall time per simulated
/// robot-second (30 genomes x 10 s: 2.25 s), the window in process 0.011
/// and over DDS at decimation 1 about 0.012 s (30 robots x 4 s: 1.45 s).
/// So 0.1 s per robot-second is an 8-13 fold margin for a loaded machine:
/// a batch of 100 robots x 60 s (6000 robot-s, about 45 s of work on one
/// thread) may take 660 s. The base covers what a window waits for that is
/// not physics: the physics node's match timeout (10 s) and its wait for a
/// late controller (`--wait-limit-s`, 30 s) before it holds that slot.
/// Raise `--reply-timeout-s` when those are raised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReplyLimit {
    /// The same limit for every reply.
    Fixed(Duration),
    /// [`ReplyLimit::BASE`] plus [`ReplyLimit::PER_ROBOT_S`] per simulated
    /// robot-second.
    Scaled,
}

impl ReplyLimit {
    /// The fixed part of the default limit.
    pub const BASE: Duration = Duration::from_secs(60);
    /// Wall time allowed per simulated robot-second, s.
    pub const PER_ROBOT_S: f64 = 0.1;

    /// The limit for a request of `robots` x `simulated_s` of work.
    pub fn for_work(self, robots: usize, simulated_s: f64) -> Duration {
        match self {
            Self::Fixed(d) => d,
            Self::Scaled => {
                let work = (robots as f64 * simulated_s).max(0.0);
                Self::BASE + Duration::from_secs_f64((work * Self::PER_ROBOT_S).min(1e7))
            }
        }
    }
}

/// Per window with late or malformed commands, one JSON line in the run's
/// folder: generation, window_seq, timeouts, dropped, bad_samples (the
/// manager's so far, foreign ones included) and foreign (samples from
/// participants that are not the run's).
pub const FAULTS_FILE: &str = "faults.jsonl";

/// The evaluation port over DDS.
struct DdsEval(Rc<RefCell<Bus>>);

impl Evaluate for DdsEval {
    fn evaluate(
        &mut self,
        genomes: &[&Genome],
        purpose: EvalPurpose,
    ) -> Result<Vec<f64>, EngineError> {
        self.0.borrow_mut().evaluate(genomes, purpose)
    }
}

/// The mating-window port over DDS.
struct DdsWindow(Rc<RefCell<Bus>>);

impl MatingWindow for DdsWindow {
    fn run(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError> {
        self.0.borrow_mut().window(spec)
    }
}

fn drive(mut run: Run<DdsEval, DdsWindow>, bus: &Rc<RefCell<Bus>>) -> anyhow::Result<Summary> {
    let planned = run.engine().config().generations;
    while run.engine().outcome().is_none() {
        let report = run.step()?;
        bus.borrow_mut().publish_report(&report);
        let s = &report.stats;
        let (bad_samples, foreign) = {
            let b = bus.borrow();
            (b.bad.total(), b.bad.foreign_total())
        };
        tracing::info!(
            generation = s.generation,
            planned,
            bad_samples,
            foreign,
            population = s.population,
            births = s.births,
            deaths = s.deaths,
            matings = s.matings,
            fitness_best = %format_args!("{:.3}", s.fitness_max),
            "generation done"
        );
    }
    Ok(run.finish()?)
}

/// The manager's bus on DDS (`dds`), spinning, once the physics node is
/// there.
fn connect(
    config: &ExperimentConfig,
    provenance: Option<&record::Provenance>,
    settings: &Settings,
    dds: DdsSettings,
) -> anyhow::Result<Rc<RefCell<Bus>>> {
    let bus = Rc::new(RefCell::new(Bus::new(config, settings, dds)?));
    bus.borrow().publish_config(config, provenance)?;
    bus.borrow_mut().spin()?;
    bus.borrow().wait_for_physics()?;
    Ok(bus)
}

/// A new run into `out`, on the DDS settings of the environment.
pub fn start(config: ExperimentConfig, out: &Path, settings: &Settings) -> anyhow::Result<Summary> {
    start_on(config, out, settings, DdsSettings::from_env()?)
}

/// A new run into `out`, on `dds` (benchmarks choose their domain).
pub fn start_on(
    config: ExperimentConfig,
    out: &Path,
    settings: &Settings,
    dds: DdsSettings,
) -> anyhow::Result<Summary> {
    let provenance = settings
        .driver()
        .map(|who| runner::provenance_of_start(&config, &who));
    let bus = connect(&config, provenance.as_ref(), settings, dds)?;
    bus.borrow_mut().faults = Some(out.join(FAULTS_FILE));
    tracing::info!(out = %out.display(), seed = config.seed, "physics_node found; starting the run");
    let options = RunOptions {
        pictures: settings.pictures,
        provenance,
    };
    let run = Run::create(
        config,
        out,
        &options,
        DdsEval(bus.clone()),
        DdsWindow(bus.clone()),
    )?;
    for ind in &run.engine().state().population {
        bus.borrow().publish_individual(ind);
    }
    drive(run, &bus)
}

/// Continue the run recorded in `dir`.
pub fn resume(dir: &Path, settings: &Settings) -> anyhow::Result<Summary> {
    let config = config::load_file(&dir.join(record::CONFIG_FILE), &[])?;
    let provenance = settings
        .driver()
        .map(|who| runner::provenance_of_resume(dir, &config, &who));
    let bus = connect(
        &config,
        provenance.as_ref(),
        settings,
        DdsSettings::from_env()?,
    )?;
    bus.borrow_mut().faults = Some(dir.join(FAULTS_FILE));
    let options = RunOptions {
        pictures: settings.pictures,
        provenance,
    };
    let (e, w) = (bus.clone(), bus.clone());
    let run = Run::resume(dir, &options, move |_| {
        Ok::<_, RunError>((DdsEval(e), DdsWindow(w)))
    })?;
    // The living population again, for whoever joins this manager's topics
    // (a bag recorder, the Foxglove bridge): their fitness and parents.
    for ind in &run.engine().state().population {
        bus.borrow().publish_individual(ind);
    }
    drive(run, &bus)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_reply_limit_scales_with_the_work() {
        let s = ReplyLimit::Scaled;
        assert_eq!(s.for_work(0, 60.0), Duration::from_secs(60));
        // 100 robots x 60 s = 6000 robot-seconds: 60 s + 600 s.
        assert_eq!(s.for_work(100, 60.0), Duration::from_secs(660));
        assert_eq!(s.for_work(6, 0.5), Duration::from_millis(60_300));
        let f = ReplyLimit::Fixed(Duration::from_secs(5));
        assert_eq!(f.for_work(100, 60.0), Duration::from_secs(5));
    }
}
