//! Every grid file under configs/sweeps loads (each cell's config is
//! validated by the loader) and has the axes and seed counts of SPEC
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
    // (grid, axes, seeds, runs) from SPEC section 9.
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
                ax("death.age_max", &["4", "6", "8", "10"]),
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
    for e in std::fs::read_dir(&dir).expect("configs/sweeps").flatten() {
        let path = e.path();
        if path.extension().is_some_and(|x| x == "yaml") {
            let p = Plan::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(p.run_count() >= 1, "{}", path.display());
            n += 1;
        }
    }
    assert!(n >= 20, "{n} grid files");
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
