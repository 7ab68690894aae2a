//! Mating-zone placement and relocation.

use config::{ZonePlacement, ZonesConfig};
use rand::Rng;
use world::{Torus, Vec2};

/// Attempts of rejection sampling per zone before settling for the
/// candidate farthest from the other zones.
const ATTEMPTS: usize = 2000;

/// Draws of a relocation in a box before the zone stays where it was (the
/// authors' code).
const BOX_RELOCATION_ATTEMPTS: usize = 100;

/// Where zone centres may lie and how their spacing is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ZoneArea {
    /// Anywhere on the torus, periodic distance (the method).
    Torus(Torus),
    /// Uniform in [lo, hi] on both axes, plain distance
    /// (`zones.placement: box`).
    Box {
        /// Least x and y of a centre, m.
        lo: [f64; 2],
        /// Greatest x and y of a centre, m.
        hi: [f64; 2],
    },
}

impl ZoneArea {
    /// The area `zones` describes in `torus`.
    pub fn of(torus: &Torus, zones: &ZonesConfig) -> Self {
        match zones.placement {
            ZonePlacement::Torus => Self::Torus(*torus),
            ZonePlacement::Box => {
                let inset = zones.margin + zones.radius;
                Self::Box {
                    lo: [inset, inset],
                    hi: [torus.width() - inset, torus.height() - inset],
                }
            }
        }
    }

    fn draw(&self, rng: &mut impl Rng) -> Vec2 {
        match self {
            Self::Torus(t) => [
                rng.random_range(0.0..t.width()),
                rng.random_range(0.0..t.height()),
            ],
            Self::Box { lo, hi } => [
                rng.random_range(lo[0]..=hi[0]),
                rng.random_range(lo[1]..=hi[1]),
            ],
        }
    }

    fn distance(&self, a: Vec2, b: Vec2) -> f64 {
        match self {
            Self::Torus(t) => t.distance(a, b),
            Self::Box { .. } => (a[0] - b[0]).hypot(a[1] - b[1]),
        }
    }

    /// The least distance from `c` to any of `others` (infinite if none).
    fn gap(&self, c: Vec2, others: &[Vec2]) -> f64 {
        others
            .iter()
            .map(|&o| self.distance(c, o))
            .fold(f64::INFINITY, f64::min)
    }
}

/// A uniform random position at least `min_distance` from every centre in
/// `others`; if none is found in [`ATTEMPTS`] draws, the draw farthest from
/// the others.
fn sample(area: &ZoneArea, others: &[Vec2], min_distance: f64, rng: &mut impl Rng) -> Vec2 {
    let mut best = ([0.0, 0.0], f64::NEG_INFINITY);
    for _ in 0..ATTEMPTS {
        let c = area.draw(rng);
        let gap = area.gap(c, others);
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
/// `min_distance` apart (periodic distance).
pub fn place_zones(
    torus: &Torus,
    count: usize,
    min_distance: f64,
    rng: &mut impl Rng,
) -> Vec<Vec2> {
    place_zones_in(&ZoneArea::Torus(*torus), count, min_distance, rng)
}

/// `count` zone centres, uniform over `area`, pairwise at least
/// `min_distance` apart (the area's distance). Where no spaced place is
/// found a zone takes the draw farthest from the others, so there are
/// always `count` (the authors' code places fewer then).
pub fn place_zones_in(
    area: &ZoneArea,
    count: usize,
    min_distance: f64,
    rng: &mut impl Rng,
) -> Vec<Vec2> {
    let mut zones = Vec::with_capacity(count);
    for _ in 0..count {
        let c = sample(area, &zones, min_distance, rng);
        zones.push(c);
    }
    zones
}

/// Move zone `k` to a new uniform random position, at least `min_distance`
/// from the other zones (periodic distance).
pub fn relocate_zone(
    torus: &Torus,
    zones: &mut [Vec2],
    k: usize,
    min_distance: f64,
    rng: &mut impl Rng,
) {
    relocate_zone_in(&ZoneArea::Torus(*torus), zones, k, min_distance, rng);
}

/// Move zone `k` to a new uniform random position in `area`, at least
/// `min_distance` from the other zones. On the torus the farthest of
/// [`ATTEMPTS`] draws is taken when none is spaced; in a box, as in the
/// authors' code, the zone stays where it was after
/// [`BOX_RELOCATION_ATTEMPTS`] draws. Returns whether it moved.
pub fn relocate_zone_in(
    area: &ZoneArea,
    zones: &mut [Vec2],
    k: usize,
    min_distance: f64,
    rng: &mut impl Rng,
) -> bool {
    let others: Vec<Vec2> = zones
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != k)
        .map(|(_, &c)| c)
        .collect();
    match area {
        ZoneArea::Torus(_) => {
            zones[k] = sample(area, &others, min_distance, rng);
            true
        }
        ZoneArea::Box { .. } => {
            for _ in 0..BOX_RELOCATION_ATTEMPTS {
                let c = area.draw(rng);
                if area.gap(c, &others) >= min_distance {
                    zones[k] = c;
                    return true;
                }
            }
            false
        }
    }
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
    fn boxed_zones_stay_in_their_box_spaced_by_plain_distance() {
        let t = Torus::default();
        let cfg = ZonesConfig {
            count: 9,
            radius: 2.0,
            placement: ZonePlacement::Box,
            margin: 1.0,
            ..ZonesConfig::default()
        };
        let area = ZoneArea::of(&t, &cfg);
        assert_eq!(
            area,
            ZoneArea::Box {
                lo: [3.0, 3.0],
                hi: [22.0, 22.0]
            }
        );
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut zones = place_zones_in(&area, 9, 4.0, &mut rng);
        let inside = |c: Vec2| (3.0..=22.0).contains(&c[0]) && (3.0..=22.0).contains(&c[1]);
        for _ in 0..50 {
            for i in 0..zones.len() {
                assert!(inside(zones[i]), "{:?}", zones[i]);
                for j in 0..i {
                    let d = (zones[i][0] - zones[j][0]).hypot(zones[i][1] - zones[j][1]);
                    assert!(d >= 4.0, "{d}");
                }
            }
            assert!(relocate_zone_in(&area, &mut zones, 3, 4.0, &mut rng));
        }
    }

    #[test]
    fn a_boxed_zone_without_a_spaced_place_stays_put() {
        // A 1 m box cannot hold two zones 4 m apart: the second stays.
        let area = ZoneArea::Box {
            lo: [10.0, 10.0],
            hi: [11.0, 11.0],
        };
        let mut zones = vec![[10.5, 10.5], [0.0, 0.0]];
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        assert!(!relocate_zone_in(&area, &mut zones, 1, 4.0, &mut rng));
        assert_eq!(zones[1], [0.0, 0.0]);
        // With no spacing asked it moves into the box.
        assert!(relocate_zone_in(&area, &mut zones, 1, 0.0, &mut rng));
        assert!((10.0..=11.0).contains(&zones[1][0]));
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
