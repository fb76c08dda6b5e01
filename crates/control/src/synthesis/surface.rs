//! The sliding surface from the desired sliding-mode zeros by Ackermann's formula for sliding
//! surfaces, `C = eₙᵀ [B AB … Aⁿ⁻¹B]⁻¹ p(A)`, `p(s) = Π (s − zᵢ)` of degree `n − 1`.
//!
//! The controllability matrix is a Krylov matrix (condition 10¹¹–10¹³ at n = 10), so it is
//! never formed: Arnoldi on `(A, B)` from `q₁ = B/‖B‖` gives an orthonormal `Q` and an upper
//! Hessenberg `H = QᵀAQ`, in whose basis the controllability matrix is upper triangular, so
//! the last row of its inverse is a positive multiple of `eₙᵀ`, and `C ∝ eₙᵀ p(H) Qᵀ`. The
//! formula gives `CB = 1` exactly (`eₙᵀK⁻¹AʲB = 0` for `j < n − 1`, `1` for `j = n − 1`), which
//! is kept: `C` is divided by the computed `CB` to remove rounding. The subdiagonal of `H` is
//! the controllability test. Afterwards the zeros of `(A, B, C)` are recomputed and compared.

use super::{readable_complex, readable_list};
use crate::design::{RANK_TOL, eigenvalues, ldexp, unit_exponent, zeros_of};
use fsmc_numbers::readable;
use nalgebra::{Complex, DMatrix, DVector, RowDVector};
use std::fmt;

/// Above this relative error of the placed zeros the surface comes with a warning.
pub const PLACEMENT_WARNING: f64 = 1e-6;
/// Above this relative error it is refused.
pub const PLACEMENT_REFUSAL: f64 = 1e-2;
/// Two zeros are a conjugate pair when they agree to this (relative to `max(1, |z|)`).
const PAIR_TOL: f64 = 1e-9;

/// A surface with the zeros it achieves.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// The row `C`, with `CB = 1`.
    pub c: RowDVector<f64>,
    /// The requested zeros, sorted (real ones first, then each pair upper half first).
    pub requested: Vec<Complex<f64>>,
    /// The zeros of `(A, B, C)` recomputed from `C`, matched to `requested`.
    pub achieved: Vec<Complex<f64>>,
    /// `max |achieved − requested| / |requested|`.
    pub placement_error: f64,
    /// Set when the placement error exceeds [`PLACEMENT_WARNING`].
    pub warning: Option<String>,
}

/// Why no surface can be computed for the plant and the zeros.
#[derive(Clone, Debug, PartialEq)]
pub enum SurfaceError {
    /// The plant has no states.
    Empty,
    /// `A` not square or `B` of the wrong length.
    SizeMismatch { what: String },
    /// An entry of `A` or `B` is NaN or infinite.
    NotFinite { field: String },
    /// Not `n − 1` zeros.
    ZeroCount { given: usize, n: usize },
    /// A zero is NaN or infinite.
    ZeroNotFinite,
    /// Zeros with `Re z ≥ 0`.
    NotInLeftHalfPlane { zeros: Vec<Complex<f64>> },
    /// A complex zero without its conjugate.
    UnpairedZero { zero: Complex<f64> },
    /// `(A, B)` is not controllable: the Krylov space of `B` stops at dimension `rank`.
    NotControllable {
        rank: usize,
        n: usize,
        relative: f64,
        /// `None` when they could not be computed.
        eigenvalues: Option<Vec<Complex<f64>>>,
    },
    /// The recomputed zeros miss the requested ones by more than [`PLACEMENT_REFUSAL`].
    IllConditioned { error: f64 },
    /// The zeros of the computed surface could not be computed.
    ZerosNotComputed { reason: String },
    /// The computed `C` or `CB` is not finite or `CB` is not a normal number.
    Overflow,
}

impl SurfaceError {
    /// True for the errors about the requested zeros (the CLI names its zeros option).
    pub fn is_about_zeros(&self) -> bool {
        matches!(
            self,
            SurfaceError::ZeroCount { .. }
                | SurfaceError::ZeroNotFinite
                | SurfaceError::NotInLeftHalfPlane { .. }
                | SurfaceError::UnpairedZero { .. }
        )
    }
}

impl fmt::Display for SurfaceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SurfaceError::Empty => write!(f, "the plant has no states (A is 0x0)"),
            SurfaceError::SizeMismatch { what } => write!(f, "{what}"),
            SurfaceError::NotFinite { field } => write!(f, "{field} is not a finite number"),
            SurfaceError::ZeroCount { given, n } => write!(
                f,
                "{given} zeros given, a plant with n = {n} states needs n - 1 = {}",
                n.saturating_sub(1)
            ),
            SurfaceError::ZeroNotFinite => write!(f, "a zero is not a finite number"),
            SurfaceError::NotInLeftHalfPlane { zeros } => write!(
                f,
                "{} not in the open left half plane: the sliding motion would not decay (every zero needs a negative real part)",
                readable_list(zeros)
            ),
            SurfaceError::UnpairedZero { zero } => write!(
                f,
                "zero {} has no conjugate partner (complex zeros come in pairs: the surface is real)",
                readable_complex(*zero)
            ),
            SurfaceError::NotControllable {
                rank,
                n,
                relative,
                eigenvalues,
            } => write!(
                f,
                "(A, B) is not controllable: the controllable subspace has dimension {rank} < n = {n} (A moves it out of itself by only {} of |A|, at most {} counts as not at all); no sliding surface can steer every state (eigenvalues of A: {})",
                readable(*relative),
                readable(RANK_TOL),
                eigenvalues
                    .as_deref()
                    .map_or("not computed".to_string(), readable_list)
            ),
            SurfaceError::IllConditioned { error } => write!(
                f,
                "the surface misses the requested zeros by {} (relative, more than {}): the computation is too ill-conditioned for this plant (near-uncontrollable or badly scaled; try fewer or slower zeros, or other units)",
                readable(*error),
                readable(PLACEMENT_REFUSAL)
            ),
            SurfaceError::ZerosNotComputed { reason } => write!(
                f,
                "the zeros of the computed surface cannot be checked: {reason}"
            ),
            SurfaceError::Overflow => write!(
                f,
                "the surface overflows double precision: express the model in other units"
            ),
        }
    }
}

impl std::error::Error for SurfaceError {}

fn check_plant(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<usize, SurfaceError> {
    let n = a.nrows();
    if n == 0 {
        return Err(SurfaceError::Empty);
    }
    if a.ncols() != n {
        return Err(SurfaceError::SizeMismatch {
            what: format!("A is {}x{}, not square", a.nrows(), a.ncols()),
        });
    }
    if b.len() != n {
        return Err(SurfaceError::SizeMismatch {
            what: format!("B has {} entries, A has {n} rows", b.len()),
        });
    }
    for i in 0..n {
        for j in 0..n {
            if !a[(i, j)].is_finite() {
                return Err(SurfaceError::NotFinite {
                    field: format!("A[{},{}]", i + 1, j + 1),
                });
            }
        }
        if !b[i].is_finite() {
            return Err(SurfaceError::NotFinite {
                field: format!("B[{}]", i + 1),
            });
        }
    }
    Ok(n)
}

/// Checks the requested zeros for a plant with `n` states: `n − 1` of them, finite, in the
/// open left half plane, complex ones in conjugate pairs. Returns them sorted: real ones
/// (imaginary part dropped) by decreasing real part, then each pair with the upper one first.
pub fn check_zeros(zeros: &[Complex<f64>], n: usize) -> Result<Vec<Complex<f64>>, SurfaceError> {
    if zeros.len() + 1 != n {
        return Err(SurfaceError::ZeroCount {
            given: zeros.len(),
            n,
        });
    }
    if zeros
        .iter()
        .any(|z| !(z.re.is_finite() && z.im.is_finite()))
    {
        return Err(SurfaceError::ZeroNotFinite);
    }
    let bad: Vec<Complex<f64>> = zeros.iter().copied().filter(|z| z.re >= 0.0).collect();
    if !bad.is_empty() {
        return Err(SurfaceError::NotInLeftHalfPlane { zeros: bad });
    }
    let is_real = |z: &Complex<f64>| z.im.abs() <= PAIR_TOL * z.norm().max(1.0);
    let mut real: Vec<Complex<f64>> = zeros
        .iter()
        .filter(|z| is_real(z))
        .map(|z| Complex::new(z.re, 0.0))
        .collect();
    real.sort_by(|x, y| y.re.total_cmp(&x.re));
    let mut upper: Vec<Complex<f64>> = zeros
        .iter()
        .copied()
        .filter(|z| !is_real(z) && z.im > 0.0)
        .collect();
    upper.sort_by(|x, y| y.re.total_cmp(&x.re).then(x.im.total_cmp(&y.im)));
    let mut lower: Vec<Complex<f64>> = zeros
        .iter()
        .copied()
        .filter(|z| !is_real(z) && z.im < 0.0)
        .collect();
    let mut sorted = real;
    for z in upper {
        let partner = lower
            .iter()
            .enumerate()
            .min_by(|(_, x), (_, y)| (**x - z.conj()).norm().total_cmp(&(**y - z.conj()).norm()));
        match partner {
            Some((k, w)) if (*w - z.conj()).norm() <= PAIR_TOL * z.norm().max(1.0) => {
                lower.remove(k);
                // The pair exactly conjugate: the surface is real.
                sorted.push(z);
                sorted.push(z.conj());
            }
            _ => return Err(SurfaceError::UnpairedZero { zero: z }),
        }
    }
    if let Some(z) = lower.first() {
        return Err(SurfaceError::UnpairedZero { zero: *z });
    }
    Ok(sorted)
}

/// Arnoldi on `(Ã, B)` (`Ã` scaled to unit size) with full reorthogonalisation (classical
/// Gram–Schmidt twice): `Q` (columns) and the upper Hessenberg `H = QᵀÃQ`, or the dimension
/// of the controllable subspace where a subdiagonal entry falls to `RANK_TOL · ‖Ã‖_F`.
struct Hessenberg {
    q: DMatrix<f64>,
    h: DMatrix<f64>,
}

fn arnoldi(a_scaled: &DMatrix<f64>, b: &DVector<f64>) -> Result<Hessenberg, (usize, f64)> {
    let n = a_scaled.nrows();
    let b_norm = b.norm();
    if b_norm == 0.0 || !b_norm.is_finite() {
        // B = 0 (or so large its norm overflows, which the caller prevents by scaling).
        return Err((0, 0.0));
    }
    let a_norm = a_scaled.norm();
    let mut q = DMatrix::<f64>::zeros(n, n);
    let mut h = DMatrix::<f64>::zeros(n, n);
    q.set_column(0, &(b / b_norm));
    for k in 0..n {
        let mut w = a_scaled * q.column(k);
        for _ in 0..2 {
            // Twice: one Gram-Schmidt pass loses orthogonality when w is nearly in the span.
            for j in 0..=k {
                let c = q.column(j).dot(&w);
                w.axpy(-c, &q.column(j), 1.0);
                h[(j, k)] += c;
            }
        }
        if k + 1 < n {
            let step = w.norm();
            if step <= RANK_TOL * a_norm {
                let relative = if a_norm > 0.0 { step / a_norm } else { 0.0 };
                return Err((k + 1, relative));
            }
            h[(k + 1, k)] = step;
            q.set_column(k + 1, &(w / step));
        }
    }
    Ok(Hessenberg { q, h })
}

fn scaled_plant(a: &DMatrix<f64>, b: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>, i32) {
    let ea = unit_exponent(a);
    let eb = unit_exponent(b);
    (a.map(|v| ldexp(v, -ea)), b.map(|v| ldexp(v, -eb)), ea)
}

fn not_controllable(a: &DMatrix<f64>, rank: usize, n: usize, relative: f64) -> SurfaceError {
    SurfaceError::NotControllable {
        rank,
        n,
        relative,
        eigenvalues: eigenvalues(a.clone()).ok(),
    }
}

/// The controllability test of the formula: Arnoldi on `(A, B)` reaches dimension `n`.
pub fn check_controllable(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<(), SurfaceError> {
    let n = check_plant(a, b)?;
    let (a_s, b_s, _) = scaled_plant(a, b);
    arnoldi(&a_s, &b_s)
        .map(|_| ())
        .map_err(|(rank, relative)| not_controllable(a, rank, n, relative))
}

/// `row · p(H)`, `p(s) = Π (s − zᵢ)` with each conjugate pair as the real quadratic
/// `s² − 2 Re z s + |z|²`, rescaled by powers of two after each factor (exact; only the
/// direction of the row matters).
fn row_times_polynomial(
    mut row: RowDVector<f64>,
    h: &DMatrix<f64>,
    zeros: &[Complex<f64>],
) -> RowDVector<f64> {
    let mut k = 0;
    while k < zeros.len() {
        let z = zeros[k];
        if z.im != 0.0 {
            let rh = &row * h;
            row = &rh * h - rh * (2.0 * z.re) + &row * z.norm_sqr();
            k += 2;
        } else {
            row = &row * h - &row * z.re;
            k += 1;
        }
        let e = unit_exponent(row.iter());
        row.apply(|v| *v = ldexp(*v, -e));
    }
    row
}

/// Matches each requested zero to the nearest unused achieved one; returns the achieved
/// zeros in the order of `requested` and the largest relative distance.
fn match_zeros(requested: &[Complex<f64>], achieved: &[Complex<f64>]) -> (Vec<Complex<f64>>, f64) {
    let mut pool = achieved.to_vec();
    let mut matched = Vec::with_capacity(requested.len());
    let mut worst = 0.0_f64;
    for w in requested {
        let Some((k, _)) = pool
            .iter()
            .enumerate()
            .min_by(|(_, x), (_, y)| (**x - w).norm().total_cmp(&(**y - w).norm()))
        else {
            return (matched, f64::INFINITY);
        };
        let z = pool.remove(k);
        worst = worst.max((z - w).norm() / w.norm());
        matched.push(z);
    }
    if pool.is_empty() {
        (matched, worst)
    } else {
        (matched, f64::INFINITY)
    }
}

/// The warning or refusal for a placement error (relative).
pub fn judge_placement(error: f64) -> Result<Option<String>, SurfaceError> {
    if error.is_nan() || error > PLACEMENT_REFUSAL {
        return Err(SurfaceError::IllConditioned { error });
    }
    Ok((error > PLACEMENT_WARNING).then(|| {
        format!(
            "the surface places the zeros only to {} (relative, more than {}): the plant is badly conditioned for its zeros (near-uncontrollable or badly scaled)",
            readable(error),
            readable(PLACEMENT_WARNING)
        )
    }))
}

/// Ackermann's formula for sliding surfaces in the controller-Hessenberg basis, normalised to
/// `CB = 1`; refuses an uncontrollable `(A, B)`, invalid zeros, and a surface whose recomputed
/// zeros miss the requested ones by more than [`PLACEMENT_REFUSAL`].
pub fn ackermann(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    zeros: &[Complex<f64>],
) -> Result<Surface, SurfaceError> {
    let n = check_plant(a, b)?;
    let requested = check_zeros(zeros, n)?;
    let (a_s, b_s, ea) = scaled_plant(a, b);
    let hessenberg =
        arnoldi(&a_s, &b_s).map_err(|(rank, relative)| not_controllable(a, rank, n, relative))?;
    // The zeros in the units of Ã = A / 2^ea.
    let scaled_zeros: Vec<Complex<f64>> = requested
        .iter()
        .map(|z| Complex::new(ldexp(z.re, -ea), ldexp(z.im, -ea)))
        .collect();
    let mut last = RowDVector::<f64>::zeros(n);
    last[n - 1] = 1.0;
    let w = row_times_polynomial(last, &hessenberg.h, &scaled_zeros);
    let c = w * hessenberg.q.transpose();
    let cb = c.dot(&b.transpose());
    if !(cb.is_normal() && c.iter().all(|v| v.is_finite())) {
        return Err(SurfaceError::Overflow);
    }
    let c = c / cb;
    if c.iter().any(|v| !v.is_finite()) {
        return Err(SurfaceError::Overflow);
    }
    let (achieved, placement_error) = if n == 1 {
        (Vec::new(), 0.0)
    } else {
        let computed =
            zeros_of(a, b, &c).map_err(|reason| SurfaceError::ZerosNotComputed { reason })?;
        match_zeros(&requested, &computed)
    };
    let warning = judge_placement(placement_error)?;
    Ok(Surface {
        c,
        requested,
        achieved,
        placement_error,
        warning,
    })
}
