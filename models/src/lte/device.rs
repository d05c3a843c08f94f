//! The LTE network devices (`ns3::LteEnbNetDevice`, `ns3::LteUeNetDevice`) and their component
//! carriers (`ns3::ComponentCarrierEnb`, `ns3::ComponentCarrierUe`), through which ns-3's paths
//! reach the PHY, MAC and scheduler:
//! `/NodeList/*/DeviceList/*/$ns3::LteUeNetDevice/ComponentCarrierMapUe/0/LteUePhy/TxPower`,
//! `/NodeList/*/DeviceList/*/$ns3::LteEnbNetDevice/ComponentCarrierMap/0/FfMacScheduler/HarqEnabled`.
//! One carrier per device (no carrier aggregation).

use super::tft::{Direction, TftClassifier};
use crate::link::{deliver_up, DeviceCore, NetDevice, PacketType, Received};
use crate::network::{Mac48Address, Packet};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, AttrKind, Object, ObjectId, ObjectType, Simulation, Unit};
use std::collections::BTreeMap;

/// An eNB's carrier: its PHY, MAC and scheduler.
#[derive(Debug, Default)]
pub struct ComponentCarrierEnb {
    pub(crate) phy: Option<ObjectId>,
    pub(crate) mac: Option<ObjectId>,
    pub(crate) scheduler: Option<ObjectId>,
}

impl Object for ComponentCarrierEnb {}

impl ObjectType for ComponentCarrierEnb {
    const NAME: &'static str = "ns3::ComponentCarrierEnb";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("An eNB's component carrier.")
            .group("Lte")
            .pointer("LteEnbPhy", "The PHY.", "ns3::LteEnbPhy", |c| c.phy, |c, v| c.phy = v)
            .pointer("LteEnbMac", "The MAC.", "ns3::LteEnbMac", |c| c.mac, |c, v| c.mac = v)
            .pointer(
                "FfMacScheduler",
                "The scheduler.",
                "ns3::FfMacScheduler",
                |c| c.scheduler,
                |c, v| c.scheduler = v,
            )
    }
}
register_type!(ComponentCarrierEnb);

/// A UE's carrier: its PHY and MAC.
#[derive(Debug, Default)]
pub struct ComponentCarrierUe {
    pub(crate) phy: Option<ObjectId>,
    pub(crate) mac: Option<ObjectId>,
}

impl Object for ComponentCarrierUe {}

impl ObjectType for ComponentCarrierUe {
    const NAME: &'static str = "ns3::ComponentCarrierUe";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A UE's component carrier.")
            .group("Lte")
            .pointer("LteUePhy", "The PHY.", "ns3::LteUePhy", |c| c.phy, |c, v| c.phy = v)
            .pointer("LteUeMac", "The MAC.", "ns3::LteUeMac", |c| c.mac, |c, v| c.mac = v)
    }
}
register_type!(ComponentCarrierUe);

/// The eNB device.
#[derive(Debug)]
pub struct LteEnbNetDevice {
    core: DeviceCore,
    pub(crate) carriers: Vec<ObjectId>,
    pub(crate) cell_id: u16,
    pub(crate) dl_bandwidth: u16,
    pub(crate) ul_bandwidth: u16,
    pub(crate) dl_earfcn: u32,
    pub(crate) ul_earfcn: u32,
    pub(crate) rrc: Option<ObjectId>,
    pub(crate) anr: Option<ObjectId>,
}

impl Default for LteEnbNetDevice {
    fn default() -> Self {
        LteEnbNetDevice {
            core: DeviceCore::default(),
            carriers: Vec::new(),
            cell_id: 0,
            dl_bandwidth: 25,
            ul_bandwidth: 25,
            dl_earfcn: 100,
            ul_earfcn: 18100,
            rrc: None,
            anr: None,
        }
    }
}

impl Object for LteEnbNetDevice {}

/// The bandwidths E-UTRA defines (resource blocks).
pub const BANDWIDTHS: [u16; 6] = [6, 15, 25, 50, 75, 100];

fn bandwidth_kind() -> AttrKind {
    AttrKind::uint16(Unit::Dimensionless).min(6.0).max(100.0)
}

impl ObjectType for LteEnbNetDevice {
    const NAME: &'static str = "ns3::LteEnbNetDevice";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("An eNB's LTE interface.")
            .group("Lte")
            .parent::<dyn NetDevice>()
            .implements::<dyn NetDevice>(|d| d, |d| d)
            .declare(|t| crate::link::mtu_attribute(t, 30000))
            .attr(
                "DlBandwidth",
                "Downlink bandwidth (resource blocks: 6, 15, 25, 50, 75 or 100).",
                bandwidth_kind(),
                25u16,
                |d| d.dl_bandwidth,
                |d, v| d.dl_bandwidth = v,
            )
            .attr(
                "UlBandwidth",
                "Uplink bandwidth (resource blocks: 6, 15, 25, 50, 75 or 100).",
                bandwidth_kind(),
                25u16,
                |d| d.ul_bandwidth,
                |d, v| d.ul_bandwidth = v,
            )
            .attr(
                "DlEarfcn",
                "Downlink E-UTRA channel number (3GPP TS 36.101).",
                AttrKind::uint32(Unit::Dimensionless).max(262143.0),
                100u32,
                |d| d.dl_earfcn,
                |d, v| d.dl_earfcn = v,
            )
            .attr(
                "UlEarfcn",
                "Uplink E-UTRA channel number (3GPP TS 36.101).",
                AttrKind::uint32(Unit::Dimensionless).min(18000.0).max(262143.0),
                18100u32,
                |d| d.ul_earfcn,
                |d, v| d.ul_earfcn = v,
            )
            .attr_read_only("CellId", "The cell's identity.", AttrKind::uint16(Unit::Dimensionless), |d| {
                d.cell_id
            })
            .pointer("LteEnbRrc", "The RRC.", "ns3::LteEnbRrc", |d| d.rrc, |d, v| d.rrc = v)
            .pointer(
                "LteAnr",
                "The automatic neighbour relation (none when disabled).",
                "ns3::LteAnr",
                |d| d.anr,
                |d, v| d.anr = v,
            )
            .object_vec("ComponentCarrierMap", "The component carriers.", "ns3::ComponentCarrierEnb", |d| {
                &d.carriers
            })
    }
}
register_type!(LteEnbNetDevice);

impl NetDevice for LteEnbNetDevice {
    fn core(&self) -> &DeviceCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut DeviceCore {
        &mut self.core
    }
    /// IP packets travel over the EPC's bearers (not yet built): refused.
    fn send(&mut self, _: ObjectId, _: &mut Simulation, _: Packet, _: Mac48Address, _: u16) -> bool {
        false
    }
    fn needs_arp(&self) -> bool {
        false
    }
}

impl LteEnbNetDevice {
    /// The cell's identity (from 1 in installation order).
    pub fn cell_id(&self) -> u16 {
        self.cell_id
    }
    /// The carrier's objects (PHY, MAC, scheduler) in the simulation.
    pub fn carrier(&self) -> Option<ObjectId> {
        self.carriers.first().copied()
    }
}

/// The UE device.
#[derive(Debug)]
pub struct LteUeNetDevice {
    core: DeviceCore,
    pub(crate) carriers: Vec<ObjectId>,
    pub(crate) imsi: u64,
    pub(crate) dl_earfcn: u32,
    pub(crate) enb: Option<ObjectId>,
    pub(crate) rrc: Option<ObjectId>,
    pub(crate) nas: Option<ObjectId>,
    /// The uplink TFTs of the EPS bearers carried over the EPC, and each bearer's PDCP.
    pub(crate) tfts: TftClassifier,
    pub(crate) bearer_pdcps: BTreeMap<u8, ObjectId>,
}

impl Default for LteUeNetDevice {
    fn default() -> Self {
        LteUeNetDevice {
            core: DeviceCore::default(),
            carriers: Vec::new(),
            imsi: 0,
            dl_earfcn: 100,
            enb: None,
            rrc: None,
            nas: None,
            tfts: TftClassifier::default(),
            bearer_pdcps: BTreeMap::new(),
        }
    }
}

impl Object for LteUeNetDevice {}

impl ObjectType for LteUeNetDevice {
    const NAME: &'static str = "ns3::LteUeNetDevice";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A UE's LTE interface.")
            .group("Lte")
            .parent::<dyn NetDevice>()
            .implements::<dyn NetDevice>(|d| d, |d| d)
            .declare(|t| crate::link::mtu_attribute(t, 30000))
            .attr_read_only(
                "Imsi",
                "The subscriber's identity (from 1 in installation order).",
                AttrKind::uint(Unit::Dimensionless),
                |d| d.imsi,
            )
            .attr(
                "DlEarfcn",
                "Downlink E-UTRA channel number the UE searches for cells on.",
                AttrKind::uint32(Unit::Dimensionless).max(262143.0),
                100u32,
                |d| d.dl_earfcn,
                |d, v| d.dl_earfcn = v,
            )
            .pointer("LteUeRrc", "The RRC.", "ns3::LteUeRrc", |d| d.rrc, |d, v| d.rrc = v)
            .pointer("EpcUeNas", "The NAS.", "ns3::EpcUeNas", |d| d.nas, |d, v| d.nas = v)
            .pointer(
                "TargetEnb",
                "The eNB the UE is attached to.",
                "ns3::LteEnbNetDevice",
                |d| d.enb,
                |d, v| d.enb = v,
            )
            .object_vec("ComponentCarrierMapUe", "The component carriers.", "ns3::ComponentCarrierUe", |d| {
                &d.carriers
            })
    }
}
register_type!(LteUeNetDevice);

impl NetDevice for LteUeNetDevice {
    fn core(&self) -> &DeviceCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut DeviceCore {
        &mut self.core
    }
    /// An IPv4 packet goes on the EPS bearer its uplink TFTs pick (ns-3's `EpcUeNas::Send`),
    /// into that bearer's PDCP; without a matching bearer it is dropped.
    fn send(
        &mut self,
        _: ObjectId,
        sim: &mut Simulation,
        packet: Packet,
        _: Mac48Address,
        protocol: u16,
    ) -> bool {
        let now = sim.now();
        let pdcp = (protocol == crate::network::headers::ether_type::IPV4)
            .then(|| self.tfts.classify(&packet, Direction::Uplink))
            .flatten()
            .and_then(|bearer| self.bearer_pdcps.get(&bearer).copied());
        let Some(pdcp) = pdcp else {
            self.core.mac_tx_drop.fire(now, &packet);
            return false;
        };
        self.core.mac_tx.fire(now, &packet);
        super::pdcp::transmit(sim, pdcp, packet)
    }
    fn needs_arp(&self) -> bool {
        false
    }
}

/// A downlink SDU out of one of the UE's EPC bearers (their PDCPs' upper sink): up the UE
/// device's IPv4 stack.
pub(crate) fn ue_ip_up(sim: &mut Simulation, device: ObjectId, packet: Packet) {
    let now = sim.now();
    let Ok(d) = sim.get_mut::<LteUeNetDevice>(device) else { return };
    d.core.mac_rx.fire(now, &packet);
    let address = d.core.address;
    let protocol = crate::network::headers::ether_type::IPV4;
    let rx = Received { device, packet, protocol, from: address, to: address, packet_type: PacketType::Host };
    deliver_up(sim, rx);
}

impl LteUeNetDevice {
    /// The subscriber's identity.
    pub fn imsi(&self) -> u64 {
        self.imsi
    }
    /// The carrier's objects (PHY, MAC).
    pub fn carrier(&self) -> Option<ObjectId> {
        self.carriers.first().copied()
    }
}
