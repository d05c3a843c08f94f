//! IPv4 over an infrastructure Wi-Fi BSS: stations associate, ARP and UDP cross the AP, and the
//! radiotap captures decode in tshark (beacons, association, QoS data, ACKs, good FCS and UDP
//! checksums, the signal of received frames).

use iodsim_core::attribute::{AttrValue, Vector};
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_helpers::{close_traces, enable_pcap};
use iodsim_models::internet::{assign_addresses, install_internet_stack, Datagram, UdpSocket};
use iodsim_models::mobility::MobilityModel;
use iodsim_models::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};
use iodsim_models::wifi::{install_wifi, WifiConfig, WifiPhyStandard, YansWifiChannel};
use iodsim_models::Node;
use std::collections::BTreeSet;

fn node_at(sim: &mut Simulation, x: f64) -> ObjectId {
    let n = Node::create(sim).unwrap().id();
    let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
    let now = sim.now();
    sim.get_as_mut::<dyn MobilityModel>(m).unwrap().set_position(now, Vector::new(x, 0.0, 0.0));
    sim.aggregate(n, m).unwrap();
    n
}

fn echo(sim: &mut Simulation, sock: ObjectId, d: Datagram) {
    UdpSocket::send_to(sim, sock, d.packet, d.from).unwrap();
}

#[test]
fn udp_echo_across_an_ap_decodes_as_radiotap_80211() {
    let dir = iodsim_tests::ScratchDir::new("wifi");
    let mut sim = Simulation::new();
    let ap = node_at(&mut sim, 0.0);
    let stas = [node_at(&mut sim, 20.0), node_at(&mut sim, -30.0)];
    let channel = YansWifiChannel::create_default(&mut sim).unwrap();
    let standard: WifiPhyStandard = "802.11n-2.4GHz".parse().unwrap();
    let ssid = AttrValue::String("iod".into());
    let mut devs = install_wifi(
        &mut sim,
        &[ap],
        channel,
        &WifiConfig::new(standard, "ns3::ApWifiMac").mac_attr("Ssid", ssid.clone()),
    )
    .unwrap();
    devs.extend(
        install_wifi(
            &mut sim,
            &stas,
            channel,
            &WifiConfig::new(standard, "ns3::StaWifiMac").mac_attr("Ssid", ssid),
        )
        .unwrap(),
    );
    for &n in [ap].iter().chain(&stas) {
        install_internet_stack(&mut sim, n).unwrap();
    }
    let ips =
        assign_addresses(&mut sim, &devs, "10.42.0.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
    let ap_pcap = enable_pcap(&mut sim, devs[0], dir.join("wifi")).unwrap();
    let sta_pcap = enable_pcap(&mut sim, devs[1], dir.join("wifi")).unwrap();
    // An echo server on the second station; the first station sends to it through the AP.
    let server = UdpSocket::create(&mut sim, stas[1]).unwrap();
    UdpSocket::bind(&mut sim, server, InetSocketAddress::new(Ipv4Address::ANY, 9)).unwrap();
    UdpSocket::set_recv_callback(&mut sim, server, server, echo).unwrap();
    let client = UdpSocket::create(&mut sim, stas[0]).unwrap();
    UdpSocket::bind(&mut sim, client, InetSocketAddress::new(Ipv4Address::ANY, 0)).unwrap();
    let to = InetSocketAddress::new(ips[2], 9);
    for t in [1, 2, 3] {
        sim.schedule(Time::from_secs(t), move |s| {
            let p = Packet::zeros(s.extension_mut::<PacketUids>(), 300);
            UdpSocket::send_to(s, client, p, to).unwrap();
        })
        .unwrap();
    }
    sim.stop_at(Time::from_secs(4)).unwrap();
    sim.run().unwrap();
    let echoed = std::iter::from_fn(|| UdpSocket::recv(&mut sim, client).unwrap()).count();
    assert_eq!(echoed, 3, "three echoes crossed the AP twice each");
    close_traces(&mut sim).unwrap();
    if !crate::tshark::available("the Wi-Fi capture check") {
        return;
    }
    let fields = [
        "wlan.fc.type_subtype",
        "wlan.fcs.status",
        "radiotap.dbm_antsignal",
        "udp.checksum.status",
        "wlan.ssid",
    ];
    let prefs = ["wlan.check_fcs:TRUE", "wlan.check_checksum:TRUE", "udp.check_checksum:TRUE"];
    let frames = crate::tshark::fields(&ap_pcap, &prefs, &fields);
    let kinds: BTreeSet<&str> = frames.iter().map(|f| f[0].as_str()).collect();
    // Beacon 0x0008, association request/response 0x0000/0x0001, ACK 0x001d, QoS data 0x0028.
    for k in ["0x0008", "0x0000", "0x0001", "0x001d", "0x0028"] {
        assert!(kinds.contains(k), "frame kind {k} missing from the AP capture: {kinds:?}");
    }
    for f in &frames {
        assert!(f[1] == "1" || f[1].eq_ignore_ascii_case("good"), "FCS: {f:?}");
        if !f[3].is_empty() {
            assert!(f[3] == "1" || f[3].eq_ignore_ascii_case("good"), "UDP checksum: {f:?}");
        }
    }
    assert!(
        frames.iter().any(|f| f[0] == "0x0008" && (f[4] == "iod" || f[4] == "696f64")),
        "beacons carry the SSID"
    );
    let sta = crate::tshark::fields(&sta_pcap, &prefs, &fields);
    // Received frames carry the signal strength; the station hears the AP's beacons.
    assert!(
        sta.iter().any(|f| f[0] == "0x0008" && f[2].parse::<i32>().is_ok_and(|s| s < -30 && s > -90)),
        "{sta:?}"
    );
}

/// Saturated UDP (1000-byte datagrams at 1.5 times the mode's rate, 1 s to 6 s) from a station
/// `distance` m from its AP: goodput in Mb/s and whether it associated. Channel: ns-3's
/// `YansWifiChannelHelper::Default()` (log-distance, exponent 3, 46.6777 dB at 1 m).
fn saturated_goodput(standard: &str, mode: &str, control: &str, distance: f64) -> (f64, bool) {
    use iodsim_models::wifi::{WifiMac, WifiMode, WifiNetDevice};
    let mut sim = Simulation::new();
    let ap = node_at(&mut sim, 0.0);
    let sta = node_at(&mut sim, distance);
    let channel = YansWifiChannel::create_default(&mut sim).unwrap();
    let standard: WifiPhyStandard = standard.parse().unwrap();
    let m = |s: &str| AttrValue::Custom(Box::new(s.parse::<WifiMode>().unwrap()));
    let manager = vec![("DataMode".to_string(), m(mode)), ("ControlMode".to_string(), m(control))];
    let cfg = |mac: &str| {
        WifiConfig::new(standard, mac)
            .mac_attr("Ssid", AttrValue::String("dist".into()))
            .manager("ns3::ConstantRateWifiManager", manager.clone())
    };
    let mut devs = install_wifi(&mut sim, &[ap], channel, &cfg("ns3::ApWifiMac")).unwrap();
    devs.extend(install_wifi(&mut sim, &[sta], channel, &cfg("ns3::StaWifiMac")).unwrap());
    for n in [ap, sta] {
        install_internet_stack(&mut sim, n).unwrap();
    }
    let ips = assign_addresses(&mut sim, &devs, "10.1.1.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
    let server = UdpSocket::create(&mut sim, ap).unwrap();
    UdpSocket::bind(&mut sim, server, InetSocketAddress::new(Ipv4Address::ANY, 9)).unwrap();
    // Counted as they arrive (the socket's receive buffer would hold only 131 datagrams).
    let count: fn(&mut Simulation, ObjectId, Datagram) = |sim, _, _| *sim.extension_mut::<u64>() += 1;
    UdpSocket::set_recv_callback(&mut sim, server, server, count).unwrap();
    let client = UdpSocket::create(&mut sim, sta).unwrap();
    UdpSocket::bind(&mut sim, client, InetSocketAddress::new(Ipv4Address::ANY, 0)).unwrap();
    let rate = mode.parse::<WifiMode>().unwrap().nominal_data_rate() as f64;
    let interval = Time::from_secs_f64(8000.0 / (1.5 * rate));
    let to = InetSocketAddress::new(ips[0], 9);
    fn tick(sim: &mut Simulation, client: ObjectId, to: InetSocketAddress, interval: Time) {
        if sim.now() >= Time::from_secs(6) {
            return;
        }
        let p = Packet::zeros(sim.extension_mut::<PacketUids>(), 1000);
        let _ = UdpSocket::send_to(sim, client, p, to);
        sim.schedule(interval, move |s| tick(s, client, to, interval)).unwrap();
    }
    sim.schedule(Time::from_secs(1), move |s| tick(s, client, to, interval)).unwrap();
    sim.stop_at(Time::from_secs_f64(6.1)).unwrap();
    sim.run().unwrap();
    let received = *sim.extension_mut::<u64>();
    let mac = sim.get::<WifiNetDevice>(devs[1]).unwrap().mac().unwrap();
    let associated = sim.get_as::<dyn WifiMac>(mac).unwrap().mac().is_associated();
    (received as f64 * 8000.0 / 5.0 / 1e6, associated)
}

/// Throughput against distance falls off where ns-3's does. ns-3.37 figures (Debian
/// `libns3-dev`, the same setup with `NistErrorRateModel`, measured 2026-12-15):
/// - 802.11a OfdmRate54Mbps: 25.074 Mb/s at 10 m, 25.067 at 20 m, 9.157 at 24 m, 0 at 30 m
///   (associated: management frames at 6 Mb/s still pass);
/// - 802.11a OfdmRate6Mbps: 5.075 at 50 m and 51 m; at 51.5 m and beyond nothing, not even
///   beacons (−82.01 dBm, under the −82 dBm preamble detection threshold), so no association;
/// - 802.11b DsssRate11Mbps: 5.122 at 50 m, 0 at 100 m; DsssRate1Mbps: 0.862 at 50 m, 0 at 100 m.
///
/// Measured here: 25.016, 25.005, 24.42 (22 m; ns-3 24.466), 0 at 26 and 30 m; 5.075 at 50 and
/// 51 m, no association at 52 m; 11 Mb/s 5.12, 1 Mb/s 0.862 at 50 m, nothing at 100 m.
/// Tolerances: 1.5 % on the plateaus (the DCF arithmetic); the 54 Mb/s cliff between 22 and
/// 26 m; the association edge exactly (the same threshold on the same closed-form power).
#[test]
fn saturated_udp_throughput_against_distance_matches_ns3() {
    let close = |got: f64, ns3: f64| (got / ns3 - 1.0).abs() <= 0.015;
    for (d, ns3) in [(10.0, 25.074), (20.0, 25.067)] {
        let (g, assoc) = saturated_goodput("802.11a", "OfdmRate54Mbps", "OfdmRate6Mbps", d);
        assert!(assoc && close(g, ns3), "54 Mb/s at {d} m: {g:.3} Mb/s, ns-3 {ns3}");
    }
    let (g22, _) = saturated_goodput("802.11a", "OfdmRate54Mbps", "OfdmRate6Mbps", 22.0);
    let (g26, assoc26) = saturated_goodput("802.11a", "OfdmRate54Mbps", "OfdmRate6Mbps", 26.0);
    let (g30, assoc30) = saturated_goodput("802.11a", "OfdmRate54Mbps", "OfdmRate6Mbps", 30.0);
    assert!(
        g22 > 20.0 && g26 < 2.0 && g30 == 0.0,
        "54 Mb/s cliff: {g22:.3} at 22 m, {g26:.3} at 26 m, {g30:.3} at 30 m"
    );
    assert!(assoc26 && assoc30, "management frames at 6 Mb/s still reach 30 m");
    for (d, expect) in [(50.0, Some(5.075)), (51.0, Some(5.075)), (52.0, None)] {
        let (g, assoc) = saturated_goodput("802.11a", "OfdmRate6Mbps", "OfdmRate6Mbps", d);
        match expect {
            Some(ns3) => assert!(assoc && close(g, ns3), "6 Mb/s at {d} m: {g:.3}, ns-3 {ns3}"),
            None => assert!(!assoc && g == 0.0, "6 Mb/s at {d} m: {g:.3}, associated {assoc}"),
        }
    }
    for (mode, ns3) in [("DsssRate11Mbps", 5.122), ("DsssRate1Mbps", 0.862)] {
        let (g, assoc) = saturated_goodput("802.11b", mode, "DsssRate1Mbps", 50.0);
        assert!(assoc && close(g, ns3), "{mode} at 50 m: {g:.3}, ns-3 {ns3}");
        let (g, _) = saturated_goodput("802.11b", mode, "DsssRate1Mbps", 100.0);
        assert_eq!(g, 0.0, "{mode} at 100 m");
    }
}
