//! How long things take on the air: the duration of a PPDU (preamble, PHY header, payload) for
//! every modulation class, and the MAC timing of a standard in a band (slot, SIFS, contention
//! windows), as IEEE 802.11-2020 defines them and ns-3 models them.
//!
//! PPDU durations, per modulation class (clauses 15–27 of IEEE 802.11-2020):
//! - DSSS / HR/DSSS: PLCP preamble 144 µs + header 48 µs (long), or 72 + 24 µs (short, only for
//!   HR/DSSS rates); the payload takes ⌈8·bytes / rate⌉ µs.
//! - OFDM (11a/p) and ERP-OFDM (11g): L-STF + L-LTF 16 µs and L-SIG 4 µs at 20 MHz (doubled at
//!   10 MHz, quadrupled at 5 MHz); payload of ⌈(16 + 8·bytes + 6) / N_DBPS⌉ symbols of 4 µs
//!   (8, 16 µs). ERP-OFDM in the 2.4 GHz band adds a 6 µs signal extension.
//! - HT mixed format: the legacy 20 µs, HT-SIG 8 µs, HT-STF 4 µs and one HT-LTF of 4 µs per
//!   stream (4 for three streams); symbols of 3.6 µs (400 ns GI) or 4 µs.
//! - VHT: the legacy 20 µs, VHT-SIG-A 8 µs, VHT-STF 4 µs, the VHT-LTFs (as HT) and VHT-SIG-B 4 µs.
//! - HE SU: the legacy 20 µs, RL-SIG 4 µs, HE-SIG-A 8 µs, HE-STF 4 µs and one HE-LTF per stream
//!   (rounded up to an even count past one) of 8 µs (the 2x LTF, 6.4 µs plus the 0.8 µs GI — our
//!   choice; the 4x LTF is 12.8 µs plus the GI); symbols of 12.8 µs plus the GI.
//!
//! The payload bits of OFDM-family PPDUs are the 16 SERVICE bits, the PSDU and 6 tail bits per
//! BCC encoder ([`bcc_encoders`]: one for non-HT and HE; for HT one per 320 Mb/s (350 with the
//! short GI) or part, for VHT one per 540 Mb/s (600) with the standard's exceptions, as ns-3),
//! over the (possibly fractional) data bits per symbol rate × symbol, as ns-3. HT, VHT and HE
//! PPDUs in the 2.4 GHz band carry the 6 µs signal extension too.
//!
//! ```
//! use iodsim_core::Time;
//! use iodsim_models::wifi::{ppdu_duration, TxVector, WifiMode, WifiPhyBand};
//!
//! // 1000 bytes at DSSS 1 Mb/s, long preamble: 192 µs + 8000 µs.
//! let dsss = TxVector::new(WifiMode::DSSS_1MBPS, 22);
//! assert_eq!(ppdu_duration(1000, &dsss, WifiPhyBand::Band2_4GHz), Some(Time::from_micros(8192)));
//! // 1000 bytes at OFDM 6 Mb/s: 20 µs + 335 symbols of 4 µs.
//! let ofdm = TxVector::new(WifiMode::OFDM_6MBPS, 20);
//! assert_eq!(ppdu_duration(1000, &ofdm, WifiPhyBand::Band5GHz), Some(Time::from_micros(1360)));
//! ```

use super::mode::{ofdm_symbol_ns, ModulationClass, WifiMode};
use super::standard::{WifiPhyBand, WifiStandard};
use iodsim_core::Time;

/// The parameters of one transmission (ns-3 `WifiTxVector`): mode, width, guard interval,
/// streams, preamble and power level.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TxVector {
    /// The mode.
    pub mode: WifiMode,
    /// Channel width occupied (MHz; 22 for DSSS).
    pub width_mhz: u16,
    /// Guard interval (ns).
    pub gi_ns: u16,
    /// Spatial streams (HT: implied by the MCS).
    pub nss: u8,
    /// Short DSSS preamble (HR/DSSS rates only).
    pub short_preamble: bool,
    /// Transmit power level (0 = `TxPowerStart`).
    pub power_level: u8,
}

impl TxVector {
    /// `mode` on `width_mhz`, 800 ns GI, one stream (HT: its own), long preamble, level 0.
    /// DSSS modes always occupy 22 MHz; non-HT OFDM at most 20 MHz (wider channels carry it
    /// duplicated; the occupied width is the channel's).
    pub fn new(mode: WifiMode, width_mhz: u16) -> TxVector {
        let width_mhz = match mode.modulation_class() {
            ModulationClass::Dsss | ModulationClass::HrDsss => 22,
            _ => width_mhz,
        };
        TxVector {
            mode,
            width_mhz,
            gi_ns: 800,
            nss: mode.ht_streams().unwrap_or(1),
            short_preamble: false,
            power_level: 0,
        }
    }

    /// The width the mode's rate is computed at: non-HT OFDM rates are 20 MHz rates on wider
    /// channels; HT stops at 40 MHz.
    pub fn rate_width_mhz(&self) -> u16 {
        match self.mode.modulation_class() {
            ModulationClass::Dsss | ModulationClass::HrDsss => 20,
            ModulationClass::Ofdm | ModulationClass::ErpOfdm => self.width_mhz.min(20),
            ModulationClass::Ht => self.width_mhz.min(40),
            _ => self.width_mhz.min(160),
        }
    }

    /// The data rate (bit/s), if the combination exists.
    pub fn data_rate(&self) -> Option<u64> {
        self.mode.data_rate(self.rate_width_mhz(), self.gi_ns, self.nss)
    }
}

/// Duration of the preamble and PHY headers (up to the first payload symbol).
pub fn preamble_and_header(tx: &TxVector) -> Time {
    let us = Time::from_micros;
    // The legacy preamble and L-SIG: 5 OFDM symbols (16 + 4 µs at 20 MHz), at the channel's
    // numerology.
    let legacy = |w: u16| Time::from_nanos(5 * ofdm_symbol_ns(w).unwrap_or(4_000) as i64);
    let ltfs = |nss: u8| {
        i64::from(match nss {
            1 => 1,
            2 => 2,
            3 | 4 => 4,
            5 | 6 => 6,
            _ => 8,
        })
    };
    match tx.mode.modulation_class() {
        ModulationClass::Dsss => us(192),
        ModulationClass::HrDsss => us(if tx.short_preamble { 96 } else { 192 }),
        ModulationClass::Ofdm => legacy(tx.rate_width_mhz()),
        ModulationClass::ErpOfdm => us(20),
        ModulationClass::Ht => us(20 + 8 + 4) + us(4) * ltfs(tx.nss),
        ModulationClass::Vht => us(20 + 8 + 4 + 4) + us(4) * ltfs(tx.nss),
        ModulationClass::He => {
            let n = if tx.nss == 1 { 1 } else { ltfs(tx.nss) };
            us(20 + 4 + 8 + 4) + us(8) * n
        }
    }
}

/// The mode the PHY header (PLCP header, L-SIG and the SIG fields) is sent with: what a receiver
/// must decode before the payload, and what its error model is asked about for the header.
pub fn header_mode(tx: &TxVector) -> WifiMode {
    match tx.mode.modulation_class() {
        ModulationClass::Dsss | ModulationClass::HrDsss => {
            if tx.short_preamble {
                WifiMode::dsss(1)
            } else {
                WifiMode::DSSS_1MBPS
            }
        }
        ModulationClass::ErpOfdm => WifiMode::erp_ofdm(0),
        ModulationClass::Ofdm => match tx.rate_width_mhz() {
            w @ (10 | 5) => WifiMode::ofdm(0, w as u8),
            _ => WifiMode::OFDM_6MBPS,
        },
        // L-SIG and the HT/VHT/HE SIG fields are BPSK 1/2 (6 Mb/s at 20 MHz).
        _ => WifiMode::OFDM_6MBPS,
    }
}

/// Duration of the payload of `bytes` bytes, or `None` if the mode does not exist for the vector.
pub fn payload_duration(bytes: usize, tx: &TxVector, band: WifiPhyBand) -> Option<Time> {
    let rate = tx.data_rate()?;
    let bits = 8 * bytes as u64;
    match tx.mode.modulation_class() {
        ModulationClass::Dsss | ModulationClass::HrDsss => {
            let us = (bits * 1_000_000).div_ceil(rate);
            Some(Time::from_micros(us as i64))
        }
        class => {
            let symbol_ns: u64 = match class {
                ModulationClass::Ofdm => ofdm_symbol_ns(tx.rate_width_mhz())?,
                ModulationClass::ErpOfdm => 4_000,
                ModulationClass::He => 12_800 + u64::from(tx.gi_ns),
                _ => 3_200 + u64::from(tx.gi_ns),
            };
            // Data bits per symbol (fractional for some HE modes, as in ns-3).
            let ndbps = rate as f64 * symbol_ns as f64 / 1e9;
            let symbols = ((16 + bits + 6 * bcc_encoders(tx, rate)) as f64 / ndbps).ceil() as u64;
            let extension = match (class, band) {
                (ModulationClass::Ofdm, _) => 0,
                (_, WifiPhyBand::Band2_4GHz) => 6_000,
                _ => 0,
            };
            Some(Time::from_nanos((symbols * symbol_ns + extension) as i64))
        }
    }
}

/// The BCC encoders of a payload at `rate` bit/s (IEEE 802.11-2016 tables 19-27 to 19-41 and
/// 21-30 to 21-61, as ns-3's `GetNumberBccEncoders`): one for non-HT and HE (whose high rates
/// use LDPC); HT one per 320 Mb/s (350 with the short GI) or part; VHT one per 540 Mb/s (600)
/// or part, except where the tables say otherwise.
pub fn bcc_encoders(tx: &TxVector, rate: u64) -> u64 {
    let per_encoder = |long_gi: f64, short_gi: f64| {
        let max = if tx.gi_ns == 800 { long_gi } else { short_gi };
        (rate as f64 / max).ceil().max(1.0) as u64
    };
    match tx.mode.modulation_class() {
        ModulationClass::Ht => per_encoder(320e6, 350e6),
        ModulationClass::Vht => {
            // (width, streams, MCS) -> encoders, where the rule gives one fewer.
            const EXCEPTIONS: [((u16, u8, u8), u64); 13] = [
                ((80, 7, 2), 3),
                ((80, 7, 7), 6),
                ((80, 7, 8), 6),
                ((80, 8, 7), 6),
                ((160, 4, 7), 6),
                ((160, 5, 8), 8),
                ((160, 6, 7), 8),
                ((160, 7, 3), 4),
                ((160, 7, 4), 6),
                ((160, 7, 5), 7),
                ((160, 7, 7), 9),
                ((160, 7, 8), 12),
                ((160, 7, 9), 12),
            ];
            let key = (tx.rate_width_mhz(), tx.nss, tx.mode.mcs().unwrap_or(0));
            EXCEPTIONS.iter().find(|(k, _)| *k == key).map_or_else(|| per_encoder(540e6, 600e6), |(_, n)| *n)
        }
        _ => 1,
    }
}

/// Duration of a whole PPDU carrying `bytes` bytes (ns-3 `WifiPhy::CalculateTxDuration`).
pub fn ppdu_duration(bytes: usize, tx: &TxVector, band: WifiPhyBand) -> Option<Time> {
    Some(preamble_and_header(tx) + payload_duration(bytes, tx, band)?)
}

/// The MAC timing of a standard in a band (ns-3 `WifiMac::ConfigureStandard` and the PHY's
/// SIFS/slot), for the non-QoS DCF and the EDCA best-effort category.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MacTiming {
    /// Slot time.
    pub slot: Time,
    /// Short interframe space.
    pub sifs: Time,
    /// Minimum contention window (slots).
    pub cw_min: u32,
    /// Maximum contention window (slots).
    pub cw_max: u32,
}

impl MacTiming {
    /// The timing of `standard` in `band`: 802.11b 20 µs slots, 10 µs SIFS, CW 31–1023; the
    /// other 2.4 GHz standards 20 µs slots (long slot, as ns-3 configures 11g and 11n), 10 µs
    /// SIFS, CW 15–1023; 5 and 6 GHz 9 µs slots, 16 µs SIFS, CW 15–1023; 802.11p (10 MHz) 13 µs
    /// slots, 32 µs SIFS.
    pub fn of(standard: WifiStandard, band: WifiPhyBand) -> MacTiming {
        let us = Time::from_micros;
        match (standard, band) {
            (WifiStandard::B, _) => MacTiming { slot: us(20), sifs: us(10), cw_min: 31, cw_max: 1023 },
            (WifiStandard::P, _) => MacTiming { slot: us(13), sifs: us(32), cw_min: 15, cw_max: 1023 },
            (_, WifiPhyBand::Band2_4GHz) => {
                MacTiming { slot: us(20), sifs: us(10), cw_min: 15, cw_max: 1023 }
            }
            _ => MacTiming { slot: us(9), sifs: us(16), cw_min: 15, cw_max: 1023 },
        }
    }

    /// AIFS for `aifsn` slots: SIFS + aifsn × slot (DIFS is AIFSN 2; EDCA best effort 3).
    pub fn aifs(&self, aifsn: u32) -> Time {
        self.sifs + self.slot * i64::from(aifsn)
    }

    /// PIFS: SIFS + one slot (beacons are sent with this priority).
    pub fn pifs(&self) -> Time {
        self.aifs(1)
    }
}

/// The rate of a control response (ACK, CTS) to a frame sent with `solicit` (IEEE 802.11-2020
/// 10.6.6.5, ns-3 `GetControlAnswerMode`): the highest rate of the BSS basic rate set
/// ([`WifiMode::is_bss_basic`], the rates access points advertise) of the same family not above
/// the soliciting frame's rate: 1 and 2 Mb/s for DSSS/HR-DSSS frames; 6, 12 and 24 Mb/s OFDM
/// (ERP-OFDM at 2.4 GHz; 3, 6, 12 at 10 MHz; 1.5, 3, 6 at 5 MHz) for the others.
pub fn control_answer_mode(solicit: &TxVector, band: WifiPhyBand) -> WifiMode {
    // The family's modes by rate index.
    let (count, family): (u8, fn(u8) -> WifiMode) = match solicit.mode.modulation_class() {
        ModulationClass::Dsss | ModulationClass::HrDsss => (2, WifiMode::dsss),
        ModulationClass::Ofdm if solicit.mode.ofdm_width_mhz() == Some(10) => (8, |i| WifiMode::ofdm(i, 10)),
        ModulationClass::Ofdm if solicit.mode.ofdm_width_mhz() == Some(5) => (8, |i| WifiMode::ofdm(i, 5)),
        _ if band == WifiPhyBand::Band2_4GHz => (8, WifiMode::erp_ofdm),
        _ => (8, |i| WifiMode::ofdm(i, 20)),
    };
    let basic = || (0..count).map(family).filter(|m| m.is_bss_basic());
    let rate = solicit.data_rate().unwrap_or(0);
    basic().rev().find(|m| m.nominal_data_rate() <= rate).or_else(|| basic().next()).unwrap_or(family(0))
}

/// The vector of the control response to `solicit`: [`control_answer_mode`] on its width.
pub fn answer_vector(solicit: &TxVector, band: WifiPhyBand) -> TxVector {
    TxVector::new(control_answer_mode(solicit, band), solicit.width_mhz)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(s: &str) -> WifiMode {
        s.parse().unwrap()
    }
    fn us(x: i64) -> Time {
        Time::from_micros(x)
    }

    #[test]
    fn dsss_and_ofdm_durations_match_the_standard() {
        let b = WifiPhyBand::Band2_4GHz;
        // 14-byte ACK at 1 Mb/s: 192 + 112 µs; at 11 Mb/s long preamble: 192 + ceil(112/11)=11.
        assert_eq!(ppdu_duration(14, &TxVector::new(WifiMode::DSSS_1MBPS, 22), b), Some(us(304)));
        assert_eq!(ppdu_duration(14, &TxVector::new(m("DsssRate11Mbps"), 22), b), Some(us(203)));
        let mut short = TxVector::new(m("DsssRate11Mbps"), 22);
        short.short_preamble = true;
        assert_eq!(ppdu_duration(14, &short, b), Some(us(107)));
        // 802.11a ACK at 6 Mb/s: 20 + ceil((16+112+6)/24)=6 symbols → 44 µs.
        assert_eq!(
            ppdu_duration(14, &TxVector::new(WifiMode::OFDM_6MBPS, 20), WifiPhyBand::Band5GHz),
            Some(us(44))
        );
        // 1500 bytes at 54 Mb/s: ceil((16+12000+6)/216)=56 symbols → 20 + 224 µs.
        assert_eq!(
            ppdu_duration(1500, &TxVector::new(m("OfdmRate54Mbps"), 20), WifiPhyBand::Band5GHz),
            Some(us(244))
        );
        // ERP-OFDM adds the 6 µs signal extension.
        assert_eq!(ppdu_duration(14, &TxVector::new(m("ErpOfdmRate6Mbps"), 20), b), Some(us(50)));
        // 10 MHz 802.11p at 3 Mb/s: 40 µs + 6 symbols of 8 µs for an ACK.
        assert_eq!(
            ppdu_duration(14, &TxVector::new(m("OfdmRate3MbpsBW10MHz"), 10), WifiPhyBand::Band5GHz),
            Some(us(88))
        );
    }

    /// Whatever the mode's nominal width, an OFDM PPDU on a 5, 10 or 20 MHz TXVECTOR has the
    /// symbols of that width, each carrying the vector's rate times the symbol (the rate, the
    /// payload and the preamble read one table).
    #[test]
    fn ofdm_numerology_follows_the_tx_vector_width() {
        // By hand, a 14-byte ACK (134 bits, 24 data bits per BPSK 1/2 symbol: 6 symbols):
        // 6 Mb/s on a 10 MHz vector is 3 Mb/s, 40 µs of preamble and 6 symbols of 8 µs; at
        // 5 MHz 80 µs and 6 of 16 µs.
        let ack =
            |name: &str, width| ppdu_duration(14, &TxVector::new(m(name), width), WifiPhyBand::Band5GHz);
        assert_eq!(ack("OfdmRate6Mbps", 10), Some(us(40 + 48)));
        assert_eq!(ack("OfdmRate1_5MbpsBW5MHz", 5), Some(us(80 + 96)));
        assert_eq!(ack("OfdmRate3MbpsBW10MHz", 20), Some(us(20 + 24)));
        for name in [
            "OfdmRate6Mbps",
            "OfdmRate54Mbps",
            "OfdmRate3MbpsBW10MHz",
            "OfdmRate27MbpsBW10MHz",
            "OfdmRate1_5MbpsBW5MHz",
        ] {
            for width in [5u16, 10, 20] {
                let tx = TxVector::new(m(name), width);
                let symbol = ofdm_symbol_ns(width).unwrap() as i64;
                let rate = tx.data_rate().unwrap();
                let bits_per_symbol = rate * symbol as u64 / 1_000_000_000;
                for bytes in [14usize, 100, 1500] {
                    let d = payload_duration(bytes, &tx, WifiPhyBand::Band5GHz).unwrap().as_nanos();
                    let symbols = (16 + 8 * bytes as u64 + 6).div_ceil(bits_per_symbol) as i64;
                    assert_eq!(d, symbols * symbol, "{name} on {width} MHz, {bytes} B");
                }
                assert_eq!(preamble_and_header(&tx).as_nanos(), 5 * symbol, "{name} on {width} MHz");
                // The header: BPSK 1/2, 24 bits per symbol of the same width.
                let header_rate = header_mode(&tx).data_rate(width, 800, 1);
                assert_eq!(header_rate, Some(24 * 1_000_000_000 / symbol as u64), "{name} on {width} MHz");
            }
        }
    }

    #[test]
    fn bcc_encoders_follow_the_standard_tables() {
        let v = |mode: &str, width, gi, nss| {
            let mut tx = TxVector::new(m(mode), width);
            (tx.gi_ns, tx.nss) = (gi, nss);
            bcc_encoders(&tx, tx.data_rate().unwrap())
        };
        // HtMcs31 at 40 MHz: 540 Mb/s, two encoders (one per 320 Mb/s); 600 Mb/s with the short GI.
        assert_eq!(v("HtMcs31", 40, 800, 4), 2);
        assert_eq!(v("HtMcs31", 40, 400, 4), 2);
        assert_eq!(v("HtMcs7", 20, 800, 1), 1);
        // VHT: 80 MHz, 7 streams, MCS 7 is 6 encoders (the rule gives 4).
        assert_eq!(v("VhtMcs7", 80, 800, 7), 6);
        // VhtMcs9 at 160 MHz, two streams: 1560 Mb/s, three (one per 540 Mb/s).
        assert_eq!(v("VhtMcs9", 160, 800, 2), 3);
        // HE: one encoder, whatever the rate (HeMcs11 at 80 MHz is 600.5 Mb/s).
        assert_eq!(v("HeMcs11", 80, 800, 1), 1);
        assert_eq!(v("OfdmRate54Mbps", 20, 800, 1), 1);
        // 1617 bytes at HtMcs31, 40 MHz (2160 bits per 4 µs symbol): 16 + 12936 + 2·6 bits need
        // 7 symbols (one encoder's tail would fit in 6).
        let ht = TxVector { nss: 4, ..TxVector::new(m("HtMcs31"), 40) };
        assert_eq!(payload_duration(1617, &ht, WifiPhyBand::Band5GHz), Some(us(28)));
    }

    #[test]
    fn ht_vht_he_durations() {
        let five = WifiPhyBand::Band5GHz;
        // HtMcs7, 20 MHz, 800 ns GI: 65 Mb/s, N_DBPS 260; 1500 B: ceil(12022/260)=47 symbols.
        // Preamble 20 + 8 + 4 + 4 = 36 µs; total 36 + 188 = 224 µs.
        assert_eq!(ppdu_duration(1500, &TxVector::new(m("HtMcs7"), 20), five), Some(us(224)));
        // At 2.4 GHz, plus the 6 µs signal extension.
        assert_eq!(
            ppdu_duration(1500, &TxVector::new(m("HtMcs7"), 20), WifiPhyBand::Band2_4GHz),
            Some(us(230))
        );
        // HtMcs15 (2 streams): two HT-LTFs.
        assert_eq!(preamble_and_header(&TxVector::new(m("HtMcs15"), 20)), us(40));
        // VhtMcs0 at 80 MHz: 29.25 Mb/s, N_DBPS 117; 100 B: ceil(822/117)=8 symbols; 40 µs preamble.
        assert_eq!(ppdu_duration(100, &TxVector::new(m("VhtMcs0"), 80), five), Some(us(72)));
        // HeMcs0 at 20 MHz, 800 ns GI: 8.603 Mb/s, symbol 13.6 µs, N_DBPS 117; preamble 44 µs.
        assert_eq!(
            ppdu_duration(100, &TxVector::new(m("HeMcs0"), 20), five),
            Some(us(44) + Time::from_nanos(8 * 13_600))
        );
    }

    #[test]
    fn mac_timing_per_standard() {
        let b = MacTiming::of(WifiStandard::B, WifiPhyBand::Band2_4GHz);
        assert_eq!((b.slot, b.sifs, b.cw_min), (us(20), us(10), 31));
        assert_eq!(b.aifs(2), us(50), "DIFS of 802.11b");
        let a = MacTiming::of(WifiStandard::A, WifiPhyBand::Band5GHz);
        assert_eq!((a.aifs(2), a.aifs(3), a.pifs()), (us(34), us(43), us(25)));
    }

    #[test]
    fn control_answers_use_the_highest_basic_rate_not_above() {
        let b = WifiPhyBand::Band2_4GHz;
        let five = WifiPhyBand::Band5GHz;
        assert_eq!(control_answer_mode(&TxVector::new(WifiMode::DSSS_1MBPS, 22), b), WifiMode::DSSS_1MBPS);
        assert_eq!(control_answer_mode(&TxVector::new(m("DsssRate11Mbps"), 22), b), m("DsssRate2Mbps"));
        assert_eq!(control_answer_mode(&TxVector::new(m("OfdmRate54Mbps"), 20), five), m("OfdmRate24Mbps"));
        assert_eq!(control_answer_mode(&TxVector::new(m("OfdmRate9Mbps"), 20), five), m("OfdmRate6Mbps"));
        assert_eq!(control_answer_mode(&TxVector::new(m("HtMcs7"), 20), b), m("ErpOfdmRate24Mbps"));
        assert_eq!(control_answer_mode(&TxVector::new(m("HtMcs0"), 20), five), m("OfdmRate6Mbps"));
    }

    /// The rates control responses use are the BSS basic rates access points advertise: a
    /// frame sent at a basic rate is answered at that rate, one at any other non-HT rate is not.
    #[test]
    fn control_answer_rates_are_the_advertised_basic_rates() {
        for mode in WifiMode::all().filter(|m| m.mcs().is_none()) {
            let (band, width) = match (mode.modulation_class(), mode.ofdm_width_mhz()) {
                (ModulationClass::Ofdm, Some(w)) => (WifiPhyBand::Band5GHz, w),
                (ModulationClass::Dsss | ModulationClass::HrDsss, _) => (WifiPhyBand::Band2_4GHz, 22),
                _ => (WifiPhyBand::Band2_4GHz, 20),
            };
            let answer = control_answer_mode(&TxVector::new(mode, width), band);
            assert_eq!(answer == mode, mode.is_bss_basic(), "{} answered at {}", mode.name(), answer.name());
        }
    }
}
