//! Mating-zone placement and relocation.

use rand::Rng;
use world::{Torus, Vec2};

/// Attempts of rejection sampling per zone before settling for the
/// candidate farthest from the other zones.
const ATTEMPTS: usize = 2000;

/// A uniform random position at least `min_distance` (periodic) from every
/// centre in `others`; if none is found in [`ATTEMPTS`] draws, the draw
/// farthest from the others.
fn sample(torus: &Torus, others: &[Vec2], min_distance: f64, rng: &mut impl Rng) -> Vec2 {
    let mut best = ([0.0, 0.0], f64::NEG_INFINITY);
    for _ in 0..ATTEMPTS {
        let c = [
            rng.random_range(0.0..torus.width()),
            rng.random_range(0.0..torus.height()),
        ];
        let gap = others
            .iter()
            .map(|&o| torus.distance(c, o))
            .fold(f64::INFINITY, f64::min);
        if gap >= min_distance {
            return c;
        }
        if gap > best.1 {
            best = (c, gap);
        }
    }
    best.0
}

/// `count` zone centres, uniform over the world, pairwise at least
/// `min_distance` apart.
pub fn place_zones(
    torus: &Torus,
    count: usize,
    min_distance: f64,
    rng: &mut impl Rng,
) -> Vec<Vec2> {
    let mut zones = Vec::with_capacity(count);
    for _ in 0..count {
        let c = sample(torus, &zones, min_distance, rng);
        zones.push(c);
    }
    zones
}

/// Move zone `k` to a new uniform random position, at least `min_distance`
/// from the other zones.
pub fn relocate_zone(
    torus: &Torus,
    zones: &mut [Vec2],
    k: usize,
    min_distance: f64,
    rng: &mut impl Rng,
) {
    let others: Vec<Vec2> = zones
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != k)
        .map(|(_, &c)| c)
        .collect();
    zones[k] = sample(torus, &others, min_distance, rng);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn zones_keep_their_distance() {
        let t = Torus::default();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let zones = place_zones(&t, 15, 4.0, &mut rng);
        assert_eq!(zones.len(), 15);
        for i in 0..zones.len() {
            assert!(t.contains(zones[i]));
            for j in 0..i {
                assert!(t.distance(zones[i], zones[j]) >= 4.0);
            }
        }
    }

    #[test]
    fn relocation_moves_only_that_zone() {
        let t = Torus::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut zones = place_zones(&t, 5, 4.0, &mut rng);
        let before = zones.clone();
        relocate_zone(&t, &mut zones, 2, 4.0, &mut rng);
        for k in [0, 1, 3, 4] {
            assert_eq!(zones[k], before[k]);
        }
        assert_ne!(zones[2], before[2]);
        for j in [0, 1, 3, 4] {
            assert!(t.distance(zones[2], zones[j]) >= 4.0);
        }
    }
}
