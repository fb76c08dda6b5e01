//! The values of run `r`: a function of the seed and `r` alone (a counter-based generator),
//! so a run draws the same numbers on any thread, in any order, in any shard.
//!
//! Run `r` is sample `r / G` at grid point `r % G`, where `G` is the number of grid and list
//! combinations (the first grid or list quantity varies slowest). Drawn quantities depend on
//! the sample only: the runs of one sample at every grid point see the same draws (e.g. the
//! same plant for every controller of a list).

use super::file::{Distribution, Study};

/// SplitMix64's finaliser: a bijective mix of 64 bits.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) for (seed, sample, stream): 53 random bits.
pub fn uniform01(seed: u64, sample: u64, stream: u64) -> f64 {
    let bits = mix(mix(mix(seed) ^ sample) ^ stream);
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The number drawn or chosen for quantity `q` of run `run` (before a relative quantity's
/// factor is applied), and its index in a grid or list.
pub fn raw_value(study: &Study, run: u64, q: usize) -> (f64, Option<usize>) {
    let grid = study.grid_points();
    let sample = run / grid;
    let mut point = run % grid;
    // The index of this quantity in the mixed-radix grid point (first quantity slowest).
    let mut index = None;
    let sizes: Vec<(usize, u64)> = study
        .quantities
        .iter()
        .enumerate()
        .filter_map(|(i, quantity)| quantity.distribution.points().map(|n| (i, n as u64)))
        .collect();
    for &(i, n) in sizes.iter().rev() {
        if i == q {
            index = Some((point % n) as usize);
        }
        point /= n;
    }
    // Two streams per quantity (a normal draw takes two uniforms).
    let stream = 2 * q as u64;
    let value = match &study.quantities[q].distribution {
        Distribution::Uniform { low, high } => {
            let u = uniform01(study.seed, sample, stream);
            // Never above the high end, whatever the rounding.
            (low + (high - low) * u).min(*high)
        }
        Distribution::LogUniform { low, high } => {
            let u = uniform01(study.seed, sample, stream);
            (low.ln() + (high.ln() - low.ln()) * u)
                .exp()
                .clamp(*low, *high)
        }
        Distribution::Normal { mean, sigma } => {
            // Box–Muller; 1 − u lies in (0, 1], so the logarithm is finite.
            let u1 = 1.0 - uniform01(study.seed, sample, stream);
            let u2 = uniform01(study.seed, sample, stream + 1);
            mean + sigma * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        }
        Distribution::Grid(values) => values[index.expect("a grid quantity has an index")],
        Distribution::List(values) => values[index.expect("a list quantity has an index")].1,
    };
    (value, index)
}

/// The start value quantity `q` gets in run `run`, and its text in the table (a list item's
/// label, else the number).
pub fn value(study: &Study, run: u64, q: usize) -> (f64, String) {
    let quantity = &study.quantities[q];
    let (raw, index) = raw_value(study, run, q);
    let value = quantity.nominal.map_or(raw, |nominal| nominal * raw);
    let text = match (&quantity.distribution, index) {
        (Distribution::List(items), Some(i)) if quantity.nominal.is_none() => items[i].0.clone(),
        _ => super::table::number(value),
    };
    (value, text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_numbers_are_in_range_and_spread() {
        let n = 100_000;
        let mut sum = 0.0;
        let mut bins = [0usize; 10];
        for s in 0..n {
            let u = uniform01(7, s, 3);
            assert!((0.0..1.0).contains(&u));
            sum += u;
            bins[(u * 10.0) as usize] += 1;
        }
        // Mean 1/2 within 5 standard errors (σ = 1/√12 per draw).
        let se = (1.0 / 12.0f64).sqrt() / (n as f64).sqrt();
        assert!((sum / n as f64 - 0.5).abs() < 5.0 * se);
        // Each decile holds 10 % within 5 binomial standard deviations.
        let sd = (n as f64 * 0.1 * 0.9).sqrt();
        for b in bins {
            assert!((b as f64 - 0.1 * n as f64).abs() < 5.0 * sd, "{bins:?}");
        }
        // Different seeds and streams give different numbers.
        assert_ne!(uniform01(7, 0, 3), uniform01(8, 0, 3));
        assert_ne!(uniform01(7, 0, 3), uniform01(7, 0, 4));
    }
}
