//! Death selection (docs/method.md section 7.6).

use config::{DeathConfig, DeathMethod};
use rand::Rng;
use world::{Torus, Vec2};

/// What death selection needs to know of one individual.
#[derive(Debug, Clone, Copy)]
pub struct Mortal {
    /// Individual id (ties broken by it).
    pub id: u64,
    /// Fitness.
    pub fitness: f64,
    /// Generations lived.
    pub age: u32,
    /// Energy.
    pub energy: f64,
    /// Position, m.
    pub position: Vec2,
    /// Whether it reproduced this generation.
    pub parent: bool,
}

/// What robot `b` adds to robot `a`'s local density: exp(-d^2 / (2
/// sigma^2)), d their periodic distance.
pub fn kernel(torus: &Torus, a: Vec2, b: Vec2, sigma: f64) -> f64 {
    let d = torus.distance(a, b);
    (-d * d / (2.0 * sigma * sigma)).exp()
}

/// Local density rho_i = sum over j != i of [`kernel`] (i, j).
pub fn density(torus: &Torus, positions: &[Vec2], i: usize, sigma: f64) -> f64 {
    positions
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != i)
        .map(|(_, &p)| kernel(torus, positions[i], p, sigma))
        .sum()
}

/// P(death) = p_base + p_max (1 - exp(-rho / rho_c)), capped at 1.
pub fn density_death_probability(rho: f64, p_base: f64, p_max: f64, rho_c: f64) -> f64 {
    (p_base + p_max * (1.0 - (-rho / rho_c).exp())).min(1.0)
}

/// Indices (into `pop`) of the individuals that die. `keep` is the N of
/// fitness and age death. Random draws, one per individual in order, only
/// for the probabilistic rules.
pub fn select_deaths(
    cfg: &DeathConfig,
    torus: &Torus,
    pop: &[Mortal],
    keep: usize,
    rng: &mut impl Rng,
) -> Vec<usize> {
    let n = pop.len();
    match cfg.method {
        DeathMethod::Fitness => {
            let mut order: Vec<usize> = (0..n).collect();
            // Best first; NaN ranks last; ties: older id first.
            order.sort_by(|&a, &b| {
                let (fa, fb) = (pop[a].fitness, pop[b].fitness);
                fa.is_nan()
                    .cmp(&fb.is_nan())
                    .then_with(|| fb.partial_cmp(&fa).unwrap_or(std::cmp::Ordering::Equal))
                    .then(pop[a].id.cmp(&pop[b].id))
            });
            sorted(order.split_off(keep.min(n)))
        }
        DeathMethod::Age => {
            let mut order: Vec<usize> = (0..n).collect();
            // Youngest first; ties: the newer (higher) id first.
            order.sort_by(|&a, &b| pop[a].age.cmp(&pop[b].age).then(pop[b].id.cmp(&pop[a].id)));
            sorted(order.split_off(keep.min(n)))
        }
        DeathMethod::ProbabilisticAge => (0..n)
            .filter(|&i| {
                let p = (pop[i].age as f64 / cfg.age_max).min(1.0);
                rng.random::<f64>() < p
            })
            .collect(),
        DeathMethod::Energy => (0..n).filter(|&i| pop[i].energy <= 0.0).collect(),
        DeathMethod::Density => {
            let positions: Vec<Vec2> = pop.iter().map(|m| m.position).collect();
            let d = &cfg.density;
            (0..n)
                .filter(|&i| {
                    let rho = density(torus, &positions, i, d.sigma);
                    let p = density_death_probability(rho, d.p_base, d.p_max, d.rho_c);
                    rng.random::<f64>() < p
                })
                .collect()
        }
        DeathMethod::ParentsDie => (0..n).filter(|&i| pop[i].parent).collect(),
    }
}

fn sorted(mut v: Vec<usize>) -> Vec<usize> {
    v.sort_unstable();
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use config::DensityConfig;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn m(id: u64, fitness: f64, age: u32, energy: f64, x: f64, parent: bool) -> Mortal {
        Mortal {
            id,
            fitness,
            age,
            energy,
            position: [x, 1.0],
            parent,
        }
    }

    fn cfg(method: DeathMethod) -> DeathConfig {
        DeathConfig {
            method,
            ..DeathConfig::default()
        }
    }

    fn rng() -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(5)
    }

    #[test]
    fn density_by_hand() {
        let t = Torus::default();
        // Two neighbours at 3 m (= sigma) and one across the seam at 3 m.
        let pos = [[1.0, 1.0], [4.0, 1.0], [23.0, 1.0], [12.0, 12.0]];
        let rho = density(&t, &pos, 0, 3.0);
        let far = (-(11.0f64.hypot(11.0)).powi(2) / 18.0).exp();
        assert!((rho - (2.0 * (-0.5f64).exp() + far)).abs() < 1e-12, "{rho}");
        // p = 0.01 + 0.1 (1 - exp(-rho / 5))
        let p = density_death_probability(rho, 0.01, 0.1, 5.0);
        assert!((p - (0.01 + 0.1 * (1.0 - (-rho / 5.0).exp()))).abs() < 1e-15);
        assert!((density_death_probability(0.0, 0.01, 0.1, 5.0) - 0.01).abs() < 1e-15);
        assert!((density_death_probability(1e9, 0.01, 0.1, 5.0) - 0.11).abs() < 1e-12);
        assert_eq!(density_death_probability(1e9, 0.5, 0.9, 1.0), 1.0);
    }

    #[test]
    fn fitness_keeps_the_best_n() {
        let t = Torus::default();
        let pop = [
            m(1, 0.5, 0, 1.0, 0.0, false),
            m(2, f64::NAN, 0, 1.0, 0.0, false),
            m(3, 0.9, 0, 1.0, 0.0, false),
            m(4, 0.5, 0, 1.0, 0.0, false),
            m(5, 0.1, 0, 1.0, 0.0, false),
        ];
        // Keep 0.9 (id 3) and the older 0.5 (id 1).
        assert_eq!(
            select_deaths(&cfg(DeathMethod::Fitness), &t, &pop, 2, &mut rng()),
            vec![1, 3, 4]
        );
        assert!(select_deaths(&cfg(DeathMethod::Fitness), &t, &pop, 10, &mut rng()).is_empty());
    }

    #[test]
    fn age_keeps_the_youngest_n() {
        let t = Torus::default();
        let pop = [
            m(1, 0.0, 5, 1.0, 0.0, false),
            m(2, 0.0, 0, 1.0, 0.0, false),
            m(3, 0.0, 2, 1.0, 0.0, false),
            m(4, 0.0, 0, 1.0, 0.0, false),
        ];
        assert_eq!(
            select_deaths(&cfg(DeathMethod::Age), &t, &pop, 2, &mut rng()),
            vec![0, 2]
        );
        // Ties at the cut go to the newer id.
        assert_eq!(
            select_deaths(&cfg(DeathMethod::Age), &t, &pop, 1, &mut rng()),
            vec![0, 1, 2]
        );
    }

    #[test]
    fn probabilistic_age_certain_and_impossible() {
        let t = Torus::default();
        let c = DeathConfig {
            method: DeathMethod::ProbabilisticAge,
            age_max: 4.0,
            ..DeathConfig::default()
        };
        let pop = [
            m(1, 0.0, 0, 1.0, 0.0, false),
            m(2, 0.0, 4, 1.0, 0.0, false),
            m(3, 0.0, 9, 1.0, 0.0, false),
        ];
        for s in 0..20 {
            let mut r = ChaCha8Rng::seed_from_u64(s);
            assert_eq!(select_deaths(&c, &t, &pop, 0, &mut r), vec![1, 2]);
        }
        // Age 2 of age_max 4: about half die.
        let half: Vec<Mortal> = (0..2000).map(|i| m(i, 0.0, 2, 1.0, 0.0, false)).collect();
        let dead = select_deaths(&c, &t, &half, 0, &mut rng()).len();
        assert!((900..1100).contains(&dead), "{dead}");
    }

    #[test]
    fn energy_death_at_zero_or_below() {
        let t = Torus::default();
        let pop = [
            m(1, 0.0, 0, 0.0, 0.0, false),
            m(2, 0.0, 0, 0.1, 0.0, false),
            m(3, 0.0, 0, -5.0, 0.0, false),
        ];
        assert_eq!(
            select_deaths(&cfg(DeathMethod::Energy), &t, &pop, 0, &mut rng()),
            vec![0, 2]
        );
    }

    #[test]
    fn parents_die() {
        let t = Torus::default();
        let pop = [
            m(1, 0.0, 0, 1.0, 0.0, true),
            m(2, 0.0, 0, 1.0, 0.0, false),
            m(3, 0.0, 0, 1.0, 0.0, true),
        ];
        assert_eq!(
            select_deaths(&cfg(DeathMethod::ParentsDie), &t, &pop, 0, &mut rng()),
            vec![0, 2]
        );
    }

    #[test]
    fn density_death_hits_crowds_harder() {
        let t = Torus::default();
        let c = DeathConfig {
            method: DeathMethod::Density,
            density: DensityConfig {
                sigma: 3.0,
                p_base: 0.0,
                p_max: 1.0,
                rho_c: 1.0,
            },
            ..DeathConfig::default()
        };
        // 20 robots in a clump, one alone far away: the loner's rho ~ 0.
        let mut pop: Vec<Mortal> = (0..20)
            .map(|i| m(i, 0.0, 0, 1.0, 5.0 + 0.01 * i as f64, false))
            .collect();
        pop.push(m(99, 0.0, 0, 1.0, 17.5, false));
        let mut clump_deaths = 0;
        let mut loner_deaths = 0;
        for s in 0..50 {
            let dead = select_deaths(&c, &t, &pop, 0, &mut ChaCha8Rng::seed_from_u64(s));
            clump_deaths += dead.iter().filter(|&&i| i < 20).count();
            loner_deaths += dead.iter().filter(|&&i| i == 20).count();
        }
        assert!(clump_deaths > 950, "{clump_deaths}");
        assert_eq!(loner_deaths, 0);
    }
}
