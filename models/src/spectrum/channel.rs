//! Spectrum channels (ns-3 `ns3::MultiModelSpectrumChannel`, `ns3::SingleModelSpectrumChannel`):
//! a transmission is a power spectral density; it reaches every other attached spectrum PHY
//! whose receive model it overlaps, scaled by the path gain.
//!
//! The path gain of a link, in dB, is the loss chain's (`PropagationLossModel`, evaluated for a
//! 0 dBm transmission at the positions of both ends), plus the transmit antenna's gain towards
//! the receiver and the receive antenna's towards the transmitter (ns-3 `AntennaModel`s); a link
//! losing more than `MaxLossDb` is not delivered. The received PSD is the transmitted one times
//! that gain, converted to the receiver's model when it differs (multi-model channel: each
//! receive band takes the transmit bands' densities weighted by their overlap, ns-3's
//! `SpectrumConverter`); a single-model channel refuses a PSD over another model. Arrivals come
//! after the `PropagationDelayModel`'s delay, in the receiving node's context, in time order.
//!
//! ```
//! use iodsim_core::{attribute::Vector, ObjectId, Simulation, Time};
//! use iodsim_models::lte::spectrum::{rb_spectrum_model, tx_psd};
//! use iodsim_models::mobility::MobilityModel;
//! use iodsim_models::spectrum::channel::{attach, transmit, SpectrumArrival, SpectrumEndpoint, SpectrumTx};
//! use iodsim_models::spectrum::MultiModelSpectrumChannel;
//! use std::rc::Rc;
//!
//! fn at(sim: &mut Simulation, x: f64) -> ObjectId {
//!     let id = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
//!     let now = sim.now();
//!     sim.get_as_mut::<dyn MobilityModel>(id).unwrap().set_position(now, Vector::new(x, 0.0, 0.0));
//!     id
//! }
//! fn deliver(sim: &mut Simulation, _phy: ObjectId, rx: SpectrumArrival) {
//!     println!("{}: {:.3e} W", sim.now(), rx.psd.integral());
//! }
//! let mut sim = Simulation::new();
//! let loss = sim.create_by_name("ns3::FriisPropagationLossModel", &[("Frequency", 2.12e9.into())]).unwrap();
//! let delay = sim.create_by_name("ns3::ConstantSpeedPropagationDelayModel", &[]).unwrap();
//! let channel = MultiModelSpectrumChannel::with_models(&mut sim, loss, delay).unwrap();
//! let model = rb_spectrum_model(100, 25).unwrap();
//! let (enb, ue) = (at(&mut sim, 0.0), at(&mut sim, 1000.0));
//! for m in [enb, ue] {
//!     let e = SpectrumEndpoint { phy: m, mobility: m, node: None, device: None, antenna: None,
//!                                rx_model: Rc::clone(&model), deliver: Some(deliver) };
//!     attach(&mut sim, channel, e).unwrap();
//! }
//! let psd = tx_psd(&model, 30.0, &(0..25).collect::<Vec<_>>()).unwrap();
//! let tx = SpectrumTx { psd, duration: Time::from_millis(1), payload: Rc::new(()) };
//! assert_eq!(transmit(&mut sim, channel, enb, &tx).unwrap(), 1);
//! sim.run().unwrap();
//! ```

use super::loss::SpectrumPropagationLossModel;
use super::{SpectrumModel, SpectrumValue};
use crate::antenna::{Angles, AntennaModel};
use crate::link::{Channel, CHANNEL_LIST};
use crate::propagation::{calc_rx_power_between, position_of, propagation_delay_between, PropagationError};
use iodsim_core::registry::{FactoryError, TypeBuilder};
use iodsim_core::sim::NO_CONTEXT;
use iodsim_core::{
    register_type, AttrInput, AttrKind, Object, ObjectError, ObjectId, ObjectType, Simulation, Time, Unit,
};
use std::any::Any;
use std::fmt;
use std::rc::Rc;

/// What a transmission carries, shared by its receivers (the sending PHY's own type).
pub type SpectrumPayload = Rc<dyn Any>;

/// A spectrum PHY attached to a channel.
#[derive(Clone, Debug)]
pub struct SpectrumEndpoint {
    /// The PHY (opaque to the channel; the target of `deliver`).
    pub phy: ObjectId,
    /// Mobility model of its node.
    pub mobility: ObjectId,
    /// The node: arrivals run in its context. `None`: no context.
    pub node: Option<ObjectId>,
    /// Its net device, listed in the channel's `DeviceList`. `None`: not listed.
    pub device: Option<ObjectId>,
    /// Its antenna (an `ns3::AntennaModel`); `None`: isotropic, 0 dB.
    pub antenna: Option<ObjectId>,
    /// The bands it receives.
    pub rx_model: Rc<SpectrumModel>,
    /// Called when a signal arrives: `deliver(sim, phy, arrival)`; `None` for a PHY that only
    /// transmits on this channel (ns-3: attached without `AddRx`), which nothing reaches.
    pub deliver: Option<fn(&mut Simulation, ObjectId, SpectrumArrival)>,
}

/// A transmission handed to the channel.
#[derive(Clone)]
pub struct SpectrumTx {
    /// Its power spectral density at the transmitter (W/Hz), before the antenna.
    pub psd: SpectrumValue,
    /// How long it lasts.
    pub duration: Time,
    /// What it carries.
    pub payload: SpectrumPayload,
}

/// A signal reaching a PHY.
#[derive(Clone)]
pub struct SpectrumArrival {
    /// The channel it came through.
    pub channel: ObjectId,
    /// The sending PHY.
    pub sender: ObjectId,
    /// Its PSD here (W/Hz), over the receiver's model.
    pub psd: SpectrumValue,
    /// How long it lasts from now.
    pub duration: Time,
    /// What it carries.
    pub payload: SpectrumPayload,
}

impl fmt::Debug for SpectrumArrival {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SpectrumArrival")
            .field("channel", &self.channel)
            .field("sender", &self.sender)
            .field("power_w", &self.psd.integral())
            .field("duration", &self.duration)
            .finish_non_exhaustive()
    }
}

/// Why a spectrum channel operation failed.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SpectrumChannelError {
    /// The channel cannot be reached (gone, busy, or not a spectrum channel).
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
    /// A single-model channel was given a PSD or a receiver over another model.
    OtherModel {
        /// The channel.
        channel: ObjectId,
    },
    /// The link to a receiver could not be evaluated.
    Propagation {
        /// The receiving PHY.
        receiver: ObjectId,
        /// Why.
        error: PropagationError,
    },
    /// An antenna id that is not an `ns3::AntennaModel`.
    Antenna {
        /// The id.
        antenna: ObjectId,
        /// What the store said.
        error: ObjectError,
    },
}

impl fmt::Display for SpectrumChannelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpectrumChannelError::Channel { channel, error } => {
                write!(f, "spectrum channel {channel} cannot be used: {error}")
            }
            SpectrumChannelError::NotAttached { channel, phy } => {
                write!(f, "PHY {phy} is not attached to spectrum channel {channel}")
            }
            SpectrumChannelError::AlreadyAttached { channel, phy } => {
                write!(f, "PHY {phy} is attached to spectrum channel {channel} already")
            }
            SpectrumChannelError::OtherModel { channel } => write!(
                f,
                "spectrum channel {channel} is a SingleModelSpectrumChannel: every PSD and receiver must use its one spectrum model (use a MultiModelSpectrumChannel to mix them)"
            ),
            SpectrumChannelError::Propagation { receiver, error } => {
                write!(f, "cannot evaluate the link to PHY {receiver}: {error}")
            }
            SpectrumChannelError::Antenna { antenna, error } => {
                write!(f, "object {antenna} cannot serve as an antenna model: {error}")
            }
        }
    }
}

impl std::error::Error for SpectrumChannelError {}

/// What both spectrum channels hold.
#[derive(Debug)]
pub struct SpectrumChannelCore {
    endpoints: Vec<SpectrumEndpoint>,
    devices: Vec<ObjectId>,
    loss: Option<ObjectId>,
    spectrum_loss: Option<ObjectId>,
    delay: Option<ObjectId>,
    max_loss_db: f64,
    /// Single-model: PSDs and receivers must share one model.
    single: bool,
    /// Reused by [`transmit`] so that sending allocates only the received PSDs.
    arrivals: Vec<Arrival>,
    due: Vec<(u32, Time, u64)>,
    /// Arrivals scheduled and not yet delivered, by slot, and the free slots.
    pending: Vec<Option<Pending>>,
    free_slots: Vec<usize>,
}

impl SpectrumChannelCore {
    fn new(single: bool) -> SpectrumChannelCore {
        SpectrumChannelCore {
            endpoints: Vec::new(),
            devices: Vec::new(),
            loss: None,
            spectrum_loss: None,
            delay: None,
            max_loss_db: 1e9,
            single,
            arrivals: Vec::new(),
            due: Vec::new(),
            pending: Vec::new(),
            free_slots: Vec::new(),
        }
    }

    /// The attached PHYs, in attachment order.
    pub fn endpoints(&self) -> &[SpectrumEndpoint] {
        &self.endpoints
    }

    /// The loss model at the head of the chain.
    pub fn loss_model(&self) -> Option<ObjectId> {
        self.loss
    }

    /// Sets the head of the loss chain.
    pub fn set_loss_model(&mut self, model: Option<ObjectId>) {
        self.loss = model;
    }

    /// Sets the frequency-dependent loss, applied after the loss chain.
    pub fn set_spectrum_loss_model(&mut self, model: Option<ObjectId>) {
        self.spectrum_loss = model;
    }

    /// Sets the delay model.
    pub fn set_delay_model(&mut self, model: Option<ObjectId>) {
        self.delay = model;
    }
}

/// A spectrum channel (ns-3 `ns3::SpectrumChannel`).
pub trait SpectrumChannel: Channel {
    /// The shared part.
    fn core(&self) -> &SpectrumChannelCore;
    /// The shared part, mutably.
    fn core_mut(&mut self) -> &mut SpectrumChannelCore;
}

fn describe_spectrum_channel(t: TypeBuilder<dyn SpectrumChannel>) -> TypeBuilder<dyn SpectrumChannel> {
    t.help("A medium carrying power spectral densities between spectrum PHYs.")
        .group("Spectrum")
        .parent::<dyn Channel>()
        .attr(
            "MaxLossDb",
            "Links losing more than this are not delivered.",
            AttrKind::double(Unit::Db),
            1e9,
            |c| c.core().max_loss_db,
            |c, v| c.core_mut().max_loss_db = v,
        )
        .pointer(
            "PropagationLossModel",
            "The loss model (with its Next chain) giving the path gain.",
            "ns3::PropagationLossModel",
            |c| c.core().loss,
            |c, v| c.core_mut().loss = v,
        )
        .pointer(
            "SpectrumPropagationLossModel",
            "A frequency-dependent loss applied band by band after the loss chain.",
            "ns3::SpectrumPropagationLossModel",
            |c| c.core().spectrum_loss,
            |c, v| c.core_mut().spectrum_loss = v,
        )
        .pointer(
            "PropagationDelayModel",
            "The delay model giving the arrival time.",
            "ns3::PropagationDelayModel",
            |c| c.core().delay,
            |c, v| c.core_mut().delay = v,
        )
}
iodsim_core::register_interface!(dyn SpectrumChannel, "ns3::SpectrumChannel", describe_spectrum_channel);

macro_rules! spectrum_channel {
    ($t:ident, $name:literal, $single:expr, $help:literal) => {
        #[doc = concat!("`", $name, "`.")]
        #[derive(Debug)]
        pub struct $t(SpectrumChannelCore);

        impl Default for $t {
            fn default() -> Self {
                $t(SpectrumChannelCore::new($single))
            }
        }

        impl Object for $t {}

        impl Channel for $t {
            fn devices(&self) -> &[ObjectId] {
                &self.0.devices
            }
        }

        impl SpectrumChannel for $t {
            fn core(&self) -> &SpectrumChannelCore {
                &self.0
            }
            fn core_mut(&mut self) -> &mut SpectrumChannelCore {
                &mut self.0
            }
        }

        impl ObjectType for $t {
            const NAME: &'static str = $name;
            fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
                t.help($help)
                    .group("Spectrum")
                    .parent::<dyn SpectrumChannel>()
                    .implements::<dyn SpectrumChannel>(|c| c, |c| c)
                    .implements::<dyn Channel>(|c| c, |c| c)
            }
        }
        register_type!($t);

        impl $t {
            /// Creates a channel with `attrs` and lists it in `ChannelList`.
            pub fn create(
                sim: &mut Simulation,
                attrs: &[(&str, AttrInput<'_>)],
            ) -> Result<ObjectId, FactoryError> {
                let id = sim.create_with::<$t>(attrs)?.id();
                sim.push_root(CHANNEL_LIST, id);
                Ok(id)
            }

            /// A listed channel with this loss (head of the chain) and delay model.
            pub fn with_models(
                sim: &mut Simulation,
                loss: ObjectId,
                delay: ObjectId,
            ) -> Result<ObjectId, FactoryError> {
                let ch = $t::create(sim, &[])?;
                let c = sim.get_mut::<$t>(ch).expect("just created");
                c.0.set_loss_model(Some(loss));
                c.0.set_delay_model(Some(delay));
                Ok(ch)
            }
        }
    };
}

spectrum_channel!(
    MultiModelSpectrumChannel,
    "ns3::MultiModelSpectrumChannel",
    false,
    "A spectrum medium whose PHYs may use different spectrum models: each PSD is converted to the receiver's."
);
spectrum_channel!(
    SingleModelSpectrumChannel,
    "ns3::SingleModelSpectrumChannel",
    true,
    "A spectrum medium whose PHYs all use one spectrum model."
);

fn channel_core(
    sim: &mut Simulation,
    channel: ObjectId,
) -> Result<&mut SpectrumChannelCore, SpectrumChannelError> {
    sim.get_as_mut::<dyn SpectrumChannel>(channel)
        .map(|c| c.core_mut())
        .map_err(|error| SpectrumChannelError::Channel { channel, error })
}

/// Attaches `endpoint` to `channel` (ns-3 `AddRx`).
pub fn attach(
    sim: &mut Simulation,
    channel: ObjectId,
    endpoint: SpectrumEndpoint,
) -> Result<(), SpectrumChannelError> {
    let c = channel_core(sim, channel)?;
    if c.endpoints.iter().any(|e| e.phy == endpoint.phy) {
        return Err(SpectrumChannelError::AlreadyAttached { channel, phy: endpoint.phy });
    }
    if c.single && c.endpoints.first().is_some_and(|e| *e.rx_model != *endpoint.rx_model) {
        return Err(SpectrumChannelError::OtherModel { channel });
    }
    if let Some(device) = endpoint.device {
        c.devices.push(device);
    }
    c.endpoints.push(endpoint);
    Ok(())
}

/// The endpoint of attached PHY `phy`, if attached.
pub fn endpoint_of(sim: &mut Simulation, channel: ObjectId, phy: ObjectId) -> Option<SpectrumEndpoint> {
    channel_core(sim, channel).ok()?.endpoints.iter().find(|e| e.phy == phy).cloned()
}

/// Changes the receive model of attached PHY `phy` (an LTE UE tuning from cell search's six
/// central blocks to its cell's bandwidth).
pub fn set_rx_model(
    sim: &mut Simulation,
    channel: ObjectId,
    phy: ObjectId,
    model: Rc<SpectrumModel>,
) -> Result<(), SpectrumChannelError> {
    let c = channel_core(sim, channel)?;
    if c.single && c.endpoints.iter().any(|e| e.phy != phy && *e.rx_model != *model) {
        return Err(SpectrumChannelError::OtherModel { channel });
    }
    let e = c
        .endpoints
        .iter_mut()
        .find(|e| e.phy == phy)
        .ok_or(SpectrumChannelError::NotAttached { channel, phy })?;
    e.rx_model = model;
    Ok(())
}

/// The gain (dB) of antenna `antenna` towards `to` from `from` (0 without an antenna).
fn antenna_gain(
    sim: &Simulation,
    antenna: Option<ObjectId>,
    from: iodsim_core::attribute::Vector,
    to: iodsim_core::attribute::Vector,
) -> Result<f64, SpectrumChannelError> {
    let Some(a) = antenna else { return Ok(0.0) };
    let model = sim
        .get_as::<dyn AntennaModel>(a)
        .map_err(|error| SpectrumChannelError::Antenna { antenna: a, error })?;
    Ok(Angles::between(from, to).map_or(0.0, |angles| model.gain_db(angles)))
}

/// `psd` over `to`'s bands (ns-3 `SpectrumConverter`): each band takes the densities of the
/// bands it overlaps, weighted by the share of its width they cover.
pub fn convert(psd: &SpectrumValue, to: &Rc<SpectrumModel>) -> SpectrumValue {
    convert_scaled(psd, 1.0, to)
}

/// `psd` times `k` over `to`'s bands, in one pass (one allocation per arrival).
fn convert_scaled(psd: &SpectrumValue, k: f64, to: &Rc<SpectrumModel>) -> SpectrumValue {
    if Rc::ptr_eq(psd.model(), to) || **psd.model() == **to {
        return SpectrumValue { model: Rc::clone(to), values: psd.values().iter().map(|v| v * k).collect() };
    }
    let from = psd.model().bands();
    let values = to
        .bands()
        .iter()
        .map(|t| {
            from.iter()
                .zip(psd.values())
                .map(|(f, v)| {
                    let overlap = (f.fh.min(t.fh) - f.fl.max(t.fl)).max(0.0);
                    v * k * (overlap / t.width()).min(1.0)
                })
                .sum()
        })
        .collect();
    SpectrumValue { model: Rc::clone(to), values }
}

/// Sends `tx` from the attached PHY `sender` (ns-3 `StartTx`): schedules its arrival at every
/// other PHY whose model it overlaps and whose link loses no more than `MaxLossDb`. Returns how
/// many arrivals were scheduled. Every link is evaluated first: on error nothing is sent.
pub fn transmit(
    sim: &mut Simulation,
    channel: ObjectId,
    sender: ObjectId,
    tx: &SpectrumTx,
) -> Result<usize, SpectrumChannelError> {
    // The endpoints and buffers leave the channel while the links are evaluated (the loss and
    // delay models need the simulation), and come back whatever the outcome.
    let c = channel_core(sim, channel)?;
    let links = Links {
        channel,
        endpoints: std::mem::take(&mut c.endpoints),
        loss: c.loss,
        spectrum_loss: c.spectrum_loss,
        delay: c.delay,
        max_loss_db: c.max_loss_db,
        single: c.single,
    };
    let mut arrivals = std::mem::take(&mut c.arrivals);
    let evaluated = links.arrivals(sim, sender, tx, &mut arrivals);
    let c = channel_core(sim, channel)?;
    c.endpoints = links.endpoints;
    if let Err(e) = evaluated {
        arrivals.clear();
        c.arrivals = arrivals;
        return Err(e);
    }
    let n = arrivals.len();
    arrivals.sort_by_key(|a| a.delay);
    // Parked in the channel until due, so each event is a plain call (no boxed closure).
    let mut due = std::mem::take(&mut c.due);
    for a in arrivals.drain(..) {
        let arrival = SpectrumArrival {
            channel,
            sender,
            psd: a.psd,
            duration: tx.duration,
            payload: Rc::clone(&tx.payload),
        };
        let pending = Pending { deliver: a.deliver, phy: a.phy, arrival };
        let slot = match c.free_slots.pop() {
            Some(k) => {
                c.pending[k] = Some(pending);
                k
            }
            None => {
                c.pending.push(Some(pending));
                c.pending.len() - 1
            }
        };
        due.push((a.context, a.delay, slot as u64));
    }
    c.arrivals = arrivals;
    for &(context, delay, slot) in &due {
        sim.schedule_call_with_context(context, delay, deliver_pending, channel, slot)
            .expect("delays were checked to be >= 0");
    }
    due.clear();
    channel_core(sim, channel)?.due = due;
    Ok(n)
}

/// One receiver's copy of a transmission, before it is scheduled.
#[derive(Debug)]
struct Arrival {
    phy: ObjectId,
    deliver: fn(&mut Simulation, ObjectId, SpectrumArrival),
    context: u32,
    delay: Time,
    psd: SpectrumValue,
}

/// What [`transmit`] evaluates links with, taken out of the channel.
struct Links {
    channel: ObjectId,
    endpoints: Vec<SpectrumEndpoint>,
    loss: Option<ObjectId>,
    spectrum_loss: Option<ObjectId>,
    delay: Option<ObjectId>,
    max_loss_db: f64,
    single: bool,
}

impl Links {
    /// The arrivals of `tx` from `sender`, in attachment order.
    fn arrivals(
        &self,
        sim: &mut Simulation,
        sender: ObjectId,
        tx: &SpectrumTx,
        out: &mut Vec<Arrival>,
    ) -> Result<(), SpectrumChannelError> {
        let Some(from) = self.endpoints.iter().find(|e| e.phy == sender) else {
            return Err(SpectrumChannelError::NotAttached { channel: self.channel, phy: sender });
        };
        if self.single && **tx.psd.model() != *from.rx_model {
            return Err(SpectrumChannelError::OtherModel { channel: self.channel });
        }
        let from_at = position_of(sim, from.mobility)
            .map_err(|error| SpectrumChannelError::Propagation { receiver: sender, error })?;
        for r in &self.endpoints {
            let Some(deliver) = r.deliver else { continue };
            if r.phy == sender || !tx.psd.model().overlaps(&r.rx_model) {
                continue;
            }
            let propagation = |error| SpectrumChannelError::Propagation { receiver: r.phy, error };
            let rx_at = position_of(sim, r.mobility).map_err(propagation)?;
            let receiver = (r.phy, r.mobility, r.antenna, rx_at);
            let Some(psd) = self.received(sim, from, from_at, receiver, &tx.psd, &r.rx_model)? else {
                continue;
            };
            let at = (from_at, rx_at);
            let delay = match self.delay {
                Some(d) => {
                    propagation_delay_between(sim, d, from.mobility, r.mobility, at).map_err(propagation)?
                }
                None => Time::ZERO,
            };
            if delay.is_negative() {
                let reason = format!("the delay model gave a negative delay ({delay})");
                return Err(propagation(PropagationError::Invalid {
                    model: "ns3::PropagationDelayModel",
                    reason,
                }));
            }
            let context = r.node.map_or(NO_CONTEXT, ObjectId::index);
            out.push(Arrival { phy: r.phy, deliver, context, delay, psd });
        }
        Ok(())
    }

    /// What a signal of `psd` from `from` (at `from_at`) becomes at a receiver (its PHY, mobility,
    /// antenna and position) over its bands `rx_model`: the antenna gains, the loss chain, the
    /// frequency-dependent loss; `None` beyond `MaxLossDb`.
    fn received(
        &self,
        sim: &mut Simulation,
        from: &SpectrumEndpoint,
        from_at: iodsim_core::attribute::Vector,
        (rx_phy, rx_mobility, rx_antenna, rx_at): (
            ObjectId,
            ObjectId,
            Option<ObjectId>,
            iodsim_core::attribute::Vector,
        ),
        psd: &SpectrumValue,
        rx_model: &Rc<SpectrumModel>,
    ) -> Result<Option<SpectrumValue>, SpectrumChannelError> {
        let propagation = |error| SpectrumChannelError::Propagation { receiver: rx_phy, error };
        let at = (from_at, rx_at);
        let mut gain_db =
            antenna_gain(sim, from.antenna, at.0, at.1)? + antenna_gain(sim, rx_antenna, at.1, at.0)?;
        if let Some(loss) = self.loss {
            gain_db +=
                calc_rx_power_between(sim, loss, 0.0, from.mobility, rx_mobility, at).map_err(propagation)?;
        }
        if -gain_db > self.max_loss_db {
            return Ok(None);
        }
        let mut out = convert_scaled(psd, 10f64.powf(gain_db / 10.0), rx_model);
        if let Some(model) = self.spectrum_loss {
            let m = sim.get_as_mut::<dyn SpectrumPropagationLossModel>(model).map_err(|error| {
                let reason = error.to_string();
                propagation(PropagationError::Invalid { model: "ns3::SpectrumPropagationLossModel", reason })
            })?;
            m.apply(out.values_mut(), rx_model, at.0, at.1);
        }
        Ok(Some(out))
    }
}

/// An arrival waiting for its time.
#[derive(Debug)]
struct Pending {
    deliver: fn(&mut Simulation, ObjectId, SpectrumArrival),
    phy: ObjectId,
    arrival: SpectrumArrival,
}

fn deliver_pending(sim: &mut Simulation, channel: ObjectId, slot: u64) {
    let Ok(c) = channel_core(sim, channel) else { return };
    let Some(p) = c.pending.get_mut(slot as usize).and_then(Option::take) else { return };
    c.free_slots.push(slot as usize);
    (p.deliver)(sim, p.phy, p.arrival);
}

/// A channel's links evaluated to any point, without sending anything (radio environment
/// maps): the channel's endpoints, loss models and `MaxLossDb` as they are when made.
pub struct LinkProbe {
    links: Links,
}

impl LinkProbe {
    /// A probe of `channel`.
    pub fn new(sim: &mut Simulation, channel: ObjectId) -> Result<LinkProbe, SpectrumChannelError> {
        let c = channel_core(sim, channel)?;
        let links = Links {
            channel,
            endpoints: c.endpoints.clone(),
            loss: c.loss,
            spectrum_loss: c.spectrum_loss,
            delay: c.delay,
            max_loss_db: c.max_loss_db,
            single: c.single,
        };
        Ok(LinkProbe { links })
    }

    /// The attached PHYs.
    pub fn endpoints(&self) -> &[SpectrumEndpoint] {
        &self.links.endpoints
    }

    /// What `psd` sent by endpoint `from` becomes at the position of mobility model `at`
    /// (isotropic) over `rx_model`'s bands; `None` beyond `MaxLossDb`.
    pub fn received(
        &self,
        sim: &mut Simulation,
        from: &SpectrumEndpoint,
        psd: &SpectrumValue,
        at: ObjectId,
        rx_model: &Rc<SpectrumModel>,
    ) -> Result<Option<SpectrumValue>, SpectrumChannelError> {
        let from_at = position_of(sim, from.mobility)
            .map_err(|error| SpectrumChannelError::Propagation { receiver: from.phy, error })?;
        let rx_at = position_of(sim, at)
            .map_err(|error| SpectrumChannelError::Propagation { receiver: at, error })?;
        self.links.received(sim, from, from_at, (at, at, None, rx_at), psd, rx_model)
    }
}

impl fmt::Debug for LinkProbe {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LinkProbe").field("channel", &self.links.channel).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lte::spectrum::{noise_psd, rb_spectrum_model, tx_psd};
    use crate::mobility::MobilityModel;
    use iodsim_core::attribute::Vector;
    use std::cell::RefCell;

    thread_local! {
        static HEARD: RefCell<Vec<(ObjectId, Time, SpectrumValue)>> = const { RefCell::new(Vec::new()) };
    }

    fn heard(sim: &mut Simulation, phy: ObjectId, rx: SpectrumArrival) {
        HEARD.with(|h| h.borrow_mut().push((phy, sim.now(), rx.psd)));
    }

    fn node_at(sim: &mut Simulation, p: Vector) -> ObjectId {
        let id = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
        let now = sim.now();
        sim.get_as_mut::<dyn MobilityModel>(id).unwrap().set_position(now, p);
        id
    }

    fn endpoint(m: ObjectId, model: &Rc<SpectrumModel>, antenna: Option<ObjectId>) -> SpectrumEndpoint {
        SpectrumEndpoint {
            phy: m,
            mobility: m,
            node: None,
            device: None,
            antenna,
            rx_model: Rc::clone(model),
            deliver: Some(heard),
        }
    }

    /// One eNB (30 dBm over 25 RB at 2.12 GHz) and one UE 1 km away under Friis: the received
    /// PSD and the SINR per block against the hand computation. Friis at 2.12 GHz, 1 km:
    /// 20·log10(4π·1000/λ) = 98.97 dB; per block 30 − 13.98 (a 25th of the power) − 98.97 =
    /// −82.95 dBm; noise per block at NF 9 dB −174 + 9 + 52.55 = −112.45 dBm; SINR 29.50 dB.
    /// Arrival after 1000 m / c = 3.336 µs.
    #[test]
    fn friis_link_gives_the_hand_computed_psd_and_sinr() {
        HEARD.with(|h| h.borrow_mut().clear());
        let mut sim = Simulation::new();
        let loss =
            sim.create_by_name("ns3::FriisPropagationLossModel", &[("Frequency", 2.12e9.into())]).unwrap();
        let delay = sim.create_by_name("ns3::ConstantSpeedPropagationDelayModel", &[]).unwrap();
        let channel = MultiModelSpectrumChannel::with_models(&mut sim, loss, delay).unwrap();
        let model = rb_spectrum_model(100, 25).unwrap();
        let enb = node_at(&mut sim, Vector::new(0.0, 0.0, 0.0));
        let ue = node_at(&mut sim, Vector::new(1000.0, 0.0, 0.0));
        attach(&mut sim, channel, endpoint(enb, &model, None)).unwrap();
        attach(&mut sim, channel, endpoint(ue, &model, None)).unwrap();
        let psd = tx_psd(&model, 30.0, &(0..25).collect::<Vec<_>>()).unwrap();
        let tx = SpectrumTx { psd, duration: Time::from_millis(1), payload: Rc::new(()) };
        assert_eq!(transmit(&mut sim, channel, enb, &tx).unwrap(), 1);
        sim.run().unwrap();
        let (phy, t, rx) = HEARD.with(|h| h.borrow()[0].clone());
        assert_eq!((phy, t), (ue, Time::from_nanos(3336)));
        let lambda = 299_792_458.0 / 2.12e9;
        let friis_db = 20.0 * (4.0 * std::f64::consts::PI * 1000.0 / lambda).log10();
        let per_rb_dbm = 10.0 * (rx.values()[0] * 180e3 * 1e3).log10();
        assert!((per_rb_dbm - (30.0 - 10.0 * 25f64.log10() - friis_db)).abs() < 1e-9, "{per_rb_dbm}");
        let sinr = rx.div(&noise_psd(&model, 9.0)).unwrap();
        let sinr_db = 10.0 * sinr.values()[12].log10();
        assert!((sinr_db - 29.497).abs() < 0.01, "{sinr_db}");
    }

    /// Antennas add their gains; MaxLossDb drops weak links; a receiver on another band hears
    /// nothing; a narrower receive model gets the overlapping share.
    #[test]
    fn antennas_max_loss_and_models() {
        HEARD.with(|h| h.borrow_mut().clear());
        let mut sim = Simulation::new();
        let channel = MultiModelSpectrumChannel::create(&mut sim, &[]).unwrap();
        let model = rb_spectrum_model(100, 6).unwrap();
        let far_band = rb_spectrum_model(18100, 6).unwrap();
        let half = Rc::new(SpectrumModel::from_centres(&[model.bands()[0].fc], 90e3));
        let sector =
            sim.create_by_name("ns3::ParabolicAntennaModel", &[("Orientation", 90.0.into())]).unwrap();
        let a = node_at(&mut sim, Vector::new(0.0, 0.0, 0.0));
        let b = node_at(&mut sim, Vector::new(10.0, 0.0, 0.0));
        let c = node_at(&mut sim, Vector::new(0.0, 10.0, 0.0));
        let d = node_at(&mut sim, Vector::new(5.0, 5.0, 0.0));
        attach(&mut sim, channel, endpoint(a, &model, Some(sector))).unwrap();
        attach(&mut sim, channel, endpoint(b, &model, None)).unwrap();
        attach(&mut sim, channel, endpoint(c, &model, None)).unwrap();
        attach(&mut sim, channel, endpoint(d, &far_band, None)).unwrap();
        let e = node_at(&mut sim, Vector::new(0.0, 10.0, 0.0));
        attach(&mut sim, channel, endpoint(e, &half, None)).unwrap();
        let psd = tx_psd(&model, 30.0, &(0..6).collect::<Vec<_>>()).unwrap();
        let tx = SpectrumTx { psd: psd.clone(), duration: Time::from_millis(1), payload: Rc::new(()) };
        assert_eq!(transmit(&mut sim, channel, a, &tx).unwrap(), 3, "b, c and e; d is on another band");
        sim.run().unwrap();
        let got: Vec<(ObjectId, f64)> =
            HEARD.with(|h| h.borrow().iter().map(|(p, _, v)| (*p, v.values()[0])).collect());
        let v0 = psd.values()[0];
        let find = |p: ObjectId| got.iter().find(|(q, _)| *q == p).unwrap().1;
        assert!((find(c) - v0).abs() < 1e-18, "c is on the sector's axis: 0 dB");
        assert!((find(b) - v0 * 0.01).abs() < 1e-18, "b is 90 degrees off: the 20 dB floor");
        assert!((find(e) - v0).abs() < 1e-18, "a band inside a block keeps its density");
        sim.get_as_mut::<dyn SpectrumChannel>(channel).unwrap().core_mut().max_loss_db = 10.0;
        assert_eq!(transmit(&mut sim, channel, a, &tx).unwrap(), 2, "b loses 20 dB");
        let single = SingleModelSpectrumChannel::create(&mut sim, &[]).unwrap();
        attach(&mut sim, single, endpoint(a, &model, None)).unwrap();
        let err = attach(&mut sim, single, endpoint(d, &far_band, None)).unwrap_err();
        assert_eq!(err, SpectrumChannelError::OtherModel { channel: single });
        assert!(err.to_string().contains("MultiModelSpectrumChannel"));
    }
}
