//! Numbers about a closed-loop trajectory (sampled on a time grid).

/// The first time the sliding variable changes sign from its initial sign (or reaches 0).
pub fn reaching_time(time: &[f64], sigma: &[f64]) -> Option<f64> {
    let s0 = *sigma.first()?;
    if s0 == 0.0 {
        return Some(time[0]);
    }
    sigma
        .iter()
        .position(|s| s.signum() != s0.signum() || *s == 0.0)
        .map(|k| time[k])
}

/// The time after which `norm < threshold` holds to the end of the run; `None` when the last
/// sample is still at or above the threshold.
pub fn settling_time(time: &[f64], norm: &[f64], threshold: f64) -> Option<f64> {
    match norm.iter().rposition(|v| v.is_nan() || *v >= threshold) {
        None => time.first().copied(),
        Some(k) if k + 1 < time.len() => Some(time[k + 1]),
        Some(_) => None,
    }
}

/// Euclidean norm per sample of several state columns.
pub fn norm_per_sample(columns: &[&[f64]]) -> Vec<f64> {
    let n = columns.first().map_or(0, |c| c.len());
    (0..n)
        .map(|k| columns.iter().map(|c| c[k] * c[k]).sum::<f64>().sqrt())
        .collect()
}

pub fn max_abs(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Total variation of `u` per second over the samples with `from ≤ t ≤ to`.
pub fn total_variation_per_second(time: &[f64], u: &[f64], from: f64, to: f64) -> Option<f64> {
    let idx: Vec<usize> = (0..time.len())
        .filter(|&k| time[k] >= from && time[k] <= to)
        .collect();
    let (&first, &last) = (idx.first()?, idx.last()?);
    let span = time[last] - time[first];
    if span <= 0.0 {
        return None;
    }
    let tv: f64 = (first..last).map(|k| (u[k + 1] - u[k]).abs()).sum();
    Some(tv / span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_known_signals() {
        let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
        let s: Vec<f64> = t.iter().map(|t| 0.5 - t).collect();
        assert_eq!(reaching_time(&t, &s), Some(t[50]));
        let decay: Vec<f64> = t.iter().map(|t| (-5.0 * t).exp()).collect();
        // e^{-5t} < 0.1 for t > ln(10)/5 = 0.4605: first grid point 0.47.
        assert_eq!(settling_time(&t, &decay, 0.1), Some(t[47]));
        assert_eq!(settling_time(&t, &decay, 1e-9), None);
        // sin over one period, 1 s: TV = 4.
        let tt: Vec<f64> = (0..=10_000).map(|k| k as f64 * 1e-4).collect();
        let u: Vec<f64> = tt
            .iter()
            .map(|t| (2.0 * std::f64::consts::PI * t).sin())
            .collect();
        let tv = total_variation_per_second(&tt, &u, 0.0, 1.0).unwrap();
        assert!((tv - 4.0).abs() < 1e-6, "{tv}");
        assert_eq!(max_abs(&[-3.0, 2.0]), 3.0);
        assert_eq!(norm_per_sample(&[&[3.0], &[4.0]]), vec![5.0]);
    }
}
