//! The order parameter phi = (explosions - extinctions) / runs (docs/method.md
//! section 9) per value of one axis, every other axis held, and the
//! critical value where phi crosses 0.
//!
//! - phi per value is over that value's finished, readable runs (values
//!   without any are left out of the curve).
//! - Its 95% interval is a percentile bootstrap over runs: [`BOOTSTRAP_RESAMPLES`]
//!   resamples, each drawing every value's runs with replacement
//!   (independently per value), from a ChaCha8 stream seeded with
//!   [`BOOTSTRAP_SEED`] and the slice's index, so the numbers are the same
//!   on every machine and every call.
//! - The critical value is the first crossing of 0 along the axis (in grid
//!   order): between neighbouring values a and b with phi(a) and phi(b) of
//!   strictly opposite sign, `a + (0 - phi(a)) (b - a) / (phi(b) - phi(a))`;
//!   a value where phi is exactly 0 between a negative and a positive side
//!   is the critical value itself. phi touching 0 without changing sign is
//!   not a crossing. Its interval is the 2.5% and 97.5% percentiles of the
//!   critical values of the resamples that cross (the fraction that does is
//!   reported). It needs numeric axis values.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use record::Outcome;

use crate::stats::quantile_sorted;
use crate::sweep::Sweep;

/// Bootstrap resamples per slice.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;
/// The seed of the bootstrap streams.
pub const BOOTSTRAP_SEED: u64 = 0xb007_57a9;

/// phi at one value of the axis.
#[derive(Debug, Clone, PartialEq)]
pub struct PhiPoint {
    /// The value's label.
    pub label: String,
    /// The value as a number, when it is one.
    pub value: Option<f64>,
    /// Finished runs at this value.
    pub runs: usize,
    /// Of which exploded.
    pub explosions: usize,
    /// Of which extinct.
    pub extinctions: usize,
    /// (explosions - extinctions) / runs.
    pub phi: f64,
    /// Bootstrap 2.5% percentile.
    pub lo: f64,
    /// Bootstrap 97.5% percentile.
    pub hi: f64,
}

/// Where phi crosses 0.
#[derive(Debug, Clone, PartialEq)]
pub enum Critical {
    /// phi crosses 0 at `value`.
    Crossing {
        /// The interpolated critical value.
        value: f64,
        /// Bootstrap 2.5% percentile (NaN when no resample crosses).
        lo: f64,
        /// Bootstrap 97.5% percentile.
        hi: f64,
        /// Fraction of resamples that cross.
        crossing_fraction: f64,
        /// phi rises through 0 (extinction below, explosion above) or
        /// falls.
        rising: bool,
    },
    /// phi does not change sign over the grid.
    NoCrossing,
    /// The axis values are not all numbers: no interpolation.
    NotNumeric,
}

/// phi along the axis for one combination of the other axes.
#[derive(Debug, Clone, PartialEq)]
pub struct PhiSlice {
    /// The other axes' `key=value`s held in this slice.
    pub held: Vec<String>,
    /// phi at each value with finished runs, in grid order.
    pub points: Vec<PhiPoint>,
    /// The critical value.
    pub critical: Critical,
}

impl PhiSlice {
    /// `key=value, ...` of the held axes, or `all` without other axes.
    pub fn label(&self) -> String {
        if self.held.is_empty() {
            "all".to_owned()
        } else {
            self.held.join(", ")
        }
    }
}

/// The first crossing of 0 of phi over `x` (both in axis order).
pub fn crossing(x: &[f64], phi: &[f64]) -> Option<f64> {
    let n = x.len().min(phi.len());
    for i in 0..n.saturating_sub(1) {
        let (a, b) = (phi[i], phi[i + 1]);
        if a * b < 0.0 {
            return Some(x[i] + (0.0 - a) * (x[i + 1] - x[i]) / (b - a));
        }
        if a != 0.0 && b == 0.0 {
            // A zero run: a crossing if the next non-zero has the other sign.
            if let Some(&c) = phi[i + 1..n].iter().find(|p| **p != 0.0)
                && c * a < 0.0
            {
                return Some(x[i + 1]);
            }
        }
    }
    None
}

/// The outcome as +1 (exploded), -1 (extinct) or 0 (completed).
fn signed(o: Outcome) -> i32 {
    match o {
        Outcome::Exploded => 1,
        Outcome::Extinct => -1,
        Outcome::Completed => 0,
    }
}

/// phi along axis `axis` of the sweep, one slice per combination of the
/// other axes' values (in grid order).
pub fn order_parameter(sweep: &Sweep, axis: usize) -> Vec<PhiSlice> {
    let axes = &sweep.spec.axes;
    // slice key: the other axes' positions.
    let mut slices: Vec<(Vec<usize>, Vec<String>)> = Vec::new();
    for cell in &sweep.cells {
        let key: Vec<usize> = cell
            .positions
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != axis)
            .map(|(_, p)| *p)
            .collect();
        if !slices.iter().any(|(k, _)| *k == key) {
            let held = axes
                .iter()
                .zip(&cell.values)
                .enumerate()
                .filter(|(i, _)| *i != axis)
                .map(|(_, (a, v))| format!("{}={v}", a.key))
                .collect();
            slices.push((key, held));
        }
    }
    slices.sort();
    slices
        .into_iter()
        .enumerate()
        .map(|(si, (key, held))| {
            // the slice's cells in axis order
            let mut cells: Vec<usize> = (0..sweep.cells.len())
                .filter(|&c| {
                    let pos = &sweep.cells[c].positions;
                    pos.iter()
                        .enumerate()
                        .filter(|(i, _)| *i != axis)
                        .map(|(_, p)| *p)
                        .eq(key.iter().copied())
                })
                .collect();
            cells.sort_by_key(|&c| sweep.cells[c].positions.get(axis).copied());
            let outcomes: Vec<Vec<i32>> = cells
                .iter()
                .map(|&c| {
                    sweep
                        .finished_of(c)
                        .filter_map(|d| d.summary.as_ref())
                        .map(|s| signed(s.outcome))
                        .collect()
                })
                .collect();
            let keep: Vec<usize> = (0..cells.len())
                .filter(|&i| !outcomes[i].is_empty())
                .collect();
            let labels: Vec<String> = keep
                .iter()
                .map(|&i| {
                    sweep.cells[cells[i]]
                        .values
                        .get(axis)
                        .cloned()
                        .unwrap_or_default()
                })
                .collect();
            let numbers: Vec<Option<f64>> = keep
                .iter()
                .map(|&i| sweep.cells[cells[i]].numbers.get(axis).copied().flatten())
                .collect();
            let outcomes: Vec<Vec<i32>> = keep.iter().map(|&i| outcomes[i].clone()).collect();
            slice(si as u64, held, labels, numbers, &outcomes)
        })
        .collect()
}

fn phi_of(o: &[i32]) -> f64 {
    o.iter().map(|&x| x as f64).sum::<f64>() / o.len() as f64
}

/// One slice from its values and each value's outcomes (+1, -1, 0).
fn slice(
    index: u64,
    held: Vec<String>,
    labels: Vec<String>,
    numbers: Vec<Option<f64>>,
    outcomes: &[Vec<i32>],
) -> PhiSlice {
    let phi: Vec<f64> = outcomes.iter().map(|o| phi_of(o)).collect();
    let mut rng =
        ChaCha8Rng::seed_from_u64(BOOTSTRAP_SEED ^ index.wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let mut boot: Vec<Vec<f64>> = vec![Vec::with_capacity(BOOTSTRAP_RESAMPLES); phi.len()];
    let xs: Option<Vec<f64>> = numbers.iter().copied().collect();
    let mut crossings = Vec::new();
    let mut resample = vec![0.0; phi.len()];
    for _ in 0..BOOTSTRAP_RESAMPLES {
        for (i, o) in outcomes.iter().enumerate() {
            let s: i32 = (0..o.len()).map(|_| o[rng.random_range(0..o.len())]).sum();
            resample[i] = s as f64 / o.len() as f64;
            boot[i].push(resample[i]);
        }
        if let Some(xs) = &xs
            && let Some(c) = crossing(xs, &resample)
        {
            crossings.push(c);
        }
    }
    let points = (0..phi.len())
        .map(|i| {
            let b = &mut boot[i];
            b.sort_by(f64::total_cmp);
            PhiPoint {
                label: labels[i].clone(),
                value: numbers[i],
                runs: outcomes[i].len(),
                explosions: outcomes[i].iter().filter(|&&x| x > 0).count(),
                extinctions: outcomes[i].iter().filter(|&&x| x < 0).count(),
                phi: phi[i],
                lo: quantile_sorted(b, 0.025),
                hi: quantile_sorted(b, 0.975),
            }
        })
        .collect();
    let critical = match &xs {
        None => Critical::NotNumeric,
        Some(xs) => match crossing(xs, &phi) {
            None => Critical::NoCrossing,
            Some(value) => {
                crossings.sort_by(f64::total_cmp);
                let first_nonzero = phi.iter().copied().find(|p| *p != 0.0).unwrap_or(0.0);
                Critical::Crossing {
                    value,
                    lo: quantile_sorted(&crossings, 0.025),
                    hi: quantile_sorted(&crossings, 0.975),
                    crossing_fraction: crossings.len() as f64 / BOOTSTRAP_RESAMPLES as f64,
                    rising: first_nonzero < 0.0,
                }
            }
        },
    };
    PhiSlice {
        held,
        points,
        critical,
    }
}

/// The phi table: one row per (slice, value), with the slice's critical
/// value repeated on its rows.
pub fn phi_table(axis_key: &str, slices: &[PhiSlice], human: bool) -> crate::tables::Table {
    use crate::tables::{csv_float, fmt_float};
    let f = |x: f64, d: usize| if human { fmt_float(x, d) } else { csv_float(x) };
    let header = [
        "held",
        axis_key,
        "runs",
        "explosions",
        "extinctions",
        "phi",
        "phi_lo95",
        "phi_hi95",
        "critical_value",
        "critical_lo95",
        "critical_hi95",
    ]
    .map(str::to_owned)
    .to_vec();
    let mut rows = Vec::new();
    for s in slices {
        let (cv, clo, chi) = match &s.critical {
            Critical::Crossing { value, lo, hi, .. } => (f(*value, 3), f(*lo, 3), f(*hi, 3)),
            Critical::NoCrossing => ("no crossing".to_owned(), String::new(), String::new()),
            Critical::NotNumeric => ("not numeric".to_owned(), String::new(), String::new()),
        };
        for p in &s.points {
            rows.push(vec![
                s.label(),
                p.label.clone(),
                p.runs.to_string(),
                p.explosions.to_string(),
                p.extinctions.to_string(),
                f(p.phi, 3),
                f(p.lo, 3),
                f(p.hi, 3),
                cv.clone(),
                clo.clone(),
                chi.clone(),
            ]);
        }
    }
    crate::tables::Table { header, rows }
}

/// How often phi changes sign along the axis (zeros skipped).
pub fn sign_changes(phi: &[f64]) -> usize {
    let signs: Vec<f64> = phi
        .iter()
        .copied()
        .filter(|p| *p != 0.0 && !p.is_nan())
        .map(f64::signum)
        .collect();
    signs.windows(2).filter(|w| w[0] != w[1]).count()
}

/// The critical value in words, e.g. `phi crosses 0 at zones.count = 10.00
/// (95% bootstrap interval 9.50-10.50, 100% of resamples cross), rising`.
pub fn critical_sentence(axis_key: &str, s: &PhiSlice) -> String {
    match &s.critical {
        Critical::Crossing {
            value,
            lo,
            hi,
            crossing_fraction,
            rising,
        } => format!(
            "phi crosses 0 at {axis_key} = {value:.2} (95% bootstrap interval {lo:.2} to {hi:.2}; {:.0}% of resamples cross), {}",
            100.0 * crossing_fraction,
            if *rising {
                "from extinction below to explosion above"
            } else {
                "from explosion below to extinction above"
            }
        ),
        Critical::NoCrossing => format!("phi does not cross 0 in the grid of {axis_key}"),
        Critical::NotNumeric => {
            format!("{axis_key} has non-numeric values: no critical value is interpolated")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_interpolates_linearly() {
        assert_eq!(crossing(&[9.0, 11.0, 13.0], &[-1.0, 1.0, 1.0]), Some(10.0));
        assert_eq!(crossing(&[9.0, 11.0, 13.0], &[-1.0, -0.5, 0.5]), Some(12.0));
        assert_eq!(crossing(&[1.0, 2.0], &[0.5, -0.5]), Some(1.5));
        assert_eq!(crossing(&[1.0, 2.0, 3.0], &[-1.0, 0.0, 1.0]), Some(2.0));
        assert_eq!(crossing(&[1.0, 2.0, 3.0], &[-1.0, 0.0, -1.0]), None);
        assert_eq!(crossing(&[1.0, 2.0, 3.0], &[-1.0, -1.0, 0.0]), None);
        assert_eq!(crossing(&[1.0, 2.0], &[1.0, 1.0]), None);
        assert_eq!(crossing(&[1.0], &[1.0]), None);
    }

    #[test]
    fn non_numeric_axes_get_phi_but_no_critical_value() {
        let s = slice(
            1,
            vec!["zones.count=9".into()],
            vec!["random".into(), "proximity".into()],
            vec![None, None],
            &[vec![-1, 0], vec![1, 1]],
        );
        assert_eq!(s.points[0].phi, -0.5);
        assert_eq!(s.critical, Critical::NotNumeric);
        assert!(critical_sentence("pairing.method", &s).contains("non-numeric"));
        let chart = crate::charts::phi_chart("p", "c", "pairing.method", &[s]).unwrap();
        assert!(chart.svg.contains("proximity"), "categorical tick labels");
    }

    #[test]
    fn sign_changes_skip_zeros() {
        assert_eq!(sign_changes(&[-1.0, 0.0, 1.0, -0.5]), 2);
        assert_eq!(sign_changes(&[0.0, 0.0]), 0);
    }

    #[test]
    fn deterministic_outcomes_give_degenerate_intervals() {
        let s = slice(
            0,
            vec![],
            vec!["9".into(), "11".into()],
            vec![Some(9.0), Some(11.0)],
            &[vec![-1, -1, -1], vec![1, 1, 1]],
        );
        assert_eq!(s.points[0].phi, -1.0);
        assert_eq!((s.points[0].lo, s.points[0].hi), (-1.0, -1.0));
        assert_eq!(
            s.critical,
            Critical::Crossing {
                value: 10.0,
                lo: 10.0,
                hi: 10.0,
                crossing_fraction: 1.0,
                rising: true
            }
        );
    }

    #[test]
    fn bootstrap_is_deterministic_and_brackets_phi() {
        let o = [vec![-1, -1, 0, 1], vec![-1, 1, 1, 0], vec![1, 1, 1, 0]];
        let labels = vec!["1".to_owned(), "2".to_owned(), "3".to_owned()];
        let nums = vec![Some(1.0), Some(2.0), Some(3.0)];
        let a = slice(3, vec![], labels.clone(), nums.clone(), &o);
        let b = slice(3, vec![], labels, nums, &o);
        assert_eq!(a, b);
        for p in &a.points {
            assert!(p.lo <= p.phi && p.phi <= p.hi, "{p:?}");
        }
        let Critical::Crossing { value, lo, hi, .. } = a.critical else {
            panic!("{:?}", a.critical)
        };
        // phi = -0.25, 0.25, 0.75: crossing at 1.5.
        assert_eq!(value, 1.5);
        assert!(lo <= value && value <= hi);
    }
}
