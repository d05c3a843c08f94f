//! Radio propagation: how much power a receiver gets, and how late.
//!
//! Two interfaces, registered as ns-3's abstract bases:
//! - [`PropagationLossModel`] (`ns3::PropagationLossModel`): received power in dBm from the
//!   transmit power in dBm and the two nodes' mobility models, at the current simulated time.
//!   A model may point to a `Next` model, applied to its result (ns-3's chaining, e.g. a
//!   log-distance path loss followed by Nakagami fading); [`calc_rx_power`] runs the whole chain.
//! - [`PropagationDelayModel`] (`ns3::PropagationDelayModel`): the propagation delay
//!   ([`propagation_delay`]).
//!
//! Loss models, with the ns-3 names, attributes, defaults and formulas (spec §5.1–§5.5):
//! - distance only: [`FriisPropagationLossModel`], [`LogDistancePropagationLossModel`],
//!   [`ThreeLogDistancePropagationLossModel`], [`RangePropagationLossModel`],
//!   [`FixedRssLossModel`], [`NakagamiPropagationLossModel`] (random fading);
//! - distance and antenna heights: [`OkumuraHataPropagationLossModel`],
//!   [`Cost231PropagationLossModel`], [`ItuR1411LosPropagationLossModel`],
//!   [`ItuR1411NlosOverRooftopPropagationLossModel`], [`Kun2600MhzPropagationLossModel`];
//! - buildings-aware (they look the nodes up in the `BuildingList` of [`crate::world`]):
//!   [`ItuR1238PropagationLossModel`] (both nodes in one building),
//!   [`OhBuildingsPropagationLossModel`], [`HybridBuildingsPropagationLossModel`] (the choice
//!   among the others by distance, frequency, indoor/outdoor and building, plus wall losses and
//!   log-normal shadowing drawn once per ordered pair of nodes).
//!
//! Delay models: [`ConstantSpeedPropagationDelayModel`], [`RandomPropagationDelayModel`].
//!
//! Models live in the simulation like every object; a channel keeps the id of its loss model
//! and calls [`calc_rx_power`], which lends each model of the chain out of the store in turn
//! (a chain that loops back on itself is an error, not a hang). Evaluation never panics: a node
//! that is not a mobility model, a height a model cannot work with (ns-3's debug assertions) or
//! inconsistent attribute values give a [`PropagationError`].
//!
//! Random models draw from random-variable attributes, each bound to its own stream of the
//! simulation when the model is created (creation order, or the recipe's `Stream`), so results
//! are fixed by seed and run.
//!
//! ```
//! use iodsim_core::{attribute::Vector, Simulation};
//! use iodsim_models::mobility::MobilityModel;
//! use iodsim_models::propagation::calc_rx_power;
//!
//! fn node(sim: &mut Simulation, x: f64) -> iodsim_core::ObjectId {
//!     let id = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
//!     let now = sim.now();
//!     sim.get_as_mut::<dyn MobilityModel>(id).unwrap().set_position(now, Vector::new(x, 0.0, 1.5));
//!     id
//! }
//!
//! let mut sim = Simulation::new();
//! let (a, b) = (node(&mut sim, 0.0), node(&mut sim, 100.0));
//! let friis = sim.create_by_name("ns3::FriisPropagationLossModel", &[("Frequency", 2.4e9.into())]).unwrap();
//! let rx = calc_rx_power(&mut sim, friis, 20.0, a, b).unwrap();
//! assert!((rx - (20.0 - 80.05)).abs() < 0.01); // spec §5.1: 80.05 dB at 100 m, 2.4 GHz
//! ```

mod buildings;
mod cost231;
mod delay;
mod fixed_rss;
mod friis;
mod hybrid_buildings;
mod itu_r_1238;
mod itu_r_1411_los;
mod itu_r_1411_nlos;
mod kun_2600_mhz;
mod log_distance;
mod nakagami;
mod oh_buildings;
mod okumura_hata;
mod range;
mod three_log_distance;

#[cfg(test)]
mod tests;

pub use buildings::{height_gain_db, BuildingsLoss, BuildingsPropagationLossModel};
pub use cost231::{Cost231PropagationLossModel, COST231_SHADOWING_DB};
pub use delay::{ConstantSpeedPropagationDelayModel, RandomPropagationDelayModel};
pub use fixed_rss::FixedRssLossModel;
pub use friis::FriisPropagationLossModel;
pub use hybrid_buildings::{
    HybridBuildingsPropagationLossModel, HYBRID_LONG_RANGE_M, OKUMURA_HATA_MAX_FREQUENCY_HZ,
};
pub use itu_r_1238::ItuR1238PropagationLossModel;
pub use itu_r_1411_los::ItuR1411LosPropagationLossModel;
pub use itu_r_1411_nlos::ItuR1411NlosOverRooftopPropagationLossModel;
pub use kun_2600_mhz::{kun_2600_mhz_loss_db, Kun2600MhzPropagationLossModel};
pub use log_distance::LogDistancePropagationLossModel;
pub use nakagami::NakagamiPropagationLossModel;
pub use oh_buildings::OhBuildingsPropagationLossModel;
pub use okumura_hata::OkumuraHataPropagationLossModel;
pub use range::{RangePropagationLossModel, OUT_OF_RANGE_DBM};
pub use three_log_distance::ThreeLogDistancePropagationLossModel;

use crate::mobility::MobilityModel;
use crate::world::{locate, Building, Location, WorldError};
use iodsim_core::attribute::Vector;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{attr_enum, register_interface, Object, ObjectError, ObjectId, Simulation, Time};
use std::fmt;

/// Speed of light in vacuum (m/s), as ns-3 uses it everywhere.
pub const SPEED_OF_LIGHT: f64 = 299_792_458.0;

/// Propagation environment of the Okumura–Hata and ITU-R P.1411 models (ns-3 `EnvironmentType`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Environment {
    /// Dense city.
    #[default]
    Urban,
    /// Suburbs.
    SubUrban,
    /// Open, rural areas.
    OpenAreas,
}
attr_enum!(Environment { Urban => "Urban", SubUrban => "SubUrban", OpenAreas => "OpenAreas" });

/// City size of the Okumura–Hata and ITU-R P.1411 models (ns-3 `CitySize`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CitySize {
    /// Small city.
    Small,
    /// Medium city.
    Medium,
    /// Large city.
    #[default]
    Large,
}
attr_enum!(CitySize { Small => "Small", Medium => "Medium", Large => "Large" });

/// Why a propagation model could not be evaluated.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum PropagationError {
    /// An end of the link is not a mobility model (or is gone, or busy).
    Mobility {
        /// The id given as an end of the link.
        node: ObjectId,
        /// What the store said.
        error: ObjectError,
    },
    /// A model of the chain could not be reached (gone, busy, or not a model of this kind).
    Model {
        /// The model id.
        model: ObjectId,
        /// What the store said.
        error: ObjectError,
    },
    /// Following `Next` from the first model comes back to a model already applied.
    Cycle {
        /// The models in the order they were applied, then the repeated one.
        chain: Vec<ObjectId>,
    },
    /// The buildings overlap at a node's position.
    World(WorldError),
    /// A node's height is outside what the model works with (ns-3 asserts these).
    Height {
        /// Registered name of the model.
        model: &'static str,
        /// The node (mobility model id).
        node: ObjectId,
        /// Its height (m).
        z: f64,
        /// What the model needs, e.g. "z > 0".
        needs: &'static str,
    },
    /// The nodes are not where the model works (e.g. ITU-R P.1238 needs both in one building).
    Placement {
        /// Registered name of the model.
        model: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The model's attributes are inconsistent with each other or out of range.
    Invalid {
        /// Registered name of the model.
        model: &'static str,
        /// What is wrong.
        reason: String,
    },
}

impl fmt::Display for PropagationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PropagationError::Mobility { node, error } => {
                write!(f, "end of link {node} is not a usable mobility model: {error}")
            }
            PropagationError::Model { model, error } => {
                write!(f, "propagation model {model} cannot be used: {error}")
            }
            PropagationError::Cycle { chain } => {
                let ids: Vec<String> = chain.iter().map(|id| id.to_string()).collect();
                write!(f, "the chain of loss models loops through Next: {}", ids.join(" -> "))
            }
            PropagationError::World(e) => write!(f, "{e}"),
            PropagationError::Height { model, node, z, needs } => {
                write!(f, "{model} needs node heights with {needs}; node {node} is at z = {z} m")
            }
            PropagationError::Placement { model, reason } | PropagationError::Invalid { model, reason } => {
                write!(f, "{model}: {reason}")
            }
        }
    }
}

impl std::error::Error for PropagationError {}

impl From<WorldError> for PropagationError {
    fn from(e: WorldError) -> Self {
        PropagationError::World(e)
    }
}

/// One link at one instant: the transmitter `a` and receiver `b` (mobility model ids), their
/// positions at the current simulated time, and read access to the world (buildings).
pub struct Link<'a> {
    sim: &'a Simulation,
    a: ObjectId,
    b: ObjectId,
    position_a: Vector,
    position_b: Vector,
}

impl<'a> Link<'a> {
    /// The link from `a` to `b` (mobility models) at `sim.now()`.
    pub fn new(sim: &'a Simulation, a: ObjectId, b: ObjectId) -> Result<Link<'a>, PropagationError> {
        let (position_a, position_b) = positions(sim, a, b)?;
        Ok(Link { sim, a, b, position_a, position_b })
    }

    /// The link from `a` to `b` whose positions now the caller has looked up already
    /// ([`position_of`]): a channel reaching many receivers asks the sender's once.
    pub fn with_positions(sim: &'a Simulation, a: ObjectId, b: ObjectId, at: (Vector, Vector)) -> Link<'a> {
        Link { sim, a, b, position_a: at.0, position_b: at.1 }
    }

    /// The transmitter's mobility model.
    pub fn a(&self) -> ObjectId {
        self.a
    }
    /// The receiver's mobility model.
    pub fn b(&self) -> ObjectId {
        self.b
    }
    /// The transmitter's position (m).
    pub fn position_a(&self) -> Vector {
        self.position_a
    }
    /// The receiver's position (m).
    pub fn position_b(&self) -> Vector {
        self.position_b
    }
    /// 3-D distance between the nodes (m), ns-3's `GetDistanceFrom`.
    pub fn distance(&self) -> f64 {
        (self.position_a - self.position_b).norm()
    }
    /// The simulation (its time and objects, such as the buildings).
    pub fn sim(&self) -> &'a Simulation {
        self.sim
    }
    /// Where the transmitter is: in which building, floor and room, or outdoor.
    pub fn location_a(&self) -> Result<Location, PropagationError> {
        Ok(locate(self.sim, &self.position_a)?)
    }
    /// Where the receiver is.
    pub fn location_b(&self) -> Result<Location, PropagationError> {
        Ok(locate(self.sim, &self.position_b)?)
    }
    /// A building of the `BuildingList` by object id (as found in a [`Location`]).
    pub(crate) fn building(&self, id: ObjectId) -> &'a Building {
        self.sim.get::<Building>(id).expect("a located building is in the store")
    }
}

fn positions(sim: &Simulation, a: ObjectId, b: ObjectId) -> Result<(Vector, Vector), PropagationError> {
    Ok((position_of(sim, a)?, position_of(sim, b)?))
}

/// The position now of the node whose mobility model is `node`.
pub fn position_of(sim: &Simulation, node: ObjectId) -> Result<Vector, PropagationError> {
    sim.get_as::<dyn MobilityModel>(node)
        .map(|m| m.position(sim.now()))
        .map_err(|error| PropagationError::Mobility { node, error })
}

/// Received power from transmit power and the two nodes (ns-3 `ns3::PropagationLossModel`).
///
/// Implementors give their own step ([`PropagationLossModel::do_calc_rx_power`], ns-3's
/// `DoCalcRxPower`); [`calc_rx_power`] applies a model then its `Next` models.
pub trait PropagationLossModel: Object {
    /// Received power (dBm) from this model alone, for `tx_power_dbm` sent from `link.a()` to
    /// `link.b()` now. Random models draw from their streams.
    fn do_calc_rx_power(&mut self, tx_power_dbm: f64, link: &Link<'_>) -> Result<f64, PropagationError>;
    /// The model applied after this one, if any.
    fn next(&self) -> Option<ObjectId>;
    /// Sets the model applied after this one.
    fn set_next(&mut self, next: Option<ObjectId>);
    /// Whether the attribute values fit together (checked at initialization and before each
    /// evaluation); the reason when they do not.
    fn check(&self) -> Result<(), String> {
        Ok(())
    }
}

fn describe_loss(t: TypeBuilder<dyn PropagationLossModel>) -> TypeBuilder<dyn PropagationLossModel> {
    t.help("Received power from transmit power and the positions of transmitter and receiver.")
        .group("Propagation")
        .pointer(
            "Next",
            "A loss model applied to the result of this one (ns-3's SetNext chaining).",
            "ns3::PropagationLossModel",
            |m| m.next(),
            |m, v| m.set_next(v),
        )
}
register_interface!(dyn PropagationLossModel, "ns3::PropagationLossModel", describe_loss);

/// Received power (dBm) when `tx_power_dbm` is sent from mobility model `a` to mobility model
/// `b` now, through loss model `model` and then every model reached through `Next` (ns-3's
/// `CalcRxPower`).
pub fn calc_rx_power(
    sim: &mut Simulation,
    model: ObjectId,
    tx_power_dbm: f64,
    a: ObjectId,
    b: ObjectId,
) -> Result<f64, PropagationError> {
    let at = positions(sim, a, b)?;
    calc_rx_power_between(sim, model, tx_power_dbm, a, b, at)
}

/// [`calc_rx_power`] with the two positions now already looked up ([`position_of`]).
pub fn calc_rx_power_between(
    sim: &mut Simulation,
    model: ObjectId,
    tx_power_dbm: f64,
    a: ObjectId,
    b: ObjectId,
    at: (Vector, Vector),
) -> Result<f64, PropagationError> {
    let mut rx = tx_power_dbm;
    let mut current = Some(model);
    // Counting steps instead of remembering the chain keeps this per-packet path free of
    // allocation; the chain is only collected to report a cycle.
    let mut steps_left = sim.objects().slot_count();
    while let Some(id) = current {
        if steps_left == 0 {
            return Err(PropagationError::Cycle { chain: loss_chain_cycle(sim, model) });
        }
        steps_left -= 1;
        let step = sim.with_as::<dyn PropagationLossModel, _>(id, |m, sim| {
            m.check().map_err(|reason| PropagationError::Invalid { model: m.type_info().name, reason })?;
            let link = Link::with_positions(sim, a, b, at);
            Ok::<_, PropagationError>((m.do_calc_rx_power(rx, &link)?, m.next()))
        });
        let (r, next) = step.map_err(|error| PropagationError::Model { model: id, error })??;
        rx = r;
        current = next;
    }
    Ok(rx)
}

/// The `Next` links from `model` up to and including the first model seen twice.
#[cold]
fn loss_chain_cycle(sim: &Simulation, model: ObjectId) -> Vec<ObjectId> {
    let mut chain = vec![model];
    let mut current = sim.get_as::<dyn PropagationLossModel>(model).ok().and_then(|m| m.next());
    while let Some(id) = current {
        let repeated = chain.contains(&id);
        chain.push(id);
        if repeated {
            break;
        }
        current = sim.get_as::<dyn PropagationLossModel>(id).ok().and_then(|m| m.next());
    }
    chain
}

/// The time a signal takes from one node to another (ns-3 `ns3::PropagationDelayModel`).
pub trait PropagationDelayModel: Object {
    /// Delay from `link.a()` to `link.b()` now (random models draw from their streams).
    fn delay(&mut self, link: &Link<'_>) -> Result<Time, PropagationError>;
    /// Whether the attribute values are usable; the reason when they are not.
    fn check(&self) -> Result<(), String> {
        Ok(())
    }
}

fn describe_delay(t: TypeBuilder<dyn PropagationDelayModel>) -> TypeBuilder<dyn PropagationDelayModel> {
    t.help("The propagation delay between two nodes.").group("Propagation")
}
register_interface!(dyn PropagationDelayModel, "ns3::PropagationDelayModel", describe_delay);

/// Propagation delay from mobility model `a` to mobility model `b` now, through delay model
/// `model` (ns-3's `GetDelay`).
pub fn propagation_delay(
    sim: &mut Simulation,
    model: ObjectId,
    a: ObjectId,
    b: ObjectId,
) -> Result<Time, PropagationError> {
    let at = positions(sim, a, b)?;
    propagation_delay_between(sim, model, a, b, at)
}

/// [`propagation_delay`] with the two positions now already looked up ([`position_of`]).
pub fn propagation_delay_between(
    sim: &mut Simulation,
    model: ObjectId,
    a: ObjectId,
    b: ObjectId,
    at: (Vector, Vector),
) -> Result<Time, PropagationError> {
    let step = sim.with_as::<dyn PropagationDelayModel, _>(model, |m, sim| {
        m.check().map_err(|reason| PropagationError::Invalid { model: m.type_info().name, reason })?;
        m.delay(&Link::with_positions(sim, a, b, at))
    });
    step.map_err(|error| PropagationError::Model { model, error })?
}

/// `Ok` if `v > 0`, else a reason naming the attribute.
pub(crate) fn positive(name: &str, v: f64, unit: &str) -> Result<(), String> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(format!("{name} must be a finite number > 0 {unit}, got {v}"))
    }
}

/// Errors unless `link`'s two nodes have heights `z > 0` (ns-3's assertion in the height-based
/// models).
pub(crate) fn heights_above_ground(model: &'static str, link: &Link<'_>) -> Result<(), PropagationError> {
    for (node, p) in [(link.a, link.position_a), (link.b, link.position_b)] {
        if p.z.is_nan() || p.z <= 0.0 {
            return Err(PropagationError::Height { model, node, z: p.z, needs: "z > 0" });
        }
    }
    Ok(())
}

/// Implements `Object` for a propagation model: initialization runs its `check`.
macro_rules! propagation_object {
    ($t:ty, $iface:path) => {
        impl iodsim_core::Object for $t {
            fn initialize(
                &mut self,
                me: iodsim_core::ObjectId,
                _sim: &mut iodsim_core::Simulation,
            ) -> Result<(), iodsim_core::InitError> {
                <$t as $iface>::check(self).map_err(|reason| iodsim_core::InitError {
                    type_name: <$t as iodsim_core::ObjectType>::NAME,
                    object: me,
                    reason,
                })
            }
        }
    };
}
pub(crate) use propagation_object;

/// Implements `next` and `set_next` of [`PropagationLossModel`] for a model that keeps its
/// `Next` in a field named `next`.
macro_rules! next_field_methods {
    () => {
        fn next(&self) -> Option<iodsim_core::ObjectId> {
            self.next
        }
        fn set_next(&mut self, next: Option<iodsim_core::ObjectId>) {
            self.next = next;
        }
    };
}
pub(crate) use next_field_methods;

iodsim_core::log_component!("PropagationLossModel", "iodsim::propagation");
iodsim_core::log_component!("PropagationDelayModel", "iodsim::propagation");
