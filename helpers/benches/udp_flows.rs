//! 100 UDP flows over one CSMA bus for 60 simulated seconds; prints simulated events, wall time
//! and peak resident memory.
//!
//! Topology: 101 nodes on one `ns3::CsmaChannel` (100 Mbps, 6560 ns), addresses 10.1.0.0/16 in
//! node order (the server, node 0, is 10.1.0.1). Each of the 100 clients sends a 512-byte
//! datagram to the server's port 9 every 10 ms, client `i` (1..=100) starting at
//! `1 s + (i - 1) * 100 us`, until 61 s (60 s of traffic: 600 000 datagrams, about 45 Mbit/s
//! on the bus, with ARP at the start). The server counts what it receives.
//!
//! Run: `cargo bench -p iodsim-helpers --bench udp_flows` (release profile). Environment:
//! `IODSIM_BENCH_SECONDS` shortens the traffic time, `IODSIM_BENCH_FLOWS` changes the number of
//! clients.
//!
//! The same topology in ns-3 (3.3x), for comparison: `NodeContainer nodes; nodes.Create(101);`
//! `CsmaHelper csma;` with channel attributes `DataRate` "100Mbps" and `Delay`
//! `TimeStep(6560)` (6560 ns), `NetDeviceContainer devs = csma.Install(nodes);`
//! `InternetStackHelper().Install(nodes);` `Ipv4AddressHelper` base "10.1.0.0" mask
//! "255.255.0.0", `Assign(devs)`; `UdpServerHelper server(9)` installed on node 0, started at
//! 0 s; for each client `i` a `UdpClientHelper(10.1.0.1, 9)` with `MaxPackets` 6000,
//! `Interval` 10 ms, `PacketSize` 512, installed on node `i`, `Start` at
//! `Seconds(1) + MicroSeconds(100 * (i - 1))`; `Simulator::Stop(Seconds(61.1))`. No PCAP or
//! ASCII tracing and no logging, in an optimised build (`./ns3 configure -d optimized`); time it
//! with `/usr/bin/time -v` (wall clock and "Maximum resident set size"), and count events by
//! printing `Simulator::GetEventCount()` at the end. (ns-3's `UdpClient` puts its 12-byte
//! sequence/timestamp header inside the 512 bytes, so the frames have the same size.)

use common::{env_or, start_flows, Flows};
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::internet::{assign_addresses, install_internet_stack};
use iodsim_models::link::install_csma;
use iodsim_models::network::{InetSocketAddress, Ipv4Address};
use iodsim_models::Node;
use std::time::Instant;

mod common;

const INTERVAL: Time = Time::from_millis(10);
const SIZE: usize = 512;
const PORT: u16 = 9;

/// What the run needs in its events: the destination and the end of the traffic.
fn main() {
    let flows = env_or("IODSIM_BENCH_FLOWS", 100) as usize;
    let seconds = env_or("IODSIM_BENCH_SECONDS", 60) as i64;
    let start = Instant::now();

    let mut sim = Simulation::new();
    let nodes: Vec<ObjectId> = (0..=flows).map(|_| Node::create(&mut sim).expect("node").id()).collect();
    let (devices, _) =
        install_csma(&mut sim, &nodes, &[], &[("DataRate", "100Mbps".into()), ("Delay", "6560ns".into())])
            .expect("bus");
    for &n in &nodes {
        install_internet_stack(&mut sim, n).expect("stack");
    }
    let network: Ipv4Address = "10.1.0.0".parse().expect("address");
    let addresses =
        assign_addresses(&mut sim, &devices, network, "/16".parse().expect("mask")).expect("addresses");
    let first = Time::from_secs(1);
    let clients =
        nodes.iter().enumerate().skip(1).map(|(i, &n)| (n, first + Time::from_micros(100 * (i as i64 - 1))));
    let server = InetSocketAddress::new(addresses[0], PORT);
    start_flows(&mut sim, nodes[0], server, clients, INTERVAL, SIZE, first + Time::from_secs(seconds));
    let built = start.elapsed();
    sim.run().expect("run");
    let wall = start.elapsed();

    let f = sim.extension::<Flows>().expect("set above");
    assert_eq!(f.refused, 0, "every client reaches the server on the bus");
    println!("udp_flows: {flows} UDP flows of {SIZE}-byte datagrams every 10 ms over one 100 Mbps CSMA bus, {seconds} s");
    println!("  datagrams sent      {}", f.sent);
    println!("  datagrams received  {} ({} bytes)", f.received, f.received_bytes);
    println!("  simulated events    {}", sim.events_executed());
    println!("  simulated time      {}", sim.now());
    println!("  wall time           {:.3} s (setup {:.3} s)", wall.as_secs_f64(), built.as_secs_f64());
    common::print_peak_rss();
}
