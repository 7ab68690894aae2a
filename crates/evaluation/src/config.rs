//! Settings of an isolated evaluation.

use arena::TIMESTEP;
use controller::DirectionFrame;
use serde::{Deserialize, Serialize};

use crate::error::EvalConfigError;

/// Which fitness function (docs/method.md section 6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitnessKind {
    /// f = |x_end - x_start|, planar torso displacement, m. The direction
    /// inputs are (0, 0) throughout.
    #[default]
    Distance,
    /// f = d_total * (1 + w_progress * b): path length, rewarded for net
    /// progress toward the target. The direction inputs point at the target.
    Directional,
    /// The authors' isolated evaluation: the robot is dropped with its
    /// body origin at [`DROP_HEIGHT`] (yaw 0), toward a target at a uniform
    /// random distance in [5, 10] m and a uniform random world direction
    /// (drawn from the run's seed and the genome's fingerprint, so a genome
    /// always meets the same target), with world-frame direction inputs
    /// toward it; f = |E - S| + w_progress (|T - S| - |T - E|), 3-D
    /// distances between core-box centres (S at the drop, before the fall;
    /// T at the height of S), 0 when |E - S| <= 0.01 m. A robot that never
    /// moves scores about 0.4 (its fall).
    DropDirectional,
}

/// Body-origin height of the drop of [`FitnessKind::DropDirectional`], m.
pub const DROP_HEIGHT: f64 = 0.5;
/// Range of the random target distance of [`FitnessKind::DropDirectional`], m.
pub const DROP_TARGET_DISTANCE: [f64; 2] = [5.0, 10.0];

/// Settings of an isolated evaluation. Parsed strictly (unknown keys are
/// errors, missing keys take the defaults below); check with
/// [`EvalConfig::validate`] before use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalConfig {
    /// Simulated length of the run, seconds (default 30). Rounded to a
    /// whole number of physics steps of [`arena::TIMESTEP`] = 0.002 s.
    pub duration_s: f64,
    /// Fitness function (default `distance`).
    pub fitness: FitnessKind,
    /// Weight of the progress bias b in the directional fitness,
    /// dimensionless, >= 0 (default 1.0: a run straight at the target
    /// scores twice its path length).
    pub w_progress: f64,
    /// Directional target relative to the start position, [m, m] in the
    /// world frame (default [5.0, 0.0]: 5 m along world +x). The robot
    /// starts at the origin with yaw 0, so this is also the target's world
    /// position. Used only by the directional fitness.
    pub target_offset: [f64; 2],
    /// Frame of the direction inputs (default `world`: the world frame, as
    /// in the paper's formulas; `heading`: the robot's own frame).
    pub frame: DirectionFrame,
    /// Control decimation k: the controller is stepped every k physics
    /// steps and its targets held in between (default 1: every step).
    pub decimation: u32,
    /// Physics steps between sensing and actuation, 0 or 1 (default 0):
    /// with 1 the targets computed from the state at step k drive the
    /// robot from step k + 1 on (step k runs on the previous targets). Not
    /// a key of its own: the runner sets it from the experiment's
    /// `window.actuation_delay_steps`, so the evaluated robot is the one
    /// of the mating window.
    #[serde(skip)]
    pub actuation_delay_steps: u32,
    /// The run's seed, from which the random targets of
    /// [`FitnessKind::DropDirectional`] are drawn. Not a key of its own:
    /// the runner sets it from the experiment's `seed`.
    #[serde(skip)]
    pub seed: u64,
    /// Interval between trajectory samples, seconds (default 1.0). The
    /// torso position is recorded at t = 0 and every interval after,
    /// rounded to a whole number of physics steps.
    pub trajectory_interval_s: f64,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            duration_s: 30.0,
            fitness: FitnessKind::Distance,
            w_progress: 1.0,
            target_offset: [5.0, 0.0],
            frame: DirectionFrame::World,
            decimation: 1,
            actuation_delay_steps: 0,
            seed: 0,
            trajectory_interval_s: 1.0,
        }
    }
}

/// Longest accepted evaluation, seconds (one simulated day).
const MAX_DURATION_S: f64 = 86_400.0;

fn bad(key: &'static str, value: impl std::fmt::Debug, allowed: &'static str) -> EvalConfigError {
    EvalConfigError {
        key,
        value: format!("{value:?}"),
        allowed,
    }
}

impl EvalConfig {
    /// Checks every value; the error names the first bad key, its value and
    /// the allowed range.
    pub fn validate(&self) -> Result<(), EvalConfigError> {
        let d = self.duration_s;
        if !(TIMESTEP..=MAX_DURATION_S).contains(&d) {
            return Err(bad(
                "duration_s",
                d,
                "must be a number of seconds in [0.002, 86400] (at least one physics step)",
            ));
        }
        if !(self.w_progress.is_finite() && self.w_progress >= 0.0) {
            return Err(bad(
                "w_progress",
                self.w_progress,
                "must be a finite number >= 0",
            ));
        }
        let [tx, ty] = self.target_offset;
        if !(tx.is_finite() && ty.is_finite()) {
            return Err(bad(
                "target_offset",
                self.target_offset,
                "must be two finite numbers [x, y] in metres",
            ));
        }
        if self.fitness == FitnessKind::Directional && tx == 0.0 && ty == 0.0 {
            return Err(bad(
                "target_offset",
                self.target_offset,
                "must be nonzero with fitness = directional (it sets the target direction)",
            ));
        }
        if self.decimation == 0 {
            return Err(bad(
                "decimation",
                self.decimation,
                "must be an integer >= 1 (physics steps per controller step)",
            ));
        }
        if self.actuation_delay_steps > 1 {
            return Err(bad(
                "actuation_delay_steps",
                self.actuation_delay_steps,
                "must be 0 or 1 (physics steps between sensing and actuation)",
            ));
        }
        let i = self.trajectory_interval_s;
        if !(i.is_finite() && i >= TIMESTEP) {
            return Err(bad(
                "trajectory_interval_s",
                i,
                "must be a finite number of seconds >= 0.002 (one physics step)",
            ));
        }
        Ok(())
    }

    /// Number of physics steps of the run (valid config: >= 1).
    pub fn steps(&self) -> u64 {
        ((self.duration_s / TIMESTEP).round() as u64).max(1)
    }

    /// Physics steps between trajectory samples (valid config: >= 1).
    pub fn trajectory_every(&self) -> u64 {
        ((self.trajectory_interval_s / TIMESTEP).round() as u64).max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_parse_from_empty_and_validate() {
        let cfg: EvalConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(cfg, EvalConfig::default());
        cfg.validate().unwrap();
        assert_eq!(cfg.steps(), 15_000);
        assert_eq!(cfg.trajectory_every(), 500);
    }

    #[test]
    fn strict_parse() {
        assert!(serde_json::from_str::<EvalConfig>(r#"{"duration":30}"#).is_err());
        assert!(serde_json::from_str::<EvalConfig>(r#"{"fitness":"speed"}"#).is_err());
        let cfg: EvalConfig = serde_json::from_str(
            r#"{"fitness":"directional","frame":"world","target_offset":[0,-3],"decimation":4}"#,
        )
        .unwrap();
        assert_eq!(cfg.fitness, FitnessKind::Directional);
        assert_eq!(cfg.frame, DirectionFrame::World);
        assert_eq!(cfg.target_offset, [0.0, -3.0]);
        assert_eq!(cfg.decimation, 4);
        cfg.validate().unwrap();
    }

    #[test]
    fn bad_values_name_their_key() {
        let base = EvalConfig::default();
        let cases: Vec<(EvalConfig, &str)> = vec![
            (
                EvalConfig {
                    duration_s: 0.0,
                    ..base.clone()
                },
                "duration_s",
            ),
            (
                EvalConfig {
                    duration_s: f64::NAN,
                    ..base.clone()
                },
                "duration_s",
            ),
            (
                EvalConfig {
                    duration_s: 1e9,
                    ..base.clone()
                },
                "duration_s",
            ),
            (
                EvalConfig {
                    w_progress: -1.0,
                    ..base.clone()
                },
                "w_progress",
            ),
            (
                EvalConfig {
                    target_offset: [f64::INFINITY, 0.0],
                    ..base.clone()
                },
                "target_offset",
            ),
            (
                EvalConfig {
                    fitness: FitnessKind::Directional,
                    target_offset: [0.0, 0.0],
                    ..base.clone()
                },
                "target_offset",
            ),
            (
                EvalConfig {
                    decimation: 0,
                    ..base.clone()
                },
                "decimation",
            ),
            (
                EvalConfig {
                    trajectory_interval_s: 0.0,
                    ..base.clone()
                },
                "trajectory_interval_s",
            ),
        ];
        for (cfg, key) in cases {
            let err = cfg.validate().expect_err(key);
            assert_eq!(err.key, key);
            let msg = err.to_string();
            assert!(msg.starts_with(&format!("evaluation.{key} = ")), "{msg}");
            assert!(msg.contains("must be"), "{msg}");
        }
        // A zero target is fine for the distance fitness (it is unused).
        EvalConfig {
            target_offset: [0.0, 0.0],
            ..base
        }
        .validate()
        .unwrap();
    }
}
