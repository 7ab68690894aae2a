//! `spatial-ee analyze` (a sweep folder) and `spatial-ee report` (a run
//! folder): tables, figures and a self-contained HTML page, from the
//! `analysis` crate.

use std::path::{Path, PathBuf};

use analysis::{AnalysisError, AnalyzeOptions, DiversityConfig, RegulationTest};
use anyhow::Context;

/// Options of `spatial-ee analyze`.
#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// The sweep folder (holding sweep.yaml); a run folder gets its run
    /// report instead.
    dir: PathBuf,
    /// The report folder (default DIR/report).
    #[arg(long)]
    out: Option<PathBuf>,
    /// The axis of the order parameter phi (default: the sweep's first
    /// axis not pooled).
    #[arg(long, value_name = "KEY")]
    axis: Option<String>,
    /// Pool the runs over this axis (repeatable), e.g.
    /// energy.mating_cost: the report opens with the outcome table and
    /// phi over the remaining axes, every value of the pooled axes counted
    /// together (pooled_cells.csv|md, pooled_phi.csv|md); the unpooled
    /// tables and figures follow. A key given twice is pooled once.
    #[arg(long, value_name = "KEY")]
    pool: Vec<String>,
    /// Skip genotype diversity (reading every genomes.jsonl).
    #[arg(long)]
    no_diversity: bool,
    /// Add the success test of population regulation (configs/README.md,
    /// "Beyond the paper") for target population N (N*): the report gets a
    /// verdict per cell and regulation.csv|md; needs --reference.
    #[arg(long, value_name = "N", requires = "reference")]
    target: Option<f64>,
    /// The reference sweep of the regulation test (fitness death at the
    /// same scale, e.g. sweeps/regulation_reference_fitness).
    #[arg(long, value_name = "DIR", requires = "target")]
    reference: Option<PathBuf>,
}

/// Options of `spatial-ee report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// The run folder (written by `spatial-ee run` or ecosystem.sh).
    run_dir: PathBuf,
    /// The report folder (default RUN_DIR/report).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn report_dir(dir: &Path, out: Option<&Path>) -> PathBuf {
    out.map_or_else(|| dir.join("report"), Path::to_path_buf)
}

/// `spatial-ee analyze`.
pub fn analyze(args: &AnalyzeArgs) -> anyhow::Result<()> {
    let out = report_dir(&args.dir, args.out.as_deref());
    if !args.dir.join(analysis::sweep::SWEEP_FILE).exists() {
        if args.dir.join(analysis::records::GENERATIONS_FILE).exists() {
            tracing::info!(dir = %args.dir.display(), "a run folder, not a sweep: writing its run report");
            return report(&ReportArgs {
                run_dir: args.dir.clone(),
                out: args.out.clone(),
            });
        }
        return Err(AnalysisError::NotASweepOrRun {
            dir: args.dir.clone(),
        }
        .into());
    }
    let opts = AnalyzeOptions {
        out,
        axis: args.axis.clone(),
        pool: args.pool.clone(),
        diversity: (!args.no_diversity).then(DiversityConfig::default),
        regulation: match (args.target, &args.reference) {
            (Some(target), Some(reference)) => Some(RegulationTest {
                target,
                reference: reference.clone(),
            }),
            _ => None,
        },
    };
    let r = analysis::analyze_sweep(&args.dir, &opts)
        .with_context(|| format!("analyzing the sweep in {}", args.dir.display()))?;
    let [listed, finished, unfinished, unreadable] = r.counts;
    let builds = analysis::provenance::builds_sentence(&r.builds);
    if r.builds.len() > 1 {
        tracing::warn!(
            %builds,
            "the sweep's runs come from {} different builds: compare them with care (the report lists them)",
            r.builds.len()
        );
    } else if !r.builds.is_empty() {
        tracing::info!(%builds, "the runs' build");
    }
    tracing::info!(
        listed,
        finished,
        unfinished,
        unreadable,
        figures = r.figures.len(),
        "sweep analyzed"
    );
    if let Some(p) = &r.pooled {
        for s in &p.phi {
            eprintln!("{}", analysis::pool::pooled_sentence(&p.keys, &p.axis, s));
        }
    }
    for c in &r.regulation {
        eprintln!(
            "regulation test, {}: {} ({} of {} runs pass, {} needed)",
            c.cell,
            if c.passes() { "pass" } else { "fail" },
            c.passing(),
            c.runs.len(),
            c.needed()
        );
    }
    if let Some(axis) = &r.axis {
        for s in &r.phi {
            eprintln!(
                "{}: {}",
                s.label(),
                analysis::phi::critical_sentence(axis, s)
            );
        }
    }
    crate::emit(&r.index.display().to_string())
}

/// `spatial-ee report`.
pub fn report(args: &ReportArgs) -> anyhow::Result<()> {
    let out = report_dir(&args.run_dir, args.out.as_deref());
    let r = analysis::report_run(&args.run_dir, &out, Some(&DiversityConfig::default()))
        .with_context(|| format!("reporting the run in {}", args.run_dir.display()))?;
    tracing::info!(
        figures = r.figures.len(),
        pictures = r.pictures.len(),
        "run report written"
    );
    crate::emit(&r.index.display().to_string())
}
