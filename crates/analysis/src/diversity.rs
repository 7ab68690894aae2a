//! Genotype diversity of the live population over generations.
//!
//! The live population after generation g is every genome born in a
//! generation <= g (`genomes.jsonl`) minus every robot that died in a
//! generation <= g (the `deaths` events of `events.jsonl`). Per generation:
//!
//! - the **mean pairwise NEAT compatibility distance** of the live
//!   population ([`neat::compatibility_distance_genes`], the original NEAT
//!   coefficients), over a seeded random subsample of at most
//!   [`DiversityConfig::subsample`] genomes when the population is larger
//!   (the same run always gives the same numbers);
//! - the **number of genotype clusters**: greedy NEAT speciation of the
//!   whole live population in id order, a genome joining the first cluster
//!   whose first member is closer than [`DiversityConfig::threshold`]
//!   (3.0, the NEAT paper's speciation threshold), else founding a new one.

use std::collections::{BTreeMap, BTreeSet};

use neat::{
    COMPATIBILITY_THRESHOLD, CompatibilityCoefficients, ConnGene, compatibility_distance_genes,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::records::GenomeRecord;

/// How diversity is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiversityConfig {
    /// The distance's coefficients.
    pub coefficients: CompatibilityCoefficients,
    /// The clustering threshold (compatibility distance).
    pub threshold: f64,
    /// At most this many genomes enter the mean pairwise distance.
    pub subsample: usize,
    /// The seed of the subsample (mixed with the generation).
    pub seed: u64,
}

impl Default for DiversityConfig {
    fn default() -> Self {
        Self {
            coefficients: CompatibilityCoefficients::default(),
            threshold: COMPATIBILITY_THRESHOLD,
            subsample: 30,
            seed: 0x5eed_d1e5,
        }
    }
}

/// Diversity of the live population after one generation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiversityPoint {
    /// The generation.
    pub generation: u64,
    /// Live robots whose genome is recorded.
    pub live: usize,
    /// Mean pairwise compatibility distance (NaN with fewer than 2).
    pub mean_distance: f64,
    /// Number of genotype clusters (0 for an empty population).
    pub clusters: usize,
}

/// Diversity after each generation in `generations` (the run's
/// `generation` column).
pub fn diversity_over_generations(
    genomes: &[GenomeRecord],
    deaths: &BTreeMap<u64, Vec<u64>>,
    generations: &[f64],
    cfg: &DiversityConfig,
) -> Vec<DiversityPoint> {
    let mut by_birth: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
    for (i, g) in genomes.iter().enumerate() {
        by_birth.entry(g.birth_generation).or_default().push(i);
    }
    let mut alive: BTreeMap<u64, usize> = BTreeMap::new();
    let mut births = by_birth.into_iter().peekable();
    let mut deaths_it = deaths.iter().peekable();
    let mut out = Vec::with_capacity(generations.len());
    for &g in generations {
        let g = g as u64;
        while let Some((_, idx)) = births.next_if(|(b, _)| *b <= g) {
            for i in idx {
                alive.insert(genomes[i].id, i);
            }
        }
        while let Some((_, ids)) = deaths_it.next_if(|(d, _)| **d <= g) {
            for id in ids {
                alive.remove(id);
            }
        }
        let members: Vec<&[ConnGene]> = alive
            .values()
            .map(|&i| genomes[i].conns.as_slice())
            .collect();
        out.push(DiversityPoint {
            generation: g,
            live: members.len(),
            mean_distance: mean_pairwise(&members, g, cfg),
            clusters: clusters(&members, cfg),
        });
    }
    out
}

fn mean_pairwise(members: &[&[ConnGene]], generation: u64, cfg: &DiversityConfig) -> f64 {
    if members.len() < 2 {
        return f64::NAN;
    }
    let picked: Vec<&[ConnGene]> = if members.len() > cfg.subsample.max(2) {
        let mut rng =
            ChaCha8Rng::seed_from_u64(cfg.seed ^ generation.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let mut idx =
            rand::seq::index::sample(&mut rng, members.len(), cfg.subsample.max(2)).into_vec();
        idx.sort_unstable();
        idx.into_iter().map(|i| members[i]).collect()
    } else {
        members.to_vec()
    };
    let mut sum = 0.0;
    let mut pairs = 0usize;
    for (i, a) in picked.iter().enumerate() {
        for b in &picked[i + 1..] {
            sum += compatibility_distance_genes(a, b, &cfg.coefficients);
            pairs += 1;
        }
    }
    sum / pairs as f64
}

fn clusters(members: &[&[ConnGene]], cfg: &DiversityConfig) -> usize {
    let mut representatives: Vec<&[ConnGene]> = Vec::new();
    for m in members {
        if !representatives
            .iter()
            .any(|r| compatibility_distance_genes(r, m, &cfg.coefficients) < cfg.threshold)
        {
            representatives.push(m);
        }
    }
    representatives.len()
}

/// The ids alive after generation `g` (for tests and the run report).
pub fn live_ids(
    genomes: &[GenomeRecord],
    deaths: &BTreeMap<u64, Vec<u64>>,
    g: u64,
) -> BTreeSet<u64> {
    let mut alive: BTreeSet<u64> = genomes
        .iter()
        .filter(|r| r.birth_generation <= g)
        .map(|r| r.id)
        .collect();
    for ids in deaths.range(..=g).map(|(_, ids)| ids) {
        for id in ids {
            alive.remove(id);
        }
    }
    alive
}

#[cfg(test)]
mod tests {
    use super::*;

    fn genome(id: u64, birth: u64, weights: &[f64]) -> GenomeRecord {
        GenomeRecord {
            id,
            birth_generation: birth,
            conns: weights
                .iter()
                .enumerate()
                .map(|(i, &w)| ConnGene {
                    source: 0,
                    target: 5,
                    weight: w,
                    enabled: true,
                    innovation: i as u64,
                })
                .collect(),
        }
    }

    #[test]
    fn live_population_follows_births_and_deaths() {
        // 0, 1 at gen 0; 2 born at 1 and 0 dies at 1; 1 dies at 2.
        let genomes = vec![
            genome(0, 0, &[0.0]),
            genome(1, 0, &[10.0]),
            genome(2, 1, &[0.0, 0.0]),
        ];
        let deaths = BTreeMap::from([(1, vec![0]), (2, vec![1])]);
        let cfg = DiversityConfig::default();
        let d = diversity_over_generations(&genomes, &deaths, &[0.0, 1.0, 2.0], &cfg);
        assert_eq!(d.iter().map(|p| p.live).collect::<Vec<_>>(), [2, 2, 1]);
        // gen 0: matching 1 gene, |0-10| * 0.4 = 4 -> two clusters.
        assert_eq!(d[0].mean_distance, 4.0);
        assert_eq!(d[0].clusters, 2);
        // gen 1: ids 1, 2: 1 excess gene + 0.4 * 10 = 5.
        assert_eq!(d[1].mean_distance, 5.0);
        assert!(d[2].mean_distance.is_nan());
        assert_eq!(d[2].clusters, 1);
        assert_eq!(live_ids(&genomes, &deaths, 1), BTreeSet::from([1, 2]));
    }

    #[test]
    fn subsampling_is_deterministic_and_bounded() {
        let genomes: Vec<_> = (0..200).map(|i| genome(i, 0, &[i as f64 * 0.01])).collect();
        let cfg = DiversityConfig::default();
        let a = diversity_over_generations(&genomes, &BTreeMap::new(), &[0.0], &cfg);
        let b = diversity_over_generations(&genomes, &BTreeMap::new(), &[0.0], &cfg);
        assert_eq!(a, b);
        assert_eq!(a[0].live, 200);
        // all weights within 2 of each other: 0.4 * |dw| < 3 -> one cluster.
        assert_eq!(a[0].clusters, 1);
        assert!(a[0].mean_distance > 0.0 && a[0].mean_distance < 0.8);
    }
}
