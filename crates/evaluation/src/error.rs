//! Typed errors of configuration and evaluation.

use arena::ArenaError;
use controller::ControllerError;

/// An [`crate::EvalConfig`] value out of range. The message names the key
/// (under `evaluation.`), the value and the allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("evaluation.{key} = {value}: {allowed}")]
pub struct EvalConfigError {
    /// The offending key, e.g. `duration_s`.
    pub key: &'static str,
    /// The rejected value, as written in the message.
    pub value: String,
    /// What the key accepts.
    pub allowed: &'static str,
}

/// Why an evaluation could not be completed.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The configuration did not validate.
    #[error(transparent)]
    Config(#[from] EvalConfigError),
    /// The world refused a reset, a target or a query.
    #[error("solo world: {0}")]
    Arena(#[from] ArenaError),
    /// The controller refused a step.
    #[error("controller: {0}")]
    Controller(#[from] ControllerError),
    /// Controller (or substrate) and robot disagree on the joint count.
    #[error("the controller drives {found} joints but the gecko has {expected}")]
    JointCount {
        /// Joints of the gecko.
        expected: usize,
        /// Joints of the controller or substrate.
        found: usize,
    },
    /// The simulation produced a non-finite torso position.
    #[error("physics diverged at t = {time_s} s: torso position ({x}, {y}) is not finite")]
    Diverged {
        /// Simulation time, seconds.
        time_s: f64,
        /// Torso x, metres.
        x: f64,
        /// Torso y, metres.
        y: f64,
    },
    /// MuJoCo found the state unstable (NaN, Inf or huge positions,
    /// velocities or accelerations) and reset the world.
    #[error("physics went unstable at t = {time_s} s (MuJoCo reset the world)")]
    Unstable {
        /// Simulation time of the step, seconds.
        time_s: f64,
    },
    /// A worker thread of an [`crate::Evaluator`] could not make its world
    /// (the MuJoCo message is kept as text so every affected slot gets it).
    #[error("evaluator worker could not create its solo world: {0}")]
    WorkerSetup(String),
    /// A worker thread of an [`crate::Evaluator`] panicked before filling
    /// this slot (a bug, reported instead of propagated).
    #[error("evaluator worker panicked before evaluating this genome")]
    WorkerPanicked,
}

impl EvalError {
    /// The evaluation ran but its physics diverged ([`EvalError::Diverged`],
    /// [`EvalError::Unstable`]): a property of the genome's behaviour that
    /// the method scores as fitness 0, not a failure of the run.
    pub fn is_divergence(&self) -> bool {
        matches!(
            self,
            EvalError::Diverged { .. } | EvalError::Unstable { .. }
        )
    }
}
