//! Numbers for people, never 300 digits: [`Six`] (and [`readable`], its `String`) writes a computed
//! value with at most six significant digits, plain from 1e-4 to 1e6 and `{:e}`-style outside;
//! [`Readable`] writes every digit of a value the user gave, so that they recognise it.

#![cfg_attr(not(any(feature = "std", test)), no_std)]
#![forbid(unsafe_code)]

mod readable;
mod six;
pub use readable::Readable;
pub use six::Six;

#[cfg(feature = "std")]
/// `x` with at most six significant digits: `-1.0000000000000002` → `-1`, `102.4` → `102.4`,
/// `1e-300` → `1e-300`, `1.23456789e9` → `1.23457e9`; `-0` → `0`.
pub fn readable(x: f64) -> String {
    Six(x).to_string()
}

#[cfg(feature = "std")]
/// Complex numbers as a list for people: real ones as numbers, a conjugate pair once as
/// `re ± im i` (an imaginary part below 1e-12 of the magnitude counts as zero).
pub fn readable_roots(roots: &[(f64, f64)]) -> String {
    let mut parts = Vec::new();
    for &(re, im) in roots {
        let scale = re.abs().max(im.abs()).max(f64::MIN_POSITIVE);
        if im.abs() <= 1e-12 * scale {
            parts.push(readable(re));
        } else if im > 0.0 {
            parts.push(format!("{} ± {}i", readable(re), readable(im)));
        }
    }
    if parts.is_empty() {
        "none".into()
    } else {
        parts.join(", ")
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    #[test]
    fn six_significant_digits_plain_or_scientific() {
        assert_eq!(readable(-1.0000000000000002), "-1");
        assert_eq!(readable(102.4), "102.4");
        assert_eq!(readable(0.1024), "0.1024");
        assert_eq!(readable(1e-3), "0.001");
        assert_eq!(readable(1e-5), "1e-5");
        assert_eq!(readable(1e-300), "1e-300");
        assert_eq!(readable(1.23456789e9), "1.23457e9");
        assert_eq!(readable(-2.5e-7), "-2.5e-7");
        assert_eq!(readable(123456.7), "123457");
        assert_eq!(readable(-0.0), "0");
        assert_eq!(readable(f64::INFINITY), "inf");
    }

    #[test]
    fn conjugate_pairs_once() {
        assert_eq!(readable_roots(&[(-1.0000000000000002, 0.0)]), "-1");
        assert_eq!(
            readable_roots(&[(-1.0, 2.0), (-1.0, -2.0), (-0.4, 1e-17)]),
            "-1 ± 2i, -0.4"
        );
        assert_eq!(readable_roots(&[]), "none");
    }

    /// The straightforward form with a `String`, the reference the stack-buffer `Six` must match.
    fn reference(x: f64) -> String {
        if x == 0.0 {
            return "0".into();
        }
        if !x.is_finite() {
            return format!("{x}");
        }
        let scientific = format!("{x:.5e}");
        let rounded: f64 = scientific.parse().unwrap_or(x);
        if (1e-4..1e6).contains(&rounded.abs()) {
            return format!("{rounded}");
        }
        let (mantissa, exponent) = scientific.split_once('e').unwrap_or((&scientific, "0"));
        let mantissa = if mantissa.contains('.') {
            mantissa.trim_end_matches('0').trim_end_matches('.')
        } else {
            mantissa
        };
        format!("{mantissa}e{exponent}")
    }

    #[test]
    fn six_matches_the_reference_without_allocation() {
        // Powers, decades, rounding boundaries and a spread of mantissas and exponents.
        let mut values = vec![0.0, -0.0, 1.0, -1.0, 0.5, 999999.5, 1e6, 1e-4, 9.999995e-5];
        values.extend([
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MAX,
            f64::MIN_POSITIVE,
        ]);
        let mut bits: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..20_000 {
            bits = bits
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let v = f64::from_bits(bits);
            if v.is_finite() {
                values.push(v);
                values.push(v.fract() * 10f64.powi((bits % 24) as i32 - 12));
            }
        }
        for v in values {
            assert_eq!(Six(v).to_string(), reference(v), "{v:e}");
        }
    }
}
