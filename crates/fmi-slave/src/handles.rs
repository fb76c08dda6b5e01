//! Typed places in the value store: a model declares each variable once with
//! [`VariableTable::scalar`], [`VariableTable::vector`] or [`VariableTable::matrix`] and reads
//! and writes it through the handle it gets back, never through a hand-computed index.

use super::variables::{DependencyKind, Variable, VariableTable};
use std::ops::Range;

/// One variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scalar(u32);

impl Scalar {
    /// Its value reference.
    #[inline]
    pub fn vr(self) -> u32 {
        self.0
    }
    #[inline]
    pub fn get(self, values: &[f64]) -> f64 {
        values[self.0 as usize]
    }
    #[inline]
    pub fn set(self, values: &mut [f64], value: f64) {
        values[self.0 as usize] = value;
    }
}

/// Variables with consecutive value references: a vector `x[1]..x[n]`, or a block a model
/// reads or writes at once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Vector {
    start: u32,
    len: u32,
}

impl Vector {
    /// The value references.
    #[inline]
    pub fn vrs(self) -> Range<u32> {
        self.start..self.start + self.len
    }
    #[inline]
    pub fn len(self) -> usize {
        self.len as usize
    }
    #[inline]
    pub fn is_empty(self) -> bool {
        self.len == 0
    }
    /// Element `i` (from 0).
    #[inline]
    pub fn at(self, i: usize) -> Scalar {
        assert!(i < self.len as usize, "element {i} of {}", self.len);
        Scalar(self.start + i as u32)
    }
    #[inline]
    pub fn get(self, values: &[f64]) -> &[f64] {
        &values[self.start as usize..(self.start + self.len) as usize]
    }
    #[inline]
    pub fn get_mut(self, values: &mut [f64]) -> &mut [f64] {
        &mut values[self.start as usize..(self.start + self.len) as usize]
    }
    /// `self` followed directly by `next`, as one block.
    pub fn joined(self, next: Vector) -> Vector {
        assert_eq!(self.start + self.len, next.start, "blocks are not adjacent");
        Vector {
            start: self.start,
            len: self.len + next.len,
        }
    }
}

/// A `rows × cols` matrix, stored row by row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Matrix {
    start: u32,
    rows: u32,
    cols: u32,
}

impl Matrix {
    #[inline]
    pub fn rows(self) -> usize {
        self.rows as usize
    }
    #[inline]
    pub fn cols(self) -> usize {
        self.cols as usize
    }
    /// Entry `(i, j)` (from 0).
    #[inline]
    pub fn at(self, i: usize, j: usize) -> Scalar {
        assert!(
            i < self.rows as usize && j < self.cols as usize,
            "entry ({i}, {j})"
        );
        Scalar(self.start + (i * self.cols as usize + j) as u32)
    }
    #[inline]
    pub fn get(self, values: &[f64], i: usize, j: usize) -> f64 {
        self.at(i, j).get(values)
    }
}

impl VariableTable {
    /// Adds one variable.
    pub fn scalar(&mut self, variable: Variable) -> Scalar {
        Scalar(self.push(variable))
    }

    /// Adds `len` variables, element `i` (from 0) given by `each(i)`.
    pub fn vector(&mut self, len: usize, mut each: impl FnMut(usize) -> Variable) -> Vector {
        let start = self.len() as u32;
        for i in 0..len {
            self.push(each(i));
        }
        self.record_array(start, vec![len as u32]);
        Vector {
            start,
            len: len as u32,
        }
    }

    /// Adds a `rows × cols` matrix row by row, entry `(i, j)` (from 0) given by `each(i, j)`.
    pub fn matrix(
        &mut self,
        rows: usize,
        cols: usize,
        mut each: impl FnMut(usize, usize) -> Variable,
    ) -> Matrix {
        let start = self.len() as u32;
        for i in 0..rows {
            for j in 0..cols {
                self.push(each(i, j));
            }
        }
        self.record_array(start, vec![rows as u32, cols as u32]);
        Matrix {
            start,
            rows: rows as u32,
            cols: cols as u32,
        }
    }

    /// Declares the inputs output `output` depends on directly (declared after them).
    pub fn set_dependencies(&mut self, output: Scalar, inputs: Vec<u32>) {
        self.variable_mut(output.0).depends_on = inputs;
    }

    /// Declares what output `output` depends on in Initialization Mode
    /// ([`Variable::initial_depends_on`]).
    pub fn set_initial_dependencies(
        &mut self,
        output: Scalar,
        dependencies: Vec<(u32, DependencyKind)>,
    ) {
        self.variable_mut(output.0).initial_depends_on = dependencies;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn handles_name_the_places_they_were_declared_at() {
        let mut t = VariableTable::new();
        let y = t.scalar(Variable::output("y", "", vec![]));
        let x = t.vector(2, |i| Variable::input(format!("x[{}]", i + 1), 0.0, ""));
        let a = t.matrix(2, 3, |i, j| {
            Variable::parameter(format!("A[{},{}]", i + 1, j + 1), (10 * i + j) as f64, "")
        });
        assert_eq!(y.vr(), 0);
        assert_eq!(x.vrs(), 1..3);
        assert_eq!(t.get(x.at(1).vr()).unwrap().name, "x[2]");
        assert_eq!(t.get(a.at(1, 2).vr()).unwrap().name, "A[2,3]");
        let values = t.start_values();
        assert_eq!(a.get(&values, 1, 2), 12.0);
        assert_eq!(x.joined(Vector { start: 3, len: 6 }).len(), 8);
        let arrays = t.arrays();
        assert_eq!(arrays.len(), 2);
        assert_eq!((arrays[0].name.as_str(), arrays[0].first), ("x", 1));
        assert_eq!(
            (arrays[1].name.as_str(), arrays[1].dims.clone()),
            ("A", vec![2, 3])
        );
        t.set_dependencies(y, x.vrs().collect());
        assert_eq!(t.get(0).unwrap().depends_on, vec![1, 2]);
    }
}
