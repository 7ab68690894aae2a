//! Parallel evaluation of a batch of genomes.

use std::sync::atomic::{AtomicUsize, Ordering};

use arena::{N_JOINTS, SoloModel};
use controller::Substrate;
use neat::Genome;

use crate::config::EvalConfig;
use crate::error::EvalError;
use crate::evaluate::{EvalResult, InjectedFault, evaluate_genome_with};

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
    /// Fault injection for tests: make every genome whose fingerprint is a
    /// multiple of this diverge (see [`Evaluator::with_divergence_every`]).
    diverge_every: Option<u64>,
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
            diverge_every: None,
        })
    }

    /// For tests of the divergence path end to end: every genome whose
    /// [`fingerprint`] is a multiple of `every` has its physics corrupted
    /// (a NaN velocity) after its first step, so MuJoCo's own instability
    /// check fires and the evaluation ends in [`EvalError::Unstable`]. The
    /// choice depends on the genome alone, never on threads or order.
    pub fn with_divergence_every(mut self, every: u64) -> Self {
        self.diverge_every = Some(every.max(1));
        self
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
                Ok(world) => {
                    let fault = self
                        .diverge_every
                        .filter(|&k| fingerprint(genome).is_multiple_of(k))
                        .map(|_| InjectedFault { at_step: 0 });
                    evaluate_genome_with(world, genome, &self.substrate, &self.cfg, fault)
                }
                Err(msg) => Err(EvalError::WorkerSetup(msg.clone())),
            };
            done.push((i, result));
        }
        done
    }
}

/// A stable 64-bit fingerprint of a genome: FNV-1a over its JSON text (the
/// same on every machine and release, unlike `std`'s hasher).
pub fn fingerprint(genome: &Genome) -> u64 {
    genome
        .to_json()
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        })
}
