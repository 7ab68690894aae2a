//! HyperNEAT substrate and controller (docs/method.md section 4).
//!
//! What it does: lays out the fixed substrate for n joints ([`Substrate`],
//! from a strict [`SubstrateConfig`]); decodes a CPPN genome onto it,
//! querying every input -> hidden and hidden -> output weight and pruning
//! |w| < tau to zero; and runs the decoded [`Controller`]: joint angles, 4
//! CPG signals of simulation time, 2 direction inputs and a bias in, n
//! joint position targets out, without allocating per step.
//!
//! Also the open-loop sine gait ([`GaitConfig`]) that slots of
//! `slots.open_loop` run instead of a decoded controller.
//!
//! What it does not do: evolve genomes (the `neat` crate), compute the
//! direction vector or the movement bias (the evolution / arena side),
//! read sensors or drive actuators (the arena), or decimate control (the
//! caller decides how often to call [`Controller::step`]).

mod controller;
mod direction;
mod error;
mod gait;
mod substrate;

pub use controller::{Controller, JOINT_LIMIT, OUTPUT_GAIN, cpg_signals};
pub use direction::{DirectionFrame, direction_input};
pub use error::{ControllerError, SubstrateError};
pub use gait::{GAIT_JOINTS, GaitConfig, GaitError};
pub use substrate::{
    EXTRA_INPUTS, GECKO_QPOS_PLACE, HIDDEN_Y, INPUT_Y, JointInputOrder, OUTPUT_Y, Substrate,
    SubstrateConfig, layer_x,
};
