//! From a flight plan to position and velocity at any time (spec §3.6 steps 1–2): the plan is
//! split at interest-0 points into curve flights and rests, chained in time, each curve flown
//! with a speed profile ([`Motion`]) along its arc length.
//!
//! Splitting (our formulation of IoD-Sim's planner): walking the points, each interest-0 point
//! closes the curve that led to it (if it has at least two points), then adds a rest of its
//! `restTime` there, and opens the next curve. So `A(0) B(1) C(0) D(2) E(0)` flies
//! rest A, curve A–B–C, rest C, curve C–D–E, rest E. IoD-Sim adds a second rest at a final
//! interest-0 point (§7 row 9); we do not, except in [`Trajectory::reference`]. A plan whose first point has interest > 0 (undefined
//! in IoD-Sim) simply starts with a curve from that point.
//!
//! Timing: flight `k` is active on `[T_k, T_{k+1})`, `T_0 = 0` (absolute simulated time); each
//! `T_k` is the exact sum of the durations before it, rounded once to the nanosecond. After
//! the last flight the drone stays at the last point with zero velocity (IoD-Sim freezes the
//! last velocity, §7 row 9).
//!
//! `ReferenceCompat` (spec §3.6–§3.9): [`Trajectory::reference`] plans as IoD-Sim does, the
//! reference motions [`ReferenceConstantAcceleration`] and [`ReferencePolynomial`] carry its
//! kinematics, and [`Motion::step`] advances them at query instants (the lazy evaluation
//! itself lives with the drone models).

use super::curve::Curve;
use super::flight_plan::{FlightPlan, InterestPoint};
use iodsim_core::attribute::Vector;
use iodsim_core::Time;

/// How a drone covers a curve of known length, starting and ending where the profile says:
/// travelled distance and speed as functions of the time `tau` (s) since the flight started.
pub trait Motion: std::fmt::Debug {
    /// Time (s) to cover the whole curve.
    fn duration(&self) -> f64;
    /// Distance (m) travelled at `tau` in `[0, duration]`.
    fn distance(&self, tau: f64) -> f64;
    /// Speed (m/s) at `tau` in `[0, duration]`.
    fn speed(&self, tau: f64) -> f64;
    /// An upper bound (m/s) of the rate of change of [`Motion::distance`] over
    /// `[0, duration]`; infinite when the motion cannot promise one.
    fn max_speed(&self) -> f64 {
        f64::INFINITY
    }
    /// Instants (s, strictly inside `(0, duration)`) where the acceleration changes, for
    /// `CourseChange`.
    fn phase_changes(&self) -> Vec<f64> {
        Vec::new()
    }
    /// Advances `state` to the local time `tau` the way the reference does at a query
    /// (`ReferenceCompat`, spec §3.9). By default distance and speed are the closed form at
    /// `tau`; a motion the reference integrates between queries overrides it.
    fn step(&self, state: &mut StepState, tau: f64) {
        state.distance = self.distance(tau);
        state.speed = self.speed(tau);
        state.tau = tau;
    }
}

/// What the reference keeps of a curve flight between two queries (`ReferenceCompat`): the
/// distance travelled (m), the speed (m/s) and the local time (s) of the last step. A flight
/// starts at rest with everything 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepState {
    /// Distance along the sampled curve (m).
    pub distance: f64,
    /// Speed (m/s).
    pub speed: f64,
    /// Local time of the last step (s).
    pub tau: f64,
}

/// One part of a trajectory.
#[derive(Debug)]
pub enum Flight {
    /// Resting at a point for the flight's window.
    Rest(Vector),
    /// Flying along a curve.
    Curve {
        /// The path.
        curve: Curve,
        /// How it is flown.
        motion: Box<dyn Motion>,
    },
}

#[derive(Debug)]
struct Window {
    start: Time,
    end: Time,
    flight: Flight,
}

/// A planned trajectory: flights in time order.
#[derive(Debug)]
pub struct Trajectory {
    windows: Vec<Window>,
    final_position: Vector,
}

/// The sub-plans of a flight plan: `Err(point)` is a rest at an interest-0 point, `Ok(points)`
/// a curve through at least two points.
pub fn split(plan: &FlightPlan) -> Vec<Result<Vec<InterestPoint>, InterestPoint>> {
    let mut out = Vec::new();
    let mut current: Vec<InterestPoint> = Vec::new();
    for p in plan.points() {
        current.push(*p);
        if p.interest == 0 {
            if current.len() >= 2 {
                out.push(Ok(std::mem::take(&mut current)));
            }
            out.push(Err(*p));
            current = vec![*p];
        }
    }
    if current.len() >= 2 {
        out.push(Ok(current));
    }
    out
}

/// The reference's sub-plans (`ReferenceCompat`, spec §3.6 step 1): those of [`split`], plus a
/// second rest at the last point when it has interest 0 (its rest time is spent twice).
pub fn split_reference(plan: &FlightPlan) -> Vec<Result<Vec<InterestPoint>, InterestPoint>> {
    let mut out = split(plan);
    if let Some(last) = plan.points().last().filter(|p| p.interest == 0) {
        out.push(Err(*last));
    }
    out
}

impl Trajectory {
    /// Plans `plan` with curves sampled at `step`, each flown with the motion `profile` gives
    /// for its length; an error of the profile is returned with the index of the sub-plan.
    pub fn new(
        plan: &FlightPlan,
        step: f64,
        profile: &dyn Fn(f64) -> Result<Box<dyn Motion>, String>,
    ) -> Result<Trajectory, String> {
        Trajectory::build(plan, step, profile, false)
    }

    /// Plans `plan` the way the reference does (`ReferenceCompat`): [`split_reference`],
    /// [`Curve::reference`] sampling, and windows chained from durations each rounded to the
    /// nanosecond (`T_(k+1) = T_k + round(dur_k)`). Evaluate it with the reference's lazy rules,
    /// not with [`Trajectory::state`] (which interpolates).
    ///
    /// # Errors
    /// As [`Trajectory::new`].
    pub fn reference(
        plan: &FlightPlan,
        step: f64,
        profile: &dyn Fn(f64) -> Result<Box<dyn Motion>, String>,
    ) -> Result<Trajectory, String> {
        Trajectory::build(plan, step, profile, true)
    }

    fn build(
        plan: &FlightPlan,
        step: f64,
        profile: &dyn Fn(f64) -> Result<Box<dyn Motion>, String>,
        reference: bool,
    ) -> Result<Trajectory, String> {
        let first = plan.points().first().ok_or("the flight plan is empty")?;
        let mut windows = Vec::new();
        let mut elapsed = 0.0_f64;
        let mut start = Time::ZERO;
        let mut final_position = first.position;
        let subplans = if reference { split_reference(plan) } else { split(plan) };
        for (k, sub) in subplans.into_iter().enumerate() {
            let (flight, duration) = match sub {
                Err(p) => (Flight::Rest(p.position), p.rest_time.as_secs_f64()),
                Ok(points) => {
                    let curve =
                        if reference { Curve::reference(&points, step) } else { Curve::new(&points, step) };
                    let motion = profile(curve.length()).map_err(|e| format!("flight {k}: {e}"))?;
                    let d = motion.duration();
                    (Flight::Curve { curve, motion }, d)
                }
            };
            let end = if reference {
                start + Time::from_secs_f64(duration)
            } else {
                elapsed += duration;
                Time::from_secs_f64(elapsed)
            };
            final_position = match &flight {
                Flight::Rest(p) => *p,
                Flight::Curve { curve, .. } => curve.end(),
            };
            windows.push(Window { start, end, flight });
            start = end;
        }
        Ok(Trajectory { windows, final_position })
    }

    /// The flight active at `now` (the first whose window ends after `now`): its index, the
    /// start of its window and the flight; `None` after the last window.
    pub fn active(&self, now: Time) -> Option<(usize, Time, &Flight)> {
        let k = self.windows.partition_point(|w| w.end <= now);
        self.windows.get(k).map(|w| (k, w.start, &w.flight))
    }

    /// Position (m) and velocity (m/s) at `now`, in closed form, interpolated along the curve.
    /// After the last flight: the final position, at rest.
    pub fn state(&self, now: Time) -> (Vector, Vector) {
        let k = self.windows.partition_point(|w| w.end <= now);
        let Some(w) = self.windows.get(k) else {
            return (self.final_position, Vector::zeros());
        };
        match &w.flight {
            Flight::Rest(p) => (*p, Vector::zeros()),
            Flight::Curve { curve, motion } => {
                let tau = (now - w.start).as_secs_f64().clamp(0.0, motion.duration());
                let (p, dir) = curve.at_distance(motion.distance(tau));
                (p, dir * motion.speed(tau))
            }
        }
    }

    /// The flights with their windows `[start, end)`.
    pub fn flights(&self) -> impl Iterator<Item = (Time, Time, &Flight)> {
        self.windows.iter().map(|w| (w.start, w.end, &w.flight))
    }

    /// When the last flight ends.
    pub fn end(&self) -> Time {
        self.windows.last().map_or(Time::ZERO, |w| w.end)
    }

    /// Where the drone stays after the last flight.
    pub fn final_position(&self) -> Vector {
        self.final_position
    }

    /// An upper bound (m/s) of the speed over the whole trajectory (infinite if a motion
    /// gives none). Positions are interpolated along the sampled curve, so the drone never
    /// moves farther than this times the time elapsed.
    pub fn max_speed(&self) -> f64 {
        self.windows
            .iter()
            .map(|w| match &w.flight {
                Flight::Rest(_) => 0.0,
                Flight::Curve { motion, .. } => motion.max_speed(),
            })
            .fold(0.0, f64::max)
    }

    /// The instants where the motion changes: the start of every non-empty flight, every
    /// acceleration change inside a curve flight, and the end of the last flight. Sorted,
    /// without duplicates.
    pub fn course_changes(&self) -> Vec<Time> {
        let mut out = Vec::new();
        for w in self.windows.iter().filter(|w| w.end > w.start) {
            out.push(w.start);
            if let Flight::Curve { motion, .. } = &w.flight {
                out.extend(motion.phase_changes().into_iter().map(|s| w.start + Time::from_secs_f64(s)));
            }
        }
        out.push(self.end());
        out.sort();
        out.dedup();
        out
    }
}

/// Accelerate at `a` up to `v_max`, cruise, decelerate at `a` to stop at the end (a triangle
/// profile when the curve is too short to reach `v_max`). The exact kinematics of IoD-Sim's
/// constant-acceleration flight, whose duration formula it shares (spec §3.7).
#[derive(Clone, Debug, PartialEq)]
pub struct Trapezoid {
    length: f64,
    acceleration: f64,
    peak_speed: f64,
    /// End of the acceleration phase (s).
    t_accel: f64,
    /// Start of the deceleration phase (s).
    t_decel: f64,
    total: f64,
}

impl Trapezoid {
    /// The profile for a curve of `length` m; `acceleration` and `max_speed` must be positive.
    pub fn new(length: f64, acceleration: f64, max_speed: f64) -> Trapezoid {
        let a = acceleration;
        let length = length.max(0.0);
        if length >= max_speed * max_speed / a {
            let t_accel = max_speed / a;
            let cruise = (length - max_speed * max_speed / a) / max_speed;
            Trapezoid {
                length,
                acceleration: a,
                peak_speed: max_speed,
                t_accel,
                t_decel: t_accel + cruise,
                total: 2.0 * t_accel + cruise,
            }
        } else {
            let peak = (a * length).sqrt();
            let t = peak / a;
            Trapezoid { length, acceleration: a, peak_speed: peak, t_accel: t, t_decel: t, total: 2.0 * t }
        }
    }
}

impl Motion for Trapezoid {
    fn duration(&self) -> f64 {
        self.total
    }
    fn max_speed(&self) -> f64 {
        self.peak_speed
    }
    fn distance(&self, tau: f64) -> f64 {
        let a = self.acceleration;
        let tau = tau.clamp(0.0, self.total);
        let d = if tau <= self.t_accel {
            0.5 * a * tau * tau
        } else if tau <= self.t_decel {
            0.5 * a * self.t_accel * self.t_accel + self.peak_speed * (tau - self.t_accel)
        } else {
            let rest = self.total - tau;
            self.length - 0.5 * a * rest * rest
        };
        d.clamp(0.0, self.length)
    }
    fn speed(&self, tau: f64) -> f64 {
        let a = self.acceleration;
        let tau = tau.clamp(0.0, self.total);
        let v = if tau <= self.t_accel {
            a * tau
        } else if tau <= self.t_decel {
            self.peak_speed
        } else {
            a * (self.total - tau)
        };
        v.clamp(0.0, self.peak_speed)
    }
    fn phase_changes(&self) -> Vec<f64> {
        let mut v = vec![self.t_accel, self.t_decel];
        v.dedup();
        v.retain(|t| *t > 0.0 && *t < self.total);
        v
    }
}

/// Speed given by a polynomial of the flight time, `v(τ) = Σ c_i τ^(m−1−i)` (`c_0` is the
/// highest power, as in IoD-Sim), and distance its exact integral `Σ c_i τ^(m−i) / (m − i)`
/// (IoD-Sim integrates the coefficients in the wrong order, §7 row 6). The duration is the
/// first time the distance reaches the curve's length.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedPolynomial {
    speed: Vec<f64>,
    distance: Vec<f64>,
    total: f64,
}

/// Horner evaluation, highest power first.
fn horner(coefficients: &[f64], x: f64) -> f64 {
    coefficients.iter().fold(0.0, |acc, c| acc * x + c)
}

impl SpeedPolynomial {
    /// The profile covering `length` m with the speed polynomial `coefficients`.
    ///
    /// # Errors
    /// If the polynomial never covers `length` within 10^9 s, or the speed is negative before
    /// the end (the drone would fly backwards along its curve).
    pub fn new(length: f64, coefficients: &[f64]) -> Result<SpeedPolynomial, String> {
        let m = coefficients.len();
        let speed = coefficients.to_vec();
        let mut distance: Vec<f64> =
            coefficients.iter().enumerate().map(|(i, c)| c / (m - i) as f64).collect();
        distance.push(0.0);
        let mut p = SpeedPolynomial { speed, distance, total: 0.0 };
        if length <= 0.0 {
            return Ok(p);
        }
        let covers = |t: f64| horner(&p.distance, t) >= length;
        p.total = if m == 1 && coefficients[0] > 0.0 {
            length / coefficients[0]
        } else {
            // Bracket the first crossing: grow the horizon, then scan it, then bisect.
            const HORIZON: f64 = 1e9;
            let mut hi = 1.0;
            while !covers(hi) {
                hi *= 2.0;
                if hi > HORIZON {
                    return Err(format!(
                        "the speed polynomial {coefficients:?} covers only {:.6} m of the {length:.6} m \
                         curve within {HORIZON} s",
                        horner(&p.distance, HORIZON).max(0.0)
                    ));
                }
            }
            const SCAN: usize = 4096;
            let step = hi / SCAN as f64;
            let j = (1..=SCAN).find(|&j| covers(j as f64 * step)).unwrap_or(SCAN);
            let (mut lo, mut hi) = ((j - 1) as f64 * step, (j as f64 * step).min(hi));
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if covers(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        };
        for j in 0..=SCAN_CHECK {
            let tau = p.total * j as f64 / SCAN_CHECK as f64;
            let v = horner(&p.speed, tau);
            if v < 0.0 {
                return Err(format!(
                    "the speed polynomial {coefficients:?} is negative ({v} m/s) at {tau} s, before the \
                     end of the {length:.6} m curve"
                ));
            }
        }
        Ok(p)
    }
}

const SCAN_CHECK: usize = 1024;

impl Motion for SpeedPolynomial {
    fn duration(&self) -> f64 {
        self.total
    }
    fn distance(&self, tau: f64) -> f64 {
        horner(&self.distance, tau.clamp(0.0, self.total))
    }
    fn speed(&self, tau: f64) -> f64 {
        horner(&self.speed, tau.clamp(0.0, self.total)).max(0.0)
    }
    /// `Σ |c_k| T^k` bounds the polynomial on `[0, T]`: exact for a constant speed.
    fn max_speed(&self) -> f64 {
        self.speed.iter().fold(0.0, |acc, c| acc * self.total + c.abs())
    }
}

/// The reference's constant-acceleration flight (`ReferenceCompat`, spec §3.7): same duration
/// as [`Trapezoid`], but advanced lazily by [`Motion::step`]: at each query the acceleration is
/// chosen from the state at the start of the step (`+a` below `v_m`, `0` at or above it, `−a`
/// once `D ≥ L − v²/(2a)`) and held for the whole step, so the result depends on the query
/// instants. [`Motion::distance`] and [`Motion::speed`] give the trapezoid, the limit of
/// infinitely frequent queries.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceConstantAcceleration {
    exact: Trapezoid,
    max_speed: f64,
}

impl ReferenceConstantAcceleration {
    /// The flight over a curve of `length` m; `acceleration` and `max_speed` must be positive.
    pub fn new(length: f64, acceleration: f64, max_speed: f64) -> ReferenceConstantAcceleration {
        ReferenceConstantAcceleration { exact: Trapezoid::new(length, acceleration, max_speed), max_speed }
    }
}

impl Motion for ReferenceConstantAcceleration {
    fn duration(&self) -> f64 {
        self.exact.duration()
    }
    fn distance(&self, tau: f64) -> f64 {
        self.exact.distance(tau)
    }
    fn speed(&self, tau: f64) -> f64 {
        self.exact.speed(tau)
    }
    fn step(&self, s: &mut StepState, tau: f64) {
        let (a, length) = (self.exact.acceleration, self.exact.length);
        let dt = tau - s.tau;
        let mut acc = if s.speed < self.max_speed { a } else { 0.0 };
        if s.distance >= length - s.speed * s.speed / (2.0 * a) {
            acc = -a;
        }
        s.distance += s.speed * dt + 0.5 * acc * dt * dt;
        s.speed += acc * dt;
        s.tau = tau;
    }
}

/// The reference's parametric-speed flight (`ReferenceCompat`, spec §3.8): speed
/// `v(τ) = Σ c_i τ^(m−1−i)` as in [`SpeedPolynomial`], but distance
/// `D(τ) = Σ c_i τ^(i+1) / (i + 1)` (the coefficients integrated in ascending order, §7 row 6),
/// and the duration found by the reference's Newton–Raphson iteration on the correct integral
/// (start `x_0 = L`, stop when `|x_k − x_(k−1)| < 10⁻³ |x_k|`, at most 1000 iterations,
/// `T = |x|`). The speed is not clamped at 0.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferencePolynomial {
    speed: Vec<f64>,
    /// Highest power first, as [`horner`] wants: `c_(m−1)/m, …, c_0/1, 0`.
    distance: Vec<f64>,
    total: f64,
}

impl ReferencePolynomial {
    /// The flight over a curve of `length` m with the speed polynomial `coefficients`.
    ///
    /// # Errors
    /// If the Newton iteration meets a zero or non-finite derivative, or ends on a non-finite
    /// duration (the reference's solver would fail there too).
    pub fn new(length: f64, coefficients: &[f64]) -> Result<ReferencePolynomial, String> {
        let m = coefficients.len();
        let speed = coefficients.to_vec();
        let mut distance: Vec<f64> =
            coefficients.iter().enumerate().rev().map(|(i, c)| c / (i + 1) as f64).collect();
        distance.push(0.0);
        let mut p = ReferencePolynomial { speed, distance, total: 0.0 };
        if length <= 0.0 {
            return Ok(p);
        }
        // The correct integral, as the reference's duration uses: Σ c_i x^(m−i) / (m − i) − L.
        let mut integral: Vec<f64> =
            coefficients.iter().enumerate().map(|(i, c)| c / (m - i) as f64).collect();
        integral.push(-length);
        let mut x = length;
        for _ in 0..1000 {
            let (f, df) = (horner(&integral, x), horner(&p.speed, x));
            if df == 0.0 || !df.is_finite() || !f.is_finite() {
                return Err(format!(
                    "the speed polynomial {coefficients:?} has derivative {df} at {x} s: the reference's \
                     Newton solver cannot find the duration of the {length:.6} m curve"
                ));
            }
            let next = x - f / df;
            let done = (next - x).abs() < 1e-3 * next.abs() || next == x;
            x = next;
            if done {
                break;
            }
        }
        p.total = x.abs();
        if !p.total.is_finite() {
            return Err(format!("the speed polynomial {coefficients:?} gives a non-finite duration"));
        }
        Ok(p)
    }
}

impl Motion for ReferencePolynomial {
    fn duration(&self) -> f64 {
        self.total
    }
    fn distance(&self, tau: f64) -> f64 {
        horner(&self.distance, tau)
    }
    fn speed(&self, tau: f64) -> f64 {
        horner(&self.speed, tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mobility::test_util::assert_close;

    fn pt(x: f64, interest: u32, rest: i64) -> InterestPoint {
        InterestPoint::new(Vector::new(x, 0.0, 0.0), interest).with_rest(Time::from_secs(rest))
    }

    #[test]
    fn splits_at_interest_zero_with_a_single_final_rest() {
        let plan =
            FlightPlan::new(vec![pt(0.0, 0, 1), pt(1.0, 1, 0), pt(2.0, 0, 2), pt(3.0, 2, 0), pt(4.0, 0, 3)])
                .unwrap();
        let shape: Vec<String> = split(&plan)
            .iter()
            .map(|s| match s {
                Err(p) => format!("[{}]", p.position.x),
                Ok(ps) => format!("{:?}", ps.iter().map(|p| p.position.x).collect::<Vec<_>>()),
            })
            .collect();
        assert_eq!(shape, ["[0]", "[0.0, 1.0, 2.0]", "[2]", "[2.0, 3.0, 4.0]", "[4]"]);
        // Only interest-0 points: straight segments with a stop at every vertex.
        let plan = FlightPlan::new(vec![pt(0.0, 0, 0), pt(1.0, 0, 0), pt(2.0, 0, 0)]).unwrap();
        assert_eq!(split(&plan).len(), 5);
        // Ending on interest > 0: the last sub-plan is a curve, no final rest.
        let plan = FlightPlan::new(vec![pt(0.0, 0, 0), pt(1.0, 3, 0)]).unwrap();
        assert!(matches!(split(&plan).last(), Some(Ok(p)) if p.len() == 2));
        // Starting on interest > 0 starts with the curve.
        let plan = FlightPlan::new(vec![pt(0.0, 2, 0), pt(1.0, 0, 0)]).unwrap();
        assert!(split(&plan)[0].is_ok());
    }

    #[test]
    fn trapezoid_matches_the_reference_duration_and_kinematics() {
        // a = 2, v_max = 10, L = 100: L_acc = 25, T_acc = 5, cruise 5 s; T = 15 s.
        let t = Trapezoid::new(100.0, 2.0, 10.0);
        assert!((t.duration() - 15.0).abs() < 1e-12);
        assert_eq!((t.distance(5.0), t.speed(5.0)), (25.0, 10.0));
        assert_eq!((t.distance(7.5), t.speed(7.5)), (50.0, 10.0));
        assert!((t.distance(14.0) - 99.0).abs() < 1e-12 && (t.speed(14.0) - 2.0).abs() < 1e-12);
        assert_eq!((t.distance(15.0), t.speed(15.0)), (100.0, 0.0));
        assert_eq!(t.phase_changes(), [5.0, 10.0]);
        // Too short for v_max: triangle, T = sqrt(4 L / a) as in the reference.
        let t = Trapezoid::new(16.0, 4.0, 20.0);
        assert!((t.duration() - (4.0 * 16.0 / 4.0_f64).sqrt()).abs() < 1e-12);
        assert!((t.speed(2.0) - 8.0).abs() < 1e-12 && (t.distance(2.0) - 8.0).abs() < 1e-12);
        assert_eq!(t.phase_changes(), [2.0]);
    }

    #[test]
    fn speed_polynomial_integrates_correctly() {
        let p = SpeedPolynomial::new(100.0, &[5.0]).unwrap();
        assert_eq!(p.duration(), 20.0);
        assert_eq!(p.distance(4.0), 20.0);
        // v = τ: D = τ²/2, so the 50 m curve takes sqrt(100) = 10 s and is covered in full
        // (IoD-Sim uses D = τ and jumps to the end after ~10 m).
        let p = SpeedPolynomial::new(50.0, &[1.0, 0.0]).unwrap();
        assert!((p.duration() - 10.0).abs() < 1e-9, "{}", p.duration());
        assert!((p.distance(p.duration()) - 50.0).abs() < 1e-9);
        assert_eq!((p.speed(4.0), p.distance(4.0)), (4.0, 8.0));
        // v = 0.3 τ² + 0.2 τ + 1: D = 0.1 τ³ + 0.1 τ² + τ; D(10) = 100 + 10 + 10 = 120.
        let p = SpeedPolynomial::new(120.0, &[0.3, 0.2, 1.0]).unwrap();
        assert!((p.duration() - 10.0).abs() < 1e-9);
        let e = SpeedPolynomial::new(10.0, &[]).unwrap_err();
        assert!(e.contains("covers only 0.000000 m"), "{e}");
        let e = SpeedPolynomial::new(10.0, &[1.0, -1.0]).unwrap_err();
        assert!(e.contains("is negative"), "{e}");
    }

    #[test]
    fn chained_windows_rest_exactly_at_interest_zero_points() {
        let plan = FlightPlan::new(vec![pt(0.0, 0, 2), pt(100.0, 0, 3)]).unwrap();
        let traj =
            Trajectory::new(&plan, 0.01, &|l| Ok(Box::new(Trapezoid::new(l, 2.0, 10.0)) as Box<dyn Motion>))
                .unwrap();
        let at = |ms| traj.state(Time::from_millis(ms));
        assert_eq!(at(0), (Vector::zeros(), Vector::zeros()));
        assert_eq!(at(1999), (Vector::zeros(), Vector::zeros()));
        assert_close(at(7000).0, Vector::new(25.0, 0.0, 0.0), 1e-9);
        assert_close(at(7000).1, Vector::new(10.0, 0.0, 0.0), 1e-9);
        assert_eq!(at(17000), (Vector::new(100.0, 0.0, 0.0), Vector::zeros()));
        assert_eq!(at(19999), (Vector::new(100.0, 0.0, 0.0), Vector::zeros()));
        assert_eq!(traj.end(), Time::from_secs(20));
        assert_eq!(at(99000), (Vector::new(100.0, 0.0, 0.0), Vector::zeros()));
        let secs: Vec<i64> = traj.course_changes().iter().map(|t| t.as_millis()).collect();
        assert_eq!(secs, [0, 2000, 7000, 12000, 17000, 20000]);
    }

    #[test]
    fn reference_split_rests_twice_at_a_final_interest_zero_point() {
        let plan = FlightPlan::new(vec![pt(0.0, 0, 1), pt(1.0, 1, 0), pt(2.0, 0, 2)]).unwrap();
        let shape: Vec<bool> = split_reference(&plan).iter().map(|s| s.is_err()).collect();
        // Spec §3.6 step 1: [A] [A,B,C] [C] [C].
        assert_eq!(shape, [true, false, true, true]);
        let plan = FlightPlan::new(vec![pt(0.0, 0, 1), pt(1.0, 3, 0)]).unwrap();
        assert_eq!(split_reference(&plan).len(), split(&plan).len(), "ending on a curve: no extra rest");
        let profile =
            |l: f64| Ok(Box::new(ReferenceConstantAcceleration::new(l, 2.0, 10.0)) as Box<dyn Motion>);
        let plan = FlightPlan::new(vec![pt(0.0, 0, 2), pt(100.0, 0, 3)]).unwrap();
        let ours = Trajectory::new(&plan, 0.01, &profile).unwrap();
        let reference = Trajectory::reference(&plan, 0.01, &profile).unwrap();
        let rests: Vec<Time> = reference
            .flights()
            .filter(|(_, _, f)| matches!(f, Flight::Rest(_)))
            .map(|(start, end, _)| end - start)
            .collect();
        assert_eq!(rests, [Time::from_secs(2), Time::from_secs(3), Time::from_secs(3)]);
        assert_eq!(ours.flights().count() + 1, reference.flights().count());
    }

    #[test]
    fn reference_polynomial_integrates_in_the_wrong_order_and_solves_like_newton() {
        // Constant speed: exact, as in the reference.
        let p = ReferencePolynomial::new(100.0, &[5.0]).unwrap();
        assert_eq!((p.duration(), p.distance(4.0), p.speed(4.0)), (20.0, 20.0, 5.0));
        // v = τ but D = τ (spec §3.8); the duration is ≈ sqrt(2 L) within Newton's 1e-3.
        let p = ReferencePolynomial::new(50.0, &[1.0, 0.0]).unwrap();
        assert!((p.duration() - 10.0).abs() < 1e-2 * 10.0, "{}", p.duration());
        assert_eq!((p.distance(4.0), p.speed(4.0)), (4.0, 4.0));
        // [c0, c1, c2]: D = c0 τ + c1 τ²/2 + c2 τ³/3.
        let p = ReferencePolynomial::new(10.0, &[3.0, 2.0, 1.0]).unwrap();
        assert!((p.distance(2.0) - (3.0 * 2.0 + 2.0 * 4.0 / 2.0 + 8.0 / 3.0)).abs() < 1e-12);
        assert!(ReferencePolynomial::new(10.0, &[0.0]).is_err());
        assert_eq!(ReferencePolynomial::new(0.0, &[1.0, 0.0]).unwrap().duration(), 0.0);
    }

    #[test]
    fn reference_constant_acceleration_depends_on_the_query_cadence() {
        let m = ReferenceConstantAcceleration::new(100.0, 2.0, 10.0);
        assert_eq!(m.duration(), Trapezoid::new(100.0, 2.0, 10.0).duration());
        let run = |dt: f64| {
            let mut s = StepState::default();
            let mut tau = 0.0;
            while tau < m.duration() {
                tau = (tau + dt).min(m.duration());
                m.step(&mut s, tau);
            }
            s
        };
        // One query at τ = 2 s while accelerating: exactly ½ a τ².
        let mut s = StepState::default();
        m.step(&mut s, 2.0);
        assert_eq!((s.distance, s.speed, s.tau), (4.0, 4.0, 2.0));
        // The acceleration is held for the whole step: one 6 s step overshoots MaxSpeed.
        let mut s = StepState::default();
        m.step(&mut s, 6.0);
        assert_eq!((s.distance, s.speed), (36.0, 12.0));
        // Fine cadence: close to the trapezoid; coarse: ends elsewhere.
        let (fine, coarse) = (run(0.001), run(0.3));
        assert!((fine.distance - 100.0).abs() < 0.05 && fine.speed.abs() < 0.05, "{fine:?}");
        assert!(
            (coarse.distance - fine.distance).abs() > 0.1 || (coarse.speed - fine.speed).abs() > 0.1,
            "{coarse:?}"
        );
    }
}
