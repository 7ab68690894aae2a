//! In-memory runs and sweeps for the unit tests: no folder, the same
//! [`Sweep`] that [`Sweep::read`] makes.

use std::path::{Path, PathBuf};

use record::Outcome;

use crate::records::{Generations, RunData, RunSummary};
use crate::sweep::{Axis, RunStatus, Sweep, SweepRunSpec, SweepSpec};

/// A finished run: one `generations.csv` row per `(population,
/// fitness_mean, fitness_max)` (NaN written as an empty field), its
/// summary's best fitness the largest `fitness_max`.
pub(crate) fn run(outcome: Outcome, final_population: usize, rows: &[(f64, f64, f64)]) -> RunData {
    let field = |x: f64| {
        if x.is_nan() {
            String::new()
        } else {
            x.to_string()
        }
    };
    let mut csv = String::from("generation,population,fitness_mean,fitness_max\n");
    for (g, (pop, mean, max)) in rows.iter().enumerate() {
        csv.push_str(&format!("{g},{pop},{},{}\n", field(*mean), field(*max)));
    }
    let best = rows
        .iter()
        .map(|r| r.2)
        .filter(|x| !x.is_nan())
        .fold(f64::NAN, f64::max);
    RunData {
        dir: PathBuf::from("run"),
        summary: Some(RunSummary {
            outcome,
            last_generation: rows.len().saturating_sub(1) as u64,
            seed: None,
            best_fitness: best,
            best_genome_id: None,
            wall_s: 1.0,
            generations_planned: None,
            final_population,
        }),
        generations: Generations::parse(Path::new("generations.csv"), &csv).unwrap(),
        diversity: Vec::new(),
    }
}

/// A run with only an outcome (three generations of 10 robots, fitness
/// 0.5, then the final population its outcome implies).
pub(crate) fn outcome_run(outcome: Outcome) -> RunData {
    let end = match outcome {
        Outcome::Extinct => 0,
        Outcome::Exploded => 100,
        Outcome::Completed => 10,
    };
    let last = if end == 0 {
        (0.0, f64::NAN, f64::NAN)
    } else {
        (end as f64, 0.5, 0.6)
    };
    run(outcome, end, &[(10.0, 0.5, 0.6), (10.0, 0.5, 0.6), last])
}

fn yaml(s: &str) -> serde_yaml::Value {
    serde_yaml::from_str(s).unwrap()
}

/// The sweep of `axes` (key, values) holding `runs` (each run's values in
/// axes order), seeds numbered per cell from 1.
pub(crate) fn sweep(axes: &[(&str, &[&str])], runs: Vec<(Vec<&str>, RunData)>) -> Sweep {
    let mut specs = Vec::new();
    let mut statuses = Vec::new();
    for (index, (values, data)) in runs.into_iter().enumerate() {
        let seed = specs
            .iter()
            .filter(|s: &&SweepRunSpec| {
                s.values
                    .iter()
                    .map(crate::sweep::value_label)
                    .eq(values.iter().map(|v| v.to_string()))
            })
            .count() as u64
            + 1;
        specs.push(SweepRunSpec {
            index,
            dir: format!("run{index:03}"),
            seed,
            sets: axes
                .iter()
                .zip(&values)
                .map(|((k, _), v)| format!("{k}={v}"))
                .collect(),
            values: values.iter().map(|v| yaml(v)).collect(),
        });
        statuses.push(RunStatus::Finished(Box::new(data)));
    }
    let spec = SweepSpec {
        name: "test".to_owned(),
        base: None,
        base_config: serde_yaml::Value::Null,
        axes: axes
            .iter()
            .map(|(k, v)| Axis {
                key: (*k).to_owned(),
                values: v.iter().map(|x| yaml(x)).collect(),
            })
            .collect(),
        seeds: vec![1, 2],
        runs: specs,
    };
    Sweep::assemble(Path::new("sweep"), spec, statuses)
}
