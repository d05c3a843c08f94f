//! E-UTRA carriers as spectrum (ns-3 `LteSpectrumValueHelper`): EARFCN to carrier frequency by
//! the band table of 3GPP TS 36.101 (Table 5.7.3-1, the bands ns-3 knows), the spectrum model of
//! a carrier (one 180 kHz band per resource block, centred on the carrier), the transmit power
//! spectral density (the power spread evenly over the carrier's resource blocks, on the active
//! ones) and the noise power spectral density (kT at −174 dBm/Hz times the noise figure).
//!
//! ```
//! use iodsim_models::lte::spectrum::{carrier_frequency, rb_spectrum_model, tx_psd, noise_psd};
//!
//! // IoD-Sim's defaults: DL EARFCN 100 (band 1), UL 18100, 25 resource blocks.
//! assert_eq!(carrier_frequency(100).unwrap(), 2.12e9);
//! assert_eq!(carrier_frequency(18100).unwrap(), 1.93e9);
//! let model = rb_spectrum_model(100, 25).unwrap();
//! assert_eq!(model.len(), 25);
//! // 30 dBm (1 W) over 25 RB of 180 kHz on every RB: 1 / 4.5 MHz.
//! let psd = tx_psd(&model, 30.0, &(0..25).collect::<Vec<_>>()).unwrap();
//! assert!((psd.values()[0] - 1.0 / 4.5e6).abs() < 1e-18);
//! // Noise figure 5 dB: −174 + 5 dBm/Hz.
//! let n = noise_psd(&model, 5.0);
//! assert!((10.0 * (n.values()[0] * 1e3).log10() + 169.0).abs() < 1e-9);
//! ```

use crate::spectrum::{SpectrumModel, SpectrumValue};
use iodsim_core::Simulation;
use std::collections::BTreeMap;
use std::fmt;
use std::rc::Rc;

/// Width of a resource block (Hz).
pub const RB_WIDTH_HZ: f64 = 180e3;

/// Thermal noise density kT at 290 K as ns-3 takes it (dBm/Hz).
pub const KT_DBM_HZ: f64 = -174.0;

/// The transmission bandwidths of E-UTRA, in resource blocks (1.4, 3, 5, 10, 15, 20 MHz).
pub const BANDWIDTHS_RB: [u16; 6] = [6, 15, 25, 50, 75, 100];

/// One operating band (3GPP TS 36.101 Table 5.7.3-1): DL and UL low frequencies (MHz), the
/// offsets N_Offs and the EARFCN ranges.
struct Band {
    band: u8,
    f_dl_low_mhz: f64,
    n_offs_dl: u32,
    n_dl: (u32, u32),
    f_ul_low_mhz: f64,
    n_offs_ul: u32,
    n_ul: (u32, u32),
}

const fn band(band: u8, dl: f64, offs_dl: u32, dl_last: u32, ul: f64, offs_ul: u32, ul_last: u32) -> Band {
    Band {
        band,
        f_dl_low_mhz: dl,
        n_offs_dl: offs_dl,
        n_dl: (offs_dl, dl_last),
        f_ul_low_mhz: ul,
        n_offs_ul: offs_ul,
        n_ul: (offs_ul, ul_last),
    }
}

/// The FDD bands 1–14, 17–21 and the TDD bands 33–40 (TDD: one range, the same frequencies).
const BANDS: [Band; 27] = [
    band(1, 2110.0, 0, 599, 1920.0, 18000, 18599),
    band(2, 1930.0, 600, 1199, 1850.0, 18600, 19199),
    band(3, 1805.0, 1200, 1949, 1710.0, 19200, 19949),
    band(4, 2110.0, 1950, 2399, 1710.0, 19950, 20399),
    band(5, 869.0, 2400, 2649, 824.0, 20400, 20649),
    band(6, 875.0, 2650, 2749, 830.0, 20650, 20749),
    band(7, 2620.0, 2750, 3449, 2500.0, 20750, 21449),
    band(8, 925.0, 3450, 3799, 880.0, 21450, 21799),
    band(9, 1844.9, 3800, 4149, 1749.9, 21800, 22149),
    band(10, 2110.0, 4150, 4749, 1710.0, 22150, 22749),
    band(11, 1475.9, 4750, 4949, 1427.9, 22750, 22949),
    band(12, 728.0, 5000, 5179, 698.0, 23000, 23179),
    band(13, 746.0, 5180, 5279, 777.0, 23180, 23279),
    band(14, 758.0, 5280, 5379, 788.0, 23280, 23379),
    band(17, 734.0, 5730, 5849, 704.0, 23730, 23849),
    band(18, 860.0, 5850, 5999, 815.0, 23850, 23999),
    band(19, 875.0, 6000, 6149, 830.0, 24000, 24149),
    band(20, 791.0, 6150, 6449, 832.0, 24150, 24449),
    band(21, 1495.9, 6450, 6599, 1447.9, 24450, 24599),
    band(33, 1900.0, 36000, 36199, 1900.0, 36000, 36199),
    band(34, 2010.0, 36200, 36349, 2010.0, 36200, 36349),
    band(35, 1850.0, 36350, 36949, 1850.0, 36350, 36949),
    band(36, 1930.0, 36950, 37549, 1930.0, 36950, 37549),
    band(37, 1910.0, 37550, 37749, 1910.0, 37550, 37749),
    band(38, 2570.0, 37750, 38249, 2570.0, 37750, 38249),
    band(39, 1880.0, 38250, 38649, 1880.0, 38250, 38649),
    band(40, 2300.0, 38650, 39649, 2300.0, 38650, 39649),
];

/// A carrier that cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum LteSpectrumError {
    /// The EARFCN belongs to no band of 3GPP TS 36.101 that ns-3 knows.
    Earfcn(u32),
    /// A bandwidth that is not one of the six of E-UTRA.
    Bandwidth(u16),
    /// A resource block beyond the carrier's.
    ResourceBlock {
        /// The block asked for.
        rb: usize,
        /// The carrier's blocks.
        of: usize,
    },
    /// A power that is not a finite number.
    Power(f64),
}

impl fmt::Display for LteSpectrumError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LteSpectrumError::Earfcn(n) => write!(
                f,
                "EARFCN {n} is in no E-UTRA band; expected a downlink number of bands 1-14, 17-21 (0-6599), an uplink one (18000-24599) or a TDD one of bands 33-40 (36000-39649)"
            ),
            LteSpectrumError::Bandwidth(b) => {
                write!(f, "{b} resource blocks is not an E-UTRA bandwidth; expected 6, 15, 25, 50, 75 or 100")
            }
            LteSpectrumError::ResourceBlock { rb, of } => {
                write!(f, "resource block {rb} does not exist on a carrier of {of}")
            }
            LteSpectrumError::Power(p) => write!(f, "transmit power {p} dBm is not a finite number"),
        }
    }
}

impl std::error::Error for LteSpectrumError {}

/// The band of downlink EARFCN `n`, if any.
fn dl_band(n: u32) -> Option<&'static Band> {
    BANDS.iter().find(|b| b.n_dl.0 <= n && n <= b.n_dl.1)
}

/// The band of uplink (or TDD) EARFCN `n`, if any.
fn ul_band(n: u32) -> Option<&'static Band> {
    BANDS.iter().find(|b| b.n_ul.0 <= n && n <= b.n_ul.1)
}

/// The operating band of an EARFCN (1–40).
pub fn operating_band(earfcn: u32) -> Result<u8, LteSpectrumError> {
    let band = if earfcn < 7000 { dl_band(earfcn) } else { ul_band(earfcn) };
    band.map(|b| b.band).ok_or(LteSpectrumError::Earfcn(earfcn))
}

/// The downlink carrier frequency of EARFCN `n` (Hz): F_DL_low + 0.1 MHz · (N − N_Offs-DL).
pub fn downlink_carrier_frequency(n: u32) -> Result<f64, LteSpectrumError> {
    let b = dl_band(n).ok_or(LteSpectrumError::Earfcn(n))?;
    Ok(1e6 * b.f_dl_low_mhz + 100e3 * f64::from(n - b.n_offs_dl))
}

/// The uplink carrier frequency of EARFCN `n` (Hz): F_UL_low + 0.1 MHz · (N − N_Offs-UL).
pub fn uplink_carrier_frequency(n: u32) -> Result<f64, LteSpectrumError> {
    let b = ul_band(n).ok_or(LteSpectrumError::Earfcn(n))?;
    Ok(1e6 * b.f_ul_low_mhz + 100e3 * f64::from(n - b.n_offs_ul))
}

/// The carrier frequency of any EARFCN (Hz): FDD downlink numbers are below 7000, the others
/// uplink or TDD (ns-3 `GetCarrierFrequency`).
pub fn carrier_frequency(earfcn: u32) -> Result<f64, LteSpectrumError> {
    if earfcn < 7000 {
        downlink_carrier_frequency(earfcn)
    } else {
        uplink_carrier_frequency(earfcn)
    }
}

/// The channel bandwidth (Hz) of a transmission bandwidth of `rb` resource blocks (1.4 MHz for
/// 6, 3 for 15, then 200 kHz per block).
pub fn channel_bandwidth(rb: u16) -> Result<f64, LteSpectrumError> {
    match rb {
        6 => Ok(1.4e6),
        15 => Ok(3e6),
        25 | 50 | 75 | 100 => Ok(200e3 * f64::from(rb)),
        other => Err(LteSpectrumError::Bandwidth(other)),
    }
}

/// The spectrum model of a carrier: `rb` bands of 180 kHz centred on its frequency.
pub fn rb_spectrum_model(earfcn: u32, rb: u16) -> Result<Rc<SpectrumModel>, LteSpectrumError> {
    channel_bandwidth(rb)?;
    let fc = carrier_frequency(earfcn)?;
    let first = fc - f64::from(rb) * RB_WIDTH_HZ / 2.0 + RB_WIDTH_HZ / 2.0;
    let centres: Vec<f64> = (0..rb).map(|i| first + f64::from(i) * RB_WIDTH_HZ).collect();
    Ok(Rc::new(SpectrumModel::from_centres(&centres, RB_WIDTH_HZ)))
}

/// The simulation's resource-block models, one per carrier and bandwidth (ns-3 keeps such a map
/// process-wide): PSDs over one shared model need no conversion between devices.
#[derive(Debug, Default)]
struct RbSpectrumModels(BTreeMap<(u32, u16), Rc<SpectrumModel>>);

/// [`rb_spectrum_model`], shared by every device of `sim` on that carrier and bandwidth.
pub fn shared_rb_spectrum_model(
    sim: &mut Simulation,
    earfcn: u32,
    rb: u16,
) -> Result<Rc<SpectrumModel>, LteSpectrumError> {
    let models = &mut sim.extension_mut::<RbSpectrumModels>().0;
    if let Some(m) = models.get(&(earfcn, rb)) {
        return Ok(Rc::clone(m));
    }
    let m = rb_spectrum_model(earfcn, rb)?;
    models.insert((earfcn, rb), Rc::clone(&m));
    Ok(m)
}

/// The transmit PSD of `power_dbm` spread over all the carrier's blocks, on the `active` ones
/// (an eNB's downlink: every block; a UE's uplink: its allocation), W/Hz.
pub fn tx_psd(
    model: &Rc<SpectrumModel>,
    power_dbm: f64,
    active: &[usize],
) -> Result<SpectrumValue, LteSpectrumError> {
    if !power_dbm.is_finite() {
        return Err(LteSpectrumError::Power(power_dbm));
    }
    let density = 10f64.powf((power_dbm - 30.0) / 10.0) / (model.len() as f64 * RB_WIDTH_HZ);
    let mut psd = SpectrumValue::zeros(model);
    for &rb in active {
        let of = model.len();
        *psd.values_mut().get_mut(rb).ok_or(LteSpectrumError::ResourceBlock { rb, of })? = density;
    }
    Ok(psd)
}

/// The noise PSD of a receiver with noise figure `nf_db` (W/Hz on every block).
pub fn noise_psd(model: &Rc<SpectrumModel>, nf_db: f64) -> SpectrumValue {
    let kt_w_hz = 10f64.powf((KT_DBM_HZ - 30.0) / 10.0);
    SpectrumValue::constant(model, kt_w_hz * 10f64.powf(nf_db / 10.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Carrier frequencies by 3GPP TS 36.101's formula at the ends of a few bands.
    #[test]
    fn earfcns_map_to_their_bands_and_frequencies() {
        let cases = [
            (0, 1, 2110e6),
            (599, 1, 2169.9e6),
            (1575, 3, 1842.5e6),
            (3100, 7, 2655e6),
            (6300, 20, 806e6),
            (18000, 1, 1920e6),
            (21100, 7, 2535e6),
            (38000, 38, 2595e6),
        ];
        for (n, band, f) in cases {
            assert_eq!(operating_band(n), Ok(band), "EARFCN {n}");
            assert!((carrier_frequency(n).unwrap() - f).abs() < 1e-3, "EARFCN {n}");
        }
        for n in [6600, 7000, 24600, 35999, 39650] {
            assert_eq!(carrier_frequency(n), Err(LteSpectrumError::Earfcn(n)));
        }
        assert!(LteSpectrumError::Earfcn(6600).to_string().contains("6600"));
    }

    /// The blocks tile the transmission bandwidth symmetrically around the carrier.
    #[test]
    fn resource_blocks_are_centred_on_the_carrier() {
        for rb in BANDWIDTHS_RB {
            let m = rb_spectrum_model(100, rb).unwrap();
            let bands = m.bands();
            assert_eq!(bands.len(), usize::from(rb));
            let (lo, hi) = (bands[0].fl, bands[bands.len() - 1].fh);
            assert!(((lo + hi) / 2.0 - 2.12e9).abs() < 1e-3, "{rb} RB");
            assert!((hi - lo - f64::from(rb) * 180e3).abs() < 1e-3);
            assert!(hi - lo < channel_bandwidth(rb).unwrap());
        }
        assert_eq!(rb_spectrum_model(100, 20).unwrap_err(), LteSpectrumError::Bandwidth(20));
    }

    /// The PSD integrates back to the transmit power over the active blocks.
    #[test]
    fn transmit_psd_carries_the_power_of_its_blocks() {
        let m = rb_spectrum_model(18100, 25).unwrap();
        let all: Vec<usize> = (0..25).collect();
        let psd = tx_psd(&m, 24.0, &all).unwrap();
        assert!((psd.integral() - 10f64.powf(-0.6)).abs() < 1e-12);
        let five = tx_psd(&m, 24.0, &all[..5]).unwrap();
        assert!((five.integral() - 10f64.powf(-0.6) / 5.0).abs() < 1e-12);
        assert_eq!(tx_psd(&m, 24.0, &[25]).unwrap_err(), LteSpectrumError::ResourceBlock { rb: 25, of: 25 });
        assert!(tx_psd(&m, f64::NAN, &all).is_err());
        // Noise over one block at NF 9 dB: −174 + 9 + 10·log10(180 kHz) = −112.45 dBm.
        let n = noise_psd(&m, 9.0);
        let dbm = 10.0 * (n.values()[0] * 180e3 * 1e3).log10();
        assert!((dbm + 112.447).abs() < 1e-3, "{dbm}");
    }
}
