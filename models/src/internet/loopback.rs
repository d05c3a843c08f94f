//! `ns3::LoopbackNetDevice`: what a node sends to itself comes straight back up.

use crate::link::{deliver_up, DeviceCore, NetDevice, PacketType, Received};
use crate::network::{Mac48Address, Packet};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, Object, ObjectId, ObjectType, Simulation, Time};

/// The loopback device of a node's IPv4 stack (interface 0, 127.0.0.1/8).
#[derive(Debug, Default)]
pub struct LoopbackNetDevice {
    core: DeviceCore,
}

impl Object for LoopbackNetDevice {}

impl ObjectType for LoopbackNetDevice {
    const NAME: &'static str = "ns3::LoopbackNetDevice";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The loopback device: packets sent come back up at once.")
            .group("Internet")
            .parent::<dyn NetDevice>()
            .implements::<dyn NetDevice>(|d| d, |d| d)
            .declare(|t| crate::link::mtu_attribute(t, 65535))
    }
}
register_type!(LoopbackNetDevice);

impl NetDevice for LoopbackNetDevice {
    fn core(&self) -> &DeviceCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut DeviceCore {
        &mut self.core
    }
    fn needs_arp(&self) -> bool {
        false
    }
    fn send(
        &mut self,
        me: ObjectId,
        sim: &mut Simulation,
        packet: Packet,
        _to: Mac48Address,
        protocol: u16,
    ) -> bool {
        let now = sim.now();
        self.core.mac_tx.fire(now, &packet);
        let address = self.core.address;
        // Delivered in a new event, as ns-3 does, so the sender's call returns first.
        sim.schedule(Time::ZERO, move |s| {
            deliver_up(
                s,
                Received {
                    device: me,
                    packet,
                    protocol,
                    from: address,
                    to: address,
                    packet_type: PacketType::Host,
                },
            )
        })
        .expect("zero delay");
        true
    }
}
