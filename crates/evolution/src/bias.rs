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
                .map(|(_, p)| *p),
        )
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
