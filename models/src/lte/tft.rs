//! Traffic flow templates (3GPP TS 23.060 §15.3, ns-3's `EpcTft` and `EpcTftClassifier`):
//! which EPS bearer an IPv4 packet travels on. The PGW classifies downlink packets by the
//! UE's TFTs, the UE its uplink packets.
//!
//! A TFT is a list of packet filters (addresses with masks, port ranges, type of service and
//! direction); the classifier tries every filter of every bearer in order of precedence (lower
//! first) and takes the first match. ns-3 ignores the precedence and tries the bearers from the
//! last added down: where precedences are equal (ns-3's default, 255, which IoD-Sim's
//! match-all dedicated bearers all have) that is the order used here too, so the last
//! dedicated bearer takes the traffic as in IoD-Sim.
//!
//! ```
//! use iodsim_models::lte::tft::{Direction, PacketFilter, Tft, TftClassifier};
//! use iodsim_models::network::Ipv4Address;
//! let mut c = TftClassifier::default();
//! c.add(1, Tft::match_all()); // the default bearer
//! let voip = PacketFilter { remote_ports: 5060..=5061, precedence: 10, ..PacketFilter::default() };
//! c.add(2, Tft::new(vec![voip]));
//! let (ue, server) = (Ipv4Address::new(7, 0, 0, 2), Ipv4Address::new(1, 0, 0, 2));
//! assert_eq!(c.classify_flow(Direction::Uplink, server, ue, 5060, 49153, 0), Some(2));
//! assert_eq!(c.classify_flow(Direction::Uplink, server, ue, 80, 49153, 0), Some(1));
//! ```

use crate::network::headers::{ip_protocol, Ipv4Header, TcpHeader, UdpHeader};
use crate::network::{Ipv4Address, Ipv4Mask, Packet};
use std::collections::BTreeMap;
use std::ops::RangeInclusive;

/// Which way a packet goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// Towards the UE.
    Downlink,
    /// From the UE.
    Uplink,
    /// Both (a filter's scope only).
    Bidirectional,
}

impl Direction {
    fn covers(self, packet: Direction) -> bool {
        self == Direction::Bidirectional || self == packet
    }
}

/// One packet filter (ns-3's `EpcTft::PacketFilter`, its defaults: everything matches).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PacketFilter {
    /// Evaluation precedence (lower first; 255 by default).
    pub precedence: u8,
    /// Which packets it applies to.
    pub direction: Direction,
    /// The remote end's address (the server's, for a UE) and mask.
    pub remote_address: Ipv4Address,
    /// The remote mask (`/0`: any address).
    pub remote_mask: Ipv4Mask,
    /// The UE's address and mask.
    pub local_address: Ipv4Address,
    /// The local mask.
    pub local_mask: Ipv4Mask,
    /// Remote ports.
    pub remote_ports: RangeInclusive<u16>,
    /// Local ports.
    pub local_ports: RangeInclusive<u16>,
    /// Type of service, compared under `tos_mask`.
    pub tos: u8,
    /// The type-of-service bits compared (0: none).
    pub tos_mask: u8,
}

impl Default for PacketFilter {
    fn default() -> Self {
        PacketFilter {
            precedence: 255,
            direction: Direction::Bidirectional,
            remote_address: Ipv4Address::ANY,
            remote_mask: Ipv4Mask::ZERO,
            local_address: Ipv4Address::ANY,
            local_mask: Ipv4Mask::ZERO,
            remote_ports: 0..=65535,
            local_ports: 0..=65535,
            tos: 0,
            tos_mask: 0,
        }
    }
}

impl PacketFilter {
    /// Whether a packet going `direction` between `remote` and `local` (ports, type of
    /// service) passes the filter.
    pub fn matches(&self, direction: Direction, flow: &Flow) -> bool {
        self.direction.covers(direction)
            && self.remote_mask.is_match(self.remote_address, flow.remote)
            && self.local_mask.is_match(self.local_address, flow.local)
            && self.remote_ports.contains(&flow.remote_port)
            && self.local_ports.contains(&flow.local_port)
            && flow.tos & self.tos_mask == self.tos & self.tos_mask
    }
}

/// What a filter looks at in a packet, seen from the UE.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Flow {
    /// The far end's address.
    pub remote: Ipv4Address,
    /// The UE's address.
    pub local: Ipv4Address,
    /// The far end's port (0 when the packet has none).
    pub remote_port: u16,
    /// The UE's port.
    pub local_port: u16,
    /// Type of service.
    pub tos: u8,
}

/// A traffic flow template: up to 16 packet filters.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Tft {
    filters: Vec<PacketFilter>,
}

impl Tft {
    /// The most filters a TFT holds (TS 24.008 §10.5.6.12).
    pub const MAX_FILTERS: usize = 16;

    /// A TFT of `filters` (the first 16).
    pub fn new(mut filters: Vec<PacketFilter>) -> Tft {
        filters.truncate(Self::MAX_FILTERS);
        Tft { filters }
    }

    /// ns-3's `EpcTft::Default`: one filter that matches every packet both ways.
    pub fn match_all() -> Tft {
        Tft::new(vec![PacketFilter::default()])
    }

    /// Its filters.
    pub fn filters(&self) -> &[PacketFilter] {
        &self.filters
    }

    /// Adds a filter; false (and nothing added) when the TFT is full.
    pub fn add(&mut self, filter: PacketFilter) -> bool {
        if self.filters.len() >= Self::MAX_FILTERS {
            return false;
        }
        self.filters.push(filter);
        true
    }
}

/// The TFTs of one UE's bearers and the classification of its packets (ns-3's
/// `EpcTftClassifier`), ports of fragmented datagrams remembered from their first fragment.
#[derive(Clone, Debug, Default)]
pub struct TftClassifier {
    tfts: BTreeMap<u8, Tft>,
    /// (source, destination, protocol, identification) → (local, remote) ports.
    fragments: BTreeMap<(Ipv4Address, Ipv4Address, u8, u16), (u16, u16)>,
}

impl TftClassifier {
    /// Adds (or replaces) the TFT of bearer `bearer`.
    pub fn add(&mut self, bearer: u8, tft: Tft) {
        self.tfts.insert(bearer, tft);
    }

    /// Removes bearer `bearer`'s TFT.
    pub fn remove(&mut self, bearer: u8) {
        self.tfts.remove(&bearer);
    }

    /// The bearer of an IPv4 packet going `direction` (the packet starts with its IPv4 header);
    /// `None` when no filter matches or it is not IPv4.
    pub fn classify(&mut self, packet: &Packet, direction: Direction) -> Option<u8> {
        let mut p = packet.clone();
        let ip = p.pop_header::<Ipv4Header>().ok()?;
        let key = (ip.source, ip.destination, ip.protocol, ip.identification);
        let ports = if ip.fragment_offset == 0 {
            let ports = match ip.protocol {
                ip_protocol::UDP if ip.payload_size >= 8 => {
                    p.peek_header::<UdpHeader>().ok().map(|u| (u.source_port, u.destination_port))
                }
                ip_protocol::TCP if ip.payload_size >= 20 => {
                    p.peek_header::<TcpHeader>().ok().map(|t| (t.source_port, t.destination_port))
                }
                _ => None,
            };
            if let (Some(ports), true) = (ports, ip.more_fragments) {
                self.fragments.insert(key, ports);
            }
            ports
        } else {
            let ports = self.fragments.get(&key).copied();
            if !ip.more_fragments {
                self.fragments.remove(&key);
            }
            ports
        };
        let (source_port, destination_port) = ports.unwrap_or((0, 0));
        let flow = match direction {
            Direction::Downlink => Flow {
                remote: ip.source,
                local: ip.destination,
                remote_port: source_port,
                local_port: destination_port,
                tos: ip.tos,
            },
            _ => Flow {
                remote: ip.destination,
                local: ip.source,
                remote_port: destination_port,
                local_port: source_port,
                tos: ip.tos,
            },
        };
        self.classify_with(direction, &flow)
    }

    /// [`TftClassifier::classify`] of a flow given by its fields (seen from the UE).
    pub fn classify_flow(
        &self,
        direction: Direction,
        remote: Ipv4Address,
        local: Ipv4Address,
        remote_port: u16,
        local_port: u16,
        tos: u8,
    ) -> Option<u8> {
        self.classify_with(direction, &Flow { remote, local, remote_port, local_port, tos })
    }

    /// Every filter by precedence (lower first), then by bearer, the last added first (ns-3's
    /// order), then in the TFT's order; the first that matches names the bearer.
    fn classify_with(&self, direction: Direction, flow: &Flow) -> Option<u8> {
        let mut best: Option<(u8, u8)> = None; // (precedence, bearer)
        for (&bearer, tft) in self.tfts.iter().rev() {
            for f in &tft.filters {
                if best.is_some_and(|(p, _)| f.precedence >= p) {
                    continue;
                }
                if f.matches(direction, flow) {
                    best = Some((f.precedence, bearer));
                }
            }
        }
        best.map(|b| b.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::PacketUids;

    fn packet(src: Ipv4Address, dst: Ipv4Address, sport: u16, dport: u16, tos: u8) -> Packet {
        let mut uids = PacketUids::default();
        let mut p = Packet::zeros(&mut uids, 100);
        p.push_header(&UdpHeader { source_port: sport, destination_port: dport, length: 108, checksum: 0 });
        let mut ip = Ipv4Header::default();
        (ip.tos, ip.payload_size, ip.protocol, ip.source, ip.destination) =
            (tos, 108, ip_protocol::UDP, src, dst);
        p.push_header(&ip);
        p
    }

    /// ns-3's classifier suite (`eps-tft-classifier`, its IPv4 cases): TFT 1 with two
    /// address filters, TFT 2 with four port filters, the default TFT, and the two combined;
    /// each case a direction, source and destination address and port, and the bearer (0: none).
    #[test]
    fn classifies_as_the_ns3_suite() {
        let addr = |s: &str| s.parse::<Ipv4Address>().unwrap();
        let mask = |bits| Ipv4Mask::from_bits(bits).unwrap();
        let f = PacketFilter::default;
        let tft1 = Tft::new(vec![
            PacketFilter {
                remote_address: addr("1.0.0.0"),
                remote_mask: mask(0xff00_0000),
                local_address: addr("2.0.0.0"),
                local_mask: mask(0xff00_0000),
                ..f()
            },
            PacketFilter {
                remote_address: addr("3.3.3.0"),
                remote_mask: mask(0xffff_ff00),
                local_address: addr("4.4.4.0"),
                local_mask: mask(0xffff_ff00),
                ..f()
            },
        ]);
        let (p1, p2) = (
            PacketFilter { remote_ports: 1024..=1035, ..f() },
            PacketFilter { local_ports: 3456..=3489, ..f() },
        );
        let (p3, p4) = (
            PacketFilter { local_ports: 7895..=7895, ..f() },
            PacketFilter { remote_ports: 5897..=5897, ..f() },
        );
        let tft2 = Tft::new(vec![p1, p2, p3.clone(), p4.clone()]);
        use Direction::{Downlink as D, Uplink as U};
        type Case = (Direction, &'static str, &'static str, u16, u16, u8, u8);
        let addresses: [Case; 6] = [
            (U, "2.2.3.4", "1.1.1.1", 4, 1234, 0, 1),
            (U, "2.2.3.4", "1.0.0.0", 2, 123, 5, 1),
            (U, "6.2.3.4", "1.1.1.1", 4, 1234, 0, 0),
            (D, "3.3.3.4", "4.4.4.1", 4, 1234, 0, 1),
            (D, "3.3.4.4", "4.4.4.1", 4, 1234, 0, 0),
            (U, "3.3.3.4", "4.4.2.1", 4, 1234, 0, 0),
        ];
        let ports: [Case; 18] = [
            (U, "9.1.1.1", "8.1.1.1", 4, 1024, 0, 2),
            (U, "9.1.1.1", "8.1.1.1", 4, 1025, 0, 2),
            (U, "9.1.1.1", "8.1.1.1", 4, 1035, 0, 2),
            (U, "9.1.1.1", "8.1.1.1", 4, 1234, 0, 0),
            (D, "9.1.1.1", "8.1.1.1", 4, 1024, 0, 0),
            (D, "9.1.1.1", "8.1.1.1", 4, 1025, 0, 0),
            (D, "9.1.1.1", "8.1.1.1", 4, 1035, 0, 0),
            (U, "9.1.1.1", "8.1.1.1", 4, 3456, 0, 0),
            (U, "9.1.1.1", "8.1.1.1", 4, 3457, 0, 0),
            (U, "9.1.1.1", "8.1.1.1", 4, 3489, 0, 0),
            (U, "9.1.1.1", "8.1.1.1", 3456, 6, 0, 2),
            (D, "9.1.1.1", "8.1.1.1", 3461, 3461, 0, 2),
            (D, "9.1.1.1", "8.1.1.1", 9, 3489, 0, 2),
            (D, "9.1.1.1", "8.1.1.1", 9, 7895, 0, 2),
            (U, "9.1.1.1", "8.1.1.1", 7895, 10, 0, 2),
            (U, "9.1.1.1", "8.1.1.1", 9, 5897, 0, 2),
            (D, "9.1.1.1", "8.1.1.1", 5897, 10, 0, 2),
            (D, "9.1.1.1", "8.1.1.1", 9, 3489, 0, 2),
        ];
        let run = |c: &mut TftClassifier, cases: &[Case], map: &dyn Fn(u8) -> u8, name: &str| {
            for &(dir, src, dst, sport, dport, tos, want) in cases {
                let got = c.classify(&packet(addr(src), addr(dst), sport, dport, tos), dir).unwrap_or(0);
                assert_eq!(got, map(want), "{name}: {dir:?} {src}:{sport} > {dst}:{dport}");
            }
        };
        // c1: the two TFTs alone.
        let mut c1 = TftClassifier::default();
        c1.add(1, tft1.clone());
        c1.add(2, tft2.clone());
        run(&mut c1, &addresses, &|w| w, "c1");
        run(&mut c1, &ports, &|w| w, "c1");
        // c2: the default TFT takes everything.
        let mut c2 = TftClassifier::default();
        c2.add(1, Tft::match_all());
        run(&mut c2, &addresses, &|_| 1, "c2");
        run(&mut c2, &ports, &|_| 1, "c2");
        // c3: default (1), TFT 1 (2), TFT 2 (3): the dedicated ones first, the default for
        // the rest.
        let mut c3 = TftClassifier::default();
        c3.add(1, Tft::match_all());
        c3.add(2, tft1);
        c3.add(3, tft2);
        run(&mut c3, &addresses, &|w| if w == 1 { 2 } else { 1 }, "c3");
        run(&mut c3, &ports, &|w| if w == 2 { 3 } else { 1 }, "c3");
        // c4: one port filter per TFT.
        let mut c4 = TftClassifier::default();
        c4.add(1, Tft::new(vec![p3]));
        c4.add(2, Tft::new(vec![p4]));
        let c4_cases: [Case; 5] = [
            (D, "9.1.1.1", "8.1.1.1", 9, 3489, 0, 0),
            (D, "9.1.1.1", "8.1.1.1", 9, 7895, 0, 1),
            (U, "9.1.1.1", "8.1.1.1", 7895, 10, 0, 1),
            (U, "9.1.1.1", "8.1.1.1", 9, 5897, 0, 2),
            (D, "9.1.1.1", "8.1.1.1", 5897, 10, 0, 2),
        ];
        run(&mut c4, &c4_cases, &|w| w, "c4");
    }

    /// Precedence decides before the bearer order; the type of service under its mask.
    #[test]
    fn precedence_and_tos() {
        let mut c = TftClassifier::default();
        c.add(1, Tft::match_all());
        c.add(2, Tft::match_all());
        let any = Ipv4Address::ANY;
        assert_eq!(c.classify_flow(Direction::Downlink, any, any, 1, 1, 0), Some(2), "the last added");
        let video = PacketFilter { precedence: 3, tos: 0xb8, tos_mask: 0xfc, ..PacketFilter::default() };
        c.add(1, Tft::new(vec![PacketFilter::default(), video]));
        assert_eq!(c.classify_flow(Direction::Downlink, any, any, 1, 1, 0xb9), Some(1), "EF by precedence");
        assert_eq!(c.classify_flow(Direction::Downlink, any, any, 1, 1, 0), Some(2));
        let mut full = Tft::default();
        assert!((0..16).all(|_| full.add(PacketFilter::default())));
        assert!(!full.add(PacketFilter::default()));
    }

    /// A fragmented datagram: the later fragments take the ports of the first.
    #[test]
    fn fragments_keep_their_ports() {
        let a = Ipv4Address::new;
        let mut c = TftClassifier::default();
        c.add(1, Tft::match_all());
        c.add(2, Tft::new(vec![PacketFilter { remote_ports: 9..=9, ..PacketFilter::default() }]));
        let (ue, server) = (a(7, 0, 0, 2), a(1, 0, 0, 2));
        let mut first = packet(ue, server, 49153, 9, 0);
        let mut ip = first.pop_header::<Ipv4Header>().unwrap();
        (ip.more_fragments, ip.identification) = (true, 7);
        first.push_header(&ip);
        assert_eq!(c.classify(&first, Direction::Uplink), Some(2));
        let mut uids = PacketUids::default();
        let mut rest = Packet::zeros(&mut uids, 60);
        let mut tail = ip.clone();
        (tail.more_fragments, tail.fragment_offset, tail.payload_size) = (false, 1480, 60);
        rest.push_header(&tail);
        assert_eq!(c.classify(&rest, Direction::Uplink), Some(2), "the ports of the first fragment");
        assert_eq!(c.classify(&rest, Direction::Uplink), Some(1), "forgotten after the last");
    }
}
