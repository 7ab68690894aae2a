//! The fitness formulas of docs/method.md section 6, free of physics.

/// distance: f = |x_end - x_start| (planar torso positions, m).
pub fn distance_fitness(start: [f64; 2], end: [f64; 2]) -> f64 {
    (end[0] - start[0]).hypot(end[1] - start[1])
}

/// The unit vector from `from` toward `target`, or (0, 0) when the two
/// coincide (or are not finite), so callers never divide by zero.
pub fn direction_to_target(from: [f64; 2], target: [f64; 2]) -> [f64; 2] {
    let (dx, dy) = (target[0] - from[0], target[1] - from[1]);
    let len = dx.hypot(dy);
    if len > 0.0 && len.is_finite() {
        [dx / len, dy / len]
    } else {
        [0.0, 0.0]
    }
}

/// The progress bias b = max(0, v . u_target / |v|) with v = end - start
/// and u_target the unit vector from `start` to `target`: the cosine of the
/// angle between the net displacement and the target direction, floored at
/// 0. b = 0 when |v| = 0 or the target is the start.
pub fn progress_bias(start: [f64; 2], end: [f64; 2], target: [f64; 2]) -> f64 {
    let v = [end[0] - start[0], end[1] - start[1]];
    let norm = v[0].hypot(v[1]);
    if !(norm > 0.0 && norm.is_finite()) {
        return 0.0;
    }
    let u = direction_to_target(start, target);
    ((v[0] * u[0] + v[1] * u[1]) / norm).max(0.0)
}

/// directional: f = d_total * (1 + w_progress * b), with `path_length` =
/// d_total the planar path length travelled (m) and b the
/// [`progress_bias`] of the net displacement toward `target` (a world
/// position, m).
pub fn directional_fitness(
    path_length: f64,
    start: [f64; 2],
    end: [f64; 2],
    target: [f64; 2],
    w_progress: f64,
) -> f64 {
    path_length * (1.0 + w_progress * progress_bias(start, end, target))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_is_planar_euclidean() {
        assert_eq!(distance_fitness([1.0, 1.0], [4.0, 5.0]), 5.0);
        assert_eq!(distance_fitness([1.0, 1.0], [1.0, 1.0]), 0.0);
    }

    #[test]
    fn directional_hand_worked_case() {
        // Start (0,0), target (5,0), end (3,4): |v| = 5, v . u = 3, b = 0.6.
        // Path length 8 m, w = 1: f = 8 * 1.6 = 12.8.
        let f = directional_fitness(8.0, [0.0, 0.0], [3.0, 4.0], [5.0, 0.0], 1.0);
        assert!((f - 12.8).abs() < 1e-12, "{f}");
        // w = 0.5: 8 * 1.3 = 10.4.
        let f = directional_fitness(8.0, [0.0, 0.0], [3.0, 4.0], [5.0, 0.0], 0.5);
        assert!((f - 10.4).abs() < 1e-12, "{f}");
        // Away from the target: b = 0, f = d_total.
        let f = directional_fitness(8.0, [0.0, 0.0], [-3.0, 4.0], [5.0, 0.0], 1.0);
        assert_eq!(f, 8.0);
        // Straight at it from a shifted start: b = 1, f = 2 d_total.
        let f = directional_fitness(2.0, [1.0, 1.0], [1.0, 3.0], [1.0, 10.0], 1.0);
        assert!((f - 4.0).abs() < 1e-12, "{f}");
    }

    #[test]
    fn no_displacement_means_no_bias() {
        assert_eq!(progress_bias([2.0, 2.0], [2.0, 2.0], [5.0, 0.0]), 0.0);
        assert_eq!(
            directional_fitness(1.5, [2.0, 2.0], [2.0, 2.0], [5.0, 0.0], 1.0),
            1.5
        );
        // Target on the start: no direction, no bias.
        assert_eq!(progress_bias([0.0, 0.0], [1.0, 0.0], [0.0, 0.0]), 0.0);
    }

    #[test]
    fn direction_to_target_is_unit_or_zero() {
        let d = direction_to_target([1.0, 1.0], [4.0, 5.0]);
        assert!((d[0] - 0.6).abs() < 1e-12 && (d[1] - 0.8).abs() < 1e-12);
        assert_eq!(direction_to_target([1.0, 1.0], [1.0, 1.0]), [0.0, 0.0]);
    }
}
