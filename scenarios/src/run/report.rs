//! `summary.xml`: the XML report with IoD-Sim's element structure (spec §4.5), and the CSV files
//! a researcher reads without parsing it.

use super::netrec::{interfaces, NetRecorder, Rssi, Transfer};
use super::record::{Recorder, Sample};
use iodsim_core::attribute::Vector;
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::mobility::MobilityModel;
use iodsim_models::network::ascii::seconds_text;
use iodsim_models::network::Ipv4Address;
use iodsim_models::peripherals::{
    DronePeripheral, DronePeripheralContainer, InputPeripheral, StoragePeripheral,
};
use iodsim_models::wifi::{WifiMac, WifiNetDevice, WifiRemoteStationManager, YansWifiChannel, YansWifiPhy};
use iodsim_models::world::{
    region_status, Building, InterestRegion, RegionStatus, BUILDING_LIST, INTEREST_REGION_LIST,
};
use quick_xml::events::{BytesDecl, BytesText, Event};
use quick_xml::Writer;
use std::fmt::Write as _;
use std::io;

/// Wall-clock facts of the run (the only fields that differ between identical runs).
pub struct RunFacts<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Start stamp `YYYY-MM-DD.HH-MM-SS`.
    pub executed_at: &'a str,
    /// Wall-clock seconds of the run.
    pub real_seconds: u64,
}

/// The C++ default stream format of a double (`%g` with 6 significant digits), which the
/// reference uses for positions.
pub fn cpp_default(v: f64) -> String {
    iodsim_models::network::ascii::format_g6(v)
}

type Xml = Writer<Vec<u8>>;

fn open(w: &mut Xml, name: &str, attrs: &[(&str, &str)]) -> io::Result<()> {
    let mut e = quick_xml::events::BytesStart::new(name);
    for (k, v) in attrs {
        e.push_attribute((*k, *v));
    }
    w.write_event(Event::Start(e)).map_err(io::Error::other)
}

fn close(w: &mut Xml, name: &str) -> io::Result<()> {
    w.write_event(Event::End(quick_xml::events::BytesEnd::new(name))).map_err(io::Error::other)
}

fn leaf(w: &mut Xml, name: &str, text: &str) -> io::Result<()> {
    open(w, name, &[])?;
    w.write_event(Event::Text(BytesText::new(text))).map_err(io::Error::other)?;
    close(w, name)
}

fn empty(w: &mut Xml, name: &str) -> io::Result<()> {
    w.write_event(Event::Empty(quick_xml::events::BytesStart::new(name))).map_err(io::Error::other)
}

fn six_decimals(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| format!("{v:.6}")).collect();
    format!("[{}]", parts.join(", "))
}

/// The report of a finished run.
pub fn summary_xml(
    sim: &Simulation,
    rec: &Recorder,
    net: &NetRecorder,
    drones: &[ObjectId],
    zsps: &[ObjectId],
    remotes: &[ObjectId],
    facts: &RunFacts<'_>,
) -> io::Result<Vec<u8>> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 1);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None))).map_err(io::Error::other)?;
    w.write_event(Event::Comment(BytesText::new("IoD_Sim Report Summary"))).map_err(io::Error::other)?;
    open(&mut w, "simulation", &[("scenario", facts.scenario), ("executedAt", facts.executed_at)])?;
    open(&mut w, "duration", &[])?;
    leaf(&mut w, "real", &facts.real_seconds.to_string())?;
    // Seconds from the integer nanoseconds: the text `%g` gives for them (tested in models).
    leaf(&mut w, "virtual", &seconds_text(sim.now()))?;
    close(&mut w, "duration")?;
    world(&mut w, sim)?;
    open(&mut w, "ZSPs", &[])?;
    for &z in zsps {
        open(&mut w, "ZSP", &[])?;
        let p = sim
            .find_aggregate::<dyn MobilityModel>(z)
            .and_then(|m| sim.get_as::<dyn MobilityModel>(m).ok())
            .map_or(Vector::zeros(), |m| m.position(Time::ZERO));
        position(&mut w, &p, Time::ZERO, None)?;
        traffic(&mut w, sim, z, net)?;
        close(&mut w, "ZSP")?;
    }
    close(&mut w, "ZSPs")?;
    open(&mut w, "Drones", &[])?;
    for (i, &d) in drones.iter().enumerate() {
        open(&mut w, "Drone", &[])?;
        open(&mut w, "trajectory", &[])?;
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
            position(&mut w, &s.position, s.t, roi)?;
        }
        close(&mut w, "trajectory")?;
        peripherals(&mut w, sim, d)?;
        traffic(&mut w, sim, d, net)?;
        close(&mut w, "Drone")?;
    }
    close(&mut w, "Drones")?;
    open(&mut w, "Remotes", &[])?;
    for &r in remotes {
        open(&mut w, "Remote", &[])?;
        traffic(&mut w, sim, r, net)?;
        close(&mut w, "Remote")?;
    }
    close(&mut w, "Remotes")?;
    close(&mut w, "simulation")?;
    let mut out = w.into_inner();
    out.push(b'\n');
    Ok(out)
}

fn world(w: &mut Xml, sim: &Simulation) -> io::Result<()> {
    open(w, "World", &[])?;
    let buildings = sim.root(BUILDING_LIST);
    if buildings.is_empty() {
        empty(w, "Buildings")?;
    } else {
        open(w, "Buildings", &[])?;
        for (i, &b) in buildings.iter().enumerate() {
            let Ok(b) = sim.get::<Building>(b) else { continue };
            open(w, "Building", &[("id", &i.to_string())])?;
            leaf(w, "Boundaries", &six_decimals(&b.bounds().to_array()))?;
            leaf(w, "BuildingType", &(b.building_type() as u8).to_string())?;
            leaf(w, "WallsType", &(b.walls() as u8).to_string())?;
            leaf(w, "Floors", &b.floors().to_string())?;
            let (rx, ry) = b.rooms();
            leaf(w, "Rooms", &format!("[{rx},{ry}]"))?;
            close(w, "Building")?;
        }
        close(w, "Buildings")?;
    }
    let regions = sim.root(INTEREST_REGION_LIST);
    if regions.is_empty() {
        empty(w, "InterestRegions")?;
    } else {
        open(w, "InterestRegions", &[])?;
        for (i, &r) in regions.iter().enumerate() {
            let Ok(r) = sim.get::<InterestRegion>(r) else { continue };
            open(w, "Boundaries", &[("id", &i.to_string())])?;
            w.write_event(Event::Text(BytesText::new(&six_decimals(&r.bounds().to_array()))))
                .map_err(io::Error::other)?;
            close(w, "Boundaries")?;
        }
        close(w, "InterestRegions")?;
    }
    close(w, "World")
}

fn position(w: &mut Xml, p: &Vector, t: Time, roi: Option<i64>) -> io::Result<()> {
    open(w, "position", &[])?;
    leaf(w, "x", &cpp_default(p.x))?;
    leaf(w, "y", &cpp_default(p.y))?;
    leaf(w, "z", &cpp_default(p.z))?;
    leaf(w, "t", &t.as_nanos().to_string())?;
    if let Some(r) = roi {
        leaf(w, "RoI", &r.to_string())?;
    }
    close(w, "position")
}

fn peripherals(w: &mut Xml, sim: &Simulation, drone: ObjectId) -> io::Result<()> {
    let list = sim
        .find_aggregate::<DronePeripheralContainer>(drone)
        .and_then(|c| sim.get::<DronePeripheralContainer>(c).ok())
        .map(|c| c.peripherals().to_vec())
        .unwrap_or_default();
    if list.is_empty() {
        return empty(w, "Peripherals");
    }
    open(w, "Peripherals", &[])?;
    for p in list {
        let (Ok(t), Ok(base)) = (sim.type_of(p), sim.get_as::<DronePeripheral>(p)) else { continue };
        open(w, "peripheral", &[])?;
        leaf(w, "typeID", t.name)?;
        open(w, "PowerConsumptionStates", &[])?;
        for (name, v) in ["OFF", "IDLE", "ON"].iter().zip(base.power_consumption()) {
            leaf(w, name, &format!("{v:.6}"))?;
        }
        close(w, "PowerConsumptionStates")?;
        if !base.roi_trigger().is_empty() {
            let mut s = String::new();
            for (i, r) in base.roi_trigger().iter().enumerate() {
                let _ = write!(s, "{}{r},", if i > 0 { " " } else { "" });
            }
            leaf(w, "RoITrigger", &s)?;
        }
        if let Ok(st) = sim.get::<StoragePeripheral>(p) {
            leaf(w, "Capacity", &st.capacity().to_string())?;
        }
        if let Ok(input) = sim.get::<InputPeripheral>(p) {
            leaf(w, "DataRate", &format!("{:.6}", input.data_rate()))?;
            leaf(w, "DataAcquisitionTimeInterval", &format!("{:.6}", input.interval().as_secs_f64()))?;
            leaf(w, "HasStorage", if input.has_storage() { "true" } else { "false" })?;
        }
        close(w, "peripheral")?;
    }
    close(w, "Peripherals")
}

/// The elements `<X a="..."/>`.
fn empty_with(w: &mut Xml, name: &str, attrs: &[(&str, &str)]) -> io::Result<()> {
    let mut e = quick_xml::events::BytesStart::new(name);
    for (k, v) in attrs {
        e.push_attribute((*k, *v));
    }
    w.write_event(Event::Empty(e)).map_err(io::Error::other)
}

const KINDS: [&str; 5] = ["HELLO", "HELLO_ACK", "UPDATE", "UPDATE_ACK", "UNKNOWN"];

fn transfers<'a>(w: &mut Xml, name: &str, list: impl Iterator<Item = &'a Transfer>) -> io::Result<()> {
    let list: Vec<&Transfer> = list.collect();
    if list.is_empty() {
        return empty(w, name);
    }
    open(w, name, &[])?;
    for t in list {
        let (id, iface) = (t.node_id.to_string(), t.iface.to_string());
        open(w, "transfer", &[("type", t.kind), ("entityid", &id), ("iface", &iface)])?;
        leaf(w, "direction", if t.tx { "Tx" } else { "Rx" })?;
        leaf(w, "length", &t.length.to_string())?;
        leaf(w, "time", &t.time.as_nanos().to_string())?;
        leaf(w, "sourceAddress", &t.source.to_string())?;
        leaf(w, "destinationAddress", &t.destination.to_string())?;
        leaf(w, "sequenceNumber", &t.sn.to_string())?;
        leaf(w, "payload", &t.payload)?;
        close(w, "transfer")?;
    }
    close(w, name)
}

/// The Wi-Fi layers of a `NetDevice` element.
fn wifi_layers(w: &mut Xml, sim: &Simulation, dev: &WifiNetDevice, rssi: &[Rssi]) -> io::Result<()> {
    let phy = dev.phy().and_then(|p| sim.get::<YansWifiPhy>(p).ok());
    open(w, "phy", &[])?;
    leaf(w, "standard", phy.map_or("", |p| p.standard().standard().label()))?;
    leaf(w, "frequency", &phy.map_or(0, YansWifiPhy::frequency_mhz).to_string())?;
    leaf(w, "address", &iodsim_models::link::NetDevice::core(dev).address.to_string())?;
    let channel = phy.and_then(|p| p.channel()).and_then(|c| sim.get::<YansWifiChannel>(c).ok());
    let type_of = |m: Option<ObjectId>| m.and_then(|m| sim.type_of(m).ok()).map_or("", |t| t.name);
    leaf(w, "propagationDelayModel", type_of(channel.and_then(YansWifiChannel::delay_model)))?;
    leaf(w, "propagationLossModel", type_of(channel.and_then(YansWifiChannel::loss_model)))?;
    if rssi.is_empty() {
        empty(w, "signal")?;
    } else {
        open(w, "signal", &[])?;
        for r in rssi {
            let (t, from, v) = (seconds_text(r.time), r.from.to_string(), cpp_default(r.dbm));
            empty_with(w, "rssi", &[("time", &t), ("from", &from), ("value", &v)])?;
        }
        close(w, "signal")?;
    }
    close(w, "phy")?;
    open(w, "mac", &[])?;
    let mac = dev.mac().and_then(|m| sim.get_as::<dyn WifiMac>(m).ok());
    leaf(w, "ssid", mac.map_or("", |m| m.mac().ssid()))?;
    let manager = dev.manager().and_then(|m| sim.get_as::<dyn WifiRemoteStationManager>(m).ok());
    leaf(w, "mode", manager.map_or("", |m| m.core().default_mode().name()))?;
    close(w, "mac")
}

/// `NetDevices` (one per IPv4 interface), the transfers not tied to an interface, and the
/// cumulative bytes per message type.
fn traffic(w: &mut Xml, sim: &Simulation, node: ObjectId, net: &NetRecorder) -> io::Result<()> {
    let record = net.of(node);
    let none: Vec<Transfer> = Vec::new();
    let all = record.map_or(&none, |r| &r.transfers);
    let ifaces = interfaces(sim, node);
    if ifaces.is_empty() {
        empty(w, "NetDevices")?;
    } else {
        open(w, "NetDevices", &[])?;
        for (i, dev, address) in ifaces {
            open(w, "NetDevice", &[])?;
            leaf(w, "type", sim.type_of(dev).map_or("", |t| t.name))?;
            let wifi = sim.get::<WifiNetDevice>(dev).ok();
            if let Some(d) = wifi {
                let rssi =
                    record.and_then(|r| r.rssi.iter().find(|(x, _)| *x == dev)).map_or(&[][..], |(_, v)| v);
                wifi_layers(w, sim, d, rssi)?;
            }
            open(w, "ipv4", &[])?;
            // The reference writes the broadcast address as the mask; this is the mask.
            leaf(w, "address", &address.map_or(String::new(), |(a, _)| a.to_string()))?;
            leaf(w, "subnetMask", &address.map_or(String::new(), |(_, m)| m.to_string()))?;
            close(w, "ipv4")?;
            if wifi.is_some() {
                open(w, "dcl", &[])?;
                leaf(w, "notImplemented", "")?;
                close(w, "dcl")?;
            }
            let here = |tx: bool| all.iter().filter(move |t| t.tx == tx && t.iface == i64::from(i));
            transfers(w, "dataTx", here(true))?;
            transfers(w, "dataRx", here(false))?;
            close(w, "NetDevice")?;
        }
        close(w, "NetDevices")?;
    }
    transfers(w, "dataTx", all.iter().filter(|t| t.tx && t.iface < 0))?;
    transfers(w, "dataRx", all.iter().filter(|t| !t.tx && t.iface < 0))?;
    for (name, tx) in [("cumulativeDataTx", true), ("cumulativeDataRx", false)] {
        open(w, name, &[])?;
        for kind in KINDS {
            let bytes: usize = all.iter().filter(|t| t.tx == tx && t.kind == kind).map(|t| t.length).sum();
            leaf(w, kind, &bytes.to_string())?;
        }
        close(w, name)?;
    }
    Ok(())
}

/// `transfers.csv`: every telemetry packet of every entity, with its one-way delay for
/// receptions (from the sender's transmission of the same source, type and sequence number).
pub fn transfers_csv(net: &NetRecorder, names: &[(ObjectId, String)]) -> String {
    use std::collections::HashMap;
    let mut sent: HashMap<(Ipv4Address, &str, u64), Time> = HashMap::new();
    for (_, r) in &net.entities {
        for t in r.transfers.iter().filter(|t| t.tx) {
            sent.entry((t.source, t.kind, t.sn)).or_insert(t.time);
        }
    }
    let mut out = String::from("entity,node,direction,type,sn,bytes,t_s,source,destination,delay_s\n");
    for (node, r) in &net.entities {
        let name = names.iter().find(|(n, _)| n == node).map_or("", |(_, s)| s.as_str());
        for t in &r.transfers {
            let delay = if t.tx {
                String::new()
            } else {
                sent.get(&(t.source, t.kind, t.sn))
                    .map_or(String::new(), |s| format!("{:.9}", (t.time - *s).as_secs_f64()))
            };
            let _ = writeln!(
                out,
                "{name},{},{},{},{},{},{:.9},{},{},{delay}",
                t.node_id,
                if t.tx { "Tx" } else { "Rx" },
                t.kind,
                t.sn,
                t.length,
                t.time.as_secs_f64(),
                t.source,
                t.destination
            );
        }
    }
    out
}

/// `app_packets.csv`: the packets of the UDP echo and TCP applications, with the sequence number
/// and delay (round trip for echoes) their 12-byte header gives.
pub fn app_packets_csv(net: &NetRecorder) -> String {
    let mut out = String::from("node,application,type,direction,seq,bytes,t_s,delay_s\n");
    for p in &net.app_packets {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{:.9},{}",
            p.node_id,
            p.app,
            p.type_name,
            if p.tx { "Tx" } else { "Rx" },
            p.seq.map_or(String::new(), |s| s.to_string()),
            p.bytes,
            p.time.as_secs_f64(),
            p.delay.map_or(String::new(), |d| format!("{:.9}", d.as_secs_f64()))
        );
    }
    out
}

/// `rssi.csv`: every RSSI sample of every Wi-Fi device (dBm).
pub fn rssi_csv(sim: &Simulation, net: &NetRecorder, names: &[(ObjectId, String)]) -> String {
    let mut out = String::from("entity,node,device,t_s,from,rssi_dbm\n");
    for (node, r) in &net.entities {
        let name = names.iter().find(|(n, _)| n == node).map_or("", |(_, s)| s.as_str());
        let id = sim.get_as::<iodsim_models::Node>(*node).map_or(0, |n| n.id());
        for (dev, samples) in &r.rssi {
            let index =
                sim.get_as::<dyn iodsim_models::link::NetDevice>(*dev).map_or(0, |d| d.core().if_index);
            for s in samples {
                let _ =
                    writeln!(out, "{name},{id},{index},{:.9},{},{:.3}", s.time.as_secs_f64(), s.from, s.dbm);
            }
        }
    }
    out
}

/// `trajectory.csv`: every sample of every drone.
pub fn trajectory_csv(rec: &Recorder) -> String {
    let mut out = String::from("drone,t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps\n");
    for (i, samples) in rec.samples.iter().enumerate() {
        for s in samples {
            let (p, v) = (s.position, s.velocity);
            let _ = writeln!(out, "{i},{},{},{},{},{},{},{}", secs(s), p.x, p.y, p.z, v.x, v.y, v.z);
        }
    }
    out
}

/// `energy.csv`: power terms and battery state of every drone with an energy model.
pub fn energy_csv(rec: &Recorder) -> String {
    let mut out = String::from(
        "drone,t_s,p_total_W,p_level_W,p_drag_W,p_vertical_W,p_peripherals_W,remaining_J,voltage_V\n",
    );
    for (i, samples) in rec.samples.iter().enumerate() {
        for s in samples {
            let Some(p) = s.power else { continue };
            let (e, v) = s.battery.unwrap_or((f64::NAN, f64::NAN));
            let _ = writeln!(
                out,
                "{i},{},{},{},{},{},{},{e},{v}",
                secs(s),
                p.total(),
                p.level,
                p.drag,
                p.vertical,
                p.peripherals
            );
        }
    }
    out
}

/// `peripheral_states.csv`: every state change.
pub fn peripheral_states_csv(rec: &Recorder) -> String {
    let mut out = String::from("drone,peripheral,t_s,old_state,new_state\n");
    for c in rec.state_changes.borrow().iter() {
        let _ =
            writeln!(out, "{},{},{},{},{}", c.drone, c.peripheral, c.t.as_secs_f64(), c.change.0, c.change.1);
    }
    out
}

fn secs(s: &Sample) -> f64 {
    s.t.as_secs_f64()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_like_the_cpp_default_stream() {
        for (v, s) in [
            (0.0, "0"),
            (12.345678, "12.3457"),
            (1000.0, "1000"),
            (1e6, "1e+06"),
            (0.0001, "0.0001"),
            (1.5e-5, "1.5e-05"),
            (-3.25, "-3.25"),
            (999999.7, "1e+06"),
            (60.0, "60"),
            (-0.5, "-0.5"),
            (123456.4, "123456"),
            (0.000123456789, "0.000123457"),
            (-2.5e-7, "-2.5e-07"),
            (1.0e100, "1e+100"),
            (45.000001, "45"),
            (99999.95, "99999.9"),
        ] {
            assert_eq!(cpp_default(v), s, "{v}");
        }
    }
}
