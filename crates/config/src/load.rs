//! Reading, checking and overriding configs.

use std::path::Path;

use serde_yaml::{Mapping, Value};

use crate::experiment::ExperimentConfig;

/// What is wrong with a config.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("reading config {path}")]
    Read {
        /// File path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not YAML at all.
    #[error("{origin}: not valid YAML: {message}")]
    Syntax {
        /// File name or `--set`.
        origin: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A key that no setting has.
    #[error("{origin}: unknown key `{path}`{suggestion}; valid keys{under}: {valid}")]
    UnknownKey {
        /// File name or `--set`.
        origin: String,
        /// Full dotted path of the unknown key.
        path: String,
        /// ", did you mean `...`?" or empty.
        suggestion: String,
        /// " under `section`" or empty at the top level.
        under: String,
        /// The keys allowed at that place.
        valid: String,
    },
    /// A value of the wrong type or an unknown choice.
    #[error("{origin}: `{path}`: {message}")]
    Value {
        /// File name or `--set`.
        origin: String,
        /// Full dotted path of the key.
        path: String,
        /// What serde expected.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("`{key}` = {value} is not allowed: must be {allowed}")]
    Invalid {
        /// Full dotted path of the key.
        key: String,
        /// The rejected value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A section's own validation failed.
    #[error("`{0}`: {1}")]
    Section(String, String),
    /// A malformed `--set` argument.
    #[error("--set {arg}: {message}")]
    Override {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
}

/// The key tree of the defaults: every valid key at every place.
fn defaults_tree() -> Value {
    let mut tree = serde_yaml::to_value(ExperimentConfig::default())
        .expect("the default config serializes to YAML");
    // Left out of the YAML while unused, but valid keys all the same.
    if let Value::Mapping(top) = &mut tree {
        top.insert(
            Value::String("slots".into()),
            serde_yaml::to_value(crate::experiment::SlotsConfig::default())
                .expect("the slots section serializes to YAML"),
        );
        if let Some(Value::Mapping(death)) = top.get_mut("death") {
            death.insert(Value::String("keep".into()), Value::Number(0.into()));
        }
        // Every compat key set, so that each appears in the schema.
        let compat = crate::experiment::CompatConfig {
            profile: Some(crate::experiment::Profile::Authors),
            reference_loop: true,
            window_yaw_zero: true,
            core_geom_position: true,
            spawn_height: Some(crate::experiment::DEFAULT_SPAWN_HEIGHT),
            reassign_on_relocation: true,
            neighbor_dead_zone: true,
            last_generation_window_only: true,
        };
        top.insert(
            Value::String("compat".into()),
            serde_yaml::to_value(compat).expect("the compat section serializes to YAML"),
        );
        // Keys left out of the YAML at their defaults.
        let mut add = |section: &str, key: &str, value: Value| {
            if let Some(Value::Mapping(m)) = top.get_mut(section) {
                m.insert(Value::String(key.into()), value);
            }
        };
        add("zones", "placement", Value::String("torus".into()));
        add("zones", "margin", Value::Number(1.into()));
        add("reproduction", "spawn_at_radius", Value::Bool(false));
        add(
            "substrate",
            "joint_input_order",
            Value::String("actuator".into()),
        );
    }
    tree
}

/// `compat.profile`: every key of the named profile that the tree does not
/// set itself is set to the profile's value (a key the config or a `--set`
/// gives keeps its value). A profile that is not a known name is left for
/// serde to name with the allowed values.
fn apply_profile(origin: &str, mut tree: Value) -> Result<Value, ConfigError> {
    let profile = tree
        .get("compat")
        .and_then(|c| c.get("profile"))
        .and_then(Value::as_str)
        .map(str::to_owned);
    if profile.as_deref() != Some("authors") {
        return Ok(tree);
    }
    for (key, value, _) in crate::experiment::AUTHORS_PROFILE {
        let keys: Vec<&str> = key.split('.').collect();
        let (last, parents) = keys
            .split_last()
            .expect("invariant: profile keys are dotted paths");
        let map = section_at(&mut tree, parents).map_err(|depth| ConfigError::Value {
            origin: origin.to_string(),
            path: keys[..depth].join("."),
            message: "must be a section (compat.profile sets keys under it)".into(),
        })?;
        let k = Value::String((*last).to_string());
        if !map.contains_key(&k) {
            let v: Value =
                serde_yaml::from_str(value).expect("invariant: profile values are YAML scalars");
            map.insert(k, v);
        }
    }
    Ok(tree)
}

fn key_name(k: &Value) -> String {
    match k {
        Value::String(s) => s.clone(),
        other => serde_yaml::to_string(other)
            .unwrap_or_default()
            .trim()
            .to_string(),
    }
}

/// Reject keys the schema does not have, naming the nearest valid one.
fn check_keys(
    origin: &str,
    user: &Mapping,
    schema: &Mapping,
    prefix: &str,
) -> Result<(), ConfigError> {
    for (k, v) in user {
        let name = key_name(k);
        let path = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        match schema.get(k) {
            Some(Value::Mapping(sub_schema)) => {
                if let Value::Mapping(sub_user) = v {
                    check_keys(origin, sub_user, sub_schema, &path)?;
                }
            }
            Some(_) => {}
            None => {
                let valid: Vec<String> = schema.keys().map(key_name).collect();
                let nearest = valid
                    .iter()
                    .map(|c| (strsim::damerau_levenshtein(&name, c), c))
                    .min()
                    .filter(|(d, c)| *d <= 3.max(c.len() / 3))
                    .map(|(_, c)| c.clone());
                let suggestion = match nearest {
                    Some(c) if prefix.is_empty() => format!(", did you mean `{c}`?"),
                    Some(c) => format!(", did you mean `{prefix}.{c}`?"),
                    None => String::new(),
                };
                return Err(ConfigError::UnknownKey {
                    origin: origin.to_string(),
                    path,
                    suggestion,
                    under: if prefix.is_empty() {
                        String::new()
                    } else {
                        format!(" under `{prefix}`")
                    },
                    valid: valid.join(", "),
                });
            }
        }
    }
    Ok(())
}

fn parse_yaml(origin: &str, text: &str) -> Result<Value, ConfigError> {
    let v: Value = serde_yaml::from_str(text).map_err(|e| ConfigError::Syntax {
        origin: origin.to_string(),
        message: e.to_string(),
    })?;
    Ok(match v {
        Value::Null => Value::Mapping(Mapping::new()),
        v => v,
    })
}

/// docs/method.md section 6: the isolated evaluation is as long as the mating window
/// unless `evaluation.duration_s` is given. A tree that sets
/// `window.duration_s` but not the evaluation's gets the window's value
/// (a wrongly typed window value is left for serde to name).
fn evaluation_follows_window(mut tree: Value) -> Value {
    let window = tree
        .get("window")
        .and_then(|w| w.get("duration_s"))
        .cloned();
    let Some(window) = window else {
        return tree; // both take the defaults, which agree
    };
    let Value::Mapping(top) = &mut tree else {
        return tree;
    };
    let eval = top
        .entry(Value::String("evaluation".into()))
        .or_insert_with(|| Value::Mapping(Mapping::new()));
    if let Value::Mapping(eval) = eval {
        let key = Value::String("duration_s".into());
        if !eval.contains_key(&key) {
            eval.insert(key, window);
        }
    }
    tree
}

/// Type the tree, then validate it.
fn typed(origin: &str, tree: Value) -> Result<ExperimentConfig, ConfigError> {
    let Value::Mapping(user) = &tree else {
        return Err(ConfigError::Value {
            origin: origin.to_string(),
            path: ".".into(),
            message: "the config must be a mapping of keys to values".into(),
        });
    };
    let Value::Mapping(schema) = defaults_tree() else {
        unreachable!("ExperimentConfig serializes to a mapping")
    };
    check_keys(origin, user, &schema, "")?;
    let tree = apply_profile(origin, evaluation_follows_window(tree))?;
    let config: ExperimentConfig =
        serde_path_to_error::deserialize(tree).map_err(|e| ConfigError::Value {
            origin: origin.to_string(),
            path: e.path().to_string(),
            message: e.inner().to_string(),
        })?;
    config.validate()?;
    Ok(config)
}

/// Parse and validate a config from YAML text, after applying `overrides`
/// (`key.path=value`, the value in YAML syntax). `origin` names the source
/// in messages.
pub fn from_yaml(
    origin: &str,
    text: &str,
    overrides: &[String],
) -> Result<ExperimentConfig, ConfigError> {
    let mut tree = parse_yaml(origin, text)?;
    for o in overrides {
        apply_override(&mut tree, o)?;
    }
    typed(origin, tree)
}

/// Read, parse and validate a config file, with overrides.
pub fn load_file(path: &Path, overrides: &[String]) -> Result<ExperimentConfig, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        path: path.display().to_string(),
        source,
    })?;
    from_yaml(&path.display().to_string(), &text, overrides)
}

/// Apply one `key.path=value` override to a YAML tree. Missing sections are
/// created; whether the key exists is checked with the rest of the config.
pub fn apply_override(tree: &mut Value, arg: &str) -> Result<(), ConfigError> {
    let bad = |message: &str| ConfigError::Override {
        arg: arg.to_string(),
        message: message.to_string(),
    };
    let (path, raw) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected key.path=value"))?;
    let keys: Vec<&str> = path.trim().split('.').collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(bad("empty key in the path"));
    }
    let value: Value = if raw.trim().is_empty() {
        return Err(bad("empty value"));
    } else {
        serde_yaml::from_str(raw).map_err(|e| bad(&format!("value is not YAML: {e}")))?
    };
    let (last, parents) = keys.split_last().expect("split gives at least one key");
    let map = section_at(tree, parents)
        .map_err(|depth| bad(&format!("`{}` is not a section", keys[..depth].join("."))))?;
    map.insert(Value::String((*last).to_string()), value);
    Ok(())
}

/// The mapping at the dotted path `keys` of `tree`, missing sections
/// created on the way; `Err(depth)` when the first `depth` keys name a
/// value that is not a section.
fn section_at<'a>(tree: &'a mut Value, keys: &[&str]) -> Result<&'a mut Mapping, usize> {
    let mut node = tree;
    for (i, key) in keys.iter().enumerate() {
        let Value::Mapping(map) = node else {
            return Err(i);
        };
        node = map
            .entry(Value::String((*key).to_string()))
            .or_insert_with(|| Value::Mapping(Mapping::new()));
    }
    match node {
        Value::Mapping(map) => Ok(map),
        _ => Err(keys.len()),
    }
}

/// What the profile of `config` resolved to: each key of
/// [`crate::AUTHORS_PROFILE`] with its value in `config` (YAML text) and
/// whether that differs from the profile's (the config set it itself);
/// `None` without a profile.
pub fn profile_resolution(config: &ExperimentConfig) -> Option<Vec<(&'static str, String, bool)>> {
    config.compat.profile?;
    let tree = serde_yaml::to_value(config).expect("the config serializes to YAML");
    let at = |tree: &Value, key: &str| -> Option<Value> {
        key.split('.')
            .try_fold(tree, |node, k| node.get(k))
            .cloned()
    };
    Some(
        crate::experiment::AUTHORS_PROFILE
            .iter()
            .map(|&(key, value, default)| {
                let yaml = |text: &str| -> Value {
                    serde_yaml::from_str(text).expect("invariant: profile values are YAML")
                };
                // A key at its default is left out of the YAML.
                let found = at(&tree, key).unwrap_or_else(|| yaml(default));
                let wanted = yaml(value);
                let text = serde_yaml::to_string(&found)
                    .unwrap_or_default()
                    .trim()
                    .to_string();
                (key, text, found != wanted)
            })
            .collect(),
    )
}

/// The fully resolved config as YAML (every key, defaults filled in).
pub fn to_yaml(config: &ExperimentConfig) -> String {
    serde_yaml::to_string(config).expect("the config serializes to YAML")
}
