//! The access rules of the Get/Set calls, version-neutral: which value reference a call of
//! a family (Real, Integer) may read or set in which phase (before or after initialization),
//! decided once per variable from the variable table, and why a request is refused. Both FMI
//! layers use them through [`crate::instance::Instance`].

use super::variables::{EnumerationType, VarType, Variable, VariableTable};

/// Which `fmi2Get*`/`fmi2Set*` family a call belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Family {
    Real,
    Integer,
}

impl Family {
    /// The FMI type name, as [`VarType::access_name`] gives it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Family::Real => "Real",
            Family::Integer => "Integer",
        }
    }
}

/// What a Get/Set call does to a value reference: read it, or set it before or after
/// initialization (the settability rules differ).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Operation {
    Read,
    SetBeforeInit,
    SetAfterInit,
}

/// A kind of call: its family and operation, as an index into [`Access::verdicts`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Call(pub(crate) usize);

impl Call {
    pub(crate) const COUNT: usize = 6;
    pub(crate) const ALL: [(Family, Operation); Call::COUNT] = [
        (Family::Real, Operation::Read),
        (Family::Real, Operation::SetBeforeInit),
        (Family::Real, Operation::SetAfterInit),
        (Family::Integer, Operation::Read),
        (Family::Integer, Operation::SetBeforeInit),
        (Family::Integer, Operation::SetAfterInit),
    ];

    #[inline(always)]
    pub(crate) fn of(family: Family, operation: Operation) -> Call {
        let family = match family {
            Family::Real => 0,
            Family::Integer => 3,
        };
        let operation = match operation {
            Operation::Read => 0,
            Operation::SetBeforeInit => 1,
            Operation::SetAfterInit => 2,
        };
        Call(family + operation)
    }
}

/// The verdict of the rules that do not depend on the value (the variable's type and
/// settability) on one value reference for one kind of call. Decided once per variable at
/// instantiation by [`verdict`]; a call only looks it up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Verdict {
    /// Accepted (a Set still needs a finite value).
    Open,
    /// Accepted if the value (finite) is an item of the variable's enumeration.
    Item,
    /// A variable of the other family (`fmi2GetInteger` of a Real, ...).
    OtherType,
    /// Not settable in this state.
    NotSettable,
}

/// The type and settability rules of the Get/Set calls, in this order: a variable of the
/// call's family; for a set, settable in the call's state; an enumeration set through
/// `fmi2SetInteger` must get one of its items.
pub(crate) fn verdict(v: &Variable, family: Family, operation: Operation) -> Verdict {
    let settable = match operation {
        Operation::Read => true,
        Operation::SetBeforeInit => v.settable_before_init(),
        Operation::SetAfterInit => v.settable_after_init(),
    };
    if v.ty.access_name() != family.name() {
        Verdict::OtherType
    } else if !settable {
        Verdict::NotSettable
    } else if operation != Operation::Read && matches!(v.ty, VarType::Enumeration(_)) {
        Verdict::Item
    } else {
        Verdict::Open
    }
}

/// What the access rules need to know of one variable, precomputed from the variable table
/// at instantiation, so that `fmi2Get*`/`fmi2Set*` do one bounds check and one lookup per
/// value reference. The messages come from the [`Variable`] (on the cold path), worded from
/// the [`Refusal`] the rules gave. Eight bytes, so that a value reference indexes it with a
/// shift.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(8))]
pub(crate) struct Access {
    /// By [`Call`].
    pub(crate) verdicts: [Verdict; Call::COUNT],
    /// [`Variable::is_parameter`]
    pub(crate) parameter: bool,
}

impl Access {
    pub(crate) fn of(v: &Variable) -> Access {
        Access {
            verdicts: Call::ALL.map(|(family, operation)| verdict(v, family, operation)),
            parameter: v.is_parameter(),
        }
    }

    /// One entry per value reference of `table`.
    pub(crate) fn table(table: &VariableTable) -> Box<[Access]> {
        table.iter().map(|(_, v)| Access::of(v)).collect()
    }
}

/// Why a value reference of a Get/Set call is refused: decided once, from the verdict
/// ([`read_refusal`]) or by [`writable`], and only worded on the cold path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Refusal {
    /// No such value reference.
    Unknown,
    /// A variable of the other family (`fmi2GetInteger` of a Real, ...).
    OtherType,
    /// Not settable in the current state.
    NotSettable,
    NotFinite(f64),
    /// Not an item of the variable's enumeration type (its index).
    NotAnItem(usize, f64),
}

/// Why a Get call refuses a value reference whose verdict for the call is `verdict` (not
/// open; `None`: an unknown value reference). A read has no rules on the value: its verdict
/// is the whole decision.
#[inline(always)]
pub(crate) fn read_refusal(verdict: Option<Verdict>) -> Refusal {
    match verdict {
        None => Refusal::Unknown,
        // A read's verdict is open or of the other type.
        Some(_) => Refusal::OtherType,
    }
}

/// The usual Set request at `vr`: a known value reference, open for `call`, a finite value.
/// What it does not accept goes to [`writable`], which applies all the rules in their order.
#[inline(always)]
pub(crate) fn open_and_finite(
    access: &[Access],
    vr: u32,
    call: Call,
    value: f64,
) -> Option<&Access> {
    // `is_finite` as a float test (`|v| <= f64::MAX`, false for NaN and ±∞): no integer
    // masks held in registers through the caller's loop, one compare and one branch.
    access
        .get(vr as usize)
        .filter(|a| a.verdicts[call.0] == Verdict::Open && value.abs() <= f64::MAX)
}

/// The rules of a Set call at `vr` with `value`, in this order: a known value reference (its
/// `verdict` is `None` if it is unknown), its verdict (the type, settable now), a finite
/// value, an item of its enumeration.
#[inline(never)]
pub(crate) fn writable(
    verdict: Option<Verdict>,
    variables: &VariableTable,
    vr: u32,
    value: f64,
) -> Result<(), Refusal> {
    match verdict {
        None => Err(Refusal::Unknown),
        Some(Verdict::OtherType) => Err(Refusal::OtherType),
        Some(Verdict::NotSettable) => Err(Refusal::NotSettable),
        _ if !value.is_finite() => Err(Refusal::NotFinite(value)),
        Some(Verdict::Item) => match variables.get(vr).map(|v| v.ty) {
            Some(VarType::Enumeration(e)) if is_item(variables.enumerations(), e, value) => Ok(()),
            Some(VarType::Enumeration(e)) => Err(Refusal::NotAnItem(e, value)),
            // An item verdict is only given to enumerations.
            _ => Err(Refusal::OtherType),
        },
        Some(Verdict::Open) => Ok(()),
    }
}

/// `value` is an item of enumeration `e`.
pub(crate) fn is_item(enumerations: &[EnumerationType], e: usize, value: f64) -> bool {
    enumerations[e]
        .items
        .iter()
        .any(|(_, item, _)| *item as f64 == value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use Family::{Integer, Real};
    use Operation::{Read, SetAfterInit, SetBeforeInit};

    fn verdicts(v: &Variable) -> [Verdict; Call::COUNT] {
        let a = Access::of(v);
        // Each kind of call finds its own verdict.
        for (family, operation) in Call::ALL {
            assert_eq!(
                a.verdicts[Call::of(family, operation).0],
                verdict(v, family, operation)
            );
        }
        a.verdicts
    }

    #[test]
    fn each_kind_of_call_gets_the_verdict_of_the_rules() {
        use Verdict::{Item, NotSettable, Open, OtherType};
        let input = Variable::input("x", 0.0, "");
        assert_eq!(
            verdicts(&input),
            [Open, Open, Open, OtherType, OtherType, OtherType]
        );
        let output = Variable::output("y", "", vec![]);
        assert_eq!(
            verdicts(&output),
            [
                Open,
                NotSettable,
                NotSettable,
                OtherType,
                OtherType,
                OtherType
            ]
        );
        // A fixed parameter: settable before initialization only.
        let fixed = Variable::parameter("k", 1.0, "");
        assert_eq!(verdict(&fixed, Real, SetBeforeInit), Open);
        assert_eq!(verdict(&fixed, Real, SetAfterInit), NotSettable);
        assert!(Access::of(&fixed).parameter && !Access::of(&input).parameter);
        // An enumeration: Integer calls, its items only when set.
        let law = Variable::enumeration_parameter("law", 0, 1, "");
        assert_eq!(verdict(&law, Integer, Read), Open);
        assert_eq!(verdict(&law, Integer, SetBeforeInit), Item);
        assert_eq!(verdict(&law, Integer, SetAfterInit), NotSettable);
        assert_eq!(verdict(&law, Real, Read), OtherType);
    }

    #[test]
    fn a_refused_set_says_which_rule_refused_it() {
        let mut table = VariableTable::new();
        let e = table.declare_enumeration(EnumerationType {
            name: "Mode".into(),
            description: String::new(),
            items: vec![("a".into(), 1, String::new())],
        });
        let law = table.push(Variable::enumeration_parameter("law", e, 1, ""));
        let item = Some(Verdict::Item);
        assert_eq!(writable(item, &table, law, 1.0), Ok(()));
        assert_eq!(
            writable(item, &table, law, 2.0),
            Err(Refusal::NotAnItem(e, 2.0))
        );
        assert!(matches!(
            writable(item, &table, law, f64::NAN),
            Err(Refusal::NotFinite(v)) if v.is_nan()
        ));
        assert_eq!(writable(None, &table, 9, 1.0), Err(Refusal::Unknown));
        let settable = Some(Verdict::NotSettable);
        assert_eq!(
            writable(settable, &table, law, f64::NAN),
            Err(Refusal::NotSettable)
        );
        assert_eq!(read_refusal(None), Refusal::Unknown);
        assert_eq!(read_refusal(Some(Verdict::OtherType)), Refusal::OtherType);
    }
}
