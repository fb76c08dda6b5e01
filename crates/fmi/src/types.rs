//! The base types of a variable: the XML element (and the `fmi2Get<Type>` / `fmi3Get<Type>`
//! function family) of each version.

use crate::attributes::UnknownName;
use std::str::FromStr;

/// FMI 2.0: the element inside `<ScalarVariable>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BaseType2 {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl BaseType2 {
    pub const ALL: [BaseType2; 5] = [
        BaseType2::Real,
        BaseType2::Integer,
        BaseType2::Boolean,
        BaseType2::String,
        BaseType2::Enumeration,
    ];

    /// The element name.
    pub fn as_str(self) -> &'static str {
        match self {
            BaseType2::Real => "Real",
            BaseType2::Integer => "Integer",
            BaseType2::Boolean => "Boolean",
            BaseType2::String => "String",
            BaseType2::Enumeration => "Enumeration",
        }
    }

    /// The `fmi2Get<Type>` family: an Enumeration is read with `fmi2GetInteger`.
    pub fn access(self) -> BaseType2 {
        match self {
            BaseType2::Enumeration => BaseType2::Integer,
            other => other,
        }
    }
}

impl FromStr for BaseType2 {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<BaseType2, UnknownName> {
        BaseType2::ALL
            .into_iter()
            .find(|t| t.as_str() == s)
            .ok_or_else(|| {
                UnknownName::new("FMI 2.0 type", s, &BaseType2::ALL.map(BaseType2::as_str))
            })
    }
}

/// FMI 3.0: the element name of a variable in `<ModelVariables>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BaseType3 {
    Float32,
    Float64,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Boolean,
    String,
    Binary,
    Enumeration,
    Clock,
}

impl BaseType3 {
    pub const ALL: [BaseType3; 15] = [
        BaseType3::Float32,
        BaseType3::Float64,
        BaseType3::Int8,
        BaseType3::UInt8,
        BaseType3::Int16,
        BaseType3::UInt16,
        BaseType3::Int32,
        BaseType3::UInt32,
        BaseType3::Int64,
        BaseType3::UInt64,
        BaseType3::Boolean,
        BaseType3::String,
        BaseType3::Binary,
        BaseType3::Enumeration,
        BaseType3::Clock,
    ];

    /// The element name (`Float64`), also the type part of `fmi3GetFloat64`.
    pub fn as_str(self) -> &'static str {
        match self {
            BaseType3::Float32 => "Float32",
            BaseType3::Float64 => "Float64",
            BaseType3::Int8 => "Int8",
            BaseType3::UInt8 => "UInt8",
            BaseType3::Int16 => "Int16",
            BaseType3::UInt16 => "UInt16",
            BaseType3::Int32 => "Int32",
            BaseType3::UInt32 => "UInt32",
            BaseType3::Int64 => "Int64",
            BaseType3::UInt64 => "UInt64",
            BaseType3::Boolean => "Boolean",
            BaseType3::String => "String",
            BaseType3::Binary => "Binary",
            BaseType3::Enumeration => "Enumeration",
            BaseType3::Clock => "Clock",
        }
    }

    /// The `fmi3Get<Type>` family: an Enumeration is read with `fmi3GetInt64`, a Clock with
    /// `fmi3GetClock`.
    pub fn access(self) -> BaseType3 {
        match self {
            BaseType3::Enumeration => BaseType3::Int64,
            other => other,
        }
    }

    /// The `<TypeDefinitions>` element of a declared type of this base type (`Float64Type`).
    pub fn type_definition(self) -> String {
        format!("{}Type", self.as_str())
    }
}

impl FromStr for BaseType3 {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<BaseType3, UnknownName> {
        BaseType3::ALL
            .into_iter()
            .find(|t| t.as_str() == s)
            .ok_or_else(|| {
                UnknownName::new("FMI 3.0 type", s, &BaseType3::ALL.map(BaseType3::as_str))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for t in BaseType3::ALL {
            assert_eq!(t.as_str().parse::<BaseType3>().unwrap(), t);
        }
        for t in BaseType2::ALL {
            assert_eq!(t.as_str().parse::<BaseType2>().unwrap(), t);
        }
        assert_eq!(BaseType3::Enumeration.access(), BaseType3::Int64);
        assert_eq!(BaseType2::Enumeration.access(), BaseType2::Integer);
        assert_eq!(BaseType3::Float64.type_definition(), "Float64Type");
        assert!("Real".parse::<BaseType3>().is_err());
    }
}
