//! `ns3::DroneEnergyModel`: the rotary-wing power model of the IoD-Sim paper (spec §3.2).

use super::{DeviceEnergyModel, EnergyError};
use crate::drone::{Drone, GRAVITY};
use crate::mobility::MobilityModel;
use crate::peripherals::peripheral_power;
use iodsim_core::attribute::{AttrKind, Vector};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, InitError, Object, ObjectId, ObjectType, Simulation, Time};

/// Air density the model uses (kg/m^3), as IoD-Sim (sea level, 15 °C).
pub const AIR_DENSITY: f64 = 1.225;

/// Which profile-drag term the power model uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DragModel {
    /// The paper's `P_drag = (1/8) · C_D0 · ρ · A · |v_xy|³` (our default).
    Paper,
    /// Always 0, as the reference computes it (`1/8` in integer arithmetic; spec §7 row 1).
    Zero,
}

/// The terms of a drone's power draw (W).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PowerBreakdown {
    /// Induced power of level flight, `P_level`.
    pub level: f64,
    /// Profile drag power, `P_drag`.
    pub drag: f64,
    /// Climb power `max(0, W · v_z)`, `P_vertical`.
    pub vertical: f64,
    /// Power of the drone's peripherals.
    pub peripherals: f64,
}

impl PowerBreakdown {
    /// `P_level + P_drag + P_vertical` (W).
    pub fn mechanical(&self) -> f64 {
        self.level + self.drag + self.vertical
    }
    /// Mechanical plus peripheral power (W).
    pub fn total(&self) -> f64 {
        self.mechanical() + self.peripherals
    }
}

/// Mechanical power (W) of a rotary-wing drone of `mass` kg with total rotor disk area `area` m²
/// and profile drag coefficient `drag_coefficient`, flying at `velocity` m/s:
///
/// ```text
/// W = m·9.81    V_h = sqrt(W / (2ρA))    v_xy² = v_x² + v_y²
/// P_level = W² / (√2·ρ·A) / sqrt(v_xy² + sqrt(v_xy⁴ + 4·V_h⁴))
/// P_drag  = (1/8)·C_D0·ρ·A·|v_xy|³        P_vertical = max(0, W·v_z)
/// ```
///
/// A massless drone draws nothing. With a mass and no rotor area the level power is infinite
/// ([`DroneEnergyModel`] refuses that case).
///
/// ```
/// use iodsim_models::energy::{rotor_power, DragModel};
/// use nalgebra::Vector3;
/// let hover = rotor_power(0.75, 0.18, 0.08, Vector3::zeros(), DragModel::Paper);
/// assert!((hover.level - 30.052).abs() < 1e-3);
/// ```
pub fn rotor_power(
    mass: f64,
    area: f64,
    drag_coefficient: f64,
    velocity: Vector,
    drag: DragModel,
) -> PowerBreakdown {
    let weight = mass * GRAVITY;
    if weight <= 0.0 {
        return PowerBreakdown::default();
    }
    let v_h2 = weight / (2.0 * AIR_DENSITY * area);
    let v_xy2 = velocity.x * velocity.x + velocity.y * velocity.y;
    let level = weight * weight
        / (std::f64::consts::SQRT_2 * AIR_DENSITY * area)
        / (v_xy2 + (v_xy2 * v_xy2 + 4.0 * v_h2 * v_h2).sqrt()).sqrt();
    let drag = match drag {
        DragModel::Paper => 0.125 * drag_coefficient * AIR_DENSITY * area * v_xy2 * v_xy2.sqrt(),
        DragModel::Zero => 0.0,
    };
    let vertical = (weight * velocity.z).max(0.0);
    PowerBreakdown { level, drag, vertical, peripherals: 0.0 }
}

/// The energy model of a drone (IoD-Sim `ns3::DroneEnergyModel`): draws
/// `I = (P_mech + P_periph) / V_supply` with `P_mech` from [`rotor_power`] at the velocity of the
/// drone's aggregated `MobilityModel` at the time of the query, and `P_periph` the power of the
/// peripherals in the drone's aggregated `DronePeripheralContainer` in their current states
/// ([`peripheral_power`]; 0 without a container). No current is drawn while the simulated time is
/// ≤ 0 (as in the reference).
///
/// `ReferenceCompat` (iodsim extension, default false): drag power 0, as the reference computes
/// it. See [`set_reference_compat`](super::set_reference_compat) for the scenario-wide switch.
#[derive(Debug, Default)]
pub struct DroneEnergyModel {
    drone: Option<ObjectId>,
    source: Option<ObjectId>,
    reference_compat: bool,
}

impl DroneEnergyModel {
    /// The drone whose power this model computes.
    pub fn drone(&self) -> Option<ObjectId> {
        self.drone
    }
    /// Sets the drone (done by [`install_drone_energy`](super::install_drone_energy)).
    pub fn set_drone(&mut self, drone: ObjectId) {
        self.drone = Some(drone);
    }
    /// Whether the reference's numerics (no drag power) are on.
    pub fn reference_compat(&self) -> bool {
        self.reference_compat
    }
    /// The drag term in use.
    pub fn drag_model(&self) -> DragModel {
        if self.reference_compat {
            DragModel::Zero
        } else {
            DragModel::Paper
        }
    }

    /// The power terms at `sim.now()` (W), whatever the time (unlike [`current`](Self::current)).
    ///
    /// # Errors
    /// If the drone is not set or missing, has no mobility model, or has a mass but no rotor
    /// area.
    pub fn power(&self, sim: &Simulation) -> Result<PowerBreakdown, EnergyError> {
        let drone_id = self.drone.ok_or(EnergyError::NoDrone)?;
        let drone = sim.get_as::<Drone>(drone_id)?;
        if drone.mass() > 0.0 && drone.rotor_disk_area() <= 0.0 {
            return Err(EnergyError::NoRotorArea { drone: drone_id });
        }
        let mobility = sim
            .find_aggregate::<dyn MobilityModel>(drone_id)
            .ok_or(EnergyError::NoMobility { drone: drone_id })?;
        let velocity = sim.get_as::<dyn MobilityModel>(mobility)?.velocity(sim.now());
        let mut p = rotor_power(
            drone.mass(),
            drone.rotor_disk_area(),
            drone.drag_coefficient(),
            velocity,
            self.drag_model(),
        );
        p.peripherals = peripheral_power(sim, drone_id);
        Ok(p)
    }

    fn node_id(&self, sim: &Simulation) -> Option<u32> {
        Some(sim.get_as::<Drone>(self.drone?).ok()?.node().id())
    }
}

impl Object for DroneEnergyModel {
    fn initialize(&mut self, me: ObjectId, sim: &mut Simulation) -> Result<(), InitError> {
        let fail = |e: EnergyError| InitError { type_name: Self::NAME, object: me, reason: e.to_string() };
        // Checks the drone, its mechanics and its mobility model once, before the first query.
        self.power(sim).map(drop).map_err(fail)
    }
}

impl DeviceEnergyModel for DroneEnergyModel {
    fn current(&self, sim: &Simulation, supply_voltage: f64) -> Result<f64, EnergyError> {
        if sim.now() <= Time::ZERO {
            return Ok(0.0);
        }
        let p = self.power(sim)?;
        const TARGET: &str = "iodsim::energy::drone_energy_model";
        if tracing::enabled!(target: TARGET, tracing::Level::DEBUG) {
            let id = self.node_id(sim).unwrap_or(u32::MAX);
            // `Shortest` is `{}` of the f64, written faster (a line per term per update).
            use iodsim_core::text::Shortest as S;
            tracing::debug!(
                target: TARGET,
                "DroneEnergyModel:Peripherals Power Consumption on Drone #{id}: {} W",
                S(p.peripherals)
            );
            tracing::trace!(target: TARGET, "Plevel for Drone #{id}: {} W", S(p.level));
            tracing::trace!(target: TARGET, "Pdrag for Drone #{id}: {} W", S(p.drag));
            tracing::trace!(target: TARGET, "Pvertical for Drone #{id}: {} W", S(p.vertical));
            tracing::trace!(target: TARGET, "Mechanical Power Consumption for Drone #{id}: {} W", S(p.mechanical()));
            tracing::trace!(target: TARGET, "Total Power Consumption for Drone #{id}: {} W", S(p.total()));
            tracing::trace!(target: TARGET, "Current draw for Drone #{id}: {} A", S(p.total() / supply_voltage));
        }
        Ok(p.total() / supply_voltage)
    }
    fn energy_source(&self) -> Option<ObjectId> {
        self.source
    }
    fn set_energy_source(&mut self, source: ObjectId) {
        self.source = Some(source);
    }
    fn handle_energy_depletion(&mut self, _me: ObjectId, sim: &mut Simulation) {
        let id = self.node_id(sim).unwrap_or(u32::MAX);
        tracing::debug!(
            target: "iodsim::energy::drone_energy_model",
            "DroneEnergyModel:LowBatteryThreshold on Drone #{id} crossed at {} seconds.",
            sim.now().as_secs_f64()
        );
    }
}

impl ObjectType for DroneEnergyModel {
    const NAME: &'static str = "ns3::DroneEnergyModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Power draw of a rotary-wing drone (level, drag and climb power) plus its peripherals.")
            .group("Energy")
            .parent::<dyn DeviceEnergyModel>()
            .implements::<dyn DeviceEnergyModel>(|m| m, |m| m)
            .attr(
                "ReferenceCompat",
                "iodsim extension: compute the drag power as 0, as the reference does.",
                AttrKind::Bool,
                false,
                |m| m.reference_compat,
                |m, v| m.reference_compat = v,
            )
    }
}
register_type!(DroneEnergyModel);
