//! Every grid file under configs/sweeps loads (each cell's config is
//! validated by the loader) and has the axes and seed counts of docs/method.md
//! section 9, so `spatial-ee sweep configs/sweeps/<family>.yaml` runs the
//! paper's grid.

use std::path::PathBuf;

use config::ContestScore;
use sweep::Plan;

fn grid(name: &str) -> Plan {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs/sweeps")
        .join(format!("{name}.yaml"));
    Plan::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// An axis: its key and values as folder-name text.
type AxisText = (String, Vec<String>);

/// Axis keys and their values as folder-name text, in the grid's order.
fn axes(p: &Plan) -> Vec<AxisText> {
    p.axes
        .iter()
        .map(|a| {
            (
                a.key.clone(),
                a.values.iter().map(sweep::grid::value_text).collect(),
            )
        })
        .collect()
}

fn ax(key: &str, values: &[&str]) -> AxisText {
    (key.into(), values.iter().map(|v| v.to_string()).collect())
}

#[test]
fn every_family_grid_is_the_papers() {
    // (grid, axes, seeds, runs) from docs/method.md section 9.
    let families: Vec<(&str, Vec<AxisText>, usize, usize)> = vec![
        (
            "baseline",
            vec![ax("pairing.method", &["random", "proximity"])],
            10,
            20,
        ),
        (
            "zones_probabilistic_age",
            vec![
                ax("zones.count", &["5", "10", "15", "20"]),
                ax("death.age_max", &["10", "20", "35", "50"]),
            ],
            48,
            768,
        ),
        (
            "energy_proximity_nn",
            vec![
                ax("pairing.radius", &["1.5", "2.0"]),
                ax("zones.count", &["5", "10", "15", "20"]),
            ],
            48,
            384,
        ),
        (
            "event_zones_assigned_energy",
            vec![
                ax("zones.count", &["9", "11", "13", "15", "17"]),
                ax("energy.mating_cost", &["10", "25", "50"]),
            ],
            48,
            720,
        ),
        (
            "phase_transition",
            vec![ax(
                "zones.count",
                &["9", "10", "11", "12", "13", "14", "15", "16", "17"],
            )],
            48,
            432,
        ),
        (
            "density_death",
            vec![
                ax("zones.count", &["13", "15"]),
                ax("death.density.rho_c", &["3.0", "5.0", "7.0"]),
            ],
            45,
            270,
        ),
    ];
    for (name, want_axes, seeds, runs) in families {
        let p = grid(name);
        assert_eq!(p.name, name, "{name}: the grid's name");
        assert_eq!(axes(&p), want_axes, "{name}: axes");
        assert_eq!(p.seeds.len(), seeds, "{name}: seeds");
        assert_eq!(p.run_count(), runs, "{name}: runs");
    }
}

#[test]
fn the_families_are_set_up_as_the_paper_ran_them() {
    use config::{Bias, DeathMethod, PairingMethod, Relocation};
    // Density death on the event-zone setup: event zones, assigned-zone
    // bias, zone pairing, density death in place of energy death.
    let d = grid("density_death").base_config;
    assert_eq!(d.window.bias, Bias::AssignedZone);
    assert_eq!(d.pairing.method, PairingMethod::Zones);
    assert_eq!(d.zones.relocation, Relocation::Event);
    assert_eq!(d.death.method, DeathMethod::Density);
    assert!(!d.energy.enabled, "density death replaces energy death");
    let e = grid("event_zones_assigned_energy").base_config;
    assert_eq!(
        (d.zones.radius, d.zones.min_distance, d.window.duration_s),
        (e.zones.radius, e.zones.min_distance, e.window.duration_s)
    );
    // Its nearest-zone variant: the same grid, only the bias differs.
    let v = grid("density_death_nearest_zone");
    assert_eq!(v.base_config.window.bias, Bias::NearestZone);
    assert_eq!(axes(&v), axes(&grid("density_death")));
    assert_eq!((v.seeds.len(), v.run_count()), (45, 270));
    let mut same = v.base_config.clone();
    same.window.bias = Bias::AssignedZone;
    same.name = d.name.clone();
    assert_eq!(
        same, d,
        "the variant differs from the family in the bias only"
    );
    // Probabilistic age: the authors' own age_max (35) is in the grid and
    // is the config's value.
    let a = grid("zones_probabilistic_age");
    assert_eq!(a.base_config.death.method, DeathMethod::ProbabilisticAge);
    assert_eq!(a.base_config.death.age_max, 35.0);
    // Energy + nearest-neighbour bias: zone-restricted proximity pairing
    // over the zone axis, and plain proximity (no zones) at both radii.
    let n = grid("energy_proximity_nn").base_config;
    assert_eq!(n.pairing.method, PairingMethod::Zones);
    assert_eq!(n.window.bias, Bias::NearestNeighbor);
    assert_eq!(n.death.method, DeathMethod::Energy);
    let p = grid("energy_proximity_nn_no_zones");
    assert_eq!(p.base_config.pairing.method, PairingMethod::Proximity);
    assert_eq!(p.base_config.zones.count, 0);
    assert_eq!(p.base_config.window.bias, Bias::NearestNeighbor);
    assert_eq!(axes(&p), vec![ax("pairing.radius", &["1.5", "2.0"])]);
    assert_eq!((p.seeds.len(), p.run_count()), (48, 96));
    // Zones are spaced two radii apart in every zone family.
    for name in [
        "zones_probabilistic_age",
        "energy_proximity_nn",
        "event_zones_assigned_energy",
        "phase_transition",
        "density_death",
    ] {
        let z = grid(name).base_config.zones;
        assert_eq!((z.radius, z.min_distance), (2.0, 4.0), "{name}");
    }
}

#[test]
fn the_phase_transition_grid_fixes_the_mating_cost_at_25() {
    let p = grid("phase_transition");
    assert_eq!(p.base_config.energy.mating_cost, 25.0);
}

#[test]
fn the_bench_grid_runs_do_equal_work() {
    // Fitness death keeps the population constant: no run of the bench
    // grid ends early, so 8 runs split evenly over 1 or 2 workers.
    let p = grid("bench");
    assert_eq!(p.run_count(), 8);
    assert_eq!(p.base_config.death.method, config::DeathMethod::Fitness);
}

#[test]
fn every_grid_file_loads() {
    // Each cell's config is validated by the loader: a grid that names a
    // key or value the config refuses fails here, not on a cluster.
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs/sweeps");
    let mut n = 0;
    let sub = |name: &str| std::fs::read_dir(dir.join(name)).expect("a grid folder");
    for e in std::fs::read_dir(&dir)
        .expect("configs/sweeps")
        .chain(sub("paper_scaled"))
        .chain(sub("authors"))
        .chain(sub("authors/paper_scaled"))
        .flatten()
    {
        let path = e.path();
        if path.extension().is_some_and(|x| x == "yaml") {
            let p = Plan::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(p.run_count() >= 1, "{}", path.display());
            n += 1;
        }
    }
    assert!(n >= 35, "{n} grid files");
}

/// A cell's fully resolved config.
fn cell_config(p: &Plan, cell: usize) -> config::ExperimentConfig {
    let mut sets = p.fixed_sets.clone();
    sets.extend(p.cells[cell].sets.iter().cloned());
    config::load_file(&p.base, &sets).expect("cell config")
}

#[test]
fn the_authors_grids_run_their_codes_grids_under_the_profile() {
    use config::{Bias, DeathMethod, PairingMethod, Profile};
    let cases: &[(&str, &[AxisText], usize)] = &[
        (
            "authors/event_zones",
            &[
                ax("zones.count", &["9", "11", "13", "15", "17"]),
                ax("energy.mating_cost", &["10", "25", "50"]),
            ],
            48,
        ),
        (
            "authors/event_zones_code_grid",
            &[
                ax("zones.count", &["5", "10", "15", "20"]),
                ax("energy.mating_cost", &["10", "20", "30", "40", "50"]),
            ],
            3,
        ),
        (
            "authors/nearest_neighbor",
            &[
                ax("energy.mating_cost", &["10", "20", "30", "40", "50"]),
                ax("pairing.radius", &["1.5", "2.0"]),
            ],
            5,
        ),
        (
            "authors/probabilistic_age",
            &[
                ax("death.age_max", &["15", "25", "35"]),
                ax("zones.count", &["5", "10", "15", "20"]),
            ],
            5,
        ),
    ];
    for (name, want, seeds) in cases {
        let p = grid(name);
        assert_eq!(axes(&p), *want, "{name}");
        assert_eq!(p.seeds.len(), *seeds, "{name}");
        let c = &p.base_config;
        assert_eq!(c.compat.profile, Some(Profile::Authors), "{name}");
        assert!(
            c.compat.reference_loop && c.reproduction.spawn_at_radius,
            "{name}"
        );
        assert_eq!((c.population.initial, c.generations), (30, 100), "{name}");
        assert_eq!(c.window.duration_s, 60.0, "{name}");
    }
    let nn = grid("authors/nearest_neighbor").base_config;
    assert_eq!(nn.pairing.method, PairingMethod::Proximity);
    assert_eq!(nn.zones.count, 0);
    assert_eq!(nn.energy.depletion, 10.0);
    assert_eq!(nn.window.bias, Bias::NearestNeighbor);
    let pa = grid("authors/probabilistic_age").base_config;
    assert_eq!(pa.death.method, DeathMethod::ProbabilisticAge);
    assert_eq!(pa.window.bias, Bias::AssignedZone);
    assert_eq!((pa.zones.radius, pa.zones.min_distance), (2.0, 4.0));
    let ez = grid("authors/event_zones_code_grid").base_config;
    assert_eq!(
        (ez.energy.depletion, ez.death.method),
        (5.0, DeathMethod::Energy)
    );
}

#[test]
fn the_ablation_holds_the_method_each_key_alone_and_the_whole_profile() {
    let p = grid("authors/ablation");
    assert_eq!(p.axes[0].key, sweep::grid::ARM_AXIS);
    let arms: Vec<String> = p.axes[0]
        .values
        .iter()
        .map(sweep::grid::value_text)
        .collect();
    assert_eq!(arms.len(), 11);
    assert_eq!((arms[0].as_str(), arms[10].as_str()), ("method", "profile"));
    assert_eq!(axes(&p)[1], ax("zones.count", &["9", "17"]));
    assert_eq!(p.seeds, vec![1, 2]);
    assert_eq!(p.base_config.generations, 40);
    assert_eq!(p.base_config.energy.mating_cost, 25.0);
    // Cells: arm-major, zones inside.
    let method = cell_config(&p, 0);
    let profile = cell_config(&p, 20);
    assert!(method.compat.is_unused());
    // Every single-key arm changes one part of the method toward the
    // profile, and together they make the profile (but for the two keys
    // that are no arm here).
    let as_yaml = |c: &config::ExperimentConfig| serde_yaml::to_value(c).unwrap();
    let (m, pr) = (as_yaml(&method), as_yaml(&profile));
    for (arm, name) in arms.iter().enumerate().take(10).skip(1) {
        let c = as_yaml(&cell_config(&p, 2 * arm));
        assert_ne!(c, m, "arm {name}");
        for set in &p.cells[2 * arm].sets {
            let (key, _) = set.split_once('=').unwrap();
            if key == "zones.count" {
                continue;
            }
            let at = |v: &serde_yaml::Value| {
                key.split('.').try_fold(v.clone(), |n, k| n.get(k).cloned())
            };
            assert_eq!(at(&c), at(&pr), "arm {name}: {key}");
        }
    }
}

/// The paper-scale value of each (machine, full) pair: 60 s windows walk
/// 3x the metres of 20 s ones (a third of the energy per metre), and 30
/// robots are 1.5x as dense as 20 (a capacity 1.5x as high).
fn assert_rescaled(gain_per_m: (f64, f64), capacity: (f64, f64)) {
    assert!(
        (gain_per_m.1 * 3.0 - gain_per_m.0).abs() < 1e-9,
        "{gain_per_m:?}"
    );
    assert!((capacity.1 / 1.5 - capacity.0).abs() < 1e-9, "{capacity:?}");
}

#[test]
fn the_regulation_grids_are_the_issues_scales() {
    for op in [
        "zone_capacity",
        "foraging",
        "fecundity",
        "homeostasis",
        "foraging_fecundity",
        "foraging_contest",
        "reference_fitness",
        "reference_event_zones",
    ] {
        // Robots, window and evaluation seconds, generations, seeds.
        let scale = |name: String| {
            let p = grid(&name);
            let c = &p.base_config;
            (
                c.population.initial,
                c.window.duration_s,
                c.evaluation.duration_s,
                c.generations,
                p.seeds.len(),
            )
        };
        assert_eq!(
            scale(format!("regulation_{op}")),
            (20, 20.0, 20.0, 40, 6),
            "regulation_{op}"
        );
        assert_eq!(
            scale(format!("regulation_{op}_full")),
            (30, 60.0, 60.0, 100, 48),
            "regulation_{op}_full"
        );
    }
    let h = grid("regulation_homeostasis")
        .base_config
        .regulation
        .homeostasis;
    assert!(h.enabled && h.target == 20);
    // Foraging + fecundity: the machine grid sets the values measured at
    // its scale, which the paper-scale base holds rescaled (60 s windows
    // walk 3x the metres, 30 robots are 1.5x as dense); its ablation grid
    // is the same runs with one operator or both off.
    let small = grid("regulation_foraging_fecundity").base_config;
    let full = grid("regulation_foraging_fecundity_full").base_config;
    let (f, k) = (small.regulation.foraging, small.regulation.fecundity);
    assert!(f.enabled && k.enabled && f.mating_threshold == 0.0);
    assert_eq!((f.gain_per_m, k.capacity), (20.0, 2.5));
    assert_rescaled(
        (f.gain_per_m, full.regulation.foraging.gain_per_m),
        (k.capacity, full.regulation.fecundity.capacity),
    );
    let ablation = grid("regulation_foraging_fecundity_ablation");
    assert_eq!(ablation.base_config, small);
    assert_eq!(
        axes(&ablation),
        vec![
            ax("regulation.foraging.enabled", &["false", "true"]),
            ax("regulation.fecundity.enabled", &["false", "true"]),
        ]
    );
    assert_eq!(ablation.cells.len(), 3, "both on is the main grid");
    // Foraging + contest: the same, K rescaled alike; the contest is by
    // fitness, its scores grid the same runs by the two embodied scores.
    let small = grid("regulation_foraging_contest").base_config;
    let full = grid("regulation_foraging_contest_full").base_config;
    let (f, c) = (small.regulation.foraging, small.regulation.contest);
    assert!(f.enabled && c.enabled && !small.regulation.fecundity.enabled);
    assert_eq!(
        (f.gain_per_m, c.capacity, c.by),
        (20.0, 2.0, ContestScore::Fitness)
    );
    assert_rescaled(
        (f.gain_per_m, full.regulation.foraging.gain_per_m),
        (c.capacity, full.regulation.contest.capacity),
    );
    let scores = grid("regulation_foraging_contest_scores");
    assert_eq!(scores.base_config, small);
    assert_eq!(
        axes(&scores),
        vec![ax("regulation.contest.by", &["walked", "energy"])]
    );
    let ablation = grid("regulation_foraging_contest_ablation");
    assert_eq!(ablation.base_config, small);
    assert_eq!(
        axes(&ablation),
        vec![ax("regulation.foraging.enabled", &["false"])]
    );
    let z = grid("regulation_reference_event_zones_full").base_config;
    assert_eq!((z.zones.count, z.energy.mating_cost), (15, 25.0));
    // The 30-zone twins: the same grid but for the zones.
    for op in [
        "zone_capacity",
        "foraging",
        "fecundity",
        "homeostasis",
        "reference_event_zones",
    ] {
        let small = grid(&format!("regulation_{op}")).base_config;
        let z30 = grid(&format!("regulation_{op}_z30")).base_config;
        assert_eq!(
            (
                z30.zones.count,
                z30.zones.min_distance,
                z30.energy.mating_cost
            ),
            (30, 3.5, 25.0),
            "regulation_{op}_z30"
        );
        let mut back = z30.clone();
        back.name.clone_from(&small.name);
        back.zones = small.zones;
        assert_eq!(
            back, small,
            "regulation_{op}_z30 differs from regulation_{op} beyond the zones"
        );
    }
}

fn scaled(name: &str) -> Plan {
    grid(&format!("paper_scaled/{name}"))
}

#[test]
fn the_paper_scaled_grids_keep_what_decides_the_dynamics() {
    // (grid, window s, generations, cells, seeds): 30 robots and the
    // family's own window, evaluation and generations; fewer seeds.
    for (name, window, generations, cells, seeds) in [
        ("baseline", 30.0, 50, 2, 3),
        ("zones_probabilistic_age", 60.0, 100, 4, 1),
        ("energy_proximity_nn", 60.0, 100, 4, 1),
        ("event_zones", 60.0, 100, 9, 2),
        ("phase_transition", 60.0, 100, 12, 1),
        ("density_death", 60.0, 100, 4, 1),
    ] {
        let p = scaled(name);
        let c = &p.base_config;
        assert_eq!(c.population.initial, 30, "{name}");
        assert_eq!((c.population.min, c.population.max), (1, 100), "{name}");
        assert_eq!(c.window.duration_s, window, "{name}");
        assert_eq!(c.evaluation.duration_s, window, "{name}");
        assert_eq!(c.generations, generations, "{name}");
        assert_eq!((p.cells.len(), p.seeds.len()), (cells, seeds), "{name}");
        if c.zones.count > 0 {
            assert_eq!((c.zones.radius, c.zones.min_distance), (2.0, 4.0), "{name}");
        }
    }
    // The event-zone grid: the paper's three costs at zone counts 9..17.
    assert_eq!(
        axes(&scaled("event_zones")),
        vec![
            ax("zones.count", &["9", "13", "17"]),
            ax("energy.mating_cost", &["10", "25", "50"]),
        ]
    );
    // The phase-transition grid: the method and three arms that each
    // change one thing (the authors' loop, their 2.5 m radius, free
    // placement), each over zones 9, 13, 17 at cost 25.
    let p = scaled("phase_transition");
    assert_eq!(p.base_config.energy.mating_cost, 25.0);
    let arms: Vec<Vec<String>> = p.cells.iter().map(|c| c.sets[1..].to_vec()).collect();
    let mut arms_once = arms.clone();
    arms_once.dedup();
    arms_once.sort();
    arms_once.dedup();
    assert_eq!(
        arms_once,
        vec![
            vec![
                "compat.reference_loop=false".to_owned(),
                "zones.radius=2.0".to_owned(),
                "zones.min_distance=0.0".to_owned()
            ],
            vec![
                "compat.reference_loop=false".to_owned(),
                "zones.radius=2.0".to_owned(),
                "zones.min_distance=4.0".to_owned()
            ],
            vec![
                "compat.reference_loop=false".to_owned(),
                "zones.radius=2.5".to_owned(),
                "zones.min_distance=4.0".to_owned()
            ],
            vec![
                "compat.reference_loop=true".to_owned(),
                "zones.radius=2.0".to_owned(),
                "zones.min_distance=4.0".to_owned()
            ],
        ]
    );
    // Its method arm is the event-zone grid's cost-25 column, run for run.
    let mut method = p.base_config.clone();
    method.name = scaled("event_zones").base_config.name;
    let mut ez = scaled("event_zones").base_config;
    ez.energy.mating_cost = 25.0;
    assert_eq!(method, ez);
    for name in [
        "baseline",
        "zones_probabilistic_age",
        "energy_proximity_nn",
        "density_death",
    ] {
        let p = scaled(name);
        let family = grid(name);
        for a in &p.axes {
            let full = family
                .axes
                .iter()
                .find(|f| f.key == a.key)
                .unwrap_or_else(|| panic!("{name}: axis {} not in the family's grid", a.key));
            for v in &a.values {
                assert!(full.values.contains(v), "{name}: {} = {v:?}", a.key);
            }
        }
    }
}

#[test]
fn the_contest_is_held_against_truncation_on_its_own_grid() {
    let contest = grid("regulation_foraging_contest").base_config;
    let t = grid("regulation_foraging_contest_truncation");
    let c = &t.base_config;
    assert_eq!(c.death.method, config::DeathMethod::Fitness);
    assert!(!c.regulation.contest.enabled && c.regulation.foraging.enabled);
    let mut same = c.clone();
    same.death = contest.death;
    same.regulation.contest = contest.regulation.contest;
    same.name = contest.name.clone();
    assert_eq!(same, contest, "only the death rule differs");
    assert_eq!(t.seeds, grid("regulation_foraging_contest").seeds);
    let a = grid("regulation_foraging_contest_arena50").base_config;
    assert_eq!((a.world.width, a.world.height), (50.0, 50.0));
    let at = grid("regulation_foraging_contest_arena50_truncation").base_config;
    assert_eq!(
        (at.world.width, at.death.method),
        (50.0, config::DeathMethod::Fitness)
    );
}
