//! The variable table: the single description of a model's variables, read by the runtime
//! (value store, access rules) and by the modelDescription.xml writer.

pub use fsmc_fmi::{Causality, DependencyKind, Initial, Variability};

/// The type of a ScalarVariable. Integer and Enumeration values live in the same `f64`
/// store as Real ones (every `i32` is exact in an `f64`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    /// An index into [`VariableTable::enumerations`].
    Enumeration(usize),
}

impl VarType {
    /// The FMI type name, as in `fmi2GetReal` / `fmi2GetInteger`.
    pub fn access_name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer | VarType::Enumeration(_) => "Integer",
        }
    }
}

/// A unit of a Real variable, with its SI base-unit exponents for `<UnitDefinitions>`
/// (attributes of `<BaseUnit>`, in the standard's order: kg, m, s, A, K, mol, cd, rad).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unit {
    pub name: &'static str,
    pub base: &'static [(&'static str, &'static str)],
}

impl Unit {
    pub const SECOND: Unit = Unit {
        name: "s",
        base: &[("s", "1")],
    };
    pub const RADIAN: Unit = Unit {
        name: "rad",
        base: &[("rad", "1")],
    };
    pub const RADIAN_PER_SECOND: Unit = Unit {
        name: "rad/s",
        base: &[("s", "-1"), ("rad", "1")],
    };
    pub const METRE_PER_SECOND: Unit = Unit {
        name: "m/s",
        base: &[("m", "1"), ("s", "-1")],
    };
    pub const NEWTON: Unit = Unit {
        name: "N",
        base: &[("kg", "1"), ("m", "1"), ("s", "-2")],
    };
    pub const NEWTON_METRE: Unit = Unit {
        name: "N.m",
        base: &[("kg", "1"), ("m", "2"), ("s", "-2")],
    };
}

/// An enumeration type, declared in `<TypeDefinitions>`.
#[derive(Clone, Debug, PartialEq)]
pub struct EnumerationType {
    pub name: String,
    pub description: String,
    /// `(name, value, description)`
    pub items: Vec<(String, i32, String)>,
}

/// One ScalarVariable. Its value reference is its position in the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub ty: VarType,
    pub description: String,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` where the standard forbids the attribute (inputs).
    pub initial: Option<Initial>,
    /// Present exactly where the standard requires it (inputs, exact/approx).
    pub start: Option<f64>,
    pub unit: Option<Unit>,
    /// For outputs: the value references of the inputs it depends on directly
    /// (`dependencies` in `<Outputs>`); empty means no direct feedthrough.
    pub depends_on: Vec<u32>,
    /// For outputs: the inputs and exact parameters its value in Initialization Mode depends
    /// on, and how (`dependencies` and `dependenciesKind` in `<InitialUnknowns>`); empty means
    /// it depends on none.
    pub initial_depends_on: Vec<(u32, DependencyKind)>,
}

impl Variable {
    /// A fixed parameter with an exact start value.
    pub fn parameter(name: impl Into<String>, start: f64, description: impl Into<String>) -> Self {
        Variable {
            name: name.into(),
            ty: VarType::Real,
            description: description.into(),
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            start: Some(start),
            unit: None,
            depends_on: Vec::new(),
            initial_depends_on: Vec::new(),
        }
    }

    /// A continuous input with a start value.
    pub fn input(name: impl Into<String>, start: f64, description: impl Into<String>) -> Self {
        Variable {
            name: name.into(),
            ty: VarType::Real,
            description: description.into(),
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            start: Some(start),
            unit: None,
            depends_on: Vec::new(),
            initial_depends_on: Vec::new(),
        }
    }

    /// A calculated continuous output depending directly on `depends_on` (input value references).
    pub fn output(
        name: impl Into<String>,
        description: impl Into<String>,
        depends_on: Vec<u32>,
    ) -> Self {
        Variable {
            name: name.into(),
            ty: VarType::Real,
            description: description.into(),
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            start: None,
            unit: None,
            depends_on,
            initial_depends_on: Vec::new(),
        }
    }

    /// A fixed Integer parameter.
    pub fn integer_parameter(
        name: impl Into<String>,
        start: i32,
        description: impl Into<String>,
    ) -> Self {
        Variable {
            ty: VarType::Integer,
            ..Variable::parameter(name, start as f64, description)
        }
    }

    /// A fixed parameter of enumeration type `enumeration` (index into the table's list).
    pub fn enumeration_parameter(
        name: impl Into<String>,
        enumeration: usize,
        start: i32,
        description: impl Into<String>,
    ) -> Self {
        Variable {
            ty: VarType::Enumeration(enumeration),
            ..Variable::parameter(name, start as f64, description)
        }
    }

    pub fn with_unit(mut self, unit: Unit) -> Self {
        self.unit = Some(unit);
        self
    }

    /// An output's dependencies in Initialization Mode (see [`Variable::initial_depends_on`]).
    pub fn with_initial_dependencies(mut self, dependencies: Vec<(u32, DependencyKind)>) -> Self {
        self.initial_depends_on = dependencies;
        self
    }

    /// May `fmi2SetReal` write it before or during initialization mode?
    pub fn settable_before_init(&self) -> bool {
        self.variability != Variability::Constant
            && (self.causality == Causality::Input
                || matches!(self.initial, Some(Initial::Exact | Initial::Approx)))
    }

    /// May `fmi2SetReal` write it after initialization?
    pub fn settable_after_init(&self) -> bool {
        self.causality == Causality::Input
            || (self.causality == Causality::Parameter && self.variability == Variability::Tunable)
    }

    /// Does changing it require the model to be configured again?
    pub fn is_parameter(&self) -> bool {
        self.causality == Causality::Parameter
    }
}

/// All variables of a model, value reference = index.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VariableTable {
    variables: Vec<Variable>,
    enumerations: Vec<EnumerationType>,
    arrays: Vec<ArrayDecl>,
    /// The parameter that is the model's sample period, if it samples on a clock of its own
    /// (FMI 3.0 can declare that clock: [`crate::fmi3::Form::Clocked`]).
    sample_period: Option<u32>,
}

/// Variables declared together as a vector or matrix ([`VariableTable::vector`],
/// [`VariableTable::matrix`]) and named `base[i]` / `base[i,j]`: FMI 2.0 lists them as
/// scalars, FMI 3.0 may declare them as one array variable (`<Dimension>`).
#[derive(Clone, Debug, PartialEq)]
pub struct ArrayDecl {
    /// `x` of `x[1]`, `x[2]` ...
    pub name: String,
    /// The value reference of the first element; the others follow row by row.
    pub first: u32,
    /// The size of each dimension (one for a vector, rows and columns for a matrix).
    pub dims: Vec<u32>,
    /// What the elements' descriptions have in common (the part before the element's number).
    pub description: String,
}

impl ArrayDecl {
    /// The number of elements.
    pub fn len(&self) -> u32 {
        self.dims.iter().product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl VariableTable {
    pub fn new() -> Self {
        Self::default()
    }

    /// Declares an enumeration type and returns its index for [`Variable::enumeration_parameter`].
    pub fn declare_enumeration(&mut self, enumeration: EnumerationType) -> usize {
        self.enumerations.push(enumeration);
        self.enumerations.len() - 1
    }

    pub fn enumerations(&self) -> &[EnumerationType] {
        &self.enumerations
    }

    /// The value reference of the sample-period parameter ([`VariableTable::set_sample_period`]).
    pub fn sample_period(&self) -> Option<u32> {
        self.sample_period
    }

    /// Declares parameter `vr` the model's sample period: the model samples its inputs at
    /// `start + k·value` and holds its outputs between samples.
    pub fn set_sample_period(&mut self, vr: u32) {
        self.sample_period = Some(vr);
    }

    /// The vectors and matrices, in declaration order.
    pub fn arrays(&self) -> &[ArrayDecl] {
        &self.arrays
    }

    /// Gives the array whose first element is `first` a description of its own, where the
    /// part its elements' descriptions share does not say what the whole array is.
    pub fn describe_array(&mut self, first: u32, description: impl Into<String>) {
        if let Some(array) = self.arrays.iter_mut().find(|a| a.first == first) {
            array.description = description.into();
        }
    }

    /// Records the elements `first..` just pushed as one array, if their names are
    /// `base[index]` with one base, in row-major order (else they stay scalars only).
    pub(crate) fn record_array(&mut self, first: u32, dims: Vec<u32>) {
        let count: u32 = dims.iter().product();
        if count == 0 {
            return;
        }
        let elements = &self.variables[first as usize..(first + count) as usize];
        let Some(base) = elements[0].name.split_once('[').map(|(b, _)| b.to_string()) else {
            return;
        };
        let expected = |k: u32| -> String {
            let mut rest = k;
            let mut indices = Vec::new();
            for &d in dims.iter().rev() {
                indices.push((rest % d + 1).to_string());
                rest /= d;
            }
            indices.reverse();
            format!("{base}[{}]", indices.join(","))
        };
        let same_kind = elements.iter().all(|v| {
            v.ty == elements[0].ty
                && v.causality == elements[0].causality
                && v.variability == elements[0].variability
                && v.initial == elements[0].initial
                && v.unit == elements[0].unit
        });
        let named = (0..count).all(|k| elements[k as usize].name == expected(k));
        if !(same_kind && named) {
            return;
        }
        let mut common = elements[0].description.clone();
        for v in &elements[1..] {
            let n = common
                .char_indices()
                .zip(v.description.chars())
                .take_while(|((_, a), b)| a == b)
                .count();
            let end = common
                .char_indices()
                .nth(n)
                .map_or(common.len(), |(i, _)| i);
            common.truncate(end);
        }
        let description = common
            .trim_end_matches(|c: char| c.is_whitespace() || c == '(' || c == ',')
            .to_string();
        self.arrays.push(ArrayDecl {
            name: base,
            first,
            dims,
            description,
        });
    }

    /// Adds a variable and returns its value reference.
    pub fn push(&mut self, variable: Variable) -> u32 {
        debug_assert!(
            self.by_name(&variable.name).is_none(),
            "duplicate variable {}",
            variable.name
        );
        // The FMI layer relies on it: every value in the store that the host did not set or
        // the model did not calculate is finite (see `Instance::calculated`).
        assert!(
            variable.start.is_none_or(f64::is_finite),
            "variable {}: the start value must be finite",
            variable.name
        );
        self.variables.push(variable);
        (self.variables.len() - 1) as u32
    }

    pub fn get(&self, vr: u32) -> Option<&Variable> {
        self.variables.get(vr as usize)
    }

    pub(crate) fn variable_mut(&mut self, vr: u32) -> &mut Variable {
        &mut self.variables[vr as usize]
    }

    pub fn len(&self) -> usize {
        self.variables.len()
    }

    pub fn is_empty(&self) -> bool {
        self.variables.is_empty()
    }

    /// `(value reference, variable)` in table order.
    pub fn iter(&self) -> impl Iterator<Item = (u32, &Variable)> {
        self.variables
            .iter()
            .enumerate()
            .map(|(i, v)| (i as u32, v))
    }

    pub fn by_name(&self, name: &str) -> Option<u32> {
        self.variables
            .iter()
            .position(|v| v.name == name)
            .map(|i| i as u32)
    }

    /// The value store as it is after instantiation: start values, 0 where there is none.
    pub fn start_values(&self) -> Vec<f64> {
        self.variables
            .iter()
            .map(|v| v.start.unwrap_or(0.0))
            .collect()
    }
}
