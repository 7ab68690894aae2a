//! The activation functions a CPPN node can carry.

use rand::Rng;
use serde::{Deserialize, Serialize};

/// Activation function of a CPPN node.
///
/// Every function maps a finite input to a finite output (no overflow to
/// infinity, no step discontinuities), so a CPPN with finite weights evaluates
/// to a finite value for finite coordinates unless its sums overflow `f64`.
/// The JSON name of each variant is its lowercase name (`"gauss"`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// `sin(x)`: repetition (HyperNEAT's source of periodic patterns).
    Sin,
    /// `cos(x)`: repetition with a phase shift of `sin`.
    Cos,
    /// `exp(-x^2)`: symmetry around zero.
    Gauss,
    /// Logistic `1 / (1 + exp(-x))`, in (0, 1).
    Sigmoid,
    /// `tanh(x)`, in (-1, 1).
    Tanh,
    /// `|x|`: mirror symmetry.
    Abs,
    /// `x`: linear pass-through (also the output node's activation).
    Identity,
    /// `max(0, x)`.
    Relu,
}

impl Activation {
    /// Every activation, in a fixed order (the order [`Activation::random`]
    /// draws from).
    pub const ALL: [Activation; 8] = [
        Activation::Sin,
        Activation::Cos,
        Activation::Gauss,
        Activation::Sigmoid,
        Activation::Tanh,
        Activation::Abs,
        Activation::Identity,
        Activation::Relu,
    ];

    /// Applies the function to `x`.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Activation::Sin => x.sin(),
            Activation::Cos => x.cos(),
            Activation::Gauss => (-x * x).exp(),
            Activation::Sigmoid => 1.0 / (1.0 + (-x).exp()),
            Activation::Tanh => x.tanh(),
            Activation::Abs => x.abs(),
            Activation::Identity => x,
            Activation::Relu => x.max(0.0),
        }
    }

    /// The JSON name of the activation (`"sin"`, `"gauss"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Activation::Sin => "sin",
            Activation::Cos => "cos",
            Activation::Gauss => "gauss",
            Activation::Sigmoid => "sigmoid",
            Activation::Tanh => "tanh",
            Activation::Abs => "abs",
            Activation::Identity => "identity",
            Activation::Relu => "relu",
        }
    }

    /// Parses a JSON name; `None` when the name is unknown.
    pub fn from_name(name: &str) -> Option<Activation> {
        Activation::ALL.into_iter().find(|a| a.name() == name)
    }

    /// Draws an activation uniformly from [`Activation::ALL`].
    pub fn random(rng: &mut impl Rng) -> Activation {
        Activation::ALL[rng.random_range(0..Activation::ALL.len())]
    }
}

impl std::fmt::Display for Activation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for a in Activation::ALL {
            assert_eq!(Activation::from_name(a.name()), Some(a));
            let json = serde_json::to_string(&a).unwrap();
            assert_eq!(json, format!("\"{}\"", a.name()));
        }
        assert_eq!(Activation::from_name("step"), None);
    }

    #[test]
    fn values_are_finite_for_extreme_finite_inputs() {
        for a in Activation::ALL {
            for x in [-1e300, -1e3, -1.0, 0.0, 1.0, 1e3, 1e300, f64::MAX, f64::MIN] {
                assert!(a.apply(x).is_finite(), "{a}({x})");
            }
        }
        assert_eq!(Activation::Gauss.apply(0.0), 1.0);
        assert_eq!(Activation::Sigmoid.apply(0.0), 0.5);
        assert_eq!(Activation::Relu.apply(-2.0), 0.0);
    }
}
