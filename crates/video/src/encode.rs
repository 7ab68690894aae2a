//! MP4 encoding with ffmpeg (Debian's package, which
//! `launch_scripts/setup.sh` installs): raw RGB frames on its stdin, H.264
//! (yuv420p, what every player decodes) out, the text overlay drawn by its
//! `drawtext` filter. The file is written as `OUT.partial` and renamed at
//! the end, so a failed or interrupted video never leaves a cut `OUT`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use crate::VideoError;

/// The overlay font: Debian's fonts-dejavu-core (installed with ffmpeg);
/// without it ffmpeg asks fontconfig for its default.
const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// The ffmpeg program (`SPATIAL_EE_FFMPEG` overrides it, for tests of the
/// missing-ffmpeg error).
pub fn ffmpeg_program() -> String {
    std::env::var("SPATIAL_EE_FFMPEG").unwrap_or_else(|_| "ffmpeg".into())
}

/// Fails when ffmpeg cannot be run, saying how to get it.
pub fn check_ffmpeg() -> Result<(), VideoError> {
    let program = ffmpeg_program();
    match Command::new(&program)
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
    {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(VideoError::Missing(format!(
            "`{program} -version` failed ({s}); reinstall ffmpeg: `bash launch_scripts/setup.sh` installs Debian's ffmpeg"
        ))),
        Err(e) => Err(VideoError::Missing(format!(
            "ffmpeg (`{program}`) cannot be run ({e}): it encodes the MP4; `bash launch_scripts/setup.sh` installs Debian's ffmpeg (or `apt-get install ffmpeg`)"
        ))),
    }
}

/// Where the video is written until it is complete.
pub fn partial_path(out: &Path) -> PathBuf {
    with_suffix(out, ".partial")
}

fn with_suffix(out: &Path, suffix: &str) -> PathBuf {
    let mut name = out.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    out.with_file_name(name)
}

/// Fails unless `out` can be written: its folder exists and takes a file.
pub fn check_output(out: &Path) -> Result<(), VideoError> {
    if out.is_dir() {
        return Err(VideoError::Output(format!(
            "{} is a folder; give the video's file name (OUT.mp4)",
            out.display()
        )));
    }
    let partial = partial_path(out);
    std::fs::File::create(&partial)
        .and_then(|_| std::fs::remove_file(&partial))
        .map_err(|e| {
            VideoError::Output(format!(
                "cannot write {} ({e}); choose a writable place (its folder must exist)",
                out.display()
            ))
        })
}

/// The overlay text file: in the temp folder under a name of plain
/// characters, so it needs no escaping inside the filter graph.
fn overlay_text_path() -> PathBuf {
    use std::sync::atomic::{AtomicU32, Ordering};
    static N: AtomicU32 = AtomicU32::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir();
    let dir = if dir
        .display()
        .to_string()
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "/_-.".contains(c))
    {
        dir
    } else {
        PathBuf::from("/tmp")
    };
    dir.join(format!("spatial-ee-overlay-{}-{n}.txt", std::process::id()))
}

/// A running ffmpeg taking frames.
pub struct Encoder {
    child: Child,
    stdin: Option<ChildStdin>,
    out: PathBuf,
    partial: PathBuf,
    text_path: PathBuf,
    frame_bytes: usize,
    /// Frames written.
    pub frames: u64,
}

impl Encoder {
    /// Start ffmpeg for `width` x `height` frames at `fps`, with `title`
    /// (top left) and the window time `t = ... s` after it.
    pub fn start(
        out: &Path,
        width: u32,
        height: u32,
        fps: u32,
        title: &str,
    ) -> Result<Self, VideoError> {
        let partial = partial_path(out);
        let font = if Path::new(FONT).is_file() {
            format!("fontfile={FONT}:")
        } else {
            String::new()
        };
        let size = (height / 28).max(10);
        // The text goes in a file (no filter-graph escaping to get wrong);
        // drawtext expands the window time, one decimal, in every frame.
        let text_path = overlay_text_path();
        let text = format!("{title}   t = %{{eif:trunc(t):d}}.%{{eif:mod(trunc(t*10),10):d}} s");
        std::fs::write(&text_path, text)
            .map_err(|e| VideoError::Output(format!("{}: {e}", text_path.display())))?;
        let filter = format!(
            "drawtext={font}textfile={}:x={size}:y={size}:fontsize={size}:fontcolor=white:box=1:boxcolor=black@0.55:boxborderw={}",
            text_path.display(),
            size / 3
        );
        let mut child = Command::new(ffmpeg_program())
            .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24"])
            .args(["-s", &format!("{width}x{height}")])
            .args(["-r", &fps.to_string()])
            .args(["-i", "pipe:0"])
            .args(["-vf", &filter])
            .args(["-c:v", "libx264", "-preset", "veryfast", "-crf", "18"])
            .args([
                "-pix_fmt",
                "yuv420p",
                "-movflags",
                "+faststart",
                "-f",
                "mp4",
            ])
            // `file:`: a name with a colon is not taken for a protocol.
            .arg({
                let mut target = std::ffi::OsString::from("file:");
                target.push(partial.as_os_str());
                target
            })
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                VideoError::Missing(format!(
                    "ffmpeg cannot be started ({e}); `bash launch_scripts/setup.sh` installs it"
                ))
            })?;
        let stdin = child.stdin.take();
        Ok(Self {
            child,
            stdin,
            out: out.to_path_buf(),
            partial,
            text_path,
            frame_bytes: width as usize * height as usize * 3,
            frames: 0,
        })
    }

    /// Append one RGB frame (rows top to bottom).
    pub fn push(&mut self, rgb: &[u8]) -> Result<(), VideoError> {
        if rgb.len() != self.frame_bytes {
            return Err(VideoError::Render(format!(
                "a frame of {} bytes, {} expected",
                rgb.len(),
                self.frame_bytes
            )));
        }
        let Some(stdin) = self.stdin.as_mut() else {
            return Err(VideoError::Encode("ffmpeg's input is closed".into()));
        };
        if let Err(e) = stdin.write_all(rgb) {
            self.stdin = None;
            let detail = self.wait_failure();
            return Err(VideoError::Encode(format!(
                "ffmpeg stopped ({e}): {detail}"
            )));
        }
        self.frames += 1;
        Ok(())
    }

    fn wait_failure(&mut self) -> String {
        match self.child.wait_with_output_ref() {
            Ok((status, stderr)) => format!("{status}: {}", stderr.trim()),
            Err(e) => e.to_string(),
        }
    }

    /// Close the input, wait for ffmpeg and move the file into place.
    pub fn finish(mut self) -> Result<PathBuf, VideoError> {
        self.stdin = None;
        let waited = self
            .child
            .wait_with_output_ref()
            .map_err(|e| VideoError::Encode(format!("waiting for ffmpeg: {e}")));
        let _ = std::fs::remove_file(&self.text_path);
        let (status, stderr) = waited?;
        if !status.success() {
            let _ = std::fs::remove_file(&self.partial);
            return Err(VideoError::Encode(format!(
                "ffmpeg failed ({status}): {}",
                stderr.trim()
            )));
        }
        std::fs::rename(&self.partial, &self.out).map_err(|e| {
            VideoError::Output(format!(
                "moving {} to {}: {e}",
                self.partial.display(),
                self.out.display()
            ))
        })?;
        Ok(self.out.clone())
    }
}

impl Drop for Encoder {
    fn drop(&mut self) {
        // Not finished (an error on the way): stop ffmpeg, drop the part.
        if self.stdin.is_some() || self.child.try_wait().ok().flatten().is_none() {
            self.stdin = None;
            let _ = self.child.kill();
            let _ = self.child.wait();
            let _ = std::fs::remove_file(&self.partial);
        }
        let _ = std::fs::remove_file(&self.text_path);
    }
}

/// `Child::wait_with_output` without giving the child away.
trait WaitRef {
    fn wait_with_output_ref(&mut self) -> std::io::Result<(std::process::ExitStatus, String)>;
}

impl WaitRef for Child {
    fn wait_with_output_ref(&mut self) -> std::io::Result<(std::process::ExitStatus, String)> {
        let mut stderr = String::new();
        if let Some(mut e) = self.stderr.take() {
            use std::io::Read;
            let _ = e.read_to_string(&mut stderr);
        }
        Ok((self.wait()?, stderr))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_overlay_file_name_needs_no_escaping() {
        let p = overlay_text_path().display().to_string();
        assert!(
            p.chars()
                .all(|c| c.is_ascii_alphanumeric() || "/_-.".contains(c)),
            "{p}"
        );
    }

    #[test]
    fn the_partial_file_sits_beside_the_output() {
        assert_eq!(
            partial_path(Path::new("/x/y.mp4")),
            PathBuf::from("/x/y.mp4.partial")
        );
    }
}
