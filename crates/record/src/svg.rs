//! A top-down SVG picture of the arena for one generation: the periodic
//! world box, each robot's trajectory, its end position, id and fitness,
//! and the zones as dashed circles. Hand-written SVG text; y points up.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::RecordError;

/// Picture scale, pixels per metre.
pub const PX_PER_METRE: f64 = 32.0;
/// Space around the world box, pixels; the title sits in the top margin.
const MARGIN_PX: f64 = 40.0;
/// The folder of the pictures inside the run directory.
pub const PICTURES_DIR: &str = "pictures";

/// What one picture shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ArenaScene {
    /// The generation, for the title and file name.
    pub generation: u64,
    /// World size along x, metres (the world is [0, width) x [0, height),
    /// periodic).
    pub width: f64,
    /// World size along y, metres.
    pub height: f64,
    /// The robots, drawn in this order.
    pub robots: Vec<RobotTrace>,
    /// The zones.
    pub zones: Vec<ZoneMark>,
}

/// One robot's path during the generation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RobotTrace {
    /// The robot id, for the label and colour.
    pub id: u64,
    /// Its fitness, for the label.
    pub fitness: f64,
    /// Positions in time order, world coordinates, metres. A step longer
    /// than half the world along an axis is a crossing of the periodic seam.
    pub points: Vec<[f64; 2]>,
}

/// A zone, drawn as a dashed circle (with its periodic copies where it
/// crosses an edge).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ZoneMark {
    /// Centre, world coordinates, metres.
    pub centre: [f64; 2],
    /// Radius, metres.
    pub radius: f64,
}

/// Maps world coordinates (metres, y up) to picture pixels (y down).
struct Frame {
    width: f64,
    height: f64,
}

impl Frame {
    fn x(&self, x: f64) -> f64 {
        MARGIN_PX + x * PX_PER_METRE
    }

    fn y(&self, y: f64) -> f64 {
        MARGIN_PX + (self.height - y) * PX_PER_METRE
    }

    /// Wraps a point into [0, W) x [0, H).
    fn wrap(&self, p: [f64; 2]) -> [f64; 2] {
        [p[0].rem_euclid(self.width), p[1].rem_euclid(self.height)]
    }
}

/// A stable, well-spread colour per robot id (golden-angle hues).
/// A fully saturated, bright colour of hue `turns` (any real; 0 red, 1/3
/// green, 2/3 blue), RGB in [0, 1]: the robots' colours in the videos and
/// the live view.
pub fn hue_rgb(turns: f64) -> [f64; 3] {
    let h = turns.rem_euclid(1.0) * 6.0;
    let x = 1.0 - ((h % 2.0) - 1.0).abs();
    match h as u32 {
        0 => [1.0, x, 0.0],
        1 => [x, 1.0, 0.0],
        2 => [0.0, 1.0, x],
        3 => [0.0, x, 1.0],
        4 => [x, 0.0, 1.0],
        _ => [1.0, 0.0, x],
    }
}

fn robot_colour(id: u64) -> String {
    let hue = ((id % 1_000_000) as f64 * 137.507_764).rem_euclid(360.0);
    format!("hsl({hue:.0},70%,38%)")
}

/// Cuts a trajectory into polylines at the periodic seam. At each crossing
/// the piece before is continued one step past the edge and the piece after
/// starts one step before it, so the clipped picture shows the path reaching
/// both edges.
fn split_at_seam(frame: &Frame, points: &[[f64; 2]]) -> Vec<Vec<[f64; 2]>> {
    let mut pieces = Vec::new();
    let mut piece: Vec<[f64; 2]> = Vec::new();
    let mut prev: Option<[f64; 2]> = None;
    for p in points
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
    {
        let p = frame.wrap(*p);
        if let Some(a) = prev {
            let raw = [p[0] - a[0], p[1] - a[1]];
            if raw[0].abs() > frame.width / 2.0 || raw[1].abs() > frame.height / 2.0 {
                let d = [
                    raw[0] - frame.width * (raw[0] / frame.width).round(),
                    raw[1] - frame.height * (raw[1] / frame.height).round(),
                ];
                piece.push([a[0] + d[0], a[1] + d[1]]);
                pieces.push(std::mem::take(&mut piece));
                piece.push([p[0] - d[0], p[1] - d[1]]);
            }
        }
        piece.push(p);
        prev = Some(p);
    }
    if !piece.is_empty() {
        pieces.push(piece);
    }
    pieces
}

/// The centres of a circle and of its periodic copies that overlap the world
/// box.
fn zone_copies(frame: &Frame, zone: &ZoneMark) -> Vec<[f64; 2]> {
    let c = frame.wrap(zone.centre);
    let mut copies = Vec::new();
    for sy in [0.0, -1.0, 1.0] {
        for sx in [0.0, -1.0, 1.0] {
            let q = [c[0] + sx * frame.width, c[1] + sy * frame.height];
            let near = [q[0].clamp(0.0, frame.width), q[1].clamp(0.0, frame.height)];
            let dist = (q[0] - near[0]).hypot(q[1] - near[1]);
            if dist < zone.radius {
                copies.push(q);
            }
        }
    }
    copies
}

/// How a scene is drawn beyond what it holds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SceneLook {
    /// The title (default: the generation, robot count and world size).
    pub title: Option<String>,
    /// The key each robot's colour is picked by (e.g. its lineage), by
    /// robot id; a robot not in it is coloured by its id.
    pub colour_key: std::collections::BTreeMap<u64, u64>,
}

/// Renders the scene as a standalone SVG document. The same scene always
/// gives the same text (coordinates are printed with two decimals).
pub fn render_arena_svg(scene: &ArenaScene) -> String {
    render_arena_svg_with(scene, &SceneLook::default())
}

/// [`render_arena_svg`] with a title and colours of its own.
pub fn render_arena_svg_with(scene: &ArenaScene, look: &SceneLook) -> String {
    let colour_of = |id: u64| robot_colour(look.colour_key.get(&id).copied().unwrap_or(id));
    let valid = |x: f64| x.is_finite() && x > 0.0;
    let frame = Frame {
        width: if valid(scene.width) { scene.width } else { 1.0 },
        height: if valid(scene.height) {
            scene.height
        } else {
            1.0
        },
    };
    let box_w = frame.width * PX_PER_METRE;
    let box_h = frame.height * PX_PER_METRE;
    let total_w = box_w + 2.0 * MARGIN_PX;
    let total_h = box_h + 2.0 * MARGIN_PX;
    let mut s = String::with_capacity(4096 + 64 * scene.robots.len() * 32);
    // Writing to a String cannot fail; the results are ignored throughout.
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{total_w:.0}" height="{total_h:.0}" viewBox="0 0 {total_w:.2} {total_h:.2}">"#
    );
    let title = look.title.clone().unwrap_or_else(|| {
        format!(
            "generation {} - {} robots - {} x {} m periodic world",
            scene.generation,
            scene.robots.len(),
            frame.width,
            frame.height
        )
    });
    let _ = writeln!(s, "<title>{title}</title>");
    let _ = writeln!(
        s,
        r#"<defs><clipPath id="world"><rect x="{m:.2}" y="{m:.2}" width="{box_w:.2}" height="{box_h:.2}"/></clipPath></defs>"#,
        m = MARGIN_PX
    );
    let _ = writeln!(
        s,
        r##"<rect class="world" x="{m:.2}" y="{m:.2}" width="{box_w:.2}" height="{box_h:.2}" fill="#f8f8f4" stroke="#333" stroke-width="1.5"/>"##,
        m = MARGIN_PX
    );
    let _ = writeln!(
        s,
        r#"<text class="title" x="{m:.2}" y="{ty:.2}" font-family="sans-serif" font-size="16">{title}</text>"#,
        m = MARGIN_PX,
        ty = MARGIN_PX / 2.0 + 6.0
    );

    let _ = writeln!(
        s,
        r##"<g class="zones" clip-path="url(#world)" fill="#3c9" fill-opacity="0.08" stroke="#286" stroke-width="1.5" stroke-dasharray="6 4">"##
    );
    for zone in &scene.zones {
        let drawable = zone.radius.is_finite()
            && zone.radius > 0.0
            && zone.centre.iter().all(|x| x.is_finite());
        if !drawable {
            continue;
        }
        for c in zone_copies(&frame, zone) {
            let _ = writeln!(
                s,
                r#"<circle class="zone" cx="{:.2}" cy="{:.2}" r="{:.2}"/>"#,
                frame.x(c[0]),
                frame.y(c[1]),
                zone.radius * PX_PER_METRE
            );
        }
    }
    s.push_str("</g>\n");

    let _ = writeln!(
        s,
        r#"<g class="trajectories" clip-path="url(#world)" fill="none" stroke-width="1.5" stroke-linejoin="round">"#
    );
    for robot in &scene.robots {
        let colour = colour_of(robot.id);
        for piece in split_at_seam(&frame, &robot.points) {
            if piece.len() < 2 {
                continue;
            }
            let _ = write!(
                s,
                r#"<polyline data-robot="{}" stroke="{colour}" points=""#,
                robot.id
            );
            for (i, p) in piece.iter().enumerate() {
                if i > 0 {
                    s.push(' ');
                }
                let _ = write!(s, "{:.2},{:.2}", frame.x(p[0]), frame.y(p[1]));
            }
            s.push_str("\"/>\n");
        }
    }
    s.push_str("</g>\n");

    let _ = writeln!(
        s,
        r#"<g class="robots" font-family="sans-serif" font-size="10">"#
    );
    for robot in &scene.robots {
        let Some(end) = robot
            .points
            .iter()
            .rev()
            .find(|p| p[0].is_finite() && p[1].is_finite())
        else {
            continue;
        };
        let end = frame.wrap(*end);
        let (x, y) = (frame.x(end[0]), frame.y(end[1]));
        let colour = colour_of(robot.id);
        let _ = writeln!(
            s,
            r#"<circle class="robot" data-robot="{}" cx="{x:.2}" cy="{y:.2}" r="3" fill="{colour}"/>"#,
            robot.id
        );
        // Keep labels of robots near the right edge inside the picture.
        let (lx, anchor) = if x > MARGIN_PX + box_w - 60.0 {
            (x - 5.0, "end")
        } else {
            (x + 5.0, "start")
        };
        let _ = writeln!(
            s,
            r#"<text class="label" x="{lx:.2}" y="{:.2}" text-anchor="{anchor}" fill="{colour}">{} f={:.2}</text>"#,
            y - 5.0,
            robot.id,
            robot.fitness
        );
    }
    s.push_str("</g>\n</svg>\n");
    s
}

/// The path of the picture of `generation`: `dir/pictures/gen_00012.svg`.
pub fn picture_path(dir: impl AsRef<Path>, generation: u64) -> PathBuf {
    dir.as_ref()
        .join(PICTURES_DIR)
        .join(format!("gen_{generation:05}.svg"))
}

/// Writes `svg` as the picture of `generation` in the run directory `dir`
/// (creating `pictures/`), and returns its path.
pub fn write_picture(
    dir: impl AsRef<Path>,
    generation: u64,
    svg: &str,
) -> Result<PathBuf, RecordError> {
    let path = picture_path(&dir, generation);
    let pictures = dir.as_ref().join(PICTURES_DIR);
    std::fs::create_dir_all(&pictures).map_err(RecordError::io(&pictures))?;
    std::fs::write(&path, svg).map_err(RecordError::io(&path))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdir::TestDir;

    /// Checks that every tag is closed in order; returns the tag names seen.
    fn check_balanced(svg: &str) -> Vec<String> {
        let mut stack: Vec<String> = Vec::new();
        let mut seen = Vec::new();
        let mut rest = svg;
        while let Some(start) = rest.find('<') {
            let end = rest[start..].find('>').expect("unclosed tag") + start;
            let tag = &rest[start + 1..end];
            rest = &rest[end + 1..];
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(stack.pop().as_deref(), Some(name), "mismatched </{name}>");
            } else {
                let name = tag.split_whitespace().next().unwrap().trim_end_matches('/');
                seen.push(name.to_owned());
                if !tag.ends_with('/') {
                    stack.push(name.to_owned());
                }
            }
            assert!(
                !stack.is_empty() || rest.trim().is_empty(),
                "content after </svg>"
            );
        }
        assert!(stack.is_empty(), "unclosed: {stack:?}");
        seen
    }

    fn scene() -> ArenaScene {
        ArenaScene {
            generation: 12,
            width: 25.0,
            height: 20.0,
            robots: vec![
                RobotTrace {
                    id: 17,
                    fitness: 0.4213,
                    points: vec![[1.0, 1.0], [2.0, 1.5], [3.0, 2.5]],
                },
                RobotTrace {
                    id: 5,
                    fitness: 1.0,
                    points: vec![[24.5, 10.0], [24.9, 10.0], [0.1, 10.0], [0.6, 10.2]],
                },
            ],
            zones: vec![ZoneMark {
                centre: [12.5, 10.0],
                radius: 2.0,
            }],
        }
    }

    fn count(svg: &str, needle: &str) -> usize {
        svg.matches(needle).count()
    }

    #[test]
    fn picture_has_box_title_zones_and_labels() {
        let svg = render_arena_svg(&scene());
        let tags = check_balanced(&svg);
        assert_eq!(tags.iter().filter(|t| *t == "svg").count(), 1);
        assert!(svg.starts_with("<svg ") && svg.ends_with("</svg>\n"));
        assert!(svg.contains("generation 12"));
        assert!(svg.contains(r#"class="world""#));
        assert_eq!(count(&svg, r#"class="zone""#), 1);
        assert!(svg.contains("stroke-dasharray"));
        assert!(svg.contains(">17 f=0.42</text>"), "{svg}");
        assert!(svg.contains(">5 f=1.00</text>"));
        assert_eq!(count(&svg, r#"class="robot""#), 2);
        // The zone centre maps to the middle of the box, y flipped.
        assert!(
            svg.contains(r#"cx="440.00" cy="360.00" r="64.00""#),
            "{svg}"
        );
    }

    #[test]
    fn y_points_up() {
        let mut s = scene();
        s.robots = vec![RobotTrace {
            id: 1,
            fitness: 0.0,
            points: vec![[0.0, 0.0], [0.0, 1.0]],
        }];
        let svg = render_arena_svg(&s);
        // y = 0 is the bottom of the box (40 + 20 * 32), y = 1 is above it.
        assert!(
            svg.contains(r#"points="40.00,680.00 40.00,648.00""#),
            "{svg}"
        );
    }

    #[test]
    fn seam_crossings_split_the_polyline() {
        let svg = render_arena_svg(&scene());
        assert_eq!(count(&svg, r#"<polyline data-robot="17""#), 1);
        assert_eq!(count(&svg, r#"<polyline data-robot="5""#), 2);
        // No segment spans the picture: every polyline of robot 5 stays
        // within a metre of one edge or the other.
        for line in svg
            .lines()
            .filter(|l| l.contains(r#"data-robot="5" stroke"#))
        {
            let pts = line
                .split("points=\"")
                .nth(1)
                .unwrap()
                .trim_end_matches("\"/>");
            let xs: Vec<f64> = pts
                .split(' ')
                .map(|p| p.split(',').next().unwrap().parse().unwrap())
                .collect();
            let span = xs.iter().cloned().fold(f64::MIN, f64::max)
                - xs.iter().cloned().fold(f64::MAX, f64::min);
            assert!(span < 2.0 * PX_PER_METRE, "{line}");
        }
        // Two points alone on either side of the seam still give two pieces.
        let frame = Frame {
            width: 25.0,
            height: 25.0,
        };
        let pieces = split_at_seam(&frame, &[[24.9, 5.0], [0.1, 5.0]]);
        assert_eq!(pieces.len(), 2);
        assert!((pieces[0][1][0] - 25.1).abs() < 1e-9);
        assert!((pieces[1][0][0] + 0.1).abs() < 1e-9);
        // Crossing in y too, and back.
        let pieces = split_at_seam(&frame, &[[5.0, 0.2], [5.0, 24.8], [5.0, 0.3]]);
        assert_eq!(pieces.len(), 3);
    }

    #[test]
    fn zones_across_edges_get_wrapped_copies() {
        let mut s = scene();
        s.zones = vec![
            ZoneMark {
                centre: [24.5, 10.0],
                radius: 1.0,
            },
            ZoneMark {
                centre: [0.5, 19.5],
                radius: 1.0,
            },
        ];
        let svg = render_arena_svg(&s);
        // One copy across the right edge, three across the corner.
        assert_eq!(count(&svg, r#"class="zone""#), 2 + 4, "{svg}");
        // The copy of the first zone sits left of the box (x = -0.5 m).
        assert!(
            svg.contains(r#"<circle class="zone" cx="24.00" cy="360.00""#),
            "{svg}"
        );
        assert!(svg.contains(r#"clip-path="url(#world)""#));
        check_balanced(&svg);
    }

    #[test]
    fn odd_input_does_not_panic() {
        let s = ArenaScene {
            generation: 0,
            width: f64::NAN,
            height: 0.0,
            robots: vec![
                RobotTrace {
                    id: 1,
                    fitness: f64::NAN,
                    points: vec![],
                },
                RobotTrace {
                    id: 2,
                    fitness: 1.0,
                    points: vec![[f64::NAN, 1.0], [0.5, 0.5]],
                },
            ],
            zones: vec![ZoneMark {
                centre: [f64::INFINITY, 0.0],
                radius: 1.0,
            }],
        };
        let svg = render_arena_svg(&s);
        check_balanced(&svg);
        assert!(svg.contains(">2 f=1.00</text>"));
    }

    #[test]
    fn rendering_is_deterministic_and_written_to_pictures() {
        assert_eq!(render_arena_svg(&scene()), render_arena_svg(&scene()));
        let t = TestDir::new("pictures");
        let svg = render_arena_svg(&scene());
        let path = write_picture(t.path(), 12, &svg).unwrap();
        assert_eq!(path, t.path().join("pictures").join("gen_00012.svg"));
        assert_eq!(std::fs::read_to_string(path).unwrap(), svg);
    }
}
