//! The arena of a run's last recorded mating window, for the run report:
//! every robot where the window started and where it ended, with its path
//! in the window, coloured by lineage (the founder of its line of first
//! parents: robots of one colour descend from one robot of the initial
//! population), the mating zones drawn. Read from `windows/gen_NNNNN.json`
//! (the window's start), `trajectories.jsonl` (its paths), `genomes.jsonl`
//! (parents, fitness) and `config.yaml` (world size, zone radius).

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use record::{ArenaScene, RobotTrace, SceneLook, ZoneMark};
use serde::Deserialize;

use crate::AnalysisError;

/// Where a window's video is looked for: `RUN/videos/gen_NNNNN.mp4`
/// (`spatial-ee video RUN --generation N RUN/videos/gen_NNNNN.mp4`).
pub const VIDEOS_DIR: &str = "videos";

/// The two pictures of the last window, and its video when there is one.
#[derive(Debug, Clone, PartialEq)]
pub struct LastWindow {
    /// The window's generation.
    pub generation: u64,
    /// The arena at the window's start (SVG).
    pub start: String,
    /// The arena at its end, with every path of the window (SVG).
    pub end: String,
    /// Robots in the window.
    pub robots: usize,
    /// Lineages among them.
    pub lineages: usize,
    /// `videos/gen_NNNNN.mp4` of that window, relative to the run folder,
    /// when it exists.
    pub video: Option<PathBuf>,
}

#[derive(Deserialize)]
struct GenomeLine {
    id: u64,
    /// `null` for the initial population.
    #[serde(default)]
    parents: Option<Vec<u64>>,
    #[serde(default)]
    fitness: Option<f64>,
}

/// A record that does not read, as an error naming its file.
fn bad(path: &Path) -> impl FnOnce(record::RecordError) -> AnalysisError + '_ {
    move |e| AnalysisError::parse(path, None, e.to_string())
}

/// The world size and zone radius of `config.yaml`, defaults where absent.
fn geometry(dir: &Path) -> Result<(f64, f64, f64), AnalysisError> {
    let path = dir.join(record::CONFIG_FILE);
    let text = std::fs::read_to_string(&path).map_err(AnalysisError::io(&path))?;
    let v: serde_yaml::Value = serde_yaml::from_str(&text)
        .map_err(|e| AnalysisError::parse(&path, None, e.to_string()))?;
    let num = |a: &str, b: &str, default: f64| v[a][b].as_f64().unwrap_or(default);
    Ok((
        num("world", "width", 25.0),
        num("world", "height", 25.0),
        num("zones", "radius", 2.0),
    ))
}

/// The founder of each robot's line of first parents.
fn founders(genomes: &HashMap<u64, GenomeLine>, ids: &[u64]) -> BTreeMap<u64, u64> {
    let mut out = BTreeMap::new();
    for &id in ids {
        let mut at = id;
        // Bounded: a parent is always older than its child, but a damaged
        // file must not loop.
        for _ in 0..genomes.len() + 1 {
            match genomes.get(&at).and_then(|g| g.parents.as_ref()?.first()) {
                Some(&p) if p != at => at = p,
                _ => break,
            }
        }
        out.insert(id, at);
    }
    out
}

/// The last recorded window of the run in `dir`, drawn; `None` when the
/// run recorded no window (`windows/` is empty or missing).
pub fn last_window(dir: &Path) -> Result<Option<LastWindow>, AnalysisError> {
    let Some(&generation) = record::recorded_windows(dir).last() else {
        return Ok(None);
    };
    let window_path = record::window_path(dir, generation);
    let start = record::read_window(dir, generation).map_err(bad(&window_path))?;
    let (width, height, radius) = geometry(dir)?;
    let genomes_path = dir.join(record::Stream::Genomes.file_name());
    let genomes: HashMap<u64, GenomeLine> = if genomes_path.exists() {
        record::read_jsonl::<GenomeLine>(&genomes_path)
            .map_err(bad(&genomes_path))?
            .into_iter()
            .map(|g| (g.id, g))
            .collect()
    } else {
        HashMap::new()
    };
    let mut paths: HashMap<u64, Vec<[f64; 2]>> = HashMap::new();
    let trajectories = dir.join(record::Stream::Trajectories.file_name());
    if trajectories.exists() {
        for t in record::read_trajectories(dir).map_err(bad(&trajectories))? {
            if t.generation == generation {
                paths.insert(t.id, t.points);
            }
        }
    }
    let ids: Vec<u64> = start.robots.iter().map(|r| r.id).collect();
    let colour_key = founders(&genomes, &ids);
    let lineages = colour_key
        .values()
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    let fitness = |id: u64| genomes.get(&id).and_then(|g| g.fitness).unwrap_or(f64::NAN);
    let zones: Vec<ZoneMark> = start
        .zones
        .iter()
        .map(|&centre| ZoneMark { centre, radius })
        .collect();
    let scene = |robots: Vec<RobotTrace>| ArenaScene {
        generation,
        width,
        height,
        robots,
        zones: zones.clone(),
    };
    let at_start = scene(
        start
            .robots
            .iter()
            .map(|r| RobotTrace {
                id: r.id,
                fitness: fitness(r.id),
                points: vec![r.position],
            })
            .collect(),
    );
    let at_end = scene(
        start
            .robots
            .iter()
            .map(|r| {
                let mut points = vec![r.position];
                points.extend(paths.get(&r.id).into_iter().flatten().copied());
                RobotTrace {
                    id: r.id,
                    fitness: fitness(r.id),
                    points,
                }
            })
            .collect(),
    );
    let look = |when: &str| SceneLook {
        title: Some(format!(
            "generation {generation}, {when} of the mating window - {} robots of {lineages} lineages - {width} x {height} m periodic world",
            ids.len()
        )),
        colour_key: colour_key.clone(),
    };
    let video = PathBuf::from(VIDEOS_DIR).join(format!("gen_{generation:05}.mp4"));
    Ok(Some(LastWindow {
        generation,
        start: record::render_arena_svg_with(&at_start, &look("start")),
        end: record::render_arena_svg_with(&at_end, &look("end")),
        robots: ids.len(),
        lineages,
        video: dir.join(&video).is_file().then_some(video),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_s_lineage_is_the_founder_of_its_first_parents() {
        let line = |id, parents: &[u64]| {
            (
                id,
                GenomeLine {
                    id,
                    parents: (!parents.is_empty()).then(|| parents.to_vec()),
                    fitness: None,
                },
            )
        };
        let genomes: HashMap<u64, GenomeLine> = [
            line(0, &[]),
            line(1, &[]),
            line(2, &[1, 0]),
            line(3, &[2, 0]),
            line(4, &[0, 3]),
        ]
        .into_iter()
        .collect();
        let f = founders(&genomes, &[0, 2, 3, 4, 9]);
        assert_eq!(f.get(&0), Some(&0));
        assert_eq!(f.get(&2), Some(&1));
        assert_eq!(f.get(&3), Some(&1));
        assert_eq!(f.get(&4), Some(&0));
        // Not in genomes.jsonl: its own line.
        assert_eq!(f.get(&9), Some(&9));
    }
}
