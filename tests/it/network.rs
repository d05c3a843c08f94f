//! Nodes exchanging UDP over CSMA and point-to-point with the trace helpers on: the PCAP files
//! decode in a real dissector (`tshark`, skipped with a notice when it is not installed) with
//! good checksums, the expected addresses, ports and ARP exchange; the ASCII traces are ns-3's
//! lines for ns-3's first tutorial exchange; global routing carries UDP across routers.

use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_helpers::{
    close_traces, enable_ascii, enable_ascii_all, enable_pcap, enable_pcap_all, enable_pcap_promiscuous,
    populate_routing_tables,
};
use iodsim_models::internet::{assign_addresses, install_internet_stack, Datagram, UdpSocket};
use iodsim_models::link::{install_csma, install_point_to_point};
use iodsim_models::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};
use iodsim_models::Node;
use iodsim_tests::ScratchDir;
use std::path::Path;

fn out_dir(name: &str) -> ScratchDir {
    ScratchDir::new(&format!("network-{name}"))
}

/// Per frame, the requested fields (first occurrence), checksums verified by tshark.
fn tshark_fields(file: &Path, fields: &[&str]) -> Vec<Vec<String>> {
    crate::tshark::fields(file, &["ip.check_checksum:TRUE", "udp.check_checksum:TRUE"], fields)
}

/// tshark 4 prints checksum status 1 for Good (older versions print the name).
fn good(status: &str) -> bool {
    status == "1" || status.eq_ignore_ascii_case("good")
}

/// Echoes every datagram back to its sender (ns-3's `UdpEchoServer` behaviour).
fn echo(sim: &mut Simulation, sock: ObjectId, d: Datagram) {
    UdpSocket::send_to(sim, sock, d.packet, d.from).unwrap();
}

/// An echo server on `node`, port 9.
fn echo_server(sim: &mut Simulation, node: ObjectId) {
    let server = UdpSocket::create(sim, node).unwrap();
    UdpSocket::bind(sim, server, InetSocketAddress::new(Ipv4Address::ANY, 9)).unwrap();
    UdpSocket::set_recv_callback(sim, server, server, echo).unwrap();
}

/// A client on `node` sending a `size`-byte datagram to `server_ip:9` at each of `times`.
fn client(
    sim: &mut Simulation,
    node: ObjectId,
    server_ip: Ipv4Address,
    size: usize,
    times: &[Time],
) -> ObjectId {
    let client = UdpSocket::create(sim, node).unwrap();
    UdpSocket::bind(sim, client, InetSocketAddress::new(Ipv4Address::ANY, 0)).unwrap();
    let to = InetSocketAddress::new(server_ip, 9);
    for &t in times {
        sim.schedule(t, move |s| {
            let p = Packet::zeros(s.extension_mut::<PacketUids>(), size);
            UdpSocket::send_to(s, client, p, to).unwrap();
        })
        .unwrap();
    }
    client
}

/// An echo server on `server_node` and a client on `client_node` (see [`client`]).
fn echo_pair(
    sim: &mut Simulation,
    client_node: ObjectId,
    server_node: ObjectId,
    server_ip: Ipv4Address,
    size: usize,
    times: &[Time],
) -> ObjectId {
    echo_server(sim, server_node);
    client(sim, client_node, server_ip, size, times)
}

#[test]
fn udp_over_csma_decodes_in_tshark_with_arp_and_good_checksums() {
    let dir = out_dir("csma");
    let mut sim = Simulation::new();
    let nodes: Vec<_> = (0..3).map(|_| Node::create(&mut sim).unwrap().id()).collect();
    let (devs, _) =
        install_csma(&mut sim, &nodes, &[], &[("DataRate", "100Mbps".into()), ("Delay", "6560ns".into())])
            .unwrap();
    for &n in &nodes {
        install_internet_stack(&mut sim, n).unwrap();
    }
    let ips = assign_addresses(&mut sim, &devs, "10.1.2.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
    let files = enable_pcap_all(&mut sim, dir.join("csma")).unwrap();
    let promisc = enable_pcap_promiscuous(&mut sim, devs[2], dir.join("promisc")).unwrap();
    let client =
        echo_pair(&mut sim, nodes[0], nodes[1], ips[1], 1001, &[Time::from_secs(1), Time::from_secs(2)]);
    sim.run().unwrap();
    let echoed = std::iter::from_fn(|| UdpSocket::recv(&mut sim, client).unwrap()).count();
    assert_eq!(echoed, 2);
    close_traces(&mut sim).unwrap();
    if !crate::tshark::available("the dissector check") {
        return;
    }
    let fields = [
        "frame.protocols",
        "arp.opcode",
        "arp.src.proto_ipv4",
        "arp.dst.proto_ipv4",
        "ip.src",
        "ip.dst",
        "udp.srcport",
        "udp.dstport",
        "udp.length",
        "ip.checksum.status",
        "udp.checksum.status",
    ];
    let frames = tshark_fields(&files[0], &fields);
    // ARP request and reply, two datagrams out and their echoes.
    assert_eq!(frames.len(), 6, "{frames:?}");
    let (req, rep) = (&frames[0], &frames[1]);
    assert_eq!(req[0], "eth:ethertype:arp");
    assert_eq!(req[1..4], ["1", "10.1.2.1", "10.1.2.2"]);
    assert_eq!(rep[1..4], ["2", "10.1.2.2", "10.1.2.1"]);
    let a = ["10.1.2.1", "49153"];
    let b = ["10.1.2.2", "9"];
    for (k, f) in frames[2..].iter().enumerate() {
        assert_eq!(f[0], "eth:ethertype:ip:udp:data", "{f:?}");
        let (src, dst) = if k % 2 == 0 { (a, b) } else { (b, a) };
        assert_eq!([&f[4], &f[5], &f[6], &f[7], &f[8]], [src[0], dst[0], src[1], dst[1], "1009"], "{f:?}");
        assert!(good(&f[9]) && good(&f[10]), "IPv4 and UDP checksums: {f:?}");
    }
    // The server's capture holds the same six frames; the bystander's own capture only the
    // broadcast request, its promiscuous capture all six.
    let server = tshark_fields(&files[1], &["frame.protocols", "ip.checksum.status", "udp.checksum.status"]);
    assert_eq!(server.len(), 6);
    assert!(
        server[..2].iter().all(|f| f[0] == "eth:ethertype:arp")
            && server[2..].iter().all(|f| f[0] == "eth:ethertype:ip:udp:data" && good(&f[1]) && good(&f[2])),
        "received frames keep their Ethernet header: {server:?}"
    );
    let bystander = tshark_fields(&files[2], &["arp.opcode"]);
    assert_eq!(bystander, [["1"]]);
    let all = tshark_fields(&promisc, &["frame.protocols", "udp.checksum.status"]);
    assert_eq!(all.len(), 6);
    assert!(all[2..].iter().all(|f| f[0] == "eth:ethertype:ip:udp:data" && good(&f[1])), "{all:?}");
}

#[test]
fn udp_over_point_to_point_decodes_as_ppp_with_good_checksums() {
    let dir = out_dir("p2p");
    let mut sim = Simulation::new();
    let [a, b] = [(); 2].map(|_| Node::create(&mut sim).unwrap().id());
    let (da, db, _) =
        install_point_to_point(&mut sim, a, b, &[("DataRate", "5Mbps".into())], &[("Delay", "2ms".into())])
            .unwrap();
    for n in [a, b] {
        install_internet_stack(&mut sim, n).unwrap();
    }
    let ips =
        assign_addresses(&mut sim, &[da, db], "10.1.1.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
    let pa = enable_pcap(&mut sim, da, dir.join("p2p")).unwrap();
    let pb = enable_pcap(&mut sim, db, dir.join("p2p")).unwrap();
    assert!(pa.ends_with("p2p-0-0.pcap") && pb.ends_with("p2p-1-0.pcap"));
    echo_pair(&mut sim, a, b, ips[1], 1024, &[Time::from_secs(2)]);
    sim.run().unwrap();
    sim.destroy(); // completes the files through the destroy event
    if !crate::tshark::available("the dissector check") {
        return;
    }
    let fields = [
        "frame.protocols",
        "frame.time_epoch",
        "ip.src",
        "ip.dst",
        "udp.srcport",
        "udp.dstport",
        "ip.len",
        "ip.checksum.status",
        "udp.checksum.status",
    ];
    for file in [&pa, &pb] {
        let frames = tshark_fields(file, &fields);
        assert_eq!(frames.len(), 2, "request and echo: {frames:?}");
        for f in &frames {
            assert_eq!(f[0], "ppp:ip:udp:data", "{f:?}");
            assert_eq!(f[6], "1052");
            assert!(good(&f[7]) && good(&f[8]), "checksums: {f:?}");
        }
        // Both ends record the request first, then the echo.
        assert_eq!(frames[0][2..6], ["10.1.1.1", "10.1.1.2", "49153", "9"], "{frames:?}");
        assert_eq!(frames[1][2..6], ["10.1.1.2", "10.1.1.1", "9", "49153"], "{frames:?}");
    }
    // Timestamps are simulated time: the request leaves node 0 at 2 s, arrives 3.6864 ms later.
    let times = |f: &Path| tshark_fields(f, &["frame.time_epoch"]).concat();
    assert_eq!(times(&pa), ["2.000000000", "2.007372800"]);
    assert_eq!(times(&pb), ["2.003686400", "2.003686400"]);
}

#[test]
fn ascii_trace_of_the_first_tutorial_exchange_is_ns3s() {
    // ns-3's examples/tutorial/first.cc: two nodes, 5 Mbps, 2 ms, echo of 1024 bytes at 2 s.
    let dir = out_dir("ascii-first");
    let mut sim = Simulation::new();
    let [a, b] = [(); 2].map(|_| Node::create(&mut sim).unwrap().id());
    let (da, db, _) =
        install_point_to_point(&mut sim, a, b, &[("DataRate", "5Mbps".into())], &[("Delay", "2ms".into())])
            .unwrap();
    for n in [a, b] {
        install_internet_stack(&mut sim, n).unwrap();
    }
    let ips =
        assign_addresses(&mut sim, &[da, db], "10.1.1.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
    let files = enable_ascii_all(&mut sim, dir.join("myfirst")).unwrap();
    echo_pair(&mut sim, a, b, ips[1], 1024, &[Time::from_secs(2)]);
    sim.run().unwrap();
    sim.destroy();
    let ppp = "ns3::PppHeader (Point-to-Point Protocol: IP (0x0021))";
    let ip = |src: &str, dst: &str| {
        format!(
            "ns3::Ipv4Header (tos 0x0 DSCP Default ECN Not-ECT ttl 64 id 0 protocol 17 offset (bytes) 0 \
             flags [none] length: 1052 {src} > {dst})"
        )
    };
    let there =
        format!("{} ns3::UdpHeader (length: 1032 49153 > 9) Payload (size=1024)", ip("10.1.1.1", "10.1.1.2"));
    let back =
        format!("{} ns3::UdpHeader (length: 1032 9 > 49153) Payload (size=1024)", ip("10.1.1.2", "10.1.1.1"));
    let dev = |n: u32| format!("/NodeList/{n}/DeviceList/0/$ns3::PointToPointNetDevice");
    let expected_0 = [
        format!("+ 2 {}/TxQueue/Enqueue {ppp} {there}", dev(0)),
        format!("- 2 {}/TxQueue/Dequeue {ppp} {there}", dev(0)),
        format!("r 2.00737 {}/MacRx {back}", dev(0)),
    ];
    let expected_1 = [
        format!("r 2.00369 {}/MacRx {there}", dev(1)),
        format!("+ 2.00369 {}/TxQueue/Enqueue {ppp} {back}", dev(1)),
        format!("- 2.00369 {}/TxQueue/Dequeue {ppp} {back}", dev(1)),
    ];
    for (file, expected) in [(&files[0], &expected_0), (&files[1], &expected_1)] {
        let text = std::fs::read_to_string(file).unwrap();
        let lines: Vec<String> = text.lines().map(str::to_owned).collect();
        assert_eq!(lines, expected.as_slice(), "{}", file.display());
    }
}

#[test]
fn ascii_trace_on_a_bus_shows_whole_frames_received() {
    let dir = out_dir("ascii-csma");
    let mut sim = Simulation::new();
    let nodes: Vec<_> = (0..3).map(|_| Node::create(&mut sim).unwrap().id()).collect();
    let (devs, _) =
        install_csma(&mut sim, &nodes, &[], &[("DataRate", "100Mbps".into()), ("Delay", "6560ns".into())])
            .unwrap();
    for &n in &nodes {
        install_internet_stack(&mut sim, n).unwrap();
    }
    let ips = assign_addresses(&mut sim, &devs, "10.1.2.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
    let t2 = enable_ascii(&mut sim, devs[2], dir.join("bus")).unwrap();
    let t0 = enable_ascii(&mut sim, devs[0], dir.join("bus")).unwrap();
    echo_pair(&mut sim, nodes[0], nodes[1], ips[1], 100, &[Time::from_secs(1)]);
    sim.run().unwrap();
    sim.destroy();
    let mac = |k: u8| format!("00:00:00:00:00:{k:02x}");
    let request = format!(
        "ns3::EthernetHeader ( length/type=0x806, source={}, destination=ff:ff:ff:ff:ff:ff) ns3::ArpHeader \
         (request source mac: 00-06-{} source ipv4: 10.1.2.1 dest ipv4: 10.1.2.2) Payload (size=18) \
         ns3::EthernetTrailer (fcs=0)",
        mac(1),
        mac(1)
    );
    // The bystander received only the broadcast request: 64 bytes at 100 Mbps (5.12 us) plus
    // 6.56 us of propagation after 1 s.
    let bystander = std::fs::read_to_string(&t2).unwrap();
    assert_eq!(
        bystander.lines().collect::<Vec<_>>(),
        [format!("r 1.00001 /NodeList/2/DeviceList/0/$ns3::CsmaNetDevice/MacRx {request}")]
    );
    let sender = std::fs::read_to_string(&t0).unwrap();
    let kinds: Vec<(&str, &str)> = sender
        .lines()
        .map(|l| {
            let mut w = l.split(' ');
            let ev = w.next().unwrap();
            let ctx = w.nth(1).unwrap().rsplit_once("CsmaNetDevice/").unwrap().1;
            (ev, ctx)
        })
        .collect();
    // ARP request out, reply in, the datagram out, its echo in.
    let q = [("+", "TxQueue/Enqueue"), ("-", "TxQueue/Dequeue")];
    assert_eq!(kinds, [q[0], q[1], ("r", "MacRx"), q[0], q[1], ("r", "MacRx")], "{sender}");
    assert!(sender.lines().next().unwrap().ends_with(&request), "{sender}");
    let echo_in = sender.lines().last().unwrap();
    assert!(
        echo_in.contains(&format!("source={}, destination={})", mac(2), mac(1)))
            && echo_in
                .contains("ns3::UdpHeader (length: 108 9 > 49153) Payload (size=100) ns3::EthernetTrailer"),
        "{echo_in}"
    );
}

#[test]
fn global_routes_carry_udp_across_mixed_links_and_captures_show_ttl() {
    // h0 --p2p-- r1 ==bus== r2 --p2p-- h3 (bus also holds a bystander, node 4).
    let dir = out_dir("routing");
    let mut sim = Simulation::new();
    let n: Vec<_> = (0..5).map(|_| Node::create(&mut sim).unwrap().id()).collect();
    let (d01, d10, _) =
        install_point_to_point(&mut sim, n[0], n[1], &[("DataRate", "10Mbps".into())], &[]).unwrap();
    let (bus, _) =
        install_csma(&mut sim, &[n[1], n[2], n[4]], &[], &[("DataRate", "100Mbps".into())]).unwrap();
    let (d23, d32, _) =
        install_point_to_point(&mut sim, n[2], n[3], &[("DataRate", "10Mbps".into())], &[]).unwrap();
    for &x in &n {
        install_internet_stack(&mut sim, x).unwrap();
    }
    let mask = "/24".parse().unwrap();
    assign_addresses(&mut sim, &[d01, d10], "10.0.1.0".parse().unwrap(), mask).unwrap();
    assign_addresses(&mut sim, &bus, "10.0.2.0".parse().unwrap(), mask).unwrap();
    let right = assign_addresses(&mut sim, &[d23, d32], "10.0.3.0".parse().unwrap(), mask).unwrap();
    assert!(populate_routing_tables(&mut sim).unwrap() > 0);
    let last = enable_pcap(&mut sim, d32, dir.join("route")).unwrap();
    let client = echo_pair(&mut sim, n[0], n[3], right[1], 200, &[Time::from_secs(1)]);
    sim.run().unwrap();
    assert!(UdpSocket::recv(&mut sim, client).unwrap().is_some(), "the echo came back across three links");
    sim.destroy();
    if !crate::tshark::available("the dissector check") {
        return;
    }
    let frames =
        tshark_fields(&last, &["ip.src", "ip.dst", "ip.ttl", "ip.checksum.status", "udp.checksum.status"]);
    assert_eq!(frames.len(), 2);
    assert_eq!(frames[0][..3], ["10.0.1.1", "10.0.3.2", "62"], "two routers on the way: {frames:?}");
    assert!(frames.iter().all(|f| good(&f[3]) && good(&f[4])), "{frames:?}");
}

/// The CSMA echo exchange with every trace on, written under `dir`; returns the files' bytes.
fn traced_bus_run(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut sim = Simulation::with_seed(7, 3);
    let nodes: Vec<_> = (0..4).map(|_| Node::create(&mut sim).unwrap().id()).collect();
    let (devs, _) = install_csma(&mut sim, &nodes, &[], &[("DataRate", "10Mbps".into())]).unwrap();
    for &n in &nodes {
        install_internet_stack(&mut sim, n).unwrap();
    }
    let ips = assign_addresses(&mut sim, &devs, "10.3.0.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
    let mut files = enable_pcap_all(&mut sim, dir.join("det")).unwrap();
    files.extend(enable_ascii_all(&mut sim, dir.join("det")).unwrap());
    // Three clients at the same instant: contention and backoff on the bus.
    let times: Vec<Time> = (0..20).map(|k| Time::from_millis(100 + 5 * k)).collect();
    echo_server(&mut sim, nodes[0]);
    for &c in &nodes[1..] {
        client(&mut sim, c, ips[0], 700, &times);
    }
    sim.run().unwrap();
    sim.destroy();
    files
        .iter()
        .map(|f| (f.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(f).unwrap()))
        .collect()
}

#[test]
fn trace_files_are_the_same_bytes_on_every_run() {
    let (d1, d2) = (out_dir("det-1"), out_dir("det-2"));
    let first = traced_bus_run(&d1);
    let second = std::thread::spawn({
        let d2 = d2.to_path_buf();
        move || traced_bus_run(&d2)
    })
    .join()
    .unwrap();
    assert_eq!(first.len(), 8);
    assert!(first.iter().all(|(_, bytes)| bytes.len() > 24), "every file has records");
    for ((name, a), (other, b)) in first.iter().zip(&second) {
        assert_eq!(name, other);
        assert!(a == b, "{name} differs between runs");
    }
}

/// A user's UDP datagram tunnelled as the EPC sends it over S1-U (IPv4, UDP port 2152, GTP-U
/// G-PDU with its TEID, the user's IPv4 packet inside) in a PPP capture, as a point-to-point
/// S1-U device writes it: tshark decodes the GTP header and the inner packet, checksums good.
#[test]
fn gtpu_tunnel_decodes_in_tshark() {
    use iodsim_models::network::headers::{
        ip_protocol, GtpuHeader, Ipv4Header, PppHeader, UdpHeader, GTPU_PORT,
    };
    use iodsim_models::network::{LinkType, PcapWriter};
    if !crate::tshark::available("the GTP-U check") {
        return;
    }
    let mut uids = PacketUids::default();
    let udp_ip = |p: &mut Packet, src: Ipv4Address, dst: Ipv4Address, ports: (u16, u16), id: u16| {
        let len = p.len() + UdpHeader::SIZE;
        let mut udp =
            UdpHeader { source_port: ports.0, destination_port: ports.1, length: len as u16, checksum: 0 };
        udp.compute_checksum(src, dst, p);
        p.push_header(&udp);
        let mut ip = Ipv4Header::default();
        (ip.payload_size, ip.protocol, ip.source, ip.destination, ip.identification) =
            (len as u16, ip_protocol::UDP, src, dst, id);
        p.push_header(&ip);
    };
    let (ue, remote) = (Ipv4Address::new(7, 0, 0, 2), Ipv4Address::new(1, 0, 0, 2));
    let (enb, sgw) = (Ipv4Address::new(10, 0, 0, 6), Ipv4Address::new(10, 0, 0, 5));
    let mut p = Packet::zeros(&mut uids, 100);
    udp_ip(&mut p, ue, remote, (49153, 9), 1);
    let inner = p.len();
    p.push_header(&GtpuHeader::g_pdu(3, inner));
    udp_ip(&mut p, enb, sgw, (GTPU_PORT, GTPU_PORT), 7);
    p.push_header(&PppHeader { protocol: iodsim_models::network::headers::ppp_protocol::IPV4 });
    let dir = out_dir("gtpu");
    let file = dir.join("s1u.pcap");
    let mut w = PcapWriter::create(&file, LinkType::Ppp).unwrap();
    w.write_packet(Time::from_millis(5), &p).unwrap();
    w.close().unwrap();
    let out = std::process::Command::new("tshark")
        .arg("-r")
        .arg(&file)
        .args([
            "-n",
            "-o",
            "udp.check_checksum:TRUE",
            "-T",
            "fields",
            "-E",
            "separator=|",
            "-E",
            "occurrence=a",
        ])
        .args([
            "-e",
            "gtp.teid",
            "-e",
            "gtp.message",
            "-e",
            "ip.src",
            "-e",
            "ip.dst",
            "-e",
            "udp.dstport",
            "-e",
            "udp.checksum.status",
        ])
        .output()
        .expect("tshark runs");
    let line = String::from_utf8(out.stdout).unwrap();
    let f: Vec<&str> = line.trim().split('|').collect();
    assert_eq!(f[0], "0x00000003", "TEID: {line}");
    assert_eq!(f[1], "0xff", "G-PDU: {line}");
    assert_eq!(f[2], "10.0.0.6,7.0.0.2", "outer and inner sources: {line}");
    assert_eq!(f[3], "10.0.0.5,1.0.0.2", "outer and inner destinations: {line}");
    assert_eq!(f[4], "2152,9", "{line}");
    assert!(f[5].split(',').all(good), "checksums: {line}");
}

/// `ns3::VirtualNetDevice` as the EPC's TUN: a node with 7.0.0.1/8 on one sends a datagram to
/// 7.0.0.2, which leaves through the device's send handler as an IPv4 packet (no ARP, the MTU
/// enforced); a packet the handler injects comes up the stack to a bound socket. Its traces fire.
#[test]
fn virtual_device_hands_ip_packets_to_its_handler() {
    use iodsim_models::link::virtual_device::{receive, set_send_handler, VirtualNetDevice};
    use iodsim_models::link::{add_device, NetDevice};
    use iodsim_models::network::headers::{Ipv4Header, UdpHeader};
    /// What the handler and the socket saw, kept in the simulation.
    #[derive(Default)]
    struct Seen(Vec<(Ipv4Address, u16, usize)>);
    fn tunnel(sim: &mut Simulation, _: ObjectId, mut p: Packet, protocol: u16) -> bool {
        let ip = p.pop_header::<Ipv4Header>().unwrap();
        let udp = p.peek_header::<UdpHeader>().unwrap();
        assert_eq!(protocol, 0x0800);
        sim.extension_mut::<Seen>().0.push((ip.destination, udp.destination_port, p.len()));
        true
    }
    fn got(sim: &mut Simulation, _: ObjectId, d: Datagram) {
        let now = sim.now();
        sim.extension_mut::<Seen>().0.push((d.from.ip, d.to.port, d.packet.len()));
        assert_eq!(now, Time::from_millis(2));
    }
    let mut sim = Simulation::with_seed(1, 1);
    let node = Node::create(&mut sim).unwrap().id();
    install_internet_stack(&mut sim, node).unwrap();
    let tun = sim.create::<VirtualNetDevice>().unwrap().id();
    add_device(&mut sim, node, tun).unwrap();
    assign_addresses(&mut sim, &[tun], Ipv4Address::new(7, 0, 0, 0), "/8".parse().unwrap()).unwrap();
    set_send_handler(&mut sim, tun, tun, tunnel).unwrap();
    let sock = UdpSocket::create(&mut sim, node).unwrap();
    UdpSocket::bind(&mut sim, sock, InetSocketAddress::new(Ipv4Address::ANY, 9)).unwrap();
    UdpSocket::set_recv_callback(&mut sim, sock, sock, got).unwrap();
    let mut uids = PacketUids::default();
    let out = Packet::zeros(&mut uids, 100);
    let to = InetSocketAddress::new(Ipv4Address::new(7, 0, 0, 2), 1234);
    UdpSocket::send_to(&mut sim, sock, out, to).unwrap();
    // The reply, as a PGW would inject it from its S5 tunnel at 2 ms.
    let mut reply = Packet::zeros(&mut uids, 60);
    let mut udp = UdpHeader { source_port: 1234, destination_port: 9, length: 68, checksum: 0 };
    let (src, dst) = (Ipv4Address::new(7, 0, 0, 2), Ipv4Address::new(7, 0, 0, 1));
    udp.compute_checksum(src, dst, &reply);
    reply.push_header(&udp);
    let mut ip = Ipv4Header::default();
    (ip.payload_size, ip.protocol, ip.source, ip.destination) = (68, 17, src, dst);
    reply.push_header(&ip);
    sim.schedule(Time::from_millis(2), move |s| receive(s, tun, reply, 0x0800)).unwrap();
    let big = Packet::zeros(&mut uids, 2000);
    let dropped = sim.with_as::<dyn NetDevice, _>(tun, |d, s| {
        d.send(tun, s, big, iodsim_models::network::Mac48Address::BROADCAST, 0x0800)
    });
    assert_eq!(dropped, Ok(false), "above the 1500-byte MTU");
    sim.run().unwrap();
    let seen = std::mem::take(&mut sim.extension_mut::<Seen>().0);
    assert_eq!(seen, vec![(Ipv4Address::new(7, 0, 0, 2), 1234, 108), (src, 9, 60)]);
}
