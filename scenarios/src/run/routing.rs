//! `ipv4-routing-tables.txt`: every node's routing table at t = 1 s in ns-3's print format
//! (`Ipv4ListRouting` with the static table at priority 0 and the global table at −10, as the
//! reference's internet stack has them; scenarios never populate the global table, so it is
//! printed empty as in the reference).

use iodsim_core::{Simulation, Time};
use iodsim_models::internet::{ipv4_of, Ipv4L3Protocol};
use iodsim_models::node::NODE_LIST;
use iodsim_models::Node;
use std::fmt::Write as _;

/// When the reference prints the tables.
pub const PRINT_AT: Time = Time::from_secs(1);

/// The tables of every node with an IPv4 stack, in node order, as of now.
pub fn routing_tables(sim: &Simulation) -> String {
    let now = sim.now();
    let mut out = String::new();
    for &node in sim.root(NODE_LIST) {
        let Ok(id) = sim.get_as::<Node>(node).map(Node::id) else { continue };
        let Ok(ip) = ipv4_of(sim, node) else { continue };
        let Ok(p) = sim.get::<Ipv4L3Protocol>(ip) else { continue };
        let head = format!("Node: {id}, Time: {now}, Local time: {now}");
        let _ = writeln!(out, "{head}, Ipv4ListRouting table");
        let _ = writeln!(out, "  Priority: 0 Protocol: ns3::Ipv4StaticRouting");
        let _ = writeln!(out, "{head}, Ipv4StaticRouting table");
        let _ =
            writeln!(out, "Destination     Gateway         Genmask         Flags Metric Ref    Use Iface");
        for r in p.routes() {
            let flags = if r.gateway.is_any() { "U" } else { "UGS" };
            let _ = writeln!(
                out,
                "{:<16}{:<16}{:<16}{:<6}{:<7}{:<7}{:<4}{}",
                r.destination.to_string(),
                r.gateway.to_string(),
                r.mask.to_string(),
                flags,
                r.metric,
                "-",
                "-",
                r.interface
            );
        }
        let _ = writeln!(out);
        let _ = writeln!(out, "  Priority: -10 Protocol: ns3::Ipv4GlobalRouting");
        let _ = writeln!(out, "{head}, Ipv4GlobalRouting table");
        let _ = writeln!(out);
    }
    out
}
