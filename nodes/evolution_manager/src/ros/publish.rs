//! What the manager publishes for observers: every individual's genome,
//! each generation's matings and statistics.

use evolution::{GenerationReport, Individual};
use msgs::{GenerationStatsMsg, GenomeMsg, MatingEvent};

use super::bus::Bus;

/// How long the manager waits, after publishing the run's outcome, for
/// every reader to acknowledge it.
const OUTCOME_ACK_WAIT: std::time::Duration = std::time::Duration::from_secs(5);

impl Bus {
    pub(super) fn publish_individual(&self, ind: &Individual) {
        let msg = GenomeMsg {
            id: ind.id,
            parents: ind.parents.map_or_else(Vec::new, |p| p.to_vec()),
            birth_generation: ind.birth_generation,
            fitness: ind.fitness,
            genome: ind.genome.to_json(),
        };
        if let Err(e) = self.genomes.publish(msg) {
            tracing::warn!(error = ?e, "publishing a Genome");
        }
    }

    pub(super) fn publish_report(&mut self, report: &GenerationReport) {
        for ind in &report.births {
            self.publish_individual(ind);
        }
        for &(a, b, distance, zone) in &report.matings {
            let m = MatingEvent {
                generation: report.stats.generation,
                a,
                b,
                distance,
                zone: zone.map_or(-1, |z| z as i32),
            };
            if let Err(e) = self.matings.publish(m) {
                tracing::warn!(error = ?e, "publishing a MatingEvent");
            }
        }
        let s = &report.stats;
        let drops = self.bad.since(&self.reported);
        self.reported = self.bad.snapshot();
        let (command_timeouts, commands_dropped) = std::mem::take(&mut self.window_faults);
        let msg = GenerationStatsMsg {
            generation: s.generation,
            population: s.population as u64,
            births: s.births as u64,
            deaths: s.deaths as u64,
            matings: s.matings as u64,
            mean_pair_distance: s.mean_pair_distance,
            fitness_min: s.fitness_min,
            fitness_mean: s.fitness_mean,
            fitness_max: s.fitness_max,
            fitness_std: s.fitness_std,
            energy_mean: s.energy_mean,
            dispersion: s.dispersion,
            zone_occupancy: s.zone_occupancy,
            diverged: u32::try_from(s.diverged).unwrap_or(u32::MAX),
            arena_resets: u32::try_from(s.arena_resets).unwrap_or(u32::MAX),
            outcome: report
                .outcome
                .map_or(String::new(), |o| format!("{o:?}").to_lowercase()),
            command_timeouts,
            commands_dropped,
            dropped_topics: drops.iter().map(|d| d.topic.to_owned()).collect(),
            dropped_malformed: drops.iter().map(|d| d.bad).collect(),
            dropped_foreign: drops.iter().map(|d| d.foreign).collect(),
        };
        let last = !msg.outcome.is_empty();
        if let Err(e) = self.generation.publish(msg) {
            tracing::warn!(error = ?e, "publishing GenerationStats");
        }
        if last {
            // The run's end is what nodes on other hosts and the recorder
            // stop at: the manager exits after this, so a sample a lossy
            // link dropped would never be sent again. Bounded: a reader
            // that never answers delays the end by at most this.
            match self.generation.wait_for_acknowledgments(OUTCOME_ACK_WAIT) {
                Ok(true) => tracing::debug!("every reader acknowledged the run's outcome"),
                Ok(false) | Err(_) => tracing::info!(
                    wait_s = OUTCOME_ACK_WAIT.as_secs(),
                    "not every reader of /evolution/generation acknowledged the run's outcome in time"
                ),
            }
        }
    }
}
