//! The regulation operators' settings: population regulation beyond the
//! paper (zone capacity, foraging, density-dependent fecundity, the
//! homeostat, contest competition), each off by default.

use serde::{Deserialize, Serialize};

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
