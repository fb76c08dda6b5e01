//! One FMU binary, several model types. Each type's instance is its own [`Instance<M>`], and
//! an entry point finds the type once, at its top: everything under it is compiled for that
//! one model (its layout, its `calculate` and `do_step` inlined without a test of which model
//! it is).

use super::instance::{Instance, LogSink};
use super::model::Model;

/// What an entry point does with an instance, for whichever model type it is.
pub trait Visit {
    type Output;
    fn visit<M: Model>(self, instance: &mut Instance<M>) -> Self::Output;
}

/// The instances an FMU binary makes: [`Instance<M>`] for a binary of one model type, or an
/// enum with one `Instance<M>` variant per model type.
pub trait Instances: Sized {
    /// What the binary's [`ModelFactory`](crate::ModelFactory) creates: a model of one of
    /// the types.
    type Model;
    /// The instance of `model`'s type.
    fn create(name: &str, model: Self::Model, sink: Box<dyn LogSink>, logging_on: bool) -> Self;
    /// `visitor` on the instance, as its model type.
    fn visit<V: Visit>(&mut self, visitor: V) -> V::Output;
}

impl<M: Model> Instances for Instance<M> {
    type Model = M;
    fn create(name: &str, model: M, sink: Box<dyn LogSink>, logging_on: bool) -> Self {
        Instance::new(name, model, sink, logging_on)
    }
    #[inline(always)]
    fn visit<V: Visit>(&mut self, visitor: V) -> V::Output {
        visitor.visit(self)
    }
}
