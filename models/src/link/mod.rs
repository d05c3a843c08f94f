//! The link layer: the `ns3::NetDevice` and `ns3::Channel` interfaces, drop-tail queues, error
//! models, the wired devices IoD-Sim uses: point-to-point (EPC links) and CSMA (the "Internet"
//! backbone), and the virtual device of the EPC's TUN ([`virtual_device`]).
//!
//! A device belongs to a node (`DeviceList`) and to a channel (`ChannelList`). Sending goes
//! through the device's transmit queue; the channel delivers to the other end after the
//! transmission and propagation delays; the receiving device hands the packet to the protocol
//! handlers its node registered for the packet's protocol number ([`deliver_up`]).

mod csma;
mod error_model;
mod point_to_point;
mod queue;
#[cfg(test)]
mod tests;
pub mod virtual_device;

pub use csma::{install_csma, CsmaChannel, CsmaNetDevice};
pub use error_model::{ErrorModel, ErrorUnit, ListErrorModel, RateErrorModel};
pub use point_to_point::{install_point_to_point, PointToPointChannel, PointToPointNetDevice};
pub use queue::{DropTailQueue, QueueSize};

use crate::network::{Mac48Address, Packet};
use crate::node::Node;
use iodsim_core::attribute::{AttrKind, Unit};
use iodsim_core::registry::{FactoryError, TypeBuilder};
use iodsim_core::{register_interface, Object, ObjectError, ObjectId, Simulation, TracedCallback};
use std::fmt;

/// Why devices could not be installed.
#[derive(Clone, Debug, PartialEq)]
pub enum LinkError {
    /// A device, channel or queue could not be created.
    Factory(FactoryError),
    /// A node or device cannot be reached.
    Object(ObjectError),
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinkError::Factory(e) => write!(f, "{e}"),
            LinkError::Object(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for LinkError {}

impl From<FactoryError> for LinkError {
    fn from(e: FactoryError) -> Self {
        LinkError::Factory(e)
    }
}
impl From<ObjectError> for LinkError {
    fn from(e: ObjectError) -> Self {
        LinkError::Object(e)
    }
}

/// A handler a node registered for a protocol number (ns-3 `Node::RegisterProtocolHandler`):
/// `deliver(sim, target, frame)` is called for each matching frame.
#[derive(Clone, Copy, Debug)]
pub struct ProtocolHandler {
    /// EtherType to receive; 0 receives every protocol.
    pub protocol: u16,
    /// Only frames from this device; `None` for every device.
    pub device: Option<ObjectId>,
    /// The object that handles them (an IPv4 stack, an ARP cache, an application).
    pub target: ObjectId,
    /// What to call.
    pub deliver: fn(&mut Simulation, ObjectId, Received),
}

impl ProtocolHandler {
    /// Whether this handler takes frames of `protocol` received by `device`.
    pub fn accepts(&self, protocol: u16, device: ObjectId) -> bool {
        (self.protocol == 0 || self.protocol == protocol) && self.device.is_none_or(|d| d == device)
    }
}

/// Config root listing every channel in creation order (`/ChannelList/0/...`).
pub const CHANNEL_LIST: &str = "ChannelList";

/// How a received frame was addressed, relative to the receiving device (ns-3 `PacketType`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PacketType {
    /// To this device.
    Host,
    /// To everyone.
    Broadcast,
    /// To a group.
    Multicast,
    /// To another device (seen only in promiscuous mode).
    OtherHost,
}

impl PacketType {
    /// How `to` relates to a device whose address is `me`.
    pub fn classify(to: Mac48Address, me: Mac48Address) -> PacketType {
        if to == me {
            PacketType::Host
        } else if to.is_broadcast() {
            PacketType::Broadcast
        } else if to.is_group() {
            PacketType::Multicast
        } else {
            PacketType::OtherHost
        }
    }
}

/// A frame handed up by a device.
#[derive(Clone, Debug)]
pub struct Received {
    /// The receiving device.
    pub device: ObjectId,
    /// The payload (link headers removed).
    pub packet: Packet,
    /// EtherType of the payload (0x0800 IPv4, 0x0806 ARP).
    pub protocol: u16,
    /// Sender's address.
    pub from: Mac48Address,
    /// Destination address of the frame.
    pub to: Mac48Address,
    /// How it was addressed.
    pub packet_type: PacketType,
}

/// What every device has: its node, index, address, MTU and the ns-3 device trace sources.
#[derive(Debug)]
pub struct DeviceCore {
    /// The node it is installed on.
    pub node: Option<ObjectId>,
    /// Its index in the node's `DeviceList`.
    pub if_index: u32,
    /// Its MAC address.
    pub address: Mac48Address,
    /// Largest payload (bytes).
    pub mtu: u16,
    /// The channel it is attached to.
    pub channel: Option<ObjectId>,
    /// A packet was accepted for transmission (`MacTx`).
    pub mac_tx: TracedCallback<Packet>,
    /// A packet was dropped before transmission (`MacTxDrop`).
    pub mac_tx_drop: TracedCallback<Packet>,
    /// A packet was handed up (`MacRx`).
    pub mac_rx: TracedCallback<Packet>,
    /// A received packet was dropped (`MacRxDrop` / `PhyRxDrop`).
    pub rx_drop: TracedCallback<Packet>,
    /// A frame, with its link header, started on the wire (`PhyTxBegin`).
    pub phy_tx_begin: TracedCallback<Packet>,
    /// A frame, with its link header, was received whole (`PhyRxEnd`).
    pub phy_rx_end: TracedCallback<Packet>,
    /// Every frame sent or received by this device, with its link header (`Sniffer`).
    pub sniffer: TracedCallback<Packet>,
    /// Every frame on the medium this device sees, also those for others (`PromiscSniffer`).
    pub promisc_sniffer: TracedCallback<Packet>,
}

impl Default for DeviceCore {
    fn default() -> Self {
        DeviceCore {
            node: None,
            if_index: 0,
            address: Mac48Address::default(),
            mtu: 1500,
            channel: None,
            mac_tx: TracedCallback::default(),
            mac_tx_drop: TracedCallback::default(),
            mac_rx: TracedCallback::default(),
            rx_drop: TracedCallback::default(),
            phy_tx_begin: TracedCallback::default(),
            phy_rx_end: TracedCallback::default(),
            sniffer: TracedCallback::default(),
            promisc_sniffer: TracedCallback::default(),
        }
    }
}

/// A network device (ns-3 `ns3::NetDevice`).
pub trait NetDevice: Object {
    /// The shared part.
    fn core(&self) -> &DeviceCore;
    /// The shared part, mutably.
    fn core_mut(&mut self) -> &mut DeviceCore;
    /// Queues `packet` for `to` with EtherType `protocol`; false if it was dropped (queue full,
    /// too large, not attached). `me` is this device's id.
    fn send(
        &mut self,
        me: ObjectId,
        sim: &mut Simulation,
        packet: Packet,
        to: Mac48Address,
        protocol: u16,
    ) -> bool;
    /// Whether the link supports broadcast (false for point-to-point in ns-3's sense of ARP).
    fn is_broadcast(&self) -> bool {
        true
    }
    /// Whether frames need link-layer address resolution (ARP).
    fn needs_arp(&self) -> bool {
        true
    }
    /// The broadcast address of the link.
    fn broadcast_address(&self) -> Mac48Address {
        Mac48Address::BROADCAST
    }
}

/// The `Mtu` attribute, which each device type declares with its own default as in ns-3 (1500
/// bytes for CSMA and point-to-point, 2296 for Wi-Fi, 65535 for the loopback device).
pub(crate) fn mtu_attribute<T: NetDevice + iodsim_core::ObjectType>(
    t: TypeBuilder<T>,
    default: u16,
) -> TypeBuilder<T> {
    t.attr(
        "Mtu",
        "Largest payload the device carries.",
        AttrKind::uint16(Unit::Byte).min(68.0),
        default,
        |d| d.core().mtu,
        |d, v| d.core_mut().mtu = v,
    )
}

fn describe_net_device(t: TypeBuilder<dyn NetDevice>) -> TypeBuilder<dyn NetDevice> {
    t.help("A network device of a node.")
        .group("Network")
        .attr_read_only(
            "IfIndex",
            "Index of the device in its node's DeviceList.",
            AttrKind::uint32(Unit::Dimensionless),
            |d| d.core().if_index,
        )
        .pointer(
            "Channel",
            "The channel the device is attached to.",
            "ns3::Channel",
            |d| d.core().channel,
            |d, v| d.core_mut().channel = v,
        )
        .trace("MacTx", "A packet was accepted for transmission.", |d| &mut d.core_mut().mac_tx)
        .trace("MacTxDrop", "A packet was dropped before transmission.", |d| &mut d.core_mut().mac_tx_drop)
        .trace("MacRx", "A packet was received and handed up.", |d| &mut d.core_mut().mac_rx)
        .trace("PhyRxDrop", "A received frame was dropped (error model, not for us, device disabled).", |d| {
            &mut d.core_mut().rx_drop
        })
        .trace("PhyTxBegin", "A frame started on the wire.", |d| &mut d.core_mut().phy_tx_begin)
        .trace("PhyRxEnd", "A frame was received whole.", |d| &mut d.core_mut().phy_rx_end)
        .trace("Sniffer", "Every frame this device sends or receives, link header included.", |d| {
            &mut d.core_mut().sniffer
        })
        .trace("PromiscSniffer", "Every frame the device sees on its medium.", |d| {
            &mut d.core_mut().promisc_sniffer
        })
}
register_interface!(dyn NetDevice, "ns3::NetDevice", describe_net_device);

/// A channel connecting devices (ns-3 `ns3::Channel`).
pub trait Channel: Object {
    /// The attached devices, in attachment order.
    fn devices(&self) -> &[ObjectId];
}

fn describe_channel(t: TypeBuilder<dyn Channel>) -> TypeBuilder<dyn Channel> {
    t.help("A medium connecting network devices.").group("Network").object_vec(
        "DeviceList",
        "The attached devices, in attachment order.",
        "ns3::NetDevice",
        |c| c.devices(),
    )
}
register_interface!(dyn Channel, "ns3::Channel", describe_channel);

/// Installs a device on a node: appends it to the node's `DeviceList` and gives it its index
/// and a fresh MAC address (ns-3's `Node::AddDevice` and the helpers' address allocation).
pub fn add_device(sim: &mut Simulation, node: ObjectId, device: ObjectId) -> Result<u32, ObjectError> {
    let address = Mac48Address::allocate(sim);
    add_device_with_address(sim, node, device, address)
}

/// [`add_device`] with a given address, allocating none (ns-3's loopback device has
/// `00:00:00:00:00:00` and takes no address from the allocator, so the devices after it keep
/// ns-3's numbering).
pub fn add_device_with_address(
    sim: &mut Simulation,
    node: ObjectId,
    device: ObjectId,
    address: Mac48Address,
) -> Result<u32, ObjectError> {
    let index = sim.get_as_mut::<Node>(node)?.add_device(device);
    let core = sim.get_as_mut::<dyn NetDevice>(device)?.core_mut();
    core.node = Some(node);
    core.if_index = index;
    core.address = address;
    Ok(index)
}

/// Sends through a device by id (the device is lent out for the call).
pub fn send(
    sim: &mut Simulation,
    device: ObjectId,
    packet: Packet,
    to: Mac48Address,
    protocol: u16,
) -> Result<bool, ObjectError> {
    sim.with_as::<dyn NetDevice, _>(device, |d, sim| d.send(device, sim, packet, to, protocol))
}

/// Queues a frame for later transmission; fires `MacTxDrop` and returns false if the queue is
/// full (or the device has none).
pub(crate) fn enqueue_or_drop(
    sim: &mut Simulation,
    queue: Option<ObjectId>,
    core: &mut DeviceCore,
    packet: Packet,
) -> bool {
    let now = sim.now();
    let accepted = queue
        .and_then(|q| sim.get_mut::<DropTailQueue>(q).ok())
        .is_some_and(|q| q.enqueue(now, packet.clone()));
    if !accepted {
        core.mac_tx_drop.fire(now, &packet);
    }
    accepted
}

/// Whether the receive error model of a device (if any) loses `frame`.
pub(crate) fn lost_on_receive(sim: &mut Simulation, error_model: Option<ObjectId>, frame: &Packet) -> bool {
    error_model.and_then(|m| sim.get_as_mut::<dyn ErrorModel>(m).ok()).is_some_and(|m| m.is_corrupt(frame))
}

/// Hands a received frame to the protocol handlers of the device's node.
pub fn deliver_up(sim: &mut Simulation, rx: Received) {
    let Some(node) = sim.get_as::<dyn NetDevice>(rx.device).ok().and_then(|d| d.core().node) else { return };
    let Ok(count) = sim.get_as::<Node>(node).map(|n| n.protocol_handlers().len()) else { return };
    // By index, not collected: a handler needs the simulation, and this runs for every frame.
    for k in 0..count {
        let Some(h) = sim.get_as::<Node>(node).ok().and_then(|n| n.protocol_handlers().get(k).copied())
        else {
            return;
        };
        if h.accepts(rx.protocol, rx.device) {
            (h.deliver)(sim, h.target, rx.clone());
        }
    }
}
