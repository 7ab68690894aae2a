//! `report`: the page of one run folder. Writes `index.html` (self-contained)
//! and `figures/*.svg` into the report folder.

use std::path::{Path, PathBuf};

use crate::DiversityConfig;
use crate::error::AnalysisError;
use crate::figures::{Band, Figure, Line, Panel, panels_figure, series_color};
use crate::html::Page;
use crate::records::{CONFIG_FILE, GENERATIONS_FILE, RunData, SUMMARY_FILE};
use crate::sweep_figures::diversity_figure;
use crate::sweep_report::{write, write_figures};
use crate::tables::{Table, fmt_float, outcome_name};

/// What [`report_run`] made.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// `index.html`.
    pub index: PathBuf,
    /// The figures' names.
    pub figures: Vec<String>,
    /// The generations whose arena pictures are on the page.
    pub pictures: Vec<u64>,
}

fn series(run: &RunData, column: &str) -> Vec<(f64, f64)> {
    run.generations
        .generation()
        .iter()
        .copied()
        .zip(run.generations.column_or_nan(column))
        .collect()
}

fn band(run: &RunData, lo: &str, hi: &str, label: &str, color: plotters::style::RGBColor) -> Band {
    let g = run.generations.generation();
    Band {
        label: Some(label.to_owned()),
        points: g
            .iter()
            .zip(run.generations.column_or_nan(lo))
            .zip(run.generations.column_or_nan(hi))
            .map(|((g, a), b)| (*g, a, b))
            .collect(),
        color,
    }
}

fn panel(title: &str, y_desc: &str, from_zero: bool) -> Panel {
    Panel {
        title: title.to_owned(),
        x_desc: "generation".to_owned(),
        y_desc: y_desc.to_owned(),
        y_from_zero: from_zero,
        ..Panel::default()
    }
}

fn has_data(run: &RunData, column: &str) -> bool {
    run.generations
        .column(column)
        .is_some_and(|c| c.iter().any(|x| x.is_finite()))
}

/// The generations whose pictures to show: the first and last with a
/// picture, and the one (with a picture) where the population changed most
/// from the generation before.
fn chosen_pictures(dir: &Path, run: &RunData) -> Vec<u64> {
    let Ok(entries) = std::fs::read_dir(dir.join(record::PICTURES_DIR)) else {
        return Vec::new();
    };
    let mut have: Vec<u64> = entries
        .filter_map(Result::ok)
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.strip_prefix("gen_")?
                .strip_suffix(".svg")?
                .parse()
                .ok()
        })
        .collect();
    have.sort_unstable();
    let (Some(&first), Some(&last)) = (have.first(), have.last()) else {
        return Vec::new();
    };
    let g = run.generations.generation();
    let pop = run.generations.column_or_nan("population");
    let mut most: Option<(f64, u64)> = None;
    for i in 1..g.len() {
        let generation = g[i] as u64;
        let change = (pop[i] - pop[i - 1]).abs();
        if have.binary_search(&generation).is_ok()
            && change.is_finite()
            && most.is_none_or(|(m, _)| change > m)
        {
            most = Some((change, generation));
        }
    }
    let mut out = vec![first];
    if let Some((_, g)) = most {
        out.push(g);
    }
    out.push(last);
    out.sort_unstable();
    out.dedup();
    out
}

/// The arena at the start and the end of the last recorded window, and
/// its video (or how to make one).
fn last_window_section(page: &mut Page, dir: &Path, out: &Path, w: crate::arena::LastWindow) {
    let g = w.generation;
    page.heading("The arena in the last window");
    page.para(&format!(
        "Generation {g}'s mating window, the last this run recorded, in the 25 m periodic world seen from above: {} robots of {} lineages, each coloured by its lineage (the founder of its line of first parents in the initial population: robots of one colour descend from one founder), the mating zones dashed, each robot's id and fitness.",
        w.robots, w.lineages
    ));
    page.figure(&Figure {
        name: "arena_last_start".to_owned(),
        caption: format!("Where each robot started generation {g}'s mating window."),
        svg: w.start,
    });
    page.figure(&Figure {
        name: "arena_last_end".to_owned(),
        caption: format!(
            "Where each robot ended generation {g}'s mating window, and its path in the window."
        ),
        svg: w.end,
    });
    let name = format!("gen_{g:05}.mp4");
    match w.video {
        Some(video) => {
            // From the report folder: RUN/report/ by default.
            let href = if out.parent() == Some(dir) {
                Path::new("..").join(&video)
            } else {
                dir.join(&video)
            };
            page.link(
                &format!("The window's video ({}):", video.display()),
                &name,
                &href.display().to_string(),
            );
        }
        None => page.para(&format!(
            "No video of this window yet: `spatial-ee video {} --generation {g} {}` renders one, and `spatial-ee report` then links it.",
            dir.display(),
            dir.join(crate::arena::VIDEOS_DIR).join(&name).display()
        )),
    }
}

/// Writes the report of the run in `dir` into `out`. A record that is cut
/// or corrupt is an error naming the file and line. A run without
/// `summary.json` (still running, or killed) is reported as unfinished.
pub fn report_run(
    dir: &Path,
    out: &Path,
    diversity: Option<&DiversityConfig>,
) -> Result<RunReport, AnalysisError> {
    if !dir.join(GENERATIONS_FILE).exists() {
        return Err(if dir.join(crate::sweep::SWEEP_FILE).exists() {
            AnalysisError::parse(
                dir,
                None,
                "this is a sweep folder, not a run: use `spatial-ee analyze`",
            )
        } else {
            AnalysisError::NotASweepOrRun {
                dir: dir.to_path_buf(),
            }
        });
    }
    let run = RunData::read(dir, diversity)?;
    std::fs::create_dir_all(out).map_err(AnalysisError::io(out))?;
    let mut figures: Vec<Figure> = Vec::new();
    let label = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".to_owned());

    let mut pop = panel("population", "population (robots)", true);
    pop.lines.push(Line::new(
        "population",
        series(&run, "population"),
        series_color(0),
    ));
    let mut events = panel("births, deaths and matings", "per generation (count)", true);
    for (k, c) in ["births", "deaths", "matings"].into_iter().enumerate() {
        events
            .lines
            .push(Line::new(c, series(&run, c), series_color(k + 1)));
    }
    figures.push(panels_figure(
        "population",
        "Population after each generation, and the births, deaths and matings of each generation.",
        &[pop, events],
        360,
    )?);

    let mut fit = panel("fitness of the population", "fitness (m)", false);
    fit.legend_left = true;
    fit.bands.push(band(
        &run,
        "fitness_min",
        "fitness_max",
        "min to max",
        series_color(0),
    ));
    fit.lines.push(Line::new(
        "mean",
        series(&run, "fitness_mean"),
        series_color(0),
    ));
    fit.lines.push(Line {
        label: Some("max".to_owned()),
        width: 1,
        ..Line::new("", series(&run, "fitness_max"), series_color(3))
    });
    fit.lines.push(Line {
        label: Some("min".to_owned()),
        width: 1,
        ..Line::new("", series(&run, "fitness_min"), series_color(7))
    });
    figures.push(panels_figure("fitness", "Fitness of the live population per generation: mean, min and max (net displacement in the isolated evaluation, m).", &[fit], 400)?);

    let mut space = panel(
        "spatial dispersion and mating distance",
        "distance (m)",
        true,
    );
    space.lines.push(Line::new(
        "dispersion (mean pairwise periodic distance)",
        series(&run, "dispersion"),
        series_color(0),
    ));
    space.lines.push(Line::new(
        "mean distance between mating partners",
        series(&run, "mean_pair_distance"),
        series_color(1),
    ));
    let mut panels = vec![space];
    if has_data(&run, "energy_mean") {
        let mut energy = panel("energy", "energy (units of the energy config)", true);
        energy.bands.push(band(
            &run,
            "energy_min",
            "energy_max",
            "min to max",
            series_color(2),
        ));
        energy.lines.push(Line::new(
            "mean",
            series(&run, "energy_mean"),
            series_color(2),
        ));
        panels.push(energy);
    }
    let caption = if panels.len() > 1 {
        "Spatial dispersion of the population and mean distance between mating partners (m); energy of the population (mean, min to max)."
    } else {
        "Spatial dispersion of the population and mean distance between mating partners (m); this run records no energy (its death rule uses none)."
    };
    figures.push(panels_figure("space_energy", caption, &panels, 360)?);

    if let Some(cfg) = diversity
        && !run.diversity.is_empty()
    {
        figures.push(diversity_figure(
            "diversity",
            &format!("Genotype diversity of the live population: mean pairwise NEAT compatibility distance (subsample of at most {}) and clusters by greedy speciation at threshold {}.", cfg.subsample, cfg.threshold),
            &[(label.clone(), vec![&run])],
            cfg,
        )?);
    }
    write_figures(out, &figures)?;

    let mut page = Page::new(&format!("Run report: {label}"));
    page.para(&format!("Run folder: {}", dir.display()));
    page.heading("Outcome");
    let summary = match &run.summary {
        Some(s) => Table {
            header: vec![
                "outcome".into(),
                "last generation".into(),
                "generations planned".into(),
                "seed".into(),
                "best fitness (m)".into(),
                "best genome id".into(),
                "final population".into(),
                "wall time (s)".into(),
            ],
            rows: vec![vec![
                outcome_name(s.outcome).to_owned(),
                s.last_generation.to_string(),
                s.generations_planned
                    .map(|g| g.to_string())
                    .unwrap_or_default(),
                s.seed.map(|g| g.to_string()).unwrap_or_default(),
                fmt_float(s.best_fitness, 3),
                s.best_genome_id.map(|g| g.to_string()).unwrap_or_default(),
                s.final_population.to_string(),
                fmt_float(s.wall_s, 1),
            ]],
        },
        None => Table::default(),
    };
    if run.summary.is_some() {
        page.table("summary", &summary, false);
    } else {
        page.warning(&format!(
            "Unfinished: {SUMMARY_FILE} is missing (the run is still going, or was killed; `spatial-ee run --resume` continues it). {} generations are recorded.",
            run.generations.len()
        ));
    }
    page.heading("Over generations");
    for f in &figures {
        page.figure(f);
    }
    if let Some(w) = crate::arena::last_window(dir)? {
        last_window_section(&mut page, dir, out, w);
    }
    let pictures = chosen_pictures(dir, &run);
    if !pictures.is_empty() {
        page.heading("The arena");
        page.para("Top-down pictures of the arena (25 m periodic world): each robot's path in the mating window, its id and fitness, the mating zones dashed. Shown: the first and last generation pictured and the one where the population changed most.");
        for g in &pictures {
            let path = record::picture_path(dir, *g);
            let svg = std::fs::read_to_string(&path).map_err(AnalysisError::io(&path))?;
            page.figure(&Figure {
                name: format!("arena_{g:05}"),
                caption: format!("The arena in generation {g}."),
                svg,
            });
        }
    }
    let text = std::fs::read_to_string(dir.join(CONFIG_FILE))
        .unwrap_or_else(|e| format!("({CONFIG_FILE}: {e})"));
    let split = record::split_header(&text);
    provenance_section(&mut page, split.provenance.as_ref());
    page.heading("Config");
    page.pre("the run's resolved config (config.yaml)", split.config);
    let index = out.join("index.html");
    write(&index, &page.finish())?;
    Ok(RunReport {
        index,
        figures: figures.iter().map(|f| f.name.clone()).collect(),
        pictures,
    })
}

/// What made the run: a row per session of `config.yaml`'s provenance
/// header, and each session's command line.
fn provenance_section(page: &mut Page, provenance: Option<&Result<record::Provenance, String>>) {
    page.heading("Provenance");
    let p = match provenance {
        None => {
            page.para(&format!("{CONFIG_FILE} has no provenance header: the run was made by a version of spatial-ee before provenance was recorded."));
            return;
        }
        Some(Err(why)) => {
            page.warning(&format!(
                "The provenance header of {CONFIG_FILE} does not parse: {why}"
            ));
            return;
        }
        Some(Ok(p)) => p,
    };
    page.para("Every session that worked on the run, from config.yaml's header: the start, then each resume (ended is empty for a session that stopped before the run's end: killed, failed or interrupted).");
    let opt = |s: &Option<String>| s.clone().unwrap_or_default();
    let table = Table {
        header: [
            "session", "program", "version", "commit", "mujoco", "host", "threads", "driver",
            "lockstep", "started", "ended",
        ]
        .map(str::to_owned)
        .to_vec(),
        rows: p
            .sessions
            .iter()
            .map(|s| {
                vec![
                    s.action.name().to_owned(),
                    s.process.program.clone(),
                    s.process.version.clone(),
                    s.process.commit_label(),
                    opt(&s.mujoco),
                    s.process.host.clone(),
                    s.threads.to_string(),
                    s.driver.name().to_owned(),
                    opt(&s.lockstep),
                    s.process.started.clone(),
                    opt(&s.process.ended),
                ]
            })
            .collect(),
    };
    page.table("provenance", &table, true);
    page.list(
        &p.sessions
            .iter()
            .enumerate()
            .map(|(i, s)| format!("session {}: {}", i + 1, s.process.command.join(" ")))
            .collect::<Vec<_>>(),
    );
}
