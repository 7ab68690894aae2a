//! Isolated fitness evaluation (docs/method.md section 6): one decoded controller
//! drives one gecko alone on the flat plane for a fixed simulated time, and
//! its fitness is computed from the torso's path.
//!
//! What it does: a strict, documented [`EvalConfig`] with
//! [`EvalConfig::validate`]; the pure fitness formulas ([`distance_fitness`],
//! [`directional_fitness`], [`progress_bias`]); one evaluation on a reused
//! [`arena::SoloWorld`] ([`evaluate`], [`evaluate_genome`]) that allocates
//! nothing per step; and the [`Evaluator`], which evaluates a batch of
//! genomes over several OS threads with results in input order and
//! bit-identical whatever the thread count.
//!
//! What it does not do: evolve, select or store genomes (the evolution
//! engine), run the shared arena or the mating window (the `arena` and
//! evolution crates), or talk to any transport. Evaluation is deterministic:
//! the same genome, substrate and config always give the same
//! [`EvalResult`], so a fitness is computed once, at birth, and kept.
//!
//! Conventions as in `arena`: SI units, the *torso position* is the core
//! body origin projected on the plane, *yaw* the core body's rotation about
//! world z. Every evaluation starts with the robot at rest at (0, 0), yaw 0,
//! simulation time 0.

// Tests may unwrap: a failing unwrap is a failing test.
#![cfg_attr(test, allow(clippy::unwrap_used))]

mod config;
mod error;
mod evaluate;
mod evaluator;
mod fitness;

pub use config::{DROP_HEIGHT, DROP_TARGET_DISTANCE, EvalConfig, FitnessKind};
pub use error::{EvalConfigError, EvalError};
pub use evaluate::{
    EvalResult, InjectedFault, core_centre, drop_directional_fitness, drop_target_offset, evaluate,
    evaluate_genome, evaluate_genome_with,
};
pub use evaluator::{Evaluator, fingerprint};
pub use fitness::{direction_to_target, directional_fitness, distance_fitness, progress_bias};
