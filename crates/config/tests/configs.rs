//! Config parsing: defaults, overrides, and a table of bad configs with the
//! error text each must produce.

use config::{
    Bias, DeathMethod, DirectionFrame, ExperimentConfig, PairingMethod, Relocation, from_yaml,
    to_yaml,
};

#[test]
fn empty_config_is_the_spec_defaults() {
    let c = from_yaml("empty.yaml", "", &[]).expect("defaults are valid");
    assert_eq!(c, ExperimentConfig::default());
    assert_eq!(c.population.initial, 30);
    assert_eq!(c.generations, 100);
    assert_eq!(c.window.duration_s, 60.0);
    assert_eq!(c.pairing.radius, 10.0);
    assert_eq!(c.reproduction.spawn_radius, 3.0);
    assert_eq!(c.zones.radius, 2.0);
    assert_eq!(c.energy.initial, 100.0);
    assert_eq!(c.energy.depletion, 5.0);
    assert_eq!(c.death.density.sigma, 3.0);
    assert_eq!(c.death.density.p_base, 0.01);
    assert_eq!(c.death.density.p_max, 0.1);
    assert_eq!(c.variation.crossover_prob, 0.9);
    assert_eq!(c.variation.weight_mutation_prob, 0.8);
    assert_eq!(c.variation.weight_mutation_sigma, 0.5);
    assert_eq!(c.variation.add_connection_prob, 0.05);
    assert_eq!(c.variation.add_node_prob, 0.03);
    assert_eq!(c.substrate.prune_threshold, 0.2);
    // docs/method.md, Revisions 2026-12-16.
    assert_eq!((c.population.min, c.population.max), (1, 100));
    assert_eq!(c.zones.relocation, Relocation::Event);
    assert_eq!(c.window.frame, DirectionFrame::World);
    assert_eq!(c.evaluation.frame, DirectionFrame::World);
    assert_eq!(c.evaluation.duration_s, 60.0);
    assert_eq!(c.variation.weight_limit, 3.0);
    assert_eq!(c.window.actuation_delay_steps, 0);
}

#[test]
fn the_evaluation_is_as_long_as_the_window_unless_set() {
    let c = from_yaml("w.yaml", "window: {duration_s: 30}\n", &[]).expect("valid");
    assert_eq!(c.evaluation.duration_s, 30.0);
    let c = from_yaml(
        "w.yaml",
        "window: {duration_s: 30}\nevaluation: {fitness: distance}\n",
        &[],
    )
    .expect("valid");
    assert_eq!(c.evaluation.duration_s, 30.0);
    let c = from_yaml("w.yaml", "", &["window.duration_s=12".into()]).expect("valid");
    assert_eq!(c.evaluation.duration_s, 12.0);
    let c = from_yaml(
        "w.yaml",
        "window: {duration_s: 30}\nevaluation: {duration_s: 10}\n",
        &[],
    )
    .expect("valid");
    assert_eq!((c.window.duration_s, c.evaluation.duration_s), (30.0, 10.0));
    // The resolved file states both, so a resumed run reads the same.
    let again =
        from_yaml("resolved", &to_yaml(&c), &["window.duration_s=5".into()]).expect("valid");
    assert_eq!(again.evaluation.duration_s, 10.0);
}

#[test]
fn resolved_yaml_round_trips() {
    let c = from_yaml(
        "x.yaml",
        "window:\n  bias: nearest_zone\nzones:\n  count: 5\n",
        &[],
    )
    .expect("valid");
    let again = from_yaml("resolved", &to_yaml(&c), &[]).expect("resolved config parses");
    assert_eq!(c, again);
}

#[test]
fn overrides_apply_before_validation() {
    let c = from_yaml(
        "x.yaml",
        "pairing:\n  method: random\n",
        &[
            "pairing.method=zones".into(),
            "zones.count=7".into(),
            "death.method=probabilistic_age".into(),
            "seed=42".into(),
            "window.bias=assigned_zone".into(),
        ],
    )
    .expect("valid");
    assert_eq!(c.pairing.method, PairingMethod::Zones);
    assert_eq!(c.zones.count, 7);
    assert_eq!(c.death.method, DeathMethod::ProbabilisticAge);
    assert_eq!(c.seed, 42);
    assert_eq!(c.window.bias, Bias::AssignedZone);
}

/// (file text, overrides, a piece of text the error must contain)
const BAD: &[(&str, &[&str], &str)] = &[
    (
        "window: {actuation_delay_steps: 2}\n",
        &[],
        "`window.actuation_delay_steps` = 2 is not allowed: must be 0 (a command drives the physics step it was computed for) or 1 (it drives from the next physics step on)",
    ),
    (
        "evaluation: {actuation_delay_steps: 1}\n",
        &[],
        "unknown key `evaluation.actuation_delay_steps`",
    ),
    (
        "population: {min: 0}\n",
        &[],
        "`population.min` = 0 is not allowed: must be an integer in [1, population.initial = 30]",
    ),
    (
        "population: {initial: 40}\nworld: {width: 5, height: 5}\n",
        &[],
        "`population.initial` = 40 is not allowed: must be at most 10 robots for a 5 m x 5 m world",
    ),
    (
        "variation: {weight_limit: 0}\n",
        &[],
        "variation.weight_limit = 0: must be a finite number > 0",
    ),
    (
        "windw:\n  duration_s: 3\n",
        &[],
        "unknown key `windw`, did you mean `window`?",
    ),
    (
        "window:\n  bais: none\n",
        &[],
        "unknown key `window.bais`, did you mean `window.bias`?",
    ),
    (
        "window:\n  bais: none\n",
        &[],
        "valid keys under `window`: duration_s, bias, frame, decimation, actuation_delay_steps, trajectory_interval_s",
    ),
    (
        "death:\n  density:\n    rho: 3\n",
        &[],
        "unknown key `death.density.rho`, did you mean `death.density.rho_c`?",
    ),
    (
        "zzzzzzzzzz: 1\n",
        &[],
        "unknown key `zzzzzzzzzz`; valid keys: name, seed, generations",
    ),
    (
        "window:\n  bias: closest\n",
        &[],
        "`window.bias`: unknown variant `closest`, expected one of `nearest_neighbor`, `nearest_zone`, `assigned_zone`, `none`",
    ),
    (
        "death:\n  method: old_age\n",
        &[],
        "`death.method`: unknown variant `old_age`, expected one of `fitness`, `age`, `probabilistic_age`, `energy`, `density`, `parents_die`",
    ),
    (
        "pairing:\n  method: nearest\n",
        &[],
        "expected one of `proximity`, `random`, `zones`",
    ),
    (
        "zones:\n  relocation: sometimes\n",
        &[],
        "expected one of `static`, `interval`, `event`",
    ),
    (
        "window:\n  frame: robot\n",
        &[],
        "`window.frame`: unknown variant `robot`",
    ),
    (
        "population:\n  initial: lots\n",
        &[],
        "`population.initial`: invalid type: string \"lots\"",
    ),
    (
        "generations: 0\n",
        &[],
        "`generations` = 0 is not allowed: must be an integer >= 1",
    ),
    (
        "pairing:\n  radius: -1\n",
        &[],
        "`pairing.radius` = -1 is not allowed: must be a finite number > 0",
    ),
    (
        "population:\n  initial: 200\n",
        &[],
        "`population.initial` = 200 is not allowed: must be an integer in [1, 150]",
    ),
    (
        "population:\n  max: 10\n",
        &[],
        "`population.max` = 10 is not allowed: must be an integer in [population.initial = 30, 150]",
    ),
    (
        "death:\n  method: energy\n",
        &[],
        "`energy.enabled` = false is not allowed: must be true when death.method is energy",
    ),
    (
        "pairing:\n  method: zones\n",
        &[],
        "`zones.count` = 0 is not allowed: must be an integer >= 1 when pairing.method is zones",
    ),
    (
        "window:\n  bias: assigned_zone\n",
        &[],
        "`zones.count` = 0 is not allowed",
    ),
    (
        "death:\n  method: density\n  density:\n    p_max: 1.5\n",
        &[],
        "`death.density.p_max` = 1.5 is not allowed: must be a probability in [0, 1]",
    ),
    (
        "zones:\n  count: 40\n  min_distance: 10\n",
        &[],
        "`zones.min_distance` = 10 is not allowed: must be small enough for 40 zones to fit",
    ),
    (
        "window:\n  duration_s: .nan\n",
        &[],
        "`window.duration_s` = NaN is not allowed: must be a finite number > 0",
    ),
    (
        "substrate:\n  n_joints: 6\n",
        &[],
        "`substrate.n_joints` = 6 is not allowed: must be 8",
    ),
    (
        // Found by tests/properties.rs: laid out before this check, it
        // asked the allocator for 5e18 joints and aborted.
        "",
        &["substrate.n_joints=5423353306814599648"],
        "`substrate.n_joints` = 5423353306814599648 is not allowed: must be 8",
    ),
    (
        "regulation:\n  contest: {enabled: true, by: luck}\n",
        &[],
        "`regulation.contest.by`: unknown variant `luck`, expected one of `walked`, `energy`, `fitness`",
    ),
    (
        "regulation:\n  contest: {enabled: true, capacity: 0}\n",
        &[],
        "`regulation.contest.capacity` = 0 is not allowed: must be a finite number > 0",
    ),
    (
        "regulation:\n  contest: {enabled: true, by: energy}\n",
        &[],
        "`energy.enabled` = false is not allowed: must be true when regulation.contest.by is energy",
    ),
    ("variation:\n  crossover_prob: 2\n", &[], "`variation`:"),
    ("evaluation:\n  duration_s: -3\n", &[], "`evaluation`:"),
    ("window: [1, 2\n", &[], "not valid YAML"),
    ("- 1\n- 2\n", &[], "the config must be a mapping"),
    (
        "",
        &["window.bais=none"],
        "unknown key `window.bais`, did you mean `window.bias`?",
    ),
    (
        "",
        &["window.bias"],
        "--set window.bias: expected key.path=value",
    ),
    (
        "",
        &["seed=1", "seed.x=2"],
        "--set seed.x=2: `seed` is not a section",
    ),
    ("", &["pairing..radius=3"], "empty key in the path"),
    ("", &["pairing.radius="], "empty value"),
];

#[test]
fn bad_configs_give_the_expected_errors() {
    for (text, overrides, want) in BAD {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        match from_yaml("bad.yaml", text, &overrides) {
            Ok(_) => panic!("accepted bad config {text:?} {overrides:?}"),
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains(want),
                    "config {text:?} {overrides:?}\n  error: {msg}\n  wanted: {want}"
                );
            }
        }
    }
}
