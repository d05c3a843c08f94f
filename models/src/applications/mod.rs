//! Applications: the `ns3::Application` interface (`StartTime`, `StopTime`, the node) and the
//! generic ns-3 applications: UDP echo client and server, packet sink, on-off.
//!
//! An application is installed on a node with [`install_application`], which appends it to the
//! node's `ApplicationList` and schedules its start and stop (ns-3 schedules them when the
//! application is initialised; here when it is installed, which is the same instant for
//! applications installed before the run).

mod bulk_send;
mod drone_client;
mod drone_server;
mod echo;
mod iod_echo;
mod nat_app;
mod onoff;
mod sink;
mod tcp_apps;
#[cfg(test)]
mod tests;

pub use bulk_send::BulkSendApplication;
pub use drone_client::{
    client_payload, server_payload, ClientState, DroneClientApplication, MalformedPayload, MessageType,
    TelemetryFields, TelemetryMessage, TelemetryPayload, TelemetryRecord, TelemetryTag,
};
pub use drone_server::{ClientRecord, DroneServerApplication};
pub use echo::{UdpEchoClient, UdpEchoServer};
pub use iod_echo::UdpEchoClientApplication;
pub use nat_app::NatApplication;
pub use onoff::OnOffApplication;
pub use sink::{PacketSink, SinkProtocol};
pub use tcp_apps::{
    tcp_pdu, SeqTsHeader, TcpClientServerApplication, TcpEchoServerApplication, TcpEndpoint,
    TcpStorageClientApplication, TcpStubClientApplication,
};

use crate::node::Node;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_interface, AttrKind, EventId, Object, ObjectError, ObjectId, Simulation, Time};

/// What every application has: its node and its start and stop times.
#[derive(Clone, Copy, Debug)]
pub struct AppCore {
    /// The node it runs on.
    pub node: Option<ObjectId>,
    /// When it starts.
    pub start: Time,
    /// When it stops ([`Time::MAX`]: never).
    pub stop: Time,
}

impl Default for AppCore {
    fn default() -> Self {
        AppCore { node: None, start: Time::ZERO, stop: Time::MAX }
    }
}

/// A UDP socket on the application's node, or `None` with a warning naming the application
/// and why (no node, no IPv4 stack): the first step of every UDP application's start.
pub(crate) fn udp_socket(sim: &mut Simulation, app: &AppCore, me: ObjectId, name: &str) -> Option<ObjectId> {
    let Some(node) = app.node else {
        tracing::warn!(target: "iodsim::applications", "{name} {me}: not installed on a node");
        return None;
    };
    crate::internet::UdpSocket::create(sim, node)
        .map_err(|e| tracing::warn!(target: "iodsim::applications", "{name} {me}: {e}"))
        .ok()
}

/// Cancels the application's pending timer and closes its UDP socket: the stop of every
/// application that sends on a UDP socket from a timer.
pub(crate) fn stop_udp_sender(
    sim: &mut Simulation,
    next: &mut Option<EventId>,
    socket: &mut Option<ObjectId>,
) {
    if let Some(e) = next.take() {
        sim.cancel(e);
    }
    if let Some(s) = socket.take() {
        let _ = crate::internet::UdpSocket::close(sim, s);
    }
}

/// An application (ns-3 `ns3::Application`).
pub trait Application: Object {
    /// The shared part.
    fn app(&self) -> &AppCore;
    /// The shared part, mutably.
    fn app_mut(&mut self) -> &mut AppCore;
    /// Called at `StartTime`.
    fn start(&mut self, me: ObjectId, sim: &mut Simulation);
    /// Called at `StopTime`.
    fn stop(&mut self, me: ObjectId, sim: &mut Simulation);
}

fn describe_application(t: TypeBuilder<dyn Application>) -> TypeBuilder<dyn Application> {
    t.help("An application running on a node between its start and stop times.")
        .group("Network")
        .attr(
            "StartTime",
            "When the application starts.",
            AttrKind::time().min(0.0),
            Time::ZERO,
            |a| a.app().start,
            |a, v| a.app_mut().start = v,
        )
        .attr(
            "StopTime",
            "When the application stops (the default: never).",
            AttrKind::time().min(0.0),
            Time::MAX,
            |a| a.app().stop,
            |a, v| a.app_mut().stop = v,
        )
        .pointer(
            "Node",
            "The node the application runs on.",
            "ns3::Node",
            |a| a.app().node,
            |a, v| a.app_mut().node = v,
        )
}
register_interface!(dyn Application, "ns3::Application", describe_application);

/// Installs an application on a node: appends it to the `ApplicationList` and schedules its
/// `start` at `StartTime` and `stop` at `StopTime` (if later). Returns its index.
pub fn install_application(sim: &mut Simulation, node: ObjectId, app: ObjectId) -> Result<u32, ObjectError> {
    let index = sim.get_as_mut::<Node>(node)?.add_application(app);
    let core = {
        let a = sim.get_as_mut::<dyn Application>(app)?;
        a.app_mut().node = Some(node);
        *a.app()
    };
    let context = node.index();
    let now = sim.now();
    let start = core.start.max(now);
    sim.schedule_with_context(context, start - now, move |s| {
        let _ = s.with_as::<dyn Application, _>(app, |a, s| a.start(app, s));
    })
    .expect("start is not in the past");
    if core.stop != Time::MAX && core.stop >= start {
        sim.schedule_with_context(context, core.stop - now, move |s| {
            let _ = s.with_as::<dyn Application, _>(app, |a, s| a.stop(app, s));
        })
        .expect("stop is not in the past");
    }
    Ok(index)
}
