//! The protocol stacks of a scenario (`phyLayer`, `macLayer`, `networkLayer`, used by index in
//! lock-step, spec §1.5–1.8) and the net devices entities put on them (§1.9.1, §2.2–2.3).
//!
//! A Wi-Fi stack is one `ns3::YansWifiChannel` with the layer's loss and delay models, the PHY
//! attributes and standard of the layer, the station manager of the MAC layer at the same index,
//! and an IPv4 address pool. Each `wifi` net device becomes one `ns3::WifiNetDevice` on the
//! stack's channel, with the MAC type and *all* the attributes the device names (the reference
//! applies them only when there is exactly one), the layer's `ssid` unless the device sets
//! `Ssid` (the reference ignores `macLayer[].ssid`), the next address of the pool, and a default
//! route to the layer's gateway unless it got the gateway's address.

use super::diagnostics::{show, Diagnostics};
use super::model::factory;
use iodsim_core::attribute::{AttrInput, AttrValue, ObjectFactory};
use iodsim_core::{ObjectId, Simulation};
use iodsim_models::internet::{
    add_address, add_interface, add_route, install_internet_stack, ipv4_of, Route,
};
use iodsim_models::link::install_csma;
use iodsim_models::network::{Ipv4Address, Ipv4Mask};
use iodsim_models::wifi::{
    check_mode, install_wifi, WifiConfig, WifiInstallError, WifiMode, WifiPhyStandard, YansWifiChannel,
};
use serde_json::Value;

/// One `phyLayer` entry.
enum Phy {
    Wifi {
        standard: WifiPhyStandard,
        attributes: Vec<(String, AttrValue)>,
        channel: ObjectId,
    },
    /// A layer iodsim does not build (LTE, refused with an error already), or a broken one.
    Other,
}

/// One `macLayer` entry.
#[derive(Default)]
struct Mac {
    ssid: Option<String>,
    manager: Option<ObjectFactory>,
}

/// One `networkLayer` entry and its address pool.
struct Net {
    network: Ipv4Address,
    mask: Ipv4Mask,
    gateway: Ipv4Address,
    /// Host number of the next address.
    next: u32,
}

/// A Wi-Fi device as the results need it (trace file names).
#[derive(Clone, Debug)]
pub struct WifiDeviceInfo {
    /// The device.
    pub device: ObjectId,
    /// Its stack index.
    pub stack: usize,
    /// `drones`, `ZSPs` or `nodes`.
    pub group: &'static str,
    /// Index of the entity in its group.
    pub entity: usize,
    /// Index of the device in the entity's `netDevices`.
    pub index: usize,
}

/// The stacks of a scenario.
#[derive(Default)]
pub struct Stacks {
    phy: Vec<Phy>,
    mac: Vec<Option<Mac>>,
    net: Vec<Option<Net>>,
    /// The Wi-Fi devices installed, in installation order.
    pub wifi_devices: Vec<WifiDeviceInfo>,
    /// Per network layer, the node that got its gateway address.
    gateways: Vec<(usize, ObjectId)>,
    /// (layer, attribute) of the station-manager modes already reported as wrong: one error
    /// per setting, not one more per device.
    bad_modes: Vec<(usize, String)>,
}

impl Stacks {
    /// Reads the three layer arrays and builds the Wi-Fi channels.
    pub fn read(d: &mut Diagnostics, sim: &mut Simulation, doc: &Value) -> Stacks {
        let mut s = Stacks::default();
        for (i, layer) in d.array(doc, "", "phyLayer", true).iter().enumerate() {
            let phy = read_phy(d, sim, layer, &format!("/phyLayer/{i}"));
            s.phy.push(phy);
        }
        for (i, layer) in d.array(doc, "", "macLayer", true).iter().enumerate() {
            let mac = read_mac(d, sim, layer, &format!("/macLayer/{i}"));
            s.mac.push(mac);
        }
        for (i, layer) in d.array(doc, "", "networkLayer", false).iter().enumerate() {
            let net = read_net(d, layer, &format!("/networkLayer/{i}"));
            s.net.push(net);
        }
        s.check_modes(d);
        s
    }

    /// The station manager's modes must exist for the standard of the PHY layer at its index.
    fn check_modes(&mut self, d: &mut Diagnostics) {
        for (k, mac) in self.mac.iter().enumerate() {
            let (Some(Mac { manager: Some(f), .. }), Some(Phy::Wifi { standard, .. })) =
                (mac, self.phy.get(k))
            else {
                continue;
            };
            for (i, (name, value)) in f.values.iter().enumerate() {
                let AttrValue::Custom(c) = value else { continue };
                let Some(mode) = c.downcast_ref::<WifiMode>() else { continue };
                if let Err(e) = check_mode(*mode, standard) {
                    d.error(
                        format!("/macLayer/{k}/remoteStationManager/attributes/{i}/value"),
                        format!("{name}: {e} (phyLayer {k} is {standard})"),
                    );
                    self.bad_modes.push((k, name.to_string()));
                }
            }
        }
    }

    /// Installs the net devices of the entity at `at` on `node`.
    pub fn install_devices(
        &mut self,
        d: &mut Diagnostics,
        sim: &mut Simulation,
        node: ObjectId,
        e: &Value,
        at: &str,
        (group, entity): (&'static str, usize),
    ) {
        for (i, dev) in d.array(e, at, "netDevices", false).iter().enumerate() {
            let ptr = format!("{at}/netDevices/{i}");
            match d.string(dev, &ptr, "type", true) {
                Some("wifi") => {
                    if let Some((device, stack)) = self.wifi_device(d, sim, node, dev, &ptr) {
                        self.wifi_devices.push(WifiDeviceInfo { device, stack, group, entity, index: i });
                    }
                }
                Some("lte") => d.error(
                    format!("{ptr}/type"),
                    "net device type \"lte\" is not supported yet: iodsim does not model LTE yet",
                ),
                Some("simple") => {}
                Some(t) => d.error(
                    format!("{ptr}/type"),
                    format!("unknown net device type {t:?}; expected \"wifi\", \"lte\" or \"simple\""),
                ),
                None => {}
            }
        }
    }

    fn wifi_device(
        &mut self,
        d: &mut Diagnostics,
        sim: &mut Simulation,
        node: ObjectId,
        dev: &Value,
        at: &str,
    ) -> Option<(ObjectId, usize)> {
        let k = stack_index(d, dev, at, self.phy.len())?;
        let mac = d.member(dev, at, "macLayer", true)?;
        let f = factory(d, sim.registry(), mac, &format!("{at}/macLayer"), "ns3::WifiMac")?;
        let Some(Phy::Wifi { standard, attributes, channel }) = self.phy.get(k) else {
            d.error(format!("{at}/networkLayer"), format!("phyLayer {k} is not a Wi-Fi layer"));
            return None;
        };
        let mut cfg = WifiConfig::new(*standard, f.type_name);
        cfg.phy_attributes = attributes.clone();
        cfg.mac_attributes = f.values.iter().map(|(n, v)| (n.to_string(), v.clone())).collect();
        let layer = self.mac.get(k).and_then(Option::as_ref);
        if let Some(ssid) = layer.and_then(|m| m.ssid.clone()) {
            if !cfg.mac_attributes.iter().any(|(n, _)| n == "Ssid") {
                cfg.mac_attributes.push(("Ssid".into(), AttrValue::String(ssid)));
            }
        }
        match layer.and_then(|m| m.manager.as_ref()) {
            Some(m) => {
                cfg.manager_type = m.type_name.to_string();
                cfg.manager_attributes = m.values.iter().map(|(n, v)| (n.to_string(), v.clone())).collect();
            }
            None => {
                d.error(format!("{at}/networkLayer"), format!("macLayer {k} is not a Wi-Fi layer"));
                return None;
            }
        }
        let device = match install_wifi(sim, &[node], *channel, &cfg) {
            Ok(devs) => devs[0],
            Err(WifiInstallError::Mode { attribute, reason }) => {
                // A mode of the layer's own attributes was reported at its path; one from
                // staticNs3Config is reported at the first device that gets it.
                if !self.bad_modes.iter().any(|(l, a)| *l == k && a == attribute) {
                    d.error(at, format!("{attribute}: {reason} (set by staticNs3Config or macLayer {k})"));
                    self.bad_modes.push((k, attribute.to_string()));
                }
                return None;
            }
            Err(e) => {
                d.error(at, e.to_string());
                return None;
            }
        };
        self.ipv4(d, sim, node, device, k, at);
        Some((device, k))
    }

    /// The next address of pool `k` on `device`, and the default route to the gateway.
    fn ipv4(
        &mut self,
        d: &mut Diagnostics,
        sim: &mut Simulation,
        node: ObjectId,
        device: ObjectId,
        k: usize,
        at: &str,
    ) {
        let Some(Some(net)) = self.net.get_mut(k) else {
            d.error(format!("{at}/networkLayer"), format!("networkLayer {k} is not an IPv4 layer"));
            return;
        };
        let host_bits = !net.mask.bits();
        if net.next >= host_bits {
            d.error(
                format!("{at}/networkLayer"),
                format!(
                    "networkLayer {k} ({}/{}) has no address left for this device",
                    net.network, net.mask
                ),
            );
            return;
        }
        let address = Ipv4Address(net.network.0 + net.next);
        net.next += 1;
        let (mask, gateway) = (net.mask, net.gateway);
        let ip = match ipv4_of(sim, node) {
            Ok(ip) => ip,
            Err(_) => install_internet_stack(sim, node).expect("a node without a stack takes one"),
        };
        let interface = add_interface(sim, ip, device).expect("the stack was just looked up");
        add_address(sim, ip, interface, address, mask).expect("the stack was just looked up");
        if address != gateway {
            let route = Route {
                destination: Ipv4Address::ANY,
                mask: Ipv4Mask::default(),
                gateway,
                interface,
                metric: 0,
            };
            add_route(sim, ip, route).expect("the stack was just looked up");
        } else {
            self.gateways.push((k, node));
        }
    }

    /// The backbone ("Internet", spec §2.7): one CSMA bus (ns-3's `CsmaHelper` defaults:
    /// 4294967295 bit/s, no delay) with every remote and then, as the paper describes and the
    /// reference omits, the gateway node of every Wi-Fi network, addressed from 200.0.0.0/8 in
    /// that order; each remote gets a route to each Wi-Fi network through its gateway. No
    /// remote, no backbone. Returns the bus's devices.
    pub fn backbone(&self, sim: &mut Simulation, remotes: &[ObjectId]) -> Vec<ObjectId> {
        if remotes.is_empty() {
            return Vec::new();
        }
        let mut members = remotes.to_vec();
        for &(_, g) in &self.gateways {
            if !members.contains(&g) {
                members.push(g);
            }
        }
        let attrs: [(&str, AttrInput<'_>); 2] =
            [("DataRate", "4294967295bps".into()), ("Delay", "0s".into())];
        let (devices, _) = install_csma(sim, &members, &[], &attrs).expect("CSMA types are registered");
        let mask: Ipv4Mask = "255.0.0.0".parse().expect("a mask");
        let mut backbone_ip = Vec::with_capacity(members.len());
        for (i, (&node, &dev)) in members.iter().zip(&devices).enumerate() {
            let ip = ipv4_of(sim, node)
                .unwrap_or_else(|_| install_internet_stack(sim, node).expect("a node takes a stack"));
            let address = Ipv4Address(0xc800_0000 + i as u32 + 1);
            let interface = add_interface(sim, ip, dev).expect("the stack was just looked up");
            add_address(sim, ip, interface, address, mask).expect("the stack was just looked up");
            backbone_ip.push((ip, interface, address));
        }
        for &(ip, interface, _) in &backbone_ip[..remotes.len()] {
            for &(k, g) in &self.gateways {
                let Some(Some(net)) = self.net.get(k) else { continue };
                let Some(pos) = members.iter().position(|m| *m == g) else { continue };
                let gateway = backbone_ip[pos].2;
                let route = Route { destination: net.network, mask: net.mask, gateway, interface, metric: 0 };
                add_route(sim, ip, route).expect("the stack was just looked up");
            }
        }
        devices
    }
}

fn stack_index(d: &mut Diagnostics, dev: &Value, at: &str, layers: usize) -> Option<usize> {
    let v = d.member(dev, at, "networkLayer", true)?;
    match v.as_u64() {
        Some(k) if (k as usize) < layers => Some(k as usize),
        Some(k) => {
            d.error(
                format!("{at}/networkLayer"),
                format!("stack {k} does not exist: the file has {layers} phyLayer entries"),
            );
            None
        }
        None => {
            d.error(
                format!("{at}/networkLayer"),
                format!("expected a non-negative integer, got {}", show(v)),
            );
            None
        }
    }
}

fn read_phy(d: &mut Diagnostics, sim: &mut Simulation, layer: &Value, at: &str) -> Phy {
    match d.string(layer, at, "type", true) {
        Some("wifi") => read_wifi_phy(d, sim, layer, at).unwrap_or(Phy::Other),
        Some("lte") => {
            d.error(
                format!("{at}/type"),
                "phyLayer type \"lte\" is not supported yet: iodsim does not model LTE yet",
            );
            Phy::Other
        }
        Some("none") | None => Phy::Other,
        Some(t) => {
            d.error(
                format!("{at}/type"),
                format!("unknown phyLayer type {t:?}; expected \"wifi\", \"lte\" or \"none\""),
            );
            Phy::Other
        }
    }
}

fn read_wifi_phy(d: &mut Diagnostics, sim: &mut Simulation, layer: &Value, at: &str) -> Option<Phy> {
    let standard = d.string(layer, at, "standard", true).and_then(|s| match s.parse::<WifiPhyStandard>() {
        Ok(st) => Some(st),
        Err(e) => {
            d.error(format!("{at}/standard"), e.to_string());
            None
        }
    });
    // The attributes are those of the PHY: validated as a model object of ns3::YansWifiPhy.
    let attrs = d.member(layer, at, "attributes", true).cloned();
    let phy_object = serde_json::json!({ "name": "ns3::YansWifiPhy", "attributes": attrs.unwrap_or(Value::Array(vec![])) });
    let phy = factory(d, sim.registry(), &phy_object, at, "ns3::YansWifiPhy");
    let channel = d.member(layer, at, "channel", true)?;
    let cat = format!("{at}/channel");
    if !channel.is_object() {
        d.error(&cat, format!("expected an object, got {}", show(channel)));
        return None;
    }
    let delay = d.member(channel, &cat, "propagationDelayModel", true).and_then(|m| {
        factory(d, sim.registry(), m, &format!("{cat}/propagationDelayModel"), "ns3::PropagationDelayModel")
    });
    let loss = d.member(channel, &cat, "propagationLossModel", true).and_then(|m| {
        factory(d, sim.registry(), m, &format!("{cat}/propagationLossModel"), "ns3::PropagationLossModel")
    });
    let (standard, phy, delay, loss) = (standard?, phy?, delay?, loss?);
    let create = |sim: &mut Simulation, f: &ObjectFactory, what: &str| {
        sim.create_from_factory(f).map_err(|e| format!("{cat}/{what}: {e}"))
    };
    let (delay, loss) =
        match (create(sim, &delay, "propagationDelayModel"), create(sim, &loss, "propagationLossModel")) {
            (Ok(dm), Ok(lm)) => (dm, lm),
            (Err(e), _) | (_, Err(e)) => {
                d.error(&cat, e);
                return None;
            }
        };
    let ch = YansWifiChannel::with_models(sim, loss, delay).expect("the channel type is registered");
    let attributes = phy.values.into_iter().map(|(n, v)| (n.to_string(), v)).collect();
    Some(Phy::Wifi { standard, attributes, channel: ch })
}

fn read_mac(d: &mut Diagnostics, sim: &mut Simulation, layer: &Value, at: &str) -> Option<Mac> {
    match d.string(layer, at, "type", true)? {
        "wifi" => {
            let ssid = d.string(layer, at, "ssid", true).map(str::to_owned);
            let manager = d.member(layer, at, "remoteStationManager", true).and_then(|m| {
                factory(
                    d,
                    sim.registry(),
                    m,
                    &format!("{at}/remoteStationManager"),
                    "ns3::WifiRemoteStationManager",
                )
            });
            Some(Mac { ssid, manager })
        }
        "lte" | "none" => None,
        t => {
            d.error(
                format!("{at}/type"),
                format!("unknown macLayer type {t:?}; expected \"wifi\" or \"lte\""),
            );
            None
        }
    }
}

fn read_net(d: &mut Diagnostics, layer: &Value, at: &str) -> Option<Net> {
    match d.string(layer, at, "type", true)? {
        "ipv4" => {}
        t => {
            d.error(format!("{at}/type"), format!("unknown networkLayer type {t:?}; expected \"ipv4\""));
            return None;
        }
    }
    let mut parse = |key: &str| -> Option<String> { d.string(layer, at, key, true).map(str::to_owned) };
    let (address, mask, gateway) = (parse("address"), parse("mask"), parse("gateway"));
    let (address, mask, gateway) = (address?, mask?, gateway?);
    let addr = |key: &str, s: &str, d: &mut Diagnostics| match s.parse::<Ipv4Address>() {
        Ok(a) => Some(a),
        Err(e) => {
            d.error(format!("{at}/{key}"), e.to_string());
            None
        }
    };
    let network = addr("address", &address, d);
    let gateway = addr("gateway", &gateway, d);
    let mask = match mask.parse::<Ipv4Mask>() {
        Ok(m) => Some(m),
        Err(e) => {
            d.error(format!("{at}/mask"), e.to_string());
            None
        }
    };
    let (network, gateway, mask) = (network?, gateway?, mask?);
    if network.subnet(mask) != network {
        d.error(format!("{at}/address"), format!("{network} is not the network address of {network}/{mask}"));
        return None;
    }
    Some(Net { network, mask, gateway, next: 1 })
}
