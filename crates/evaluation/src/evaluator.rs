//! Parallel evaluation of a batch of genomes.

use std::sync::atomic::{AtomicUsize, Ordering};

use arena::{N_JOINTS, SoloModel};
use controller::Substrate;
use neat::Genome;

use crate::config::EvalConfig;
use crate::error::EvalError;
use crate::evaluate::{EvalResult, evaluate_genome};

/// Evaluates batches of genomes over several OS threads, each with its own
/// [`arena::SoloWorld`] made from one shared compiled [`SoloModel`].
///
/// Each evaluation starts from a full reset of its world's MjData, so a
/// genome's result does not depend on which thread ran it or what that
/// thread ran before: results come back in input order and bit-identical
/// whatever the thread count. Threads pull the next genome from a shared
/// counter, so a slow genome does not hold up a fixed share of the batch.
#[derive(Debug, Clone)]
pub struct Evaluator {
    model: SoloModel,
    substrate: Substrate,
    cfg: EvalConfig,
    threads: usize,
}

impl Evaluator {
    /// An evaluator over `threads` OS threads (0: one per available core,
    /// from [`std::thread::available_parallelism`]). Checks `cfg` and that
    /// `substrate` fits the gecko.
    pub fn new(
        model: SoloModel,
        substrate: Substrate,
        cfg: EvalConfig,
        threads: usize,
    ) -> Result<Evaluator, EvalError> {
        cfg.validate()?;
        if substrate.n_joints() != N_JOINTS {
            return Err(EvalError::JointCount {
                expected: N_JOINTS,
                found: substrate.n_joints(),
            });
        }
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, usize::from)
        } else {
            threads
        };
        Ok(Evaluator {
            model,
            substrate,
            cfg,
            threads,
        })
    }

    /// Number of worker threads (resolved: never 0).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The evaluation settings.
    pub fn config(&self) -> &EvalConfig {
        &self.cfg
    }

    /// The substrate genomes are decoded on.
    pub fn substrate(&self) -> &Substrate {
        &self.substrate
    }

    /// Evaluate every genome; slot `i` of the answer belongs to
    /// `genomes[i]`. A failed evaluation is an `Err` in its own slot; the
    /// other genomes are still evaluated.
    pub fn evaluate(&self, genomes: &[Genome]) -> Vec<Result<EvalResult, EvalError>> {
        let n = genomes.len();
        let workers = self.threads.min(n);
        let next = AtomicUsize::new(0);
        let mut slots: Vec<Option<Result<EvalResult, EvalError>>> =
            std::iter::repeat_with(|| None).take(n).collect();
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..workers)
                .map(|_| scope.spawn(|| self.worker(genomes, &next)))
                .collect();
            for handle in handles {
                // A panicked worker's slots stay empty and are reported below.
                if let Ok(done) = handle.join() {
                    for (i, result) in done {
                        slots[i] = Some(result);
                    }
                }
            }
        });
        slots
            .into_iter()
            .map(|slot| slot.unwrap_or(Err(EvalError::WorkerPanicked)))
            .collect()
    }

    /// One thread's share: genomes pulled from `next` until none are left.
    fn worker(
        &self,
        genomes: &[Genome],
        next: &AtomicUsize,
    ) -> Vec<(usize, Result<EvalResult, EvalError>)> {
        let mut world = self.model.world().map_err(|e| e.to_string());
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(genome) = genomes.get(i) else {
                break;
            };
            let result = match &mut world {
                Ok(world) => evaluate_genome(world, genome, &self.substrate, &self.cfg),
                Err(msg) => Err(EvalError::WorkerSetup(msg.clone())),
            };
            done.push((i, result));
        }
        done
    }
}
