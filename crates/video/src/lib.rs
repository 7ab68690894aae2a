//! MP4 videos of a recorded mating window (`spatial-ee video`).
//!
//! The window of generation G is simulated again from the run's records
//! (`config.yaml`, `windows/gen_NNNNN.json`, `genomes.jsonl`) or from the
//! same data a bag holds (`spatial-ee replay BAG --video`): the same
//! arena, controllers and movement bias as the run ([`runner::WindowRunner`]
//! with [`runner::LocalControl`]), so the robots walk exactly as they did,
//! which the replay checks against `trajectories.jsonl`. Frames are drawn
//! by MuJoCo's own renderer on an offscreen EGL context (Mesa's llvmpipe on
//! the CPU when there is no GPU; no display needed) from a render copy of
//! the arena model ([`scene`]: robots coloured by lineage or fitness, a
//! label with id and fitness above each, zones on the floor) and encoded by
//! ffmpeg ([`encode`]: H.264 MP4, generation and time overlaid).
//!
//! Every input is checked before anything is simulated ([`Video::prepare`]):
//! the options, the source (the run folder and its layout, or the bag) and
//! the generation, the output path, ffmpeg and the GL context, each failure
//! naming what is missing and how to get it.
//!
//! What it does not do: it never writes into the run folder, and it draws
//! nothing by hand (MuJoCo renders, ffmpeg draws the text).

pub mod encode;
mod render;
pub mod scene;
pub mod source;

use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;

pub use render::{Camera, TopView};
pub use source::{Lineage, Recorded, WindowSource, check_generation};

/// Errors of a video, by what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// The run folder, its records or the options.
    #[error("{0}")]
    Input(String),
    /// The output file.
    #[error("{0}")]
    Output(String),
    /// A tool or library the video needs (ffmpeg, EGL/OpenGL).
    #[error("{0}")]
    Missing(String),
    /// The render model could not be made.
    #[error("render model: {0}")]
    RenderModel(String),
    /// Rendering a frame failed.
    #[error("rendering: {0}")]
    Render(String),
    /// Simulating the window failed.
    #[error("simulating the window: {0}")]
    Simulate(String),
    /// ffmpeg failed.
    #[error("encoding: {0}")]
    Encode(String),
}

/// What the robots' colour tells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ColourBy {
    /// One hue per founder (generation-0 ancestor along first parents).
    Lineage,
    /// Blue (the window's worst fitness) to red (its best).
    Fitness,
}

/// The options of one video (the window shown is the source's).
#[derive(Debug, Clone)]
pub struct VideoOptions {
    /// Seconds of the window shown (from its start; at most the window).
    pub seconds: Option<f64>,
    /// Frames per second.
    pub fps: u32,
    /// Frame size, px (even numbers: H.264's yuv420p needs them).
    pub width: u32,
    /// Frame size, px.
    pub height: u32,
    /// The camera.
    pub camera: Camera,
    /// What the colours tell.
    pub colour: ColourBy,
    /// The MP4 to write.
    pub out: PathBuf,
}

/// What a finished video reports (printed as JSON by the CLI).
#[derive(Debug, Clone, Serialize)]
pub struct VideoReport {
    /// The MP4 written.
    pub out: PathBuf,
    /// Generation shown.
    pub generation: u64,
    /// Robots in the window.
    pub robots: usize,
    /// Frames written.
    pub frames: u64,
    /// Frames per second of the video.
    pub fps: u32,
    /// Frame size, px.
    pub width: u32,
    /// Frame size, px.
    pub height: u32,
    /// Window seconds shown.
    pub seconds: f64,
    /// The camera (`top`, `follow:ID`, `orbit`).
    pub camera: String,
    /// What the colours tell.
    pub colour: ColourBy,
    /// Physics step of each frame (frame k shows the arena after it).
    pub frame_steps: Vec<u64>,
    /// The top camera's projection, when it was used.
    pub top_view: Option<TopView>,
    /// Wall seconds of the whole video (simulation, rendering, encoding).
    pub wall_s: f64,
    /// Wall seconds spent in MuJoCo's renderer and reading the pixels.
    pub render_s: f64,
    /// Frames per second overall (`frames / wall_s`).
    pub frames_per_s: f64,
    /// Frames per second of the rendering alone.
    pub render_frames_per_s: f64,
    /// Largest distance between the replayed and the recorded trajectory
    /// points of the shown seconds, m (0: the replay is exact); `None`
    /// when the run recorded no trajectories.
    pub replay_max_error_m: Option<f64>,
}

/// A video whose every input was checked.
pub struct Video {
    options: VideoOptions,
    source: WindowSource,
    seconds: f64,
    renderer: render::FrameRenderer,
}

/// Frame sizes accepted, px.
pub const MAX_SIDE: u32 = 4096;

impl Video {
    /// Check everything before any long work: the options, then the
    /// window `load` reads (a run folder's or a bag's, with its checks),
    /// the output, ffmpeg, the GL context (a renderer is made).
    pub fn prepare(
        options: VideoOptions,
        load: impl FnOnce() -> Result<WindowSource, VideoError>,
    ) -> Result<Self, VideoError> {
        let (w, h) = (options.width, options.height);
        if w < 16 || h < 16 || w > MAX_SIDE || h > MAX_SIDE || w % 2 != 0 || h % 2 != 0 {
            return Err(VideoError::Input(format!(
                "--size {w}x{h}: width and height must be even numbers from 16 to {MAX_SIDE} (H.264's yuv420p halves them)"
            )));
        }
        if options.fps == 0 || options.fps > 240 {
            return Err(VideoError::Input(format!(
                "--fps {}: frames per second must be 1 to 240",
                options.fps
            )));
        }
        if let Some(s) = options.seconds
            && !(s.is_finite() && s > 0.0)
        {
            return Err(VideoError::Input(format!(
                "--seconds {s}: must be a positive number of seconds"
            )));
        }
        let source = load()?;
        let generation = source.start.generation;
        let window_s = source.config.window.duration_s;
        let seconds = options.seconds.unwrap_or(window_s).min(window_s);
        if options.seconds.is_some_and(|s| s > window_s) {
            tracing::info!(
                asked = options.seconds,
                window_s,
                "the window is shorter than --seconds; showing all of it"
            );
        }
        if source.start.robots.len() > config::MAX_ROBOTS {
            return Err(VideoError::Input(format!(
                "generation {generation}'s window had {} robots, more than one arena holds ({}): the run was exploding and that window was not simulated",
                source.start.robots.len(),
                config::MAX_ROBOTS
            )));
        }
        if let Camera::Follow(id) = options.camera
            && !source.robots.iter().any(|r| r.id == id)
        {
            let ids: Vec<String> = source.robots.iter().map(|r| r.id.to_string()).collect();
            return Err(VideoError::Input(format!(
                "--camera follow:{id}: robot {id} is not in generation {generation}'s window; its robots are {}",
                ids.join(", ")
            )));
        }
        encode::check_output(&options.out)?;
        encode::check_ffmpeg()?;
        let renderer = render::FrameRenderer::new(&source, &options)?;
        Ok(Self {
            options,
            source,
            seconds,
            renderer,
        })
    }

    /// Simulate the window and write the video.
    pub fn make(mut self) -> Result<VideoReport, VideoError> {
        let t0 = Instant::now();
        let o = &self.options;
        let generation = self.source.start.generation;
        let frames = (self.seconds * f64::from(o.fps)).round().max(1.0) as u64;
        let steps_per_s = 1.0 / arena::TIMESTEP;
        // Frame k shows the arena after physics step round(k / fps / dt)
        // (at least 1: the first frame is one step in).
        let frame_steps: Vec<u64> = (0..frames)
            .map(|k| ((k as f64 * steps_per_s / f64::from(o.fps)).round() as u64).max(1))
            .collect();
        let mut config = self.source.config.clone();
        // The shown seconds only: every step before is the same as in the
        // full window (nothing in a step depends on the window's length).
        config.window.duration_s = (*frame_steps.last().unwrap_or(&1) as f64 + 1.0) / steps_per_s;
        let title = format!(
            "generation {generation}   {} robots   colour: {}",
            self.source.robots.len(),
            match o.colour {
                ColourBy::Lineage => "lineage",
                ColourBy::Fitness => "fitness (blue worst, red best)",
            }
        );
        let mut runner =
            runner::WindowRunner::new(&config).map_err(|e| VideoError::Simulate(e.to_string()))?;
        let substrate = config
            .substrate
            .validate()
            .map_err(|e| VideoError::Input(format!("the run's substrate: {e}")))?;
        // Open-loop slots run their gait again; a window with external
        // slots (driven by some ROS 2 node) cannot be simulated again.
        let mut control = runner::LocalControl::new(substrate, &config.slots).map_err(|e| {
            VideoError::Input(format!("this run's window cannot be simulated again: {e}"))
        })?;
        let mut encoder = encode::Encoder::start(&o.out, o.width, o.height, o.fps, &title)?;
        let robots: Vec<evolution::WindowRobot<'_>> = self
            .source
            .start
            .robots
            .iter()
            .zip(&self.source.robots)
            .map(|(r, s)| evolution::WindowRobot {
                id: r.id,
                genome: &s.genome,
                position: r.position,
                yaw: r.yaw,
                zone: r.zone,
            })
            .collect();
        let spec = evolution::WindowSpec {
            generation: u32::try_from(generation).unwrap_or(u32::MAX),
            robots,
            zones: &self.source.start.zones,
        };
        let mut next = 0usize;
        let mut failed: Option<VideoError> = None;
        let mut render_s = 0.0;
        let renderer = &mut self.renderer;
        let fps = f64::from(o.fps);
        let outcome = runner
            .run(&spec, &mut control, &mut |step, arena| {
                if failed.is_some() || next >= frame_steps.len() || step != frame_steps[next] {
                    return;
                }
                let t = Instant::now();
                let frame = renderer.frame(arena, next as f64 / fps);
                render_s += t.elapsed().as_secs_f64();
                if let Err(e) = frame.and_then(|rgb| encoder.push(rgb)) {
                    failed = Some(e);
                }
                next += 1;
            })
            .map_err(|e| VideoError::Simulate(e.to_string()))?;
        if let Some(e) = failed {
            return Err(e);
        }
        let written = encoder.frames;
        let out = encoder.finish()?;
        let replay_max_error_m = replay_error(&self.source, &outcome.trajectories)?;
        if let Some(err) = replay_max_error_m
            && err > 1e-9
        {
            tracing::warn!(
                max_error_m = err,
                "the replayed window differs from the recorded trajectories"
            );
        }
        let wall_s = t0.elapsed().as_secs_f64();
        Ok(VideoReport {
            out,
            generation,
            robots: self.source.robots.len(),
            frames: written,
            fps: o.fps,
            width: o.width,
            height: o.height,
            seconds: self.seconds,
            camera: o.camera.to_string(),
            colour: o.colour,
            frame_steps,
            top_view: self.renderer.top_view(),
            wall_s,
            render_s,
            frames_per_s: written as f64 / wall_s,
            render_frames_per_s: written as f64 / render_s.max(1e-9),
            replay_max_error_m,
        })
    }
}

/// The recorded trajectories of the window, compared with the replay's
/// (the replay's points are a prefix of the recorded ones).
fn replay_error(
    source: &WindowSource,
    replayed: &[Vec<[f64; 2]>],
) -> Result<Option<f64>, VideoError> {
    let read;
    let lines = match &source.recorded {
        Recorded::Nothing => return Ok(None),
        Recorded::Lines(lines) => lines,
        Recorded::RunDir(dir) => {
            read = record::read_trajectories(dir).map_err(|e| VideoError::Input(format!("{e}")))?;
            &read
        }
    };
    let torus = world::Torus::new(source.config.world.width, source.config.world.height)
        .map_err(|e| VideoError::Input(e.to_string()))?;
    let mut worst: Option<f64> = None;
    for (robot, points) in source.robots.iter().zip(replayed) {
        let Some(line) = lines
            .iter()
            .find(|l| l.generation == source.start.generation && l.id == robot.id)
        else {
            continue;
        };
        for (a, b) in points.iter().zip(&line.points) {
            let d = torus.distance(*a, *b);
            worst = Some(worst.map_or(d, |w: f64| w.max(d)));
        }
    }
    Ok(worst)
}

/// Parse `WxH`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}`: expected WIDTHxHEIGHT, e.g. 1280x720"))?;
    let n = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("`{s}`: expected WIDTHxHEIGHT, e.g. 1280x720"))
    };
    Ok((n(w)?, n(h)?))
}

impl std::str::FromStr for Camera {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "top" => Ok(Self::Top),
            "orbit" => Ok(Self::Orbit),
            _ => match s.strip_prefix("follow:") {
                Some(id) => id.parse().map(Self::Follow).map_err(|_| {
                    format!("`{s}`: follow:ID takes a robot id (a number), e.g. follow:12")
                }),
                None => Err(format!("`{s}`: the camera is top, follow:ID or orbit")),
            },
        }
    }
}

impl std::fmt::Display for Camera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Top => write!(f, "top"),
            Self::Orbit => write!(f, "orbit"),
            Self::Follow(id) => write!(f, "follow:{id}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cameras_and_sizes_parse() {
        assert_eq!("top".parse::<Camera>(), Ok(Camera::Top));
        assert_eq!("follow:12".parse::<Camera>(), Ok(Camera::Follow(12)));
        assert!("follow:x".parse::<Camera>().is_err());
        assert!("side".parse::<Camera>().is_err());
        assert_eq!(parse_size("1280x720"), Ok((1280, 720)));
        assert!(parse_size("1280").is_err());
        assert_eq!(Camera::Follow(3).to_string(), "follow:3");
    }
}
