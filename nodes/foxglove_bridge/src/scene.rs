//! What Foxglove is shown, transport-free: the arena as a `SceneUpdate`
//! (robots, their names and fitness, zones, the periodic box), the poses as
//! `PosesInFrame` and `FrameTransforms`, and the per-generation statistics
//! as a plottable message of its own.

use std::collections::BTreeMap;

use foxglove::schemas::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, LinePrimitive,
    Point3, Pose, PosesInFrame, Quaternion, SceneEntity, SceneUpdate, TextPrimitive, Timestamp,
    Vector3,
};

/// The frame every arena entity is in (as `/arena/poses`' header says).
pub const ARENA_FRAME: &str = "arena";

/// Per-generation statistics (`/evolution/generation`), for Foxglove's
/// plot panel: one numeric field per curve.
#[derive(Debug, Clone, Default, PartialEq, foxglove::Encode)]
pub struct GenerationPlot {
    /// Generation number.
    pub generation: u32,
    /// Live robots after the generation.
    pub population: u64,
    /// Newborns.
    pub births: u64,
    /// Deaths.
    pub deaths: u64,
    /// Matings.
    pub matings: u64,
    /// Fitness of the live population, m.
    pub fitness_min: f64,
    /// Mean fitness, m.
    pub fitness_mean: f64,
    /// Best fitness, m.
    pub fitness_max: f64,
    /// Mean distance between mates, m.
    pub mean_pair_distance: f64,
    /// Mean pairwise periodic distance of the population, m.
    pub dispersion: f64,
}

/// Simulation time (`/clock`): the window's time, s and ns.
#[derive(Debug, Clone, Default, PartialEq, foxglove::Encode)]
pub struct SimClock {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds past `sec`.
    pub nanosec: u32,
    /// The same as seconds.
    pub seconds: f64,
}

/// What the scene is built from.
#[derive(Debug, Clone, Default)]
pub struct ArenaState {
    /// World box, m.
    pub width: f64,
    /// World box, m.
    pub height: f64,
    /// Zone radius, m.
    pub zone_radius: f64,
    /// The current window's robot ids, slot order (from the roster).
    pub ids: Vec<u64>,
    /// Zone centres of the current window, m.
    pub zones: Vec<[f64; 2]>,
    /// Generation of the current window.
    pub generation: u32,
    /// Fitness of every individual seen (`/evolution/genomes`).
    pub fitness: BTreeMap<u64, f64>,
}

/// A robot pose: (x, y, yaw) with yaw about +z, rad.
pub type Planar = [f64; 3];

fn quat_yaw(yaw: f64) -> Quaternion {
    let (s, c) = (yaw / 2.0).sin_cos();
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    }
}

fn pose(x: f64, y: f64, z: f64, yaw: f64) -> Pose {
    Pose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(quat_yaw(yaw)),
    }
}

fn colour(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

/// A hue per robot id, golden-ratio spaced (neighbouring ids far apart).
pub fn robot_colour(id: u64) -> Color {
    let [r, g, b] = record::hue_rgb(id as f64 * 0.618_033_988_749_895);
    colour(r, g, b, 1.0)
}

/// Yaw of a planar quaternion (rotation about z only).
pub fn yaw_of(z: f64, w: f64) -> f64 {
    2.0 * z.atan2(w)
}

/// The robot's name in the scene and in `/tf`.
pub fn robot_frame(id: u64) -> String {
    format!("robot_{id}")
}

/// The scene at `stamp` with the robots at `poses` (slot order).
pub fn scene(state: &ArenaState, poses: &[Planar], stamp: Timestamp) -> SceneUpdate {
    let mut entities = Vec::with_capacity(poses.len() + 2);
    let (w, h) = (state.width, state.height);
    let corner = |x, y| Point3 { x, y, z: 0.0 };
    entities.push(SceneEntity {
        timestamp: Some(stamp),
        frame_id: ARENA_FRAME.into(),
        id: "boundary".into(),
        lines: vec![LinePrimitive {
            // LINE_LOOP
            r#type: 1,
            pose: Some(pose(0.0, 0.0, 0.0, 0.0)),
            thickness: 0.05,
            scale_invariant: false,
            points: vec![
                corner(0.0, 0.0),
                corner(w, 0.0),
                corner(w, h),
                corner(0.0, h),
            ],
            color: Some(colour(0.9, 0.9, 0.9, 1.0)),
            ..Default::default()
        }],
        texts: vec![TextPrimitive {
            pose: Some(pose(0.0, h + 0.5, 0.0, 0.0)),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: Some(colour(1.0, 1.0, 1.0, 1.0)),
            text: format!(
                "generation {}  {} robots  (periodic {w} m x {h} m)",
                state.generation,
                poses.len()
            ),
        }],
        ..Default::default()
    });
    entities.push(SceneEntity {
        timestamp: Some(stamp),
        frame_id: ARENA_FRAME.into(),
        id: "zones".into(),
        cylinders: state
            .zones
            .iter()
            .map(|c| CylinderPrimitive {
                pose: Some(pose(c[0], c[1], 0.005, 0.0)),
                size: Some(Vector3 {
                    x: 2.0 * state.zone_radius,
                    y: 2.0 * state.zone_radius,
                    z: 0.01,
                }),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(colour(1.0, 0.55, 0.1, 0.35)),
            })
            .collect(),
        ..Default::default()
    });
    for (slot, p) in poses.iter().enumerate() {
        let id = state.ids.get(slot).copied().unwrap_or(slot as u64);
        let fitness = state.fitness.get(&id).copied();
        let label = match fitness {
            Some(f) if f.is_finite() => format!("#{id} {f:.2}"),
            _ => format!("#{id}"),
        };
        let (s, c) = p[2].sin_cos();
        entities.push(SceneEntity {
            timestamp: Some(stamp),
            frame_id: ARENA_FRAME.into(),
            id: robot_frame(id),
            cubes: vec![
                // The core box (0.2 m, its centre 0.1 m along the yaw's +y).
                CubePrimitive {
                    pose: Some(pose(p[0] - 0.1 * s, p[1] + 0.1 * c, 0.11, p[2])),
                    size: Some(Vector3 {
                        x: 0.2,
                        y: 0.2,
                        z: 0.2,
                    }),
                    color: Some(robot_colour(id)),
                },
                // The body behind it (neck to butt), grey.
                CubePrimitive {
                    pose: Some(pose(p[0] - 0.45 * s, p[1] + 0.45 * c, 0.06, p[2])),
                    size: Some(Vector3 {
                        x: 0.1,
                        y: 0.5,
                        z: 0.1,
                    }),
                    color: Some(colour(0.6, 0.6, 0.6, 1.0)),
                },
            ],
            texts: vec![TextPrimitive {
                pose: Some(pose(p[0], p[1], 0.45, 0.0)),
                billboard: true,
                font_size: 12.0,
                scale_invariant: true,
                color: Some(colour(1.0, 1.0, 1.0, 1.0)),
                text: label,
            }],
            metadata: vec![foxglove::schemas::KeyValuePair {
                key: "fitness".into(),
                value: fitness.map_or("unknown".into(), |f| format!("{f}")),
            }],
            ..Default::default()
        });
    }
    SceneUpdate {
        // Robots that left (died) since the last update: every entity is
        // replaced, the rest cleared.
        deletions: vec![foxglove::schemas::SceneEntityDeletion {
            timestamp: Some(stamp),
            // ALL
            r#type: 1,
            id: String::new(),
        }],
        entities,
    }
}

/// The poses as Foxglove's `PosesInFrame` (slot order, z 0).
pub fn poses_in_frame(poses: &[Planar], stamp: Timestamp) -> PosesInFrame {
    PosesInFrame {
        timestamp: Some(stamp),
        frame_id: ARENA_FRAME.into(),
        poses: poses.iter().map(|p| pose(p[0], p[1], 0.0, p[2])).collect(),
    }
}

/// One transform per robot, `arena` -> `robot_<id>`.
pub fn transforms(state: &ArenaState, poses: &[Planar], stamp: Timestamp) -> FrameTransforms {
    FrameTransforms {
        transforms: poses
            .iter()
            .enumerate()
            .map(|(slot, p)| FrameTransform {
                timestamp: Some(stamp),
                parent_frame_id: ARENA_FRAME.into(),
                child_frame_id: robot_frame(state.ids.get(slot).copied().unwrap_or(slot as u64)),
                translation: Some(Vector3 {
                    x: p[0],
                    y: p[1],
                    z: 0.0,
                }),
                rotation: Some(quat_yaw(p[2])),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scene_holds_the_box_the_zones_and_every_robot_with_its_name() {
        let mut state = ArenaState {
            width: 25.0,
            height: 20.0,
            zone_radius: 2.0,
            ids: vec![7, 9],
            zones: vec![[3.0, 4.0]],
            generation: 3,
            ..Default::default()
        };
        state.fitness.insert(7, 1.25);
        let s = scene(
            &state,
            &[[1.0, 2.0, 0.0], [5.0, 6.0, 1.0]],
            Timestamp::new(1, 2),
        );
        let ids: Vec<&str> = s.entities.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(ids, ["boundary", "zones", "robot_7", "robot_9"]);
        assert_eq!(s.entities[0].lines[0].points.len(), 4);
        assert_eq!(s.entities[1].cylinders.len(), 1);
        assert_eq!(s.entities[2].texts[0].text, "#7 1.25");
        assert_eq!(s.entities[3].texts[0].text, "#9");
        let t = transforms(&state, &[[1.0, 2.0, 0.5]], Timestamp::new(0, 0));
        let q = t.transforms[0].rotation.unwrap();
        assert!((yaw_of(q.z, q.w) - 0.5).abs() < 1e-12);
    }
}
