//! `summary.json`: how the run ended.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::RecordError;
use crate::provenance::Provenance;

/// The file name of the run summary.
pub const SUMMARY_FILE: &str = "summary.json";

/// How a run ended (docs/method.md section 10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// All planned generations ran.
    Completed,
    /// The population died out.
    Extinct,
    /// The population grew past its cap.
    Exploded,
}

/// The summary of a finished run, written once at the end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// How the run ended.
    pub outcome: Outcome,
    /// The last generation that finished.
    pub last_generation: u64,
    /// The seed of the run.
    pub seed: u64,
    /// The best fitness seen during the run. NaN (no robot was ever
    /// evaluated) is written as JSON `null`.
    #[serde(with = "nan_as_null")]
    pub best_fitness: f64,
    /// The genome id of the robot with [`Summary::best_fitness`].
    pub best_genome_id: u64,
    /// Wall-clock seconds the run took.
    pub wall_s: f64,
    /// Generations the config asked for.
    pub generations_planned: u64,
    /// Robots alive at the end.
    pub final_population: usize,
    /// What made the run: every session, the last one ended now (absent in
    /// the summaries of older versions and of runs started without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
}

/// serde_json writes NaN as `null` but refuses to read `null` into an
/// `f64`; this makes the summary round-trip.
mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else {
            s.serialize_none()
        }
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// Reads `summary.json` of the run in `dir`.
pub fn read_summary(dir: impl AsRef<Path>) -> Result<Summary, RecordError> {
    let path = dir.as_ref().join(SUMMARY_FILE);
    let text = std::fs::read(&path).map_err(RecordError::io(&path))?;
    serde_json::from_slice(&text).map_err(RecordError::json(&path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcome_names_are_lowercase() {
        for (o, name) in [
            (Outcome::Completed, "\"completed\""),
            (Outcome::Extinct, "\"extinct\""),
            (Outcome::Exploded, "\"exploded\""),
        ] {
            assert_eq!(serde_json::to_string(&o).unwrap(), name);
            assert_eq!(serde_json::from_str::<Outcome>(name).unwrap(), o);
        }
    }

    #[test]
    fn nan_best_fitness_round_trips_as_null() {
        let s = Summary {
            outcome: Outcome::Extinct,
            last_generation: 3,
            seed: 7,
            best_fitness: f64::NAN,
            best_genome_id: 0,
            wall_s: 1.5,
            generations_planned: 100,
            final_population: 0,
            provenance: None,
        };
        let text = serde_json::to_string(&s).unwrap();
        assert!(text.contains("\"best_fitness\":null"), "{text}");
        let back: Summary = serde_json::from_str(&text).unwrap();
        assert!(back.best_fitness.is_nan());
    }
}
