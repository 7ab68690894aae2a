//! `/arena/markers`: the arena as a `visualization_msgs/MarkerArray` for
//! RViz or Foxglove (fixed frame `arena`). Plain code, built only on the
//! steps it goes out ([`due`]), off the lockstep's per-step path.
//!
//! One array: a DELETEALL (so robots of an earlier window disappear), then
//! namespace `robots` (a CUBE per slot at the torso pose, id = slot),
//! `labels` (a TEXT_VIEW_FACING with the individual id above it, id =
//! slot), `zones` (a flat translucent CYLINDER per zone, id = zone index)
//! and `world` (a LINE_STRIP around the world box, id 0).

use msgs::{ColorRGBA, Header, Marker, MarkerArray, Point, Pose, Time, Vector3};
use world::Vec2;

/// `/arena/markers` goes out every this many physics steps (0.5 s
/// simulated), and at a window's first step.
pub const MARKERS_EVERY: u64 = 250;

/// Torso box, m: 0.3 across (body x) by 0.4 along the body's long axis
/// (body y: the core -> butt axis at yaw 0) by 0.1 high.
pub const TORSO_SCALE: Vector3 = Vector3 {
    x: 0.3,
    y: 0.4,
    z: 0.1,
};
/// Height of a label above the torso, m.
pub const LABEL_ABOVE: f64 = 0.5;
/// Letter height of a label, m.
pub const LABEL_HEIGHT: f64 = 0.3;
/// Zone disc thickness, m.
pub const ZONE_HEIGHT: f64 = 0.01;
/// Line width of the world box, m.
pub const BOX_LINE: f64 = 0.05;
/// The frame of every marker.
pub const FRAME: &str = "arena";

/// Whether the markers go out after physics step `step` (the observer sees
/// steps 1, 2, ...).
pub fn due(step: u64) -> bool {
    step == 1 || step.is_multiple_of(MARKERS_EVERY)
}

/// One robot of the view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotMark {
    /// The individual's id.
    pub id: u64,
    /// Torso position, m.
    pub position: [f64; 3],
    /// Torso yaw, rad.
    pub yaw: f64,
}

/// What stays the same for a window: world size and zones.
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    /// World width W and height H, m.
    pub world: [f64; 2],
    /// Zone radius, m.
    pub zone_radius: f64,
    /// Zone centres, m.
    pub zones: &'a [Vec2],
}

/// The colour of slot `k`: hues spaced by the golden angle, so neighbouring
/// slots differ and no two of the first few dozen look alike.
pub fn slot_color(k: usize) -> ColorRGBA {
    let h = (k as f64 * 0.618_033_988_749_895).fract() * 6.0;
    let (s, v) = (0.75, 0.95);
    let c = v * s;
    let x = c * (1.0 - (h % 2.0 - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    ColorRGBA {
        r: (r + m) as f32,
        g: (g + m) as f32,
        b: (b + m) as f32,
        a: 1.0,
    }
}

fn marker(stamp: Time, ns: &str, id: usize, kind: i32) -> Marker {
    Marker {
        header: Header {
            stamp,
            frame_id: FRAME.into(),
        },
        ns: ns.into(),
        id: i32::try_from(id).unwrap_or(i32::MAX),
        kind,
        action: Marker::ADD,
        ..Marker::default()
    }
}

/// The array at simulation time `stamp`: `robots` in slot order.
pub fn arena_markers(
    stamp: Time,
    view: &View<'_>,
    robots: impl ExactSizeIterator<Item = RobotMark>,
) -> MarkerArray {
    let n = robots.len();
    let mut markers = Vec::with_capacity(2 + 2 * n + view.zones.len());
    markers.push(Marker {
        action: Marker::DELETEALL,
        ..marker(stamp, "", 0, Marker::CUBE)
    });
    let mut labels = Vec::with_capacity(n);
    for (k, r) in robots.enumerate() {
        let [x, y, z] = r.position;
        let mut pose = Pose::planar(x, y, r.yaw);
        pose.position.z = z;
        markers.push(Marker {
            pose,
            scale: TORSO_SCALE,
            color: slot_color(k),
            ..marker(stamp, "robots", k, Marker::CUBE)
        });
        let mut above = Pose::planar(x, y, 0.0);
        above.position.z = z + LABEL_ABOVE;
        labels.push(Marker {
            pose: above,
            scale: Vector3 {
                x: 0.0,
                y: 0.0,
                z: LABEL_HEIGHT,
            },
            color: ColorRGBA {
                r: 1.0,
                g: 1.0,
                b: 1.0,
                a: 1.0,
            },
            text: r.id.to_string(),
            ..marker(stamp, "labels", k, Marker::TEXT_VIEW_FACING)
        });
    }
    markers.append(&mut labels);
    let d = 2.0 * view.zone_radius;
    for (i, c) in view.zones.iter().enumerate() {
        let mut pose = Pose::planar(c[0], c[1], 0.0);
        pose.position.z = ZONE_HEIGHT / 2.0;
        markers.push(Marker {
            pose,
            scale: Vector3 {
                x: d,
                y: d,
                z: ZONE_HEIGHT,
            },
            color: ColorRGBA {
                r: 0.2,
                g: 0.9,
                b: 0.3,
                a: 0.3,
            },
            ..marker(stamp, "zones", i, Marker::CYLINDER)
        });
    }
    let [w, h] = view.world;
    let corner = |x: f64, y: f64| Point { x, y, z: 0.0 };
    markers.push(Marker {
        pose: Pose::planar(0.0, 0.0, 0.0),
        scale: Vector3 {
            x: BOX_LINE,
            y: 0.0,
            z: 0.0,
        },
        color: ColorRGBA {
            r: 0.7,
            g: 0.7,
            b: 0.7,
            a: 1.0,
        },
        points: vec![
            corner(0.0, 0.0),
            corner(w, 0.0),
            corner(w, h),
            corner(0.0, h),
            corner(0.0, 0.0),
        ],
        ..marker(stamp, "world", 0, Marker::LINE_STRIP)
    });
    MarkerArray { markers }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robots() -> Vec<RobotMark> {
        vec![
            RobotMark {
                id: 7,
                position: [1.0, 2.0, 0.1],
                yaw: std::f64::consts::FRAC_PI_2,
            },
            RobotMark {
                id: 42,
                position: [3.0, 4.0, 0.12],
                yaw: 0.0,
            },
        ]
    }

    #[test]
    fn due_steps() {
        assert!(due(1));
        assert!(!due(2));
        assert!(!due(249));
        assert!(due(250));
        assert!(due(500));
    }

    #[test]
    fn layout() {
        let zones = [[5.0, 6.0]];
        let view = View {
            world: [25.0, 20.0],
            zone_radius: 2.0,
            zones: &zones,
        };
        let a = arena_markers(Time::from_nanos(2_000_000), &view, robots().into_iter());
        let m = &a.markers;
        assert_eq!(m.len(), 1 + 2 * 2 + 1 + 1);
        assert_eq!(m.capacity(), m.len(), "no reallocation");
        assert_eq!(m[0].action, Marker::DELETEALL);
        assert_eq!(m[0].ns, "");
        for x in m {
            assert_eq!(x.header.frame_id, "arena");
            assert_eq!(x.header.stamp, Time::from_nanos(2_000_000));
        }
        let kinds: Vec<(i32, &str, i32)> = m[1..]
            .iter()
            .map(|x| (x.kind, x.ns.as_str(), x.id))
            .collect();
        assert_eq!(
            kinds,
            vec![
                (Marker::CUBE, "robots", 0),
                (Marker::CUBE, "robots", 1),
                (Marker::TEXT_VIEW_FACING, "labels", 0),
                (Marker::TEXT_VIEW_FACING, "labels", 1),
                (Marker::CYLINDER, "zones", 0),
                (Marker::LINE_STRIP, "world", 0),
            ]
        );
        assert_eq!(m[1].pose.position.z, 0.1);
        assert!((m[1].pose.orientation.z - (0.5f64).sqrt()).abs() < 1e-12);
        assert_eq!(m[1].scale, TORSO_SCALE);
        assert_ne!(m[1].color, m[2].color);
        assert_eq!(m[3].text, "7");
        assert_eq!(m[4].text, "42");
        assert!((m[4].pose.position.z - 0.62).abs() < 1e-12);
        assert_eq!(m[5].scale.x, 4.0);
        assert_eq!(m[5].scale.z, ZONE_HEIGHT);
        assert!(m[5].color.a < 1.0);
        assert_eq!(m[6].points.len(), 5);
        assert_eq!(
            m[6].points[2],
            Point {
                x: 25.0,
                y: 20.0,
                z: 0.0
            }
        );
    }

    #[test]
    fn colors_distinct_and_valid() {
        let cs: Vec<ColorRGBA> = (0..32).map(slot_color).collect();
        for (i, c) in cs.iter().enumerate() {
            for v in [c.r, c.g, c.b] {
                assert!((0.0..=1.0).contains(&v), "{c:?}");
            }
            for d in &cs[..i] {
                assert_ne!(c, d);
            }
        }
    }
}
