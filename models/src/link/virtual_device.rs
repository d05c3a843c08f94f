//! `ns3::VirtualNetDevice`: a net device whose link is a function. What the node's stack sends
//! through it goes to its send handler (an object and a function, as the EPC's PGW takes the
//! packets of its TUN device to tunnel them); what the handler injects with [`receive`] comes up
//! the stack as if it had arrived on a link.
//!
//! ```
//! use iodsim_core::{ObjectId, Simulation};
//! use iodsim_models::link::virtual_device::{set_send_handler, VirtualNetDevice};
//! use iodsim_models::link::NetDevice;
//! use iodsim_models::network::{Mac48Address, Packet, PacketUids};
//!
//! fn tunnel(sim: &mut Simulation, _owner: ObjectId, packet: Packet, _protocol: u16) -> bool {
//!     packet.len() <= 30000
//! }
//! let mut sim = Simulation::with_seed(1, 1);
//! let tun = sim.create::<VirtualNetDevice>().unwrap().id();
//! set_send_handler(&mut sim, tun, tun, tunnel).unwrap();
//! let p = Packet::zeros(&mut PacketUids::default(), 100);
//! let sent = sim.with_as::<dyn NetDevice, _>(tun, |d, s| d.send(tun, s, p, Mac48Address::BROADCAST, 0x0800));
//! assert_eq!(sent, Ok(true));
//! ```

use super::{deliver_up, DeviceCore, NetDevice, PacketType, Received};
use crate::network::{Mac48Address, Packet};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, Object, ObjectError, ObjectId, ObjectType, Simulation};

/// What a virtual device calls with each packet its node sends: the handler's object, the
/// packet (network header first) and its EtherType; false drops it.
pub type SendHandler = fn(&mut Simulation, ObjectId, Packet, u16) -> bool;

/// A net device without a link (ns-3 `VirtualNetDevice`): no ARP, one hop, a send handler.
#[derive(Debug, Default)]
pub struct VirtualNetDevice {
    core: DeviceCore,
    handler: Option<(ObjectId, SendHandler)>,
}

impl Object for VirtualNetDevice {}

impl ObjectType for VirtualNetDevice {
    const NAME: &'static str = "ns3::VirtualNetDevice";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A net device whose link is a function (the EPC's TUN device).")
            .group("Network")
            .parent::<dyn NetDevice>()
            .implements::<dyn NetDevice>(|d| d, |d| d)
            .declare(|t| super::mtu_attribute(t, 1500))
    }
}
register_type!(VirtualNetDevice);

impl NetDevice for VirtualNetDevice {
    fn core(&self) -> &DeviceCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut DeviceCore {
        &mut self.core
    }
    fn needs_arp(&self) -> bool {
        false
    }
    fn is_broadcast(&self) -> bool {
        false
    }
    fn send(
        &mut self,
        _me: ObjectId,
        sim: &mut Simulation,
        packet: Packet,
        _to: Mac48Address,
        protocol: u16,
    ) -> bool {
        let now = sim.now();
        if packet.len() > usize::from(self.core.mtu) {
            self.core.mac_tx_drop.fire(now, &packet);
            return false;
        }
        self.core.mac_tx.fire(now, &packet);
        match self.handler {
            Some((owner, handler)) => handler(sim, owner, packet, protocol),
            None => false,
        }
    }
}

/// Makes `handler` (with `owner`) take what `device` sends.
pub fn set_send_handler(
    sim: &mut Simulation,
    device: ObjectId,
    owner: ObjectId,
    handler: SendHandler,
) -> Result<(), ObjectError> {
    sim.get_mut::<VirtualNetDevice>(device)?.handler = Some((owner, handler));
    Ok(())
}

/// A packet arrives on `device` (ns-3 `VirtualNetDevice::Receive`) and goes up its node's
/// stack, addressed to the host.
pub fn receive(sim: &mut Simulation, device: ObjectId, packet: Packet, protocol: u16) {
    let now = sim.now();
    let Ok(d) = sim.get_mut::<VirtualNetDevice>(device) else { return };
    d.core.mac_rx.fire(now, &packet);
    let address = d.core.address;
    let rx = Received { device, packet, protocol, from: address, to: address, packet_type: PacketType::Host };
    deliver_up(sim, rx);
}
