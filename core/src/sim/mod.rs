//! The simulation: clock, event queue, object store, defaults, random streams, config roots.
//!
//! A [`Simulation`] is a plain value. Nothing in it is global, so any number of simulations can
//! live in one process, one per thread or several on one thread, without interfering.

mod globals;
mod scheduler;

pub use globals::{global_infos, GlobalError, GlobalInfo, GlobalValues};
pub use scheduler::{Due, EventId, Scheduler, SchedulerKind};

use crate::attribute::{AttrInput, AttrKind, AttrValue, ObjectFactory, SetCtx};
use crate::object::{Defaults, Handle, InitError, Object, ObjectError, ObjectId, ObjectStore, ObjectType};
use crate::random_types::RngSource;
use crate::registry::{registry, AttributeInfo, Facet, FactoryError, Registry, TypeInfo};
use crate::time::Time;
use crate::trace::{SinkId, TracedCallback};
use std::fmt;

/// Context of events scheduled without one (ns-3's `0xffffffff`).
pub const NO_CONTEXT: u32 = u32::MAX;

/// What an event does when it runs.
pub enum Action {
    /// Any closure; it receives the whole simulation.
    Closure(Box<dyn FnOnce(&mut Simulation)>),
    /// A plain function called with a target object and a word of data: no allocation, the
    /// form for hot paths (timers, packet deliveries).
    Call {
        /// The function.
        f: fn(&mut Simulation, ObjectId, u64),
        /// Its target.
        target: ObjectId,
        /// Its argument.
        arg: u64,
    },
}

/// Scheduling an event in the past.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScheduleError {
    /// The current time.
    pub now: Time,
    /// The time asked for.
    pub requested: Time,
}

impl fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "cannot schedule an event at {} : the simulation is already at {}",
            self.requested, self.now
        )
    }
}

impl std::error::Error for ScheduleError {}

/// Why a typed attribute access failed.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum AttrError {
    /// The object cannot be reached.
    Object(ObjectError),
    /// The object's type has no attribute of that name.
    Unknown {
        /// Registered type.
        type_name: &'static str,
        /// Name asked for.
        attribute: String,
        /// The nearest attribute name.
        suggestion: Option<&'static str>,
        /// Every attribute the type has.
        available: Vec<&'static str>,
    },
    /// The attribute cannot be written after construction (or read).
    Access {
        /// Registered type.
        type_name: &'static str,
        /// The attribute.
        attribute: &'static str,
        /// "written", "read".
        what: &'static str,
    },
    /// The value does not fit the attribute.
    BadValue {
        /// Registered type.
        type_name: &'static str,
        /// The attribute.
        attribute: &'static str,
        /// Expected and given.
        error: crate::attribute::ValueError,
    },
    /// Creating an object the value names failed.
    Factory(FactoryError),
}

impl fmt::Display for AttrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AttrError::Object(e) => write!(f, "{e}"),
            AttrError::Unknown { type_name, attribute, suggestion, available } => write!(
                f,
                "{type_name} has no attribute {attribute:?}{} (it has: {})",
                crate::suggest::did_you_mean(*suggestion),
                available.join(", ")
            ),
            AttrError::Access { type_name, attribute, what } => {
                write!(f, "attribute {attribute} of {type_name} cannot be {what}")
            }
            AttrError::BadValue { type_name, attribute, error } => {
                write!(f, "attribute {attribute} of {type_name}: {error}")
            }
            AttrError::Factory(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for AttrError {}

impl From<ObjectError> for AttrError {
    fn from(e: ObjectError) -> Self {
        AttrError::Object(e)
    }
}
impl From<FactoryError> for AttrError {
    fn from(e: FactoryError) -> Self {
        AttrError::Factory(e)
    }
}

/// One discrete-event simulation. See the [crate docs](crate) for the ordering contract.
pub struct Simulation {
    now: Time,
    queue: Scheduler<Action>,
    stop_requested: bool,
    executed: u64,
    context: u32,
    destroy: Vec<Box<dyn FnOnce(&mut Simulation)>>,
    pub(crate) objects: ObjectStore,
    pub(crate) defaults: Defaults,
    pub(crate) rng: RngSource,
    globals: GlobalValues,
    pub(crate) roots: Vec<(String, Vec<ObjectId>)>,
    initialized: usize,
    /// Few entries, looked up per packet: a vector beats hashing `TypeId`s.
    extensions: Vec<(std::any::TypeId, Box<dyn std::any::Any>)>,
}

impl Default for Simulation {
    fn default() -> Self {
        Simulation::new()
    }
}

impl Simulation {
    /// An empty simulation at time zero with seed 1, run 1.
    pub fn new() -> Simulation {
        let reg = registry();
        Simulation {
            now: Time::ZERO,
            queue: Scheduler::default(),
            stop_requested: false,
            executed: 0,
            context: NO_CONTEXT,
            destroy: Vec::new(),
            objects: ObjectStore::default(),
            defaults: Defaults::default(),
            rng: RngSource::new(1, 1),
            globals: GlobalValues::new(reg),
            roots: Vec::new(),
            initialized: 0,
            extensions: Vec::new(),
        }
    }

    /// An empty simulation with the given seed and run number (ns-3's `RngSeed`, `RngRun`).
    pub fn with_seed(seed: u32, run: u64) -> Simulation {
        let mut sim = Simulation::new();
        sim.rng = RngSource::new(seed, run);
        sim.globals.set("RngSeed", AttrInput::Value(AttrValue::Uint(seed.into())), registry()).ok();
        sim.globals.set("RngRun", AttrInput::Value(AttrValue::Uint(run)), registry()).ok();
        sim
    }

    /// The type registry (the same for every simulation).
    pub fn registry(&self) -> &'static Registry {
        registry()
    }

    // ---- clock and events -------------------------------------------------------------------

    /// The current simulated time.
    pub fn now(&self) -> Time {
        self.now
    }

    /// The context (node id) of the event being run, [`NO_CONTEXT`] outside events.
    pub fn context(&self) -> u32 {
        self.context
    }

    /// Number of events executed so far.
    pub fn events_executed(&self) -> u64 {
        self.executed
    }

    /// Number of events waiting.
    pub fn events_pending(&self) -> usize {
        self.queue.len()
    }

    /// Runs `f` after `delay` (>= 0), in the current context.
    pub fn schedule(
        &mut self,
        delay: Time,
        f: impl FnOnce(&mut Simulation) + 'static,
    ) -> Result<EventId, ScheduleError> {
        self.schedule_with_context(self.context, delay, f)
    }

    /// Runs `f` after `delay` in the given context (ns-3 `ScheduleWithContext`).
    pub fn schedule_with_context(
        &mut self,
        context: u32,
        delay: Time,
        f: impl FnOnce(&mut Simulation) + 'static,
    ) -> Result<EventId, ScheduleError> {
        let at = self.checked_at(delay)?;
        Ok(self.queue.insert(at, context, Action::Closure(Box::new(f))))
    }

    /// Runs `f` at absolute time `at` (>= now).
    pub fn schedule_at(
        &mut self,
        at: Time,
        f: impl FnOnce(&mut Simulation) + 'static,
    ) -> Result<EventId, ScheduleError> {
        if at < self.now {
            return Err(ScheduleError { now: self.now, requested: at });
        }
        Ok(self.queue.insert(at, self.context, Action::Closure(Box::new(f))))
    }

    /// Runs `f` now, after every event already scheduled for now (ns-3 `ScheduleNow`).
    pub fn schedule_now(&mut self, f: impl FnOnce(&mut Simulation) + 'static) -> EventId {
        self.queue.insert(self.now, self.context, Action::Closure(Box::new(f)))
    }

    /// Calls `f(sim, target, arg)` after `delay`: the allocation-free form.
    pub fn schedule_call(
        &mut self,
        delay: Time,
        f: fn(&mut Simulation, ObjectId, u64),
        target: ObjectId,
        arg: u64,
    ) -> Result<EventId, ScheduleError> {
        let at = self.checked_at(delay)?;
        Ok(self.queue.insert(at, self.context, Action::Call { f, target, arg }))
    }

    /// [`Simulation::schedule_call`] in the given context.
    pub fn schedule_call_with_context(
        &mut self,
        context: u32,
        delay: Time,
        f: fn(&mut Simulation, ObjectId, u64),
        target: ObjectId,
        arg: u64,
    ) -> Result<EventId, ScheduleError> {
        let at = self.checked_at(delay)?;
        Ok(self.queue.insert(at, context, Action::Call { f, target, arg }))
    }

    /// Runs `f` when the simulation is destroyed ([`Simulation::destroy`]), in scheduling order.
    pub fn schedule_destroy(&mut self, f: impl FnOnce(&mut Simulation) + 'static) {
        self.destroy.push(Box::new(f));
    }

    fn checked_at(&self, delay: Time) -> Result<Time, ScheduleError> {
        let at = self.now.checked_add(delay).unwrap_or(Time::MAX);
        if delay.is_negative() {
            return Err(ScheduleError { now: self.now, requested: at });
        }
        Ok(at)
    }

    /// Cancels a pending event; false if it already ran or was cancelled. (ns-3's `Cancel` and
    /// `Remove` are the same operation here.)
    pub fn cancel(&mut self, id: EventId) -> bool {
        self.queue.cancel(id)
    }

    /// Whether the event is still waiting to run.
    pub fn is_pending(&self, id: EventId) -> bool {
        self.queue.is_pending(id)
    }

    /// Asks [`Simulation::run`] to return after the current event.
    pub fn stop(&mut self) {
        self.stop_requested = true;
    }

    /// Stops the run at absolute time `at`: events due at `at` that were scheduled before this
    /// call still run; later ones do not.
    pub fn stop_at(&mut self, at: Time) -> Result<EventId, ScheduleError> {
        self.schedule_at(at, Simulation::stop)
    }

    /// Initializes objects not yet initialized, then runs events in order until none is left or
    /// [`Simulation::stop`] is called. Can be called again to continue.
    pub fn run(&mut self) -> Result<(), InitError> {
        self.stop_requested = false;
        self.initialize_pending()?;
        while !self.stop_requested {
            let Some(due) = self.queue.pop() else { break };
            assert!(due.id.time() >= self.now, "time went backwards: {} < {}", due.id.time(), self.now);
            self.now = due.id.time();
            self.context = due.context;
            self.executed += 1;
            match due.action {
                Action::Closure(f) => f(self),
                Action::Call { f, target, arg } => f(self, target, arg),
            }
            if self.initialized < self.objects.capacity_used() {
                self.initialize_pending()?;
            }
        }
        self.context = NO_CONTEXT;
        Ok(())
    }

    /// Runs the destroy events, then drops everything.
    pub fn destroy(mut self) {
        for f in std::mem::take(&mut self.destroy) {
            f(&mut self);
        }
    }

    /// Calls `initialize` on every object created since the last call, in creation order.
    pub fn initialize_pending(&mut self) -> Result<(), InitError> {
        while self.initialized < self.objects.capacity_used() {
            let index = self.initialized;
            self.initialized += 1;
            if let Some(id) = self.objects.id_at(index) {
                let mut obj = match self.objects.take(id) {
                    Ok(o) => o,
                    Err(_) => continue,
                };
                let result = obj.initialize(id, self);
                self.objects.put_back(id, obj);
                result?;
            }
        }
        Ok(())
    }

    // ---- global values, random streams, defaults --------------------------------------------

    /// Sets a global value (`RngSeed`, `RngRun`, ...). Seed and run apply to streams assigned
    /// afterwards, as in ns-3.
    pub fn set_global<'a>(&mut self, name: &str, value: impl Into<AttrInput<'a>>) -> Result<(), GlobalError> {
        self.globals.set(name, value.into(), registry())?;
        if let Ok(AttrValue::Uint(seed)) = self.globals.get("RngSeed") {
            self.rng.seed = *seed as u32;
        }
        if let Ok(AttrValue::Uint(run)) = self.globals.get("RngRun") {
            self.rng.run = *run;
        }
        if let Ok(AttrValue::Enum(name)) = self.globals.get("SchedulerType") {
            self.queue.set_kind(SchedulerKind::from_name(name).expect("the global's names are the kinds'"));
        }
        Ok(())
    }

    /// The global values.
    pub fn globals(&self) -> &GlobalValues {
        &self.globals
    }

    /// The random-stream source of this simulation.
    pub fn rng(&mut self) -> &mut RngSource {
        &mut self.rng
    }

    /// A random variable from a recipe (`"ns3::ExponentialRandomVariable[Mean=2]"`, or its JSON
    /// form), bound to its own stream of this simulation (ns-3's
    /// `CreateObject<ExponentialRandomVariable>()` with attributes).
    pub fn random_variable<'a>(
        &mut self,
        recipe: impl Into<AttrInput<'a>>,
    ) -> Result<crate::random::RandomVariable, crate::attribute::ValueError> {
        let kind = AttrKind::Random;
        let AttrValue::Random(f) = kind.accept(recipe.into(), registry())? else {
            unreachable!("the random kind accepts only random recipes")
        };
        self.set_ctx()
            .bind_random(&f)
            .map_err(|e| crate::attribute::ValueError { expected: kind.expected(), got: e.to_string() })
    }

    /// The defaults layer.
    pub fn defaults(&self) -> &Defaults {
        &self.defaults
    }

    pub(crate) fn set_ctx(&mut self) -> SetCtx<'_> {
        SetCtx { registry: registry(), rng: &mut self.rng, defaults: &self.defaults, now: self.now }
    }

    // ---- objects ----------------------------------------------------------------------------

    /// The object store (read-only view).
    pub fn objects(&self) -> &ObjectStore {
        &self.objects
    }

    /// Creates a `T` with every attribute at its initial value (type default, overridden by the
    /// defaults layer).
    pub fn create<T: ObjectType>(&mut self) -> Result<Handle<T>, FactoryError> {
        self.create_with::<T>(&[])
    }

    /// Creates a `T` with the given attribute values (any input form).
    pub fn create_with<T: ObjectType>(
        &mut self,
        attrs: &[(&str, AttrInput<'_>)],
    ) -> Result<Handle<T>, FactoryError> {
        self.create_by_name(T::NAME, attrs).map(Handle::from_id)
    }

    /// Creates an object of the type registered under `name` (or an alias).
    pub fn create_by_name(
        &mut self,
        name: &str,
        attrs: &[(&str, AttrInput<'_>)],
    ) -> Result<ObjectId, FactoryError> {
        let reg = registry();
        let t = reg.get(name).map_err(FactoryError::UnknownType)?;
        let mut values = Vec::with_capacity(attrs.len());
        for (k, input) in attrs {
            let attr = reg.settable_attribute(t, k)?;
            let v = attr.kind.accept(input.clone(), reg).map_err(|error| FactoryError::BadValue {
                type_name: t.name,
                attribute: attr.name,
                error,
            })?;
            values.push((attr.name, v));
        }
        self.create_from_factory(&ObjectFactory { type_name: t.name, values })
    }

    /// Creates the object a factory describes. Pointer attributes whose initial value is itself
    /// a factory get a newly created object (created first, so it has the smaller id).
    pub fn create_from_factory(&mut self, factory: &ObjectFactory) -> Result<ObjectId, FactoryError> {
        let reg = registry();
        let t = reg.get(factory.type_name).map_err(FactoryError::UnknownType)?;
        let mut factory = factory.clone();
        for attr in
            reg.all_attributes(t).filter(|a| a.flags.construct && matches!(a.kind, AttrKind::Pointer(_)))
        {
            if let AttrValue::Factory(inner) =
                crate::object::initial_value(reg, &self.defaults, t, attr, &factory.values)
            {
                let child = self.create_from_factory(&inner)?;
                factory.values.push((attr.name, AttrValue::Pointer(Some(child))));
            }
        }
        let object = crate::object::construct(reg, &factory, &mut self.set_ctx())?;
        Ok(self.objects.insert(object, t))
    }

    /// Takes ownership of an object built in Rust, without applying attribute values.
    ///
    /// # Errors
    /// [`FactoryError::UnknownType`] if `T` was never registered.
    pub fn insert<T: Object>(&mut self, object: T) -> Result<Handle<T>, FactoryError> {
        let info = registry().by_rust_type(std::any::TypeId::of::<T>()).ok_or_else(|| {
            FactoryError::UnknownType(crate::registry::UnknownType {
                name: std::any::type_name::<T>().to_owned(),
                suggestion: None,
            })
        })?;
        Ok(Handle::from_id(self.objects.insert(Box::new(object), info)))
    }

    /// Removes an object.
    pub fn remove(&mut self, id: impl Into<ObjectId>) -> Result<(), ObjectError> {
        self.objects.remove(id.into())
    }

    /// Shared access to an object of concrete type `T`.
    pub fn get<T: Object>(&self, h: impl Into<ObjectId>) -> Result<&T, ObjectError> {
        let id = h.into();
        let o = self.objects.get(id)?;
        o.downcast_ref::<T>().ok_or_else(|| self.wrong_type::<T>(id))
    }

    /// Exclusive access to an object of concrete type `T`.
    pub fn get_mut<T: Object>(&mut self, h: impl Into<ObjectId>) -> Result<&mut T, ObjectError> {
        let id = h.into();
        let err = self.wrong_type::<T>(id);
        self.objects.get_mut(id)?.downcast_mut::<T>().ok_or(err)
    }

    /// Shared access to an object through an interface (or concrete type) `F`.
    /// A concrete parent embedded in the object (a `Drone`'s `Node`) is reached too.
    pub fn get_as<F: ?Sized + Facet>(&self, id: ObjectId) -> Result<&F, ObjectError> {
        let reg = registry();
        let t = self.objects.type_info(id)?;
        let o = self.objects.get(id)?;
        F::view_in(o, t, reg).ok_or_else(|| self.wrong_type::<F>(id))
    }

    /// Exclusive access through an interface or embedded parent `F`.
    pub fn get_as_mut<F: ?Sized + Facet>(&mut self, id: ObjectId) -> Result<&mut F, ObjectError> {
        let reg = registry();
        let t = self.objects.type_info(id)?;
        let found = t.name;
        let o = self.objects.get_mut(id)?;
        F::view_mut_in(o, t, reg).ok_or(ObjectError::WrongType {
            id,
            expected: std::any::type_name::<F>(),
            found,
        })
    }

    /// Lends the object out and calls `f` with it and the rest of the simulation; see the
    /// [`object`](crate::object) module for why. A nested `with` on the same object returns
    /// [`ObjectError::Busy`].
    pub fn with<T: Object, R>(
        &mut self,
        h: impl Into<ObjectId>,
        f: impl FnOnce(&mut T, &mut Simulation) -> R,
    ) -> Result<R, ObjectError> {
        let id = h.into();
        let mut obj = self.objects.take(id)?;
        let Some(t) = obj.downcast_mut::<T>() else {
            self.objects.put_back(id, obj);
            return Err(self.wrong_type::<T>(id));
        };
        let r = f(t, self);
        self.objects.put_back(id, obj);
        Ok(r)
    }

    /// [`Simulation::with`] through an interface `F` (e.g. `dyn MobilityModel`).
    pub fn with_as<F: ?Sized + Facet, R>(
        &mut self,
        id: ObjectId,
        f: impl FnOnce(&mut F, &mut Simulation) -> R,
    ) -> Result<R, ObjectError> {
        let reg = registry();
        let t = self.objects.type_info(id)?;
        let mut obj = self.objects.take(id)?;
        let Some(view) = F::view_mut_in(obj.as_mut(), t, reg) else {
            self.objects.put_back(id, obj);
            return Err(self.wrong_type::<F>(id));
        };
        let r = f(view, self);
        self.objects.put_back(id, obj);
        Ok(r)
    }

    fn wrong_type<T: ?Sized>(&self, id: ObjectId) -> ObjectError {
        match self.objects.type_info(id) {
            Ok(info) => ObjectError::WrongType { id, expected: std::any::type_name::<T>(), found: info.name },
            Err(e) => e,
        }
    }

    /// The registry record of an object's concrete type.
    pub fn type_of(&self, id: ObjectId) -> Result<&'static TypeInfo, ObjectError> {
        self.objects.type_info(id)
    }

    // ---- aggregation ------------------------------------------------------------------------

    /// Aggregates two objects (ns-3 `AggregateObject`).
    pub fn aggregate(
        &mut self,
        a: impl Into<ObjectId>,
        b: impl Into<ObjectId>,
    ) -> Result<(), crate::object::AggregateError> {
        self.objects.aggregate(a.into(), b.into())
    }

    /// The member of `id`'s aggregate (itself included) that is or implements `F` (ns-3
    /// `GetObject<F>`).
    pub fn find_aggregate<F: ?Sized + Facet>(&self, id: impl Into<ObjectId>) -> Option<ObjectId> {
        // By Rust type, not by name: this runs per packet and per energy update.
        let base = registry().by_rust_type(std::any::TypeId::of::<F>())?;
        self.find_aggregate_deriving(id.into(), base)
    }

    /// The member of `id`'s aggregate whose type is or derives from the registered `type_name`.
    pub fn find_aggregate_by_name(&self, id: ObjectId, type_name: &str) -> Option<ObjectId> {
        // Resolved once, then compared by record.
        let base = registry().get(type_name).ok()?;
        self.find_aggregate_deriving(id, base)
    }

    fn find_aggregate_deriving(&self, id: ObjectId, base: &TypeInfo) -> Option<ObjectId> {
        let reg = registry();
        self.objects
            .find_member(id, |m| self.objects.type_info(m).is_ok_and(|t| reg.derives_from(t, base)))
            .ok()?
    }

    // ---- attributes and traces on one object ------------------------------------------------

    /// Reads an attribute by name.
    pub fn attribute(&self, id: ObjectId, name: &str) -> Result<AttrValue, AttrError> {
        let reg = registry();
        let t = self.objects.type_info(id)?;
        let attr = self.lookup_attribute(t, name)?;
        if !attr.flags.read {
            return Err(AttrError::Access { type_name: t.name, attribute: attr.name, what: "read" });
        }
        let o = self.objects.get(id)?;
        reg.get_attribute(o, t, attr, self.now).ok_or(AttrError::Access {
            type_name: t.name,
            attribute: attr.name,
            what: "read",
        })
    }

    /// Writes an attribute by name from any input form (typed, ns-3 string, JSON).
    pub fn set_attribute<'a>(
        &mut self,
        id: ObjectId,
        name: &str,
        value: impl Into<AttrInput<'a>>,
    ) -> Result<(), AttrError> {
        let t = self.objects.type_info(id)?;
        let attr = self.lookup_attribute(t, name)?;
        let value = self.accept_for_set(t, attr, value.into())?;
        self.write_attribute(id, t, attr, value)
    }

    pub(crate) fn lookup_attribute(
        &self,
        t: &'static TypeInfo,
        name: &str,
    ) -> Result<&'static AttributeInfo, AttrError> {
        let reg = registry();
        reg.find_attribute(t, name).ok_or_else(|| {
            let available = reg.attribute_names(t);
            AttrError::Unknown {
                type_name: t.name,
                attribute: name.to_owned(),
                suggestion: crate::suggest::nearest(name, available.iter().copied()),
                available,
            }
        })
    }

    /// Checks writability and converts the input; creates the pointed-to object of a pointer
    /// attribute given as a factory.
    pub(crate) fn accept_for_set(
        &mut self,
        t: &'static TypeInfo,
        attr: &'static AttributeInfo,
        input: AttrInput<'_>,
    ) -> Result<AttrValue, AttrError> {
        if !attr.flags.write {
            return Err(AttrError::Access {
                type_name: t.name,
                attribute: attr.name,
                what: "written after construction",
            });
        }
        let value = attr.kind.accept(input, registry()).map_err(|error| AttrError::BadValue {
            type_name: t.name,
            attribute: attr.name,
            error,
        })?;
        Ok(value)
    }

    pub(crate) fn write_attribute(
        &mut self,
        id: ObjectId,
        t: &'static TypeInfo,
        attr: &'static AttributeInfo,
        value: AttrValue,
    ) -> Result<(), AttrError> {
        let value = match (value, &attr.kind) {
            (AttrValue::Factory(f), AttrKind::Pointer(_)) => {
                AttrValue::Pointer(Some(self.create_from_factory(&f)?))
            }
            (v, _) => v,
        };
        let reg = registry();
        let mut obj = self.objects.take(id)?;
        let result = reg.set_attribute(obj.as_mut(), t, attr, value, &mut self.set_ctx());
        self.objects.put_back(id, obj);
        result.map_err(|reason| AttrError::BadValue {
            type_name: t.name,
            attribute: attr.name,
            error: crate::attribute::ValueError { expected: attr.kind.expected(), got: reason.into() },
        })
    }

    /// Connects a typed sink to a trace source of an object, by field accessor (the typed path).
    pub fn connect_trace<T: Object, A: 'static>(
        &mut self,
        h: impl Into<ObjectId>,
        source: fn(&mut T) -> &mut TracedCallback<A>,
        sink: impl FnMut(Time, &A) + 'static,
    ) -> Result<SinkId, ObjectError> {
        let t = self.get_mut::<T>(h)?;
        Ok(source(t).connect(sink))
    }

    // ---- per-simulation state of model modules ----------------------------------------------

    /// The simulation's instance of `T`, created with `Default` on first use: where a model
    /// module keeps state that belongs to the whole simulation (a packet uid counter, a routing
    /// table) without any process-wide global.
    pub fn extension_mut<T: Default + 'static>(&mut self) -> &mut T {
        let key = std::any::TypeId::of::<T>();
        let index = match self.extensions.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                self.extensions.push((key, Box::new(T::default())));
                self.extensions.len() - 1
            }
        };
        self.extensions[index].1.downcast_mut::<T>().expect("extensions are keyed by type")
    }

    /// The simulation's instance of `T`, if it was ever created.
    pub fn extension<T: 'static>(&self) -> Option<&T> {
        let key = std::any::TypeId::of::<T>();
        self.extensions.iter().find(|(k, _)| *k == key).and_then(|(_, b)| b.downcast_ref::<T>())
    }

    // ---- config roots -----------------------------------------------------------------------

    /// Appends an object to a named root list (`NodeList`, `DroneList`, ...), creating the root
    /// on first use. Roots are matched in the order they were first used.
    pub fn push_root(&mut self, root: &str, id: impl Into<ObjectId>) {
        let id = id.into();
        match self.roots.iter_mut().find(|(n, _)| n == root) {
            Some((_, list)) => list.push(id),
            None => self.roots.push((root.to_owned(), vec![id])),
        }
    }

    /// Declares a root list that may stay empty.
    pub fn declare_root(&mut self, root: &str) {
        if !self.roots.iter().any(|(n, _)| n == root) {
            self.roots.push((root.to_owned(), Vec::new()));
        }
    }

    /// The objects of a root list.
    pub fn root(&self, root: &str) -> &[ObjectId] {
        self.roots.iter().find(|(n, _)| n == root).map(|(_, l)| l.as_slice()).unwrap_or(&[])
    }

    /// Names of every root list.
    pub fn root_names(&self) -> impl Iterator<Item = &str> {
        self.roots.iter().map(|(n, _)| n.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;
    use std::rc::Rc;

    #[test]
    fn events_run_in_time_then_fifo_order() {
        let mut sim = Simulation::new();
        let log = Rc::new(RefCell::new(Vec::new()));
        for (i, t) in [3, 1, 2, 1, 3].into_iter().enumerate() {
            let log = log.clone();
            sim.schedule(Time::from_secs(t), move |s| {
                log.borrow_mut().push((s.now().as_nanos() / 1_000_000_000, i))
            })
            .unwrap();
        }
        sim.run().unwrap();
        assert_eq!(*log.borrow(), [(1, 1), (1, 3), (2, 2), (3, 0), (3, 4)]);
        assert_eq!(sim.events_executed(), 5);
    }

    #[test]
    fn past_and_negative_delays_are_errors() {
        let mut sim = Simulation::new();
        sim.schedule(Time::from_secs(5), |s| {
            let e = s.schedule_at(Time::from_secs(1), |_| {}).unwrap_err();
            assert_eq!(e.now, Time::from_secs(5));
            assert!(s.schedule(Time::from_nanos(-1), |_| {}).is_err());
        })
        .unwrap();
        sim.run().unwrap();
    }

    #[test]
    fn stop_at_and_continue() {
        let mut sim = Simulation::new();
        let count = Rc::new(RefCell::new(0));
        for t in 1..=10 {
            let c = count.clone();
            sim.schedule(Time::from_secs(t), move |_| *c.borrow_mut() += 1).unwrap();
        }
        sim.stop_at(Time::from_secs(5)).unwrap();
        sim.run().unwrap();
        assert_eq!(*count.borrow(), 5);
        assert_eq!(sim.now(), Time::from_secs(5));
        sim.run().unwrap();
        assert_eq!(*count.borrow(), 10);
    }

    #[test]
    fn extensions_are_per_simulation() {
        #[derive(Default)]
        struct Counter(u64);
        let mut a = Simulation::new();
        let b = Simulation::new();
        a.extension_mut::<Counter>().0 += 2;
        assert_eq!(a.extension::<Counter>().map(|c| c.0), Some(2));
        assert!(b.extension::<Counter>().is_none());
    }

    #[test]
    fn cancel_and_destroy() {
        let mut sim = Simulation::new();
        let hit = Rc::new(RefCell::new(Vec::new()));
        let h = hit.clone();
        let id = sim.schedule(Time::from_secs(1), move |_| h.borrow_mut().push("cancelled")).unwrap();
        assert!(sim.is_pending(id));
        assert!(sim.cancel(id));
        assert!(!sim.cancel(id));
        let h = hit.clone();
        sim.schedule_destroy(move |_| h.borrow_mut().push("destroy"));
        sim.run().unwrap();
        assert_eq!(sim.events_executed(), 0);
        sim.destroy();
        assert_eq!(*hit.borrow(), ["destroy"]);
    }

    fn tick(sim: &mut Simulation, _target: ObjectId, arg: u64) {
        if arg > 0 {
            sim.schedule_call(Time::from_nanos(1), tick, _target, arg - 1).unwrap();
        }
    }

    #[test]
    fn allocation_free_calls_chain() {
        let mut sim = Simulation::new();
        let target = ObjectId::NONE;
        sim.schedule_call(Time::ZERO, tick, target, 9).unwrap();
        sim.run().unwrap();
        assert_eq!(sim.events_executed(), 10);
        assert_eq!(sim.now(), Time::from_nanos(9));
    }
}
