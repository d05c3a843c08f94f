//! Mobility: where a node is and how fast it moves, at any simulated time.
//!
//! [`MobilityModel`] is the interface every model implements (ns-3 `ns3::MobilityModel`,
//! registered as an interface type): position and velocity *at a given time*, `set_position`,
//! and the `CourseChange` trace source. Radios, the energy model and the report ask it.
//!
//! Models, from the simplest:
//! - ns-3 basics: [`ConstantPositionMobilityModel`], [`ConstantVelocityMobilityModel`],
//!   [`ConstantAccelerationMobilityModel`], [`WaypointMobilityModel`].
//! - IoD-Sim drones: [`ConstantAccelerationDroneMobilityModel`] and
//!   [`ParametricSpeedDroneMobilityModel`] fly a [`FlightPlan`] along the paper's Bézier curves
//!   with interest levels ([`curve`]), split at interest-0 points where the drone rests
//!   ([`trajectory`]).
//!
//! Every model evaluates its kinematics in closed form at the instant asked for, so results do
//! not depend on how often a model is queried (IoD-Sim's drone models integrate between queries;
//! spec §3.9 and §7 rows 6–9). The exception is opt-in: the drone models' `ReferenceCompat`
//! attribute (set for a whole scenario by [`crate::set_reference_compat`]) reproduces IoD-Sim's
//! numerics, including its lazy evaluation, so that their results depend on the query instants
//! as the reference's do. `CourseChange` fires at the instants where the motion changes
//! (set by the user, at a waypoint, at the start and end of each flight and of each
//! acceleration phase); those instants are scheduled as events when the model is initialized.
//!
//! Units: metres, seconds, metres per second.
//!
//! ```
//! use iodsim_core::{attribute::Vector, AttrInput, Simulation, Time};
//! use iodsim_models::mobility::MobilityModel;
//!
//! let mut sim = Simulation::new();
//! let plan = serde_json::json!([
//!     {"position": [0.0, 0.0, 0.0], "interest": 0, "restTime": 1.0},
//!     {"position": [100.0, 0.0, 0.0], "interest": 0}
//! ]);
//! let drone = sim
//!     .create_by_name("ns3::ConstantAccelerationDroneMobilityModel", &[("FlightPlan", AttrInput::Json(&plan))])
//!     .unwrap();
//! sim.run().unwrap(); // plans the flight
//! let m = sim.get_as::<dyn MobilityModel>(drone).unwrap();
//! // Rest 1 s, then 5 s accelerating at 2 m/s^2 to 10 m/s: 25 m, at top speed.
//! assert!((m.position(Time::from_secs(6)) - Vector::new(25.0, 0.0, 0.0)).norm() < 1e-9);
//! assert!((m.velocity(Time::from_secs(6)).norm() - 10.0).abs() < 1e-9);
//! ```

mod constant_acceleration;
mod constant_acceleration_drone;
mod constant_position;
mod constant_velocity;
pub mod curve;
mod drone_common;
pub mod flight_plan;
mod notify;
mod parametric_speed_drone;
mod reference;
pub mod trajectory;
mod waypoint;

pub use constant_acceleration::ConstantAccelerationMobilityModel;
pub use constant_acceleration_drone::ConstantAccelerationDroneMobilityModel;
pub use constant_position::ConstantPositionMobilityModel;
pub use constant_velocity::ConstantVelocityMobilityModel;
pub use flight_plan::{FlightPlan, FlightPlanError, InterestPoint};
pub use parametric_speed_drone::ParametricSpeedDroneMobilityModel;
pub use waypoint::{Waypoint, WaypointError, WaypointMobilityModel};

use iodsim_core::attribute::{AttrKind, Unit, Vector};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_interface, Object, Time, TracedCallback};

/// Argument of the `CourseChange` trace source: the state right after the change (ns-3 passes
/// the model itself; its position and velocity are what sinks read).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CourseChange {
    /// Position (m).
    pub position: Vector,
    /// Velocity (m/s).
    pub velocity: Vector,
}

/// Position and velocity of a node over simulated time (ns-3 `ns3::MobilityModel`).
///
/// Getters take the time they are asked about (normally `sim.now()`); they have no side effect,
/// so asking twice, or asking about another instant, never changes the motion. The one
/// exception is a drone model with `ReferenceCompat` on, which recomputes lazily at the instants
/// it is asked about, as IoD-Sim does (its docs say how).
pub trait MobilityModel: Object {
    /// Position (m) at `now`.
    fn position(&self, now: Time) -> Vector;
    /// Velocity (m/s) at `now`.
    fn velocity(&self, now: Time) -> Vector;
    /// Places the node at `position` at time `now`; what happens next depends on the model
    /// (a constant-velocity node moves on from there, a waypoint node holds it until its next
    /// waypoint). Fires `CourseChange` unless the model documents otherwise.
    fn set_position(&mut self, now: Time, position: Vector);
    /// The `CourseChange` trace source.
    fn course_change(&mut self) -> &mut TracedCallback<CourseChange>;
    /// An upper bound (m/s) of the speed at every instant from now on, when the model can
    /// promise one: a drone following its planned flight. `None` (the default) for models whose
    /// position can be set at will. Pollers use it to skip checks that cannot see a change.
    fn speed_bound(&self) -> Option<f64> {
        None
    }

    /// Distance (m) between this node and `other` at `now` (ns-3 `GetDistanceFrom`).
    fn distance_from(&self, now: Time, other: &dyn MobilityModel) -> f64 {
        (self.position(now) - other.position(now)).norm()
    }
}

fn describe_mobility(t: TypeBuilder<dyn MobilityModel>) -> TypeBuilder<dyn MobilityModel> {
    t.help("Position and velocity of a node over time.")
        .group("Mobility")
        .attr_timed(
            "Position",
            "The current position of the node.",
            AttrKind::Vector(Unit::Meter),
            Vector::zeros(),
            |m, now| m.position(now),
            |m, now, p| m.set_position(now, p),
        )
        .attr_timed_read_only(
            "Velocity",
            "The current velocity of the node.",
            AttrKind::Vector(Unit::MeterPerSecond),
            |m, now| m.velocity(now),
        )
        .trace("CourseChange", "The position or velocity changed; carries both, after the change.", |m| {
            m.course_change()
        })
}
register_interface!(dyn MobilityModel, "ns3::MobilityModel", describe_mobility);

iodsim_core::log_component!("MobilityModel", "iodsim::mobility");
iodsim_core::log_component!("Curve", "iodsim::mobility");
iodsim_core::log_component!("Planner", "iodsim::mobility");
iodsim_core::log_component!("ConstantAccelerationDroneMobilityModel", "iodsim::mobility");
iodsim_core::log_component!("ConstantAccelerationFlight", "iodsim::mobility");
iodsim_core::log_component!("ParametricSpeedDroneMobilityModel", "iodsim::mobility");
iodsim_core::log_component!("ParametricSpeedFlight", "iodsim::mobility");

/// Fires `m`'s `CourseChange` with its state at `now` (skipped when nothing is connected).
pub(crate) fn fire_course_change<M: MobilityModel + ?Sized>(m: &mut M, now: Time) {
    if m.course_change().is_connected() {
        let args = CourseChange { position: m.position(now), velocity: m.velocity(now) };
        m.course_change().fire(now, &args);
    }
}

#[cfg(test)]
pub(crate) mod test_util {
    use super::CourseChange;
    use iodsim_core::attribute::Vector;
    use iodsim_core::Time;
    use std::cell::RefCell;
    use std::rc::Rc;

    /// A shared log of `CourseChange` firings.
    pub type Log = Rc<RefCell<Vec<(Time, Vector, Vector)>>>;

    /// A sink that appends to `log`.
    pub fn recorder(log: &Log) -> impl FnMut(Time, &CourseChange) + Clone + 'static {
        let log = log.clone();
        move |t, c: &CourseChange| log.borrow_mut().push((t, c.position, c.velocity))
    }

    /// Asserts two vectors agree to `tol` in every coordinate.
    #[track_caller]
    pub fn assert_close(a: Vector, b: Vector, tol: f64) {
        assert!((a - b).amax() <= tol, "{a:?} != {b:?} (tolerance {tol})");
    }
}
