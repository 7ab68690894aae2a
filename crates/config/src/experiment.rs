//! The typed configuration tree. Units: metres, seconds, radians.

use serde::{Deserialize, Serialize};

pub use controller::{DirectionFrame, GaitConfig, SubstrateConfig};
pub use evaluation::{EvalConfig, FitnessKind};
pub use neat::VariationConfig;

use crate::load::ConfigError;

/// One experiment: everything a run needs besides the seed override.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentConfig {
    /// Free-form name, copied into the records.
    pub name: String,
    /// Seed of every random choice of the run (ChaCha8 streams).
    pub seed: u64,
    /// Generations G of the spatial loop.
    pub generations: u32,
    /// Threads for the isolated evaluations; 0 = every core.
    pub threads: usize,
    /// The periodic world.
    pub world: WorldConfig,
    /// Population sizes and the termination bounds.
    pub population: PopulationConfig,
    /// Isolated fitness evaluation at birth (SPEC section 6).
    pub evaluation: EvalConfig,
    /// The HyperNEAT substrate of every controller (SPEC section 4).
    pub substrate: SubstrateConfig,
    /// NEAT variation of offspring (SPEC section 3).
    pub variation: VariationConfig,
    /// The shared mating window (SPEC section 7.2 and 5).
    pub window: WindowConfig,
    /// Parent selection (SPEC section 7.3).
    pub pairing: PairingConfig,
    /// Mating zones (SPEC section 7.3).
    pub zones: ZonesConfig,
    /// Reproduction (SPEC section 7.4).
    pub reproduction: ReproductionConfig,
    /// Energy bookkeeping (SPEC section 7.5).
    pub energy: EnergyConfig,
    /// Death selection (SPEC section 7.6).
    pub death: DeathConfig,
    /// Population regulation beyond the paper (all off by default).
    pub regulation: RegulationConfig,
    /// Optional panmictic incubation before the spatial loop.
    pub incubation: IncubationConfig,
    /// What the run writes besides the mandatory records.
    pub records: RecordsConfig,
    /// Arena slots driven by something other than their genome: an
    /// external ROS 2 node or the open-loop gait. Left out of the resolved
    /// config when unused, so the records of runs without it are as before.
    #[serde(skip_serializing_if = "SlotsConfig::is_unused")]
    pub slots: SlotsConfig,
    /// Reproductions of other implementations' choices, for ablations;
    /// never the method. Left out of the resolved config when unused.
    #[serde(skip_serializing_if = "CompatConfig::is_unused")]
    pub compat: CompatConfig,
}

/// Opt-in reproductions of the authors' published implementation, to find
/// out which of its differences from the method move an outcome
/// (docs/reproduction.md). Off by default; not the method.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CompatConfig {
    /// The authors' generation order: the mating window's arena holds one
    /// body per individual of the previous generation before its death
    /// selection (survivors, then newborns, at their positions); survivor
    /// k drives body k (its place in the list, not its own body), bodies
    /// past the survivors stand idle (every joint held at 0 rad); pairing
    /// reads body k's end position for survivor k, while the position an
    /// individual carries on (and its offspring spawn near) is its own
    /// body's.
    pub reference_loop: bool,
}

impl CompatConfig {
    /// Whether every setting is at its default (nothing to record).
    pub fn is_unused(&self) -> bool {
        *self == Self::default()
    }
}

/// Arena slots whose robot is not driven by its genome's controller.
///
/// A slot is an index into a window's roster (msgs/README.md): slot k of
/// every window, whoever sits there. As robots die and are born the
/// individual in slot k changes from window to window; it lives, mates,
/// ages and dies under the same rules as every other robot (its genome is
/// carried and inherited as usual), only its body in the mating window is
/// driven from elsewhere. A window with k robots or fewer has no slot k:
/// then nothing is driven there. `events.jsonl` names, per generation, the
/// individual each such slot held (kind `slot_drivers`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlotsConfig {
    /// Slots driven by a ROS 2 node outside the ecosystem over their own
    /// topics (`launch_scripts/ecosystem.sh --external-slot K`); only the
    /// ecosystem driver can run them (`spatial-ee run` refuses).
    pub external: Vec<usize>,
    /// Slots that run `gait` (open loop, from simulation time alone), in
    /// both drivers.
    pub open_loop: Vec<usize>,
    /// The open-loop gait of `open_loop` slots.
    pub gait: GaitConfig,
}

impl SlotsConfig {
    /// Whether every setting is at its default (nothing to record).
    pub fn is_unused(&self) -> bool {
        *self == Self::default()
    }

    /// What drives slot `k`: `Some("external")`, `Some("open_loop")` or
    /// `None` (its genome's controller).
    pub fn driver(&self, k: usize) -> Option<&'static str> {
        if self.external.contains(&k) {
            Some("external")
        } else if self.open_loop.contains(&k) {
            Some("open_loop")
        } else {
            None
        }
    }

    /// Whether slot `k` is driven from outside the ecosystem.
    pub fn is_external(&self, k: usize) -> bool {
        self.external.contains(&k)
    }

    /// Whether slot `k` runs the open-loop gait.
    pub fn is_open_loop(&self, k: usize) -> bool {
        self.open_loop.contains(&k)
    }
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        let window = WindowConfig::default();
        Self {
            name: "spatial".into(),
            seed: 1,
            generations: 100,
            threads: 0,
            world: WorldConfig::default(),
            population: PopulationConfig::default(),
            // SPEC section 6: as long as the mating window by default (the
            // loader does the same for a config that sets only the window).
            evaluation: EvalConfig {
                duration_s: window.duration_s,
                ..EvalConfig::default()
            },
            substrate: SubstrateConfig::default(),
            variation: VariationConfig::default(),
            window,
            pairing: PairingConfig::default(),
            zones: ZonesConfig::default(),
            reproduction: ReproductionConfig::default(),
            energy: EnergyConfig::default(),
            death: DeathConfig::default(),
            regulation: RegulationConfig::default(),
            incubation: IncubationConfig::default(),
            records: RecordsConfig::default(),
            slots: SlotsConfig::default(),
            compat: CompatConfig::default(),
        }
    }
}

/// The periodic plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldConfig {
    /// Width W along x, m.
    pub width: f64,
    /// Height H along y, m.
    pub height: f64,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            width: 25.0,
            height: 25.0,
        }
    }
}

/// Population sizes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PopulationConfig {
    /// Robots at generation 0; also the N that fitness and age death keep
    /// (unless `death.keep` says otherwise).
    pub initial: usize,
    /// Extinction (SPEC 7.7): the run stops when fewer than this many
    /// robots live after death selection (default 1: an empty population).
    pub min: usize,
    /// Explosion (SPEC 7.7): the run stops when the population after
    /// reproduction (parents plus offspring, before death selection)
    /// reaches this many robots (N >= max; default 100).
    pub max: usize,
}

impl Default for PopulationConfig {
    fn default() -> Self {
        Self {
            initial: 30,
            min: 1,
            max: 100,
        }
    }
}

/// The direction inputs during the mating window (SPEC section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bias {
    /// Toward the nearest other robot.
    NearestNeighbor,
    /// Toward the nearest mating-zone centre.
    NearestZone,
    /// Toward the zone assigned to the individual.
    AssignedZone,
    /// (0, 0).
    None,
}

/// The shared mating window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindowConfig {
    /// Length of the window, s.
    pub duration_s: f64,
    /// Movement bias given on the 2 direction inputs.
    pub bias: Bias,
    /// Frame of the direction vector: `world` (default, SPEC section 5) or
    /// `heading` (the robot's own frame).
    pub frame: DirectionFrame,
    /// Controllers step every `decimation` physics steps (targets held).
    pub decimation: u32,
    /// Physics steps between sensing and actuation: 0 (a command computed
    /// from the state at step t drives step t) or 1 (it drives from step
    /// t + 1 on; step t still runs on the previous command). The
    /// sensing-to-actuation latency every real robot has; it also holds in
    /// the isolated evaluations, so fitness measures the same robot.
    pub actuation_delay_steps: u32,
    /// Trajectory samples recorded every this many seconds.
    pub trajectory_interval_s: f64,
}

impl Default for WindowConfig {
    fn default() -> Self {
        Self {
            duration_s: 60.0,
            bias: Bias::None,
            frame: DirectionFrame::World,
            decimation: 1,
            actuation_delay_steps: 0,
            trajectory_interval_s: 1.0,
        }
    }
}

/// Parent selection method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PairingMethod {
    /// Nearest unpaired neighbour within the pairing radius.
    Proximity,
    /// Shuffle and pair sequentially (spatially neutral control).
    Random,
    /// Only robots inside a zone may mate; proximity pairing per zone.
    Zones,
}

/// Parent selection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PairingConfig {
    /// How pairs form.
    pub method: PairingMethod,
    /// Pairing radius r_pair, m (proximity and zones).
    pub radius: f64,
}

impl Default for PairingConfig {
    fn default() -> Self {
        Self {
            method: PairingMethod::Proximity,
            radius: 10.0,
        }
    }
}

/// When zones move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Relocation {
    /// Never.
    Static,
    /// Every zone moves to a uniform random position every `interval`
    /// generations.
    Interval,
    /// A zone moves right after a mating happened inside it: every pair of
    /// the generation inside it mates first, then it moves (the default).
    Event,
}

/// Mating zones.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ZonesConfig {
    /// Number of zones (0: no zones).
    pub count: usize,
    /// Zone radius r_zone, m.
    pub radius: f64,
    /// Least periodic distance between two zone centres, m.
    pub min_distance: f64,
    /// Relocation rule.
    pub relocation: Relocation,
    /// Generations between relocations (`interval` only).
    pub interval: u32,
}

impl Default for ZonesConfig {
    fn default() -> Self {
        Self {
            count: 0,
            radius: 2.0,
            min_distance: 4.0,
            relocation: Relocation::Event,
            interval: 10,
        }
    }
}

/// Reproduction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReproductionConfig {
    /// Offspring of each pair.
    pub offspring_per_pair: usize,
    /// Offspring spawn uniformly within this distance of a parent, m.
    pub spawn_radius: f64,
}

impl Default for ReproductionConfig {
    fn default() -> Self {
        Self {
            offspring_per_pair: 2,
            spawn_radius: 3.0,
        }
    }
}

/// Energy: E(t+1) = E(t) - depletion - mating_cost * matings(t).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnergyConfig {
    /// Whether energy is tracked (required by `death.method: energy`).
    pub enabled: bool,
    /// Energy E0 of a newborn.
    pub initial: f64,
    /// Paid by every robot each generation.
    pub depletion: f64,
    /// Paid by each parent per mating; a negative value restores energy.
    pub mating_cost: f64,
}

impl Default for EnergyConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            initial: 100.0,
            depletion: 5.0,
            mating_cost: 25.0,
        }
    }
}

/// Death selection method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeathMethod {
    /// Keep the best `population.initial` by fitness.
    Fitness,
    /// Keep the youngest `population.initial`.
    Age,
    /// P(death) = min(age / age_max, 1).
    ProbabilisticAge,
    /// Die when E <= 0.
    Energy,
    /// P(death) = p_base + p_max (1 - exp(-rho / rho_c)).
    Density,
    /// Parents that reproduced are removed.
    ParentsDie,
}

/// Density-dependent death parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DensityConfig {
    /// Kernel width sigma of rho_i = sum_j exp(-d_ij^2 / (2 sigma^2)), m.
    pub sigma: f64,
    /// Baseline death probability.
    pub p_base: f64,
    /// Extra death probability at high density.
    pub p_max: f64,
    /// Critical density rho_c.
    pub rho_c: f64,
}

impl Default for DensityConfig {
    fn default() -> Self {
        Self {
            sigma: 3.0,
            p_base: 0.01,
            p_max: 0.1,
            rho_c: 5.0,
        }
    }
}

/// Death selection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeathConfig {
    /// The rule.
    pub method: DeathMethod,
    /// age_max of probabilistic age death, generations.
    pub age_max: f64,
    /// Density death parameters.
    pub density: DensityConfig,
    /// How many fitness and age death keep; absent: `population.initial`.
    /// (Set it to hold plain truncation at another size than the start,
    /// e.g. at the size a regulation operator settles at.) Left out of the
    /// resolved config when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub keep: Option<usize>,
}

impl DeathConfig {
    /// How many fitness and age death keep out of a population that
    /// started with `initial`.
    pub fn kept(&self, initial: usize) -> usize {
        self.keep.unwrap_or(initial)
    }
}

impl Default for DeathConfig {
    fn default() -> Self {
        Self {
            method: DeathMethod::Fitness,
            age_max: 10.0,
            density: DensityConfig::default(),
            keep: None,
        }
    }
}

/// Population regulation: operators beyond the paper that aim to keep a
/// spatial, embodied population stable while fitness rises
/// (configs/README.md, "Beyond the paper"). Each is off by default; they
/// combine.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegulationConfig {
    /// Zone carrying capacity: a zone hosts at most this many matings per
    /// generation (0: no limit). Pairs beyond it, in pairing order, do not
    /// mate. A pair belongs to the zone it mated in (zone pairing) or to
    /// the zone within `zones.radius` of its midpoint.
    pub zone_capacity: usize,
    /// Locomotion-coupled energy intake.
    pub foraging: ForagingConfig,
    /// Density-dependent fecundity.
    pub fecundity: FecundityConfig,
    /// PI control of the mating cost on the population size.
    pub homeostasis: HomeostasisConfig,
    /// Contest competition: in a crowd, the lowest score dies first.
    pub contest: ContestConfig,
}

/// Contest competition, after death selection: the survivors are taken in
/// order of their score `by` (lowest first, ties: lower id first), and
/// each dies when its local density rho (over those still alive, the
/// newborns included, kernel width `death.density.sigma`) is above
/// `capacity`. Scored by the metres walked, newborns (who have not walked
/// yet) never lose a contest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContestConfig {
    /// Whether it applies.
    pub enabled: bool,
    /// Density K a robot may live at.
    pub capacity: f64,
    /// What a contest compares.
    pub by: ContestScore,
}

/// What decides a contest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContestScore {
    /// Metres walked in the mating window (its sampled path).
    Walked,
    /// Energy after this generation's bookkeeping (requires
    /// `energy.enabled`).
    Energy,
    /// Fitness (the isolated evaluation at birth).
    Fitness,
}

impl Default for ContestConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            capacity: 2.0,
            by: ContestScore::Walked,
        }
    }
}

/// Foraging: each robot gains `gain_per_m` energy per metre it walked in
/// the mating window (its path, sampled every
/// `window.trajectory_interval_s`), at most `max_gain` a generation, and
/// mates only with at least `mating_threshold` energy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForagingConfig {
    /// Whether it applies (requires `energy.enabled`).
    pub enabled: bool,
    /// Energy per metre walked.
    pub gain_per_m: f64,
    /// Largest gain of one generation.
    pub max_gain: f64,
    /// Energy a robot needs to take part in pairing.
    pub mating_threshold: f64,
}

impl Default for ForagingConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            gain_per_m: 10.0,
            max_gain: 30.0,
            mating_threshold: 50.0,
        }
    }
}

/// Density-dependent fecundity: a pair has, on average,
/// `reproduction.offspring_per_pair * max(0, 1 - rho / capacity)`
/// offspring (rounded stochastically), rho the mean of its two mates'
/// local densities (as in density death, kernel width
/// `death.density.sigma`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FecundityConfig {
    /// Whether it applies.
    pub enabled: bool,
    /// Density K at which a pair has no offspring.
    pub capacity: f64,
}

impl Default for FecundityConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            capacity: 3.0,
        }
    }
}

/// Homeostatic control (the non-embodied reference): after each death
/// selection, with e = target - N and I the sum of e so far, the next
/// mating cost is `energy.mating_cost - kp e - ki I`, clamped to
/// [`min_cost`, `max_cost`] (the sum stops growing while clamped).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HomeostasisConfig {
    /// Whether it applies (requires `energy.enabled`).
    pub enabled: bool,
    /// Target population size N*.
    pub target: usize,
    /// Proportional gain, energy per robot.
    pub kp: f64,
    /// Integral gain, energy per robot-generation.
    pub ki: f64,
    /// Lowest mating cost.
    pub min_cost: f64,
    /// Highest mating cost.
    pub max_cost: f64,
}

impl Default for HomeostasisConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            target: 30,
            kp: 1.0,
            ki: 0.1,
            min_cost: 0.0,
            max_cost: 100.0,
        }
    }
}

/// Panmictic incubation on directional fitness.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IncubationConfig {
    /// Whether to incubate.
    pub enabled: bool,
    /// Generations g_incubation.
    pub generations: u32,
    /// Tournament size k.
    pub tournament: usize,
    /// Best individuals copied unchanged each generation.
    pub elitism: usize,
}

impl Default for IncubationConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            generations: 20,
            tournament: 3,
            elitism: 2,
        }
    }
}

/// Optional records.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordsConfig {
    /// Write downsampled mating-window trajectories.
    pub trajectories: bool,
    /// Write a top-down SVG of the arena every generation.
    pub pictures: bool,
}

impl Default for RecordsConfig {
    fn default() -> Self {
        Self {
            trajectories: true,
            pictures: false,
        }
    }
}

/// Most robots one arena holds.
pub const MAX_ROBOTS: usize = 150;

/// Least periodic distance between two robots of the initial population, m
/// (SPEC Revisions 2026-12-16).
pub const INITIAL_SPACING: f64 = 1.0;

fn check(
    ok: bool,
    key: &str,
    allowed: &str,
    value: impl std::fmt::Display,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::Invalid {
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        })
    }
}

fn positive(key: &str, v: f64) -> Result<(), ConfigError> {
    check(v.is_finite() && v > 0.0, key, "a finite number > 0", v)
}

fn non_negative(key: &str, v: f64) -> Result<(), ConfigError> {
    check(v.is_finite() && v >= 0.0, key, "a finite number >= 0", v)
}

fn probability(key: &str, v: f64) -> Result<(), ConfigError> {
    check((0.0..=1.0).contains(&v), key, "a probability in [0, 1]", v)
}

impl ExperimentConfig {
    /// Check every value and the settings that depend on each other. The
    /// error names the key, the value and what is allowed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            self.generations >= 1,
            "generations",
            "an integer >= 1",
            self.generations,
        )?;
        positive("world.width", self.world.width)?;
        positive("world.height", self.world.height)?;
        let p = &self.population;
        check(
            (1..=MAX_ROBOTS).contains(&p.initial),
            "population.initial",
            &format!("an integer in [1, {MAX_ROBOTS}]"),
            p.initial,
        )?;
        check(
            p.max <= MAX_ROBOTS && p.max >= p.initial,
            "population.max",
            &format!(
                "an integer in [population.initial = {}, {MAX_ROBOTS}]",
                p.initial
            ),
            p.max,
        )?;
        check(
            (1..=p.initial).contains(&p.min),
            "population.min",
            &format!("an integer in [1, population.initial = {}]", p.initial),
            p.min,
        )?;
        // The initial robots stand at least INITIAL_SPACING apart: their
        // exclusion discs must cover at most a third of the world, where
        // random sequential placement finds room quickly.
        let area = self.world.width * self.world.height;
        let spacing_area =
            p.initial as f64 * std::f64::consts::PI * (INITIAL_SPACING / 2.0).powi(2);
        check(
            spacing_area <= area / 3.0,
            "population.initial",
            &format!(
                "at most {} robots for a {} m x {} m world (they are placed at least {INITIAL_SPACING} m apart)",
                (area / 3.0 / (std::f64::consts::PI * (INITIAL_SPACING / 2.0).powi(2))).floor(),
                self.world.width,
                self.world.height
            ),
            p.initial,
        )?;
        // The window first: the evaluation's length defaults to its.
        let w = &self.window;
        positive("window.duration_s", w.duration_s)?;
        check(
            w.decimation >= 1,
            "window.decimation",
            "an integer >= 1",
            w.decimation,
        )?;
        check(
            w.actuation_delay_steps <= 1,
            "window.actuation_delay_steps",
            "0 (a command drives the physics step it was computed for) or 1 (it drives from the next physics step on)",
            w.actuation_delay_steps,
        )?;
        positive("window.trajectory_interval_s", w.trajectory_interval_s)?;
        let sl = &self.slots;
        for (key, list) in [
            ("slots.external", &sl.external),
            ("slots.open_loop", &sl.open_loop),
        ] {
            for (i, &k) in list.iter().enumerate() {
                check(
                    k < MAX_ROBOTS,
                    key,
                    &format!("a list of slot indices in [0, {MAX_ROBOTS})"),
                    k,
                )?;
                check(!list[..i].contains(&k), key, "a list without repeats", k)?;
            }
        }
        if let Some(k) = sl.external.iter().find(|k| sl.open_loop.contains(k)) {
            check(
                false,
                "slots.open_loop",
                "free of the slots in slots.external (a slot has one driver)",
                k,
            )?;
        }
        if !sl.open_loop.is_empty() {
            sl.gait
                .validate()
                .map_err(|e| ConfigError::Section("slots.gait".into(), e.to_string()))?;
        }
        self.evaluation
            .validate()
            .map_err(|e| ConfigError::Section("evaluation".into(), e.to_string()))?;
        // The joint count first: the substrate's layout allocates per
        // joint, so a huge value must be refused before it is laid out.
        check(
            self.substrate.n_joints == arena_joints(),
            "substrate.n_joints",
            "8 (the gecko has 8 actuated hinges)",
            self.substrate.n_joints,
        )?;
        self.substrate
            .validate()
            .map_err(|e| ConfigError::Section("substrate".into(), e.to_string()))?;
        self.variation
            .validate()
            .map_err(|e| ConfigError::Section("variation".into(), e.to_string()))?;

        positive("pairing.radius", self.pairing.radius)?;
        let z = &self.zones;
        positive("zones.radius", z.radius)?;
        non_negative("zones.min_distance", z.min_distance)?;
        check(
            z.count <= 1000,
            "zones.count",
            "an integer in [0, 1000]",
            z.count,
        )?;
        let half_diag = 0.5 * self.world.width.hypot(self.world.height);
        check(
            z.min_distance <= half_diag,
            "zones.min_distance",
            &format!("at most half the world diagonal, {half_diag:.2} m"),
            z.min_distance,
        )?;
        // Each zone excludes a disc of radius min_distance / 2 from the
        // others: they must fit in the world with room to spare.
        let needed = z.count as f64 * std::f64::consts::PI * (z.min_distance / 2.0).powi(2);
        check(
            needed <= 0.5 * area,
            "zones.min_distance",
            &format!(
                "small enough for {} zones to fit (their exclusion discs cover at most half the world)",
                z.count
            ),
            z.min_distance,
        )?;
        if z.relocation == Relocation::Interval {
            check(
                z.interval >= 1,
                "zones.interval",
                "an integer >= 1",
                z.interval,
            )?;
        }
        let needs_zones = self.pairing.method == PairingMethod::Zones
            || matches!(w.bias, Bias::NearestZone | Bias::AssignedZone);
        check(
            !needs_zones || z.count >= 1,
            "zones.count",
            "an integer >= 1 when pairing.method is zones or window.bias is nearest_zone/assigned_zone",
            z.count,
        )?;

        let r = &self.reproduction;
        check(
            r.offspring_per_pair >= 1 && r.offspring_per_pair <= 16,
            "reproduction.offspring_per_pair",
            "an integer in [1, 16]",
            r.offspring_per_pair,
        )?;
        non_negative("reproduction.spawn_radius", r.spawn_radius)?;

        let e = &self.energy;
        positive("energy.initial", e.initial)?;
        non_negative("energy.depletion", e.depletion)?;
        check(
            e.mating_cost.is_finite(),
            "energy.mating_cost",
            "a finite number",
            e.mating_cost,
        )?;

        let d = &self.death;
        check(
            d.keep.is_none() || matches!(d.method, DeathMethod::Fitness | DeathMethod::Age),
            "death.keep",
            "absent unless death.method is fitness or age (the only rules that keep a count)",
            d.keep.map_or_else(String::new, |k| k.to_string()),
        )?;
        match d.method {
            DeathMethod::ProbabilisticAge => positive("death.age_max", d.age_max)?,
            DeathMethod::Fitness | DeathMethod::Age => {
                if let Some(keep) = d.keep {
                    check(
                        keep >= 1 && keep < self.population.max,
                        "death.keep",
                        &format!(
                            "an integer in [1, population.max - 1 = {}]",
                            self.population.max.saturating_sub(1)
                        ),
                        keep,
                    )?;
                }
            }
            DeathMethod::Energy => check(
                e.enabled,
                "energy.enabled",
                "true when death.method is energy",
                e.enabled,
            )?,
            DeathMethod::Density => {
                positive("death.density.sigma", d.density.sigma)?;
                probability("death.density.p_base", d.density.p_base)?;
                probability("death.density.p_max", d.density.p_max)?;
                positive("death.density.rho_c", d.density.rho_c)?;
            }
            _ => {}
        }
        let g = &self.regulation;
        let f = &g.foraging;
        if f.enabled {
            check(
                e.enabled,
                "energy.enabled",
                "true when regulation.foraging.enabled is true",
                e.enabled,
            )?;
            non_negative("regulation.foraging.gain_per_m", f.gain_per_m)?;
            non_negative("regulation.foraging.max_gain", f.max_gain)?;
            check(
                f.mating_threshold.is_finite(),
                "regulation.foraging.mating_threshold",
                "a finite number",
                f.mating_threshold,
            )?;
        }
        if g.fecundity.enabled {
            positive("regulation.fecundity.capacity", g.fecundity.capacity)?;
            positive("death.density.sigma", d.density.sigma)?;
        }
        if g.contest.enabled {
            positive("regulation.contest.capacity", g.contest.capacity)?;
            positive("death.density.sigma", d.density.sigma)?;
            if g.contest.by == ContestScore::Energy {
                check(
                    e.enabled,
                    "energy.enabled",
                    "true when regulation.contest.by is energy",
                    e.enabled,
                )?;
            }
        }
        let h = &g.homeostasis;
        if h.enabled {
            check(
                e.enabled,
                "energy.enabled",
                "true when regulation.homeostasis.enabled is true",
                e.enabled,
            )?;
            check(
                (1..=p.max).contains(&h.target),
                "regulation.homeostasis.target",
                &format!("an integer in [1, population.max = {}]", p.max),
                h.target,
            )?;
            non_negative("regulation.homeostasis.kp", h.kp)?;
            non_negative("regulation.homeostasis.ki", h.ki)?;
            check(
                h.min_cost.is_finite(),
                "regulation.homeostasis.min_cost",
                "a finite number",
                h.min_cost,
            )?;
            check(
                h.max_cost.is_finite() && h.max_cost >= h.min_cost,
                "regulation.homeostasis.max_cost",
                &format!("a finite number >= min_cost = {}", h.min_cost),
                h.max_cost,
            )?;
        }
        let i = &self.incubation;
        if i.enabled {
            check(
                i.generations >= 1,
                "incubation.generations",
                "an integer >= 1",
                i.generations,
            )?;
            check(
                (1..=p.initial).contains(&i.tournament),
                "incubation.tournament",
                &format!("an integer in [1, population.initial = {}]", p.initial),
                i.tournament,
            )?;
            check(
                i.elitism < p.initial,
                "incubation.elitism",
                &format!("an integer in [0, population.initial = {})", p.initial),
                i.elitism,
            )?;
        }
        check(
            self.threads <= 256,
            "threads",
            "an integer in [0, 256] (0 = every core)",
            self.threads,
        )?;
        Ok(())
    }
}

fn arena_joints() -> usize {
    8
}
