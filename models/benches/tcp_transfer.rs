//! A 100 MB TCP bulk transfer over one 1 Gbps point-to-point link with 1 ms delay; prints the
//! simulated duration, events, wall time, goodput and peak resident memory.
//!
//! Topology: two nodes, `ns3::PointToPointNetDevice` `DataRate` 1 Gbps (default 100-packet
//! drop-tail queue), channel `Delay` 1 ms, 10.1.1.0/24. Node 1 runs an `ns3::PacketSink` on
//! port 9; node 0 runs an `ns3::BulkSendApplication` (`SendSize` 512, `MaxBytes` 100 000 000)
//! from t = 0. TCP attributes are the ns-3 defaults (`SegmentSize` 536, 128 KiB buffers,
//! SACK, timestamps, window scaling, delayed ACKs every 2 segments); congestion control is
//! NewReno (ns-3's default is Cubic: set `ns3::TcpL4Protocol::SocketType` to
//! `ns3::TcpNewReno` there for the same algorithm).
//!
//! Run: `cargo bench -p iodsim-models --bench tcp_transfer` (release profile).
//! `IODSIM_BENCH_MB` changes the size, `IODSIM_BENCH_SEGMENT` the `SegmentSize`.
//!
//! The same in ns-3 (3.3x): `NodeContainer n; n.Create(2); PointToPointHelper p2p;`
//! `p2p.SetDeviceAttribute("DataRate", StringValue("1Gbps")); p2p.SetChannelAttribute("Delay",
//! StringValue("1ms"));` `InternetStackHelper().Install(n);` addresses 10.1.1.0/24;
//! `PacketSinkHelper("ns3::TcpSocketFactory", InetSocketAddress(Ipv4Address::GetAny(), 9))` on
//! node 1; `BulkSendHelper("ns3::TcpSocketFactory", InetSocketAddress(10.1.1.2, 9))` with
//! `MaxBytes` 100000000 on node 0; optimised build, no tracing; wall clock and maximum RSS from
//! `/usr/bin/time -v`, events from `Simulator::GetEventCount()`.

use iodsim_core::Simulation;
use iodsim_models::internet::TcpSocket;
use std::time::Instant;

mod common {
    pub mod tcp_bulk;
}

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Peak resident set size in kB (`VmHWM` of /proc/self/status), if the system reports it.
fn peak_rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() {
    iodsim_models::link();
    let bytes = env_or("IODSIM_BENCH_MB", 100) * 1_000_000;
    let segment = env_or("IODSIM_BENCH_SEGMENT", 536) as u32;
    let start = Instant::now();

    let mut sim = Simulation::new();
    let transfer = common::tcp_bulk::build(&mut sim, bytes, segment);
    let built = start.elapsed();
    sim.run().expect("run");
    let wall = start.elapsed();

    let last = transfer.done(&sim, bytes);
    let sender = sim
        .get::<iodsim_models::applications::BulkSendApplication>(transfer.app)
        .expect("app")
        .socket()
        .expect("socket");
    let stats = sim.get::<TcpSocket>(sender).expect("socket").connection().expect("connection").stats();
    let secs = last.as_secs_f64();
    println!(
        "tcp_transfer: {} MB bulk send over 1 Gbps point-to-point, 1 ms delay, SegmentSize {segment}",
        bytes / 1_000_000
    );
    println!("  transfer done at    {last} (simulated; run ends at {} after TIME_WAIT)", sim.now());
    println!("  goodput             {:.1} Mbit/s", bytes as f64 * 8.0 / secs / 1e6);
    println!(
        "  sender segments     {} ({} retransmitted, {} fast retransmits, {} timeouts)",
        stats.segments_sent, stats.retransmissions, stats.fast_retransmits, stats.timeouts
    );
    println!("  simulated events    {}", sim.events_executed());
    println!("  wall time           {:.3} s (setup {:.3} s)", wall.as_secs_f64(), built.as_secs_f64());
    println!(
        "  events per second   {:.2} M",
        sim.events_executed() as f64 / (wall - built).as_secs_f64() / 1e6
    );
    match peak_rss_kb() {
        Some(kb) => println!("  peak RSS            {:.1} MB", kb as f64 / 1024.0),
        None => println!("  peak RSS            unavailable (no /proc/self/status)"),
    }
}
