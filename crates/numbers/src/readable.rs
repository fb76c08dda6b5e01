//! Numbers in messages as a person reads them: `0.25`, `16.08`, `-1e-12`, `1e300`, never 300
//! digits (Rust's `{}` writes every digit of `1e300`) nor `-0.000000` (`{:.6}` of `-1e-12`).

use core::fmt;

/// Formats an `f64` with `{}` between 1e-3 and 1e6 in magnitude and with `{:e}` outside
/// (and for 0, NaN and the infinities as Rust writes them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Readable(pub f64);

impl fmt::Display for Readable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let magnitude = v.abs();
        if v == 0.0 || !v.is_finite() || (1e-3..1e6).contains(&magnitude) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Readable;

    #[test]
    fn short_forms_at_every_magnitude() {
        let cases = [
            (0.0, "0"),
            (16.08, "16.08"),
            (-0.25, "-0.25"),
            (-1e-12, "-1e-12"),
            (1e300, "1e300"),
            (123456.5, "123456.5"),
            (1234567.0, "1.234567e6"),
            (f64::MAX, "1.7976931348623157e308"),
            (f64::INFINITY, "inf"),
        ];
        for (v, text) in cases {
            assert_eq!(Readable(v).to_string(), text);
        }
    }
}
