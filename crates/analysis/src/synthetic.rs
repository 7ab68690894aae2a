//! A synthetic sweep folder for measuring the analysis' cost
//! (`spatial-ee-bench analyze`): the files and formats of a real sweep
//! (`sweep.yaml`, per run `config.yaml`, `generations.csv`,
//! `genomes.jsonl`, `events.jsonl`, `summary.json`) with made-up contents.
//! Outcomes depend on the first axis (extinction at its low end, explosion
//! at its high end), so phi crosses 0. The genomes are small CPPNs whose
//! weights drift and that gain a connection now and then, as real ones do;
//! their live population is constant (`population`), whatever the CSV
//! says, which is all the cost measurement needs.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use record::{GENERATIONS_HEADER, GenerationRow, Outcome, Summary};

use crate::error::AnalysisError;

/// The shape of a synthetic sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticSweep {
    /// Axes: key and numeric values.
    pub axes: Vec<(String, Vec<f64>)>,
    /// Seeds per cell.
    pub seeds: usize,
    /// Generations planned per run.
    pub generations: u64,
    /// Live robots per generation (genomes).
    pub population: usize,
    /// Seed of the contents.
    pub seed: u64,
}

impl SyntheticSweep {
    /// 720 runs x 100 generations: zone count 9..17 (5 values) x mating
    /// cost {10, 25, 50}, 48 seeds, 20 robots (docs/method.md section 9's sizes).
    pub fn paper_sized() -> Self {
        Self {
            axes: vec![
                ("zones.count".to_owned(), vec![9.0, 11.0, 13.0, 15.0, 17.0]),
                ("energy.mating_cost".to_owned(), vec![10.0, 25.0, 50.0]),
            ],
            seeds: 48,
            generations: 100,
            population: 20,
            seed: 1,
        }
    }

    /// Number of runs.
    pub fn runs(&self) -> usize {
        self.axes.iter().map(|a| a.1.len()).product::<usize>() * self.seeds
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> AnalysisError + '_ {
    move |e| AnalysisError::Io {
        path: path.to_path_buf(),
        source: e,
    }
}

fn genome_json(conns: &[(u64, f64)]) -> String {
    let mut s = String::from("{\"conns\":[");
    for (i, (inn, w)) in conns.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        let src = (inn % 5) as u32;
        let _ = write!(
            s,
            "{{\"dst\":5,\"inn\":{inn},\"on\":true,\"src\":{src},\"w\":{w}}}"
        );
    }
    s.push_str("],\"nodes\":[");
    for id in 0..6 {
        if id > 0 {
            s.push(',');
        }
        let layer = if id == 5 { "output" } else { "input" };
        let _ = write!(
            s,
            "{{\"act\":\"identity\",\"id\":{id},\"layer\":\"{layer}\"}}"
        );
    }
    s.push_str("]}");
    s
}

/// Writes the sweep into `dir` (created; should be empty).
pub fn write_synthetic_sweep(dir: &Path, spec: &SyntheticSweep) -> Result<(), AnalysisError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut yaml = String::from(
        "version: 1\nname: synthetic\ngrid_file: synthetic\nbase: synthetic\nbase_config:\n  name: synthetic\naxes:\n",
    );
    for (k, v) in &spec.axes {
        let vals: Vec<String> = v.iter().map(|x| x.to_string()).collect();
        let _ = writeln!(yaml, "  - key: {k}\n    values: [{}]", vals.join(", "));
    }
    let seeds: Vec<String> = (1..=spec.seeds).map(|s| s.to_string()).collect();
    let _ = writeln!(yaml, "seeds: [{}]\nruns:", seeds.join(", "));
    // cells: cartesian product, first axis slowest
    let mut cells: Vec<Vec<usize>> = vec![vec![]];
    for (_, values) in &spec.axes {
        cells = cells
            .into_iter()
            .flat_map(|c| (0..values.len()).map(move |i| [c.clone(), vec![i]].concat()))
            .collect();
    }
    let mut index = 0;
    for cell in &cells {
        let sets: Vec<String> = spec
            .axes
            .iter()
            .zip(cell)
            .map(|((k, v), &i)| format!("{k}={}", v[i]))
            .collect();
        let values: Vec<String> = spec
            .axes
            .iter()
            .zip(cell)
            .map(|((_, v), &i)| v[i].to_string())
            .collect();
        let t = match spec.axes.first() {
            Some((_, v)) if v.len() > 1 => cell[0] as f64 / (v.len() - 1) as f64,
            _ => 0.5,
        };
        for seed in 1..=spec.seeds as u64 {
            let rel = format!(
                "{}/seed-{seed:03}",
                if sets.is_empty() {
                    "all".to_owned()
                } else {
                    sets.join(",")
                }
            );
            let _ = writeln!(
                yaml,
                "  - index: {index}\n    dir: \"{rel}\"\n    seed: {seed}\n    values: [{}]\n    sets: [{}]",
                values.join(", "),
                sets.iter()
                    .map(|s| format!("\"{s}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            let u: f64 = rng.random();
            let outcome = if u < (1.0 - t) * 0.8 {
                Outcome::Extinct
            } else if u > 1.0 - t * 0.8 {
                Outcome::Exploded
            } else {
                Outcome::Completed
            };
            write_run(&dir.join(&rel), spec, seed, outcome, &mut rng)?;
            index += 1;
        }
    }
    let path = dir.join(crate::sweep::SWEEP_FILE);
    std::fs::write(&path, yaml).map_err(io(&path))
}

fn write_run(
    dir: &Path,
    spec: &SyntheticSweep,
    seed: u64,
    outcome: Outcome,
    rng: &mut ChaCha8Rng,
) -> Result<(), AnalysisError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let last = match outcome {
        Outcome::Completed => spec.generations,
        _ => rng.random_range(spec.generations / 3..spec.generations.max(2)),
    };
    let p = spec.population as f64;
    let mut csv = String::from(GENERATIONS_HEADER);
    csv.push('\n');
    let mut genomes = String::new();
    let mut events = String::new();
    let mut alive: std::collections::VecDeque<(u64, Vec<(u64, f64)>)> = Default::default();
    let mut next_id = 0u64;
    let mut next_inn = 5u64;
    let mut best = f64::NAN;
    let mut final_pop = 0;
    for g in 0..=last {
        let frac = g as f64 / last.max(1) as f64;
        let pop = match outcome {
            Outcome::Completed => (p + rng.random_range(-2.0..2.0)).round().max(1.0),
            Outcome::Extinct => {
                if g == last {
                    0.0
                } else {
                    (p * (1.0 - frac)).round().max(1.0)
                }
            }
            Outcome::Exploded => {
                if g == last {
                    100.0
                } else {
                    (p + (100.0 - p) * frac).round()
                }
            }
        };
        final_pop = pop as usize;
        let births = if g == 0 {
            spec.population
        } else {
            spec.population / 2
        };
        let mut deaths = Vec::new();
        if g > 0 {
            for _ in 0..births {
                if let Some((id, _)) = alive.pop_front() {
                    deaths.push(id);
                }
            }
        }
        let parents: Vec<Vec<(u64, f64)>> = alive.iter().map(|a| a.1.clone()).collect();
        for _ in 0..births {
            let mut conns: Vec<(u64, f64)> = if parents.is_empty() {
                (0..5).map(|i| (i, rng.random_range(-3.0..3.0))).collect()
            } else {
                parents[rng.random_range(0..parents.len())].clone()
            };
            for c in &mut conns {
                c.1 = (c.1 + rng.random_range(-0.3..0.3f64)).clamp(-3.0, 3.0);
            }
            if rng.random::<f64>() < 0.1 {
                conns.push((next_inn, rng.random_range(-3.0..3.0)));
                next_inn += 1;
            }
            let fitness: f64 = rng.random_range(0.0..0.2) + 0.5 * frac;
            best = if best.is_nan() {
                fitness
            } else {
                best.max(fitness)
            };
            let _ = writeln!(
                genomes,
                "{{\"birth_generation\":{g},\"fitness\":{fitness},\"genome\":{},\"id\":{next_id},\"parents\":[]}}",
                genome_json(&conns)
            );
            alive.push_back((next_id, conns));
            next_id += 1;
        }
        if g > 0 {
            let ids: Vec<String> = deaths.iter().map(u64::to_string).collect();
            let _ = writeln!(
                events,
                "{{\"generation\":{g},\"ids\":[{}],\"kind\":\"deaths\"}}",
                ids.join(",")
            );
        }
        let mean = if pop > 0.0 {
            0.1 + 0.5 * frac
        } else {
            f64::NAN
        };
        let row = GenerationRow {
            generation: g,
            population: pop as usize,
            births: births as u64,
            deaths: deaths.len() as u64,
            matings: (births / 2) as u64,
            mean_pair_distance: 2.0 + frac,
            fitness_min: mean - 0.1,
            fitness_mean: mean,
            fitness_max: mean + 0.1,
            fitness_std: 0.05,
            energy_mean: f64::NAN,
            energy_min: f64::NAN,
            energy_max: f64::NAN,
            dispersion: 9.0 - 2.0 * frac,
            zone_occupancy: f64::NAN,
            diverged: 0,
            arena_resets: 0,
            wall_s: 1.0,
        };
        csv.push_str(&row.to_csv_line());
    }
    let summary = Summary {
        outcome,
        last_generation: last,
        seed,
        best_fitness: best,
        best_genome_id: 0,
        wall_s: 1.0,
        generations_planned: spec.generations,
        final_population: final_pop,
        provenance: None,
    };
    for (name, text) in [
        (
            "config.yaml",
            format!(
                "name: synthetic\nseed: {seed}\ngenerations: {}\n",
                spec.generations
            ),
        ),
        ("generations.csv", csv),
        ("genomes.jsonl", genomes),
        ("events.jsonl", events),
        (
            "summary.json",
            serde_json::to_string_pretty(&summary).unwrap_or_default(),
        ),
    ] {
        let path = dir.join(name);
        let mut f = std::fs::File::create(&path).map_err(io(&path))?;
        f.write_all(text.as_bytes()).map_err(io(&path))?;
    }
    Ok(())
}
