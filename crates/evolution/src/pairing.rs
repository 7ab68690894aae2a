//! Parent selection on the positions at the end of the mating window.

use rand::Rng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};
use world::{Torus, Vec2};

/// Two mates (indices into the population) and their periodic distance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pair {
    /// Index of the first mate.
    pub a: usize,
    /// Index of the second mate.
    pub b: usize,
    /// Periodic distance between them, m.
    pub distance: f64,
    /// Zone the mating happened in (zone pairing only).
    pub zone: Option<usize>,
}

/// Proximity pairing over `candidates` (indices into `positions`): visiting
/// them in a random order, each unpaired individual pairs with its nearest
/// unpaired neighbour within `radius` (ties: the lower index).
pub fn pair_proximity(
    torus: &Torus,
    positions: &[Vec2],
    candidates: &[usize],
    radius: f64,
    paired: &mut [bool],
    rng: &mut impl Rng,
) -> Vec<Pair> {
    let mut order = candidates.to_vec();
    order.shuffle(rng);
    let mut pairs = Vec::new();
    for &i in &order {
        if paired[i] {
            continue;
        }
        let best = candidates
            .iter()
            .copied()
            .filter(|&j| j != i && !paired[j])
            .map(|j| (torus.distance(positions[i], positions[j]), j))
            .filter(|(d, _)| *d <= radius)
            .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        if let Some((d, j)) = best {
            paired[i] = true;
            paired[j] = true;
            pairs.push(Pair {
                a: i,
                b: j,
                distance: d,
                zone: None,
            });
        }
    }
    pairs
}

/// Random pairing: shuffle and pair sequentially, whatever the distance.
pub fn pair_random(torus: &Torus, positions: &[Vec2], rng: &mut impl Rng) -> Vec<Pair> {
    let mut order: Vec<usize> = (0..positions.len()).collect();
    order.shuffle(rng);
    order
        .chunks_exact(2)
        .map(|c| Pair {
            a: c[0],
            b: c[1],
            distance: torus.distance(positions[c[0]], positions[c[1]]),
            zone: None,
        })
        .collect()
}

/// Zone pairing: only individuals within `zone_radius` of a zone centre may
/// mate; each belongs to its nearest zone, and proximity pairing (within
/// `radius`) runs inside each zone, zones in index order.
pub fn pair_zones(
    torus: &Torus,
    positions: &[Vec2],
    zones: &[Vec2],
    zone_radius: f64,
    radius: f64,
    rng: &mut impl Rng,
) -> Vec<Pair> {
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); zones.len()];
    for (i, &p) in positions.iter().enumerate() {
        let nearest = zones
            .iter()
            .enumerate()
            .map(|(k, &c)| (torus.distance(p, c), k))
            .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        if let Some((d, k)) = nearest
            && d <= zone_radius
        {
            members[k].push(i);
        }
    }
    let mut paired = vec![false; positions.len()];
    let mut pairs = Vec::new();
    for (k, m) in members.iter().enumerate() {
        for mut p in pair_proximity(torus, positions, m, radius, &mut paired, rng) {
            p.zone = Some(k);
            pairs.push(p);
        }
    }
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn rng() -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(3)
    }

    #[test]
    fn proximity_pairs_across_the_seam() {
        let t = Torus::default();
        // 0 and 1 are 1 m apart across x = 0; 2 is far from both.
        let pos = [[0.5, 5.0], [24.5, 5.0], [12.0, 5.0]];
        let mut paired = [false; 3];
        let pairs = pair_proximity(&t, &pos, &[0, 1, 2], 10.0, &mut paired, &mut rng());
        assert_eq!(pairs.len(), 1);
        let p = pairs[0];
        assert_eq!((p.a.min(p.b), p.a.max(p.b)), (0, 1));
        assert!((p.distance - 1.0).abs() < 1e-12);
        assert_eq!(paired, [true, true, false]);
    }

    #[test]
    fn proximity_respects_the_radius() {
        let t = Torus::default();
        let pos = [[1.0, 1.0], [4.0, 1.0]];
        let mut paired = [false; 2];
        assert!(pair_proximity(&t, &pos, &[0, 1], 2.0, &mut paired, &mut rng()).is_empty());
        let mut paired = [false; 2];
        assert_eq!(
            pair_proximity(&t, &pos, &[0, 1], 3.0, &mut paired, &mut rng()).len(),
            1
        );
    }

    #[test]
    fn proximity_takes_the_nearest_unpaired() {
        let t = Torus::default();
        // A line: 0 -1m- 1 -1.5m- 2 -1m- 3. Whatever the visiting order, the
        // nearest-unpaired rule yields {0,1} and {2,3}.
        let pos = [[1.0, 1.0], [2.0, 1.0], [3.5, 1.0], [4.5, 1.0]];
        for seed in 0..20 {
            let mut paired = [false; 4];
            let mut r = ChaCha8Rng::seed_from_u64(seed);
            let mut pairs: Vec<(usize, usize)> =
                pair_proximity(&t, &pos, &[0, 1, 2, 3], 10.0, &mut paired, &mut r)
                    .iter()
                    .map(|p| (p.a.min(p.b), p.a.max(p.b)))
                    .collect();
            pairs.sort();
            assert_eq!(pairs, vec![(0, 1), (2, 3)], "seed {seed}");
        }
    }

    #[test]
    fn random_pairs_everyone_but_an_odd_one() {
        let t = Torus::default();
        let pos: Vec<Vec2> = (0..7).map(|i| [i as f64, 0.0]).collect();
        let pairs = pair_random(&t, &pos, &mut rng());
        assert_eq!(pairs.len(), 3);
        let mut seen: Vec<usize> = pairs.iter().flat_map(|p| [p.a, p.b]).collect();
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), 6);
    }

    #[test]
    fn zones_pair_only_inside_zones() {
        let t = Torus::default();
        let zones = [[5.0, 5.0], [20.0, 20.0]];
        let pos = [
            [5.5, 5.0],   // zone 0
            [4.5, 5.0],   // zone 0
            [8.0, 5.0],   // outside (3 m from zone 0)
            [9.0, 5.0],   // outside
            [20.0, 24.9], // outside zone 1 (4.9 m)
            [20.0, 21.0], // zone 1, alone
        ];
        let pairs = pair_zones(&t, &pos, &zones, 2.0, 10.0, &mut rng());
        assert_eq!(pairs.len(), 1);
        assert_eq!(pairs[0].zone, Some(0));
        assert_eq!(
            (pairs[0].a.min(pairs[0].b), pairs[0].a.max(pairs[0].b)),
            (0, 1)
        );
    }
}
