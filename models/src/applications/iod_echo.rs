//! IoD-Sim's `ns3::UdpEchoClientApplication` (spec §3.11.4): a UDP client that sends a datagram
//! to `RemoteAddress:RemotePort` at start and then every `Interval`, each carrying a SeqTs
//! header — sequence number (u32, big-endian: datagrams the socket accepted so far) and creation
//! time (u64 ns, big-endian) — followed by zeros. Echoes are counted, with their round-trip
//! time from the header.
//!
//! Difference: the datagram is `PacketSize` bytes, header included, as the reference's comment
//! intends; the reference appends `PacketSize − 4` zeros after the 12-byte header, so its
//! datagrams are `PacketSize + 8` bytes.

use super::tcp_apps::SeqTsHeader;
use super::{stop_udp_sender, udp_socket, AppCore, Application};
use crate::internet::{Datagram, UdpSocket};
use crate::network::address::IPV4_ADDRESS;
use crate::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    register_type, AttrKind, EventId, Object, ObjectId, ObjectType, Simulation, Time, TracedCallback, Unit,
};

/// `ns3::UdpEchoClientApplication`.
#[derive(Debug)]
pub struct UdpEchoClientApplication {
    app: AppCore,
    interval: Time,
    remote: Ipv4Address,
    port: u16,
    size: u32,
    socket: Option<ObjectId>,
    seq: u32,
    next: Option<EventId>,
    echoes: u64,
    tx: TracedCallback<Packet>,
    rx: TracedCallback<(Packet, Time)>,
}

impl Default for UdpEchoClientApplication {
    fn default() -> Self {
        UdpEchoClientApplication {
            app: AppCore::default(),
            interval: Time::from_secs(1),
            remote: Ipv4Address(0x6666_6666),
            port: 100,
            size: 1024,
            socket: None,
            seq: 0,
            next: None,
            echoes: 0,
            tx: TracedCallback::default(),
            rx: TracedCallback::default(),
        }
    }
}

impl Object for UdpEchoClientApplication {}

impl ObjectType for UdpEchoClientApplication {
    const NAME: &'static str = "ns3::UdpEchoClientApplication";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Sends a sequence-numbered, timestamped UDP datagram every Interval (IoD-Sim's echo client).")
            .group("Applications")
            .parent::<dyn Application>()
            .implements::<dyn Application>(|a| a, |a| a)
            .attr_text(
                "Interval",
                "Time between datagrams.",
                AttrKind::time().min(1e-9),
                "1s",
                |a| a.interval,
                |a, v| a.interval = v,
            )
            .attr(
                "RemoteAddress",
                "Destination address.",
                AttrKind::Custom(&IPV4_ADDRESS),
                Ipv4Address(0x6666_6666),
                |a| a.remote,
                |a, v| a.remote = v,
            )
            .attr(
                "RemotePort",
                "Destination port.",
                AttrKind::uint16(Unit::Dimensionless),
                100u16,
                |a| a.port,
                |a, v| a.port = v,
            )
            .attr(
                "PacketSize",
                "Datagram size, the 12-byte header included.",
                AttrKind::uint32(Unit::Byte).min(12.0).max(65_507.0),
                1024u32,
                |a| a.size,
                |a, v| a.size = v,
            )
            .trace("Tx", "A datagram was sent.", |a| &mut a.tx)
            .trace("Rx", "An echo came back (the datagram, its round-trip time).", |a| &mut a.rx)
    }
}
register_type!(UdpEchoClientApplication);

impl Application for UdpEchoClientApplication {
    fn app(&self) -> &AppCore {
        &self.app
    }
    fn app_mut(&mut self) -> &mut AppCore {
        &mut self.app
    }
    fn start(&mut self, me: ObjectId, sim: &mut Simulation) {
        let Some(sock) = udp_socket(sim, &self.app, me, "UdpEchoClientApplication") else { return };
        let _ = UdpSocket::bind(sim, sock, InetSocketAddress::new(Ipv4Address::ANY, 0));
        if let Err(e) = UdpSocket::connect(sim, sock, InetSocketAddress::new(self.remote, self.port)) {
            tracing::warn!(target: "iodsim::applications", "UdpEchoClientApplication {me}: {e}");
        }
        let _ = UdpSocket::set_recv_callback(sim, sock, me, Self::on_echo);
        self.socket = Some(sock);
        self.next = sim.schedule_call(Time::ZERO, Self::send_next, me, 0).ok();
    }
    fn stop(&mut self, _me: ObjectId, sim: &mut Simulation) {
        stop_udp_sender(sim, &mut self.next, &mut self.socket);
    }
}

impl UdpEchoClientApplication {
    /// Datagrams the socket accepted so far (the next sequence number).
    pub fn sent(&self) -> u32 {
        self.seq
    }
    /// Echoes received.
    pub fn echoes(&self) -> u64 {
        self.echoes
    }

    fn send_next(sim: &mut Simulation, me: ObjectId, _: u64) {
        let _ = sim.with::<UdpEchoClientApplication, _>(me, |a, sim| {
            let Some(sock) = a.socket else { return };
            // PacketSize bytes in all: the header, then zeros (virtual: they cost no memory).
            let mut packet =
                Packet::zeros(sim.extension_mut::<PacketUids>(), a.size as usize - SeqTsHeader::SIZE);
            packet.push_header(&SeqTsHeader::now(sim, a.seq));
            a.tx.fire(sim.now(), &packet);
            match UdpSocket::send(sim, sock, packet) {
                Ok(_) => a.seq += 1,
                Err(e) => {
                    tracing::debug!(target: "iodsim::applications", "UdpEchoClientApplication {me}: {e}")
                }
            }
            a.next = sim.schedule_call(a.interval, Self::send_next, me, 0).ok();
        });
    }

    fn on_echo(sim: &mut Simulation, me: ObjectId, d: Datagram) {
        let now = sim.now();
        let sent = d.packet.peek_header::<SeqTsHeader>().ok().map(|h| h.created);
        if let Ok(a) = sim.get_mut::<UdpEchoClientApplication>(me) {
            a.echoes += 1;
            let rtt = sent.map_or(Time::ZERO, |s| now - s);
            a.rx.fire(now, &(d.packet, rtt));
        }
    }
}
