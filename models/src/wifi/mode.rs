//! Wi-Fi transmission modes with ns-3's names (`DsssRate1Mbps`, `OfdmRate6Mbps`, `HtMcs7`,
//! `VhtMcs9`, `HeMcs11`, …): modulation class, constellation, code rate and data rate, and which
//! standards and bands allow them.
//!
//! Data rates come from the PHY clauses of IEEE 802.11-2020/802.11ax-2021:
//! - DSSS (clause 15) 1 and 2 Mb/s, HR/DSSS CCK (clause 16) 5.5 and 11 Mb/s;
//! - OFDM and ERP-OFDM (clauses 17, 18): 48 data subcarriers, a 4 µs symbol at 20 MHz (8 µs at
//!   10 MHz, 16 µs at 5 MHz), rate = 48 · log2(M) · R / T_sym;
//! - HT (clause 19) and VHT (clause 21): 52/108 (HT) or 52/108/234/468 (VHT) data subcarriers for
//!   20/40/80/160 MHz, a 3.2 µs symbol plus a 0.8 µs (or 0.4 µs short) guard interval,
//!   times the number of spatial streams (for HT, implied by the MCS index: `HtMcs8`–`15` use two);
//! - HE (clause 27): 234/468/980/1960 data subcarriers, a 12.8 µs symbol plus a 0.8, 1.6 or 3.2 µs
//!   guard interval.
//!
//! Rates are truncated to whole bit/s (HtMcs0 with the short guard interval: 7 222 222 bit/s).
//!
//! A mode is an attribute value ([`WIFI_MODE`], `DataMode = "OfdmRate6Mbps"`); a misspelt name
//! gets a suggestion. Whether a mode fits a standard and band is [`check_mode`].
//!
//! ```
//! use iodsim_models::wifi::{check_mode, ModulationClass, WifiMode, WifiPhyStandard};
//!
//! let m: WifiMode = "HtMcs7".parse().unwrap();
//! assert_eq!(m.modulation_class(), ModulationClass::Ht);
//! assert_eq!(m.data_rate(20, 800, 1), Some(65_000_000));
//! let e = "OfdmRate7Mbps".parse::<WifiMode>().unwrap_err();
//! assert_eq!(e, "unknown Wi-Fi mode \"OfdmRate7Mbps\"; did you mean \"OfdmRate6Mbps\"?");
//! let b: WifiPhyStandard = "802.11b".parse().unwrap();
//! assert!(check_mode("OfdmRate6Mbps".parse().unwrap(), &b).is_err());
//! ```

use super::standard::{WifiPhyBand, WifiPhyStandard, WifiStandard};
use iodsim_core::attribute::{AttrType, AttrValue, CustomKind, CustomValue, SetCtx};
use iodsim_core::{impl_custom_value, suggest};
use std::fmt;
use std::str::FromStr;
use std::sync::OnceLock;

/// The modulation class of a mode (ns-3 `WifiModulationClass`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ModulationClass {
    /// DSSS (802.11b 1 and 2 Mb/s).
    Dsss,
    /// HR/DSSS, CCK (802.11b 5.5 and 11 Mb/s).
    HrDsss,
    /// ERP-OFDM (802.11g, 2.4 GHz).
    ErpOfdm,
    /// OFDM (802.11a/p, 5 GHz and above).
    Ofdm,
    /// HT (802.11n).
    Ht,
    /// VHT (802.11ac).
    Vht,
    /// HE (802.11ax).
    He,
}

/// A convolutional code rate (ns-3 `WifiCodeRate`); DSSS/CCK modes have none.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CodeRate {
    /// Not convolutionally coded (DSSS, CCK).
    Uncoded,
    /// 1/2.
    R1_2,
    /// 2/3.
    R2_3,
    /// 3/4.
    R3_4,
    /// 5/6.
    R5_6,
}

impl CodeRate {
    /// Numerator and denominator (1/1 when uncoded).
    pub fn fraction(self) -> (u64, u64) {
        match self {
            CodeRate::Uncoded => (1, 1),
            CodeRate::R1_2 => (1, 2),
            CodeRate::R2_3 => (2, 3),
            CodeRate::R3_4 => (3, 4),
            CodeRate::R5_6 => (5, 6),
        }
    }

    /// The rate as a number.
    pub fn value(self) -> f64 {
        let (n, d) = self.fraction();
        n as f64 / d as f64
    }
}

/// (constellation size, code rate) of MCS 0–11 (HT uses 0–7 per stream, VHT 0–9, HE 0–11).
const MCS: [(u16, CodeRate); 12] = [
    (2, CodeRate::R1_2),
    (4, CodeRate::R1_2),
    (4, CodeRate::R3_4),
    (16, CodeRate::R1_2),
    (16, CodeRate::R3_4),
    (64, CodeRate::R2_3),
    (64, CodeRate::R3_4),
    (64, CodeRate::R5_6),
    (256, CodeRate::R3_4),
    (256, CodeRate::R5_6),
    (1024, CodeRate::R3_4),
    (1024, CodeRate::R5_6),
];

/// (constellation size, code rate) of the eight OFDM / ERP-OFDM rates (6, 9, 12, 18, 24, 36,
/// 48, 54 Mb/s at 20 MHz).
const OFDM: [(u16, CodeRate); 8] = [
    (2, CodeRate::R1_2),
    (2, CodeRate::R3_4),
    (4, CodeRate::R1_2),
    (4, CodeRate::R3_4),
    (16, CodeRate::R1_2),
    (16, CodeRate::R3_4),
    (64, CodeRate::R2_3),
    (64, CodeRate::R3_4),
];

/// A transmission mode. Values are made by parsing an ns-3 name or by the constructors; every
/// value is one of the [`WifiMode::all`] modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct WifiMode {
    class: ModulationClass,
    /// Rate index (DSSS 0–1, HR/DSSS 0–1, OFDM/ERP 0–7) or MCS index.
    index: u8,
    /// For OFDM modes, the channel width their name refers to (20, 10 or 5 MHz); else 0.
    ofdm_width: u8,
}

impl WifiMode {
    /// DSSS 1 Mb/s (DBPSK).
    pub const DSSS_1MBPS: WifiMode = WifiMode { class: ModulationClass::Dsss, index: 0, ofdm_width: 0 };
    /// OFDM 6 Mb/s (BPSK 1/2, 20 MHz), ns-3's default data and control mode.
    pub const OFDM_6MBPS: WifiMode = WifiMode { class: ModulationClass::Ofdm, index: 0, ofdm_width: 20 };

    /// DSSS rate `index` 0–1 (1, 2 Mb/s).
    pub(crate) const fn dsss(index: u8) -> WifiMode {
        WifiMode { class: ModulationClass::Dsss, index, ofdm_width: 0 }
    }

    /// ERP-OFDM rate `index` 0–7 (6 … 54 Mb/s).
    pub(crate) const fn erp_ofdm(index: u8) -> WifiMode {
        WifiMode { class: ModulationClass::ErpOfdm, index, ofdm_width: 0 }
    }

    /// OFDM rate `index` 0–7 of the mode family named for `width_mhz` 20, 10 or 5 (at 10 MHz
    /// index 0 is `OfdmRate3MbpsBW10MHz`).
    pub(crate) const fn ofdm(index: u8, width_mhz: u8) -> WifiMode {
        WifiMode { class: ModulationClass::Ofdm, index, ofdm_width: width_mhz }
    }

    /// An HT mode, `mcs` 0–31.
    pub fn ht(mcs: u8) -> Option<WifiMode> {
        (mcs < 32).then_some(WifiMode { class: ModulationClass::Ht, index: mcs, ofdm_width: 0 })
    }

    /// A VHT mode, `mcs` 0–9.
    pub fn vht(mcs: u8) -> Option<WifiMode> {
        (mcs < 10).then_some(WifiMode { class: ModulationClass::Vht, index: mcs, ofdm_width: 0 })
    }

    /// An HE mode, `mcs` 0–11.
    pub fn he(mcs: u8) -> Option<WifiMode> {
        (mcs < 12).then_some(WifiMode { class: ModulationClass::He, index: mcs, ofdm_width: 0 })
    }

    /// Every mode, in ns-3's order of classes and rates.
    pub fn all() -> impl Iterator<Item = WifiMode> {
        table().iter().map(|(_, m)| *m)
    }

    /// Every mode name.
    pub fn names() -> impl Iterator<Item = &'static str> {
        table().iter().map(|(n, _)| n.as_str())
    }

    /// The ns-3 name (`HtMcs7`).
    pub fn name(self) -> &'static str {
        table().iter().find(|(_, m)| *m == self).map(|(n, _)| n.as_str()).expect("every mode is in the table")
    }

    /// The modulation class.
    pub fn modulation_class(self) -> ModulationClass {
        self.class
    }

    /// Whether an access point puts this mode in its BSS basic rate set, as ns-3's do: the
    /// mandatory modes except HR/DSSS ones, i.e. DSSS 1 and 2 Mb/s, and OFDM or ERP-OFDM 6, 12
    /// and 24 Mb/s (3, 6, 12 at 10 MHz; 1.5, 3, 6 at 5 MHz). HT, VHT and HE modes are not rates
    /// of the Supported Rates element. Control responses use these rates
    /// ([`control_answer_mode`](super::control_answer_mode)).
    pub fn is_bss_basic(self) -> bool {
        match self.class {
            ModulationClass::Dsss => true,
            ModulationClass::Ofdm | ModulationClass::ErpOfdm => matches!(self.index, 0 | 2 | 4),
            _ => false,
        }
    }

    /// The MCS index of HT/VHT/HE modes (HT: 0–31).
    pub fn mcs(self) -> Option<u8> {
        matches!(self.class, ModulationClass::Ht | ModulationClass::Vht | ModulationClass::He)
            .then_some(self.index)
    }

    /// The number of spatial streams an HT MCS implies (1 + mcs / 8); `None` for other classes,
    /// whose number of streams is chosen per transmission.
    pub fn ht_streams(self) -> Option<u8> {
        (self.class == ModulationClass::Ht).then_some(1 + self.index / 8)
    }

    /// For OFDM modes, the channel width (MHz) their name refers to (`OfdmRate3MbpsBW10MHz`: 10).
    pub fn ofdm_width_mhz(self) -> Option<u16> {
        (self.class == ModulationClass::Ofdm).then_some(u16::from(self.ofdm_width))
    }

    fn mcs_entry(self) -> (u16, CodeRate) {
        match self.class {
            ModulationClass::Dsss => ([2, 4][self.index as usize], CodeRate::Uncoded),
            // ns-3 gives CCK 5.5 Mb/s 16 and 11 Mb/s 256 (4 or 8 bits per CCK symbol).
            ModulationClass::HrDsss => ([16, 256][self.index as usize], CodeRate::Uncoded),
            ModulationClass::ErpOfdm | ModulationClass::Ofdm => OFDM[self.index as usize],
            ModulationClass::Ht => MCS[(self.index % 8) as usize],
            ModulationClass::Vht | ModulationClass::He => MCS[self.index as usize],
        }
    }

    /// The constellation size M (2 = BPSK/DBPSK, 4 = QPSK/DQPSK, 16, 64, 256, 1024 QAM;
    /// CCK 16 and 256 as in ns-3).
    pub fn constellation_size(self) -> u16 {
        self.mcs_entry().0
    }

    /// The code rate.
    pub fn code_rate(self) -> CodeRate {
        self.mcs_entry().1
    }

    /// The data rate (bit/s) on a channel of `width_mhz` with a guard interval of `gi_ns` and
    /// `nss` spatial streams, or `None` if the combination does not exist:
    /// - DSSS/HR-DSSS: fixed (width, GI and streams ignored);
    /// - OFDM/ERP-OFDM: at `width_mhz` 5, 10 or 20 (wider channels carry 20 MHz non-HT
    ///   duplicates, so the 20 MHz rate); GI and streams ignored;
    /// - HT: width 20 or 40, GI 800 or 400, the streams of the MCS index (`nss` ignored);
    /// - VHT: width 20–160, GI 800 or 400, `nss` 1–8, minus the combinations 802.11ac excludes
    ///   (MCS 9 at 20 MHz unless 3 or 6 streams, MCS 6 at 80 MHz with 3 or 7, MCS 9 at 80 MHz with
    ///   6, MCS 9 at 160 MHz with 3);
    /// - HE: width 20–160, GI 800, 1600 or 3200, `nss` 1–8.
    pub fn data_rate(self, width_mhz: u16, gi_ns: u16, nss: u8) -> Option<u64> {
        let (m, rate) = self.mcs_entry();
        let bits = u64::from(m.trailing_zeros());
        let (num, den) = rate.fraction();
        match self.class {
            ModulationClass::Dsss => Some([1_000_000, 2_000_000][self.index as usize]),
            ModulationClass::HrDsss => Some([5_500_000, 11_000_000][self.index as usize]),
            ModulationClass::ErpOfdm | ModulationClass::Ofdm => {
                let symbol_ns = ofdm_symbol_ns(width_mhz)?;
                Some(48 * bits * num * 1_000_000_000 / (den * symbol_ns))
            }
            ModulationClass::Ht | ModulationClass::Vht | ModulationClass::He => {
                let he = self.class == ModulationClass::He;
                let gi_ok = if he { matches!(gi_ns, 800 | 1600 | 3200) } else { matches!(gi_ns, 400 | 800) };
                if !gi_ok {
                    return None;
                }
                let streams = match self.ht_streams() {
                    Some(s) => s,
                    None if (1..=8).contains(&nss) => nss,
                    None => return None,
                };
                let subcarriers: u64 = match (self.class, width_mhz) {
                    (ModulationClass::He, 20) => 234,
                    (ModulationClass::He, 40) => 468,
                    (ModulationClass::He, 80) => 980,
                    (ModulationClass::He, 160) => 1960,
                    (_, 20) => 52,
                    (_, 40) => 108,
                    (ModulationClass::Vht, 80) => 234,
                    (ModulationClass::Vht, 160) => 468,
                    _ => return None,
                };
                if self.class == ModulationClass::Vht && vht_excluded(self.index, width_mhz, streams) {
                    return None;
                }
                let symbol_ns = if he { 12_800 } else { 3_200 } + u64::from(gi_ns);
                Some(subcarriers * bits * num * u64::from(streams) * 1_000_000_000 / (den * symbol_ns))
            }
        }
    }

    /// The data rate at the mode's own width with the long guard interval and one stream (HT:
    /// its own streams): `OfdmRate3MbpsBW10MHz` gives 3 Mb/s, `VhtMcs9` is taken at 40 MHz,
    /// where it exists with one stream.
    pub fn nominal_data_rate(self) -> u64 {
        let width = match self.class {
            ModulationClass::Ofdm => u16::from(self.ofdm_width),
            ModulationClass::Vht if self.index == 9 => 40,
            _ => 20,
        };
        self.data_rate(width, 800, 1).expect("the nominal combination exists")
    }

    /// The coded rate on air (data rate / code rate), which the YANS error model uses; DSSS and
    /// CCK: the data rate.
    pub fn phy_rate(self, width_mhz: u16, gi_ns: u16, nss: u8) -> Option<u64> {
        let (num, den) = self.code_rate().fraction();
        self.data_rate(width_mhz, gi_ns, nss).map(|r| r * den / num)
    }
}

/// The OFDM symbol (guard interval included) of non-HT OFDM on a channel of `width_mhz`: 4 µs at
/// 20 MHz and on wider channels (which carry 20 MHz duplicates), 8 µs at 10 MHz, 16 µs at 5 MHz
/// (clauses 17.3.2.4 and 17.3.8.3; ns-3 `OfdmPhy::GetSymbolDuration`, from the TXVECTOR's width,
/// as the rate). The one table of the rates, the payload and preamble durations and the PHY
/// header chunks.
pub fn ofdm_symbol_ns(width_mhz: u16) -> Option<u64> {
    match width_mhz {
        5 => Some(16_000),
        10 => Some(8_000),
        w if w >= 20 => Some(4_000),
        _ => None,
    }
}

fn vht_excluded(mcs: u8, width_mhz: u16, nss: u8) -> bool {
    match (width_mhz, mcs) {
        (20, 9) => !matches!(nss, 3 | 6),
        (80, 6) => matches!(nss, 3 | 7),
        (80, 9) => nss == 6,
        (160, 9) => nss == 3,
        _ => false,
    }
}

fn rate_label(mbps: f64) -> String {
    mbps.to_string().replace('.', "_")
}

fn table() -> &'static [(String, WifiMode)] {
    static TABLE: OnceLock<Vec<(String, WifiMode)>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = Vec::new();
        let mode = |class, index: u8, ofdm_width: u8| WifiMode { class, index, ofdm_width };
        t.push(("DsssRate1Mbps".to_string(), mode(ModulationClass::Dsss, 0, 0)));
        t.push(("DsssRate2Mbps".to_string(), mode(ModulationClass::Dsss, 1, 0)));
        t.push(("DsssRate5_5Mbps".to_string(), mode(ModulationClass::HrDsss, 0, 0)));
        t.push(("DsssRate11Mbps".to_string(), mode(ModulationClass::HrDsss, 1, 0)));
        let legacy = [6.0, 9.0, 12.0, 18.0, 24.0, 36.0, 48.0, 54.0];
        for (i, r) in legacy.iter().enumerate() {
            t.push((
                format!("ErpOfdmRate{}Mbps", rate_label(*r)),
                mode(ModulationClass::ErpOfdm, i as u8, 0),
            ));
        }
        for (width, suffix, factor) in [(20u8, "", 1.0), (10, "BW10MHz", 0.5), (5, "BW5MHz", 0.25)] {
            for (i, r) in legacy.iter().enumerate() {
                let name = format!("OfdmRate{}Mbps{suffix}", rate_label(r * factor));
                t.push((name, mode(ModulationClass::Ofdm, i as u8, width)));
            }
        }
        for (class, prefix, count) in [
            (ModulationClass::Ht, "HtMcs", 32u8),
            (ModulationClass::Vht, "VhtMcs", 10),
            (ModulationClass::He, "HeMcs", 12),
        ] {
            for i in 0..count {
                t.push((format!("{prefix}{i}"), mode(class, i, 0)));
            }
        }
        t
    })
}

impl fmt::Display for WifiMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for WifiMode {
    type Err = String;
    /// An ns-3 mode name; the error names the value and, if one is close, the intended mode.
    fn from_str(s: &str) -> Result<WifiMode, String> {
        let t = s.trim();
        table().iter().find(|(n, _)| n == t).map(|(_, m)| *m).ok_or_else(|| {
            format!(
                "unknown Wi-Fi mode {t:?}{}",
                suggest::did_you_mean(suggest::nearest(t, WifiMode::names()))
            )
        })
    }
}

impl_custom_value!(WifiMode);

/// The attribute kind of a Wi-Fi mode (`DataMode`, `ControlMode`, `NonUnicastMode`).
pub struct WifiModeKind;

impl CustomKind for WifiModeKind {
    fn name(&self) -> &'static str {
        "WifiMode"
    }
    fn expected(&self) -> String {
        "a Wi-Fi mode name such as \"DsssRate1Mbps\", \"OfdmRate6Mbps\", \"HtMcs7\", \"VhtMcs9\" or \"HeMcs11\"".into()
    }
    fn parse_str(&self, s: &str) -> Result<Box<dyn CustomValue>, String> {
        Ok(Box::new(s.parse::<WifiMode>()?))
    }
    fn from_json(&self, v: &serde_json::Value) -> Result<Box<dyn CustomValue>, String> {
        v.as_str().ok_or_else(|| self.expected()).and_then(|s| self.parse_str(s))
    }
    fn accepts(&self, v: &dyn CustomValue) -> bool {
        v.downcast_ref::<WifiMode>().is_some()
    }
}

/// The kind to declare mode attributes with: `AttrKind::Custom(&WIFI_MODE)`.
pub static WIFI_MODE: WifiModeKind = WifiModeKind;

impl AttrType for WifiMode {
    fn to_value(&self) -> AttrValue {
        AttrValue::Custom(Box::new(*self))
    }
    fn from_value(v: AttrValue, _: &mut SetCtx<'_>) -> Option<Self> {
        match v {
            AttrValue::Custom(c) => c.downcast_ref::<WifiMode>().copied(),
            _ => None,
        }
    }
}

/// Whether `mode` may be used by `standard` in `band`:
/// - DSSS and HR/DSSS: 802.11b, g, and n/ax at 2.4 GHz;
/// - ERP-OFDM: 802.11g, and n/ax at 2.4 GHz (ns-3 refuses ERP-OFDM outside 2.4 GHz);
/// - OFDM at 20 MHz: 802.11a, and n/ac/ax at 5 or 6 GHz (ns-3 refuses OFDM at 2.4 GHz);
///   10 and 5 MHz OFDM: 802.11p;
/// - HT: 802.11n, ac, and ax at 2.4/5 GHz; VHT: 802.11ac and ax at 5 GHz (IEEE 802.11ax allows
///   neither HT nor VHT in the 6 GHz band); HE: 802.11ax.
pub fn mode_allowed(mode: WifiMode, standard: WifiStandard, band: WifiPhyBand) -> bool {
    use WifiStandard::*;
    let two_four = band == WifiPhyBand::Band2_4GHz;
    match mode.class {
        ModulationClass::Dsss | ModulationClass::HrDsss | ModulationClass::ErpOfdm => {
            matches!(standard, B | G | N | Ax)
                && two_four
                && !(standard == B && mode.class == ModulationClass::ErpOfdm)
        }
        ModulationClass::Ofdm => match mode.ofdm_width {
            20 => matches!(standard, A | N | Ac | Ax) && !two_four,
            _ => standard == P,
        },
        ModulationClass::Ht => matches!(standard, N | Ac | Ax) && band != WifiPhyBand::Band6GHz,
        ModulationClass::Vht => matches!(standard, Ac | Ax) && band == WifiPhyBand::Band5GHz,
        ModulationClass::He => standard == Ax,
    }
}

/// [`mode_allowed`] as a check: "mode X is not available for standard Y" with the modes that are.
pub fn check_mode(mode: WifiMode, standard: &WifiPhyStandard) -> Result<(), String> {
    if mode_allowed(mode, standard.standard(), standard.band()) {
        return Ok(());
    }
    let classes = allowed_classes(standard);
    Err(format!("mode {mode} is not available for standard {standard}; it allows {}", classes.join(", ")))
}

/// Every mode `standard` allows, in table order.
pub fn modes_of(standard: &WifiPhyStandard) -> Vec<WifiMode> {
    WifiMode::all().filter(|m| mode_allowed(*m, standard.standard(), standard.band())).collect()
}

/// The modes `standard` allows that have no MCS (DSSS, HR/DSSS, ERP-OFDM, OFDM), in table
/// order: the rates of a Supported Rates element and of the non-HT rate managers.
pub fn non_ht_modes(standard: &WifiPhyStandard) -> impl Iterator<Item = WifiMode> + '_ {
    WifiMode::all().filter(|m| m.mcs().is_none() && mode_allowed(*m, standard.standard(), standard.band()))
}

fn allowed_classes(standard: &WifiPhyStandard) -> Vec<String> {
    let modes = modes_of(standard);
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < modes.len() {
        let same = |m: &WifiMode| m.class == modes[i].class && m.ofdm_width == modes[i].ofdm_width;
        let end = i + modes[i..].iter().take_while(|m| same(m)).count();
        if end - i == 1 {
            out.push(modes[i].name().to_string());
        } else {
            out.push(format!("{}..{}", modes[i].name(), modes[end - 1].name()));
        }
        i = end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(s: &str) -> WifiMode {
        s.parse().unwrap()
    }

    #[test]
    fn names_round_trip_and_count() {
        assert_eq!(WifiMode::all().count(), 4 + 8 + 24 + 32 + 10 + 12);
        for mode in WifiMode::all() {
            assert_eq!(m(mode.name()), mode);
        }
        assert_eq!(m("OfdmRate4_5MbpsBW10MHz").nominal_data_rate(), 4_500_000);
        assert_eq!(m("OfdmRate2_25MbpsBW5MHz").nominal_data_rate(), 2_250_000);
        assert_eq!(m("OfdmRate13_5MbpsBW5MHz").nominal_data_rate(), 13_500_000);
        assert_eq!(m("DsssRate5_5Mbps").nominal_data_rate(), 5_500_000);
    }

    #[test]
    fn every_name_states_its_nominal_rate() {
        for mode in WifiMode::all().filter(|x| x.mcs().is_none()) {
            let name = mode.name();
            let mbps: f64 = name
                .trim_start_matches(|c: char| !c.is_ascii_digit())
                .split("Mbps")
                .next()
                .unwrap()
                .replace('_', ".")
                .parse()
                .unwrap();
            assert_eq!(mode.nominal_data_rate(), (mbps * 1e6).round() as u64, "{name}");
        }
    }

    #[test]
    fn ht_vht_he_rates_match_the_standard_tables() {
        assert_eq!(m("HtMcs0").data_rate(20, 800, 1), Some(6_500_000));
        assert_eq!(m("HtMcs0").data_rate(20, 400, 1), Some(7_222_222));
        assert_eq!(m("HtMcs7").data_rate(40, 400, 1), Some(150_000_000));
        assert_eq!(m("HtMcs15").data_rate(20, 800, 1), Some(130_000_000));
        assert_eq!(m("HtMcs31").data_rate(40, 400, 4), Some(600_000_000));
        assert_eq!(m("HtMcs7").data_rate(80, 800, 1), None);
        assert_eq!(m("VhtMcs9").data_rate(80, 400, 1), Some(433_333_333));
        assert_eq!(m("VhtMcs9").data_rate(160, 400, 8), Some(6_933_333_333));
        assert_eq!(m("VhtMcs9").data_rate(20, 800, 1), None);
        assert_eq!(m("VhtMcs9").data_rate(20, 800, 3), Some(260_000_000));
        assert_eq!(m("VhtMcs6").data_rate(80, 800, 3), None);
        assert_eq!(m("VhtMcs8").data_rate(20, 800, 1), Some(78_000_000));
        assert_eq!(m("HeMcs0").data_rate(20, 800, 1), Some(8_602_941));
        assert_eq!(m("HeMcs11").data_rate(20, 800, 1), Some(143_382_352));
        assert_eq!(m("HeMcs11").data_rate(80, 800, 1), Some(600_490_196));
        assert_eq!(m("HeMcs11").data_rate(160, 800, 8), Some(9_607_843_137));
        assert_eq!(m("HeMcs11").data_rate(80, 3200, 2), Some(1_020_833_333));
        assert_eq!(m("HeMcs0").data_rate(20, 400, 1), None);
        assert_eq!(m("VhtMcs0").data_rate(20, 800, 9), None);
        assert_eq!(m("OfdmRate54Mbps").data_rate(10, 800, 1), Some(27_000_000));
        assert_eq!(m("OfdmRate6Mbps").data_rate(40, 800, 1), Some(6_000_000));
        assert_eq!(m("ErpOfdmRate54Mbps").phy_rate(20, 800, 1), Some(72_000_000));
        assert_eq!(m("OfdmRate6Mbps").phy_rate(20, 800, 1), Some(12_000_000));
    }

    #[test]
    fn constellations_and_code_rates() {
        let cases = [
            ("DsssRate1Mbps", 2, CodeRate::Uncoded, ModulationClass::Dsss),
            ("DsssRate11Mbps", 256, CodeRate::Uncoded, ModulationClass::HrDsss),
            ("ErpOfdmRate9Mbps", 2, CodeRate::R3_4, ModulationClass::ErpOfdm),
            ("OfdmRate48Mbps", 64, CodeRate::R2_3, ModulationClass::Ofdm),
            ("HtMcs12", 16, CodeRate::R3_4, ModulationClass::Ht),
            ("VhtMcs8", 256, CodeRate::R3_4, ModulationClass::Vht),
            ("HeMcs10", 1024, CodeRate::R3_4, ModulationClass::He),
        ];
        for (name, size, rate, class) in cases {
            let x = m(name);
            assert_eq!(
                (x.constellation_size(), x.code_rate(), x.modulation_class()),
                (size, rate, class),
                "{name}"
            );
        }
        assert_eq!(m("HtMcs12").ht_streams(), Some(2));
    }

    #[test]
    fn unknown_names_get_a_suggestion() {
        assert_eq!(
            "OfdmRate7Mbps".parse::<WifiMode>().unwrap_err(),
            "unknown Wi-Fi mode \"OfdmRate7Mbps\"; did you mean \"OfdmRate6Mbps\"?"
        );
        assert_eq!(
            "hemcs11".parse::<WifiMode>().unwrap_err(),
            "unknown Wi-Fi mode \"hemcs11\"; did you mean \"HeMcs11\"?"
        );
        assert_eq!("Banana".parse::<WifiMode>().unwrap_err(), "unknown Wi-Fi mode \"Banana\"");
    }

    #[test]
    fn standards_allow_their_modes_only() {
        let s = |x: &str| x.parse::<WifiPhyStandard>().unwrap();
        assert!(check_mode(m("DsssRate1Mbps"), &s("802.11n-2.4GHz")).is_ok());
        assert!(check_mode(m("DsssRate1Mbps"), &s("802.11n-5GHz")).is_err());
        assert!(check_mode(m("OfdmRate6Mbps"), &s("802.11g")).is_err());
        assert!(check_mode(m("ErpOfdmRate6Mbps"), &s("802.11g")).is_ok());
        assert!(check_mode(m("ErpOfdmRate6Mbps"), &s("802.11b")).is_err());
        assert!(check_mode(m("OfdmRate6MbpsBW10MHz"), &s("802.11p")).is_ok());
        assert!(check_mode(m("OfdmRate6Mbps"), &s("802.11p")).is_err());
        assert!(check_mode(m("VhtMcs9"), &s("802.11ax-2.4GHz")).is_err());
        assert!(check_mode(m("VhtMcs9"), &s("802.11ax-5GHz")).is_ok());
        assert!(check_mode(m("HtMcs7"), &s("802.11ax-6GHz")).is_err());
        assert!(check_mode(m("HeMcs11"), &s("802.11ax-6GHz")).is_ok());
        assert!(check_mode(m("HeMcs0"), &s("802.11ac")).is_err());
        let e = check_mode(m("HtMcs7"), &s("802.11a")).unwrap_err();
        assert_eq!(
            e,
            "mode HtMcs7 is not available for standard 802.11a; it allows OfdmRate6Mbps..OfdmRate54Mbps"
        );
        let e = check_mode(m("HeMcs0"), &s("802.11n-2.4GHz")).unwrap_err();
        assert!(e.contains("DsssRate1Mbps..DsssRate2Mbps, DsssRate5_5Mbps..DsssRate11Mbps"), "{e}");
        assert!(e.contains("HtMcs0..HtMcs31"), "{e}");
        for st in WifiStandard::ALL {
            for &b in st.bands() {
                assert!(!modes_of(&WifiPhyStandard::new(st, b).unwrap()).is_empty());
            }
        }
    }

    #[test]
    fn attribute_kind_parses_names_and_json() {
        let v = WIFI_MODE.parse_str("HtMcs3").unwrap();
        assert!(WIFI_MODE.accepts(v.as_ref()));
        assert_eq!(v.to_string(), "HtMcs3");
        assert!(WIFI_MODE.from_json(&serde_json::json!("OfdmRate6Mbps")).is_ok());
        assert!(WIFI_MODE.from_json(&serde_json::json!(6)).unwrap_err().contains("HtMcs7"));
        assert!(WIFI_MODE.parse_str("OfdmRate7Mbps").unwrap_err().contains("did you mean"));
    }
}
