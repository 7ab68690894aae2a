//! Property tests of the grid-file loader: damaged grid files and random
//! trees of grid keys with random values always give a clear error or a
//! checked plan, never a panic.

use std::path::PathBuf;

use proptest::prelude::*;
use sweep::Plan;

/// The smoke grid, whose relative `base` resolves next to it.
fn smoke() -> (PathBuf, String) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs/sweeps/smoke.yaml");
    let text = std::fs::read_to_string(&path).expect("configs/sweeps/smoke.yaml");
    (path, text)
}

fn scalar() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("-1".to_string()),
        Just("0".to_string()),
        Just("3".to_string()),
        Just("1e300".to_string()),
        Just(".nan".to_string()),
        Just("true".to_string()),
        Just("null".to_string()),
        Just("[]".to_string()),
        Just("{}".to_string()),
        Just("[2, 3]".to_string()),
        Just("[9, 9]".to_string()),
        Just("\"x\"".to_string()),
        Just("{zones.count: 2}".to_string()),
        Just("[{zones.count: 2}]".to_string()),
        "[a-z.]{1,12}",
    ]
}

fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("name".to_string()),
        Just("base".to_string()),
        Just("set".to_string()),
        Just("axes".to_string()),
        Just("seeds".to_string()),
        Just("exclude".to_string()),
        Just("include".to_string()),
        Just("zones.count".to_string()),
        "[a-z_]{1,8}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn damaged_grid_files_never_panic(seed in any::<u64>(), edits in 1usize..8) {
        use rand::{Rng, SeedableRng};
        let (path, text) = smoke();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut bytes = text.into_bytes();
        const ALPHABET: &[u8] = b"0123456789-.,:{}[]\"' \n#abcxyz";
        for _ in 0..edits {
            let at = rng.random_range(0..bytes.len());
            match rng.random_range(0..3) {
                0 => bytes[at] = ALPHABET[rng.random_range(0..ALPHABET.len())],
                1 => { bytes.remove(at); }
                _ => bytes.insert(at, ALPHABET[rng.random_range(0..ALPHABET.len())]),
            }
        }
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(plan) = Plan::from_yaml(&path, &text) {
            prop_assert!(plan.run_count() >= 1);
        }
    }

    #[test]
    fn random_trees_of_grid_keys_never_panic(entries in proptest::collection::vec((key(), scalar()), 0..7)) {
        let (path, _) = smoke();
        let mut text = String::from("base: ../event_zones_assigned_energy.yaml\n");
        for (k, v) in &entries {
            text.push_str(&format!("{k}: {v}\n"));
        }
        match Plan::from_yaml(&path, &text) {
            Ok(plan) => prop_assert!(plan.run_count() >= 1),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}
