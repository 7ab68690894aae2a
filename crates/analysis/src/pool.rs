//! Pooling a sweep over some of its axes (`analyze --pool KEY`): the
//! paper's order parameter is "averaged across energy cost conditions",
//! i.e. every run at a zone count counts, whatever its mating cost.
//!
//! [`Sweep::pooled`] makes a sweep with only the remaining axes (in their
//! order): each run's values reduced to them (its `--set`s of the pooled
//! axes dropped), the cells recomputed (grid order: lexicographic by the
//! values' positions in their axes) and every run mapped to its merged
//! cell, its data and status kept. Everything computed on a sweep (the
//! outcome table, phi and its bootstrap, the critical value) then works on
//! the pooled one unchanged. A key given twice is pooled once.

use crate::error::AnalysisError;
use crate::phi::{PhiSlice, critical_sentence};
use crate::sweep::{Axis, Sweep};

/// Each key once, in the order first given.
pub fn unique_keys(keys: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for k in keys {
        if !out.contains(k) {
            out.push(k.clone());
        }
    }
    out
}

impl Sweep {
    /// This sweep pooled over the axes `keys` (see the module docs). No key
    /// gives a copy. Refused: a key that is no axis of the sweep
    /// ([`AnalysisError::UnknownPoolAxis`], naming the sweep's axes), and
    /// pooling every axis ([`AnalysisError::PoolsEveryAxis`]).
    pub fn pooled(&self, keys: &[String]) -> Result<Sweep, AnalysisError> {
        let axes = &self.spec.axes;
        let names: Vec<String> = axes.iter().map(|a| a.key.clone()).collect();
        if let Some(k) = keys.iter().find(|k| !names.contains(k)) {
            return Err(AnalysisError::UnknownPoolAxis {
                axis: k.clone(),
                axes: names,
            });
        }
        let keep: Vec<usize> = (0..axes.len())
            .filter(|&i| !keys.contains(&names[i]))
            .collect();
        if keep.is_empty() && !axes.is_empty() {
            return Err(AnalysisError::PoolsEveryAxis {
                keys: unique_keys(keys),
            });
        }
        let mut spec = self.spec.clone();
        spec.axes = keep.iter().map(|&i| axes[i].clone()).collect();
        spec.runs = self
            .runs
            .iter()
            .map(|r| {
                let mut s = r.spec.clone();
                s.values = keep
                    .iter()
                    .filter_map(|&i| r.spec.values.get(i).cloned())
                    .collect();
                s.sets.retain(|set| {
                    set.split_once('=')
                        .is_none_or(|(k, _)| !keys.iter().any(|p| p == k))
                });
                s
            })
            .collect();
        let statuses = self.runs.iter().map(|r| r.status.clone()).collect();
        Ok(Sweep::assemble(&self.dir, spec, statuses))
    }
}

/// The axis of phi: `--axis` when given (it must be an axis, and not a
/// pooled one), else the first axis not pooled; None without axes.
pub fn phi_axis(
    axes: &[Axis],
    axis: Option<&str>,
    pool: &[String],
) -> Result<Option<usize>, AnalysisError> {
    match axis {
        Some(key) => {
            let i = axes.iter().position(|a| a.key == key).ok_or_else(|| {
                AnalysisError::UnknownAxis {
                    axis: key.to_owned(),
                    axes: axes.iter().map(|a| a.key.clone()).collect(),
                }
            })?;
            if pool.iter().any(|p| p == key) {
                return Err(AnalysisError::PhiAxisPooled {
                    axis: key.to_owned(),
                });
            }
            Ok(Some(i))
        }
        None => Ok(axes.iter().position(|a| !pool.contains(&a.key))),
    }
}

/// The critical value of a pooled slice in words: `pooled over KEYS[,
/// held]: ` and its [`critical_sentence`].
pub fn pooled_sentence(keys: &[String], axis: &str, slice: &PhiSlice) -> String {
    let held = if slice.held.is_empty() {
        String::new()
    } else {
        format!(", {}", slice.label())
    };
    format!(
        "pooled over {}{held}: {}",
        keys.join(", "),
        critical_sentence(axis, slice)
    )
}

#[cfg(test)]
mod tests {
    use record::Outcome::{Completed as C, Exploded as X, Extinct as E};

    use super::*;
    use crate::phi::{Critical, order_parameter};
    use crate::tables::cell_stats;
    use crate::test_support::{outcome_run, sweep};

    const ZONES: &str = "zones.count";
    const COST: &str = "energy.mating_cost";

    /// zones.count x energy.mating_cost {10, 25, 50}, two seeds per cell:
    /// `outcomes[z][c]` the two runs' outcomes at zone count `counts[z]`
    /// and cost index `c`.
    fn grid(counts: &[&str], outcomes: &[[[record::Outcome; 2]; 3]]) -> Sweep {
        let costs = ["10", "25", "50"];
        let mut runs = Vec::new();
        for (z, per_cost) in counts.iter().zip(outcomes) {
            for (c, pair) in costs.iter().zip(per_cost) {
                for o in pair {
                    runs.push((vec![*z, *c], outcome_run(*o)));
                }
            }
        }
        sweep(&[(ZONES, counts), (COST, &costs)], runs)
    }

    fn pool_cost(s: &Sweep) -> Sweep {
        s.pooled(&[COST.to_owned()]).unwrap()
    }

    /// phi of the pooled sweep along its one axis, and the critical value.
    fn pooled_phi(s: &Sweep) -> (Vec<(String, usize, f64)>, Critical) {
        let mut slices = order_parameter(&pool_cost(s), 0);
        assert_eq!(slices.len(), 1, "one slice: no other axis is left");
        let slice = slices.remove(0);
        assert!(slice.held.is_empty());
        let points = slice
            .points
            .iter()
            .map(|p| (p.label.clone(), p.runs, p.phi))
            .collect();
        (points, slice.critical)
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn pooled_phi_counts_every_cost_of_a_zone_count() {
        // Per zone count, 6 runs over the 3 costs:
        //  9: 3 extinct, 1 exploded -> (1 - 3) / 6 = -1/3
        // 11: 1 extinct, 3 exploded -> (3 - 1) / 6 = +1/3
        // 13: 1 extinct, 4 exploded -> (4 - 1) / 6 = +1/2
        let s = grid(
            &["9", "11", "13"],
            &[
                [[E, E], [E, C], [X, C]],
                [[E, C], [X, X], [X, C]],
                [[X, X], [X, E], [X, C]],
            ],
        );
        let p = pool_cost(&s);
        assert_eq!(p.spec.axes.len(), 1);
        assert_eq!(p.spec.axes[0].key, ZONES);
        let cells: Vec<&[String]> = p.cells.iter().map(|c| c.values.as_slice()).collect();
        assert_eq!(
            cells,
            [["9"], ["11"], ["13"]],
            "grid order, not label order"
        );
        assert_eq!(p.runs.len(), 18, "every run kept");
        for (orig, pooled) in s.runs.iter().zip(&p.runs) {
            assert_eq!(
                p.cells[pooled.cell].values[0], s.cells[orig.cell].values[0],
                "a run goes to its zone count's cell"
            );
            assert_eq!(pooled.spec.values.len(), 1);
            assert_eq!(pooled.spec.sets.len(), 1, "the cost's --set dropped");
            assert!(pooled.spec.sets[0].starts_with("zones.count="));
            assert_eq!(
                pooled.status.data().map(|d| &d.summary),
                orig.status.data().map(|d| &d.summary),
                "its data kept"
            );
        }
        let stats = cell_stats(&p);
        assert_eq!(
            stats
                .iter()
                .map(|c| (c.runs, c.extinct, c.exploded, c.completed))
                .collect::<Vec<_>>(),
            [(6, 3, 1, 2), (6, 1, 3, 2), (6, 1, 4, 1)]
        );
        let (points, critical) = pooled_phi(&s);
        for ((label, runs, phi), (want_label, want)) in
            points
                .iter()
                .zip([("9", -1.0 / 3.0), ("11", 1.0 / 3.0), ("13", 0.5)])
        {
            assert_eq!((label.as_str(), *runs), (want_label, 6));
            assert!(close(*phi, want), "phi at {label}: {phi} != {want}");
        }
        // -1/3 at 9 to +1/3 at 11: 10, halfway.
        let Critical::Crossing { value, rising, .. } = critical else {
            panic!("{critical:?}")
        };
        assert!(close(value, 10.0) && rising, "{value}");
    }

    #[test]
    fn a_sign_change_between_two_counts_interpolates_the_critical_value() {
        // 9: 3 of 6 extinct (-0.5); 11: 3 of 6 exploded (+0.5); 13: all
        // completed (0, after the crossing).
        let s = grid(
            &["9", "11", "13"],
            &[
                [[E, C], [E, C], [E, C]],
                [[X, C], [C, X], [X, C]],
                [[C, C], [C, C], [C, C]],
            ],
        );
        let (points, critical) = pooled_phi(&s);
        let phi: Vec<f64> = points.iter().map(|p| p.2).collect();
        assert_eq!(phi, [-0.5, 0.5, 0.0]);
        let Critical::Crossing { value, .. } = critical else {
            panic!("{critical:?}")
        };
        assert_eq!(value, 10.0, "exactly halfway");
        // Unpooled, the cost slices disagree with the pooled curve nowhere
        // here, but each slice is its own: 3 slices of 3 values.
        assert_eq!(order_parameter(&s, 0).len(), 3);
    }

    #[test]
    fn no_sign_change_inside_the_grid_is_no_crossing() {
        // -1, -0.5, -1/6: negative everywhere; never extrapolated.
        let s = grid(
            &["9", "11", "13"],
            &[
                [[E, E], [E, E], [E, E]],
                [[E, C], [E, C], [E, C]],
                [[E, C], [C, C], [C, C]],
            ],
        );
        let (points, critical) = pooled_phi(&s);
        assert!(points.iter().all(|p| p.2 < 0.0), "{points:?}");
        assert_eq!(critical, Critical::NoCrossing);
        let slice = &order_parameter(&pool_cost(&s), 0)[0];
        assert_eq!(
            critical_sentence(ZONES, slice),
            "phi does not cross 0 in the grid of zones.count"
        );
    }

    #[test]
    fn phi_exactly_zero_between_the_two_sides_is_the_critical_value() {
        // -0.5 at 9, 0 at 11 (1 extinct, 1 exploded, 4 completed), +0.5
        // at 13: the critical value is 11 itself.
        let tie = grid(
            &["9", "11", "13"],
            &[
                [[E, C], [E, C], [E, C]],
                [[E, X], [C, C], [C, C]],
                [[X, C], [X, C], [X, C]],
            ],
        );
        let (points, critical) = pooled_phi(&tie);
        assert_eq!(
            points.iter().map(|p| p.2).collect::<Vec<_>>(),
            [-0.5, 0.0, 0.5]
        );
        let Critical::Crossing { value, .. } = critical else {
            panic!("{critical:?}")
        };
        assert_eq!(value, 11.0);
        // Touching 0 and going back: -0.5, 0, -0.5 is no crossing.
        let touch = grid(
            &["9", "11", "13"],
            &[
                [[E, C], [E, C], [E, C]],
                [[E, X], [C, C], [C, C]],
                [[E, C], [E, C], [E, C]],
            ],
        );
        let (points, critical) = pooled_phi(&touch);
        assert_eq!(
            points.iter().map(|p| p.2).collect::<Vec<_>>(),
            [-0.5, 0.0, -0.5]
        );
        assert_eq!(critical, Critical::NoCrossing);
    }

    #[test]
    fn the_remaining_axes_keep_their_order_and_cells_their_grid_order() {
        // a {2, 1} x b {x, y} x c {10, 5}; pool b: axes a, c; cells in the
        // grid's order of a then c (2 before 1, 10 before 5).
        let mut runs = Vec::new();
        for a in ["1", "2"] {
            for b in ["y", "x"] {
                for c in ["5", "10"] {
                    runs.push((vec![a, b, c], outcome_run(C)));
                }
            }
        }
        let s = sweep(
            &[("a", &["2", "1"]), ("b", &["x", "y"]), ("c", &["10", "5"])],
            runs,
        );
        let p = s.pooled(&["b".to_owned()]).unwrap();
        let keys: Vec<&str> = p.spec.axes.iter().map(|a| a.key.as_str()).collect();
        assert_eq!(keys, ["a", "c"]);
        let cells: Vec<Vec<&str>> = p
            .cells
            .iter()
            .map(|c| c.values.iter().map(String::as_str).collect())
            .collect();
        assert_eq!(cells, [["2", "10"], ["2", "5"], ["1", "10"], ["1", "5"]]);
        assert_eq!(
            p.cells
                .iter()
                .map(|c| c.positions.clone())
                .collect::<Vec<_>>(),
            [[0, 0], [0, 1], [1, 0], [1, 1]]
        );
        for c in 0..p.cells.len() {
            assert_eq!(p.runs_of(c).count(), 2, "both values of b merged");
        }
    }

    #[test]
    fn bad_pools_are_refused_clearly() {
        let s = grid(&["9"], &[[[E, C], [E, C], [E, C]]]);
        let err = s.pooled(&["nope".to_owned()]).unwrap_err();
        assert!(matches!(err, AnalysisError::UnknownPoolAxis { .. }));
        assert_eq!(
            err.to_string(),
            "--pool nope: the sweep has no such axis (its axes: zones.count, energy.mating_cost)"
        );
        let err = s
            .pooled(&[COST.to_owned(), ZONES.to_owned(), COST.to_owned()])
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "--pool energy.mating_cost, zones.count pools every axis of the sweep: nothing is left to compare; keep at least one axis"
        );
        // A key given twice is pooled once.
        let twice = s.pooled(&[COST.to_owned(), COST.to_owned()]).unwrap();
        assert_eq!(twice.cells, pool_cost(&s).cells);
        // No axes at all: nothing to pool.
        let none = sweep(&[], vec![(vec![], outcome_run(C))]);
        assert_eq!(
            none.pooled(&["x".to_owned()]).unwrap_err().to_string(),
            "--pool x: the sweep has no such axis (its axes: none)"
        );
        assert_eq!(none.pooled(&[]).unwrap().cells, none.cells);
        // --axis K with --pool K.
        let axes = &s.spec.axes;
        let err = phi_axis(axes, Some(COST), &[COST.to_owned()]).unwrap_err();
        assert!(matches!(err, AnalysisError::PhiAxisPooled { .. }));
        assert!(
            err.to_string().starts_with(
                "--axis energy.mating_cost is also pooled (--pool energy.mating_cost)"
            ),
            "{err}"
        );
        assert!(matches!(
            phi_axis(axes, Some("zones.cont"), &[]),
            Err(AnalysisError::UnknownAxis { .. })
        ));
        // The default: the first axis not pooled.
        assert_eq!(phi_axis(axes, None, &[ZONES.to_owned()]).unwrap(), Some(1));
        assert_eq!(phi_axis(axes, None, &[COST.to_owned()]).unwrap(), Some(0));
        assert_eq!(phi_axis(axes, None, &[]).unwrap(), Some(0));
        assert_eq!(
            phi_axis(axes, Some(COST), &[ZONES.to_owned()]).unwrap(),
            Some(1)
        );
        assert_eq!(phi_axis(&[], None, &[]).unwrap(), None);
    }
}
