//! Spectrum: power spectral densities over a set of frequency bands (ns-3's `SpectrumModel` and
//! `SpectrumValue`), the representation LTE (and any other spectrum PHY) transmits and
//! receives.
//!
//! A [`SpectrumModel`] is an ordered set of bands (low, centre and high frequency, Hz), shared
//! by every value defined over it through an `Rc` (no global registry: one simulation per
//! thread). A [`SpectrumValue`] holds one number per band, W/Hz for a power spectral density,
//! with band-wise arithmetic; values over different models do not mix (a typed error), as in
//! ns-3, where the channel converts between models that overlap. [`channel`] carries them
//! between spectrum PHYs (`ns3::MultiModelSpectrumChannel`, `ns3::SingleModelSpectrumChannel`).
//!
//! ```
//! use iodsim_models::spectrum::{BandInfo, SpectrumModel, SpectrumValue};
//! use std::rc::Rc;
//!
//! // Two 180 kHz resource blocks around 2.12 GHz, 1e-7 W/Hz on each: 36 mW in all.
//! let model = Rc::new(SpectrumModel::from_centres(&[2_119_910_000.0, 2_120_090_000.0], 180e3));
//! let psd = SpectrumValue::constant(&model, 1e-7);
//! assert!((psd.integral() - 0.036).abs() < 1e-12);
//! let twice = psd.add(&psd).unwrap();
//! assert_eq!(twice.values(), &[2e-7, 2e-7]);
//! ```

use std::fmt;
use std::rc::Rc;

pub mod channel;
pub mod loss;

pub use channel::{MultiModelSpectrumChannel, SingleModelSpectrumChannel, SpectrumChannel};

/// One band of a spectrum model: its edges and centre (Hz).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandInfo {
    /// Lower edge.
    pub fl: f64,
    /// Centre.
    pub fc: f64,
    /// Upper edge.
    pub fh: f64,
}

impl BandInfo {
    /// Width of the band (Hz).
    pub fn width(&self) -> f64 {
        self.fh - self.fl
    }
}

/// An ordered set of frequency bands (ns-3 `SpectrumModel`).
#[derive(Clone, Debug, PartialEq)]
pub struct SpectrumModel {
    bands: Vec<BandInfo>,
}

impl SpectrumModel {
    /// A model of these bands.
    pub fn new(bands: Vec<BandInfo>) -> SpectrumModel {
        SpectrumModel { bands }
    }

    /// A model of bands of `width` Hz centred on `centres`.
    pub fn from_centres(centres: &[f64], width: f64) -> SpectrumModel {
        let bands =
            centres.iter().map(|&fc| BandInfo { fl: fc - width / 2.0, fc, fh: fc + width / 2.0 }).collect();
        SpectrumModel { bands }
    }

    /// The bands, in order.
    pub fn bands(&self) -> &[BandInfo] {
        &self.bands
    }

    /// Number of bands.
    pub fn len(&self) -> usize {
        self.bands.len()
    }

    /// Whether the model has no band.
    pub fn is_empty(&self) -> bool {
        self.bands.is_empty()
    }

    /// Whether any band of `self` overlaps any band of `other` (ns-3's channel delivers a
    /// signal only to receivers whose model it overlaps).
    pub fn overlaps(&self, other: &SpectrumModel) -> bool {
        self.bands.iter().any(|a| other.bands.iter().any(|b| a.fl < b.fh && b.fl < a.fh))
    }
}

/// Two values over different spectrum models were combined.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModelMismatch;

impl fmt::Display for ModelMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the two spectrum values are defined over different spectrum models")
    }
}

impl std::error::Error for ModelMismatch {}

/// One value per band of a model (ns-3 `SpectrumValue`): a power spectral density in W/Hz, a
/// SINR per band, ...
#[derive(Clone, Debug, PartialEq)]
pub struct SpectrumValue {
    model: Rc<SpectrumModel>,
    values: Vec<f64>,
}

impl SpectrumValue {
    /// Zero on every band of `model`.
    pub fn zeros(model: &Rc<SpectrumModel>) -> SpectrumValue {
        SpectrumValue::constant(model, 0.0)
    }

    /// `v` on every band of `model`.
    pub fn constant(model: &Rc<SpectrumModel>, v: f64) -> SpectrumValue {
        SpectrumValue { model: Rc::clone(model), values: vec![v; model.len()] }
    }

    /// The model.
    pub fn model(&self) -> &Rc<SpectrumModel> {
        &self.model
    }

    /// The values, band by band.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The values, mutably.
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// Sum of the values.
    pub fn sum(&self) -> f64 {
        self.values.iter().sum()
    }

    /// Σ value · band width: the total power (W) of a power spectral density.
    pub fn integral(&self) -> f64 {
        self.values.iter().zip(self.model.bands()).map(|(v, b)| v * b.width()).sum()
    }

    /// Every value times `k` (a gain or a loss as a linear factor).
    pub fn scaled(&self, k: f64) -> SpectrumValue {
        SpectrumValue { model: Rc::clone(&self.model), values: self.values.iter().map(|v| v * k).collect() }
    }

    fn zip(
        &self,
        other: &SpectrumValue,
        f: impl Fn(f64, f64) -> f64,
    ) -> Result<SpectrumValue, ModelMismatch> {
        if !Rc::ptr_eq(&self.model, &other.model) && self.model != other.model {
            return Err(ModelMismatch);
        }
        let values = self.values.iter().zip(&other.values).map(|(a, b)| f(*a, *b)).collect();
        Ok(SpectrumValue { model: Rc::clone(&self.model), values })
    }

    /// Band-wise sum.
    pub fn add(&self, other: &SpectrumValue) -> Result<SpectrumValue, ModelMismatch> {
        self.zip(other, |a, b| a + b)
    }

    /// Band-wise difference.
    pub fn sub(&self, other: &SpectrumValue) -> Result<SpectrumValue, ModelMismatch> {
        self.zip(other, |a, b| a - b)
    }

    /// Band-wise product.
    pub fn mul(&self, other: &SpectrumValue) -> Result<SpectrumValue, ModelMismatch> {
        self.zip(other, |a, b| a * b)
    }

    /// Band-wise quotient (a SINR: signal over noise plus interference).
    pub fn div(&self, other: &SpectrumValue) -> Result<SpectrumValue, ModelMismatch> {
        self.zip(other, |a, b| a / b)
    }

    /// Adds `other` into `self` band by band.
    pub fn add_assign(&mut self, other: &SpectrumValue) -> Result<(), ModelMismatch> {
        if !Rc::ptr_eq(&self.model, &other.model) && *self.model != *other.model {
            return Err(ModelMismatch);
        }
        for (a, b) in self.values.iter_mut().zip(&other.values) {
            *a += b;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn model(n: usize) -> Rc<SpectrumModel> {
        let centres: Vec<f64> = (0..n).map(|i| 2.0e9 + 180e3 * i as f64).collect();
        Rc::new(SpectrumModel::from_centres(&centres, 180e3))
    }

    #[test]
    fn bands_have_their_edges_and_overlap_tests() {
        let m = model(3);
        assert_eq!(m.bands()[1], BandInfo { fl: 2.00009e9, fc: 2.00018e9, fh: 2.00027e9 });
        let far = SpectrumModel::from_centres(&[1.9e9], 180e3);
        assert!(!m.overlaps(&far) && m.overlaps(&m));
        let other = Rc::new(SpectrumModel::from_centres(&[5e9], 180e3));
        let e = SpectrumValue::zeros(&m).add(&SpectrumValue::zeros(&other)).unwrap_err();
        assert_eq!(e, ModelMismatch);
    }

    proptest! {
        /// (a + b) − b = a, a · b / b = a, and the integral is linear.
        #[test]
        fn arithmetic_is_band_wise(a in proptest::collection::vec(1e-12f64..1.0, 4), b in proptest::collection::vec(1e-12f64..1.0, 4)) {
            let m = model(4);
            let (mut x, mut y) = (SpectrumValue::zeros(&m), SpectrumValue::zeros(&m));
            x.values_mut().copy_from_slice(&a);
            y.values_mut().copy_from_slice(&b);
            let back = x.add(&y).unwrap().sub(&y).unwrap();
            let ratio = x.mul(&y).unwrap().div(&y).unwrap();
            for (i, &ai) in a.iter().enumerate() {
                prop_assert!((back.values()[i] - ai).abs() <= 1e-12 * (1.0 + ai));
                prop_assert!((ratio.values()[i] - ai).abs() <= 1e-12 * ai);
            }
            let sum = x.add(&y).unwrap().integral();
            prop_assert!((sum - x.integral() - y.integral()).abs() <= 1e-9 * sum);
        }
    }
}
