//! `ns3::NatApplication` (spec §2.8): turns its node into a port-based NAT between the device
//! `InternalNetDeviceId` (facing the internal network, e.g. the relay's Wi-Fi AP) and the
//! device `ExternalNetDeviceId` (facing the rest of the network), for UDP and TCP, on any kind
//! of external device (the reference translates UDP only and forwards only to an LTE UE
//! device). At start the node's default route is moved to the external interface.

use super::{AppCore, Application};
use crate::internet::{interface_of, ipv4_of, route_default_through, set_nat, Nat};
use crate::node::Node;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, AttrKind, Object, ObjectId, ObjectType, Simulation, Unit};

/// The NAT relay application.
#[derive(Debug)]
pub struct NatApplication {
    app: AppCore,
    internal: u32,
    external: u32,
}

impl Default for NatApplication {
    fn default() -> Self {
        NatApplication { app: AppCore::default(), internal: 0, external: 1 }
    }
}

impl Object for NatApplication {}

impl ObjectType for NatApplication {
    const NAME: &'static str = "ns3::NatApplication";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Port-based NAT (UDP and TCP) between an internal and an external device of the node.")
            .group("Applications")
            .parent::<dyn Application>()
            .implements::<dyn Application>(|a| a, |a| a)
            .attr(
                "InternalNetDeviceId",
                "Index (in the node's DeviceList) of the device facing the internal network.",
                AttrKind::uint32(Unit::Dimensionless),
                0u32,
                |a| a.internal,
                |a, v| a.internal = v,
            )
            .attr(
                "ExternalNetDeviceId",
                "Index (in the node's DeviceList) of the device facing the external network.",
                AttrKind::uint32(Unit::Dimensionless),
                1u32,
                |a| a.external,
                |a, v| a.external = v,
            )
    }
}
register_type!(NatApplication);

impl Application for NatApplication {
    fn app(&self) -> &AppCore {
        &self.app
    }
    fn app_mut(&mut self) -> &mut AppCore {
        &mut self.app
    }
    fn start(&mut self, me: ObjectId, sim: &mut Simulation) {
        let Some(node) = self.app.node else { return };
        let device =
            |k: u32| sim.get_as::<Node>(node).ok().and_then(|n| n.devices().get(k as usize).copied());
        let (Some(internal), Some(external)) = (device(self.internal), device(self.external)) else {
            tracing::warn!(target: "iodsim::applications", "NatApplication {me}: the node has no device {} or {}", self.internal, self.external);
            return;
        };
        let Ok(ip) = ipv4_of(sim, node) else { return };
        let (Some(i), Some(e)) = (interface_of(sim, ip, internal), interface_of(sim, ip, external)) else {
            tracing::warn!(target: "iodsim::applications", "NatApplication {me}: both devices need an IPv4 address");
            return;
        };
        let _ = set_nat(sim, ip, Nat::new(i, e));
        let _ = route_default_through(sim, ip, e);
    }
    fn stop(&mut self, _me: ObjectId, _sim: &mut Simulation) {}
}
