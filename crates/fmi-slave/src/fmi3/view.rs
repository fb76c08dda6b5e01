//! The variables as FMI 3.0 declares them: from the same [`VariableTable`] as FMI 2.0, either
//! with every vector and matrix as one array variable (`<Dimension>`) or with every element a
//! scalar of its own (for hosts without arrays). An array's value reference is that of its
//! first element in the table; the independent variable `time` comes after the table's.

use crate::variables::{VarType, Variable, VariableTable};
use fsmc_fmi::BaseType3;

/// How vectors and matrices are declared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// `x` with `<Dimension start="n"/>`.
    Arrays,
    /// `x[1]`, `x[2]` ... as separate Float64 variables.
    Scalars,
    /// Arrays, and the model's sample as an input clock (`<Clock>`, its interval the sample
    /// period, which is then no parameter): inputs and outputs belong to the clock, the host
    /// drives it in Event Mode.
    Clocked,
}

/// One variable of the FMI 3.0 model description.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable3 {
    pub vr: u32,
    pub name: String,
    pub description: String,
    /// The first element in the table (the value store index); the variable's attributes
    /// are its elements'.
    pub first: u32,
    /// Empty for a scalar.
    pub dims: Vec<u32>,
}

impl Variable3 {
    /// The number of values.
    pub fn len(&self) -> u32 {
        self.dims.iter().product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The FMI 3.0 variables of a table.
#[derive(Clone, Debug, PartialEq)]
pub struct View3 {
    variables: Vec<Variable3>,
    /// Per table index: the number of values of the FMI 3.0 variable starting there, 0 where
    /// none starts (an inner element of an array).
    count: Box<[u32]>,
    time_vr: u32,
    /// [`Form::Clocked`]: the table index of the sample period (not an FMI 3.0 variable).
    sample_period: Option<u32>,
}

impl View3 {
    pub fn new(table: &VariableTable, form: Form) -> View3 {
        let mut variables = Vec::new();
        let mut count = vec![0u32; table.len()].into_boxed_slice();
        let arrays = table.arrays();
        let sample_period = (form == Form::Clocked)
            .then(|| table.sample_period())
            .flatten();
        let mut vr = 0u32;
        while (vr as usize) < table.len() {
            if Some(vr) == sample_period {
                vr += 1;
                continue;
            }
            let array = arrays.iter().find(|a| a.first == vr);
            match (form, array) {
                (Form::Arrays | Form::Clocked, Some(a)) => {
                    count[vr as usize] = a.len();
                    variables.push(Variable3 {
                        vr,
                        name: a.name.clone(),
                        description: a.description.clone(),
                        first: vr,
                        dims: a.dims.clone(),
                    });
                    vr += a.len();
                }
                _ => {
                    let v = table.get(vr).expect("vr < len");
                    count[vr as usize] = 1;
                    variables.push(Variable3 {
                        vr,
                        name: v.name.clone(),
                        description: v.description.clone(),
                        first: vr,
                        dims: Vec::new(),
                    });
                    vr += 1;
                }
            }
        }
        View3 {
            variables,
            count,
            time_vr: table.len() as u32,
            sample_period,
        }
    }

    /// [`Form::Clocked`]: the value reference of the clock (after `time`) and the table index
    /// of the sample period that is its interval.
    pub fn clock(&self) -> Option<(u32, u32)> {
        self.sample_period.map(|sp| (self.time_vr + 1, sp))
    }

    /// The variables in table order (without `time`).
    pub fn variables(&self) -> &[Variable3] {
        &self.variables
    }

    /// The value reference of the independent variable `time`.
    pub fn time_vr(&self) -> u32 {
        self.time_vr
    }

    /// The table indices of the values of `vr` (`None`: no such FMI 3.0 variable, or `time`).
    #[inline]
    pub fn elements(&self, vr: u32) -> Option<std::ops::Range<u32>> {
        match self.count.get(vr as usize) {
            Some(&n) if n > 0 => Some(vr..vr + n),
            _ => None,
        }
    }

    /// The FMI 3.0 variable holding table index `index`.
    pub fn variable_of(&self, index: u32) -> &Variable3 {
        let k = self.variables.partition_point(|v| v.first <= index);
        &self.variables[k - 1]
    }

    /// The FMI 3.0 variable of value reference `vr`.
    pub fn get(&self, vr: u32) -> Option<&Variable3> {
        self.elements(vr)?;
        Some(self.variable_of(vr))
    }
}

/// The FMI 3.0 type of a table variable.
pub fn base_type(v: &Variable) -> BaseType3 {
    match v.ty {
        VarType::Real => BaseType3::Float64,
        VarType::Integer => BaseType3::Int32,
        VarType::Enumeration(_) => BaseType3::Enumeration,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_take_the_value_reference_of_their_first_element() {
        let mut t = VariableTable::new();
        t.scalar(Variable::output("y", "", vec![]));
        t.vector(2, |i| {
            Variable::input(format!("x[{}]", i + 1), 0.0, "state")
        });
        t.matrix(2, 2, |i, j| {
            Variable::parameter(format!("A[{},{}]", i + 1, j + 1), 0.0, "matrix")
        });
        t.scalar(Variable::parameter("k", 1.0, ""));
        let v = View3::new(&t, Form::Arrays);
        let names: Vec<(&str, u32)> = v
            .variables()
            .iter()
            .map(|v| (v.name.as_str(), v.vr))
            .collect();
        assert_eq!(names, [("y", 0), ("x", 1), ("A", 3), ("k", 7)]);
        assert_eq!(v.elements(3), Some(3..7));
        assert_eq!(
            v.elements(4),
            None,
            "an inner element is no FMI 3.0 variable"
        );
        assert_eq!(v.time_vr(), 8);
        assert_eq!(v.elements(8), None);
        assert_eq!(v.variable_of(5).name, "A");
        let s = View3::new(&t, Form::Scalars);
        assert_eq!(s.variables().len(), 8);
        assert_eq!(s.elements(4), Some(4..5));
        assert_eq!(s.get(4).unwrap().name, "A[1,2]");
    }
}
