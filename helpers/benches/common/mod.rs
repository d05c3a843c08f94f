//! What the bench binaries share: reading their size from the environment and reporting peak
//! memory.

/// The unsigned integer in environment variable `name`, or `default`.
pub fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Peak resident set size in kB (`VmHWM` of /proc/self/status), if the system reports it.
pub fn peak_rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Prints the peak RSS line of a bench report.
pub fn print_peak_rss() {
    match peak_rss_kb() {
        Some(kb) => println!("  peak RSS            {:.1} MB", kb as f64 / 1024.0),
        None => println!("  peak RSS            unavailable (no /proc/self/status)"),
    }
}

use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::internet::{Datagram, UdpSocket};
use iodsim_models::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};

/// The UDP flows of a bench: every client sends one `size`-byte datagram each `interval` to the
/// server until `stop`; what the events need and what they count.
#[derive(Default)]
pub struct Flows {
    server: Option<InetSocketAddress>,
    interval: Time,
    size: usize,
    stop: Time,
    /// Datagrams handed to the sockets.
    pub sent: u64,
    /// Of those, the ones the socket refused (a station not associated yet).
    pub refused: u64,
    /// Datagrams the server received, and their bytes.
    pub received: u64,
    pub received_bytes: u64,
}

/// Opens the server's socket on `server` (`address`, `port`) and one socket per client node,
/// whose first datagram leaves at its time.
#[allow(clippy::too_many_arguments)]
pub fn start_flows(
    sim: &mut Simulation,
    server: ObjectId,
    address: InetSocketAddress,
    clients: impl IntoIterator<Item = (ObjectId, Time)>,
    interval: Time,
    size: usize,
    stop: Time,
) {
    let socket = UdpSocket::create(sim, server).expect("socket");
    UdpSocket::bind(sim, socket, InetSocketAddress::new(Ipv4Address::ANY, address.port)).expect("bind");
    UdpSocket::set_recv_callback(sim, socket, socket, count).expect("callback");
    *sim.extension_mut::<Flows>() = Flows { server: Some(address), interval, size, stop, ..Flows::default() };
    for (node, at) in clients {
        let client = UdpSocket::create(sim, node).expect("socket");
        sim.schedule_call(at, send_one, client, 0).expect("positive delay");
    }
}

fn send_one(sim: &mut Simulation, client: ObjectId, _: u64) {
    let flows = sim.extension_mut::<Flows>();
    let (to, interval, size, stop) =
        (flows.server.expect("set before the run"), flows.interval, flows.size, flows.stop);
    flows.sent += 1;
    let p = Packet::zeros(sim.extension_mut::<PacketUids>(), size);
    if UdpSocket::send_to(sim, client, p, to).is_err() {
        sim.extension_mut::<Flows>().refused += 1;
    }
    if sim.now() + interval < stop {
        sim.schedule_call(interval, send_one, client, 0).expect("positive delay");
    }
}

fn count(sim: &mut Simulation, _: ObjectId, d: Datagram) {
    let flows = sim.extension_mut::<Flows>();
    flows.received += 1;
    flows.received_bytes += d.packet.len() as u64;
}
