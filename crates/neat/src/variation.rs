//! Variation operators: random initialization, mutation, crossover.
//!
//! Every operator keeps the invariants of [`Genome`]; each draws all its
//! randomness from the `rng` it is given, so a seeded generator reproduces
//! a run exactly.

use std::cmp::Ordering;
use std::collections::BTreeSet;

use rand::Rng;
use rand_distr::StandardNormal;

use crate::activation::Activation;
use crate::config::VariationConfig;
use crate::genome::{ConnGene, Genome, Layer, NUM_INPUTS, NodeGene, OUTPUT_ID};
use crate::innovation::InnovationTracker;

/// Probability that a matching gene disabled in either parent is disabled
/// in the child (NEAT's customary value).
pub const KEEP_DISABLED_PROB: f64 = 0.75;

/// Which mutations [`Genome::mutate`] applied.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MutationReport {
    /// At least one weight was perturbed.
    pub weights: bool,
    /// A connection was added.
    pub added_connection: bool,
    /// A node was added.
    pub added_node: bool,
}

/// `true` with probability `p`; `p` outside [0, 1] acts as clamped, NaN as 0.
fn chance(rng: &mut impl Rng, p: f64) -> bool {
    rng.random::<f64>() < p
}

/// A draw from N(0, sigma^2); 0 when sigma is unusable or the draw
/// overflows, so weights stay finite.
fn normal(rng: &mut impl Rng, sigma: f64) -> f64 {
    if !(sigma.is_finite() && sigma > 0.0) {
        return 0.0;
    }
    let z: f64 = rng.sample(StandardNormal);
    let w = sigma * z;
    if w.is_finite() { w } else { 0.0 }
}

/// `w` clipped to [-`limit`, `limit`]; a non-finite `w` becomes 0 and an
/// unusable limit (NaN, negative) leaves `w` as it is.
fn clip(w: f64, limit: f64) -> f64 {
    if !w.is_finite() {
        0.0
    } else if limit >= 0.0 {
        w.clamp(-limit, limit)
    } else {
        w
    }
}

/// Fitness with NaN ranked below everything.
fn rank(fitness: f64) -> f64 {
    if fitness.is_nan() {
        f64::NEG_INFINITY
    } else {
        fitness
    }
}

impl Genome {
    /// A random initial genome (docs/method.md section 3).
    ///
    /// Each of the five inputs (four coordinates and the bias) is connected
    /// to the output with a N(0, `init_weight_sigma`) weight. With
    /// probability `init_hidden_prob`, 1 or 2 (equally likely) hidden
    /// nodes are added; each is made by the tracked add-node split of a
    /// random enabled connection (so its id and innovations are shared
    /// with every genome making the same split), then its in-weight is
    /// redrawn from N(0, `init_weight_sigma`) and every other input gets a
    /// tracked connection into it with such a weight. A hidden node thus
    /// sees a random linear mix of all coordinates, the usual start of a
    /// HyperNEAT CPPN, instead of a single coordinate. Hidden activations
    /// are uniform over [`Activation::ALL`].
    pub fn random(
        cfg: &VariationConfig,
        tracker: &mut InnovationTracker,
        rng: &mut impl Rng,
    ) -> Genome {
        let conns = (0..NUM_INPUTS)
            .map(|source| ConnGene {
                source,
                target: OUTPUT_ID,
                weight: clip(normal(rng, cfg.init_weight_sigma), cfg.weight_limit),
                enabled: true,
                innovation: tracker.connection(source, OUTPUT_ID),
            })
            .collect();
        let mut genome = Genome {
            nodes: Genome::io_nodes(),
            conns,
        };
        if chance(rng, cfg.init_hidden_prob) {
            let count = rng.random_range(1..=2);
            for _ in 0..count {
                let Some(node) = genome.split_random(cfg.weight_limit, tracker, rng) else {
                    continue;
                };
                for source in 0..NUM_INPUTS {
                    let weight = clip(normal(rng, cfg.init_weight_sigma), cfg.weight_limit);
                    if let Some(c) = genome
                        .conns
                        .iter_mut()
                        .find(|c| c.source == source && c.target == node)
                    {
                        c.weight = weight;
                    } else {
                        let innovation = tracker.connection(source, node);
                        if genome.conn(innovation).is_none() {
                            genome.insert_conn(ConnGene {
                                source,
                                target: node,
                                weight,
                                enabled: true,
                                innovation,
                            });
                        }
                    }
                }
            }
        }
        debug_assert!(
            genome.validate().is_ok(),
            "Genome::random broke an invariant"
        );
        genome
    }

    /// Weight perturbation (docs/method.md section 3): each connection weight,
    /// enabled or not, on its own with probability `prob`, gets a
    /// N(0, `sigma`) increment and is then clipped to [-`limit`, `limit`].
    /// Every weight draws its coin (and, when perturbed, its increment) in
    /// gene order, so a seeded generator reproduces the result. Returns how
    /// many weights were perturbed.
    pub fn mutate_weights(
        &mut self,
        prob: f64,
        sigma: f64,
        limit: f64,
        rng: &mut impl Rng,
    ) -> usize {
        let mut perturbed = 0;
        for c in &mut self.conns {
            if chance(rng, prob) {
                c.weight = clip(c.weight + normal(rng, sigma), limit);
                perturbed += 1;
            }
        }
        perturbed
    }

    /// Add-connection mutation: joins a random pair of nodes that has no
    /// gene yet (source an input or hidden node, target a hidden node or
    /// the output, never a pair whose gene would close a cycle) with a
    /// N(0, `init_weight_sigma`) weight, enabled. Candidates are enumerated
    /// in id order and one is drawn uniformly. Returns `false` (genome
    /// unchanged) when no pair is possible.
    pub fn add_connection(
        &mut self,
        cfg: &VariationConfig,
        tracker: &mut InnovationTracker,
        rng: &mut impl Rng,
    ) -> bool {
        let mut candidates = Vec::new();
        for target in self.nodes.iter().filter(|n| n.layer != Layer::Input) {
            let downstream = self.descendants(target.id);
            for source in self.nodes.iter().filter(|n| n.layer != Layer::Output) {
                let free = !downstream.contains(&source.id)
                    && !self.has_pair(source.id, target.id)
                    && tracker
                        .peek_connection(source.id, target.id)
                        .is_none_or(|inn| self.conn(inn).is_none());
                if free {
                    candidates.push((source.id, target.id));
                }
            }
        }
        if candidates.is_empty() {
            return false;
        }
        let (source, target) = candidates[rng.random_range(0..candidates.len())];
        let weight = clip(normal(rng, cfg.init_weight_sigma), cfg.weight_limit);
        let innovation = tracker.connection(source, target);
        if self.conn(innovation).is_some() {
            // Only with a tracker that never saw this genome's genes.
            return false;
        }
        self.insert_conn(ConnGene {
            source,
            target,
            weight,
            enabled: true,
            innovation,
        });
        debug_assert!(self.validate().is_ok(), "add_connection broke an invariant");
        true
    }

    /// Add-node mutation: splits a random enabled connection `a -> b`
    /// into `a -> new -> b`; the old gene is disabled, `a -> new` gets
    /// weight 1 (clipped to `weight_limit`, so
    /// a bound below 1 holds too) and `new -> b` the old weight, and the new node is hidden
    /// with a random activation. Node id and innovations come from the
    /// tracker. A connection whose recorded split node is already in this
    /// genome (possible after crossover re-enabled a split gene) is not a
    /// candidate. Returns `false` (genome unchanged) when no connection
    /// can be split.
    pub fn add_node(
        &mut self,
        cfg: &VariationConfig,
        tracker: &mut InnovationTracker,
        rng: &mut impl Rng,
    ) -> bool {
        let added = self.split_random(cfg.weight_limit, tracker, rng).is_some();
        debug_assert!(self.validate().is_ok(), "add_node broke an invariant");
        added
    }

    /// One offspring's mutations (docs/method.md section 3): each weight on its own
    /// with probability `weight_mutation_prob` is perturbed and clipped to
    /// `weight_limit` ([`Genome::mutate_weights`]); then with
    /// probability `add_connection_prob` one add-connection; then with
    /// probability `add_node_prob` one add-node. Weights go first so a
    /// fresh split keeps its function-preserving weights (1, old weight).
    pub fn mutate(
        &mut self,
        cfg: &VariationConfig,
        tracker: &mut InnovationTracker,
        rng: &mut impl Rng,
    ) -> MutationReport {
        let perturbed = self.mutate_weights(
            cfg.weight_mutation_prob,
            cfg.weight_mutation_sigma,
            cfg.weight_limit,
            rng,
        );
        let mut report = MutationReport {
            weights: perturbed > 0,
            ..MutationReport::default()
        };
        if chance(rng, cfg.add_connection_prob) {
            report.added_connection = self.add_connection(cfg, tracker, rng);
        }
        if chance(rng, cfg.add_node_prob) {
            report.added_node = self.add_node(cfg, tracker, rng);
        }
        report
    }

    /// NEAT crossover. Genes are aligned by innovation number; a matching
    /// gene is taken from either parent with equal probability, disjoint
    /// and excess genes from `fitter`. A matching gene disabled in either
    /// parent is disabled in the child with probability
    /// [`KEEP_DISABLED_PROB`] (else enabled). A "matching" gene whose
    /// endpoints differ between the parents (only possible with genomes of
    /// different trackers) is taken from `fitter`. The child's connections
    /// are thus a subset of `fitter`'s (source, target) pairs, so it is
    /// acyclic and free of duplicates. Its nodes are the six fixed ones
    /// plus every hidden node a connection uses; a hidden node present in
    /// both parents takes its activation from either at random.
    pub fn crossover(fitter: &Genome, other: &Genome, rng: &mut impl Rng) -> Genome {
        let mut conns = Vec::with_capacity(fitter.conns.len());
        for g in &fitter.conns {
            let gene = match other.conn(g.innovation) {
                Some(o) if o.source == g.source && o.target == g.target => {
                    let mut gene = if rng.random_bool(0.5) { *g } else { *o };
                    if !g.enabled || !o.enabled {
                        gene.enabled = !chance(rng, KEEP_DISABLED_PROB);
                    }
                    gene
                }
                _ => *g,
            };
            conns.push(gene);
        }
        let used: BTreeSet<u32> = conns.iter().flat_map(|c| [c.source, c.target]).collect();
        let mut nodes = Vec::with_capacity(used.len().max(6));
        for n in &fitter.nodes {
            if n.layer != Layer::Hidden {
                nodes.push(*n);
            } else if used.contains(&n.id) {
                let node = match other.node(n.id) {
                    Some(o) if o.layer == n.layer && rng.random_bool(0.5) => *o,
                    _ => *n,
                };
                nodes.push(node);
            }
        }
        let child = Genome { nodes, conns };
        debug_assert!(child.validate().is_ok(), "crossover broke an invariant");
        child
    }

    /// Splits a random splittable enabled connection; the new node's id.
    fn split_random(
        &mut self,
        limit: f64,
        tracker: &mut InnovationTracker,
        rng: &mut impl Rng,
    ) -> Option<u32> {
        let candidates: Vec<usize> = self
            .conns
            .iter()
            .enumerate()
            .filter(|(_, c)| {
                c.enabled
                    && tracker.peek_split(c.innovation).is_none_or(|r| {
                        self.node(r.node).is_none()
                            && self.conn(r.in_innovation).is_none()
                            && self.conn(r.out_innovation).is_none()
                    })
            })
            .map(|(i, _)| i)
            .collect();
        if candidates.is_empty() {
            return None;
        }
        let index = candidates[rng.random_range(0..candidates.len())];
        let activation = Activation::random(rng);
        let old = self.conns[index];
        let record = tracker.split(old.innovation, old.source, old.target);
        if self.node(record.node).is_some()
            || self.conn(record.in_innovation).is_some()
            || self.conn(record.out_innovation).is_some()
        {
            // Only with a tracker that never saw this genome's genes.
            return None;
        }
        self.conns[index].enabled = false;
        self.insert_node(NodeGene {
            id: record.node,
            activation,
            layer: Layer::Hidden,
        });
        self.insert_conn(ConnGene {
            source: old.source,
            target: record.node,
            weight: clip(1.0, limit),
            enabled: true,
            innovation: record.in_innovation,
        });
        self.insert_conn(ConnGene {
            source: record.node,
            target: old.target,
            weight: old.weight,
            enabled: true,
            innovation: record.out_innovation,
        });
        Some(record.node)
    }

    /// `id` and every node reachable from it along any gene.
    fn descendants(&self, id: u32) -> BTreeSet<u32> {
        let mut seen = BTreeSet::new();
        let mut stack = vec![id];
        while let Some(n) = stack.pop() {
            if seen.insert(n) {
                stack.extend(
                    self.conns
                        .iter()
                        .filter(|c| c.source == n)
                        .map(|c| c.target),
                );
            }
        }
        seen
    }

    fn insert_node(&mut self, node: NodeGene) {
        let at = self.nodes.partition_point(|n| n.id < node.id);
        self.nodes.insert(at, node);
    }

    fn insert_conn(&mut self, conn: ConnGene) {
        let at = self
            .conns
            .partition_point(|c| c.innovation < conn.innovation);
        self.conns.insert(at, conn);
    }
}

/// Makes one offspring (docs/method.md section 3): with probability
/// `crossover_prob` a [`Genome::crossover`] with the fitter parent as
/// `fitter` (a tie is broken by a coin flip, NaN fitness ranks lowest),
/// otherwise a clone of a parent picked uniformly at random (fitness plays
/// no part: selection already happened when the pair formed); then
/// [`Genome::mutate`].
pub fn vary(
    parent_a: &Genome,
    fit_a: f64,
    parent_b: &Genome,
    fit_b: f64,
    cfg: &VariationConfig,
    tracker: &mut InnovationTracker,
    rng: &mut impl Rng,
) -> Genome {
    let mut child = if chance(rng, cfg.crossover_prob) {
        let a_fitter = match rank(fit_a).partial_cmp(&rank(fit_b)) {
            Some(Ordering::Greater) => true,
            Some(Ordering::Less) => false,
            _ => rng.random_bool(0.5),
        };
        if a_fitter {
            Genome::crossover(parent_a, parent_b, rng)
        } else {
            Genome::crossover(parent_b, parent_a, rng)
        }
    } else if rng.random_bool(0.5) {
        parent_a.clone()
    } else {
        parent_b.clone()
    };
    child.mutate(cfg, tracker, rng);
    child
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    /// The five input -> output connections, weights 1..=5, innovations
    /// from `tracker`.
    fn minimal(tracker: &mut InnovationTracker) -> Genome {
        let conns = (0..NUM_INPUTS)
            .map(|s| ConnGene {
                source: s,
                target: OUTPUT_ID,
                weight: f64::from(s + 1),
                enabled: true,
                innovation: tracker.connection(s, OUTPUT_ID),
            })
            .collect();
        Genome::new(Genome::io_nodes(), conns).unwrap()
    }

    #[test]
    fn random_genome_layout() {
        let mut tracker = InnovationTracker::new();
        let flat = VariationConfig {
            init_hidden_prob: 0.0,
            ..Default::default()
        };
        let hidden = VariationConfig {
            init_hidden_prob: 1.0,
            ..Default::default()
        };
        let mut counts = [0usize; 3];
        for seed in 0..50 {
            let g = Genome::random(&flat, &mut tracker, &mut rng(seed));
            g.validate().unwrap();
            assert_eq!(g.num_hidden(), 0);
            assert_eq!(g.conns().len(), 5);
            assert!(g.conns().iter().all(|c| c.target == OUTPUT_ID && c.enabled));
            let g = Genome::random(&hidden, &mut tracker, &mut rng(seed));
            g.validate().unwrap();
            counts[g.num_hidden()] += 1;
            // Every hidden node sees all five inputs.
            for n in g.nodes().iter().filter(|n| n.layer == Layer::Hidden) {
                for s in 0..NUM_INPUTS {
                    assert!(g.has_pair(s, n.id), "node {} lacks input {s}", n.id);
                }
            }
        }
        assert_eq!(counts[0], 0);
        assert!(counts[1] > 5 && counts[2] > 5, "{counts:?}");
        // The initial input -> output innovations are shared by all genomes.
        assert_eq!(tracker.peek_connection(0, OUTPUT_ID), Some(0));
        assert_eq!(tracker.peek_connection(4, OUTPUT_ID), Some(4));
    }

    #[test]
    fn initial_weights_are_broad() {
        // Without a bound the weights are N(0, 3); with the default bound
        // of 3 the 31.7% beyond one sd sit at +-3 (sd of the clipped
        // normal: 3 sqrt(0.516) = 2.155).
        let bounded = VariationConfig {
            init_hidden_prob: 0.0,
            ..Default::default()
        };
        let mut tracker = InnovationTracker::new();
        let mut r = rng(1);
        let weights: Vec<f64> = (0..400)
            .flat_map(|_| Genome::random(&bounded, &mut tracker, &mut r).conns)
            .map(|c| c.weight)
            .collect();
        let var = weights.iter().map(|w| w * w).sum::<f64>() / weights.len() as f64;
        assert!((var.sqrt() - 2.155).abs() < 0.1, "sd {}", var.sqrt());
        let at_bound = weights.iter().filter(|w| w.abs() == 3.0).count() as f64;
        assert!((at_bound / weights.len() as f64 - 0.317).abs() < 0.03);
        let cfg = VariationConfig {
            init_hidden_prob: 0.0,
            weight_limit: 1e9,
            ..Default::default()
        };
        let mut tracker = InnovationTracker::new();
        let mut r = rng(1);
        let weights: Vec<f64> = (0..400)
            .flat_map(|_| Genome::random(&cfg, &mut tracker, &mut r).conns)
            .map(|c| c.weight)
            .collect();
        let var = weights.iter().map(|w| w * w).sum::<f64>() / weights.len() as f64;
        assert!((var.sqrt() - 3.0).abs() < 0.2, "sd {}", var.sqrt());
    }

    #[test]
    fn add_node_splits_as_specified_and_is_tracked() {
        let mut tracker = InnovationTracker::new();
        let mut g = minimal(&mut tracker);
        assert!(g.add_node(&VariationConfig::default(), &mut tracker, &mut rng(3)));
        g.validate().unwrap();
        let disabled: Vec<&ConnGene> = g.conns().iter().filter(|c| !c.enabled).collect();
        assert_eq!(disabled.len(), 1);
        let old = *disabled[0];
        let record = tracker.peek_split(old.innovation).unwrap();
        let node = g.node(record.node).unwrap();
        assert_eq!(node.layer, Layer::Hidden);
        let into = g.conn(record.in_innovation).unwrap();
        let out = g.conn(record.out_innovation).unwrap();
        assert_eq!(
            (into.source, into.target, into.weight),
            (old.source, record.node, 1.0)
        );
        assert_eq!(
            (out.source, out.target, out.weight),
            (record.node, OUTPUT_ID, old.weight)
        );
        // The same split in another genome yields the same id and numbers.
        let mut other = minimal(&mut tracker);
        let mut seed = 0;
        loop {
            let mut trial = other.clone();
            trial.add_node(&VariationConfig::default(), &mut tracker, &mut rng(seed));
            if !trial.conn(old.innovation).unwrap().enabled {
                other = trial;
                break;
            }
            seed += 1;
        }
        assert!(other.node(record.node).is_some());
        assert_eq!(
            other.conn(record.in_innovation).map(|c| c.source),
            Some(old.source)
        );
        assert_eq!(
            other.conn(record.out_innovation).map(|c| c.target),
            Some(OUTPUT_ID)
        );
    }

    #[test]
    fn add_node_skips_a_connection_whose_split_node_is_present() {
        let mut tracker = InnovationTracker::new();
        let mut g = minimal(&mut tracker);
        // Keep only connection 0 -> 5, split it, then re-enable it (as a
        // crossover may): it must not be split again into a duplicate node.
        g.conns.truncate(1);
        assert!(g.add_node(&VariationConfig::default(), &mut tracker, &mut rng(0)));
        g.conns[0].enabled = true;
        g.conns.iter_mut().skip(1).for_each(|c| c.enabled = false);
        g.validate().unwrap();
        assert!(!g.add_node(&VariationConfig::default(), &mut tracker, &mut rng(0)));
        g.validate().unwrap();
    }

    #[test]
    fn add_node_needs_an_enabled_connection() {
        let mut tracker = InnovationTracker::new();
        let mut g = Genome::new(Genome::io_nodes(), vec![]).unwrap();
        assert!(!g.add_node(&VariationConfig::default(), &mut tracker, &mut rng(0)));
    }

    #[test]
    fn add_connection_respects_direction_and_acyclicity() {
        let cfg = VariationConfig::default();
        let mut tracker = InnovationTracker::new();
        let mut g = minimal(&mut tracker);
        // Fully connected input -> output: nothing to add.
        assert!(!g.add_connection(&cfg, &mut tracker, &mut rng(0)));
        // Two hidden nodes in a chain 0 -> a -> b -> 5.
        assert!(g.add_node(&VariationConfig::default(), &mut tracker, &mut rng(1)));
        assert!(g.add_node(&VariationConfig::default(), &mut tracker, &mut rng(2)));
        let mut added = 0;
        for seed in 0..200 {
            if g.add_connection(&cfg, &mut tracker, &mut rng(seed)) {
                added += 1;
            }
            g.validate().unwrap();
        }
        assert!(added > 0);
        // Saturated: every remaining pair would close a cycle, end in an
        // input or start at the output.
        assert!(!g.add_connection(&cfg, &mut tracker, &mut rng(999)));
        let hidden: Vec<u32> = g
            .nodes()
            .iter()
            .filter(|n| n.layer == Layer::Hidden)
            .map(|n| n.id)
            .collect();
        assert_eq!(hidden.len(), 2);
        let (a, b) = (hidden[0], hidden[1]);
        assert!(
            g.has_pair(a, b) ^ g.has_pair(b, a),
            "exactly one direction between hidden nodes"
        );
        for c in g.conns() {
            assert_ne!(g.node(c.target).map(|n| n.layer), Some(Layer::Input));
            assert_ne!(c.source, OUTPUT_ID);
        }
    }

    #[test]
    fn add_connection_is_tracked_across_genomes() {
        let cfg = VariationConfig::default();
        let mut tracker = InnovationTracker::new();
        let mut base = minimal(&mut tracker);
        assert!(base.add_node(&VariationConfig::default(), &mut tracker, &mut rng(5)));
        let mut a = base.clone();
        let mut b = base.clone();
        assert!(a.add_connection(&cfg, &mut tracker, &mut rng(11)));
        assert!(b.add_connection(&cfg, &mut tracker, &mut rng(11)));
        let new_a = a
            .conns()
            .iter()
            .find(|c| base.conn(c.innovation).is_none())
            .unwrap();
        let new_b = b
            .conns()
            .iter()
            .find(|c| base.conn(c.innovation).is_none())
            .unwrap();
        assert_eq!(
            (new_a.source, new_a.target, new_a.innovation),
            (new_b.source, new_b.target, new_b.innovation)
        );
    }

    #[test]
    fn weight_mutation_perturbs_every_weight_at_probability_one() {
        let mut tracker = InnovationTracker::new();
        let base = minimal(&mut tracker);
        let mut g = base.clone();
        assert_eq!(g.mutate_weights(1.0, 0.5, 100.0, &mut rng(0)), 5);
        for (a, b) in base.conns().iter().zip(g.conns()) {
            assert_ne!(a.weight, b.weight);
            assert!((a.weight - b.weight).abs() < 5.0);
        }
        let mut same = base.clone();
        same.mutate_weights(1.0, 0.0, 100.0, &mut rng(0));
        assert_eq!(same, base);
        same.mutate_weights(1.0, f64::NAN, 100.0, &mut rng(0));
        assert_eq!(same, base);
        assert_eq!(same.mutate_weights(0.0, 0.5, 100.0, &mut rng(0)), 0);
        assert_eq!(same, base);
    }

    #[test]
    fn weight_mutation_draws_a_coin_per_weight() {
        // At p = 0.5 over 5 weights x 400 genomes, about half of the
        // weights move: per-weight coins, not one coin per genome (which
        // would move all five or none).
        let mut tracker = InnovationTracker::new();
        let base = minimal(&mut tracker);
        let mut r = rng(7);
        let (mut moved, mut mixed) = (0, 0);
        for _ in 0..400 {
            let mut g = base.clone();
            let n = g.mutate_weights(0.5, 0.5, 100.0, &mut r);
            let changed = base
                .conns()
                .iter()
                .zip(g.conns())
                .filter(|(a, b)| a.weight != b.weight)
                .count();
            assert_eq!(n, changed);
            moved += changed;
            mixed += usize::from((1..5).contains(&changed));
        }
        let share = moved as f64 / 2000.0;
        assert!((0.45..0.55).contains(&share), "share {share}");
        assert!(
            mixed > 300,
            "{mixed} genomes with some but not all weights moved"
        );
    }

    #[test]
    fn weight_mutation_clips_to_the_limit() {
        // minimal() has weights 1..=5; limit 3 with a perturbation of sd 0
        // clips 4 and 5 to 3 (and leaves 1..=3).
        let mut tracker = InnovationTracker::new();
        let mut g = minimal(&mut tracker);
        g.mutate_weights(1.0, 0.0, 3.0, &mut rng(0));
        let w: Vec<f64> = g.conns().iter().map(|c| c.weight).collect();
        assert_eq!(w, vec![1.0, 2.0, 3.0, 3.0, 3.0]);
        // A perturbation of sd 100 lands almost always outside: clipped.
        g.mutate_weights(1.0, 100.0, 3.0, &mut rng(1));
        assert!(g.conns().iter().all(|c| c.weight.abs() <= 3.0));
        assert!(g.conns().iter().filter(|c| c.weight.abs() == 3.0).count() >= 4);
    }

    #[test]
    fn initial_and_added_weights_are_clipped() {
        let cfg = VariationConfig {
            init_weight_sigma: 50.0,
            weight_limit: 2.0,
            init_hidden_prob: 1.0,
            ..Default::default()
        };
        let mut tracker = InnovationTracker::new();
        let mut r = rng(3);
        for _ in 0..50 {
            let mut g = Genome::random(&cfg, &mut tracker, &mut r);
            g.add_connection(&cfg, &mut tracker, &mut r);
            assert!(
                g.conns().iter().all(|c| c.weight.abs() <= 2.0),
                "{}",
                g.to_json()
            );
        }
    }

    #[test]
    fn mutate_with_zero_rates_is_identity() {
        let cfg = VariationConfig {
            weight_mutation_prob: 0.0,
            add_connection_prob: 0.0,
            add_node_prob: 0.0,
            ..Default::default()
        };
        let mut tracker = InnovationTracker::new();
        let base = minimal(&mut tracker);
        let mut g = base.clone();
        assert_eq!(
            g.mutate(&cfg, &mut tracker, &mut rng(0)),
            MutationReport::default()
        );
        assert_eq!(g, base);
    }

    /// Parent A: inputs -> output plus a split of 0 -> 5 (node 6). Parent B:
    /// the same input genes with other weights plus a split of 1 -> 5.
    fn parents(tracker: &mut InnovationTracker) -> (Genome, Genome) {
        let mut a = minimal(tracker);
        let mut b = minimal(tracker);
        b.conns.iter_mut().for_each(|c| c.weight = -c.weight);
        let split_a = tracker.split(a.conns[0].innovation, 0, OUTPUT_ID);
        a.split_at(0, split_a);
        let split_b = tracker.split(b.conns[1].innovation, 1, OUTPUT_ID);
        b.split_at(1, split_b);
        a.validate().unwrap();
        b.validate().unwrap();
        (a, b)
    }

    impl Genome {
        fn split_at(&mut self, index: usize, r: crate::innovation::SplitRecord) {
            let old = self.conns[index];
            self.conns[index].enabled = false;
            self.insert_node(NodeGene {
                id: r.node,
                activation: Activation::Tanh,
                layer: Layer::Hidden,
            });
            self.insert_conn(ConnGene {
                source: old.source,
                target: r.node,
                weight: 1.0,
                enabled: true,
                innovation: r.in_innovation,
            });
            self.insert_conn(ConnGene {
                source: r.node,
                target: old.target,
                weight: old.weight,
                enabled: true,
                innovation: r.out_innovation,
            });
        }
    }

    #[test]
    fn crossover_aligns_by_innovation() {
        let mut tracker = InnovationTracker::new();
        let (a, b) = parents(&mut tracker);
        let mut from_b = 0;
        let mut reenabled = 0;
        let trials = 400;
        for seed in 0..trials {
            let child = Genome::crossover(&a, &b, &mut rng(seed));
            child.validate().unwrap();
            // Exactly the fitter parent's innovations.
            let inns: Vec<u64> = child.conns().iter().map(|c| c.innovation).collect();
            let a_inns: Vec<u64> = a.conns().iter().map(|c| c.innovation).collect();
            assert_eq!(inns, a_inns);
            // Node set: the fixed six plus A's hidden node.
            assert_eq!(child.nodes().len(), 7);
            assert_eq!(child.nodes()[6].id, a.nodes()[6].id);
            for c in child.conns() {
                match b.conn(c.innovation) {
                    Some(bc) => {
                        assert!(
                            c.weight == bc.weight
                                || c.weight == a.conn(c.innovation).unwrap().weight
                        );
                        if c.weight == bc.weight {
                            from_b += 1;
                        }
                    }
                    None => assert_eq!(c, a.conn(c.innovation).unwrap()),
                }
            }
            // Gene 1 -> 5 is disabled in B only; gene 0 -> 5 in A only.
            for inn in [0, 1] {
                if child.conn(inn).unwrap().enabled {
                    reenabled += 1;
                }
            }
        }
        // 5 matching genes per child, half from B.
        let frac_b = f64::from(from_b) / f64::from(5 * trials as u32);
        assert!((frac_b - 0.5).abs() < 0.06, "{frac_b}");
        let frac_on = f64::from(reenabled) / f64::from(2 * trials as u32);
        assert!(
            (frac_on - (1.0 - KEEP_DISABLED_PROB)).abs() < 0.06,
            "{frac_on}"
        );
    }

    #[test]
    fn vary_without_crossover_or_mutation_clones_a_parent() {
        let cfg = VariationConfig {
            crossover_prob: 0.0,
            weight_mutation_prob: 0.0,
            add_connection_prob: 0.0,
            add_node_prob: 0.0,
            ..Default::default()
        };
        let mut tracker = InnovationTracker::new();
        let (a, b) = parents(&mut tracker);
        let (mut saw_a, mut saw_b) = (false, false);
        for seed in 0..40 {
            let child = vary(&a, 1.0, &b, 2.0, &cfg, &mut tracker, &mut rng(seed));
            saw_a |= child == a;
            saw_b |= child == b;
            assert!(child == a || child == b);
        }
        assert!(saw_a && saw_b);
    }

    #[test]
    fn vary_crossover_uses_the_fitter_parent() {
        let cfg = VariationConfig {
            crossover_prob: 1.0,
            weight_mutation_prob: 0.0,
            add_connection_prob: 0.0,
            add_node_prob: 0.0,
            ..Default::default()
        };
        let mut tracker = InnovationTracker::new();
        let (a, b) = parents(&mut tracker);
        let hidden_of = |g: &Genome| g.nodes()[6].id;
        for seed in 0..20 {
            let child = vary(&a, 1.0, &b, 2.0, &cfg, &mut tracker, &mut rng(seed));
            assert_eq!(hidden_of(&child), hidden_of(&b));
            let child = vary(&a, f64::NAN, &b, -1e9, &cfg, &mut tracker, &mut rng(seed));
            assert_eq!(hidden_of(&child), hidden_of(&b), "NaN fitness ranks lowest");
            let child = vary(&a, 5.0, &b, 2.0, &cfg, &mut tracker, &mut rng(seed));
            assert_eq!(hidden_of(&child), hidden_of(&a));
        }
    }

    #[test]
    fn operators_survive_a_foreign_tracker() {
        // A genome whose numbers this tracker never handed out.
        let cfg = VariationConfig::default();
        let json = r#"{"nodes":[{"id":0,"act":"identity","layer":"input"},{"id":1,"act":"identity","layer":"input"},{"id":2,"act":"identity","layer":"input"},{"id":3,"act":"identity","layer":"input"},{"id":4,"act":"identity","layer":"input"},{"id":5,"act":"identity","layer":"output"},{"id":6,"act":"sin","layer":"hidden"},{"id":7,"act":"abs","layer":"hidden"}],
            "conns":[{"src":0,"dst":6,"w":1.0,"on":true,"inn":0},{"src":6,"dst":5,"w":1.0,"on":true,"inn":1},{"src":1,"dst":7,"w":1.0,"on":true,"inn":2},{"src":7,"dst":5,"w":1.0,"on":true,"inn":3}]}"#;
        let g = Genome::from_json(json).unwrap();
        for seed in 0..50 {
            let mut tracker = InnovationTracker::new();
            let mut h = g.clone();
            let mut r = rng(seed);
            for _ in 0..10 {
                h.add_node(&VariationConfig::default(), &mut tracker, &mut r);
                h.add_connection(&cfg, &mut tracker, &mut r);
                h.validate().unwrap();
            }
        }
        // After observe() nothing collides.
        let mut tracker = InnovationTracker::new();
        tracker.observe(&g);
        assert_eq!(tracker.next_innovation(), 4);
        assert_eq!(tracker.next_node_id(), 8);
        let mut h = g.clone();
        assert!(h.add_node(&VariationConfig::default(), &mut tracker, &mut rng(0)));
    }
}
