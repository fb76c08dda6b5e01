//! The FMU's own time: how closely a communication point must match it, and which steps are
//! too short to advance it (docs/sample-clock.md, "The FMU's own time").

/// The spacing of doubles at `x` (its unit in the last place): the resolution of a time `x`.
/// 0 at 0 and for subnormals, infinite for an infinite or NaN `x` (so that a tolerance made
/// from it refuses every comparison). Branch-free: the exponent bits of `|x|` times `2^-52`.
#[inline]
pub fn ulp(x: f64) -> f64 {
    f64::from_bits(x.abs().to_bits() & 0x7ff0_0000_0000_0000) * f64::EPSILON
}

/// The tolerance for comparing times around a step `[t, t + h)`: a millionth of the step
/// plus four units in the last place of `|t| + |h|` (at least the larger end, at most twice
/// it; no NaN-aware `max` on the hot path). Absolute and tied to the step, so that at
/// `t = 1e7` and `h = 1 ms` a communication point may be off by 8 ns (the last bits of
/// `t = k·h` against `t += h`), not by milliseconds.
#[inline]
pub fn tolerance(t: f64, h: f64) -> f64 {
    1e-6 * h + 4.0 * ulp(t.abs() + h.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ulp_is_the_spacing_of_doubles() {
        assert_eq!(ulp(1.0), f64::EPSILON);
        assert_eq!(ulp(1.5), f64::EPSILON);
        assert_eq!(ulp(-2.0), 2.0 * f64::EPSILON);
        assert_eq!(ulp(1e7), 1.862645149230957e-9);
        assert_eq!(1e7 + ulp(1e7) / 4.0, 1e7, "below the resolution");
        assert!(1e7 + ulp(1e7) > 1e7);
        assert_eq!(ulp(0.0), 0.0);
        assert!(ulp(f64::INFINITY).is_infinite());
        assert!(ulp(f64::NAN).is_infinite());
    }

    #[test]
    fn tolerance_is_absolute_and_tied_to_the_step() {
        // At t = 1e7 a point 9 ms off is far outside; the rounding of j·h is inside.
        let tol = tolerance(1e7, 1e-3);
        assert!(tol < 1e-8 && tol > 7e-9, "{tol:e}");
        let tol = tolerance(1.0, 1e-3);
        assert!((tol - (1e-9 + 4.0 * f64::EPSILON)).abs() < 1e-24, "{tol:e}");
        // A host that passes t_j = j·h meets the FMU's time t_{j-1} + h within it, up to
        // t = 1e4 s.
        for h in [1e-4, 1e-3, 2.5e-3, 1e-2] {
            for j in (1..10_000_000u64).step_by(997) {
                let (host, fmu) = (j as f64 * h, (j - 1) as f64 * h + h);
                assert!((host - fmu).abs() <= tolerance(fmu, h), "h = {h}, j = {j}");
            }
        }
    }
}
