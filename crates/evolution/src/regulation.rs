//! Population regulation beyond the paper (`regulation` in the config):
//! the rules of its operators as pure functions, applied by the
//! engine in its generation step. With every operator off the engine draws
//! and computes exactly what it did without them.

use config::{ContestConfig, FecundityConfig, ForagingConfig, HomeostasisConfig};
use serde::{Deserialize, Serialize};
use world::{Torus, Vec2};

use crate::death::kernel;
use crate::pairing::Pair;

/// What regulation carries from one generation to the next (in
/// [`crate::EngineState`]; absent from checkpoints written before it).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct RegulationState {
    /// The mating cost the homeostat set for the next generation (None:
    /// `energy.mating_cost`).
    pub mating_cost: Option<f64>,
    /// The homeostat's sum of errors so far.
    pub integral: f64,
}

/// Metres walked along `start`, the window's trajectory samples, `end`
/// (each step the shortest periodic displacement).
pub fn walked(torus: &Torus, start: Vec2, samples: &[Vec2], end: Vec2) -> f64 {
    let mut total = 0.0;
    let mut at = start;
    for &p in samples.iter().chain(std::iter::once(&end)) {
        let d = torus.displacement(at, p);
        total += d[0].hypot(d[1]);
        at = p;
    }
    total
}

/// Foraging: the energy one robot gains for walking `metres`.
pub fn foraging_gain(cfg: &ForagingConfig, metres: f64) -> f64 {
    (cfg.gain_per_m * metres).min(cfg.max_gain)
}

/// The zone a pair belongs to: the one it mated in, else the nearest zone
/// whose disc (`radius`) holds the pair's midpoint.
fn zone_of(
    torus: &Torus,
    p: &Pair,
    positions: &[Vec2],
    zones: &[Vec2],
    radius: f64,
) -> Option<usize> {
    if p.zone.is_some() {
        return p.zone;
    }
    let (a, b) = (positions[p.a], positions[p.b]);
    let half = torus.displacement(a, b);
    let mid = torus.wrap([a[0] + 0.5 * half[0], a[1] + 0.5 * half[1]]);
    zones
        .iter()
        .enumerate()
        .map(|(k, &z)| (k, torus.distance(mid, z)))
        .filter(|&(_, d)| d <= radius)
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(k, _)| k)
}

/// Zone carrying capacity: keeps, in pairing order, at most `capacity`
/// pairs per zone (pairs outside every zone are kept); 0 keeps all.
pub fn cap_zone_matings(
    torus: &Torus,
    pairs: Vec<Pair>,
    positions: &[Vec2],
    zones: &[Vec2],
    radius: f64,
    capacity: usize,
) -> Vec<Pair> {
    if capacity == 0 || zones.is_empty() {
        return pairs;
    }
    let mut hosted = vec![0usize; zones.len()];
    pairs
        .into_iter()
        .filter(|p| match zone_of(torus, p, positions, zones, radius) {
            Some(k) if hosted[k] >= capacity => false,
            Some(k) => {
                hosted[k] += 1;
                true
            }
            None => true,
        })
        .collect()
}

/// Density-dependent fecundity: `mean * max(0, 1 - rho / capacity)`
/// offspring, rounded down, plus one more when `u` (uniform in [0, 1)) is
/// below the fractional part.
pub fn offspring_count(cfg: &FecundityConfig, mean: usize, rho: f64, u: f64) -> usize {
    let f = mean as f64 * (1.0 - rho / cfg.capacity).max(0.0);
    let whole = f.floor();
    whole as usize + usize::from(u < f - whole)
}

/// Contest competition: the indices (into `positions`, sorted) of the
/// robots that lose. `scores[i]` is robot i's score (metres walked,
/// energy or fitness), None for one that cannot lose (a newborn scored by
/// metres walked), which still takes up room. The others are taken lowest
/// score first (NaN lowest; ties: lower `ids` first); each dies when its
/// density over those still alive is above `cfg.capacity`, so a crowd
/// thins from its weakest until every robot left in it that can lose has
/// room.
pub fn contest_losers(
    cfg: &ContestConfig,
    torus: &Torus,
    positions: &[Vec2],
    scores: &[Option<f64>],
    ids: &[u64],
    sigma: f64,
) -> Vec<usize> {
    let n = positions.len();
    let key = |i: usize| {
        scores[i]
            .filter(|s| !s.is_nan())
            .unwrap_or(f64::NEG_INFINITY)
    };
    let mut order: Vec<usize> = (0..n).filter(|&i| scores[i].is_some()).collect();
    order.sort_by(|&a, &b| key(a).total_cmp(&key(b)).then(ids[a].cmp(&ids[b])));
    let mut alive = vec![true; n];
    for i in order {
        let rho: f64 = (0..n)
            .filter(|&j| j != i && alive[j])
            .map(|j| kernel(torus, positions[i], positions[j], sigma))
            .sum();
        if rho > cfg.capacity {
            alive[i] = false;
        }
    }
    (0..n).filter(|&i| !alive[i]).collect()
}

/// The homeostat after a death selection left `size` robots: the mating
/// cost of the next generation (`base` is `energy.mating_cost`). The sum of
/// errors does not grow while the cost is clamped (no wind-up).
pub fn homeostat(
    cfg: &HomeostasisConfig,
    base: f64,
    size: usize,
    state: &mut RegulationState,
) -> f64 {
    let error = cfg.target as f64 - size as f64;
    let raw = |integral: f64| base - cfg.kp * error - cfg.ki * integral;
    let integral = state.integral + error;
    let cost = raw(integral);
    let clamped = cost.clamp(cfg.min_cost, cfg.max_cost);
    if clamped == cost {
        state.integral = integral;
    }
    let cost = raw(state.integral).clamp(cfg.min_cost, cfg.max_cost);
    state.mating_cost = Some(cost);
    cost
}

#[cfg(test)]
mod tests {
    use super::*;

    fn torus() -> Torus {
        Torus::new(25.0, 25.0).unwrap()
    }

    fn pair(a: usize, b: usize, zone: Option<usize>) -> Pair {
        Pair {
            a,
            b,
            distance: 0.0,
            zone,
        }
    }

    #[test]
    fn walked_sums_periodic_steps() {
        // 3 m east, then 4 m north across the boundary (24.0 -> 3.0 is
        // 4 m the short way), then back 5 m on the diagonal.
        let t = torus();
        let d = walked(
            &t,
            [1.0, 24.0],
            &[[4.0, 24.0], [4.0, 3.0]],
            [1.0, -1.0 + 0.0],
        );
        assert!((d - (3.0 + 4.0 + 5.0)).abs() < 1e-12, "{d}");
        assert_eq!(walked(&t, [2.0, 2.0], &[], [2.0, 2.0]), 0.0);
    }

    #[test]
    fn foraging_gain_is_linear_then_capped() {
        let cfg = ForagingConfig {
            enabled: true,
            gain_per_m: 10.0,
            max_gain: 30.0,
            mating_threshold: 50.0,
        };
        assert_eq!(foraging_gain(&cfg, 0.0), 0.0);
        assert_eq!(foraging_gain(&cfg, 1.5), 15.0);
        assert_eq!(foraging_gain(&cfg, 7.0), 30.0);
    }

    #[test]
    fn a_zone_hosts_at_most_capacity_matings_in_pairing_order() {
        let t = torus();
        let zones = [[5.0, 5.0], [20.0, 20.0]];
        // Pairs 0..3 mated in zone 0 (zone pairing), pair 3 has its
        // midpoint (across the boundary, at (0, 20)) in no zone, pairs 4
        // and 5 have theirs at (20, 20.5) in zone 1.
        let positions = [[24.0, 20.0], [1.0, 20.0], [19.0, 20.5], [21.0, 20.5]];
        let pairs = vec![
            pair(0, 1, Some(0)),
            pair(2, 3, Some(0)),
            pair(0, 1, Some(0)),
            pair(0, 1, None),
            pair(2, 3, None),
            pair(3, 2, None),
        ];
        let kept = cap_zone_matings(&t, pairs.clone(), &positions, &zones, 3.0, 2);
        assert_eq!(kept, vec![pairs[0], pairs[1], pairs[3], pairs[4], pairs[5]]);
        let kept = cap_zone_matings(&t, pairs.clone(), &positions, &zones, 3.0, 1);
        assert_eq!(kept, vec![pairs[0], pairs[3], pairs[4]]);
        assert_eq!(
            cap_zone_matings(&t, pairs.clone(), &positions, &zones, 3.0, 0),
            pairs
        );
    }

    #[test]
    fn fecundity_falls_with_density_and_rounds_stochastically() {
        let cfg = FecundityConfig {
            enabled: true,
            capacity: 4.0,
        };
        // rho 0: the full 2; rho 1: 1.5 -> 1 or 2; rho >= 4: none.
        assert_eq!(offspring_count(&cfg, 2, 0.0, 0.99), 2);
        assert_eq!(offspring_count(&cfg, 2, 1.0, 0.49), 2);
        assert_eq!(offspring_count(&cfg, 2, 1.0, 0.5), 1);
        assert_eq!(offspring_count(&cfg, 2, 4.0, 0.0), 0);
        assert_eq!(offspring_count(&cfg, 2, 9.0, 0.0), 0);
        // The mean over u is the expected count.
        let n = 1000;
        let total: usize = (0..n)
            .map(|i| offspring_count(&cfg, 2, 1.0, (i as f64 + 0.5) / n as f64))
            .sum();
        assert_eq!(total, 1500);
    }

    #[test]
    fn a_contest_thins_a_crowd_from_its_weakest_walker_and_spares_newborns() {
        let t = torus();
        let cfg = ContestConfig {
            enabled: true,
            capacity: 1.5,
            ..ContestConfig::default()
        };
        let k = |d: f64| (-d * d / 18.0_f64).exp();
        // A crowd of four at one spot (0..3, one of them a newborn), a
        // pair 10 m away (4, 5) and a loner across the boundary (6).
        let positions = [
            [5.0, 5.0],
            [5.0, 5.0],
            [5.0, 5.0],
            [5.0, 5.0],
            [15.0, 5.0],
            [15.0, 6.0],
            [24.5, 24.5],
        ];
        let walked = [
            Some(2.0),
            Some(0.5),
            None,
            Some(0.5),
            Some(0.1),
            Some(3.0),
            Some(0.0),
        ];
        let ids = [10, 11, 12, 9, 20, 21, 30];
        // In the crowd rho = 3 (plus the far ones' tails): 3 (id 9) and 1
        // (id 11) walked least, 3 first by id; after both, robot 0 and the
        // newborn have rho = 1 + tails < 1.5 and stay. The pair has rho
        // k(1) + tails < 1.5 and the loner none to speak of.
        assert_eq!(
            contest_losers(&cfg, &t, &positions, &walked, &ids, 3.0),
            vec![1, 3]
        );
        assert!(k(1.0) < 1.5 && k(10.0) < 0.01);
        // A newborn never loses: a crowd of newborns stays whole, and the
        // walker among them goes.
        let walked = [None, None, None, Some(5.0), None, None, None];
        assert_eq!(
            contest_losers(&cfg, &t, &positions, &walked, &ids, 3.0),
            vec![3]
        );
        // With room for all (K = 10) nobody dies.
        let roomy = ContestConfig {
            enabled: true,
            capacity: 10.0,
            ..ContestConfig::default()
        };
        assert!(contest_losers(&roomy, &t, &positions, &[Some(0.0); 7], &ids, 3.0).is_empty());
        // Equal scores: the lower id goes first. Two at one spot with
        // K = 0.5: only id 9 (index 1) dies; with K = 1 (rho = 1, not
        // above it) neither does.
        let two = [[5.0, 5.0], [5.0, 5.0]];
        let half = ContestConfig {
            enabled: true,
            capacity: 0.5,
            ..ContestConfig::default()
        };
        assert_eq!(
            contest_losers(&half, &t, &two, &[Some(1.0); 2], &[11, 9], 3.0),
            vec![1]
        );
        let one = ContestConfig {
            capacity: 1.0,
            ..half
        };
        assert!(contest_losers(&one, &t, &two, &[Some(1.0); 2], &[11, 9], 3.0).is_empty());
        // A NaN score is the lowest: it goes before a walker of 0 m.
        let walked = [Some(0.0), Some(f64::NAN), None, None, None, None, None];
        let crowd = [[5.0, 5.0]; 7];
        let k4 = ContestConfig {
            enabled: true,
            capacity: 5.5,
            ..ContestConfig::default()
        };
        assert_eq!(contest_losers(&k4, &t, &crowd, &walked, &ids, 3.0), vec![1]);
    }

    #[test]
    fn the_homeostat_is_a_clamped_pi_controller_without_windup() {
        let cfg = HomeostasisConfig {
            enabled: true,
            target: 30,
            kp: 1.0,
            ki: 0.5,
            min_cost: 0.0,
            max_cost: 100.0,
        };
        let mut s = RegulationState::default();
        // 10 too few: e = 10, I = 10 -> 25 - 10 - 5 = 10.
        assert_eq!(homeostat(&cfg, 25.0, 20, &mut s), 10.0);
        assert_eq!((s.integral, s.mating_cost), (10.0, Some(10.0)));
        // On target: e = 0, I = 10 -> 25 - 0 - 5 = 20.
        assert_eq!(homeostat(&cfg, 25.0, 30, &mut s), 20.0);
        // 30 too few would give 25 - 30 - 20 < 0: clamped to 0, and the
        // sum stays at 10 (no wind-up).
        assert_eq!(homeostat(&cfg, 25.0, 0, &mut s), 0.0);
        assert_eq!(s.integral, 10.0);
        // 20 too many: e = -20, I = -10 -> 25 + 20 + 5 = 50.
        assert_eq!(homeostat(&cfg, 25.0, 50, &mut s), 50.0);
        assert_eq!(s.integral, -10.0);
    }
}
