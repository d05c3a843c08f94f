//! TCP through the public API: bulk send into a TCP sink as applications, config paths, a PCAP
//! of the transfer written by `enable_pcap` and decoded by tshark.

use iodsim_core::{AttrValue, ObjectId, Simulation};
use iodsim_helpers::{close_traces, enable_pcap};
use iodsim_models::applications::{install_application, BulkSendApplication, PacketSink};
use iodsim_models::internet::{assign_addresses, install_internet_stack, TcpSocket};
use iodsim_models::link::install_point_to_point;
use iodsim_models::network::{InetSocketAddress, Ipv4Address};
use iodsim_models::Node;
use std::cell::RefCell;
use std::path::Path;
use std::rc::Rc;

struct World {
    sim: Simulation,
    nodes: [ObjectId; 2],
    addrs: [Ipv4Address; 2],
    devs: [ObjectId; 2],
}

fn world(rate: &str, delay: &str) -> World {
    let mut sim = Simulation::new();
    let nodes = [Node::create(&mut sim).unwrap().id(), Node::create(&mut sim).unwrap().id()];
    let (a, b, _) = install_point_to_point(
        &mut sim,
        nodes[0],
        nodes[1],
        &[("DataRate", rate.into())],
        &[("Delay", delay.into())],
    )
    .unwrap();
    for n in nodes {
        install_internet_stack(&mut sim, n).unwrap();
    }
    let addrs =
        assign_addresses(&mut sim, &[a, b], "10.1.1.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
    World { sim, nodes, addrs: [addrs[0], addrs[1]], devs: [a, b] }
}

/// A `PacketSink` on node 1 port 9 and a `BulkSendApplication` on node 0 sending `max` bytes.
fn bulk(w: &mut World, max: u64) -> (ObjectId, ObjectId) {
    let sim = &mut w.sim;
    let sink = sim
        .create_by_name(
            "ns3::PacketSink",
            &[("Local", "0.0.0.0:9".into()), ("Protocol", "ns3::TcpSocketFactory".into())],
        )
        .unwrap();
    install_application(sim, w.nodes[1], sink).unwrap();
    let remote = InetSocketAddress::new(w.addrs[1], 9).to_string();
    let app = sim
        .create_by_name(
            "ns3::BulkSendApplication",
            &[
                ("Remote", remote.as_str().into()),
                ("MaxBytes", AttrValue::Uint(max).into()),
                ("StartTime", "1s".into()),
            ],
        )
        .unwrap();
    install_application(sim, w.nodes[0], app).unwrap();
    (sink, app)
}

#[test]
fn bulk_send_into_a_tcp_sink_over_a_lossy_link() {
    let mut w = world("5Mbps", "2ms");
    let em = w
        .sim
        .create_by_name(
            "ns3::RateErrorModel",
            &[("ErrorRate", 0.01.into()), ("ErrorUnit", "ERROR_UNIT_PACKET".into())],
        )
        .unwrap();
    w.sim.set_attribute(w.devs[1], "ReceiveErrorModel", AttrValue::Pointer(Some(em))).unwrap();
    let (sink, app) = bulk(&mut w, 2_000_000);
    let rx = Rc::new(RefCell::new(0u64));
    let r = rx.clone();
    w.sim
        .config()
        .connect_without_context(
            "/NodeList/1/ApplicationList/0/$ns3::PacketSink/Rx",
            move |_, (p, _): &(iodsim_models::network::Packet, InetSocketAddress)| {
                *r.borrow_mut() += p.len() as u64
            },
        )
        .unwrap();
    w.sim.run().unwrap();
    assert_eq!(w.sim.get::<BulkSendApplication>(app).unwrap().total_tx(), 2_000_000);
    let s = w.sim.get::<PacketSink>(sink).unwrap();
    assert_eq!(s.total_rx(), 2_000_000);
    assert_eq!(*rx.borrow(), 2_000_000);
    assert_eq!(s.accepted_sockets().len(), 1);
    let accepted = s.accepted_sockets()[0];
    // SocketList by path: node 0 has the bulk sender's socket, node 1 the listener and the
    // accepted one; all connections closed normally.
    let m = w.sim.config().lookup_matches("/NodeList/*/$ns3::TcpL4Protocol/SocketList/*").unwrap();
    assert_eq!(m.len(), 3);
    for sock in [w.sim.get::<BulkSendApplication>(app).unwrap().socket().unwrap(), accepted] {
        let c = w.sim.get::<TcpSocket>(sock).unwrap().connection().unwrap();
        assert_eq!(c.state(), iodsim_models::tcp::TcpState::Closed);
    }
}

#[test]
fn set_default_segment_size_as_staticns3config_does() {
    let mut w = world("10Mbps", "1ms");
    w.sim.config().set_default("ns3::TcpSocket::SegmentSize", 1380u32).unwrap();
    w.sim.config().set_default("ns3::TcpSocket::DelAckCount", 1u32).unwrap();
    let (sink, app) = bulk(&mut w, 100_000);
    w.sim.run().unwrap();
    assert_eq!(w.sim.get::<PacketSink>(sink).unwrap().total_rx(), 100_000);
    let sock = w.sim.get::<BulkSendApplication>(app).unwrap().socket().unwrap();
    let s = w.sim.get::<TcpSocket>(sock).unwrap();
    assert_eq!((s.config().segment_size, s.config().del_ack_count), (1380, 1));
    assert_eq!(s.connection().unwrap().mss(), 1380);
    assert_eq!(
        w.sim.config().get("/NodeList/0/$ns3::TcpL4Protocol/SocketList/0/SegmentSize").unwrap()[0].1,
        AttrValue::Uint(1380)
    );
}

fn tshark_fields(file: &Path, fields: &[&str]) -> Vec<Vec<String>> {
    crate::tshark::fields(
        file,
        &["ip.check_checksum:TRUE", "tcp.check_checksum:TRUE", "tcp.relative_sequence_numbers:FALSE"],
        fields,
    )
}

#[test]
fn pcap_of_a_bulk_transfer_decodes_with_good_tcp_checksums() {
    let dir = iodsim_tests::ScratchDir::new("tcp");
    let mut w = world("10Mbps", "2ms");
    let file = enable_pcap(&mut w.sim, w.devs[0], dir.join("bulk")).unwrap();
    bulk(&mut w, 50_000);
    w.sim.run().unwrap();
    close_traces(&mut w.sim).unwrap();
    assert!(file.ends_with("bulk-0-0.pcap"), "{file:?}");
    if !crate::tshark::available("the TCP capture check") {
        return;
    }
    let rows = tshark_fields(
        &file,
        &[
            "ip.src",
            "ip.checksum.status",
            "tcp.srcport",
            "tcp.dstport",
            "tcp.checksum.status",
            "tcp.flags.syn",
            "tcp.len",
            "tcp.options.mss_val",
            "tcp.options.wscale.shift",
            "tcp.options.sack_perm",
            "tcp.seq",
        ],
    );
    let good = |s: &str| s == "1" || s.eq_ignore_ascii_case("good");
    assert!(rows.len() > 60, "{} frames", rows.len());
    for r in &rows {
        assert!(good(&r[1]) && good(&r[4]), "checksums in {r:?}");
    }
    let client = w.addrs[0].to_string();
    // The SYN: ephemeral port to 9, MSS 536, window scale 2, SACK permitted, ISS 0.
    let syn = &rows[0];
    assert_eq!((syn[0].as_str(), syn[2].as_str(), syn[3].as_str()), (client.as_str(), "49153", "9"));
    assert!(syn[5] == "1" || syn[5].eq_ignore_ascii_case("true"), "{syn:?}");
    assert_eq!((syn[7].as_str(), syn[8].as_str(), syn[10].as_str()), ("536", "2", "0"));
    assert!(!syn[9].is_empty(), "SACK permitted: {syn:?}");
    let payload: u64 = rows.iter().filter(|r| r[0] == client).map(|r| r[6].parse::<u64>().unwrap_or(0)).sum();
    assert_eq!(payload, 50_000);
}
