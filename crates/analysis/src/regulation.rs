//! The success test of population regulation (configs/README.md, "Beyond
//! the paper"), per cell of a sweep:
//!
//! - **in band**: every generation's population (after death selection)
//!   is within [N*/2, 2 N*], and the run reached its last planned
//!   generation (an extinct or exploded run is not in band);
//! - **fitness gain**: the last generation's mean fitness over generation
//!   1's, at least [`GAIN`];
//! - **best vs reference**: the last generation's best fitness over the
//!   reference's (the median, over the reference sweep's runs, of their best
//!   at the same generation), at least [`BEST_RATIO`].
//!
//! A run **passes** when all three hold; the cell passes when at least
//! [`PASS_FRACTION`] of its finished runs pass (5 of 6 seeds). Every number
//! is over finished, readable runs only.

use crate::records::RunData;
use crate::stats;
use crate::sweep::Sweep;
use crate::tables::{Table, csv_float, fmt_float};
use record::Outcome;

/// The fitness gain asked for: last mean over generation 1's mean.
pub const GAIN: f64 = 2.0;
/// The best fitness asked for, as a fraction of the reference's.
pub const BEST_RATIO: f64 = 0.75;
/// The fraction of a cell's runs that must pass.
pub const PASS_FRACTION: f64 = 5.0 / 6.0;

/// The reference's best fitness per generation: the median over its runs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Reference {
    /// Its name (the reference sweep's).
    pub name: String,
    /// Median best fitness at generation g (index g); NaN where no run has
    /// that generation.
    pub best: Vec<f64>,
}

impl Reference {
    /// The reference made of every finished run of `sweep`.
    pub fn of(sweep: &Sweep) -> Self {
        let runs: Vec<&RunData> = sweep.runs.iter().filter_map(|r| r.status.data()).collect();
        let len = runs.iter().map(|r| r.generations.len()).max().unwrap_or(0);
        let best = (0..len)
            .map(|g| {
                let xs: Vec<f64> = runs
                    .iter()
                    .filter_map(|r| at_generation(r, "fitness_max", g))
                    .collect();
                stats::quantile(&stats::finite(xs), 0.5)
            })
            .collect();
        Self {
            name: sweep.spec.name.clone(),
            best,
        }
    }

    /// The reference's best at generation `g` (NaN when it has none).
    pub fn best_at(&self, g: usize) -> f64 {
        self.best.get(g).copied().unwrap_or(f64::NAN)
    }
}

/// The value of `column` in the row of generation `g`.
fn at_generation(run: &RunData, column: &str, g: usize) -> Option<f64> {
    let gens = run.generations.generation();
    let row = gens.iter().position(|&x| x == g as f64)?;
    run.generations.column(column).map(|c| c[row])
}

/// The test of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunVerdict {
    /// The run's seed.
    pub seed: Option<u64>,
    /// How it ended.
    pub outcome: Outcome,
    /// The last generation it finished.
    pub last_generation: u64,
    /// Robots alive at the end.
    pub final_population: usize,
    /// Smallest and largest population over its generations.
    pub population_range: (f64, f64),
    /// Every generation in band and the run complete.
    pub in_band: bool,
    /// Last mean fitness over generation 1's (NaN when either is missing).
    pub gain: f64,
    /// Last best fitness over the reference's at that generation.
    pub best_ratio: f64,
}

impl RunVerdict {
    /// Whether the run passes all three conditions.
    pub fn passes(&self) -> bool {
        self.in_band && self.gain >= GAIN && self.best_ratio >= BEST_RATIO
    }
}

/// The test of one cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellVerdict {
    /// The cell's label.
    pub cell: String,
    /// Its finished runs, in sweep order.
    pub runs: Vec<RunVerdict>,
}

impl CellVerdict {
    /// Runs that pass.
    pub fn passing(&self) -> usize {
        self.runs.iter().filter(|r| r.passes()).count()
    }

    /// Runs that must pass for the cell to pass.
    pub fn needed(&self) -> usize {
        (PASS_FRACTION * self.runs.len() as f64 - 1e-9).ceil() as usize
    }

    /// Whether the cell passes (never without runs).
    pub fn passes(&self) -> bool {
        !self.runs.is_empty() && self.passing() >= self.needed()
    }

    fn count(&self, o: Outcome) -> usize {
        self.runs.iter().filter(|r| r.outcome == o).count()
    }
}

/// Tests one run against the target population and the reference.
pub fn run_verdict(run: &RunData, target: f64, reference: &Reference) -> RunVerdict {
    let (outcome, last_generation, final_population, planned) = match &run.summary {
        Some(s) => (
            s.outcome,
            s.last_generation,
            s.final_population,
            s.generations_planned,
        ),
        None => (Outcome::Completed, 0, 0, None),
    };
    let pops = run.generations.column_or_nan("population");
    let lo = stats::min(&pops);
    let hi = stats::max(&pops);
    let complete = outcome == Outcome::Completed
        && planned.is_none_or(|p| last_generation >= p)
        && run.summary.is_some();
    let in_band = complete
        && !pops.is_empty()
        && pops.iter().all(|&n| n >= target / 2.0 && n <= 2.0 * target);
    let last = last_generation as usize;
    let mean = |g| at_generation(run, "fitness_mean", g).unwrap_or(f64::NAN);
    let best = at_generation(run, "fitness_max", last).unwrap_or(f64::NAN);
    RunVerdict {
        seed: run.summary.as_ref().and_then(|s| s.seed),
        outcome,
        last_generation,
        final_population,
        population_range: (lo, hi),
        in_band,
        gain: mean(last) / mean(1),
        best_ratio: best / reference.best_at(last),
    }
}

/// The test of every cell of `sweep` against target population `target`
/// (N*) and `reference`.
pub fn verdicts(sweep: &Sweep, target: f64, reference: &Reference) -> Vec<CellVerdict> {
    (0..sweep.cells.len())
        .map(|c| CellVerdict {
            cell: sweep.cells[c].label(&sweep.spec.axes),
            runs: sweep
                .finished_of(c)
                .map(|r| run_verdict(r, target, reference))
                .collect(),
        })
        .collect()
}

/// One row per cell: outcomes, the three conditions' counts, medians of
/// the final population, gain and best ratio, and the verdict.
pub fn verdict_table(name: &str, cells: &[CellVerdict], human: bool) -> Table {
    let num = |x: f64, d: usize| if human { fmt_float(x, d) } else { csv_float(x) };
    let header = [
        "operator",
        "cell",
        "runs",
        "completed",
        "extinct",
        "exploded",
        "in_band",
        "gain_ok",
        "best_ok",
        "passing",
        "needed",
        "final_population_median",
        "gain_median",
        "best_ratio_median",
        "verdict",
    ];
    let rows = cells
        .iter()
        .map(|c| {
            let med = |f: fn(&RunVerdict) -> f64| {
                stats::quantile(&stats::finite(c.runs.iter().map(f)), 0.5)
            };
            vec![
                name.to_owned(),
                c.cell.clone(),
                c.runs.len().to_string(),
                c.count(Outcome::Completed).to_string(),
                c.count(Outcome::Extinct).to_string(),
                c.count(Outcome::Exploded).to_string(),
                c.runs.iter().filter(|r| r.in_band).count().to_string(),
                c.runs.iter().filter(|r| r.gain >= GAIN).count().to_string(),
                c.runs
                    .iter()
                    .filter(|r| r.best_ratio >= BEST_RATIO)
                    .count()
                    .to_string(),
                c.passing().to_string(),
                c.needed().to_string(),
                num(med(|r| r.final_population as f64), 1),
                num(med(|r| r.gain), 2),
                num(med(|r| r.best_ratio), 2),
                if c.passes() { "pass" } else { "fail" }.to_owned(),
            ]
        })
        .collect();
    Table {
        header: header.iter().map(|s| (*s).to_owned()).collect(),
        rows,
    }
}

/// One row per run, for the report's detail table.
pub fn run_verdict_table(cells: &[CellVerdict], human: bool) -> Table {
    let num = |x: f64, d: usize| if human { fmt_float(x, d) } else { csv_float(x) };
    let header = [
        "cell",
        "seed",
        "outcome",
        "last_generation",
        "population_min",
        "population_max",
        "in_band",
        "gain",
        "best_ratio",
        "passes",
    ];
    let rows = cells
        .iter()
        .flat_map(|c| {
            c.runs.iter().map(|r| {
                vec![
                    c.cell.clone(),
                    r.seed.map_or_else(String::new, |s| s.to_string()),
                    crate::tables::outcome_name(r.outcome).to_owned(),
                    r.last_generation.to_string(),
                    num(r.population_range.0, 0),
                    num(r.population_range.1, 0),
                    r.in_band.to_string(),
                    num(r.gain, 2),
                    num(r.best_ratio, 2),
                    r.passes().to_string(),
                ]
            })
        })
        .collect();
    Table {
        header: header.iter().map(|s| (*s).to_owned()).collect(),
        rows,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::{Generations, RunSummary};
    use std::path::PathBuf;

    fn run(pops: &[f64], means: &[f64], bests: &[f64], outcome: Outcome) -> RunData {
        let mut csv = String::from("generation,population,fitness_mean,fitness_max\n");
        for g in 0..pops.len() {
            csv.push_str(&format!("{g},{},{},{}\n", pops[g], means[g], bests[g]));
        }
        let generations = Generations::parse(&PathBuf::from("g.csv"), &csv).unwrap();
        RunData {
            dir: PathBuf::from("r"),
            summary: Some(RunSummary {
                outcome,
                last_generation: pops.len() as u64 - 1,
                seed: Some(1),
                best_fitness: 1.0,
                best_genome_id: None,
                wall_s: 1.0,
                generations_planned: Some(3),
                final_population: *pops.last().unwrap() as usize,
            }),
            generations,
            diversity: Vec::new(),
        }
    }

    fn reference() -> Reference {
        Reference {
            name: "ref".into(),
            best: vec![0.5, 0.6, 0.8, 1.0],
        }
    }

    #[test]
    fn a_stable_climbing_run_passes() {
        let r = run(
            &[20.0, 22.0, 18.0, 20.0],
            &[0.1, 0.2, 0.3, 0.5],
            &[0.5, 0.6, 0.7, 0.8],
            Outcome::Completed,
        );
        let v = run_verdict(&r, 20.0, &reference());
        assert!(v.in_band);
        assert!((v.gain - 2.5).abs() < 1e-12);
        assert!((v.best_ratio - 0.8).abs() < 1e-12);
        assert!(v.passes());
        assert_eq!(v.population_range, (18.0, 22.0));
    }

    #[test]
    fn each_condition_fails_on_its_own() {
        let refr = reference();
        // One generation below N*/2.
        let low = run(
            &[20.0, 9.0, 18.0, 20.0],
            &[0.1, 0.2, 0.3, 0.5],
            &[0.5, 0.6, 0.7, 0.8],
            Outcome::Completed,
        );
        assert!(!run_verdict(&low, 20.0, &refr).in_band);
        // 2 N* is allowed, above it is not.
        let high = run(
            &[20.0, 40.0, 41.0, 20.0],
            &[0.1, 0.2, 0.3, 0.5],
            &[0.5, 0.6, 0.7, 0.8],
            Outcome::Completed,
        );
        assert!(!run_verdict(&high, 20.0, &refr).in_band);
        // Gain just under 2.
        let flat = run(
            &[20.0; 4],
            &[0.1, 0.2, 0.3, 0.399],
            &[0.5, 0.6, 0.7, 0.8],
            Outcome::Completed,
        );
        let v = run_verdict(&flat, 20.0, &refr);
        assert!(v.in_band && !v.passes() && v.gain < GAIN);
        // Best under 75% of the reference's.
        let weak = run(
            &[20.0; 4],
            &[0.1, 0.2, 0.3, 0.5],
            &[0.5, 0.6, 0.7, 0.74],
            Outcome::Completed,
        );
        assert!(!run_verdict(&weak, 20.0, &refr).passes());
        // An extinct run is never in band, even if its rows were.
        let dead = run(
            &[20.0, 20.0, 20.0, 20.0],
            &[0.1, 0.2, 0.3, 0.5],
            &[0.5, 0.6, 0.7, 0.8],
            Outcome::Extinct,
        );
        assert!(!run_verdict(&dead, 20.0, &refr).in_band);
    }

    #[test]
    fn a_cell_needs_five_of_six() {
        let ok = run_verdict(
            &run(
                &[20.0; 4],
                &[0.1, 0.2, 0.3, 0.5],
                &[0.5, 0.6, 0.7, 0.8],
                Outcome::Completed,
            ),
            20.0,
            &reference(),
        );
        let bad = RunVerdict {
            in_band: false,
            ..ok.clone()
        };
        let mut cell = CellVerdict {
            cell: "all runs".into(),
            runs: vec![ok.clone(); 5],
        };
        cell.runs.push(bad.clone());
        assert_eq!(cell.needed(), 5);
        assert!(cell.passes());
        cell.runs[0] = bad;
        assert!(!cell.passes());
        let t = verdict_table("op", &[cell], true);
        assert_eq!(t.rows[0][9], "4");
        assert_eq!(t.rows[0].last().unwrap(), "fail");
        assert!(
            !CellVerdict {
                cell: String::new(),
                runs: vec![]
            }
            .passes()
        );
    }
}
