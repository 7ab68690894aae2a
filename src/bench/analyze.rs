//! `spatial-ee-bench analyze`: the cost of `spatial-ee analyze` on a
//! synthetic sweep (by default the paper's event-zone grid: 720 runs of 100
//! generations, with genomes), with and without genotype diversity.

use std::path::{Path, PathBuf};
use std::time::Instant;

use analysis::{AnalyzeOptions, DiversityConfig};

/// Options of `spatial-ee-bench analyze`.
#[derive(Debug, clap::Args)]
pub struct BenchAnalyzeArgs {
    /// Where the synthetic sweep is written (default: a new temp folder,
    /// removed afterwards).
    #[arg(long)]
    dir: Option<PathBuf>,
    /// Seeds per cell (15 cells; 48 gives 720 runs).
    #[arg(long, default_value_t = 48)]
    seeds: usize,
    /// Generations per run.
    #[arg(long, default_value_t = 100)]
    generations: u64,
}

/// `spatial-ee-bench analyze`: writes a synthetic sweep, times `analyze`
/// on it (with and without diversity), prints one JSON object.
pub fn run(args: &BenchAnalyzeArgs) -> anyhow::Result<()> {
    let spec = analysis::synthetic::SyntheticSweep {
        seeds: args.seeds,
        generations: args.generations,
        ..analysis::synthetic::SyntheticSweep::paper_sized()
    };
    let (dir, temp) = match &args.dir {
        Some(d) => (d.clone(), false),
        None => (
            std::env::temp_dir().join(format!("spatial-ee-bench-analyze-{}", std::process::id())),
            true,
        ),
    };
    let t = Instant::now();
    analysis::synthetic::write_synthetic_sweep(&dir, &spec)?;
    let write_s = t.elapsed().as_secs_f64();
    let bytes = dir_size(&dir);
    let t = Instant::now();
    let full = analysis::analyze_sweep(
        &dir,
        &AnalyzeOptions {
            out: dir.join("report"),
            axis: None,
            pool: Vec::new(),
            diversity: Some(DiversityConfig::default()),
            regulation: None,
        },
    )?;
    let analyze_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    analysis::analyze_sweep(
        &dir,
        &AnalyzeOptions {
            out: dir.join("report-nodiv"),
            axis: None,
            pool: Vec::new(),
            diversity: None,
            regulation: None,
        },
    )?;
    let analyze_no_diversity_s = t.elapsed().as_secs_f64();
    let html_bytes = std::fs::metadata(&full.index).map(|m| m.len()).unwrap_or(0);
    if temp {
        let _ = std::fs::remove_dir_all(&dir);
    }
    let out = serde_json::json!({
        "runs": spec.runs(),
        "generations": spec.generations,
        "population": spec.population,
        "threads": std::thread::available_parallelism().map_or(1, usize::from),
        "sweep_bytes": bytes,
        "write_synthetic_s": write_s,
        "analyze_s": analyze_s,
        "analyze_no_diversity_s": analyze_no_diversity_s,
        "figures": full.figures.len(),
        "index_html_bytes": html_bytes,
    });
    crate::emit(&out.to_string())
}

fn dir_size(dir: &Path) -> u64 {
    let mut total = 0;
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            match e.metadata() {
                Ok(m) if m.is_dir() => stack.push(e.path()),
                Ok(m) => total += m.len(),
                Err(_) => {}
            }
        }
    }
    total
}
