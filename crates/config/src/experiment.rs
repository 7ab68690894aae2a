//! The typed configuration tree. Units: metres, seconds, radians.

use serde::{Deserialize, Serialize};

pub use controller::{DirectionFrame, GaitConfig, JointInputOrder, SubstrateConfig};
pub use evaluation::{EvalConfig, FitnessKind};
pub use neat::VariationConfig;

use crate::regulation::RegulationConfig;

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
    /// Isolated fitness evaluation at birth (docs/method.md section 6).
    pub evaluation: EvalConfig,
    /// The HyperNEAT substrate of every controller (docs/method.md section 4).
    pub substrate: SubstrateConfig,
    /// NEAT variation of offspring (docs/method.md section 3).
    pub variation: VariationConfig,
    /// The shared mating window (docs/method.md section 7.2 and 5).
    pub window: WindowConfig,
    /// Parent selection (docs/method.md section 7.3).
    pub pairing: PairingConfig,
    /// Mating zones (docs/method.md section 7.3).
    pub zones: ZonesConfig,
    /// Reproduction (docs/method.md section 7.4).
    pub reproduction: ReproductionConfig,
    /// Energy bookkeeping (docs/method.md section 7.5).
    pub energy: EnergyConfig,
    /// Death selection (docs/method.md section 7.6).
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
/// (docs/reproduction.md). Off by default; not the method. Every field is
/// left out of the resolved config while at its default, so a config that
/// sets one of them records just that one.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CompatConfig {
    /// A named set of these keys (and of `zones.placement`,
    /// `reproduction.spawn_at_radius`, `substrate.joint_input_order` and
    /// the evaluation's): `authors` turns on every difference of the
    /// authors' code ([`AUTHORS_PROFILE`]); a key the config sets itself
    /// keeps the config's value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<Profile>,
    /// The authors' generation order: the mating window's arena holds one
    /// body per individual of the previous generation before its death
    /// selection (survivors, then newborns, at their positions); survivor
    /// k drives body k (its place in the list, not its own body), bodies
    /// past the survivors stand idle (every joint held at 0 rad); pairing
    /// reads body k's end position for survivor k, while the position an
    /// individual carries on (and its offspring spawn near) is its own
    /// body's.
    #[serde(skip_serializing_if = "is_false")]
    pub reference_loop: bool,
    /// Every window's bodies start at yaw 0, whatever yaw a robot ended
    /// the last window with or was born with (the authors' rebuilt world
    /// applies no stored yaw: its free joints have no name).
    #[serde(skip_serializing_if = "is_false")]
    pub window_yaw_zero: bool,
    /// A robot's position is its core box's centre (`arena::CORE_GEOM_OFFSET`),
    /// ahead of the body origin: the direction inputs and pairing read it,
    /// offspring spawn near it, and the next window puts the body origin
    /// there (so a robot moves 0.10 m along its heading at every window).
    #[serde(skip_serializing_if = "is_false")]
    pub core_geom_position: bool,
    /// Height of the body origin when a window's bodies are spawned, m
    /// (the method: 0.11, resting height plus 1 cm). The authors' code adds
    /// a bounding-sphere correction at every spawn: 0.237 m, a 0.137 m drop.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spawn_height: Option<f64>,
    /// Every individual whose assigned zone relocated draws a new assigned
    /// zone, uniformly among all zones (the relocated one included).
    #[serde(skip_serializing_if = "is_false")]
    pub reassign_on_relocation: bool,
    /// The nearest-neighbour direction input ignores robots closer than
    /// 0.1 m and is (0, 0) while the nearest remaining one is within 0.5 m.
    #[serde(skip_serializing_if = "is_false")]
    pub neighbor_dead_zone: bool,
    /// The last generation runs its mating window but no parent selection,
    /// reproduction, energy change or death selection.
    #[serde(skip_serializing_if = "is_false")]
    pub last_generation_window_only: bool,
}

/// A named set of `compat` and related keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// Every difference of the authors' published implementation
    /// ([`AUTHORS_PROFILE`]).
    Authors,
}

/// What `compat.profile: authors` sets, as (dotted key, the profile's YAML
/// value, the method's default): each difference of the authors' published
/// implementation from the method that a key reproduces
/// (configs/README.md says where in their code each one is).
pub const AUTHORS_PROFILE: &[(&str, &str, &str)] = &[
    ("compat.reference_loop", "true", "false"),
    ("compat.window_yaw_zero", "true", "false"),
    ("compat.core_geom_position", "true", "false"),
    ("compat.spawn_height", "0.237", "0.11"),
    ("compat.reassign_on_relocation", "true", "false"),
    ("compat.neighbor_dead_zone", "true", "false"),
    ("compat.last_generation_window_only", "true", "false"),
    ("zones.placement", "box", "torus"),
    ("reproduction.spawn_at_radius", "true", "false"),
    ("substrate.joint_input_order", "qpos", "actuator"),
    ("evaluation.fitness", "drop_directional", "distance"),
    ("evaluation.w_progress", "0.5", "1.0"),
];

fn is_false(b: &bool) -> bool {
    !*b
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
            // docs/method.md section 6: as long as the mating window by default (the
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
    /// Extinction (docs/method.md section 7.7): the run stops when fewer than this many
    /// robots live after death selection (default 1: an empty population).
    pub min: usize,
    /// Explosion (docs/method.md section 7.7): the run stops when the population after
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

/// The direction inputs during the mating window (docs/method.md section 5).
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
    /// Frame of the direction vector: `world` (default, docs/method.md section 5) or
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
    /// Where zone centres may lie: `torus` (the method: uniform over the
    /// periodic world, spaced by periodic distance) or `box` (the authors'
    /// code: uniform in [margin + radius, W - margin - radius] x [margin +
    /// radius, H - margin - radius], spaced by plain distance, a
    /// relocation that finds no spaced place in 100 draws leaving the zone
    /// where it was). Left out of the resolved config at `torus`.
    #[serde(skip_serializing_if = "ZonePlacement::is_torus")]
    pub placement: ZonePlacement,
    /// The box's margin from the world's edges, m (`placement: box` only).
    /// Left out of the resolved config at its default, 1.0.
    #[serde(skip_serializing_if = "is_default_margin")]
    pub margin: f64,
}

/// Where zone centres may lie.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ZonePlacement {
    /// Anywhere on the torus (the method).
    #[default]
    Torus,
    /// In a box inside the world's edges (the authors' code).
    Box,
}

impl ZonePlacement {
    fn is_torus(&self) -> bool {
        *self == Self::Torus
    }
}

/// `zones.margin` by default, m.
pub const DEFAULT_ZONE_MARGIN: f64 = 1.0;

fn is_default_margin(m: &f64) -> bool {
    *m == DEFAULT_ZONE_MARGIN
}

impl Default for ZonesConfig {
    fn default() -> Self {
        Self {
            count: 0,
            radius: 2.0,
            min_distance: 4.0,
            relocation: Relocation::Event,
            interval: 10,
            placement: ZonePlacement::Torus,
            margin: DEFAULT_ZONE_MARGIN,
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
    /// Offspring spawn at exactly `spawn_radius` from their parent, in a
    /// uniform random direction, instead of uniformly within the disc (the
    /// authors' code). Left out of the resolved config while false.
    #[serde(skip_serializing_if = "is_false")]
    pub spawn_at_radius: bool,
}

impl Default for ReproductionConfig {
    fn default() -> Self {
        Self {
            offspring_per_pair: 2,
            spawn_radius: 3.0,
            spawn_at_radius: false,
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

/// Height of a body origin when a window's world is built, m, unless
/// `compat.spawn_height` says otherwise (the arena's resting height plus
/// 1 cm).
pub const DEFAULT_SPAWN_HEIGHT: f64 = 0.11;

/// Most robots one arena holds.
pub const MAX_ROBOTS: usize = 150;

/// Least periodic distance between two robots of the initial population, m
/// (docs/method.md, Revisions 2026-12-16).
pub const INITIAL_SPACING: f64 = 1.0;
