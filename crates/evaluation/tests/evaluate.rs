//! Isolated evaluations in the real MuJoCo world.

use arena::{SoloModel, SoloWorld};
use controller::{Controller, DirectionFrame, Substrate, SubstrateConfig};
use evaluation::{
    EvalConfig, EvalError, Evaluator, FitnessKind, directional_fitness, evaluate, evaluate_genome,
};
use neat::{ConnGene, Genome, InnovationTracker, VariationConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn gecko() -> Substrate {
    SubstrateConfig::default()
        .validate()
        .expect("default substrate is valid")
}

fn world() -> SoloWorld {
    SoloModel::new()
        .expect("solo model compiles")
        .world()
        .expect("solo world")
}

/// A CPPN that is the linear function sum_k w[k] * input_k of (x1, y1, x2,
/// y2, bias), no hidden nodes.
fn linear(w: [f64; 5]) -> Genome {
    let conns = (0..5u32)
        .map(|s| ConnGene {
            source: s,
            target: neat::OUTPUT_ID,
            weight: w[s as usize],
            enabled: true,
            innovation: u64::from(s),
        })
        .collect();
    Genome::new(Genome::io_nodes(), conns).expect("hand-made genome is valid")
}

/// `n` random genomes from a fixed seed.
fn random_genomes(seed: u64, n: usize) -> Vec<Genome> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut tracker = InnovationTracker::new();
    let cfg = VariationConfig::default();
    (0..n)
        .map(|_| Genome::random(&cfg, &mut tracker, &mut rng))
        .collect()
}

#[test]
fn some_random_genome_walks_more_than_20_cm_in_30_s() {
    let substrate = gecko();
    let cfg = EvalConfig::default();
    let mut world = world();
    let mut seen = Vec::new();
    let mut found = None;
    for (i, genome) in random_genomes(11, 40).iter().enumerate() {
        let r = evaluate_genome(&mut world, genome, &substrate, &cfg).expect("evaluation runs");
        assert_eq!(r.fitness, r.displacement);
        seen.push(r.displacement);
        if r.displacement > 0.2 {
            found = Some((i, r));
            break;
        }
    }
    let (i, r) = found.unwrap_or_else(|| panic!("no genome moved > 0.2 m: {seen:?}"));
    eprintln!(
        "genome {i} moved {:.3} m (path {:.3} m); tried {seen:?}",
        r.displacement, r.path_length
    );
    // t = 0 and every second up to 30 s.
    assert_eq!(r.trajectory.len(), 31);
    assert_eq!(r.trajectory[0], [0.0, 0.0]);
    assert!(r.path_length >= r.displacement);
    let last = r.trajectory[30];
    assert!((last[0].hypot(last[1]) - r.displacement).abs() < 1e-12);
}

#[test]
fn all_pruned_controller_stays_put() {
    let substrate = gecko();
    // |CPPN| <= 5 * 1e-3 on the substrate, far below tau = 0.2.
    let genome = linear([1e-3; 5]);
    let mut controller = substrate.decode(&genome);
    assert!(controller.is_all_zero());
    let r = evaluate(&mut world(), &mut controller, &EvalConfig::default()).expect("runs");
    eprintln!("all-pruned controller moved {:.2e} m", r.displacement);
    assert!(r.displacement < 0.05, "moved {} m", r.displacement);
    assert_eq!(r.nan_inputs, 0);
}

#[test]
fn directional_run_matches_the_formula() {
    let substrate = gecko();
    let genome = &random_genomes(3, 1)[0];
    for frame in [DirectionFrame::Heading, DirectionFrame::World] {
        let cfg = EvalConfig {
            duration_s: 5.0,
            fitness: FitnessKind::Directional,
            target_offset: [0.0, 2.0],
            frame,
            decimation: 2,
            trajectory_interval_s: 0.5,
            ..EvalConfig::default()
        };
        let r = evaluate_genome(&mut world(), genome, &substrate, &cfg).expect("runs");
        assert_eq!(r.trajectory.len(), 11);
        let end = *r.trajectory.last().expect("non-empty");
        let expect = directional_fitness(r.path_length, [0.0, 0.0], end, [0.0, 2.0], 1.0);
        assert_eq!(r.fitness, expect);
        assert!(r.fitness >= r.path_length && r.fitness <= 2.0 * r.path_length);
    }
}

#[test]
fn results_do_not_depend_on_thread_count_or_order() {
    let model = SoloModel::new().expect("solo model");
    let cfg = EvalConfig {
        duration_s: 4.0,
        ..EvalConfig::default()
    };
    let genomes = random_genomes(5, 6);
    let run = |threads: usize, genomes: &[Genome]| {
        Evaluator::new(model.clone(), gecko(), cfg.clone(), threads)
            .expect("evaluator")
            .evaluate(genomes)
            .into_iter()
            .map(|r| r.expect("evaluation runs"))
            .collect::<Vec<_>>()
    };
    let one = run(1, &genomes);
    let two = run(2, &genomes);
    let three = run(3, &genomes);
    assert_eq!(one.len(), 6);
    assert_eq!(one, two);
    assert_eq!(one, three);
    // A fresh world per genome gives the same numbers as a reused one.
    let mut reversed: Vec<Genome> = genomes.clone();
    reversed.reverse();
    let mut back = run(2, &reversed);
    back.reverse();
    assert_eq!(one, back);
    let fresh = evaluate_genome(&mut world(), &genomes[4], &gecko(), &cfg).expect("runs");
    assert_eq!(fresh, one[4]);
    // Not all the same (the test would prove nothing if they were).
    assert!(one.iter().any(|r| r.displacement != one[0].displacement));
    assert!(
        Evaluator::new(model, gecko(), cfg, 0)
            .expect("evaluator")
            .threads()
            >= 1
    );
}

#[test]
fn errors_are_typed_and_named() {
    let model = SoloModel::new().expect("solo model");
    let bad_cfg = EvalConfig {
        decimation: 0,
        ..EvalConfig::default()
    };
    let err = Evaluator::new(model.clone(), gecko(), bad_cfg.clone(), 1).expect_err("bad cfg");
    assert!(err.to_string().contains("evaluation.decimation"), "{err}");
    let err =
        evaluate_genome(&mut world(), &linear([0.0; 5]), &gecko(), &bad_cfg).expect_err("bad cfg");
    assert!(matches!(err, EvalError::Config(ref e) if e.key == "decimation"));

    let four = SubstrateConfig {
        n_joints: 4,
        ..SubstrateConfig::default()
    }
    .validate()
    .expect("valid substrate");
    let err = Evaluator::new(model, four.clone(), EvalConfig::default(), 1).expect_err("4 joints");
    assert!(matches!(
        err,
        EvalError::JointCount {
            expected: 8,
            found: 4
        }
    ));
    let mut small: Controller = four.decode(&linear([0.0; 5]));
    let err = evaluate(&mut world(), &mut small, &EvalConfig::default()).expect_err("4 joints");
    assert!(matches!(err, EvalError::JointCount { .. }), "{err}");
}

#[test]
fn empty_batch_is_empty() {
    let ev = Evaluator::new(
        SoloModel::new().expect("solo model"),
        gecko(),
        EvalConfig::default(),
        2,
    )
    .expect("evaluator");
    assert!(ev.evaluate(&[]).is_empty());
}

#[test]
fn the_drop_evaluation_scores_a_still_robot_its_fall_and_draws_one_target_per_genome() {
    let cfg = |seed: u64| EvalConfig {
        duration_s: 1.0,
        fitness: FitnessKind::DropDirectional,
        w_progress: 0.5,
        seed,
        ..EvalConfig::default()
    };
    let mut w = world();
    // No connection: every weight 0, every target 0 rad: it only falls
    // from 0.5 m to its resting height, about 0.4 m in 3-D.
    let still = Genome::new(Genome::io_nodes(), Vec::new()).expect("genome");
    let r = evaluate_genome(&mut w, &still, &gecko(), &cfg(1)).expect("evaluation");
    assert!((0.3..0.45).contains(&r.fitness), "{}", r.fitness);
    assert!(r.displacement < 0.01, "{}", r.displacement);
    // The same genome and seed meet the same target (the same fitness
    // whatever ran before); another seed draws another target.
    let mover = &random_genomes(5, 1)[0];
    let a = evaluate_genome(&mut w, mover, &gecko(), &cfg(1))
        .expect("a")
        .fitness;
    let b = evaluate_genome(&mut w, mover, &gecko(), &cfg(1))
        .expect("b")
        .fitness;
    assert_eq!(a, b);
    let c = evaluate_genome(&mut w, mover, &gecko(), &cfg(2))
        .expect("c")
        .fitness;
    assert_ne!(a, c);
    for key in 0..200 {
        let [x, y] = evaluation::drop_target_offset(7, key);
        let d = x.hypot(y);
        assert!((5.0..10.0).contains(&d), "{d}");
    }
    assert_ne!(
        evaluation::drop_target_offset(7, 1),
        evaluation::drop_target_offset(7, 2)
    );
}

#[test]
fn the_drop_fitness_is_the_3d_displacement_plus_weighted_progress() {
    let f = evaluation::drop_directional_fitness([0.0; 3], [3.0, 4.0, 0.0], [10.0, 0.0, 0.0], 0.5);
    // total 5; progress |T - S| - |T - E| = 10 - sqrt(49 + 16).
    let want = 5.0 + 0.5 * (10.0 - 65f64.sqrt());
    assert!((f - want).abs() < 1e-12, "{f} {want}");
    assert_eq!(
        evaluation::drop_directional_fitness([0.0; 3], [0.005, 0.0, 0.0], [5.0, 0.0, 0.0], 0.5),
        0.0
    );
}
