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
    // A message that does not decode is left out (and counted), never the
    // end of the drawing.
    types::read_each(&bag, |m| {
        let t = Some(m.topic);
        if t == roster_t {
            types::decode::<Roster>(&m.data).map(|r| {
                rosters.insert(r.window_seq, r);
            })
        } else if t == genome_t {
            types::decode::<GenomeMsg>(&m.data).map(|g| {
                fitness.insert(g.id, g.fitness);
            })
        } else if t == end_t {
            types::decode::<WindowEnd>(&m.data).map(|e| pending.push((e, fitness.clone())))
        } else if t == markers_t {
            types::decode::<MarkerArray>(&m.data).map(|a| read_markers(&mut view, &a))
        } else {
            Ok(())
        }
    })?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use msgs::catalog;

    fn write_bag(dir: &Path, with_markers: bool) {
        let mut w = bag::BagWriter::create(dir, bag::WriterOptions::default()).expect("bag");
        let mut topic = |name: &str| {
            let e = catalog::lookup(name).expect("known topic");
            let t = e.spec.ros_type();
            w.add_topic(&bag::TopicSpec {
                name: name.into(),
                definition: msgs::definitions::schema(&t).expect("schema"),
                type_name: t,
                offered_qos: vec![types::bag_qos(&e.qos)],
                type_hash: String::new(),
            })
            .expect("topic")
        };
        let (roster, genomes, end, markers) = (
            topic("/evolution/roster"),
            topic("/evolution/genomes"),
            topic("/evolution/window_end"),
            topic("/arena/markers"),
        );
        let mut t = 1u64;
        let mut put = |w: &mut bag::BagWriter, h, data: Vec<u8>| {
            t += 1;
            w.write(h, t, t, &data).expect("write");
        };
        for id in [7u64, 9] {
            let g = GenomeMsg {
                id,
                fitness: id as f64 / 10.0,
                ..GenomeMsg::default()
            };
            put(&mut w, genomes, types::encode(&g).expect("encode"));
        }
        // Junk on a topic the drawing reads: left out, not fatal.
        put(&mut w, genomes, vec![0, 1, 0, 0, 1]);
        let r = Roster {
            generation: 1,
            window_seq: 4,
            ids: vec![7, 9],
            zones_x: vec![3.0],
            zones_y: vec![4.0],
            ..Roster::default()
        };
        put(&mut w, roster, types::encode(&r).expect("encode"));
        if with_markers {
            let world = Marker {
                ns: "world".into(),
                kind: Marker::LINE_STRIP,
                points: vec![
                    msgs::Point {
                        x: 0.0,
                        y: 0.0,
                        z: 0.0,
                    },
                    msgs::Point {
                        x: 20.0,
                        y: 10.0,
                        z: 0.0,
                    },
                ],
                ..Marker::default()
            };
            let zone = Marker {
                ns: "zones".into(),
                kind: Marker::CYLINDER,
                scale: msgs::Vector3 {
                    x: 3.0,
                    y: 3.0,
                    z: 0.01,
                },
                ..Marker::default()
            };
            put(
                &mut w,
                markers,
                types::encode(&MarkerArray {
                    markers: vec![world, zone],
                })
                .expect("encode"),
            );
        }
        let e = WindowEnd {
            window_seq: 4,
            generation: 1,
            trajectory_lengths: vec![2, 1],
            trajectory_x: vec![1.0, 2.0, 5.0],
            trajectory_y: vec![1.0, 1.5, 5.0],
            ..WindowEnd::default()
        };
        put(&mut w, end, types::encode(&e).expect("encode"));
        w.finish().expect("finish");
    }

    #[test]
    fn draws_the_scene_the_run_would_and_skips_junk() {
        let base = std::env::temp_dir().join(format!("render-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        write_bag(&base.join("bag"), true);
        let files = render(&base.join("bag"), &base.join("out")).expect("render");
        assert_eq!(files, vec![record::picture_path(base.join("out"), 1)]);
        let svg = std::fs::read_to_string(&files[0]).expect("svg");
        let want = record::render_arena_svg(&ArenaScene {
            generation: 1,
            width: 20.0,
            height: 10.0,
            robots: vec![
                RobotTrace {
                    id: 7,
                    fitness: 0.7,
                    points: vec![[1.0, 1.0], [2.0, 1.5]],
                },
                RobotTrace {
                    id: 9,
                    fitness: 0.9,
                    points: vec![[5.0, 5.0]],
                },
            ],
            zones: vec![ZoneMark {
                centre: [3.0, 4.0],
                radius: 1.5,
            }],
        });
        assert_eq!(svg, want);

        write_bag(&base.join("bag2"), false);
        let e = render(&base.join("bag2"), &base.join("out2")).expect_err("no markers");
        assert!(e.to_string().contains("/arena/markers"), "{e}");
        let _ = std::fs::remove_dir_all(&base);
    }
}
