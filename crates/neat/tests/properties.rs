//! Property tests: long random operator sequences keep genomes valid and
//! are reproducible; the loader never panics.

use neat::{Genome, InnovationTracker, VariationConfig, vary};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Runs `steps` random operators over a small population; checks every
/// result and returns the final population and tracker as JSON.
fn run(seed: u64, steps: usize, cfg: &VariationConfig) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut tracker = InnovationTracker::new();
    let mut pop: Vec<Genome> = (0..6)
        .map(|_| Genome::random(cfg, &mut tracker, &mut rng))
        .collect();
    for step in 0..steps {
        let i = rng.random_range(0..pop.len());
        let j = rng.random_range(0..pop.len());
        let next = match rng.random_range(0..5) {
            0 => {
                let mut g = pop[i].clone();
                g.mutate_weights(
                    cfg.weight_mutation_prob,
                    cfg.weight_mutation_sigma,
                    cfg.weight_limit,
                    &mut rng,
                );
                g
            }
            1 => {
                let mut g = pop[i].clone();
                g.add_connection(cfg, &mut tracker, &mut rng);
                g
            }
            2 => {
                let mut g = pop[i].clone();
                g.add_node(cfg, &mut tracker, &mut rng);
                g
            }
            3 => Genome::crossover(&pop[i], &pop[j], &mut rng),
            _ => {
                let (fa, fb) = (rng.random::<f64>(), rng.random::<f64>());
                vary(&pop[i], fa, &pop[j], fb, cfg, &mut tracker, &mut rng)
            }
        };
        if let Err(e) = next.validate() {
            panic!("step {step}: invalid genome: {e}\n{}", next.to_json());
        }
        for c in next.conns() {
            assert!(
                c.weight.abs() <= cfg.weight_limit,
                "step {step}: weight {} of innovation {} leaves [-{}, {}]",
                c.weight,
                c.innovation,
                cfg.weight_limit,
                cfg.weight_limit
            );
        }
        let json = next.to_json();
        assert_eq!(Genome::from_json(&json).expect("round trip"), next);
        let mut cppn = next.compile();
        let coords = [
            rng.random_range(-1.0..=1.0),
            rng.random_range(-0.5..=0.5),
            rng.random_range(-1.0..=1.0),
            rng.random_range(-0.5..=0.5),
        ];
        let out = cppn.eval(coords);
        assert!(out.is_finite(), "step {step}: CPPN output {out}");
        assert_eq!(cppn.eval(coords).to_bits(), out.to_bits());
        let k = rng.random_range(0..pop.len());
        pop[k] = next;
    }
    let mut out = serde_json::to_string(&tracker).expect("tracker serializes");
    for g in &pop {
        out.push('\n');
        out.push_str(&g.to_json());
    }
    out
}

/// A config with heavy structural mutation, so sequences grow topology.
fn structural() -> VariationConfig {
    VariationConfig {
        add_connection_prob: 0.5,
        add_node_prob: 0.3,
        ..Default::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn operator_sequences_stay_valid_and_deterministic(seed in any::<u64>(), steps in 50usize..200) {
        let cfg = structural();
        let first = run(seed, steps, &cfg);
        let second = run(seed, steps, &cfg);
        prop_assert_eq!(first, second);
    }

    #[test]
    fn default_rates_stay_valid(seed in any::<u64>(), steps in 50usize..200) {
        run(seed, steps, &VariationConfig::default());
    }

    #[test]
    fn weights_stay_bounded_under_strong_mutation(seed in any::<u64>(), steps in 50usize..200, limit in 0.1f64..5.0) {
        // Strong perturbations (sd 4 against a bound of at most 5) would
        // leave the bound at once without the clip.
        let cfg = VariationConfig {
            weight_mutation_prob: 1.0,
            weight_mutation_sigma: 4.0,
            weight_limit: limit,
            ..structural()
        };
        run(seed, steps, &cfg);
    }

    #[test]
    fn a_genome_mutated_1000_times_keeps_its_weights_bounded(seed in any::<u64>()) {
        let cfg = VariationConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut tracker = InnovationTracker::new();
        let mut g = Genome::random(&cfg, &mut tracker, &mut rng);
        for i in 0..1000 {
            g.mutate(&cfg, &mut tracker, &mut rng);
            for c in g.conns() {
                prop_assert!(c.weight.abs() <= 3.0, "mutation {}: weight {}", i, c.weight);
            }
        }
    }

    #[test]
    fn loader_never_panics_on_garbage(text in ".{0,200}") {
        let _ = Genome::from_json(&text);
    }

    #[test]
    fn loader_never_panics_on_mutated_json(seed in any::<u64>(), edits in 1usize..6) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut tracker = InnovationTracker::new();
        let mut g = Genome::random(&structural(), &mut tracker, &mut rng);
        for _ in 0..5 {
            g.mutate(&structural(), &mut tracker, &mut rng);
        }
        let mut bytes = g.to_json().into_bytes();
        const ALPHABET: &[u8] = b"0123456789-.,:{}[]\"eEtruefalsn ";
        for _ in 0..edits {
            let at = rng.random_range(0..bytes.len());
            match rng.random_range(0..3) {
                0 => bytes[at] = ALPHABET[rng.random_range(0..ALPHABET.len())],
                1 => { bytes.remove(at); }
                _ => bytes.insert(at, ALPHABET[rng.random_range(0..ALPHABET.len())]),
            }
        }
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(parsed) = Genome::from_json(&text) {
            prop_assert!(parsed.validate().is_ok());
        }
    }

    #[test]
    fn loader_never_panics_on_edited_fields(seed in any::<u64>(), edits in 1usize..4) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut tracker = InnovationTracker::new();
        let mut g = Genome::random(&structural(), &mut tracker, &mut rng);
        for _ in 0..5 {
            g.mutate(&structural(), &mut tracker, &mut rng);
        }
        let mut value: serde_json::Value = serde_json::from_str(&g.to_json()).expect("own JSON parses");
        for _ in 0..edits {
            let (list, fields): (&str, &[&str]) = if rng.random_bool(0.5) {
                ("nodes", &["id", "act", "layer"])
            } else {
                ("conns", &["src", "dst", "w", "on", "inn"])
            };
            let Some(items) = value[list].as_array_mut() else { continue };
            if items.is_empty() { continue; }
            let at = rng.random_range(0..items.len());
            let field = fields[rng.random_range(0..fields.len())];
            let replacement = match rng.random_range(0..6) {
                0 => serde_json::json!(rng.random_range(0..12)),
                1 => serde_json::json!(rng.random_range(-3.0..3.0)),
                2 => serde_json::json!(["sin", "cube", "hidden", "output", "input"][rng.random_range(0..5)]),
                3 => serde_json::json!(rng.random_bool(0.5)),
                4 => serde_json::Value::Null,
                _ => { items.remove(at); continue; }
            };
            items[at][field] = replacement;
        }
        if let Ok(parsed) = Genome::from_json(&value.to_string()) {
            prop_assert!(parsed.validate().is_ok());
        }
    }
}

#[test]
fn structure_actually_grows() {
    // Guards against the property test passing vacuously.
    let text = run(7, 200, &structural());
    let hidden = text.matches(r#""layer":"hidden""#).count();
    assert!(hidden > 6, "only {hidden} hidden nodes in the population");
}
