//! Property tests of the config loader: random trees of valid keys (every
//! leaf path of the resolved default config) with random values of every
//! YAML kind, random overrides and random text. Each gives a valid config
//! or a clear error, never a panic; a config that loads round-trips
//! through `to_yaml`.

use config::{ExperimentConfig, from_yaml, to_yaml};
use proptest::prelude::*;
use serde_yaml::{Mapping, Value};

/// Every leaf key path of the resolved default config, with its value.
fn leaves() -> Vec<(Vec<String>, Value)> {
    fn walk(v: &Value, path: &mut Vec<String>, out: &mut Vec<(Vec<String>, Value)>) {
        match v {
            Value::Mapping(m) => {
                for (k, child) in m {
                    path.push(k.as_str().unwrap_or_default().to_string());
                    walk(child, path, out);
                    path.pop();
                }
            }
            other => out.push((path.clone(), other.clone())),
        }
    }
    let tree: Value =
        serde_yaml::from_str(&to_yaml(&ExperimentConfig::default())).expect("default YAML");
    let mut out = Vec::new();
    walk(&tree, &mut Vec::new(), &mut out);
    out
}

/// A YAML value of any kind, absurd ones included.
fn value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<i64>().prop_map(|i| Value::Number(i.into())),
        (-5i64..200).prop_map(|i| Value::Number(i.into())),
        any::<f64>().prop_map(|f| Value::Number(f.into())),
        prop_oneof![
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(-1e300),
            Just(0.0),
            Just(-0.5),
            Just(1e-12)
        ]
        .prop_map(|f| Value::Number(f.into())),
        "[a-z_]{0,12}".prop_map(Value::String),
        prop::sample::select(vec![
            "nearest_neighbor",
            "nearest_zone",
            "none",
            "proximity",
            "random",
            "fitness",
            "age",
            "heading",
            "world",
            "zstd"
        ])
        .prop_map(|s| Value::String(s.to_string())),
    ];
    leaf.prop_recursive(2, 8, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Sequence),
            prop::collection::vec(("[a-z]{1,6}", inner), 0..3).prop_map(|kv| {
                Value::Mapping(kv.into_iter().map(|(k, v)| (Value::String(k), v)).collect())
            }),
        ]
    })
}

fn insert(tree: &mut Mapping, path: &[String], v: Value) {
    let (last, sections) = path.split_last().expect("a non-empty path");
    let mut node = tree;
    for k in sections {
        let entry = node
            .entry(Value::String(k.clone()))
            .or_insert_with(|| Value::Mapping(Mapping::new()));
        if !entry.is_mapping() {
            *entry = Value::Mapping(Mapping::new());
        }
        node = entry.as_mapping_mut().expect("a mapping");
    }
    node.insert(Value::String(last.clone()), v);
}

/// A loaded config is valid and round-trips through `to_yaml`.
fn check_loaded(r: Result<ExperimentConfig, config::ConfigError>) -> Result<(), TestCaseError> {
    match r {
        Ok(c) => {
            let again = from_yaml("round trip", &to_yaml(&c), &[]);
            prop_assert!(again.is_ok(), "{:?}", again.err());
            // Compared as YAML text: a key the config only checks when it
            // is used (say `death.age_max` under fitness death) may hold
            // NaN, which `PartialEq` never finds equal to itself.
            prop_assert_eq!(again.ok().map(|a| to_yaml(&a)), Some(to_yaml(&c)));
        }
        Err(e) => prop_assert!(!e.to_string().is_empty()),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn random_trees_of_valid_keys_load_or_fail_clearly(
        picks in prop::collection::vec((any::<prop::sample::Index>(), value(), any::<bool>()), 1..12)
    ) {
        let leaves = leaves();
        let mut tree = Mapping::new();
        for (i, v, keep_default) in picks {
            let (path, default) = &leaves[i.index(leaves.len())];
            insert(&mut tree, path, if keep_default { default.clone() } else { v });
        }
        let text = serde_yaml::to_string(&Value::Mapping(tree)).expect("YAML text");
        check_loaded(from_yaml("random.yaml", &text, &[]))?;
    }

    #[test]
    fn random_overrides_load_or_fail_clearly(
        picks in prop::collection::vec((any::<prop::sample::Index>(), value()), 1..6)
    ) {
        let leaves = leaves();
        let overrides: Vec<String> = picks
            .into_iter()
            .map(|(i, v)| {
                let (path, _) = &leaves[i.index(leaves.len())];
                let v = serde_yaml::to_string(&v).unwrap_or_default();
                format!("{}={}", path.join("."), v.trim())
            })
            .collect();
        check_loaded(from_yaml("overrides", "", &overrides))?;
    }

    #[test]
    fn random_text_never_panics(text in "(?s).{0,300}") {
        check_loaded(from_yaml("garbage.yaml", &text, &[]))?;
    }

    #[test]
    fn mutated_default_text_never_panics(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8)
    ) {
        let mut text = to_yaml(&ExperimentConfig::default()).into_bytes();
        for (i, b) in edits {
            let at = i.index(text.len());
            text[at] = b;
        }
        let text = String::from_utf8_lossy(&text).into_owned();
        check_loaded(from_yaml("mutated.yaml", &text, &[]))?;
    }
}
