//! The open-loop sine gait: joint targets from simulation time alone, no
//! sensing and no genome. A slot configured to run it (`slots.open_loop`)
//! moves the same way in every window and in both drivers; it is also the
//! reference an external ROS 2 node can reproduce exactly (the formula
//! below, in IEEE doubles, evaluated left to right).

use serde::{Deserialize, Serialize};

/// Actuators of the gecko (neck, spine, fl_leg, fl_flipper, fr_leg,
/// fr_flipper, bl_leg, br_leg).
pub const GAIT_JOINTS: usize = 8;

/// `target_j(t) = amplitude_rad * sin(TAU * frequency_hz * t + phase_rad[j])`,
/// t the simulation time of the control step, s (stamp nanoseconds / 1e9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaitConfig {
    /// Amplitude of every joint's sine, rad (the arena clamps targets to
    /// the control range).
    pub amplitude_rad: f64,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Phase of each actuator's sine, rad, in actuator order.
    pub phase_rad: Vec<f64>,
}

impl Default for GaitConfig {
    fn default() -> Self {
        // A travelling wave: each actuator a quarter period after the one
        // before.
        Self {
            amplitude_rad: 0.5,
            frequency_hz: 1.0,
            phase_rad: (0..GAIT_JOINTS)
                .map(|j| j as f64 * std::f64::consts::FRAC_PI_2)
                .collect(),
        }
    }
}

/// Why a gait is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GaitError {
    /// Not one phase per actuator.
    #[error("phase_rad has {0} values, expected {GAIT_JOINTS} (one per actuator)")]
    Phases(usize),
    /// A NaN or infinite parameter.
    #[error("{0} must be finite")]
    NotFinite(&'static str),
}

impl GaitConfig {
    /// Check the parameters: one finite phase per actuator, finite
    /// amplitude and frequency.
    pub fn validate(&self) -> Result<(), GaitError> {
        if self.phase_rad.len() != GAIT_JOINTS {
            return Err(GaitError::Phases(self.phase_rad.len()));
        }
        if !self.amplitude_rad.is_finite() {
            return Err(GaitError::NotFinite("amplitude_rad"));
        }
        if !self.frequency_hz.is_finite() {
            return Err(GaitError::NotFinite("frequency_hz"));
        }
        if self.phase_rad.iter().any(|p| !p.is_finite()) {
            return Err(GaitError::NotFinite("phase_rad"));
        }
        Ok(())
    }

    /// The targets at simulation time `t`, s, into `out` (one per
    /// actuator; extra entries of `out` are left alone).
    pub fn targets(&self, t: f64, out: &mut [f64]) {
        for (o, p) in out.iter_mut().zip(&self.phase_rad) {
            *o = self.amplitude_rad * (std::f64::consts::TAU * self.frequency_hz * t + p).sin();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_gait_is_valid_and_follows_the_formula() {
        let g = GaitConfig::default();
        assert_eq!(g.validate(), Ok(()));
        let mut out = [0.0; GAIT_JOINTS];
        g.targets(0.0, &mut out);
        assert_eq!(out[0], 0.0);
        assert!((out[1] - 0.5).abs() < 1e-12);
        let t = 0.123;
        g.targets(t, &mut out);
        for (j, o) in out.iter().enumerate() {
            let want = 0.5
                * (std::f64::consts::TAU * 1.0 * t + j as f64 * std::f64::consts::FRAC_PI_2).sin();
            assert_eq!(o.to_bits(), want.to_bits());
        }
    }

    #[test]
    fn bad_gaits_are_refused() {
        let mut g = GaitConfig::default();
        g.phase_rad.pop();
        assert_eq!(g.validate(), Err(GaitError::Phases(7)));
        let g = GaitConfig {
            amplitude_rad: f64::NAN,
            ..GaitConfig::default()
        };
        assert_eq!(g.validate(), Err(GaitError::NotFinite("amplitude_rad")));
    }
}
