//! Per-generation statistics (docs/method.md section 10).

use serde::{Deserialize, Serialize};
use world::{Torus, Vec2};

/// The numbers of one finished generation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GenerationStats {
    /// Generation number (1-based; 0 is the initial population).
    pub generation: u32,
    /// Live robots after death selection.
    pub population: usize,
    /// Offspring born this generation.
    pub births: usize,
    /// Individuals that died this generation.
    pub deaths: usize,
    /// Pairs that mated.
    pub matings: usize,
    /// Mean periodic distance between mates, m (NaN without matings).
    pub mean_pair_distance: f64,
    /// Fitness of the live population.
    pub fitness_min: f64,
    /// Mean fitness.
    pub fitness_mean: f64,
    /// Best fitness.
    pub fitness_max: f64,
    /// Population standard deviation of fitness.
    pub fitness_std: f64,
    /// Mean energy (NaN when energy is off).
    pub energy_mean: f64,
    /// Least energy.
    pub energy_min: f64,
    /// Most energy.
    pub energy_max: f64,
    /// Mean pairwise periodic distance between live robots, m.
    pub dispersion: f64,
    /// Share of the robots that ended the window inside a zone.
    pub zone_occupancy: f64,
    /// Isolated evaluations of the generation's newborns that diverged
    /// (non-finite state or fitness) and scored 0.
    pub diverged: usize,
    /// Times the shared arena's physics went unstable in the window (each
    /// time the robots were put back where they stood the step before).
    pub arena_resets: usize,
}

/// (min, mean, max, population std); NaN for an empty slice.
pub(crate) fn summary(values: &[f64]) -> (f64, f64, f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN, f64::NAN);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (min, mean, max, var.sqrt())
}

/// Mean pairwise periodic distance (NaN with fewer than 2 points).
pub(crate) fn dispersion(torus: &Torus, points: &[Vec2]) -> f64 {
    let n = points.len();
    if n < 2 {
        return f64::NAN;
    }
    let mut total = 0.0;
    for i in 0..n {
        for j in i + 1..n {
            total += torus.distance(points[i], points[j]);
        }
    }
    total / (n * (n - 1) / 2) as f64
}

/// Share of `points` within `radius` of any zone centre (NaN without zones
/// or points).
pub(crate) fn zone_occupancy(torus: &Torus, points: &[Vec2], zones: &[Vec2], radius: f64) -> f64 {
    if zones.is_empty() || points.is_empty() {
        return f64::NAN;
    }
    let inside = points
        .iter()
        .filter(|&&p| zones.iter().any(|&c| torus.distance(p, c) <= radius))
        .count();
    inside as f64 / points.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_by_hand() {
        let (min, mean, max, std) = summary(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!((min, mean, max), (1.0, 2.5, 4.0));
        assert!((std - 1.25f64.sqrt()).abs() < 1e-12);
        assert!(summary(&[]).0.is_nan());
    }

    #[test]
    fn dispersion_and_occupancy() {
        let t = Torus::default();
        assert!(
            (dispersion(&t, &[[0.5, 0.0], [24.5, 0.0], [0.5, 2.0]])
                - (1.0 + 2.0 + 5f64.sqrt()) / 3.0)
                .abs()
                < 1e-12
        );
        let occ = zone_occupancy(&t, &[[1.0, 1.0], [10.0, 10.0]], &[[24.5, 1.0]], 2.0);
        assert_eq!(occ, 0.5);
    }
}
