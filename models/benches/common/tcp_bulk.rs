//! The TCP bulk transfer of the `tcp_transfer` bench, built into a simulation: also run by
//! iodsim-helpers' `event_queues` suite, which includes this file.
//!
//! Two nodes, `ns3::PointToPointNetDevice` `DataRate` 1 Gbps (default 100-packet drop-tail
//! queue), channel `Delay` 1 ms, 10.1.1.0/24; node 1 runs an `ns3::PacketSink` on port 9, node 0
//! an `ns3::BulkSendApplication` (`SendSize` 512) sending `bytes` from t = 0.

use iodsim_core::{AttrValue, ObjectId, Simulation, Time};
use iodsim_models::applications::{install_application, PacketSink};
use iodsim_models::internet::{assign_addresses, install_internet_stack};
use iodsim_models::link::install_point_to_point;
use iodsim_models::network::{InetSocketAddress, Packet};
use iodsim_models::Node;
use std::cell::Cell;
use std::rc::Rc;

/// A transfer set up and not yet run.
pub struct BulkTransfer {
    /// The sink's application.
    pub sink: ObjectId,
    /// The sender's application.
    #[allow(dead_code)] // read by tcp_transfer, not by the event_queues suite
    pub app: ObjectId,
    /// Bytes received by the sink so far, and when the last of them arrived.
    pub received: Rc<Cell<(u64, Time)>>,
}

/// Builds the two nodes, the link and both applications; TCP's `SegmentSize` is `segment`.
pub fn build(sim: &mut Simulation, bytes: u64, segment: u32) -> BulkTransfer {
    sim.set_default("ns3::TcpSocket::SegmentSize", segment).expect("SegmentSize");
    let n = [Node::create(sim).expect("node").id(), Node::create(sim).expect("node").id()];
    let (a, b, _) =
        install_point_to_point(sim, n[0], n[1], &[("DataRate", "1Gbps".into())], &[("Delay", "1ms".into())])
            .expect("link");
    for x in n {
        install_internet_stack(sim, x).expect("stack");
    }
    let addrs = assign_addresses(sim, &[a, b], "10.1.1.0".parse().expect("ip"), "/24".parse().expect("mask"))
        .expect("addresses");
    let sink = sim
        .create_by_name(
            "ns3::PacketSink",
            &[("Local", "0.0.0.0:9".into()), ("Protocol", "ns3::TcpSocketFactory".into())],
        )
        .expect("sink");
    install_application(sim, n[1], sink).expect("install");
    let remote = InetSocketAddress::new(addrs[1], 9).to_string();
    let app = sim
        .create_by_name(
            "ns3::BulkSendApplication",
            &[("Remote", remote.as_str().into()), ("MaxBytes", AttrValue::Uint(bytes).into())],
        )
        .expect("bulk send");
    install_application(sim, n[0], app).expect("install");
    let received = Rc::new(Cell::new((0u64, Time::ZERO)));
    let r = received.clone();
    sim.config()
        .connect_without_context(
            "/NodeList/1/ApplicationList/0/$ns3::PacketSink/Rx",
            move |t, (p, _): &(Packet, InetSocketAddress)| {
                let (total, _) = r.get();
                r.set((total + p.len() as u64, t));
            },
        )
        .expect("Rx trace");
    BulkTransfer { sink, app, received }
}

impl BulkTransfer {
    /// Checks that every one of `bytes` arrived; returns when the last did.
    pub fn done(&self, sim: &Simulation, bytes: u64) -> Time {
        let (received, last) = self.received.get();
        assert_eq!(received, bytes, "every byte arrives");
        assert_eq!(sim.get::<PacketSink>(self.sink).expect("sink").total_rx(), bytes);
        last
    }
}
