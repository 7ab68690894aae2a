//! `compat.profile: authors` and the keys it sets (configs/README.md).

use config::{
    AUTHORS_PROFILE, ExperimentConfig, FitnessKind, JointInputOrder, Profile, ZonePlacement,
    from_yaml, profile_resolution, to_yaml,
};

fn load(yaml: &str, sets: &[&str]) -> Result<ExperimentConfig, String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    from_yaml("t.yaml", yaml, &sets).map_err(|e| e.to_string())
}

#[test]
fn the_authors_profile_turns_on_every_key() {
    let c = load("compat: {profile: authors}\n", &[]).unwrap();
    assert_eq!(c.compat.profile, Some(Profile::Authors));
    assert!(c.compat.reference_loop);
    assert!(c.compat.window_yaw_zero);
    assert!(c.compat.core_geom_position);
    assert_eq!(c.compat.spawn_height, Some(0.237));
    assert!(c.compat.reassign_on_relocation);
    assert!(c.compat.neighbor_dead_zone);
    assert!(c.compat.last_generation_window_only);
    assert_eq!(c.zones.placement, ZonePlacement::Box);
    assert_eq!(c.zones.margin, 1.0);
    assert!(c.reproduction.spawn_at_radius);
    assert_eq!(c.substrate.joint_input_order, JointInputOrder::Qpos);
    assert_eq!(c.evaluation.fitness, FitnessKind::DropDirectional);
    assert_eq!(c.evaluation.w_progress, 0.5);
    // Every key of the profile differs from the method's default, and the
    // resolution reports each at the profile's value.
    let resolved = profile_resolution(&c).unwrap();
    assert_eq!(resolved.len(), AUTHORS_PROFILE.len());
    for ((key, value, own), (pkey, pvalue, default)) in resolved.iter().zip(AUTHORS_PROFILE) {
        assert_eq!(key, pkey);
        assert!(!own, "{key} = {value}");
        assert_ne!(pvalue, default, "{key}");
        // The default is what a config without the profile has.
        let plain = load("", &[]).unwrap();
        let plain_value = serde_yaml::to_value(&plain).unwrap();
        let at = key.split('.').try_fold(&plain_value, |n, k| n.get(k));
        let want: serde_yaml::Value = serde_yaml::from_str(default).unwrap();
        if let Some(v) = at {
            assert_eq!(v, &want, "{key}");
        }
    }
    // Resolving is idempotent: the resolved config reads back the same.
    let again = load(&to_yaml(&c), &[]).unwrap();
    assert_eq!(again, c);
}

#[test]
fn a_key_the_config_sets_keeps_its_value_under_the_profile() {
    let c = load(
        "compat: {profile: authors, reference_loop: false}\nzones: {placement: torus}\n",
        &["evaluation.fitness=distance"],
    )
    .unwrap();
    assert!(!c.compat.reference_loop);
    assert_eq!(c.zones.placement, ZonePlacement::Torus);
    assert_eq!(c.evaluation.fitness, FitnessKind::Distance);
    assert!(c.compat.window_yaw_zero);
    let own: Vec<&str> = profile_resolution(&c)
        .unwrap()
        .into_iter()
        .filter(|(_, _, own)| *own)
        .map(|(k, _, _)| k)
        .collect();
    assert_eq!(
        own,
        vec![
            "compat.reference_loop",
            "zones.placement",
            "evaluation.fitness"
        ]
    );
    // Without a profile there is nothing to resolve.
    assert!(profile_resolution(&load("", &[]).unwrap()).is_none());
}

#[test]
fn the_new_keys_are_absent_from_a_config_that_sets_none() {
    let text = to_yaml(&load("zones: {count: 5}\n", &[]).unwrap());
    for key in [
        "compat",
        "placement",
        "margin",
        "spawn_at_radius",
        "joint_input_order",
    ] {
        assert!(!text.contains(key), "{key} in\n{text}");
    }
    // One key set: that one alone is recorded.
    let text = to_yaml(&load("compat: {window_yaw_zero: true}\n", &[]).unwrap());
    assert!(
        text.contains("compat:\n  window_yaw_zero: true\n"),
        "{text}"
    );
    assert!(!text.contains("reference_loop"), "{text}");
}

#[test]
fn bad_values_of_the_new_keys_name_the_key_and_what_is_allowed() {
    let cases: &[(&str, &str)] = &[
        ("compat: {profile: authorz}\n", "expected `authors`"),
        ("zones: {placement: square}\n", "expected `torus` or `box`"),
        (
            "zones: {placement: box, margin: 11, radius: 2, count: 1}\n",
            "`zones.margin` = 11 is not allowed",
        ),
        (
            "zones: {margin: -1}\n",
            "`zones.margin` = -1 is not allowed",
        ),
        (
            "compat: {spawn_height: 0.05}\n",
            "`compat.spawn_height` = 0.05 is not allowed: must be a height in [0.11, 10] m",
        ),
        (
            "substrate: {joint_input_order: tree}\n",
            "expected `actuator` or `qpos`",
        ),
        (
            "evaluation: {fitness: drop}\n",
            "expected one of `distance`, `directional`, `drop_directional`",
        ),
        (
            "compat: {window_yaw_zer: true}\n",
            "did you mean `compat.window_yaw_zero`?",
        ),
    ];
    for (yaml, want) in cases {
        let e = load(yaml, &[]).expect_err(yaml);
        assert!(e.contains(want), "{yaml}: {e}");
    }
}
