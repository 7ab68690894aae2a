//! The HyperNEAT genotype: a CPPN genome (docs/method.md section 3).
//!
//! What it does: node and connection genes with NEAT innovation numbers
//! ([`Genome`], [`InnovationTracker`]); random initialization, weight /
//! add-connection / add-node mutation, crossover and the per-offspring
//! [`vary`] step ([`VariationConfig`]); strict JSON loading with typed
//! validation errors ([`GenomeError`]); compilation into an allocation-free,
//! deterministic evaluator ([`Cppn`]); the NEAT compatibility distance
//! for analysis ([`compatibility_distance`]).
//!
//! CPPN layout: node ids 0..=3 are the coordinate inputs x1, y1, x2, y2 (a
//! source and a target substrate neuron), id 4 the bias input (always 1.0),
//! id 5 the single output (identity activation: the raw substrate weight),
//! ids >= 6 hidden nodes with activations from [`Activation`].
//!
//! What it does not do: decode a substrate or run a controller (the
//! `controller` crate), select parents or hold a population (the evolution
//! engine), own a random generator (callers pass a seeded `rand::Rng`), or
//! speciate (the method selects spatially, without NEAT speciation;
//! the distance is there for the analysis of diversity).

// Tests may unwrap: a failing unwrap is a failing test.
#![cfg_attr(test, allow(clippy::unwrap_used))]

mod activation;
mod config;
mod cppn;
mod distance;
mod error;
mod genome;
mod innovation;
mod variation;

pub use activation::Activation;
pub use config::VariationConfig;
pub use cppn::Cppn;
pub use distance::{
    COMPATIBILITY_THRESHOLD, CompatibilityCoefficients, compatibility_distance,
    compatibility_distance_genes,
};
pub use error::{GenomeError, TrackerError, VariationConfigError};
pub use genome::{
    BIAS_ID, ConnGene, FIRST_HIDDEN_ID, Genome, Layer, MAX_GENES, NUM_INPUTS, NodeGene,
    OUTPUT_ACTIVATION, OUTPUT_ID,
};
pub use innovation::{InnovationTracker, SplitRecord};
pub use variation::{KEEP_DISABLED_PROB, MutationReport, vary};
