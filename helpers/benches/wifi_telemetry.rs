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

use common::{env_or, Flows};
use iodsim_core::Simulation;
use std::time::Instant;
use wifi_cell::SIZE;

mod common;
#[path = "common/wifi_cell.rs"]
mod wifi_cell;

fn main() {
    let stations = env_or("IODSIM_BENCH_STATIONS", 100) as usize;
    let seconds = env_or("IODSIM_BENCH_SECONDS", 60) as i64;
    let start = Instant::now();

    let mut sim = Simulation::new();
    wifi_cell::build(&mut sim, stations, seconds);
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
