//! # iodsim-core: the simulation kernel and the ns-3-style object system
//!
//! Everything iodsim models (drones, peripherals, batteries, mobility, Wi-Fi, LTE, applications)
//! is a registered *type* with named *attributes* and *trace sources*, created by name, configured
//! by ns-3 style *config paths*, and driven by one discrete-event *simulation*.
//!
//! ## Layers
//! - [`time`], [`data_rate`]: value types with the ns-3 string forms (`"100ms"`, `"2Mbps"`).
//! - [`registry`]: [`TypeInfo`] records (ns-3 `TypeId`), registered at link time with
//!   [`register_type!`] and built once into a read-only table. It is the only process-wide state.
//! - [`attribute`]: value kinds, checkers, and the one validation path for typed Rust values,
//!   ns-3 strings and JSON.
//! - [`object`]: the [`Object`] trait, [`ObjectId`] handles and the [`ObjectStore`] arena that owns
//!   every object of a simulation; aggregation.
//! - [`trace`]: [`TracedCallback`] and [`TracedValue`].
//! - [`sim`]: [`Simulation`]: clock, event queue, objects, defaults layer, random streams, roots.
//! - [`config`]: path grammar (`/NodeList/*/$ns3::Drone/Mass`) and the `Config` API.
//! - [`random`], [`random_types`]: MRG32k3a streams and the ns-3 random variables.
//! - [`log`]: log components on top of `tracing`; [`introspect`]: listings of every type.
//! - [`text`]: numbers as text, as Rust's formatter writes them, faster (results files).
//!
//! ## Ordering contract
//! 1. Events run in non-decreasing simulated time.
//! 2. Events due at the same time run in the order they were scheduled (FIFO), whatever their
//!    context; an event scheduled "now" runs after every event already due now.
//! 3. A cancelled event never runs; cancelling twice, or after it ran, is a no-op returning false.
//! 4. Scheduling in the past (a negative delay, or an absolute time before now) is an error.
//! 5. Objects are initialized in creation order when [`Simulation::run`] starts; objects created
//!    while it runs are initialized right after the event that created them.
//! 6. Config path matches are returned in a fixed order: roots in registration order, list
//!    elements in index order, aggregate members in aggregation order.
//!
//! ## Ownership
//! A simulation owns its objects in an arena; objects refer to each other by [`ObjectId`]. A
//! method runs on an object *lent out* of the arena with `&mut Simulation` at hand
//! ([`Simulation::with`]); a re-entrant call into the same object gets [`ObjectError::Busy`],
//! never a panic or aliased state. See `docs/architecture.md`.
//!
//! ## Example
//! ```
//! use iodsim_core::{Simulation, Time};
//! use std::{cell::Cell, rc::Rc};
//!
//! let mut sim = Simulation::new();
//! let fired = Rc::new(Cell::new(Time::ZERO));
//! let seen = fired.clone();
//! sim.schedule(Time::parse("1.5s").unwrap(), move |s| seen.set(s.now())).unwrap();
//! sim.run().unwrap();
//! assert_eq!(fired.get(), Time::from_millis(1500));
//! ```

//! ## Defining, creating and configuring a model
//! ```
//! use iodsim_core::attribute::{AttrKind, Unit};
//! use iodsim_core::{register_type, Object, ObjectType, Simulation, Time, TracedCallback, TypeBuilder};
//!
//! #[derive(Default)]
//! struct Beacon {
//!     interval: Time,
//!     power_dbm: f64,
//!     sent: TracedCallback<(u32,)>,
//! }
//! impl Object for Beacon {}
//! impl ObjectType for Beacon {
//!     const NAME: &'static str = "example::Beacon";
//!     fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
//!         t.help("Sends a beacon periodically.")
//!             .group("Example")
//!             .attr_text("Interval", "Time between beacons.", AttrKind::time().min(0.0), "100ms",
//!                 |b| b.interval, |b, v| b.interval = v)
//!             .attr("TxPower", "Transmit power.", AttrKind::double(Unit::Dbm), 16.0206,
//!                 |b| b.power_dbm, |b, v| b.power_dbm = v)
//!             .trace("Sent", "A beacon was sent: (sequence number,).", |b| &mut b.sent)
//!     }
//! }
//! register_type!(Beacon);
//!
//! let mut sim = Simulation::new();
//! sim.set_default("example::Beacon::TxPower", "20").unwrap();     // like staticNs3Config
//! let beacon = sim.create_by_name("example::Beacon", &[("Interval", "1s".into())]).unwrap();
//! sim.push_root("BeaconList", beacon);
//! sim.config().set("/BeaconList/0/Interval", "250ms").unwrap();
//! let b = sim.get::<Beacon>(beacon).unwrap();
//! assert_eq!((b.interval, b.power_dbm), (Time::from_millis(250), 20.0));
//!
//! let err = sim.config().set("/BeaconList/0/TxPowr", 1.0).unwrap_err().to_string();
//! assert!(err.contains("did you mean \"TxPower\""));
//! ```

#![warn(missing_docs)]

pub mod attribute;
pub mod config;
pub mod data_rate;
pub mod hash;
pub mod introspect;
pub mod log;
pub mod object;
pub mod random;
pub mod random_types;
pub mod registry;
pub mod sim;
pub mod suggest;
pub mod text;
pub mod time;
pub mod trace;

#[cfg(test)]
mod testing;
#[cfg(test)]
mod tests;

pub use attribute::{AttrInput, AttrKind, AttrValue, Unit};
pub use config::{Config, ConfigError, ConfigPath};
pub use data_rate::DataRate;
pub use object::{Handle, InitError, Object, ObjectError, ObjectId, ObjectStore, ObjectType};
pub use registry::{registry, Facet, Registry, TypeBuilder, TypeInfo};
pub use sim::{AttrError, EventId, ScheduleError, SchedulerKind, Simulation};
pub use time::Time;
pub use trace::{TracedCallback, TracedValue};

#[doc(hidden)]
pub use inventory;
