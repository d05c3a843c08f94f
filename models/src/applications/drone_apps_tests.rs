//! The telemetry applications over a CSMA bus: rendezvous, UPDATE delivery, sequence numbers,
//! HELLO retry after a loss, the JSON payload, malformed payloads, storage accounting.

use super::*;
use crate::applications::{install_application, ClientRecord, DroneServerApplication};
use crate::drone::Drone;
use crate::internet::{assign_addresses, install_internet_stack};
use crate::link::install_csma;
use crate::mobility::ConstantVelocityMobilityModel;
use crate::peripherals::install_peripherals;
use iodsim_core::attribute::ObjectFactory;
use iodsim_core::{AttrInput, AttrValue};
use std::cell::RefCell;
use std::rc::Rc;

type Log = Rc<RefCell<Vec<(Time, TelemetryRecord)>>>;

/// A server node (node 0, plain `ns3::Node`) and drones (nodes 1..) on one CSMA bus, each drone
/// with a mobility model: at rest at `(10·k, 5, 20)`, or the last one flying at (2, 1, 0) m/s
/// when `moving`.
struct World {
    sim: Simulation,
    server_node: ObjectId,
    drones: Vec<ObjectId>,
    devices: Vec<ObjectId>,
    addresses: Vec<Ipv4Address>,
}

fn world(drones: usize, moving: bool) -> World {
    let mut sim = Simulation::new();
    let server_node = Node::create(&mut sim).unwrap().id();
    let drones: Vec<ObjectId> = (0..drones).map(|_| Drone::create(&mut sim).unwrap().id()).collect();
    for (k, &d) in drones.iter().enumerate() {
        let last = k + 1 == drones.len();
        let m = if moving && last {
            let m = sim.create_by_name("ns3::ConstantVelocityMobilityModel", &[]).unwrap();
            let cv = sim.get_mut::<ConstantVelocityMobilityModel>(m).unwrap();
            cv.set_velocity(Time::ZERO, Vector::new(2.0, 1.0, 0.0));
            m
        } else {
            let p = serde_json::json!([10.0 * (k + 1) as f64, 5.0, 20.0]);
            sim.create_by_name("ns3::ConstantPositionMobilityModel", &[("Position", AttrInput::Json(&p))])
                .unwrap()
        };
        sim.aggregate(d, m).unwrap();
    }
    let nodes: Vec<ObjectId> = std::iter::once(server_node).chain(drones.iter().copied()).collect();
    let (devices, _) = install_csma(&mut sim, &nodes, &[], &[("DataRate", "100Mbps".into())]).unwrap();
    for &n in &nodes {
        install_internet_stack(&mut sim, n).unwrap();
    }
    let addresses =
        assign_addresses(&mut sim, &devices, "10.42.0.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
    World { sim, server_node, drones, devices, addresses }
}

fn server(w: &mut World, attrs: &[(&str, AttrInput<'_>)]) -> ObjectId {
    let s = w.sim.create_by_name("ns3::DroneServerApplication", attrs).unwrap();
    install_application(&mut w.sim, w.server_node, s).unwrap();
    s
}

fn client(w: &mut World, drone: usize, attrs: &[(&str, AttrInput<'_>)]) -> ObjectId {
    let c = w.sim.create_by_name("ns3::DroneClientApplication", attrs).unwrap();
    install_application(&mut w.sim, w.drones[drone], c).unwrap();
    c
}

/// Records the `Tx` or `Rx` trace of the (only) application of node `node`, by config path.
fn record(sim: &mut Simulation, node: usize, type_name: &str, trace: &str) -> Log {
    let log = Log::default();
    let l = log.clone();
    let path = format!("/NodeList/{node}/ApplicationList/0/${type_name}/{trace}");
    sim.config()
        .connect_without_context(&path, move |t, r: &TelemetryRecord| l.borrow_mut().push((t, r.clone())))
        .unwrap();
    log
}

const CLIENT: &str = "ns3::DroneClientApplication";
const SERVER: &str = "ns3::DroneServerApplication";

fn of_type(log: &Log, m: MessageType) -> Vec<(Time, TelemetryRecord)> {
    log.borrow().iter().filter(|(_, r)| r.message == Some(m)).cloned().collect()
}

#[test]
fn drone_clients_connect_within_two_seconds_and_updates_flow_for_a_minute() {
    let mut w = world(3, true);
    let srv = server(&mut w, &[]);
    let starts = [1000, 1500, 2250];
    let clients: Vec<ObjectId> = (0..3)
        .map(|k| {
            let start = format!("{}ms", starts[k]);
            client(
                &mut w,
                k,
                &[
                    ("StartTime", AttrInput::Str(&start)),
                    ("StopTime", "62s".into()),
                    ("TransmissionInterval", AttrInput::Json(&serde_json::json!(0.5))),
                ],
            )
        })
        .collect();
    let tx: Vec<Log> = (0..3).map(|k| record(&mut w.sim, k + 1, CLIENT, "Tx")).collect();
    let rx: Vec<Log> = (0..3).map(|k| record(&mut w.sim, k + 1, CLIENT, "Rx")).collect();
    let server_rx = record(&mut w.sim, 0, SERVER, "Rx");
    w.sim.stop_at(Time::from_secs(63)).unwrap();
    w.sim.run().unwrap();

    for (k, &c) in clients.iter().enumerate() {
        let a = w.sim.get::<DroneClientApplication>(c).unwrap();
        let start = Time::from_millis(starts[k]);
        let connected = a.connected_at().expect("connected");
        assert!(connected - start < Time::from_secs(2), "client {k} connected at {connected}");
        assert_eq!(a.state(), ClientState::Closed, "stopped at StopTime");
        assert_eq!(a.server(), Some(w.addresses[0]));
        assert_eq!(a.hellos_sent(), 1);
        // Sequence numbers: HELLO 0, then UPDATEs 1, 2, ... with no gap.
        let sns: Vec<u64> = tx[k].borrow().iter().map(|(_, r)| r.sn.unwrap()).collect();
        assert!(sns.iter().enumerate().all(|(i, &sn)| sn == i as u64), "client {k}: {sns:?}");
        assert_eq!(tx[k].borrow()[0].1.message, Some(MessageType::Hello));
        // An UPDATE every 0.5 s from the connection to StopTime: at least 60 s of them.
        let updates = of_type(&tx[k], MessageType::Update);
        assert_eq!(updates.len() as u64, a.updates_sent());
        assert!(updates.len() >= 119, "client {k}: {} updates", updates.len());
        assert!(updates.windows(2).all(|p| p[1].0 - p[0].0 == Time::from_millis(500)));
        // Delivery, seen by the server and by the acknowledgements.
        let delivered = of_type(&server_rx, MessageType::Update)
            .iter()
            .filter(|(_, r)| r.peer.ip == w.addresses[k + 1])
            .count();
        let ratio = delivered as f64 / updates.len() as f64;
        assert!(ratio > 0.95, "client {k}: {delivered}/{} delivered", updates.len());
        let acks = of_type(&rx[k], MessageType::UpdateAck);
        assert!(acks.len() as f64 / updates.len() as f64 > 0.95);
        assert!(acks
            .iter()
            .all(|(_, r)| r.round_trip.is_some_and(|rtt| rtt > Time::ZERO && rtt < Time::from_millis(10))));
    }
    // One-way delays are known and small on a 100 Mb/s bus.
    assert!(server_rx
        .borrow()
        .iter()
        .all(|(_, r)| r.delay.is_some_and(|d| d > Time::ZERO && d < Time::from_millis(5))));
    // The server saw the three drones (node ids 1, 2, 3), with their last positions.
    let s = w.sim.get::<DroneServerApplication>(srv).unwrap();
    assert_eq!(s.malformed(), 0);
    let seen: Vec<&ClientRecord> = s.clients().iter().collect();
    assert_eq!(seen.iter().map(|c| c.id).collect::<Vec<_>>(), [Some(1), Some(2), Some(3)]);
    assert_eq!(seen[0].position, Some(Vector::new(10.0, 5.0, 20.0)));
    assert_eq!(seen[0].hellos, 1);
    assert!(seen.iter().all(|c| c.updates >= 119));
    // The moving drone's last UPDATE was sent just before StopTime (62 s): about (124, 62, 0).
    let last = seen[2].position.unwrap();
    assert!((last - Vector::new(124.0, 62.0, 0.0)).norm() < 1.5, "{last:?}");
    assert_eq!(seen[2].velocity, Some(Vector::new(2.0, 1.0, 0.0)));
}

#[test]
fn drone_client_retries_a_lost_hello_and_still_connects() {
    // First run: learn the uid of the first HELLO (runs are deterministic).
    let uid = {
        let mut w = world(1, false);
        server(&mut w, &[]);
        client(&mut w, 0, &[("StartTime", "1s".into())]);
        let tx = record(&mut w.sim, 1, CLIENT, "Tx");
        w.sim.stop_at(Time::from_millis(1500)).unwrap();
        w.sim.run().unwrap();
        let first = tx.borrow()[0].1.clone();
        assert_eq!(first.message, Some(MessageType::Hello));
        first.packet.uid()
    };
    let mut w = world(1, false);
    let em = w
        .sim
        .create_by_name("ns3::ListErrorModel", &[("PacketUids", AttrInput::Json(&serde_json::json!([uid])))])
        .unwrap();
    w.sim.set_attribute(w.devices[0], "ReceiveErrorModel", AttrValue::Pointer(Some(em))).unwrap();
    let srv = server(&mut w, &[]);
    let c = client(&mut w, 0, &[("StartTime", "1s".into())]);
    let tx = record(&mut w.sim, 1, CLIENT, "Tx");
    w.sim.stop_at(Time::from_secs(10)).unwrap();
    w.sim.run().unwrap();

    let a = w.sim.get::<DroneClientApplication>(c).unwrap();
    assert_eq!(tx.borrow()[0].1.packet.uid(), uid, "the same HELLO as in the first run");
    assert_eq!(a.hellos_sent(), 2, "one HELLO lost, one retried");
    let connected = a.connected_at().expect("connected after the retry");
    // Retried after TransmissionInterval (1 s): connected within 2 s of the start.
    assert!(connected > Time::from_secs(2) && connected < Time::from_secs(3), "{connected}");
    let hellos = of_type(&tx, MessageType::Hello);
    assert_eq!(
        hellos.iter().map(|(t, r)| (t.as_millis(), r.sn)).collect::<Vec<_>>(),
        [(1000, Some(0)), (2000, Some(1))]
    );
    let first_update = &of_type(&tx, MessageType::Update)[0].1;
    assert_eq!(first_update.sn, Some(2));
    let s = w.sim.get::<DroneServerApplication>(srv).unwrap();
    assert_eq!(s.clients()[0].hellos, 1, "the server saw only the retry");
    assert!(a.update_acks() >= 7);
}

#[test]
fn drone_payload_is_the_reference_json_and_holds_the_position() {
    let mut w = world(2, true);
    server(&mut w, &[]);
    let c0 = client(&mut w, 0, &[]);
    client(&mut w, 1, &[("StartTime", "3s".into())]);
    let server_rx = record(&mut w.sim, 0, SERVER, "Rx");
    let server_tx = record(&mut w.sim, 0, SERVER, "Tx");
    let tx1 = record(&mut w.sim, 2, CLIENT, "Tx");
    w.sim.stop_at(Time::from_secs(8)).unwrap();
    w.sim.run().unwrap();

    // Drone 0 (node 1) rests at (10, 5, 20): its HELLO, byte for byte (89 bytes like the reference's).
    let hello = of_type(&server_rx, MessageType::Hello)
        .into_iter()
        .find(|(_, r)| r.peer.ip == w.addresses[1])
        .unwrap()
        .1;
    let text = String::from_utf8(hello.packet.to_bytes()).unwrap();
    assert_eq!(
        text,
        r#"{"id":1,"sn":0,"cmd":"HELLO","gps":{"lat":10.0,"lon":5.0,"alt":20.0,"vel":[0.0,0.0,0.0]}}"#
    );
    assert_eq!(text.len(), 89);
    // The first reply of the server is HELLO_ACK 0 (26 bytes), then its counter goes on.
    let replies = server_tx.borrow();
    assert_eq!(replies[0].1.packet.to_bytes(), br#"{"cmd":"HELLO_ACK","sn":0}"#);
    assert!(replies.iter().enumerate().all(|(i, (_, r))| r.sn == Some(i as u64)));
    // Drone 1 (node 2) flies at (2, 1, 0) m/s from the origin: each UPDATE holds where it was
    // when the packet was built.
    let updates = of_type(&tx1, MessageType::Update);
    assert!(updates.len() >= 4);
    for (t, r) in &updates {
        let m = TelemetryMessage::parse(&r.packet.to_bytes()).unwrap();
        assert_eq!((m.cmd, m.id, m.sn), (MessageType::Update, Some(2), r.sn));
        let s = t.as_secs_f64();
        assert!((m.position.unwrap() - Vector::new(2.0 * s, s, 0.0)).norm() < 1e-9);
        assert_eq!(m.velocity, Some(Vector::new(2.0, 1.0, 0.0)));
    }
    assert!(w.sim.get::<DroneClientApplication>(c0).unwrap().update_acks() >= 6);
}

#[test]
fn drone_server_survives_malformed_payloads() {
    let mut w = world(2, false);
    let srv = server(&mut w, &[]);
    // Drone 0 throws junk at the server; then drone 1 connects as usual.
    let junk: [&[u8]; 6] = [
        b"not json",
        br#"{"sn":1}"#,
        b"[1,2,3]",
        br#"{"cmd":"BOGUS","sn":2}"#,
        &[0xff, 0xfe, 0x00, 0x7b],
        b"",
    ];
    let from = w.drones[0];
    let to = InetSocketAddress::new(w.addresses[0], 80);
    w.sim
        .schedule(Time::from_millis(500), move |s| {
            let sock = UdpSocket::create(s, from).unwrap();
            // 10 ms apart: ARP holds at most three packets while it resolves the server.
            for (k, j) in junk.into_iter().enumerate() {
                s.schedule(Time::from_millis(10) * k as i64, move |s| {
                    let p = Packet::from_bytes(s.extension_mut::<PacketUids>(), j);
                    UdpSocket::send_to(s, sock, p, to).unwrap();
                })
                .unwrap();
            }
        })
        .unwrap();
    let c = client(&mut w, 1, &[("StartTime", "1s".into())]);
    // ... and the client gets junk too, on its port (the first ephemeral port of its node).
    let client_port = InetSocketAddress::new(w.addresses[2], crate::internet::FIRST_EPHEMERAL_PORT);
    let server_node = w.server_node;
    w.sim
        .schedule(Time::from_secs(3), move |s| {
            let sock = UdpSocket::create(s, server_node).unwrap();
            let p = Packet::from_bytes(s.extension_mut::<PacketUids>(), br#"{"cmd":1}"#);
            UdpSocket::send_to(s, sock, p, client_port).unwrap();
        })
        .unwrap();
    let server_rx = record(&mut w.sim, 0, SERVER, "Rx");
    w.sim.stop_at(Time::from_secs(6)).unwrap();
    w.sim.run().unwrap();

    let s = w.sim.get::<DroneServerApplication>(srv).unwrap();
    assert_eq!(s.malformed(), 6);
    let rx = server_rx.borrow();
    assert_eq!(rx.iter().take(6).filter(|(_, r)| r.message.is_none() && r.sn.is_none()).count(), 6);
    assert_eq!(s.clients().len(), 1, "junk senders are not clients");
    let a = w.sim.get::<DroneClientApplication>(c).unwrap();
    assert_eq!(rx[6].1.message, Some(MessageType::Hello));
    assert!(a.connected_at().is_some_and(|t| t - Time::from_secs(1) < Time::from_millis(10)));
    assert_eq!(a.malformed(), 1);
    assert_eq!(a.update_acks(), 5, "UPDATEs at 1, 2, 3, 4, 5 s all answered");
}

#[test]
fn payload_fields_are_read_as_a_json_tree_would_give_them() {
    // The last of repeated keys counts; mistyped optional fields are absent; trailing junk is
    // not JSON; arrays and scalars are JSON but not objects.
    let f =
        TelemetryFields::parse(br#"{"cmd":"x","sn":"7","cmd":"UPDATE","sn":3,"id":-1,"z":[{}]}"#).unwrap();
    assert_eq!((f.cmd.as_str(), f.sn, f.id), ("UPDATE", Some(3), None));
    assert!(matches!(TelemetryFields::parse(br#"{"cmd":"HELLO"} x"#), Err(MalformedPayload::NotJson(_))));
    for junk in [&br#"["cmd","HELLO"]"#[..], b"\"HELLO\"", b"null", b"-2.5", b"true"] {
        assert_eq!(TelemetryFields::parse(junk), Err(MalformedPayload::NotAnObject), "{junk:?}");
    }
    let f = TelemetryFields::parse(br#" {"gps":{"lat":1,"lon":2,"alt":3,"vel":[4,5,6]},"cmd":"HELLO"} "#)
        .unwrap();
    assert_eq!(
        (f.position, f.velocity),
        (Some(Vector::new(1.0, 2.0, 3.0)), Some(Vector::new(4.0, 5.0, 6.0)))
    );
}

#[test]
fn drone_payload_parser_never_panics_and_names_the_problem() {
    let cases: [(&[u8], Option<MalformedPayload>); 6] = [
        (b"{", None),
        (b"42", Some(MalformedPayload::NotAnObject)),
        (br#"{"cmd":null}"#, Some(MalformedPayload::NoCmd)),
        (br#"{"cmd":"hello"}"#, Some(MalformedPayload::UnknownCmd("hello".into()))),
        (&[0x80, 0x81], None),
        (br#"{"cmd":"UPDATE","gps":{"lat":"x","vel":[1]}}"#, None),
    ];
    for (bytes, expected) in cases {
        match (TelemetryMessage::parse(bytes), expected) {
            (Err(e), Some(x)) => assert_eq!(e, x),
            (Err(MalformedPayload::NotJson(_)), None) => {}
            (Ok(m), None) => assert_eq!((m.cmd, m.position, m.velocity), (MessageType::Update, None, None)),
            (got, x) => panic!("{bytes:?}: {got:?}, expected {x:?}"),
        }
    }
    for t in MessageType::ALL {
        assert_eq!(MessageType::from_cmd(t.as_str()), Some(t));
        let m = TelemetryMessage::parse(&server_payload(t, 7)).unwrap();
        assert_eq!((m.cmd, m.sn, m.id), (t, Some(7), None));
    }
    let p = client_payload(
        4,
        9,
        MessageType::UpdateAck,
        Vector::new(0.1, -2.5, 1e21),
        Vector::new(f64::NAN, 0.0, 0.0),
    );
    let tree = serde_json::json!({"id": 4, "sn": 9, "cmd": "UPDATE_ACK",
        "gps": {"lat": 0.1, "lon": -2.5, "alt": 1e21, "vel": [f64::NAN, 0.0, 0.0]}});
    assert_eq!(
        String::from_utf8(p.clone()).unwrap(),
        serde_json::to_string(&tree).unwrap(),
        "the reference's key order"
    );
    assert_eq!(server_payload(MessageType::HelloAck, 0), br#"{"cmd":"HELLO_ACK","sn":0}"#);
    let m = TelemetryMessage::parse(&p).unwrap();
    assert_eq!((m.id, m.sn, m.position), (Some(4), Some(9), Some(Vector::new(0.1, -2.5, 1e21))));
    assert_eq!(m.velocity, None, "a NaN is written as null, never as invalid JSON");
}

#[test]
fn drone_free_data_and_store_data_use_the_storage() {
    let mut w = world(2, false);
    // Drone 0 runs the server and stores what it receives; drone 1's client frees what it sends.
    let full = |sim: &Simulation, initial: u64| -> ObjectFactory {
        let json = serde_json::json!({"name": "ns3::StoragePeripheral", "attributes": [
            {"name": "Capacity", "value": 1_000_000}, {"name": "InitialRemainingCapacity", "value": initial}]});
        sim.registry().factory_from_json(&json, "ns3::DronePeripheral").unwrap()
    };
    let (d0, d1) = (w.drones[0], w.drones[1]);
    let r0 = full(&w.sim, 1_000_000);
    let r1 = full(&w.sim, 0);
    install_peripherals(&mut w.sim, d0, &[r0]).unwrap();
    install_peripherals(&mut w.sim, d1, &[r1]).unwrap();
    let srv = w.sim.create_by_name("ns3::DroneServerApplication", &[("StoreData", true.into())]).unwrap();
    install_application(&mut w.sim, d0, srv).unwrap();
    let dest = w.addresses[1].to_string();
    let c = client(
        &mut w,
        1,
        &[
            ("FreeData", true.into()),
            ("DestinationIpv4Address", AttrInput::Str(&dest)),
            ("StopTime", "4.5s".into()),
        ],
    );
    let tx = record(&mut w.sim, 2, CLIENT, "Tx");
    let rx = record(&mut w.sim, 1, SERVER, "Rx");
    w.sim.stop_at(Time::from_secs(6)).unwrap();
    w.sim.run().unwrap();

    let bits = |log: &Log| log.borrow().iter().map(|(_, r)| r.packet.len() as u64 * 8).sum::<u64>();
    let storage = |d: ObjectId| {
        let s = storage_of(&w.sim, d).unwrap();
        w.sim.get::<StoragePeripheral>(s).unwrap().used()
    };
    assert_eq!(tx.borrow().len(), 6, "HELLO and UPDATEs at 0..4 s (unicast HELLO)");
    assert_eq!(w.sim.get::<DroneClientApplication>(c).unwrap().updates_sent(), 5);
    assert_eq!(rx.borrow().len(), 6);
    assert_eq!(storage(d0), bits(&rx));
    assert_eq!(storage(d1), 1_000_000 - bits(&tx));
}

/// A TCP echo server on the server node and a `client_type` client of `payload`-byte PDUs on
/// the first drone, connecting to it at 1 s: (server, client).
fn tcp_echo_pair(w: &mut World, client_type: &str, payload: u32) -> (ObjectId, ObjectId) {
    let server_addr = w.addresses[0].to_string();
    let srv = w.sim.create_by_name("ns3::TcpEchoServerApplication", &[]).unwrap();
    install_application(&mut w.sim, w.server_node, srv).unwrap();
    let attrs = [
        ("Address", AttrInput::Str(&server_addr)),
        ("PayloadSize", payload.into()),
        ("StartTime", "1s".into()),
    ];
    let cli = w.sim.create_by_name(client_type, &attrs).unwrap();
    install_application(&mut w.sim, w.drones[0], cli).unwrap();
    (srv, cli)
}

#[test]
fn tcp_storage_client_offloads_and_frees_what_is_acknowledged_and_the_server_echoes() {
    let mut w = world(1, false);
    let d = w.drones[0];
    // 80 000 bits stored: 10 000 bytes, sent as PDUs of at most 1024 payload bytes.
    let json = serde_json::json!({"name": "ns3::StoragePeripheral", "attributes": [
        {"name": "Capacity", "value": 1_000_000}, {"name": "InitialRemainingCapacity", "value": 920_000}]});
    let recipe = w.sim.registry().factory_from_json(&json, "ns3::DronePeripheral").unwrap();
    install_peripherals(&mut w.sim, d, &[recipe]).unwrap();
    let (srv, cli) = tcp_echo_pair(&mut w, "ns3::TcpStorageClientApplication", 1024);
    let echoed = Rc::new(RefCell::new(0usize));
    let e2 = echoed.clone();
    w.sim
        .config()
        .connect_without_context(
            "/NodeList/0/ApplicationList/0/$ns3::TcpEchoServerApplication/Tx",
            move |_, (p, _): &(Packet, crate::network::InetSocketAddress)| *e2.borrow_mut() += p.len(),
        )
        .unwrap();
    w.sim.stop_at(Time::from_secs(5)).unwrap();
    w.sim.run().unwrap();
    assert_eq!(*echoed.borrow(), 10_000 + 10 * 12, "the server's Tx trace sees every echoed byte");
    let c = w.sim.get::<crate::applications::TcpStorageClientApplication>(cli).unwrap();
    assert_eq!(c.sent_pdus(), 10, "9 full PDUs and one of 784 bytes");
    assert_eq!(c.freed_bits(), 80_000, "everything acknowledged and freed");
    let storage = storage_of(&w.sim, d).unwrap();
    assert_eq!(w.sim.get::<StoragePeripheral>(storage).unwrap().used(), 0);
    let s = w.sim.get::<crate::applications::TcpEchoServerApplication>(srv).unwrap();
    assert_eq!(s.received_bytes(), 10_000 + 10 * 12);
}

/// The server resets the stub client's connection at 3.3 s; the client connects again 0.5 s
/// later and goes on at one PDU a second, not two (the send timer of the broken connection
/// ends with it).
#[test]
fn tcp_stub_client_reconnects_after_a_reset_without_doubling_its_rate() {
    use crate::internet::{TcpL4Protocol, TcpSocket};
    use crate::tcp::TcpState;
    let mut w = world(1, false);
    let (_, cli) = tcp_echo_pair(&mut w, "ns3::TcpStubClientApplication", 100);
    let sent = Rc::new(RefCell::new(Vec::new()));
    let s2 = sent.clone();
    let d = w.sim.get_as::<Node>(w.drones[0]).unwrap().id();
    w.sim
        .config()
        .connect_without_context(
            &format!("/NodeList/{d}/ApplicationList/0/$ns3::TcpStubClientApplication/Tx"),
            move |t, _: &Packet| s2.borrow_mut().push(t),
        )
        .unwrap();
    let server_node = w.server_node;
    w.sim
        .schedule_at(Time::from_millis(3300), move |sim| {
            let tcp = sim.find_aggregate::<TcpL4Protocol>(server_node).unwrap();
            let sockets = sim.get::<TcpL4Protocol>(tcp).unwrap().sockets().to_vec();
            for s in sockets {
                if sim.get::<TcpSocket>(s).unwrap().state() == TcpState::Established {
                    TcpSocket::abort(sim, s).unwrap();
                }
            }
        })
        .unwrap();
    w.sim.stop_at(Time::from_secs(10)).unwrap();
    w.sim.run().unwrap();
    let c = w.sim.get::<crate::applications::TcpStubClientApplication>(cli).unwrap();
    assert!(c.is_connected(), "connected again");
    let sent = sent.borrow();
    let late = sent.iter().filter(|t| **t >= Time::from_secs(5)).count();
    assert_eq!(late, 5, "one PDU a second from 5 s to 10 s: {sent:?}");
}

#[test]
fn iod_udp_echo_client_sends_seq_ts_datagrams_and_times_the_echoes() {
    let mut w = world(1, false);
    let server = w.sim.create_by_name("ns3::UdpEchoServer", &[("Port", 1337u32.into())]).unwrap();
    install_application(&mut w.sim, w.server_node, server).unwrap();
    let to = w.addresses[0].to_string();
    let c = w
        .sim
        .create_by_name(
            "ns3::UdpEchoClientApplication",
            &[
                ("RemoteAddress", AttrInput::Str(&to)),
                ("RemotePort", 1337u32.into()),
                ("Interval", "100ms".into()),
                ("PacketSize", 200u32.into()),
                ("StartTime", "1s".into()),
                ("StopTime", "2s".into()),
            ],
        )
        .unwrap();
    install_application(&mut w.sim, w.drones[0], c).unwrap();
    let sizes = Rc::new(RefCell::new(Vec::new()));
    let s2 = sizes.clone();
    w.sim
        .config()
        .connect_without_context(
            "/NodeList/1/ApplicationList/0/$ns3::UdpEchoClientApplication/Tx",
            move |_, p: &Packet| {
                let b = p.to_bytes();
                s2.borrow_mut().push((b.len(), u32::from_be_bytes(b[0..4].try_into().unwrap())));
            },
        )
        .unwrap();
    w.sim.stop_at(Time::from_secs(3)).unwrap();
    w.sim.run().unwrap();
    let a = w.sim.get::<crate::applications::UdpEchoClientApplication>(c).unwrap();
    assert_eq!(a.sent(), 10, "at 1.0, 1.1, ..., 1.9 s");
    assert_eq!(a.echoes(), 10);
    let sizes = sizes.borrow();
    assert!(sizes.iter().enumerate().all(|(i, &(len, seq))| len == 200 && seq == i as u32), "{sizes:?}");
}

/// A host behind a NAT relay and a server that has no route to the host's network: UDP echoes
/// and a TCP transfer work only through the translation.
/// A host behind a NAT relay (10.1.0.0/24 inside, 200.0.0.0/8 outside, CSMA both) and a
/// server outside that knows nothing of the inside network.
struct NatWorld {
    sim: Simulation,
    host: ObjectId,
    relay: ObjectId,
    server: ObjectId,
    a_in: Vec<Ipv4Address>,
    a_out: Vec<Ipv4Address>,
}

fn nat_world() -> NatWorld {
    use crate::internet::{add_route, ipv4_of, Route};
    use crate::network::Ipv4Mask;
    let mut sim = Simulation::new();
    let host = Node::create(&mut sim).unwrap().id();
    let relay = Node::create(&mut sim).unwrap().id();
    let server = Node::create(&mut sim).unwrap().id();
    let (inside, _) = install_csma(&mut sim, &[host, relay], &[], &[("DataRate", "100Mbps".into())]).unwrap();
    let (outside, _) =
        install_csma(&mut sim, &[server, relay], &[], &[("DataRate", "100Mbps".into())]).unwrap();
    for n in [host, relay, server] {
        install_internet_stack(&mut sim, n).unwrap();
    }
    let a_in =
        assign_addresses(&mut sim, &inside, "10.1.0.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
    let a_out =
        assign_addresses(&mut sim, &outside, "200.0.0.0".parse().unwrap(), "/8".parse().unwrap()).unwrap();
    // The host routes everything through the relay; the server knows nothing of 10.1.0.0/24.
    let ip = ipv4_of(&sim, host).unwrap();
    let route = Route {
        destination: Ipv4Address::ANY,
        mask: Ipv4Mask::default(),
        gateway: a_in[1],
        interface: 1,
        metric: 0,
    };
    add_route(&mut sim, ip, route).unwrap();
    // Relay devices: 0 inside, 1 outside (both CSMA), 2 loopback (the stack came after them).
    let nat = sim
        .create_by_name(
            "ns3::NatApplication",
            &[("InternalNetDeviceId", 0u32.into()), ("ExternalNetDeviceId", 1u32.into())],
        )
        .unwrap();
    install_application(&mut sim, relay, nat).unwrap();
    NatWorld { sim, host, relay, server, a_in, a_out }
}

/// An echo client on `w`'s host sending `size`-byte datagrams to port 9 of the server (which
/// runs the echo server), ten of them from 1 s.
fn echo_through_nat(w: &mut NatWorld, size: u32) -> ObjectId {
    let echo = w.sim.create_by_name("ns3::UdpEchoServer", &[("Port", 9u32.into())]).unwrap();
    install_application(&mut w.sim, w.server, echo).unwrap();
    let server_addr = w.a_out[0].to_string();
    let client = w
        .sim
        .create_by_name(
            "ns3::UdpEchoClientApplication",
            &[
                ("RemoteAddress", AttrInput::Str(&server_addr)),
                ("RemotePort", 9u32.into()),
                ("PacketSize", size.into()),
                ("StartTime", "1s".into()),
                ("StopTime", "1.95s".into()),
                ("Interval", "100ms".into()),
            ],
        )
        .unwrap();
    install_application(&mut w.sim, w.host, client).unwrap();
    client
}

#[test]
fn nat_relay_translates_udp_and_tcp_both_ways() {
    use crate::internet::ipv4_of;
    let mut w = nat_world();
    let client = echo_through_nat(&mut w, 100);
    let NatWorld { mut sim, host, relay, server, a_in, a_out } = w;
    let sink_at = format!("0.0.0.0:{}", 5000);
    let sink = sim
        .create_by_name(
            "ns3::PacketSink",
            &[("Local", AttrInput::Str(&sink_at)), ("Protocol", "ns3::TcpSocketFactory".into())],
        )
        .unwrap();
    install_application(&mut sim, server, sink).unwrap();
    let remote = format!("{}:5000", a_out[0]);
    let bulk = sim
        .create_by_name(
            "ns3::BulkSendApplication",
            &[
                ("Remote", AttrInput::Str(&remote)),
                ("MaxBytes", 20_000u32.into()),
                ("StartTime", "2s".into()),
            ],
        )
        .unwrap();
    install_application(&mut sim, host, bulk).unwrap();
    let translated = Rc::new(RefCell::new((0, 0)));
    for (trace, out) in [("NatTx", true), ("NatRx", false)] {
        let t = translated.clone();
        sim.config()
            .connect_without_context(
                &format!("/NodeList/1/$ns3::Ipv4L3Protocol/{trace}"),
                move |_, _: &(crate::network::headers::Ipv4Header, Packet)| {
                    let mut t = t.borrow_mut();
                    if out {
                        t.0 += 1;
                    } else {
                        t.1 += 1;
                    }
                },
            )
            .unwrap();
    }
    sim.stop_at(Time::from_secs(5)).unwrap();
    sim.run().unwrap();
    let (out, back) = *translated.borrow();
    assert!(out >= 10 && back >= 10, "{out} packets translated out, {back} back");
    let c = sim.get::<crate::applications::UdpEchoClientApplication>(client).unwrap();
    assert_eq!((c.sent(), c.echoes()), (10, 10), "every echo came back through the NAT");
    assert_eq!(
        sim.get::<crate::applications::PacketSink>(sink).unwrap().total_rx(),
        20_000,
        "the TCP transfer went through"
    );
    let relay_ip = ipv4_of(&sim, relay).unwrap();
    let table =
        sim.get::<crate::internet::Ipv4L3Protocol>(relay_ip).unwrap().nat().unwrap().mappings().to_vec();
    assert_eq!(table.len(), 2, "one mapping for the UDP client, one for the TCP connection: {table:?}");
    assert!(table.iter().all(|m| m.internal == a_in[0]));
}

/// Datagrams larger than the MTU cross the NAT both ways: the relay reassembles the fragments,
/// translates the whole datagram (its UDP checksum covers every fragment) and fragments it again.
#[test]
fn nat_relay_translates_fragmented_datagrams() {
    let mut w = nat_world();
    let client = echo_through_nat(&mut w, 4000);
    w.sim.stop_at(Time::from_secs(3)).unwrap();
    w.sim.run().unwrap();
    let c = w.sim.get::<crate::applications::UdpEchoClientApplication>(client).unwrap();
    assert_eq!((c.sent(), c.echoes()), (10, 10), "every 4000-byte echo came back through the NAT");
}

/// What a JSON tree gives for a payload: the reading `TelemetryFields::parse` must equal (it
/// reads typed fields without building the tree).
fn fields_by_tree(bytes: &[u8]) -> Result<TelemetryFields, MalformedPayload> {
    use serde_json::Value;
    let v: Value = serde_json::from_slice(bytes).map_err(|e| MalformedPayload::NotJson(e.to_string()))?;
    let o = v.as_object().ok_or(MalformedPayload::NotAnObject)?;
    let cmd = match o.get("cmd") {
        Some(Value::String(s)) => s.clone(),
        _ => return Err(MalformedPayload::NoCmd),
    };
    let gps = o.get("gps").and_then(Value::as_object);
    let coordinate = |k: &str| gps.and_then(|g| g.get(k)).and_then(Value::as_f64);
    let position = match (coordinate("lat"), coordinate("lon"), coordinate("alt")) {
        (Some(x), Some(y), Some(z)) => Some(Vector::new(x, y, z)),
        _ => None,
    };
    let velocity =
        gps.and_then(|g| g.get("vel")).and_then(Value::as_array).and_then(|a| match a.as_slice() {
            [x, y, z] => Some(Vector::new(x.as_f64()?, y.as_f64()?, z.as_f64()?)),
            _ => None,
        });
    Ok(TelemetryFields {
        cmd,
        sn: o.get("sn").and_then(Value::as_u64),
        id: o.get("id").and_then(Value::as_u64).and_then(|i| u32::try_from(i).ok()),
        position,
        velocity,
    })
}

proptest::proptest! {
    /// Payloads with fields replaced by values of other types, repeated, dropped or nested.
    #[test]
    fn payload_fields_match_a_json_tree_on_varied_payloads(
        parts in proptest::collection::vec((0usize..7, 0usize..9), 0..8),
        cut in proptest::option::of(0usize..120),
    ) {
        let keys = ["cmd", "sn", "id", "gps", "lat", "vel", "other"];
        let values = [
            "\"UPDATE\"", "3", "-1", "2.5", "[1,2,3]", "[1,\"x\",3]", "{\"lat\":1,\"lon\":2,\"alt\":3,\"vel\":[4,5,6]}",
            "{\"lat\":\"a\",\"vel\":[1,2]}", "null",
        ];
        let mut text = String::from("{\"cmd\":\"HELLO\"");
        for (k, v) in &parts {
            text.push_str(&format!(",\"{}\":{}", keys[*k], values[*v]));
        }
        text.push('}');
        let bytes = match cut {
            Some(n) if n < text.len() => &text.as_bytes()[..n],
            _ => text.as_bytes(),
        };
        let (ours, tree) = (TelemetryFields::parse(bytes), fields_by_tree(bytes));
        match (&ours, &tree) {
            // The error texts are serde_json's: only the kind must agree.
            (Err(MalformedPayload::NotJson(_)), Err(MalformedPayload::NotJson(_))) => {}
            _ => proptest::prop_assert_eq!(ours, tree, "{}", text),
        }
    }
}
