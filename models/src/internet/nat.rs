//! Port-based NAT (network address and port translation) in the IPv4 layer: what
//! `ns3::NatApplication` installs on a relay node (spec §2.8).
//!
//! A UDP or TCP packet the node forwards from its internal interface out of its external one
//! leaves with the external interface's address and a NAT port as its source (one port per
//! internal (address, port, protocol), from 1 up to 65535 and then from 1 again, never
//! expiring); a packet arriving on the external interface for that address and a mapped port
//! is translated back and forwarded to the internal host. Checksums are recomputed (the reference leaves them
//! stale, which ns-3's disabled checksums hide). Other packets pass unchanged.

use crate::network::headers::{ip_protocol, Header, Ipv4Header, TcpHeader, UdpHeader};
use crate::network::{Ipv4Address, Packet};

/// One translation: the internal endpoint and its port on the external address.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NatMapping {
    /// IPv4 protocol (UDP or TCP).
    pub protocol: u8,
    /// Internal address.
    pub internal: Ipv4Address,
    /// Internal port.
    pub internal_port: u16,
    /// Port on the external address.
    pub nat_port: u16,
}

/// The translation table of a node.
#[derive(Clone, Debug)]
pub struct Nat {
    /// Interface facing the internal network.
    pub internal: u32,
    /// Interface facing the external network.
    pub external: u32,
    mappings: Vec<NatMapping>,
    next_port: u16,
}

impl Nat {
    /// A table translating between interfaces `internal` and `external`.
    pub fn new(internal: u32, external: u32) -> Nat {
        Nat { internal, external, mappings: Vec::new(), next_port: 1 }
    }

    /// The mappings, in creation order.
    pub fn mappings(&self) -> &[NatMapping] {
        &self.mappings
    }

    fn port_for(&mut self, protocol: u8, internal: Ipv4Address, internal_port: u16) -> u16 {
        if let Some(m) = self
            .mappings
            .iter()
            .find(|m| m.protocol == protocol && m.internal == internal && m.internal_port == internal_port)
        {
            return m.nat_port;
        }
        let nat_port = self.next_port;
        self.next_port = self.next_port.checked_add(1).unwrap_or(1);
        self.mappings.push(NatMapping { protocol, internal, internal_port, nat_port });
        nat_port
    }

    /// Translates an outgoing packet (header `h`, transport packet `p`) to `external_address`.
    pub fn outbound(&mut self, h: &mut Ipv4Header, p: &mut Packet, external_address: Ipv4Address) -> bool {
        let src = h.source;
        rewrite(h, p, |proto, _, src_port| {
            Some((true, external_address, self.port_for(proto, src, src_port)))
        })
    }

    /// Translates an incoming packet back to its internal host; false if no mapping matches.
    pub fn inbound(&mut self, h: &mut Ipv4Header, p: &mut Packet) -> bool {
        let mappings = &self.mappings;
        rewrite(h, p, |proto, dst_port, _| {
            mappings
                .iter()
                .find(|m| m.protocol == proto && m.nat_port == dst_port)
                .map(|m| (false, m.internal, m.internal_port))
        })
    }
}

/// Rewrites the source (`true`) or destination (`false`) address and port of a UDP or TCP
/// packet as `map(protocol, destination port, source port)` says, with a fresh checksum.
fn rewrite(
    h: &mut Ipv4Header,
    p: &mut Packet,
    map: impl FnMut(u8, u16, u16) -> Option<(bool, Ipv4Address, u16)>,
) -> bool {
    match h.protocol {
        ip_protocol::UDP => rewrite_ports(
            h,
            p,
            map,
            |u: &mut UdpHeader| (&mut u.source_port, &mut u.destination_port),
            UdpHeader::compute_checksum,
        ),
        ip_protocol::TCP => rewrite_ports(
            h,
            p,
            map,
            |t: &mut TcpHeader| (&mut t.source_port, &mut t.destination_port),
            TcpHeader::compute_checksum,
        ),
        _ => false,
    }
}

/// [`rewrite`] for the transport header `T`, given its (source, destination) ports and its
/// checksum computation.
fn rewrite_ports<T: Header>(
    h: &mut Ipv4Header,
    p: &mut Packet,
    mut map: impl FnMut(u8, u16, u16) -> Option<(bool, Ipv4Address, u16)>,
    ports: fn(&mut T) -> (&mut u16, &mut u16),
    checksum: fn(&mut T, Ipv4Address, Ipv4Address, &Packet),
) -> bool {
    let Ok(mut t) = p.pop_header::<T>() else { return false };
    let (source_port, destination_port) = ports(&mut t);
    let Some((source, addr, port)) = map(h.protocol, *destination_port, *source_port) else {
        p.push_header(&t);
        return false;
    };
    if source {
        (h.source, *source_port) = (addr, port);
    } else {
        (h.destination, *destination_port) = (addr, port);
    }
    checksum(&mut t, h.source, h.destination, p);
    p.push_header(&t);
    true
}
