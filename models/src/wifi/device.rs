//! `ns3::WifiNetDevice`: a node's Wi-Fi interface, made of a PHY, a MAC and a remote station
//! manager, each a separate object reachable by config path
//! (`/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Phy/TxPowerStart`,
//! `.../Mac/Ssid`, `.../RemoteStationManager/RtsCtsThreshold`), and [`install_wifi`], the
//! helper that builds them (ns-3's `WifiHelper`, `YansWifiPhyHelper` and `WifiMacHelper` in one
//! call).
//!
//! ```
//! use iodsim_core::Simulation;
//! use iodsim_models::node::NodeContainer;
//! use iodsim_models::wifi::{install_wifi, WifiConfig, WifiPhyStandard, YansWifiChannel};
//!
//! let mut sim = Simulation::new();
//! let nodes = NodeContainer::create(&mut sim, 2).unwrap();
//! for &n in nodes.ids() {
//!     let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
//!     sim.aggregate(n, m).unwrap();
//! }
//! let channel = YansWifiChannel::create_default(&mut sim).unwrap();
//! let cfg = WifiConfig::new("802.11a".parse::<WifiPhyStandard>().unwrap(), "ns3::AdhocWifiMac");
//! let devices = install_wifi(&mut sim, nodes.ids(), channel, &cfg).unwrap();
//! assert_eq!(devices.len(), 2);
//! ```

use super::channel::YansWifiChannel;
use super::mac::{self, Delivery, MacWiring, WifiMac};
use super::manager::WifiRemoteStationManager;
use super::mode::check_mode;
use super::phy::{self, ThresholdPreambleDetectionModel, YansWifiPhy};
use super::standard::{WifiPhyStandard, WifiStandard};
use crate::link::{add_device, deliver_up, DeviceCore, NetDevice, PacketType, Received};
use crate::mobility::MobilityModel;
use crate::network::headers::LlcSnapHeader;
use crate::network::{Mac48Address, Packet};
use iodsim_core::registry::{FactoryError, TypeBuilder};
use iodsim_core::{
    register_type, AttrInput, AttrValue, Object, ObjectError, ObjectId, ObjectType, Simulation,
};
use std::fmt;

/// A Wi-Fi network device.
#[derive(Debug, Default)]
pub struct WifiNetDevice {
    core: DeviceCore,
    phy: Option<ObjectId>,
    mac: Option<ObjectId>,
    manager: Option<ObjectId>,
}

impl Object for WifiNetDevice {}

impl ObjectType for WifiNetDevice {
    const NAME: &'static str = "ns3::WifiNetDevice";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A Wi-Fi interface: PHY, MAC and remote station manager.")
            .group("Wifi")
            .parent::<dyn NetDevice>()
            .implements::<dyn NetDevice>(|d| d, |d| d)
            .declare(|t| crate::link::mtu_attribute(t, 2296))
            .pointer("Phy", "The PHY.", "ns3::YansWifiPhy", |d| d.phy, |d, v| d.phy = v)
            .pointer("Mac", "The MAC.", "ns3::WifiMac", |d| d.mac, |d, v| d.mac = v)
            .pointer(
                "RemoteStationManager",
                "The remote station manager.",
                "ns3::WifiRemoteStationManager",
                |d| d.manager,
                |d, v| d.manager = v,
            )
    }
}
register_type!(WifiNetDevice);

impl WifiNetDevice {
    /// The PHY.
    pub fn phy(&self) -> Option<ObjectId> {
        self.phy
    }
    /// The MAC.
    pub fn mac(&self) -> Option<ObjectId> {
        self.mac
    }
    /// The remote station manager.
    pub fn manager(&self) -> Option<ObjectId> {
        self.manager
    }
}

impl NetDevice for WifiNetDevice {
    fn core(&self) -> &DeviceCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut DeviceCore {
        &mut self.core
    }

    fn send(
        &mut self,
        _me: ObjectId,
        sim: &mut Simulation,
        mut packet: Packet,
        to: Mac48Address,
        protocol: u16,
    ) -> bool {
        let now = sim.now();
        let Some(mac) = self.mac else {
            self.core.mac_tx_drop.fire(now, &packet);
            return false;
        };
        if packet.len() > usize::from(self.core.mtu) {
            self.core.mac_tx_drop.fire(now, &packet);
            return false;
        }
        packet.push_header(&LlcSnapHeader { ether_type: protocol });
        self.core.mac_tx.fire(now, &packet);
        match mac::enqueue(sim, mac, packet.clone(), self.core.address, to) {
            Ok(()) => true,
            Err(_) => {
                self.core.mac_tx_drop.fire(now, &packet);
                false
            }
        }
    }
}

/// The MAC hands a data frame up: remove LLC/SNAP, pass it to the node's handlers.
fn forward_up(sim: &mut Simulation, device: ObjectId, mut d: Delivery) {
    let now = sim.now();
    let Ok(dev) = sim.get_mut::<WifiNetDevice>(device) else { return };
    let Ok(llc) = d.packet.pop_header::<LlcSnapHeader>() else {
        dev.core.rx_drop.fire(now, &d.packet);
        return;
    };
    dev.core.mac_rx.fire(now, &d.packet);
    let packet_type = PacketType::classify(d.to, dev.core.address);
    let rx =
        Received { device, packet: d.packet, protocol: llc.ether_type, from: d.from, to: d.to, packet_type };
    deliver_up(sim, rx);
}

/// What [`install_wifi`] builds on each node: the standard, and the types and attributes of the
/// PHY (always `ns3::YansWifiPhy`), MAC and station manager.
#[derive(Clone, Debug)]
pub struct WifiConfig {
    /// The standard and band.
    pub standard: WifiPhyStandard,
    /// PHY attributes.
    pub phy_attributes: Vec<(String, AttrValue)>,
    /// MAC type (`ns3::ApWifiMac`, `ns3::StaWifiMac`, `ns3::AdhocWifiMac`).
    pub mac_type: String,
    /// MAC attributes.
    pub mac_attributes: Vec<(String, AttrValue)>,
    /// Station manager type.
    pub manager_type: String,
    /// Station manager attributes.
    pub manager_attributes: Vec<(String, AttrValue)>,
}

impl WifiConfig {
    /// `standard` with a `mac_type` MAC, default PHY attributes and the station manager of
    /// ns-3's `WifiHelper`, `ns3::IdealWifiManager` (IoD-Sim's scenarios always name theirs).
    pub fn new(standard: WifiPhyStandard, mac_type: &str) -> WifiConfig {
        WifiConfig {
            standard,
            phy_attributes: Vec::new(),
            mac_type: mac_type.to_string(),
            mac_attributes: Vec::new(),
            manager_type: super::manager::IdealWifiManager::NAME.to_string(),
            manager_attributes: Vec::new(),
        }
    }

    /// Adds a MAC attribute.
    pub fn mac_attr(mut self, name: &str, v: impl Into<AttrValue>) -> WifiConfig {
        self.mac_attributes.push((name.to_string(), v.into()));
        self
    }
    /// Adds a PHY attribute.
    pub fn phy_attr(mut self, name: &str, v: impl Into<AttrValue>) -> WifiConfig {
        self.phy_attributes.push((name.to_string(), v.into()));
        self
    }
    /// Sets the station manager and its attributes.
    pub fn manager(mut self, type_name: &str, attrs: Vec<(String, AttrValue)>) -> WifiConfig {
        self.manager_type = type_name.to_string();
        self.manager_attributes = attrs;
        self
    }
}

/// Why Wi-Fi devices could not be installed.
#[derive(Clone, Debug, PartialEq)]
pub enum WifiInstallError {
    /// An object could not be created (unknown type, bad attribute).
    Factory(FactoryError),
    /// A node, channel or model cannot be reached.
    Object(ObjectError),
    /// The node has no mobility model.
    NoMobility(ObjectId),
    /// A mode of the station manager does not exist for the standard.
    Mode {
        /// The attribute (`DataMode`, `ControlMode`, `NonUnicastMode`).
        attribute: &'static str,
        /// Why.
        reason: String,
    },
    /// The PHY could not be configured (channel settings) or attached.
    Phy(String),
    /// The station manager cannot serve the standard.
    Manager(String),
}

impl fmt::Display for WifiInstallError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WifiInstallError::Factory(e) => write!(f, "{e}"),
            WifiInstallError::Object(e) => write!(f, "{e}"),
            WifiInstallError::NoMobility(n) => {
                write!(f, "node {n} has no mobility model; a Wi-Fi PHY needs one")
            }
            WifiInstallError::Mode { attribute, reason } => write!(f, "{attribute}: {reason}"),
            WifiInstallError::Phy(s) | WifiInstallError::Manager(s) => f.write_str(s),
        }
    }
}

impl std::error::Error for WifiInstallError {}

impl From<FactoryError> for WifiInstallError {
    fn from(e: FactoryError) -> Self {
        WifiInstallError::Factory(e)
    }
}
impl From<ObjectError> for WifiInstallError {
    fn from(e: ObjectError) -> Self {
        WifiInstallError::Object(e)
    }
}

fn inputs(attrs: &[(String, AttrValue)]) -> Vec<(&str, AttrInput<'_>)> {
    attrs.iter().map(|(k, v)| (k.as_str(), AttrInput::from(v.clone()))).collect()
}

impl YansWifiChannel {
    /// A channel with ns-3's `YansWifiChannelHelper::Default()` models: log-distance loss
    /// (exponent 3, 46.6777 dB at 1 m) and constant-speed delay.
    pub fn create_default(sim: &mut Simulation) -> Result<ObjectId, FactoryError> {
        let loss = sim.create_by_name("ns3::LogDistancePropagationLossModel", &[])?;
        let delay = sim.create_by_name("ns3::ConstantSpeedPropagationDelayModel", &[])?;
        YansWifiChannel::with_models(sim, loss, delay)
    }
}

/// Installs one Wi-Fi device on each node, all on `channel` (ns-3 `WifiHelper::Install`).
/// Returns the devices in node order. The MAC gets `QosSupported` for 802.11n/ac/ax unless the
/// configuration sets it; the station manager's modes are checked against the standard.
pub fn install_wifi(
    sim: &mut Simulation,
    nodes: &[ObjectId],
    channel: ObjectId,
    cfg: &WifiConfig,
) -> Result<Vec<ObjectId>, WifiInstallError> {
    let mut devices = Vec::with_capacity(nodes.len());
    for &node in nodes {
        devices.push(install_one(sim, node, channel, cfg)?);
    }
    Ok(devices)
}

fn install_one(
    sim: &mut Simulation,
    node: ObjectId,
    channel: ObjectId,
    cfg: &WifiConfig,
) -> Result<ObjectId, WifiInstallError> {
    let mobility = sim.find_aggregate::<dyn MobilityModel>(node).ok_or(WifiInstallError::NoMobility(node))?;
    let standard = cfg.standard;
    if cfg.manager_type == super::minstrel::MinstrelWifiManager::NAME
        && matches!(standard.standard(), WifiStandard::N | WifiStandard::Ac | WifiStandard::Ax)
    {
        return Err(WifiInstallError::Manager(format!(
            "{} handles the non-HT standards (802.11a/b/g/p); ns-3 refuses it on {standard} devices: use ns3::MinstrelHtWifiManager there",
            cfg.manager_type
        )));
    }
    let manager = sim.create_by_name(&cfg.manager_type, &inputs(&cfg.manager_attributes))?;
    let detection = sim.create::<ThresholdPreambleDetectionModel>()?.id();
    // ns-3's YansWifiPhyHelper default.
    let error_model = sim.create_by_name("ns3::TableBasedErrorRateModel", &[])?;
    let phy = sim.create_with::<YansWifiPhy>(&inputs(&cfg.phy_attributes))?.id();
    let qos = matches!(standard.standard(), WifiStandard::N | WifiStandard::Ac | WifiStandard::Ax);
    let mut mac_attrs = inputs(&cfg.mac_attributes);
    if !cfg.mac_attributes.iter().any(|(k, _)| k == "QosSupported") {
        mac_attrs.push(("QosSupported", qos.into()));
    }
    let mac = sim.create_by_name(&cfg.mac_type, &mac_attrs)?;
    sim.get_as::<dyn WifiMac>(mac)?;
    // Created through the factory, so that its attributes (Mtu) take their defaults and
    // `Config::set_default` values.
    let device = sim.create::<WifiNetDevice>()?.id();
    let d = sim.get_mut::<WifiNetDevice>(device)?;
    (d.phy, d.mac, d.manager) = (Some(phy), Some(mac), Some(manager));
    add_device(sim, node, device)?;
    let address = sim.get::<WifiNetDevice>(device)?.core.address;
    let p = sim.get_mut::<YansWifiPhy>(phy)?;
    p.set_owner(Some(node), Some(device), mobility);
    p.set_default_models(detection, error_model);
    let operating =
        phy::configure(sim, phy, standard, channel).map_err(|e| WifiInstallError::Phy(e.to_string()))?;
    let p = sim.get::<YansWifiPhy>(phy)?;
    let (phy_standard, gi, streams) =
        (p.standard(), if p.short_guard_interval() { 400 } else { 800 }, p.max_tx_streams());
    // Against the band the channel settings chose, not the standard's default one.
    check_manager_modes(sim, manager, &phy_standard)?;
    let core = sim.get_as_mut::<dyn WifiRemoteStationManager>(manager)?.core_mut();
    core.standard = Some(phy_standard);
    core.width_mhz = operating.width_mhz;
    core.gi_ns = gi;
    core.max_streams = streams;
    core.phy = Some(phy);
    mac::wire(
        sim,
        mac,
        MacWiring { phy, manager, device, deliver: forward_up, address, standard: phy_standard },
    )?;
    Ok(device)
}

/// The manager's configured modes must exist for the standard (the reference aborts mid-run).
fn check_manager_modes(
    sim: &Simulation,
    manager: ObjectId,
    standard: &WifiPhyStandard,
) -> Result<(), WifiInstallError> {
    for (attribute, mode) in sim.get_as::<dyn WifiRemoteStationManager>(manager)?.configured_modes() {
        check_mode(mode, standard).map_err(|reason| WifiInstallError::Mode { attribute, reason })?;
    }
    Ok(())
}
