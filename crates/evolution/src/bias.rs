//! The movement bias: the world-frame vector given on the 2 direction
//! inputs during the mating window (docs/method.md section 5).

use config::Bias;
use world::{Torus, Vec2};

/// World-frame unit vector (or (0, 0)) for robot `me` under `bias`.
/// `others` are the positions of every robot (including `me` at index
/// `me`); `zones` the zone centres; `assigned` the robot's zone index.
/// Directions follow the shortest periodic displacement.
pub fn bias_vector(
    bias: Bias,
    torus: &Torus,
    me: usize,
    positions: &[Vec2],
    zones: &[Vec2],
    assigned: Option<usize>,
) -> Vec2 {
    bias_vector_with(bias, torus, me, positions, zones, assigned, false)
}

/// Robots nearer than this are not candidates of the nearest-neighbour
/// input under `compat.neighbor_dead_zone`, m (the authors' guard against
/// selecting a robot itself).
pub const DEAD_ZONE_IGNORED: f64 = 0.1;
/// Under `compat.neighbor_dead_zone` the nearest-neighbour input is (0, 0)
/// while the nearest candidate is at most this far, m.
pub const DEAD_ZONE_RADIUS: f64 = 0.5;

/// [`bias_vector`], with `neighbor_dead_zone` (`compat.neighbor_dead_zone`):
/// the nearest-neighbour input ignores robots within
/// [`DEAD_ZONE_IGNORED`] and is (0, 0) while the nearest other one is
/// within [`DEAD_ZONE_RADIUS`].
pub fn bias_vector_with(
    bias: Bias,
    torus: &Torus,
    me: usize,
    positions: &[Vec2],
    zones: &[Vec2],
    assigned: Option<usize>,
    neighbor_dead_zone: bool,
) -> Vec2 {
    let here = positions[me];
    match bias {
        Bias::None => [0.0, 0.0],
        Bias::NearestNeighbor => nearest(
            torus,
            here,
            positions
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != me)
                .map(|(_, p)| *p)
                .filter(|&p| !neighbor_dead_zone || torus.distance(here, p) > DEAD_ZONE_IGNORED),
        )
        .filter(|&p| !neighbor_dead_zone || torus.distance(here, p) > DEAD_ZONE_RADIUS)
        .map_or([0.0, 0.0], |p| torus.direction(here, p)),
        Bias::NearestZone => nearest(torus, here, zones.iter().copied())
            .map_or([0.0, 0.0], |c| torus.direction(here, c)),
        Bias::AssignedZone => assigned
            .and_then(|k| zones.get(k))
            .map_or([0.0, 0.0], |&c| torus.direction(here, c)),
    }
}

fn nearest(torus: &Torus, here: Vec2, points: impl Iterator<Item = Vec2>) -> Option<Vec2> {
    points
        .map(|p| (torus.distance(here, p), p))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, p)| p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_neighbour_across_the_seam() {
        let t = Torus::default();
        let pos = [[0.5, 10.0], [5.0, 10.0], [24.0, 10.0]];
        assert_eq!(
            bias_vector(Bias::NearestNeighbor, &t, 0, &pos, &[], None),
            [-1.0, 0.0]
        );
        assert_eq!(
            bias_vector(Bias::NearestNeighbor, &t, 1, &pos, &[], None),
            [-1.0, 0.0]
        );
    }

    #[test]
    fn the_dead_zone_silences_a_close_neighbour_and_skips_a_coincident_one() {
        let t = Torus::default();
        // The nearest other robot at 0.4 m: silent with the dead zone.
        let pos = [[5.0, 5.0], [5.4, 5.0], [8.0, 5.0]];
        assert_eq!(
            bias_vector_with(Bias::NearestNeighbor, &t, 0, &pos, &[], None, true),
            [0.0, 0.0]
        );
        assert_eq!(
            bias_vector_with(Bias::NearestNeighbor, &t, 0, &pos, &[], None, false),
            [1.0, 0.0]
        );
        // One within 0.1 m is no candidate: the next, 3 m away, is.
        let pos = [[5.0, 5.0], [5.05, 5.0], [5.0, 8.0]];
        assert_eq!(
            bias_vector_with(Bias::NearestNeighbor, &t, 0, &pos, &[], None, true),
            [0.0, 1.0]
        );
        // Zones are not affected.
        assert_eq!(
            bias_vector_with(Bias::NearestZone, &t, 0, &pos, &[[5.2, 5.0]], None, true),
            [1.0, 0.0]
        );
    }

    #[test]
    fn zones_and_none() {
        let t = Torus::default();
        let pos = [[1.0, 1.0]];
        let zones = [[1.0, 24.0], [10.0, 1.0]];
        assert_eq!(
            bias_vector(Bias::NearestZone, &t, 0, &pos, &zones, None),
            [0.0, -1.0]
        );
        assert_eq!(
            bias_vector(Bias::AssignedZone, &t, 0, &pos, &zones, Some(1)),
            [1.0, 0.0]
        );
        assert_eq!(
            bias_vector(Bias::AssignedZone, &t, 0, &pos, &zones, None),
            [0.0, 0.0]
        );
        assert_eq!(
            bias_vector(Bias::None, &t, 0, &pos, &zones, Some(0)),
            [0.0, 0.0]
        );
        assert_eq!(
            bias_vector(Bias::NearestNeighbor, &t, 0, &pos, &zones, None),
            [0.0, 0.0]
        );
    }
}
