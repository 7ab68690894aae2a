//! `analyze`: the report of a sweep folder. Writes into the report folder
//! `index.html` (everything, self-contained), `cells.csv|md` (the outcome
//! table per cell), `phi.csv|md` (the order parameter), `runs.csv|md` (every
//! run and its status) and `figures/*.svg`. Pooled over some axes
//! (`--pool`, [`AnalyzeOptions::pool`]), also `pooled_cells.csv|md` and
//! `pooled_phi.csv|md` (the outcome table and phi of the pooled sweep,
//! [`Sweep::pooled`]), shown first on the page with their phi chart
//! `phi_pooled`; every other table and figure stays the unpooled one.

use std::path::{Path, PathBuf};

use record::Outcome;

use crate::DiversityConfig;
use crate::charts::{outcome_bars, outcome_histogram, outcome_scatter, phi_chart};
use crate::error::AnalysisError;
use crate::figures::Figure;
use crate::html::Page;
use crate::phi::{BOOTSTRAP_RESAMPLES, PhiSlice, critical_sentence, order_parameter, phi_table};
use crate::pool::{phi_axis, pooled_sentence, unique_keys};
use crate::provenance::{Build, builds_of, builds_sentence};
use crate::records::RunData;
use crate::regulation::{CellVerdict, Reference, run_verdict_table, verdict_table, verdicts};
use crate::sweep::{RunStatus, Sweep};
use crate::sweep_figures::{curves_figure, diversity_figure, pair_heatmaps};
use crate::tables::{CellStats, Table, cell_stats, cell_table, run_table};

/// Options of [`analyze_sweep`].
#[derive(Debug, Clone)]
pub struct AnalyzeOptions {
    /// The report folder (created).
    pub out: PathBuf,
    /// The axis of phi (default: the first axis not pooled).
    pub axis: Option<String>,
    /// Axes to pool over (none: no pooled section); see [`Sweep::pooled`].
    pub pool: Vec<String>,
    /// How genotype diversity is measured (None: skipped).
    pub diversity: Option<DiversityConfig>,
    /// The success test of population regulation (None: skipped).
    pub regulation: Option<RegulationTest>,
}

/// The success test of population regulation ([`crate::regulation`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RegulationTest {
    /// The target population N*.
    pub target: f64,
    /// The reference sweep folder (fitness death at the same scale).
    pub reference: PathBuf,
}

/// The outcome table and phi of the sweep pooled over some axes.
#[derive(Debug, Clone)]
pub struct PooledReport {
    /// The pooled axes, each once, in the order given.
    pub keys: Vec<String>,
    /// The axis of phi.
    pub axis: String,
    /// The cell table of the pooled sweep (one row per combination of the
    /// remaining axes).
    pub cells: Vec<CellStats>,
    /// phi along `axis` per combination of the remaining other axes (one
    /// slice when only `axis` remains).
    pub phi: Vec<PhiSlice>,
}

/// What [`analyze_sweep`] made.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// `index.html`.
    pub index: PathBuf,
    /// The cell table.
    pub cells: Vec<CellStats>,
    /// The axis of phi, if the grid has one.
    pub axis: Option<String>,
    /// phi per slice.
    pub phi: Vec<PhiSlice>,
    /// The figures' names.
    pub figures: Vec<String>,
    /// Runs listed, finished (counted), unfinished, unreadable.
    pub counts: [usize; 4],
    /// The regulation test per cell, when asked for.
    pub regulation: Vec<CellVerdict>,
    /// The pooled outcome table and phi, with `--pool`.
    pub pooled: Option<PooledReport>,
    /// The builds the runs came from (their provenance headers); more than
    /// one: the runs were made by different versions of the program.
    pub builds: Vec<Build>,
}

pub(crate) fn write(path: &Path, text: &str) -> Result<(), AnalysisError> {
    std::fs::write(path, text).map_err(AnalysisError::io(path))
}

pub(crate) fn write_table(
    out: &Path,
    stem: &str,
    csv: &Table,
    md: &Table,
) -> Result<(), AnalysisError> {
    write(&out.join(format!("{stem}.csv")), &csv.to_csv())?;
    write(&out.join(format!("{stem}.md")), &md.to_markdown())
}

pub(crate) fn write_figures(out: &Path, figures: &[Figure]) -> Result<(), AnalysisError> {
    let dir = out.join("figures");
    std::fs::create_dir_all(&dir).map_err(AnalysisError::io(&dir))?;
    for f in figures {
        write(&dir.join(format!("{}.svg", f.name)), &f.svg)?;
    }
    Ok(())
}

/// Analyzes the sweep in `dir` and writes its report (see the module
/// docs).
pub fn analyze_sweep(dir: &Path, opts: &AnalyzeOptions) -> Result<SweepReport, AnalysisError> {
    let sweep = Sweep::read(dir, opts.diversity.as_ref())?;
    let axes = &sweep.spec.axes;
    let keys = unique_keys(&opts.pool);
    // Checked before anything is written.
    let pooled_sweep = if keys.is_empty() {
        None
    } else {
        Some(sweep.pooled(&keys)?)
    };
    let axis = phi_axis(axes, opts.axis.as_deref(), &keys)?;
    let out = &opts.out;
    std::fs::create_dir_all(out).map_err(AnalysisError::io(out))?;

    let pooled = match (&pooled_sweep, axis) {
        (Some(ps), Some(a)) => Some(pooled_report(out, ps, &keys, &axes[a].key)?),
        _ => None,
    };

    let cells = cell_stats(&sweep);
    write_table(
        out,
        "cells",
        &cell_table(&sweep, &cells, false),
        &cell_table(&sweep, &cells, true),
    )?;
    write_table(
        out,
        "runs",
        &run_table(&sweep, false),
        &run_table(&sweep, true),
    )?;
    let phi = axis.map(|a| order_parameter(&sweep, a)).unwrap_or_default();
    let axis_key = axis.map(|a| axes[a].key.clone());
    if let Some(key) = &axis_key {
        write_table(
            out,
            "phi",
            &phi_table(key, &phi, false),
            &phi_table(key, &phi, true),
        )?;
    }

    let regulation = match &opts.regulation {
        Some(test) => {
            let reference = Reference::of(&Sweep::read(&test.reference, None)?);
            let cells = verdicts(&sweep, test.target, &reference);
            write_table(
                out,
                "regulation",
                &verdict_table(&sweep.spec.name, &cells, false),
                &verdict_table(&sweep.spec.name, &cells, true),
            )?;
            write_table(
                out,
                "regulation_runs",
                &run_verdict_table(&cells, false),
                &run_verdict_table(&cells, true),
            )?;
            Some((test, reference, cells))
        }
        None => None,
    };

    let counts = [
        sweep.runs.len(),
        sweep
            .runs
            .iter()
            .filter(|r| r.status.data().is_some())
            .count(),
        sweep
            .runs
            .iter()
            .filter(|r| matches!(r.status, RunStatus::Unfinished(_)))
            .count(),
        sweep
            .runs
            .iter()
            .filter(|r| matches!(r.status, RunStatus::Unreadable(_)))
            .count(),
    ];

    // Shown in the pooled section, not among the other figures.
    let mut pooled_figures: Vec<Figure> = Vec::new();
    if let Some(p) = &pooled
        && p.phi.iter().any(|s| !s.points.is_empty())
    {
        pooled_figures.push(phi_chart(
            "phi_pooled",
            &format!("Order parameter phi = (explosions - extinctions) / runs against {}, pooled over {}: each value's finished runs of every {} counted together; bars: 95% bootstrap intervals ({BOOTSTRAP_RESAMPLES} resamples); dashed: the critical value, with its interval on phi = 0.", p.axis, p.keys.join(", "), p.keys.join(" and ")),
            &p.axis,
            &p.phi,
        )?);
    }
    let mut figures: Vec<Figure> = Vec::new();
    let all: Vec<&RunData> = sweep.runs.iter().filter_map(|r| r.status.data()).collect();
    if !all.is_empty() {
        let bars: Vec<(String, [usize; 3])> = cells
            .iter()
            .map(|c| {
                (
                    if c.values.is_empty() {
                        "all runs".to_owned()
                    } else {
                        c.values.join(", ")
                    },
                    [c.completed, c.extinct, c.exploded],
                )
            })
            .collect();
        let y_desc = if axes.is_empty() {
            "cell".to_owned()
        } else {
            axes.iter()
                .map(|a| a.key.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        figures.push(outcome_bars(
            "outcomes",
            "Fraction of each cell's finished runs that completed, went extinct or exploded (n: finished runs).",
            &y_desc,
            &bars,
        )?);
    }
    let any_phi = phi.iter().any(|s| !s.points.is_empty());
    if let (Some(key), true) = (&axis_key, any_phi) {
        figures.push(phi_chart(
            "phi",
            &format!("Order parameter phi = (explosions - extinctions) / runs against {key}, per combination of the other axes; bars: 95% bootstrap intervals ({BOOTSTRAP_RESAMPLES} resamples); dashed: the critical value, with its interval on phi = 0."),
            key,
            &phi,
        )?);
    }
    // Heatmaps over every pair of axes, pooling any other axes.
    for i in 0..axes.len() {
        for j in (i + 1)..axes.len() {
            if all.is_empty() {
                break;
            }
            figures.extend(pair_heatmaps(&sweep, i, j)?);
        }
    }
    let finals: Vec<(f64, Outcome)> = all
        .iter()
        .filter_map(|r| {
            r.summary
                .as_ref()
                .map(|s| (s.final_population as f64, s.outcome))
        })
        .collect();
    if !finals.is_empty() {
        figures.push(outcome_histogram(
            "final_population_histogram",
            "Distribution of the final population over all finished runs, stacked by outcome (extinct runs end at 0, exploded ones at the cap).",
            "final population, all finished runs",
            "final population (robots)",
            &finals,
        )?);
        let pts: Vec<(f64, f64, Outcome)> = all
            .iter()
            .filter_map(|r| {
                r.summary
                    .as_ref()
                    .map(|s| (s.final_population as f64, s.best_fitness, s.outcome))
            })
            .collect();
        figures.push(outcome_scatter(
            "final_population_vs_final_best_fitness",
            "Each finished run: final population against the best fitness of its final generation (fitness_max of the last generation with a population, as an extinct run's last has none), coloured by outcome.",
            "final population vs the final generation's best fitness",
            "final population (robots)",
            "final generation's best fitness (m)",
            &final_best_points(&all),
        )?);
        figures.push(outcome_scatter(
            "final_population_vs_best_fitness",
            "Each finished run: final population against the best fitness reached over the whole run (summary.json's best_fitness, any generation, not only the final one), coloured by outcome.",
            "final population vs best fitness over the whole run",
            "final population (robots)",
            "best fitness over the whole run (m)",
            &pts,
        )?);
    }
    if let Some(cfg) = &opts.diversity {
        // One line per value of the phi axis (pooling the other axes), so
        // the figure stays readable for large grids.
        let groups: Vec<(String, Vec<&RunData>)> = match axis {
            Some(a) => axes[a]
                .values
                .iter()
                .enumerate()
                .map(|(p, v)| {
                    let runs = (0..sweep.cells.len())
                        .filter(|&c| sweep.cells[c].positions[a] == p)
                        .flat_map(|c| sweep.finished_of(c))
                        .collect::<Vec<_>>();
                    (
                        format!("{}={}", axes[a].key, crate::sweep::value_label(v)),
                        runs,
                    )
                })
                .collect(),
            None => vec![("all runs".to_owned(), all.clone())],
        };
        let groups: Vec<_> = groups
            .into_iter()
            .filter(|(_, r)| r.iter().any(|r| !r.diversity.is_empty()))
            .collect();
        if !groups.is_empty() {
            let pooled = match axis {
                Some(a) if axes.len() > 1 => {
                    format!(" per value of {} (other axes pooled)", axes[a].key)
                }
                Some(a) => format!(" per value of {}", axes[a].key),
                None => String::new(),
            };
            figures.push(diversity_figure(
                "diversity",
                &format!("Genotype diversity of the live population{pooled}, median over runs: mean pairwise NEAT compatibility distance (subsample of at most {} genomes), and the number of clusters by greedy speciation at threshold {}.", cfg.subsample, cfg.threshold),
                &groups,
                cfg,
            )?);
        }
    }
    for c in 0..sweep.cells.len() {
        let runs: Vec<&RunData> = sweep.finished_of(c).collect();
        if !runs.is_empty() {
            figures.push(curves_figure(
                &format!("curves_cell{c:03}"),
                &sweep.cells[c].label(axes),
                &runs,
            )?);
        }
    }
    write_figures(out, &pooled_figures)?;
    write_figures(out, &figures)?;

    let builds = builds_of(&sweep);
    let page = sweep_page(
        &sweep,
        &cells,
        axis_key.as_deref(),
        &phi,
        &figures,
        counts,
        &builds,
        regulation.as_ref().map(|(t, r, v)| (*t, r, v.as_slice())),
        pooled_sweep
            .as_ref()
            .zip(pooled.as_ref())
            .map(|(s, p)| (s, p, pooled_figures.as_slice())),
    );
    let index = out.join("index.html");
    write(&index, &page)?;
    Ok(SweepReport {
        index,
        cells,
        axis: axis_key,
        phi,
        figures: pooled_figures
            .iter()
            .chain(&figures)
            .map(|f| f.name.clone())
            .collect(),
        counts,
        regulation: regulation.map(|(_, _, v)| v).unwrap_or_default(),
        pooled,
        builds,
    })
}

/// The pooled sweep's outcome table and phi along `axis`, written as
/// `pooled_cells.csv|md` and `pooled_phi.csv|md`.
fn pooled_report(
    out: &Path,
    pooled: &Sweep,
    keys: &[String],
    axis: &str,
) -> Result<PooledReport, AnalysisError> {
    let a = pooled
        .spec
        .axes
        .iter()
        .position(|x| x.key == axis)
        .ok_or_else(|| AnalysisError::PhiAxisPooled {
            axis: axis.to_owned(),
        })?;
    let cells = cell_stats(pooled);
    write_table(
        out,
        "pooled_cells",
        &cell_table(pooled, &cells, false),
        &cell_table(pooled, &cells, true),
    )?;
    let phi = order_parameter(pooled, a);
    write_table(
        out,
        "pooled_phi",
        &phi_table(axis, &phi, false),
        &phi_table(axis, &phi, true),
    )?;
    Ok(PooledReport {
        keys: keys.to_vec(),
        axis: axis.to_owned(),
        cells,
        phi,
    })
}

/// Each run's final population against its final generation's best
/// fitness (runs without one left out).
fn final_best_points(runs: &[&RunData]) -> Vec<(f64, f64, Outcome)> {
    runs.iter()
        .filter_map(|r| {
            let s = r.summary.as_ref()?;
            let best = r.final_best_fitness();
            (!best.is_nan()).then_some((s.final_population as f64, best, s.outcome))
        })
        .collect()
}

/// The pooled section: what is pooled, the pooled outcome table, phi with
/// its critical value(s) and chart.
fn pooled_section(page: &mut Page, pooled: &Sweep, report: &PooledReport, figures: &[Figure]) {
    let keys = report.keys.join(", ");
    let axis = &report.axis;
    page.heading(&format!("Pooled over {keys}"));
    page.para(&format!(
        "Every finished run of each value of {keys} counted together (the paper's phi is averaged across energy cost conditions this way): the outcome table per combination of the remaining axes and phi over {axis}. The unpooled tables and figures follow below."
    ));
    page.subheading(&format!("Outcomes, pooled over {keys}"));
    page.table(
        "pooled_cells",
        &cell_table(pooled, &report.cells, true),
        false,
    );
    page.subheading(&format!(
        "Order parameter phi over {axis}, pooled over {keys}"
    ));
    page.para(&format!(
        "phi = (explosions - extinctions) / runs per value of {axis} over the pooled runs; 95% percentile bootstrap intervals resampling the runs of each value ({BOOTSTRAP_RESAMPLES} resamples, seeded); the critical value n_c by linear interpolation between the two values where phi first changes sign (never extrapolated beyond the grid)."
    ));
    page.list(
        &report
            .phi
            .iter()
            .map(|s| pooled_sentence(&report.keys, axis, s))
            .collect::<Vec<_>>(),
    );
    page.table("pooled_phi", &phi_table(axis, &report.phi, true), false);
    for f in figures {
        page.figure(f);
    }
}

fn regulation_section(
    page: &mut Page,
    sweep: &Sweep,
    test: &RegulationTest,
    reference: &Reference,
    cells: &[CellVerdict],
) {
    page.heading("Population regulation: the success test");
    page.para(&format!(
        "Target population N* = {}; reference: {} ({}). A run passes when every generation's population is within [N*/2, 2 N*] = [{}, {}] and the run completed, its last mean fitness is at least {} times generation 1's, and its last best fitness is at least {:.0}% of the reference's median best at the same generation. A cell passes when at least {:.0}% of its finished runs pass (5 of 6 seeds).",
        test.target,
        if reference.name.is_empty() { "the reference sweep" } else { &reference.name },
        test.reference.display(),
        test.target / 2.0,
        2.0 * test.target,
        crate::regulation::GAIN,
        100.0 * crate::regulation::BEST_RATIO,
        100.0 * crate::regulation::PASS_FRACTION,
    ));
    page.table(
        "regulation",
        &verdict_table(&sweep.spec.name, cells, true),
        false,
    );
    page.table("regulation_runs", &run_verdict_table(cells, true), true);
}

#[allow(clippy::too_many_arguments)] // the page's parts, each made once
fn sweep_page(
    sweep: &Sweep,
    cells: &[CellStats],
    axis_key: Option<&str>,
    phi: &[PhiSlice],
    figures: &[Figure],
    counts: [usize; 4],
    builds: &[Build],
    regulation: Option<(&RegulationTest, &Reference, &[CellVerdict])>,
    pooled: Option<(&Sweep, &PooledReport, &[Figure])>,
) -> String {
    let name = if sweep.spec.name.is_empty() {
        "sweep".to_owned()
    } else {
        sweep.spec.name.clone()
    };
    let mut page = Page::new(&format!("Sweep report: {name}"));
    page.para(&format!("Sweep folder: {}", sweep.dir.display()));
    if let Some((pooled, report, figures)) = pooled {
        pooled_section(&mut page, pooled, report, figures);
    }
    page.heading("Grid");
    let mut items: Vec<String> = sweep
        .spec
        .axes
        .iter()
        .map(|a| {
            format!(
                "{}: {}",
                a.key,
                a.values
                    .iter()
                    .map(crate::sweep::value_label)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    if items.is_empty() {
        items.push("no axes: one cell".to_owned());
    }
    items.push(format!(
        "seeds: {}",
        sweep
            .spec
            .seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    ));
    items.push(format!(
        "runs: {} listed, {} finished and counted, {} not finished (listed, not counted), {} unreadable (left out of every number)",
        counts[0], counts[1], counts[2], counts[3]
    ));
    if !builds.is_empty() {
        items.push(format!(
            "builds (the commit each run's provenance names): {}",
            builds_sentence(builds)
        ));
    }
    page.list(&items);
    if builds.len() > 1 {
        page.warning(&format!(
            "The runs come from {} different builds ({}): compare them with care, or rerun the odd ones with one build.",
            builds.len(),
            builds_sentence(builds)
        ));
    }
    if let Some(base) = &sweep.spec.base {
        page.para(&format!("Base config: {base}"));
    }
    if !sweep.spec.base_config.is_null() {
        page.pre(
            "the resolved base config",
            &serde_yaml::to_string(&sweep.spec.base_config).unwrap_or_default(),
        );
    }
    let bad: Vec<String> = sweep
        .runs
        .iter()
        .filter_map(|r| match &r.status {
            RunStatus::Unreadable(why) => Some(format!("{}: {why}", r.spec.dir)),
            _ => None,
        })
        .collect();
    if !bad.is_empty() {
        page.warning("Unreadable runs, left out of every number:");
        page.list(&bad);
    }
    page.heading("Outcomes per cell");
    page.para("Counts and percentages are over the cell's finished, readable runs; unfinished and unreadable runs only appear in their own columns. Generations reached: last_generation; final fitness: fitness_mean of the last generation with a population; sd: sample standard deviation over runs; matings_per_robot: matings per robot per generation (each mating counted for both parents, over the robots of each window), mean over runs: with 2 offspring a pair an energy population grows only while it stays above about depletion / (E0 - mating cost).");
    page.table("cells", &cell_table(sweep, cells, true), false);
    if let Some((test, reference, verdict)) = regulation {
        regulation_section(&mut page, sweep, test, reference, verdict);
    }
    if let Some(key) = axis_key {
        page.heading(&format!("Order parameter phi over {key}"));
        page.para(&format!(
            "phi = (explosions - extinctions) / runs per value of {key}, the other axes held; 95% percentile bootstrap intervals over runs ({BOOTSTRAP_RESAMPLES} resamples, seeded); the critical value by linear interpolation where phi first changes sign."
        ));
        page.list(
            &phi.iter()
                .map(|s| format!("{}: {}", s.label(), critical_sentence(key, s)))
                .collect::<Vec<_>>(),
        );
        page.table("phi", &phi_table(key, phi, true), false);
    } else {
        let runs: usize = cells.iter().map(|c| c.runs).sum();
        let x: usize = cells.iter().map(|c| c.exploded).sum();
        let e: usize = cells.iter().map(|c| c.extinct).sum();
        if runs > 0 {
            page.para(&format!(
                "The grid has no axis: phi over all {runs} finished runs is {:.3}.",
                (x as f64 - e as f64) / runs as f64
            ));
        }
    }
    page.heading("Figures");
    if figures.is_empty() {
        page.para("No finished run: nothing to draw yet.");
    }
    for f in figures {
        page.figure(f);
    }
    page.heading("Runs");
    page.table("runs", &run_table(sweep, true), true);
    page.finish()
}
