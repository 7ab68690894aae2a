//! The per-generation arena pictures of a run, drawn from its bag alone:
//! `/evolution/roster` (who is in which slot, the zones), `/evolution/
//! window_end` (each slot's trajectory), `/evolution/genomes` (fitness)
//! and `/arena/markers` (world size, zone radius). The same scene as the
//! run's own `pictures/`, so the same SVG.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use anyhow::Context;
use msgs::{GenomeMsg, Marker, MarkerArray, Roster, WindowEnd};
use record::{ArenaScene, RobotTrace, ZoneMark};

use crate::types;

/// What the markers tell about the arena.
#[derive(Debug, Clone, Copy, Default)]
struct ArenaView {
    world: Option<[f64; 2]>,
    zone_radius: Option<f64>,
}

fn read_markers(view: &mut ArenaView, m: &MarkerArray) {
    for marker in &m.markers {
        if marker.ns == "world" && marker.kind == Marker::LINE_STRIP && !marker.points.is_empty() {
            let w = marker.points.iter().map(|p| p.x).fold(0.0, f64::max);
            let h = marker.points.iter().map(|p| p.y).fold(0.0, f64::max);
            view.world = Some([w, h]);
        }
        if marker.ns == "zones" && marker.kind == Marker::CYLINDER {
            view.zone_radius = Some(marker.scale.x / 2.0);
        }
    }
}

/// Writes `dir/pictures/gen_NNNNN.svg` for every generation whose window
/// ended in the bag; returns the files written.
pub fn render(bag_dir: &Path, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let bag = bag::Bag::open(bag_dir)?;
    let need = [
        msgs::topics::roster().ros_name(),
        msgs::topics::window_end().ros_name(),
        msgs::topics::genomes().ros_name(),
    ];
    for n in &need {
        anyhow::ensure!(
            bag.topic(n).is_some(),
            "the bag has no {n}; pictures need {} (and /arena/markers for the world size)",
            need.join(", ")
        );
    }
    let topic_of = |name: &str| bag.topic(name);
    let (roster_t, end_t, genome_t) = (topic_of(&need[0]), topic_of(&need[1]), topic_of(&need[2]));
    let markers_t = topic_of(&msgs::topics::arena_markers().ros_name());
    let mut view = ArenaView::default();
    let mut rosters: HashMap<u64, Roster> = HashMap::new();
    let mut fitness: HashMap<u64, f64> = HashMap::new();
    let mut scenes: BTreeMap<u64, ArenaScene> = BTreeMap::new();
    let mut pending: Vec<(WindowEnd, HashMap<u64, f64>)> = Vec::new();
    for m in bag.messages() {
        let m = m?;
        let t = Some(m.topic);
        let what = &bag.topics()[m.topic].name;
        let bad = |e: String| anyhow::anyhow!("a {what} message does not decode: {e}");
        if t == roster_t {
            let r: Roster = types::decode(&m.data).map_err(bad)?;
            rosters.insert(r.window_seq, r);
        } else if t == genome_t {
            let g: GenomeMsg = types::decode(&m.data).map_err(bad)?;
            fitness.insert(g.id, g.fitness);
        } else if t == end_t {
            let e: WindowEnd = types::decode(&m.data).map_err(bad)?;
            pending.push((e, fitness.clone()));
        } else if t == markers_t {
            let a: MarkerArray = types::decode(&m.data).map_err(bad)?;
            read_markers(&mut view, &a);
        }
    }
    for (end, fitness_then) in pending {
        let roster = rosters.get(&end.window_seq).with_context(|| {
            format!(
                "window {} ended but its roster is not in the bag",
                end.window_seq
            )
        })?;
        let [width, height] = view.world.context(
            "the bag has no /arena/markers world box: record /arena/markers to draw the arena",
        )?;
        let zones: Vec<ZoneMark> = if roster.zones_x.is_empty() {
            Vec::new()
        } else {
            let radius = view.zone_radius.context(
                "the bag has no zone markers on /arena/markers: the zone radius is unknown",
            )?;
            roster
                .zones_x
                .iter()
                .zip(&roster.zones_y)
                .map(|(&x, &y)| ZoneMark {
                    centre: [x, y],
                    radius,
                })
                .collect()
        };
        let mut offset = 0usize;
        let mut robots = Vec::with_capacity(roster.ids.len());
        for (k, &id) in roster.ids.iter().enumerate() {
            let len = end.trajectory_lengths.get(k).copied().unwrap_or(0) as usize;
            let points = (offset..offset + len)
                .filter_map(|i| Some([*end.trajectory_x.get(i)?, *end.trajectory_y.get(i)?]))
                .collect();
            offset += len;
            robots.push(RobotTrace {
                id,
                fitness: fitness_then.get(&id).copied().unwrap_or(f64::NAN),
                points,
            });
        }
        scenes.insert(
            u64::from(end.generation),
            ArenaScene {
                generation: u64::from(end.generation),
                width,
                height,
                robots,
                zones,
            },
        );
    }
    let mut written = Vec::new();
    for (g, scene) in scenes {
        let path = record::write_picture(dir, g, &record::render_arena_svg(&scene))
            .with_context(|| format!("writing the picture of generation {g}"))?;
        written.push(path);
    }
    Ok(written)
}
