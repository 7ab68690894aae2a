//! The figures, drawn with `plotters` into SVG strings, in one style:
//! white background, sans-serif text (axis labels 16 px, titles 20 px),
//! axis labels with units, a legend on every multi-series chart, 800 px
//! wide. Outcomes have fixed colours everywhere: completed green, extinct
//! red, exploded orange.
//!
//! This file holds the style and the generic line chart ([`Panel`]); the
//! special charts (heatmap, histogram, scatter, phi) are in `charts.rs`.

use plotters::coord::Shift;
use plotters::prelude::*;
use record::Outcome;

use crate::error::AnalysisError;

/// Width of every figure, px.
pub const WIDTH: u32 = 800;
/// Font of every figure.
pub const FONT: &str = "sans-serif";
/// Axis label and legend text size, px.
pub const LABEL_SIZE: u32 = 16;
/// Tick label size, px.
pub const TICK_SIZE: u32 = 14;
/// Panel title size, px.
pub const TITLE_SIZE: u32 = 20;

/// The result type of drawing code (plotters' errors are boxed).
pub(crate) type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// A finished figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem (`figures/<name>.svg`) and HTML id.
    pub name: String,
    /// One line saying what the figure shows.
    pub caption: String,
    /// The SVG document.
    pub svg: String,
}

/// Draws a `WIDTH` x `height` figure with `f`.
pub(crate) fn draw(
    name: &str,
    caption: &str,
    height: u32,
    f: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult,
) -> Result<Figure, AnalysisError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        let result = root
            .fill(&WHITE)
            .map_err(|e| e.into())
            .and_then(|()| f(&root))
            .and_then(|()| root.present().map_err(|e| e.into()));
        result.map_err(|e| AnalysisError::Figure {
            name: name.to_owned(),
            message: e.to_string(),
        })?;
    }
    Ok(Figure {
        name: name.to_owned(),
        caption: caption.to_owned(),
        svg,
    })
}

/// The colour of an outcome.
pub fn outcome_color(o: Outcome) -> RGBColor {
    match o {
        Outcome::Completed => RGBColor(46, 125, 50),
        Outcome::Extinct => RGBColor(198, 40, 40),
        Outcome::Exploded => RGBColor(239, 108, 0),
    }
}

/// A qualitative palette (Tableau 10) for series such as cells.
pub fn series_color(i: usize) -> RGBColor {
    const P: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    P[i % P.len()]
}

/// A line of a [`Panel`]; NaN points break it.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend entry (none: not in the legend).
    pub label: Option<String>,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Stroke width, px.
    pub width: u32,
    /// Opacity.
    pub alpha: f64,
}

impl Line {
    /// A labelled 2 px line.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self {
            label: Some(label.into()),
            points,
            color,
            width: 2,
            alpha: 1.0,
        }
    }
}

/// A shaded band between two curves sharing their x values.
#[derive(Debug, Clone)]
pub struct Band {
    /// Legend entry.
    pub label: Option<String>,
    /// (x, low, high); NaN rows break the band.
    pub points: Vec<(f64, f64, f64)>,
    /// Colour (drawn at 25% opacity).
    pub color: RGBColor,
}

/// Marker shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A filled circle.
    Circle,
    /// A cross (x).
    Cross,
    /// A filled triangle.
    Triangle,
}

/// Point markers.
#[derive(Debug, Clone)]
pub struct Markers {
    /// Legend entry.
    pub label: Option<String>,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Shape.
    pub shape: Shape,
}

/// A line chart: bands, then lines, then markers, on shared axes.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Title above the plot.
    pub title: String,
    /// x axis label, with unit.
    pub x_desc: String,
    /// y axis label, with unit.
    pub y_desc: String,
    /// Shaded bands.
    pub bands: Vec<Band>,
    /// Lines.
    pub lines: Vec<Line>,
    /// Markers.
    pub markers: Vec<Markers>,
    /// Start the y axis at 0 (counts, populations).
    pub y_from_zero: bool,
    /// Legend in the upper left instead of the upper right.
    pub legend_left: bool,
}

/// Splits points at NaN into runs of finite points.
pub(crate) fn segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![Vec::new()];
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            if let Some(last) = out.last_mut() {
                last.push((x, y));
            }
        } else if out.last().is_some_and(|l| !l.is_empty()) {
            out.push(Vec::new());
        }
    }
    out.retain(|s| !s.is_empty());
    out
}

/// A range covering the finite values, padded by 5% (1 when degenerate).
pub(crate) fn padded_range(values: impl IntoIterator<Item = f64>, from_zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if from_zero {
        lo = lo.min(0.0);
    }
    let span = hi - lo;
    if span <= 0.0 {
        let pad = if hi.abs() > 0.0 { hi.abs() * 0.1 } else { 1.0 };
        return (
            lo - if from_zero && lo == 0.0 { 0.0 } else { pad },
            hi + pad,
        );
    }
    let lo = if from_zero && lo >= 0.0 {
        lo
    } else {
        lo - 0.05 * span
    };
    (lo, hi + 0.05 * span)
}

/// A compact tick label: integers without decimals, others with up to
/// three significant decimals.
pub(crate) fn tick(v: &f64) -> String {
    if (v.round() - v).abs() < 1e-9 && v.abs() < 1e9 {
        return format!("{}", v.round() as i64);
    }
    let s = if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    };
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

/// Draws `panel` into `area`.
pub(crate) fn draw_panel(area: &DrawingArea<SVGBackend<'_>, Shift>, panel: &Panel) -> DrawResult {
    let xs = panel
        .lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.0))
        .chain(
            panel
                .bands
                .iter()
                .flat_map(|b| b.points.iter().map(|p| p.0)),
        )
        .chain(
            panel
                .markers
                .iter()
                .flat_map(|m| m.points.iter().map(|p| p.0)),
        );
    let ys = panel
        .lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .chain(
            panel
                .bands
                .iter()
                .flat_map(|b| b.points.iter().flat_map(|p| [p.1, p.2])),
        )
        .chain(
            panel
                .markers
                .iter()
                .flat_map(|m| m.points.iter().map(|p| p.1)),
        );
    let (x0, x1) = padded_range(xs, false);
    let (y0, y1) = padded_range(ys, panel.y_from_zero);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, TITLE_SIZE))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    // Generations are whole numbers: no 0.5 ticks.
    let whole = |v: &f64| {
        if (v.round() - v).abs() < 1e-9 {
            tick(v)
        } else {
            String::new()
        }
    };
    let x_fmt: &dyn Fn(&f64) -> String = if panel.x_desc == "generation" {
        &whole
    } else {
        &tick
    };
    chart
        .configure_mesh()
        .x_desc(&panel.x_desc)
        .y_desc(&panel.y_desc)
        .axis_desc_style((FONT, LABEL_SIZE))
        .label_style((FONT, TICK_SIZE))
        .x_label_formatter(x_fmt)
        .y_label_formatter(&tick)
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()?;
    let mut legend = false;
    for band in &panel.bands {
        let mut first = true;
        let mut runs: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new()];
        for &p in &band.points {
            if p.0.is_finite() && p.1.is_finite() && p.2.is_finite() {
                if let Some(last) = runs.last_mut() {
                    last.push(p);
                }
            } else if runs.last().is_some_and(|l| !l.is_empty()) {
                runs.push(Vec::new());
            }
        }
        for rows in runs.iter().filter(|r| !r.is_empty()) {
            let mut poly: Vec<(f64, f64)> = rows.iter().map(|p| (p.0, p.2)).collect();
            poly.extend(rows.iter().rev().map(|p| (p.0, p.1)));
            let color = band.color.mix(0.25);
            let s = chart.draw_series(std::iter::once(Polygon::new(poly, color.filled())))?;
            if first && let Some(label) = &band.label {
                legend = true;
                s.label(label).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 20, y + 6)], color.filled())
                });
            }
            first = false;
        }
    }
    for line in &panel.lines {
        let style = line.color.mix(line.alpha).stroke_width(line.width);
        let mut first = true;
        for seg in segments(&line.points) {
            let s = chart.draw_series(LineSeries::new(seg, style))?;
            if first && let Some(label) = &line.label {
                legend = true;
                s.label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
            first = false;
        }
    }
    for m in &panel.markers {
        let color = m.color;
        let pts: Vec<(f64, f64)> = m
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let s = match m.shape {
            Shape::Circle => {
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))?
            }
            Shape::Cross => {
                chart.draw_series(pts.iter().map(|&p| Cross::new(p, 5, color.stroke_width(2))))?
            }
            Shape::Triangle => chart.draw_series(
                pts.iter()
                    .map(|&p| TriangleMarker::new(p, 6, color.filled())),
            )?,
        };
        if let Some(label) = &m.label {
            legend = true;
            let shape = m.shape;
            s.label(label).legend(
                move |(x, y)| -> DynElement<'static, SVGBackend<'_>, (i32, i32)> {
                    match shape {
                        Shape::Circle => Circle::new((x + 10, y), 4, color.filled()).into_dyn(),
                        Shape::Cross => {
                            Cross::new((x + 10, y), 5, color.stroke_width(2)).into_dyn()
                        }
                        Shape::Triangle => {
                            TriangleMarker::new((x + 10, y), 6, color.filled()).into_dyn()
                        }
                    }
                },
            );
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .position(if panel.legend_left {
                SeriesLabelPosition::UpperLeft
            } else {
                SeriesLabelPosition::UpperRight
            })
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT, TICK_SIZE))
            .draw()?;
    }
    Ok(())
}

/// A figure of panels stacked vertically, each `panel_height` px.
pub fn panels_figure(
    name: &str,
    caption: &str,
    panels: &[Panel],
    panel_height: u32,
) -> Result<Figure, AnalysisError> {
    let n = panels.len().max(1) as u32;
    draw(name, caption, panel_height * n, |root| {
        let areas = root.split_evenly((n as usize, 1));
        for (area, panel) in areas.iter().zip(panels) {
            draw_panel(area, panel)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_compact() {
        assert_eq!(tick(&0.6), "0.6");
        assert_eq!(tick(&4.5), "4.5");
        assert_eq!(tick(&-0.25), "-0.25");
        assert_eq!(tick(&3.0), "3");
        assert_eq!(tick(&0.0001), "0");
    }

    #[test]
    fn segments_break_at_nan() {
        let s = segments(&[(0.0, 1.0), (1.0, f64::NAN), (2.0, 2.0), (3.0, 3.0)]);
        assert_eq!(s, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
    }

    #[test]
    fn a_panel_is_an_svg_with_its_labels() {
        let p = Panel {
            title: "population".into(),
            x_desc: "generation".into(),
            y_desc: "robots".into(),
            lines: vec![Line::new(
                "median",
                vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0)],
                series_color(0),
            )],
            bands: vec![Band {
                label: Some("25-75%".into()),
                points: vec![(0.0, 0.5, 1.5), (2.0, 2.0, 4.0)],
                color: series_color(0),
            }],
            markers: vec![Markers {
                label: Some("extinct".into()),
                points: vec![(2.0, 0.0)],
                color: outcome_color(Outcome::Extinct),
                shape: Shape::Cross,
            }],
            ..Panel::default()
        };
        let f = panels_figure("t", "a test", &[p.clone(), p], 300).unwrap();
        assert!(f.svg.starts_with("<svg"), "{}", &f.svg[..50]);
        for text in ["generation", "robots", "median", "25-75%", "extinct"] {
            assert!(f.svg.contains(text), "{text}");
        }
    }
}
