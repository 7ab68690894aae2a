//! The records of one evolution run, written to an output directory.
//!
//! A run directory holds:
//!
//! | file | written |
//! |---|---|
//! | `config.yaml` | at [`RunRecorder::create`], verbatim: the runner puts the run's provenance header ([`Provenance`]) first, and rewrites it, atomically, when a session resumes or ends |
//! | `generations.csv` | a header, then one row per finished generation ([`GenerationRow`], [`GENERATIONS_HEADER`]) |
//! | `genomes.jsonl`, `matings.jsonl`, `trajectories.jsonl`, `events.jsonl` | one JSON value per line ([`Stream`]) |
//! | `checkpoint.json` | atomically, any serializable state plus the byte length of every record file ([`FileOffsets`]) |
//! | `summary.json` | atomically, at the end ([`Summary`], with the run's [`Provenance`]) |
//! | `pictures/gen_00012.svg` | a top-down picture of the arena per generation ([`render_arena_svg`], [`write_picture`]) |
//! | `windows/gen_00012.json` | atomically, before the generation's CSV row: the start of its mating window ([`WindowStart`], [`write_window`]), what replaying the window needs besides the config and genomes |
//!
//! Durability: a generation's CSV row is its commit marker. Before the row
//! is written every stream is flushed and synced, and the row itself is
//! synced, so after a crash any generation present in the CSV has all its
//! other records on disk. A checkpoint records file lengths, and
//! [`RunRecorder::resume`] truncates every file back to them, so a resumed
//! run produces the same bytes as one that was never interrupted.
//!
//! Readers for the analysis tools and tests: [`read_generations`],
//! [`read_jsonl`], [`read_checkpoint`], [`read_summary`]. They ignore an
//! unterminated final line (a torn write of a killed run).
//!
//! What this crate does not do: it computes no statistics (the evolution
//! engine fills [`GenerationRow`]), decides nothing about the run, knows
//! nothing about MuJoCo or DDS, and parses no config (the YAML is stored
//! as the string it is given). The recorder node and the in-process runner
//! both call it directly.

mod checkpoint;
mod error;
mod fault;
mod generations;
mod jsonl;
mod provenance;
mod recorder;
mod summary;
mod svg;
#[cfg(test)]
mod testdir;
mod window;

pub use checkpoint::{
    CHECKPOINT_CORRUPT_FILE, CHECKPOINT_FILE, CHECKPOINT_PREV_FILE, decode_checkpoint,
    read_checkpoint,
};
pub use error::RecordError;
pub use fault::ABORT_AFTER_WRITE_ENV;
pub use generations::{GENERATIONS_HEADER, GenerationRow, read_generations};
pub use jsonl::read_jsonl;
pub use provenance::{
    Action, BuildInfo, ConfigWithHeader, Driver, HEADER_MARKER, Origin, Process, Provenance,
    Session, dirty_flag, host_name, now_rfc3339, split_header,
};
pub use recorder::{CONFIG_FILE, FileOffsets, GENERATIONS_FILE, RunRecorder, Stream};
pub use summary::{Outcome, SUMMARY_FILE, Summary, read_summary};
pub use svg::{
    ArenaScene, PICTURES_DIR, PX_PER_METRE, RobotTrace, SceneLook, ZoneMark, hue_rgb, picture_path,
    render_arena_svg, render_arena_svg_with, write_picture,
};
pub use window::{
    TrajectoryLine, WINDOWS_DIR, WindowRobotStart, WindowStart, read_trajectories, read_window,
    recorded_windows, window_path, write_window,
};
