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
