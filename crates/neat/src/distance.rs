//! The NEAT compatibility distance between two genomes (Stanley and
//! Miikkulainen 2002, eq. 1), for analysis: genotype diversity and
//! clustering of a population. The evolution itself never uses it (the method's
//! method selects spatially, without speciation).

use crate::genome::{ConnGene, Genome};

/// The coefficients of [`compatibility_distance`]:
/// `delta = c1 * E / N + c2 * D / N + c3 * W_bar`.
///
/// The defaults are the original NEAT paper's (Stanley and Miikkulainen
/// 2002, section 4.1): `c1 = c2 = 1.0`, `c3 = 0.4`, `N` = the gene count of
/// the larger genome, taken as 1 when both have fewer than 20 genes, and a
/// speciation threshold of 3.0 (used by the analysis to count clusters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompatibilityCoefficients {
    /// Weight of the excess genes `E`.
    pub excess: f64,
    /// Weight of the disjoint genes `D`.
    pub disjoint: f64,
    /// Weight of the mean absolute weight difference of matching genes.
    pub weight: f64,
    /// Genomes with fewer genes than this (both) are not normalized
    /// (`N = 1`).
    pub small_genome: usize,
}

impl Default for CompatibilityCoefficients {
    fn default() -> Self {
        Self {
            excess: 1.0,
            disjoint: 1.0,
            weight: 0.4,
            small_genome: 20,
        }
    }
}

/// The speciation threshold of the original NEAT paper: two genomes closer
/// than this are in the same species (cluster).
pub const COMPATIBILITY_THRESHOLD: f64 = 3.0;

/// The compatibility distance between two genomes' connection genes (node
/// genes are implied by them). Both slices must be sorted by innovation, as
/// [`Genome::conns`] is. Disabled genes count like enabled ones: they are
/// part of the genotype. Matching genes are those with equal innovation;
/// the non-matching genes of one genome beyond the other's highest
/// innovation are excess, the others disjoint; `W_bar` is 0 when no gene
/// matches. Symmetric, and 0 for equal gene lists.
pub fn compatibility_distance_genes(
    a: &[ConnGene],
    b: &[ConnGene],
    c: &CompatibilityCoefficients,
) -> f64 {
    let (mut i, mut j) = (0, 0);
    let (mut matching, mut disjoint, mut excess) = (0usize, 0usize, 0usize);
    let mut weight_diff = 0.0;
    let a_max = a.last().map(|g| g.innovation);
    let b_max = b.last().map(|g| g.innovation);
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(x), Some(y)) if x.innovation == y.innovation => {
                matching += 1;
                weight_diff += (x.weight - y.weight).abs();
                i += 1;
                j += 1;
            }
            (Some(x), y) if y.is_none_or(|y| x.innovation < y.innovation) => {
                if b_max.is_none_or(|m| x.innovation > m) {
                    excess += 1;
                } else {
                    disjoint += 1;
                }
                i += 1;
            }
            (_, Some(y)) => {
                if a_max.is_none_or(|m| y.innovation > m) {
                    excess += 1;
                } else {
                    disjoint += 1;
                }
                j += 1;
            }
            (Some(_), None) | (None, None) => {
                unreachable!("invariant: the guard above takes Some(x) when b is exhausted")
            }
        }
    }
    let larger = a.len().max(b.len());
    let n = if larger < c.small_genome {
        1.0
    } else {
        larger as f64
    };
    let w_bar = if matching == 0 {
        0.0
    } else {
        weight_diff / matching as f64
    };
    c.excess * excess as f64 / n + c.disjoint * disjoint as f64 / n + c.weight * w_bar
}

/// [`compatibility_distance_genes`] of two genomes.
pub fn compatibility_distance(a: &Genome, b: &Genome, c: &CompatibilityCoefficients) -> f64 {
    compatibility_distance_genes(a.conns(), b.conns(), c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gene(innovation: u64, weight: f64) -> ConnGene {
        ConnGene {
            source: 0,
            target: 5,
            weight,
            enabled: true,
            innovation,
        }
    }

    #[test]
    fn equal_genomes_are_at_distance_zero() {
        let a = [gene(0, 0.5), gene(3, -1.0)];
        let c = CompatibilityCoefficients::default();
        assert_eq!(compatibility_distance_genes(&a, &a, &c), 0.0);
        assert_eq!(compatibility_distance_genes(&[], &[], &c), 0.0);
    }

    #[test]
    fn excess_disjoint_and_weights_are_counted_as_in_the_paper() {
        // a: 0 1 2 . 4       b: 0 . 2 3 . 5 6
        // matching 0, 2; disjoint 1, 3, 4; excess 5, 6.
        let a = [gene(0, 1.0), gene(1, 0.0), gene(2, 0.5), gene(4, 0.0)];
        let b = [
            gene(0, 0.0),
            gene(2, -0.5),
            gene(3, 0.0),
            gene(5, 0.0),
            gene(6, 0.0),
        ];
        let c = CompatibilityCoefficients {
            excess: 2.0,
            disjoint: 1.0,
            weight: 0.5,
            small_genome: 20,
        };
        let d = compatibility_distance_genes(&a, &b, &c);
        // 2 * 2 + 1 * 3 + 0.5 * (1 + 1) / 2
        assert_eq!(d, 7.5);
        assert_eq!(compatibility_distance_genes(&b, &a, &c), d);
    }

    #[test]
    fn large_genomes_are_normalized_by_the_larger_gene_count() {
        let a: Vec<_> = (0..20).map(|i| gene(i, 0.0)).collect();
        let b: Vec<_> = (0..25).map(|i| gene(i, 0.0)).collect();
        let d = compatibility_distance_genes(&a, &b, &CompatibilityCoefficients::default());
        assert_eq!(d, 5.0 / 25.0);
    }
}
