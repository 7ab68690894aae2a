//! The special charts: heatmap over two axes, stacked histogram, scatter
//! by outcome, phi with intervals and the critical value. Same style as
//! [`crate::figures`].

use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use record::Outcome;

use crate::error::AnalysisError;
use crate::figures::{
    DrawResult, FONT, Figure, LABEL_SIZE, TICK_SIZE, TITLE_SIZE, draw, outcome_color, padded_range,
    series_color, tick,
};
use crate::phi::{Critical, PhiSlice};

const OUTCOMES: [(Outcome, &str); 3] = [
    (Outcome::Completed, "completed"),
    (Outcome::Extinct, "extinct"),
    (Outcome::Exploded, "exploded"),
];

/// A heatmap: `values[y][x]` (NaN: no finished run, drawn grey), axis
/// labels, a title, the unit of the colour scale, and the number format.
pub struct Heatmap<'a> {
    /// File stem.
    pub name: &'a str,
    /// Caption.
    pub caption: &'a str,
    /// Title above the plot.
    pub title: &'a str,
    /// x axis name.
    pub x_desc: &'a str,
    /// y axis name.
    pub y_desc: &'a str,
    /// x value labels.
    pub x_labels: &'a [String],
    /// y value labels.
    pub y_labels: &'a [String],
    /// `values[y][x]`.
    pub values: &'a [Vec<f64>],
    /// The colour scale's label, with unit.
    pub scale_desc: &'a str,
    /// Fixed colour range (rates: 0..1), else the data's range.
    pub range: Option<(f64, f64)>,
    /// Decimals of the cell annotations.
    pub digits: usize,
}

/// Draws a heatmap with a colour bar and each cell's value written in it.
pub fn heatmap(h: &Heatmap<'_>) -> Result<Figure, AnalysisError> {
    let nx = h.x_labels.len().max(1);
    let ny = h.y_labels.len().max(1);
    let (lo, hi) = h.range.unwrap_or_else(|| {
        let (lo, hi) = padded_range(h.values.iter().flatten().copied(), false);
        (lo, hi)
    });
    let color_of = |v: f64| -> RGBColor {
        if v.is_nan() {
            RGBColor(220, 220, 220)
        } else {
            ViridisRGB::get_color_normalized(v, lo, hi)
        }
    };
    draw(h.name, h.caption, 520, |root| {
        let (main, bar) = root.split_horizontally(680);
        let mut chart = ChartBuilder::on(&main)
            .caption(h.title, (FONT, TITLE_SIZE))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(90)
            // A segmented 0..n range has n + 1 segments (its ends included).
            .build_cartesian_2d((0..nx - 1).into_segmented(), (0..ny - 1).into_segmented())?;
        let xl = |v: &SegmentValue<usize>| match v {
            SegmentValue::CenterOf(i) => h.x_labels.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        };
        let yl = |v: &SegmentValue<usize>| match v {
            SegmentValue::CenterOf(i) => h.y_labels.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(h.x_desc)
            .y_desc(h.y_desc)
            .axis_desc_style((FONT, LABEL_SIZE))
            .label_style((FONT, TICK_SIZE))
            .x_labels(nx)
            .y_labels(ny)
            .x_label_formatter(&xl)
            .y_label_formatter(&yl)
            .draw()?;
        for (y, row) in h.values.iter().enumerate() {
            for (x, &v) in row.iter().enumerate() {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [
                        (SegmentValue::Exact(x), SegmentValue::Exact(y)),
                        (SegmentValue::Exact(x + 1), SegmentValue::Exact(y + 1)),
                    ],
                    color_of(v).filled(),
                )))?;
                let text = if v.is_nan() {
                    "no runs".to_owned()
                } else {
                    format!("{v:.*}", h.digits)
                };
                let light = !v.is_nan() && (v - lo) / (hi - lo).max(1e-12) < 0.55;
                let style = TextStyle::from((FONT, LABEL_SIZE).into_font())
                    .color(if light { &WHITE } else { &BLACK })
                    .pos(plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Center,
                        plotters::style::text_anchor::VPos::Center,
                    ));
                chart.draw_series(std::iter::once(Text::new(
                    text,
                    (SegmentValue::CenterOf(x), SegmentValue::CenterOf(y)),
                    style,
                )))?;
            }
        }
        // The colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(44)
            .margin_bottom(60)
            .margin_right(8)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..1.0, lo..hi)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(h.scale_desc)
            .axis_desc_style((FONT, TICK_SIZE))
            .label_style((FONT, TICK_SIZE))
            .y_label_formatter(&tick)
            .draw()?;
        let steps = 64;
        cb.draw_series((0..steps).map(|i| {
            let a = lo + (hi - lo) * i as f64 / steps as f64;
            let b = lo + (hi - lo) * (i + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], color_of((a + b) / 2.0).filled())
        }))?;
        Ok(())
    })
}

/// A histogram of `values` stacked by outcome, integer bins of `bin` wide.
pub fn outcome_histogram(
    name: &str,
    caption: &str,
    title: &str,
    x_desc: &str,
    values: &[(f64, Outcome)],
) -> Result<Figure, AnalysisError> {
    let max = values
        .iter()
        .map(|v| v.0)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let bin = ((max + 1.0) / 25.0).ceil().max(1.0);
    let nbins = ((max / bin).floor() as usize) + 1;
    let mut counts = vec![[0usize; 3]; nbins];
    for &(v, o) in values.iter().filter(|v| v.0.is_finite() && v.0 >= 0.0) {
        let b = ((v / bin).floor() as usize).min(nbins - 1);
        counts[b][OUTCOMES.iter().position(|x| x.0 == o).unwrap_or(0)] += 1;
    }
    let top = counts
        .iter()
        .map(|c| c.iter().sum::<usize>())
        .max()
        .unwrap_or(0)
        .max(1);
    draw(name, caption, 450, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, TITLE_SIZE))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..(nbins as f64 * bin), 0.0..(top as f64 * 1.1))?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("runs")
            .axis_desc_style((FONT, LABEL_SIZE))
            .label_style((FONT, TICK_SIZE))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (k, (o, label)) in OUTCOMES.iter().enumerate() {
            let color = outcome_color(*o);
            let bars: Vec<Rectangle<(f64, f64)>> = counts
                .iter()
                .enumerate()
                .filter(|(_, c)| c[k] > 0)
                .map(|(b, c)| {
                    let below: usize = c[..k].iter().sum();
                    let x0 = b as f64 * bin;
                    Rectangle::new(
                        [
                            (x0 + 0.05 * bin, below as f64),
                            (x0 + 0.95 * bin, (below + c[k]) as f64),
                        ],
                        color.filled(),
                    )
                })
                .collect();
            chart
                .draw_series(bars)?
                .label(*label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 20, y + 6)], color.filled())
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperMiddle)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT, TICK_SIZE))
            .draw()?;
        Ok(())
    })
}

/// A scatter of (x, y) points coloured by outcome.
pub fn outcome_scatter(
    name: &str,
    caption: &str,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    points: &[(f64, f64, Outcome)],
) -> Result<Figure, AnalysisError> {
    let (x0, x1) = padded_range(points.iter().map(|p| p.0), true);
    let (y0, y1) = padded_range(points.iter().map(|p| p.1), false);
    draw(name, caption, 450, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, TITLE_SIZE))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .axis_desc_style((FONT, LABEL_SIZE))
            .label_style((FONT, TICK_SIZE))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (o, label) in OUTCOMES {
            let color = outcome_color(o);
            let pts: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.2 == o && p.0.is_finite() && p.1.is_finite())
                .map(|p| (p.0, p.1))
                .collect();
            let n = pts.len();
            chart
                .draw_series(
                    pts.into_iter()
                        .map(|p| Circle::new(p, 5, color.mix(0.75).filled())),
                )?
                .label(format!("{label} ({n})"))
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT, TICK_SIZE))
            .draw()?;
        Ok(())
    })
}

/// phi against the axis, one line per slice, 95% bootstrap intervals as
/// error bars, each slice's critical value as a dashed vertical line with
/// its interval as a horizontal bar on phi = 0. Non-numeric axes are drawn
/// at their positions 0, 1, 2, ...
pub fn phi_chart(
    name: &str,
    caption: &str,
    axis_key: &str,
    slices: &[PhiSlice],
) -> Result<Figure, AnalysisError> {
    let numeric = slices
        .iter()
        .all(|s| s.points.iter().all(|p| p.value.is_some()));
    let labels: Vec<String> = slices
        .first()
        .map(|s| s.points.iter().map(|p| p.label.clone()).collect())
        .unwrap_or_default();
    let x_of = |i: usize, v: Option<f64>| {
        if numeric {
            v.unwrap_or(f64::NAN)
        } else {
            i as f64
        }
    };
    let xs: Vec<f64> = slices
        .iter()
        .flat_map(|s| s.points.iter().enumerate().map(|(i, p)| x_of(i, p.value)))
        .collect();
    let (x0, x1) = padded_range(xs, false);
    let draw_fn = |root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>| -> DrawResult {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("order parameter phi against {axis_key}"),
                (FONT, TITLE_SIZE),
            )
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, -1.1..1.1)?;
        let xf = |v: &f64| {
            if numeric {
                tick(v)
            } else {
                let i = v.round();
                if (v - i).abs() < 1e-6 && i >= 0.0 {
                    labels.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            }
        };
        chart
            .configure_mesh()
            .x_desc(axis_key)
            .y_desc("phi = (explosions - extinctions) / runs")
            .axis_desc_style((FONT, LABEL_SIZE))
            .label_style((FONT, TICK_SIZE))
            .x_label_formatter(&xf)
            .y_label_formatter(&tick)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        chart.draw_series(LineSeries::new(
            [(x0, 0.0), (x1, 0.0)],
            BLACK.mix(0.5).stroke_width(1),
        ))?;
        for (k, s) in slices.iter().enumerate() {
            let color = series_color(k);
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .enumerate()
                .map(|(i, p)| (x_of(i, p.value), p.phi))
                .collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?
                .label(if slices.len() == 1 && s.held.is_empty() {
                    "phi (all runs)".to_owned()
                } else {
                    s.label()
                })
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
            chart.draw_series(s.points.iter().enumerate().map(|(i, p)| {
                ErrorBar::new_vertical(
                    x_of(i, p.value),
                    p.lo,
                    p.phi,
                    p.hi,
                    color.stroke_width(1),
                    10,
                )
            }))?;
            if let Critical::Crossing { value, lo, hi, .. } = s.critical {
                chart.draw_series(DashedLineSeries::new(
                    [(value, -1.1), (value, 1.1)],
                    6,
                    4,
                    color.stroke_width(2),
                ))?;
                if lo.is_finite() && hi.is_finite() {
                    chart.draw_series(std::iter::once(ErrorBar::new_horizontal(
                        0.0,
                        lo,
                        value,
                        hi,
                        color.stroke_width(3),
                        12,
                    )))?;
                }
                chart.draw_series(std::iter::once(Text::new(
                    format!("critical {value:.2}"),
                    (value, 0.95 - 0.12 * k as f64),
                    (FONT, TICK_SIZE).into_font().color(&color),
                )))?;
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT, TICK_SIZE))
            .draw()?;
        Ok(())
    };
    draw(name, caption, 480, draw_fn)
}

/// Outcome fractions per cell as stacked horizontal bars (completed,
/// extinct, exploded), the cell's finished-run count at the bar's end.
/// `cells`: (label, [completed, extinct, exploded] counts).
pub fn outcome_bars(
    name: &str,
    caption: &str,
    y_desc: &str,
    cells: &[(String, [usize; 3])],
) -> Result<Figure, AnalysisError> {
    let n = cells.len().max(1);
    let height = (110 + 30 * n as u32).max(380);
    draw(name, caption, height, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption("outcomes per cell", (FONT, TITLE_SIZE))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(120)
            .build_cartesian_2d(0.0..1.35, (0..n - 1).into_segmented())?;
        let yl = |v: &SegmentValue<usize>| match v {
            SegmentValue::CenterOf(i) => cells
                .get(*i)
                .map(|c| format!("{} (n={})", c.0, c.1.iter().sum::<usize>()))
                .unwrap_or_default(),
            _ => String::new(),
        };
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_desc("fraction of finished runs")
            .y_desc(y_desc)
            .axis_desc_style((FONT, LABEL_SIZE))
            .label_style((FONT, TICK_SIZE))
            .x_label_formatter(&|v: &f64| {
                if *v > 1.0 + 1e-9 {
                    String::new()
                } else {
                    tick(v)
                }
            })
            .y_labels(n)
            .y_label_formatter(&yl)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (k, (o, label)) in OUTCOMES.iter().enumerate() {
            let color = outcome_color(*o);
            let bars: Vec<Rectangle<(f64, SegmentValue<usize>)>> = cells
                .iter()
                .enumerate()
                .filter_map(|(i, (_, c))| {
                    let total: usize = c.iter().sum();
                    (total > 0 && c[k] > 0).then(|| {
                        let below = c[..k].iter().sum::<usize>() as f64 / total as f64;
                        let upto = below + c[k] as f64 / total as f64;
                        Rectangle::new(
                            [
                                (below, SegmentValue::Exact(i)),
                                (upto, SegmentValue::Exact(i + 1)),
                            ],
                            color.filled(),
                        )
                    })
                })
                .collect();
            chart
                .draw_series(bars)?
                .label(*label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 20, y + 6)], color.filled())
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT, TICK_SIZE))
            .draw()?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn special_charts_draw() {
        let values = vec![vec![0.0, 0.5], vec![1.0, f64::NAN]];
        let labels = vec!["9".to_owned(), "11".to_owned()];
        let f = heatmap(&Heatmap {
            name: "h",
            caption: "c",
            title: "t",
            x_desc: "zones.count",
            y_desc: "energy.mating_cost",
            x_labels: &labels,
            y_labels: &labels,
            values: &values,
            scale_desc: "rate",
            range: Some((0.0, 1.0)),
            digits: 2,
        })
        .unwrap();
        assert!(f.svg.contains("no runs") && f.svg.contains("0.50"));
        let h = outcome_histogram(
            "x",
            "c",
            "t",
            "robots",
            &[(3.0, Outcome::Completed), (0.0, Outcome::Extinct)],
        )
        .unwrap();
        assert!(h.svg.contains("extinct"));
        let s = outcome_scatter(
            "s",
            "c",
            "t",
            "robots",
            "m",
            &[(3.0, 1.0, Outcome::Exploded)],
        )
        .unwrap();
        assert!(s.svg.contains("exploded (1)"));
        let b = outcome_bars(
            "b",
            "c",
            "zones.count",
            &[("9".into(), [1, 2, 0]), ("11".into(), [0, 0, 0])],
        )
        .unwrap();
        assert!(b.svg.contains("9 (n=3)") && b.svg.contains("11 (n=0)"));
    }
}
