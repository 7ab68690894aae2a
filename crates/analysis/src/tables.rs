//! The outcome table per cell and the run listing, as CSV and Markdown.
//!
//! Percentages and every statistic are over the cell's **finished,
//! readable** runs; unfinished and unreadable runs are only counted in
//! their own columns. Generations reached is `last_generation` of
//! `summary.json`; final mean fitness is `fitness_mean` of the last
//! generation with a population (an extinct run's last row has none);
//! final population is `final_population` of `summary.json`; matings per
//! robot per generation count each mating for both parents, over the
//! robots of each window.

use std::fmt::Write as _;

use record::Outcome;

use crate::stats;
use crate::sweep::{RunStatus, Sweep};

/// One row of the cell table.
#[derive(Debug, Clone, PartialEq)]
pub struct CellStats {
    /// The cell's value labels, in axes order.
    pub values: Vec<String>,
    /// Runs listed for the cell.
    pub listed: usize,
    /// Finished, readable runs: the denominator of every number below.
    pub runs: usize,
    /// Listed runs that are not finished.
    pub unfinished: usize,
    /// Finished runs whose records do not parse.
    pub unreadable: usize,
    /// Completed runs.
    pub completed: usize,
    /// Extinct runs.
    pub extinct: usize,
    /// Exploded runs.
    pub exploded: usize,
    /// Mean generations reached.
    pub generations_mean: f64,
    /// Most generations reached.
    pub generations_max: f64,
    /// Best fitness over the runs.
    pub best_fitness_max: f64,
    /// Mean over runs of the final mean fitness.
    pub final_fitness_mean: f64,
    /// Sample sd over runs of the final mean fitness.
    pub final_fitness_sd: f64,
    /// Final population: mean over runs.
    pub final_population_mean: f64,
    /// Final population: sample sd over runs.
    pub final_population_sd: f64,
    /// Final population: min over runs.
    pub final_population_min: f64,
    /// Final population: max over runs.
    pub final_population_max: f64,
    /// Mean over runs of the matings per robot per generation
    /// ([`crate::records::RunData::matings_per_robot`]).
    pub matings_per_robot_mean: f64,
}

impl CellStats {
    /// Percentage of `n` in [`CellStats::runs`] (NaN without runs).
    pub fn pct(&self, n: usize) -> f64 {
        if self.runs == 0 {
            f64::NAN
        } else {
            100.0 * n as f64 / self.runs as f64
        }
    }
}

/// The cell table of a sweep, in cell order.
pub fn cell_stats(sweep: &Sweep) -> Vec<CellStats> {
    (0..sweep.cells.len())
        .map(|c| {
            let listed: Vec<_> = sweep.runs_of(c).collect();
            let done: Vec<_> = sweep.finished_of(c).collect();
            let summaries: Vec<_> = done.iter().filter_map(|d| d.summary.as_ref()).collect();
            let count = |o: Outcome| summaries.iter().filter(|s| s.outcome == o).count();
            let gens: Vec<f64> = summaries.iter().map(|s| s.last_generation as f64).collect();
            let best: Vec<f64> = summaries.iter().map(|s| s.best_fitness).collect();
            let fit: Vec<f64> = done.iter().map(|d| d.final_mean_fitness()).collect();
            let pop: Vec<f64> = summaries
                .iter()
                .map(|s| s.final_population as f64)
                .collect();
            CellStats {
                values: sweep.cells[c].values.clone(),
                listed: listed.len(),
                runs: summaries.len(),
                unfinished: listed
                    .iter()
                    .filter(|r| matches!(r.status, RunStatus::Unfinished(_)))
                    .count(),
                unreadable: listed
                    .iter()
                    .filter(|r| matches!(r.status, RunStatus::Unreadable(_)))
                    .count(),
                completed: count(Outcome::Completed),
                extinct: count(Outcome::Extinct),
                exploded: count(Outcome::Exploded),
                generations_mean: stats::mean(&gens),
                generations_max: stats::max(&gens),
                best_fitness_max: stats::max(&best),
                final_fitness_mean: stats::mean(&fit),
                final_fitness_sd: stats::sd(&fit),
                final_population_mean: stats::mean(&pop),
                final_population_sd: stats::sd(&pop),
                final_population_min: stats::min(&pop),
                final_population_max: stats::max(&pop),
                matings_per_robot_mean: stats::mean(
                    &done
                        .iter()
                        .map(|d| d.matings_per_robot())
                        .filter(|r| !r.is_nan())
                        .collect::<Vec<_>>(),
                ),
            }
        })
        .collect()
}

/// A table: a header and rows of already formatted cells.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

/// A float for CSV: shortest round trip, NaN as an empty field.
pub fn csv_float(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x}")
    }
}

/// A float for people: `digits` decimals, NaN as `-`.
pub fn fmt_float(x: f64, digits: usize) -> String {
    if x.is_nan() {
        "-".to_owned()
    } else {
        format!("{x:.digits$}")
    }
}

impl Table {
    /// RFC 4180 CSV, fields quoted where needed.
    pub fn to_csv(&self) -> String {
        let mut out = csv::WriterBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_writer(Vec::new());
        for row in std::iter::once(&self.header).chain(&self.rows) {
            // Writing to memory cannot fail.
            let _ = out.write_record(row);
        }
        String::from_utf8(out.into_inner().unwrap_or_default()).unwrap_or_default()
    }

    /// A GitHub-flavoured Markdown table.
    pub fn to_markdown(&self) -> String {
        let esc = |s: &str| s.replace('|', "\\|");
        let mut out = String::new();
        let _ = writeln!(
            out,
            "| {} |",
            self.header
                .iter()
                .map(|s| esc(s))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        let _ = writeln!(out, "|{}", "---|".repeat(self.header.len()));
        for row in &self.rows {
            let _ = writeln!(
                out,
                "| {} |",
                row.iter().map(|s| esc(s)).collect::<Vec<_>>().join(" | ")
            );
        }
        out
    }
}

/// The cell table for CSV (`human = false`: exact numbers, empty NaN) or
/// for Markdown and HTML (`human = true`: rounded, `-` for NaN).
pub fn cell_table(sweep: &Sweep, cells: &[CellStats], human: bool) -> Table {
    let mut header: Vec<String> = sweep.spec.axes.iter().map(|a| a.key.clone()).collect();
    if header.is_empty() {
        header.push("cell".to_owned());
    }
    for h in [
        "listed",
        "runs",
        "unfinished",
        "unreadable",
        "completed",
        "completed_pct",
        "extinct",
        "extinct_pct",
        "exploded",
        "exploded_pct",
        "generations_mean",
        "generations_max",
        "best_fitness_max",
        "final_fitness_mean",
        "final_fitness_sd",
        "final_population_mean",
        "final_population_sd",
        "final_population_min",
        "final_population_max",
        "matings_per_robot",
    ] {
        header.push(h.to_owned());
    }
    let f = |x: f64, d: usize| if human { fmt_float(x, d) } else { csv_float(x) };
    let rows = cells
        .iter()
        .map(|c| {
            let mut row = if c.values.is_empty() {
                vec!["all runs".to_owned()]
            } else {
                c.values.clone()
            };
            row.extend([
                c.listed.to_string(),
                c.runs.to_string(),
                c.unfinished.to_string(),
                c.unreadable.to_string(),
                c.completed.to_string(),
                f(c.pct(c.completed), 1),
                c.extinct.to_string(),
                f(c.pct(c.extinct), 1),
                c.exploded.to_string(),
                f(c.pct(c.exploded), 1),
                f(c.generations_mean, 1),
                f(c.generations_max, 0),
                f(c.best_fitness_max, 3),
                f(c.final_fitness_mean, 3),
                f(c.final_fitness_sd, 3),
                f(c.final_population_mean, 1),
                f(c.final_population_sd, 1),
                f(c.final_population_min, 0),
                f(c.final_population_max, 0),
                f(c.matings_per_robot_mean, 4),
            ]);
            row
        })
        .collect();
    Table { header, rows }
}

/// Every run of the sweep: index, folder, seed, status, outcome, last
/// generation, final population, best fitness, and why it does not count.
pub fn run_table(sweep: &Sweep, human: bool) -> Table {
    let header = [
        "index",
        "dir",
        "seed",
        "status",
        "outcome",
        "last_generation",
        "final_population",
        "best_fitness",
        "note",
    ]
    .map(str::to_owned)
    .to_vec();
    let f = |x: f64| if human { fmt_float(x, 3) } else { csv_float(x) };
    let rows = sweep
        .runs
        .iter()
        .map(|r| {
            let (outcome, last, pop, best, note) = match &r.status {
                RunStatus::Finished(d) => match &d.summary {
                    Some(s) => (
                        outcome_name(s.outcome).to_owned(),
                        s.last_generation.to_string(),
                        s.final_population.to_string(),
                        f(s.best_fitness),
                        String::new(),
                    ),
                    None => Default::default(),
                },
                RunStatus::Unfinished(crate::sweep::Unfinished::Failed(why)) => (
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                    why.clone(),
                ),
                RunStatus::Unreadable(why) => (
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                    why.clone(),
                ),
                RunStatus::Unfinished(_) => Default::default(),
            };
            vec![
                r.spec.index.to_string(),
                r.spec.dir.clone(),
                r.spec.seed.to_string(),
                r.status.label().to_owned(),
                outcome,
                last,
                pop,
                best,
                note,
            ]
        })
        .collect();
    Table { header, rows }
}

/// `completed`, `extinct` or `exploded`.
pub fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Completed => "completed",
        Outcome::Extinct => "extinct",
        Outcome::Exploded => "exploded",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_quotes_and_markdown_escapes() {
        let t = Table {
            header: vec!["a".into(), "b".into()],
            rows: vec![vec!["x,y".into(), "p|q".into()]],
        };
        assert_eq!(t.to_csv(), "a,b\n\"x,y\",p|q\n");
        assert_eq!(t.to_markdown(), "| a | b |\n|---|---|\n| x,y | p\\|q |\n");
        assert_eq!(csv_float(f64::NAN), "");
        assert_eq!(csv_float(2.5), "2.5");
        assert_eq!(fmt_float(f64::NAN, 2), "-");
    }
}
