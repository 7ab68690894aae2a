//! What a window needs to be simulated again: read from a run folder
//! (`config.yaml`, `windows/gen_NNNNN.json` and the roster's genomes from
//! `genomes.jsonl`, with parents and fitness for the colours) by
//! [`WindowSource::load`], or made from the same parts read elsewhere (a
//! bag) by [`WindowSource::new`]. Every check here runs before any
//! simulation or rendering starts.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use config::ExperimentConfig;
use neat::Genome;
use record::{TrajectoryLine, WindowStart};
use serde::Deserialize;

use crate::VideoError;

/// One line of `genomes.jsonl`, as far as the video needs it.
#[derive(Debug, Clone, Deserialize)]
struct GenomeLine {
    id: u64,
    parents: Option<[u64; 2]>,
    /// NaN is written as null (a diverged evaluation).
    fitness: Option<f64>,
    genome: Genome,
}

/// Parents and fitness of an individual, for the colours and labels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lineage {
    /// Its parents (None: the initial population).
    pub parents: Option<[u64; 2]>,
    /// Its fitness at birth (NaN: diverged or unknown).
    pub fitness: f64,
}

/// One robot of the window with what colours and labels it.
#[derive(Debug, Clone)]
pub struct SourceRobot {
    /// Individual id.
    pub id: u64,
    /// Its genome.
    pub genome: Genome,
    /// Its fitness at birth (NaN: diverged).
    pub fitness: f64,
    /// The founder (generation-0 individual) of its line of first
    /// parents: robots with the same founder share a colour.
    pub founder: u64,
}

/// The recorded trajectories the replayed window is compared with.
#[derive(Debug, Clone)]
pub enum Recorded {
    /// The run folder's `trajectories.jsonl` (read after the video).
    RunDir(PathBuf),
    /// Lines read elsewhere (a bag's `/evolution/window_end`).
    Lines(Vec<TrajectoryLine>),
    /// None recorded.
    Nothing,
}

/// A recorded window, ready to be simulated again.
#[derive(Debug, Clone)]
pub struct WindowSource {
    /// Where it was read from (a run folder or a bag), for messages.
    pub origin: PathBuf,
    /// The run's config.
    pub config: ExperimentConfig,
    /// The window's start.
    pub start: WindowStart,
    /// The robots, in the order of `start.robots`.
    pub robots: Vec<SourceRobot>,
    /// What the replay is compared with.
    pub recorded: Recorded,
}

impl WindowSource {
    /// Read generation `generation`'s window of the run in `run_dir`.
    pub fn load(run_dir: &Path, generation: u64) -> Result<Self, VideoError> {
        let config_path = run_dir.join(record::CONFIG_FILE);
        if !run_dir.is_dir() {
            return Err(VideoError::Input(format!(
                "{}: no such run folder",
                run_dir.display()
            )));
        }
        if !config_path.is_file() {
            return Err(VideoError::Input(format!(
                "{} is not a run folder: it has no {} (a run folder is what `spatial-ee run` or `launch_scripts/ecosystem.sh` write with --out)",
                run_dir.display(),
                record::CONFIG_FILE
            )));
        }
        let config = config::load_file(&config_path, &[])
            .map_err(|e| VideoError::Input(format!("{}: {e}", config_path.display())))?;
        let recorded = record::recorded_windows(run_dir);
        if recorded.is_empty() {
            return Err(VideoError::Input(format!(
                "{} holds no window starts ({}/ is missing or empty): it was recorded by an older spatial-ee, before runs kept what replaying a window needs, or it has not finished a generation yet; run it again with this version (`spatial-ee run {} --out NEW_DIR`; the same seed gives the same run)",
                run_dir.display(),
                record::WINDOWS_DIR,
                config_path.display()
            )));
        }
        check_generation(run_dir, &recorded, generation)?;
        let start = record::read_window(run_dir, generation)
            .map_err(|e| VideoError::Input(format!("{e}: {}", error_chain(&e))))?;
        let lines = read_genomes(run_dir)?;
        let genomes = start
            .robots
            .iter()
            .map(|r| {
                lines.get(&r.id).map(|l| l.genome.clone()).ok_or_else(|| {
                    VideoError::Input(format!(
                        "{}: the genome of robot {} (in generation {generation}'s window) is missing; the run folder is incomplete",
                        run_dir.join(record::Stream::Genomes.file_name()).display(),
                        r.id
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let lineage = lines
            .iter()
            .map(|(&id, l)| {
                (
                    id,
                    Lineage {
                        parents: l.parents,
                        fitness: l.fitness.unwrap_or(f64::NAN),
                    },
                )
            })
            .collect();
        let recorded = if config.records.trajectories {
            Recorded::RunDir(run_dir.to_path_buf())
        } else {
            Recorded::Nothing
        };
        Self::new(run_dir, config, start, genomes, &lineage, recorded)
    }

    /// A window from its parts, wherever they were read: `genomes` in the
    /// order of `start.robots`; `lineage` of as many individuals as known
    /// (colours follow first parents through it; a robot missing from it
    /// has its own colour and an unknown fitness).
    pub fn new(
        origin: &Path,
        config: ExperimentConfig,
        start: WindowStart,
        genomes: Vec<Genome>,
        lineage: &BTreeMap<u64, Lineage>,
        recorded: Recorded,
    ) -> Result<Self, VideoError> {
        if config.compat.reference_loop {
            // Its window records do not say which bodies stood idle.
            return Err(VideoError::Input(format!(
                "{}: a run with compat.reference_loop (the authors' generation order, an ablation) cannot be replayed as a video: its windows hold idle bodies that the records name by the ids of individuals who died",
                origin.display()
            )));
        }
        if genomes.len() != start.robots.len() {
            return Err(VideoError::Input(format!(
                "{}: generation {}'s window has {} robots but {} genomes",
                origin.display(),
                start.generation,
                start.robots.len(),
                genomes.len()
            )));
        }
        let robots = start
            .robots
            .iter()
            .zip(genomes)
            .map(|(r, genome)| SourceRobot {
                id: r.id,
                genome,
                fitness: lineage.get(&r.id).map_or(f64::NAN, |l| l.fitness),
                founder: founder(lineage, r.id),
            })
            .collect();
        Ok(Self {
            origin: origin.to_path_buf(),
            config,
            start,
            robots,
            recorded,
        })
    }
}

/// Refuses a generation `origin` holds no window of, listing those it
/// holds (`held`: ascending, not empty).
pub fn check_generation(origin: &Path, held: &[u64], generation: u64) -> Result<(), VideoError> {
    if held.contains(&generation) {
        return Ok(());
    }
    let (Some(first), Some(last)) = (held.first(), held.last()) else {
        return Err(VideoError::Input(format!(
            "{} holds no finished mating window",
            origin.display()
        )));
    };
    let zero = if generation == 0 {
        " (generation 0 is the initial population: it has no mating window)"
    } else {
        ""
    };
    Err(VideoError::Input(format!(
        "{} holds no window of generation {generation}{zero}; it holds generations {first} to {last}{}",
        origin.display(),
        if held.len() as u64 == last - first + 1 {
            String::new()
        } else {
            format!(" ({} of them)", held.len())
        }
    )))
}

fn error_chain(e: &dyn std::error::Error) -> String {
    let mut parts = Vec::new();
    let mut cur = e.source();
    while let Some(s) = cur {
        parts.push(s.to_string());
        cur = s.source();
    }
    parts.join(": ")
}

fn read_genomes(run_dir: &Path) -> Result<BTreeMap<u64, GenomeLine>, VideoError> {
    let path = run_dir.join(record::Stream::Genomes.file_name());
    let lines: Vec<GenomeLine> = record::read_jsonl(&path)
        .map_err(|e| VideoError::Input(format!("{e}: {}", error_chain(&e))))?;
    Ok(lines.into_iter().map(|l| (l.id, l)).collect())
}

/// Follow first parents back to an individual without parents (or the
/// first whose parents are not known).
fn founder(lineage: &BTreeMap<u64, Lineage>, id: u64) -> u64 {
    let mut seen = BTreeSet::new();
    let mut cur = id;
    while let Some([first, _]) = lineage.get(&cur).and_then(|l| l.parents) {
        if !seen.insert(cur) || !lineage.contains_key(&first) {
            break;
        }
        cur = first;
    }
    cur
}
