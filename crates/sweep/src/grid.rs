//! Grid files and their expansion into cells and runs.
//!
//! A grid file (strict YAML, unknown keys refused):
//!
//! ```yaml
//! name: event_zones_assigned_energy     # optional; default: the file's stem
//! base: ../event_zones_assigned_energy.yaml   # relative to the grid file
//! set: {generations: 100}               # optional, applied to every run
//! axes:                                 # any config key -> its values
//!   zones.count: [9, 11, 13, 15, 17]
//!   energy.mating_cost: [10, 25, 50]
//! seeds: 48                             # a count (1..=48) or a list
//! exclude: [{zones.count: 9, energy.mating_cost: 50}]   # optional
//! include: [{zones.count: 21, energy.mating_cost: 25}]  # optional
//! arms:                                 # optional: named sets of overrides
//!   method: {}
//!   box_zones: {zones.placement: box}
//! ```
//!
//! `arms` (for ablations) is an axis of its own, named `arm`, first and
//! slowest, whose values are the arms' names in the file's order; a cell's
//! arm contributes its overrides (an arm may set several keys, none of
//! them an axis or in `set`), and excludes and includes name it as `arm`.
//!
//! Cells are the product of the axes, minus every cell an `exclude` entry
//! matches (an entry names some axes; it matches a cell equal on all of
//! them), plus every `include` cell (all axes named; values outside the
//! axes' lists are appended to them). Cells are ordered lexicographically
//! by their value indices, the first axis slowest; runs are the cells times
//! the seeds, seeds inside. Every cell is checked by applying its `--set`s
//! to the base config through the `config` crate, so a bad key or value is
//! refused before anything runs.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_yaml::{Mapping, Value};

use crate::error::SweepError;

/// The grid file as written (strict).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GridFile {
    /// Name of the sweep; default: the grid file's stem.
    name: Option<String>,
    /// The base experiment config, relative to the grid file's folder.
    base: PathBuf,
    /// Overrides every run gets (config key -> value).
    #[serde(default)]
    set: Mapping,
    /// Config key -> the list of its values, in the order given.
    #[serde(default)]
    axes: Mapping,
    /// A seed count n (seeds 1..=n) or a list of seeds.
    seeds: Value,
    /// Partial cells to leave out.
    #[serde(default)]
    exclude: Vec<Mapping>,
    /// Whole cells to add.
    #[serde(default)]
    include: Vec<Mapping>,
    /// Named sets of overrides: the values of the `arm` axis.
    #[serde(default)]
    arms: Mapping,
}

/// The axis the grid's `arms` make.
pub const ARM_AXIS: &str = "arm";

/// One swept config key and its values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Dotted config key (`zones.count`).
    pub key: String,
    /// Its values (YAML scalars), in the grid's order.
    pub values: Vec<Value>,
}

/// One combination of axis values.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Index of each value in its axis, in axes order.
    pub indices: Vec<usize>,
    /// The values, in axes order.
    pub values: Vec<Value>,
    /// `key=value` overrides, in axes order.
    pub sets: Vec<String>,
    /// Folder name: `zones.count=9,energy.mating_cost=10`, or `base`.
    pub dir: String,
    /// Generations the cell's config plans (for progress).
    pub generations: u32,
}

/// A checked grid: what a sweep folder is created from.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The sweep's name.
    pub name: String,
    /// The grid file as given.
    pub grid_file: PathBuf,
    /// The base config, absolute.
    pub base: PathBuf,
    /// The base config with the grid's `set` applied, fully resolved.
    pub base_config: config::ExperimentConfig,
    /// The grid's `set`, as `key=value` overrides.
    pub fixed_sets: Vec<String>,
    /// The axes.
    pub axes: Vec<Axis>,
    /// The seeds, in order.
    pub seeds: Vec<u64>,
    /// The cells, in order.
    pub cells: Vec<Cell>,
}

/// A value as a folder-name part: `9`, `1.5`, `random`.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => n.to_string(),
        other => serde_yaml::to_string(other)
            .unwrap_or_default()
            .trim()
            .to_string(),
    }
}

/// A value as the right side of `--set key=value` (YAML syntax, so a
/// string that looks like a number stays a string).
fn value_yaml(v: &Value) -> String {
    match v {
        Value::String(_) => serde_yaml::to_string(v)
            .unwrap_or_default()
            .trim_end()
            .to_string(),
        other => value_text(other),
    }
}

/// `key=value` for `--set`.
pub fn set_arg(key: &str, v: &Value) -> String {
    format!("{key}={}", value_yaml(v))
}

/// The folder of seed `seed` inside its cell: `seed-007`.
pub fn seed_dir(seed: u64) -> String {
    format!("seed-{seed:03}")
}

/// Scalars equal as the config would see them (`10` and `10.0` are equal).
fn same_value(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) => x == y,
            _ => x == y,
        },
        _ => a == b,
    }
}

fn key_text(k: &Value) -> String {
    value_text(k)
}

impl Plan {
    /// Read, expand and check the grid file at `path`.
    pub fn load(path: &Path) -> Result<Self, SweepError> {
        let text = std::fs::read_to_string(path).map_err(SweepError::io(path))?;
        Self::from_yaml(path, &text)
    }

    /// Expand and check a grid given as YAML text; `path` names it in
    /// messages and anchors the relative base path.
    pub fn from_yaml(path: &Path, text: &str) -> Result<Self, SweepError> {
        let bad = |message: String| SweepError::Grid {
            path: path.to_path_buf(),
            message,
        };
        let de = serde_yaml::Deserializer::from_str(text);
        let grid: GridFile = serde_path_to_error::deserialize(de).map_err(|e| {
            let at = e.path().to_string();
            if at == "." || e.inner().to_string().starts_with("unknown field") {
                bad(e.inner().to_string())
            } else {
                bad(format!("`{at}`: {}", e.inner()))
            }
        })?;

        let name = match grid.name {
            Some(n) if n.trim().is_empty() => return Err(bad("`name` is empty".into())),
            Some(n) => n,
            None => path
                .file_stem()
                .map_or_else(|| "sweep".to_string(), |s| s.to_string_lossy().into_owned()),
        };
        if name.contains('/') {
            return Err(bad(format!("`name` {name:?} must not contain `/`")));
        }
        let anchor = path.parent().unwrap_or_else(|| Path::new("."));
        let base_rel = anchor.join(&grid.base);
        let base = std::fs::canonicalize(&base_rel).map_err(|e| {
            bad(format!(
                "`base`: config {} not found ({e}); the path is relative to the grid file's folder",
                base_rel.display()
            ))
        })?;

        let mut fixed_sets = Vec::new();
        for (k, v) in &grid.set {
            let key = key_text(k);
            check_key(&key, "set").map_err(bad)?;
            check_scalar(v).map_err(|m| bad(format!("`set.{key}`: {m}")))?;
            fixed_sets.push(set_arg(&key, v));
        }

        let mut axes = Vec::new();
        for (k, v) in &grid.axes {
            let key = key_text(k);
            check_key(&key, "axes").map_err(bad)?;
            if grid.set.contains_key(k) {
                return Err(bad(format!(
                    "`{key}` is both an axis and in `set`; keep one"
                )));
            }
            let Value::Sequence(values) = v else {
                return Err(bad(format!(
                    "axis `{key}`: expected a list of values, e.g. `{key}: [1, 2, 3]`"
                )));
            };
            if values.is_empty() {
                return Err(bad(format!(
                    "axis `{key}` has no values: the grid would be empty"
                )));
            }
            for (i, x) in values.iter().enumerate() {
                check_scalar(x).map_err(|m| bad(format!("axis `{key}` value {i}: {m}")))?;
                if values[..i].iter().any(|y| same_value(x, y)) {
                    return Err(bad(format!(
                        "axis `{key}`: value {} is given twice",
                        value_text(x)
                    )));
                }
            }
            axes.push(Axis {
                key,
                values: values.clone(),
            });
        }

        // Arms: the `arm` axis, first, with each arm's overrides.
        let arm_sets = parse_arms(&grid.arms, &grid.set, &mut axes).map_err(bad)?;

        let seeds = parse_seeds(&grid.seeds).map_err(bad)?;

        // Cells: the product, then excludes, then includes.
        // Mixed radix, the last axis fastest: lexicographic index order.
        let total: usize = axes.iter().map(|a| a.values.len()).product();
        let mut index_sets: Vec<Vec<usize>> = (0..total)
            .map(|mut n| {
                let mut ix = vec![0; axes.len()];
                for (slot, a) in ix.iter_mut().zip(&axes).rev() {
                    *slot = n % a.values.len();
                    n /= a.values.len();
                }
                ix
            })
            .collect();

        for (n, entry) in grid.exclude.iter().enumerate() {
            let mut wanted = Vec::new();
            for (k, v) in entry {
                let key = key_text(k);
                let Some(a) = axes.iter().position(|a| a.key == key) else {
                    return Err(bad(format!(
                        "exclude entry {n}: `{key}` is not an axis (axes: {})",
                        axis_list(&axes)
                    )));
                };
                wanted.push((a, v.clone()));
            }
            if wanted.is_empty() {
                return Err(bad(format!("exclude entry {n} is empty")));
            }
            let before = index_sets.len();
            index_sets.retain(|ix| {
                !wanted
                    .iter()
                    .all(|(a, v)| same_value(&axes[*a].values[ix[*a]], v))
            });
            if index_sets.len() == before {
                return Err(bad(format!("exclude entry {n} matches no cell")));
            }
        }

        for (n, entry) in grid.include.iter().enumerate() {
            if axes.is_empty() {
                return Err(bad(format!(
                    "include entry {n}: the grid has no axes to include cells of"
                )));
            }
            let mut ix = vec![usize::MAX; axes.len()];
            for (k, v) in entry {
                let key = key_text(k);
                let Some(a) = axes.iter().position(|a| a.key == key) else {
                    return Err(bad(format!(
                        "include entry {n}: `{key}` is not an axis (axes: {})",
                        axis_list(&axes)
                    )));
                };
                check_scalar(v).map_err(|m| bad(format!("include entry {n}: `{key}`: {m}")))?;
                let pos = match axes[a].values.iter().position(|x| same_value(x, v)) {
                    Some(p) => p,
                    None if axes[a].key == ARM_AXIS && !arm_sets.is_empty() => {
                        return Err(bad(format!(
                            "include entry {n}: `{ARM_AXIS}` {} is not one of `arms`",
                            value_text(v)
                        )));
                    }
                    None => {
                        axes[a].values.push(v.clone());
                        axes[a].values.len() - 1
                    }
                };
                ix[a] = pos;
            }
            if let Some(a) = ix.iter().position(|&i| i == usize::MAX) {
                return Err(bad(format!(
                    "include entry {n}: no value for axis `{}`; an included cell names every axis",
                    axes[a].key
                )));
            }
            index_sets.push(ix);
        }
        index_sets.sort();
        index_sets.dedup();
        if index_sets.is_empty() {
            return Err(bad("the grid is empty: every cell is excluded".into()));
        }

        let base_config =
            config::load_file(&base, &fixed_sets).map_err(|source| SweepError::Base {
                path: path.to_path_buf(),
                source: Box::new(source),
            })?;

        let mut cells = Vec::with_capacity(index_sets.len());
        for indices in index_sets {
            let values: Vec<Value> = indices
                .iter()
                .zip(&axes)
                .map(|(&i, a)| a.values[i].clone())
                .collect();
            let sets: Vec<String> = axes
                .iter()
                .zip(&indices)
                .zip(&values)
                .flat_map(|((a, &i), v)| {
                    if a.key == ARM_AXIS && !arm_sets.is_empty() {
                        arm_sets[i].clone()
                    } else {
                        vec![set_arg(&a.key, v)]
                    }
                })
                .collect();
            let dir = if axes.is_empty() {
                "base".to_string()
            } else {
                axes.iter()
                    .zip(&values)
                    .map(|(a, v)| format!("{}={}", a.key, value_text(v)))
                    .collect::<Vec<_>>()
                    .join(",")
            };
            if dir.contains('/') || dir.chars().any(char::is_control) || dir.len() > 240 {
                return Err(bad(format!(
                    "cell `{dir}` cannot be a folder name (a `/`, a control character or over 240 bytes)"
                )));
            }
            let mut all = fixed_sets.clone();
            all.extend(sets.iter().cloned());
            let cfg = config::load_file(&base, &all).map_err(|source| SweepError::Cell {
                path: path.to_path_buf(),
                cell: dir.clone(),
                source: Box::new(source),
            })?;
            cells.push(Cell {
                indices,
                values,
                sets,
                dir,
                generations: cfg.generations,
            });
        }

        Ok(Self {
            name,
            grid_file: path.to_path_buf(),
            base,
            base_config,
            fixed_sets,
            axes,
            seeds,
            cells,
        })
    }

    /// Runs in the sweep: cells times seeds.
    pub fn run_count(&self) -> usize {
        self.cells.len() * self.seeds.len()
    }
}

fn axis_list(axes: &[Axis]) -> String {
    if axes.is_empty() {
        return "none".into();
    }
    axes.iter()
        .map(|a| format!("`{}`", a.key))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The grid's `arms`: each arm's `--set`s, in the file's order, with the
/// `arm` axis of their names put first in `axes` (nothing without arms).
/// An arm may not set a key of `set` or of an axis.
fn parse_arms(
    arms: &Mapping,
    set: &Mapping,
    axes: &mut Vec<Axis>,
) -> Result<Vec<Vec<String>>, String> {
    if arms.is_empty() {
        return Ok(Vec::new());
    }
    if axes.iter().any(|a| a.key == ARM_AXIS) {
        return Err(format!(
            "`{ARM_AXIS}` is the axis of `arms`; it cannot be an axis of its own"
        ));
    }
    let mut names = Vec::new();
    let mut arm_sets = Vec::new();
    for (name, overrides) in arms {
        let Value::String(arm) = name else {
            return Err("`arms`: an arm's name must be a string".into());
        };
        if arm.is_empty() || arm.contains(['/', ',', '=']) {
            return Err(format!(
                "`arms`: name {arm:?} must be non-empty, without `/`, `,` or `=`"
            ));
        }
        let Value::Mapping(overrides) = overrides else {
            return Err(format!(
                "arm `{arm}`: expected a mapping of config keys to values, e.g. `{{zones.placement: box}}`"
            ));
        };
        let mut sets = Vec::new();
        for (k, v) in overrides {
            let key = key_text(k);
            check_key(&key, "arms")?;
            if set.contains_key(k) || axes.iter().any(|a| a.key == key) {
                return Err(format!(
                    "arm `{arm}` sets `{key}`, which is an axis or in `set`; keep one"
                ));
            }
            check_scalar(v).map_err(|m| format!("arm `{arm}`: `{key}`: {m}"))?;
            sets.push(set_arg(&key, v));
        }
        names.push(name.clone());
        arm_sets.push(sets);
    }
    axes.insert(
        0,
        Axis {
            key: ARM_AXIS.to_string(),
            values: names,
        },
    );
    Ok(arm_sets)
}

fn check_key(key: &str, section: &str) -> Result<(), String> {
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(format!(
            "`{section}`: key {key:?} is not a dotted config key"
        ));
    }
    if key == "seed" {
        return Err(format!(
            "`{section}`: `seed` is set per run from `seeds`; list the seeds there"
        ));
    }
    Ok(())
}

fn check_scalar(v: &Value) -> Result<(), String> {
    match v {
        Value::Number(_) | Value::String(_) | Value::Bool(_) => Ok(()),
        Value::Null => Err("a value is missing (null)".into()),
        _ => Err("a value must be a number, string or boolean".into()),
    }
}

fn parse_seeds(v: &Value) -> Result<Vec<u64>, String> {
    let seeds = match v {
        Value::Number(n) => {
            let count = n
                .as_u64()
                .ok_or_else(|| format!("`seeds`: {n} is not a seed count (a whole number >= 1)"))?;
            (1..=count).collect()
        }
        Value::Sequence(list) => {
            let mut seeds = Vec::with_capacity(list.len());
            for (i, s) in list.iter().enumerate() {
                let seed = s.as_u64().ok_or_else(|| {
                    format!("`seeds` entry {i}: {s:?} is not a seed (a whole number >= 0)")
                })?;
                if seeds.contains(&seed) {
                    return Err(format!("`seeds`: seed {seed} is given twice"));
                }
                seeds.push(seed);
            }
            seeds
        }
        _ => {
            return Err(
                "`seeds`: expected a count (`seeds: 10` = seeds 1..10) or a list (`seeds: [1, 5, 9]`)"
                    .into(),
            );
        }
    };
    if seeds.is_empty() {
        return Err("`seeds`: no seeds: the grid would be empty".into());
    }
    Ok(seeds)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdir::TestDir;

    fn plan(dir: &TestDir, grid: &str) -> Result<Plan, SweepError> {
        let path = dir.path().join("grid.yaml");
        std::fs::write(&path, grid).unwrap();
        Plan::load(&path)
    }

    fn err(dir: &TestDir, grid: &str) -> String {
        plan(dir, grid).unwrap_err().chain()
    }

    #[test]
    fn the_product_is_cell_major_first_axis_slowest() {
        let d = TestDir::with_base("product");
        let p = plan(
            &d,
            "base: base.yaml\naxes:\n  zones.count: [9, 11, 13]\n  energy.mating_cost: [10, 25]\nseeds: 3\n",
        )
        .unwrap();
        assert_eq!(p.name, "grid");
        assert_eq!(p.seeds, vec![1, 2, 3]);
        assert_eq!(p.run_count(), 18);
        let dirs: Vec<&str> = p.cells.iter().map(|c| c.dir.as_str()).collect();
        assert_eq!(
            dirs,
            [
                "zones.count=9,energy.mating_cost=10",
                "zones.count=9,energy.mating_cost=25",
                "zones.count=11,energy.mating_cost=10",
                "zones.count=11,energy.mating_cost=25",
                "zones.count=13,energy.mating_cost=10",
                "zones.count=13,energy.mating_cost=25",
            ]
        );
        assert_eq!(p.cells[3].indices, vec![1, 1]);
        assert_eq!(
            p.cells[3].sets,
            vec!["zones.count=11", "energy.mating_cost=25"]
        );
        assert_eq!(p.cells[0].generations, 2);
    }

    #[test]
    fn no_axes_is_one_base_cell_and_seed_lists_are_kept() {
        let d = TestDir::with_base("noaxes");
        let p = plan(&d, "name: b\nbase: base.yaml\nseeds: [7, 3]\n").unwrap();
        assert_eq!(p.cells.len(), 1);
        assert_eq!(p.cells[0].dir, "base");
        assert!(p.cells[0].sets.is_empty());
        assert_eq!(p.seeds, vec![7, 3]);
        assert_eq!(seed_dir(7), "seed-007");
        assert_eq!(seed_dir(1234), "seed-1234");
    }

    #[test]
    fn arms_are_an_axis_of_named_override_sets() {
        let dir = TestDir::with_base("grid-arms");
        let p = plan(
            &dir,
            "name: a\nbase: base.yaml\naxes:\n  zones.count: [9, 17]\narms:\n  method: {}\n  both: {pairing.method: proximity, zones.min_distance: 0}\nseeds: 1\n",
        )
        .unwrap();
        let dirs: Vec<&str> = p.cells.iter().map(|c| c.dir.as_str()).collect();
        assert_eq!(
            dirs,
            vec![
                "arm=method,zones.count=9",
                "arm=method,zones.count=17",
                "arm=both,zones.count=9",
                "arm=both,zones.count=17"
            ]
        );
        assert_eq!(p.cells[0].sets, vec!["zones.count=9"]);
        assert_eq!(
            p.cells[3].sets,
            vec![
                "pairing.method=proximity",
                "zones.min_distance=0",
                "zones.count=17"
            ]
        );
        assert_eq!(p.axes[0].key, ARM_AXIS);
        let e = err(
            &dir,
            "name: a\nbase: base.yaml\naxes:\n  zones.count: [9]\narms:\n  x: {zones.count: 3}\nseeds: 1\n",
        );
        assert!(e.contains("arm `x` sets `zones.count`"), "{e}");
        let e = err(
            &dir,
            "name: a\nbase: base.yaml\narms:\n  x: {zones.nope: 3}\nseeds: 1\n",
        );
        assert!(e.contains("zones.nope"), "{e}");
        let e = err(
            &dir,
            "name: a\nbase: base.yaml\narms:\n  a/b: {}\nseeds: 1\n",
        );
        assert!(e.contains("without `/`"), "{e}");
        let e = err(
            &dir,
            "name: a\nbase: base.yaml\narms:\n  x: {}\ninclude: [{arm: y}]\nseeds: 1\n",
        );
        assert!(e.contains("is not one of `arms`"), "{e}");
    }

    #[test]
    fn exclude_and_include_shape_the_cells() {
        let d = TestDir::with_base("exin");
        let p = plan(
            &d,
            "base: base.yaml\naxes:\n  zones.count: [9, 11]\n  energy.mating_cost: [10, 25]\nseeds: 1\n\
             exclude:\n  - {zones.count: 9, energy.mating_cost: 25}\n  - {energy.mating_cost: 10.0, zones.count: 11}\n\
             include:\n  - {zones.count: 21, energy.mating_cost: 50}\n  - {zones.count: 9, energy.mating_cost: 10}\n",
        )
        .unwrap();
        let dirs: Vec<&str> = p.cells.iter().map(|c| c.dir.as_str()).collect();
        assert_eq!(
            dirs,
            [
                "zones.count=9,energy.mating_cost=10",
                "zones.count=11,energy.mating_cost=25",
                "zones.count=21,energy.mating_cost=50",
            ]
        );
        // Included values are appended to their axes.
        assert_eq!(p.axes[0].values.len(), 3);
        assert_eq!(p.axes[1].values.len(), 3);
        assert_eq!(p.cells[2].indices, vec![2, 2]);
        // A partial exclude removes every matching cell.
        let p = plan(
            &d,
            "base: base.yaml\naxes:\n  zones.count: [9, 11]\n  energy.mating_cost: [10, 25]\nseeds: 1\nexclude: [{zones.count: 9}]\n",
        )
        .unwrap();
        assert_eq!(p.cells.len(), 2);
    }

    #[test]
    fn string_values_stay_strings_and_fixed_sets_apply() {
        let d = TestDir::with_base("strings");
        let p = plan(
            &d,
            "base: base.yaml\nset: {generations: 3, pairing.radius: 4.5}\naxes:\n  pairing.method: [random, proximity]\nseeds: 1\n",
        )
        .unwrap();
        assert_eq!(p.cells[1].dir, "pairing.method=proximity");
        assert_eq!(p.cells[1].sets, vec!["pairing.method=proximity"]);
        assert_eq!(p.fixed_sets, vec!["generations=3", "pairing.radius=4.5"]);
        assert_eq!(p.base_config.generations, 3);
        assert_eq!(p.cells[0].generations, 3);
        assert_eq!(set_arg("name", &Value::String("10".into())), "name='10'");
    }

    #[test]
    fn an_unknown_axis_key_is_refused_naming_it_and_the_nearest_key() {
        let d = TestDir::with_base("unknown");
        let e = err(
            &d,
            "base: base.yaml\naxes:\n  zones.cont: [1, 2]\nseeds: 2\n",
        );
        assert!(e.contains("zones.cont"), "{e}");
        assert!(e.contains("did you mean `zones.count`"), "{e}");
    }

    #[test]
    fn a_value_the_config_rejects_is_refused_naming_the_cell() {
        let d = TestDir::with_base("value");
        let e = err(
            &d,
            "base: base.yaml\naxes:\n  zones.count: [3, 4]\n  pairing.method: [zones, teleport]\nseeds: 2\n",
        );
        assert!(
            e.contains("cell `zones.count=3,pairing.method=teleport`"),
            "{e}"
        );
        assert!(e.contains("pairing.method"), "{e}");
        let e = err(
            &d,
            "base: base.yaml\naxes:\n  population.initial: [0]\nseeds: 1\n",
        );
        assert!(e.contains("population.initial"), "{e}");
    }

    #[test]
    fn empty_grids_are_refused() {
        let d = TestDir::with_base("empty");
        let e = err(&d, "base: base.yaml\naxes:\n  zones.count: []\nseeds: 2\n");
        assert!(e.contains("axis `zones.count` has no values"), "{e}");
        let e = err(&d, "base: base.yaml\nseeds: []\n");
        assert!(e.contains("no seeds"), "{e}");
        let e = err(&d, "base: base.yaml\nseeds: 0\n");
        assert!(e.contains("no seeds"), "{e}");
        let e = err(
            &d,
            "base: base.yaml\naxes:\n  zones.count: [2]\nseeds: 1\nexclude: [{zones.count: 2}]\n",
        );
        assert!(e.contains("the grid is empty"), "{e}");
    }

    #[test]
    fn malformed_grids_are_refused_with_the_key() {
        let d = TestDir::with_base("malformed");
        let cases = [
            (
                "base: base.yaml\naxis: {zones.count: [1]}\nseeds: 1\n",
                "unknown field `axis`",
            ),
            (
                "axes: {zones.count: [1]}\nseeds: 1\n",
                "missing field `base`",
            ),
            (
                "base: base.yaml\naxes: {zones.count: [1]}\n",
                "missing field `seeds`",
            ),
            ("base: nothere.yaml\nseeds: 1\n", "nothere.yaml"),
            (
                "base: base.yaml\naxes: {zones.count: 3}\nseeds: 1\n",
                "expected a list",
            ),
            (
                "base: base.yaml\naxes: {zones.count: [3, 3]}\nseeds: 1\n",
                "given twice",
            ),
            (
                "base: base.yaml\naxes: {zones.count: [[3]]}\nseeds: 1\n",
                "number, string or boolean",
            ),
            (
                "base: base.yaml\naxes: {seed: [1, 2]}\nseeds: 1\n",
                "`seed` is set per run",
            ),
            ("base: base.yaml\nseeds: [1, 1]\n", "seed 1 is given twice"),
            ("base: base.yaml\nseeds: -3\n", "not a seed count"),
            (
                "base: base.yaml\naxes: {zones.count: [3]}\nseeds: 1\nexclude: [{zones.radius: 2}]\n",
                "`zones.radius` is not an axis",
            ),
            (
                "base: base.yaml\naxes: {zones.count: [3]}\nseeds: 1\nexclude: [{zones.count: 4}]\n",
                "matches no cell",
            ),
            (
                "base: base.yaml\naxes: {zones.count: [3], zones.radius: [1]}\nseeds: 1\ninclude: [{zones.count: 4}]\n",
                "no value for axis `zones.radius`",
            ),
            (
                "base: base.yaml\nset: {zones.count: 2}\naxes: {zones.count: [3]}\nseeds: 1\n",
                "both an axis",
            ),
            (
                "base: base.yaml\naxes: {name: [a/b]}\nseeds: 1\n",
                "cannot be a folder name",
            ),
            (
                "base: base.yaml\nset: {zones.countt: 2}\nseeds: 1\n",
                "zones.countt",
            ),
        ];
        for (grid, want) in cases {
            let e = err(&d, grid);
            assert!(e.contains(want), "grid {grid:?}: {e}");
        }
    }
}
