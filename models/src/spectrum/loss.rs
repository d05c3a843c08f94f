//! Frequency-dependent loss (ns-3's `ns3::SpectrumPropagationLossModel`): a model that scales
//! each band of a received PSD on its own, where a `PropagationLossModel` applies one figure to
//! all of them. The spectrum channel applies it after the scalar loss, to the PSD already
//! converted to the receiver's bands, as ns-3 does.
//!
//! ```
//! use iodsim_models::spectrum::loss::friis_band_loss;
//! // 1 km at 2.12 GHz: 99.0 dB, with ns-3's c = 3e8 m/s.
//! assert!((10.0 * friis_band_loss(2.12e9, 1000.0).log10() - 98.97).abs() < 0.01);
//! ```

use super::SpectrumModel;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_interface, register_type, AttrKind, Object, ObjectType, Unit};
use nalgebra::Vector3;
use std::rc::Rc;

/// Scales a received PSD band by band from the two ends' positions.
pub trait SpectrumPropagationLossModel: Object {
    /// Divides each value of `psd` (over `model`'s bands) by the loss from `a` to `b`.
    fn apply(&mut self, psd: &mut [f64], model: &Rc<SpectrumModel>, a: Vector3<f64>, b: Vector3<f64>);
}

fn describe(
    t: TypeBuilder<dyn SpectrumPropagationLossModel>,
) -> TypeBuilder<dyn SpectrumPropagationLossModel> {
    t.help("Loss that depends on each band's frequency, applied to a received PSD.").group("Spectrum")
}
register_interface!(dyn SpectrumPropagationLossModel, "ns3::SpectrumPropagationLossModel", describe);

/// Free-space loss at `f` Hz over `d` m as ns-3's spectrum Friis computes it: `(4 pi f d /
/// 3e8)^2`, at least 1 (ns-3 rounds the speed of light here, unlike its scalar Friis model).
pub fn friis_band_loss(f: f64, d: f64) -> f64 {
    if d <= 0.0 {
        return 1.0;
    }
    let root = 4.0 * std::f64::consts::PI * f * d / 3e8;
    (root * root).max(1.0)
}

/// Free-space loss at each band's centre frequency (ns-3
/// `ns3::FriisSpectrumPropagationLossModel`, the spectrum model ns-3's LTE test suites use).
#[derive(Debug, Default)]
pub struct FriisSpectrumPropagationLossModel {
    /// The last model seen and `(3e8 / 4 pi fc)^2` of each of its bands: the gain at 1 m.
    gains_at_1m: Option<(Rc<SpectrumModel>, Vec<f64>)>,
}

impl Object for FriisSpectrumPropagationLossModel {}

impl SpectrumPropagationLossModel for FriisSpectrumPropagationLossModel {
    fn apply(&mut self, psd: &mut [f64], model: &Rc<SpectrumModel>, a: Vector3<f64>, b: Vector3<f64>) {
        let d = (a - b).norm();
        if d <= 0.0 {
            return;
        }
        if self.gains_at_1m.as_ref().is_none_or(|(m, _)| !Rc::ptr_eq(m, model)) {
            let gains = model.bands().iter().map(|band| 1.0 / friis_band_loss(band.fc, 1.0)).collect();
            self.gains_at_1m = Some((Rc::clone(model), gains));
        }
        let Some((_, gains)) = &self.gains_at_1m else { return };
        // The gain falls as 1/d^2; ns-3 caps it at 1 (no gain closer than lambda / 4 pi).
        let inv_d2 = 1.0 / (d * d);
        for (v, g) in psd.iter_mut().zip(gains) {
            *v *= (g * inv_d2).min(1.0);
        }
    }
}

impl ObjectType for FriisSpectrumPropagationLossModel {
    const NAME: &'static str = "ns3::FriisSpectrumPropagationLossModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Free-space (Friis) loss at each band's centre frequency.")
            .group("Spectrum")
            .parent::<dyn SpectrumPropagationLossModel>()
            .implements::<dyn SpectrumPropagationLossModel>(|m| m, |m| m)
    }
}
register_type!(FriisSpectrumPropagationLossModel);

/// The same loss on every band (ns-3 `ns3::ConstantSpectrumPropagationLossModel`).
#[derive(Debug)]
pub struct ConstantSpectrumPropagationLossModel {
    loss_db: f64,
}

impl Default for ConstantSpectrumPropagationLossModel {
    fn default() -> Self {
        ConstantSpectrumPropagationLossModel { loss_db: 1.0 }
    }
}

impl Object for ConstantSpectrumPropagationLossModel {}

impl SpectrumPropagationLossModel for ConstantSpectrumPropagationLossModel {
    fn apply(&mut self, psd: &mut [f64], _: &Rc<SpectrumModel>, _: Vector3<f64>, _: Vector3<f64>) {
        let k = 10f64.powf(-self.loss_db / 10.0);
        psd.iter_mut().for_each(|v| *v *= k);
    }
}

impl ObjectType for ConstantSpectrumPropagationLossModel {
    const NAME: &'static str = "ns3::ConstantSpectrumPropagationLossModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The same loss on every band.")
            .group("Spectrum")
            .parent::<dyn SpectrumPropagationLossModel>()
            .implements::<dyn SpectrumPropagationLossModel>(|m| m, |m| m)
            .attr(
                "Loss",
                "The loss applied to every band.",
                AttrKind::double(Unit::Db),
                1.0,
                |m| m.loss_db,
                |m, v| m.loss_db = v,
            )
    }
}
register_type!(ConstantSpectrumPropagationLossModel);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friis_per_band_follows_each_centre_frequency() {
        let model = Rc::new(SpectrumModel::from_centres(&[2.1e9, 2.2e9], 180e3));
        let mut friis = FriisSpectrumPropagationLossModel::default();
        let a = Vector3::zeros();
        for d in [500.0, 5000.0] {
            let mut psd = [1.0, 1.0];
            friis.apply(&mut psd, &model, a, Vector3::new(0.6 * d, 0.8 * d, 0.0));
            for (v, f) in psd.iter().zip([2.1e9, 2.2e9]) {
                let lambda = 3e8 / f;
                let want = (lambda / (4.0 * std::f64::consts::PI * d)).powi(2);
                assert!((v / want - 1.0).abs() < 1e-12, "{v} {want}");
            }
        }
        // Closer than a wavelength over 4 pi, or at the same place: no gain.
        for d in [0.001, 0.0] {
            let mut near = [1.0, 1.0];
            friis.apply(&mut near, &model, a, Vector3::new(d, 0.0, 0.0));
            assert_eq!(near, [1.0, 1.0]);
        }
    }

    #[test]
    fn constant_loss_in_db() {
        let mut m = ConstantSpectrumPropagationLossModel { loss_db: 10.0 };
        let mut psd = [2.0, 4.0];
        m.apply(&mut psd, &Rc::new(SpectrumModel::new(Vec::new())), Vector3::zeros(), Vector3::zeros());
        assert!((psd[0] - 0.2).abs() < 1e-15 && (psd[1] - 0.4).abs() < 1e-15);
    }
}
