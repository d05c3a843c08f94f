//! The MIESM error model of LTE data and control channels (ns-3 `LteMiErrorModel`).
//!
//! A transport block sent on a set of resource blocks with an MCS is decoded with the
//! probability its **mutual information** gives: the mean, over its blocks, of the mutual
//! information per symbol of the MCS's modulation at each block's SINR (tabulated curves of
//! QPSK, 16-QAM, 64-QAM), mapped to a code block error rate by the fitted curve of the MCS's
//! effective code rate and the code block size, BLER = ½·erfc((MI − b) / (√2·c)) (IEEE 802.16m
//! EMD, eq. 55). The block is segmented into code blocks as 3GPP TS 36.212 5.1.2 does; it
//! fails if any code block fails. A HARQ retransmission combines with the earlier ones: the
//! mutual information is averaged over all coded bits sent, and the curve is the one whose code
//! rate is nearest below the effective rate (information bits over all coded bits).
//!
//! PCFICH and PDCCH: the mean QPSK mutual information over the blocks, back to an effective
//! SINR, and the error rate of 3GPP R4-081920's curve at it.
//!
//! ```
//! use iodsim_models::lte::mi_error_model::tb_error;
//!
//! // 17 bytes at MCS 9 on one block: certain loss at 0 dB, certain success at 6 dB.
//! let at = |db: f64| tb_error(&[10f64.powf(db / 10.0)], &[0], 17, 9, &[]).unwrap().tbler;
//! assert!(at(0.0) > 0.9999 && at(6.0) < 1e-12);
//! ```

use super::mi_tables::*;
use crate::special::erfc;
use std::fmt;

/// Highest MCS of each modulation: QPSK 0–9, 16-QAM 10–16, 64-QAM 17–28.
const QPSK_MAX_MCS: u8 = 9;
const QAM16_MAX_MCS: u8 = 16;
const QAM64_MAX_MCS: u8 = 28;

/// The ECR ids of each modulation's curves (three retransmission rates, then the MCSs').
const QPSK_ECRS: std::ops::RangeInclusive<usize> = 0..=12;
const QAM16_ECRS: std::ops::RangeInclusive<usize> = 13..=22;
const QAM64_ECRS: std::ops::RangeInclusive<usize> = 23..=37;

/// The largest code block (TS 36.212: Z) and the CRC added to each block of a segmented TB.
const MAX_CODE_BLOCK: u32 = 6144;
const CODE_BLOCK_CRC: u32 = 24;

/// A transport block the model cannot evaluate.
#[derive(Clone, Debug, PartialEq)]
pub enum MiErrorModelError {
    /// An MCS above 28.
    Mcs(u8),
    /// No resource block, or a block the SINR does not have.
    ResourceBlocks,
    /// An empty transport block.
    Size,
}

impl fmt::Display for MiErrorModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MiErrorModelError::Mcs(m) => write!(f, "MCS {m} does not exist; expected 0 to 28"),
            MiErrorModelError::ResourceBlocks => {
                f.write_str("a transport block needs resource blocks within the SINR's")
            }
            MiErrorModelError::Size => f.write_str("a transport block has at least one byte"),
        }
    }
}

impl std::error::Error for MiErrorModelError {}

/// The outcome statistics of a transport block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TbStats {
    /// Its error rate.
    pub tbler: f64,
    /// The mutual information of this transmission alone (for a later HARQ combination).
    pub mi: f64,
}

/// An earlier transmission of the same transport block, for HARQ combining.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HarqTransmission {
    /// Its mutual information ([`TbStats::mi`]).
    pub mi: f64,
    /// Information bits of the block (the first transmission's size in bits).
    pub info_bits: u32,
    /// Coded bits it carried (its size over the ECR of its MCS).
    pub code_bits: u32,
}

impl HarqTransmission {
    /// What a transmission of `size` bytes at `mcs` with outcome `stats` adds to the history.
    pub fn of(stats: &TbStats, size: u16, mcs: u8) -> HarqTransmission {
        let bits = f64::from(size) * 8.0;
        let ecr = MCS_ECR.get(usize::from(mcs)).copied().unwrap_or(1.0);
        HarqTransmission { mi: stats.mi, info_bits: u32::from(size) * 8, code_bits: (bits / ecr) as u32 }
    }
}

/// The mutual information curve of `mcs`'s modulation: (MI, SINR axis).
fn curve(mcs: u8) -> (&'static [f64], &'static [f64]) {
    if mcs <= QPSK_MAX_MCS {
        (&MI_QPSK, &MI_QPSK_AXIS)
    } else if mcs <= QAM16_MAX_MCS {
        (&MI_16QAM, &MI_16QAM_AXIS)
    } else {
        (&MI_64QAM, &MI_64QAM_AXIS)
    }
}

/// Mutual information per symbol at linear `sinr` on a curve: 1 beyond its last point, else the
/// point at or just after `sinr` on its uniform axis (ns-3's lookup).
fn mi_at(sinr: f64, (mi, axis): (&[f64], &[f64])) -> f64 {
    let last = axis.len() - 1;
    if sinr > axis[last] {
        return 1.0;
    }
    let scale = last as f64 / (axis[last] - axis[0]);
    let index = ((sinr - axis[0]) * scale + 1.0).floor().max(0.0) as usize;
    mi[index.min(last)]
}

/// Mean mutual information of `mcs`'s modulation over resource blocks `rbs` of `sinr`
/// (linear, per block).
pub fn mutual_information(sinr: &[f64], rbs: &[usize], mcs: u8) -> Result<f64, MiErrorModelError> {
    if rbs.is_empty() {
        return Err(MiErrorModelError::ResourceBlocks);
    }
    let c = curve(mcs);
    let mut sum = 0.0;
    for &rb in rbs {
        sum += mi_at(*sinr.get(rb).ok_or(MiErrorModelError::ResourceBlocks)?, c);
    }
    Ok(sum / rbs.len() as f64)
}

/// Code block error rate at mutual information `mi` on the curve of ECR `ecr_id` for code
/// blocks of `cb_bits`: the curve of the largest tabulated size not above it (or the next
/// larger one that has the ECR).
pub fn code_block_error(mi: f64, ecr_id: usize, cb_bits: u32) -> f64 {
    let index = CB_MI_SIZES.iter().skip(1).take_while(|&&k| u32::from(k) <= cb_bits).count();
    let param = |table: &[[f64; 38]; 9]| {
        table[index..].iter().map(|row| row[ecr_id]).find(|&v| v >= 0.0).unwrap_or(table[8][ecr_id])
    };
    let (b, c) = (param(&B_ECR), param(&C_ECR));
    0.5 * erfc((mi - b) / (std::f64::consts::SQRT_2 * c))
}

/// Code block segmentation of a `bits`-long transport block (TS 36.212 5.1.2): the number of
/// blocks of the larger size K+ and the smaller size K−, and both sizes.
pub fn segment(bits: u32) -> (u32, u32, u32, u32) {
    let (blocks, with_crc) = if bits <= MAX_CODE_BLOCK {
        (1, bits)
    } else {
        let c = bits.div_ceil(MAX_CODE_BLOCK - CODE_BLOCK_CRC);
        (c, bits + c * CODE_BLOCK_CRC)
    };
    let plus = CB_SIZES.iter().position(|&k| u32::from(k) * blocks >= with_crc).unwrap_or(CB_SIZES.len() - 1);
    let k_plus = u32::from(CB_SIZES[plus]);
    if blocks == 1 {
        return (1, k_plus, 0, 0);
    }
    let k_minus = u32::from(CB_SIZES[plus.saturating_sub(1)]);
    let c_minus = (blocks * k_plus - with_crc) / (k_plus - k_minus);
    (blocks - c_minus, k_plus, c_minus, k_minus)
}

/// The error statistics of a transport block of `size` bytes at `mcs` on blocks `rbs` of
/// `sinr` (linear), after the earlier transmissions `history` of the same block (HARQ).
pub fn tb_error(
    sinr: &[f64],
    rbs: &[usize],
    size: u16,
    mcs: u8,
    history: &[HarqTransmission],
) -> Result<TbStats, MiErrorModelError> {
    if mcs > QAM64_MAX_MCS {
        return Err(MiErrorModelError::Mcs(mcs));
    }
    if size == 0 {
        return Err(MiErrorModelError::Size);
    }
    let tb_mi = mutual_information(sinr, rbs, mcs)?;
    let bits = u32::from(size) * 8;
    let (mi, ecr_id) = match history.first() {
        None => (tb_mi, usize::from(MCS_ECR_ID[usize::from(mcs)])),
        Some(first) => {
            let code_bits = f64::from(bits) / MCS_ECR[usize::from(mcs)];
            let total: f64 = history.iter().map(|h| f64::from(h.code_bits)).sum::<f64>() + code_bits;
            let mi_sum: f64 =
                history.iter().map(|h| h.mi * f64::from(h.code_bits)).sum::<f64>() + tb_mi * code_bits;
            let effective_rate = f64::from(first.info_bits) / total;
            (mi_sum / total, nearest_ecr_below(mcs, effective_rate))
        }
    };
    let (c_plus, k_plus, c_minus, k_minus) = segment(bits);
    let tbler = if c_plus + c_minus == 1 {
        code_block_error(mi, ecr_id, k_plus)
    } else {
        let ok_plus = (1.0 - code_block_error(mi, ecr_id, k_plus)).powi(c_plus as i32);
        let ok_minus = (1.0 - code_block_error(mi, ecr_id, k_minus)).powi(c_minus as i32);
        1.0 - ok_plus * ok_minus
    };
    Ok(TbStats { tbler, mi: tb_mi })
}

/// The curve of `mcs`'s modulation whose code rate is the largest not above `rate` (its
/// lowest when all are above).
fn nearest_ecr_below(mcs: u8, rate: f64) -> usize {
    let range = if mcs <= QPSK_MAX_MCS {
        QPSK_ECRS
    } else if mcs <= QAM16_MAX_MCS {
        QAM16_ECRS
    } else {
        QAM64_ECRS
    };
    let lowest = *range.start();
    range.rev().find(|&i| BLER_CURVES_ECR[i] <= rate).unwrap_or(lowest)
}

/// Error rate of the PCFICH and PDCCH over `sinr` (linear, per block): QPSK mutual information
/// averaged over the blocks, the SINR of the nearest point of the curve with that information,
/// and R4-081920's error rate at the first point of its curve not below it (none beyond it).
pub fn pcfich_pdcch_error(sinr: &[f64]) -> f64 {
    if sinr.is_empty() {
        return 1.0;
    }
    let mi = sinr.iter().map(|&s| mi_at(s, (&MI_QPSK, &MI_QPSK_AXIS))).sum::<f64>() / sinr.len() as f64;
    let last = MI_QPSK.len() - 1;
    let effective = if mi > MI_QPSK[last] {
        MI_QPSK_AXIS[last]
    } else {
        let j = MI_QPSK.iter().position(|&m| m >= mi).unwrap_or(last);
        if j > 0 && MI_QPSK[j] - mi >= mi - MI_QPSK[j - 1] {
            MI_QPSK_AXIS[j - 1]
        } else {
            MI_QPSK_AXIS[j]
        }
    };
    let db = 10.0 * effective.log10();
    if db > PDCCH_PCFICH_X_DB[PDCCH_PCFICH_X_DB.len() - 1] {
        return 0.0;
    }
    let i = PDCCH_PCFICH_X_DB.iter().position(|&x| x >= db).unwrap_or(PDCCH_PCFICH_X_DB.len() - 1);
    PDCCH_PCFICH_BLER[i]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ns-3.37's `LteMiErrorModel` on the cases of docs/ns3-comparison/lte_mi_error.cc (every
    /// second SINR of each transition, flat SINR over the blocks): the error rate within 1e-9
    /// (absolute) or 1e-6 (relative), the mutual information within 1e-12.
    #[test]
    fn transport_blocks_fail_as_in_ns3() {
        let mut cases = 0;
        for line in include_str!("testdata/ns3_mi_error.txt").lines() {
            let f: Vec<&str> = line.split_whitespace().collect();
            let num = |i: usize| f[i].parse::<f64>().unwrap();
            match f[0] {
                "tb" => {
                    let (mcs, size, n) = (num(1) as u8, num(2) as u16, num(3) as usize);
                    let sinr = vec![10f64.powf(num(4) / 10.0); 25];
                    let rbs: Vec<usize> = (0..n).collect();
                    let s = tb_error(&sinr, &rbs, size, mcs, &[]).unwrap();
                    let (tbler, mi) = (num(5), num(6));
                    assert!((s.tbler - tbler).abs() <= 1e-9 + 1e-6 * tbler, "{line}: {}", s.tbler);
                    assert!((s.mi - mi).abs() <= 1e-12, "{line}: mi {}", s.mi);
                }
                _ => {
                    let sinr = vec![10f64.powf(num(1) / 10.0); 25];
                    assert_eq!(pcfich_pdcch_error(&sinr), num(2), "{line}");
                }
            }
            cases += 1;
        }
        assert!(cases > 100, "{cases} cases");
    }

    /// TS 36.212 5.1.2: one block up to 6144 bits, then blocks of 6120 bits of data plus a CRC,
    /// the sizes K+ and K− of Table 5.1.3-3 adding up to the bits with their CRCs.
    #[test]
    fn segmentation_follows_ts_36_212() {
        assert_eq!(segment(40), (1, 40, 0, 0));
        assert_eq!(segment(100), (1, 104, 0, 0));
        assert_eq!(segment(6144), (1, 6144, 0, 0));
        for bits in [6145, 10_000, 18_336, 75_376] {
            let (cp, kp, cm, km) = segment(bits);
            let c = bits.div_ceil(6120);
            assert_eq!(cp + cm, c, "{bits}");
            assert!(cp * kp + cm * km >= bits + 24 * c, "{bits}");
            assert!(cm == 0 || cp * kp + cm * km - (bits + 24 * c) < kp - km, "{bits}");
        }
    }

    /// HARQ: a second transmission at the same SINR helps (more coded bits, a lower rate), and
    /// the curve chosen stays in the modulation's own set.
    #[test]
    fn retransmissions_combine() {
        let sinr = vec![10f64.powf(0.15); 6];
        let rbs: Vec<usize> = (0..6).collect();
        let first = tb_error(&sinr, &rbs, 117, 9, &[]).unwrap();
        let history = [HarqTransmission::of(&first, 117, 9)];
        let second = tb_error(&sinr, &rbs, 117, 9, &history).unwrap();
        assert!(second.tbler < first.tbler * 0.5, "{} then {}", first.tbler, second.tbler);
        for mcs in [0, 9, 10, 16, 17, 28] {
            for rate in [0.0, 0.05, 0.3, 0.6, 1.0] {
                let id = nearest_ecr_below(mcs, rate);
                let range = if mcs <= 9 {
                    QPSK_ECRS
                } else if mcs <= 16 {
                    QAM16_ECRS
                } else {
                    QAM64_ECRS
                };
                assert!(range.contains(&id), "MCS {mcs} rate {rate}: {id}");
            }
        }
        assert_eq!(tb_error(&sinr, &rbs, 117, 29, &[]).unwrap_err(), MiErrorModelError::Mcs(29));
        assert_eq!(tb_error(&sinr, &[7], 117, 9, &[]).unwrap_err(), MiErrorModelError::ResourceBlocks);
    }
}
