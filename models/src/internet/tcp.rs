//! TCP sockets: the per-node TCP layer (`ns3::TcpL4Protocol`) and the socket object
//! (`ns3::TcpSocketBase`, attributes of `ns3::TcpSocket`) around the sans-I/O state machine of
//! [`crate::tcp`].
//!
//! ## Layers
//!
//! - [`TcpL4Protocol`] is aggregated to a node by [`install_internet_stack`](super::install_internet_stack)
//!   and registered with IPv4 for protocol 6. It owns the demultiplexing tables: connections by
//!   `(local, remote)` endpoint pair, listeners by local port (exact address first, then
//!   0.0.0.0), and the ports in use. A segment that reaches nobody is answered with
//!   [`reset_for`](crate::tcp::reset_for), as RFC 9293 requires. Its `SocketList` lists every
//!   socket of the node in creation order (accepted sockets included), as in ns-3, so
//!   `/NodeList/0/$ns3::TcpL4Protocol/SocketList/0/CongestionWindow` names the first one.
//! - [`TcpSocket`] holds one [`TcpListener`] or one [`TcpConnection`] and drives it: after every
//!   input (arriving segment, timer, application call) it drains `poll_transmit` into IPv4,
//!   keeps exactly one scheduled timer event at `poll_timeout()` (cancelled and rescheduled when
//!   the deadline moves), copies the connection's trace records into its `TracedValue`s, and
//!   hands the connection's events to the owner's callbacks.
//! - Segments become a [`TcpHeader`] (options included, checksum over the IPv4 pseudo-header)
//!   plus a [`Packet`]; a virtual payload stays virtual all the way (no byte is materialised).
//!
//! ```
//! use iodsim_core::{ObjectId, Simulation};
//! use iodsim_models::internet::{assign_addresses, install_internet_stack, TcpSocket};
//! use iodsim_models::link::install_point_to_point;
//! use iodsim_models::network::{InetSocketAddress, Ipv4Address};
//! use iodsim_models::tcp::Payload;
//! use iodsim_models::Node;
//!
//! let mut sim = Simulation::new();
//! let (a, b) = (Node::create(&mut sim).unwrap().id(), Node::create(&mut sim).unwrap().id());
//! let (da, db, _) = install_point_to_point(&mut sim, a, b, &[("DataRate", "10Mbps".into())], &[]).unwrap();
//! for n in [a, b] {
//!     install_internet_stack(&mut sim, n).unwrap();
//! }
//! let ip = assign_addresses(&mut sim, &[da, db], "10.1.1.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
//!
//! // Server: listen on port 80; accepted sockets inherit the receive callback.
//! fn on_data(sim: &mut Simulation, _: ObjectId, sock: ObjectId) {
//!     let got = TcpSocket::recv(sim, sock, usize::MAX).unwrap();
//!     sim.extension_mut::<Vec<u8>>().extend(got.to_bytes());
//! }
//! let server = TcpSocket::create(&mut sim, b).unwrap();
//! TcpSocket::bind(&mut sim, server, InetSocketAddress::new(Ipv4Address::ANY, 80)).unwrap();
//! TcpSocket::set_recv_callback(&mut sim, server, server, on_data).unwrap();
//! TcpSocket::listen(&mut sim, server, server, |_, _, _, _| {}).unwrap();
//!
//! // Client: data queued before the handshake completes leaves once it does.
//! let client = TcpSocket::create(&mut sim, a).unwrap();
//! TcpSocket::connect(&mut sim, client, InetSocketAddress::new(ip[1], 80)).unwrap();
//! TcpSocket::send_payload(&mut sim, client, Payload::Bytes(b"hello".to_vec())).unwrap();
//! TcpSocket::close(&mut sim, client).unwrap();
//! sim.run().unwrap();
//! assert_eq!(sim.extension_mut::<Vec<u8>>().as_slice(), b"hello");
//! ```
//!
//! ## Callbacks and ordering
//!
//! Callbacks are `(target, fn(&mut Simulation, target, socket, ...))` pairs as for
//! [`UdpSocket`](super::UdpSocket). They run after the segments of the same input have been
//! handed to IPv4, in the order the connection raised its events; a callback may call any
//! socket function (sending more data from a "sent" callback is the usual pattern). No borrow
//! is held across a callback, so re-entering the same socket is safe.
//!
//! An accepted socket inherits the listener's data, sent, close and error callbacks; the accept
//! callback runs when the handshake completes (ns-3 `NewConnectionCreated`) and may replace them.
//!
//! ## Differences from ns-3
//!
//! - Every SYN is accepted (no `ConnectionRequest` callback that could refuse it).
//! - `recv` returns what is readable as one packet (real bytes, or virtual zeros when the sender
//!   sent virtual zeros); packet tags are not carried across the byte stream.
//! - The initial sequence number is 0 for every connection, as ns-3 uses.
//! - Accepted sockets inherit the listener's callbacks (ns-3 leaves them empty until the
//!   accept callback sets them).
//! - Checksums are always computed and verified (ns-3 computes them only with
//!   `ChecksumEnabled`); a segment with a bad checksum is dropped and counted.
//! - Congestion control is NewReno only; see [`crate::tcp`] for the state machine's own list.

use super::ipv4::{self, ipv4_of, Delivery, Ipv4L3Protocol, SendError};
use crate::network::headers::{ip_protocol, TcpHeader, TcpOption};
use crate::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};
use crate::tcp::{
    reset_for, Endpoint, ListenOutcome, Payload, TcpConfig, TcpConnection, TcpEvent, TcpFlags, TcpListener,
    TcpOptions, TcpSegment, TcpState, TcpTrace,
};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    register_type, AttrKind, EventId, Object, ObjectError, ObjectId, ObjectType, Simulation, Time,
    TracedCallback, TracedValue, Unit,
};
use std::collections::HashMap;
use std::fmt;

use super::FIRST_EPHEMERAL_PORT;

// ---- errors ------------------------------------------------------------------------------------

/// What a TCP socket call can fail with.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum TcpSocketError {
    /// The call needs a bound socket (`listen` before `bind`).
    NotBound,
    /// `bind` on a socket that is already bound; carries the address it has.
    AlreadyBound(InetSocketAddress),
    /// The call needs a connection (`send`/`recv` before `connect` or accept).
    NotConnected,
    /// `connect` or `listen` on a socket that is already connecting, connected or listening.
    InvalidState {
        /// The call.
        operation: &'static str,
        /// What the socket is doing.
        state: &'static str,
    },
    /// The local address and port are taken (or the connection already exists).
    AddressInUse(InetSocketAddress),
    /// No ephemeral port is left.
    NoFreePort,
    /// `send` after `close` (ns-3 `ERROR_SHUTDOWN`); carries the connection state.
    Shutdown(TcpState),
    /// The data does not fit the send buffer (ns-3 `ERROR_MSGSIZE`): nothing was queued.
    SendBufferFull {
        /// Bytes offered.
        requested: usize,
        /// Free bytes in the send buffer.
        available: usize,
    },
    /// The node has no IPv4 stack (or the socket was not made by [`TcpSocket::create`]), or
    /// there is no route to the peer.
    Send(SendError),
    /// The socket or its stack cannot be reached.
    Object(ObjectError),
}

impl fmt::Display for TcpSocketError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TcpSocketError::NotBound => write!(f, "the TCP socket is not bound (call bind first)"),
            TcpSocketError::AlreadyBound(a) => write!(f, "the TCP socket is already bound to {a}"),
            TcpSocketError::NotConnected => {
                write!(f, "the TCP socket has no connection (connect, or accept one with listen)")
            }
            TcpSocketError::InvalidState { operation, state } => {
                write!(f, "cannot {operation}: the TCP socket is {state}")
            }
            TcpSocketError::AddressInUse(a) => write!(f, "TCP address {a} is already in use"),
            TcpSocketError::NoFreePort => write!(f, "no ephemeral TCP port left"),
            TcpSocketError::Shutdown(s) => {
                write!(f, "cannot send: the TCP socket was closed for sending (state {s:?})")
            }
            TcpSocketError::SendBufferFull { requested, available } => write!(
                f,
                "{requested} bytes do not fit the TCP send buffer ({available} bytes free); nothing was queued"
            ),
            TcpSocketError::Send(e) => write!(f, "{e}"),
            TcpSocketError::Object(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for TcpSocketError {}

impl From<ObjectError> for TcpSocketError {
    fn from(e: ObjectError) -> Self {
        TcpSocketError::Object(e)
    }
}
impl From<SendError> for TcpSocketError {
    fn from(e: SendError) -> Self {
        TcpSocketError::Send(e)
    }
}

/// Why a connection failed, as given to the error callback.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum TcpFailure {
    /// The peer answered our SYN with a reset (nobody listens there).
    Refused,
    /// The peer reset an established connection.
    Reset,
    /// `ConnCount` SYN retries or `DataRetries` data retries went unanswered.
    TimedOut,
}

impl fmt::Display for TcpFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TcpFailure::Refused => "connection refused (reset answered the SYN)",
            TcpFailure::Reset => "connection reset by the peer",
            TcpFailure::TimedOut => "connection timed out",
        })
    }
}

/// A normal close, as given to the close callback.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TcpClose {
    /// The peer's FIN arrived: it sends nothing more (ns-3 `NormalClose` on the passive side).
    PeerClosed,
    /// Both directions are closed and the connection is gone.
    Closed,
}

// ---- callbacks ---------------------------------------------------------------------------------

/// `f(sim, target, socket)`.
pub type SocketCallback = (ObjectId, fn(&mut Simulation, ObjectId, ObjectId));
/// `f(sim, target, new socket, peer)`: a connection was accepted.
pub type AcceptCallback = (ObjectId, fn(&mut Simulation, ObjectId, ObjectId, InetSocketAddress));
/// `f(sim, target, socket, bytes newly acknowledged)`.
pub type SentCallback = (ObjectId, fn(&mut Simulation, ObjectId, ObjectId, u64));
/// `f(sim, target, socket, how)`.
pub type CloseCallback = (ObjectId, fn(&mut Simulation, ObjectId, ObjectId, TcpClose));
/// `f(sim, target, socket, why)`.
pub type ErrorCallback = (ObjectId, fn(&mut Simulation, ObjectId, ObjectId, TcpFailure));

#[derive(Clone, Copy, Debug, Default)]
struct Callbacks {
    connected: Option<SocketCallback>,
    accept: Option<AcceptCallback>,
    received: Option<SocketCallback>,
    sent: Option<SentCallback>,
    closed: Option<CloseCallback>,
    error: Option<ErrorCallback>,
}

/// The connection table (never iterated, so the hash cannot leak into the order of anything).
type ConnectionTable = HashMap<(Endpoint, Endpoint), ObjectId, iodsim_core::hash::FastHash>;

// ---- the TCP layer of a node -------------------------------------------------------------------

/// The TCP layer of one node (ns-3 `ns3::TcpL4Protocol`): demultiplexing and port allocation.
#[derive(Debug, Default)]
pub struct TcpL4Protocol {
    node: Option<ObjectId>,
    ip: Option<ObjectId>,
    sockets: Vec<ObjectId>,
    connections: ConnectionTable,
    listeners: Vec<(InetSocketAddress, ObjectId)>,
    bindings: Vec<(InetSocketAddress, ObjectId)>,
    next_port: u16,
    bad_checksums: u64,
    resets_sent: u64,
}

impl Object for TcpL4Protocol {}

impl ObjectType for TcpL4Protocol {
    const NAME: &'static str = "ns3::TcpL4Protocol";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The TCP layer of a node: demultiplexes segments to its TCP sockets.")
            .group("Internet")
            .object_vec(
                "SocketList",
                "The node's TCP sockets in creation order, accepted ones included.",
                "ns3::TcpSocketBase",
                |p| &p.sockets,
            )
    }
}
register_type!(TcpL4Protocol);

impl TcpL4Protocol {
    /// The node.
    pub fn node(&self) -> Option<ObjectId> {
        self.node
    }
    /// The sockets, in creation order.
    pub fn sockets(&self) -> &[ObjectId] {
        &self.sockets
    }
    /// Segments dropped because their checksum was wrong.
    pub fn bad_checksums(&self) -> u64 {
        self.bad_checksums
    }
    /// Resets sent for segments that reached no socket.
    pub fn resets_sent(&self) -> u64 {
        self.resets_sent
    }
    /// Number of live connections.
    pub fn connection_count(&self) -> usize {
        self.connections.len()
    }

    fn ephemeral(&mut self) -> Option<u16> {
        for _ in 0..=(u16::MAX - FIRST_EPHEMERAL_PORT) {
            if self.next_port < FIRST_EPHEMERAL_PORT {
                self.next_port = FIRST_EPHEMERAL_PORT;
            }
            let port = self.next_port;
            self.next_port = self.next_port.checked_add(1).unwrap_or(FIRST_EPHEMERAL_PORT);
            if !self.bindings.iter().any(|(a, _)| a.port == port) {
                return Some(port);
            }
        }
        None
    }

    fn listener_for(&self, to: Endpoint) -> Option<ObjectId> {
        let ip = Ipv4Address(to.ip);
        let exact = self.listeners.iter().find(|(a, _)| a.port == to.port && a.ip == ip);
        let any = || self.listeners.iter().find(|(a, _)| a.port == to.port && a.ip.is_any());
        exact.or_else(any).map(|(_, s)| *s)
    }
}

/// Installs the TCP layer on a node that has IPv4 (done by `install_internet_stack`); returns
/// the existing layer if there is one.
pub fn install_tcp(sim: &mut Simulation, node: ObjectId) -> Result<ObjectId, SendError> {
    if let Some(t) = sim.find_aggregate::<TcpL4Protocol>(node) {
        return Ok(t);
    }
    let ip = ipv4_of(sim, node)?;
    let tcp = sim.create::<TcpL4Protocol>().map_err(|_| SendError::NoStack)?.id();
    {
        let t = sim.get_mut::<TcpL4Protocol>(tcp)?;
        t.node = Some(node);
        t.ip = Some(ip);
    }
    sim.aggregate(node, tcp).map_err(|_| SendError::NoStack)?;
    ipv4::register_transport(sim, ip, ip_protocol::TCP, tcp, deliver)?;
    Ok(tcp)
}

/// The TCP layer of a node.
pub fn tcp_of(sim: &Simulation, node: ObjectId) -> Result<ObjectId, SendError> {
    sim.find_aggregate::<TcpL4Protocol>(node).ok_or(SendError::NoStack)
}

// ---- wire conversion ---------------------------------------------------------------------------

fn endpoint(a: InetSocketAddress) -> Endpoint {
    Endpoint::new(a.ip.0, a.port)
}

fn address(e: Endpoint) -> InetSocketAddress {
    InetSocketAddress::new(Ipv4Address(e.ip), e.port)
}

/// The wire header of `seg` from `local` to `remote`, checksum not yet computed.
fn header_of(seg: &TcpSegment, local: Endpoint, remote: Endpoint) -> TcpHeader {
    let mut h = TcpHeader::new(local.port, remote.port, seg.seq, seg.ack, seg.flags.0, seg.window);
    let o = &seg.options;
    // Options never exceed 40 bytes: the state machine sends at most MSS + WS + SACK-permitted +
    // timestamps on a SYN, and at most 3 SACK blocks beside timestamps.
    if let Some(m) = o.mss {
        let _ = h.push_option(TcpOption::Mss(m));
    }
    if o.sack_permitted {
        let _ = h.push_option(TcpOption::SackPermitted);
    }
    if let Some((value, echo)) = o.timestamp {
        let _ = h.push_option(TcpOption::Timestamp { value, echo });
    }
    if let Some(s) = o.window_scale {
        let _ = h.push_option(TcpOption::WindowScale(s));
    }
    if !o.sack_blocks.is_empty() {
        let _ = h.push_option(TcpOption::Sack(o.sack_blocks.clone()));
    }
    h
}

/// The segment a wire header and its payload describe (unknown options are dropped).
fn segment_of(h: &TcpHeader, payload: &Packet) -> TcpSegment {
    let mut options = TcpOptions::default();
    for o in h.options() {
        match o {
            TcpOption::Mss(m) => options.mss = Some(*m),
            TcpOption::WindowScale(s) => options.window_scale = Some(*s),
            TcpOption::SackPermitted => options.sack_permitted = true,
            TcpOption::Sack(b) => options.sack_blocks = b.clone(),
            TcpOption::Timestamp { value, echo } => options.timestamp = Some((*value, *echo)),
            TcpOption::Unknown { .. } => {}
        }
    }
    TcpSegment {
        seq: h.sequence,
        ack: h.ack,
        flags: TcpFlags(h.flags & 0x1f),
        window: h.window,
        options,
        payload: payload_of(payload),
    }
}

/// A packet's bytes as a payload: virtual if the packet holds nothing but virtual zeros.
pub fn payload_of(p: &Packet) -> Payload {
    let mut real = false;
    p.for_each_run(|r| real |= r.is_ok());
    if real {
        Payload::Bytes(p.to_bytes())
    } else {
        Payload::Virtual(p.len())
    }
}

/// A payload as a packet with the next uid (real bytes moved, virtual zeros kept virtual).
pub fn packet_of(sim: &mut Simulation, payload: Payload) -> Packet {
    let uids = sim.extension_mut::<PacketUids>();
    match payload {
        Payload::Bytes(b) => Packet::from_vec(uids.next(), b),
        Payload::Virtual(n) => Packet::zeros(uids, n),
    }
}

/// Serialises `seg` and hands it to IPv4 (a failure to route is a loss TCP recovers from).
fn transmit(
    sim: &mut Simulation,
    ip: ObjectId,
    seg: TcpSegment,
    local: Endpoint,
    remote: Endpoint,
) -> Packet {
    let mut h = header_of(&seg, local, remote);
    let mut packet = packet_of(sim, seg.payload);
    let (src, dst) = (Ipv4Address(local.ip), Ipv4Address(remote.ip));
    h.compute_checksum(src, dst, &packet);
    packet.push_header(&h);
    let copy = packet.clone();
    let _ = ipv4::send(sim, ip, packet, Some(src), dst, ip_protocol::TCP);
    copy
}

// ---- arrival -----------------------------------------------------------------------------------

/// A TCP segment for this node: to its connection, to a listener, or answered with a reset.
fn deliver(sim: &mut Simulation, tcp: ObjectId, d: Delivery) {
    let mut packet = d.packet;
    let Ok(h) = packet.pop_header::<TcpHeader>() else { return };
    let (src, dst) = (d.header.source, d.header.destination);
    if !h.verify_checksum(src, dst, &packet) {
        if let Ok(t) = sim.get_mut::<TcpL4Protocol>(tcp) {
            t.bad_checksums += 1;
        }
        return;
    }
    let local = Endpoint::new(dst.0, h.destination_port);
    let remote = Endpoint::new(src.0, h.source_port);
    let Ok(t) = sim.get::<TcpL4Protocol>(tcp) else { return };
    let ip = t.ip;
    let target = match t.connections.get(&(local, remote)) {
        Some(&s) => Ok(s),
        None => t.listener_for(local).ok_or(()),
    };
    let seg = segment_of(&h, &packet);
    let now = sim.now();
    if let Ok(sock) = target {
        if let Ok(s) = sim.get_mut::<TcpSocket>(sock) {
            s.rx.fire_with(now, || {
                let mut whole = packet;
                whole.push_header(&h);
                (whole, h)
            });
            match &mut s.role {
                Role::Connection(c) => {
                    c.on_segment(now, &seg);
                    drive(sim, sock);
                    return;
                }
                Role::Listening(l) => {
                    match l.on_segment(now, remote, &seg, 0) {
                        ListenOutcome::Accepted(conn) => fork(sim, tcp, sock, conn, local, remote),
                        ListenOutcome::Reply(r) => {
                            if let Some(ip) = ip {
                                transmit(sim, ip, r, local, remote);
                            }
                        }
                        ListenOutcome::Ignored => {}
                    }
                    return;
                }
                _ => {}
            }
        }
    }
    // Nobody: RST (RFC 9293 §3.10.7.1), never in answer to a RST.
    if let (Some(rst), Some(ip)) = (reset_for(&seg), ip) {
        if let Ok(t) = sim.get_mut::<TcpL4Protocol>(tcp) {
            t.resets_sent += 1;
        }
        transmit(sim, ip, rst, local, remote);
    }
}

/// A SYN reached a listener: a new socket for the connection, inheriting the listener's
/// configuration and callbacks.
fn fork(
    sim: &mut Simulation,
    tcp: ObjectId,
    listener: ObjectId,
    conn: Box<TcpConnection>,
    local: Endpoint,
    remote: Endpoint,
) {
    let Ok(l) = sim.get::<TcpSocket>(listener) else { return };
    let (params, base, node, ip, callbacks) = (l.params.clone(), l.base.clone(), l.node, l.ip, l.callbacks);
    let Ok(h) = sim.create::<TcpSocket>() else { return };
    let sock = h.id();
    let now = sim.now();
    let Ok(s) = sim.get_mut::<TcpSocket>(sock) else { return };
    s.params = params;
    s.base = base;
    s.node = node;
    s.ip = ip;
    s.tcp = Some(tcp);
    s.local = Some(address(local));
    s.remote = Some(address(remote));
    s.parent = Some(listener);
    s.callbacks = Callbacks { connected: None, accept: None, ..callbacks };
    s.role = Role::Connection(conn);
    s.sync_traces(now);
    if let Ok(t) = sim.get_mut::<TcpL4Protocol>(tcp) {
        t.sockets.push(sock);
        t.connections.insert((local, remote), sock);
    }
    drive(sim, sock);
}

// ---- the socket --------------------------------------------------------------------------------

/// The attributes of ns-3's abstract `ns3::TcpSocket`, embedded in every [`TcpSocket`]; setting
/// a default on this type (`ns3::TcpSocket::SegmentSize`) reaches every socket created after.
#[derive(Clone, Debug, Default)]
pub struct TcpSocketParams {
    config: TcpConfig,
}

impl Object for TcpSocketParams {}

impl ObjectType for TcpSocketParams {
    const NAME: &'static str = "ns3::TcpSocket";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        let d = TcpConfig::default();
        t.help("The attributes every TCP socket has (abstract: create ns3::TcpSocketBase).")
            .group("Internet")
            .attr(
                "SndBufSize",
                "TCP maximum transmit buffer size.",
                AttrKind::uint32(Unit::Byte),
                d.snd_buf_size,
                |p| p.config.snd_buf_size,
                |p, v| p.config.snd_buf_size = v,
            )
            .attr(
                "RcvBufSize",
                "TCP maximum receive buffer size.",
                AttrKind::uint32(Unit::Byte),
                d.rcv_buf_size,
                |p| p.config.rcv_buf_size,
                |p, v| p.config.rcv_buf_size = v,
            )
            .attr(
                "SegmentSize",
                "TCP maximum segment size (payload bytes) offered and used.",
                AttrKind::uint32(Unit::Byte).min(1.0),
                d.segment_size,
                |p| p.config.segment_size,
                |p, v| p.config.segment_size = v,
            )
            .attr(
                "InitialSlowStartThreshold",
                "TCP initial slow start threshold.",
                AttrKind::uint32(Unit::Byte),
                d.initial_ssthresh,
                |p| p.config.initial_ssthresh,
                |p, v| p.config.initial_ssthresh = v,
            )
            .attr(
                "InitialCwnd",
                "TCP initial congestion window size, in segments.",
                AttrKind::uint32(Unit::Dimensionless),
                d.initial_cwnd,
                |p| p.config.initial_cwnd,
                |p, v| p.config.initial_cwnd = v,
            )
            .attr(
                "ConnTimeout",
                "TCP retransmission timeout when opening a connection (doubled per retry).",
                AttrKind::time().min(0.0),
                d.conn_timeout,
                |p| p.config.conn_timeout,
                |p, v| p.config.conn_timeout = v,
            )
            .attr(
                "ConnCount",
                "Number of connection attempts (SYN retransmissions) before returning failure.",
                AttrKind::uint32(Unit::Dimensionless),
                d.conn_count,
                |p| p.config.conn_count,
                |p, v| p.config.conn_count = v,
            )
            .attr(
                "DataRetries",
                "Number of data retransmission attempts before the connection is aborted.",
                AttrKind::uint32(Unit::Dimensionless),
                d.data_retries,
                |p| p.config.data_retries,
                |p, v| p.config.data_retries = v,
            )
            .attr(
                "DelAckTimeout",
                "Timeout value for the TCP delayed ACK.",
                AttrKind::time().min(0.0),
                d.del_ack_timeout,
                |p| p.config.del_ack_timeout,
                |p, v| p.config.del_ack_timeout = v,
            )
            .attr(
                "DelAckCount",
                "Number of in-order segments to wait for before sending an ACK.",
                AttrKind::uint32(Unit::Dimensionless),
                d.del_ack_count,
                |p| p.config.del_ack_count,
                |p, v| p.config.del_ack_count = v,
            )
            .attr(
                "TcpNoDelay",
                "Set to true to disable Nagle's algorithm.",
                AttrKind::Bool,
                d.no_delay,
                |p| p.config.no_delay,
                |p, v| p.config.no_delay = v,
            )
            .attr(
                "PersistTimeout",
                "Persist timeout to probe for a zero receive window (doubled per probe).",
                AttrKind::time().min(0.0),
                d.persist_timeout,
                |p| p.config.persist_timeout,
                |p, v| p.config.persist_timeout = v,
            )
    }
}
register_type!(TcpSocketParams, abstract);

/// The `ns3::TcpSocketBase` attributes that are not `ns3::TcpSocket` ones.
#[derive(Clone, Debug)]
struct BaseParams {
    max_seg_lifetime_s: f64,
}

impl Default for BaseParams {
    fn default() -> Self {
        BaseParams { max_seg_lifetime_s: TcpConfig::default().max_seg_lifetime.as_secs_f64() }
    }
}

#[derive(Debug, Default)]
enum Role {
    /// Created or bound, neither connecting nor listening.
    #[default]
    Idle,
    /// Listening: SYNs fork new sockets.
    Listening(TcpListener),
    /// One connection (kept after it closes, for its counters).
    Connection(Box<TcpConnection>),
    /// Closed before a connection existed, or a closed listener.
    Closed,
}

/// A TCP socket (ns-3 `ns3::TcpSocketBase`, with the `ns3::TcpSocket` attributes embedded):
/// bind, listen or connect, send, recv, close; see the [module docs](self).
#[derive(Debug)]
pub struct TcpSocket {
    params: TcpSocketParams,
    base: BaseParams,
    node: Option<ObjectId>,
    ip: Option<ObjectId>,
    tcp: Option<ObjectId>,
    local: Option<InetSocketAddress>,
    remote: Option<InetSocketAddress>,
    /// Whether `local` holds a port binding of ours (a forked socket shares its listener's).
    owns_binding: bool,
    parent: Option<ObjectId>,
    role: Role,
    pub(crate) timer: Option<(Time, EventId)>,
    /// The deferred transmission after `send` (see [`SEND_DELAY`]).
    send_pending: Option<EventId>,
    callbacks: Callbacks,
    unregistered: bool,
    was_connected: bool,
    cwnd: TracedValue<u32>,
    ssthresh: TracedValue<u32>,
    pub(crate) rtt: TracedValue<Time>,
    pub(crate) rto: TracedValue<Time>,
    state: TracedValue<TcpState>,
    pub(crate) tx: TracedCallback<(Packet, TcpHeader)>,
    rx: TracedCallback<(Packet, TcpHeader)>,
}

impl Default for TcpSocket {
    fn default() -> Self {
        TcpSocket {
            params: TcpSocketParams::default(),
            base: BaseParams::default(),
            node: None,
            ip: None,
            tcp: None,
            local: None,
            remote: None,
            owns_binding: false,
            parent: None,
            role: Role::Idle,
            timer: None,
            send_pending: None,
            callbacks: Callbacks::default(),
            unregistered: false,
            was_connected: false,
            cwnd: TracedValue::new(0),
            ssthresh: TracedValue::new(0),
            rtt: TracedValue::new(Time::ZERO),
            rto: TracedValue::new(Time::ZERO),
            state: TracedValue::new(TcpState::Closed),
            tx: TracedCallback::default(),
            rx: TracedCallback::default(),
        }
    }
}

impl Object for TcpSocket {}

impl ObjectType for TcpSocket {
    const NAME: &'static str = "ns3::TcpSocketBase";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        let d = TcpConfig::default();
        t.help("A TCP socket: connection management, reliable delivery, NewReno congestion control.")
            .group("Internet")
            .embeds::<TcpSocketParams>(|s| &s.params, |s| &mut s.params)
            .attr(
                "MaxSegLifetime",
                "Maximum segment lifetime in seconds; TIME_WAIT lasts twice this.",
                AttrKind::double(Unit::Second).min(0.0),
                d.max_seg_lifetime.as_secs_f64(),
                |s| s.base.max_seg_lifetime_s,
                |s, v| {
                    s.base.max_seg_lifetime_s = v;
                    s.params.config.max_seg_lifetime = Time::from_secs_f64(v);
                },
            )
            .attr(
                "WindowScaling",
                "Enable or disable the window scaling option (RFC 7323).",
                AttrKind::Bool,
                d.window_scaling,
                |s| s.params.config.window_scaling,
                |s, v| s.params.config.window_scaling = v,
            )
            .attr(
                "Sack",
                "Enable or disable SACK (RFC 2018).",
                AttrKind::Bool,
                d.sack,
                |s| s.params.config.sack,
                |s, v| s.params.config.sack = v,
            )
            .attr(
                "Timestamp",
                "Enable or disable the timestamp option (RFC 7323).",
                AttrKind::Bool,
                d.timestamp,
                |s| s.params.config.timestamp,
                |s, v| s.params.config.timestamp = v,
            )
            .attr(
                "MinRto",
                "Minimum retransmit timeout value.",
                AttrKind::time().min(0.0),
                d.min_rto,
                |s| s.params.config.min_rto,
                |s, v| s.params.config.min_rto = v,
            )
            .attr(
                "ClockGranularity",
                "Clock granularity used in RTO calculations and the timestamp clock.",
                AttrKind::time().min(0.0),
                d.clock_granularity,
                |s| s.params.config.clock_granularity,
                |s, v| s.params.config.clock_granularity = v,
            )
            .attr(
                "ReTxThreshold",
                "Threshold for fast retransmit (duplicate ACKs).",
                AttrKind::uint32(Unit::Dimensionless).min(1.0),
                d.retx_threshold,
                |s| s.params.config.retx_threshold,
                |s, v| s.params.config.retx_threshold = v,
            )
            .attr(
                "LimitedTransmit",
                "Enable limited transmit (RFC 3042).",
                AttrKind::Bool,
                d.limited_transmit,
                |s| s.params.config.limited_transmit,
                |s, v| s.params.config.limited_transmit = v,
            )
            .traced_value("CongestionWindow", "The TCP connection's congestion window (bytes).", |s| {
                &mut s.cwnd
            })
            .traced_value("SlowStartThreshold", "TCP slow start threshold (bytes).", |s| &mut s.ssthresh)
            .traced_value("RTT", "Last RTT sample.", |s| &mut s.rtt)
            .traced_value("RTO", "Retransmission timeout.", |s| &mut s.rto)
            .traced_value("State", "TCP state.", |s| &mut s.state)
            .trace("Tx", "A segment was sent: (packet with TCP header, header).", |s| &mut s.tx)
            .trace("Rx", "A segment was received: (packet with TCP header, header).", |s| &mut s.rx)
    }
}
register_type!(TcpSocket);

impl TcpSocket {
    /// A new socket on `node` (which needs an IPv4 stack; the TCP layer is installed if missing).
    /// Its attributes come from the defaults layer (`ns3::TcpSocket::SegmentSize`, ...).
    pub fn create(sim: &mut Simulation, node: ObjectId) -> Result<ObjectId, TcpSocketError> {
        let ip = ipv4_of(sim, node)?;
        let tcp = install_tcp(sim, node)?;
        let s = sim.create::<TcpSocket>().map_err(|_| TcpSocketError::Send(SendError::NoStack))?.id();
        let sock = sim.get_mut::<TcpSocket>(s)?;
        sock.node = Some(node);
        sock.ip = Some(ip);
        sock.tcp = Some(tcp);
        sim.get_mut::<TcpL4Protocol>(tcp)?.sockets.push(s);
        Ok(s)
    }

    /// The configuration new connections of this socket use (from its attributes).
    pub fn config(&self) -> TcpConfig {
        self.params.config.clone()
    }
    /// The node.
    pub fn node(&self) -> Option<ObjectId> {
        self.node
    }
    /// The local address, once bound.
    pub fn local(&self) -> Option<InetSocketAddress> {
        self.local
    }
    /// The peer, once connecting or accepted.
    pub fn remote(&self) -> Option<InetSocketAddress> {
        self.remote
    }
    /// The connection's state (`Closed` before connecting, `Listen` when listening).
    pub fn state(&self) -> TcpState {
        match &self.role {
            Role::Connection(c) => c.state(),
            Role::Listening(_) => TcpState::Listen,
            _ => TcpState::Closed,
        }
    }
    /// The connection, for counters and traced values.
    pub fn connection(&self) -> Option<&TcpConnection> {
        match &self.role {
            Role::Connection(c) => Some(c),
            _ => None,
        }
    }
    /// The listening socket this one was accepted from.
    pub fn parent(&self) -> Option<ObjectId> {
        self.parent
    }
    /// Free room in the send buffer (ns-3 `GetTxAvailable`): what [`TcpSocket::send`] accepts.
    pub fn send_buffer_available(&self) -> usize {
        self.connection().map_or(0, TcpConnection::send_buffer_available)
    }
    /// Bytes readable now (ns-3 `GetRxAvailable`).
    pub fn recv_available(&self) -> usize {
        self.connection().map_or(0, TcpConnection::recv_available)
    }

    fn tcp_layer(&self) -> Result<(ObjectId, ObjectId), TcpSocketError> {
        match (self.ip, self.tcp) {
            (Some(ip), Some(tcp)) => Ok((ip, tcp)),
            _ => Err(TcpSocketError::Send(SendError::NoStack)),
        }
    }

    /// Binds to `local`; port 0 takes the next ephemeral port (from 49153). Returns the address.
    pub fn bind(
        sim: &mut Simulation,
        sock: ObjectId,
        mut local: InetSocketAddress,
    ) -> Result<InetSocketAddress, TcpSocketError> {
        let s = sim.get::<TcpSocket>(sock)?;
        if let Some(a) = s.local {
            return Err(TcpSocketError::AlreadyBound(a));
        }
        if !matches!(s.role, Role::Idle) {
            return Err(TcpSocketError::InvalidState { operation: "bind", state: s.role_name() });
        }
        let (_, tcp) = s.tcp_layer()?;
        let t = sim.get_mut::<TcpL4Protocol>(tcp)?;
        if local.port == 0 {
            local.port = t.ephemeral().ok_or(TcpSocketError::NoFreePort)?;
        } else if t
            .bindings
            .iter()
            .any(|(a, _)| a.port == local.port && (a.ip == local.ip || a.ip.is_any() || local.ip.is_any()))
        {
            return Err(TcpSocketError::AddressInUse(local));
        }
        t.bindings.push((local, sock));
        let s = sim.get_mut::<TcpSocket>(sock)?;
        s.local = Some(local);
        s.owns_binding = true;
        Ok(local)
    }

    fn role_name(&self) -> &'static str {
        match &self.role {
            Role::Idle => "idle",
            Role::Listening(_) => "listening",
            Role::Connection(c) if c.state() == TcpState::Closed => "closed",
            Role::Connection(_) => "connected or connecting",
            Role::Closed => "closed",
        }
    }

    /// Listens for connections on the bound address; `on_accept(sim, target, new socket, peer)`
    /// runs when a handshake completes. Accepted sockets inherit this socket's callbacks.
    pub fn listen(
        sim: &mut Simulation,
        sock: ObjectId,
        target: ObjectId,
        on_accept: fn(&mut Simulation, ObjectId, ObjectId, InetSocketAddress),
    ) -> Result<(), TcpSocketError> {
        let now = sim.now();
        let s = sim.get_mut::<TcpSocket>(sock)?;
        let (_, tcp) = s.tcp_layer()?;
        let local = s.local.ok_or(TcpSocketError::NotBound)?;
        if !matches!(s.role, Role::Idle) {
            return Err(TcpSocketError::InvalidState { operation: "listen", state: s.role_name() });
        }
        s.role = Role::Listening(TcpListener::new(s.params.config.clone(), endpoint(local)));
        s.callbacks.accept = Some((target, on_accept));
        s.state.set(now, TcpState::Listen);
        sim.get_mut::<TcpL4Protocol>(tcp)?.listeners.push((local, sock));
        Ok(())
    }

    /// Opens a connection to `remote` (binding to an ephemeral port first if unbound); the
    /// connected callback (or the error callback) tells how it went.
    pub fn connect(
        sim: &mut Simulation,
        sock: ObjectId,
        remote: InetSocketAddress,
    ) -> Result<(), TcpSocketError> {
        let s = sim.get::<TcpSocket>(sock)?;
        let (ip, tcp) = s.tcp_layer()?;
        if !matches!(s.role, Role::Idle) {
            return Err(TcpSocketError::InvalidState { operation: "connect", state: s.role_name() });
        }
        let local = match s.local {
            Some(a) => a,
            None => Self::bind(sim, sock, InetSocketAddress::new(Ipv4Address::ANY, 0))?,
        };
        // The source address the route picks: the connection is keyed by a concrete address.
        let src = if !local.ip.is_any() {
            local.ip
        } else {
            let p = sim.get::<Ipv4L3Protocol>(ip)?;
            if p.is_local(remote.ip) || remote.ip.is_loopback() {
                remote.ip
            } else {
                let route = p.lookup(remote.ip).ok_or(SendError::NoRoute(remote.ip))?;
                p.address(route.interface).map_or(Ipv4Address::ANY, |a| a.local)
            }
        };
        let key = (Endpoint::new(src.0, local.port), endpoint(remote));
        let now = sim.now();
        let t = sim.get_mut::<TcpL4Protocol>(tcp)?;
        if t.connections.contains_key(&key) {
            return Err(TcpSocketError::AddressInUse(InetSocketAddress::new(src, local.port)));
        }
        t.connections.insert(key, sock);
        let s = sim.get_mut::<TcpSocket>(sock)?;
        let conn = TcpConnection::connect(s.params.config.clone(), key.0, key.1, 0, now);
        s.local = Some(InetSocketAddress::new(src, local.port));
        s.remote = Some(remote);
        s.role = Role::Connection(Box::new(conn));
        s.sync_traces(now);
        drive(sim, sock);
        Ok(())
    }

    /// Queues `packet`'s bytes for sending, whole or not at all (ns-3 `Send`): returns its
    /// length, or [`TcpSocketError::SendBufferFull`] when it does not fit
    /// [`send_buffer_available`](Self::send_buffer_available). Virtual zeros stay virtual.
    /// Segments leave 1 ns later (ns-3's `TimeStep(1)`), after the caller's other writes.
    pub fn send(sim: &mut Simulation, sock: ObjectId, packet: Packet) -> Result<usize, TcpSocketError> {
        Self::send_payload(sim, sock, payload_of(&packet))
    }

    /// [`send`](Self::send) for a [`Payload`] (real bytes or a count of virtual zeros).
    pub fn send_payload(
        sim: &mut Simulation,
        sock: ObjectId,
        data: Payload,
    ) -> Result<usize, TcpSocketError> {
        let s = sim.get_mut::<TcpSocket>(sock)?;
        let Role::Connection(c) = &mut s.role else {
            return Err(match s.role {
                Role::Closed => TcpSocketError::Shutdown(TcpState::Closed),
                _ => TcpSocketError::NotConnected,
            });
        };
        let len = data.len();
        if len == 0 {
            return Ok(0);
        }
        let available = c.send_buffer_available();
        if len > available {
            return match c.send(Payload::Virtual(0)) {
                Err(crate::tcp::SendError::Closed(st)) => Err(TcpSocketError::Shutdown(st)),
                _ => Err(TcpSocketError::SendBufferFull { requested: len, available }),
            };
        }
        match c.send(data) {
            Ok(n) => {
                debug_assert_eq!(n, len);
                // As ns-3's `Send`, transmission waits one time step, so an application that
                // queues many small writes in one go fills the buffer before segments are cut
                // (full-size segments instead of one per write).
                if s.send_pending.is_none() {
                    let ev = sim.schedule_call(SEND_DELAY, send_pending, sock, 0).ok();
                    sim.get_mut::<TcpSocket>(sock)?.send_pending = ev;
                }
                Ok(n)
            }
            Err(crate::tcp::SendError::Closed(st)) => Err(TcpSocketError::Shutdown(st)),
        }
    }

    /// Takes up to `max` received bytes as one packet (empty when nothing is readable). Reading
    /// reopens the receive window, which may send a window update.
    pub fn recv(sim: &mut Simulation, sock: ObjectId, max: usize) -> Result<Packet, TcpSocketError> {
        let payload = Self::recv_payload(sim, sock, max)?;
        Ok(packet_of(sim, payload))
    }

    /// [`recv`](Self::recv) as a [`Payload`] (no packet uid drawn).
    pub fn recv_payload(sim: &mut Simulation, sock: ObjectId, max: usize) -> Result<Payload, TcpSocketError> {
        let s = sim.get_mut::<TcpSocket>(sock)?;
        let Role::Connection(c) = &mut s.role else { return Err(TcpSocketError::NotConnected) };
        let p = c.recv(max);
        if !p.is_empty() {
            drive(sim, sock);
        }
        Ok(p)
    }

    /// Orderly close (ns-3 `Close`): queued data is sent, then a FIN. Closing a listener stops
    /// accepting (accepted sockets live on); closing an idle socket releases its port.
    /// Idempotent.
    pub fn close(sim: &mut Simulation, sock: ObjectId) -> Result<(), TcpSocketError> {
        let now = sim.now();
        let s = sim.get_mut::<TcpSocket>(sock)?;
        match &mut s.role {
            Role::Connection(c) => {
                c.close(now);
                drive(sim, sock);
            }
            Role::Listening(_) | Role::Idle => {
                s.role = Role::Closed;
                s.state.set(now, TcpState::Closed);
                unregister(sim, sock);
            }
            Role::Closed => {}
        }
        Ok(())
    }

    /// Abortive close: a RST goes to the peer at once and no callback runs.
    pub fn abort(sim: &mut Simulation, sock: ObjectId) -> Result<(), TcpSocketError> {
        let now = sim.now();
        let s = sim.get_mut::<TcpSocket>(sock)?;
        match &mut s.role {
            Role::Connection(c) => {
                c.abort(now);
                drive(sim, sock);
                Ok(())
            }
            _ => Self::close(sim, sock),
        }
    }

    /// `f(sim, target, socket)` when our connection attempt succeeds.
    pub fn set_connect_callback(
        sim: &mut Simulation,
        sock: ObjectId,
        target: ObjectId,
        f: fn(&mut Simulation, ObjectId, ObjectId),
    ) -> Result<(), TcpSocketError> {
        sim.get_mut::<TcpSocket>(sock)?.callbacks.connected = Some((target, f));
        Ok(())
    }
    /// `f(sim, target, socket)` when new bytes are readable (read them with [`recv`](Self::recv)).
    pub fn set_recv_callback(
        sim: &mut Simulation,
        sock: ObjectId,
        target: ObjectId,
        f: fn(&mut Simulation, ObjectId, ObjectId),
    ) -> Result<(), TcpSocketError> {
        sim.get_mut::<TcpSocket>(sock)?.callbacks.received = Some((target, f));
        Ok(())
    }
    /// `f(sim, target, socket, bytes)` when sent bytes are acknowledged (room in the send buffer).
    pub fn set_sent_callback(
        sim: &mut Simulation,
        sock: ObjectId,
        target: ObjectId,
        f: fn(&mut Simulation, ObjectId, ObjectId, u64),
    ) -> Result<(), TcpSocketError> {
        sim.get_mut::<TcpSocket>(sock)?.callbacks.sent = Some((target, f));
        Ok(())
    }
    /// `f(sim, target, socket, how)` when the peer closes and when the connection is gone.
    pub fn set_close_callback(
        sim: &mut Simulation,
        sock: ObjectId,
        target: ObjectId,
        f: fn(&mut Simulation, ObjectId, ObjectId, TcpClose),
    ) -> Result<(), TcpSocketError> {
        sim.get_mut::<TcpSocket>(sock)?.callbacks.closed = Some((target, f));
        Ok(())
    }
    /// `f(sim, target, socket, why)` when the connection is refused, reset or times out.
    pub fn set_error_callback(
        sim: &mut Simulation,
        sock: ObjectId,
        target: ObjectId,
        f: fn(&mut Simulation, ObjectId, ObjectId, TcpFailure),
    ) -> Result<(), TcpSocketError> {
        sim.get_mut::<TcpSocket>(sock)?.callbacks.error = Some((target, f));
        Ok(())
    }

    /// Copies the connection's trace records into the traced values, then brings every value
    /// to the connection's current one (changes the state machine does not record, such as
    /// the initial window after MSS negotiation, fire here).
    fn sync_traces(&mut self, now: Time) {
        let Role::Connection(c) = &mut self.role else { return };
        let want = self.cwnd.trace().is_connected()
            || self.ssthresh.trace().is_connected()
            || self.rtt.trace().is_connected()
            || self.rto.trace().is_connected()
            || self.state.trace().is_connected();
        c.set_trace_recording(want);
        if want {
            for r in c.drain_traces() {
                match r {
                    TcpTrace::CongestionWindow { at, new, .. } => self.cwnd.set(at, new),
                    TcpTrace::SlowStartThreshold { at, new, .. } => self.ssthresh.set(at, new),
                    TcpTrace::Rtt { at, rtt } => self.rtt.set(at, rtt),
                    TcpTrace::Rto { at, rto } => self.rto.set(at, rto),
                    TcpTrace::State { at, new, .. } => self.state.set(at, new),
                }
            }
        }
        self.cwnd.set(now, c.cwnd());
        self.ssthresh.set(now, c.ssthresh());
        if let Some(rtt) = c.last_rtt() {
            self.rtt.set(now, rtt);
        }
        self.rto.set(now, c.rto());
        self.state.set(now, c.state());
    }
}

/// Removes the socket's demultiplexing entries and port binding.
fn unregister(sim: &mut Simulation, sock: ObjectId) {
    let Ok(s) = sim.get_mut::<TcpSocket>(sock) else { return };
    if s.unregistered {
        return;
    }
    s.unregistered = true;
    let (Some(tcp), local, remote, owns) = (s.tcp, s.local, s.remote, s.owns_binding) else { return };
    let (timer, pending) = (s.timer.take(), s.send_pending.take());
    if let Some((_, ev)) = timer {
        sim.cancel(ev);
    }
    if let Some(ev) = pending {
        sim.cancel(ev);
    }
    let Ok(t) = sim.get_mut::<TcpL4Protocol>(tcp) else { return };
    if let (Some(l), Some(r)) = (local, remote) {
        if t.connections.get(&(endpoint(l), endpoint(r))) == Some(&sock) {
            t.connections.remove(&(endpoint(l), endpoint(r)));
        }
    }
    t.listeners.retain(|(_, x)| *x != sock);
    if owns {
        t.bindings.retain(|(_, x)| *x != sock);
    }
}

/// ns-3 `TcpSocketBase::Send` schedules `SendPendingData` after `TimeStep(1)`.
const SEND_DELAY: Time = Time::from_nanos(1);

fn send_pending(sim: &mut Simulation, sock: ObjectId, _: u64) {
    if let Ok(s) = sim.get_mut::<TcpSocket>(sock) {
        s.send_pending = None;
        drive(sim, sock);
    }
}

/// The timer event of a socket: runs the due timers, then drives.
fn on_timer(sim: &mut Simulation, sock: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(s) = sim.get_mut::<TcpSocket>(sock) else { return };
    if s.timer.is_some_and(|(at, _)| at == now) {
        s.timer = None;
    }
    if let Role::Connection(c) = &mut s.role {
        c.on_timeout(now);
        drive(sim, sock);
    }
}

/// After any input: send what the connection has, keep one timer event at its deadline, update
/// the traced values, then hand its events to the callbacks (one at a time, re-reading the
/// callbacks after each, since a callback may change them or drive the socket itself).
fn drive(sim: &mut Simulation, sock: ObjectId) {
    let now = sim.now();
    let Ok(s) = sim.get_mut::<TcpSocket>(sock) else { return };
    let (Some(ip), Some(local), Some(remote)) = (s.ip, s.local, s.remote) else { return };
    let Role::Connection(c) = &mut s.role else { return };
    let mut out = Vec::new();
    while let Some(seg) = c.poll_transmit(now) {
        out.push(seg);
    }
    let (local, remote) = (endpoint(local), endpoint(remote));
    let tx_traced = s.tx.is_connected();
    for seg in out {
        let packet = transmit(sim, ip, seg, local, remote);
        if tx_traced {
            if let Ok(s) = sim.get_mut::<TcpSocket>(sock) {
                let h = packet.peek_header::<TcpHeader>().unwrap_or_default();
                s.tx.fire(now, &(packet, h));
            }
        }
    }
    let Ok(s) = sim.get_mut::<TcpSocket>(sock) else { return };
    let Role::Connection(c) = &mut s.role else { return };
    let deadline = c.poll_timeout();
    let closed = c.state() == TcpState::Closed;
    s.sync_traces(now);
    // Exactly one timer event, at the deadline.
    let old = s.timer;
    if old.map(|(at, _)| at) != deadline {
        if let Some((_, ev)) = old {
            sim.cancel(ev);
        }
        let ev = deadline.and_then(|at| sim.schedule_call(at.max(now) - now, on_timer, sock, 0).ok());
        if let Ok(s) = sim.get_mut::<TcpSocket>(sock) {
            s.timer = deadline.zip(ev);
        }
    }
    if closed {
        unregister(sim, sock);
    }
    dispatch_events(sim, sock);
}

fn dispatch_events(sim: &mut Simulation, sock: ObjectId) {
    loop {
        let Ok(s) = sim.get_mut::<TcpSocket>(sock) else { return };
        let Role::Connection(c) = &mut s.role else { return };
        let Some(ev) = c.poll_event() else { return };
        let cb = s.callbacks;
        let (parent, remote, was_connected) = (s.parent, s.remote, s.was_connected);
        match ev {
            TcpEvent::Connected => {
                s.was_connected = true;
                if let Some(listener) = parent {
                    let accept = sim.get::<TcpSocket>(listener).ok().and_then(|l| l.callbacks.accept);
                    if let (Some((t, f)), Some(from)) = (accept, remote) {
                        f(sim, t, sock, from);
                    }
                } else if let Some((t, f)) = cb.connected {
                    f(sim, t, sock);
                }
            }
            TcpEvent::DataAcked(n) => {
                if let Some((t, f)) = cb.sent {
                    f(sim, t, sock, n);
                }
            }
            TcpEvent::Received(_) => {
                if let Some((t, f)) = cb.received {
                    f(sim, t, sock);
                }
            }
            TcpEvent::PeerClosed => {
                if let Some((t, f)) = cb.closed {
                    f(sim, t, sock, TcpClose::PeerClosed);
                }
            }
            TcpEvent::Closed => {
                if let Some((t, f)) = cb.closed {
                    f(sim, t, sock, TcpClose::Closed);
                }
            }
            TcpEvent::Reset | TcpEvent::TimedOut => {
                let why = match ev {
                    TcpEvent::TimedOut => TcpFailure::TimedOut,
                    _ if parent.is_none() && !was_connected => TcpFailure::Refused,
                    _ => TcpFailure::Reset,
                };
                if let Some((t, f)) = cb.error {
                    f(sim, t, sock, why);
                }
            }
        }
    }
}
