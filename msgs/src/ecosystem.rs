//! The `spatial_ee_msgs` types (msgs/msg/*.msg), field for field.

use serde::{Deserialize, Serialize};

/// spatial_ee_msgs/Roster.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Roster {
    /// Generation of the window.
    pub generation: u32,
    /// Window sequence number within the run.
    pub window_seq: u64,
    /// Window length, s.
    pub duration_s: f64,
    /// Individual id per slot.
    pub ids: Vec<u64>,
    /// Genome JSON per slot.
    pub genomes: Vec<String>,
    /// Start x per slot, m.
    pub x: Vec<f64>,
    /// Start y per slot, m.
    pub y: Vec<f64>,
    /// Start yaw per slot, rad.
    pub yaw: Vec<f64>,
    /// Assigned zone per slot (-1: none).
    pub zone: Vec<i32>,
    /// Zone centres x, m.
    pub zones_x: Vec<f64>,
    /// Zone centres y, m.
    pub zones_y: Vec<f64>,
}

/// The longest genome JSON a node parses (bytes): a genome of the
/// project's runs is a few KiB (about 1.7 KiB after 40 generations), so
/// this bounds the parsing work of a roster or an evaluation request
/// without coming near a real one.
pub const MAX_GENOME_BYTES: usize = 256 * 1024;

/// The first genome of `genomes` longer than [`MAX_GENOME_BYTES`], as
/// `(index, bytes)`.
pub fn oversized_genome(genomes: &[String]) -> Option<(usize, usize)> {
    genomes
        .iter()
        .enumerate()
        .find(|(_, g)| g.len() > MAX_GENOME_BYTES)
        .map(|(k, g)| (k, g.len()))
}

impl Roster {
    /// Whether every per-slot array has one entry per id, the zone arrays
    /// agree and no genome is longer than [`MAX_GENOME_BYTES`]: a malformed
    /// roster is dropped, not half used.
    pub fn check(&self) -> Result<(), String> {
        let n = self.ids.len();
        for (name, len) in [
            ("genomes", self.genomes.len()),
            ("x", self.x.len()),
            ("y", self.y.len()),
            ("yaw", self.yaw.len()),
            ("zone", self.zone.len()),
        ] {
            if len != n {
                return Err(format!(
                    "roster {}: {name} has {len} entries for {n} slots",
                    self.window_seq
                ));
            }
        }
        if self.zones_x.len() != self.zones_y.len() {
            return Err(format!(
                "roster {}: zones_x and zones_y differ in length",
                self.window_seq
            ));
        }
        if let Some((k, bytes)) = oversized_genome(&self.genomes) {
            return Err(format!(
                "roster {}: the genome of slot {k} has {bytes} bytes, more than the \
                 {MAX_GENOME_BYTES} allowed",
                self.window_seq
            ));
        }
        Ok(())
    }
}

/// spatial_ee_msgs/ControllersReady.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ControllersReady {
    /// Window sequence number.
    pub window_seq: u64,
    /// Controller process index.
    pub process: u32,
    /// Slots it answers for.
    pub slots: Vec<u32>,
}

/// spatial_ee_msgs/WindowStart.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WindowStart {
    /// Window sequence number.
    pub window_seq: u64,
}

/// spatial_ee_msgs/WindowEnd.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WindowEnd {
    /// Window sequence number.
    pub window_seq: u64,
    /// Generation.
    pub generation: u32,
    /// End x per slot.
    pub x: Vec<f64>,
    /// End y per slot.
    pub y: Vec<f64>,
    /// End yaw per slot.
    pub yaw: Vec<f64>,
    /// Trajectory points per slot.
    pub trajectory_lengths: Vec<u32>,
    /// Trajectory x, slot after slot.
    pub trajectory_x: Vec<f64>,
    /// Trajectory y, slot after slot.
    pub trajectory_y: Vec<f64>,
    /// Control steps whose command came too late.
    pub timeouts: u64,
    /// Malformed or unknown commands dropped.
    pub dropped: u64,
    /// Times the arena's physics went unstable in the window (each undone:
    /// every robot kept its pose from before).
    pub arena_resets: u32,
    /// Empty when the window ran.
    pub error: String,
}

/// spatial_ee_msgs/EvalRequest.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EvalRequest {
    /// Request id.
    pub request_id: u64,
    /// [`EvalRequest::PURPOSE_BIRTH`] or [`EvalRequest::PURPOSE_INCUBATION`].
    pub purpose: u8,
    /// Genome JSON each.
    pub genomes: Vec<String>,
}

impl EvalRequest {
    /// Fitness at birth (the configured kind).
    pub const PURPOSE_BIRTH: u8 = 0;
    /// Incubation (directional fitness).
    pub const PURPOSE_INCUBATION: u8 = 1;
}

/// spatial_ee_msgs/EvalResult.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EvalResult {
    /// Request id.
    pub request_id: u64,
    /// Fitness per genome.
    pub fitness: Vec<f64>,
    /// Empty on success.
    pub error: String,
}

impl EvalResult {
    /// Whether this has the shape of an answer to a request of `genomes`
    /// genomes: an error with no fitness, or one fitness value per genome,
    /// none of them infinite (NaN is a diverged evaluation, scored 0).
    /// Anything else is no answer: its receiver drops it, counts it, and
    /// waits on for the real one.
    pub fn check_answer(&self, genomes: usize) -> Result<(), String> {
        let id = self.request_id;
        if !self.error.is_empty() {
            return if self.fitness.is_empty() {
                Ok(())
            } else {
                Err(format!(
                    "request {id}: an error with {} fitness values",
                    self.fitness.len()
                ))
            };
        }
        if self.fitness.len() != genomes {
            return Err(format!(
                "request {id}: {} fitness values for {genomes} genomes",
                self.fitness.len()
            ));
        }
        if self.fitness.iter().any(|f| f.is_infinite()) {
            return Err(format!("request {id}: an infinite fitness"));
        }
        Ok(())
    }
}

/// spatial_ee_msgs/Genome.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GenomeMsg {
    /// Individual id.
    pub id: u64,
    /// Parent ids.
    pub parents: Vec<u64>,
    /// Birth generation.
    pub birth_generation: u32,
    /// Fitness at birth.
    pub fitness: f64,
    /// Genome JSON.
    pub genome: String,
}

/// spatial_ee_msgs/MatingEvent.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MatingEvent {
    /// Generation.
    pub generation: u32,
    /// First mate.
    pub a: u64,
    /// Second mate.
    pub b: u64,
    /// Periodic distance, m.
    pub distance: f64,
    /// Zone index (-1: none).
    pub zone: i32,
}

/// spatial_ee_msgs/GenerationStats.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GenerationStatsMsg {
    /// Generation.
    pub generation: u32,
    /// Live robots.
    pub population: u64,
    /// Births.
    pub births: u64,
    /// Deaths.
    pub deaths: u64,
    /// Matings.
    pub matings: u64,
    /// Mean mate distance, m.
    pub mean_pair_distance: f64,
    /// Least fitness.
    pub fitness_min: f64,
    /// Mean fitness.
    pub fitness_mean: f64,
    /// Best fitness.
    pub fitness_max: f64,
    /// Fitness sd.
    pub fitness_std: f64,
    /// Mean energy.
    pub energy_mean: f64,
    /// Mean pairwise distance, m.
    pub dispersion: f64,
    /// Share of robots in a zone.
    pub zone_occupancy: f64,
    /// Newborns' isolated evaluations that diverged (scored 0).
    pub diverged: u32,
    /// Unstable arena steps in the window (each undone).
    pub arena_resets: u32,
    /// "", "completed", "extinct" or "exploded".
    pub outcome: String,
    /// Control steps in this generation's window whose command came too
    /// late (the physics node's count; 0 in-process).
    pub command_timeouts: u64,
    /// Malformed, unknown or foreign commands the physics node dropped in
    /// this generation's window.
    pub commands_dropped: u64,
    /// Topics the manager dropped samples on during this generation.
    pub dropped_topics: Vec<String>,
    /// Per topic of `dropped_topics`: samples that failed their checks.
    pub dropped_malformed: Vec<u64>,
    /// Per topic of `dropped_topics`: samples of a participant that is not
    /// the run's.
    pub dropped_foreign: Vec<u64>,
}

/// spatial_ee_msgs/LockstepStates: one control step of every slot, the
/// batched form of `/robot_<k>/joint_states` and `/robot_<k>/direction`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LockstepStates {
    /// Simulation time of the step.
    pub stamp: crate::Time,
    /// Positions per slot.
    pub joints: u32,
    /// Joint positions, slot after slot (`joints` each), rad.
    pub position: Vec<f64>,
    /// Direction input x per slot.
    pub direction_x: Vec<f64>,
    /// Direction input y per slot.
    pub direction_y: Vec<f64>,
}

impl LockstepStates {
    /// Number of slots, once the arrays agree (`Err` says how they do not).
    pub fn slots(&self) -> Result<usize, String> {
        let n = self.direction_x.len();
        let joints = self.joints as usize;
        if self.direction_y.len() != n {
            return Err(format!(
                "direction_x has {n} entries, direction_y {}",
                self.direction_y.len()
            ));
        }
        if Some(self.position.len()) != n.checked_mul(joints) {
            return Err(format!(
                "position has {} values for {n} slots of {joints} joints",
                self.position.len()
            ));
        }
        Ok(n)
    }

    /// Slot `k`'s positions (`k` below [`LockstepStates::slots`]).
    pub fn position_of(&self, k: usize) -> &[f64] {
        let j = self.joints as usize;
        &self.position[k * j..(k + 1) * j]
    }
}

/// spatial_ee_msgs/LockstepCommands: a controller process's answers to one
/// [`LockstepStates`], the batched form of `/robot_<k>/joint_commands`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LockstepCommands {
    /// The stamp of the states answered.
    pub stamp: crate::Time,
    /// Controller process index.
    pub process: u32,
    /// Slots answered, ascending.
    pub slots: Vec<u32>,
    /// Joint targets, slot after slot, rad.
    pub data: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eval_results_have_the_shape_of_an_answer_or_are_dropped() {
        let r = |fitness: Vec<f64>, error: &str| EvalResult {
            request_id: 7,
            fitness,
            error: error.into(),
        };
        assert!(r(vec![0.5, f64::NAN], "").check_answer(2).is_ok());
        assert!(r(vec![], "genome 3 does not parse").check_answer(2).is_ok());
        for (bad, why) in [
            (r(vec![0.5], ""), "1 fitness values for 2 genomes"),
            (r(vec![0.5, 0.1, 0.2], ""), "3 fitness values for 2 genomes"),
            (r(vec![0.5, f64::INFINITY], ""), "an infinite fitness"),
            (r(vec![0.5, 0.1], "boom"), "an error with 2 fitness values"),
        ] {
            let e = bad.check_answer(2).expect_err(why);
            assert!(e.contains(why) && e.contains("request 7"), "{e}");
        }
    }
}
