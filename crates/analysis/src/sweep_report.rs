//! `analyze`: the report of a sweep folder. Writes into the report folder
//! `index.html` (everything, self-contained), `cells.csv|md` (the outcome
//! table per cell), `phi.csv|md` (the order parameter), `runs.csv|md` (every
//! run and its status) and `figures/*.svg`.

use std::path::{Path, PathBuf};

use record::Outcome;

use crate::DiversityConfig;
use crate::charts::{
    Heatmap, heatmap, outcome_bars, outcome_histogram, outcome_scatter, phi_chart,
};
use crate::error::AnalysisError;
use crate::figures::{
    Band, Figure, Line, Markers, Panel, Shape, outcome_color, panels_figure, series_color,
};
use crate::html::Page;
use crate::phi::{BOOTSTRAP_RESAMPLES, PhiSlice, critical_sentence, order_parameter, phi_table};
use crate::records::RunData;
use crate::stats;
use crate::sweep::{RunStatus, Sweep};
use crate::tables::{CellStats, Table, cell_stats, cell_table, outcome_name, run_table};

/// Options of [`analyze_sweep`].
#[derive(Debug, Clone)]
pub struct AnalyzeOptions {
    /// The report folder (created).
    pub out: PathBuf,
    /// The axis of phi (default: the first).
    pub axis: Option<String>,
    /// How genotype diversity is measured (None: skipped).
    pub diversity: Option<DiversityConfig>,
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

/// Per generation, the median and quartiles over runs of a column (each
/// run contributes where it has that generation).
pub(crate) fn spread(runs: &[&RunData], column: &str) -> Vec<(f64, f64, f64, f64)> {
    let mut by_gen: std::collections::BTreeMap<u64, Vec<f64>> = std::collections::BTreeMap::new();
    for r in runs {
        let g = r.generations.generation();
        let v = r.generations.column_or_nan(column);
        for (g, v) in g.iter().zip(v) {
            by_gen.entry(*g as u64).or_default().push(v);
        }
    }
    by_gen
        .into_iter()
        .map(|(g, v)| {
            (
                g as f64,
                stats::quantile(&v, 0.5),
                stats::quantile(&v, 0.25),
                stats::quantile(&v, 0.75),
            )
        })
        .collect()
}

fn outcome_of(r: &RunData) -> Outcome {
    r.summary.as_ref().map_or(Outcome::Completed, |s| s.outcome)
}

/// One curve panel of a cell: every run thin (coloured by outcome, to its
/// end, extinct runs ending in a cross and exploded in a triangle), the
/// median over runs bold, the 25-75% band shaded.
fn cell_panel(title: &str, runs: &[&RunData], column: &str, y_desc: &str) -> Panel {
    let mut panel = Panel {
        title: title.to_owned(),
        x_desc: "generation".to_owned(),
        y_desc: y_desc.to_owned(),
        y_from_zero: column == "population",
        legend_left: column == "population",
        ..Panel::default()
    };
    let mut labelled = Vec::new();
    let mut ends: [Vec<(f64, f64)>; 2] = [Vec::new(), Vec::new()];
    for r in runs {
        let o = outcome_of(r);
        let points: Vec<(f64, f64)> = r
            .generations
            .generation()
            .iter()
            .copied()
            .zip(r.generations.column_or_nan(column))
            .collect();
        if let Some(&last) = points.iter().rev().find(|p| p.1.is_finite()) {
            match o {
                Outcome::Extinct => ends[0].push(last),
                Outcome::Exploded => ends[1].push(last),
                Outcome::Completed => {}
            }
        }
        let label = (!labelled.contains(&o)).then(|| {
            labelled.push(o);
            format!("one run ({})", outcome_name(o))
        });
        panel.lines.push(Line {
            label,
            points,
            color: outcome_color(o),
            width: 1,
            alpha: 0.55,
        });
    }
    let s = spread(runs, column);
    panel.bands.push(Band {
        label: Some("25-75% of runs".to_owned()),
        points: s.iter().map(|p| (p.0, p.2, p.3)).collect(),
        color: series_color(0),
    });
    panel.lines.push(Line {
        label: Some("median of runs".to_owned()),
        points: s.iter().map(|p| (p.0, p.1)).collect(),
        color: series_color(0),
        width: 3,
        alpha: 1.0,
    });
    for (pts, (o, shape)) in ends.into_iter().zip([
        (Outcome::Extinct, Shape::Cross),
        (Outcome::Exploded, Shape::Triangle),
    ]) {
        if !pts.is_empty() {
            panel.markers.push(Markers {
                label: Some(format!("end of an {} run", outcome_name(o))),
                points: pts,
                color: outcome_color(o),
                shape,
            });
        }
    }
    panel
}

/// The population and fitness curves of a set of runs.
pub(crate) fn curves_figure(
    name: &str,
    label: &str,
    runs: &[&RunData],
) -> Result<Figure, AnalysisError> {
    panels_figure(
        name,
        &format!(
            "{label}: population and mean fitness over generations, {} runs: each run thin (to its end), median bold, 25-75% band shaded.",
            runs.len()
        ),
        &[
            cell_panel(
                &format!("population - {label}"),
                runs,
                "population",
                "population (robots)",
            ),
            cell_panel(
                &format!("mean fitness - {label}"),
                runs,
                "fitness_mean",
                "mean fitness (m)",
            ),
        ],
        380,
    )
}

/// Median over runs of the diversity series, per generation.
fn diversity_median(runs: &[&RunData], clusters: bool) -> Vec<(f64, f64)> {
    let mut by_gen: std::collections::BTreeMap<u64, Vec<f64>> = std::collections::BTreeMap::new();
    for r in runs {
        for p in &r.diversity {
            let v = if clusters {
                p.clusters as f64
            } else {
                p.mean_distance
            };
            by_gen.entry(p.generation).or_default().push(v);
        }
    }
    by_gen
        .into_iter()
        .map(|(g, v)| (g as f64, stats::quantile(&v, 0.5)))
        .collect()
}

/// Diversity figure: one line per group (median over its runs).
pub(crate) fn diversity_figure(
    name: &str,
    caption: &str,
    groups: &[(String, Vec<&RunData>)],
    cfg: &DiversityConfig,
) -> Result<Figure, AnalysisError> {
    let mut dist = Panel {
        title: "genotype diversity".to_owned(),
        x_desc: "generation".to_owned(),
        y_desc: "mean pairwise compatibility distance".to_owned(),
        y_from_zero: true,
        ..Panel::default()
    };
    let mut clus = Panel {
        title: format!("genotype clusters (threshold {})", cfg.threshold),
        x_desc: "generation".to_owned(),
        y_desc: "clusters (count)".to_owned(),
        y_from_zero: true,
        ..Panel::default()
    };
    for (k, (label, runs)) in groups.iter().enumerate() {
        dist.lines.push(Line::new(
            label.clone(),
            diversity_median(runs, false),
            series_color(k),
        ));
        clus.lines.push(Line::new(
            label.clone(),
            diversity_median(runs, true),
            series_color(k),
        ));
    }
    panels_figure(name, caption, &[dist, clus], 380)
}

/// Analyzes the sweep in `dir` and writes its report (see the module
/// docs).
pub fn analyze_sweep(dir: &Path, opts: &AnalyzeOptions) -> Result<SweepReport, AnalysisError> {
    let sweep = Sweep::read(dir, opts.diversity.as_ref())?;
    let axes = &sweep.spec.axes;
    let axis = match &opts.axis {
        Some(key) => Some(axes.iter().position(|a| a.key == *key).ok_or_else(|| {
            AnalysisError::UnknownAxis {
                axis: key.clone(),
                axes: axes.iter().map(|a| a.key.clone()).collect(),
            }
        })?),
        None => (!axes.is_empty()).then_some(0),
    };
    let out = &opts.out;
    std::fs::create_dir_all(out).map_err(AnalysisError::io(out))?;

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
            "final_population_vs_best_fitness",
            "Each finished run: final population against the best fitness it reached, coloured by outcome.",
            "final population vs best fitness",
            "final population (robots)",
            "best fitness (m)",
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
    write_figures(out, &figures)?;

    let page = sweep_page(&sweep, &cells, axis_key.as_deref(), &phi, &figures, counts);
    let index = out.join("index.html");
    write(&index, &page)?;
    Ok(SweepReport {
        index,
        cells,
        axis: axis_key,
        phi,
        figures: figures.iter().map(|f| f.name.clone()).collect(),
        counts,
    })
}

/// One heatmap's metric: name, caption, values, colour scale label, fixed
/// range, decimals.
type HeatmapMetric<'a> = (
    &'a str,
    String,
    Vec<Vec<f64>>,
    &'a str,
    Option<(f64, f64)>,
    usize,
);

/// Five heatmaps over axes `i` (x) and `j` (y).
fn pair_heatmaps(sweep: &Sweep, i: usize, j: usize) -> Result<Vec<Figure>, AnalysisError> {
    let axes = &sweep.spec.axes;
    let xl: Vec<String> = axes[i]
        .values
        .iter()
        .map(crate::sweep::value_label)
        .collect();
    let yl: Vec<String> = axes[j]
        .values
        .iter()
        .map(crate::sweep::value_label)
        .collect();
    let runs_at = |x: usize, y: usize| -> Vec<&RunData> {
        (0..sweep.cells.len())
            .filter(|&c| sweep.cells[c].positions[i] == x && sweep.cells[c].positions[j] == y)
            .flat_map(|c| sweep.finished_of(c))
            .collect()
    };
    let grid = |f: &dyn Fn(&[&RunData]) -> f64| -> Vec<Vec<f64>> {
        (0..yl.len())
            .map(|y| {
                (0..xl.len())
                    .map(|x| {
                        let r = runs_at(x, y);
                        if r.is_empty() { f64::NAN } else { f(&r) }
                    })
                    .collect()
            })
            .collect()
    };
    let rate = |o: Outcome| {
        move |r: &[&RunData]| {
            r.iter().filter(|d| outcome_of(d) == o).count() as f64 / r.len() as f64
        }
    };
    let pooled = if axes.len() > 2 {
        ", pooling the other axes"
    } else {
        ""
    };
    let (kx, ky) = (&axes[i].key, &axes[j].key);
    let metrics: [HeatmapMetric; 5] = [
        (
            "completion",
            format!("Fraction of finished runs that completed, over {kx} and {ky}{pooled}."),
            grid(&rate(Outcome::Completed)),
            "completion rate (fraction of runs)",
            Some((0.0, 1.0)),
            2,
        ),
        (
            "extinction",
            format!("Fraction of finished runs that went extinct, over {kx} and {ky}{pooled}."),
            grid(&rate(Outcome::Extinct)),
            "extinction rate (fraction of runs)",
            Some((0.0, 1.0)),
            2,
        ),
        (
            "explosion",
            format!("Fraction of finished runs that exploded, over {kx} and {ky}{pooled}."),
            grid(&rate(Outcome::Exploded)),
            "explosion rate (fraction of runs)",
            Some((0.0, 1.0)),
            2,
        ),
        (
            "final_fitness",
            format!("Final mean fitness (mean over runs), over {kx} and {ky}{pooled}."),
            grid(&|r: &[&RunData]| {
                stats::mean(&r.iter().map(|d| d.final_mean_fitness()).collect::<Vec<_>>())
            }),
            "final mean fitness (m)",
            None,
            3,
        ),
        (
            "final_population",
            format!("Final population (mean over runs), over {kx} and {ky}{pooled}."),
            grid(&|r: &[&RunData]| {
                stats::mean(
                    &r.iter()
                        .filter_map(|d| d.summary.as_ref().map(|s| s.final_population as f64))
                        .collect::<Vec<_>>(),
                )
            }),
            "final population (robots)",
            None,
            1,
        ),
    ];
    metrics
        .iter()
        .map(|(what, caption, values, scale, range, digits)| {
            heatmap(&Heatmap {
                name: &format!("heatmap_{what}_{i}_{j}"),
                caption,
                title: &format!("{} over {kx} x {ky}", what.replace('_', " ")),
                x_desc: kx,
                y_desc: ky,
                x_labels: &xl,
                y_labels: &yl,
                values,
                scale_desc: scale,
                range: *range,
                digits: *digits,
            })
        })
        .collect()
}

fn sweep_page(
    sweep: &Sweep,
    cells: &[CellStats],
    axis_key: Option<&str>,
    phi: &[PhiSlice],
    figures: &[Figure],
    counts: [usize; 4],
) -> String {
    let name = if sweep.spec.name.is_empty() {
        "sweep".to_owned()
    } else {
        sweep.spec.name.clone()
    };
    let mut page = Page::new(&format!("Sweep report: {name}"));
    page.para(&format!("Sweep folder: {}", sweep.dir.display()));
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
    page.list(&items);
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
    page.para("Counts and percentages are over the cell's finished, readable runs; unfinished and unreadable runs only appear in their own columns. Generations reached: last_generation; final fitness: fitness_mean of the last generation with a population; sd: sample standard deviation over runs.");
    page.table("cells", &cell_table(sweep, cells, true), false);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::Generations;

    fn run(pops: &[f64]) -> RunData {
        let mut text = String::from("generation,population\n");
        for (g, p) in pops.iter().enumerate() {
            text.push_str(&format!("{g},{p}\n"));
        }
        RunData {
            dir: PathBuf::from("r"),
            summary: None,
            generations: Generations::parse(Path::new("g.csv"), &text).unwrap(),
            diversity: Vec::new(),
        }
    }

    #[test]
    fn curves_are_median_and_quartiles_over_the_runs_reaching_each_generation() {
        // three runs; the third goes extinct after generation 1.
        let runs = [
            run(&[10.0, 20.0, 30.0]),
            run(&[10.0, 40.0, 50.0]),
            run(&[10.0, 0.0]),
        ];
        let refs: Vec<&RunData> = runs.iter().collect();
        let s = spread(&refs, "population");
        assert_eq!(s[0], (0.0, 10.0, 10.0, 10.0));
        assert_eq!(s[1], (1.0, 20.0, 10.0, 30.0));
        assert_eq!(s[2], (2.0, 40.0, 35.0, 45.0));
        assert_eq!(s.len(), 3);
    }
}
