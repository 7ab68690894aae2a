//! The optional panmictic incubation EA that breeds the initial population
//! before the spatial run (docs/method.md section 7): tournament selection, elitism
//! and variation on directional fitness.

use config::ExperimentConfig;
use neat::{Genome, InnovationTracker};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::engine::{EngineError, EvalPurpose, Evaluate, IncubationReport, checked, zero_diverged};
use crate::stats::summary;

/// The panmictic incubation EA: tournament selection (k), elitism, variation,
/// on directional fitness. Returns the final population, best first.
pub(crate) fn incubate(
    config: &ExperimentConfig,
    mut genomes: Vec<Genome>,
    tracker: &mut InnovationTracker,
    rng: &mut ChaCha8Rng,
    eval: &mut impl Evaluate,
    reports: &mut Vec<IncubationReport>,
) -> Result<Vec<Genome>, EngineError> {
    let inc = &config.incubation;
    let n = genomes.len();
    let refs: Vec<&Genome> = genomes.iter().collect();
    let mut fitness = checked(
        eval.evaluate(&refs, EvalPurpose::Incubation)?,
        n,
        "evaluate",
    )?;
    zero_diverged(&mut fitness);
    for g in 1..=inc.generations {
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| rank(fitness[b], fitness[a]).then(a.cmp(&b)));
        let elites: Vec<usize> = order.iter().copied().take(inc.elitism.min(n)).collect();
        let mut next: Vec<Genome> = elites.iter().map(|&i| genomes[i].clone()).collect();
        let mut next_fitness: Vec<f64> = elites.iter().map(|&i| fitness[i]).collect();
        let mut children = Vec::new();
        while next.len() + children.len() < n {
            let a = tournament(&fitness, inc.tournament, rng);
            let b = tournament(&fitness, inc.tournament, rng);
            children.push(neat::vary(
                &genomes[a],
                fitness[a],
                &genomes[b],
                fitness[b],
                &config.variation,
                tracker,
                rng,
            ));
        }
        let refs: Vec<&Genome> = children.iter().collect();
        let mut child_fitness = checked(
            eval.evaluate(&refs, EvalPurpose::Incubation)?,
            children.len(),
            "evaluate",
        )?;
        zero_diverged(&mut child_fitness);
        next.extend(children);
        next_fitness.extend(child_fitness);
        genomes = next;
        fitness = next_fitness;
        let finite: Vec<f64> = fitness.iter().copied().filter(|f| f.is_finite()).collect();
        let (_, mean, best, _) = summary(&finite);
        reports.push(IncubationReport {
            generation: g,
            best,
            mean,
        });
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| rank(fitness[b], fitness[a]).then(a.cmp(&b)));
    Ok(order.into_iter().map(|i| genomes[i].clone()).collect())
}

/// Ordering of fitness values with NaN lowest.
fn rank(a: f64, b: f64) -> std::cmp::Ordering {
    match (a.is_nan(), b.is_nan()) {
        (true, true) => std::cmp::Ordering::Equal,
        (true, false) => std::cmp::Ordering::Less,
        (false, true) => std::cmp::Ordering::Greater,
        _ => a.total_cmp(&b),
    }
}

/// Index of the fittest of `k` uniform draws (with replacement).
fn tournament(fitness: &[f64], k: usize, rng: &mut impl Rng) -> usize {
    let mut best = rng.random_range(0..fitness.len());
    for _ in 1..k.max(1) {
        let c = rng.random_range(0..fitness.len());
        if rank(fitness[c], fitness[best]) == std::cmp::Ordering::Greater {
            best = c;
        }
    }
    best
}
