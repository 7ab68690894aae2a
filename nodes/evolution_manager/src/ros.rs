//! The DDS side of the manager: the engine's ports over topics, and the
//! publication of generation statistics, matings and genomes.

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::path::Path;
use std::rc::Rc;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use config::ExperimentConfig;
use evolution::{
    EngineError, EvalPurpose, Evaluate, GenerationReport, Individual, MatingWindow, WindowOutcome,
    WindowSpec,
};
use msgs::node::{publisher, spin, subscription};
use msgs::{
    ControllersReady, EvalRequest, EvalResult, GenerationStatsMsg, GenomeMsg, MatingEvent, Roster,
    StringMsg, WindowEnd, WindowStart, topics,
};
use neat::Genome;
use record::Summary;
use ros2_client::dds::{Context, Node, Publisher, Subscription};
use ros2_client::{NodeName, NodeOptions, ParameterValue};
use runner::{Run, RunError, RunOptions};

pub use msgs::DdsSettings;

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

/// Samples the manager dropped because they did not deserialize, per
/// topic (well-formed ones of other requests or windows are ignored, as
/// transient local redelivers old ones); logged at most once a second, the
/// totals with every generation.
#[derive(Debug)]
struct BadSamples {
    counts: std::collections::BTreeMap<&'static str, u64>,
    log: msgs::RateLimit,
}

impl Default for BadSamples {
    fn default() -> Self {
        Self {
            counts: Default::default(),
            log: msgs::RateLimit::new(Duration::from_secs(1)),
        }
    }
}

impl BadSamples {
    fn count(&mut self, topic: &'static str, why: &dyn std::fmt::Debug) {
        let n = self.counts.entry(topic).or_default();
        *n += 1;
        let n = *n;
        if let Some(held_back) = self.log.allow(Instant::now()) {
            tracing::warn!(topic, dropped = n, held_back, error = ?why, "bad sample dropped");
        }
    }

    fn total(&self) -> u64 {
        self.counts.values().sum()
    }
}

/// How long a starting manager looks for another one on its domain.
const CLASH_WAIT: Duration = Duration::from_millis(1000);

/// Fails when another evolution manager runs on this DDS domain (a
/// publisher of `/evolution/roster` is discovered within `wait`, before
/// this one creates any endpoint): two managers would drive one physics
/// node with two runs' windows. (`spatial-ee replay` of a bag publishes
/// rosters too: replay into another domain.)
fn refuse_a_second_manager(context: &Context, wait: Duration, domain: u16) -> anyhow::Result<()> {
    let rosters = format!("rt{}", topics::roster().ros_name());
    let t0 = Instant::now();
    loop {
        if context
            .domain_participant()
            .discovered_writers()
            .iter()
            .any(|w| w.publication_topic_data.topic_name == rosters)
        {
            anyhow::bail!(
                "another evolution manager already runs on ROS_DOMAIN_ID={domain} (a publisher of \
                 {} was discovered): refusing to start a second one, which would drive its physics \
                 node too; stop it or choose another ROS_DOMAIN_ID",
                topics::roster().ros_name()
            );
        }
        if t0.elapsed() >= wait {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Per window with late or malformed commands, one JSON line in the run's
/// folder: generation, window_seq, timeouts, dropped, bad_samples (the
/// manager's so far).
pub const FAULTS_FILE: &str = "faults.jsonl";

/// Poll interval of the reply loops.
const POLL: Duration = Duration::from_micros(200);
/// How often a reply loop checks that the physics node is still matched.
const LIVENESS_EVERY: Duration = Duration::from_secs(1);

/// Every endpoint of the manager: the engine's two ports over DDS.
pub struct Bus {
    node: Node,
    roster: Publisher<Roster>,
    window_start: Publisher<WindowStart>,
    eval_request: Publisher<EvalRequest>,
    genomes: Publisher<GenomeMsg>,
    matings: Publisher<MatingEvent>,
    generation: Publisher<GenerationStatsMsg>,
    /// `/evolution/config`: the run's config, sent once at start and kept
    /// (transient local) for late joiners such as a bag recorder.
    _config: Publisher<StringMsg>,
    ready: Subscription<ControllersReady>,
    window_end: Subscription<WindowEnd>,
    eval_result: Subscription<EvalResult>,
    settings: Settings,
    reply_limit: ReplyLimit,
    window_s: f64,
    eval_s: f64,
    /// The config's external slots: no controller process answers for
    /// them, so the window does not wait for their ControllersReady (the
    /// physics node waits for their own endpoints instead).
    external: Vec<usize>,
    /// Unique per manager process, so window sequence numbers of a resumed
    /// run never repeat ones a long-lived physics node already ran.
    nonce: u64,
    next_request: u64,
    next_window: u64,
    /// Samples dropped because they did not deserialize, per topic.
    bad: BadSamples,
    /// `OUT/faults.jsonl`, once the run's folder is known.
    faults: Option<std::path::PathBuf>,
    /// Last: fields drop in order, and the endpoints must go before the
    /// DDS participant they live in.
    _context: Context,
}

/// The manager's parameters report the run's config, fixed at start: a set
/// over the parameter services to another value is refused with the reason
/// (ros2-client checks the standard `use_sim_time` itself).
fn read_only(
    fixed: &[(String, ParameterValue)],
    name: &str,
    value: &ParameterValue,
) -> Result<(), String> {
    if fixed.iter().any(|(n, v)| n == name && v == value) {
        return Ok(());
    }
    Err(format!(
        "parameter '{name}' is read-only: it reports the run's config, fixed when the run \
         started (records in its output folder)"
    ))
}

fn port(e: impl std::fmt::Display) -> EngineError {
    EngineError::Port(e.to_string())
}

impl Bus {
    /// Join DDS (`dds`: domain, localhost-only) with the manager node and
    /// its endpoints.
    pub fn new(
        config: &ExperimentConfig,
        settings: &Settings,
        dds: DdsSettings,
    ) -> anyhow::Result<Self> {
        let context = msgs::make_context(dds)?;
        refuse_a_second_manager(&context, CLASH_WAIT, dds.domain_id)?;
        let params = vec![
            ("seed", ParameterValue::Integer(config.seed as i64)),
            (
                "generations",
                ParameterValue::Integer(config.generations as i64),
            ),
            (
                "population",
                ParameterValue::Integer(config.population.initial as i64),
            ),
            (
                "processes",
                ParameterValue::Integer(settings.processes as i64),
            ),
            ("experiment", ParameterValue::String(config.name.clone())),
        ];
        let fixed: Vec<(String, ParameterValue)> = params
            .iter()
            .map(|(n, v)| ((*n).to_owned(), v.clone()))
            .collect();
        let options = params
            .into_iter()
            .fold(NodeOptions::new().enable_rosout(true), |o, (n, v)| {
                o.declare_parameter(n, v)
            })
            .parameter_validator(Box::new(move |name, value| read_only(&fixed, name, value)));
        let mut node = context
            .new_node(
                NodeName::new("/", "evolution_manager").context("node name")?,
                options,
            )
            .map_err(|e| anyhow::anyhow!("creating the evolution_manager node: {e:?}"))?;
        let q = topics::evolution_qos();
        let run_config = publisher(&mut node, &topics::run_config(), &q)?;
        run_config
            .publish(StringMsg {
                data: config::to_yaml(config),
            })
            .map_err(|e| anyhow::anyhow!("publishing /evolution/config: {e:?}"))?;
        let bus = Self {
            roster: publisher(&mut node, &topics::roster(), &q)?,
            window_start: publisher(&mut node, &topics::window_start(), &q)?,
            eval_request: publisher(&mut node, &topics::eval_request(), &q)?,
            genomes: publisher(&mut node, &topics::genomes(), &q)?,
            matings: publisher(&mut node, &topics::matings(), &q)?,
            generation: publisher(&mut node, &topics::generation(), &q)?,
            _config: run_config,
            ready: subscription(&mut node, &topics::controllers_ready(), &q)?,
            window_end: subscription(&mut node, &topics::window_end(), &q)?,
            eval_result: subscription(&mut node, &topics::eval_result(), &q)?,
            settings: settings.clone(),
            reply_limit: settings
                .reply_timeout
                .map_or(ReplyLimit::Scaled, ReplyLimit::Fixed),
            window_s: config.window.duration_s,
            eval_s: config.evaluation.duration_s,
            external: config.slots.external.clone(),
            nonce: (std::process::id() as u64) << 32
                ^ std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_secs() & 0xffff_ffff),
            next_request: 0,
            next_window: 0,
            bad: BadSamples::default(),
            faults: None,
            _context: context,
            node,
        };
        Ok(bus)
    }

    /// Wait until the physics node's endpoints matched ours.
    pub fn wait_for_physics(&self) -> anyhow::Result<()> {
        let deadline = Instant::now() + self.settings.physics_timeout;
        loop {
            let matched = self.eval_request.get_subscription_count(&self.node) > 0
                && self.eval_result.get_publisher_count(&self.node) > 0
                && self.window_end.get_publisher_count(&self.node) > 0;
            if matched {
                return Ok(());
            }
            anyhow::ensure!(
                Instant::now() < deadline,
                "no physics_node answered within {:?} (is it running, on the same ROS_DOMAIN_ID?)",
                self.settings.physics_timeout
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn evaluate(
        &mut self,
        genomes: &[&Genome],
        purpose: EvalPurpose,
    ) -> Result<Vec<f64>, EngineError> {
        self.next_request += 1;
        let request_id = self.nonce.wrapping_add(self.next_request);
        let request = EvalRequest {
            request_id,
            purpose: match purpose {
                EvalPurpose::Birth => EvalRequest::PURPOSE_BIRTH,
                EvalPurpose::Incubation => EvalRequest::PURPOSE_INCUBATION,
            },
            genomes: genomes.iter().map(|g| g.to_json()).collect(),
        };
        self.eval_request
            .publish(request)
            .map_err(|e| port(format!("publishing an EvalRequest: {e:?}")))?;
        let limit = self.reply_limit.for_work(genomes.len(), self.eval_s);
        let t0 = Instant::now();
        let mut checked = t0;
        loop {
            match self.eval_result.take() {
                Ok(Some((r, _))) if r.request_id == request_id => {
                    if !r.error.is_empty() {
                        return Err(port(format!(
                            "physics_node could not evaluate: {}",
                            r.error
                        )));
                    }
                    return Ok(r.fitness);
                }
                Ok(Some(_)) => {}
                Ok(None) => std::thread::sleep(POLL),
                Err(e) => self.bad.count("/evolution/eval_result", &e),
            }
            self.check_reply_wait(
                t0,
                &mut checked,
                limit,
                || self.eval_result.get_publisher_count(&self.node),
                &format!("the EvalResult of {} genomes", genomes.len()),
            )?;
        }
    }

    /// A mating window run by the physics node with the controller nodes.
    pub fn window(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError> {
        self.next_window += 1;
        let window_seq = self.nonce.wrapping_add(self.next_window);
        let n = spec.robots.len();
        let roster = Roster {
            generation: spec.generation,
            window_seq,
            duration_s: self.window_s,
            ids: spec.robots.iter().map(|r| r.id).collect(),
            genomes: spec.robots.iter().map(|r| r.genome.to_json()).collect(),
            x: spec.robots.iter().map(|r| r.position[0]).collect(),
            y: spec.robots.iter().map(|r| r.position[1]).collect(),
            yaw: spec.robots.iter().map(|r| r.yaw).collect(),
            zone: spec
                .robots
                .iter()
                .map(|r| r.zone.map_or(-1, |z| z as i32))
                .collect(),
            zones_x: spec.zones.iter().map(|z| z[0]).collect(),
            zones_y: spec.zones.iter().map(|z| z[1]).collect(),
        };
        self.roster
            .publish(roster)
            .map_err(|e| port(format!("publishing the Roster: {e:?}")))?;

        // Every slot needs a ready controller (or the timeout passes);
        // external slots have none.
        let mut ready: BTreeSet<u32> = (0..n)
            .filter(|k| self.external.contains(k))
            .map(|k| k as u32)
            .collect();
        let deadline = Instant::now() + self.settings.ready_timeout;
        while ready.len() < n {
            match self.ready.take() {
                Ok(Some((r, _))) if r.window_seq == window_seq => {
                    ready.extend(r.slots.iter().filter(|&&k| (k as usize) < n))
                }
                Ok(Some(_)) => {}
                Ok(None) => std::thread::sleep(POLL),
                Err(e) => self.bad.count("/evolution/controllers_ready", &e),
            }
            if Instant::now() > deadline {
                let missing: Vec<usize> =
                    (0..n).filter(|k| !ready.contains(&(*k as u32))).collect();
                tracing::warn!(
                    generation = spec.generation,
                    ?missing,
                    "starting the window without these slots' controllers"
                );
                break;
            }
        }
        self.window_start
            .publish(WindowStart { window_seq })
            .map_err(|e| port(format!("publishing WindowStart: {e:?}")))?;
        let limit = self.reply_limit.for_work(n, self.window_s);
        let t0 = Instant::now();
        let mut checked = t0;
        let end = loop {
            match self.window_end.take() {
                Ok(Some((e, _))) if e.window_seq == window_seq => break e,
                Ok(Some(_)) => {}
                Ok(None) => std::thread::sleep(POLL),
                Err(e) => self.bad.count("/evolution/window_end", &e),
            }
            self.check_reply_wait(
                t0,
                &mut checked,
                limit,
                || self.window_end.get_publisher_count(&self.node),
                &format!(
                    "the WindowEnd of generation {} ({n} robots)",
                    spec.generation
                ),
            )?;
        };
        if !end.error.is_empty() {
            return Err(port(format!("physics_node: window failed: {}", end.error)));
        }
        if end.timeouts > 0 || end.dropped > 0 {
            tracing::warn!(
                generation = spec.generation,
                timeouts = end.timeouts,
                dropped = end.dropped,
                "window had late or malformed commands"
            );
            self.record_faults(spec.generation, &end);
        }
        outcome(&end, n)
    }

    /// Appends a window's fault counts to `OUT/faults.jsonl` (beside the
    /// run records, not one of them: the records of a run with faults
    /// equal those of one without wherever the faults changed nothing, as
    /// dropped junk does). A write failure is logged, not fatal.
    fn record_faults(&self, generation: u32, end: &WindowEnd) {
        let Some(path) = &self.faults else { return };
        let line = serde_json::json!({
            "generation": generation,
            "window_seq": end.window_seq,
            "timeouts": end.timeouts,
            "dropped": end.dropped,
            "bad_samples": self.bad.total(),
        });
        let written = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .and_then(|mut f| {
                use std::io::Write as _;
                writeln!(f, "{line}")
            });
        if let Err(e) = written {
            tracing::warn!(file = %path.display(), error = %e, "could not append the fault counts");
        }
    }

    /// Fails a reply wait that began at `t0` once `limit` has passed, or
    /// (looked at every [`LIVENESS_EVERY`]) once the physics node's
    /// publisher of the reply is gone (`publishers` matched: 0), e.g. when
    /// its process died.
    fn check_reply_wait(
        &self,
        t0: Instant,
        checked: &mut Instant,
        limit: Duration,
        publishers: impl Fn() -> usize,
        what: &str,
    ) -> Result<(), EngineError> {
        let now = Instant::now();
        if now.duration_since(t0) > limit {
            return Err(port(format!(
                "no reply from physics_node within {limit:?} ({what}; --reply-timeout-s sets the limit)"
            )));
        }
        if now.duration_since(*checked) >= LIVENESS_EVERY {
            *checked = now;
            if publishers() == 0 {
                return Err(port(format!(
                    "physics_node left while the manager waited for {what} (its endpoints are gone)"
                )));
            }
        }
        Ok(())
    }

    fn publish_individual(&self, ind: &Individual) {
        let msg = GenomeMsg {
            id: ind.id,
            parents: ind.parents.map_or_else(Vec::new, |p| p.to_vec()),
            birth_generation: ind.birth_generation,
            fitness: ind.fitness,
            genome: ind.genome.to_json(),
        };
        if let Err(e) = self.genomes.publish(msg) {
            tracing::warn!(error = ?e, "publishing a Genome");
        }
    }

    fn publish_report(&self, report: &GenerationReport) {
        for ind in &report.births {
            self.publish_individual(ind);
        }
        for &(a, b, distance, zone) in &report.matings {
            let m = MatingEvent {
                generation: report.stats.generation,
                a,
                b,
                distance,
                zone: zone.map_or(-1, |z| z as i32),
            };
            if let Err(e) = self.matings.publish(m) {
                tracing::warn!(error = ?e, "publishing a MatingEvent");
            }
        }
        let s = &report.stats;
        let msg = GenerationStatsMsg {
            generation: s.generation,
            population: s.population as u64,
            births: s.births as u64,
            deaths: s.deaths as u64,
            matings: s.matings as u64,
            mean_pair_distance: s.mean_pair_distance,
            fitness_min: s.fitness_min,
            fitness_mean: s.fitness_mean,
            fitness_max: s.fitness_max,
            fitness_std: s.fitness_std,
            energy_mean: s.energy_mean,
            dispersion: s.dispersion,
            zone_occupancy: s.zone_occupancy,
            diverged: u32::try_from(s.diverged).unwrap_or(u32::MAX),
            arena_resets: u32::try_from(s.arena_resets).unwrap_or(u32::MAX),
            outcome: report
                .outcome
                .map_or(String::new(), |o| format!("{o:?}").to_lowercase()),
        };
        if let Err(e) = self.generation.publish(msg) {
            tracing::warn!(error = ?e, "publishing GenerationStats");
        }
    }
}

/// A WindowEnd back into the engine's outcome (checking its shape).
fn outcome(end: &WindowEnd, n: usize) -> Result<WindowOutcome, EngineError> {
    let total: usize = end.trajectory_lengths.iter().map(|&l| l as usize).sum();
    if end.x.len() != n
        || end.y.len() != n
        || end.yaw.len() != n
        || (end.trajectory_lengths.len() != n && !end.trajectory_lengths.is_empty())
        || end.trajectory_x.len() != total
        || end.trajectory_y.len() != total
    {
        return Err(port(format!("malformed WindowEnd for {n} slots")));
    }
    let mut trajectories = Vec::with_capacity(n);
    let mut at = 0;
    for k in 0..n {
        let len = end.trajectory_lengths.get(k).copied().unwrap_or(0) as usize;
        trajectories.push(
            (at..at + len)
                .map(|i| [end.trajectory_x[i], end.trajectory_y[i]])
                .collect(),
        );
        at += len;
    }
    Ok(WindowOutcome {
        positions: end.x.iter().zip(&end.y).map(|(&x, &y)| [x, y]).collect(),
        yaws: end.yaw.clone(),
        trajectories,
        arena_resets: end.arena_resets,
    })
}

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
        bus.borrow().publish_report(&report);
        let s = &report.stats;
        let bad_samples = bus.borrow().bad.total();
        tracing::info!(
            generation = s.generation,
            planned,
            bad_samples,
            population = s.population,
            births = s.births,
            deaths = s.deaths,
            matings = s.matings,
            fitness_best = s.fitness_max,
            "generation done"
        );
    }
    Ok(run.finish()?)
}

impl Bus {
    /// Run the node's spinner (parameter services, graph) on a thread.
    pub fn spin(&mut self) -> anyhow::Result<()> {
        spin(&mut self.node)?;
        Ok(())
    }
}

/// The manager's bus on DDS (`dds`), spinning, once the physics node is
/// there.
fn connect(
    config: &ExperimentConfig,
    settings: &Settings,
    dds: DdsSettings,
) -> anyhow::Result<Rc<RefCell<Bus>>> {
    let bus = Rc::new(RefCell::new(Bus::new(config, settings, dds)?));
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
    let bus = connect(&config, settings, dds)?;
    bus.borrow_mut().faults = Some(out.join(FAULTS_FILE));
    tracing::info!(out = %out.display(), seed = config.seed, "physics_node found; starting the run");
    let options = RunOptions {
        pictures: settings.pictures,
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
    let bus = connect(&config, settings, DdsSettings::from_env()?)?;
    bus.borrow_mut().faults = Some(dir.join(FAULTS_FILE));
    let options = RunOptions {
        pictures: settings.pictures,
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

    #[test]
    fn window_end_unflattens_trajectories() {
        let end = WindowEnd {
            x: vec![1.0, 2.0],
            y: vec![3.0, 4.0],
            yaw: vec![0.1, 0.2],
            trajectory_lengths: vec![2, 1],
            trajectory_x: vec![1.0, 1.5, 2.0],
            trajectory_y: vec![3.0, 3.5, 4.0],
            ..WindowEnd::default()
        };
        let o = outcome(&end, 2).expect("valid");
        assert_eq!(o.positions, vec![[1.0, 3.0], [2.0, 4.0]]);
        assert_eq!(
            o.trajectories,
            vec![vec![[1.0, 3.0], [1.5, 3.5]], vec![[2.0, 4.0]]]
        );
        assert!(outcome(&end, 3).is_err());
        let bad = WindowEnd {
            trajectory_x: vec![1.0],
            ..end
        };
        assert!(outcome(&bad, 2).is_err());
    }
}
