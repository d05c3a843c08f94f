//! Objects, their ids and the store that owns them.
//!
//! Ownership model: every object lives in the [`ObjectStore`] of one
//! [`Simulation`](crate::Simulation), addressed by a generational [`ObjectId`]. Objects refer to
//! each other by id, never by pointer. To run a method, the simulation *lends* the object out of
//! its slot, calls it with `&mut Simulation` (so the method can schedule events, draw random
//! numbers and reach other objects), and puts it back. A re-entrant call to an object that is
//! already lent out gets [`ObjectError::Busy`] instead of a panic or an aliasing bug.

mod factory;
mod store;

pub use factory::Defaults;
pub(crate) use factory::{construct, initial_value};
pub use store::{AggregateError, ObjectError, ObjectStore};

use crate::registry::TypeInfo;
use crate::sim::Simulation;
use downcast_rs::Downcast;
use std::any::Any;
use std::fmt;
use std::marker::PhantomData;

/// Generational index of an object in its simulation's store. Ids are allocated in creation
/// order, so the same scenario always produces the same ids.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ObjectId {
    pub(crate) index: u32,
    pub(crate) generation: u32,
}

impl ObjectId {
    /// An id no object ever has: the target of calls that concern no object.
    pub const NONE: ObjectId = ObjectId { index: u32::MAX, generation: u32::MAX };

    /// The slot index (creation order among live objects).
    pub fn index(self) -> u32 {
        self.index
    }
}

impl fmt::Display for ObjectId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}", self.index)?;
        if self.generation > 0 {
            write!(f, "v{}", self.generation)?;
        }
        Ok(())
    }
}

impl fmt::Debug for ObjectId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

/// A typed [`ObjectId`]: the object is known to be a `T`.
pub struct Handle<T: ?Sized> {
    id: ObjectId,
    _type: PhantomData<fn() -> Box<T>>,
}

impl<T: ?Sized> Handle<T> {
    /// Wraps an id whose object is known to be a `T`. A wrong type is not unsafe: lookups
    /// through the handle then fail with [`ObjectError::WrongType`].
    pub fn from_id(id: ObjectId) -> Handle<T> {
        Handle { id, _type: PhantomData }
    }
    /// The untyped id.
    pub fn id(self) -> ObjectId {
        self.id
    }
}

impl<T: ?Sized> Clone for Handle<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T: ?Sized> Copy for Handle<T> {}
impl<T: ?Sized> PartialEq for Handle<T> {
    fn eq(&self, other: &Self) -> bool {
        self.id == other.id
    }
}
impl<T: ?Sized> Eq for Handle<T> {}
impl<T: ?Sized> fmt::Debug for Handle<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Handle({})", self.id)
    }
}
impl<T: ?Sized> From<Handle<T>> for ObjectId {
    fn from(h: Handle<T>) -> ObjectId {
        h.id
    }
}

/// Error of [`Object::initialize`]: a cross-attribute check failed or a dependency is missing.
#[derive(Clone, Debug, PartialEq)]
pub struct InitError {
    /// Registered type of the object.
    pub type_name: &'static str,
    /// The object.
    pub object: ObjectId,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for InitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot initialize {} {}: {}", self.type_name, self.object, self.reason)
    }
}

impl std::error::Error for InitError {}

/// Every simulation object. Implemented by each model (usually as an empty `impl`); its type
/// description comes from [`ObjectType`].
pub trait Object: Downcast {
    /// Called once, when the simulation starts (or at once for objects created while it runs), in
    /// creation order. Cross-attribute checks belong here, not in setters: setters run in
    /// declaration order and must not read other attributes.
    fn initialize(&mut self, me: ObjectId, sim: &mut Simulation) -> Result<(), InitError> {
        let _ = (me, sim);
        Ok(())
    }

    /// The registry record of the object's concrete type.
    ///
    /// # Panics
    /// If the type was never registered with [`register_type!`](crate::register_type). The store
    /// refuses to hold such objects, so this cannot happen for an object reached through a
    /// simulation.
    fn type_info(&self) -> &'static TypeInfo {
        let rust = self.as_any().type_id();
        crate::registry::registry()
            .by_rust_type(rust)
            .unwrap_or_else(|| panic!("type {rust:?} is not registered (register_type! missing)"))
    }
}

/// Typed views of an object. `&dyn Object` converts to `&dyn Any` without a call (trait
/// upcasting), so a downcast costs one virtual call (the type id) where `downcast_rs`'s
/// `as_any` made two; every typed access of a simulation goes through here.
impl dyn Object {
    /// Whether the object is a `T`.
    pub fn is<T: Object>(&self) -> bool {
        (self as &dyn Any).is::<T>()
    }
    /// The object as a `T`, if it is one.
    pub fn downcast_ref<T: Object>(&self) -> Option<&T> {
        (self as &dyn Any).downcast_ref::<T>()
    }
    /// The object as a mutable `T`, if it is one.
    pub fn downcast_mut<T: Object>(&mut self) -> Option<&mut T> {
        (self as &mut dyn Any).downcast_mut::<T>()
    }
}

/// A registered, concrete object type: its ns-3 name and its description (attributes, trace
/// sources, parent, interfaces). Register it with [`register_type!`](crate::register_type).
pub trait ObjectType: Object + Sized {
    /// The registered name, verbatim from ns-3 / IoD-Sim, e.g. `"ns3::Drone"`.
    const NAME: &'static str;
    /// Fills in the type description.
    fn describe(t: crate::registry::TypeBuilder<Self>) -> crate::registry::TypeBuilder<Self>;
}
