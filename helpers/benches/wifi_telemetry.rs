//! 100 Wi-Fi stations each sending 10 telemetry datagrams per second to one AP for 60 simulated
//! seconds; prints simulated events, delivered datagrams, wall time and peak resident memory.
//!
//! Setup: an AP at the origin and 100 stations on a circle of 20 m around it, all
//! `ConstantPositionMobilityModel`; one `YansWifiChannel` with ns-3's default models
//! (`LogDistancePropagationLossModel`, `ConstantSpeedPropagationDelayModel`); 802.11a,
//! `ConstantRateWifiManager` with `DataMode` "OfdmRate12Mbps" and `ControlMode`
//! "OfdmRate6Mbps"; SSID "telemetry" (`ApWifiMac` / `StaWifiMac`, passive scanning); IPv4
//! 10.1.0.0/16 in node order (the AP, node 0, is 10.1.0.1). Station `i` (1..=100) sends a
//! 200-byte UDP datagram to the AP's port 9 every 100 ms from `2 s + (i - 1) ms` until 62 s
//! (600 per station, 60 000 in all). The AP counts what it receives.
//!
//! Run: `cargo bench -p iodsim-helpers --bench wifi_telemetry` (release profile).
//! `IODSIM_BENCH_SECONDS` shortens the traffic time, `IODSIM_BENCH_STATIONS` changes the number
//! of stations.
//!
//! The same in ns-3 (3.3x), for comparison: `NodeContainer ap(1), stas(100)`; positions with a
//! `ListPositionAllocator` (AP at 0, station `i` at 20 m, angle 2πi/100); `YansWifiChannelHelper
//! ::Default()`, `YansWifiPhyHelper` with that channel; `WifiHelper` with
//! `SetStandard(WIFI_STANDARD_80211a)` and `SetRemoteStationManager("ns3::ConstantRateWifiManager",
//! "DataMode", StringValue("OfdmRate12Mbps"), "ControlMode", StringValue("OfdmRate6Mbps"))`;
//! `WifiMacHelper` `ns3::StaWifiMac` / `ns3::ApWifiMac` with `Ssid` "telemetry"; internet stack,
//! `Ipv4AddressHelper("10.1.0.0", "255.255.0.0")` over the AP's device then the stations';
//! `UdpServerHelper(9)` on the AP; per station a `UdpClientHelper(10.1.0.1, 9)` with
//! `MaxPackets` 600, `Interval` 100 ms, `PacketSize` 200, started at `2 s + (i - 1) ms`;
//! `Simulator::Stop(Seconds(62.1))`. Optimised build, no tracing; time with `/usr/bin/time -v`.

use common::{env_or, start_flows, Flows};
use iodsim_core::attribute::{AttrValue, Vector};
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::internet::{assign_addresses, install_internet_stack};
use iodsim_models::mobility::MobilityModel;
use iodsim_models::network::InetSocketAddress;
use iodsim_models::wifi::{install_wifi, WifiConfig, WifiMode, WifiPhyStandard, YansWifiChannel};
use iodsim_models::Node;
use std::time::Instant;

mod common;

const INTERVAL: Time = Time::from_millis(100);
const SIZE: usize = 200;
const PORT: u16 = 9;

fn node_at(sim: &mut Simulation, p: Vector) -> ObjectId {
    let n = Node::create(sim).expect("node").id();
    let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).expect("mobility");
    let now = sim.now();
    sim.get_as_mut::<dyn MobilityModel>(m).expect("mobility").set_position(now, p);
    sim.aggregate(n, m).expect("aggregate");
    n
}

fn main() {
    let stations = env_or("IODSIM_BENCH_STATIONS", 100) as usize;
    let seconds = env_or("IODSIM_BENCH_SECONDS", 60) as i64;
    let start = Instant::now();

    let mut sim = Simulation::new();
    let ap = node_at(&mut sim, Vector::new(0.0, 0.0, 0.0));
    let stas: Vec<ObjectId> = (0..stations)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / stations as f64;
            node_at(&mut sim, Vector::new(20.0 * a.cos(), 20.0 * a.sin(), 0.0))
        })
        .collect();
    let channel = YansWifiChannel::create_default(&mut sim).expect("channel");
    let standard: WifiPhyStandard = "802.11a".parse().expect("standard");
    let mode = |m: &str| AttrValue::Custom(Box::new(m.parse::<WifiMode>().expect("mode")));
    let manager = vec![
        ("DataMode".to_string(), mode("OfdmRate12Mbps")),
        ("ControlMode".to_string(), mode("OfdmRate6Mbps")),
    ];
    let ssid = AttrValue::String("telemetry".into());
    let cfg = |mac: &str| {
        WifiConfig::new(standard, mac)
            .mac_attr("Ssid", ssid.clone())
            .manager("ns3::ConstantRateWifiManager", manager.clone())
    };
    let mut devices = install_wifi(&mut sim, &[ap], channel, &cfg("ns3::ApWifiMac")).expect("AP");
    devices.extend(install_wifi(&mut sim, &stas, channel, &cfg("ns3::StaWifiMac")).expect("stations"));
    for &n in std::iter::once(&ap).chain(&stas) {
        install_internet_stack(&mut sim, n).expect("stack");
    }
    let addresses = assign_addresses(
        &mut sim,
        &devices,
        "10.1.0.0".parse().expect("address"),
        "/16".parse().expect("mask"),
    )
    .expect("addresses");
    let first = Time::from_secs(2);
    let clients = stas.iter().enumerate().map(|(i, &n)| (n, first + Time::from_millis(i as i64)));
    let server = InetSocketAddress::new(addresses[0], PORT);
    start_flows(&mut sim, ap, server, clients, INTERVAL, SIZE, first + Time::from_secs(seconds));
    sim.stop_at(first + Time::from_secs(seconds) + Time::from_millis(100)).expect("stop");
    let built = start.elapsed();
    sim.run().expect("run");
    let wall = start.elapsed();

    let f = sim.extension::<Flows>().expect("set above");
    println!("wifi_telemetry: {stations} stations, one {SIZE}-byte datagram each every 100 ms to an 802.11a AP, {seconds} s");
    println!("  datagrams sent      {}", f.sent);
    println!(
        "  datagrams received  {} ({:.2} %)",
        f.received,
        100.0 * f.received as f64 / f.sent.max(1) as f64
    );
    println!("  simulated events    {}", sim.events_executed());
    println!("  simulated time      {}", sim.now());
    println!("  wall time           {:.3} s (setup {:.3} s)", wall.as_secs_f64(), built.as_secs_f64());
    common::print_peak_rss();
}
