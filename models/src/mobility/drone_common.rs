//! What the two IoD-Sim drone mobility models share: the flight plan attributes, the planned
//! trajectory, the state before it is planned, `CourseChange`, and the `ReferenceCompat` switch
//! (IoD-Sim's numerics, evaluated lazily at query instants: [`super::reference`]).

use super::flight_plan::{FlightPlan, FLIGHT_PLAN};
use super::notify::Notifier;
use super::reference::LazyState;
use super::trajectory::{Motion, Trajectory};
use super::{fire_course_change, CourseChange, MobilityModel};
use iodsim_core::attribute::{AttrKind, Unit, Vector};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::ObjectType;
use iodsim_core::{InitError, ObjectId, Time, TracedCallback};

/// Default `CurveStep` of both drone models.
pub(crate) const DEFAULT_CURVE_STEP: f64 = 0.001;

/// The shared part of a drone mobility model.
#[derive(Debug)]
pub(crate) struct DroneFlight {
    pub flight_plan: FlightPlan,
    pub curve_step: f64,
    pub simulation_duration: Time,
    /// Where the drone is reported before its trajectory is planned (set by `set_position`).
    pub unplanned_position: Vector,
    pub trajectory: Option<Trajectory>,
    /// `trajectory.course_changes()`, computed once.
    changes: Vec<Time>,
    pub course_change: TracedCallback<CourseChange>,
    pub notifier: Notifier,
    /// `ReferenceCompat`: plan and evaluate as IoD-Sim does.
    pub reference_compat: bool,
    /// The last recomputation, in compat mode.
    lazy: LazyState,
    /// The planned trajectory's last answer: a transmission, an energy update and a sample
    /// often ask for the same instant several times.
    last: std::cell::Cell<Option<(Time, Vector, Vector)>>,
}

impl Default for DroneFlight {
    fn default() -> Self {
        DroneFlight {
            flight_plan: FlightPlan::default(),
            curve_step: DEFAULT_CURVE_STEP,
            simulation_duration: Time::from_secs(1),
            unplanned_position: Vector::zeros(),
            trajectory: None,
            changes: Vec::new(),
            course_change: TracedCallback::default(),
            notifier: Notifier::default(),
            reference_compat: false,
            lazy: LazyState::default(),
            last: std::cell::Cell::new(None),
        }
    }
}

impl DroneFlight {
    /// Plans the trajectory (at initialization).
    pub fn plan(
        &mut self,
        type_name: &'static str,
        me: ObjectId,
        profile: &dyn Fn(f64) -> Result<Box<dyn Motion>, String>,
    ) -> Result<(), InitError> {
        let err = |reason: String| InitError { type_name, object: me, reason };
        if self.flight_plan.is_empty() {
            return Err(err("attribute FlightPlan is empty: give at least one point".into()));
        }
        if !(self.curve_step > 0.0 && self.curve_step <= 1.0) {
            return Err(err(format!("attribute CurveStep must be in (0, 1], got {}", self.curve_step)));
        }
        let trajectory = if self.reference_compat {
            Trajectory::reference(&self.flight_plan, self.curve_step, profile)
        } else {
            Trajectory::new(&self.flight_plan, self.curve_step, profile)
        }
        .map_err(err)?;
        self.changes = trajectory.course_changes();
        self.trajectory = Some(trajectory);
        self.last.set(None);
        Ok(())
    }

    /// Position and velocity at `now`: in closed form, or in compat mode the reference's lazy
    /// recomputation (which updates the state when `now` is later than the last one).
    pub fn state(&self, now: Time) -> (Vector, Vector) {
        if self.reference_compat {
            return self.lazy.state(now, self.trajectory.as_ref(), self.unplanned_position);
        }
        let Some(t) = &self.trajectory else { return (self.unplanned_position, Vector::zeros()) };
        if let Some((at, p, v)) = self.last.get() {
            if at == now {
                return (p, v);
            }
        }
        let (p, v) = t.state(now);
        self.last.set(Some((now, p, v)));
        (p, v)
    }

    pub fn position(&self, now: Time) -> Vector {
        self.state(now).0
    }

    pub fn velocity(&self, now: Time) -> Vector {
        self.state(now).1
    }

    /// A speed bound valid from now on: the planned trajectory's (positions cannot be set
    /// once it is planned); none before planning or in compat mode, whose lazy evaluation
    /// depends on the query instants.
    pub fn speed_bound(&self) -> Option<f64> {
        if self.reference_compat {
            return None;
        }
        self.trajectory.as_ref().map(Trajectory::max_speed).filter(|v| v.is_finite())
    }

    pub fn next_course_change(&self, from: Time) -> Option<Time> {
        self.changes.get(self.changes.partition_point(|t| *t < from)).copied()
    }

    /// Warns that an attribute written after planning has no effect (ns-3 semantics: the
    /// planner is built once, at initialization).
    pub fn warn_if_planned(&self, type_name: &str, attribute: &str) {
        if self.trajectory.is_some() {
            tracing::warn!(
                target: "iodsim::mobility",
                "{type_name}: {attribute} was written after the trajectory was planned; \
                 it takes effect only if set before the simulation starts"
            );
        }
    }
}

/// `set_position` of a drone model: before planning, the reported position (fires
/// `CourseChange`, as the installation position of IoD-Sim does); afterwards the flight plan
/// decides and the value is ignored with a warning.
pub(crate) fn set_position<M: MobilityModel + ?Sized>(
    m: &mut M,
    flight: fn(&mut M) -> &mut DroneFlight,
    type_name: &str,
    now: Time,
    position: Vector,
) {
    let f = flight(m);
    if f.trajectory.is_some() {
        tracing::warn!(
            target: "iodsim::mobility",
            "{type_name}: set_position ignored, the flight plan decides the position"
        );
        return;
    }
    f.unplanned_position = position;
    f.lazy.set_cached(position);
    fire_course_change(m, now);
}

/// A drone mobility model: one that flies a [`DroneFlight`].
pub(crate) trait HasFlight: ObjectType {
    fn flight(&self) -> &DroneFlight;
    fn flight_mut(&mut self) -> &mut DroneFlight;
}

/// The attributes both drone models declare after their own: `FlightPlan`, `CurveStep`,
/// `SimulationDuration`, `ReferenceCompat`.
pub(crate) fn flight_attributes<T: HasFlight>(t: TypeBuilder<T>) -> TypeBuilder<T> {
    t.attr(
        "FlightPlan",
        "The interest points to fly through, in order.",
        AttrKind::Custom(&FLIGHT_PLAN),
        FlightPlan::default(),
        |m| m.flight().flight_plan.clone(),
        |m, v| {
            m.flight().warn_if_planned(T::NAME, "FlightPlan");
            m.flight_mut().flight_plan = v
        },
    )
    .attr(
        "CurveStep",
        "Curve parameter step between samples, in (0, 1]; smaller is finer.",
        AttrKind::double(Unit::Dimensionless).range(0.0, 1.0),
        DEFAULT_CURVE_STEP,
        |m| m.flight().curve_step,
        |m, v| {
            m.flight().warn_if_planned(T::NAME, "CurveStep");
            m.flight_mut().curve_step = v
        },
    )
    .attr(
        "SimulationDuration",
        "Duration of the simulation, accepted for IoD-Sim scenarios; it does not change the trajectory.",
        AttrKind::time().min(0.0),
        Time::from_secs(1),
        |m| m.flight().simulation_duration,
        |m, v| m.flight_mut().simulation_duration = v,
    )
    .attr(
        "ReferenceCompat",
        "iodsim extension: reproduce the reference's mobility numerics (float32 curve sampling, \
         no interpolation, doubled final rest, lazy evaluation at query instants).",
        AttrKind::Bool,
        false,
        |m| m.flight().reference_compat,
        |m, v| {
            m.flight().warn_if_planned(T::NAME, "ReferenceCompat");
            m.flight_mut().reference_compat = v
        },
    )
}

/// The trait impls every drone mobility model delegates to its `flight: DroneFlight` field:
/// `MobilityModel`, the scheduled `CourseChange` notifications and `HasFlight`.
macro_rules! impl_flight_model {
    ($ty:ident) => {
        impl $crate::mobility::MobilityModel for $ty {
            fn position(&self, now: iodsim_core::Time) -> iodsim_core::attribute::Vector {
                self.flight.position(now)
            }
            fn velocity(&self, now: iodsim_core::Time) -> iodsim_core::attribute::Vector {
                self.flight.velocity(now)
            }
            fn set_position(&mut self, now: iodsim_core::Time, position: iodsim_core::attribute::Vector) {
                $crate::mobility::drone_common::set_position(
                    self,
                    |m| &mut m.flight,
                    <Self as iodsim_core::ObjectType>::NAME,
                    now,
                    position,
                );
            }
            fn course_change(&mut self) -> &mut iodsim_core::TracedCallback<$crate::mobility::CourseChange> {
                &mut self.flight.course_change
            }
            fn speed_bound(&self) -> Option<f64> {
                self.flight.speed_bound()
            }
        }

        impl $crate::mobility::notify::ScheduledCourse for $ty {
            fn next_course_change(&self, from: iodsim_core::Time) -> Option<iodsim_core::Time> {
                self.flight.next_course_change(from)
            }
            fn notifier(&mut self) -> &mut $crate::mobility::notify::Notifier {
                &mut self.flight.notifier
            }
        }

        impl $crate::mobility::drone_common::HasFlight for $ty {
            fn flight(&self) -> &$crate::mobility::drone_common::DroneFlight {
                &self.flight
            }
            fn flight_mut(&mut self) -> &mut $crate::mobility::drone_common::DroneFlight {
                &mut self.flight
            }
        }
    };
}
pub(crate) use impl_flight_model;
