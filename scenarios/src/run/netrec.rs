//! What the report records of the network during a run (spec §4.5): the telemetry transfers
//! seen by each entity's IPv4 layer, and the RSSI of the Wi-Fi frames each device receives.
//!
//! Transfers: every IPv4 packet an entity sends or receives whose UDP payload is a JSON object
//! with a `cmd` (HELLO, HELLO_ACK, UPDATE, UPDATE_ACK, anything else UNKNOWN). The reference
//! parses only the first 128 bytes, so it silently misses most UPDATEs; every payload is parsed
//! here. `iface` is the interface owning the local address (the destination of a reception, the
//! source of a transmission); a broadcast reception has none (−1) and goes to the entity's own
//! lists, as in the reference.
//!
//! RSSI: at the start of every reception whose MAC destination (Addr1; Addr3 of a To-DS frame) is
//! the device and whose sender (Addr2; Addr3 of a From-DS frame) is set (so not ACK or CTS), the
//! received power in dBm (the reference writes 10·ln(P/1 mW), a natural logarithm).

use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::applications::{MessageType, TelemetryFields};
use iodsim_models::internet::{ipv4_of, Ipv4L3Protocol};
use iodsim_models::network::headers::{ip_protocol, Ipv4Header, UdpHeader};
use iodsim_models::network::{Ipv4Address, Mac48Address, Packet};
use iodsim_models::wifi::{w_to_dbm, WifiMacHeader, WifiNetDevice};
use iodsim_models::Node;
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;

/// One telemetry packet seen by an entity's IPv4 layer.
#[derive(Clone, Debug)]
pub struct Transfer {
    /// The `cmd`; `Unknown` for any other string.
    pub kind: MessageType,
    /// ns-3 node id of the entity.
    pub node_id: u32,
    /// Interface owning the local address, −1 if none.
    pub iface: i64,
    /// Sent (true) or received.
    pub tx: bool,
    /// UDP payload bytes.
    pub length: usize,
    /// When.
    pub time: Time,
    /// IPv4 source.
    pub source: Ipv4Address,
    /// IPv4 destination.
    pub destination: Ipv4Address,
    /// `sn` of the payload.
    pub sn: u64,
    /// The payload text (shared by the transmission and its receptions).
    pub payload: Arc<str>,
}

/// One RSSI sample of a Wi-Fi device.
#[derive(Clone, Copy, Debug)]
pub struct Rssi {
    /// When the reception started.
    pub time: Time,
    /// The sender's MAC address.
    pub from: Mac48Address,
    /// Received power (dBm).
    pub dbm: f64,
}

/// The records of one entity.
#[derive(Debug, Default)]
pub struct EntityRecord {
    /// Its transfers, in time order.
    pub transfers: Vec<Transfer>,
    /// RSSI samples per Wi-Fi device, by device id.
    pub rssi: Vec<(ObjectId, Vec<Rssi>)>,
}

/// One packet of a non-telemetry IoD application (UDP echo client, TCP clients and server).
#[derive(Clone, Debug)]
pub struct AppPacket {
    /// ns-3 node id of the entity.
    pub node_id: u32,
    /// Index of the application on its node.
    pub app: usize,
    /// Its registered type.
    pub type_name: &'static str,
    /// Sent (true) or received.
    pub tx: bool,
    /// Sequence number from the 12-byte header, where the packet starts with one.
    pub seq: Option<u32>,
    /// Bytes.
    pub bytes: usize,
    /// When.
    pub time: Time,
    /// Delay from the header's creation time (round trip for echoes), where known.
    pub delay: Option<Time>,
}

/// The records of every entity, by node id.
#[derive(Debug, Default)]
pub struct NetRecorder {
    /// Per entity node, in the order given to [`NetRecorder::attach`].
    pub entities: Vec<(ObjectId, EntityRecord)>,
    /// Packets of the UDP echo and TCP applications, in time order.
    pub app_packets: Vec<AppPacket>,
    /// The payloads read last.
    memo: PayloadMemo,
}

/// The telemetry fields of the last few UDP payloads read, by packet uid: a packet is seen by
/// the sender's IPv4 layer and then by each receiver's, with few others in between, and its
/// payload is read once (the bytes are compared, so a reused uid cannot give a wrong answer).
#[derive(Debug, Default)]
struct PayloadMemo {
    entries: Vec<(u64, Vec<u8>, Option<Telemetry>)>,
    next: usize,
}

/// What a transfer records of a telemetry payload: type, `sn` and the text.
type Telemetry = (MessageType, u64, Arc<str>);

impl PayloadMemo {
    const SLOTS: usize = 8;

    fn telemetry(&mut self, uid: u64, bytes: Vec<u8>) -> Option<Telemetry> {
        if let Some((_, _, t)) = self.entries.iter().find(|(u, b, _)| *u == uid && *b == bytes) {
            return t.clone();
        }
        let t = telemetry(&bytes);
        let entry = (uid, bytes, t.clone());
        if self.entries.len() < Self::SLOTS {
            self.entries.push(entry);
        } else {
            self.entries[self.next] = entry;
            self.next = (self.next + 1) % Self::SLOTS;
        }
        t
    }
}

/// The (sequence number, creation time) of a packet starting with the 12-byte header.
fn seq_ts(p: &Packet) -> Option<(u32, Time)> {
    let h = p.peek_header::<iodsim_models::applications::SeqTsHeader>().ok()?;
    Some((h.seq, h.created))
}

/// Connects to the Tx/Rx traces of the non-telemetry IoD applications of `node`.
fn attach_apps(sim: &mut Simulation, rec: &Rc<RefCell<NetRecorder>>, node: ObjectId, node_id: u32) {
    let apps: Vec<ObjectId> = sim.get_as::<Node>(node).map(|n| n.applications().to_vec()).unwrap_or_default();
    for (k, app) in apps.into_iter().enumerate() {
        let Ok(t) = sim.type_of(app) else { continue };
        let type_name = t.name;
        let base = format!("/NodeList/{node_id}/ApplicationList/{k}/${type_name}");
        // `stream`: a TCP server's chunks need not start at a PDU header (bytes only).
        let push = move |rec: &Rc<RefCell<NetRecorder>>,
                         tx: bool,
                         time: Time,
                         p: &Packet,
                         rtt: Option<Time>,
                         stream: bool| {
            let header = if stream { None } else { seq_ts(p) };
            let delay = rtt.or_else(|| (!tx).then_some(()).and(header.map(|(_, created)| time - created)));
            rec.borrow_mut().app_packets.push(AppPacket {
                node_id,
                app: k,
                type_name,
                tx,
                seq: header.map(|(s, _)| s),
                bytes: p.len(),
                time,
                delay,
            });
        };
        let clients = [
            "ns3::UdpEchoClientApplication",
            "ns3::TcpStorageClientApplication",
            "ns3::TcpStubClientApplication",
        ];
        if clients.contains(&type_name) {
            let r = rec.clone();
            let _ = sim.config().connect_without_context(&format!("{base}/Tx"), move |t, p: &Packet| {
                push(&r, true, t, p, None, false)
            });
        }
        let r = rec.clone();
        match type_name {
            "ns3::UdpEchoClientApplication" => {
                let _ = sim
                    .config()
                    .connect_without_context(&format!("{base}/Rx"), move |t, (p, rtt): &(Packet, Time)| {
                        push(&r, false, t, p, Some(*rtt), false)
                    });
            }
            // The echo: a round trip when the chunk starts with a PDU header.
            "ns3::TcpStorageClientApplication" | "ns3::TcpStubClientApplication" => {
                let _ = sim.config().connect_without_context(&format!("{base}/Rx"), move |t, p: &Packet| {
                    push(&r, false, t, p, None, false)
                });
            }
            "ns3::TcpEchoServerApplication" => {
                let _ = sim.config().connect_without_context(
                    &format!("{base}/Rx"),
                    move |t, (p, _): &(Packet, iodsim_models::network::InetSocketAddress)| {
                        push(&r, false, t, p, None, true)
                    },
                );
            }
            _ => {}
        }
    }
}

/// The telemetry fields of a UDP payload, if it is a JSON object with a `cmd`.
fn telemetry(bytes: &[u8]) -> Option<Telemetry> {
    let f = TelemetryFields::parse(bytes).ok()?;
    let kind = MessageType::from_cmd(&f.cmd).unwrap_or(MessageType::Unknown);
    Some((kind, f.sn.unwrap_or(0), String::from_utf8_lossy(bytes).into()))
}

/// A packet with its IPv4 header, as the IPv4 traces give it: the transfer it is, if any.
/// `locals` are the node's (interface, address) pairs.
fn transfer_of(
    memo: &mut PayloadMemo,
    p: &Packet,
    node_id: u32,
    locals: &[(u32, Ipv4Address)],
    tx: bool,
    time: Time,
) -> Option<Transfer> {
    let mut p = p.clone();
    let ip = p.pop_header::<Ipv4Header>().ok()?;
    if ip.protocol != ip_protocol::UDP || ip.fragment_offset != 0 || ip.more_fragments {
        return None;
    }
    p.pop_header::<UdpHeader>().ok()?;
    if !starts_like_an_object(&p) {
        return None;
    }
    let length = p.len();
    let (kind, sn, payload) = memo.telemetry(p.uid(), p.to_bytes())?;
    let local = if tx { ip.source } else { ip.destination };
    let iface = locals.iter().find(|(_, a)| *a == local).map_or(-1, |(i, _)| i64::from(*i));
    Some(Transfer {
        kind,
        node_id,
        iface,
        tx,
        length,
        time,
        source: ip.source,
        destination: ip.destination,
        sn,
        payload,
    })
}

/// Whether the payload's first byte other than JSON whitespace is `{` (without copying it: the
/// other datagrams, echo zeros among them, are not telemetry).
fn starts_like_an_object(p: &Packet) -> bool {
    let mut verdict = None;
    p.for_each_run(|run| {
        if verdict.is_none() {
            verdict = match run {
                Ok(bytes) => {
                    bytes.iter().find(|b| !matches!(b, b' ' | b'\t' | b'\n' | b'\r')).map(|&b| b == b'{')
                }
                Err(_) => Some(false),
            };
        }
    });
    verdict == Some(true)
}

impl NetRecorder {
    /// Connects to the IPv4 and Wi-Fi PHY traces of `entities` (nodes with a stack).
    pub fn attach(sim: &mut Simulation, entities: &[ObjectId]) -> Rc<RefCell<NetRecorder>> {
        let rec = Rc::new(RefCell::new(NetRecorder {
            entities: entities.iter().map(|&n| (n, EntityRecord::default())).collect(),
            app_packets: Vec::new(),
            memo: PayloadMemo::default(),
        }));
        for (k, &node) in entities.iter().enumerate() {
            let Ok(node_id) = sim.get_as::<Node>(node).map(Node::id) else { continue };
            attach_apps(sim, &rec, node, node_id);
            if ipv4_of(sim, node).is_ok() {
                let locals: Vec<(u32, Ipv4Address)> = interfaces(sim, node)
                    .into_iter()
                    .filter_map(|(i, _, a)| a.map(|(a, _)| (i, a)))
                    .collect();
                for (source, tx) in [("Tx", true), ("Rx", false)] {
                    let r = rec.clone();
                    let locals = locals.clone();
                    let path = format!("/NodeList/{node_id}/$ns3::Ipv4L3Protocol/{source}");
                    let _ = sim.config().connect_without_context(&path, move |t, (p, _): &(Packet, u32)| {
                        let mut r = r.borrow_mut();
                        if let Some(tr) = transfer_of(&mut r.memo, p, node_id, &locals, tx, t) {
                            r.entities[k].1.transfers.push(tr);
                        }
                    });
                }
            }
            let devices: Vec<ObjectId> =
                sim.get_as::<Node>(node).map(|n| n.devices().to_vec()).unwrap_or_default();
            for (d, dev) in devices.into_iter().enumerate() {
                let Ok(w) = sim.get::<WifiNetDevice>(dev) else { continue };
                let me = iodsim_models::link::NetDevice::core(w).address;
                let slot = {
                    let mut r = rec.borrow_mut();
                    r.entities[k].1.rssi.push((dev, Vec::new()));
                    r.entities[k].1.rssi.len() - 1
                };
                let r = rec.clone();
                let path = format!("/NodeList/{node_id}/DeviceList/{d}/$ns3::WifiNetDevice/Phy/PhyRxBegin");
                let _ =
                    sim.config().connect_without_context(&path, move |t, (p, power_w): &(Packet, f64)| {
                        let Ok(h) = p.peek_header::<WifiMacHeader>() else { return };
                        let dest = if h.to_ds { h.addr3 } else { h.addr1 };
                        let from = if h.from_ds { h.addr3 } else { h.addr2 };
                        if dest == me && from != Mac48Address::default() {
                            r.borrow_mut().entities[k].1.rssi[slot].1.push(Rssi {
                                time: t,
                                from,
                                dbm: w_to_dbm(*power_w),
                            });
                        }
                    });
            }
        }
        rec
    }

    /// The record of `node`.
    pub fn of(&self, node: ObjectId) -> Option<&EntityRecord> {
        self.entities.iter().find(|(n, _)| *n == node).map(|(_, r)| r)
    }
}

/// The IPv4 interfaces of `node` with their device: (interface index, device, address, mask).
pub fn interfaces(
    sim: &Simulation,
    node: ObjectId,
) -> Vec<(u32, ObjectId, Option<(Ipv4Address, iodsim_models::network::Ipv4Mask)>)> {
    let Ok(ip) = ipv4_of(sim, node) else { return Vec::new() };
    let Ok(p) = sim.get::<Ipv4L3Protocol>(ip) else { return Vec::new() };
    p.interfaces()
        .iter()
        .enumerate()
        .map(|(i, f)| (i as u32, f.device, f.addresses.first().map(|a| (a.local, a.mask))))
        .collect()
}
