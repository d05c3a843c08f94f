//! The Wi-Fi cell of the `wifi_telemetry` bench, built into a simulation: also run by the
//! `event_queues` suite. See `wifi_telemetry.rs` for what it is and its ns-3 twin.

use crate::common::start_flows;
use iodsim_core::attribute::{AttrValue, Vector};
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::internet::{assign_addresses, install_internet_stack};
use iodsim_models::mobility::MobilityModel;
use iodsim_models::network::InetSocketAddress;
use iodsim_models::wifi::{install_wifi, WifiConfig, WifiMode, WifiPhyStandard, YansWifiChannel};
use iodsim_models::Node;

/// One datagram per station every this long.
pub const INTERVAL: Time = Time::from_millis(100);
/// Datagram payload, bytes.
pub const SIZE: usize = 200;
const PORT: u16 = 9;

fn node_at(sim: &mut Simulation, p: Vector) -> ObjectId {
    let n = Node::create(sim).expect("node").id();
    let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).expect("mobility");
    let now = sim.now();
    sim.get_as_mut::<dyn MobilityModel>(m).expect("mobility").set_position(now, p);
    sim.aggregate(n, m).expect("aggregate");
    n
}

/// An 802.11a AP and `stations` stations 20 m around it; each station sends telemetry from 2 s
/// for `seconds`; the run stops 100 ms after.
pub fn build(sim: &mut Simulation, stations: usize, seconds: i64) {
    let ap = node_at(sim, Vector::new(0.0, 0.0, 0.0));
    let stas: Vec<ObjectId> = (0..stations)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / stations as f64;
            node_at(sim, Vector::new(20.0 * a.cos(), 20.0 * a.sin(), 0.0))
        })
        .collect();
    let channel = YansWifiChannel::create_default(sim).expect("channel");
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
    let mut devices = install_wifi(sim, &[ap], channel, &cfg("ns3::ApWifiMac")).expect("AP");
    devices.extend(install_wifi(sim, &stas, channel, &cfg("ns3::StaWifiMac")).expect("stations"));
    for &n in std::iter::once(&ap).chain(&stas) {
        install_internet_stack(sim, n).expect("stack");
    }
    let addresses =
        assign_addresses(sim, &devices, "10.1.0.0".parse().expect("address"), "/16".parse().expect("mask"))
            .expect("addresses");
    let first = Time::from_secs(2);
    let clients = stas.iter().enumerate().map(|(i, &n)| (n, first + Time::from_millis(i as i64)));
    let server = InetSocketAddress::new(addresses[0], PORT);
    start_flows(sim, ap, server, clients, INTERVAL, SIZE, first + Time::from_secs(seconds));
    sim.stop_at(first + Time::from_secs(seconds) + Time::from_millis(100)).expect("stop");
}
