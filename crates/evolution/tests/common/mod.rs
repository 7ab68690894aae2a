//! What the engine's test suites share: a deterministic fake evaluation.

use evolution::{EngineError, EvalPurpose, Evaluate};
use neat::Genome;

/// Fitness = sum of |weights|: deterministic and genome-dependent.
pub struct FakeEval;

impl Evaluate for FakeEval {
    fn evaluate(
        &mut self,
        genomes: &[&Genome],
        _purpose: EvalPurpose,
    ) -> Result<Vec<f64>, EngineError> {
        Ok(genomes
            .iter()
            .map(|g| g.conns().iter().map(|c| c.weight.abs()).sum())
            .collect())
    }
}
