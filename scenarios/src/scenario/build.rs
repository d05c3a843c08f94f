//! Building a simulation from a scenario document.

use super::diagnostics::{show, Diagnostics, ScenarioErrors};
use super::jsonc;
use super::model::{factory, unknown_type_message};
use super::stack::{Stacks, WifiDeviceInfo};
use iodsim_core::attribute::{AttrInput, BoxValue};
use iodsim_core::config::ConfigError;
use iodsim_core::registry::FactoryError;
use iodsim_core::{suggest, Handle, ObjectId, Simulation, Time};
use iodsim_models::applications::install_application;
use iodsim_models::energy::{install_drone_energy, DroneEnergy};
use iodsim_models::peripherals::{install_peripherals, PeripheralError};
use iodsim_models::world::{Building, InterestRegion, MobilityBuildingInfo};
use iodsim_models::{Drone, Node};
use serde_json::Value;
use std::path::Path;

/// Config roots of the entity lists.
pub const ZSP_LIST: &str = "ZspList";
/// Config root of the remote hosts.
pub const REMOTE_LIST: &str = "RemoteList";

/// Top-level keys of the schema (read, or knowingly ignored as the reference does).
const KNOWN_KEYS: &[&str] = &[
    "name",
    "resultsPath",
    "logOnFile",
    "duration",
    "dryRun",
    "staticNs3Config",
    "world",
    "phyLayer",
    "macLayer",
    "networkLayer",
    "drones",
    "ZSPs",
    "nodes",
    "remotes",
    "logComponents",
    "appStatisticsReportInterval",
    "radioMaps",
    "leo-sats",
    "vehicles",
    "analytics",
    "referenceCompat",
];

/// Run options that are not in the file.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// `RngSeed` (the reference fixes 33).
    pub seed: u32,
    /// `RngRun` (the reference fixes 1).
    pub run: u64,
    /// Reproduce the reference's mobility and energy numerics (also the file's
    /// `referenceCompat` key).
    pub reference_compat: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { seed: 33, run: 1, reference_compat: false }
    }
}

/// A scenario read into a simulation, ready to run.
pub struct Scenario {
    /// `name`.
    pub name: String,
    /// `resultsPath`, as written.
    pub results_path: String,
    /// `logOnFile`.
    pub log_on_file: bool,
    /// `duration`.
    pub duration: Time,
    /// `dryRun`.
    pub dry_run: bool,
    /// `logComponents` (all known).
    pub log_components: Vec<String>,
    /// The simulation, with the stop scheduled at `duration`.
    pub sim: Simulation,
    /// The drones, ZSPs and remotes, in file order.
    pub drones: Vec<ObjectId>,
    /// Ground stations.
    pub zsps: Vec<ObjectId>,
    /// Remote hosts.
    pub remotes: Vec<ObjectId>,
    /// The energy wiring of each drone (same order as `drones`), if it has a battery.
    pub energy: Vec<Option<DroneEnergy>>,
    /// The Wi-Fi devices, in installation order, with what names their trace files.
    pub wifi_devices: Vec<WifiDeviceInfo>,
    /// The CSMA devices of the backbone ("Internet"): remotes first, then the Wi-Fi gateways.
    pub backbone: Vec<ObjectId>,
}

/// Reads and builds a scenario file.
pub fn load(path: &Path, options: Options) -> Result<Scenario, ScenarioErrors> {
    let file = path.to_path_buf();
    let one = |message: String| ScenarioErrors {
        file: file.clone(),
        items: vec![super::Diagnostic { pointer: String::new(), message }],
    };
    let text = std::fs::read_to_string(path).map_err(|e| one(format!("cannot read the file: {e}")))?;
    let doc = jsonc::parse(&text).map_err(|e| one(format!("not valid JSON: {e}")))?;
    build(&doc, &file, options)
}

/// Builds a scenario from its JSON document; `file` names it in errors.
pub fn build(doc: &Value, file: &Path, options: Options) -> Result<Scenario, ScenarioErrors> {
    iodsim_models::link();
    let mut d = Diagnostics::default();
    if !doc.is_object() {
        d.error("", format!("a scenario is a JSON object, got {}", show(doc)));
        return Err(d.finish(file.to_path_buf()).expect_err("an error was recorded"));
    }
    let mut b = Builder {
        d,
        stacks: Stacks::default(),
        backbone: Vec::new(),
        sim: Simulation::with_seed(options.seed, options.run),
        drones: Vec::new(),
        zsps: Vec::new(),
        remotes: Vec::new(),
        energy: Vec::new(),
    };
    b.sim.declare_root(ZSP_LIST);
    b.sim.declare_root(REMOTE_LIST);
    b.sim.declare_root(iodsim_models::drone::DRONE_LIST);
    b.unknown_keys(doc);
    let name = b.d.string(doc, "", "name", true).map(str::to_owned);
    if name.as_deref() == Some("") {
        b.d.error("/name", "the scenario name must not be empty");
    }
    let results_path = b.d.string(doc, "", "resultsPath", true).unwrap_or_default().to_owned();
    let duration = b.d.number(doc, "", "duration", true);
    if let Some(t) = duration.filter(|t| *t <= 0.0) {
        b.d.error("/duration", format!("expected a positive number of seconds, got {t}"));
    }
    let log_on_file = b.d.boolean(doc, "", "logOnFile").unwrap_or(false);
    let dry_run = b.d.boolean(doc, "", "dryRun").unwrap_or(false);
    let log_components = b.log_components(doc);

    b.create_entities(doc);
    b.static_config(doc);
    let compat = b.d.boolean(doc, "", "referenceCompat").unwrap_or(false) || options.reference_compat;
    if compat {
        iodsim_models::energy::set_reference_compat(&mut b.sim, true)
            .expect("compat attributes are registered");
    }
    if let Some(world) = b.d.member(doc, "", "world", false) {
        b.world(world);
    }
    b.stacks = Stacks::read(&mut b.d, &mut b.sim, doc);
    for group in [Group::Node, Group::Drone, Group::Zsp] {
        let key = group.key();
        for (i, e) in b.d.array(doc, "", key, false).iter().enumerate() {
            b.entity(group, i, e, &format!("/{key}/{i}"));
        }
    }
    // The backbone, then the remotes' applications (the reference's order).
    b.backbone = b.stacks.backbone(&mut b.sim, &b.remotes);
    for (i, r) in b.d.array(doc, "", "remotes", false).iter().enumerate() {
        b.remote(i, r, &format!("/remotes/{i}"));
    }
    let Builder { d, stacks, backbone, mut sim, drones, zsps, remotes, mut energy } = b;
    energy.resize(drones.len(), None);
    d.finish(file.to_path_buf())?;
    let duration = Time::from_secs_f64(duration.unwrap_or(0.0));
    sim.stop_at(duration).expect("the stop is scheduled at a positive time");
    Ok(Scenario {
        name: name.unwrap_or_default(),
        results_path,
        log_on_file,
        duration,
        dry_run,
        log_components,
        sim,
        drones,
        zsps,
        remotes,
        energy,
        wifi_devices: stacks.wifi_devices,
        backbone,
    })
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Group {
    Node,
    Drone,
    Zsp,
}

impl Group {
    /// The scenario's key of the group's entity list (also the trace files' group name).
    fn key(self) -> &'static str {
        match self {
            Group::Node => "nodes",
            Group::Drone => "drones",
            Group::Zsp => "ZSPs",
        }
    }
}

struct Builder {
    d: Diagnostics,
    stacks: Stacks,
    backbone: Vec<ObjectId>,
    sim: Simulation,
    drones: Vec<ObjectId>,
    zsps: Vec<ObjectId>,
    remotes: Vec<ObjectId>,
    energy: Vec<Option<DroneEnergy>>,
}

impl Builder {
    /// A top-level key that is close to a known one is a misspelling; others are ignored, as
    /// the reference ignores unknown keys.
    fn unknown_keys(&mut self, doc: &Value) {
        for key in doc.as_object().into_iter().flat_map(|o| o.keys()) {
            if KNOWN_KEYS.contains(&key.as_str()) {
                continue;
            }
            if let Some(s) = suggest::nearest(key, KNOWN_KEYS.iter().copied()) {
                self.d.error(format!("/{key}"), format!("unknown key {key:?}; did you mean {s:?}?"));
            }
        }
    }

    fn log_components(&mut self, doc: &Value) -> Vec<String> {
        let mut names = Vec::new();
        for (i, v) in self.d.array(doc, "", "logComponents", false).iter().enumerate() {
            match v.as_str() {
                Some(s) => match iodsim_core::log::directives(&[s]) {
                    Ok(_) => names.push(s.to_owned()),
                    Err(e) => self.d.error(format!("/logComponents/{i}"), e[0].to_string()),
                },
                None => self.d.error(
                    format!("/logComponents/{i}"),
                    format!("expected a log component name, got {}", show(v)),
                ),
            }
        }
        names
    }

    /// Entity nodes in the reference's order, so node ids match: nodes, drones, ZSPs, remotes.
    fn create_entities(&mut self, doc: &Value) {
        for key in ["nodes", "drones", "ZSPs", "remotes"] {
            let count = self.d.array(doc, "", key, false).len();
            for _ in 0..count {
                let id = match key {
                    "drones" => Drone::create(&mut self.sim).map(|h| h.id()),
                    _ => Node::create(&mut self.sim).map(|h| h.id()),
                }
                .expect("node types are registered");
                match key {
                    "drones" => self.drones.push(id),
                    "ZSPs" => {
                        self.sim.push_root(ZSP_LIST, id);
                        self.zsps.push(id);
                    }
                    "remotes" => {
                        self.sim.push_root(REMOTE_LIST, id);
                        self.remotes.push(id);
                    }
                    _ => {}
                }
            }
        }
    }

    fn static_config(&mut self, doc: &Value) {
        for (i, entry) in self.d.array(doc, "", "staticNs3Config", false).iter().enumerate() {
            let at = format!("/staticNs3Config/{i}");
            let Some(name) = self.d.string(entry, &at, "name", true) else { continue };
            let Some(value) = self.d.member(entry, &at, "value", true) else { continue };
            match self.sim.set_default(name, AttrInput::Json(value)) {
                Ok(()) => {}
                Err(ConfigError::Default(FactoryError::UnknownType(u))) => {
                    let message = unknown_type_message(self.sim.registry(), &u.name);
                    self.d.error(format!("{at}/name"), message)
                }
                Err(ConfigError::Default(e @ FactoryError::BadValue { .. })) => {
                    self.d.error(format!("{at}/value"), e.to_string())
                }
                Err(e) => self.d.error(format!("{at}/name"), e.to_string()),
            }
        }
    }

    fn world(&mut self, world: &Value) {
        if !world.is_object() {
            self.d.error("/world", format!("expected an object, got {}", show(world)));
            return;
        }
        for (i, b) in self.d.array(world, "/world", "buildings", false).iter().enumerate() {
            self.building(b, &format!("/world/buildings/{i}"));
        }
        for (i, r) in self.d.array(world, "/world", "regionsOfInterest", false).iter().enumerate() {
            let at = format!("/world/regionsOfInterest/{i}");
            match six_numbers(r) {
                Some(v) => {
                    InterestRegion::create(&mut self.sim, BoxValue::from_array(v))
                        .expect("regions are registered");
                }
                None => self.d.error(
                    at,
                    format!("expected 6 numbers [xMin, xMax, yMin, yMax, zMin, zMax], got {}", show(r)),
                ),
            }
        }
    }

    fn building(&mut self, b: &Value, at: &str) {
        let mut attrs: Vec<(&str, AttrInput<'_>)> = Vec::new();
        let boundaries = self.d.member(b, at, "boundaries", true).and_then(|v| {
            let ok = six_numbers(v).is_some();
            if !ok {
                self.d.error(
                    format!("{at}/boundaries"),
                    format!("expected 6 numbers [xMin, xMax, yMin, yMax, zMin, zMax], got {}", show(v)),
                );
            }
            ok.then_some(v)
        });
        let Some(boundaries) = boundaries else { return };
        attrs.push(("Boundaries", AttrInput::Json(boundaries)));
        let kind = self.d.string(b, at, "type", false).map(|t| (t, ["residential", "office", "commercial"]));
        let walls = self
            .d
            .string(b, at, "walls", false)
            .map(|w| (w, ["wood", "concreteWithWindows", "concreteWithoutWindows", "stoneBlocks"]));
        let mut names = Vec::new();
        for (key, attr, found) in [
            ("type", "Type", kind.map(|(v, a)| (v, a.to_vec()))),
            ("walls", "ExternalWallsType", walls.map(|(v, a)| (v, a.to_vec()))),
        ] {
            let Some((value, accepted)) = found else { continue };
            match accepted.iter().position(|a| *a == value) {
                Some(_) => names.push((attr, upper_first(value))),
                None => self.d.error(
                    format!("{at}/{key}"),
                    format!("expected one of {}, got {value:?}", accepted.join(", ")),
                ),
            }
        }
        let floors = self.d.member(b, at, "floors", false);
        if let Some(f) = floors {
            attrs.push(("NFloors", AttrInput::Json(f)));
        }
        let rooms = self.d.member(b, at, "rooms", false);
        let rooms_xy = rooms.and_then(|r| r.as_array()).filter(|r| r.len() == 2);
        if rooms.is_some() && rooms_xy.is_none() {
            self.d.error(
                format!("{at}/rooms"),
                format!(
                    "expected 2 integers [nRoomsX, nRoomsY], got {}",
                    show(rooms.unwrap_or(&Value::Null))
                ),
            );
        }
        if let Some(r) = rooms_xy {
            attrs.push(("NRoomsX", AttrInput::Json(&r[0])));
            attrs.push(("NRoomsY", AttrInput::Json(&r[1])));
        }
        for (attr, value) in &names {
            attrs.push((attr, AttrInput::Str(value)));
        }
        if let Err(e) = Building::create(&mut self.sim, &attrs) {
            self.d.error(at, e.to_string());
        }
    }

    fn entity(&mut self, group: Group, index: usize, e: &Value, at: &str) {
        let node = match group {
            Group::Node => self.sim.root(iodsim_models::node::NODE_LIST)[index],
            Group::Drone => self.drones[index],
            Group::Zsp => self.zsps[index],
        };
        if !e.is_object() {
            self.d.error(at, format!("expected an entity object, got {}", show(e)));
            return;
        }
        if let Some(m) = self.d.member(e, at, "mobilityModel", true) {
            self.mobility(node, m, &format!("{at}/mobilityModel"));
        }
        self.stacks.install_devices(&mut self.d, &mut self.sim, node, e, at, (group.key(), index));
        self.applications(node, e, at);
        if group == Group::Drone {
            self.drone_parts(node, e, at);
        }
    }

    fn mobility(&mut self, node: ObjectId, m: &Value, at: &str) {
        if m.get("initialPosition").is_some() {
            self.d.error(format!("{at}/initialPosition"), "initialPosition is not used by IoD-Sim (give the position as an attribute of the mobility model)");
        }
        let Some(f) = factory(&mut self.d, self.sim.registry(), m, at, "ns3::MobilityModel") else { return };
        match self.sim.create_from_factory(&f) {
            Ok(id) => {
                self.sim.aggregate(node, id).expect("a new node has no mobility model");
                let info = self.sim.create::<MobilityBuildingInfo>().expect("registered");
                self.sim.aggregate(id, info).expect("one building info per node");
            }
            Err(e) => self.d.error(at, e.to_string()),
        }
    }

    /// Applications are created by name with their attributes (every bad name or value is
    /// reported) and installed on the node. They talk through the node's devices, which need
    /// the radios: until those exist, a scenario with applications is refused by its
    /// `netDevices` (or, for remotes, by the backbone) rather than here.
    fn applications(&mut self, node: ObjectId, e: &Value, at: &str) {
        for (i, app) in self.d.array(e, at, "applications", false).iter().enumerate() {
            let ptr = format!("{at}/applications/{i}");
            let Some(f) = factory(&mut self.d, self.sim.registry(), app, &ptr, "ns3::Application") else {
                continue;
            };
            match self.sim.create_from_factory(&f) {
                Ok(id) => {
                    if let Err(err) = install_application(&mut self.sim, node, id) {
                        self.d.error(ptr, err.to_string());
                    }
                }
                Err(err) => self.d.error(ptr, err.to_string()),
            }
        }
    }

    fn drone_parts(&mut self, drone: ObjectId, e: &Value, at: &str) {
        if let Some(m) = self.d.member(e, at, "mechanics", false) {
            if let Some(f) =
                factory(&mut self.d, self.sim.registry(), m, &format!("{at}/mechanics"), "ns3::Drone")
            {
                if f.type_name != <Drone as iodsim_core::ObjectType>::NAME {
                    self.d.error(
                        format!("{at}/mechanics/name"),
                        format!("mechanics must be ns3::Drone, got {}", f.type_name),
                    );
                }
                for (name, value) in f.values {
                    if let Err(err) = self.sim.set_attribute(drone, name, AttrInput::Value(value)) {
                        self.d.error(format!("{at}/mechanics"), err.to_string());
                    }
                }
            }
        }
        match self.d.member(e, at, "battery", false) {
            Some(battery) => {
                let ptr = format!("{at}/battery");
                if let Some(f) = factory(&mut self.d, self.sim.registry(), battery, &ptr, "ns3::EnergySource") {
                    match install_drone_energy(&mut self.sim, Handle::<Drone>::from_id(drone), f) {
                        Ok(wired) => {
                            let index = self.drones.iter().position(|d| *d == drone).expect("a drone of this scenario");
                            if self.energy.len() <= index {
                                self.energy.resize(index + 1, None);
                            }
                            self.energy[index] = Some(wired);
                        }
                        Err(err) => self.d.error(ptr, err.to_string()),
                    }
                }
            }
            None if e.get("peripherals").is_some() => {
                self.d.error(at, "a drone with peripherals needs \"mechanics\" and \"battery\" (IoD-Sim reads peripherals only then)")
            }
            None => {}
        }
        let mut recipes = Vec::new();
        let mut pointers = Vec::new();
        for (i, p) in self.d.array(e, at, "peripherals", false).iter().enumerate() {
            let ptr = format!("{at}/peripherals/{i}");
            if let Some(f) = factory(&mut self.d, self.sim.registry(), p, &ptr, "ns3::DronePeripheral") {
                recipes.push(f);
                pointers.push(ptr);
            }
        }
        if recipes.is_empty() {
            return;
        }
        if let Err(err) = install_peripherals(&mut self.sim, drone, &recipes) {
            let ptr = match &err {
                PeripheralError::Create { index, .. }
                | PeripheralError::NotAPeripheral { index, .. }
                | PeripheralError::NoStorage { index } => pointers[*index].clone(),
                PeripheralError::UnknownRegion { index, .. } => format!("{}/attributes", pointers[*index]),
                _ => format!("{at}/peripherals"),
            };
            self.d.error(ptr, err.to_string());
        }
    }

    fn remote(&mut self, index: usize, r: &Value, at: &str) {
        match self.d.member(r, at, "networkLayer", true) {
            Some(v) if v.as_u64().is_some() => {}
            Some(v) => self.d.error(
                format!("{at}/networkLayer"),
                format!("expected a non-negative integer, got {}", show(v)),
            ),
            None => {}
        }
        if self.d.member(r, at, "applications", true).is_some() {
            let node = self.remotes[index];
            self.applications(node, r, at);
        }
    }
}

fn six_numbers(v: &Value) -> Option<[f64; 6]> {
    let a = v.as_array().filter(|a| a.len() == 6)?;
    let nums: Option<Vec<f64>> = a.iter().map(Value::as_f64).collect();
    nums?.try_into().ok()
}

fn upper_first(s: &str) -> String {
    let mut c = s.chars();
    c.next().map(|f| f.to_uppercase().collect::<String>() + c.as_str()).unwrap_or_default()
}
