//! `generations.csv`: one row of statistics per finished generation.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::RecordError;
use crate::recorder::GENERATIONS_FILE;

/// The header line of `generations.csv` (without its newline). The column
/// order is fixed; `wall_s` is the only non-deterministic column and is
/// last, so `cut -d, -f1-17` of two runs with the same seed compares equal.
pub const GENERATIONS_HEADER: &str = "generation,population,births,deaths,matings,mean_pair_distance,fitness_min,fitness_mean,fitness_max,fitness_std,energy_mean,energy_min,energy_max,dispersion,zone_occupancy,diverged,arena_resets,wall_s";

/// The number of columns of `generations.csv`.
const COLUMNS: usize = 18;

/// The statistics of one finished generation, one row of
/// `generations.csv`. The evolution engine computes them; this crate only
/// writes and reads them.
///
/// In the CSV, floats are written with Rust's shortest round-trip
/// formatting (`{}`: `0.1`, `3`, `-0.25`), so equal rows give equal bytes
/// and reading a row back gives the same bits. NaN is written as an empty
/// field (what pandas, R and spreadsheets read as missing) and read back as
/// NaN; infinities are written `inf` and `-inf`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenerationRow {
    /// The generation index, from 0.
    pub generation: u64,
    /// Robots alive at the end of the generation.
    pub population: usize,
    /// Robots born during the generation.
    pub births: u64,
    /// Robots that died during the generation.
    pub deaths: u64,
    /// Matings during the generation.
    pub matings: u64,
    /// Mean periodic distance between mating partners, metres; NaN when
    /// there was no mating.
    pub mean_pair_distance: f64,
    /// Lowest fitness in the population.
    pub fitness_min: f64,
    /// Mean fitness of the population.
    pub fitness_mean: f64,
    /// Highest fitness in the population.
    pub fitness_max: f64,
    /// Standard deviation of fitness in the population.
    pub fitness_std: f64,
    /// Mean energy of the population.
    pub energy_mean: f64,
    /// Lowest energy in the population.
    pub energy_min: f64,
    /// Highest energy in the population.
    pub energy_max: f64,
    /// Spatial dispersion of the population, metres (as the engine
    /// defines it).
    pub dispersion: f64,
    /// Zone occupancy of the population (as the engine defines it, e.g. the
    /// fraction of robots inside a zone).
    pub zone_occupancy: f64,
    /// Isolated evaluations of the generation's newborns (of the initial
    /// population in generation 0) that diverged and scored 0.
    pub diverged: u64,
    /// Times the shared arena's physics went unstable in the mating window
    /// (each time undone: every robot kept its pose from before).
    pub arena_resets: u64,
    /// Wall-clock seconds since the start of the run; the only
    /// non-deterministic column.
    pub wall_s: f64,
}

/// A field in the CSV float convention (see [`GenerationRow`]).
fn float_field(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        x.to_string()
    }
}

fn parse_float(field: &str) -> Result<f64, String> {
    if field.is_empty() {
        return Ok(f64::NAN);
    }
    field
        .parse::<f64>()
        .map_err(|e| format!("not a number {field:?}: {e}"))
}

fn parse_int<T: std::str::FromStr>(field: &str, name: &str) -> Result<T, String>
where
    T::Err: std::fmt::Display,
{
    field
        .parse::<T>()
        .map_err(|e| format!("{name}: not an integer {field:?}: {e}"))
}

/// A reader of `generations.csv` text: records of any length (the row
/// checks its own, naming the count), nothing trimmed (a row is written
/// exactly).
fn csv_reader(text: &str, header: bool) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(header)
        .flexible(true)
        .from_reader(text.as_bytes())
}

impl GenerationRow {
    /// The row as one CSV line, with its trailing newline.
    pub fn to_csv_line(&self) -> String {
        let fields = [
            self.generation.to_string(),
            self.population.to_string(),
            self.births.to_string(),
            self.deaths.to_string(),
            self.matings.to_string(),
            float_field(self.mean_pair_distance),
            float_field(self.fitness_min),
            float_field(self.fitness_mean),
            float_field(self.fitness_max),
            float_field(self.fitness_std),
            float_field(self.energy_mean),
            float_field(self.energy_min),
            float_field(self.energy_max),
            float_field(self.dispersion),
            float_field(self.zone_occupancy),
            self.diverged.to_string(),
            self.arena_resets.to_string(),
            float_field(self.wall_s),
        ];
        let mut out = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(Vec::with_capacity(160));
        // Writing to memory cannot fail, and every field is ASCII (numbers,
        // `inf`, empty), none of which needs quoting.
        let _ = out.write_record(&fields);
        let bytes = out.into_inner().unwrap_or_default();
        String::from_utf8(bytes).unwrap_or_default()
    }

    /// Parses one CSV line (without its newline) written by
    /// [`GenerationRow::to_csv_line`].
    pub fn from_csv_line(line: &str) -> Result<Self, String> {
        match csv_reader(line, false).records().next() {
            Some(Ok(record)) => Self::from_record(&record),
            Some(Err(e)) => Err(e.to_string()),
            None => Err(format!("expected {COLUMNS} fields, found none")),
        }
    }

    fn from_record(fields: &csv::StringRecord) -> Result<Self, String> {
        if fields.len() != COLUMNS {
            return Err(format!("expected {COLUMNS} fields, found {}", fields.len()));
        }
        let field = |i: usize| fields.get(i).unwrap_or("");
        let float = |i: usize| {
            let name = GENERATIONS_HEADER.split(',').nth(i).unwrap_or("?");
            parse_float(field(i)).map_err(|e| format!("{name}: {e}"))
        };
        Ok(Self {
            generation: parse_int(field(0), "generation")?,
            population: parse_int(field(1), "population")?,
            births: parse_int(field(2), "births")?,
            deaths: parse_int(field(3), "deaths")?,
            matings: parse_int(field(4), "matings")?,
            mean_pair_distance: float(5)?,
            fitness_min: float(6)?,
            fitness_mean: float(7)?,
            fitness_max: float(8)?,
            fitness_std: float(9)?,
            energy_mean: float(10)?,
            energy_min: float(11)?,
            energy_max: float(12)?,
            dispersion: float(13)?,
            zone_occupancy: float(14)?,
            diverged: parse_int(field(15), "diverged")?,
            arena_resets: parse_int(field(16), "arena_resets")?,
            wall_s: float(17)?,
        })
    }
}

/// Reads `generations.csv` of the run in `dir`.
///
/// The header must be [`GENERATIONS_HEADER`]. An unterminated final line
/// (a row torn by a kill) is ignored; any other line that does not parse is
/// an error naming the file and line.
pub fn read_generations(dir: impl AsRef<Path>) -> Result<Vec<GenerationRow>, RecordError> {
    let path = dir.as_ref().join(GENERATIONS_FILE);
    let text = std::fs::read_to_string(&path).map_err(RecordError::io(&path))?;
    let error = |line: u64, message: String| RecordError::Csv {
        path: path.clone(),
        line: usize::try_from(line).unwrap_or(usize::MAX),
        message,
    };
    let mut reader = csv_reader(complete_text(&text), true);
    let header = reader
        .headers()
        .map_err(|e| error(1, e.to_string()))?
        .iter()
        .collect::<Vec<_>>()
        .join(",");
    if header.is_empty() {
        return Err(error(1, "no header line".to_owned()));
    }
    if header != GENERATIONS_HEADER {
        return Err(error(
            1,
            format!("header is {header:?}, expected {GENERATIONS_HEADER:?}"),
        ));
    }
    reader
        .records()
        .map(|record| {
            let record = record
                .map_err(|e| error(e.position().map_or(0, csv::Position::line), e.to_string()))?;
            let line = record.position().map_or(0, csv::Position::line);
            GenerationRow::from_record(&record).map_err(|message| error(line, message))
        })
        .collect()
}

/// `text` up to and with its last newline: an unterminated final line is a
/// write torn by a kill, left out.
fn complete_text(text: &str) -> &str {
    text.rfind('\n').map_or("", |end| &text[..=end])
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn row(g: u64) -> GenerationRow {
        GenerationRow {
            generation: g,
            population: 30,
            births: 4,
            deaths: 3,
            matings: 2,
            mean_pair_distance: 0.1 + g as f64,
            fitness_min: -0.25,
            fitness_mean: 1.0 / 3.0,
            fitness_max: 3.0,
            fitness_std: 1e-12,
            energy_mean: 50.5,
            energy_min: 0.0,
            energy_max: 100.0,
            dispersion: 7.125,
            zone_occupancy: 0.4,
            diverged: 1,
            arena_resets: 0,
            wall_s: 12.5,
        }
    }

    #[test]
    fn header_has_the_columns_in_order() {
        assert_eq!(GENERATIONS_HEADER.split(',').count(), COLUMNS);
        assert!(GENERATIONS_HEADER.ends_with(",wall_s"));
    }

    #[test]
    fn line_formatting_is_exact() {
        assert_eq!(
            row(2).to_csv_line(),
            "2,30,4,3,2,2.1,-0.25,0.3333333333333333,3,0.000000000001,50.5,0,100,7.125,0.4,1,0,12.5\n"
        );
    }

    #[test]
    fn nan_is_an_empty_field_and_reads_back_as_nan() {
        let mut r = row(0);
        r.mean_pair_distance = f64::NAN;
        r.fitness_max = f64::INFINITY;
        r.fitness_min = f64::NEG_INFINITY;
        let line = r.to_csv_line();
        assert!(line.starts_with("0,30,4,3,2,,-inf,"), "{line}");
        let back = GenerationRow::from_csv_line(line.trim_end()).unwrap();
        assert!(back.mean_pair_distance.is_nan());
        assert_eq!(back.fitness_max, f64::INFINITY);
        assert_eq!(back.fitness_min, f64::NEG_INFINITY);
    }

    #[test]
    fn lines_round_trip_bit_exactly() {
        for g in 0..20 {
            let mut r = row(g);
            r.fitness_mean = (g as f64).sqrt() * std::f64::consts::PI;
            let back = GenerationRow::from_csv_line(r.to_csv_line().trim_end()).unwrap();
            assert_eq!(back, r);
            assert_eq!(back.fitness_mean.to_bits(), r.fitness_mean.to_bits());
        }
    }

    #[test]
    fn bad_lines_are_errors_not_panics() {
        assert!(GenerationRow::from_csv_line("").is_err());
        assert!(GenerationRow::from_csv_line("1,2,3").is_err());
        let line = row(1).to_csv_line().replace("30", "-1");
        let err = GenerationRow::from_csv_line(line.trim_end()).unwrap_err();
        assert!(err.contains("population"), "{err}");
        let line = row(1).to_csv_line().replace("7.125", "x");
        let err = GenerationRow::from_csv_line(line.trim_end()).unwrap_err();
        assert!(err.contains("dispersion"), "{err}");
    }

    #[test]
    fn the_file_reader_names_lines_and_drops_a_torn_tail() {
        let dir = std::env::temp_dir().join(format!("record-gen-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join(GENERATIONS_FILE);
        let body = format!(
            "{GENERATIONS_HEADER}\n{}{}",
            row(0).to_csv_line(),
            row(1).to_csv_line()
        );
        std::fs::write(&file, format!("{body}5,30,4")).unwrap();
        assert_eq!(read_generations(&dir).unwrap(), vec![row(0), row(1)]);
        let bad = row(2).to_csv_line().replace("7.125", "x");
        std::fs::write(&file, format!("{body}{bad}")).unwrap();
        let err = read_generations(&dir).unwrap_err().to_string();
        assert!(
            err.contains("line 4") && err.contains("dispersion"),
            "{err}"
        );
        std::fs::write(&file, "generation,population\n").unwrap();
        let err = read_generations(&dir).unwrap_err().to_string();
        assert!(err.contains("line 1") && err.contains("header is"), "{err}");
        std::fs::write(&file, "").unwrap();
        let err = read_generations(&dir).unwrap_err().to_string();
        assert!(err.contains("no header line"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
