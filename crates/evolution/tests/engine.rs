//! The generation loop against fake ports: bookkeeping, relocation,
//! termination, determinism and checkpoint round trips.

use config::{DeathMethod, ExperimentConfig, PairingMethod, Relocation, from_yaml};
use evolution::{
    Engine, EngineError, EngineState, EvalPurpose, Evaluate, MatingWindow, Outcome, WindowOutcome,
    WindowSpec,
};
use neat::Genome;

mod common;
use common::FakeEval;

/// Moves every robot to a scripted place: `place(index, spec)`.
struct FakeWindow<F: FnMut(usize, &WindowSpec<'_>) -> [f64; 2]>(F);

impl<F: FnMut(usize, &WindowSpec<'_>) -> [f64; 2]> MatingWindow for FakeWindow<F> {
    fn run(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError> {
        let positions: Vec<[f64; 2]> = (0..spec.robots.len()).map(|i| (self.0)(i, spec)).collect();
        Ok(WindowOutcome {
            yaws: vec![0.0; positions.len()],
            trajectories: positions.iter().map(|&p| vec![p]).collect(),
            positions,
            arena_resets: 0,
        })
    }
}

fn config(yaml: &str) -> ExperimentConfig {
    from_yaml("test.yaml", yaml, &[]).expect("valid test config")
}

/// Everyone stays where they are.
fn stay() -> FakeWindow<impl FnMut(usize, &WindowSpec<'_>) -> [f64; 2]> {
    FakeWindow(|i, spec: &WindowSpec<'_>| spec.robots[i].position)
}

#[test]
fn same_seed_same_run() {
    let yaml =
        "population: {initial: 12, min: 2, max: 100}\ngenerations: 5\npairing: {radius: 8}\n";
    let run = || {
        let (mut e, _) = Engine::new(config(yaml), &mut FakeEval).expect("init");
        let mut rows = Vec::new();
        while e.outcome().is_none() {
            rows.push(e.step(&mut FakeEval, &mut stay()).expect("step").stats);
        }
        (
            serde_json::to_string(e.state()).expect("json"),
            format!("{rows:?}"),
        )
    };
    assert_eq!(run(), run());
    let other = {
        let mut c = config(yaml);
        c.seed = 2;
        let (e, _) = Engine::new(c, &mut FakeEval).expect("init");
        serde_json::to_string(e.state()).expect("json")
    };
    assert_ne!(run().0, other);
}

#[test]
fn energy_bookkeeping() {
    // Everyone gathers at one point: with proximity pairing all pair up.
    let c = config(
        "population: {initial: 6, min: 1, max: 100}\ngenerations: 3\n\
         energy: {enabled: true, initial: 100, depletion: 5, mating_cost: 10}\n\
         death: {method: energy}\nreproduction: {offspring_per_pair: 2}\n",
    );
    let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
    let r = e
        .step(
            &mut FakeEval,
            &mut FakeWindow(|i, _: &WindowSpec<'_>| [5.0 + 0.01 * i as f64, 5.0]),
        )
        .expect("step");
    assert_eq!(r.stats.matings, 3);
    assert_eq!(r.stats.births, 6);
    assert_eq!(r.stats.deaths, 0);
    let pop = &e.state().population;
    assert_eq!(pop.len(), 12);
    for ind in pop {
        let want = if ind.birth_generation == 0 {
            100.0 - 5.0 - 10.0
        } else {
            100.0
        };
        assert_eq!(ind.energy, want, "individual {}", ind.id);
    }
    assert_eq!(r.stats.energy_min, 85.0);
    assert_eq!(r.stats.energy_max, 100.0);
    assert_eq!(r.stats.energy_mean, (6.0 * 85.0 + 6.0 * 100.0) / 12.0);
    // A negative cost restores energy.
    let c = config(
        "population: {initial: 2, min: 1, max: 100}\ngenerations: 3\n\
         energy: {enabled: true, initial: 50, depletion: 5, mating_cost: -20}\ndeath: {method: energy}\n",
    );
    let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
    e.step(
        &mut FakeEval,
        &mut FakeWindow(|i, _: &WindowSpec<'_>| [5.0 + 0.1 * i as f64, 5.0]),
    )
    .expect("step");
    let parents: Vec<f64> = e
        .state()
        .population
        .iter()
        .filter(|i| i.birth_generation == 0)
        .map(|i| i.energy)
        .collect();
    assert_eq!(parents, vec![65.0, 65.0]);
}

#[test]
fn energy_death_removes_the_exhausted() {
    let c = config(
        "population: {initial: 4, min: 1, max: 100}\ngenerations: 10\n\
         energy: {enabled: true, initial: 10, depletion: 6, mating_cost: 0}\ndeath: {method: energy}\n\
         pairing: {radius: 0.001}\n",
    );
    let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
    // Far apart: nobody mates; 10 - 6 = 4 after one generation, -2 after two.
    let far = |i: usize, _: &WindowSpec<'_>| [1.0 + 5.0 * i as f64, 1.0];
    assert_eq!(
        e.step(&mut FakeEval, &mut FakeWindow(far))
            .expect("step")
            .stats
            .deaths,
        0
    );
    let r = e.step(&mut FakeEval, &mut FakeWindow(far)).expect("step");
    assert_eq!(r.stats.deaths, 4);
    assert_eq!(r.outcome, Some(Outcome::Extinct));
    assert!(matches!(
        e.step(&mut FakeEval, &mut stay()),
        Err(EngineError::Finished(Outcome::Extinct))
    ));
}

#[test]
fn event_driven_relocation_moves_only_zones_with_a_mating() {
    let mut c = config(
        "population: {initial: 6, min: 1, max: 100}\ngenerations: 5\n\
         pairing: {method: zones, radius: 10}\nzones: {count: 3, radius: 2, min_distance: 4, relocation: event}\n",
    );
    c.death.method = DeathMethod::Fitness;
    let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
    let zones = e.state().zones.clone();
    let z0 = zones[0];
    let z2 = zones[2];
    // Robots 0 and 1 end inside zone 0, robot 2 alone in zone 2, the rest
    // in no zone at all (far from every centre).
    let far_from_zones = {
        let t = world::Torus::default();
        let mut p = [0.0, 0.0];
        'search: for x in 0..25 {
            for y in 0..25 {
                let q = [x as f64 + 0.5, y as f64 + 0.5];
                if zones.iter().all(|&c| t.distance(q, c) > 6.0) {
                    p = q;
                    break 'search;
                }
            }
        }
        p
    };
    let place = move |i: usize, _: &WindowSpec<'_>| match i {
        0 => [z0[0], z0[1]],
        1 => world::Torus::default().wrap([z0[0] + 0.5, z0[1]]),
        2 => z2,
        _ => far_from_zones,
    };
    let r = e.step(&mut FakeEval, &mut FakeWindow(place)).expect("step");
    assert_eq!(r.stats.matings, 1);
    assert_eq!(r.matings[0].3, Some(0));
    assert_eq!(r.moved_zones, vec![0]);
    assert_ne!(e.state().zones[0], zones[0]);
    assert_eq!(e.state().zones[1], zones[1]);
    assert_eq!(e.state().zones[2], zones[2]);
    assert_eq!(r.stats.zone_occupancy, 0.5);
}

#[test]
fn interval_relocation_moves_every_zone_on_schedule() {
    let c = config(
        "population: {initial: 4, min: 1, max: 100}\ngenerations: 5\n\
         zones: {count: 2, relocation: interval, interval: 2}\n",
    );
    let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
    let z = e.state().zones.clone();
    assert!(
        e.step(&mut FakeEval, &mut stay())
            .expect("gen 1")
            .moved_zones
            .is_empty()
    );
    assert_eq!(e.state().zones, z);
    assert_eq!(
        e.step(&mut FakeEval, &mut stay())
            .expect("gen 2")
            .moved_zones,
        vec![0, 1]
    );
    assert_ne!(e.state().zones[0], z[0]);
    assert_ne!(e.state().zones[1], z[1]);
}

#[test]
fn fitness_death_holds_the_size_and_runs_to_completion() {
    let c = config(
        "population: {initial: 8, min: 2, max: 100}\ngenerations: 4\npairing: {method: random}\n",
    );
    let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
    let mut last = None;
    for g in 1..=4 {
        let r = e.step(&mut FakeEval, &mut stay()).expect("step");
        assert_eq!(r.stats.generation, g);
        assert_eq!(r.stats.population, 8);
        assert_eq!(r.stats.matings, 4);
        assert_eq!(r.stats.births, 8);
        assert_eq!(r.stats.deaths, 8);
        last = r.outcome;
    }
    assert_eq!(last, Some(Outcome::Completed));
}

#[test]
fn parents_die_and_explosion() {
    // Everyone pairs; parents die; 2 offspring per pair: the size holds.
    let c = config(
        "population: {initial: 6, min: 2, max: 20}\ngenerations: 5\ndeath: {method: parents_die}\n",
    );
    let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
    let r = e
        .step(
            &mut FakeEval,
            &mut FakeWindow(|i, _: &WindowSpec<'_>| [3.0 + 0.01 * i as f64, 3.0]),
        )
        .expect("step");
    assert_eq!(
        (r.stats.population, r.stats.deaths, r.stats.births),
        (6, 6, 6)
    );
    assert!(e.state().population.iter().all(|i| i.birth_generation == 1));
    // Age death with 4 offspring per pair and a generous keep: explodes.
    let mut c = config(
        "population: {initial: 6, min: 2, max: 10}\ngenerations: 5\nreproduction: {offspring_per_pair: 4}\n",
    );
    c.death.method = DeathMethod::ProbabilisticAge;
    c.death.age_max = 1000.0;
    let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
    let r = e
        .step(
            &mut FakeEval,
            &mut FakeWindow(|i, _: &WindowSpec<'_>| [3.0 + 0.01 * i as f64, 3.0]),
        )
        .expect("step");
    // 6 parents + 12 offspring = 18 >= 10: exploded before death
    // selection, everyone still counted.
    assert_eq!(r.outcome, Some(Outcome::Exploded));
    assert_eq!(
        (r.stats.population, r.stats.births, r.stats.deaths),
        (18, 12, 0)
    );
    assert_eq!(e.state().population.len(), 18);
}

/// Robots `2k` and `2k + 1` (k < pairs) stand 1 cm apart at grid point k;
/// every other robot alone at its own grid point; grid points 3 m apart.
fn pairs_then_loners(pairs: usize) -> impl FnMut(usize, &WindowSpec<'_>) -> [f64; 2] {
    move |i: usize, _: &WindowSpec<'_>| {
        let (point, offset) = if i < 2 * pairs {
            (i / 2, 0.01 * (i % 2) as f64)
        } else {
            (i - pairs, 0.0)
        };
        [
            0.5 + 3.0 * (point % 8) as f64 + offset,
            0.5 + 3.0 * (point / 8) as f64,
        ]
    }
}

#[test]
fn explosion_counts_parents_plus_offspring_before_death() {
    // 60 robots, 20 pairs of 2 offspring: 60 + 40 = 100 >= 100, exploded
    // in that generation, with population 100 and no deaths in its row.
    let yaml = "population: {initial: 60, max: 100}\ngenerations: 5\npairing: {radius: 0.5}\n";
    let (mut e, _) = Engine::new(config(yaml), &mut FakeEval).expect("init");
    let r = e
        .step(&mut FakeEval, &mut FakeWindow(pairs_then_loners(20)))
        .expect("step");
    assert_eq!(r.stats.matings, 20);
    assert_eq!(r.outcome, Some(Outcome::Exploded));
    assert_eq!(
        (r.stats.population, r.stats.births, r.stats.deaths),
        (100, 40, 0)
    );
    assert!(r.deaths.is_empty());
    assert_eq!(e.outcome(), Some(Outcome::Exploded));
    // 19 pairs: 60 + 38 = 98 < 100, fitness death brings it back to 60.
    let (mut e, _) = Engine::new(config(yaml), &mut FakeEval).expect("init");
    let r = e
        .step(&mut FakeEval, &mut FakeWindow(pairs_then_loners(19)))
        .expect("step");
    assert_eq!(r.outcome, None);
    assert_eq!(
        (r.stats.population, r.stats.births, r.stats.deaths),
        (60, 38, 38)
    );
}

#[test]
fn ninety_nine_without_offspring_does_not_explode() {
    let yaml = "population: {initial: 99, max: 100}\ngenerations: 2\npairing: {radius: 0.001}\n";
    let (mut e, _) = Engine::new(config(yaml), &mut FakeEval).expect("init");
    // The initial robots stand >= 1 m apart: nobody pairs within 1 mm.
    let r = e.step(&mut FakeEval, &mut stay()).expect("step");
    assert_eq!((r.stats.matings, r.stats.population), (0, 99));
    assert_eq!(r.outcome, None);
    let r = e.step(&mut FakeEval, &mut stay()).expect("step");
    assert_eq!(r.outcome, Some(Outcome::Completed));
}

#[test]
fn extinction_is_an_empty_population_by_default() {
    let c = config("population: {initial: 4}\n");
    assert_eq!(c.population.min, 1);
    assert_eq!(c.population.max, 100);
    // Two robots that never pair, both certain to die at age 1: the
    // population after death selection is empty, 0 < 1, extinct.
    let c = config(
        "population: {initial: 2}\ngenerations: 5\ndeath: {method: probabilistic_age, age_max: 0.5}\n\
         pairing: {radius: 0.001}\n",
    );
    let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
    // Age 1 after the first window: P(death) = min(1 / 0.5, 1) = 1.
    let r = e.step(&mut FakeEval, &mut stay()).expect("step");
    assert_eq!((r.stats.population, r.stats.deaths), (0, 2));
    assert_eq!(r.outcome, Some(Outcome::Extinct));
}

/// Scores like [`FakeEval`] but reports every genome whose first weight is
/// negative as diverged (NaN), as the physics ports do.
struct DivergingEval;

impl Evaluate for DivergingEval {
    fn evaluate(
        &mut self,
        genomes: &[&Genome],
        _purpose: EvalPurpose,
    ) -> Result<Vec<f64>, EngineError> {
        Ok(genomes
            .iter()
            .map(|g| {
                if g.conns()[0].weight < 0.0 {
                    f64::NAN
                } else {
                    g.conns().iter().map(|c| c.weight.abs()).sum()
                }
            })
            .collect())
    }
}

#[test]
fn a_diverged_evaluation_scores_zero_and_is_counted() {
    let yaml = "population: {initial: 12}\ngenerations: 3\npairing: {method: random}\n";
    let (mut e, _) = Engine::new(config(yaml), &mut DivergingEval).expect("init");
    let bad: Vec<u64> = e
        .state()
        .population
        .iter()
        .filter(|i| i.genome.conns()[0].weight < 0.0)
        .map(|i| i.id)
        .collect();
    assert!(!bad.is_empty(), "seed 1 draws some negative first weights");
    assert_eq!(e.initial_diverged(), bad.as_slice());
    assert_eq!(e.initial_stats().diverged, bad.len());
    for ind in &e.state().population {
        assert!(ind.fitness.is_finite());
        if bad.contains(&ind.id) {
            assert_eq!(ind.fitness, 0.0);
        }
    }
    let r = e.step(&mut DivergingEval, &mut stay()).expect("step");
    let want: Vec<u64> = r
        .births
        .iter()
        .filter(|b| b.genome.conns()[0].weight < 0.0)
        .map(|b| b.id)
        .collect();
    assert_eq!(r.diverged, want);
    assert_eq!(r.stats.diverged, want.len());
    assert!(r.births.iter().all(|b| b.fitness.is_finite()));
    assert!(r.stats.fitness_mean.is_finite());
}

#[test]
fn arena_resets_reach_the_generation_row() {
    struct Unstable;
    impl MatingWindow for Unstable {
        fn run(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError> {
            Ok(WindowOutcome {
                positions: spec.robots.iter().map(|r| r.position).collect(),
                yaws: vec![0.0; spec.robots.len()],
                trajectories: vec![Vec::new(); spec.robots.len()],
                arena_resets: 3,
            })
        }
    }
    let (mut e, _) =
        Engine::new(config("population: {initial: 4}\n"), &mut FakeEval).expect("init");
    assert_eq!(
        e.step(&mut FakeEval, &mut Unstable)
            .expect("step")
            .stats
            .arena_resets,
        3
    );
}

#[test]
fn initial_robots_stand_at_least_a_metre_apart() {
    let c = config("population: {initial: 150, max: 150}\n");
    let (e, _) = Engine::new(c, &mut FakeEval).expect("init");
    let t = world::Torus::default();
    let pop = &e.state().population;
    let mut least = f64::INFINITY;
    for (i, a) in pop.iter().enumerate() {
        for b in &pop[i + 1..] {
            least = least.min(t.distance(a.position, b.position));
        }
    }
    assert!(least >= 1.0, "closest pair {least} m");
    // A world too small for them is refused by the config, naming the key.
    let err = from_yaml(
        "t.yaml",
        "population: {initial: 40}\nworld: {width: 5, height: 5}\n",
        &[],
    )
    .expect_err("40 robots 1 m apart do not fit in 5 m x 5 m")
    .to_string();
    assert!(err.contains("population.initial"), "{err}");
}

#[test]
fn one_setting_changes_only_its_own_draws() {
    // Common random numbers: the zone count is read only by the zone
    // stream, so the initial genomes, their fitness, the placement and the
    // first generation's variation draws stay byte-identical.
    let base = "population: {initial: 10}\ngenerations: 3\npairing: {method: random}\n";
    let start = |zones: usize| {
        let c = from_yaml("t.yaml", base, &[format!("zones.count={zones}")]).expect("config");
        let (e, _) = Engine::new(c, &mut FakeEval).expect("init");
        let pop: Vec<String> = e
            .state()
            .population
            .iter()
            .map(|i| {
                format!(
                    "{} {} {:?} {:?} {:?}",
                    i.id,
                    i.genome.to_json(),
                    i.fitness.to_bits(),
                    i.position,
                    i.yaw.to_bits()
                )
            })
            .collect();
        (e, pop)
    };
    let (mut a, pop_a) = start(3);
    let (mut b, pop_b) = start(7);
    assert_eq!(pop_a, pop_b);
    assert_ne!(a.state().zones, b.state().zones);
    // Random pairing ignores zones, so the first generation's pairs and
    // offspring genomes agree too.
    let ra = a.step(&mut FakeEval, &mut stay()).expect("a");
    let rb = b.step(&mut FakeEval, &mut stay()).expect("b");
    assert_eq!(ra.matings, rb.matings);
    let genomes = |r: &evolution::GenerationReport| {
        r.births
            .iter()
            .map(|i| i.genome.to_json())
            .collect::<Vec<_>>()
    };
    assert_eq!(genomes(&ra), genomes(&rb));
    // A different seed does change them.
    let c = from_yaml("t.yaml", base, &["seed=2".into()]).expect("config");
    let (e, _) = Engine::new(c, &mut FakeEval).expect("init");
    assert_ne!(
        e.state().population[0].genome,
        a.state().population[0].genome
    );
}

#[test]
fn checkpoint_round_trip_continues_identically() {
    let yaml = "population: {initial: 10, min: 2, max: 100}\ngenerations: 6\npairing: {method: random}\n\
                zones: {count: 2, relocation: interval, interval: 1}\n";
    let (mut a, _) = Engine::new(config(yaml), &mut FakeEval).expect("init");
    a.step(&mut FakeEval, &mut stay()).expect("step");
    let saved = serde_json::to_string(a.state()).expect("json");
    let state: EngineState = serde_json::from_str(&saved).expect("parse");
    let mut b = Engine::from_state(config(yaml), state).expect("from state");
    for _ in 0..3 {
        let ra = a.step(&mut FakeEval, &mut stay()).expect("a");
        let rb = b.step(&mut FakeEval, &mut stay()).expect("b");
        assert_eq!(format!("{:?}", ra.stats), format!("{:?}", rb.stats));
    }
    assert_eq!(
        serde_json::to_string(a.state()).expect("a"),
        serde_json::to_string(b.state()).expect("b")
    );
}

#[test]
fn incubation_seeds_the_population_best_first() {
    let mut c = config(
        "population: {initial: 8}\ngenerations: 2\nincubation: {enabled: true, generations: 3}\n",
    );
    c.pairing.method = PairingMethod::Random;
    c.zones.relocation = Relocation::Static;
    let (e, reports) = Engine::new(c, &mut FakeEval).expect("init");
    assert_eq!(reports.len(), 3);
    // Elitism: the best never gets worse.
    assert!(reports.windows(2).all(|w| w[1].best >= w[0].best));
    let f: Vec<f64> = e.state().population.iter().map(|i| i.fitness).collect();
    assert!(f.windows(2).all(|w| w[0] >= w[1]), "{f:?}");
}

// Regulation (beyond the paper): each operator end to end in the engine.

#[test]
fn foraging_feeds_walkers_and_only_the_fed_mate() {
    // Energy 40 at birth, 55 needed to mate, 10 per metre up to 30: robot
    // i walks i metres east of the gathering point (trajectory: the end
    // point), so robots 0 and 1 (gain 0 and 10) cannot mate and 2..5 can.
    let c = config(
        "population: {initial: 6, min: 1, max: 100}\ngenerations: 3\n\
         energy: {enabled: true, initial: 40, depletion: 5, mating_cost: 10}\n\
         death: {method: energy}\npairing: {method: proximity, radius: 30}\n\
         regulation: {foraging: {enabled: true, gain_per_m: 10, max_gain: 30, mating_threshold: 55}}\n",
    );
    let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
    let starts: Vec<[f64; 2]> = e.state().population.iter().map(|i| i.position).collect();
    let ids: Vec<u64> = e.state().population.iter().map(|i| i.id).collect();
    let r = e
        .step(
            &mut FakeEval,
            &mut FakeWindow(move |i, _: &WindowSpec<'_>| {
                [(starts[i][0] + i as f64) % 25.0, starts[i][1]]
            }),
        )
        .expect("step");
    let mated: Vec<u64> = r.matings.iter().flat_map(|m| [m.0, m.1]).collect();
    assert!(
        !mated.contains(&ids[0]) && !mated.contains(&ids[1]),
        "{mated:?}"
    );
    assert_eq!(r.stats.matings, 2, "robots 2..5 pair up");
    for (k, id) in ids.iter().enumerate() {
        let ind = e
            .state()
            .population
            .iter()
            .find(|i| i.id == *id)
            .expect("alive");
        let gain = (10.0 * k as f64).min(30.0);
        let cost = if mated.contains(id) { 10.0 } else { 0.0 };
        assert!(
            (ind.energy - (40.0 + gain - 5.0 - cost)).abs() < 1e-9,
            "robot {k}: energy {}",
            ind.energy
        );
    }
}

#[test]
fn foraging_with_fecundity_keeps_the_walkers_and_no_births_in_a_crowd() {
    // configs/regulation_foraging_fecundity.yaml's rules on 8 robots in
    // one crowd (rho ~ 7 > K = 2.5: no pair has offspring): energy 20 at
    // birth, depletion 5, 5 a mating, 20 per metre up to 10, no threshold.
    let yaml = "population: {initial: 8, min: 1, max: 100}\ngenerations: 5\n\
         energy: {enabled: true, initial: 20, depletion: 5, mating_cost: 5}\n\
         death: {method: energy, density: {sigma: 3}}\npairing: {method: proximity, radius: 30}\n\
         regulation: {foraging: {enabled: true, gain_per_m: 20, max_gain: 10, mating_threshold: 0},\n\
         fecundity: {enabled: true, capacity: 2.5}}\n";
    let (mut e, _) = Engine::new(config(yaml), &mut FakeEval).expect("init");
    let ids: Vec<u64> = e.state().population.iter().map(|i| i.id).collect();
    let energies = |e: &Engine| -> Vec<(u64, f64)> {
        e.state()
            .population
            .iter()
            .map(|i| (i.id, i.energy))
            .collect()
    };
    // Generation 1: everyone walks to one spot, at least 0.5 m for all
    // (the full 10), and mates: 20 - 5 - 5 + 10.
    let spot = [5.0, 5.0];
    let torus = world::Torus::default();
    assert!(
        e.state()
            .population
            .iter()
            .all(|i| torus.distance(i.position, spot) >= 0.5)
    );
    let r = e
        .step(
            &mut FakeEval,
            &mut FakeWindow(move |i, _: &WindowSpec<'_>| [spot[0] + 0.01 * i as f64, spot[1]]),
        )
        .expect("step");
    assert_eq!((r.stats.matings, r.stats.births), (4, 0));
    assert!(energies(&e).iter().all(|&(_, en)| en == 20.0));
    // Then the even robots walk 1 m a window (there and back), the odd
    // stand: walkers keep 20, the idle lose 10 a generation and die in
    // the second; births stay 0 in the crowd.
    let mut walk = FakeWindow(|i, spec: &WindowSpec<'_>| {
        let p = spec.robots[i].position;
        let dx = if spec.generation.is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        if i.is_multiple_of(2) {
            [p[0] + dx, p[1]]
        } else {
            p
        }
    });
    let r = e.step(&mut FakeEval, &mut walk).expect("step");
    assert_eq!((r.stats.births, r.stats.deaths), (0, 0));
    for (k, &(id, en)) in energies(&e).iter().enumerate() {
        assert_eq!(id, ids[k]);
        assert_eq!(
            en,
            if k.is_multiple_of(2) { 20.0 } else { 10.0 },
            "robot {k}"
        );
    }
    let r = e.step(&mut FakeEval, &mut walk).expect("step");
    assert_eq!((r.stats.births, r.stats.deaths), (0, 4));
    let walkers: Vec<(u64, f64)> = ids.iter().step_by(2).map(|&id| (id, 20.0)).collect();
    assert_eq!(energies(&e), walkers);
}

#[test]
fn a_contest_in_a_crowd_kills_who_walked_least_until_the_rest_have_room() {
    // Contest competition, K = 2.5, sigma 3 m, no matings (radius 1 mm)
    // and no starvation (E0 1000): generation 1 spreads the 8 robots on
    // a spiral around a spot (robot i at 4 + i metres, 45 degrees apart);
    // generation 2 brings them all to the spot, robot i walking 4 + i
    // metres. In the crowd rho ~ 7: the 5 that walked least die (4 left
    // would still have rho ~ 3 > 2.5), the 3 that walked most stay.
    let yaml = "population: {initial: 8, min: 1, max: 100}\ngenerations: 5\n\
         energy: {enabled: true, initial: 1000, depletion: 5, mating_cost: 5}\n\
         death: {method: energy, density: {sigma: 3}}\npairing: {method: proximity, radius: 0.001}\n";
    let spot = [12.5, 12.5];
    let window = || {
        FakeWindow(move |i, spec: &WindowSpec<'_>| {
            let r = 4.0 + i as f64;
            let a = std::f64::consts::FRAC_PI_4 * i as f64;
            if spec.generation == 1 {
                [spot[0] + r * a.cos(), spot[1] + r * a.sin()]
            } else {
                [spot[0] + 0.01 * i as f64, spot[1]]
            }
        })
    };
    let contest = format!("{yaml}regulation: {{contest: {{enabled: true, capacity: 2.5}}}}\n");
    let (mut e, _) = Engine::new(config(&contest), &mut FakeEval).expect("init");
    let ids: Vec<u64> = e.state().population.iter().map(|i| i.id).collect();
    let mut w = window();
    let r = e.step(&mut FakeEval, &mut w).expect("step");
    assert_eq!(
        (r.stats.matings, r.stats.deaths),
        (0, 0),
        "spread out: room for all"
    );
    let r = e.step(&mut FakeEval, &mut w).expect("step");
    assert_eq!(r.deaths, ids[..5].to_vec());
    let left: Vec<u64> = e.state().population.iter().map(|i| i.id).collect();
    assert_eq!(left, ids[5..].to_vec());
    // Energy is untouched by a contest: 1000 - 2 x 5 for the survivors.
    assert!(e.state().population.iter().all(|i| i.energy == 990.0));
    // Without the contest the crowd lives.
    let (mut free, _) = Engine::new(config(yaml), &mut FakeEval).expect("init");
    let mut w = window();
    free.step(&mut FakeEval, &mut w).expect("step");
    let r = free.step(&mut FakeEval, &mut w).expect("step");
    assert_eq!(r.stats.deaths, 0);
}

#[test]
fn a_contest_by_fitness_or_energy_weighs_the_newborns_too() {
    // All 8 robots meet at one spot and mate (4 pairs, 8 newborns within
    // 1 cm): 16 robots at rho ~ 15. With K = 2.5 a crowd keeps 3 (rho ~ 2;
    // 4 would have rho ~ 3). By fitness the 3 fittest of all 16 stay,
    // newborns included; by energy the newborns (1000, against 1000 - 5 -
    // 5 for their parents) outlast the old, ties going lower id first.
    let yaml = |by: &str| {
        format!(
            "population: {{initial: 8, min: 1, max: 100}}\ngenerations: 5\n\
             energy: {{enabled: true, initial: 1000, depletion: 5, mating_cost: 5}}\n\
             death: {{method: energy, density: {{sigma: 3}}}}\npairing: {{method: proximity, radius: 30}}\n\
             reproduction: {{spawn_radius: 0.01}}\n\
             regulation: {{contest: {{enabled: true, capacity: 2.5, by: {by}}}}}\n"
        )
    };
    let crowd = || FakeWindow(|i, _: &WindowSpec<'_>| [5.0 + 0.001 * i as f64, 5.0]);
    let (mut e, _) = Engine::new(config(&yaml("fitness")), &mut FakeEval).expect("init");
    let mut all: Vec<(f64, u64)> = e
        .state()
        .population
        .iter()
        .map(|i| (i.fitness, i.id))
        .collect();
    let r = e.step(&mut FakeEval, &mut crowd()).expect("step");
    assert_eq!(r.births.len(), 8);
    all.extend(r.births.iter().map(|b| (b.fitness, b.id)));
    all.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut fittest: Vec<u64> = all[..3].iter().map(|&(_, id)| id).collect();
    fittest.sort_unstable();
    let left: Vec<u64> = e.state().population.iter().map(|i| i.id).collect();
    assert_eq!(left, fittest);

    let (mut e, _) = Engine::new(config(&yaml("energy")), &mut FakeEval).expect("init");
    let r = e.step(&mut FakeEval, &mut crowd()).expect("step");
    let mut newest: Vec<u64> = r.births.iter().map(|b| b.id).collect();
    newest.sort_unstable();
    let left: Vec<u64> = e.state().population.iter().map(|i| i.id).collect();
    assert_eq!(left, newest[5..].to_vec());
    assert!(e.state().population.iter().all(|i| i.energy == 1000.0));
}

#[test]
fn a_zone_with_capacity_one_hosts_one_mating() {
    // Everyone at the one zone's centre: zone pairing would make 4 pairs;
    // the capacity lets the first only.
    let yaml = "population: {initial: 8, min: 1, max: 100}\ngenerations: 2\n\
         pairing: {method: zones, radius: 10}\nzones: {count: 1, radius: 5, relocation: static}\n\
         death: {method: fitness}\n";
    let at_zone = |e: &Engine| {
        let z = e.state().zones[0];
        FakeWindow(move |i, _: &WindowSpec<'_>| [z[0] + 0.01 * i as f64, z[1]])
    };
    let (mut free, _) = Engine::new(config(yaml), &mut FakeEval).expect("init");
    let mut w = at_zone(&free);
    assert_eq!(
        free.step(&mut FakeEval, &mut w)
            .expect("step")
            .stats
            .matings,
        4
    );
    let capped = format!("{yaml}regulation: {{zone_capacity: 1}}\n");
    let (mut e, _) = Engine::new(config(&capped), &mut FakeEval).expect("init");
    let mut w = at_zone(&e);
    let r = e.step(&mut FakeEval, &mut w).expect("step");
    assert_eq!((r.stats.matings, r.stats.births), (1, 2));
}

#[test]
fn crowded_pairs_have_fewer_offspring() {
    // 8 robots on one spot: each has rho = 7 (sigma 3, distances ~0), so
    // with capacity 7 a pair has none; far apart (rho ~ 0) two each.
    let yaml = "population: {initial: 8, min: 1, max: 100}\ngenerations: 2\n\
         pairing: {method: proximity, radius: 30}\ndeath: {method: fitness}\n\
         regulation: {fecundity: {enabled: true, capacity: 7}}\n";
    let (mut e, _) = Engine::new(config(yaml), &mut FakeEval).expect("init");
    let r = e
        .step(
            &mut FakeEval,
            &mut FakeWindow(|i, _: &WindowSpec<'_>| [5.0 + 1e-6 * i as f64, 5.0]),
        )
        .expect("step");
    assert_eq!((r.stats.matings, r.stats.births), (4, 0));
    // Pairs of two, 12 m from every other pair: rho of a mate ~ 1.
    let (mut e, _) = Engine::new(config(yaml), &mut FakeEval).expect("init");
    let spots = [[2.0, 2.0], [14.0, 2.0], [2.0, 14.0], [14.0, 14.0]];
    let r = e
        .step(
            &mut FakeEval,
            &mut FakeWindow(move |i, _: &WindowSpec<'_>| {
                let s = spots[i / 2];
                [s[0] + 0.01 * (i % 2) as f64, s[1]]
            }),
        )
        .expect("step");
    // 2 * (1 - 1/7) = 1.71 each: 1 or 2 offspring per pair.
    assert_eq!(r.stats.matings, 4);
    assert!((4..=8).contains(&r.stats.births), "{}", r.stats.births);
}

#[test]
fn the_homeostat_lowers_the_mating_cost_below_target_and_checkpoints_it() {
    let yaml = "population: {initial: 6, min: 1, max: 100}\ngenerations: 4\n\
         energy: {enabled: true, initial: 100, depletion: 5, mating_cost: 25}\n\
         death: {method: fitness}\npairing: {method: proximity, radius: 30}\n\
         regulation: {homeostasis: {enabled: true, target: 16, kp: 1, ki: 0.5, min_cost: 0, max_cost: 100}}\n";
    let (mut e, _) = Engine::new(config(yaml), &mut FakeEval).expect("init");
    assert_eq!(e.state().regulation.mating_cost, None);
    let mut w = FakeWindow(|i, _: &WindowSpec<'_>| [5.0 + 0.01 * i as f64, 5.0]);
    e.step(&mut FakeEval, &mut w).expect("step");
    // Fitness death keeps 6: e = 10, I = 10 -> 25 - 10 - 5 = 10.
    assert_eq!(e.state().regulation.mating_cost, Some(10.0));
    let saved: EngineState =
        serde_json::from_str(&serde_json::to_string(e.state()).expect("json")).expect("back");
    assert_eq!(saved.regulation, e.state().regulation);
    // The next generation's parents pay the new cost: 100 - 5 - 25 for
    // the first generation's, then - 5 - 10.
    e.step(&mut FakeEval, &mut w).expect("step");
    let oldest = e
        .state()
        .population
        .iter()
        .filter(|i| i.birth_generation == 0)
        .map(|i| i.energy)
        .collect::<Vec<_>>();
    for energy in oldest {
        assert_eq!(energy, 100.0 - 5.0 - 25.0 - 5.0 - 10.0);
    }
    // A checkpoint written before regulation existed still loads.
    let mut v: serde_json::Value = serde_json::to_value(e.state()).expect("json");
    v.as_object_mut().expect("object").remove("regulation");
    let old: EngineState = serde_json::from_value(v).expect("old checkpoint");
    assert_eq!(old.regulation, evolution::RegulationState::default());
}

/// The reference-loop test's scripted window: in generation 1 robots 0
/// and 1 meet at (5, 5) and 2 and 3 stand far apart; later everyone stays
/// where it starts. Records every spec's (id, start, idle) rows.
type WindowRows = Vec<Vec<(u64, [f64; 2], bool)>>;

fn reference_script(
    seen: &mut WindowRows,
) -> FakeWindow<impl FnMut(usize, &WindowSpec<'_>) -> [f64; 2] + '_> {
    FakeWindow(move |i, spec: &WindowSpec<'_>| {
        if i == 0 {
            seen.push(
                spec.robots
                    .iter()
                    .map(|r| (r.id, r.position, r.genome.conns().is_empty()))
                    .collect(),
            );
        }
        match (spec.generation, i) {
            (1, 0) => [5.0, 5.0],
            (1, 1) => [5.3, 5.0],
            (1, 2) => [15.0, 15.0],
            (1, 3) => [20.0, 20.0],
            _ => spec.robots[i].position,
        }
    })
}

#[test]
fn the_reference_loop_drives_bodies_by_list_place_and_pairs_on_them() {
    // Energy 10, depletion 5, cost 10: who mates in generation 1 (0 and 1)
    // dies; 2, 3 and the newborns 4, 5 live on.
    let yaml = "population: {initial: 4, min: 1, max: 100}\ngenerations: 3\n\
                pairing: {method: proximity, radius: 1.0}\n\
                reproduction: {offspring_per_pair: 2, spawn_radius: 0.5}\n\
                energy: {enabled: true, initial: 10, depletion: 5, mating_cost: 10}\n\
                death: {method: energy}\n";
    let run = |reference: bool| {
        let mut c = config(yaml);
        c.compat.reference_loop = reference;
        let (mut e, _) = Engine::new(c.clone(), &mut FakeEval).expect("init");
        let mut seen = Vec::new();
        let r1 = e
            .step(&mut FakeEval, &mut reference_script(&mut seen))
            .expect("generation 1");
        assert_eq!(
            r1.matings.iter().map(|m| (m.0, m.1)).collect::<Vec<_>>(),
            vec![(0, 1)]
        );
        assert_eq!(r1.deaths, vec![0, 1]);
        // The checkpoint carries the bodies: a resumed engine goes on alike.
        let saved: EngineState =
            serde_json::from_str(&serde_json::to_string(e.state()).expect("json")).expect("parse");
        assert_eq!(saved.reference_bodies.is_some(), reference);
        let mut resumed = Engine::from_state(c, saved).expect("from state");
        let spawn: Vec<[f64; 2]> = r1.births.iter().map(|b| b.position).collect();
        let r2 = e
            .step(&mut FakeEval, &mut reference_script(&mut seen))
            .expect("generation 2");
        let mut again = Vec::new();
        let r2b = resumed
            .step(&mut FakeEval, &mut reference_script(&mut again))
            .expect("resumed generation 2");
        assert_eq!(format!("{:?}", r2.stats), format!("{:?}", r2b.stats));
        assert_eq!(r2.matings, r2b.matings);
        (seen, spawn, r2)
    };

    let (seen, spawn, r2) = run(true);
    // Generation 2's arena: the six bodies of the population before death
    // selection (0, 1, 2, 3 where the window left them, then the newborns
    // where they spawned); survivors 2, 3, 4, 5 drive bodies 0..3, the
    // bodies of 4 and 5 stand idle under the ids of the dead 0 and 1.
    let ids: Vec<u64> = seen[1].iter().map(|r| r.0).collect();
    assert_eq!(ids, vec![2, 3, 4, 5, 0, 1]);
    let starts: Vec<[f64; 2]> = seen[1].iter().map(|r| r.1).collect();
    assert_eq!(
        starts,
        vec![
            [5.0, 5.0],
            [5.3, 5.0],
            [15.0, 15.0],
            [20.0, 20.0],
            spawn[0],
            spawn[1]
        ]
    );
    let idle: Vec<bool> = seen[1].iter().map(|r| r.2).collect();
    assert_eq!(idle, vec![false, false, false, false, true, true]);
    // Pairing reads the bodies 2 and 3 drove (0 and 1's, side by side),
    // though their own bodies stand 7 m apart: they mate.
    assert_eq!(r2.matings.len(), 1, "{:?}", r2.matings);
    let (a, b, distance, _) = r2.matings[0];
    assert_eq!((a.min(b), a.max(b)), (2, 3));
    assert!((distance - 0.3).abs() < 1e-9, "{:?}", r2.matings);
    // Their offspring spawn near their own bodies (the first child near
    // the first parent), where each goes on from.
    let own = |id: u64| if id == 2 { [15.0, 15.0] } else { [20.0, 20.0] };
    let torus = world::Torus::new(25.0, 25.0).expect("torus");
    for (child, near) in r2.births.iter().zip([own(a), own(b)]) {
        assert!(
            torus.distance(child.position, near) <= 0.5 + 1e-9,
            "{child:?}"
        );
    }
    // Trajectories name every body, idle ones included.
    assert_eq!(r2.trajectories.len(), 6);

    // The method: generation 2's window holds the four survivors, each in
    // its own body; 2 and 3 are far apart and do not mate.
    let (seen, _, r2) = run(false);
    let ids: Vec<u64> = seen[1].iter().map(|r| r.0).collect();
    assert_eq!(ids, vec![2, 3, 4, 5]);
    assert!(
        !r2.matings.iter().any(|m| (m.0, m.1) == (2, 3)),
        "{:?}",
        r2.matings
    );
}
