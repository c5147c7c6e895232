//! The one percentile every latency figure here uses (benchmarks, `/api/latency`, replay
//! timing), so that a p99 means the same in every report; and the interval every success rate
//! is quoted with, so that 30 of 40 reads as what 40 trials can tell.

/// The nearest-rank `q` quantile (0 ≤ q ≤ 1) of `sorted` (ascending): the element at
/// `round((n − 1)·q)`. `None` when empty.
///
/// Dataset statistics (`asa export`'s q01…q99) interpolate linearly instead, as numpy and
/// LeRobot do; that is a different quantity, defined in `export/src/stats.rs`.
pub fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    sorted.get(i).copied()
}

/// The Wilson score interval of a success rate, `successes` of `trials`, at the normal
/// quantile `z` (1.96: 95 %): `(low, high)`, within [0, 1] and, unlike the normal
/// approximation, sensible at 0 and at every success. `(0, 1)` for no trials.
pub fn wilson(successes: usize, trials: usize, z: f64) -> (f64, f64) {
    if trials == 0 {
        return (0.0, 1.0);
    }
    let n = trials as f64;
    let p = successes.min(trials) as f64 / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The normal quantile of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// Mean and sample standard deviation (n − 1) of `xs`; the deviation is 0 for one value.
/// `None` when empty.
pub fn mean_sd(xs: &[f64]) -> Option<(f64, f64)> {
    if xs.is_empty() {
        return None;
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 { xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    Some((mean, var.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 30 of 40 at 95 %: 0.5981 to 0.8581 (Wilson 1927; as tabulated by Newcombe 1998, method 3,
    /// and by statsmodels' `proportion_confint(30, 40, method="wilson")`).
    #[test]
    fn the_wilson_interval_matches_the_known_values() {
        let (lo, hi) = wilson(30, 40, Z95);
        assert!((lo - 0.5981).abs() < 1e-4 && (hi - 0.8581).abs() < 1e-4, "{lo} {hi}");
        let (lo, hi) = wilson(0, 10, Z95);
        assert!(lo.abs() < 1e-12 && (hi - 0.2775).abs() < 1e-4, "{lo} {hi}");
        let (lo, hi) = wilson(10, 10, Z95);
        assert!((lo - 0.7225).abs() < 1e-4 && (hi - 1.0).abs() < 1e-12, "{lo} {hi}");
        assert_eq!(wilson(0, 0, Z95), (0.0, 1.0));
    }

    #[test]
    fn mean_and_sample_deviation() {
        assert_eq!(mean_sd(&[]), None);
        assert_eq!(mean_sd(&[0.5]), Some((0.5, 0.0)));
        let (m, s) = mean_sd(&[0.2, 0.4, 0.6]).expect("values");
        assert!((m - 0.4).abs() < 1e-12 && (s - 0.2).abs() < 1e-12);
    }

    #[test]
    fn nearest_rank_at_the_ends_and_between() {
        let v: Vec<f64> = (0..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), Some(50.0));
        assert_eq!(percentile(&v, 0.99), Some(99.0));
        assert_eq!(percentile(&v, 1.0), Some(100.0));
        assert_eq!(percentile(&[3.0], 0.99), Some(3.0));
        assert_eq!(percentile(&[], 0.5), None);
        assert_eq!(percentile(&[1.0, 2.0], 0.5), Some(2.0), "ties round half away from zero");
    }
}
