//! A run: the engine driven generation by generation, with its records.

use std::path::Path;
use std::time::Instant;

use config::ExperimentConfig;
use evolution::{
    Engine, EngineError, EngineState, Evaluate, GenerationReport, GenerationStats, Individual,
    MatingWindow, Outcome, WindowOutcome, WindowSpec,
};
use record::{
    ArenaScene, GenerationRow, RecordError, RobotTrace, RunRecorder, Stream, Summary,
    WindowRobotStart, WindowStart, ZoneMark,
};
use serde::{Deserialize, Serialize};
use serde_json::json;

/// Errors of a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The engine or one of its ports failed.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// Writing or reading the records failed.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The config stored with a run to resume is not valid.
    #[error(transparent)]
    Config(#[from] config::ConfigError),
}

/// Options of a run beyond its config.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Write a top-down SVG every generation (besides `records.pictures`).
    pub pictures: bool,
    /// What made the run ([`crate::provenance_of_start`],
    /// [`crate::provenance_of_resume`]): the header of `config.yaml`, and
    /// `provenance` in `summary.json` with the last session's end. `None`
    /// (benchmarks' scratch runs): `config.yaml` is the config alone.
    pub provenance: Option<record::Provenance>,
}

/// What `checkpoint.json` holds: the engine state and the run's running
/// totals.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunCheckpoint {
    /// The engine after the last finished generation.
    pub engine: EngineState,
    /// Best fitness of any individual born so far.
    pub best_fitness: f64,
    /// Its id.
    pub best_id: u64,
    /// Wall time spent up to the checkpoint, s.
    pub wall_s: f64,
}

/// Per-generation progress callback: the row just written, the planned
/// generation count, wall seconds so far.
pub trait Progress {
    /// Called after every finished generation (and once for generation 0).
    fn generation(&mut self, stats: &GenerationStats, planned: u32, wall_s: f64);
}

impl<F: FnMut(&GenerationStats, u32, f64)> Progress for F {
    fn generation(&mut self, stats: &GenerationStats, planned: u32, wall_s: f64) {
        self(stats, planned, wall_s)
    }
}

/// Where a run of `config_path` with `seed` writes when no `--out` is
/// given: `runs/<config file stem>-seed<seed>` (the same rule for
/// `spatial-ee run` and the evolution manager).
pub fn default_out_dir(config_path: &Path, seed: u64) -> std::path::PathBuf {
    let stem = config_path
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    std::path::PathBuf::from("runs").join(format!("{stem}-seed{seed}"))
}

/// The record of one genotype in `genomes.jsonl`.
pub fn genome_record(ind: &Individual) -> serde_json::Value {
    json!({
        "id": ind.id,
        "parents": ind.parents,
        "birth_generation": ind.birth_generation,
        "fitness": ind.fitness,
        "genome": ind.genome,
    })
}

/// The window port of [`Run::step`]: passes the window on and keeps its
/// start for `windows/` (what `spatial-ee video` replays the window from).
struct StartCapture<'a, W: MatingWindow> {
    inner: &'a mut W,
    start: Option<WindowStart>,
}

impl<W: MatingWindow> MatingWindow for StartCapture<'_, W> {
    fn run(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError> {
        self.start = Some(WindowStart {
            generation: u64::from(spec.generation),
            zones: spec.zones.to_vec(),
            robots: spec
                .robots
                .iter()
                .map(|r| WindowRobotStart {
                    id: r.id,
                    position: r.position,
                    yaw: r.yaw,
                    zone: r.zone,
                })
                .collect(),
        });
        self.inner.run(spec)
    }
}

/// A run of the engine with records.
pub struct Run<E: Evaluate, W: MatingWindow> {
    engine: Engine,
    recorder: RunRecorder,
    eval: E,
    window: W,
    best: (f64, u64),
    wall_before: f64,
    start: Instant,
    pictures: bool,
    last_engine_s: f64,
    provenance: Option<record::Provenance>,
    /// The config as `config.yaml` holds it after its header.
    config_text: String,
}

fn row(stats: &GenerationStats, wall_s: f64) -> GenerationRow {
    GenerationRow {
        generation: stats.generation as u64,
        population: stats.population,
        births: stats.births as u64,
        deaths: stats.deaths as u64,
        matings: stats.matings as u64,
        mean_pair_distance: stats.mean_pair_distance,
        fitness_min: stats.fitness_min,
        fitness_mean: stats.fitness_mean,
        fitness_max: stats.fitness_max,
        fitness_std: stats.fitness_std,
        energy_mean: stats.energy_mean,
        energy_min: stats.energy_min,
        energy_max: stats.energy_max,
        dispersion: stats.dispersion,
        zone_occupancy: stats.zone_occupancy,
        diverged: stats.diverged as u64,
        arena_resets: stats.arena_resets as u64,
        wall_s,
    }
}

/// Log and record the individuals whose isolated evaluation diverged.
fn record_diverged(
    recorder: &mut RunRecorder,
    generation: u32,
    ids: &[u64],
) -> Result<(), RunError> {
    if ids.is_empty() {
        return Ok(());
    }
    for id in ids {
        tracing::warn!(
            generation,
            genome = id,
            "isolated evaluation diverged; fitness 0"
        );
    }
    recorder.append(
        Stream::Events,
        &json!({"generation": generation, "kind": "diverged", "ids": ids}),
    )?;
    Ok(())
}

/// Per generation, which individual each slot of `slots.external` and
/// `slots.open_loop` held in the window (`window` lists the window's
/// robots in slot order), and so was not driven by its genome; nothing
/// when no such slot was in the window.
fn record_slot_drivers(
    recorder: &mut RunRecorder,
    generation: u32,
    slots: &config::SlotsConfig,
    window: &[(u64, Vec<world::Vec2>)],
) -> Result<(), RunError> {
    let driven: Vec<serde_json::Value> = window
        .iter()
        .enumerate()
        .filter_map(|(k, (id, _))| {
            slots
                .driver(k)
                .map(|driver| json!({"slot": k, "id": id, "driver": driver}))
        })
        .collect();
    if !driven.is_empty() {
        recorder.append(
            Stream::Events,
            &json!({"generation": generation, "kind": "slot_drivers", "slots": driven}),
        )?;
    }
    Ok(())
}

/// What `config.yaml` holds: the provenance header, when there is one,
/// then the config.
fn config_file(config_text: &str, provenance: Option<&record::Provenance>) -> String {
    provenance.map_or_else(|| config_text.to_owned(), |p| p.header_on(config_text))
}

fn better(best: &mut (f64, u64), ind: &Individual) {
    if ind.fitness.is_finite() && (best.0.is_nan() || ind.fitness > best.0) {
        *best = (ind.fitness, ind.id);
    }
}

impl<E: Evaluate, W: MatingWindow> Run<E, W> {
    /// Start a new run in `out` (which must not hold a run): the initial
    /// population is made and evaluated, and generation 0 is recorded.
    pub fn create(
        config: ExperimentConfig,
        out: &Path,
        options: &RunOptions,
        mut eval: E,
        window: W,
    ) -> Result<Self, RunError> {
        let start = Instant::now();
        let config_text = config::to_yaml(&config);
        let provenance = options.provenance.clone();
        let mut recorder =
            RunRecorder::create(out, &config_file(&config_text, provenance.as_ref()))?;
        let pictures = options.pictures || config.records.pictures;
        let (engine, incubation) = Engine::new(config, &mut eval)?;
        for r in &incubation {
            recorder.append(Stream::Events, &json!({"generation": 0, "kind": "incubation", "incubation_generation": r.generation, "best": r.best, "mean": r.mean}))?;
        }
        let mut best = (f64::NAN, 0);
        for ind in &engine.state().population {
            recorder.append(Stream::Genomes, &genome_record(ind))?;
            better(&mut best, ind);
        }
        if !engine.state().zones.is_empty() {
            recorder.append(Stream::Events, &json!({"generation": 0, "kind": "zones", "moved": [], "zones": engine.state().zones}))?;
        }
        record_diverged(&mut recorder, 0, engine.initial_diverged())?;
        let mut stats = engine.initial_stats();
        stats.births = stats.population;
        let wall = start.elapsed().as_secs_f64();
        recorder.write_generation(&row(&stats, wall))?;
        let mut run = Self {
            engine,
            recorder,
            eval,
            window,
            best,
            wall_before: 0.0,
            start,
            pictures,
            last_engine_s: 0.0,
            provenance,
            config_text,
        };
        run.checkpoint()?;
        Ok(run)
    }

    /// Continue the run recorded in `dir` from its last checkpoint: records
    /// written after it (by a run killed mid-generation) are dropped, and
    /// the run goes on exactly as it would have. `ports` builds the
    /// evaluator and window for the stored config.
    pub fn resume(
        dir: &Path,
        options: &RunOptions,
        ports: impl FnOnce(&ExperimentConfig) -> Result<(E, W), RunError>,
    ) -> Result<Self, RunError> {
        let config_path = dir.join(record::CONFIG_FILE);
        let config = config::load_file(&config_path, &[])?;
        if RunRecorder::stopped_before_first_checkpoint(dir) {
            // Killed during generation 0: nothing finished, so the run
            // starts again, to the records it would have written.
            tracing::info!(
                dir = %dir.display(),
                "the run stopped before generation 0 was recorded; starting it again from its config.yaml"
            );
            RunRecorder::discard_unfinished(dir)?;
            let (eval, window) = ports(&config)?;
            return Self::create(config, dir, options, eval, window);
        }
        let (recorder, ckpt): (RunRecorder, RunCheckpoint) = RunRecorder::resume(dir)?;
        // The config exactly as it was stored, under the header of every
        // session so far.
        let stored = std::fs::read_to_string(&config_path).map_err(|e| RecordError::Io {
            path: config_path.clone(),
            source: e,
        })?;
        let config_text = record::split_header(&stored).config.to_owned();
        if let Some(p) = &options.provenance {
            RunRecorder::rewrite_config(dir, &config_file(&config_text, Some(p)))?;
        }
        let (eval, window) = ports(&config)?;
        let pictures = options.pictures || config.records.pictures;
        let engine = Engine::from_state(config, ckpt.engine)?;
        tracing::info!(dir = %dir.display(), generation = engine.state().generation, "resuming");
        Ok(Self {
            engine,
            recorder,
            eval,
            window,
            best: (ckpt.best_fitness, ckpt.best_id),
            wall_before: ckpt.wall_s,
            start: Instant::now(),
            pictures,
            last_engine_s: 0.0,
            provenance: options.provenance.clone(),
            config_text,
        })
    }

    fn wall(&self) -> f64 {
        self.wall_before + self.start.elapsed().as_secs_f64()
    }

    fn checkpoint(&mut self) -> Result<(), RunError> {
        let ckpt = RunCheckpoint {
            engine: self.engine.state().clone(),
            best_fitness: self.best.0,
            best_id: self.best.1,
            wall_s: self.wall(),
        };
        self.recorder.checkpoint(&ckpt)?;
        Ok(())
    }

    /// The engine (state, config).
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// The mating-window port.
    pub fn window(&self) -> &W {
        &self.window
    }

    /// The evaluation port.
    pub fn evaluator(&self) -> &E {
        &self.eval
    }

    /// Wall seconds the engine took in the last [`Run::step`] (the rest of
    /// the step was record keeping).
    pub fn last_engine_s(&self) -> f64 {
        self.last_engine_s
    }

    /// Run one generation and record it. Returns its report.
    pub fn step(&mut self) -> Result<GenerationReport, RunError> {
        let t0 = Instant::now();
        let zones_in_window = self.engine.state().zones.clone();
        let fitness_of: std::collections::BTreeMap<u64, f64> = self
            .engine
            .state()
            .population
            .iter()
            .map(|i| (i.id, i.fitness))
            .collect();
        let t_engine = Instant::now();
        let mut window = StartCapture {
            inner: &mut self.window,
            start: None,
        };
        let report = self.engine.step(&mut self.eval, &mut window)?;
        let window_start = window.start;
        self.last_engine_s = t_engine.elapsed().as_secs_f64();
        let g = report.stats.generation;
        for ind in &report.births {
            self.recorder.append(Stream::Genomes, &genome_record(ind))?;
            better(&mut self.best, ind);
        }
        for &(a, b, distance, zone) in &report.matings {
            self.recorder.append(
                Stream::Matings,
                &json!({"generation": g, "a": a, "b": b, "distance": distance, "zone": zone}),
            )?;
        }
        if self.engine.config().records.trajectories {
            for (id, points) in &report.trajectories {
                self.recorder.append(
                    Stream::Trajectories,
                    &json!({"generation": g, "id": id, "points": points}),
                )?;
            }
        }
        record_slot_drivers(
            &mut self.recorder,
            g,
            &self.engine.config().slots,
            &report.trajectories,
        )?;
        self.recorder.append(
            Stream::Events,
            &json!({"generation": g, "kind": "deaths", "ids": report.deaths}),
        )?;
        record_diverged(&mut self.recorder, g, &report.diverged)?;
        if report.stats.arena_resets > 0 {
            tracing::warn!(
                generation = g,
                resets = report.stats.arena_resets,
                "the shared arena's physics went unstable in the mating window; each time every robot was put back where it stood the step before"
            );
            self.recorder.append(
                Stream::Events,
                &json!({"generation": g, "kind": "arena_resets", "count": report.stats.arena_resets}),
            )?;
        }
        if !report.moved_zones.is_empty() {
            self.recorder.append(Stream::Events, &json!({"generation": g, "kind": "zones", "moved": report.moved_zones, "zones": report.zones}))?;
        }
        if self.pictures {
            let scene = ArenaScene {
                generation: g as u64,
                width: self.engine.config().world.width,
                height: self.engine.config().world.height,
                robots: report
                    .trajectories
                    .iter()
                    .map(|(id, points)| RobotTrace {
                        id: *id,
                        fitness: fitness_of.get(id).copied().unwrap_or(f64::NAN),
                        points: points.clone(),
                    })
                    .collect(),
                zones: zones_in_window
                    .iter()
                    .map(|&centre| ZoneMark {
                        centre,
                        radius: self.engine.config().zones.radius,
                    })
                    .collect(),
            };
            self.recorder
                .write_picture(g as u64, &record::render_arena_svg(&scene))?;
        }
        if let Some(start) = &window_start {
            record::write_window(self.recorder.dir(), start)?;
        }
        self.recorder
            .write_generation(&row(&report.stats, t0.elapsed().as_secs_f64()))?;
        self.checkpoint()?;
        if report.outcome.is_some() {
            self.write_summary()?;
        }
        Ok(report)
    }

    /// Write (again) and return the summary; for drivers that call
    /// [`Run::step`] themselves.
    pub fn finish(&mut self) -> Result<Summary, RunError> {
        self.write_summary()
    }

    fn write_summary(&mut self) -> Result<Summary, RunError> {
        let state = self.engine.state();
        let outcome = match state.outcome.unwrap_or(Outcome::Completed) {
            Outcome::Completed => record::Outcome::Completed,
            Outcome::Extinct => record::Outcome::Extinct,
            Outcome::Exploded => record::Outcome::Exploded,
        };
        let mut summary = Summary {
            outcome,
            last_generation: state.generation as u64,
            seed: self.engine.config().seed,
            best_fitness: self.best.0,
            best_genome_id: self.best.1,
            wall_s: self.wall(),
            generations_planned: self.engine.config().generations as u64,
            final_population: state.population.len(),
            provenance: None,
        };
        if let Some(p) = &mut self.provenance {
            if let Some(last) = p.sessions.last_mut() {
                last.process.end();
            }
            RunRecorder::rewrite_config(
                self.recorder.dir(),
                &config_file(&self.config_text, Some(p)),
            )?;
            summary.provenance = Some(p.clone());
        }
        self.recorder.write_summary(&summary)?;
        Ok(summary)
    }

    /// Run every remaining generation, calling `progress` after each, and
    /// return the summary (also in `summary.json`).
    pub fn run_to_end(&mut self, progress: &mut impl Progress) -> Result<Summary, RunError> {
        let planned = self.engine.config().generations;
        if self.engine.state().generation == 0 {
            let mut s = self.engine.initial_stats();
            s.births = s.population;
            progress.generation(&s, planned, self.wall());
        }
        while self.engine.outcome().is_none() {
            let report = self.step()?;
            progress.generation(&report.stats, planned, self.wall());
        }
        self.write_summary()
    }
}
