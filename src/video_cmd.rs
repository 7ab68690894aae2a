//! `spatial-ee video`: an MP4 of one generation's mating window, simulated
//! again from the run's records and rendered offscreen by MuJoCo (the
//! `video` crate).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

/// Arguments of `spatial-ee video`.
#[derive(Debug, Args)]
pub struct VideoArgs {
    /// The run folder (what `spatial-ee run` or `ecosystem.sh` wrote).
    pub run_dir: PathBuf,
    /// The generation whose mating window is shown (1 or later).
    #[arg(long)]
    pub generation: u64,
    /// Seconds of the window shown, from its start (default: all of it).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Frames per second.
    #[arg(long, default_value_t = 30)]
    pub fps: u32,
    /// Frame size WIDTHxHEIGHT, px (even numbers).
    #[arg(long, default_value = "1280x720", value_parser = video::parse_size)]
    pub size: (u32, u32),
    /// `top` (the whole periodic box from above, to scale), `follow:ID`
    /// (behind one robot) or `orbit` (around the arena).
    #[arg(long, default_value = "top")]
    pub camera: video::Camera,
    /// What the robots' colour tells: `lineage` (a hue per founder) or
    /// `fitness` (blue worst to red best of the window).
    #[arg(long, default_value = "lineage", value_parser = parse_colour)]
    pub colour: video::ColourBy,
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

/// Make the video; print its report as JSON on stdout.
pub fn run(args: &VideoArgs) -> Result<()> {
    let video = video::Video::prepare(video::VideoOptions {
        run_dir: args.run_dir.clone(),
        generation: args.generation,
        seconds: args.seconds,
        fps: args.fps,
        width: args.size.0,
        height: args.size.1,
        camera: args.camera,
        colour: args.colour,
        out: args.out.clone(),
    })?;
    let report = video.make()?;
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
