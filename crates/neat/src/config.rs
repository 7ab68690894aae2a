//! Rates and strengths of the variation operators.

use serde::{Deserialize, Serialize};

use crate::error::VariationConfigError;

/// Rates and strengths of initialization, crossover and mutation
/// (docs/method.md section 3 and 8 defaults). Parsed strictly; call
/// [`VariationConfig::validate`] before use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VariationConfig {
    /// Probability that an offspring is a crossover of its two parents
    /// (otherwise a clone of one of them, picked at random).
    pub crossover_prob: f64,
    /// Probability that a connection weight (each on its own, enabled or
    /// not) gets a N(0, `weight_mutation_sigma`) increment.
    pub weight_mutation_prob: f64,
    /// Standard deviation of a weight perturbation.
    pub weight_mutation_sigma: f64,
    /// Every weight an operator makes (initial, added, perturbed) is
    /// clipped to [-`weight_limit`, `weight_limit`] (docs/method.md section 3: 3.0).
    pub weight_limit: f64,
    /// Probability of one add-connection mutation per offspring.
    pub add_connection_prob: f64,
    /// Probability of one add-node mutation per offspring.
    pub add_node_prob: f64,
    /// Standard deviation of initial weights and of the weight of a
    /// connection added by mutation (mean 0).
    pub init_weight_sigma: f64,
    /// Probability that a random initial genome gets 1 or 2 (equally
    /// likely) hidden nodes.
    pub init_hidden_prob: f64,
}

impl Default for VariationConfig {
    fn default() -> Self {
        VariationConfig {
            crossover_prob: 0.9,
            weight_mutation_prob: 0.8,
            weight_mutation_sigma: 0.5,
            weight_limit: 3.0,
            add_connection_prob: 0.05,
            add_node_prob: 0.03,
            init_weight_sigma: 3.0,
            init_hidden_prob: 0.5,
        }
    }
}

impl VariationConfig {
    /// Checks that probabilities are in [0, 1] and standard deviations
    /// finite and non-negative. (Operators never panic on an unchecked
    /// config either: a probability outside [0, 1] acts as clamped, an
    /// unusable sigma as 0.)
    pub fn validate(&self) -> Result<(), VariationConfigError> {
        let probabilities = [
            ("crossover_prob", self.crossover_prob),
            ("weight_mutation_prob", self.weight_mutation_prob),
            ("add_connection_prob", self.add_connection_prob),
            ("add_node_prob", self.add_node_prob),
            ("init_hidden_prob", self.init_hidden_prob),
        ];
        for (field, value) in probabilities {
            if !(0.0..=1.0).contains(&value) {
                return Err(VariationConfigError::Probability { field, value });
            }
        }
        let sigmas = [
            ("weight_mutation_sigma", self.weight_mutation_sigma),
            ("init_weight_sigma", self.init_weight_sigma),
        ];
        for (field, value) in sigmas {
            if !value.is_finite() || value < 0.0 {
                return Err(VariationConfigError::Sigma { field, value });
            }
        }
        if !(self.weight_limit.is_finite() && self.weight_limit > 0.0) {
            return Err(VariationConfigError::WeightLimit(self.weight_limit));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_spec_and_valid() {
        let c = VariationConfig::default();
        assert_eq!(c.crossover_prob, 0.9);
        assert_eq!(c.weight_mutation_prob, 0.8);
        assert_eq!(c.weight_mutation_sigma, 0.5);
        assert_eq!(c.add_connection_prob, 0.05);
        assert_eq!(c.add_node_prob, 0.03);
        assert_eq!(c.init_weight_sigma, 3.0);
        assert!(c.validate().is_ok());
        let parsed: VariationConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(parsed, c);
        assert!(serde_json::from_str::<VariationConfig>(r#"{"typo":1}"#).is_err());
    }

    #[test]
    fn rejects_bad_values() {
        let c = VariationConfig {
            add_node_prob: 1.5,
            ..Default::default()
        };
        assert!(matches!(
            c.validate(),
            Err(VariationConfigError::Probability {
                field: "add_node_prob",
                ..
            })
        ));
        let c = VariationConfig {
            weight_mutation_sigma: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(
            c.validate(),
            Err(VariationConfigError::Sigma { .. })
        ));
    }
}
