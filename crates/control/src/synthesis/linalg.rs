//! The matrix functions of the identification, in real arithmetic (nalgebra has neither):
//!
//! - [`logm`], the principal real logarithm, by inverse scaling and squaring: square roots by
//!   the Denman–Beavers iteration until `‖X − I‖₁ ≤ 1/4`, then `log X` from the 8-point
//!   Gauss–Legendre rule for `log(I + E) = ∫₀¹ E (I + tE)⁻¹ dt` (the [8/8] Padé approximant),
//!   times `2^s`. It refuses matrices whose real logarithm does not exist or is not unique.
//! - [`expm`], scaling and squaring with the [13/13] Padé approximant (Higham 2005).
//!
//! Both terminate on any finite input (every loop has a bound), and refuse, rather than
//! return, a non-finite intermediate.

use super::readable_complex;
use crate::design::{eigenvalues, ldexp};
use fsmc_numbers::readable;
use nalgebra::{Complex, DMatrix};
use std::fmt;

/// Why a matrix function was not computed.
#[derive(Clone, Debug, PartialEq)]
pub enum LinalgError {
    /// The matrix is not square.
    NotSquare { rows: usize, cols: usize },
    /// An entry is NaN or infinite (1-based position).
    NotFinite { row: usize, col: usize },
    /// An eigenvalue is 0 or within `SINGULAR_TOL` of the largest one in modulus: no
    /// logarithm exists (or it is determined by rounding alone).
    NearSingular {
        eigenvalue: Complex<f64>,
        largest: f64,
    },
    /// An eigenvalue on the negative real axis: the real logarithm is not unique (or does not
    /// exist), and no logarithm is principal.
    NegativeReal { eigenvalue: Complex<f64> },
    /// The eigenvalues needed for the existence check were not computed.
    Eigenvalues { reason: String },
    /// A bounded iteration ran out of iterations.
    NoConvergence {
        what: &'static str,
        iterations: usize,
    },
    /// An intermediate result overflowed (or a solve met a singular matrix).
    Overflow { what: &'static str },
}

impl fmt::Display for LinalgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const ONE_STEP_HINT: &str = "for a one-step map e^(A Ts) of a sampled plant";
        match self {
            LinalgError::NotSquare { rows, cols } => {
                write!(f, "the matrix is {rows}x{cols}, not square")
            }
            LinalgError::NotFinite { row, col } => {
                write!(
                    f,
                    "entry [{row},{col}] of the matrix is not a finite number"
                )
            }
            LinalgError::NearSingular {
                eigenvalue,
                largest,
            } => write!(
                f,
                "the matrix has the eigenvalue {} (modulus {} <= {} x the largest modulus {}): it is numerically singular and has no logarithm ({ONE_STEP_HINT}: a mode much faster than 1/Ts, or a direction the data do not determine; use a shorter step)",
                readable_complex(*eigenvalue),
                readable(eigenvalue.norm()),
                readable(SINGULAR_TOL),
                readable(*largest)
            ),
            LinalgError::NegativeReal { eigenvalue } => write!(
                f,
                "the matrix has the eigenvalue {} on the closed negative real axis: its real logarithm is not unique or does not exist ({ONE_STEP_HINT}: a mode at or beyond the Nyquist frequency pi/Ts; use a shorter step)",
                readable_complex(*eigenvalue)
            ),
            LinalgError::Eigenvalues { reason } => write!(
                f,
                "the eigenvalues of the matrix could not be computed, so the existence of its logarithm cannot be checked: {reason}"
            ),
            LinalgError::NoConvergence { what, iterations } => {
                write!(f, "{what} did not converge in {iterations} iterations")
            }
            LinalgError::Overflow { what } => write!(
                f,
                "{what} overflows double precision (or meets a singular matrix)"
            ),
        }
    }
}

impl std::error::Error for LinalgError {}

/// An eigenvalue this small against the largest counts as 0 (below it the one-step map is singular to double precision).
pub const SINGULAR_TOL: f64 = 1e-12;

/// An eigenvalue with `|Im μ| ≤ NEGATIVE_AXIS_TOL · |μ|` and `Re μ < 0` lies on the negative
/// real axis as far as double precision can tell.
pub const NEGATIVE_AXIS_TOL: f64 = 1e-9;

/// Square roots are taken until `‖X − I‖₁` is at most this: the 8-point rule is then exact to
/// far below rounding (its error is of order `‖E‖^17`).
const ROOT_TARGET: f64 = 0.25;

/// The most square roots [`logm`] takes: `‖log M‖` up to about `0.25 · 2^100`, far beyond
/// any matrix that comes from a sampled plant (`‖A‖·Ts`).
const MAX_ROOTS: usize = 100;

/// The most Denman–Beavers iterations per square root (quadratic convergence after a scaled
/// start needs fewer than 20 for any spread of eigenvalues the existence check lets through).
const MAX_DB_ITERATIONS: usize = 100;

/// Gauss–Legendre nodes on `[0, 1]` (8 points) and their weights.
const GL_NODES: [f64; 8] = [
    0.019855071751231912,
    0.10166676129318664,
    0.2372337950418355,
    0.4082826787521751,
    0.5917173212478248,
    0.7627662049581645,
    0.8983332387068134,
    0.9801449282487681,
];
const GL_WEIGHTS: [f64; 8] = [
    0.05061426814518853,
    0.11119051722668721,
    0.15685332293894344,
    0.18134189168918083,
    0.18134189168918083,
    0.15685332293894344,
    0.11119051722668721,
    0.05061426814518853,
];

fn check_input(m: &DMatrix<f64>) -> Result<(), LinalgError> {
    if m.nrows() != m.ncols() {
        return Err(LinalgError::NotSquare {
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(LinalgError::NotFinite {
                    row: i + 1,
                    col: j + 1,
                });
            }
        }
    }
    Ok(())
}

fn all_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// The largest column sum of magnitudes.
fn norm1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Checks that the principal real logarithm of `m` exists and is unique: no eigenvalue on the
/// closed negative real axis, none within [`SINGULAR_TOL`] of 0 relative to the largest.
pub fn check_logarithm_exists(m: &DMatrix<f64>) -> Result<(), LinalgError> {
    check_input(m)?;
    let values = eigenvalues(m.clone()).map_err(|reason| LinalgError::Eigenvalues { reason })?;
    let largest = values.iter().map(|z| z.norm()).fold(0.0, f64::max);
    // The smallest first: a singular matrix is reported as singular even if it also has a
    // negative eigenvalue.
    let mut sorted = values.clone();
    sorted.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
    for z in &sorted {
        if z.norm() <= SINGULAR_TOL * largest || largest == 0.0 {
            return Err(LinalgError::NearSingular {
                eigenvalue: *z,
                largest,
            });
        }
    }
    for z in &sorted {
        if z.re < 0.0 && z.im.abs() <= NEGATIVE_AXIS_TOL * z.norm() {
            return Err(LinalgError::NegativeReal { eigenvalue: *z });
        }
    }
    Ok(())
}

/// The principal real logarithm of `m`: the real `L` with `e^L = m` whose eigenvalues have
/// imaginary parts in `(−π, π)`. Refused where it does not exist or is not unique
/// ([`check_logarithm_exists`]).
pub fn logm(m: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    check_logarithm_exists(m)?;
    let n = m.nrows();
    if n == 0 {
        return Ok(m.clone());
    }
    let identity = DMatrix::<f64>::identity(n, n);
    let mut x = m.clone();
    let mut roots = 0;
    while norm1(&(&x - &identity)) > ROOT_TARGET {
        if roots == MAX_ROOTS {
            return Err(LinalgError::NoConvergence {
                what: "inverse scaling and squaring (square roots until |X - I| <= 0.25)",
                iterations: MAX_ROOTS,
            });
        }
        x = sqrtm_denman_beavers(&x)?;
        roots += 1;
    }
    let e = &x - &identity;
    let mut log = DMatrix::<f64>::zeros(n, n);
    for (t, w) in GL_NODES.iter().zip(GL_WEIGHTS.iter()) {
        // E (I + tE)⁻¹ = (I + tE)⁻¹ E: the two commute.
        let lu = (&identity + &e * *t).lu();
        let term = lu.solve(&e).ok_or(LinalgError::Overflow {
            what: "the Pade approximant of log(I + E)",
        })?;
        log += term * *w;
    }
    let log = log.map(|v| ldexp(v, roots as i32));
    if !all_finite(&log) {
        return Err(LinalgError::Overflow {
            what: "the matrix logarithm",
        });
    }
    Ok(log)
}

/// The principal square root by the Denman–Beavers iteration `Y ← (μY + (μZ)⁻¹)/2`,
/// `Z ← (μZ + (μY)⁻¹)/2` from `Y = M`, `Z = I` (`Y → M^½`, `Z → M^-½`), with the determinant
/// scaling `μ = |det Y det Z|^(-1/2n)` while far from convergence (it removes the slow start
/// for widely spread eigenvalues).
fn sqrtm_denman_beavers(m: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    let n = m.nrows();
    let mut y = m.clone();
    let mut z = DMatrix::<f64>::identity(n, n);
    let mut scaling = true;
    let mut previous_change = f64::INFINITY;
    let overflow = LinalgError::Overflow {
        what: "the Denman-Beavers square root",
    };
    for _ in 0..MAX_DB_ITERATIONS {
        let y_lu = y.clone().lu();
        let z_lu = z.clone().lu();
        let mu = if scaling {
            let log_det: f64 = y_lu
                .u()
                .diagonal()
                .iter()
                .chain(z_lu.u().diagonal().iter())
                .map(|v| v.abs().ln())
                .sum();
            let mu = (-log_det / (2.0 * n as f64)).exp();
            if mu.is_finite() && mu > 0.0 { mu } else { 1.0 }
        } else {
            1.0
        };
        let y_inv = y_lu.try_inverse().ok_or(overflow.clone())?;
        let z_inv = z_lu.try_inverse().ok_or(overflow.clone())?;
        let y_next = (&y * mu + z_inv / mu) * 0.5;
        let z_next = (&z * mu + y_inv / mu) * 0.5;
        if !(all_finite(&y_next) && all_finite(&z_next)) {
            return Err(overflow);
        }
        let change = norm1(&(&y_next - &y)) / norm1(&y_next);
        y = y_next;
        z = z_next;
        if change <= 1e-2 {
            scaling = false;
        }
        // Quadratic convergence: a change at rounding level, or one that stops shrinking once
        // it is far below any change the iteration makes before it converges.
        if change <= 2.0 * n as f64 * f64::EPSILON
            || (previous_change <= 1e-9 && change >= previous_change)
        {
            return Ok(y);
        }
        previous_change = change;
    }
    if previous_change <= 1e-9 {
        return Ok(y);
    }
    Err(LinalgError::NoConvergence {
        what: "the Denman-Beavers square root",
        iterations: MAX_DB_ITERATIONS,
    })
}

/// `θ₁₃` of Higham (2005): the largest `‖A‖₁` for which the [13/13] Padé approximant of `e^A`
/// is accurate to double precision.
const THETA_13: f64 = 5.371920351148152;

/// The coefficients of the [13/13] Padé approximant of the exponential.
const PADE_13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];

/// The matrix exponential `e^A` by scaling and squaring with the [13/13] Padé approximant:
/// `A/2^s` with `‖A/2^s‖₁ ≤ θ₁₃`, then `s` squarings.
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    check_input(a)?;
    let n = a.nrows();
    if n == 0 {
        return Ok(a.clone());
    }
    let norm = norm1(a);
    if !norm.is_finite() {
        return Err(LinalgError::Overflow {
            what: "the 1-norm of the matrix",
        });
    }
    // At most about 1030 squarings for a finite matrix.
    let s = if norm > THETA_13 {
        (norm / THETA_13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let x = a.map(|v| ldexp(v, -s));
    let identity = DMatrix::<f64>::identity(n, n);
    let b = &PADE_13;
    let x2 = &x * &x;
    let x4 = &x2 * &x2;
    let x6 = &x4 * &x2;
    let u_inner = &x6 * (&x6 * b[13] + &x4 * b[11] + &x2 * b[9])
        + &x6 * b[7]
        + &x4 * b[5]
        + &x2 * b[3]
        + &identity * b[1];
    let u = &x * u_inner;
    let v = &x6 * (&x6 * b[12] + &x4 * b[10] + &x2 * b[8])
        + &x6 * b[6]
        + &x4 * b[4]
        + &x2 * b[2]
        + &identity * b[0];
    let mut r = (&v - &u)
        .lu()
        .solve(&(&v + &u))
        .ok_or(LinalgError::Overflow {
            what: "the Pade approximant of the exponential",
        })?;
    for _ in 0..s {
        if !all_finite(&r) {
            break;
        }
        r = &r * &r;
    }
    if !all_finite(&r) {
        return Err(LinalgError::Overflow {
            what: "the matrix exponential",
        });
    }
    Ok(r)
}
