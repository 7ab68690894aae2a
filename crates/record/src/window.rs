//! The start of every mating window (`windows/gen_00012.json`): who was in
//! the arena, where and facing which way, and the zones. With the run's
//! `config.yaml` and the genomes of `genomes.jsonl` this is all a window
//! needs to be simulated again exactly (the window is deterministic), which
//! `spatial-ee video` does to render one.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::RecordError;

/// The folder of the window starts inside a run directory.
pub const WINDOWS_DIR: &str = "windows";

/// One robot at the start of a window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowRobotStart {
    /// Individual id (its genome is the `genomes.jsonl` line of that id).
    pub id: u64,
    /// Torso (x, y) at the start, m.
    pub position: [f64; 2],
    /// Start yaw, rad.
    pub yaw: f64,
    /// Its assigned zone index, if any.
    pub zone: Option<usize>,
}

/// The start of one generation's mating window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowStart {
    /// Generation of the window.
    pub generation: u64,
    /// Zone centres during the window, m.
    pub zones: Vec<[f64; 2]>,
    /// Every robot of the window, in arena slot order.
    pub robots: Vec<WindowRobotStart>,
}

/// One line of `trajectories.jsonl`: a robot's path in one window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryLine {
    /// Generation of the window.
    pub generation: u64,
    /// Individual id.
    pub id: u64,
    /// (x, y) every `window.trajectory_interval_s` from the window's start, m.
    pub points: Vec<[f64; 2]>,
}

/// Every line of the run's `trajectories.jsonl` (a torn last line ignored).
pub fn read_trajectories(dir: impl AsRef<Path>) -> Result<Vec<TrajectoryLine>, RecordError> {
    crate::read_jsonl(dir.as_ref().join(crate::Stream::Trajectories.file_name()))
}

/// Where generation `generation`'s window start is stored in `dir`.
pub fn window_path(dir: impl AsRef<Path>, generation: u64) -> PathBuf {
    dir.as_ref()
        .join(WINDOWS_DIR)
        .join(window_file_name(generation))
}

fn window_file_name(generation: u64) -> String {
    format!("gen_{generation:05}.json")
}

/// Writes `start` atomically into `dir/windows/` (creating the folder):
/// after a crash the file is whole or absent.
pub fn write_window(dir: impl AsRef<Path>, start: &WindowStart) -> Result<(), RecordError> {
    let windows = dir.as_ref().join(WINDOWS_DIR);
    std::fs::create_dir_all(&windows).map_err(RecordError::io(&windows))?;
    let name = window_file_name(start.generation);
    let mut bytes = serde_json::to_vec(start).map_err(RecordError::json(windows.join(&name)))?;
    bytes.push(b'\n');
    crate::recorder::write_atomic(&windows, &name, &bytes)?;
    crate::fault::wrote(WINDOWS_DIR);
    Ok(())
}

/// The window start of `generation` in the run directory `dir`.
pub fn read_window(dir: impl AsRef<Path>, generation: u64) -> Result<WindowStart, RecordError> {
    let path = window_path(dir, generation);
    let bytes = std::fs::read(&path).map_err(RecordError::io(&path))?;
    serde_json::from_slice(&bytes).map_err(RecordError::json(&path))
}

/// The generations whose window starts `dir` holds, ascending (empty when
/// the folder is missing: a run recorded before windows were).
pub fn recorded_windows(dir: impl AsRef<Path>) -> Vec<u64> {
    let Ok(entries) = std::fs::read_dir(dir.as_ref().join(WINDOWS_DIR)) else {
        return Vec::new();
    };
    let mut gens: Vec<u64> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            name.strip_prefix("gen_")?
                .strip_suffix(".json")?
                .parse()
                .ok()
        })
        .collect();
    gens.sort_unstable();
    gens
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdir::TestDir;

    #[test]
    fn a_window_start_round_trips_exactly() {
        let dir = TestDir::new("window");
        let start = WindowStart {
            generation: 12,
            zones: vec![[1.0, 2.5]],
            robots: vec![WindowRobotStart {
                id: 7,
                position: [0.1 + 0.2, 24.999_999_999_999_996],
                yaw: -std::f64::consts::PI / 3.0,
                zone: Some(0),
            }],
        };
        write_window(dir.path(), &start).unwrap();
        assert_eq!(read_window(dir.path(), 12).unwrap(), start);
        assert_eq!(recorded_windows(dir.path()), vec![12]);
        assert!(read_window(dir.path(), 3).is_err());
    }
}
