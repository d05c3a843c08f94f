//! Adaptive modulation and coding (ns-3 `LteAmc`): CQI from the SINR of each resource block,
//! MCS from CQI, transport block sizes from MCS and allocation.
//!
//! Spectral efficiencies per CQI and per MCS are those of 3GPP R1-081483 (rounded to two
//! decimals, as ns-3 takes them); the MCS-to-TBS-index maps and the transport block sizes are
//! 3GPP TS 36.213 Tables 7.1.7.1-1 (PDSCH), 8.6.1-1 (PUSCH) and 7.1.7.2.1-1. The CQI model here
//! is ns-3's `PiroEW2010`: the efficiency of a block is log2(1 + SINR / Γ) with
//! Γ = −ln(5·BER) / 1.5 for the target `Ber` (5e-5), and its CQI the highest whose efficiency
//! lies below it. ns-3's default, `Vienna`, asks the MI error model
//! ([`super::mi_error_model`]) for the highest MCS whose transport block on each resource block
//! group fails at most 10 % of the time, and reports the CQI of that MCS's efficiency.
//!
//! ```
//! use iodsim_models::lte::amc::{cqi_from_sinr, dl_tb_size, mcs_from_cqi};
//!
//! // 10 dB on a block: efficiency 1.49 bit/s/Hz, CQI 7, MCS 12.
//! let cqi = cqi_from_sinr(10.0, 5e-5).expect("a signal");
//! assert_eq!((cqi, mcs_from_cqi(cqi)), (7, Some(12)));
//! // The largest downlink transport block of a 5 MHz carrier: MCS 28 on 25 blocks.
//! assert_eq!(dl_tb_size(28, 25), Some(18336));
//! ```

use super::mi_error_model::tb_error;
use super::tbs_table::TBS;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{attr_enum, register_type, AttrKind, Object, ObjectType, Unit};

/// How CQIs are derived from the SINR (ns-3 `LteAmc::AmcModel`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AmcModel {
    /// The MI error model's highest MCS with a block error rate up to 10 % (ns-3's default).
    #[default]
    Vienna,
    /// The Shannon-gap efficiency of each block for a target bit error rate.
    PiroEW2010,
}

attr_enum!(AmcModel { Vienna => "MiErrorModel", PiroEW2010 => "PiroEW2010" });

/// `ns3::LteAmc`: the CQI model and its target bit error rate, one per UE PHY.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LteAmc {
    /// The CQI model (`AmcModel`).
    pub model: AmcModel,
    /// The target bit error rate of `PiroEW2010` (`Ber`).
    pub ber: f64,
}

impl Default for LteAmc {
    fn default() -> Self {
        LteAmc { model: AmcModel::Vienna, ber: 0.00005 }
    }
}

impl Object for LteAmc {}

impl ObjectType for LteAmc {
    const NAME: &'static str = "ns3::LteAmc";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Adaptive modulation and coding: how CQIs are derived from the SINR.")
            .group("Lte")
            .attr(
                "AmcModel",
                "The CQI model: the MI error model's (Vienna) or PiroEW2010's Shannon gap.",
                AmcModel::kind(),
                AmcModel::Vienna,
                |a| a.model,
                |a, v| a.model = v,
            )
            .attr(
                "Ber",
                "The target bit error rate of PiroEW2010.",
                AttrKind::double(Unit::Dimensionless).min(0.0).max(1.0),
                0.00005,
                |a| a.ber,
                |a, v| a.ber = v,
            )
    }
}
register_type!(LteAmc);

impl LteAmc {
    /// The CQI of each block of `sinr` (linear), by groups of `rbg_size` for Vienna.
    pub fn cqi_feedbacks(&self, sinr: &[f64], rbg_size: usize) -> Vec<Option<u8>> {
        cqi_feedbacks(sinr, self.model, self.ber, rbg_size)
    }
}

/// Spectral efficiency (bit/s/Hz) of each CQI, 0 (out of range) to 15.
pub const SPECTRAL_EFFICIENCY_FOR_CQI: [f64; 16] =
    [0.0, 0.15, 0.23, 0.38, 0.6, 0.88, 1.18, 1.48, 1.91, 2.41, 2.73, 3.32, 3.9, 4.52, 5.12, 5.55];

/// Spectral efficiency (bit/s/Hz) of each MCS, 0 to 28.
pub const SPECTRAL_EFFICIENCY_FOR_MCS: [f64; 29] = [
    0.15, 0.19, 0.23, 0.31, 0.38, 0.49, 0.6, 0.74, 0.88, 1.03, 1.18, 1.33, 1.48, 1.7, 1.91, 2.16, 2.41, 2.57,
    2.73, 3.03, 3.32, 3.61, 3.9, 4.21, 4.52, 4.82, 5.12, 5.33, 5.55,
];

/// TBS index of each downlink MCS (TS 36.213 Table 7.1.7.1-1).
pub const MCS_TO_ITBS_DL: [usize; 29] =
    [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 10, 11, 12, 13, 14, 15, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26];

/// TBS index of each uplink MCS (TS 36.213 Table 8.6.1-1).
pub const MCS_TO_ITBS_UL: [usize; 29] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 19, 20, 21, 22, 23, 24, 25, 26,
];

/// The highest MCS.
pub const MAX_MCS: u8 = 28;

/// The CQI of spectral efficiency `s`: the highest whose efficiency is below `s` (0 when none).
pub fn cqi_from_spectral_efficiency(s: f64) -> u8 {
    let mut cqi = 0;
    while cqi < 15 && SPECTRAL_EFFICIENCY_FOR_CQI[cqi + 1] < s {
        cqi += 1;
    }
    cqi as u8
}

/// The spectral efficiency of a block at linear `sinr` for a target bit error rate `ber`
/// (`PiroEW2010`: log2(1 + SINR / (−ln(5·BER) / 1.5))).
pub fn spectral_efficiency(sinr: f64, ber: f64) -> f64 {
    (1.0 + sinr / (-(5.0 * ber).ln() / 1.5)).log2()
}

/// The CQI of a block at `sinr_db` (`None` for a block with no signal, ns-3's −1).
pub fn cqi_from_sinr(sinr_db: f64, ber: f64) -> Option<u8> {
    let sinr = 10f64.powf(sinr_db / 10.0);
    (sinr > 0.0).then(|| cqi_from_spectral_efficiency(spectral_efficiency(sinr, ber)))
}

/// The MCS a scheduler uses for `cqi`: the highest whose efficiency does not exceed the CQI's
/// (`None` for CQI 0, which asks for no transmission, and for a CQI above 15).
pub fn mcs_from_cqi(cqi: u8) -> Option<u8> {
    if cqi == 0 || cqi > 15 {
        return None;
    }
    let s = SPECTRAL_EFFICIENCY_FOR_CQI[usize::from(cqi)];
    let mut mcs = 0;
    while mcs < usize::from(MAX_MCS) && SPECTRAL_EFFICIENCY_FOR_MCS[mcs + 1] <= s {
        mcs += 1;
    }
    Some(mcs as u8)
}

/// The spectral efficiency of `cqi`.
pub fn spectral_efficiency_from_cqi(cqi: u8) -> Option<f64> {
    SPECTRAL_EFFICIENCY_FOR_CQI.get(usize::from(cqi)).copied()
}

/// The CQI of each resource block of `sinr` (linear; `None` where there is no signal, for
/// `PiroEW2010`), by groups of `rbg_size` blocks for `Vienna` (ns-3 `CreateCqiFeedbacks`).
pub fn cqi_feedbacks(sinr: &[f64], model: AmcModel, ber: f64, rbg_size: usize) -> Vec<Option<u8>> {
    match model {
        AmcModel::PiroEW2010 => sinr
            .iter()
            .map(|&s| (s != 0.0).then(|| cqi_from_spectral_efficiency(spectral_efficiency(s, ber))))
            .collect(),
        AmcModel::Vienna => {
            let mut out = Vec::with_capacity(sinr.len());
            let rbg_size = rbg_size.max(1);
            for group in (0..sinr.len()).collect::<Vec<_>>().chunks(rbg_size) {
                let cqi = vienna_cqi(sinr, group, rbg_size as u16);
                out.extend(std::iter::repeat_n(Some(cqi), group.len()));
            }
            out
        }
    }
}

/// The CQI of a resource block group: the efficiency of the highest MCS whose transport block
/// (sized for `rbg_size` blocks) fails at most 10 % of the time on `rbs`.
fn vienna_cqi(sinr: &[f64], rbs: &[usize], rbg_size: u16) -> u8 {
    let bler = |mcs: u8| {
        let bytes = dl_tb_size(mcs, rbg_size).unwrap_or(16) / 8;
        tb_error(sinr, rbs, bytes as u16, mcs, &[]).map_or(1.0, |s| s.tbler)
    };
    // ns-3 stops at the first MCS above 10 % and steps back one; when that leaves MCS 0 with
    // MCS 1 failing (or MCS 0 failing), the CQI is 0.
    let passing = (0..=MAX_MCS).take_while(|&m| bler(m) <= 0.1).count();
    match passing {
        0 | 1 => 0,
        29 => 15,
        p => cqi_from_spectral_efficiency(SPECTRAL_EFFICIENCY_FOR_MCS[p - 1]),
    }
}

fn tb_size(map: &[usize; 29], mcs: u8, n_prb: u16) -> Option<u32> {
    let itbs = *map.get(usize::from(mcs))?;
    let row = TBS.get(usize::from(n_prb).checked_sub(1)?)?;
    Some(row[itbs])
}

/// Downlink transport block size (bits) of `mcs` (0–28) on `n_prb` blocks (1–110).
pub fn dl_tb_size(mcs: u8, n_prb: u16) -> Option<u32> {
    tb_size(&MCS_TO_ITBS_DL, mcs, n_prb)
}

/// Uplink transport block size (bits) of `mcs` (0–28) on `n_prb` blocks (1–110).
pub fn ul_tb_size(mcs: u8, n_prb: u16) -> Option<u32> {
    tb_size(&MCS_TO_ITBS_UL, mcs, n_prb)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ns-3's `lte-link-adaptation` suite (PiroEW2010, BER 5e-5): SNR (dB), spectral
    /// efficiency, and the MCS its scheduler uses (−1: none).
    const SNR_EFFICIENCY_MCS: [(f64, f64, i8); 36] = [
        (-5.0, 0.08024, -1),
        (-4.0, 0.10030, -1),
        (-3.0, 0.12518, -1),
        (-2.0, 0.15589, 0),
        (-1.0, 0.19365, 0),
        (0.0, 0.23983, 2),
        (1.0, 0.29593, 2),
        (2.0, 0.36360, 2),
        (3.0, 0.44451, 4),
        (4.0, 0.54031, 4),
        (5.0, 0.65251, 6),
        (6.0, 0.78240, 6),
        (7.0, 0.93086, 8),
        (8.0, 1.09835, 8),
        (9.0, 1.28485, 10),
        (10.0, 1.48981, 12),
        (11.0, 1.71229, 12),
        (12.0, 1.95096, 14),
        (13.0, 2.20429, 14),
        (14.0, 2.47062, 16),
        (15.0, 2.74826, 18),
        (16.0, 3.03560, 18),
        (17.0, 3.33115, 20),
        (18.0, 3.63355, 20),
        (19.0, 3.94163, 22),
        (20.0, 4.25439, 22),
        (21.0, 4.57095, 24),
        (22.0, 4.89060, 24),
        (23.0, 5.21276, 26),
        (24.0, 5.53693, 26),
        (25.0, 5.86271, 28),
        (26.0, 6.18980, 28),
        (27.0, 6.51792, 28),
        (28.0, 6.84687, 28),
        (29.0, 7.17649, 28),
        (30.0, 7.50663, 28),
    ];

    #[test]
    fn sinr_maps_to_ns3s_efficiency_and_mcs() {
        for (snr_db, efficiency, mcs) in SNR_EFFICIENCY_MCS {
            let s = spectral_efficiency(10f64.powf(snr_db / 10.0), 5e-5);
            assert!((s - efficiency).abs() < 1e-5, "{snr_db} dB: {s}, ns-3 {efficiency}");
            let got = cqi_from_sinr(snr_db, 5e-5).and_then(mcs_from_cqi).map_or(-1, |m| m as i8);
            assert_eq!(got, mcs, "{snr_db} dB");
        }
    }

    /// ns-3.37's `CreateCqiFeedbacks` (docs/ns3-comparison/lte_mi_error.cc): 25 blocks at
    /// base + 0.5 dB · block, both models, groups of 1 and 2 blocks.
    #[test]
    fn cqi_feedbacks_are_ns3s() {
        let mut cases = 0;
        for line in include_str!("testdata/ns3_cqi.txt").lines() {
            let f: Vec<&str> = line.split_whitespace().collect();
            let model = if f[1] == "Vienna" { AmcModel::Vienna } else { AmcModel::PiroEW2010 };
            let (rbg, base): (usize, f64) = (f[2].parse().unwrap(), f[3].parse().unwrap());
            let sinr: Vec<f64> = (0..25).map(|i| 10f64.powf((base + 0.5 * i as f64) / 10.0)).collect();
            // ns-3 fills a whole group for the last, partial one (26 values for 25 blocks in
            // groups of 2); the blocks' values are compared.
            let ns3: Vec<i32> = f[4..29].iter().map(|c| c.parse().unwrap()).collect();
            let ours: Vec<i32> =
                cqi_feedbacks(&sinr, model, 5e-5, rbg).iter().map(|c| c.map_or(-1, i32::from)).collect();
            assert_eq!(ours, ns3, "{line}");
            cases += 1;
        }
        assert_eq!(cases, 60);
    }

    /// Spot values of TS 36.213 Table 7.1.7.2.1-1 and the maps.
    #[test]
    fn transport_block_sizes_are_the_standards() {
        assert_eq!(dl_tb_size(0, 1), Some(16));
        assert_eq!(dl_tb_size(28, 100), Some(75376));
        assert_eq!(dl_tb_size(9, 25), dl_tb_size(10, 25), "MCS 9 and 10 share TBS index 9");
        assert_eq!((dl_tb_size(15, 50), dl_tb_size(16, 50)), (Some(14112), Some(15264)));
        assert_eq!(ul_tb_size(10, 25), ul_tb_size(11, 25), "uplink MCS 10 and 11 share index 10");
        assert_eq!(ul_tb_size(28, 6), Some(4392));
        assert_eq!((dl_tb_size(29, 1), dl_tb_size(0, 0), dl_tb_size(0, 111)), (None, None, None));
        // Sizes grow with the blocks and with the index.
        for row in TBS.windows(2) {
            assert!(row[0].iter().zip(&row[1]).all(|(a, b)| a <= b));
        }
        for row in TBS {
            assert!(row.windows(2).all(|w| w[0] <= w[1]));
        }
    }
}
