//! Where the maths keeps its numbers: with `std`, on the heap (any order); without it (a
//! microcontroller), in fixed arrays of at most [`crate::fixed::MAX_ORDER`] states. The
//! design checks and the laws are written once against these names.

#[cfg(feature = "std")]
mod chosen {
    pub use nalgebra::{DMatrix, DVector, RowDVector};
    pub type List<T> = Vec<T>;
    pub type Text = String;
    /// A row of the laws (`C`, `CA`, ...).
    pub type Row = Vec<f64>;

    /// `n` copies of `value`.
    pub fn filled<T: Clone>(value: T, n: usize) -> List<T> {
        vec![value; n]
    }
}

#[cfg(not(feature = "std"))]
mod chosen {
    pub use crate::fixed::{DMatrix, DVector, List, RowDVector, Text};
    /// A row of the laws (`C`, `CA`, ...).
    pub type Row = List<f64>;

    /// `n` copies of `value`.
    pub fn filled<T: Copy + Default>(value: T, n: usize) -> List<T> {
        List::filled(value, n)
    }
}

pub use chosen::*;
