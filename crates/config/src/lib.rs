//! The experiment configuration of a run, read from YAML.
//!
//! Two steps, as the rest of the project expects: a strict parse into
//! [`ExperimentConfig`] (every key documented, defaults from docs/method.md section 8,
//! an unknown key is an error naming its full path and the nearest valid
//! key), then [`ExperimentConfig::validate`], which checks values and ranges
//! and says what is allowed. `--set key.path=value` overrides are applied to
//! the YAML tree before the parse ([`apply_override`]), so they get the same
//! checks as the file.
//!
//! This crate only describes and checks settings; it runs nothing.

mod experiment;
mod load;
mod regulation;
mod validate;

pub use experiment::*;
pub use load::{ConfigError, apply_override, from_yaml, load_file, profile_resolution, to_yaml};
pub use regulation::*;
