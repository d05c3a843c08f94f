//! `ns3::DroneClientApplication`: the telemetry client of IoD-Sim (spec §3.11.1), and what it
//! shares with the server ([`super::DroneServerApplication`]): the message types, the JSON
//! payload and the `Tx`/`Rx` trace record.
//!
//! The protocol runs over UDP with compact JSON payloads sent as real bytes:
//!
//! ```text
//! client                                          server (port `Port`)
//!   HELLO  {"id":3,"sn":0,"cmd":"HELLO","gps":{"lat":x,"lon":y,"alt":z,"vel":[vx,vy,vz]}}
//!   ───────────────────────────────────────────▶  (to DestinationIpv4Address; broadcast by default)
//!   ◀───────────────────────────────────────────  {"cmd":"HELLO_ACK","sn":k}
//!   UPDATE {"id":3,"sn":1,"cmd":"UPDATE","gps":{…}}  every TransmissionInterval, to the ACK's sender
//!   ───────────────────────────────────────────▶
//!   ◀───────────────────────────────────────────  {"cmd":"UPDATE_ACK","sn":k+1}
//! ```
//!
//! `lat`/`lon`/`alt` are the Cartesian x, y, z (m) of the node's mobility model and `vel` its
//! velocity (m/s), read when the packet is built, as IoD-Sim writes them. `sn` counts every
//! packet the client builds, from 0 (HELLOs, UPDATEs and the UPDATE_ACKs it sends).
//!
//! Where this differs from the reference (spec §7 row 11, as the paper describes it instead):
//! - a HELLO not answered within `HelloRetryInterval` (default: `TransmissionInterval`) is sent
//!   again, with the next sequence number, until a HELLO_ACK arrives;
//! - `StopTime` defaults to never (the `ns3::Application` default here), so UPDATEs flow until
//!   the end of the simulation; the reference schedules none with its default;
//! - a received payload that is not a telemetry message is counted ([`DroneClientApplication::malformed`])
//!   and ignored, where the reference aborts;
//! - `Port` is checked to fit a UDP port (the reference truncates a `uint32`).
//!
//! Each packet carries a [`TelemetryTag`] (an ns-3-style packet tag, not part of the bytes) with
//! its send time, so the receiver's `Rx` record has the one-way delay, and an acknowledgement
//! the round-trip time of the message it answers.

use super::{stop_udp_sender, AppCore, Application};
use crate::internet::{Datagram, UdpSocket};
use crate::mobility::MobilityModel;
use crate::network::address::IPV4_ADDRESS;
use crate::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};
use crate::node::Node;
use crate::peripherals::{DronePeripheralContainer, StoragePeripheral};
use iodsim_core::attribute::Vector;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    register_type, AttrKind, EventId, Object, ObjectId, ObjectType, Simulation, Time, TracedCallback, Unit,
};
use std::fmt;

iodsim_core::log_component!("DroneClientApplication", "iodsim::applications::drone_client");
const LOG: &str = "iodsim::applications::drone_client";

/// The telemetry message types (the `cmd` strings of the payload).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MessageType {
    /// Rendezvous request of a client.
    Hello,
    /// The server's answer to a HELLO.
    HelloAck,
    /// Periodic telemetry of a client.
    Update,
    /// The answer to an UPDATE.
    UpdateAck,
    /// Declared by the reference, sent by nobody.
    Unknown,
}

impl MessageType {
    /// Every type, in the reference's order (that of the report's `cumulativeDataTx`).
    pub const ALL: [MessageType; 5] = [
        MessageType::Hello,
        MessageType::HelloAck,
        MessageType::Update,
        MessageType::UpdateAck,
        MessageType::Unknown,
    ];

    /// The `cmd` string.
    pub fn as_str(self) -> &'static str {
        match self {
            MessageType::Hello => "HELLO",
            MessageType::HelloAck => "HELLO_ACK",
            MessageType::Update => "UPDATE",
            MessageType::UpdateAck => "UPDATE_ACK",
            MessageType::Unknown => "UNKNOWN",
        }
    }

    /// The type a `cmd` string names, if any (exact, case-sensitive as the reference).
    pub fn from_cmd(cmd: &str) -> Option<MessageType> {
        MessageType::ALL.into_iter().find(|t| t.as_str() == cmd)
    }
}

impl fmt::Display for MessageType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a payload is not a telemetry message.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MalformedPayload {
    /// Not JSON at all (the parser's message).
    NotJson(String),
    /// JSON, but not an object.
    NotAnObject,
    /// An object without a string `cmd` (the reference crashes on it, spec §7 row 12).
    NoCmd,
    /// `cmd` names no message type.
    UnknownCmd(String),
}

impl fmt::Display for MalformedPayload {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MalformedPayload::NotJson(e) => write!(f, "the payload is not JSON: {e}"),
            MalformedPayload::NotAnObject => write!(f, "the payload is JSON but not an object"),
            MalformedPayload::NoCmd => write!(f, "the payload has no string \"cmd\""),
            MalformedPayload::UnknownCmd(c) => {
                write!(f, "\"cmd\" is {c:?}, expected one of HELLO, HELLO_ACK, UPDATE, UPDATE_ACK, UNKNOWN")
            }
        }
    }
}

impl std::error::Error for MalformedPayload {}

/// The fields of a telemetry payload, `cmd` as `C`: its text ([`TelemetryFields`]) or its
/// message type ([`TelemetryMessage`]). Fields the sender did not write (a server's ACK has only
/// `cmd` and `sn`), or wrote with another JSON type, are `None`; as with a JSON tree, a repeated
/// key counts the last time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TelemetryPayload<C> {
    /// `cmd`.
    pub cmd: C,
    /// `sn`.
    pub sn: Option<u64>,
    /// `id`: the sender's node id.
    pub id: Option<u32>,
    /// `gps.lat`, `gps.lon`, `gps.alt`: the sender's position (m).
    pub position: Option<Vector>,
    /// `gps.vel`: the sender's velocity (m/s).
    pub velocity: Option<Vector>,
}

/// A parsed telemetry payload whose `cmd` is one of the protocol's messages.
pub type TelemetryMessage = TelemetryPayload<MessageType>;

/// A telemetry payload as written: a JSON object with a string `cmd`, not yet interpreted.
pub type TelemetryFields = TelemetryPayload<String>;

impl TelemetryMessage {
    /// Parses a payload; never panics, whatever the bytes.
    pub fn parse(bytes: &[u8]) -> Result<TelemetryMessage, MalformedPayload> {
        let f = TelemetryFields::parse(bytes)?;
        let cmd = MessageType::from_cmd(&f.cmd).ok_or(MalformedPayload::UnknownCmd(f.cmd))?;
        Ok(TelemetryPayload { cmd, sn: f.sn, id: f.id, position: f.position, velocity: f.velocity })
    }
}

impl TelemetryFields {
    /// Reads the object's keys one by one into typed fields, building no JSON tree (a
    /// payload is parsed by its receiver and by the report, two thousand times in paper_s1);
    /// other keys are skipped unparsed. Never panics, whatever the bytes.
    pub fn parse(bytes: &[u8]) -> Result<TelemetryFields, MalformedPayload> {
        use serde::Deserialize;
        let not_json = |e: serde_json::Error| MalformedPayload::NotJson(e.to_string());
        let mut de = serde_json::Deserializer::from_slice(bytes);
        let read = Lenient::<TelemetryPayload<Option<String>>>::deserialize(&mut de).map_err(not_json)?;
        de.end().map_err(not_json)?;
        // JSON, but not an object.
        let raw = read.0.ok_or(MalformedPayload::NotAnObject)?;
        Ok(TelemetryPayload {
            cmd: raw.cmd.ok_or(MalformedPayload::NoCmd)?,
            sn: raw.sn,
            id: raw.id,
            position: raw.position,
            velocity: raw.velocity,
        })
    }
}

/// The object of a payload, `cmd` not required yet.
impl LenientValue for TelemetryPayload<Option<String>> {
    fn from_map<'de, M: serde::de::MapAccess<'de>>(mut map: M) -> Result<Option<Self>, M::Error> {
        let mut raw = TelemetryPayload::default();
        // A repeated key counts the last time, whatever the type of the earlier ones.
        while let Some(key) = map.next_key::<std::borrow::Cow<'de, str>>()? {
            match key.as_ref() {
                "cmd" => raw.cmd = map.next_value::<Lenient<String>>()?.0,
                "sn" => raw.sn = map.next_value::<Lenient<u64>>()?.0,
                "id" => raw.id = map.next_value::<Lenient<u64>>()?.0.and_then(|i| u32::try_from(i).ok()),
                "gps" => {
                    (raw.position, raw.velocity) =
                        map.next_value::<Lenient<Gps>>()?.0.unwrap_or_default().fields()
                }
                _ => {
                    map.next_value::<serde::de::IgnoredAny>()?;
                }
            }
        }
        Ok(Some(raw))
    }
}

/// A JSON value read as `T` when it has `T`'s JSON type, else as nothing (and consumed):
/// the fields of a telemetry payload are `None` where they are of another type.
struct Lenient<T>(Option<T>);

/// The JSON values [`Lenient`] reads: each answers the visits of its own JSON type.
trait LenientValue: Sized {
    fn from_f64(_: f64) -> Option<Self> {
        None
    }
    fn from_u64(_: u64) -> Option<Self> {
        None
    }
    fn from_i64(_: i64) -> Option<Self> {
        None
    }
    fn from_str(_: &str) -> Option<Self> {
        None
    }
    fn from_seq<'de, S: serde::de::SeqAccess<'de>>(seq: S) -> Result<Option<Self>, S::Error> {
        drain_seq(seq).map(|()| None)
    }
    fn from_map<'de, M: serde::de::MapAccess<'de>>(mut map: M) -> Result<Option<Self>, M::Error> {
        while map.next_entry::<serde::de::IgnoredAny, serde::de::IgnoredAny>()?.is_some() {}
        Ok(None)
    }
}

/// Any JSON number, as `Value::as_f64` reads it.
impl LenientValue for f64 {
    fn from_f64(v: f64) -> Option<f64> {
        Some(v)
    }
    fn from_u64(v: u64) -> Option<f64> {
        Some(v as f64)
    }
    fn from_i64(v: i64) -> Option<f64> {
        Some(v as f64)
    }
}

/// A non-negative integer, as `Value::as_u64` reads it.
impl LenientValue for u64 {
    fn from_u64(v: u64) -> Option<u64> {
        Some(v)
    }
    fn from_i64(v: i64) -> Option<u64> {
        u64::try_from(v).ok()
    }
}

impl LenientValue for String {
    fn from_str(v: &str) -> Option<String> {
        Some(v.to_owned())
    }
}

/// `gps`: `lat`, `lon`, `alt` and `vel` as read so far (a repeated key counts the last time).
#[derive(Default)]
struct Gps {
    lat: Option<f64>,
    lon: Option<f64>,
    alt: Option<f64>,
    vel: Option<Vector>,
}

impl Gps {
    /// The position (all three coordinates are numbers) and the velocity.
    fn fields(self) -> (Option<Vector>, Option<Vector>) {
        let position = match (self.lat, self.lon, self.alt) {
            (Some(x), Some(y), Some(z)) => Some(Vector::new(x, y, z)),
            _ => None,
        };
        (position, self.vel)
    }
}

impl LenientValue for Gps {
    fn from_map<'de, M: serde::de::MapAccess<'de>>(mut map: M) -> Result<Option<Gps>, M::Error> {
        let mut gps = Gps::default();
        while let Some(key) = map.next_key::<std::borrow::Cow<'de, str>>()? {
            match key.as_ref() {
                "lat" => gps.lat = map.next_value::<Lenient<f64>>()?.0,
                "lon" => gps.lon = map.next_value::<Lenient<f64>>()?.0,
                "alt" => gps.alt = map.next_value::<Lenient<f64>>()?.0,
                "vel" => gps.vel = map.next_value::<Lenient<Vector>>()?.0,
                _ => {
                    map.next_value::<serde::de::IgnoredAny>()?;
                }
            }
        }
        Ok(Some(gps))
    }
}

/// `vel`: an array of exactly three numbers.
impl LenientValue for Vector {
    fn from_seq<'de, S: serde::de::SeqAccess<'de>>(mut seq: S) -> Result<Option<Vector>, S::Error> {
        let mut v = [0.0; 3];
        let mut n = 0;
        let mut numbers = true;
        while let Some(x) = seq.next_element::<Lenient<f64>>()? {
            match (n < 3, x.0) {
                (true, Some(x)) => v[n] = x,
                _ => numbers = false,
            }
            n += 1;
        }
        Ok((numbers && n == 3).then(|| Vector::new(v[0], v[1], v[2])))
    }
}

fn drain_seq<'de, S: serde::de::SeqAccess<'de>>(mut seq: S) -> Result<(), S::Error> {
    while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {}
    Ok(())
}

impl<'de, T: LenientValue> serde::Deserialize<'de> for Lenient<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: LenientValue> serde::de::Visitor<'de> for V<T> {
            type Value = Lenient<T>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("any JSON value")
            }
            fn visit_bool<E>(self, _: bool) -> Result<Lenient<T>, E> {
                Ok(Lenient(None))
            }
            fn visit_f64<E>(self, v: f64) -> Result<Lenient<T>, E> {
                Ok(Lenient(T::from_f64(v)))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Lenient<T>, E> {
                Ok(Lenient(T::from_u64(v)))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Lenient<T>, E> {
                Ok(Lenient(T::from_i64(v)))
            }
            fn visit_str<E>(self, v: &str) -> Result<Lenient<T>, E> {
                Ok(Lenient(T::from_str(v)))
            }
            fn visit_unit<E>(self) -> Result<Lenient<T>, E> {
                Ok(Lenient(None))
            }
            fn visit_seq<S: serde::de::SeqAccess<'de>>(self, seq: S) -> Result<Lenient<T>, S::Error> {
                T::from_seq(seq).map(Lenient)
            }
            fn visit_map<M: serde::de::MapAccess<'de>>(self, map: M) -> Result<Lenient<T>, M::Error> {
                T::from_map(map).map(Lenient)
            }
        }
        d.deserialize_any(V(std::marker::PhantomData))
    }
}

/// The payload of a client message, compact, keys in the reference's order.
pub fn client_payload(id: u32, sn: u64, cmd: MessageType, position: Vector, velocity: Vector) -> Vec<u8> {
    // Structs serialize their fields in declaration order: the bytes a `json!` tree in this
    // order gives, without building the tree.
    #[derive(serde::Serialize)]
    struct Gps {
        lat: f64,
        lon: f64,
        alt: f64,
        vel: [f64; 3],
    }
    #[derive(serde::Serialize)]
    struct Client<'a> {
        id: u32,
        sn: u64,
        cmd: &'a str,
        gps: Gps,
    }
    let gps =
        Gps { lat: position.x, lon: position.y, alt: position.z, vel: [velocity.x, velocity.y, velocity.z] };
    serde_json::to_vec(&Client { id, sn, cmd: cmd.as_str(), gps }).unwrap_or_default()
}

/// The payload of a server reply: `{"cmd":"HELLO_ACK","sn":0}`.
pub fn server_payload(cmd: MessageType, sn: u64) -> Vec<u8> {
    #[derive(serde::Serialize)]
    struct Server<'a> {
        cmd: &'a str,
        sn: u64,
    }
    serde_json::to_vec(&Server { cmd: cmd.as_str(), sn }).unwrap_or_default()
}

/// Packet tag on every telemetry packet (not part of the payload bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TelemetryTag {
    /// When the packet was sent.
    pub sent: Time,
    /// For a reply: when the message it answers was sent (if that one carried a tag).
    pub request_sent: Option<Time>,
}

/// Argument of the `Tx` and `Rx` trace sources of both telemetry applications.
#[derive(Clone, Debug)]
pub struct TelemetryRecord {
    /// The UDP payload.
    pub packet: Packet,
    /// The destination (Tx) or the sender (Rx).
    pub peer: InetSocketAddress,
    /// The message type; `None` for a received payload that is not a telemetry message.
    pub message: Option<MessageType>,
    /// The payload's `sn`.
    pub sn: Option<u64>,
    /// Rx only: one-way delay, from the sender's [`TelemetryTag`].
    pub delay: Option<Time>,
    /// Rx of an acknowledgement only: time since the acknowledged message was sent.
    pub round_trip: Option<Time>,
}

impl TelemetryRecord {
    /// The record of a received datagram (parses the payload; never panics).
    pub(super) fn received(
        now: Time,
        d: &Datagram,
    ) -> (TelemetryRecord, Result<TelemetryMessage, MalformedPayload>) {
        let parsed = TelemetryMessage::parse(&d.packet.to_bytes());
        let tag = d.packet.packet_tag::<TelemetryTag>().copied();
        let elapsed = |t: Time| if now >= t { now - t } else { Time::ZERO };
        let record = TelemetryRecord {
            packet: d.packet.clone(),
            peer: d.from,
            message: parsed.as_ref().ok().map(|m| m.cmd),
            sn: parsed.as_ref().ok().and_then(|m| m.sn),
            delay: tag.map(|t| elapsed(t.sent)),
            round_trip: tag.and_then(|t| t.request_sent).map(elapsed),
        };
        (record, parsed)
    }
}

/// Builds a tagged packet holding `payload`.
pub(super) fn tagged_packet(sim: &mut Simulation, payload: Vec<u8>, tag: TelemetryTag) -> Packet {
    let uid = sim.extension_mut::<PacketUids>().next();
    let mut packet = Packet::from_vec(uid, payload);
    packet.add_packet_tag(tag);
    packet
}

/// The storage peripheral of a drone (through its aggregated `DronePeripheralContainer`).
pub(super) fn storage_of(sim: &Simulation, node: ObjectId) -> Option<ObjectId> {
    let c = sim.find_aggregate::<DronePeripheralContainer>(node)?;
    let c = sim.get::<DronePeripheralContainer>(c).ok()?;
    c.peripherals().iter().copied().find(|p| sim.get::<StoragePeripheral>(*p).is_ok())
}

/// The node's ns-3 id (its index in the `NodeList`).
pub(super) fn node_id(sim: &Simulation, node: ObjectId) -> u32 {
    sim.get_as::<Node>(node).map_or(u32::MAX, Node::id)
}

/// Where the client is in the handshake.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ClientState {
    /// Not started, or stopped.
    #[default]
    Closed,
    /// A HELLO is out, no HELLO_ACK yet.
    HelloSent,
    /// Sending UPDATEs.
    Connected,
}

/// The telemetry client.
#[derive(Debug)]
pub struct DroneClientApplication {
    app: AppCore,
    destination: Ipv4Address,
    port: u32,
    interval: f64,
    hello_retry: Time,
    initial_handshake: bool,
    free_data: bool,
    socket: Option<ObjectId>,
    state: ClientState,
    server: Option<Ipv4Address>,
    sn: u64,
    next: Option<EventId>,
    updates_origin: Time,
    hellos_sent: u64,
    updates_sent: u64,
    update_acks: u64,
    connected_at: Option<Time>,
    malformed: u64,
    tx: TracedCallback<TelemetryRecord>,
    rx: TracedCallback<TelemetryRecord>,
}

impl Default for DroneClientApplication {
    fn default() -> Self {
        DroneClientApplication {
            app: AppCore::default(),
            destination: Ipv4Address::BROADCAST,
            port: 80,
            interval: 1.0,
            hello_retry: Time::ZERO,
            initial_handshake: true,
            free_data: false,
            socket: None,
            state: ClientState::Closed,
            server: None,
            sn: 0,
            next: None,
            updates_origin: Time::ZERO,
            hellos_sent: 0,
            updates_sent: 0,
            update_acks: 0,
            connected_at: None,
            malformed: 0,
            tx: TracedCallback::default(),
            rx: TracedCallback::default(),
        }
    }
}

impl Object for DroneClientApplication {}

impl ObjectType for DroneClientApplication {
    const NAME: &'static str = "ns3::DroneClientApplication";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Telemetry client of a drone: HELLO rendezvous with a server, then a JSON UPDATE (position, velocity) every TransmissionInterval.")
            .group("Applications")
            .parent::<dyn Application>()
            .implements::<dyn Application>(|a| a, |a| a)
            .attr(
                "DestinationIpv4Address",
                "The server's address; the broadcast address (default) finds it by a broadcast HELLO.",
                AttrKind::Custom(&IPV4_ADDRESS),
                Ipv4Address::BROADCAST,
                |a| a.destination,
                |a, v| a.destination = v,
            )
            .attr(
                "Port",
                "The server's UDP port.",
                AttrKind::uint32(Unit::Dimensionless).max(65535.0),
                80u32,
                |a| a.port,
                |a, v| a.port = v,
            )
            .attr(
                "TransmissionInterval",
                "Seconds between two UPDATEs.",
                AttrKind::double(Unit::Second).min(1e-9),
                1.0,
                |a| a.interval,
                |a, v| a.interval = v,
            )
            .attr(
                "InitialHandshake",
                "Whether to send a HELLO (and wait for its HELLO_ACK) before the UPDATEs.",
                AttrKind::Bool,
                true,
                |a| a.initial_handshake,
                |a, v| a.initial_handshake = v,
            )
            .attr(
                "FreeData",
                "Whether to free the payload's size from the drone's storage after each send.",
                AttrKind::Bool,
                false,
                |a| a.free_data,
                |a, v| a.free_data = v,
            )
            .attr_text(
                "HelloRetryInterval",
                "iodsim extension: how long to wait for a HELLO_ACK before sending the HELLO again (0: the TransmissionInterval). The reference never retries.",
                AttrKind::time().min(0.0),
                "0s",
                |a| a.hello_retry,
                |a, v| a.hello_retry = v,
            )
            .trace("Tx", "A telemetry packet was sent: the payload, destination, type and sequence number.", |a| {
                &mut a.tx
            })
            .trace(
                "Rx",
                "A packet arrived: the payload, sender, type and sequence number (none if malformed), one-way delay and round trip.",
                |a| &mut a.rx,
            )
    }
}
register_type!(DroneClientApplication);

impl Application for DroneClientApplication {
    fn app(&self) -> &AppCore {
        &self.app
    }
    fn app_mut(&mut self) -> &mut AppCore {
        &mut self.app
    }
    fn start(&mut self, me: ObjectId, sim: &mut Simulation) {
        let Some(node) = self.app.node else { return };
        let sock = match UdpSocket::create(sim, node) {
            Ok(s) => s,
            Err(e) => {
                tracing::warn!(target: LOG, "DroneClientApplication {me}: {e}");
                return;
            }
        };
        let _ = UdpSocket::set_recv_callback(sim, sock, me, Self::on_datagram);
        self.socket = Some(sock);
        if self.initial_handshake {
            self.hello(me, sim);
        } else {
            self.connect(me, sim, self.destination);
        }
    }
    fn stop(&mut self, _me: ObjectId, sim: &mut Simulation) {
        stop_udp_sender(sim, &mut self.next, &mut self.socket);
        self.state = ClientState::Closed;
    }
}

impl DroneClientApplication {
    /// Where the handshake is.
    pub fn state(&self) -> ClientState {
        self.state
    }
    /// The server's address once connected (the HELLO_ACK's sender).
    pub fn server(&self) -> Option<Ipv4Address> {
        self.server
    }
    /// When the HELLO_ACK arrived (or the start time without handshake).
    pub fn connected_at(&self) -> Option<Time> {
        self.connected_at
    }
    /// HELLOs sent (more than one when some were retried).
    pub fn hellos_sent(&self) -> u64 {
        self.hellos_sent
    }
    /// UPDATEs sent.
    pub fn updates_sent(&self) -> u64 {
        self.updates_sent
    }
    /// UPDATE_ACKs received while connected.
    pub fn update_acks(&self) -> u64 {
        self.update_acks
    }
    /// Received payloads that were not telemetry messages.
    pub fn malformed(&self) -> u64 {
        self.malformed
    }
    /// The sequence number of the next packet.
    pub fn next_sequence_number(&self) -> u64 {
        self.sn
    }

    fn retry_interval(&self) -> Time {
        if self.hello_retry > Time::ZERO {
            self.hello_retry
        } else {
            Time::from_secs_f64(self.interval)
        }
    }

    fn port(&self) -> u16 {
        u16::try_from(self.port).unwrap_or(u16::MAX)
    }

    /// Builds, tags and sends one client message; true if the socket took it.
    fn send_message(
        &mut self,
        me: ObjectId,
        sim: &mut Simulation,
        cmd: MessageType,
        to: InetSocketAddress,
        request_sent: Option<Time>,
    ) -> bool {
        let (Some(node), Some(sock)) = (self.app.node, self.socket) else { return false };
        let now = sim.now();
        let id = node_id(sim, node);
        let (position, velocity) = sim
            .find_aggregate::<dyn MobilityModel>(node)
            .and_then(|m| sim.get_as::<dyn MobilityModel>(m).ok())
            .map_or((Vector::zeros(), Vector::zeros()), |m| (m.position(now), m.velocity(now)));
        let sn = self.sn;
        self.sn += 1;
        let payload = client_payload(id, sn, cmd, position, velocity);
        let len = payload.len();
        if tracing::enabled!(target: LOG, tracing::Level::INFO) {
            let text = String::from_utf8_lossy(&payload);
            tracing::info!(target: LOG, "[Node {id}] sending packet {text} to {to}");
        }
        let packet = tagged_packet(sim, payload, TelemetryTag { sent: now, request_sent });
        if let Err(e) = UdpSocket::send_to(sim, sock, packet.clone(), to) {
            tracing::debug!(target: LOG, "DroneClientApplication {me}: {cmd} to {to}: {e}");
            return false;
        }
        self.tx.fire(
            now,
            &TelemetryRecord {
                packet,
                peer: to,
                message: Some(cmd),
                sn: Some(sn),
                delay: None,
                round_trip: None,
            },
        );
        if self.free_data {
            if let Some(s) = storage_of(sim, node) {
                if let Ok(s) = sim.get_mut::<StoragePeripheral>(s) {
                    let _ = s.free(now, len as u64 * 8);
                }
            }
        }
        true
    }

    /// Sends a HELLO and arms its retry.
    fn hello(&mut self, me: ObjectId, sim: &mut Simulation) {
        let to = InetSocketAddress::new(self.destination, self.port());
        self.send_message(me, sim, MessageType::Hello, to, None);
        self.hellos_sent += 1;
        self.state = ClientState::HelloSent;
        self.next = sim.schedule_call(self.retry_interval(), Self::hello_event, me, 0).ok();
    }

    fn hello_event(sim: &mut Simulation, me: ObjectId, _: u64) {
        let _ = sim.with::<DroneClientApplication, _>(me, |a, sim| {
            a.next = None;
            if a.state == ClientState::HelloSent && a.socket.is_some() {
                a.hello(me, sim);
            }
        });
    }

    /// Connected to `server`: the first UPDATE now, then one every interval.
    fn connect(&mut self, me: ObjectId, sim: &mut Simulation, server: Ipv4Address) {
        if let Some(e) = self.next.take() {
            sim.cancel(e);
        }
        self.state = ClientState::Connected;
        self.server = Some(server);
        self.connected_at = Some(sim.now());
        self.updates_origin = sim.now();
        self.update(me, sim, 0);
    }

    /// Sends UPDATE number `j` and schedules number `j + 1` at origin + (j + 1)·interval.
    fn update(&mut self, me: ObjectId, sim: &mut Simulation, j: u64) {
        let to = InetSocketAddress::new(self.server.unwrap_or(self.destination), self.port());
        self.send_message(me, sim, MessageType::Update, to, None);
        self.updates_sent += 1;
        let at = self.updates_origin + Time::from_secs_f64((j + 1) as f64 * self.interval);
        let now = sim.now();
        let delay = if at > now { at - now } else { Time::ZERO };
        self.next = sim.schedule_call(delay, Self::update_event, me, j + 1).ok();
    }

    fn update_event(sim: &mut Simulation, me: ObjectId, j: u64) {
        let _ = sim.with::<DroneClientApplication, _>(me, |a, sim| {
            a.next = None;
            if a.state == ClientState::Connected && a.socket.is_some() {
                a.update(me, sim, j);
            }
        });
    }

    fn on_datagram(sim: &mut Simulation, me: ObjectId, d: Datagram) {
        let _ = sim.with::<DroneClientApplication, _>(me, |a, sim| a.receive(me, sim, d));
    }

    fn receive(&mut self, me: ObjectId, sim: &mut Simulation, d: Datagram) {
        let now = sim.now();
        let (record, parsed) = TelemetryRecord::received(now, &d);
        self.rx.fire(now, &record);
        let message = match parsed {
            Ok(m) => m,
            Err(e) => {
                self.malformed += 1;
                tracing::debug!(target: LOG, "DroneClientApplication {me}: from {}: {e}; ignored", d.from);
                return;
            }
        };
        match (self.state, message.cmd) {
            (ClientState::HelloSent, MessageType::HelloAck) => {
                tracing::info!(target: LOG, "DroneClientApplication {me}: connected to {}", d.from.ip);
                self.connect(me, sim, d.from.ip);
            }
            (ClientState::Connected, MessageType::UpdateAck) => {
                self.update_acks += 1;
                tracing::debug!(target: LOG, "DroneClientApplication {me}: UPDATE_ACK from {}", d.from);
            }
            (ClientState::Connected, MessageType::Update) => {
                let request_sent = d.packet.packet_tag::<TelemetryTag>().map(|t| t.sent);
                self.send_message(me, sim, MessageType::UpdateAck, d.from, request_sent);
            }
            _ => {}
        }
    }
}

#[cfg(test)]
#[path = "drone_apps_tests.rs"]
mod drone_apps_tests;
