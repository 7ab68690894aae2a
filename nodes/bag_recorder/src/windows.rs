//! What replaying a mating window needs, read from a bag alone (for
//! `spatial-ee replay BAG --video`): the run's config from
//! `/evolution/config`, each window's start from its `/evolution/roster`
//! (ids, genomes, positions, yaws, zones), parents and fitness from
//! `/evolution/genomes`, and the recorded trajectories from the window's
//! `/evolution/window_end` — the same data as a run folder's `config.yaml`,
//! `windows/gen_NNNNN.json`, `genomes.jsonl` and `trajectories.jsonl`.
//! Only windows that ended without an error count.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use anyhow::Context;
use msgs::{GenomeMsg, Roster, StringMsg, WindowEnd};
use record::{TrajectoryLine, WindowRobotStart, WindowStart};

use crate::types;

/// An individual's parents and fitness, as `/evolution/genomes` told.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BagLineage {
    /// Its parents (None: the initial population).
    pub parents: Option<[u64; 2]>,
    /// Its fitness at birth (NaN: diverged).
    pub fitness: f64,
}

/// One finished window of the bag.
#[derive(Debug, Clone, PartialEq)]
pub struct BagWindow {
    /// Its start, as `windows/gen_NNNNN.json` holds it.
    pub start: WindowStart,
    /// The genome of each robot (JSON, neat crate format), slot order.
    pub genomes: Vec<String>,
    /// Each robot's recorded trajectory, as `trajectories.jsonl` holds it.
    pub trajectories: Vec<TrajectoryLine>,
}

/// Every finished window of a bag, with the run's config.
#[derive(Debug, Clone, PartialEq)]
pub struct BagWindows {
    /// The run's resolved config YAML (`config.yaml` of its run folder).
    pub config_yaml: String,
    /// The windows by generation (a generation run twice, as after a
    /// resume: its last finished window).
    pub windows: BTreeMap<u64, BagWindow>,
    /// Every individual `/evolution/genomes` carried.
    pub lineage: BTreeMap<u64, BagLineage>,
}

/// The topics a window's replay needs.
pub fn needed_topics() -> Vec<String> {
    [
        msgs::topics::run_config(),
        msgs::topics::roster(),
        msgs::topics::genomes(),
        msgs::topics::window_end(),
    ]
    .iter()
    .map(msgs::topics::TopicSpec::ros_name)
    .collect()
}

/// Checks (from the bag's metadata, before reading any message) that the
/// bag has messages on every topic of [`needed_topics`]; the error names
/// the missing ones and how to get a bag that has them.
pub fn check_topics(bag: &bag::Bag) -> anyhow::Result<()> {
    let counts: HashMap<&str, u64> = bag
        .metadata()
        .topics_with_message_count
        .iter()
        .map(|t| (t.topic_metadata.name.as_str(), t.message_count))
        .collect();
    let missing: Vec<String> = needed_topics()
        .into_iter()
        .filter(|t| bag.topic(t).is_none() || counts.get(t.as_str()).copied() == Some(0))
        .collect();
    anyhow::ensure!(
        missing.is_empty(),
        "the bag {} has no messages on {}: replaying a window needs {} (the run's config, the window's roster, the genomes' lineage and the window's end); it was recorded by an older spatial-ee (before the evolution manager published /evolution/config) or without these topics (bag_recorder --topics). Record the run again with this version: `launch_scripts/ecosystem.sh CONFIG --record BAG` records them by default (the same seed gives the same run), or make the video from the run folder with `spatial-ee video RUN_DIR`",
        bag.dir().display(),
        missing.join(", "),
        needed_topics().join(", ")
    );
    Ok(())
}

/// Reads every finished window of the bag in `dir` (after
/// [`check_topics`]). A message that does not decode is left out and
/// counted in a log line ([`types::read_each`]).
pub fn read_windows(dir: &Path) -> anyhow::Result<BagWindows> {
    let bag = bag::Bag::open(dir)?;
    check_topics(&bag)?;
    let names = needed_topics();
    let [config_t, roster_t, genomes_t, end_t] = [0, 1, 2, 3].map(|i| {
        bag.topic(&names[i])
            .expect("check_topics found every topic")
    });
    let mut config_yaml: Option<String> = None;
    let mut rosters: HashMap<u64, Roster> = HashMap::new();
    let mut lineage = BTreeMap::new();
    // Ended windows in the order they ended.
    let mut ends: Vec<WindowEnd> = Vec::new();
    types::read_each(&bag, |m| {
        if m.topic == config_t {
            types::decode::<StringMsg>(&m.data).map(|c| config_yaml = Some(c.data))
        } else if m.topic == roster_t {
            types::decode::<Roster>(&m.data).map(|r| {
                rosters.insert(r.window_seq, r);
            })
        } else if m.topic == genomes_t {
            types::decode::<GenomeMsg>(&m.data).map(|g| {
                let parents = <[u64; 2]>::try_from(g.parents.as_slice()).ok();
                lineage.insert(
                    g.id,
                    BagLineage {
                        parents,
                        fitness: g.fitness,
                    },
                );
            })
        } else if m.topic == end_t {
            types::decode::<WindowEnd>(&m.data).map(|e| {
                if e.error.is_empty() {
                    ends.push(e);
                }
            })
        } else {
            Ok(())
        }
    })?;
    let config_yaml = config_yaml.with_context(|| {
        format!(
            "no message on {} of the bag {} decodes",
            names[0],
            dir.display()
        )
    })?;
    let mut windows = BTreeMap::new();
    for end in ends {
        // A window that ended without its roster in the bag (recorded
        // from the middle of a window on) cannot be replayed: left out.
        let Some(roster) = rosters.get(&end.window_seq) else {
            continue;
        };
        let window = window_of(roster, &end).with_context(|| {
            format!(
                "the roster and window end of generation {} in {}",
                roster.generation,
                dir.display()
            )
        })?;
        windows.insert(u64::from(roster.generation), window);
    }
    Ok(BagWindows {
        config_yaml,
        windows,
        lineage,
    })
}

/// A window's start and trajectories from its roster and end.
fn window_of(roster: &Roster, end: &WindowEnd) -> anyhow::Result<BagWindow> {
    let n = roster.ids.len();
    let lengths = [
        ("genomes", roster.genomes.len()),
        ("x", roster.x.len()),
        ("y", roster.y.len()),
        ("yaw", roster.yaw.len()),
        ("zone", roster.zone.len()),
        ("trajectory_lengths", end.trajectory_lengths.len()),
    ];
    for (field, len) in lengths {
        anyhow::ensure!(len == n, "{len} {field} for {n} robots");
    }
    anyhow::ensure!(
        roster.zones_x.len() == roster.zones_y.len(),
        "{} zones_x but {} zones_y",
        roster.zones_x.len(),
        roster.zones_y.len()
    );
    let generation = u64::from(roster.generation);
    let robots = (0..n)
        .map(|k| WindowRobotStart {
            id: roster.ids[k],
            position: [roster.x[k], roster.y[k]],
            yaw: roster.yaw[k],
            zone: usize::try_from(roster.zone[k]).ok(),
        })
        .collect();
    let zones = roster
        .zones_x
        .iter()
        .zip(&roster.zones_y)
        .map(|(&x, &y)| [x, y])
        .collect();
    let mut offset = 0usize;
    let mut trajectories = Vec::with_capacity(n);
    for (k, &id) in roster.ids.iter().enumerate() {
        let len = end.trajectory_lengths[k] as usize;
        let (xs, ys) = (
            end.trajectory_x.get(offset..offset + len),
            end.trajectory_y.get(offset..offset + len),
        );
        let (Some(xs), Some(ys)) = (xs, ys) else {
            anyhow::bail!("the trajectory of slot {k} runs past the points sent");
        };
        offset += len;
        trajectories.push(TrajectoryLine {
            generation,
            id,
            points: xs.iter().zip(ys).map(|(&x, &y)| [x, y]).collect(),
        });
    }
    Ok(BagWindow {
        start: WindowStart {
            generation,
            zones,
            robots,
        },
        genomes: roster.genomes.clone(),
        trajectories,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use msgs::catalog;

    fn write_bag(dir: &Path, topics: &[&str]) {
        let mut w = bag::BagWriter::create(dir, bag::WriterOptions::default()).expect("bag");
        let mut handles = HashMap::new();
        for &name in topics {
            let e = catalog::lookup(name).expect("known topic");
            let t = e.spec.ros_type();
            let h = w
                .add_topic(&bag::TopicSpec {
                    name: name.into(),
                    definition: msgs::definitions::schema(&t).expect("schema"),
                    type_name: t,
                    offered_qos: vec![types::bag_qos(&e.qos)],
                    type_hash: String::new(),
                })
                .expect("topic");
            handles.insert(name, h);
        }
        let mut t = 1u64;
        let mut put = |w: &mut bag::BagWriter, name: &str, data: Vec<u8>| {
            let Some(&h) = handles.get(name) else { return };
            t += 1;
            w.write(h, t, t, &data).expect("write");
        };
        let config = StringMsg {
            data: "name: x\n".into(),
        };
        put(
            &mut w,
            "/evolution/config",
            types::encode(&config).expect("c"),
        );
        for (id, parents) in [(7u64, vec![]), (9, vec![7, 7])] {
            let g = GenomeMsg {
                id,
                parents,
                fitness: id as f64 / 10.0,
                ..GenomeMsg::default()
            };
            put(&mut w, "/evolution/genomes", types::encode(&g).expect("g"));
        }
        // Generations 1 and 2 ended; 2 ran twice (a resume), the second
        // time from other poses; 3 failed.
        for (seq, generation, x, error) in [
            (4u64, 1u32, 1.0, ""),
            (5, 2, 2.0, ""),
            (6, 2, 3.0, ""),
            (7, 3, 4.0, "unstable"),
        ] {
            let r = Roster {
                generation,
                window_seq: seq,
                ids: vec![7, 9],
                genomes: vec!["{}".into(), "{}".into()],
                x: vec![x, 5.0],
                y: vec![1.0, 5.0],
                yaw: vec![0.5, -0.5],
                zone: vec![-1, 0],
                zones_x: vec![3.0],
                zones_y: vec![4.0],
                ..Roster::default()
            };
            put(&mut w, "/evolution/roster", types::encode(&r).expect("r"));
            let e = WindowEnd {
                window_seq: seq,
                generation,
                trajectory_lengths: vec![2, 1],
                trajectory_x: vec![x, 2.0, 5.0],
                trajectory_y: vec![1.0, 1.5, 5.0],
                error: error.into(),
                ..WindowEnd::default()
            };
            put(
                &mut w,
                "/evolution/window_end",
                types::encode(&e).expect("e"),
            );
        }
        w.finish().expect("finish");
    }

    #[test]
    fn finished_windows_are_read_as_a_run_folder_holds_them() {
        let base = std::env::temp_dir().join(format!("windows-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        write_bag(
            &base.join("bag"),
            &[
                "/evolution/config",
                "/evolution/roster",
                "/evolution/genomes",
                "/evolution/window_end",
            ],
        );
        let got = read_windows(&base.join("bag")).expect("windows");
        assert_eq!(got.config_yaml, "name: x\n");
        assert_eq!(got.windows.keys().copied().collect::<Vec<_>>(), [1, 2]);
        let w2 = &got.windows[&2];
        assert_eq!(
            w2.start,
            WindowStart {
                generation: 2,
                zones: vec![[3.0, 4.0]],
                robots: vec![
                    WindowRobotStart {
                        id: 7,
                        position: [3.0, 1.0],
                        yaw: 0.5,
                        zone: None
                    },
                    WindowRobotStart {
                        id: 9,
                        position: [5.0, 5.0],
                        yaw: -0.5,
                        zone: Some(0)
                    },
                ],
            }
        );
        assert_eq!(w2.trajectories[0].points, vec![[3.0, 1.0], [2.0, 1.5]]);
        assert_eq!(w2.trajectories[1].points, vec![[5.0, 5.0]]);
        assert_eq!(got.lineage[&7].parents, None);
        assert_eq!(got.lineage[&9].parents, Some([7, 7]));
        assert_eq!(got.lineage[&9].fitness, 0.9);

        // A bag without /evolution/config (an older recording).
        write_bag(
            &base.join("old"),
            &["/evolution/roster", "/evolution/genomes", "/clock"],
        );
        let e = read_windows(&base.join("old")).expect_err("no config");
        let text = format!("{e:#}");
        for needle in [
            "/evolution/config, /evolution/window_end",
            "older spatial-ee",
            "ecosystem.sh CONFIG --record BAG",
        ] {
            assert!(text.contains(needle), "no `{needle}` in: {text}");
        }
        let _ = std::fs::remove_dir_all(&base);
    }
}
