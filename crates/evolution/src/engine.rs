//! The engine: its state, its two ports and a run's start (the initial
//! population, after incubation when enabled). One generation of docs/method.md
//! section 7, phase by phase, is `generation.rs`.

use config::ExperimentConfig;
use neat::{Genome, InnovationTracker};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use world::{Torus, Vec2};

use crate::incubation::incubate;
use crate::pairing::Pair;
use crate::reference::{ReferenceBodies, idle_genome};
use crate::regulation::RegulationState;
use crate::stats::{GenerationStats, dispersion, summary, zone_occupancy};
use crate::zones::{ZoneArea, place_zones_in};

/// One individual of the population.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    /// Unique id within the run.
    pub id: u64,
    /// Its CPPN.
    pub genome: Genome,
    /// Isolated fitness, computed once at birth.
    pub fitness: f64,
    /// Generation of birth (0: the initial population).
    pub birth_generation: u32,
    /// Ids of the parents (none for the initial population).
    pub parents: Option<[u64; 2]>,
    /// Generations lived.
    pub age: u32,
    /// Energy (E0 at birth; only changes when energy is enabled).
    pub energy: f64,
    /// Position on the plane, m: the spawn point of a newborn, else where
    /// the last mating window left it.
    pub position: Vec2,
    /// Yaw, rad.
    pub yaw: f64,
    /// Assigned mating zone (assigned-zone bias), if any.
    pub zone: Option<usize>,
}

/// Why a genome is evaluated: the spatial fitness at birth, or the
/// directional fitness of the incubation EA.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvalPurpose {
    /// Fitness at birth, with the configured fitness kind.
    Birth,
    /// Incubation: directional fitness.
    Incubation,
}

/// Port: isolated fitness of a batch of genomes, in order.
pub trait Evaluate {
    /// Fitness of each genome, in the order given.
    fn evaluate(
        &mut self,
        genomes: &[&Genome],
        purpose: EvalPurpose,
    ) -> Result<Vec<f64>, EngineError>;
}

/// One robot of a mating window.
#[derive(Debug, Clone, Copy)]
pub struct WindowRobot<'a> {
    /// Individual id.
    pub id: u64,
    /// Its genome.
    pub genome: &'a Genome,
    /// Where it starts, m.
    pub position: Vec2,
    /// Start yaw, rad.
    pub yaw: f64,
    /// Its assigned zone index, if any.
    pub zone: Option<usize>,
}

/// A mating window to run.
#[derive(Debug, Clone)]
pub struct WindowSpec<'a> {
    /// Generation number.
    pub generation: u32,
    /// Every live robot.
    pub robots: Vec<WindowRobot<'a>>,
    /// Zone centres during the window.
    pub zones: &'a [Vec2],
}

/// Where the robots of a window ended, in the order of the spec.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WindowOutcome {
    /// Final (x, y) of each robot, inside the world box.
    pub positions: Vec<Vec2>,
    /// Final yaw of each robot.
    pub yaws: Vec<f64>,
    /// Downsampled trajectory of each robot (may be empty).
    pub trajectories: Vec<Vec<Vec2>>,
    /// Times the physics went unstable during the window (MuJoCo's bad
    /// acceleration check); each time every robot was put back where it
    /// stood the step before, at rest.
    #[serde(default)]
    pub arena_resets: u32,
}

/// Port: run a mating window.
pub trait MatingWindow {
    /// Let the robots walk together and report where they ended.
    fn run(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError>;
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// All generations ran.
    Completed,
    /// The population after death selection fell below `population.min`.
    Extinct,
    /// The population after reproduction reached `population.max`.
    Exploded,
}

/// Why a port (an evaluation batch, a mating window) failed, by what a
/// caller does about it: a stop that was asked for ends quietly, a peer
/// that stopped answering or left is named, a peer's own error is passed
/// on, a reply that breaks the protocol or a send that failed is a fault of
/// the transport, a request this port cannot run is the user's to change.
#[derive(Debug, thiserror::Error)]
pub enum PortError {
    /// A stop was asked for (SIGINT or SIGTERM) before the port finished.
    #[error("interrupted by a signal")]
    Interrupted,
    /// No reply within the time allowed, or the peer left while waited for.
    #[error("{0}")]
    NoReply(String),
    /// The peer answered with an error of its own.
    #[error("{0}")]
    Remote(String),
    /// A reply that does not fit the request (wrong lengths, malformed).
    #[error("{0}")]
    Protocol(String),
    /// Sending the request failed.
    #[error("{0}")]
    Transport(String),
    /// What was asked cannot run on this port (its slots, its ids).
    #[error("{0}")]
    Refused(String),
    /// The simulation or evaluation in this process failed.
    #[error("{0}")]
    Simulation(String),
}

/// Errors of the engine and its ports.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// A port returned the wrong number of results.
    #[error("{port} returned {got} results for {expected} robots")]
    PortLength {
        /// Which port.
        port: &'static str,
        /// Robots asked about.
        expected: usize,
        /// Results given.
        got: usize,
    },
    /// A port failed; its kind says why.
    #[error(transparent)]
    Port(#[from] PortError),
    /// The founders cannot be placed with the initial spacing.
    #[error("{0}")]
    Placement(String),
    /// The run already ended.
    #[error("the run already ended ({0:?})")]
    Finished(Outcome),
    /// A checkpoint that does not fit the config.
    #[error("checkpoint does not match the config: {0}")]
    Checkpoint(String),
}

/// Everything the engine carries from one generation to the next; serde
/// round-trips it exactly, so a run resumed from it continues identically.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EngineState {
    /// Last finished generation (0: initial population ready).
    pub generation: u32,
    /// Live individuals.
    pub population: Vec<Individual>,
    /// Zone centres.
    pub zones: Vec<Vec2>,
    /// Innovation numbers of this run.
    pub tracker: InnovationTracker,
    /// The run's random streams, one per kind of decision.
    pub streams: Streams,
    /// Next individual id.
    pub next_id: u64,
    /// Set once the run ended.
    pub outcome: Option<Outcome>,
    /// Population regulation's state (default when it is off).
    #[serde(default)]
    pub regulation: RegulationState,
    /// `compat.reference_loop`: the next window's bodies (the population
    /// before the last death selection); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_bodies: Option<ReferenceBodies>,
}

/// The seeded random streams of a run, one per kind of random decision
/// (docs/method.md, Revisions 2026-12-16). Each is the ChaCha8 generator of the run's
/// seed on its own stream number, so a setting that only one kind reads
/// (the zone count, say) leaves every other kind's draws unchanged: the
/// common random numbers a grid of runs compares on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Streams {
    /// Initial genomes.
    pub genomes: ChaCha8Rng,
    /// Initial positions and yaws.
    pub placement: ChaCha8Rng,
    /// Zone placement, relocation and zone assignment of individuals.
    pub zones: ChaCha8Rng,
    /// Pairing order.
    pub pairing: ChaCha8Rng,
    /// Crossover and mutation of offspring.
    pub variation: ChaCha8Rng,
    /// Where and with which yaw offspring spawn.
    pub offspring: ChaCha8Rng,
    /// Death draws.
    pub death: ChaCha8Rng,
    /// The incubation EA (tournaments and its variation).
    pub incubation: ChaCha8Rng,
}

impl Streams {
    /// The streams of `seed`: stream numbers 1..=8 in the order of the
    /// fields.
    pub fn new(seed: u64) -> Self {
        let stream = |k: u64| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(k);
            rng
        };
        Self {
            genomes: stream(1),
            placement: stream(2),
            zones: stream(3),
            pairing: stream(4),
            variation: stream(5),
            offspring: stream(6),
            death: stream(7),
            incubation: stream(8),
        }
    }
}

/// Tries to place one robot of the initial population at least
/// [`config::INITIAL_SPACING`] from the others before giving up.
const PLACEMENT_TRIES: usize = 100_000;

/// One generation's result, for the records.
#[derive(Debug, Clone)]
pub struct GenerationReport {
    /// The statistics row.
    pub stats: GenerationStats,
    /// Newborns (with genomes and fitness).
    pub births: Vec<Individual>,
    /// Ids of the individuals that died.
    pub deaths: Vec<u64>,
    /// Matings: (id a, id b, distance m, zone).
    pub matings: Vec<(u64, u64, f64, Option<usize>)>,
    /// Trajectories of the window: (id, points).
    pub trajectories: Vec<(u64, Vec<Vec2>)>,
    /// Zones after relocation, and which moved.
    pub zones: Vec<Vec2>,
    /// Indices of the zones that moved this generation.
    pub moved_zones: Vec<usize>,
    /// Ids of the newborns whose isolated evaluation diverged (fitness 0).
    pub diverged: Vec<u64>,
    /// Set when the run ended with this generation.
    pub outcome: Option<Outcome>,
}

/// One incubation generation's numbers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IncubationReport {
    /// Incubation generation (1-based).
    pub generation: u32,
    /// Best directional fitness.
    pub best: f64,
    /// Mean directional fitness.
    pub mean: f64,
}

/// The spatial evolution engine.
#[derive(Debug)]
pub struct Engine {
    pub(crate) config: ExperimentConfig,
    pub(crate) torus: Torus,
    pub(crate) state: EngineState,
    /// Ids of the initial individuals whose evaluation diverged (for the
    /// generation-0 row of a new run; empty after a resume).
    initial_diverged: Vec<u64>,
    /// What drives an idle body of `compat.reference_loop`.
    pub(crate) idle_genome: Genome,
}

impl Engine {
    /// A new run: the initial population (after incubation when enabled)
    /// with its fitness. Returns the incubation reports too (empty without).
    pub fn new(
        config: ExperimentConfig,
        eval: &mut impl Evaluate,
    ) -> Result<(Self, Vec<IncubationReport>), EngineError> {
        let torus = Torus::new(config.world.width, config.world.height)
            .map_err(|e| EngineError::Checkpoint(e.to_string()))?;
        let mut streams = Streams::new(config.seed);
        let mut tracker = InnovationTracker::new();
        let n = config.population.initial;
        let zones = place_zones_in(
            &ZoneArea::of(&torus, &config.zones),
            config.zones.count,
            config.zones.min_distance,
            &mut streams.zones,
        );
        let mut genomes: Vec<Genome> = (0..n)
            .map(|_| Genome::random(&config.variation, &mut tracker, &mut streams.genomes))
            .collect();
        let mut reports = Vec::new();
        if config.incubation.enabled {
            genomes = incubate(
                &config,
                genomes,
                &mut tracker,
                &mut streams.incubation,
                eval,
                &mut reports,
            )?;
        }
        let refs: Vec<&Genome> = genomes.iter().collect();
        let mut fitness = checked(eval.evaluate(&refs, EvalPurpose::Birth)?, n, "evaluate")?;
        let diverged_at = zero_diverged(&mut fitness);
        let places = place_initial(&torus, n, &mut streams.placement)?;
        let mut population = Vec::with_capacity(n);
        for (i, ((genome, fitness), (position, yaw))) in
            genomes.into_iter().zip(fitness).zip(places).enumerate()
        {
            let zone = (!zones.is_empty()).then(|| streams.zones.random_range(0..zones.len()));
            population.push(Individual {
                id: i as u64,
                genome,
                fitness,
                birth_generation: 0,
                parents: None,
                age: 0,
                energy: config.energy.initial,
                position,
                yaw,
                zone,
            });
        }
        let initial_diverged = diverged_at.iter().map(|&i| population[i].id).collect();
        let state = EngineState {
            generation: 0,
            population,
            zones,
            tracker,
            streams,
            next_id: n as u64,
            outcome: None,
            regulation: RegulationState::default(),
            reference_bodies: None,
        };
        Ok((
            Self {
                config,
                torus,
                state,
                initial_diverged,
                idle_genome: idle_genome(),
            },
            reports,
        ))
    }

    /// Continue a run from its checkpointed state.
    pub fn from_state(config: ExperimentConfig, state: EngineState) -> Result<Self, EngineError> {
        let torus = Torus::new(config.world.width, config.world.height)
            .map_err(|e| EngineError::Checkpoint(e.to_string()))?;
        if state.zones.len() != config.zones.count {
            return Err(EngineError::Checkpoint(format!(
                "{} zones in the checkpoint, zones.count = {}",
                state.zones.len(),
                config.zones.count
            )));
        }
        Ok(Self {
            config,
            torus,
            state,
            initial_diverged: Vec::new(),
            idle_genome: idle_genome(),
        })
    }

    /// Ids of the initial individuals whose isolated evaluation diverged
    /// (scored 0); empty for a resumed run.
    pub fn initial_diverged(&self) -> &[u64] {
        &self.initial_diverged
    }

    /// The state to checkpoint.
    pub fn state(&self) -> &EngineState {
        &self.state
    }

    /// The config of the run.
    pub fn config(&self) -> &ExperimentConfig {
        &self.config
    }

    /// Statistics of the current population, as a generation-0 row.
    pub fn initial_stats(&self) -> GenerationStats {
        let positions: Vec<Vec2> = self.state.population.iter().map(|i| i.position).collect();
        let mut stats = self.stats(0, 0, 0, &[], &positions);
        stats.diverged = self.initial_diverged.len();
        stats
    }

    /// Set once the run ended.
    pub fn outcome(&self) -> Option<Outcome> {
        self.state.outcome
    }

    pub(crate) fn stats(
        &self,
        generation: u32,
        births: usize,
        deaths: usize,
        pairs: &[Pair],
        window_end: &[Vec2],
    ) -> GenerationStats {
        let pop = &self.state.population;
        let fitness: Vec<f64> = pop
            .iter()
            .map(|i| i.fitness)
            .filter(|f| f.is_finite())
            .collect();
        let (fitness_min, fitness_mean, fitness_max, fitness_std) = summary(&fitness);
        let (energy_min, energy_mean, energy_max) = if self.config.energy.enabled {
            let e: Vec<f64> = pop.iter().map(|i| i.energy).collect();
            let (min, mean, max, _) = summary(&e);
            (min, mean, max)
        } else {
            (f64::NAN, f64::NAN, f64::NAN)
        };
        let positions: Vec<Vec2> = pop.iter().map(|i| i.position).collect();
        GenerationStats {
            generation,
            population: pop.len(),
            births,
            deaths,
            matings: pairs.len(),
            mean_pair_distance: if pairs.is_empty() {
                f64::NAN
            } else {
                pairs.iter().map(|p| p.distance).sum::<f64>() / pairs.len() as f64
            },
            fitness_min,
            fitness_mean,
            fitness_max,
            fitness_std,
            energy_mean,
            energy_min,
            energy_max,
            dispersion: dispersion(&self.torus, &positions),
            zone_occupancy: zone_occupancy(
                &self.torus,
                window_end,
                &self.state.zones,
                self.config.zones.radius,
            ),
            diverged: 0,
            arena_resets: 0,
        }
    }
}

/// Sets every non-finite fitness (a diverged isolated evaluation) to 0 and
/// returns the indices it changed (docs/method.md, Revisions 2026-12-16).
pub(crate) fn zero_diverged(fitness: &mut [f64]) -> Vec<usize> {
    let mut changed = Vec::new();
    for (i, f) in fitness.iter_mut().enumerate() {
        if !f.is_finite() {
            *f = 0.0;
            changed.push(i);
        }
    }
    changed
}

/// Positions and yaws of the initial population: uniform on the torus,
/// each at least [`config::INITIAL_SPACING`] (periodic distance) from those
/// placed before it. Config validation keeps the discs to a third of the
/// world, where this finds room in a few tries; the bound only turns a
/// world that cannot hold them into an error instead of a hang.
fn place_initial(
    torus: &Torus,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<(Vec2, f64)>, EngineError> {
    let mut placed: Vec<(Vec2, f64)> = Vec::with_capacity(n);
    for i in 0..n {
        let mut found = None;
        for _ in 0..PLACEMENT_TRIES {
            let p = [
                rng.random_range(0.0..torus.width()),
                rng.random_range(0.0..torus.height()),
            ];
            if placed
                .iter()
                .all(|(q, _)| torus.distance(p, *q) >= config::INITIAL_SPACING)
            {
                found = Some(p);
                break;
            }
        }
        let p = found.ok_or_else(|| {
            EngineError::Placement(format!(
                "could not place robot {i} of {n} at least {} m from the others in a {} m x {} m world",
                config::INITIAL_SPACING,
                torus.width(),
                torus.height()
            ))
        })?;
        let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        placed.push((p, yaw));
    }
    Ok(placed)
}

pub(crate) fn checked(
    v: Vec<f64>,
    expected: usize,
    port: &'static str,
) -> Result<Vec<f64>, EngineError> {
    if v.len() == expected {
        Ok(v)
    } else {
        Err(EngineError::PortLength {
            port,
            expected,
            got: v.len(),
        })
    }
}
