//! The fixed HyperNEAT substrate and decoding a CPPN onto it.

use nalgebra::DMatrix;
use neat::Genome;
use serde::{Deserialize, Serialize};

use crate::controller::Controller;
use crate::error::SubstrateError;

/// Number of substrate inputs besides the joint angles: 4 CPG signals, 2
/// direction components, 1 bias.
pub const EXTRA_INPUTS: usize = 7;
/// y coordinate of the input layer.
pub const INPUT_Y: f64 = -0.5;
/// y coordinate of the hidden layer.
pub const HIDDEN_Y: f64 = 0.0;
/// y coordinate of the output layer.
pub const OUTPUT_Y: f64 = 0.5;

/// Substrate settings (docs/method.md section 4). Parsed strictly; turn into a
/// checked [`Substrate`] with [`SubstrateConfig::validate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SubstrateConfig {
    /// Number of actuated joints n (8 for the ARIEL gecko). The substrate
    /// has n + 7 inputs, n hidden tanh units and n outputs.
    pub n_joints: usize,
    /// Pruning threshold tau: a decoded weight with |w| < tau is set to 0.
    pub prune_threshold: f64,
    /// Base angular frequency omega of the CPG inputs, rad/s: the signals
    /// are sin(omega t), cos(omega t), sin(2 omega t), cos(2 omega t), t in
    /// seconds of simulation time.
    pub cpg_omega: f64,
    /// Which joint angle each of the first n input neurons (left to right)
    /// reads: `actuator` (the method: the actuator order, the same as the
    /// outputs') or `qpos` (the authors' code: the gecko's qpos tree order,
    /// neck, spine, bl_leg, br_leg, fl_leg, fl_flipper, fr_leg, fr_flipper,
    /// while the outputs stay in actuator order). Left out of the resolved
    /// config at `actuator`.
    #[serde(skip_serializing_if = "JointInputOrder::is_actuator")]
    pub joint_input_order: JointInputOrder,
}

/// The order of the joint-angle inputs across the input layer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointInputOrder {
    /// The actuator order, as the outputs (the method).
    #[default]
    Actuator,
    /// The gecko's qpos order (the authors' code).
    Qpos,
}

impl JointInputOrder {
    fn is_actuator(&self) -> bool {
        *self == Self::Actuator
    }
}

/// For each joint in actuator order (neck, spine, fl_leg, fl_flipper,
/// fr_leg, fr_flipper, bl_leg, br_leg), its place in the gecko's qpos tree
/// order (neck, spine, bl_leg, br_leg, fl_leg, fl_flipper, fr_leg,
/// fr_flipper); the arena's tests check it against the compiled model.
pub const GECKO_QPOS_PLACE: [usize; 8] = [0, 1, 4, 5, 6, 7, 2, 3];

impl Default for SubstrateConfig {
    fn default() -> Self {
        SubstrateConfig {
            n_joints: 8,
            prune_threshold: 0.2,
            cpg_omega: 1.0,
            joint_input_order: JointInputOrder::Actuator,
        }
    }
}

impl SubstrateConfig {
    /// Checks the values and lays out the substrate.
    pub fn validate(&self) -> Result<Substrate, SubstrateError> {
        Substrate::new(self)
    }
}

/// `count` x coordinates evenly spaced over [-1, 1], ends included; a
/// single neuron sits at x = 0.
pub fn layer_x(count: usize) -> Vec<f64> {
    match count {
        0 => Vec::new(),
        1 => vec![0.0],
        _ => {
            let step = 2.0 / (count - 1) as f64;
            (0..count).map(|i| -1.0 + step * i as f64).collect()
        }
    }
}

/// The checked substrate: neuron coordinates of the three layers.
///
/// Inputs (y = -0.5), in this order: the n joint angles (actuator order),
/// sin(wt), cos(wt), sin(2wt), cos(2wt), direction x, direction y, bias.
/// Hidden (y = 0): n tanh units. Outputs (y = 0.5): one per joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Substrate {
    prune_threshold: f64,
    cpg_omega: f64,
    inputs: Vec<[f64; 2]>,
    hidden: Vec<[f64; 2]>,
    outputs: Vec<[f64; 2]>,
}

impl Substrate {
    /// Validates `cfg` and lays out the coordinates.
    pub fn new(cfg: &SubstrateConfig) -> Result<Substrate, SubstrateError> {
        if cfg.n_joints == 0 {
            return Err(SubstrateError::NoJoints);
        }
        if !(cfg.prune_threshold.is_finite() && cfg.prune_threshold >= 0.0) {
            return Err(SubstrateError::PruneThreshold {
                value: cfg.prune_threshold,
            });
        }
        if !cfg.cpg_omega.is_finite() {
            return Err(SubstrateError::CpgOmega {
                value: cfg.cpg_omega,
            });
        }
        let layer = |count: usize, y: f64| layer_x(count).into_iter().map(|x| [x, y]).collect();
        let mut inputs: Vec<[f64; 2]> = layer(cfg.n_joints + EXTRA_INPUTS, INPUT_Y);
        if cfg.joint_input_order == JointInputOrder::Qpos {
            if cfg.n_joints != GECKO_QPOS_PLACE.len() {
                return Err(SubstrateError::QposOrder {
                    n_joints: cfg.n_joints,
                });
            }
            // The neuron fed joint k (actuator order) sits where the
            // authors' input of the same joint sits: at its qpos place.
            let columns = inputs.clone();
            for (k, &place) in GECKO_QPOS_PLACE.iter().enumerate() {
                inputs[k] = columns[place];
            }
        }
        Ok(Substrate {
            prune_threshold: cfg.prune_threshold,
            cpg_omega: cfg.cpg_omega,
            inputs,
            hidden: layer(cfg.n_joints, HIDDEN_Y),
            outputs: layer(cfg.n_joints, OUTPUT_Y),
        })
    }

    /// Number of joints n.
    pub fn n_joints(&self) -> usize {
        self.outputs.len()
    }

    /// Input neuron coordinates (x, y), n + 7 of them.
    pub fn input_coords(&self) -> &[[f64; 2]] {
        &self.inputs
    }

    /// Hidden neuron coordinates (x, y), n of them.
    pub fn hidden_coords(&self) -> &[[f64; 2]] {
        &self.hidden
    }

    /// Output neuron coordinates (x, y), n of them.
    pub fn output_coords(&self) -> &[[f64; 2]] {
        &self.outputs
    }

    /// The pruning threshold tau.
    pub fn prune_threshold(&self) -> f64 {
        self.prune_threshold
    }

    /// CPG base angular frequency, rad/s.
    pub fn cpg_omega(&self) -> f64 {
        self.cpg_omega
    }

    /// Decodes a genome: every input -> hidden and hidden -> output weight
    /// is CPPN(x1, y1, x2, y2) with (x1, y1) the source and (x2, y2) the
    /// target neuron; |w| < tau becomes exactly 0, and so does a
    /// non-finite CPPN value (possible only when a CPPN sum overflows).
    /// Deterministic: the same genome always gives bit-identical weights.
    pub fn decode(&self, genome: &Genome) -> Controller {
        let mut cppn = genome.compile();
        let tau = self.prune_threshold;
        let mut weight = |from: [f64; 2], to: [f64; 2]| {
            let w = cppn.eval([from[0], from[1], to[0], to[1]]);
            if w.is_finite() && w.abs() >= tau {
                w
            } else {
                0.0
            }
        };
        let w_ih = DMatrix::from_fn(self.hidden.len(), self.inputs.len(), |h, i| {
            weight(self.inputs[i], self.hidden[h])
        });
        let w_ho = DMatrix::from_fn(self.outputs.len(), self.hidden.len(), |o, h| {
            weight(self.hidden[h], self.outputs[o])
        });
        Controller::from_weights(w_ih, w_ho, self.cpg_omega)
            .expect("invariant: decode builds h x (n+7) and n x h matrices of finite weights with n >= 1 and a validated finite omega")
    }
}
