//! The attributes of a variable (`causality`, `variability`, `initial`) and the kinds of a
//! dependency, with their XML spelling, for both versions.

use crate::FmiVersion;
use std::fmt;
use std::str::FromStr;

/// A name that is not one of the standard's words, with the words it could have been.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownName {
    pub what: &'static str,
    pub value: String,
    pub expected: Vec<&'static str>,
}

impl UnknownName {
    pub fn new(what: &'static str, value: &str, expected: &[&'static str]) -> UnknownName {
        UnknownName {
            what,
            value: value.to_string(),
            expected: expected.to_vec(),
        }
    }
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown {} \"{}\" (expected one of: {})",
            self.what,
            self.value,
            self.expected.join(", ")
        )
    }
}

impl std::error::Error for UnknownName {}

/// Defines an enum of XML words with `as_str`, `ALL`, `FromStr` and `Display`.
macro_rules! xml_words {
    ($(#[$meta:meta])* $name:ident, $what:literal { $($(#[$vmeta:meta])* $variant:ident = $word:literal),+ $(,)? }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name {
            $($(#[$vmeta])* $variant),+
        }

        impl $name {
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The spelling in modelDescription.xml.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($name::$variant => $word),+
                }
            }
        }

        impl FromStr for $name {
            type Err = UnknownName;
            fn from_str(s: &str) -> Result<$name, UnknownName> {
                $name::ALL
                    .iter()
                    .copied()
                    .find(|v| v.as_str() == s)
                    .ok_or_else(|| {
                        let words: Vec<&'static str> = $name::ALL.iter().map(|v| v.as_str()).collect();
                        UnknownName::new($what, s, &words)
                    })
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

xml_words! {
    /// `causality` of a variable.
    Causality, "causality" {
        Parameter = "parameter",
        CalculatedParameter = "calculatedParameter",
        Input = "input",
        Output = "output",
        Local = "local",
        /// The independent variable (time): FMI 3.0 requires exactly one; FMI 2.0 allows at
        /// most one.
        Independent = "independent",
        /// FMI 3.0 only: a parameter that changes the structure (array sizes).
        StructuralParameter = "structuralParameter",
    }
}

impl Causality {
    /// Does `version` define this causality?
    pub fn defined_in(self, version: FmiVersion) -> bool {
        self != Causality::StructuralParameter || version == FmiVersion::V3
    }

    /// The default of an absent attribute (both versions): `local`.
    pub const DEFAULT: Causality = Causality::Local;
}

xml_words! {
    /// `variability` of a variable.
    Variability, "variability" {
        Constant = "constant",
        Fixed = "fixed",
        Tunable = "tunable",
        Discrete = "discrete",
        Continuous = "continuous",
    }
}

xml_words! {
    /// `initial` of a variable.
    Initial, "initial" {
        Exact = "exact",
        Approx = "approx",
        Calculated = "calculated",
    }
}

xml_words! {
    /// How a known enters an unknown (`dependenciesKind`), the same words in both versions.
    DependencyKind, "dependency kind" {
        /// No particular structure, `f(v)`.
        Dependent = "dependent",
        /// A constant factor, `c·v`.
        Constant = "constant",
        /// A factor fixed after initialization.
        Fixed = "fixed",
        /// A factor that changes only at events (tunable parameters).
        Tunable = "tunable",
        /// A factor that changes only at events.
        Discrete = "discrete",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_word_round_trips() {
        for c in Causality::ALL {
            assert_eq!(c.as_str().parse::<Causality>().unwrap(), *c);
        }
        for v in Variability::ALL {
            assert_eq!(v.as_str().parse::<Variability>().unwrap(), *v);
        }
        for i in Initial::ALL {
            assert_eq!(i.as_str().parse::<Initial>().unwrap(), *i);
        }
        for k in DependencyKind::ALL {
            assert_eq!(k.as_str().parse::<DependencyKind>().unwrap(), *k);
        }
    }

    #[test]
    fn unknown_words_name_the_attribute_and_the_choices() {
        let e = "Output".parse::<Causality>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown causality \"Output\" (expected one of: parameter, calculatedParameter, \
             input, output, local, independent, structuralParameter)"
        );
        assert!(!Causality::StructuralParameter.defined_in(FmiVersion::V2));
        assert!(Causality::Independent.defined_in(FmiVersion::V2));
    }
}
