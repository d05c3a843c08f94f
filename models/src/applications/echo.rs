//! `ns3::UdpEchoClient` and `ns3::UdpEchoServer`: the client sends `MaxPackets` datagrams of
//! `PacketSize` bytes every `Interval`; the server sends each one back.

use super::{stop_udp_sender, udp_socket, AppCore, Application};
use crate::internet::{Datagram, UdpSocket};
use crate::network::address::IPV4_ADDRESS;
use crate::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    register_type, AttrKind, EventId, Object, ObjectId, ObjectType, Simulation, Time, TracedCallback, Unit,
};

/// The echo client.
#[derive(Debug)]
pub struct UdpEchoClient {
    app: AppCore,
    max_packets: u32,
    interval: Time,
    remote: Ipv4Address,
    port: u16,
    size: u32,
    socket: Option<ObjectId>,
    sent: u32,
    next: Option<EventId>,
    tx: TracedCallback<Packet>,
    rx: TracedCallback<(Packet, InetSocketAddress)>,
}

impl Default for UdpEchoClient {
    fn default() -> Self {
        UdpEchoClient {
            app: AppCore::default(),
            max_packets: 100,
            interval: Time::from_secs(1),
            remote: Ipv4Address::ANY,
            port: 0,
            size: 100,
            socket: None,
            sent: 0,
            next: None,
            tx: TracedCallback::default(),
            rx: TracedCallback::default(),
        }
    }
}

impl Object for UdpEchoClient {}

impl ObjectType for UdpEchoClient {
    const NAME: &'static str = "ns3::UdpEchoClient";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Sends datagrams to an echo server and receives their echoes.")
            .group("Applications")
            .parent::<dyn Application>()
            .implements::<dyn Application>(|a| a, |a| a)
            .attr(
                "MaxPackets",
                "How many datagrams to send (0: no limit).",
                AttrKind::uint32(Unit::Dimensionless),
                100u32,
                |a| a.max_packets,
                |a, v| a.max_packets = v,
            )
            .attr_text(
                "Interval",
                "Time between datagrams.",
                AttrKind::time().min(0.0),
                "1s",
                |a| a.interval,
                |a, v| a.interval = v,
            )
            .attr(
                "RemoteAddress",
                "The server's address.",
                AttrKind::Custom(&IPV4_ADDRESS),
                Ipv4Address::ANY,
                |a| a.remote,
                |a, v| a.remote = v,
            )
            .attr(
                "RemotePort",
                "The server's port.",
                AttrKind::uint16(Unit::Dimensionless),
                0u16,
                |a| a.port,
                |a, v| a.port = v,
            )
            .attr(
                "PacketSize",
                "Payload bytes of each datagram.",
                AttrKind::uint32(Unit::Byte).max(65507.0),
                100u32,
                |a| a.size,
                |a, v| a.size = v,
            )
            .trace("Tx", "A datagram was sent.", |a| &mut a.tx)
            .trace("Rx", "An echo arrived: (payload, sender).", |a| &mut a.rx)
    }
}
register_type!(UdpEchoClient);

impl Application for UdpEchoClient {
    fn app(&self) -> &AppCore {
        &self.app
    }
    fn app_mut(&mut self) -> &mut AppCore {
        &mut self.app
    }
    fn start(&mut self, me: ObjectId, sim: &mut Simulation) {
        let Some(sock) = udp_socket(sim, &self.app, me, "UdpEchoClient") else { return };
        let _ = UdpSocket::connect(sim, sock, InetSocketAddress::new(self.remote, self.port));
        let _ = UdpSocket::set_recv_callback(sim, sock, me, Self::on_echo);
        self.socket = Some(sock);
        self.next = sim.schedule_call(Time::ZERO, Self::send_next, me, 0).ok();
    }
    fn stop(&mut self, _me: ObjectId, sim: &mut Simulation) {
        stop_udp_sender(sim, &mut self.next, &mut self.socket);
    }
}

impl UdpEchoClient {
    /// Datagrams sent so far.
    pub fn sent(&self) -> u32 {
        self.sent
    }

    fn send_next(sim: &mut Simulation, me: ObjectId, _: u64) {
        let _ = sim.with::<UdpEchoClient, _>(me, |a, sim| {
            let Some(sock) = a.socket else { return };
            let packet = Packet::zeros(sim.extension_mut::<PacketUids>(), a.size as usize);
            a.tx.fire(sim.now(), &packet);
            if let Err(e) = UdpSocket::send(sim, sock, packet) {
                tracing::debug!(target: "iodsim::applications", "UdpEchoClient {me}: {e}");
            }
            a.sent += 1;
            a.next = if a.max_packets == 0 || a.sent < a.max_packets {
                sim.schedule_call(a.interval, Self::send_next, me, 0).ok()
            } else {
                None
            };
        });
    }

    fn on_echo(sim: &mut Simulation, me: ObjectId, d: Datagram) {
        let now = sim.now();
        if let Ok(a) = sim.get_mut::<UdpEchoClient>(me) {
            a.rx.fire(now, &(d.packet, d.from));
        }
    }
}

/// The echo server.
#[derive(Debug, Default)]
pub struct UdpEchoServer {
    app: AppCore,
    port: u16,
    socket: Option<ObjectId>,
    rx: TracedCallback<(Packet, InetSocketAddress)>,
}

impl Object for UdpEchoServer {}

impl ObjectType for UdpEchoServer {
    const NAME: &'static str = "ns3::UdpEchoServer";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Sends every datagram it receives back to its sender.")
            .group("Applications")
            .parent::<dyn Application>()
            .implements::<dyn Application>(|a| a, |a| a)
            .attr(
                "Port",
                "The port to listen on.",
                AttrKind::uint16(Unit::Dimensionless),
                9u16,
                |a| a.port,
                |a, v| a.port = v,
            )
            .trace("Rx", "A datagram arrived: (payload, sender).", |a| &mut a.rx)
    }
}
register_type!(UdpEchoServer);

impl Application for UdpEchoServer {
    fn app(&self) -> &AppCore {
        &self.app
    }
    fn app_mut(&mut self) -> &mut AppCore {
        &mut self.app
    }
    fn start(&mut self, me: ObjectId, sim: &mut Simulation) {
        let Some(sock) = udp_socket(sim, &self.app, me, "UdpEchoServer") else { return };
        if let Err(e) = UdpSocket::bind(sim, sock, InetSocketAddress::new(Ipv4Address::ANY, self.port)) {
            tracing::warn!(target: "iodsim::applications", "UdpEchoServer {me}: {e}");
            return;
        }
        let _ = UdpSocket::set_recv_callback(sim, sock, me, Self::on_datagram);
        self.socket = Some(sock);
    }
    fn stop(&mut self, _me: ObjectId, sim: &mut Simulation) {
        if let Some(s) = self.socket.take() {
            let _ = UdpSocket::close(sim, s);
        }
    }
}

impl UdpEchoServer {
    fn on_datagram(sim: &mut Simulation, me: ObjectId, d: Datagram) {
        let now = sim.now();
        let Ok(a) = sim.get_mut::<UdpEchoServer>(me) else { return };
        a.rx.fire(now, &(d.packet.clone(), d.from));
        let Some(sock) = a.socket else { return };
        let _ = UdpSocket::send_to(sim, sock, d.packet, d.from);
    }
}
