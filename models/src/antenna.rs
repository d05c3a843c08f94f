//! Antenna radiation patterns (ns-3's antenna module): the gain in a direction, given as
//! [`Angles`] (azimuth in (−π, π], inclination from the zenith in [0, π]).
//!
//! - `ns3::IsotropicAntennaModel`: `Gain` in every direction.
//! - `ns3::CosineAntennaModel`: P(φ, θ) = cos(φ/2)^(2m) · cos((π/2 − θ)/2)^(2n), the exponents m
//!   and n set by the horizontal and vertical 3 dB beamwidths (m = −3 / (20·log10 cos(beamwidth/4))),
//!   plus `MaxGain`; azimuth measured from `Orientation`.
//! - `ns3::ParabolicAntennaModel`: −min(12·(φ/beamwidth)², `MaxAttenuation`) dB, azimuth from
//!   `Orientation` (3GPP TR 36.814's sector pattern).
//!
//! ```
//! use iodsim_models::antenna::{Angles, AntennaModel, ParabolicAntennaModel};
//!
//! let a = ParabolicAntennaModel::default(); // 60° beamwidth, 20 dB floor
//! assert_eq!(a.gain_db(Angles::new(0.0, std::f64::consts::FRAC_PI_2)), 0.0);
//! // Half the beamwidth off axis: −3 dB.
//! assert!((a.gain_db(Angles::new(30f64.to_radians(), 1.0)) + 3.0).abs() < 1e-12);
//! ```

use iodsim_core::attribute::Vector;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_interface, register_type, AttrKind, Object, ObjectType, Unit};
use std::f64::consts::{FRAC_PI_2, PI};

/// A direction: azimuth (rad, (−π, π], from the x axis) and inclination (rad, [0, π], from the
/// z axis), as ns-3's `Angles`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Angles {
    /// Azimuth.
    pub azimuth: f64,
    /// Inclination.
    pub inclination: f64,
}

impl Angles {
    /// The direction of these angles, normalised to their ranges.
    pub fn new(azimuth: f64, inclination: f64) -> Angles {
        let mut a = Angles { azimuth, inclination };
        a.normalise();
        a
    }

    /// The direction from `from` to `to` (`None` when they coincide).
    pub fn between(from: Vector, to: Vector) -> Option<Angles> {
        let d = to - from;
        let r = d.norm();
        (r > 0.0).then(|| Angles::new(d.y.atan2(d.x), (d.z / r).acos()))
    }

    fn normalise(&mut self) {
        // An inclination beyond [0, π] turns the azimuth round.
        let mut inc = self.inclination.rem_euclid(2.0 * PI);
        if inc > PI {
            inc = 2.0 * PI - inc;
            self.azimuth += PI;
        }
        self.inclination = inc;
        self.azimuth = wrap(self.azimuth);
    }
}

/// An angle in (−π, π].
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w == -PI {
        PI
    } else {
        w
    }
}

/// An antenna's radiation pattern (ns-3 `ns3::AntennaModel`).
pub trait AntennaModel: Object {
    /// The power gain (dB) towards `a`.
    fn gain_db(&self, a: Angles) -> f64;
}

fn describe_antenna(t: TypeBuilder<dyn AntennaModel>) -> TypeBuilder<dyn AntennaModel> {
    t.help("The power gain of an antenna in each direction.").group("Antenna")
}
register_interface!(dyn AntennaModel, "ns3::AntennaModel", describe_antenna);

/// `ns3::IsotropicAntennaModel`.
#[derive(Debug, Default)]
pub struct IsotropicAntennaModel {
    gain_db: f64,
}

impl Object for IsotropicAntennaModel {}

impl AntennaModel for IsotropicAntennaModel {
    fn gain_db(&self, _: Angles) -> f64 {
        self.gain_db
    }
}

impl ObjectType for IsotropicAntennaModel {
    const NAME: &'static str = "ns3::IsotropicAntennaModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The same gain in every direction.")
            .group("Antenna")
            .parent::<dyn AntennaModel>()
            .implements::<dyn AntennaModel>(|m| m, |m| m)
            .attr("Gain", "The gain.", AttrKind::double(Unit::Db), 0.0, |m| m.gain_db, |m, v| m.gain_db = v)
    }
}
register_type!(IsotropicAntennaModel);

/// `ns3::CosineAntennaModel`.
#[derive(Debug)]
pub struct CosineAntennaModel {
    vertical_beamwidth_deg: f64,
    horizontal_beamwidth_deg: f64,
    orientation_deg: f64,
    max_gain_db: f64,
}

impl Default for CosineAntennaModel {
    fn default() -> Self {
        CosineAntennaModel {
            vertical_beamwidth_deg: 360.0,
            horizontal_beamwidth_deg: 120.0,
            orientation_deg: 0.0,
            max_gain_db: 0.0,
        }
    }
}

impl CosineAntennaModel {
    /// The exponent of a 3 dB beamwidth (0 for 360°: no directivity).
    pub fn exponent(beamwidth_deg: f64) -> f64 {
        if beamwidth_deg >= 360.0 {
            0.0
        } else {
            -3.0 / (20.0 * (beamwidth_deg / 4.0).to_radians().cos().log10())
        }
    }
}

impl Object for CosineAntennaModel {}

impl AntennaModel for CosineAntennaModel {
    fn gain_db(&self, a: Angles) -> f64 {
        let phi = wrap(a.azimuth - self.orientation_deg.to_radians());
        let (m, n) =
            (Self::exponent(self.horizontal_beamwidth_deg), Self::exponent(self.vertical_beamwidth_deg));
        let gain = (phi / 2.0).cos().powf(2.0 * m) * ((FRAC_PI_2 - a.inclination) / 2.0).cos().powf(2.0 * n);
        10.0 * gain.log10() + self.max_gain_db
    }
}

impl ObjectType for CosineAntennaModel {
    const NAME: &'static str = "ns3::CosineAntennaModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        let beamwidth = || AttrKind::double(Unit::Degree).min(0.0).max(360.0);
        t.help("A cosine-shaped main lobe in azimuth and elevation, set by its 3 dB beamwidths.")
            .group("Antenna")
            .parent::<dyn AntennaModel>()
            .implements::<dyn AntennaModel>(|m| m, |m| m)
            .attr(
                "VerticalBeamwidth",
                "The 3 dB beamwidth in elevation (360: omnidirectional).",
                beamwidth(),
                360.0,
                |m| m.vertical_beamwidth_deg,
                |m, v| m.vertical_beamwidth_deg = v,
            )
            .attr(
                "HorizontalBeamwidth",
                "The 3 dB beamwidth in azimuth (360: omnidirectional).",
                beamwidth(),
                120.0,
                |m| m.horizontal_beamwidth_deg,
                |m, v| m.horizontal_beamwidth_deg = v,
            )
            .attr(
                "Orientation",
                "The azimuth of the main lobe, from the x axis.",
                AttrKind::double(Unit::Degree).min(-360.0).max(360.0),
                0.0,
                |m| m.orientation_deg,
                |m, v| m.orientation_deg = v,
            )
            .attr(
                "MaxGain",
                "The gain at the main lobe's centre.",
                AttrKind::double(Unit::Db),
                0.0,
                |m| m.max_gain_db,
                |m, v| m.max_gain_db = v,
            )
    }
}
register_type!(CosineAntennaModel);

/// `ns3::ParabolicAntennaModel`.
#[derive(Debug)]
pub struct ParabolicAntennaModel {
    beamwidth_deg: f64,
    orientation_deg: f64,
    max_attenuation_db: f64,
}

impl Default for ParabolicAntennaModel {
    fn default() -> Self {
        ParabolicAntennaModel { beamwidth_deg: 60.0, orientation_deg: 0.0, max_attenuation_db: 20.0 }
    }
}

impl Object for ParabolicAntennaModel {}

impl AntennaModel for ParabolicAntennaModel {
    fn gain_db(&self, a: Angles) -> f64 {
        let phi = wrap(a.azimuth - self.orientation_deg.to_radians());
        -(12.0 * (phi / self.beamwidth_deg.to_radians()).powi(2)).min(self.max_attenuation_db)
    }
}

impl ObjectType for ParabolicAntennaModel {
    const NAME: &'static str = "ns3::ParabolicAntennaModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A parabolic main lobe in azimuth (the 3GPP sector antenna), floored at MaxAttenuation.")
            .group("Antenna")
            .parent::<dyn AntennaModel>()
            .implements::<dyn AntennaModel>(|m| m, |m| m)
            .attr(
                "Beamwidth",
                "The 3 dB beamwidth.",
                AttrKind::double(Unit::Degree).min(0.0).max(180.0),
                60.0,
                |m| m.beamwidth_deg,
                |m, v| m.beamwidth_deg = v,
            )
            .attr(
                "Orientation",
                "The azimuth of the main lobe, from the x axis.",
                AttrKind::double(Unit::Degree).min(-360.0).max(360.0),
                0.0,
                |m| m.orientation_deg,
                |m, v| m.orientation_deg = v,
            )
            .attr(
                "MaxAttenuation",
                "The attenuation outside the main lobe.",
                AttrKind::double(Unit::Db),
                20.0,
                |m| m.max_attenuation_db,
                |m, v| m.max_attenuation_db = v,
            )
    }
}
register_type!(ParabolicAntennaModel);

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn angles_follow_ns3s_conventions() {
        let v = Vector::new;
        let a = Angles::between(v(0.0, 0.0, 0.0), v(0.0, 1.0, 0.0)).unwrap();
        assert!((a.azimuth - FRAC_PI_2).abs() < 1e-15 && (a.inclination - FRAC_PI_2).abs() < 1e-15);
        let up = Angles::between(v(1.0, 1.0, 0.0), v(1.0, 1.0, 5.0)).unwrap();
        assert_eq!(up.inclination, 0.0);
        assert!(Angles::between(v(1.0, 2.0, 3.0), v(1.0, 2.0, 3.0)).is_none());
        assert_eq!(Angles::new(-PI, 1.0).azimuth, PI);
        let flipped = Angles::new(0.0, -0.5);
        assert!((flipped.inclination - 0.5).abs() < 1e-15 && (flipped.azimuth - PI).abs() < 1e-15);
    }

    /// The cosine pattern is 3 dB down at half the beamwidth in both planes, and flat for 360°.
    #[test]
    fn cosine_beamwidths_are_3_db_points() {
        let a = CosineAntennaModel {
            vertical_beamwidth_deg: 20.0,
            max_gain_db: 8.0,
            ..CosineAntennaModel::default()
        };
        let horizon = FRAC_PI_2;
        assert!((a.gain_db(Angles::new(0.0, horizon)) - 8.0).abs() < 1e-12);
        assert!((a.gain_db(Angles::new(60f64.to_radians(), horizon)) - 5.0).abs() < 1e-9);
        assert!((a.gain_db(Angles::new(0.0, horizon - 10f64.to_radians())) - 5.0).abs() < 1e-9);
        let omni = CosineAntennaModel { horizontal_beamwidth_deg: 360.0, ..CosineAntennaModel::default() };
        assert_eq!(omni.gain_db(Angles::new(2.0, horizon)), 0.0);
        assert_eq!(CosineAntennaModel::exponent(360.0), 0.0);
    }

    proptest! {
        /// Parabolic: symmetric about the orientation, never above 0 dB nor below the floor.
        #[test]
        fn parabolic_is_bounded_and_symmetric(phi in -PI..PI, orientation in -180.0f64..180.0) {
            let a = ParabolicAntennaModel { orientation_deg: orientation, ..ParabolicAntennaModel::default() };
            let o = orientation.to_radians();
            let g = a.gain_db(Angles::new(o + phi, 1.0));
            prop_assert!((-20.0..=0.0).contains(&g));
            prop_assert!((g - a.gain_db(Angles::new(o - phi, 1.0))).abs() < 1e-9);
        }
    }
}
