//! The figures of a sweep report built from its runs: per-cell curves,
//! diversity per group, heatmaps over two axes (also used by the run
//! report for its diversity figure).

use record::Outcome;

use crate::DiversityConfig;
use crate::charts::{Heatmap, heatmap};
use crate::error::AnalysisError;
use crate::figures::{
    Band, Figure, Line, Markers, Panel, Shape, outcome_color, panels_figure, series_color,
};
use crate::records::RunData;
use crate::stats;
use crate::sweep::Sweep;
use crate::tables::outcome_name;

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

pub(crate) fn outcome_of(r: &RunData) -> Outcome {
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

/// The heatmaps' metrics over axes `i` (x) and `j` (y), each a grid of
/// rows (one per value of `j`) of cells (one per value of `i`), NaN where
/// no run finished; the other axes pooled.
fn heatmap_metrics(sweep: &Sweep, i: usize, j: usize) -> [HeatmapMetric<'static>; 6] {
    let axes = &sweep.spec.axes;
    let (nx, ny) = (axes[i].values.len(), axes[j].values.len());
    let runs_at = |x: usize, y: usize| -> Vec<&RunData> {
        (0..sweep.cells.len())
            .filter(|&c| sweep.cells[c].positions[i] == x && sweep.cells[c].positions[j] == y)
            .flat_map(|c| sweep.finished_of(c))
            .collect()
    };
    let grid = |f: &dyn Fn(&[&RunData]) -> f64| -> Vec<Vec<f64>> {
        (0..ny)
            .map(|y| {
                (0..nx)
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
    [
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
        (
            "final_best_fitness",
            format!(
                "Best fitness of the final generation (fitness_max of the last generation with a population; mean over runs), over {kx} and {ky}{pooled}."
            ),
            grid(&|r: &[&RunData]| {
                stats::mean(&r.iter().map(|d| d.final_best_fitness()).collect::<Vec<_>>())
            }),
            "final generation's best fitness (m)",
            None,
            3,
        ),
    ]
}

/// The heatmaps over axes `i` (x) and `j` (y): completion, extinction and
/// explosion rates, final mean fitness, final population, the final
/// generation's best fitness.
pub(crate) fn pair_heatmaps(
    sweep: &Sweep,
    i: usize,
    j: usize,
) -> Result<Vec<Figure>, AnalysisError> {
    let axes = &sweep.spec.axes;
    let label = |a: usize| -> Vec<String> {
        axes[a]
            .values
            .iter()
            .map(crate::sweep::value_label)
            .collect()
    };
    let (xl, yl) = (label(i), label(j));
    let (kx, ky) = (&axes[i].key, &axes[j].key);
    heatmap_metrics(sweep, i, j)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::Generations;
    use std::path::{Path, PathBuf};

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

    #[test]
    fn heatmaps_of_final_population_and_final_best_fitness_are_means_over_runs() {
        use crate::test_support::{run as finished, sweep};
        use Outcome::{Completed, Extinct};
        let nan = f64::NAN;
        // zones.count {9, 11} x energy.mating_cost {10, 25}, two runs in
        // (9, 10): final bests 0.617 and 0.821 (the extinct run's from its
        // last generation with a population), mean 0.719; whole-run bests
        // 2.0 do not count.
        let runs = vec![
            (
                vec!["9", "10"],
                finished(Completed, 12, &[(10.0, 0.5, 2.0), (12.0, 0.5, 0.617)]),
            ),
            (
                vec!["9", "10"],
                finished(
                    Extinct,
                    0,
                    &[(10.0, 0.5, 2.0), (4.0, 0.5, 0.821), (0.0, nan, nan)],
                ),
            ),
            (
                vec!["11", "10"],
                finished(Completed, 30, &[(10.0, 0.5, 0.25)]),
            ),
            (
                vec!["9", "25"],
                finished(Completed, 20, &[(10.0, 0.5, 1.5)]),
            ),
        ];
        let s = sweep(
            &[
                ("zones.count", &["9", "11"]),
                ("energy.mating_cost", &["10", "25"]),
            ],
            runs,
        );
        let metrics = heatmap_metrics(&s, 0, 1);
        let grid = |name: &str| {
            metrics
                .iter()
                .find(|m| m.0 == name)
                .map(|m| m.2.clone())
                .unwrap()
        };
        let best = grid("final_best_fitness");
        assert!((best[0][0] - 0.719).abs() < 1e-12, "{best:?}");
        assert_eq!((best[0][1], best[1][0]), (0.25, 1.5));
        assert!(best[1][1].is_nan(), "no run at (11, 25)");
        let pop = grid("final_population");
        assert_eq!((pop[0][0], pop[0][1], pop[1][0]), (6.0, 30.0, 20.0));
        let figures = pair_heatmaps(&s, 0, 1).unwrap();
        let names: Vec<&str> = figures.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "heatmap_completion_0_1",
                "heatmap_extinction_0_1",
                "heatmap_explosion_0_1",
                "heatmap_final_fitness_0_1",
                "heatmap_final_population_0_1",
                "heatmap_final_best_fitness_0_1",
            ]
        );
        let svg = &figures[5].svg;
        assert!(
            svg.contains(">\n0.719\n<") && svg.contains(">\n1.500\n<"),
            "the cells' values"
        );
        assert!(figures[5].caption.contains("final generation"));
    }
}
