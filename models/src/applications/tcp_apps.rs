//! IoD-Sim's TCP applications (spec §3.11.3): `ns3::TcpEchoServerApplication`,
//! `ns3::TcpStorageClientApplication` and `ns3::TcpStubClientApplication`, with the attributes
//! of their common base `ns3::TcpClientServerApplication` (`Address`, `Port` 4242).
//!
//! Each client PDU is a 12-byte header — sequence number (u32, big-endian, from 0) and creation
//! time (u64 ns, big-endian) — followed by the payload pattern: 16-bit little-endian counters
//! 0, 1, 2, … (an odd last byte is 0, where the reference leaves uninitialised memory).
//!
//! Where the reference does not do what its names say (spec §7), these do:
//! - the echo server echoes what it receives (the reference only logs it), and at the default
//!   `Address` 127.0.0.1 it listens on every address (the reference then accepts only loopback
//!   connections, so the shipped `test_periphstream-*` streams could never connect);
//! - the stub client starts (the reference never schedules it), connects with retries every
//!   0.5 s and sends `PayloadSize` bytes every 1/`TxFrequency` s;
//! - the storage client frees the storage when TCP *acknowledges* the data, not when the socket
//!   accepts it.

use super::{AppCore, Application};
use crate::internet::{TcpClose, TcpFailure, TcpSocket, TcpSocketError};
use crate::network::address::IPV4_ADDRESS;
use crate::network::headers::{Header, HeaderError};
use crate::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};
use crate::peripherals::StoragePeripheral;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    register_interface, register_type, AttrKind, EventId, Object, ObjectId, ObjectType, Simulation, Time,
    TracedCallback, Unit,
};
use std::collections::VecDeque;

/// The 12-byte header in front of the reference's echo and TCP client payloads (ns-3's
/// `SeqTsHeader`): a sequence number and the creation time in nanoseconds, big-endian.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeqTsHeader {
    /// Sequence number.
    pub seq: u32,
    /// When the payload was created.
    pub created: Time,
}

impl SeqTsHeader {
    /// Its size in bytes.
    pub const SIZE: usize = 12;

    /// The header of payload `seq` created now.
    pub fn now(sim: &Simulation, seq: u32) -> SeqTsHeader {
        SeqTsHeader { seq, created: sim.now() }
    }
}

impl Header for SeqTsHeader {
    fn serialized_size(&self) -> usize {
        Self::SIZE
    }
    fn serialize(&self, b: &mut [u8]) {
        b[..4].copy_from_slice(&self.seq.to_be_bytes());
        b[4..12].copy_from_slice(&(self.created.as_nanos().max(0) as u64).to_be_bytes());
    }
    fn deserialize(b: &[u8]) -> Result<(Self, usize), HeaderError> {
        HeaderError::need("SeqTsHeader", Self::SIZE, b)?;
        let seq = u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        let t = u64::from_be_bytes(b[4..12].try_into().expect("8 bytes"));
        Ok((SeqTsHeader { seq, created: Time::from_nanos(t as i64) }, Self::SIZE))
    }
}

/// A client PDU: the header and `payload` bytes of the counter pattern.
pub fn tcp_pdu(sim: &mut Simulation, seq: u32, payload: usize) -> Packet {
    let mut bytes = Vec::with_capacity(payload);
    for i in 0..payload / 2 {
        bytes.extend_from_slice(&(i as u16).to_le_bytes());
    }
    if payload % 2 == 1 {
        bytes.push(0);
    }
    let uid = sim.extension_mut::<PacketUids>().next();
    let mut p = Packet::from_vec(uid, bytes);
    p.push_header(&SeqTsHeader::now(sim, seq));
    p
}

/// What the TCP applications share (ns-3's `ns3::TcpClientServerApplication`): the address and
/// port (remote for clients, listening for servers) and the `ConnectionEstablished` trace.
#[derive(Debug)]
pub struct TcpEndpoint {
    /// Remote address (clients) or listening address (servers).
    pub address: Ipv4Address,
    /// Remote or listening port.
    pub port: u16,
    established: TracedCallback<ObjectId>,
}

impl Default for TcpEndpoint {
    fn default() -> Self {
        TcpEndpoint { address: Ipv4Address::LOOPBACK, port: 4242, established: TracedCallback::default() }
    }
}

/// `ns3::TcpClientServerApplication`: the base of the TCP applications.
pub trait TcpClientServerApplication: Application {
    /// The shared part.
    fn endpoint(&self) -> &TcpEndpoint;
    /// The shared part, mutably.
    fn endpoint_mut(&mut self) -> &mut TcpEndpoint;
}

fn describe_tcp_client_server(
    t: TypeBuilder<dyn TcpClientServerApplication>,
) -> TypeBuilder<dyn TcpClientServerApplication> {
    t.help("A TCP application with an address and a port: the base of the IoD TCP clients and servers.")
        .group("Applications")
        .parent::<dyn Application>()
        .attr(
            "Address",
            "Remote address for clients; listening address for servers (a server at the default 127.0.0.1 listens on every address).",
            AttrKind::Custom(&IPV4_ADDRESS),
            Ipv4Address::LOOPBACK,
            |a| a.endpoint().address,
            |a, v| a.endpoint_mut().address = v,
        )
        .attr("Port", "Remote port for clients; listening port for servers.", AttrKind::uint16(Unit::Dimensionless), 4242u16, |a| a.endpoint().port, |a, v| a.endpoint_mut().port = v)
        .trace("ConnectionEstablished", "A connection was established (the socket).", |a| &mut a.endpoint_mut().established)
}
register_interface!(
    dyn TcpClientServerApplication,
    "ns3::TcpClientServerApplication",
    describe_tcp_client_server
);

macro_rules! tcp_client_server {
    ($t:ty) => {
        impl TcpClientServerApplication for $t {
            fn endpoint(&self) -> &TcpEndpoint {
                &self.ep
            }
            fn endpoint_mut(&mut self) -> &mut TcpEndpoint {
                &mut self.ep
            }
        }
    };
}

/// The clients' `PayloadSize` (bytes after the 12-byte header; at most 65 535 − 64 − 1).
macro_rules! payload_size_attr {
    ($t:ty) => {
        |t: TypeBuilder<$t>| {
            t.attr(
                "PayloadSize",
                "Payload bytes per PDU (after the 12-byte header).",
                AttrKind::uint16(Unit::Byte).min(1.0).max(65_470.0),
                65_470u16,
                |a| a.payload_size,
                |a, v| a.payload_size = v,
            )
        }
    };
}

// ---------------------------------------------------------------------------------------------
// Echo server

/// `ns3::TcpEchoServerApplication`: accepts every connection on `Address:Port` and echoes what
/// it receives.
#[derive(Debug, Default)]
pub struct TcpEchoServerApplication {
    app: AppCore,
    ep: TcpEndpoint,
    socket: Option<ObjectId>,
    rx: TracedCallback<(Packet, InetSocketAddress)>,
    tx: TracedCallback<(Packet, InetSocketAddress)>,
    received_bytes: u64,
}

impl Object for TcpEchoServerApplication {}

impl ObjectType for TcpEchoServerApplication {
    const NAME: &'static str = "ns3::TcpEchoServerApplication";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help(
            "Accepts TCP connections on Address:Port (default: every address) and echoes what it receives.",
        )
        .group("Applications")
        .parent::<dyn TcpClientServerApplication>()
        .implements::<dyn Application>(|a| a, |a| a)
        .implements::<dyn TcpClientServerApplication>(|a| a, |a| a)
        .trace("Rx", "Bytes were received (the packet, the sender).", |a| &mut a.rx)
        .trace("Tx", "Bytes were echoed (the packet, the peer).", |a| &mut a.tx)
    }
}
register_type!(TcpEchoServerApplication);
tcp_client_server!(TcpEchoServerApplication);

impl Application for TcpEchoServerApplication {
    fn app(&self) -> &AppCore {
        &self.app
    }
    fn app_mut(&mut self) -> &mut AppCore {
        &mut self.app
    }
    fn start(&mut self, me: ObjectId, sim: &mut Simulation) {
        let Some(node) = self.app.node else { return };
        // At the default loopback address a server on a drone network could serve nobody.
        let address =
            if self.ep.address == Ipv4Address::LOOPBACK { Ipv4Address::ANY } else { self.ep.address };
        let local = InetSocketAddress::new(address, self.ep.port);
        let result = (|| -> Result<ObjectId, TcpSocketError> {
            let sock = TcpSocket::create(sim, node)?;
            TcpSocket::bind(sim, sock, local)?;
            TcpSocket::set_recv_callback(sim, sock, me, Self::on_data)?;
            TcpSocket::set_close_callback(sim, sock, me, Self::on_close)?;
            TcpSocket::listen(sim, sock, me, Self::on_accept)?;
            Ok(sock)
        })();
        match result {
            Ok(sock) => self.socket = Some(sock),
            Err(e) => {
                tracing::warn!(target: "iodsim::applications", "TcpEchoServerApplication {me}: cannot listen on {local}: {e}")
            }
        }
    }
    fn stop(&mut self, _me: ObjectId, sim: &mut Simulation) {
        if let Some(s) = self.socket.take() {
            let _ = TcpSocket::close(sim, s);
        }
    }
}

impl TcpEchoServerApplication {
    /// Bytes received on all connections.
    pub fn received_bytes(&self) -> u64 {
        self.received_bytes
    }

    fn on_accept(sim: &mut Simulation, me: ObjectId, sock: ObjectId, _from: InetSocketAddress) {
        let now = sim.now();
        if let Ok(a) = sim.get_mut::<TcpEchoServerApplication>(me) {
            a.ep.established.fire(now, &sock);
        }
    }

    fn on_data(sim: &mut Simulation, me: ObjectId, sock: ObjectId) {
        let from = sim.get::<TcpSocket>(sock).ok().and_then(TcpSocket::remote).unwrap_or_default();
        while let Ok(p) = TcpSocket::recv(sim, sock, usize::MAX) {
            if p.is_empty() {
                break;
            }
            let now = sim.now();
            if let Ok(a) = sim.get_mut::<TcpEchoServerApplication>(me) {
                a.received_bytes += p.len() as u64;
                a.rx.fire_with(now, || (p.clone(), from));
            }
            tracing::debug!(target: "iodsim::applications", "Rx Packet (Size={},Sender={from})", p.len());
            match TcpSocket::send(sim, sock, p.clone()) {
                Ok(_) => {
                    if let Ok(a) = sim.get_mut::<TcpEchoServerApplication>(me) {
                        a.tx.fire_with(now, || (p, from));
                    }
                }
                Err(e) => {
                    tracing::warn!(target: "iodsim::applications", "TcpEchoServerApplication {me}: echo to {from}: {e}")
                }
            }
        }
    }

    fn on_close(sim: &mut Simulation, _me: ObjectId, sock: ObjectId, how: TcpClose) {
        if how == TcpClose::PeerClosed {
            let _ = TcpSocket::close(sim, sock);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Storage and stub clients

/// What the two clients share: the connection and the PDUs in flight.
#[derive(Debug, Default)]
struct ClientLink {
    socket: Option<ObjectId>,
    connected: bool,
    seq: u32,
    /// Per PDU accepted by TCP and not yet acknowledged: its size and the storage bits it
    /// carries.
    in_flight: VecDeque<(u64, u64)>,
    /// Bytes of the oldest in-flight PDU already acknowledged.
    acked_partial: u64,
    sent_pdus: u64,
}

/// Opens a connection from `node` for the application `me` (which may be lent out: called from
/// its `start`).
fn connect_link(
    sim: &mut Simulation,
    (me, node): (ObjectId, Option<ObjectId>),
    remote: InetSocketAddress,
    f: Callbacks,
) -> Option<ObjectId> {
    let sock = TcpSocket::create(sim, node?).ok()?;
    let _ = TcpSocket::set_connect_callback(sim, sock, me, f.connected);
    let _ = TcpSocket::set_sent_callback(sim, sock, me, f.sent);
    let _ = TcpSocket::set_error_callback(sim, sock, me, f.error);
    let _ = TcpSocket::set_recv_callback(sim, sock, me, f.received);
    match TcpSocket::connect(sim, sock, remote) {
        Ok(()) => Some(sock),
        Err(e) => {
            tracing::warn!(target: "iodsim::applications", "TCP client {me}: connect to {remote}: {e}");
            None
        }
    }
}

#[derive(Clone, Copy)]
struct Callbacks {
    connected: fn(&mut Simulation, ObjectId, ObjectId),
    sent: fn(&mut Simulation, ObjectId, ObjectId, u64),
    error: fn(&mut Simulation, ObjectId, ObjectId, TcpFailure),
    received: fn(&mut Simulation, ObjectId, ObjectId),
}

/// Everything readable on `sock` (what an echo server sends back), as one packet.
fn read_all(sim: &mut Simulation, sock: ObjectId) -> Option<Packet> {
    let mut all: Option<Packet> = None;
    while let Ok(p) = TcpSocket::recv(sim, sock, usize::MAX) {
        if p.is_empty() {
            break;
        }
        match all.as_mut() {
            Some(a) => a.append(&p),
            None => all = Some(p),
        }
    }
    all
}

impl ClientLink {
    /// Acknowledged bytes: the storage bits of the PDUs now wholly acknowledged.
    fn acknowledge(&mut self, bytes: u64) -> u64 {
        let mut freed = 0;
        let mut left = bytes + self.acked_partial;
        self.acked_partial = 0;
        while let Some(&(size, bits)) = self.in_flight.front() {
            if left < size {
                self.acked_partial = left;
                break;
            }
            left -= size;
            freed += bits;
            self.in_flight.pop_front();
        }
        freed
    }
}

/// How to reach a client's link.
type LinkOf = fn(&mut Simulation, ObjectId) -> Option<&mut ClientLink>;

fn storage_link(sim: &mut Simulation, me: ObjectId) -> Option<&mut ClientLink> {
    sim.get_mut::<TcpStorageClientApplication>(me).ok().map(|a| &mut a.link)
}

fn stub_link(sim: &mut Simulation, me: ObjectId) -> Option<&mut ClientLink> {
    sim.get_mut::<TcpStubClientApplication>(me).ok().map(|a| &mut a.link)
}

/// Sends one PDU of `payload` bytes carrying `bits` of storage data; `None` if TCP refused it.
fn send_pdu(
    sim: &mut Simulation,
    (me, sock): (ObjectId, ObjectId),
    link: LinkOf,
    payload: usize,
    bits: u64,
) -> Option<Packet> {
    let seq = link(sim, me)?.seq;
    let pdu = tcp_pdu(sim, seq, payload);
    let size = pdu.len() as u64;
    match TcpSocket::send(sim, sock, pdu.clone()) {
        Ok(_) => {
            let l = link(sim, me)?;
            l.seq = l.seq.wrapping_add(1);
            l.in_flight.push_back((size, bits));
            l.sent_pdus += 1;
            Some(pdu)
        }
        Err(e) => {
            tracing::warn!(target: "iodsim::applications", "Error while sending {payload} bytes: {e}");
            None
        }
    }
}

/// `ns3::TcpStorageClientApplication`: offloads the drone's storage peripheral over TCP, in
/// PDUs of `PayloadSize` bytes, freeing the storage as TCP acknowledges the data.
#[derive(Debug)]
pub struct TcpStorageClientApplication {
    app: AppCore,
    ep: TcpEndpoint,
    payload_size: u16,
    link: ClientLink,
    /// The node's storage peripheral, found at start.
    storage: Option<ObjectId>,
    tx: TracedCallback<Packet>,
    rx: TracedCallback<Packet>,
    freed_bits: u64,
}

impl Default for TcpStorageClientApplication {
    fn default() -> Self {
        TcpStorageClientApplication {
            app: AppCore::default(),
            ep: TcpEndpoint::default(),
            payload_size: 65_470,
            link: ClientLink::default(),
            storage: None,
            tx: TracedCallback::default(),
            rx: TracedCallback::default(),
            freed_bits: 0,
        }
    }
}

impl Object for TcpStorageClientApplication {}

impl ObjectType for TcpStorageClientApplication {
    const NAME: &'static str = "ns3::TcpStorageClientApplication";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        let t = t
            .help("Sends the drone's stored data over TCP and frees the storage as it is acknowledged.")
            .group("Applications")
            .parent::<dyn TcpClientServerApplication>()
            .implements::<dyn Application>(|a| a, |a| a)
            .implements::<dyn TcpClientServerApplication>(|a| a, |a| a)
            .trace("Tx", "A PDU was accepted by TCP.", |a| &mut a.tx)
            .trace("Rx", "Bytes came back from the server (its echo).", |a| &mut a.rx);
        payload_size_attr!(Self)(t)
    }
}
register_type!(TcpStorageClientApplication);
tcp_client_server!(TcpStorageClientApplication);

/// How often the storage client looks at the storage (the reference sends 0.1 s after each
/// change of its free space).
const STORAGE_POLL: Time = Time::from_millis(100);

impl Application for TcpStorageClientApplication {
    fn app(&self) -> &AppCore {
        &self.app
    }
    fn app_mut(&mut self) -> &mut AppCore {
        &mut self.app
    }
    fn start(&mut self, me: ObjectId, sim: &mut Simulation) {
        let remote = InetSocketAddress::new(self.ep.address, self.ep.port);
        let cb = Callbacks {
            connected: Self::on_connected,
            sent: Self::on_sent,
            error: Self::on_error,
            received: Self::on_data,
        };
        self.storage = self.app.node.and_then(|n| super::drone_client::storage_of(sim, n));
        self.link.socket = connect_link(sim, (me, self.app.node), remote, cb);
    }
    fn stop(&mut self, _me: ObjectId, sim: &mut Simulation) {
        self.link.connected = false;
        if let Some(s) = self.link.socket.take() {
            let _ = TcpSocket::close(sim, s);
        }
    }
}

impl TcpStorageClientApplication {
    /// PDUs accepted by TCP so far.
    pub fn sent_pdus(&self) -> u64 {
        self.link.sent_pdus
    }
    /// Storage bits freed after acknowledgement.
    pub fn freed_bits(&self) -> u64 {
        self.freed_bits
    }

    fn storage(sim: &Simulation, me: ObjectId) -> Option<ObjectId> {
        sim.get::<TcpStorageClientApplication>(me).ok()?.storage
    }

    fn on_connected(sim: &mut Simulation, me: ObjectId, sock: ObjectId) {
        let now = sim.now();
        if let Ok(a) = sim.get_mut::<TcpStorageClientApplication>(me) {
            a.link.connected = true;
            a.ep.established.fire(now, &sock);
        }
        Self::poll(sim, me, 0);
    }

    /// Sends what the storage holds beyond what is already in flight, then looks again later.
    fn poll(sim: &mut Simulation, me: ObjectId, _: u64) {
        let Some(storage) = Self::storage(sim, me) else { return };
        let Ok(a) = sim.get::<TcpStorageClientApplication>(me) else { return };
        let (Some(sock), true) = (a.link.socket, a.link.connected) else { return };
        let in_flight_bits: u64 = a.link.in_flight.iter().map(|(_, b)| b).sum();
        let payload = usize::from(a.payload_size);
        let used = sim.get::<StoragePeripheral>(storage).map_or(0, StoragePeripheral::used);
        let mut pending = used.saturating_sub(in_flight_bits);
        while pending > 0 {
            let bytes = ((pending / 8) as usize).min(payload);
            if bytes == 0 {
                break;
            }
            let Some(pdu) = send_pdu(sim, (me, sock), storage_link, bytes, bytes as u64 * 8) else { break };
            let now = sim.now();
            if let Ok(a) = sim.get_mut::<TcpStorageClientApplication>(me) {
                a.tx.fire(now, &pdu);
            }
            pending -= bytes as u64 * 8;
        }
        sim.schedule_call(STORAGE_POLL, Self::poll, me, 0).expect("a positive delay");
    }

    fn on_sent(sim: &mut Simulation, me: ObjectId, _sock: ObjectId, acked: u64) {
        let now = sim.now();
        let Ok(a) = sim.get_mut::<TcpStorageClientApplication>(me) else { return };
        let bits = a.link.acknowledge(acked);
        if bits == 0 {
            return;
        }
        a.freed_bits += bits;
        if let Some(storage) = Self::storage(sim, me) {
            if let Ok(s) = sim.get_mut::<StoragePeripheral>(storage) {
                let _ = s.free(now, bits);
            }
        }
    }

    fn on_data(sim: &mut Simulation, me: ObjectId, sock: ObjectId) {
        let Some(p) = read_all(sim, sock) else { return };
        let now = sim.now();
        if let Ok(a) = sim.get_mut::<TcpStorageClientApplication>(me) {
            a.rx.fire(now, &p);
        }
    }

    fn on_error(sim: &mut Simulation, me: ObjectId, _sock: ObjectId, why: TcpFailure) {
        tracing::warn!(target: "iodsim::applications", "TcpStorageClientApplication {me}: {why}");
        if let Ok(a) = sim.get_mut::<TcpStorageClientApplication>(me) {
            a.link.connected = false;
        }
    }
}

/// `ns3::TcpStubClientApplication`: sends `PayloadSize` bytes (plus the header) every
/// 1/`TxFrequency` seconds over TCP, without touching the storage.
#[derive(Debug)]
pub struct TcpStubClientApplication {
    app: AppCore,
    ep: TcpEndpoint,
    payload_size: u16,
    tx_frequency: f64,
    link: ClientLink,
    /// The next PDU's timer: one chain of sends per connection.
    next: Option<EventId>,
    tx: TracedCallback<Packet>,
    rx: TracedCallback<Packet>,
}

impl Default for TcpStubClientApplication {
    fn default() -> Self {
        TcpStubClientApplication {
            app: AppCore::default(),
            ep: TcpEndpoint::default(),
            payload_size: 65_470,
            tx_frequency: 1.0,
            link: ClientLink::default(),
            next: None,
            tx: TracedCallback::default(),
            rx: TracedCallback::default(),
        }
    }
}

impl Object for TcpStubClientApplication {}

impl ObjectType for TcpStubClientApplication {
    const NAME: &'static str = "ns3::TcpStubClientApplication";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        let t = t
            .help("Sends PayloadSize bytes over TCP TxFrequency times per second.")
            .group("Applications")
            .parent::<dyn TcpClientServerApplication>()
            .implements::<dyn Application>(|a| a, |a| a)
            .implements::<dyn TcpClientServerApplication>(|a| a, |a| a)
            .attr(
                "TxFrequency",
                "PDUs per second.",
                AttrKind::double(Unit::Hertz).min(0.0),
                1.0,
                |a| a.tx_frequency,
                |a, v| a.tx_frequency = v,
            )
            .trace("Tx", "A PDU was accepted by TCP.", |a| &mut a.tx)
            .trace("Rx", "Bytes came back from the server (its echo).", |a| &mut a.rx);
        payload_size_attr!(Self)(t)
    }
}
register_type!(TcpStubClientApplication);
tcp_client_server!(TcpStubClientApplication);

/// How long the stub client waits before trying to connect again.
const CONNECT_RETRY: Time = Time::from_millis(500);

impl Application for TcpStubClientApplication {
    fn app(&self) -> &AppCore {
        &self.app
    }
    fn app_mut(&mut self) -> &mut AppCore {
        &mut self.app
    }
    fn start(&mut self, me: ObjectId, sim: &mut Simulation) {
        sim.schedule_call(Time::ZERO, Self::try_connect, me, 0).expect("a delay >= 0");
    }
    fn stop(&mut self, _me: ObjectId, sim: &mut Simulation) {
        self.link.connected = false;
        if let Some(e) = self.next.take() {
            sim.cancel(e);
        }
        if let Some(s) = self.link.socket.take() {
            let _ = TcpSocket::close(sim, s);
        }
    }
}

impl TcpStubClientApplication {
    /// PDUs accepted by TCP so far.
    pub fn sent_pdus(&self) -> u64 {
        self.link.sent_pdus
    }
    /// Whether the connection is up.
    pub fn is_connected(&self) -> bool {
        self.link.connected
    }

    fn active(sim: &Simulation, me: ObjectId) -> bool {
        sim.get::<TcpStubClientApplication>(me).is_ok_and(|a| sim.now() < a.app.stop)
    }

    fn try_connect(sim: &mut Simulation, me: ObjectId, _: u64) {
        if !Self::active(sim, me) {
            return;
        }
        let Ok(a) = sim.get::<TcpStubClientApplication>(me) else { return };
        let (remote, node) = (InetSocketAddress::new(a.ep.address, a.ep.port), a.app.node);
        let cb = Callbacks {
            connected: Self::on_connected,
            sent: |_, _, _, _| {},
            error: Self::on_error,
            received: Self::on_data,
        };
        let sock = connect_link(sim, (me, node), remote, cb);
        match sock {
            Some(s) => {
                if let Ok(a) = sim.get_mut::<TcpStubClientApplication>(me) {
                    a.link.socket = Some(s);
                }
            }
            None => {
                sim.schedule_call(CONNECT_RETRY, Self::try_connect, me, 0).expect("a positive delay");
            }
        }
    }

    fn on_connected(sim: &mut Simulation, me: ObjectId, sock: ObjectId) {
        let now = sim.now();
        let Ok(a) = sim.get_mut::<TcpStubClientApplication>(me) else { return };
        a.link.connected = true;
        a.ep.established.fire(now, &sock);
        // A new connection starts the sends again; the old chain (if any) ends.
        let old = a.next.take();
        if let Some(e) = old {
            sim.cancel(e);
        }
        Self::send_next(sim, me, 0);
    }

    fn send_next(sim: &mut Simulation, me: ObjectId, _: u64) {
        if !Self::active(sim, me) {
            return;
        }
        let Ok(a) = sim.get::<TcpStubClientApplication>(me) else { return };
        let (Some(sock), true) = (a.link.socket, a.link.connected) else { return };
        let (payload, frequency) = (usize::from(a.payload_size), a.tx_frequency);
        if let Some(pdu) = send_pdu(sim, (me, sock), stub_link, payload, 0) {
            let now = sim.now();
            if let Ok(a) = sim.get_mut::<TcpStubClientApplication>(me) {
                a.tx.fire(now, &pdu);
                // Nothing to free: drop the bookkeeping of what is in flight.
                a.link.in_flight.clear();
            }
        }
        if frequency > 0.0 {
            let next = sim.schedule_call(Time::from_secs_f64(1.0 / frequency), Self::send_next, me, 0).ok();
            if let Ok(a) = sim.get_mut::<TcpStubClientApplication>(me) {
                a.next = next;
            }
        }
    }

    fn on_data(sim: &mut Simulation, me: ObjectId, sock: ObjectId) {
        let Some(p) = read_all(sim, sock) else { return };
        let now = sim.now();
        if let Ok(a) = sim.get_mut::<TcpStubClientApplication>(me) {
            a.rx.fire(now, &p);
        }
    }

    /// A refused or broken connection is tried again after 0.5 s.
    fn on_error(sim: &mut Simulation, me: ObjectId, _sock: ObjectId, why: TcpFailure) {
        tracing::warn!(target: "iodsim::applications", "TcpStubClientApplication {me}: {why}; retrying");
        let pending = sim.get_mut::<TcpStubClientApplication>(me).ok().and_then(|a| {
            a.link.connected = false;
            a.link.socket = None;
            a.next.take()
        });
        if let Some(e) = pending {
            sim.cancel(e);
        }
        sim.schedule_call(CONNECT_RETRY, Self::try_connect, me, 0).expect("a positive delay");
    }
}
