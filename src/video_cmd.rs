//! `spatial-ee video` and `spatial-ee replay BAG --video`: an MP4 of one
//! generation's mating window, simulated again from the run's records or
//! from the same data in a bag, and rendered offscreen by MuJoCo (the
//! `video` crate).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use video::VideoError;

/// How the video looks: the options `video` and `replay --video` share.
#[derive(Debug, Clone, Default, Args)]
pub struct VideoLook {
    /// Seconds of the window shown, from its start (default: all of it).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Frames per second (default 30).
    #[arg(long)]
    pub fps: Option<u32>,
    /// Frame size WIDTHxHEIGHT, px, even numbers (default 1280x720).
    #[arg(long, value_parser = video::parse_size)]
    pub size: Option<(u32, u32)>,
    /// `top` (the whole periodic box from above, to scale; the default),
    /// `follow:ID` (behind one robot) or `orbit` (around the arena).
    #[arg(long)]
    pub camera: Option<video::Camera>,
    /// What the robots' colour tells: `lineage` (a hue per founder; the
    /// default) or `fitness` (blue worst to red best of the window).
    #[arg(long, value_parser = parse_colour)]
    pub colour: Option<video::ColourBy>,
}

impl VideoLook {
    /// Whether any option was given.
    pub fn any(&self) -> bool {
        self.seconds.is_some()
            || self.fps.is_some()
            || self.size.is_some()
            || self.camera.is_some()
            || self.colour.is_some()
    }

    fn options(&self, out: &Path) -> video::VideoOptions {
        let (width, height) = self.size.unwrap_or((1280, 720));
        video::VideoOptions {
            seconds: self.seconds,
            fps: self.fps.unwrap_or(30),
            width,
            height,
            camera: self.camera.unwrap_or(video::Camera::Top),
            colour: self.colour.unwrap_or(video::ColourBy::Lineage),
            out: out.to_path_buf(),
        }
    }
}

/// Arguments of `spatial-ee video`.
#[derive(Debug, Args)]
pub struct VideoArgs {
    /// The run folder (what `spatial-ee run` or `ecosystem.sh` wrote).
    pub run_dir: PathBuf,
    /// The generation whose mating window is shown (1 or later).
    #[arg(long)]
    pub generation: u64,
    #[command(flatten)]
    pub look: VideoLook,
    /// The MP4 to write.
    pub out: PathBuf,
}

fn parse_colour(s: &str) -> Result<video::ColourBy, String> {
    match s {
        "lineage" => Ok(video::ColourBy::Lineage),
        "fitness" => Ok(video::ColourBy::Fitness),
        _ => Err(format!("`{s}`: the colour is lineage or fitness")),
    }
}

/// Make the video of a run folder's window; print its report as JSON.
pub fn run(args: &VideoArgs) -> Result<()> {
    make(args.look.options(&args.out), || {
        video::WindowSource::load(&args.run_dir, args.generation)
    })
}

/// Make the video of a bag's window (`generation`: default the last the
/// bag holds); print its report as JSON.
pub fn from_bag(bag: &Path, generation: Option<u64>, look: &VideoLook, out: &Path) -> Result<()> {
    make(look.options(out), || bag_source(bag, generation))
}

fn make(
    options: video::VideoOptions,
    load: impl FnOnce() -> Result<video::WindowSource, VideoError>,
) -> Result<()> {
    let report = video::Video::prepare(options, load)?.make()?;
    tracing::info!(
        out = %report.out.display(),
        frames = report.frames,
        robots = report.robots,
        frames_per_s = report.frames_per_s,
        render_frames_per_s = report.render_frames_per_s,
        "video written"
    );
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

/// The window of `generation` from the bag in `dir`, as a run folder's
/// would be read.
fn bag_source(dir: &Path, generation: Option<u64>) -> Result<video::WindowSource, VideoError> {
    let input = |e: anyhow::Error| VideoError::Input(format!("{e:#}"));
    let mut read = bag_recorder::windows::read_windows(dir).map_err(input)?;
    let held: Vec<u64> = read.windows.keys().copied().collect();
    let generation = match generation {
        Some(g) => g,
        None => *held.last().ok_or_else(|| {
            VideoError::Input(format!(
                "the bag {} holds no finished mating window (its recording ended before the first window did)",
                dir.display()
            ))
        })?,
    };
    video::check_generation(dir, &held, generation)?;
    let window = read
        .windows
        .remove(&generation)
        .ok_or_else(|| VideoError::Input(format!("generation {generation} is not in the bag")))?;
    let origin = format!(
        "{} ({})",
        dir.display(),
        msgs::topics::run_config().ros_name()
    );
    let config = config::from_yaml(&origin, &read.config_yaml, &[])
        .map_err(|e| VideoError::Input(format!("the bag's run config: {e}")))?;
    let genomes = window
        .genomes
        .iter()
        .zip(&window.start.robots)
        .map(|(json, r)| {
            neat::Genome::from_json(json).map_err(|e| {
                VideoError::Input(format!(
                    "{}: the genome of robot {} in generation {generation}'s roster: {e}",
                    dir.display(),
                    r.id
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let lineage: BTreeMap<u64, video::Lineage> = read
        .lineage
        .iter()
        .map(|(&id, l)| {
            (
                id,
                video::Lineage {
                    parents: l.parents,
                    fitness: l.fitness,
                },
            )
        })
        .collect();
    video::WindowSource::new(
        dir,
        config,
        window.start,
        genomes,
        &lineage,
        video::Recorded::Lines(window.trajectories),
    )
}
