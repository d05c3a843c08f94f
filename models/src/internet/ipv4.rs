//! `ns3::Ipv4L3Protocol`: interfaces, addresses, static routing, forwarding, ARP resolution,
//! ICMP echo and errors, and delivery to UDP (and to registered transport protocols).

use super::arp::{ArpCache, ArpConfig, Lookup};
use super::loopback::LoopbackNetDevice;
use super::udp;
use crate::link::{self, NetDevice, ProtocolHandler, Received};
use crate::network::headers::{
    ether_type, ip_protocol, ArpHeader, ArpOp, Icmpv4DestinationUnreachable, Icmpv4Echo, Icmpv4Header,
    Icmpv4TimeExceeded, Ipv4Header,
};
use crate::network::{Ipv4Address, Ipv4Mask, Mac48Address, Packet, PacketUids};
use crate::node::Node;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    attr_enum, register_type, AttrKind, Object, ObjectError, ObjectId, ObjectType, Simulation,
    TracedCallback, Unit,
};
use std::fmt;

/// Why IPv4 dropped a packet (ns-3 `Ipv4L3Protocol::DropReason`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DropReason {
    /// The TTL reached zero.
    TtlExpired,
    /// No route to the destination.
    NoRoute,
    /// The header checksum was wrong.
    BadChecksum,
    /// The interface is down.
    InterfaceDown,
    /// Address resolution failed.
    ArpFailed,
    /// The device refused it (queue full, too large).
    DeviceDrop,
    /// Not for this node and forwarding is off.
    NotForwarding,
}
attr_enum!(DropReason {
    TtlExpired => "DROP_TTL_EXPIRED",
    NoRoute => "DROP_NO_ROUTE",
    BadChecksum => "DROP_BAD_CHECKSUM",
    InterfaceDown => "DROP_INTERFACE_DOWN",
    ArpFailed => "DROP_ARP_FAILED",
    DeviceDrop => "DROP_DEVICE",
    NotForwarding => "DROP_NOT_FORWARDING",
});

/// An address of an interface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InterfaceAddress {
    /// The local address.
    pub local: Ipv4Address,
    /// The subnet mask.
    pub mask: Ipv4Mask,
}

impl InterfaceAddress {
    /// The subnet broadcast address.
    pub fn broadcast(&self) -> Ipv4Address {
        self.local.subnet_broadcast(self.mask)
    }
}

/// One IPv4 interface: a device, its addresses, its ARP cache.
#[derive(Debug)]
pub struct Ipv4Interface {
    /// The device.
    pub device: ObjectId,
    /// Its addresses (the first is primary).
    pub addresses: Vec<InterfaceAddress>,
    /// Whether it is up.
    pub up: bool,
    arp: ArpCache,
}

/// A routing table entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Route {
    /// Destination network.
    pub destination: Ipv4Address,
    /// Its mask (0.0.0.0 for the default route).
    pub mask: Ipv4Mask,
    /// Next hop, or 0.0.0.0 for on-link destinations.
    pub gateway: Ipv4Address,
    /// Outgoing interface.
    pub interface: u32,
    /// Preference among equal prefixes (lower wins).
    pub metric: u32,
}

/// A packet handed to a transport protocol.
#[derive(Clone, Debug)]
pub struct Delivery {
    /// The IPv4 header as received.
    pub header: Ipv4Header,
    /// The transport header and payload.
    pub packet: Packet,
    /// The interface it came in on.
    pub interface: u32,
}

/// Why a packet could not be sent.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SendError {
    /// No route to the destination.
    NoRoute(Ipv4Address),
    /// The node has no IPv4 stack.
    NoStack,
    /// An object could not be reached.
    Object(ObjectError),
}

impl fmt::Display for SendError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SendError::NoRoute(d) => write!(f, "no route to {d}"),
            SendError::NoStack => write!(f, "the node has no IPv4 stack (install_internet_stack)"),
            SendError::Object(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SendError {}

impl From<ObjectError> for SendError {
    fn from(e: ObjectError) -> Self {
        SendError::Object(e)
    }
}

type L4Handler = (u8, ObjectId, fn(&mut Simulation, ObjectId, Delivery));

/// The IPv4 layer of one node.
#[derive(Debug)]
pub struct Ipv4L3Protocol {
    node: Option<ObjectId>,
    interfaces: Vec<Ipv4Interface>,
    routes: Vec<Route>,
    default_ttl: u8,
    ip_forward: bool,
    next_identification: u16,
    arp_config: ArpConfig,
    transports: Vec<L4Handler>,
    reassembly: Vec<Reassembly>,
    pub(crate) udp: udp::UdpDemux,
    nat: Option<super::nat::Nat>,
    nat_out: TracedCallback<(Ipv4Header, Packet)>,
    nat_in: TracedCallback<(Ipv4Header, Packet)>,
    tx: TracedCallback<(Packet, u32)>,
    rx: TracedCallback<(Packet, u32)>,
    drop: TracedCallback<(Ipv4Header, Packet, DropReason, u32)>,
    unicast_forward: TracedCallback<(Ipv4Header, Packet, u32)>,
    local_deliver: TracedCallback<(Ipv4Header, Packet, u32)>,
    icmp_rx: TracedCallback<(Ipv4Header, Icmpv4Header)>,
}

impl Default for Ipv4L3Protocol {
    fn default() -> Self {
        Ipv4L3Protocol {
            node: None,
            interfaces: Vec::new(),
            routes: Vec::new(),
            default_ttl: 64,
            ip_forward: true,
            next_identification: 0,
            arp_config: ArpConfig::default(),
            transports: Vec::new(),
            reassembly: Vec::new(),
            nat: None,
            nat_out: TracedCallback::default(),
            nat_in: TracedCallback::default(),
            udp: udp::UdpDemux::default(),
            tx: TracedCallback::default(),
            rx: TracedCallback::default(),
            drop: TracedCallback::default(),
            unicast_forward: TracedCallback::default(),
            local_deliver: TracedCallback::default(),
            icmp_rx: TracedCallback::default(),
        }
    }
}

impl Object for Ipv4L3Protocol {}

impl ObjectType for Ipv4L3Protocol {
    const NAME: &'static str = "ns3::Ipv4L3Protocol";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The IPv4 layer of a node: interfaces, routing, forwarding, ARP and ICMP.")
            .group("Internet")
            .attr(
                "DefaultTtl",
                "TTL of packets this node originates.",
                AttrKind::uint8(Unit::Dimensionless),
                64u8,
                |p| p.default_ttl,
                |p, v| p.default_ttl = v,
            )
            .attr(
                "IpForward",
                "Whether packets for other nodes are forwarded.",
                AttrKind::Bool,
                true,
                |p| p.ip_forward,
                |p, v| p.ip_forward = v,
            )
            .trace("Tx", "A packet was sent to a device: (packet with IPv4 header, interface).", |p| {
                &mut p.tx
            })
            .trace("Rx", "A packet was received from a device: (packet with IPv4 header, interface).", |p| {
                &mut p.rx
            })
            .trace("Drop", "A packet was dropped: (header, payload, reason, interface).", |p| &mut p.drop)
            .trace("NatTx", "A packet left through the NAT, translated: (header, transport packet).", |p| {
                &mut p.nat_out
            })
            .trace(
                "NatRx",
                "A packet came back through the NAT, translated: (header, transport packet).",
                |p| &mut p.nat_in,
            )
            .trace("UnicastForward", "A packet was forwarded: (header, payload, interface).", |p| {
                &mut p.unicast_forward
            })
            .trace(
                "LocalDeliver",
                "A packet for this node was delivered up: (header, payload, interface).",
                |p| &mut p.local_deliver,
            )
            .trace("IcmpRx", "An ICMP message arrived: (IPv4 header, ICMP header).", |p| &mut p.icmp_rx)
    }
}
register_type!(Ipv4L3Protocol);

/// Installs IPv4 (with ARP, ICMP, UDP, TCP (`ns3::TcpL4Protocol`) and a loopback interface 127.0.0.1/8 on a
/// `ns3::LoopbackNetDevice`) on a node, as ns-3's `InternetStackHelper` does; the stack object
/// is aggregated to the node. Installing twice returns the existing stack.
pub fn install_internet_stack(sim: &mut Simulation, node: ObjectId) -> Result<ObjectId, SendError> {
    if let Some(ip) = sim.find_aggregate::<Ipv4L3Protocol>(node) {
        return Ok(ip);
    }
    let ip = sim.create::<Ipv4L3Protocol>().map_err(|_| SendError::NoStack)?.id();
    sim.get_mut::<Ipv4L3Protocol>(ip)?.node = Some(node);
    sim.aggregate(node, ip).map_err(|_| SendError::NoStack)?;
    let n = sim.get_as_mut::<Node>(node)?;
    for (protocol, deliver) in [
        (ether_type::IPV4, receive as fn(&mut Simulation, ObjectId, Received)),
        (ether_type::ARP, receive_arp),
    ] {
        n.register_protocol_handler(ProtocolHandler { protocol, device: None, target: ip, deliver });
    }
    let lo = sim.create::<LoopbackNetDevice>().map_err(|_| SendError::NoStack)?.id();
    link::add_device_with_address(sim, node, lo, crate::network::Mac48Address::default())?;
    let i = add_interface(sim, ip, lo)?;
    add_address(sim, ip, i, Ipv4Address::LOOPBACK, Ipv4Mask::from_prefix(8).expect("valid prefix"))?;
    super::tcp::install_tcp(sim, node)?;
    Ok(ip)
}

/// The IPv4 stack of a node.
pub fn ipv4_of(sim: &Simulation, node: ObjectId) -> Result<ObjectId, SendError> {
    sim.find_aggregate::<Ipv4L3Protocol>(node).ok_or(SendError::NoStack)
}

/// Adds an interface on `device`; returns its index.
pub fn add_interface(sim: &mut Simulation, ip: ObjectId, device: ObjectId) -> Result<u32, ObjectError> {
    let p = sim.get_mut::<Ipv4L3Protocol>(ip)?;
    let arp = ArpCache::new(p.arp_config);
    p.interfaces.push(Ipv4Interface { device, addresses: Vec::new(), up: true, arp });
    Ok((p.interfaces.len() - 1) as u32)
}

/// Gives interface `i` an address and adds the route to its subnet.
pub fn add_address(
    sim: &mut Simulation,
    ip: ObjectId,
    i: u32,
    local: Ipv4Address,
    mask: Ipv4Mask,
) -> Result<(), ObjectError> {
    let p = sim.get_mut::<Ipv4L3Protocol>(ip)?;
    let Some(iface) = p.interfaces.get_mut(i as usize) else { return Ok(()) };
    iface.addresses.push(InterfaceAddress { local, mask });
    p.routes.push(Route {
        destination: local.subnet(mask),
        mask,
        gateway: Ipv4Address::ANY,
        interface: i,
        metric: 0,
    });
    Ok(())
}

/// Adds a static route (ns-3 `Ipv4StaticRouting::AddNetworkRouteTo`; a mask of 0.0.0.0 is the
/// default route).
pub fn add_route(sim: &mut Simulation, ip: ObjectId, route: Route) -> Result<(), ObjectError> {
    sim.get_mut::<Ipv4L3Protocol>(ip)?.routes.push(route);
    Ok(())
}

impl Ipv4L3Protocol {
    /// The interfaces, index 0 being the loopback.
    pub fn interfaces(&self) -> &[Ipv4Interface] {
        &self.interfaces
    }
    /// The routing table.
    pub fn routes(&self) -> &[Route] {
        &self.routes
    }
    /// The node.
    pub fn node(&self) -> Option<ObjectId> {
        self.node
    }
    /// Whether `a` is one of this node's addresses.
    pub fn is_local(&self, a: Ipv4Address) -> bool {
        self.interfaces.iter().any(|i| i.addresses.iter().any(|x| x.local == a))
    }
    /// The interface whose device is `device`.
    pub fn interface_of_device(&self, device: ObjectId) -> Option<u32> {
        self.interfaces.iter().position(|i| i.device == device).map(|i| i as u32)
    }
    /// The first address of interface `i`.
    pub fn address(&self, i: u32) -> Option<InterfaceAddress> {
        self.interfaces.get(i as usize).and_then(|x| x.addresses.first().copied())
    }

    /// The best route to `dst`: longest prefix, then lowest metric, then first added.
    pub fn lookup(&self, dst: Ipv4Address) -> Option<Route> {
        self.routes
            .iter()
            .filter(|r| {
                r.mask.is_match(r.destination, dst)
                    && self.interfaces.get(r.interface as usize).is_some_and(|i| i.up)
            })
            .min_by_key(|r| (std::cmp::Reverse(r.mask.prefix_len()), r.metric))
            .copied()
    }

    /// The identification of the next packet: 0, 1, 2, ... as ns-3 numbers them.
    fn next_id(&mut self) -> u16 {
        let id = self.next_identification;
        self.next_identification = id.wrapping_add(1);
        id
    }

    /// Whether an arriving packet for `dst` on interface `i` is for this node.
    fn accepts(&self, dst: Ipv4Address, i: u32) -> bool {
        dst.is_broadcast()
            || self.is_local(dst)
            || self
                .interfaces
                .get(i as usize)
                .is_some_and(|x| x.addresses.iter().any(|a| a.broadcast() == dst))
    }
}

/// Sends a transport packet (its transport header already on) from `src` (or the outgoing
/// interface's address) to `dst` (ns-3 `Ipv4L3Protocol::Send`).
pub fn send(
    sim: &mut Simulation,
    ip: ObjectId,
    packet: Packet,
    src: Option<Ipv4Address>,
    dst: Ipv4Address,
    protocol: u8,
) -> Result<(), SendError> {
    let p = sim.get_mut::<Ipv4L3Protocol>(ip)?;
    let ttl = p.default_ttl;
    let id = p.next_id();
    // For this node: through the loopback interface.
    if p.is_local(dst) || dst.is_loopback() {
        let mut h = Ipv4Header::new(src.unwrap_or(dst), dst, protocol, packet.len() as u16);
        (h.ttl, h.identification) = (ttl, id);
        let mut packet = packet;
        packet.push_header(&h);
        return send_via(sim, ip, 0, dst, packet);
    }
    // Limited broadcast: out of every non-loopback interface.
    if dst.is_broadcast() {
        let ifaces: Vec<(u32, Ipv4Address)> = p
            .interfaces
            .iter()
            .enumerate()
            .skip(1)
            .filter_map(|(i, x)| x.addresses.first().map(|a| (i as u32, a.local)))
            .collect();
        for (i, local) in ifaces {
            let mut h = Ipv4Header::new(src.unwrap_or(local), dst, protocol, packet.len() as u16);
            (h.ttl, h.identification) = (ttl, id);
            let mut copy = packet.clone();
            copy.push_header(&h);
            send_via(sim, ip, i, dst, copy)?;
        }
        return Ok(());
    }
    let Some(route) = p.lookup(dst) else {
        let mut h = Ipv4Header::new(src.unwrap_or(Ipv4Address::ANY), dst, protocol, packet.len() as u16);
        h.ttl = ttl;
        let now = sim.now();
        sim.get_mut::<Ipv4L3Protocol>(ip)?.drop.fire(now, &(h, packet, DropReason::NoRoute, 0));
        return Err(SendError::NoRoute(dst));
    };
    let local = p.address(route.interface).map_or(Ipv4Address::ANY, |a| a.local);
    let mut h =
        Ipv4Header::new(src.filter(|s| !s.is_any()).unwrap_or(local), dst, protocol, packet.len() as u16);
    (h.ttl, h.identification) = (ttl, id);
    let mut packet = packet;
    packet.push_header(&h);
    let next_hop = if route.gateway.is_any() { dst } else { route.gateway };
    send_via(sim, ip, route.interface, next_hop, packet)
}

/// Sends a transport packet (its header on) to the limited broadcast address out of interface
/// `i` only, from `src`: UDP sends one copy per interface this way, each with its own source
/// address and therefore its own checksum (ns-3 `UdpSocketImpl::DoSendTo`).
pub(crate) fn send_limited_broadcast(
    sim: &mut Simulation,
    ip: ObjectId,
    i: u32,
    packet: Packet,
    src: Ipv4Address,
    protocol: u8,
) -> Result<(), SendError> {
    let p = sim.get_mut::<Ipv4L3Protocol>(ip)?;
    let mut h = Ipv4Header::new(src, Ipv4Address::BROADCAST, protocol, packet.len() as u16);
    (h.ttl, h.identification) = (p.default_ttl, p.next_id());
    let mut packet = packet;
    packet.push_header(&h);
    send_via(sim, ip, i, Ipv4Address::BROADCAST, packet)
}

/// Hands an IPv4 packet (header on) to interface `i` for `next_hop`, resolving the link address.
fn send_via(
    sim: &mut Simulation,
    ip: ObjectId,
    i: u32,
    next_hop: Ipv4Address,
    packet: Packet,
) -> Result<(), SendError> {
    let now = sim.now();
    let p = sim.get_mut::<Ipv4L3Protocol>(ip)?;
    let Some(iface) = p.interfaces.get_mut(i as usize) else { return Ok(()) };
    let device = iface.device;
    let broadcast = next_hop.is_broadcast() || iface.addresses.iter().any(|a| a.broadcast() == next_hop);
    p.tx.fire_with(now, || (packet.clone(), i));
    let (needs_arp, link_broadcast) = {
        let d = sim.get_as::<dyn NetDevice>(device)?;
        (d.needs_arp(), d.broadcast_address())
    };
    if broadcast || !needs_arp {
        transmit(sim, ip, device, packet, link_broadcast, i);
        return Ok(());
    }
    let p = sim.get_mut::<Ipv4L3Protocol>(ip)?;
    let iface = &mut p.interfaces[i as usize];
    match iface.arp.lookup(next_hop, packet, now) {
        Lookup::Send(mac, pk) => transmit(sim, ip, device, pk, mac, i),
        Lookup::Queued => {}
        Lookup::Request => send_arp_request(sim, ip, i, next_hop)?,
        Lookup::Dropped(pk) => drop_ip(sim, ip, pk, DropReason::ArpFailed, i),
    }
    Ok(())
}

fn transmit(sim: &mut Simulation, ip: ObjectId, device: ObjectId, packet: Packet, to: Mac48Address, i: u32) {
    let mtu = sim.get_as::<dyn NetDevice>(device).map_or(usize::MAX, |d| usize::from(d.core().mtu));
    for piece in fragments(packet, mtu) {
        let copy = piece.clone();
        if !link::send(sim, device, piece, to, ether_type::IPV4).unwrap_or(false) {
            drop_ip(sim, ip, copy, DropReason::DeviceDrop, i);
        }
    }
}

/// Splits an IPv4 packet (header on) into fragments that fit `mtu` (RFC 791): each carries a
/// multiple of 8 payload bytes except the last; a packet with Don't Fragment set is left whole
/// (the device then refuses it).
fn fragments(packet: Packet, mtu: usize) -> Vec<Packet> {
    if packet.len() <= mtu {
        return vec![packet];
    }
    let mut payload = packet;
    let Ok(h) = payload.pop_header::<Ipv4Header>() else { return vec![payload] };
    let per = (mtu.saturating_sub(h.header_len()) / 8) * 8;
    if h.dont_fragment || per == 0 {
        payload.push_header(&h);
        return vec![payload];
    }
    let mut out = Vec::with_capacity(payload.len().div_ceil(per));
    let mut offset = 0;
    while offset < payload.len() {
        let len = per.min(payload.len() - offset);
        let mut piece = payload.fragment(offset, len);
        let mut fh = h.clone();
        fh.fragment_offset = h.fragment_offset + offset as u16;
        fh.more_fragments = h.more_fragments || offset + len < payload.len();
        fh.payload_size = len as u16;
        piece.push_header(&fh);
        out.push(piece);
        offset += len;
    }
    out
}

/// Fragments of one datagram being reassembled (RFC 815, simplified: no overlapping fragments).
#[derive(Debug)]
pub(crate) struct Reassembly {
    key: (Ipv4Address, Ipv4Address, u16, u8),
    first: Option<Ipv4Header>,
    parts: Vec<(usize, Packet)>,
    total: Option<usize>,
    expires: iodsim_core::Time,
}

/// How long fragments wait for the rest of their datagram (ns-3 `FragmentExpirationTimeout`).
const FRAGMENT_TIMEOUT: iodsim_core::Time = iodsim_core::Time::from_secs(30);

/// Adds a fragment; returns the whole datagram when it is complete.
fn reassemble(
    p: &mut Ipv4L3Protocol,
    h: &Ipv4Header,
    payload: Packet,
    now: iodsim_core::Time,
) -> Option<(Ipv4Header, Packet)> {
    p.reassembly.retain(|r| r.expires > now);
    let key = (h.source, h.destination, h.identification, h.protocol);
    let pos = match p.reassembly.iter().position(|r| r.key == key) {
        Some(i) => i,
        None => {
            p.reassembly.push(Reassembly {
                key,
                first: None,
                parts: Vec::new(),
                total: None,
                expires: now + FRAGMENT_TIMEOUT,
            });
            p.reassembly.len() - 1
        }
    };
    let r = &mut p.reassembly[pos];
    let offset = usize::from(h.fragment_offset);
    if offset == 0 {
        r.first = Some(h.clone());
    }
    if !h.more_fragments {
        r.total = Some(offset + payload.len());
    }
    if !r.parts.iter().any(|(o, _)| *o == offset) {
        r.parts.push((offset, payload));
    }
    r.parts.sort_by_key(|(o, _)| *o);
    let total = r.total?;
    let mut covered = 0;
    for (o, part) in &r.parts {
        if *o != covered {
            return None;
        }
        covered += part.len();
    }
    if covered != total || r.first.is_none() {
        return None;
    }
    let r = p.reassembly.remove(pos);
    let mut parts = r.parts.into_iter().map(|(_, part)| part);
    let mut whole = parts.next()?;
    for part in parts {
        whole.append(&part);
    }
    let mut header = r.first?;
    (header.more_fragments, header.fragment_offset, header.payload_size) = (false, 0, total as u16);
    Some((header, whole))
}

fn drop_ip(sim: &mut Simulation, ip: ObjectId, mut packet: Packet, reason: DropReason, i: u32) {
    let now = sim.now();
    let header = packet.pop_header::<Ipv4Header>().unwrap_or_default();
    if let Ok(p) = sim.get_mut::<Ipv4L3Protocol>(ip) {
        p.drop.fire(now, &(header, packet, reason, i));
    }
}

fn send_arp_request(
    sim: &mut Simulation,
    ip: ObjectId,
    i: u32,
    target: Ipv4Address,
) -> Result<(), SendError> {
    let p = sim.get::<Ipv4L3Protocol>(ip)?;
    let iface = &p.interfaces[i as usize];
    let (device, local, timeout) = (
        iface.device,
        iface.addresses.first().map_or(Ipv4Address::ANY, |a| a.local),
        iface.arp.wait_reply_timeout(),
    );
    let mac = sim.get_as::<dyn NetDevice>(device)?.core().address;
    let mut pk = Packet::zeros(sim.extension_mut::<PacketUids>(), 0);
    pk.push_header(&ArpHeader::request(mac, local, target));
    link::send(sim, device, pk, Mac48Address::BROADCAST, ether_type::ARP)?;
    sim.schedule(timeout, move |s| arp_timeout(s, ip, i, target)).expect("positive timeout");
    Ok(())
}

fn arp_timeout(sim: &mut Simulation, ip: ObjectId, i: u32, target: Ipv4Address) {
    let Ok(p) = sim.get_mut::<Ipv4L3Protocol>(ip) else { return };
    match p.interfaces[i as usize].arp.retry(target) {
        (Some(true), _) => {
            let _ = send_arp_request(sim, ip, i, target);
        }
        (Some(false), dropped) => {
            for pk in dropped {
                drop_ip(sim, ip, pk, DropReason::ArpFailed, i);
            }
        }
        (None, _) => {}
    }
}

/// ARP frames: answer requests for our addresses, learn senders, flush waiting packets.
fn receive_arp(sim: &mut Simulation, ip: ObjectId, mut rx: Received) {
    let now = sim.now();
    let Ok(arp) = rx.packet.pop_header::<ArpHeader>() else { return };
    let Ok(p) = sim.get_mut::<Ipv4L3Protocol>(ip) else { return };
    let Some(i) = p.interface_of_device(rx.device) else { return };
    let iface = &mut p.interfaces[i as usize];
    let ours = iface.addresses.iter().any(|a| a.local == arp.destination_ip);
    // Learn the sender when the frame concerns us (RFC 826's merge rule, simplified).
    let flushed = if ours || iface.arp.binding(arp.source_ip, now).is_some() || arp.op == ArpOp::Reply {
        iface.arp.learn(arp.source_ip, arp.source_mac, now)
    } else {
        Vec::new()
    };
    let device = iface.device;
    for pk in flushed {
        transmit(sim, ip, device, pk, arp.source_mac, i);
    }
    if arp.op == ArpOp::Request && ours {
        let Ok(mac) = sim.get_as::<dyn NetDevice>(device).map(|d| d.core().address) else { return };
        let mut reply = Packet::zeros(sim.extension_mut::<PacketUids>(), 0);
        reply.push_header(&ArpHeader::reply(mac, arp.destination_ip, arp.source_mac, arp.source_ip));
        let _ = link::send(sim, device, reply, arp.source_mac, ether_type::ARP);
    }
}

/// IPv4 packets from a device: deliver locally or forward.
fn receive(sim: &mut Simulation, ip: ObjectId, rx: Received) {
    let now = sim.now();
    let Ok(p) = sim.get::<Ipv4L3Protocol>(ip) else { return };
    let Some(i) = p.interface_of_device(rx.device) else { return };
    let mut packet = rx.packet;
    let Ok(h) = packet.pop_header::<Ipv4Header>() else { return };
    let p = sim.get_mut::<Ipv4L3Protocol>(ip).expect("checked above");
    p.rx.fire_with(now, || {
        let mut whole = packet.clone();
        whole.push_header(&h);
        (whole, i)
    });
    if !h.checksum_ok() {
        p.drop.fire(now, &(h, packet, DropReason::BadChecksum, i));
        return;
    }
    // Trim link padding beyond the IPv4 payload.
    if packet.len() > h.payload_size as usize {
        packet.remove_at_end(packet.len() - h.payload_size as usize);
    }
    // Fragments for this node are reassembled, and so are those arriving on a NAT's internal
    // side: the NAT translates whole datagrams (only the first fragment has the transport
    // header, whose checksum covers them all); the datagram is fragmented again on its way out.
    let behind_nat = p.nat.as_ref().is_some_and(|n| n.internal == i);
    let fragment = h.more_fragments || h.fragment_offset > 0;
    let (h, mut packet) = if fragment && (behind_nat || p.accepts(h.destination, i)) {
        match reassemble(p, &h, packet, now) {
            Some(whole) => whole,
            None => return,
        }
    } else {
        (h, packet)
    };
    // A reply to a translated connection: back to its internal host.
    let external_address = p.address(i).map(|a| a.local);
    if let Some(nat) = p.nat.as_mut().filter(|n| n.external == i && external_address == Some(h.destination)) {
        let mut h2 = h.clone();
        if nat.inbound(&mut h2, &mut packet) {
            p.nat_in.fire_with(now, || (h2.clone(), packet.clone()));
            forward(sim, ip, h2, packet, i);
            return;
        }
    }
    if p.accepts(h.destination, i) {
        p.local_deliver.fire_with(now, || (h.clone(), packet.clone(), i));
        local_deliver(sim, ip, Delivery { header: h, packet, interface: i });
        return;
    }
    if !p.ip_forward {
        p.drop.fire(now, &(h, packet, DropReason::NotForwarding, i));
        return;
    }
    forward(sim, ip, h, packet, i);
}

fn forward(sim: &mut Simulation, ip: ObjectId, mut h: Ipv4Header, mut packet: Packet, i: u32) {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<Ipv4L3Protocol>(ip) else { return };
    if h.ttl <= 1 {
        p.drop.fire(now, &(h.clone(), packet.clone(), DropReason::TtlExpired, i));
        icmp_error(sim, ip, &h, &packet, Icmpv4Header::TIME_EXCEEDED, 0);
        return;
    }
    h.ttl -= 1;
    let Some(route) = p.lookup(h.destination) else {
        p.drop.fire(now, &(h.clone(), packet.clone(), DropReason::NoRoute, i));
        icmp_error(sim, ip, &h, &packet, Icmpv4Header::DEST_UNREACH, 0);
        return;
    };
    // Out of the NAT's external interface from its internal one: translated.
    if let Some(external) =
        p.nat.as_ref().filter(|n| n.internal == i && n.external == route.interface).map(|n| n.external)
    {
        let address = p.address(external).map_or(Ipv4Address::ANY, |a| a.local);
        if p.nat.as_mut().is_some_and(|nat| nat.outbound(&mut h, &mut packet, address)) {
            p.nat_out.fire_with(now, || (h.clone(), packet.clone()));
        }
    }
    p.unicast_forward.fire_with(now, || (h.clone(), packet.clone(), route.interface));
    let next_hop = if route.gateway.is_any() { h.destination } else { route.gateway };
    let mut out = packet;
    out.push_header(&h);
    let _ = send_via(sim, ip, route.interface, next_hop, out);
}

fn local_deliver(sim: &mut Simulation, ip: ObjectId, d: Delivery) {
    match d.header.protocol {
        ip_protocol::ICMP => receive_icmp(sim, ip, d),
        ip_protocol::UDP => udp::deliver(sim, ip, d),
        proto => {
            let handler = sim
                .get::<Ipv4L3Protocol>(ip)
                .ok()
                .and_then(|p| p.transports.iter().find(|t| t.0 == proto).copied());
            match handler {
                Some((_, target, f)) => f(sim, target, d),
                None => icmp_error(sim, ip, &d.header, &d.packet, Icmpv4Header::DEST_UNREACH, 2),
            }
        }
    }
}

/// Installs port-based NAT between two interfaces of a node's IPv4 stack (see [`super::nat`]).
pub fn set_nat(sim: &mut Simulation, ip: ObjectId, nat: super::nat::Nat) -> Result<(), ObjectError> {
    sim.get_mut::<Ipv4L3Protocol>(ip)?.nat = Some(nat);
    Ok(())
}

/// Makes interface `i` carry the node's default route: default routes through other interfaces
/// are removed; if none goes through `i`, an on-link one is added.
pub fn route_default_through(sim: &mut Simulation, ip: ObjectId, i: u32) -> Result<(), ObjectError> {
    let p = sim.get_mut::<Ipv4L3Protocol>(ip)?;
    p.routes.retain(|r| r.mask.prefix_len() != 0 || r.interface == i);
    if !p.routes.iter().any(|r| r.mask.prefix_len() == 0) {
        p.routes.push(Route {
            destination: Ipv4Address::ANY,
            mask: Ipv4Mask::default(),
            gateway: Ipv4Address::ANY,
            interface: i,
            metric: 0,
        });
    }
    Ok(())
}

/// The interface of `device` on the stack `ip`.
pub fn interface_of(sim: &Simulation, ip: ObjectId, device: ObjectId) -> Option<u32> {
    sim.get::<Ipv4L3Protocol>(ip).ok()?.interface_of_device(device)
}

impl Ipv4L3Protocol {
    /// The NAT table, if the node translates.
    pub fn nat(&self) -> Option<&super::nat::Nat> {
        self.nat.as_ref()
    }
}

/// Registers a transport protocol (TCP) for IPv4 protocol number `protocol`.
pub fn register_transport(
    sim: &mut Simulation,
    ip: ObjectId,
    protocol: u8,
    target: ObjectId,
    f: fn(&mut Simulation, ObjectId, Delivery),
) -> Result<(), ObjectError> {
    sim.get_mut::<Ipv4L3Protocol>(ip)?.transports.push((protocol, target, f));
    Ok(())
}

fn receive_icmp(sim: &mut Simulation, ip: ObjectId, mut d: Delivery) {
    let now = sim.now();
    let Ok(icmp) = d.packet.pop_header::<Icmpv4Header>() else { return };
    if let Ok(p) = sim.get_mut::<Ipv4L3Protocol>(ip) {
        p.icmp_rx.fire(now, &(d.header.clone(), icmp));
    }
    if icmp.icmp_type == Icmpv4Header::ECHO && !d.header.destination.is_broadcast() {
        let mut reply = d.packet;
        let mut h = Icmpv4Header::new(Icmpv4Header::ECHO_REPLY, 0);
        h.compute_checksum(&reply);
        reply.push_header(&h);
        let _ = send(sim, ip, reply, Some(d.header.destination), d.header.source, ip_protocol::ICMP);
    }
}

/// Sends an ICMP error about `(h, payload)` back to its source (not about ICMP errors or
/// broadcasts, RFC 1122).
pub(crate) fn icmp_error(
    sim: &mut Simulation,
    ip: ObjectId,
    h: &Ipv4Header,
    payload: &Packet,
    icmp_type: u8,
    code: u8,
) {
    if h.destination.is_broadcast()
        || h.protocol == ip_protocol::ICMP
            && payload.peek_header::<Icmpv4Header>().is_ok_and(|x| x.icmp_type != Icmpv4Header::ECHO)
    {
        return;
    }
    let mut data = [0u8; 8];
    let bytes = payload.fragment(0, payload.len().min(8)).to_bytes();
    data[..bytes.len()].copy_from_slice(&bytes);
    let mut body = Packet::zeros(sim.extension_mut::<PacketUids>(), 0);
    if icmp_type == Icmpv4Header::TIME_EXCEEDED {
        body.push_header(&Icmpv4TimeExceeded { header: h.clone(), data });
    } else {
        body.push_header(&Icmpv4DestinationUnreachable { next_hop_mtu: 0, header: h.clone(), data });
    }
    let mut icmp = Icmpv4Header::new(icmp_type, code);
    icmp.compute_checksum(&body);
    body.push_header(&icmp);
    let _ = send(sim, ip, body, None, h.source, ip_protocol::ICMP);
}

/// Sends an ICMP echo request (ping) of `size` payload bytes.
pub fn ping(
    sim: &mut Simulation,
    ip: ObjectId,
    dst: Ipv4Address,
    identifier: u16,
    sequence: u16,
    size: usize,
) -> Result<(), SendError> {
    let mut p = Packet::zeros(sim.extension_mut::<PacketUids>(), size);
    p.push_header(&Icmpv4Echo { identifier, sequence });
    let mut h = Icmpv4Header::new(Icmpv4Header::ECHO, 0);
    h.compute_checksum(&p);
    p.push_header(&h);
    send(sim, ip, p, None, dst, ip_protocol::ICMP)
}
