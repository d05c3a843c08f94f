//! `ns3::CsmaNetDevice` and `ns3::CsmaChannel`: a shared bus with carrier sense and binary
//! exponential backoff, Ethernet II framing (IoD-Sim's "Internet" backbone).

use super::queue::DropTailQueue;
use super::{
    add_device, deliver_up, enqueue_or_drop, lost_on_receive, Channel, DeviceCore, LinkError, NetDevice,
    PacketType, Received, CHANNEL_LIST,
};
use crate::network::headers::{EthernetHeader, EthernetTrailer};
use crate::network::{Mac48Address, Packet};
use iodsim_core::random::RandomVariable;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    register_type, AttrInput, AttrKind, DataRate, Object, ObjectId, ObjectType, Simulation, Time,
    TracedCallback,
};

/// ns-3's CSMA backoff: slots of 1 µs, at least 1, at most 1000, exponent capped at 10, at most
/// 1000 attempts.
const SLOT: Time = Time::from_micros(1);
const MIN_SLOTS: u32 = 1;
const MAX_SLOTS: u32 = 1000;
const CEILING: u32 = 10;
const MAX_RETRIES: u32 = 1000;

/// State of the bus.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BusState {
    Idle,
    Transmitting,
    Propagating,
}

/// A CSMA bus: one frame at a time, at `DataRate`, reaching every other device after `Delay`.
#[derive(Debug)]
pub struct CsmaChannel {
    devices: Vec<ObjectId>,
    data_rate: DataRate,
    delay: Time,
    state: BusState,
}

impl Default for CsmaChannel {
    fn default() -> Self {
        CsmaChannel {
            devices: Vec::new(),
            data_rate: DataRate::from_bps(u32::MAX as u64),
            delay: Time::ZERO,
            state: BusState::Idle,
        }
    }
}

impl Object for CsmaChannel {}

impl Channel for CsmaChannel {
    fn devices(&self) -> &[ObjectId] {
        &self.devices
    }
}

impl ObjectType for CsmaChannel {
    const NAME: &'static str = "ns3::CsmaChannel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A shared bus carrying one frame at a time.")
            .group("Csma")
            .parent::<dyn Channel>()
            .implements::<dyn Channel>(|c| c, |c| c)
            .attr_text(
                "DataRate",
                "Rate of the bus.",
                AttrKind::DataRate,
                "4294967295bps",
                |c| c.data_rate,
                |c, v| c.data_rate = v,
            )
            .attr_text(
                "Delay",
                "Propagation delay of the bus.",
                AttrKind::time().min(0.0),
                "0s",
                |c| c.delay,
                |c, v| c.delay = v,
            )
    }
}
register_type!(CsmaChannel);

impl CsmaChannel {
    /// Rate of the bus.
    pub fn data_rate(&self) -> DataRate {
        self.data_rate
    }
}

/// A CSMA device with Ethernet II framing.
#[derive(Debug)]
pub struct CsmaNetDevice {
    core: DeviceCore,
    queue: Option<ObjectId>,
    receive_error_model: Option<ObjectId>,
    interframe_gap: Time,
    send_enable: bool,
    receive_enable: bool,
    backoff: Option<RandomVariable>,
    /// The frame being sent or waiting for the bus, and its attempts so far.
    current: Option<(Packet, u32)>,
    backoff_drop: TracedCallback<Packet>,
}

impl Default for CsmaNetDevice {
    fn default() -> Self {
        CsmaNetDevice {
            core: DeviceCore::default(),
            queue: None,
            receive_error_model: None,
            interframe_gap: Time::ZERO,
            send_enable: true,
            receive_enable: true,
            backoff: None,
            current: None,
            backoff_drop: TracedCallback::default(),
        }
    }
}

impl Object for CsmaNetDevice {}

impl ObjectType for CsmaNetDevice {
    const NAME: &'static str = "ns3::CsmaNetDevice";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A CSMA device with Ethernet II framing, carrier sense and exponential backoff.")
            .group("Csma")
            .parent::<dyn NetDevice>()
            .implements::<dyn NetDevice>(|d| d, |d| d)
            .declare(|t| crate::link::mtu_attribute(t, 1500))
            .attr("SendEnable", "Whether the device sends.", AttrKind::Bool, true, |d| d.send_enable, |d, v| d.send_enable = v)
            .attr("ReceiveEnable", "Whether the device receives.", AttrKind::Bool, true, |d| d.receive_enable, |d, v| d.receive_enable = v)
            .attr_text("InterframeGap", "Idle time after each frame.", AttrKind::time().min(0.0), "0s", |d| d.interframe_gap, |d, v| d.interframe_gap = v)
            .attr_text(
                "Backoff",
                "Draws the backoff slots (uniform; the slot count is scaled to the current contention window).",
                AttrKind::Random,
                "ns3::UniformRandomVariable[Min=0.0|Max=1.0]",
                |d| d.backoff.clone().expect("set at construction"),
                |d, v| d.backoff = Some(v),
            )
            .pointer("TxQueue", "The transmit queue.", "ns3::DropTailQueue<Packet>", |d| d.queue, |d, v| d.queue = v)
            .pointer("ReceiveErrorModel", "Decides which received frames are lost.", "ns3::ErrorModel", |d| d.receive_error_model, |d, v| d.receive_error_model = v)
            .trace("MacTxBackoff", "A frame was dropped after too many backoff attempts.", |d| &mut d.backoff_drop)
    }
}
register_type!(CsmaNetDevice);

impl NetDevice for CsmaNetDevice {
    fn core(&self) -> &DeviceCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut DeviceCore {
        &mut self.core
    }

    fn send(
        &mut self,
        me: ObjectId,
        sim: &mut Simulation,
        mut packet: Packet,
        to: Mac48Address,
        protocol: u16,
    ) -> bool {
        let now = sim.now();
        if !self.send_enable || packet.len() > usize::from(self.core.mtu) || self.core.channel.is_none() {
            self.core.mac_tx_drop.fire(now, &packet);
            return false;
        }
        // Ethernet's minimum payload: 46 bytes, padded with zeros (as ns-3 pads).
        if packet.len() < 46 {
            packet.append_zeros(46 - packet.len());
        }
        packet.push_header(&EthernetHeader::new(self.core.address, to, protocol));
        packet.push_trailer(&EthernetTrailer::default());
        self.core.mac_tx.fire(now, &packet);
        if self.current.is_none() {
            self.current = Some((packet, 0));
            self.try_transmit(me, sim);
            return true;
        }
        enqueue_or_drop(sim, self.queue, &mut self.core, packet)
    }
}

impl CsmaNetDevice {
    /// Sends the current frame if the bus is idle, else backs off.
    fn try_transmit(&mut self, me: ObjectId, sim: &mut Simulation) {
        let now = sim.now();
        let Some(channel) = self.core.channel else { return };
        let Ok(bus) = sim.get_mut::<CsmaChannel>(channel) else { return };
        let Some((packet, attempts)) = self.current.as_mut() else { return };
        if bus.state != BusState::Idle {
            *attempts += 1;
            if *attempts > MAX_RETRIES {
                let (p, _) = self.current.take().expect("a current frame");
                self.backoff_drop.fire(now, &p);
                self.next_frame(me, sim);
                return;
            }
            let window = (1u64 << (*attempts).min(CEILING)) - 1;
            let max_slots = window.clamp(u64::from(MIN_SLOTS), u64::from(MAX_SLOTS));
            let u = self.backoff.as_mut().map_or(0.5, RandomVariable::value);
            let slots = u64::from(MIN_SLOTS) + (u * (max_slots - u64::from(MIN_SLOTS) + 1) as f64) as u64;
            sim.schedule(SLOT * slots as i64, move |s| Self::retry(s, me)).expect("positive delay");
            return;
        }
        bus.state = BusState::Transmitting;
        let tx = bus.data_rate.tx_time(packet.len() as u64);
        let packet = packet.clone();
        self.core.phy_tx_begin.fire(now, &packet);
        self.core.sniffer.fire(now, &packet);
        self.core.promisc_sniffer.fire(now, &packet);
        sim.schedule(tx, move |s| Self::transmit_end(s, me, channel, packet)).expect("non-negative delay");
    }

    fn retry(sim: &mut Simulation, me: ObjectId) {
        let _ = sim.with::<CsmaNetDevice, _>(me, |d, sim| d.try_transmit(me, sim));
    }

    /// The frame has left the device: the bus propagates it, then delivers it everywhere else.
    fn transmit_end(sim: &mut Simulation, me: ObjectId, channel: ObjectId, packet: Packet) {
        let Ok(bus) = sim.get_mut::<CsmaChannel>(channel) else { return };
        bus.state = BusState::Propagating;
        let delay = bus.delay;
        sim.schedule(delay, move |s| {
            let Ok(bus) = s.get_mut::<CsmaChannel>(channel) else { return };
            bus.state = BusState::Idle;
            // Every other device receives at the same instant: in this one event (ns-3 schedules
            // one event per device; the order, attachment order, is the same). By index, as the
            // receivers need the simulation.
            for k in 0..bus.devices.len() {
                let Some(dev) = s.get::<CsmaChannel>(channel).ok().and_then(|b| b.devices.get(k).copied())
                else {
                    return;
                };
                if dev != me {
                    Self::receive(s, dev, packet.clone());
                }
            }
        })
        .expect("non-negative delay");
        let gap = sim.get::<CsmaNetDevice>(me).map_or(Time::ZERO, |d| d.interframe_gap);
        sim.schedule(delay + gap, move |s| {
            let _ = s.with::<CsmaNetDevice, _>(me, |d, sim| {
                d.current = None;
                d.next_frame(me, sim);
            });
        })
        .expect("non-negative delay");
    }

    fn next_frame(&mut self, me: ObjectId, sim: &mut Simulation) {
        let now = sim.now();
        if let Some(p) =
            self.queue.and_then(|q| sim.get_mut::<DropTailQueue>(q).ok()).and_then(|q| q.dequeue(now))
        {
            self.current = Some((p, 0));
            self.try_transmit(me, sim);
        }
    }

    fn receive(sim: &mut Simulation, me: ObjectId, mut frame: Packet) {
        let now = sim.now();
        let model = sim.get::<CsmaNetDevice>(me).ok().and_then(|d| d.receive_error_model);
        let lost = lost_on_receive(sim, model, &frame);
        let Ok(d) = sim.get_mut::<CsmaNetDevice>(me) else { return };
        if lost || !d.receive_enable {
            d.core.rx_drop.fire(now, &frame);
            return;
        }
        d.core.phy_rx_end.fire(now, &frame);
        d.core.promisc_sniffer.fire(now, &frame);
        // As ns-3: Sniffer and MacRx see the whole frame (header and trailer included).
        let whole = frame.clone();
        let (Ok(_), Ok(eth)) = (frame.pop_trailer::<EthernetTrailer>(), frame.pop_header::<EthernetHeader>())
        else {
            d.core.rx_drop.fire(now, &frame);
            return;
        };
        let packet_type = PacketType::classify(eth.destination, d.core.address);
        if packet_type == PacketType::OtherHost {
            return;
        }
        d.core.sniffer.fire(now, &whole);
        d.core.mac_rx.fire(now, &whole);
        let received = Received {
            device: me,
            packet: frame,
            protocol: eth.length_type,
            from: eth.source,
            to: eth.destination,
            packet_type,
        };
        deliver_up(sim, received);
    }
}

/// Attaches one new CSMA device to each node and all of them to a new bus (ns-3
/// `CsmaHelper::Install`). Returns the devices (in node order) and the channel.
pub fn install_csma(
    sim: &mut Simulation,
    nodes: &[ObjectId],
    device_attrs: &[(&str, AttrInput<'_>)],
    channel_attrs: &[(&str, AttrInput<'_>)],
) -> Result<(Vec<ObjectId>, ObjectId), LinkError> {
    let channel = sim.create_with::<CsmaChannel>(channel_attrs)?.id();
    sim.push_root(CHANNEL_LIST, channel);
    let mut devices = Vec::with_capacity(nodes.len());
    for &node in nodes {
        let queue = sim.create::<DropTailQueue>()?.id();
        let dev = sim.create_with::<CsmaNetDevice>(device_attrs)?.id();
        let d = sim.get_mut::<CsmaNetDevice>(dev)?;
        d.queue = Some(queue);
        d.core.channel = Some(channel);
        add_device(sim, node, dev)?;
        sim.get_mut::<CsmaChannel>(channel)?.devices.push(dev);
        devices.push(dev);
    }
    Ok((devices, channel))
}
