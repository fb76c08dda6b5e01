//! The FMI 3.0 Co-Simulation layer over the same [`Model`](crate::Model)s as the 2.0 one: the
//! 3.0 state machine, value references of array variables, `fmi3DoStep`'s results, the
//! instantiation token and FMU states of 3.0. It drives an [`Instance`](crate::Instance) for
//! what both versions share (value store, access rules, lazy outputs, the model's checks,
//! snapshots), so a model behaves bit for bit the same behind either version.

pub mod instance;
pub mod state_machine;
pub mod view;

pub use instance::{Clock, Instance3, Snapshot3, StepResult};
pub use state_machine::{Function3, State3};
pub use view::{Form, Variable3, View3};

/// The `instantiationToken` of an FMI 3.0 FMU: the model's GUID, with [`SCALAR_SUFFIX`] for
/// the scalar form (so the binary knows which value references the XML declares).
pub fn instantiation_token(guid: &str, form: Form) -> String {
    match form {
        Form::Arrays => guid.to_string(),
        Form::Scalars => format!("{guid}{SCALAR_SUFFIX}"),
        Form::Clocked => format!("{guid}{CLOCKED_SUFFIX}"),
    }
}

/// Marks the instantiation token of the scalar form.
pub const SCALAR_SUFFIX: &str = "+scalar";
/// Marks the instantiation token of the clocked form.
pub const CLOCKED_SUFFIX: &str = "+clocked";

/// The GUID and the form of an instantiation token ([`instantiation_token`]).
pub fn parse_token(token: &str) -> (&str, Form) {
    if let Some(guid) = token.strip_suffix(SCALAR_SUFFIX) {
        (guid, Form::Scalars)
    } else if let Some(guid) = token.strip_suffix(CLOCKED_SUFFIX) {
        (guid, Form::Clocked)
    } else {
        (token, Form::Arrays)
    }
}
