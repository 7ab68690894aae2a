//! The generation loop against fake ports: bookkeeping, relocation,
//! termination, determinism and checkpoint round trips.

use config::{DeathMethod, ExperimentConfig, PairingMethod, Relocation, from_yaml};
use evolution::{
    Engine, EngineError, EngineState, EvalPurpose, Evaluate, MatingWindow, Outcome, WindowOutcome,
    WindowSpec,
};
use neat::Genome;

/// Fitness = sum of |weights|: deterministic and genome-dependent.
struct FakeEval;

impl Evaluate for FakeEval {
    fn evaluate(
        &mut self,
        genomes: &[&Genome],
        _purpose: EvalPurpose,
    ) -> Result<Vec<f64>, EngineError> {
        Ok(genomes
            .iter()
            .map(|g| g.conns().iter().map(|c| c.weight.abs()).sum())
            .collect())
    }
}

/// Moves every robot to a scripted place: `place(index, spec)`.
struct FakeWindow<F: FnMut(usize, &WindowSpec<'_>) -> [f64; 2]>(F);

impl<F: FnMut(usize, &WindowSpec<'_>) -> [f64; 2]> MatingWindow for FakeWindow<F> {
    fn run(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError> {
        let positions: Vec<[f64; 2]> = (0..spec.robots.len()).map(|i| (self.0)(i, spec)).collect();
        Ok(WindowOutcome {
            yaws: vec![0.0; positions.len()],
            trajectories: positions.iter().map(|&p| vec![p]).collect(),
            positions,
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
        "population: {initial: 6, min: 0, max: 100}\ngenerations: 3\n\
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
        "population: {initial: 2, min: 0, max: 100}\ngenerations: 3\n\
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
        "population: {initial: 6, min: 0, max: 100}\ngenerations: 5\n\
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
        "population: {initial: 4, min: 0, max: 100}\ngenerations: 5\n\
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
        "population: {initial: 6, min: 2, max: 10}\ngenerations: 5\ndeath: {method: parents_die}\n",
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
    assert_eq!(r.outcome, Some(Outcome::Exploded));
    assert!(r.stats.population > 10);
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
