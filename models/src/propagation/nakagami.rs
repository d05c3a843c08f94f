//! `ns3::NakagamiPropagationLossModel`: Nakagami-m fast fading.

use super::{next_field_methods, positive, propagation_object, Link, PropagationError, PropagationLossModel};
use iodsim_core::random::RandomVariable;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, AttrKind, ObjectId, ObjectType, Unit};

/// Nakagami-m fading: the received power (W) is drawn from Gamma(m, P/m) where P is the
/// incoming power (W), i.e. its mean is the incoming power. `m` is `m0` below `Distance1`, `m1`
/// below `Distance2` and `m2` beyond. An integer `m` draws from the Erlang variable (a sum of
/// `m` exponentials), any other from the Gamma variable, as ns-3 does.
///
/// Usually the `Next` of a path-loss model. The two variables are attributes (ns-3 keeps them
/// as members): only their stream and `Antithetic` matter, the shape and scale of each draw come
/// from `m` and the incoming power.
#[derive(Debug)]
pub struct NakagamiPropagationLossModel {
    distance1_m: f64,
    distance2_m: f64,
    m: [f64; 3],
    erlang: Option<RandomVariable>,
    gamma: Option<RandomVariable>,
    next: Option<ObjectId>,
}

impl Default for NakagamiPropagationLossModel {
    fn default() -> Self {
        NakagamiPropagationLossModel {
            distance1_m: 80.0,
            distance2_m: 200.0,
            m: [1.5, 0.75, 0.75],
            erlang: None,
            gamma: None,
            next: None,
        }
    }
}

impl NakagamiPropagationLossModel {
    /// The shape parameter used at distance `d` (m).
    pub fn m_at(&self, d: f64) -> f64 {
        if d < self.distance1_m {
            self.m[0]
        } else if d < self.distance2_m {
            self.m[1]
        } else {
            self.m[2]
        }
    }
}

propagation_object!(NakagamiPropagationLossModel, PropagationLossModel);

impl PropagationLossModel for NakagamiPropagationLossModel {
    fn do_calc_rx_power(&mut self, tx_power_dbm: f64, link: &Link<'_>) -> Result<f64, PropagationError> {
        let m = self.m_at(link.distance());
        let power_w = 10f64.powf((tx_power_dbm - 30.0) / 10.0);
        let scale = power_w / m;
        let unbound = |what: &str| PropagationError::Invalid {
            model: Self::NAME,
            reason: format!("the {what} variable is not bound (create the model through the simulation)"),
        };
        let rx_w = if m.floor() == m && m <= f64::from(u32::MAX) {
            let v = self.erlang.as_mut().ok_or_else(|| unbound("Erlang"))?;
            v.erlang(m as u32, scale)
        } else {
            let v = self.gamma.as_mut().ok_or_else(|| unbound("Gamma"))?;
            v.gamma(m, scale)
        };
        Ok(10.0 * rx_w.log10() + 30.0)
    }
    next_field_methods!();
    fn check(&self) -> Result<(), String> {
        positive("m0", self.m[0], "")?;
        positive("m1", self.m[1], "")?;
        positive("m2", self.m[2], "")?;
        if self.distance1_m > self.distance2_m {
            return Err(format!(
                "Distance1 ({} m) must not exceed Distance2 ({} m)",
                self.distance1_m, self.distance2_m
            ));
        }
        Ok(())
    }
}

impl ObjectType for NakagamiPropagationLossModel {
    const NAME: &'static str = "ns3::NakagamiPropagationLossModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        let shape = || AttrKind::double(Unit::Dimensionless).min(0.0);
        t.help("Nakagami-m fast fading with a shape parameter per distance field.")
            .group("Propagation")
            .parent::<dyn PropagationLossModel>()
            .implements::<dyn PropagationLossModel>(|m| m, |m| m)
            .attr(
                "Distance1",
                "Beginning of the second distance field.",
                AttrKind::double(Unit::Meter).min(0.0),
                80.0,
                |m| m.distance1_m,
                |m, v| m.distance1_m = v,
            )
            .attr(
                "Distance2",
                "Beginning of the third distance field.",
                AttrKind::double(Unit::Meter).min(0.0),
                200.0,
                |m| m.distance2_m,
                |m, v| m.distance2_m = v,
            )
            .attr("m0", "m below Distance1 (> 0).", shape(), 1.5, |m| m.m[0], |m, v| m.m[0] = v)
            .attr("m1", "m from Distance1 to Distance2 (> 0).", shape(), 0.75, |m| m.m[1], |m, v| m.m[1] = v)
            .attr("m2", "m from Distance2 on (> 0).", shape(), 0.75, |m| m.m[2], |m, v| m.m[2] = v)
            .attr_text(
                "ErlangVariable",
                "The generator of the draws for integer m (its stream; shape and scale come from m and the power).",
                AttrKind::Random,
                "ns3::ErlangRandomVariable",
                |m| m.erlang.clone().expect("set at construction"),
                |m, v| m.erlang = Some(v),
            )
            .attr_text(
                "GammaVariable",
                "The generator of the draws for other m (its stream; shape and scale come from m and the power).",
                AttrKind::Random,
                "ns3::GammaRandomVariable",
                |m| m.gamma.clone().expect("set at construction"),
                |m, v| m.gamma = Some(v),
            )
    }
}
register_type!(NakagamiPropagationLossModel);
