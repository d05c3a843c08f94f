//! Error-rate models: the probability that a chunk of `nbits` bits sent in a mode is received
//! without error at a given SNR (linear, signal over noise plus interference in the channel
//! width).
//!
//! Three families, written from the published formulas:
//! - **DSSS / HR-DSSS** ([`dsss_success_rate`]): DBPSK (1 Mb/s) with BER = ½·e^(−Eb/N0);
//!   Gray-coded DQPSK (2 Mb/s) with the exact differential-detection BER
//!   Q₁(a, b) − ½·I₀(ab)·e^(−(a²+b²)/2), a, b = √(2γ_b(1 ∓ 1/√2)) (Proakis, *Digital
//!   Communications*, §5.2), evaluated by its integral form; CCK 5.5 and 11 Mb/s from the DQPSK
//!   phase bits plus a union bound over the actual CCK codeword distances ([`cck_ber`], our
//!   approximation, not ns-3's fitted curve). Eb/N0 is the SNR times the 22 MHz noise bandwidth
//!   over the bit rate.
//! - **NIST** ([`nist_success_rate`], `ns3::NistErrorRateModel`; G. Pei and T. Henderson,
//!   "Validation of OFDM error rate model in ns-3", 2010): uncoded BER of BPSK ½·erfc(√γ), QPSK
//!   ½·erfc(√(γ/2)) and square M-QAM (2/log₂M)(1 − 1/√M)·erfc(√(3γ/(2(M − 1)))), then the Chernoff
//!   union bound of hard-decision Viterbi decoding, P_b ≤ 1/(2k) · Σ_d B_d·D^d with
//!   D = √(4p(1 − p)), over the first ten terms of the information-weight spectrum B_d of the
//!   802.11 K = 7 code (rate 1/2) and its punctured rates 2/3, 3/4, 5/6 (k = 1, 2, 3, 5), and
//!   success = (1 − P_b)^nbits.
//! - **YANS** ([`yans_success_rate`], `ns3::YansErrorRateModel`; M. Lacage and T. Henderson,
//!   "Yet another network simulator", 2006): uncoded BER from Eb/N0 = SNR · width / coded rate
//!   (BPSK ½·erfc(√(Eb/N0)); M-QAM from its symbol error probability), the exact pairwise error
//!   probability P_d of hard-decision decoding at the free distance (and the next one for QAM)
//!   weighted by the number of paths A_d, and success = (1 − P_u)^nbits.
//!
//! - **Table-based** ([`table_success_rate`], `ns3::TableBasedErrorRateModel`, ns-3's default
//!   and ours): the packet error rate read off the link-level AWGN curves of
//!   [`super::error_rate_tables`] for the mode's MCS (legacy OFDM rates mapped by modulation and
//!   code rate: 6 Mb/s is MCS 0, 12 MCS 1, ... 54 MCS 6), at the SNR in dB rounded to 0.01 dB
//!   and interpolated linearly between points; the 32-byte curve for chunks under
//!   `SizeThreshold` (400) bytes, the 1458-byte one above; rescaled to the chunk's size as
//!   PER = 1 − (1 − PER_ref)^(size / size_ref), and a PER under 1e-5 counts as 0. Modes without
//!   a curve (9 Mb/s, HE MCS 10 and 11) go to the YANS model, as ns-3's fallback does.
//!
//! Every OFDM model hands DSSS and CCK modes to the DSSS functions, as ns-3 does. LDPC is not
//! modelled: ns-3 uses it only when a device enables it, and every frame here is BCC-coded.
//!
//! All functions return a probability in [0, 1] for every SNR (negative or NaN SNR counts as 0),
//! non-decreasing in SNR and non-increasing in `nbits`.
//!
//! ```
//! use iodsim_models::wifi::{nist_success_rate, TxParams, WifiMode};
//!
//! let tx = TxParams::new(WifiMode::OFDM_6MBPS);
//! let low = nist_success_rate(&tx, 1.0, 8000);   // 0 dB: a 1000-byte frame is lost
//! let high = nist_success_rate(&tx, 10.0, 8000); // 10 dB: received
//! assert!(low < 0.01 && high > 0.999);
//! ```

use super::error_rate_tables as tables;
use super::mode::{CodeRate, ModulationClass, WifiMode};
use iodsim_core::attribute::Unit;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_interface, register_type, AttrKind, Object, ObjectType};
use std::f64::consts::{FRAC_1_SQRT_2, PI, SQRT_2};
use std::sync::OnceLock;

/// The parameters of a transmission that error-rate models look at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TxParams {
    /// The mode.
    pub mode: WifiMode,
    /// The channel width (MHz): the signal spread of the YANS model and the data rate.
    pub width_mhz: u16,
    /// The guard interval (ns).
    pub gi_ns: u16,
    /// The number of spatial streams (ignored for HT, whose MCS implies it).
    pub nss: u8,
}

impl TxParams {
    /// `mode` on its nominal channel (22 MHz for DSSS/CCK, the named width for OFDM, else
    /// 20 MHz), 800 ns guard interval, one stream.
    pub fn new(mode: WifiMode) -> TxParams {
        let width_mhz = match mode.modulation_class() {
            ModulationClass::Dsss | ModulationClass::HrDsss => 22,
            ModulationClass::Ofdm => mode.ofdm_width_mhz().unwrap_or(20),
            _ => 20,
        };
        TxParams { mode, width_mhz, gi_ns: 800, nss: 1 }
    }
}

pub use crate::special::{erfc, q_function};

fn sanitize(snr: f64) -> f64 {
    if snr.is_nan() || snr < 0.0 {
        0.0
    } else {
        snr
    }
}

/// (1 − p)^n with p clamped to [0, 1], accurate for tiny p.
fn success_of(p: f64, nbits: u64) -> f64 {
    let p = if p.is_nan() { 1.0 } else { p.clamp(0.0, 1.0) };
    if p >= 1.0 {
        return if nbits == 0 { 1.0 } else { 0.0 };
    }
    (nbits as f64 * (-p).ln_1p()).exp().clamp(0.0, 1.0)
}

/// Simpson's rule over [a, b] with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

// ---------------------------------------------------------------------------------------------
// DSSS and HR/DSSS (802.11b)

/// Noise bandwidth of the DSSS PHY (Hz).
const DSSS_BANDWIDTH_HZ: f64 = 22e6;
/// CCK symbol rate (symbols/s).
const CCK_SYMBOL_RATE: f64 = 1.375e6;

/// BER of DBPSK (1 Mb/s): ½·e^(−Eb/N0), Eb/N0 = SNR · 22 MHz / 1 Mb/s.
pub fn dbpsk_ber(snr: f64) -> f64 {
    0.5 * (-sanitize(snr) * DSSS_BANDWIDTH_HZ / 1e6).exp()
}

/// BER of Gray-coded DQPSK (2 Mb/s) with differential detection, Eb/N0 = SNR · 22 MHz / 2 Mb/s:
/// Q₁(a, b) − ½·I₀(ab)·e^(−(a²+b²)/2) with a² = 2γ_b(1 − 1/√2), b² = 2γ_b(1 + 1/√2), written as
/// one integral over θ ∈ [0, π] (the integral forms of Q₁ for a < b and of I₀).
pub fn dqpsk_ber(snr: f64) -> f64 {
    dqpsk_ber_at(sanitize(snr) * DSSS_BANDWIDTH_HZ / 2e6)
}

/// DQPSK BER at Eb/N0 = `gamma_b`.
fn dqpsk_ber_at(gamma_b: f64) -> f64 {
    if gamma_b > 2000.0 {
        return 0.0; // below e^(−1100)
    }
    let a2 = 2.0 * gamma_b * (1.0 - FRAC_1_SQRT_2);
    let b2 = 2.0 * gamma_b * (1.0 + FRAC_1_SQRT_2);
    let ab = (a2 * b2).sqrt();
    let r = SQRT_2 - 1.0; // a / b, independent of γ_b
    let integrand = |theta: f64| {
        let c = theta.cos();
        let weight = (-(a2 + b2) / 2.0 + ab * c).exp();
        weight * ((1.0 - r * c) / (1.0 - 2.0 * r * c + r * r) - 0.5)
    };
    (simpson(integrand, 0.0, PI, 400) / PI).clamp(0.0, 0.5)
}

/// Squared Euclidean distances (in chip energies) from one CCK codeword to the other codewords
/// that differ in the codeword-selection phases (φ2, φ3, φ4), for 5.5 Mb/s (`bits` = 4: φ2 =
/// d·π + π/2, φ3 = 0, φ4 = d'·π) or 11 Mb/s (`bits` = 8: φ2, φ3, φ4 each QPSK), IEEE 802.11-2020
/// §16.3.6.6. The code is geometrically uniform (chip phases are sums of the φs), so the list is
/// the same from every codeword.
pub fn cck_distances(bits: u32) -> &'static [f64] {
    static D4: OnceLock<Vec<f64>> = OnceLock::new();
    static D8: OnceLock<Vec<f64>> = OnceLock::new();
    let chips = |p2: f64, p3: f64, p4: f64| -> [(f64, f64); 8] {
        let e = |a: f64, sign: f64| (sign * a.cos(), sign * a.sin());
        [
            e(p2 + p3 + p4, 1.0),
            e(p3 + p4, 1.0),
            e(p2 + p4, 1.0),
            e(p4, -1.0),
            e(p2 + p3, 1.0),
            e(p3, 1.0),
            e(p2, -1.0),
            e(0.0, 1.0),
        ]
    };
    let distances = |phases: Vec<(f64, f64, f64)>| -> Vec<f64> {
        let (r2, r3, r4) = phases[0];
        let reference = chips(r2, r3, r4);
        phases[1..]
            .iter()
            .map(|&(p2, p3, p4)| {
                let c = chips(p2, p3, p4);
                reference
                    .iter()
                    .zip(c.iter())
                    .map(|(a, b)| (a.0 - b.0).powi(2) + (a.1 - b.1).powi(2))
                    .sum::<f64>()
            })
            .collect()
    };
    let q = |k: u32| f64::from(k) * PI / 2.0;
    if bits == 4 {
        D4.get_or_init(|| {
            let p: Vec<_> = (0..4u32).map(|i| (q(2 * (i & 1)) + PI / 2.0, 0.0, q(2 * (i >> 1)))).collect();
            distances(p)
        })
    } else {
        D8.get_or_init(|| {
            let p: Vec<_> = (0..64u32).map(|i| (q(i & 3), q((i >> 2) & 3), q(i >> 4))).collect();
            distances(p)
        })
    }
}

/// BER of CCK at 5.5 Mb/s (`bits` = 4) or 11 Mb/s (`bits` = 8). Two of the bits ride on the
/// DQPSK phase φ1 of the whole 8-chip codeword (differential detection at
/// γ_b = Es/N0 / 2, Es/N0 = SNR · 22 MHz / 1.375 MBd); the others select the codeword, whose
/// error probability is the union bound Σ Q(√(d²·Ec/(2N0))) over [`cck_distances`]
/// (Ec/N0 = SNR · 22 MHz / 11 Mchip/s), capped at 1 − 1/M', with (M'/2)/(M' − 1) bit errors per
/// codeword error. An analytic approximation of ours, not ns-3's fitted curve.
pub fn cck_ber(snr: f64, bits: u32) -> f64 {
    let snr = sanitize(snr);
    let es_n0 = snr * DSSS_BANDWIDTH_HZ / CCK_SYMBOL_RATE;
    let ec_n0 = snr * DSSS_BANDWIDTH_HZ / 11e6;
    let phase = dqpsk_ber_at(es_n0 / 2.0);
    let m = f64::from(1u32 << (bits - 2));
    let union: f64 = cck_distances(bits).iter().map(|d2| q_function((d2 * ec_n0 / 2.0).sqrt())).sum();
    let codeword = union.min(1.0 - 1.0 / m) * (m / 2.0) / (m - 1.0);
    (2.0 * phase + f64::from(bits - 2) * codeword) / f64::from(bits)
}

/// Chunk success rate of a DSSS or HR/DSSS mode; `None` for other classes.
pub fn dsss_success_rate(mode: WifiMode, snr: f64, nbits: u64) -> Option<f64> {
    let ber = match (mode.modulation_class(), mode.constellation_size()) {
        (ModulationClass::Dsss, 2) => dbpsk_ber(snr),
        (ModulationClass::Dsss, _) => dqpsk_ber(snr),
        (ModulationClass::HrDsss, 16) => cck_ber(snr, 4),
        (ModulationClass::HrDsss, _) => cck_ber(snr, 8),
        _ => return None,
    };
    Some(success_of(ber, nbits))
}

// ---------------------------------------------------------------------------------------------
// NIST

/// Uncoded BER of BPSK at SNR `snr` (Es/N0 per subcarrier): ½·erfc(√snr).
pub fn bpsk_ber(snr: f64) -> f64 {
    0.5 * erfc(sanitize(snr).sqrt())
}

/// Uncoded BER of Gray-coded QPSK: ½·erfc(√(snr/2)).
pub fn qpsk_ber(snr: f64) -> f64 {
    0.5 * erfc((sanitize(snr) / 2.0).sqrt())
}

/// Uncoded BER of Gray-coded square `m`-QAM (m = 16, 64, 256, 1024; 4 gives QPSK, 2 BPSK):
/// (2/log₂m)(1 − 1/√m)·erfc(√(3·snr/(2(m − 1)))).
pub fn qam_ber(snr: f64, m: u16) -> f64 {
    match m {
        2 => bpsk_ber(snr),
        _ => {
            let m = f64::from(m);
            let k = m.log2();
            (2.0 / k) * (1.0 - 1.0 / m.sqrt()) * erfc((3.0 * sanitize(snr) / (2.0 * (m - 1.0))).sqrt())
        }
    }
}

/// First ten terms (d_free, B_d, …) of the information-weight spectra of the 802.11 convolutional
/// code (K = 7, generators 133/171 octal) and its punctured rates.
const SPECTRUM_1_2: (u32, [f64; 10]) = (10, [36.0, 0.0, 211.0, 0.0, 1404.0, 0.0, 11633.0, 0.0, 77433.0, 0.0]);
const SPECTRUM_1_2_TAIL: [f64; 7] = [502690.0, 0.0, 3322763.0, 0.0, 21292910.0, 0.0, 134365911.0];
const SPECTRUM_2_3: (u32, [f64; 10]) =
    (6, [3.0, 70.0, 285.0, 1276.0, 6160.0, 27128.0, 117019.0, 498860.0, 2103891.0, 8784123.0]);
const SPECTRUM_3_4: (u32, [f64; 10]) =
    (5, [42.0, 201.0, 1492.0, 10469.0, 62935.0, 379644.0, 2253373.0, 13073811.0, 75152755.0, 428005675.0]);
const SPECTRUM_5_6: (u32, [f64; 10]) = (
    4,
    [92.0, 528.0, 8694.0, 79453.0, 792114.0, 7375573.0, 67884974.0, 610875423.0, 5427275376.0, 47664215639.0],
);

/// The NIST bound on the decoded BER for a raw BER `p` and code rate `rate`.
pub fn nist_coded_ber(p: f64, rate: CodeRate) -> f64 {
    if p <= 0.0 {
        return 0.0;
    }
    let d_base = (4.0 * p * (1.0 - p)).sqrt();
    let (k, (dfree, terms)) = match rate {
        CodeRate::Uncoded => return p,
        CodeRate::R1_2 => (1.0, SPECTRUM_1_2),
        CodeRate::R2_3 => (2.0, SPECTRUM_2_3),
        CodeRate::R3_4 => (3.0, SPECTRUM_3_4),
        CodeRate::R5_6 => (5.0, SPECTRUM_5_6),
    };
    // Σ B_d·D^d with the powers built up by multiplication (this runs for every received chunk).
    let mut power = d_base.powi(dfree as i32);
    let mut sum = 0.0;
    let tail: &[f64] = if rate == CodeRate::R1_2 { &SPECTRUM_1_2_TAIL } else { &[] };
    for b in terms.iter().chain(tail) {
        sum += b * power;
        power *= d_base;
    }
    (sum / (2.0 * k)).min(1.0)
}

/// `ns3::NistErrorRateModel`: chunk success rate of `nbits` bits at linear SNR `snr`.
pub fn nist_success_rate(tx: &TxParams, snr: f64, nbits: u64) -> f64 {
    if let Some(s) = dsss_success_rate(tx.mode, snr, nbits) {
        return s;
    }
    let raw = qam_ber(snr, tx.mode.constellation_size());
    success_of(nist_coded_ber(raw, tx.mode.code_rate()), nbits)
}

// ---------------------------------------------------------------------------------------------
// YANS

fn binomial(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * f64::from(n - i) / f64::from(i + 1))
}

/// Probability that hard-decision Viterbi decoding prefers a path at Hamming distance `d` on a
/// binary symmetric channel with crossover `p` (ties broken by a fair coin).
pub fn pairwise_error(p: f64, d: u32) -> f64 {
    let p = p.clamp(0.0, 1.0);
    let term = |k: u32| binomial(d, k) * p.powi(k as i32) * (1.0 - p).powi((d - k) as i32);
    let mut sum: f64 = ((d / 2 + 1)..=d).map(term).sum();
    if d % 2 == 0 {
        sum += 0.5 * term(d / 2);
    }
    sum.min(1.0)
}

/// (d_free, A_dfree, A_dfree+1): number of paths at the two smallest distances.
fn yans_code(rate: CodeRate) -> (u32, f64, f64) {
    match rate {
        CodeRate::R1_2 | CodeRate::Uncoded => (10, 11.0, 0.0),
        CodeRate::R2_3 => (6, 1.0, 16.0),
        CodeRate::R3_4 => (5, 8.0, 31.0),
        CodeRate::R5_6 => (4, 14.0, 69.0),
    }
}

/// The raw BER of the YANS model for constellation `m` at Eb/N0 = `eb_n0`.
pub fn yans_raw_ber(eb_n0: f64, m: u16) -> f64 {
    let eb_n0 = sanitize(eb_n0);
    if m == 2 {
        return 0.5 * erfc(eb_n0.sqrt());
    }
    let m = f64::from(m);
    let k = m.log2();
    let z = (1.5 * k * eb_n0 / (m - 1.0)).sqrt();
    let per_rail = (1.0 - 1.0 / m.sqrt()) * erfc(z);
    let ser = 1.0 - (1.0 - per_rail) * (1.0 - per_rail);
    ser / k
}

/// `ns3::YansErrorRateModel`: chunk success rate of `nbits` bits at linear SNR `snr`.
pub fn yans_success_rate(tx: &TxParams, snr: f64, nbits: u64) -> f64 {
    if let Some(s) = dsss_success_rate(tx.mode, snr, nbits) {
        return s;
    }
    let Some(phy_rate) = tx.mode.phy_rate(tx.width_mhz, tx.gi_ns, tx.nss) else {
        return 0.0; // a combination that does not exist carries nothing
    };
    let eb_n0 = sanitize(snr) * f64::from(tx.width_mhz) * 1e6 / phy_rate as f64;
    let m = tx.mode.constellation_size();
    let ber = yans_raw_ber(eb_n0, m);
    if ber <= 0.0 {
        return 1.0;
    }
    let (dfree, a0, a1) = yans_code(tx.mode.code_rate());
    let mut pu = a0 * pairwise_error(ber, dfree);
    if m != 2 {
        pu += a1 * pairwise_error(ber, dfree + 1);
    }
    success_of(pu.min(1.0), nbits)
}

// ---------------------------------------------------------------------------------------------
// Table-based

/// The curve MCS of a mode (`None`: no curve; the fallback model answers).
fn table_mcs(mode: WifiMode) -> Option<usize> {
    let mcs = match mode.modulation_class() {
        ModulationClass::Ofdm | ModulationClass::ErpOfdm => {
            match (mode.constellation_size(), mode.code_rate()) {
                (2, CodeRate::R1_2) => 0,
                (4, CodeRate::R1_2) => 1,
                (4, CodeRate::R3_4) => 2,
                (16, CodeRate::R1_2) => 3,
                (16, CodeRate::R3_4) => 4,
                (64, CodeRate::R2_3) => 5,
                (64, CodeRate::R3_4) => 6,
                _ => return None, // BPSK 3/4 (9 Mb/s) has no curve
            }
        }
        // HT MCS 8..31 are MCS 0..7 on more streams.
        ModulationClass::Ht => usize::from(mode.mcs()? % 8),
        ModulationClass::Vht | ModulationClass::He => usize::from(mode.mcs()?),
        ModulationClass::Dsss | ModulationClass::HrDsss => return None,
    };
    (mcs < tables::BCC_32.len()).then_some(mcs)
}

/// The packet error rate of a curve at `snr_db` (rounded to 0.01 dB as ns-3 does): 1 below its
/// first point, 0 beyond its last, linear in (dB, PER) between.
fn curve_per(curve: &[tables::Point], snr_db: f64) -> f64 {
    let x = (snr_db * 100.0 + 0.5).floor() / 100.0;
    let (first, last) = (curve[0], curve[curve.len() - 1]);
    if x < first.0 {
        return 1.0;
    }
    if x > last.0 {
        return 0.0;
    }
    let i = curve.partition_point(|p| p.0 < x);
    let (x1, b) = curve[i];
    if x1 == x || i == 0 {
        return b;
    }
    let (x0, a) = curve[i - 1];
    a + (x - x0) * (b - a) / (x1 - x0)
}

/// `ns3::TableBasedErrorRateModel`: the success rate of a chunk of `nbits` bits from the
/// link-level curves; `size_threshold` picks the 32-byte or 1458-byte curve (bytes).
pub fn table_success_rate(tx: &TxParams, snr: f64, nbits: u64, size_threshold: u64) -> f64 {
    if let Some(s) = dsss_success_rate(tx.mode, snr, nbits) {
        return s;
    }
    let Some(mcs) = table_mcs(tx.mode) else {
        return yans_success_rate(tx, snr, nbits);
    };
    let snr = sanitize(snr);
    if snr <= 0.0 {
        return 0.0;
    }
    let size = (nbits / 8).max(1);
    let (curve, reference) =
        if size < size_threshold { (tables::BCC_32[mcs], 32) } else { (tables::BCC_1458[mcs], 1458) };
    let mut per = curve_per(curve, 10.0 * snr.log10());
    if size != reference {
        per = 1.0 - (1.0 - per).powf(size as f64 / reference as f64);
    }
    if per < 1e-5 {
        per = 0.0;
    }
    1.0 - per
}

/// The linear SNR at which `success(snr)` first reaches `target` (bisection over 1e-4..1e6 in
/// the log domain, to 1e-9 relative); IdealWifiManager's thresholds are
/// `snr_for_success(|s| model(tx, s, 1), 1.0 - ber)`. `None` if never reached by 1e6 (60 dB).
pub fn snr_for_success(success: impl Fn(f64) -> f64, target: f64) -> Option<f64> {
    let (mut lo, mut hi) = (1e-4f64.ln(), 1e6f64.ln());
    if success(hi.exp()) < target {
        return None;
    }
    if success(lo.exp()) >= target {
        return Some(lo.exp());
    }
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if success(mid.exp()) >= target {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi.exp())
}

// ---------------------------------------------------------------------------------------------
// Registered types

/// A model of frame reception errors (ns-3 `ns3::ErrorRateModel`).
pub trait ErrorRateModel: Object {
    /// Probability that `nbits` bits sent with `tx` arrive intact at linear SNR `snr`.
    fn chunk_success_rate(&self, tx: &TxParams, snr: f64, nbits: u64) -> f64;
}

fn describe_error_rate(t: TypeBuilder<dyn ErrorRateModel>) -> TypeBuilder<dyn ErrorRateModel> {
    t.help("Probability that a chunk of bits is received intact, from SNR, mode and length.").group("Wifi")
}
register_interface!(dyn ErrorRateModel, "ns3::ErrorRateModel", describe_error_rate);

/// `ns3::NistErrorRateModel` ([`nist_success_rate`]).
#[derive(Debug, Default)]
pub struct NistErrorRateModel;

impl Object for NistErrorRateModel {}

impl ErrorRateModel for NistErrorRateModel {
    fn chunk_success_rate(&self, tx: &TxParams, snr: f64, nbits: u64) -> f64 {
        nist_success_rate(tx, snr, nbits)
    }
}

impl ObjectType for NistErrorRateModel {
    const NAME: &'static str = "ns3::NistErrorRateModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The NIST OFDM error-rate model (Pei and Henderson, 2010); DSSS modes use the DSSS model.")
            .group("Wifi")
            .parent::<dyn ErrorRateModel>()
            .implements::<dyn ErrorRateModel>(|m| m, |m| m)
    }
}
register_type!(NistErrorRateModel);

/// `ns3::YansErrorRateModel` ([`yans_success_rate`]).
#[derive(Debug, Default)]
pub struct YansErrorRateModel;

impl Object for YansErrorRateModel {}

impl ErrorRateModel for YansErrorRateModel {
    fn chunk_success_rate(&self, tx: &TxParams, snr: f64, nbits: u64) -> f64 {
        yans_success_rate(tx, snr, nbits)
    }
}

impl ObjectType for YansErrorRateModel {
    const NAME: &'static str = "ns3::YansErrorRateModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The YANS OFDM error-rate model (Lacage and Henderson, 2006); DSSS modes use the DSSS model.")
            .group("Wifi")
            .parent::<dyn ErrorRateModel>()
            .implements::<dyn ErrorRateModel>(|m| m, |m| m)
    }
}
register_type!(YansErrorRateModel);

/// `ns3::TableBasedErrorRateModel` ([`table_success_rate`]); the fallback for modes without a
/// curve is the YANS model (ns-3's default `FallbackErrorRateModel`).
#[derive(Debug)]
pub struct TableBasedErrorRateModel {
    size_threshold: u64,
}

impl Default for TableBasedErrorRateModel {
    fn default() -> Self {
        TableBasedErrorRateModel { size_threshold: 400 }
    }
}

impl Object for TableBasedErrorRateModel {}

impl ErrorRateModel for TableBasedErrorRateModel {
    fn chunk_success_rate(&self, tx: &TxParams, snr: f64, nbits: u64) -> f64 {
        table_success_rate(tx, snr, nbits, self.size_threshold)
    }
}

impl ObjectType for TableBasedErrorRateModel {
    const NAME: &'static str = "ns3::TableBasedErrorRateModel";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Packet error rates from link-level AWGN simulations of 802.11 (ns-3's default); modes without a curve use the YANS model, DSSS modes the DSSS model.")
            .group("Wifi")
            .parent::<dyn ErrorRateModel>()
            .implements::<dyn ErrorRateModel>(|m| m, |m| m)
            .attr(
                "SizeThreshold",
                "Chunks smaller than this use the 32-byte curves, the others the 1458-byte ones.",
                AttrKind::uint(Unit::Byte),
                400u64,
                |m| m.size_threshold,
                |m, v| m.size_threshold = v,
            )
    }
}
register_type!(TableBasedErrorRateModel);

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn mode(s: &str) -> WifiMode {
        s.parse().unwrap()
    }

    fn db(x: f64) -> f64 {
        10f64.powf(x / 10.0)
    }

    #[test]
    fn erfc_matches_reference_values() {
        // Reference values (A&S tables / high-precision evaluation), relative tolerance 1e-12.
        let cases = [
            (0.0, 1.0),
            (0.1, 0.887_537_083_981_715_2),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_1),
            (1.5, 0.033_894_853_524_689_27),
            (1.999, 0.004_698_443_348_629_488),
            (2.0, 0.004_677_734_981_047_266),
            (3.0, 2.209_049_699_858_544e-5),
            (5.0, 1.537_459_794_428_035e-12),
            (10.0, 2.088_487_583_762_545e-45),
            (-1.0, 1.842_700_792_949_715),
        ];
        for (x, want) in cases {
            let got = erfc(x);
            assert!(((got - want) / want).abs() < 1e-12, "erfc({x}) = {got:e}, want {want:e}");
        }
        assert_eq!(erfc(30.0), 0.0);
    }

    #[test]
    fn uncoded_bpsk_is_half_erfc_sqrt_snr() {
        for snr in [0.0, 0.1, 1.0, 3.0, 9.0] {
            assert_eq!(bpsk_ber(snr), 0.5 * erfc(f64::sqrt(snr)));
        }
        // Known point: BER 7.86e-2 at 0 dB (Q(√2) = 0.0786496).
        assert!((bpsk_ber(1.0) - 0.078_649_603_525_143_2).abs() < 1e-12);
        assert!((qpsk_ber(2.0) - bpsk_ber(1.0)).abs() < 1e-15);
        assert!((qam_ber(2.0, 4) - qpsk_ber(2.0)).abs() < 1e-15);
    }

    #[test]
    fn dsss_bers_have_their_limits() {
        assert!((dbpsk_ber(0.0) - 0.5).abs() < 1e-12);
        assert!((dqpsk_ber(0.0) - 0.5).abs() < 1e-6);
        // DQPSK is about 2.3 dB worse than coherent QPSK at 1e-5 and approaches
        // e^(−(2−√2)γ_b) asymptotically: check it lies between QPSK and that envelope.
        for gamma_b in [2.0, 5.0, 10.0] {
            let snr = gamma_b * 2e6 / 22e6;
            let coherent = 0.5 * erfc(f64::sqrt(gamma_b));
            assert!(dqpsk_ber(snr) > coherent);
            assert!(dqpsk_ber(snr) < (-(2.0 - SQRT_2) * gamma_b).exp());
        }
        // CCK distances: 5.5 Mb/s codewords are 16 chip energies apart; 11 Mb/s has 63
        // neighbours, the nearest at 8 (a quarter turn of one phase on four chips).
        assert_eq!(cck_distances(4).len(), 3);
        assert!(cck_distances(4).iter().all(|d| (d - 16.0).abs() < 1e-9));
        assert_eq!(cck_distances(8).len(), 63);
        let min = cck_distances(8).iter().cloned().fold(f64::INFINITY, f64::min);
        assert!((min - 8.0).abs() < 1e-9, "{min}");
        assert!(cck_ber(0.0, 4) <= 0.5 && cck_ber(0.0, 8) <= 0.5);
        assert!(cck_ber(10.0, 8) > cck_ber(10.0, 4));
    }

    #[test]
    fn nist_ofdm_6mbps_1000_bytes_reaches_90_percent_at_3_85_db() {
        let tx = TxParams::new(WifiMode::OFDM_6MBPS);
        let snr = snr_for_success(|s| nist_success_rate(&tx, s, 8000), 0.9).unwrap();
        let snr_db = 10.0 * snr.log10();
        // 3.847 dB: the same formula evaluated independently (Python, 17-term B_d spectrum,
        // bisection); not read from an ns-3 run.
        assert!((snr_db - 3.847).abs() < 0.005, "{snr_db}");
    }

    #[test]
    fn thresholds_order_the_ofdm_modes() {
        // The SNR needed for 90 % success of 1000-byte frames rises with the rate, under both
        // models (NIST's and YANS's curves are different, the order is not).
        type Model = fn(&TxParams, f64, u64) -> f64;
        for (name, model) in [("nist", nist_success_rate as Model), ("yans", yans_success_rate as Model)] {
            let mut last = 0.0;
            for r in [6, 9, 12, 18, 24, 36, 48, 54] {
                let tx = TxParams::new(mode(&format!("OfdmRate{r}Mbps")));
                let snr = snr_for_success(|s| model(&tx, s, 8000), 0.9).unwrap();
                assert!(snr > last, "{name} {r} Mb/s: {snr} <= {last}");
                last = snr;
            }
        }
        let mut last = 0.0;
        for mcs in 0..12 {
            let tx = TxParams::new(WifiMode::he(mcs).unwrap());
            let snr = snr_for_success(|s| nist_success_rate(&tx, s, 8000), 0.9).unwrap();
            assert!(snr > last, "HeMcs{mcs}");
            last = snr;
        }
        let mut last = 0.0;
        for name in ["DsssRate1Mbps", "DsssRate2Mbps", "DsssRate5_5Mbps", "DsssRate11Mbps"] {
            let tx = TxParams::new(mode(name));
            let snr = snr_for_success(|s| nist_success_rate(&tx, s, 8000), 0.9).unwrap();
            assert!(snr > last, "{name}");
            last = snr;
        }
    }

    #[test]
    fn yans_and_nist_agree_roughly_at_high_snr() {
        for name in ["OfdmRate6Mbps", "OfdmRate24Mbps", "OfdmRate54Mbps", "HtMcs7", "VhtMcs8"] {
            let tx = TxParams::new(mode(name));
            assert!(nist_success_rate(&tx, db(35.0), 12000) > 0.999, "{name}");
            assert!(yans_success_rate(&tx, db(35.0), 12000) > 0.999, "{name}");
            assert!(nist_success_rate(&tx, db(-5.0), 12000) < 1e-3, "{name}");
            assert!(yans_success_rate(&tx, db(-5.0), 12000) < 1e-3, "{name}");
        }
    }

    #[test]
    fn pairwise_error_is_exact_on_small_cases() {
        // d = 3: P(≥2 of 3 flipped) = 3p²(1−p) + p³.
        let p: f64 = 0.1;
        assert!((pairwise_error(p, 3) - (3.0 * p * p * (1.0 - p) + p.powi(3))).abs() < 1e-15);
        // d = 2: ½·2p(1−p) + p².
        assert!((pairwise_error(p, 2) - (p * (1.0 - p) + p * p)).abs() < 1e-15);
        assert!((pairwise_error(0.5, 10) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn registered_models_answer_through_the_interface() {
        let mut sim = iodsim_core::Simulation::new();
        let tx = TxParams::new(mode("HtMcs3"));
        for name in ["ns3::NistErrorRateModel", "ns3::YansErrorRateModel", "ns3::TableBasedErrorRateModel"] {
            let id = sim.create_by_name(name, &[]).unwrap();
            let m = sim.get_as::<dyn ErrorRateModel>(id).unwrap();
            let want = if name.contains("Nist") {
                nist_success_rate(&tx, 20.0, 100)
            } else if name.contains("Yans") {
                yans_success_rate(&tx, 20.0, 100)
            } else {
                table_success_rate(&tx, 20.0, 100, 400)
            };
            assert_eq!(m.chunk_success_rate(&tx, 20.0, 100), want);
        }
    }

    #[test]
    fn every_curve_falls_from_one_to_zero_with_rising_snr() {
        for (name, curves) in [
            ("BCC 32", &tables::BCC_32[..]),
            ("BCC 1458", &tables::BCC_1458[..]),
            ("LDPC", &tables::LDPC_1458[..]),
        ] {
            for (mcs, c) in curves.iter().enumerate() {
                assert_eq!((c[0].1, c[c.len() - 1].1), (1.0, 0.0), "{name} MCS {mcs}");
                assert!(c.windows(2).all(|w| w[0].0 < w[1].0 && w[0].1 >= w[1].1), "{name} MCS {mcs}");
            }
        }
    }

    /// Points of the curves, interpolation between them, the size rescaling and the floor.
    #[test]
    fn table_rates_read_the_curves_as_ns3_does() {
        let per = |m: &str, snr_db: f64, bytes: u64| {
            1.0 - table_success_rate(&TxParams::new(mode(m)), db(snr_db), bytes * 8, 400)
        };
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        // BCC, 32 bytes, MCS 0 (OFDM 6 Mb/s): a point, then halfway between two.
        assert!(close(per("OfdmRate6Mbps", -1.0, 32), 0.3083));
        assert!(close(per("OfdmRate6Mbps", -0.75, 32), (0.3083 + 0.1254) / 2.0));
        // Beyond the ends.
        assert_eq!(per("OfdmRate6Mbps", -4.0, 32), 1.0);
        assert_eq!(per("OfdmRate6Mbps", 3.0, 32), 0.0);
        // 54 Mb/s is MCS 6 and HT MCS 14 is MCS 6 on two streams: the same curve.
        assert_eq!(per("OfdmRate54Mbps", 17.0, 1000), per("HtMcs6", 17.0, 1000));
        assert_eq!(per("HtMcs14", 17.0, 1000), per("HtMcs6", 17.0, 1000));
        // 1000 bytes read the 1458-byte curve, rescaled: 1 - (1 - p)^(1000/1458).
        let p1458 = per("OfdmRate54Mbps", 17.0, 1458);
        assert!(close(per("OfdmRate54Mbps", 17.0, 1000), 1.0 - (1.0 - p1458).powf(1000.0 / 1458.0)));
        // A PER under 1e-5 is none: 1 byte at 2.0 dB of MCS 0 is 1-(1-9e-5)^(1/32) = 2.8e-6.
        assert_eq!(per("OfdmRate6Mbps", 2.0, 1), 0.0);
        // 9 Mb/s and HE MCS 11 have no curve: the YANS model answers.
        let tx9 = TxParams::new(mode("OfdmRate9Mbps"));
        assert_eq!(table_success_rate(&tx9, 5.0, 8000, 400), yans_success_rate(&tx9, 5.0, 8000));
        let he11 = TxParams::new(mode("HeMcs11"));
        assert_eq!(table_success_rate(&he11, 900.0, 8000, 400), yans_success_rate(&he11, 900.0, 8000));
    }

    /// IdealWifiManager's thresholds with the table model (BER 1e-6 on one bit, i.e. the
    /// 1-byte PER under its 1e-5 floor): 0.005 dB below the 0.01 dB grid point where the
    /// 32-byte curve, rescaled to one byte, drops under 1e-5. Expected values worked out from
    /// ns-3's rules by hand (not read from ns-3): MCS 0 to 9.
    #[test]
    fn table_thresholds_at_ber_1e6_are_ns3s() {
        let expected = [1.465, 4.475, 6.985, 10.375, 13.465, 17.865, 19.125, 20.775, 24.525, 25.905];
        for (mcs, want) in expected.into_iter().enumerate() {
            let tx = TxParams::new(mode(&format!("VhtMcs{mcs}")));
            let snr = snr_for_success(|s| table_success_rate(&tx, s, 1, 400), 1.0 - 1e-6).unwrap();
            let got = 10.0 * snr.log10();
            assert!((got - want).abs() < 1e-6, "VhtMcs{mcs}: {got} dB, ns-3 {want} dB");
        }
    }

    fn any_mode() -> impl Strategy<Value = WifiMode> {
        let all: Vec<WifiMode> = WifiMode::all().collect();
        (0..all.len()).prop_map(move |i| all[i])
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn rates_are_probabilities_monotone_in_snr_and_length(
            m in any_mode(), snr_db in -20.0f64..40.0, step in 0.0f64..6.0, nbits in 0u64..20000, extra in 0u64..20000,
        ) {
            let tx = TxParams::new(m);
            for model in [nist_success_rate as fn(&TxParams, f64, u64) -> f64, yans_success_rate] {
                let s = model(&tx, db(snr_db), nbits);
                prop_assert!((0.0..=1.0).contains(&s), "{} {}", m, s);
                let better = model(&tx, db(snr_db + step), nbits);
                prop_assert!(better >= s - 1e-12, "{} snr {} -> {}: {} < {}", m, snr_db, snr_db + step, better, s);
                let longer = model(&tx, db(snr_db), nbits + extra);
                prop_assert!(longer <= s + 1e-12, "{} longer {} > {}", m, longer, s);
            }
        }

        #[test]
        fn bad_snr_is_a_loss_not_a_nan(m in any_mode(), nbits in 1u64..10000) {
            let tx = TxParams::new(m);
            for snr in [f64::NAN, -1.0, 0.0] {
                let s = nist_success_rate(&tx, snr, nbits);
                prop_assert!((0.0..=1.0).contains(&s));
                let s = yans_success_rate(&tx, snr, nbits);
                prop_assert!((0.0..=1.0).contains(&s));
            }
            prop_assert_eq!(nist_success_rate(&tx, f64::INFINITY, nbits), 1.0);
        }
    }
}
