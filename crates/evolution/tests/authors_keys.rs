//! The keys that reproduce the authors' code (configs/README.md), against
//! fake ports: each changes what it says and nothing when it is off.

use config::{ExperimentConfig, from_yaml};
use evolution::{Engine, EngineError, MatingWindow, Outcome, WindowOutcome, WindowSpec};
use world::Torus;

mod common;
use common::FakeEval;

/// Puts robot i at `place(i, spec)` with yaw 1.0 and keeps the yaws the
/// spec started them with.
struct Window<F: FnMut(usize, &WindowSpec<'_>) -> [f64; 2]> {
    place: F,
    start_yaws: Vec<Vec<f64>>,
}

impl<F: FnMut(usize, &WindowSpec<'_>) -> [f64; 2]> MatingWindow for Window<F> {
    fn run(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError> {
        self.start_yaws
            .push(spec.robots.iter().map(|r| r.yaw).collect());
        let positions: Vec<[f64; 2]> = (0..spec.robots.len())
            .map(|i| (self.place)(i, spec))
            .collect();
        Ok(WindowOutcome {
            yaws: vec![1.0; positions.len()],
            trajectories: positions.iter().map(|&p| vec![p]).collect(),
            positions,
            arena_resets: 0,
        })
    }
}

fn window<F: FnMut(usize, &WindowSpec<'_>) -> [f64; 2]>(place: F) -> Window<F> {
    Window {
        place,
        start_yaws: Vec::new(),
    }
}

fn config(yaml: &str, sets: &[&str]) -> ExperimentConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    from_yaml("test.yaml", yaml, &sets).expect("valid test config")
}

const ZONES: &str = "population: {initial: 10, min: 1, max: 100}\ngenerations: 6\n\
    window: {bias: assigned_zone}\npairing: {method: zones, radius: 10}\n\
    zones: {count: 5, radius: 2.0, min_distance: 4.0, relocation: event}\n\
    energy: {enabled: true}\ndeath: {method: energy}\n";

#[test]
fn boxed_zones_stay_inside_the_margin_at_the_start_and_after_every_relocation() {
    let c = config(ZONES, &["zones.placement=box", "zones.margin=1.0"]);
    let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
    // Everyone walks to zone 0's centre: it hosts matings and moves.
    let mut w = window(|_, spec: &WindowSpec<'_>| spec.zones[0]);
    let inside = |z: &[[f64; 2]]| {
        z.iter()
            .all(|c| (3.0..=22.0).contains(&c[0]) && (3.0..=22.0).contains(&c[1]))
    };
    assert!(inside(&e.state().zones));
    let mut moved = 0;
    while e.outcome().is_none() {
        let r = e.step(&mut FakeEval, &mut w).expect("step");
        moved += r.moved_zones.len();
        assert!(inside(&r.zones), "{:?}", r.zones);
        for i in 0..r.zones.len() {
            for j in 0..i {
                let d = (r.zones[i][0] - r.zones[j][0]).hypot(r.zones[i][1] - r.zones[j][1]);
                assert!(d >= 4.0, "zones {i} and {j} {d} m apart");
            }
        }
    }
    assert!(moved > 0);
    // On the torus (the default) the same seed places zones elsewhere,
    // some of them outside the box.
    let torus = config(ZONES, &[]);
    let (e, _) = Engine::new(torus, &mut FakeEval).expect("init");
    assert_ne!(e.state().zones, {
        let (b, _) = Engine::new(config(ZONES, &["zones.placement=box"]), &mut FakeEval).unwrap();
        b.state().zones.clone()
    });
}

#[test]
fn reassignment_gives_everyone_of_a_moved_zone_a_new_draw() {
    // Robots 0 and 1 meet in zone 0; the others stand still. Without the
    // key nobody's assigned zone changes after its birth.
    let run = |sets: &[&str]| {
        let c = config(ZONES, sets);
        let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
        let before: Vec<(u64, Option<usize>)> = e
            .state()
            .population
            .iter()
            .map(|i| (i.id, i.zone))
            .collect();
        let mut w = window(|i, spec: &WindowSpec<'_>| {
            if i < 2 {
                spec.zones[0]
            } else {
                spec.robots[i].position
            }
        });
        let r = e.step(&mut FakeEval, &mut w).expect("step");
        assert_eq!(r.moved_zones, vec![0]);
        let after: Vec<(u64, Option<usize>)> = e
            .state()
            .population
            .iter()
            .filter(|i| i.birth_generation == 0)
            .map(|i| (i.id, i.zone))
            .collect();
        (before, after)
    };
    let (before, after) = run(&[]);
    assert_eq!(before, after);
    let (before, after) = run(&["compat.reassign_on_relocation=true"]);
    let zone0: Vec<u64> = before
        .iter()
        .filter(|(_, z)| *z == Some(0))
        .map(|(id, _)| *id)
        .collect();
    assert!(!zone0.is_empty(), "seed 1 assigns someone to zone 0");
    for ((id, b), (_, a)) in before.iter().zip(&after) {
        if *b != Some(0) {
            assert_eq!(a, b, "robot {id} was not assigned to the moved zone");
        }
    }
    // Those of zone 0 drew again (with 5 zones, 0.2 to draw 0 again).
    assert!(
        before
            .iter()
            .zip(&after)
            .any(|((_, b), (_, a))| *b == Some(0) && a != b),
        "{before:?} -> {after:?}"
    );
}

#[test]
fn offspring_spawn_exactly_at_the_radius_one_near_each_parent() {
    let yaml = "population: {initial: 2, min: 1, max: 100}\ngenerations: 2\n\
        pairing: {radius: 5}\nreproduction: {offspring_per_pair: 2, spawn_radius: 3.0}\n";
    let t = Torus::default();
    for at_radius in [false, true] {
        let c = config(
            yaml,
            &[&format!("reproduction.spawn_at_radius={at_radius}")],
        );
        let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
        let mut w = window(|i, _: &WindowSpec<'_>| [10.0 + i as f64, 10.0]);
        let r = e.step(&mut FakeEval, &mut w).expect("step");
        assert_eq!(r.births.len(), 2);
        let parents = [[10.0, 10.0], [11.0, 10.0]];
        // Which parent each offspring is exactly 3 m from.
        let at: Vec<Vec<usize>> = r
            .births
            .iter()
            .map(|b| {
                (0..2)
                    .filter(|&p| (t.distance(b.position, parents[p]) - 3.0).abs() < 1e-9)
                    .collect()
            })
            .collect();
        if at_radius {
            // One offspring on each parent's circle.
            assert!(
                (at[0] == vec![0] && at[1] == vec![1]) || (at[0] == vec![1] && at[1] == vec![0]),
                "{at:?}"
            );
        } else {
            assert!(at.iter().all(Vec::is_empty), "{at:?}");
            for b in &r.births {
                let d = parents
                    .iter()
                    .map(|&p| t.distance(b.position, p))
                    .fold(f64::INFINITY, f64::min);
                assert!(d < 3.0, "{d}");
            }
        }
    }
}

#[test]
fn with_yaw_zero_every_window_starts_at_yaw_zero() {
    let yaml =
        "population: {initial: 6, min: 1, max: 100}\ngenerations: 3\npairing: {radius: 0.5}\n";
    for zero in [false, true] {
        let c = config(yaml, &[&format!("compat.window_yaw_zero={zero}")]);
        let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
        let mut w = window(|i, spec: &WindowSpec<'_>| spec.robots[i].position);
        while e.outcome().is_none() {
            e.step(&mut FakeEval, &mut w).expect("step");
        }
        assert_eq!(w.start_yaws.len(), 3);
        for (g, yaws) in w.start_yaws.iter().enumerate() {
            if zero {
                assert!(yaws.iter().all(|&y| y == 0.0), "window {g}: {yaws:?}");
            } else if g == 0 {
                // The founders' random yaws.
                assert!(yaws.iter().all(|&y| y != 0.0 && y != 1.0), "{yaws:?}");
            } else {
                // Where the last window left them.
                assert!(yaws.iter().all(|&y| y == 1.0), "window {g}: {yaws:?}");
            }
        }
        // The individuals still carry the yaw they ended with.
        assert!(e.state().population.iter().all(|i| i.yaw == 1.0));
    }
}

#[test]
fn the_last_generation_can_be_a_window_alone() {
    // Everyone meets: every generation would have matings and births.
    let yaml = "population: {initial: 4, min: 1, max: 100}\ngenerations: 2\n\
        energy: {enabled: true, initial: 100, depletion: 5, mating_cost: 10}\ndeath: {method: energy}\n";
    let run = |only: bool| {
        let c = config(
            yaml,
            &[&format!("compat.last_generation_window_only={only}")],
        );
        let (mut e, _) = Engine::new(c, &mut FakeEval).expect("init");
        let mut w = window(|i, _: &WindowSpec<'_>| [5.0 + 0.01 * i as f64, 5.0]);
        let mut rows = Vec::new();
        while e.outcome().is_none() {
            rows.push(e.step(&mut FakeEval, &mut w).expect("step"));
        }
        (rows, e)
    };
    let (rows, e) = run(false);
    assert_eq!(rows.len(), 2);
    assert!(rows[1].stats.births > 0);
    assert_eq!(e.outcome(), Some(Outcome::Completed));
    let (rows, e) = run(true);
    assert_eq!(rows.len(), 2);
    assert!(rows[0].stats.births > 0, "the first generation reproduces");
    let last = &rows[1];
    assert_eq!(
        (last.stats.births, last.stats.deaths, last.stats.matings),
        (0, 0, 0)
    );
    assert!(last.births.is_empty() && last.matings.is_empty());
    assert_eq!(last.outcome, Some(Outcome::Completed));
    assert_eq!(e.outcome(), Some(Outcome::Completed));
    // No energy paid in the last generation: the founders still hold what
    // generation 1 left them (100 - 5 - 10).
    let founders: Vec<f64> = e
        .state()
        .population
        .iter()
        .filter(|i| i.birth_generation == 0)
        .map(|i| i.energy)
        .collect();
    assert!(!founders.is_empty());
    assert!(founders.iter().all(|&x| x == 85.0), "{founders:?}");
    // The window of the last generation still ran and moved everyone.
    assert_eq!(last.stats.population, e.state().population.len());
}
