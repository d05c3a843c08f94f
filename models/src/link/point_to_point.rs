//! `ns3::PointToPointNetDevice` and `ns3::PointToPointChannel`: a full-duplex serial link with a
//! data rate, a propagation delay and PPP framing.

use super::queue::DropTailQueue;
use super::{
    add_device, deliver_up, enqueue_or_drop, lost_on_receive, Channel, DeviceCore, LinkError, NetDevice,
    PacketType, Received, CHANNEL_LIST,
};
use crate::network::headers::{ether_type, ppp_protocol, PppHeader};
use crate::network::{Mac48Address, Packet};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    register_type, AttrInput, AttrKind, DataRate, Object, ObjectId, ObjectType, Simulation, Time,
};

/// A point-to-point device: frames are serialised at `DataRate`, wait `InterframeGap`, and
/// arrive at the peer after the channel's `Delay`.
#[derive(Debug)]
pub struct PointToPointNetDevice {
    core: DeviceCore,
    data_rate: DataRate,
    interframe_gap: Time,
    queue: Option<ObjectId>,
    receive_error_model: Option<ObjectId>,
    transmitting: bool,
}

impl Default for PointToPointNetDevice {
    fn default() -> Self {
        PointToPointNetDevice {
            core: DeviceCore::default(),
            data_rate: DataRate::from_bps(32768),
            interframe_gap: Time::ZERO,
            queue: None,
            receive_error_model: None,
            transmitting: false,
        }
    }
}

impl Object for PointToPointNetDevice {}

impl ObjectType for PointToPointNetDevice {
    const NAME: &'static str = "ns3::PointToPointNetDevice";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A point-to-point device with PPP framing.")
            .group("PointToPoint")
            .parent::<dyn NetDevice>()
            .implements::<dyn NetDevice>(|d| d, |d| d)
            .declare(|t| crate::link::mtu_attribute(t, 1500))
            .attr_text(
                "DataRate",
                "Rate at which frames are sent.",
                AttrKind::DataRate,
                "32768bps",
                |d| d.data_rate,
                |d, v| d.data_rate = v,
            )
            .attr_text(
                "InterframeGap",
                "Idle time after each frame.",
                AttrKind::time().min(0.0),
                "0s",
                |d| d.interframe_gap,
                |d, v| d.interframe_gap = v,
            )
            .pointer(
                "TxQueue",
                "The transmit queue.",
                "ns3::DropTailQueue<Packet>",
                |d| d.queue,
                |d, v| d.queue = v,
            )
            .pointer(
                "ReceiveErrorModel",
                "Decides which received frames are lost.",
                "ns3::ErrorModel",
                |d| d.receive_error_model,
                |d, v| d.receive_error_model = v,
            )
    }
}
register_type!(PointToPointNetDevice);

impl NetDevice for PointToPointNetDevice {
    fn core(&self) -> &DeviceCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut DeviceCore {
        &mut self.core
    }
    fn is_broadcast(&self) -> bool {
        false
    }
    fn needs_arp(&self) -> bool {
        false
    }

    fn send(
        &mut self,
        me: ObjectId,
        sim: &mut Simulation,
        mut packet: Packet,
        _to: Mac48Address,
        protocol: u16,
    ) -> bool {
        let now = sim.now();
        if packet.len() > usize::from(self.core.mtu) || self.core.channel.is_none() {
            self.core.mac_tx_drop.fire(now, &packet);
            return false;
        }
        let ppp = match protocol {
            ether_type::IPV4 => ppp_protocol::IPV4,
            ether_type::IPV6 => ppp_protocol::IPV6,
            other => other,
        };
        packet.push_header(&PppHeader { protocol: ppp });
        self.core.mac_tx.fire(now, &packet);
        if !self.transmitting {
            self.transmit_start(me, sim, packet);
            return true;
        }
        enqueue_or_drop(sim, self.queue, &mut self.core, packet)
    }
}

impl PointToPointNetDevice {
    /// The link rate.
    pub fn data_rate(&self) -> DataRate {
        self.data_rate
    }

    fn transmit_start(&mut self, me: ObjectId, sim: &mut Simulation, packet: Packet) {
        let now = sim.now();
        self.transmitting = true;
        self.core.phy_tx_begin.fire(now, &packet);
        self.core.sniffer.fire(now, &packet);
        self.core.promisc_sniffer.fire(now, &packet);
        let tx = self.data_rate.tx_time(packet.len() as u64);
        let busy_for = tx + self.interframe_gap;
        sim.schedule(busy_for, move |s| Self::transmit_complete(s, me)).expect("non-negative delay");
        let Some(channel) = self.core.channel else { return };
        let Ok(ch) = sim.get::<PointToPointChannel>(channel) else { return };
        let (delay, peer) = (ch.delay, ch.devices.iter().copied().find(|d| *d != me));
        if let Some(peer) = peer {
            let context = sim
                .get_as::<dyn NetDevice>(peer)
                .ok()
                .and_then(|d| d.core().node)
                .map_or(iodsim_core::sim::NO_CONTEXT, |n| n.index());
            sim.schedule_with_context(context, tx + delay, move |s| Self::receive(s, peer, packet))
                .expect("non-negative delay");
        }
    }

    fn transmit_complete(sim: &mut Simulation, me: ObjectId) {
        let _ = sim.with::<PointToPointNetDevice, _>(me, |d, sim| {
            d.transmitting = false;
            let now = sim.now();
            let next =
                d.queue.and_then(|q| sim.get_mut::<DropTailQueue>(q).ok()).and_then(|q| q.dequeue(now));
            if let Some(p) = next {
                d.transmit_start(me, sim, p);
            }
        });
    }

    fn receive(sim: &mut Simulation, me: ObjectId, mut packet: Packet) {
        let now = sim.now();
        let model = sim.get::<PointToPointNetDevice>(me).ok().and_then(|d| d.receive_error_model);
        let lost = lost_on_receive(sim, model, &packet);
        let Ok(d) = sim.get_mut::<PointToPointNetDevice>(me) else { return };
        if lost {
            d.core.rx_drop.fire(now, &packet);
            return;
        }
        d.core.phy_rx_end.fire(now, &packet);
        d.core.sniffer.fire(now, &packet);
        d.core.promisc_sniffer.fire(now, &packet);
        let Ok(ppp) = packet.pop_header::<PppHeader>() else {
            d.core.rx_drop.fire(now, &packet);
            return;
        };
        let protocol = match ppp.protocol {
            ppp_protocol::IPV4 => ether_type::IPV4,
            ppp_protocol::IPV6 => ether_type::IPV6,
            other => other,
        };
        d.core.mac_rx.fire(now, &packet);
        let address = d.core.address;
        deliver_up(
            sim,
            Received {
                device: me,
                packet,
                protocol,
                from: Mac48Address::default(),
                to: address,
                packet_type: PacketType::Host,
            },
        );
    }
}

/// A point-to-point channel: two devices and a propagation delay.
#[derive(Debug, Default)]
pub struct PointToPointChannel {
    devices: Vec<ObjectId>,
    delay: Time,
}

impl Object for PointToPointChannel {}

impl Channel for PointToPointChannel {
    fn devices(&self) -> &[ObjectId] {
        &self.devices
    }
}

impl ObjectType for PointToPointChannel {
    const NAME: &'static str = "ns3::PointToPointChannel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A full-duplex link between two point-to-point devices.")
            .group("PointToPoint")
            .parent::<dyn Channel>()
            .implements::<dyn Channel>(|c| c, |c| c)
            .attr_text(
                "Delay",
                "Propagation delay.",
                AttrKind::time().min(0.0),
                "0s",
                |c| c.delay,
                |c, v| c.delay = v,
            )
    }
}
register_type!(PointToPointChannel);

/// Links node `a` and node `b` with a new point-to-point channel and one device on each (ns-3
/// `PointToPointHelper::Install`); attributes (any input form) go to both devices and to the
/// channel. Returns `(device on a, device on b, channel)`.
pub fn install_point_to_point(
    sim: &mut Simulation,
    a: ObjectId,
    b: ObjectId,
    device_attrs: &[(&str, AttrInput<'_>)],
    channel_attrs: &[(&str, AttrInput<'_>)],
) -> Result<(ObjectId, ObjectId, ObjectId), LinkError> {
    let channel = sim.create_with::<PointToPointChannel>(channel_attrs)?.id();
    sim.push_root(CHANNEL_LIST, channel);
    let mut devices = [ObjectId::NONE; 2];
    for (slot, node) in devices.iter_mut().zip([a, b]) {
        let queue = sim.create::<DropTailQueue>()?.id();
        let dev = sim.create_with::<PointToPointNetDevice>(device_attrs)?.id();
        let d = sim.get_mut::<PointToPointNetDevice>(dev)?;
        d.queue = Some(queue);
        d.core.channel = Some(channel);
        add_device(sim, node, dev)?;
        sim.get_mut::<PointToPointChannel>(channel)?.devices.push(dev);
        *slot = dev;
    }
    Ok((devices[0], devices[1], channel))
}
