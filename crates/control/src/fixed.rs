//! Fixed-capacity storage for builds without `std` (a microcontroller has no heap): matrices,
//! vectors, lists and texts of at most [`MAX_ORDER`] plant states, with the subset of
//! nalgebra's `DMatrix`/`DVector`/`RowDVector`, `Vec` and `String` API that the design checks
//! and the laws use, so that one source serves both builds.
//!
//! The arithmetic is nalgebra's own: dot products, norms and products run nalgebra's code on
//! views of the stored entries with the same (dynamic) shapes as the `std` types, so they give
//! the same bits. The eigenvalues are nalgebra's real Schur form of a stack matrix: of the
//! exact size for orders 1 and 2 (nalgebra takes special paths there), zero-padded to
//! `MAX_ORDER − 1` otherwise (a block-diagonal matrix keeps its blocks, so the padding's zero
//! eigenvalues come after the matrix's own).
//!
//! Sizes are the caller's responsibility (the C API refuses `n > MAX_ORDER` first); an index
//! beyond the capacity reads 0 and writes nowhere instead of panicking, and constructors
//! keep what fits.

use core::fmt;
use core::ops::{Add, Deref, DerefMut, Div, Index, IndexMut, Mul, Sub};
use nalgebra::{Complex, Const, Dyn, Matrix, SMatrix, ViewStorage, ViewStorageMut};

/// The largest plant order of a build without `std`.
pub const MAX_ORDER: usize = 8;
const CAPACITY: usize = MAX_ORDER * MAX_ORDER;
/// The size of the zero dynamics' matrix, which the Schur form is computed on.
const ZERO_DYNAMICS: usize = MAX_ORDER - 1;

type View<'a, R, C> = Matrix<f64, R, C, ViewStorage<'a, f64, R, C, Const<1>, R>>;
type ViewMut<'a, R, C> = Matrix<f64, R, C, ViewStorageMut<'a, f64, R, C, Const<1>, R>>;

/// An `nrows × ncols` matrix (column-major, as nalgebra stores it), at most
/// `MAX_ORDER × MAX_ORDER`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DMatrix<T> {
    data: [T; CAPACITY],
    nrows: usize,
    ncols: usize,
    /// Where writes beyond the capacity go (never read).
    spare: T,
}

/// A column vector of at most `MAX_ORDER` entries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DVector<T> {
    data: [T; MAX_ORDER],
    len: usize,
    spare: T,
}

/// A row vector of at most `MAX_ORDER` entries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowDVector<T> {
    data: [T; MAX_ORDER],
    len: usize,
    spare: T,
}

impl Default for DVector<f64> {
    fn default() -> Self {
        DVector::zeros(0)
    }
}

static ZERO: f64 = 0.0;

impl DMatrix<f64> {
    pub fn zeros(nrows: usize, ncols: usize) -> Self {
        let (nrows, ncols) = fit(nrows, ncols);
        DMatrix {
            data: [0.0; CAPACITY],
            nrows,
            ncols,
            spare: 0.0,
        }
    }

    pub fn from_fn(nrows: usize, ncols: usize, mut f: impl FnMut(usize, usize) -> f64) -> Self {
        let mut m = DMatrix::zeros(nrows, ncols);
        for j in 0..m.ncols {
            for i in 0..m.nrows {
                m[(i, j)] = f(i, j);
            }
        }
        m
    }

    /// `entries` row by row (as nalgebra's `from_row_slice`); missing entries are 0.
    pub fn from_row_slice(nrows: usize, ncols: usize, entries: &[f64]) -> Self {
        DMatrix::from_fn(nrows, ncols, |i, j| {
            entries.get(i * ncols + j).copied().unwrap_or(0.0)
        })
    }

    pub fn identity(nrows: usize, ncols: usize) -> Self {
        DMatrix::from_fn(nrows, ncols, |i, j| if i == j { 1.0 } else { 0.0 })
    }

    pub fn nrows(&self) -> usize {
        self.nrows
    }

    pub fn ncols(&self) -> usize {
        self.ncols
    }

    fn used(&self) -> &[f64] {
        self.data.get(..self.nrows * self.ncols).unwrap_or(&[])
    }

    /// The entries, column by column.
    pub fn iter(&self) -> core::slice::Iter<'_, f64> {
        self.used().iter()
    }

    pub fn map(&self, f: impl Fn(f64) -> f64) -> Self {
        let mut m = *self;
        for v in m.data.iter_mut().take(self.nrows * self.ncols) {
            *v = f(*v);
        }
        m
    }

    fn view(&self) -> View<'_, Dyn, Dyn> {
        View::from_slice_generic(self.used(), Dyn(self.nrows), Dyn(self.ncols))
    }

    /// The Frobenius norm (nalgebra's).
    pub fn norm(&self) -> f64 {
        self.view().norm()
    }

    /// The real Schur form by nalgebra's QR iteration (`None` if it does not converge in
    /// `max_sweeps`); only its eigenvalues are kept.
    pub fn try_schur(self, eps: f64, max_sweeps: usize) -> Option<Eigenvalues> {
        let dim = self.nrows.min(self.ncols);
        let mut values = List::new();
        let entry = |i: usize, j: usize| {
            if i < dim && j < dim {
                self[(i, j)]
            } else {
                0.0
            }
        };
        match dim {
            0 => {}
            1 => push_all(
                &mut values,
                SMatrix::<f64, 1, 1>::from_fn(entry)
                    .try_schur(eps, max_sweeps)?
                    .complex_eigenvalues()
                    .iter(),
                dim,
            ),
            2 => push_all(
                &mut values,
                SMatrix::<f64, 2, 2>::from_fn(entry)
                    .try_schur(eps, max_sweeps)?
                    .complex_eigenvalues()
                    .iter(),
                dim,
            ),
            _ => push_all(
                &mut values,
                SMatrix::<f64, ZERO_DYNAMICS, ZERO_DYNAMICS>::from_fn(entry)
                    .try_schur(eps, max_sweeps)?
                    .complex_eigenvalues()
                    .iter(),
                dim,
            ),
        }
        Some(Eigenvalues(values))
    }
}

fn push_all<'a>(
    list: &mut List<Complex<f64>>,
    values: impl Iterator<Item = &'a Complex<f64>>,
    take: usize,
) {
    for z in values.take(take) {
        list.push(*z);
    }
}

/// The eigenvalues of a real Schur form, in the form's order.
pub struct Eigenvalues(List<Complex<f64>>);

impl Eigenvalues {
    pub fn complex_eigenvalues(&self) -> &List<Complex<f64>> {
        &self.0
    }
}

/// Dimensions cut to the capacity.
fn fit(nrows: usize, ncols: usize) -> (usize, usize) {
    let nrows = nrows.min(MAX_ORDER);
    (nrows, ncols.min(MAX_ORDER))
}

impl Index<(usize, usize)> for DMatrix<f64> {
    type Output = f64;
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        if i >= self.nrows || j >= self.ncols {
            return &ZERO;
        }
        self.data.get(j * self.nrows + i).unwrap_or(&ZERO)
    }
}

impl IndexMut<(usize, usize)> for DMatrix<f64> {
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        if i >= self.nrows || j >= self.ncols {
            return &mut self.spare;
        }
        let k = j * self.nrows + i;
        match self.data.get_mut(k) {
            Some(v) => v,
            None => &mut self.spare,
        }
    }
}

/// `out = a · b` by nalgebra's `gemm`, as its `Mul` computes it.
fn product<R1, C1, R2, C2>(
    out_rows: usize,
    out_cols: usize,
    a: View<'_, R1, C1>,
    b: View<'_, R2, C2>,
    out: &mut [f64],
) where
    R1: nalgebra::Dim,
    C1: nalgebra::Dim,
    R2: nalgebra::Dim,
    C2: nalgebra::Dim,
    nalgebra::base::constraint::ShapeConstraint: nalgebra::base::constraint::SameNumberOfRows<Dyn, R1>
        + nalgebra::base::constraint::SameNumberOfColumns<Dyn, C2>
        + nalgebra::base::constraint::AreMultipliable<R1, C1, R2, C2>,
{
    let Some(out) = out.get_mut(..out_rows * out_cols) else {
        return;
    };
    if a.ncols() != b.nrows() || a.nrows() != out_rows || b.ncols() != out_cols {
        return;
    }
    let mut out = ViewMut::from_slice_generic(out, Dyn(out_rows), Dyn(out_cols));
    out.gemm(1.0, &a, &b, 0.0);
}

impl Mul<&DMatrix<f64>> for &DMatrix<f64> {
    type Output = DMatrix<f64>;
    fn mul(self, rhs: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(self.nrows, rhs.ncols);
        let (r, c) = (out.nrows, out.ncols);
        product(r, c, self.view(), rhs.view(), &mut out.data);
        out
    }
}

impl Mul<&DMatrix<f64>> for DMatrix<f64> {
    type Output = DMatrix<f64>;
    fn mul(self, rhs: &DMatrix<f64>) -> DMatrix<f64> {
        <&DMatrix<f64> as Mul<&DMatrix<f64>>>::mul(&self, rhs)
    }
}

impl Mul<&DVector<f64>> for &DMatrix<f64> {
    type Output = DVector<f64>;
    fn mul(self, rhs: &DVector<f64>) -> DVector<f64> {
        let mut out = DVector::zeros(self.nrows);
        product(self.nrows, 1, self.view(), rhs.view(), &mut out.data);
        out
    }
}

impl Sub<DMatrix<f64>> for &DMatrix<f64> {
    type Output = DMatrix<f64>;
    fn sub(self, rhs: DMatrix<f64>) -> DMatrix<f64> {
        let mut out = *self;
        for (o, r) in out.data.iter_mut().zip(rhs.data.iter()) {
            *o -= r;
        }
        out
    }
}

impl Sub<DMatrix<f64>> for DMatrix<f64> {
    type Output = DMatrix<f64>;
    fn sub(self, rhs: DMatrix<f64>) -> DMatrix<f64> {
        <&DMatrix<f64> as Sub<DMatrix<f64>>>::sub(&self, rhs)
    }
}

/// The operations of column and row vectors, which differ only in shape.
macro_rules! vector {
    ($name:ident, $rows:expr, $cols:expr, $R:ty, $C:ty, $transposed:ident) => {
        impl $name<f64> {
            pub fn zeros(len: usize) -> Self {
                $name {
                    data: [0.0; MAX_ORDER],
                    len: len.min(MAX_ORDER),
                    spare: 0.0,
                }
            }

            pub fn len(&self) -> usize {
                self.len
            }

            pub fn is_empty(&self) -> bool {
                self.len == 0
            }

            fn used(&self) -> &[f64] {
                self.data.get(..self.len).unwrap_or(&[])
            }

            pub fn iter(&self) -> core::slice::Iter<'_, f64> {
                self.used().iter()
            }

            pub fn map(&self, f: impl Fn(f64) -> f64) -> Self {
                let mut v = *self;
                for x in v.data.iter_mut().take(self.len) {
                    *x = f(*x);
                }
                v
            }

            fn view(&self) -> View<'_, $R, $C> {
                let len = self.len;
                View::from_slice_generic(self.used(), $rows(len), $cols(len))
            }

            /// nalgebra's dot product (same shapes, same order of the sums).
            pub fn dot(&self, other: &Self) -> f64 {
                if self.len != other.len {
                    return f64::NAN;
                }
                self.view().dot(&other.view())
            }

            pub fn norm(&self) -> f64 {
                self.view().norm()
            }

            pub fn transpose(&self) -> $transposed<f64> {
                $transposed {
                    data: self.data,
                    len: self.len,
                    spare: 0.0,
                }
            }
        }

        impl Index<usize> for $name<f64> {
            type Output = f64;
            fn index(&self, i: usize) -> &f64 {
                self.used().get(i).unwrap_or(&ZERO)
            }
        }

        impl IndexMut<usize> for $name<f64> {
            fn index_mut(&mut self, i: usize) -> &mut f64 {
                if i >= self.len {
                    return &mut self.spare;
                }
                match self.data.get_mut(i) {
                    Some(v) => v,
                    None => &mut self.spare,
                }
            }
        }

        impl Mul<f64> for &$name<f64> {
            type Output = $name<f64>;
            fn mul(self, k: f64) -> $name<f64> {
                self.map(|v| v * k)
            }
        }

        impl Mul<f64> for $name<f64> {
            type Output = $name<f64>;
            fn mul(self, k: f64) -> $name<f64> {
                self.map(|v| v * k)
            }
        }

        impl Mul<&$name<f64>> for f64 {
            type Output = $name<f64>;
            fn mul(self, v: &$name<f64>) -> $name<f64> {
                v.map(|x| self * x)
            }
        }

        impl Div<f64> for &$name<f64> {
            type Output = $name<f64>;
            fn div(self, k: f64) -> $name<f64> {
                self.map(|v| v / k)
            }
        }

        impl Div<f64> for $name<f64> {
            type Output = $name<f64>;
            fn div(self, k: f64) -> $name<f64> {
                self.map(|v| v / k)
            }
        }

        impl Add<$name<f64>> for &$name<f64> {
            type Output = $name<f64>;
            fn add(self, rhs: $name<f64>) -> $name<f64> {
                let mut out = *self;
                for (o, r) in out.data.iter_mut().zip(rhs.data.iter()) {
                    *o += r;
                }
                out
            }
        }

        impl Add<$name<f64>> for $name<f64> {
            type Output = $name<f64>;
            fn add(self, rhs: $name<f64>) -> $name<f64> {
                <&$name<f64> as Add<$name<f64>>>::add(&self, rhs)
            }
        }
    };
}

fn dynamic(len: usize) -> Dyn {
    Dyn(len)
}

fn one(_: usize) -> Const<1> {
    Const::<1>
}

vector!(DVector, dynamic, one, Dyn, Const<1>, RowDVector);
vector!(RowDVector, one, dynamic, Const<1>, Dyn, DVector);

impl DVector<f64> {
    pub fn from_column_slice(entries: &[f64]) -> Self {
        let mut v = DVector::zeros(entries.len());
        for (d, e) in v.data.iter_mut().zip(entries) {
            *d = *e;
        }
        v
    }

    pub fn from_fn(len: usize, mut f: impl FnMut(usize, usize) -> f64) -> Self {
        let mut v = DVector::zeros(len);
        for (i, d) in v.data.iter_mut().take(v.len).enumerate() {
            *d = f(i, 0);
        }
        v
    }

    /// `self = a x + b self` (nalgebra's).
    pub fn axpy(&mut self, a: f64, x: &DVector<f64>, b: f64) {
        if x.len != self.len {
            return;
        }
        let len = self.len;
        let Some(data) = self.data.get_mut(..len) else {
            return;
        };
        let mut y = ViewMut::from_slice_generic(data, Dyn(len), Const::<1>);
        y.axpy(a, &x.view(), b);
    }
}

impl RowDVector<f64> {
    pub fn from_row_slice(entries: &[f64]) -> Self {
        DVector::from_column_slice(entries).transpose()
    }
}

impl Mul<&DMatrix<f64>> for &RowDVector<f64> {
    type Output = RowDVector<f64>;
    fn mul(self, rhs: &DMatrix<f64>) -> RowDVector<f64> {
        let mut out = RowDVector::zeros(rhs.ncols);
        product(1, rhs.ncols, self.view(), rhs.view(), &mut out.data);
        out
    }
}

impl Mul<RowDVector<f64>> for &DVector<f64> {
    type Output = DMatrix<f64>;
    fn mul(self, rhs: RowDVector<f64>) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(self.len, rhs.len);
        let (r, c) = (out.nrows, out.ncols);
        product(r, c, self.view(), rhs.view(), &mut out.data);
        out
    }
}

impl Mul<RowDVector<f64>> for DVector<f64> {
    type Output = DMatrix<f64>;
    fn mul(self, rhs: RowDVector<f64>) -> DMatrix<f64> {
        <&DVector<f64> as Mul<RowDVector<f64>>>::mul(&self, rhs)
    }
}

impl<'a> IntoIterator for &'a DMatrix<f64> {
    type Item = &'a f64;
    type IntoIter = core::slice::Iter<'a, f64>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<'a> IntoIterator for &'a DVector<f64> {
    type Item = &'a f64;
    type IntoIter = core::slice::Iter<'a, f64>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<'a> IntoIterator for &'a RowDVector<f64> {
    type Item = &'a f64;
    type IntoIter = core::slice::Iter<'a, f64>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<'a, T: Copy + Default> IntoIterator for &'a List<T> {
    type Item = &'a T;
    type IntoIter = core::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// A list of at most `MAX_ORDER` items (`Vec`'s subset used here); pushing beyond the
/// capacity drops the item.
#[derive(Clone, Copy)]
pub struct List<T: Copy + Default> {
    items: [T; MAX_ORDER],
    len: usize,
}

impl<T: Copy + Default> List<T> {
    pub fn new() -> Self {
        List {
            items: [T::default(); MAX_ORDER],
            len: 0,
        }
    }

    pub fn with_capacity(_: usize) -> Self {
        List::new()
    }

    /// `n` copies of `value` (`vec![value; n]`).
    pub fn filled(value: T, n: usize) -> Self {
        let mut list = List::new();
        for _ in 0..n.min(MAX_ORDER) {
            list.push(value);
        }
        list
    }

    pub fn push(&mut self, item: T) {
        if let Some(slot) = self.items.get_mut(self.len) {
            *slot = item;
            self.len += 1;
        }
    }
}

impl<T: Copy + Default> Default for List<T> {
    fn default() -> Self {
        List::new()
    }
}

impl<T: Copy + Default> Deref for List<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        self.items.get(..self.len).unwrap_or(&[])
    }
}

impl<T: Copy + Default> DerefMut for List<T> {
    fn deref_mut(&mut self) -> &mut [T] {
        let len = self.len;
        self.items.get_mut(..len).unwrap_or(&mut [])
    }
}

impl<T: Copy + Default> FromIterator<T> for List<T> {
    fn from_iter<I: IntoIterator<Item = T>>(iter: I) -> Self {
        let mut list = List::new();
        for item in iter {
            list.push(item);
        }
        list
    }
}

impl<T: Copy + Default + PartialEq> PartialEq for List<T> {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

impl<T: Copy + Default + fmt::Debug> fmt::Debug for List<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

/// Capacity of a [`Text`] in bytes: the longest text the checks build (a field name, a
/// size, the reason the zeros could not be computed) is about 110 bytes.
const TEXT_CAPACITY: usize = 192;

/// A short text (`String`'s subset used here); a text too long is cut at a character boundary.
#[derive(Clone, Copy)]
pub struct Text {
    bytes: [u8; TEXT_CAPACITY],
    len: usize,
}

impl Text {
    pub const fn new() -> Text {
        Text {
            bytes: [0; TEXT_CAPACITY],
            len: 0,
        }
    }

    pub fn as_str(&self) -> &str {
        let bytes = self.bytes.get(..self.len).unwrap_or(&[]);
        core::str::from_utf8(bytes).unwrap_or("")
    }
}

impl Default for Text {
    fn default() -> Self {
        Text::new()
    }
}

impl fmt::Write for Text {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = TEXT_CAPACITY - self.len;
        let mut take = s.len().min(room);
        while !s.is_char_boundary(take) {
            take -= 1;
        }
        let (Some(dst), Some(src)) = (
            self.bytes.get_mut(self.len..self.len + take),
            s.as_bytes().get(..take),
        ) else {
            return Ok(());
        };
        dst.copy_from_slice(src);
        self.len += take;
        Ok(())
    }
}

impl From<&str> for Text {
    fn from(s: &str) -> Text {
        let mut t = Text::new();
        let _ = fmt::Write::write_str(&mut t, s);
        t
    }
}

impl Deref for Text {
    type Target = str;
    fn deref(&self) -> &str {
        self.as_str()
    }
}

impl PartialEq for Text {
    fn eq(&self, other: &Text) -> bool {
        self.as_str() == other.as_str()
    }
}

impl fmt::Debug for Text {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

impl fmt::Display for Text {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    /// The same bits as nalgebra's heap types, on random matrices of every order.
    #[test]
    fn same_bits_as_nalgebra_heap_types() {
        let mut bits: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = || {
            bits = bits
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((bits >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 4.0
        };
        for n in 1..=MAX_ORDER {
            for _ in 0..200 {
                let entries: std::vec::Vec<f64> = (0..n * n).map(|_| next()).collect();
                let v: std::vec::Vec<f64> = (0..n).map(|_| next()).collect();
                let w: std::vec::Vec<f64> = (0..n).map(|_| next()).collect();
                let heap_a = nalgebra::DMatrix::from_row_slice(n, n, &entries);
                let heap_v = nalgebra::DVector::from_column_slice(&v);
                let heap_w = nalgebra::RowDVector::from_row_slice(&w);
                let a = DMatrix::from_row_slice(n, n, &entries);
                let fv = DVector::from_column_slice(&v);
                let fw = RowDVector::from_row_slice(&w);
                assert_eq!(a.norm().to_bits(), heap_a.norm().to_bits());
                assert_eq!(fv.norm().to_bits(), heap_v.norm().to_bits());
                let heap_wa = &heap_w * &heap_a;
                let wa = &fw * &a;
                assert!(
                    wa.iter()
                        .zip(heap_wa.iter())
                        .all(|(x, y)| x.to_bits() == y.to_bits())
                );
                let heap_av = &heap_a * &heap_v;
                let av = &a * &fv;
                assert!(
                    av.iter()
                        .zip(heap_av.iter())
                        .all(|(x, y)| x.to_bits() == y.to_bits())
                );
                assert_eq!(
                    fw.dot(&fv.transpose()).to_bits(),
                    heap_w.dot(&heap_v.transpose()).to_bits()
                );
                if n < MAX_ORDER {
                    let heap = heap_a
                        .clone()
                        .try_schur(f64::EPSILON, 30 * n)
                        .map(|s| s.complex_eigenvalues());
                    let fixed = a.try_schur(f64::EPSILON, 30 * n);
                    match (heap, fixed) {
                        (Some(h), Some(f)) => {
                            let f = f.complex_eigenvalues();
                            assert_eq!(h.len(), f.len());
                            for (x, y) in h.iter().zip(f.iter()) {
                                assert_eq!(
                                    (x.re.to_bits(), x.im.to_bits()),
                                    (y.re.to_bits(), y.im.to_bits()),
                                    "n = {n}"
                                );
                            }
                        }
                        (None, None) => {}
                        (h, f) => panic!("n = {n}: {h:?} vs {:?}", f.is_some()),
                    }
                }
            }
        }
    }
}
