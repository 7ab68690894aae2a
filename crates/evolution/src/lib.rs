//! The method of docs/method.md section 7 as a transport-free library: the spatial
//! generation loop and every operator in it (parent selection, mating zones
//! and their relocation, reproduction, energy, the six death selections,
//! termination) plus the optional panmictic incubation.
//!
//! The engine never touches physics or DDS. It drives two ports: an
//! [`Evaluate`] that returns the isolated fitness of genomes, and a
//! [`MatingWindow`] that lets a roster of robots walk together and reports
//! where each ended. The in-process runner implements them with MuJoCo
//! directly; the ROS 2 evolution manager implements them over DDS; unit
//! tests implement them with fakes. Every random choice comes from one
//! ChaCha8 stream per kind of decision ([`Streams`]), seeded by the config and kept in the checkpointable
//! [`EngineState`].

mod bias;
mod death;
mod engine;
mod generation;
mod incubation;
mod pairing;
mod reference;
mod regulation;
mod stats;
mod zones;

pub use bias::{DEAD_ZONE_IGNORED, DEAD_ZONE_RADIUS, bias_vector, bias_vector_with};
pub use death::{density, density_death_probability, select_deaths};
pub use engine::{
    Engine, EngineError, EngineState, EvalPurpose, Evaluate, GenerationReport, IncubationReport,
    Individual, MatingWindow, Outcome, PortError, Streams, WindowOutcome, WindowRobot, WindowSpec,
};
pub use pairing::{Pair, pair_proximity, pair_random, pair_zones};
pub use reference::{ReferenceBodies, idle_genome};
pub use regulation::{
    RegulationState, cap_zone_matings, foraging_gain, homeostat, offspring_count, walked,
};
pub use stats::GenerationStats;
pub use zones::{ZoneArea, place_zones, place_zones_in, relocate_zone, relocate_zone_in};
