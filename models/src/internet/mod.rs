//! The Internet stack: IPv4 with ARP and ICMP, UDP sockets, static routes, and address
//! assignment (ns-3's `internet` module, `InternetStackHelper`, `Ipv4AddressHelper`).
//!
//! ```
//! use iodsim_core::{Simulation, Time};
//! use iodsim_models::internet::{assign_addresses, install_internet_stack, UdpSocket};
//! use iodsim_models::link::install_csma;
//! use iodsim_models::network::{InetSocketAddress, Packet, PacketUids};
//! use iodsim_models::Node;
//!
//! let mut sim = Simulation::new();
//! let nodes: Vec<_> = (0..2).map(|_| Node::create(&mut sim).unwrap().id()).collect();
//! let (devices, _) = install_csma(&mut sim, &nodes, &[], &[("DataRate", "100Mbps".into())]).unwrap();
//! for &n in &nodes {
//!     install_internet_stack(&mut sim, n).unwrap();
//! }
//! let addresses = assign_addresses(&mut sim, &devices, "10.1.1.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
//! let server = UdpSocket::create(&mut sim, nodes[1]).unwrap();
//! UdpSocket::bind(&mut sim, server, InetSocketAddress::new(addresses[1], 9)).unwrap();
//! let client = UdpSocket::create(&mut sim, nodes[0]).unwrap();
//! let to = InetSocketAddress::new(addresses[1], 9);
//! sim.schedule(Time::from_secs(1), move |s| {
//!     let p = Packet::zeros(s.extension_mut::<PacketUids>(), 512);
//!     UdpSocket::send_to(s, client, p, to).unwrap();
//! })
//! .unwrap();
//! sim.run().unwrap();
//! let got = UdpSocket::recv(&mut sim, server).unwrap().unwrap();
//! assert_eq!((got.packet.len(), got.from.ip), (512, addresses[0]));
//! ```

mod arp;
mod ipv4;
mod loopback;
pub mod nat;
mod tcp;
#[cfg(test)]
mod tcp_tests;
#[cfg(test)]
mod tests;
mod udp;

pub use arp::{ArpCache, ArpConfig};
pub use ipv4::{
    add_address, add_interface, add_route, install_internet_stack, interface_of, ipv4_of, ping,
    register_transport, route_default_through, send, set_nat, Delivery, DropReason, InterfaceAddress,
    Ipv4Interface, Ipv4L3Protocol, Route, SendError,
};
pub use loopback::LoopbackNetDevice;
pub use nat::{Nat, NatMapping};
pub use tcp::{
    install_tcp, packet_of, payload_of, tcp_of, AcceptCallback, CloseCallback, ErrorCallback, SentCallback,
    SocketCallback, TcpClose, TcpFailure, TcpL4Protocol, TcpSocket, TcpSocketError, TcpSocketParams,
};
pub use udp::{Datagram, SocketError, UdpSocket, FIRST_EPHEMERAL_PORT};

use crate::link::NetDevice;
use crate::network::{Ipv4Address, Ipv4Mask};
use iodsim_core::{ObjectId, Simulation};

/// Gives each device an interface with the next host address of `network/mask` (the first is
/// `network + 1`), as ns-3's `Ipv4AddressHelper::Assign`; returns the addresses in order.
pub fn assign_addresses(
    sim: &mut Simulation,
    devices: &[ObjectId],
    network: Ipv4Address,
    mask: Ipv4Mask,
) -> Result<Vec<Ipv4Address>, SendError> {
    let mut out = Vec::with_capacity(devices.len());
    for (k, &dev) in devices.iter().enumerate() {
        let node = sim.get_as::<dyn NetDevice>(dev)?.core().node.ok_or(SendError::NoStack)?;
        let ip = ipv4_of(sim, node)?;
        let address = Ipv4Address(network.subnet(mask).0 + k as u32 + 1);
        let i = add_interface(sim, ip, dev)?;
        add_address(sim, ip, i, address, mask)?;
        out.push(address);
    }
    Ok(out)
}

/// Adds a default route through `gateway` on the interface whose subnet holds it.
pub fn set_default_route(
    sim: &mut Simulation,
    node: ObjectId,
    gateway: Ipv4Address,
) -> Result<(), SendError> {
    let ip = ipv4_of(sim, node)?;
    let p = sim.get::<Ipv4L3Protocol>(ip)?;
    let interface = p
        .interfaces()
        .iter()
        .position(|i| i.addresses.iter().any(|a| a.mask.is_match(a.local, gateway)))
        .ok_or(SendError::NoRoute(gateway))? as u32;
    add_route(
        sim,
        ip,
        Route { destination: Ipv4Address::ANY, mask: Ipv4Mask::ZERO, gateway, interface, metric: 0 },
    )?;
    Ok(())
}
