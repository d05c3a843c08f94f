//! `ns3::DronePeripheralContainer`: installs a drone's peripherals and switches them by region.

use super::input::InputPeripheral;
use super::peripheral::{set_state, DronePeripheral, PeripheralState};
use super::storage::StoragePeripheral;
use crate::mobility::MobilityModel;
use crate::world::{region_clearance, region_status, RegionStatus, INTEREST_REGION_LIST};
use iodsim_core::attribute::{AttrKind, ObjectFactory};
use iodsim_core::object::AggregateError;
use iodsim_core::registry::{FactoryError, TypeBuilder};
use iodsim_core::{register_type, Object, ObjectError, ObjectId, ObjectType, Simulation, Time};
use std::fmt;

/// The peripherals of one drone, aggregated to it. Every `RoICheckInterval` it compares the
/// drone's position with the regions of interest of each peripheral that lists some.
///
/// Checks that cannot see a change are skipped: when the drone's mobility model bounds its
/// speed (a drone following its plan), the next check is the last instant of the
/// `RoICheckInterval` grid before the drone could have reached the nearest region boundary.
/// The switching instants are those of checking at every grid instant, with a fraction of
/// the events (paper_s1: 15,300 checks become a few hundred).
#[derive(Debug)]
pub struct DronePeripheralContainer {
    peripherals: Vec<ObjectId>,
    drone: Option<ObjectId>,
    roi_check_interval: Time,
}

impl Default for DronePeripheralContainer {
    fn default() -> Self {
        DronePeripheralContainer {
            peripherals: Vec::new(),
            drone: None,
            roi_check_interval: Time::from_millis(10),
        }
    }
}

impl Object for DronePeripheralContainer {}

impl ObjectType for DronePeripheralContainer {
    const NAME: &'static str = "ns3::DronePeripheralContainer";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The peripherals of a drone: installation, storage linking and region triggering.")
            .group("Peripheral")
            .object_vec("PeripheralList", "The peripherals, the storage (if any) first.", "ns3::DronePeripheral", |c| &c.peripherals)
            .attr_text(
                "RoICheckInterval",
                "How often the drone's position is compared with the regions of interest (an iodsim extension: the reference checks whenever the position is recomputed).",
                AttrKind::time().min(1e-9),
                "10ms",
                |c| c.roi_check_interval,
                |c, v| c.roi_check_interval = v,
            )
    }
}
register_type!(DronePeripheralContainer);

impl DronePeripheralContainer {
    /// The peripherals, storage first.
    pub fn peripherals(&self) -> &[ObjectId] {
        &self.peripherals
    }

    fn check_regions(sim: &mut Simulation, me: ObjectId, _: u64) {
        let Ok(c) = sim.get::<DronePeripheralContainer>(me) else { return };
        let (drone, interval, count) = (c.drone, c.roi_check_interval, c.peripherals.len());
        let now = sim.now();
        let mobility = drone
            .and_then(|d| sim.find_aggregate::<dyn MobilityModel>(d))
            .and_then(|m| sim.get_as::<dyn MobilityModel>(m).ok())
            .map(|m| (m.position(now), m.speed_bound()));
        let mut clearance = f64::INFINITY;
        let mut watched = false;
        if let Some((p, _)) = mobility {
            for i in 0..count {
                let Some(id) =
                    sim.get::<DronePeripheralContainer>(me).ok().and_then(|c| c.peripherals.get(i).copied())
                else {
                    break;
                };
                let Ok(base) = sim.get_as::<DronePeripheral>(id) else { continue };
                if base.roi_trigger().is_empty() {
                    continue;
                }
                watched = true;
                clearance = clearance.min(region_clearance(sim, Some(base.roi_trigger()), &p));
                let next = match region_status(sim, Some(base.roi_trigger()), &p) {
                    RegionStatus::NoRegions | RegionStatus::Inside(_) => PeripheralState::On,
                    RegionStatus::Outside if base.state() == PeripheralState::On => PeripheralState::Idle,
                    RegionStatus::Outside => base.state(),
                };
                let _ = set_state(sim, id, next);
            }
        }
        let speed = mobility.and_then(|(_, v)| v);
        let steps = if watched { grid_steps_before_change(clearance, speed, interval) } else { 1 };
        let _ = sim.schedule_call(interval * steps, Self::check_regions, me, 0);
    }
}

/// How many `interval`s the next region check can wait: the whole intervals a drone at most
/// `speed` m/s needs to move `clearance` m (at least 1, at most [`MAX_SKIPPED_CHECKS`]); 1 when
/// the speed is unknown.
fn grid_steps_before_change(clearance: f64, speed: Option<f64>, interval: Time) -> i64 {
    let Some(speed) = speed.filter(|v| *v >= 0.0) else { return 1 };
    // A hair less than the exact quotient, so that rounding never skips the crossing instant.
    let steps = clearance / speed / interval.as_secs_f64() * (1.0 - 1e-9);
    if steps.is_nan() {
        return 1;
    }
    (steps.floor() as i64).clamp(1, MAX_SKIPPED_CHECKS)
}

/// The longest wait between two region checks, in `RoICheckInterval`s (also the wait of a
/// drone at rest for good).
const MAX_SKIPPED_CHECKS: i64 = 1000;

/// Why a drone's peripherals could not be installed.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum PeripheralError {
    /// Peripheral `index` could not be created.
    Create {
        /// Position in the list.
        index: usize,
        /// What was wrong.
        error: FactoryError,
    },
    /// The type is not a peripheral.
    NotAPeripheral {
        /// Position in the list.
        index: usize,
        /// The type given.
        type_name: &'static str,
    },
    /// `RoITrigger` names a region that does not exist.
    UnknownRegion {
        /// Position in the list.
        index: usize,
        /// The region index.
        region: u32,
        /// How many regions exist.
        regions: usize,
    },
    /// An input peripheral has `HasStorage` but the drone carries no storage.
    NoStorage {
        /// Position in the list.
        index: usize,
    },
    /// The drone or a peripheral cannot be reached.
    Object(ObjectError),
    /// The container cannot be aggregated to the drone (it already has one).
    Aggregate(AggregateError),
}

impl fmt::Display for PeripheralError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PeripheralError::Create { index, error } => write!(f, "peripheral {index}: {error}"),
            PeripheralError::NotAPeripheral { index, type_name } => {
                write!(f, "peripheral {index}: {type_name} is not a ns3::DronePeripheral")
            }
            PeripheralError::UnknownRegion { index, region, regions } => write!(
                f,
                "peripheral {index}: RoITrigger names region {region}, but there {} {regions} region{} (indices from 0)",
                if *regions == 1 { "is" } else { "are" },
                if *regions == 1 { "" } else { "s" }
            ),
            PeripheralError::NoStorage { index } => {
                write!(f, "peripheral {index}: HasStorage is true but the drone carries no ns3::StoragePeripheral")
            }
            PeripheralError::Object(e) => write!(f, "{e}"),
            PeripheralError::Aggregate(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for PeripheralError {}

impl From<ObjectError> for PeripheralError {
    fn from(e: ObjectError) -> Self {
        PeripheralError::Object(e)
    }
}

/// Creates a drone's peripherals from their recipes (each with only its own attributes: nothing
/// leaks from one peripheral to the next), pins the first storage at index 0, links input
/// peripherals with `HasStorage` to it, switches every peripheral to IDLE and those without
/// `RoITrigger` to ON, and starts watching the regions. Returns the container.
pub fn install_peripherals(
    sim: &mut Simulation,
    drone: ObjectId,
    recipes: &[ObjectFactory],
) -> Result<ObjectId, PeripheralError> {
    let regions = sim.root(INTEREST_REGION_LIST).len();
    let mut ids = Vec::with_capacity(recipes.len());
    for (index, recipe) in recipes.iter().enumerate() {
        if !sim.registry().is_subtype(recipe.type_name, DronePeripheral::NAME) {
            return Err(PeripheralError::NotAPeripheral { index, type_name: recipe.type_name });
        }
        let id = sim.create_from_factory(recipe).map_err(|error| PeripheralError::Create { index, error })?;
        let base = sim.get_as_mut::<DronePeripheral>(id)?;
        base.set_drone(drone);
        if let Some(&region) = base.roi_trigger().iter().find(|&&r| r as usize >= regions) {
            return Err(PeripheralError::UnknownRegion { index, region, regions });
        }
        ids.push((index, id));
    }
    if let Some(pos) = ids.iter().position(|(_, id)| sim.get::<StoragePeripheral>(*id).is_ok()) {
        let storage = ids.remove(pos);
        ids.insert(0, storage);
    }
    let storage = ids.first().map(|(_, id)| *id).filter(|id| sim.get::<StoragePeripheral>(*id).is_ok());
    for &(index, id) in &ids {
        if let Ok(input) = sim.get_mut::<InputPeripheral>(id) {
            if input.has_storage() {
                input.link_storage(storage.ok_or(PeripheralError::NoStorage { index })?);
            }
        }
    }
    let container = sim
        .create::<DronePeripheralContainer>()
        .map_err(|error| PeripheralError::Create { index: 0, error })?;
    let list: Vec<ObjectId> = ids.iter().map(|(_, id)| *id).collect();
    {
        let c = sim.get_mut::<DronePeripheralContainer>(container)?;
        c.peripherals = list.clone();
        c.drone = Some(drone);
    }
    sim.aggregate(drone, container).map_err(PeripheralError::Aggregate)?;
    for &id in &list {
        set_state(sim, id, PeripheralState::Idle)?;
        if sim.get_as::<DronePeripheral>(id)?.roi_trigger().is_empty() {
            set_state(sim, id, PeripheralState::On)?;
        }
    }
    let triggered =
        list.iter().any(|id| sim.get_as::<DronePeripheral>(*id).is_ok_and(|p| !p.roi_trigger().is_empty()));
    if triggered {
        sim.schedule_call(Time::ZERO, DronePeripheralContainer::check_regions, container.id(), 0)
            .expect("zero delay");
    }
    Ok(container.id())
}

/// Power drawn now by all peripherals of a drone (W); 0 without peripherals.
pub fn peripheral_power(sim: &Simulation, drone: ObjectId) -> f64 {
    let Some(c) = sim.find_aggregate::<DronePeripheralContainer>(drone) else { return 0.0 };
    let Ok(c) = sim.get::<DronePeripheralContainer>(c) else { return 0.0 };
    c.peripherals
        .iter()
        .filter_map(|p| sim.get_as::<DronePeripheral>(*p).ok())
        .map(DronePeripheral::power)
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::InterestRegion;
    use crate::Drone;
    use iodsim_core::attribute::BoxValue;
    use serde_json::json;

    fn recipe(sim: &Simulation, json: serde_json::Value) -> ObjectFactory {
        sim.registry().factory_from_json(&json, "ns3::DronePeripheral").unwrap()
    }

    /// A drone flying along x at 10 m/s from x = 0, a region over x in [50, 100].
    fn flying_drone() -> (Simulation, ObjectId) {
        let mut sim = Simulation::new();
        InterestRegion::create(&mut sim, BoxValue::from_array([50.0, 100.0, -10.0, 10.0, -10.0, 10.0]))
            .unwrap();
        let drone = Drone::create(&mut sim).unwrap().id();
        let m = sim.create_by_name("ns3::ConstantVelocityMobilityModel", &[]).unwrap();
        sim.with_as::<dyn MobilityModel, _>(m, |_, _| ()).unwrap();
        sim.get_mut::<crate::mobility::ConstantVelocityMobilityModel>(m)
            .unwrap()
            .set_velocity(Time::ZERO, iodsim_core::attribute::Vector::new(10.0, 0.0, 0.0));
        sim.aggregate(drone, m).unwrap();
        (sim, drone)
    }

    #[test]
    fn power_follows_the_region_and_storage_takes_input_only_inside() {
        let (mut sim, drone) = flying_drone();
        let recipes = [
            recipe(
                &sim,
                json!({"name": "ns3::DronePeripheral", "attributes": [
                {"name": "PowerConsumption", "value": [0, 1.0, 12.0]}, {"name": "RoITrigger", "value": [0]}]}),
            ),
            recipe(
                &sim,
                json!({"name": "ns3::InputPeripheral", "attributes": [
                {"name": "PowerConsumption", "value": [0, 0.5, 2.0]}, {"name": "DataRate", "value": 1000.0},
                {"name": "HasStorage", "value": true}, {"name": "RoITrigger", "value": [0]}]}),
            ),
            recipe(
                &sim,
                json!({"name": "ns3::StoragePeripheral", "attributes": [
                {"name": "PowerConsumption", "value": [0, 0.1, 0.2]}, {"name": "Capacity", "value": 1000000}]}),
            ),
        ];
        let c = install_peripherals(&mut sim, drone, &recipes).unwrap();
        let list = sim.get::<DronePeripheralContainer>(c).unwrap().peripherals().to_vec();
        assert!(sim.get::<StoragePeripheral>(list[0]).is_ok(), "storage pinned first");
        let power = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
        for t in [2, 7, 12] {
            let p = power.clone();
            sim.schedule(Time::from_secs(t), move |s| p.borrow_mut().push(peripheral_power(s, drone)))
                .unwrap();
        }
        sim.stop_at(Time::from_secs(15)).unwrap();
        sim.run().unwrap();
        // Outside (x = 20): idle 1.0 + 0.5 + storage on 0.2; inside (x = 70): 12 + 2 + 0.2.
        let p = power.borrow();
        assert!(
            (p[0] - 1.7).abs() < 1e-12 && (p[1] - 14.2).abs() < 1e-12 && (p[2] - 1.7).abs() < 1e-12,
            "{p:?}"
        );
        // The drone is inside from t = 5 s to t = 10 s (10 ms checks): 5 s of 1000 bit/s.
        let stored = sim.get::<StoragePeripheral>(list[0]).unwrap().used();
        assert!((4990..=5010).contains(&stored), "{stored}");
        let path =
            sim.config().get("/DroneList/0/$ns3::DronePeripheralContainer/PeripheralList/1/State").unwrap();
        assert_eq!(path[0].1.to_string(), "IDLE");
    }

    #[test]
    fn region_checks_skip_only_what_cannot_change() {
        // 10 m/s along x from x = 0; the region spans x in [33.333, 61.111]. Checking every
        // 10 ms switches ON at 3.34 s and IDLE at 6.12 s: the skipping checker must agree, with
        // a fraction of the 1,000 checks.
        let mut sim = Simulation::new();
        InterestRegion::create(&mut sim, BoxValue::from_array([33.333, 61.111, -10.0, 10.0, -10.0, 10.0]))
            .unwrap();
        let drone = Drone::create(&mut sim).unwrap().id();
        let plan = json!([{"position": [0, 0, 0], "interest": 0}, {"position": [100, 0, 0], "interest": 0}]);
        let m = sim
            .create_by_name(
                "ns3::ParametricSpeedDroneMobilityModel",
                &[
                    ("FlightPlan", iodsim_core::AttrInput::Json(&plan)),
                    ("SpeedCoefficients", iodsim_core::AttrInput::Json(&json!([10.0]))),
                ],
            )
            .unwrap();
        sim.aggregate(drone, m).unwrap();
        let camera = recipe(
            &sim,
            json!({"name": "ns3::DronePeripheral", "attributes": [
                {"name": "PowerConsumption", "value": [0, 1.0, 12.0]}, {"name": "RoITrigger", "value": [0]}]}),
        );
        install_peripherals(&mut sim, drone, &[camera]).unwrap();
        let changes = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
        let c2 = changes.clone();
        sim.config()
            .connect_without_context(
                "/DroneList/0/$ns3::DronePeripheralContainer/PeripheralList/0/StateChanged",
                move |t, (_, new): &(PeripheralState, PeripheralState)| {
                    c2.borrow_mut().push((t.as_millis(), *new))
                },
            )
            .unwrap();
        sim.stop_at(Time::from_secs(10)).unwrap();
        sim.run().unwrap();
        assert_eq!(*changes.borrow(), [(3340, PeripheralState::On), (6120, PeripheralState::Idle)]);
        assert!(sim.events_executed() < 100, "{} events", sim.events_executed());
        assert_eq!(
            grid_steps_before_change(1.0, Some(10.0), Time::from_millis(10)),
            9,
            "0.1 s to go, minus a hair"
        );
        assert_eq!(grid_steps_before_change(1.0, None, Time::from_millis(10)), 1);
        assert_eq!(
            grid_steps_before_change(f64::INFINITY, Some(0.0), Time::from_millis(10)),
            MAX_SKIPPED_CHECKS
        );
        assert_eq!(grid_steps_before_change(0.0, Some(0.0), Time::from_millis(10)), 1);
    }

    #[test]
    fn bad_peripheral_lists_are_named() {
        let (mut sim, drone) = flying_drone();
        let bad_region = recipe(
            &sim,
            json!({"name": "ns3::DronePeripheral", "attributes": [{"name": "RoITrigger", "value": [0, 3]}]}),
        );
        let e = install_peripherals(&mut sim, drone, &[bad_region]).unwrap_err().to_string();
        assert!(e.contains("region 3") && e.contains("1 region"), "{e}");
        let no_storage = recipe(
            &sim,
            json!({"name": "ns3::InputPeripheral", "attributes": [{"name": "HasStorage", "value": true}]}),
        );
        let e = install_peripherals(&mut sim, drone, &[no_storage]).unwrap_err().to_string();
        assert!(e.contains("HasStorage"), "{e}");
        let e = sim.registry().factory_from_json(&json!({"name": "ns3::DronePeripheral", "attributes": [{"name": "PowerConsumption", "value": [1.0, 2.0]}]}), "ns3::DronePeripheral").unwrap_err().to_string();
        assert!(e.contains("at least 3"), "{e}");
    }
}
