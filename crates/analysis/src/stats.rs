//! Descriptive statistics over runs. NaN values are left out; an empty set
//! gives NaN.

/// The values that are not NaN.
pub fn finite(xs: impl IntoIterator<Item = f64>) -> Vec<f64> {
    xs.into_iter().filter(|x| !x.is_nan()).collect()
}

/// Mean.
pub fn mean(xs: &[f64]) -> f64 {
    let xs = finite(xs.iter().copied());
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Sample standard deviation (n - 1); NaN with fewer than two values.
pub fn sd(xs: &[f64]) -> f64 {
    let xs = finite(xs.iter().copied());
    if xs.len() < 2 {
        return f64::NAN;
    }
    let m = xs.iter().sum::<f64>() / xs.len() as f64;
    (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64).sqrt()
}

/// Minimum.
pub fn min(xs: &[f64]) -> f64 {
    finite(xs.iter().copied())
        .into_iter()
        .reduce(f64::min)
        .unwrap_or(f64::NAN)
}

/// Maximum.
pub fn max(xs: &[f64]) -> f64 {
    finite(xs.iter().copied())
        .into_iter()
        .reduce(f64::max)
        .unwrap_or(f64::NAN)
}

/// The `q` quantile (0..=1) with linear interpolation between order
/// statistics (R's type 7, numpy's default).
pub fn quantile(xs: &[f64], q: f64) -> f64 {
    let mut xs = finite(xs.iter().copied());
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.sort_by(f64::total_cmp);
    quantile_sorted(&xs, q)
}

/// [`quantile`] of values already sorted and without NaN.
pub fn quantile_sorted(xs: &[f64], q: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let h = (xs.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    xs[lo] + (h - lo as f64) * (xs[hi] - xs[lo])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_match_hand_computed_values() {
        let xs = [1.0, 2.0, 3.0, 4.0, f64::NAN];
        assert_eq!(mean(&xs), 2.5);
        assert_eq!(sd(&[2.0, 4.0]), 2f64.sqrt());
        assert!(sd(&[1.0]).is_nan());
        assert_eq!(min(&xs), 1.0);
        assert_eq!(max(&xs), 4.0);
        assert_eq!(quantile(&xs, 0.5), 2.5);
        assert_eq!(quantile(&xs, 0.25), 1.75);
        assert_eq!(quantile(&xs, 1.0), 4.0);
        assert!(mean(&[]).is_nan() && quantile(&[], 0.5).is_nan());
    }
}
