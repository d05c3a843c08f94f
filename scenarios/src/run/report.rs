//! `summary.xml`: the XML report with IoD-Sim's element structure (spec §4.5).

use super::netrec::{interfaces, NetRecorder, Rssi, Transfer};
use super::record::Recorder;
use super::xml::XmlWriter;
use crate::scenario::Scenario;
use iodsim_core::attribute::Vector;
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::applications::MessageType;
use iodsim_models::mobility::MobilityModel;
use iodsim_models::network::ascii::{push_g6, push_seconds_text, seconds_text};
use iodsim_models::peripherals::{
    DronePeripheral, DronePeripheralContainer, InputPeripheral, StoragePeripheral,
};
use iodsim_models::wifi::{WifiMac, WifiNetDevice, WifiRemoteStationManager, YansWifiChannel, YansWifiPhy};
use iodsim_models::world::{
    region_status, Building, InterestRegion, RegionStatus, BUILDING_LIST, INTEREST_REGION_LIST,
};
use std::fmt::Write as _;

/// Wall-clock facts of the run (the only fields that differ between identical runs).
pub struct RunFacts<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Start stamp `YYYY-MM-DD.HH-MM-SS`.
    pub executed_at: &'a str,
    /// Wall-clock seconds of the run.
    pub real_seconds: u64,
}

fn six_decimals(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| format!("{v:.6}")).collect();
    format!("[{}]", parts.join(", "))
}

/// The comment at the top of `summary.xml`, as the reference writes it.
pub const SUMMARY_COMMENT: &str = "IoD_Sim Report Summary";

/// The report of a finished run, into `w` (made with [`SUMMARY_COMMENT`]).
pub fn summary_xml(s: &Scenario, rec: &Recorder, net: &NetRecorder, facts: &RunFacts<'_>, w: &mut XmlWriter) {
    let (sim, drones, zsps, remotes) = (&s.sim, &s.drones, &s.zsps, &s.remotes);
    w.open("simulation", &[("scenario", facts.scenario), ("executedAt", facts.executed_at)]);
    w.open("duration", &[]);
    w.leaf_int("real", facts.real_seconds);
    // Seconds from the integer nanoseconds: the text `%g` gives for them (tested in models).
    w.leaf("virtual", &seconds_text(sim.now()));
    w.close("duration");
    world(w, sim);
    w.open("ZSPs", &[]);
    for &z in zsps {
        w.open("ZSP", &[]);
        let p = sim
            .find_aggregate::<dyn MobilityModel>(z)
            .and_then(|m| sim.get_as::<dyn MobilityModel>(m).ok())
            .map_or(Vector::zeros(), |m| m.position(Time::ZERO));
        position(w, &p, Time::ZERO, None);
        traffic(w, sim, z, net);
        w.close("ZSP");
    }
    w.close("ZSPs");
    w.open("Drones", &[]);
    for (i, &d) in drones.iter().enumerate() {
        w.open("Drone", &[]);
        w.open("trajectory", &[]);
        let regions = !sim.root(INTEREST_REGION_LIST).is_empty();
        let mut last: Option<Vector> = None;
        for s in &rec.samples[i] {
            if last == Some(s.position) {
                continue;
            }
            last = Some(s.position);
            let roi = regions.then(|| match region_status(sim, None, &s.position) {
                RegionStatus::Inside(k) => k as i64,
                _ => -1,
            });
            position(w, &s.position, s.t, roi);
        }
        w.close("trajectory");
        peripherals(w, sim, d);
        traffic(w, sim, d, net);
        w.close("Drone");
    }
    w.close("Drones");
    w.open("Remotes", &[]);
    for &r in remotes {
        w.open("Remote", &[]);
        traffic(w, sim, r, net);
        w.close("Remote");
    }
    w.close("Remotes");
    w.close("simulation");
}

fn world(w: &mut XmlWriter, sim: &Simulation) {
    w.open("World", &[]);
    let buildings = sim.root(BUILDING_LIST);
    if buildings.is_empty() {
        w.empty("Buildings", &[]);
    } else {
        w.open("Buildings", &[]);
        for (i, &b) in buildings.iter().enumerate() {
            let Ok(b) = sim.get::<Building>(b) else { continue };
            w.open("Building", &[("id", &i.to_string())]);
            w.leaf("Boundaries", &six_decimals(&b.bounds().to_array()));
            w.leaf_int("BuildingType", b.building_type() as u8);
            w.leaf_int("WallsType", b.walls() as u8);
            w.leaf_int("Floors", b.floors());
            let (rx, ry) = b.rooms();
            w.leaf("Rooms", &format!("[{rx},{ry}]"));
            w.close("Building");
        }
        w.close("Buildings");
    }
    let regions = sim.root(INTEREST_REGION_LIST);
    if regions.is_empty() {
        w.empty("InterestRegions", &[]);
    } else {
        w.open("InterestRegions", &[]);
        for (i, &r) in regions.iter().enumerate() {
            let Ok(r) = sim.get::<InterestRegion>(r) else { continue };
            w.open("Boundaries", &[("id", &i.to_string())]);
            w.text(&six_decimals(&r.bounds().to_array()));
            w.close("Boundaries");
        }
        w.close("InterestRegions");
    }
    w.close("World")
}

fn position(w: &mut XmlWriter, p: &Vector, t: Time, roi: Option<i64>) {
    w.open("position", &[]);
    w.leaf_with("x", |out| push_g6(out, p.x));
    w.leaf_with("y", |out| push_g6(out, p.y));
    w.leaf_with("z", |out| push_g6(out, p.z));
    w.leaf_int("t", t.as_nanos());
    if let Some(r) = roi {
        w.leaf_int("RoI", r);
    }
    w.close("position")
}

fn peripherals(w: &mut XmlWriter, sim: &Simulation, drone: ObjectId) {
    let list = sim
        .find_aggregate::<DronePeripheralContainer>(drone)
        .and_then(|c| sim.get::<DronePeripheralContainer>(c).ok())
        .map(|c| c.peripherals().to_vec())
        .unwrap_or_default();
    if list.is_empty() {
        return w.empty("Peripherals", &[]);
    }
    w.open("Peripherals", &[]);
    for p in list {
        let (Ok(t), Ok(base)) = (sim.type_of(p), sim.get_as::<DronePeripheral>(p)) else { continue };
        w.open("peripheral", &[]);
        w.leaf("typeID", t.name);
        w.open("PowerConsumptionStates", &[]);
        for (name, v) in ["OFF", "IDLE", "ON"].iter().zip(base.power_consumption()) {
            w.leaf(name, &format!("{v:.6}"));
        }
        w.close("PowerConsumptionStates");
        if !base.roi_trigger().is_empty() {
            let mut s = String::new();
            for (i, r) in base.roi_trigger().iter().enumerate() {
                let _ = write!(s, "{}{r},", if i > 0 { " " } else { "" });
            }
            w.leaf("RoITrigger", &s);
        }
        if let Ok(st) = sim.get::<StoragePeripheral>(p) {
            w.leaf_int("Capacity", st.capacity());
        }
        if let Ok(input) = sim.get::<InputPeripheral>(p) {
            w.leaf("DataRate", &format!("{:.6}", input.data_rate()));
            w.leaf("DataAcquisitionTimeInterval", &format!("{:.6}", input.interval().as_secs_f64()));
            w.leaf("HasStorage", if input.has_storage() { "true" } else { "false" });
        }
        w.close("peripheral");
    }
    w.close("Peripherals")
}

fn transfers<'a>(w: &mut XmlWriter, name: &str, list: impl Iterator<Item = &'a Transfer>) {
    let list: Vec<&Transfer> = list.collect();
    if list.is_empty() {
        return w.empty(name, &[]);
    }
    w.open(name, &[]);
    for t in list {
        let (mut id, mut iface) = (itoa::Buffer::new(), itoa::Buffer::new());
        let (id, iface) = (id.format(t.node_id), iface.format(t.iface));
        w.open("transfer", &[("type", t.kind.as_str()), ("entityid", id), ("iface", iface)]);
        w.leaf("direction", if t.tx { "Tx" } else { "Rx" });
        w.leaf_int("length", t.length);
        w.leaf_int("time", t.time.as_nanos());
        w.leaf_plain("sourceAddress", t.source);
        w.leaf_plain("destinationAddress", t.destination);
        w.leaf_int("sequenceNumber", t.sn);
        w.leaf("payload", &t.payload);
        w.close("transfer");
    }
    w.close(name)
}

/// The Wi-Fi layers of a `NetDevice` element.
fn wifi_layers(w: &mut XmlWriter, sim: &Simulation, dev: &WifiNetDevice, rssi: &[Rssi]) {
    let phy = dev.phy().and_then(|p| sim.get::<YansWifiPhy>(p).ok());
    w.open("phy", &[]);
    w.leaf("standard", phy.map_or("", |p| p.standard().standard().label()));
    w.leaf_int("frequency", phy.map_or(0, YansWifiPhy::frequency_mhz));
    w.leaf_plain("address", iodsim_models::link::NetDevice::core(dev).address);
    let channel = phy.and_then(|p| p.channel()).and_then(|c| sim.get::<YansWifiChannel>(c).ok());
    let type_of = |m: Option<ObjectId>| m.and_then(|m| sim.type_of(m).ok()).map_or("", |t| t.name);
    w.leaf("propagationDelayModel", type_of(channel.and_then(YansWifiChannel::delay_model)));
    w.leaf("propagationLossModel", type_of(channel.and_then(YansWifiChannel::loss_model)));
    if rssi.is_empty() {
        w.empty("signal", &[]);
    } else {
        w.open("signal", &[]);
        let mut text = String::new();
        for r in rssi {
            // The three attribute texts in one buffer.
            text.clear();
            push_seconds_text(&mut text, r.time);
            let time_end = text.len();
            let _ = write!(text, "{}", r.from);
            let from_end = text.len();
            push_g6(&mut text, r.dbm);
            let (t, rest) = text.split_at(time_end);
            let (from, v) = rest.split_at(from_end - time_end);
            w.empty("rssi", &[("time", t), ("from", from), ("value", v)]);
        }
        w.close("signal");
    }
    w.close("phy");
    w.open("mac", &[]);
    let mac = dev.mac().and_then(|m| sim.get_as::<dyn WifiMac>(m).ok());
    w.leaf("ssid", mac.map_or("", |m| m.mac().ssid()));
    let manager = dev.manager().and_then(|m| sim.get_as::<dyn WifiRemoteStationManager>(m).ok());
    w.leaf("mode", manager.map_or("", |m| m.core().default_mode().name()));
    w.close("mac")
}

/// `NetDevices` (one per IPv4 interface), the transfers not tied to an interface, and the
/// cumulative bytes per message type.
fn traffic(w: &mut XmlWriter, sim: &Simulation, node: ObjectId, net: &NetRecorder) {
    let record = net.of(node);
    let none: Vec<Transfer> = Vec::new();
    let all = record.map_or(&none, |r| &r.transfers);
    let ifaces = interfaces(sim, node);
    if ifaces.is_empty() {
        w.empty("NetDevices", &[]);
    } else {
        w.open("NetDevices", &[]);
        for (i, dev, address) in ifaces {
            w.open("NetDevice", &[]);
            w.leaf("type", sim.type_of(dev).map_or("", |t| t.name));
            let wifi = sim.get::<WifiNetDevice>(dev).ok();
            if let Some(d) = wifi {
                let rssi =
                    record.and_then(|r| r.rssi.iter().find(|(x, _)| *x == dev)).map_or(&[][..], |(_, v)| v);
                wifi_layers(w, sim, d, rssi);
            }
            w.open("ipv4", &[]);
            // The reference writes the broadcast address as the mask; this is the mask.
            w.leaf("address", &address.map_or(String::new(), |(a, _)| a.to_string()));
            w.leaf("subnetMask", &address.map_or(String::new(), |(_, m)| m.to_string()));
            w.close("ipv4");
            if wifi.is_some() {
                w.open("dcl", &[]);
                w.leaf("notImplemented", "");
                w.close("dcl");
            }
            let here = |tx: bool| all.iter().filter(move |t| t.tx == tx && t.iface == i64::from(i));
            transfers(w, "dataTx", here(true));
            transfers(w, "dataRx", here(false));
            w.close("NetDevice");
        }
        w.close("NetDevices");
    }
    transfers(w, "dataTx", all.iter().filter(|t| t.tx && t.iface < 0));
    transfers(w, "dataRx", all.iter().filter(|t| !t.tx && t.iface < 0));
    // Bytes per direction and message type (ALL is in declaration order), in one pass.
    let mut bytes = [[0usize; MessageType::ALL.len()]; 2];
    for t in all {
        bytes[usize::from(t.tx)][t.kind as usize] += t.length;
    }
    for (name, tx) in [("cumulativeDataTx", true), ("cumulativeDataRx", false)] {
        w.open(name, &[]);
        for kind in MessageType::ALL {
            w.leaf_int(kind.as_str(), bytes[usize::from(tx)][kind as usize]);
        }
        w.close(name);
    }
}
