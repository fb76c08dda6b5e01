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

/// Indices of the samples with `from ≤ t ≤ to`, as a range (the grid is increasing).
fn window(time: &[f64], from: f64, to: f64) -> std::ops::Range<usize> {
    let first = time.partition_point(|&t| t < from);
    let end = time.partition_point(|&t| t <= to);
    first..end.max(first)
}

/// The largest value of `norm` over the last `span` seconds of the run.
pub fn residual(time: &[f64], norm: &[f64], span: f64) -> Option<f64> {
    let end = *time.last()?;
    let w = window(time, end - span, end);
    (!w.is_empty()).then(|| max_abs(&norm[w]))
}

/// `max |u[k+1] − u[k]| / (t[k+1] − t[k])` over the samples with `from ≤ t ≤ to`.
pub fn max_rate(time: &[f64], u: &[f64], from: f64, to: f64) -> Option<f64> {
    let w = window(time, from, to);
    if w.len() < 2 {
        return None;
    }
    Some(
        (w.start..w.end - 1)
            .map(|k| (u[k + 1] - u[k]).abs() / (time[k + 1] - time[k]))
            .fold(0.0, f64::max),
    )
}

/// Root mean square of `values` over the samples with `from ≤ t ≤ to`.
pub fn rms(time: &[f64], values: &[f64], from: f64, to: f64) -> Option<f64> {
    let w = window(time, from, to);
    if w.is_empty() {
        return None;
    }
    let n = w.len() as f64;
    Some((values[w].iter().map(|v| v * v).sum::<f64>() / n).sqrt())
}

/// High-frequency RMS of `u` above `cutoff` Hz over the samples with `from ≤ t ≤ to` (a
/// uniform grid): the least-squares line is removed, a Hann window applied, and the RMS is
/// taken from the one-sided power spectrum above the cutoff, normalised by the window's
/// power so that a sine of amplitude `a` above the cutoff gives `a/√2`.
pub fn high_frequency_rms(time: &[f64], u: &[f64], from: f64, to: f64, cutoff: f64) -> Option<f64> {
    use rustfft::{FftPlanner, num_complex::Complex};
    let w = window(time, from, to);
    let n = w.len();
    if n < 4 {
        return None;
    }
    let (t, u) = (&time[w.clone()], &u[w]);
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    // Linear detrend (least squares on the sample index).
    let mean_k = (n - 1) as f64 / 2.0;
    let mean_u = u.iter().sum::<f64>() / n as f64;
    let (mut sku, mut skk) = (0.0, 0.0);
    for (k, v) in u.iter().enumerate() {
        let dk = k as f64 - mean_k;
        sku += dk * (v - mean_u);
        skk += dk * dk;
    }
    let slope = sku / skk;
    let mut window_power = 0.0;
    let mut buffer: Vec<Complex<f64>> = u
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let hann = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (n - 1) as f64).cos();
            window_power += hann * hann;
            let detrended = v - mean_u - slope * (k as f64 - mean_k);
            Complex::new(detrended * hann, 0.0)
        })
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buffer);
    let mut power = 0.0;
    for (k, x) in buffer.iter().enumerate().take(n / 2 + 1) {
        let frequency = k as f64 / (n as f64 * dt);
        if frequency <= cutoff {
            continue;
        }
        // One-sided: every bin but DC and (for even n) Nyquist stands for two.
        let weight = if k == 0 || (n % 2 == 0 && k == n / 2) {
            1.0
        } else {
            2.0
        };
        power += weight * x.norm_sqr();
    }
    Some((power / (n as f64 * window_power)).sqrt())
}

/// The numbers of one closed-loop run (see [`loop_metrics`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoopMetrics {
    /// First sign change of the controller's sliding variable.
    pub reaching_time: Option<f64>,
    /// `|x| < 0.05` from then on.
    pub settle_005: Option<f64>,
    /// `|x| < 0.01` from then on.
    pub settle_001: Option<f64>,
    pub max_abs_u: f64,
    /// `max |x|` over the last second.
    pub residual: Option<f64>,
    /// On the window: `TV(u)/s`.
    pub tv_per_second: Option<f64>,
    /// On the window: RMS of `u` above [`HF_CUTOFF`] Hz.
    pub hf_rms: Option<f64>,
    /// On the window: `max |Δu| / Ts`.
    pub max_rate: Option<f64>,
    /// On the window: RMS of `d − d̂` (`None` without an estimate).
    pub estimation_rms: Option<f64>,
}

/// The chattering window: after convergence, 5 s to 10 s.
pub const WINDOW: (f64, f64) = (5.0, 10.0);
/// The high-frequency cutoff in Hz.
pub const HF_CUTOFF: f64 = 20.0;

/// The signals of one run that the metrics read.
pub struct LoopSignals<'a> {
    pub time: &'a [f64],
    /// The controller's sliding variable (σ̂ for the FSMC, `s = Cx` for the others).
    pub sigma: &'a [f64],
    pub states: Vec<&'a [f64]>,
    pub u: &'a [f64],
    pub d: Option<&'a [f64]>,
    pub d_hat: Option<&'a [f64]>,
}

/// Every metric of one run, on [`WINDOW`] for the chattering ones.
pub fn loop_metrics(s: &LoopSignals) -> LoopMetrics {
    let norm = norm_per_sample(&s.states);
    let (from, to) = WINDOW;
    let estimation_rms = match (s.d, s.d_hat) {
        (Some(d), Some(d_hat)) => {
            let error: Vec<f64> = d.iter().zip(d_hat).map(|(a, b)| a - b).collect();
            rms(s.time, &error, from, to)
        }
        _ => None,
    };
    LoopMetrics {
        reaching_time: reaching_time(s.time, s.sigma),
        settle_005: settling_time(s.time, &norm, 0.05),
        settle_001: settling_time(s.time, &norm, 0.01),
        max_abs_u: max_abs(s.u),
        residual: residual(s.time, &norm, 1.0),
        tv_per_second: total_variation_per_second(s.time, s.u, from, to),
        hf_rms: high_frequency_rms(s.time, s.u, from, to, HF_CUTOFF),
        max_rate: max_rate(s.time, s.u, from, to),
        estimation_rms,
    }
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

    #[test]
    fn high_frequency_rms_of_known_signals() {
        let h = 1e-3;
        let t: Vec<f64> = (0..=10_000).map(|k| k as f64 * h).collect();
        let two_pi = 2.0 * std::f64::consts::PI;
        // A slow sine and a ramp (removed by the detrend, below the cutoff) plus 0.3 at 100 Hz.
        let u: Vec<f64> = t
            .iter()
            .map(|t| 2.0 * (two_pi * 1.0 * t).sin() + 0.7 * t + 0.3 * (two_pi * 100.0 * t).sin())
            .collect();
        let hf = high_frequency_rms(&t, &u, 5.0, 10.0, 20.0).unwrap();
        assert!((hf - 0.3 / 2f64.sqrt()).abs() < 0.005, "{hf}");
        let slow: Vec<f64> = t.iter().map(|t| (two_pi * 2.0 * t).cos()).collect();
        let hf = high_frequency_rms(&t, &slow, 5.0, 10.0, 20.0).unwrap();
        assert!(hf < 1e-3, "{hf}");
        // A sample-by-sample square wave +-1 (Nyquist): RMS 1 after the window normalisation.
        let square: Vec<f64> = (0..t.len())
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let hf = high_frequency_rms(&t, &square, 5.0, 10.0, 20.0).unwrap();
        assert!((hf - 1.0).abs() < 0.01, "{hf}");
        assert!((max_rate(&t, &square, 5.0, 10.0).unwrap() - 2.0 / h).abs() < 1e-6);
        assert!((rms(&t, &square, 5.0, 10.0).unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(residual(&t, &t, 1.0), Some(10.0));
    }
}
