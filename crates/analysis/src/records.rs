//! Reading one run folder (the records `spatial-ee run` writes) for
//! analysis.
//!
//! `generations.csv` is read by header name, not position, so columns added
//! later (anywhere) are carried along and nothing breaks; `generation` and
//! `population` must be there. `summary.json` is read leniently (unknown
//! fields ignored, optional numbers may be missing or `null`), unlike
//! `record::read_summary`, which refuses any field it does not know: an
//! analysis of old or newer runs should still work. Like the `record`
//! readers, an unterminated final line (a write torn by a kill) is ignored,
//! and any other line that does not parse is an error naming the file and
//! line.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use neat::ConnGene;
use record::Outcome;
use serde::Deserialize;

use crate::error::AnalysisError;

/// `generations.csv`.
pub const GENERATIONS_FILE: &str = record::GENERATIONS_FILE;
/// `summary.json`.
pub const SUMMARY_FILE: &str = record::SUMMARY_FILE;
/// `config.yaml`.
pub const CONFIG_FILE: &str = record::CONFIG_FILE;
/// `genomes.jsonl`.
pub const GENOMES_FILE: &str = "genomes.jsonl";
/// `events.jsonl`.
pub const EVENTS_FILE: &str = "events.jsonl";

/// The newline-terminated lines of `text`, numbered from 1; an unterminated
/// final line is left out (a torn write).
fn complete_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let complete = match text.rfind('\n') {
        Some(end) => &text[..=end],
        None => "",
    };
    complete.lines().enumerate().map(|(i, line)| (i + 1, line))
}

fn read_text(path: &Path) -> Result<String, AnalysisError> {
    std::fs::read_to_string(path).map_err(AnalysisError::io(path))
}

/// `generations.csv` by column: every column as floats (integers are exact
/// in an `f64` up to 2^53; an empty field is NaN), in file order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Generations {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Generations {
    /// Parses the text of a `generations.csv`; `path` names it in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Self, AnalysisError> {
        let complete = text.rfind('\n').map_or("", |end| &text[..=end]);
        let mut reader = csv::ReaderBuilder::new()
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(complete.as_bytes());
        let line_of = |p: Option<&csv::Position>| p.map(|p| p.line() as usize);
        let names: Vec<String> = reader
            .headers()
            .map_err(|e| AnalysisError::parse(path, line_of(e.position()), e.to_string()))?
            .iter()
            .map(str::to_owned)
            .collect();
        if names.iter().all(String::is_empty) {
            return Err(AnalysisError::parse(path, Some(1), "no header line"));
        }
        for required in ["generation", "population"] {
            if !names.iter().any(|n| n == required) {
                return Err(AnalysisError::parse(
                    path,
                    Some(1),
                    format!(
                        "the header has no {required:?} column: {:?}",
                        names.join(",")
                    ),
                ));
            }
        }
        let mut columns = vec![Vec::new(); names.len()];
        let mut lines = Vec::new();
        for record in reader.records() {
            let record = record
                .map_err(|e| AnalysisError::parse(path, line_of(e.position()), e.to_string()))?;
            let line = line_of(record.position());
            if record.len() != names.len() {
                return Err(AnalysisError::parse(
                    path,
                    line,
                    format!(
                        "{} fields, the header has {} columns",
                        record.len(),
                        names.len()
                    ),
                ));
            }
            for ((field, column), name) in record.iter().zip(&mut columns).zip(&names) {
                let x = if field.is_empty() {
                    f64::NAN
                } else {
                    field.parse::<f64>().map_err(|_| {
                        AnalysisError::parse(path, line, format!("{name}: not a number: {field:?}"))
                    })?
                };
                column.push(x);
            }
            lines.push(line);
        }
        let g = Self { names, columns };
        for (i, pair) in g.column("generation").unwrap_or(&[]).windows(2).enumerate() {
            if pair[1] <= pair[0] {
                return Err(AnalysisError::parse(
                    path,
                    lines[i + 1],
                    format!("generation {} follows generation {}", pair[1], pair[0]),
                ));
            }
        }
        Ok(g)
    }

    /// Reads `DIR/generations.csv`.
    pub fn read(dir: &Path) -> Result<Self, AnalysisError> {
        let path = dir.join(GENERATIONS_FILE);
        Self::parse(&path, &read_text(&path)?)
    }

    /// The column with this header name, if the file has it.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// The column, or NaNs when the file does not have it.
    pub fn column_or_nan(&self, name: &str) -> Vec<f64> {
        self.column(name)
            .map(<[f64]>::to_vec)
            .unwrap_or_else(|| vec![f64::NAN; self.len()])
    }

    /// The column names, in file order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows (finished generations).
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The `generation` column.
    pub fn generation(&self) -> &[f64] {
        self.column("generation").unwrap_or(&[])
    }

    /// The value of `name` in the last row (NaN when there is no row or no
    /// such column).
    pub fn last(&self, name: &str) -> f64 {
        self.column(name)
            .and_then(|c| c.last().copied())
            .unwrap_or(f64::NAN)
    }
}

/// `summary.json`, read leniently (see the module docs).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct RunSummary {
    /// How the run ended.
    pub outcome: Outcome,
    /// The last generation that finished.
    pub last_generation: u64,
    /// The seed of the run.
    #[serde(default)]
    pub seed: Option<u64>,
    /// The best fitness seen (NaN when `null`: no robot was evaluated).
    #[serde(default, deserialize_with = "nan_if_null")]
    pub best_fitness: f64,
    /// The genome id of the best robot.
    #[serde(default)]
    pub best_genome_id: Option<u64>,
    /// Wall-clock seconds the run took.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub wall_s: f64,
    /// Generations the config asked for.
    #[serde(default)]
    pub generations_planned: Option<u64>,
    /// Robots alive at the end.
    pub final_population: usize,
}

fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

impl RunSummary {
    /// Reads `DIR/summary.json`.
    pub fn read(dir: &Path) -> Result<Self, AnalysisError> {
        let path = dir.join(SUMMARY_FILE);
        let text = read_text(&path)?;
        serde_json::from_str(&text)
            .map_err(|e| AnalysisError::parse(&path, Some(e.line()), e.to_string()))
    }
}

/// One line of `genomes.jsonl`, with only what the analysis uses.
#[derive(Debug, Clone, PartialEq)]
pub struct GenomeRecord {
    /// The robot (genome) id.
    pub id: u64,
    /// The generation it was born in (0: the initial population).
    pub birth_generation: u64,
    /// Its connection genes, sorted by innovation.
    pub conns: Vec<ConnGene>,
}

#[derive(Deserialize)]
struct RawGenomeLine {
    id: u64,
    birth_generation: u64,
    genome: RawGenome,
}

#[derive(Deserialize)]
struct RawGenome {
    conns: Vec<RawConn>,
}

#[derive(Deserialize)]
struct RawConn {
    src: u32,
    dst: u32,
    w: f64,
    on: bool,
    inn: u64,
}

/// Parses each complete, non-blank line of a JSON Lines file.
fn read_jsonl<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<T>, AnalysisError> {
    let text = read_text(path)?;
    complete_lines(&text)
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(line, l)| {
            serde_json::from_str(l)
                .map_err(|e| AnalysisError::parse(path, Some(line), e.to_string()))
        })
        .collect()
}

/// Reads `DIR/genomes.jsonl`.
pub fn read_genomes(dir: &Path) -> Result<Vec<GenomeRecord>, AnalysisError> {
    let raw: Vec<RawGenomeLine> = read_jsonl(&dir.join(GENOMES_FILE))?;
    Ok(raw
        .into_iter()
        .map(|r| {
            let mut conns: Vec<ConnGene> = r
                .genome
                .conns
                .into_iter()
                .map(|c| ConnGene {
                    source: c.src,
                    target: c.dst,
                    weight: c.w,
                    enabled: c.on,
                    innovation: c.inn,
                })
                .collect();
            conns.sort_by_key(|c| c.innovation);
            GenomeRecord {
                id: r.id,
                birth_generation: r.birth_generation,
                conns,
            }
        })
        .collect())
}

#[derive(Deserialize)]
struct RawEvent {
    generation: u64,
    kind: String,
    #[serde(default)]
    ids: Vec<u64>,
}

/// Reads the deaths of `DIR/events.jsonl`: generation -> ids that died in
/// it. A missing file is no deaths.
pub fn read_deaths(dir: &Path) -> Result<BTreeMap<u64, Vec<u64>>, AnalysisError> {
    let path = dir.join(EVENTS_FILE);
    if !path.exists() {
        return Ok(BTreeMap::new());
    }
    let events: Vec<RawEvent> = read_jsonl(&path)?;
    let mut deaths: BTreeMap<u64, Vec<u64>> = BTreeMap::new();
    for e in events.into_iter().filter(|e| e.kind == "deaths") {
        deaths.entry(e.generation).or_default().extend(e.ids);
    }
    Ok(deaths)
}

/// A run folder read for analysis.
#[derive(Debug, Clone)]
pub struct RunData {
    /// The folder.
    pub dir: PathBuf,
    /// `summary.json`, when the run finished.
    pub summary: Option<RunSummary>,
    /// `generations.csv`.
    pub generations: Generations,
    /// Genotype diversity per generation (empty without `genomes.jsonl`).
    pub diversity: Vec<crate::diversity::DiversityPoint>,
}

impl RunData {
    /// Reads the run in `dir`: `generations.csv` (required), `summary.json`
    /// (when there), and, when `diversity` is set and `genomes.jsonl` is
    /// there, the genotype diversity per generation.
    pub fn read(
        dir: &Path,
        diversity: Option<&crate::DiversityConfig>,
    ) -> Result<Self, AnalysisError> {
        let generations = Generations::read(dir)?;
        let summary = if dir.join(SUMMARY_FILE).exists() {
            Some(RunSummary::read(dir)?)
        } else {
            None
        };
        let diversity = match diversity {
            Some(cfg) if dir.join(GENOMES_FILE).exists() => {
                let genomes = read_genomes(dir)?;
                let deaths = read_deaths(dir)?;
                crate::diversity::diversity_over_generations(
                    &genomes,
                    &deaths,
                    generations.generation(),
                    cfg,
                )
            }
            _ => Vec::new(),
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            summary,
            generations,
            diversity,
        })
    }

    /// The final mean fitness: `fitness_mean` of the last generation with a
    /// population (NaN when there is none, e.g. an extinct run's last row).
    pub fn final_mean_fitness(&self) -> f64 {
        let fit = self.generations.column_or_nan("fitness_mean");
        fit.iter()
            .rev()
            .copied()
            .find(|x| !x.is_nan())
            .unwrap_or(f64::NAN)
    }

    /// The final generation's best fitness: `fitness_max` of the last
    /// generation with a population, as [`RunData::final_mean_fitness`]
    /// (an extinct run's last row has none), unlike `summary.json`'s
    /// `best_fitness`, the best over the whole run. NaN when no generation
    /// has one.
    pub fn final_best_fitness(&self) -> f64 {
        let pop = self.generations.column_or_nan("population");
        let best = self.generations.column_or_nan("fitness_max");
        pop.iter()
            .zip(&best)
            .rev()
            .find(|(p, b)| **p != 0.0 && !b.is_nan())
            .map_or(f64::NAN, |(_, b)| *b)
    }

    /// Matings per robot per generation: each mating counted for both
    /// parents, over the robots that walked each window (generation g's
    /// window holds generation g - 1's population): 2 sum_g matings_g /
    /// sum_g population_{g-1}, g >= 1. With 2 offspring a pair, energy E0,
    /// depletion d and mating cost c, a population grows only while this
    /// stays above about d / (E0 - c). NaN without a window.
    pub fn matings_per_robot(&self) -> f64 {
        let pop = self.generations.column_or_nan("population");
        let matings = self.generations.column_or_nan("matings");
        let (mut m, mut robots) = (0.0, 0.0);
        for g in 1..pop.len().min(matings.len()) {
            if pop[g - 1].is_finite() && matings[g].is_finite() {
                m += matings[g];
                robots += pop[g - 1];
            }
        }
        if robots > 0.0 {
            2.0 * m / robots
        } else {
            f64::NAN
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matings_per_robot_count_both_parents_over_the_window_populations() {
        // Windows of 10, 12 and 8 robots with 1, 3 and 0 matings.
        let text = "generation,population,matings\n0,10,0\n1,12,1\n2,8,3\n3,0,0\n";
        let run = RunData {
            dir: PathBuf::from("r"),
            summary: None,
            generations: Generations::parse(Path::new("g.csv"), text).unwrap(),
            diversity: Vec::new(),
        };
        assert_eq!(run.matings_per_robot(), 2.0 * 4.0 / 30.0);
        let none = RunData {
            generations: Generations::parse(
                Path::new("g.csv"),
                "generation,population,matings\n0,10,0\n",
            )
            .unwrap(),
            ..run
        };
        assert!(none.matings_per_robot().is_nan());
    }

    #[test]
    fn columns_are_read_by_name_and_extra_columns_carried() {
        let text = "generation,population,diverged,wall_s\n0,16,,1.5\n1,18,2,2.5\n2,1";
        let g = Generations::parse(Path::new("g.csv"), text).unwrap();
        assert_eq!(g.len(), 2, "the torn last line is ignored");
        assert_eq!(g.column("population").unwrap(), &[16.0, 18.0]);
        assert!(g.column("diverged").unwrap()[0].is_nan());
        assert_eq!(g.last("diverged"), 2.0);
        assert!(g.column("fitness_mean").is_none());
        assert!(g.column_or_nan("fitness_mean").iter().all(|x| x.is_nan()));
    }

    #[test]
    fn final_best_fitness_is_the_last_populated_generations_best() {
        let run = |csv: &str| RunData {
            dir: PathBuf::from("r"),
            summary: None,
            generations: Generations::parse(Path::new("g.csv"), csv).unwrap(),
            diversity: Vec::new(),
        };
        // Completed: the last row's best (not the run's best, 2.0).
        let r =
            run("generation,population,fitness_mean,fitness_max\n0,10,0.5,2.0\n1,12,0.4,0.75\n");
        assert_eq!(r.final_best_fitness(), 0.75);
        // Extinct: the last row has no population; the one before counts,
        // even if a writer left a number in the empty row.
        let r = run(
            "generation,population,fitness_mean,fitness_max\n0,10,0.5,2.0\n1,3,0.4,0.625\n2,0,,\n",
        );
        assert_eq!(r.final_best_fitness(), 0.625);
        assert_eq!(r.final_mean_fitness(), 0.4);
        let r = run("generation,population,fitness_mean,fitness_max\n0,10,0.5,2.0\n1,0,,9\n");
        assert_eq!(r.final_best_fitness(), 2.0);
        // No fitness_max column, or no row with a population: NaN.
        assert!(
            run("generation,population\n0,10\n")
                .final_best_fitness()
                .is_nan()
        );
        assert!(
            run("generation,population,fitness_max\n0,0,\n")
                .final_best_fitness()
                .is_nan()
        );
    }

    #[test]
    fn bad_rows_name_the_file_and_line() {
        let err = Generations::parse(Path::new("g.csv"), "generation,population\n0,1\n1,x\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("g.csv line 3") && err.contains("population"),
            "{err}"
        );
        let err = Generations::parse(Path::new("g.csv"), "generation,population\n0,1,2\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("line 2"), "{err}");
        let err = Generations::parse(Path::new("g.csv"), "gen,pop\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("line 1"), "{err}");
        let err = Generations::parse(Path::new("g.csv"), "generation,population\n1,1\n0,1\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("line 3"), "{err}");
    }
}
