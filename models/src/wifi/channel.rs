//! `ns3::YansWifiChannel`: the Wi-Fi medium of the YANS model ("Yet Another Network
//! Simulator"), written from the spec (§5.8) and the published model.
//!
//! The channel knows the PHYs attached to it ([`WifiEndpoint`]) and nothing of their internals:
//! each is an object id, the id of its mobility model, and a delivery function. A transmission
//! ([`transmit`]) goes to every *other* endpoint on the same channel number: the received power
//! is the transmit power plus the sender's `TxGain`, through the loss model chain
//! (`PropagationLossModel`, with its `Next` models), plus the receiver's `RxGain`; a signal
//! weaker than the receiver's sensitivity (`RxSensitivity` + 10·log10(width / 20 MHz)) is not
//! delivered at all, as in ns-3 where it has no effect on the receiver. The others arrive after
//! the delay of the `PropagationDelayModel`, each as an event in the receiving node's context,
//! scheduled in attachment order (so simultaneous arrivals run in that order).
//!
//! Powers and delays are evaluated at the instant of transmission, with the positions of both
//! ends then, for every receiver before any arrival is scheduled: a link that cannot be
//! evaluated (a loop in the loss chain, an end without a mobility model) is an error and
//! nothing is sent.
//!
//! The receiver's gain, sensitivity and channel number are kept by the channel
//! ([`RxParams`]); a PHY updates them when they change ([`YansWifiChannel::set_rx_params`]).
//! ns-3 applies `RxGain` and the sensitivity test when the signal arrives; here both use the
//! receiver's values at transmission, which saves an event per receiver that would not hear
//! the signal. The two differ only for a receiver whose gain, sensitivity or channel changes
//! while a signal is in flight (microseconds).
//!
//! ```
//! use iodsim_core::{attribute::Vector, ObjectId, Simulation, Time};
//! use iodsim_models::mobility::MobilityModel;
//! use iodsim_models::wifi::{attach, transmit, RxArrival, RxParams, TxSignal, WifiEndpoint, YansWifiChannel};
//! use std::rc::Rc;
//!
//! fn mobility_at(sim: &mut Simulation, x: f64) -> ObjectId {
//!     let id = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
//!     let now = sim.now();
//!     sim.get_as_mut::<dyn MobilityModel>(id).unwrap().set_position(now, Vector::new(x, 0.0, 0.0));
//!     id
//! }
//! // A PHY would start receiving here; this one prints what arrives.
//! fn deliver(sim: &mut Simulation, _phy: ObjectId, rx: RxArrival) {
//!     println!("{}: {:.2} dBm for {}", sim.now(), rx.rx_power_dbm, rx.duration);
//! }
//!
//! let mut sim = Simulation::new();
//! let loss = sim.create_by_name("ns3::FriisPropagationLossModel", &[("Frequency", 2.4e9.into())]).unwrap();
//! let delay = sim.create_by_name("ns3::ConstantSpeedPropagationDelayModel", &[]).unwrap();
//! let channel = YansWifiChannel::with_models(&mut sim, loss, delay).unwrap();
//! // Two PHYs 100 m apart (the PHY ids are opaque to the channel; mobility ids stand in here).
//! let (a, b) = (mobility_at(&mut sim, 0.0), mobility_at(&mut sim, 100.0));
//! for m in [a, b] {
//!     let e = WifiEndpoint { phy: m, mobility: m, node: None, device: None, rx: RxParams::default(), deliver };
//!     attach(&mut sim, channel, e).unwrap();
//! }
//! let tx = TxSignal { tx_power_dbm: 16.0206, tx_gain_db: 0.0, duration: Time::from_micros(100),
//!                     width_hz: 20e6, payload: Rc::new(()) };
//! assert_eq!(transmit(&mut sim, channel, a, tx).unwrap(), 1); // arrives at b after 334 ns
//! sim.run().unwrap();
//! ```

use super::interference::ratio_to_db;
use crate::link::{Channel, CHANNEL_LIST};
use crate::propagation::{calc_rx_power_between, position_of, propagation_delay_between, PropagationError};
use iodsim_core::registry::{FactoryError, TypeBuilder};
use iodsim_core::sim::NO_CONTEXT;
use iodsim_core::{register_type, AttrInput, Object, ObjectError, ObjectId, ObjectType, Simulation, Time};
use std::any::Any;
use std::fmt;
use std::rc::Rc;

/// What a transmission carries, shared by all its receivers without copying (ns-3 shares one
/// PPDU): the PHY that sent it downcasts it to its own PPDU type.
pub type WifiPayload = Rc<dyn Any>;

/// A PHY's receive side as the channel needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RxParams {
    /// The operating channel number; only transmissions on the same number are delivered.
    pub channel_number: u16,
    /// Gain of the receive antenna (dB), added to the power from the loss chain (`RxGain`).
    pub rx_gain_db: f64,
    /// Weakest signal that has any effect on the receiver, for a 20 MHz signal (dBm,
    /// `RxSensitivity`).
    pub rx_sensitivity_dbm: f64,
}

impl Default for RxParams {
    /// ns-3's defaults: channel number 0 (unset), `RxGain` 0 dB, `RxSensitivity` −101 dBm.
    fn default() -> Self {
        RxParams { channel_number: 0, rx_gain_db: 0.0, rx_sensitivity_dbm: -101.0 }
    }
}

/// A PHY attached to a channel.
#[derive(Clone, Copy, Debug)]
pub struct WifiEndpoint {
    /// The PHY (an opaque id for the channel; it is the target of `deliver`).
    pub phy: ObjectId,
    /// Mobility model of the PHY's node.
    pub mobility: ObjectId,
    /// The node: arrivals at this PHY run in its context. `None`: no context.
    pub node: Option<ObjectId>,
    /// The net device of the PHY, listed in the channel's `DeviceList`. `None`: not listed.
    pub device: Option<ObjectId>,
    /// Its receive side.
    pub rx: RxParams,
    /// Called when a signal arrives: `deliver(sim, phy, arrival)`.
    pub deliver: fn(&mut Simulation, ObjectId, RxArrival),
}

/// A transmission handed to the channel.
#[derive(Clone)]
pub struct TxSignal {
    /// Transmit power at the PHY (dBm), before the antenna gain.
    pub tx_power_dbm: f64,
    /// Gain of the transmit antenna (dB, `TxGain`).
    pub tx_gain_db: f64,
    /// How long the signal lasts on the medium.
    pub duration: Time,
    /// Its bandwidth (Hz); the receivers' sensitivity scales with it.
    pub width_hz: f64,
    /// What it carries.
    pub payload: WifiPayload,
}

impl fmt::Debug for TxSignal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("TxSignal")
            .field("tx_power_dbm", &self.tx_power_dbm)
            .field("tx_gain_db", &self.tx_gain_db)
            .field("duration", &self.duration)
            .field("width_hz", &self.width_hz)
            .finish_non_exhaustive()
    }
}

/// A signal reaching a PHY.
#[derive(Clone)]
pub struct RxArrival {
    /// The channel it came through.
    pub channel: ObjectId,
    /// The sending PHY.
    pub sender: ObjectId,
    /// Received power (dBm): transmit power, `TxGain`, loss chain and the receiver's `RxGain`.
    pub rx_power_dbm: f64,
    /// How long the signal lasts from now.
    pub duration: Time,
    /// Its bandwidth (Hz).
    pub width_hz: f64,
    /// What it carries (shared with the other receivers).
    pub payload: WifiPayload,
}

impl fmt::Debug for RxArrival {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("RxArrival")
            .field("channel", &self.channel)
            .field("sender", &self.sender)
            .field("rx_power_dbm", &self.rx_power_dbm)
            .field("duration", &self.duration)
            .field("width_hz", &self.width_hz)
            .finish_non_exhaustive()
    }
}

/// Why a channel operation failed.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum WifiChannelError {
    /// The channel cannot be reached (gone, busy, or not a `YansWifiChannel`).
    Channel {
        /// The id given.
        channel: ObjectId,
        /// What the store said.
        error: ObjectError,
    },
    /// The PHY is not attached to this channel.
    NotAttached {
        /// The channel.
        channel: ObjectId,
        /// The PHY.
        phy: ObjectId,
    },
    /// The PHY is attached already.
    AlreadyAttached {
        /// The channel.
        channel: ObjectId,
        /// The PHY.
        phy: ObjectId,
    },
    /// The channel has no `PropagationLossModel` (or no `PropagationDelayModel`).
    MissingModel {
        /// The channel.
        channel: ObjectId,
        /// The attribute that is not set.
        attribute: &'static str,
    },
    /// The link to a receiver could not be evaluated.
    Propagation {
        /// The receiving PHY.
        receiver: ObjectId,
        /// Why.
        error: PropagationError,
    },
}

impl fmt::Display for WifiChannelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WifiChannelError::Channel { channel, error } => {
                write!(f, "Wi-Fi channel {channel} cannot be used: {error}")
            }
            WifiChannelError::NotAttached { channel, phy } => {
                write!(f, "PHY {phy} is not attached to Wi-Fi channel {channel}")
            }
            WifiChannelError::AlreadyAttached { channel, phy } => {
                write!(f, "PHY {phy} is attached to Wi-Fi channel {channel} already")
            }
            WifiChannelError::MissingModel { channel, attribute } => {
                write!(f, "Wi-Fi channel {channel} has no {attribute}; set the attribute before transmitting")
            }
            WifiChannelError::Propagation { receiver, error } => {
                write!(f, "cannot evaluate the link to PHY {receiver}: {error}")
            }
        }
    }
}

impl std::error::Error for WifiChannelError {}

/// The YANS Wi-Fi medium: attached PHYs, a loss model chain and a delay model.
#[derive(Debug, Default)]
pub struct YansWifiChannel {
    endpoints: Vec<WifiEndpoint>,
    devices: Vec<ObjectId>,
    loss: Option<ObjectId>,
    delay: Option<ObjectId>,
    /// Reused by [`transmit`] so that sending allocates nothing once it has seen the receivers.
    arrivals: Vec<(WifiEndpoint, Time, f64)>,
}

impl Object for YansWifiChannel {}

impl Channel for YansWifiChannel {
    fn devices(&self) -> &[ObjectId] {
        &self.devices
    }
}

impl ObjectType for YansWifiChannel {
    const NAME: &'static str = "ns3::YansWifiChannel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A Wi-Fi medium: every transmission reaches the other PHYs through a loss and a delay model.")
            .group("Wifi")
            .parent::<dyn Channel>()
            .implements::<dyn Channel>(|c| c, |c| c)
            .pointer(
                "PropagationLossModel",
                "The loss model (with its Next chain) giving the received power.",
                "ns3::PropagationLossModel",
                |c| c.loss,
                |c, v| c.loss = v,
            )
            .pointer(
                "PropagationDelayModel",
                "The delay model giving the arrival time.",
                "ns3::PropagationDelayModel",
                |c| c.delay,
                |c, v| c.delay = v,
            )
    }
}
register_type!(YansWifiChannel);

impl YansWifiChannel {
    /// Creates a channel with `attrs` and lists it in `ChannelList` (as every ns-3 channel is
    /// listed on construction).
    pub fn create(sim: &mut Simulation, attrs: &[(&str, AttrInput<'_>)]) -> Result<ObjectId, FactoryError> {
        let id = sim.create_with::<YansWifiChannel>(attrs)?.id();
        sim.push_root(CHANNEL_LIST, id);
        Ok(id)
    }

    /// A channel in the `ChannelList` with the given loss (head of the chain) and delay models.
    pub fn with_models(
        sim: &mut Simulation,
        loss: ObjectId,
        delay: ObjectId,
    ) -> Result<ObjectId, FactoryError> {
        let ch = YansWifiChannel::create(sim, &[])?;
        let c = sim.get_mut::<YansWifiChannel>(ch).expect("just created");
        c.set_loss_model(Some(loss));
        c.set_delay_model(Some(delay));
        Ok(ch)
    }

    /// The loss model at the head of the chain.
    pub fn loss_model(&self) -> Option<ObjectId> {
        self.loss
    }
    /// Sets the loss model at the head of the chain (ns-3 `SetPropagationLossModel`).
    pub fn set_loss_model(&mut self, model: Option<ObjectId>) {
        self.loss = model;
    }
    /// The delay model.
    pub fn delay_model(&self) -> Option<ObjectId> {
        self.delay
    }
    /// Sets the delay model (ns-3 `SetPropagationDelayModel`).
    pub fn set_delay_model(&mut self, model: Option<ObjectId>) {
        self.delay = model;
    }

    /// The attached PHYs, in attachment order.
    pub fn endpoints(&self) -> &[WifiEndpoint] {
        &self.endpoints
    }

    /// Attaches a PHY (ns-3 `Add`). `me` is this channel's id, for the error.
    pub fn attach(&mut self, me: ObjectId, endpoint: WifiEndpoint) -> Result<(), WifiChannelError> {
        if self.endpoints.iter().any(|e| e.phy == endpoint.phy) {
            return Err(WifiChannelError::AlreadyAttached { channel: me, phy: endpoint.phy });
        }
        if let Some(device) = endpoint.device {
            self.devices.push(device);
        }
        self.endpoints.push(endpoint);
        Ok(())
    }

    /// Updates the receive side of an attached PHY (after a change of its `RxGain`,
    /// `RxSensitivity` or channel). `me` is this channel's id, for the error.
    pub fn set_rx_params(
        &mut self,
        me: ObjectId,
        phy: ObjectId,
        rx: RxParams,
    ) -> Result<(), WifiChannelError> {
        let e = self
            .endpoints
            .iter_mut()
            .find(|e| e.phy == phy)
            .ok_or(WifiChannelError::NotAttached { channel: me, phy })?;
        e.rx = rx;
        Ok(())
    }
}

/// Attaches `endpoint` to `channel` (a `YansWifiChannel` by id).
pub fn attach(
    sim: &mut Simulation,
    channel: ObjectId,
    endpoint: WifiEndpoint,
) -> Result<(), WifiChannelError> {
    sim.get_mut::<YansWifiChannel>(channel)
        .map_err(|error| WifiChannelError::Channel { channel, error })?
        .attach(channel, endpoint)
}

/// Sends `tx` from the attached PHY `sender` over `channel` (ns-3 `YansWifiChannel::Send`):
/// schedules the arrival at every other PHY on the sender's channel number whose received power
/// reaches its sensitivity. Returns how many arrivals were scheduled.
///
/// Every link is evaluated before any arrival is scheduled: on error nothing is sent. Random
/// loss or delay models draw for the receivers in attachment order.
pub fn transmit(
    sim: &mut Simulation,
    channel: ObjectId,
    sender: ObjectId,
    tx: TxSignal,
) -> Result<usize, WifiChannelError> {
    let ch = sim
        .get_mut::<YansWifiChannel>(channel)
        .map_err(|error| WifiChannelError::Channel { channel, error })?;
    let from = *ch
        .endpoints
        .iter()
        .find(|e| e.phy == sender)
        .ok_or(WifiChannelError::NotAttached { channel, phy: sender })?;
    let loss =
        ch.loss.ok_or(WifiChannelError::MissingModel { channel, attribute: "PropagationLossModel" })?;
    let delay_model =
        ch.delay.ok_or(WifiChannelError::MissingModel { channel, attribute: "PropagationDelayModel" })?;
    let attached = ch.endpoints.len();
    let mut arrivals = std::mem::take(&mut ch.arrivals);
    arrivals.clear();
    let width_db = ratio_to_db(tx.width_hz / 20e6);
    let mut sender_position = None;
    // By index: the loss and delay models need the simulation while the channel is looked up.
    for k in 0..attached {
        let r = sim.get::<YansWifiChannel>(channel).expect("looked up above").endpoints[k];
        if r.phy == sender || r.rx.channel_number != from.rx.channel_number {
            continue;
        }
        let propagation = |error| WifiChannelError::Propagation { receiver: r.phy, error };
        // Each position once per transmission (the loss chain and the delay model share them).
        let a = match sender_position {
            Some(p) => p,
            None => *sender_position.insert(position_of(sim, from.mobility).map_err(propagation)?),
        };
        let at = (a, position_of(sim, r.mobility).map_err(propagation)?);
        let (m, rm) = (from.mobility, r.mobility);
        let rx_dbm = calc_rx_power_between(sim, loss, tx.tx_power_dbm + tx.tx_gain_db, m, rm, at)
            .map_err(propagation)?
            + r.rx.rx_gain_db;
        let delay = propagation_delay_between(sim, delay_model, m, rm, at).map_err(propagation)?;
        if delay.is_negative() {
            let reason = format!("the delay model gave a negative delay ({delay})");
            return Err(propagation(PropagationError::Invalid {
                model: "ns3::PropagationDelayModel",
                reason,
            }));
        }
        if rx_dbm < r.rx.rx_sensitivity_dbm + width_db {
            continue;
        }
        arrivals.push((r, delay, rx_dbm));
    }
    let n = arrivals.len();
    // Scheduled in time order (stable: equal delays keep attachment order, so the run order is
    // the same as scheduling in attachment order); the event queue appends in-order keys in
    // O(1) where out-of-order ones are sorted into place.
    arrivals.sort_by_key(|a| a.1);
    for &(r, delay, rx_power_dbm) in &arrivals {
        let arrival = RxArrival {
            channel,
            sender,
            rx_power_dbm,
            duration: tx.duration,
            width_hz: tx.width_hz,
            payload: tx.payload.clone(),
        };
        let context = r.node.map_or(NO_CONTEXT, ObjectId::index);
        let (deliver, phy) = (r.deliver, r.phy);
        sim.schedule_with_context(context, delay, move |s| deliver(s, phy, arrival))
            .expect("delays were checked to be >= 0");
    }
    sim.get_mut::<YansWifiChannel>(channel).expect("looked up above").arrivals = arrivals;
    Ok(n)
}

iodsim_core::log_component!("YansWifiChannel", "iodsim::wifi");
