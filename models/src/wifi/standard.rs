//! IEEE 802.11 standards and frequency bands, the scenario strings that name them, and the
//! operating channel a PHY uses by default for each (standard, band).
//!
//! The scenario strings carry a band suffix (`802.11n-5GHz`, `802.11ax-6GHz`). The reference
//! (IoD-Sim) discards it and takes each standard's default band (spec §1.5, marked [BUG]);
//! iodsim honours it. The ns-3 spellings (`WIFI_STANDARD_80211n`) name a standard alone and get
//! its default band, as in ns-3.
//!
//! Default channels follow ns-3's rule (spec §5.8): the default width of the standard in that
//! band, then the first channel of that width in the band's channel list.
//!
//! ```
//! use iodsim_models::wifi::{WifiPhyBand, WifiPhyStandard, WifiStandard};
//!
//! let s: WifiPhyStandard = "802.11n-5GHz".parse().unwrap();
//! assert_eq!((s.standard(), s.band()), (WifiStandard::N, WifiPhyBand::Band5GHz));
//! let ch = s.default_channel();
//! assert_eq!((ch.number, ch.frequency_mhz, ch.width_mhz), (36, 5180, 20));
//! assert!("802.11z".parse::<WifiPhyStandard>().unwrap_err().to_string().contains("802.11ac"));
//! ```

use iodsim_core::suggest;
use std::fmt;
use std::str::FromStr;

/// An IEEE 802.11 PHY standard (ns-3 `WifiStandard`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum WifiStandard {
    /// 802.11a: OFDM in the 5 GHz band.
    A,
    /// 802.11b: DSSS and HR/DSSS (CCK) in the 2.4 GHz band.
    B,
    /// 802.11g: ERP-OFDM plus the 802.11b rates in the 2.4 GHz band.
    G,
    /// 802.11p: OFDM on 10 MHz (or 5 MHz) channels for vehicular use, 5.9 GHz.
    P,
    /// 802.11n: HT, 2.4 or 5 GHz.
    N,
    /// 802.11ac: VHT, 5 GHz.
    Ac,
    /// 802.11ax: HE, 2.4, 5 or 6 GHz.
    Ax,
}

impl WifiStandard {
    /// Every standard, in the order above.
    pub const ALL: [WifiStandard; 7] = [
        WifiStandard::A,
        WifiStandard::B,
        WifiStandard::G,
        WifiStandard::P,
        WifiStandard::N,
        WifiStandard::Ac,
        WifiStandard::Ax,
    ];

    /// The ns-3 enumerator name (`WIFI_STANDARD_80211n`).
    pub fn ns3_name(self) -> &'static str {
        match self {
            WifiStandard::A => "WIFI_STANDARD_80211a",
            WifiStandard::B => "WIFI_STANDARD_80211b",
            WifiStandard::G => "WIFI_STANDARD_80211g",
            WifiStandard::P => "WIFI_STANDARD_80211p",
            WifiStandard::N => "WIFI_STANDARD_80211n",
            WifiStandard::Ac => "WIFI_STANDARD_80211ac",
            WifiStandard::Ax => "WIFI_STANDARD_80211ax",
        }
    }

    /// The short IEEE name (`802.11n`).
    pub fn label(self) -> &'static str {
        match self {
            WifiStandard::A => "802.11a",
            WifiStandard::B => "802.11b",
            WifiStandard::G => "802.11g",
            WifiStandard::P => "802.11p",
            WifiStandard::N => "802.11n",
            WifiStandard::Ac => "802.11ac",
            WifiStandard::Ax => "802.11ax",
        }
    }

    /// The bands the standard can operate in.
    pub fn bands(self) -> &'static [WifiPhyBand] {
        use WifiPhyBand::*;
        match self {
            WifiStandard::B | WifiStandard::G => &[Band2_4GHz],
            WifiStandard::A | WifiStandard::P | WifiStandard::Ac => &[Band5GHz],
            WifiStandard::N => &[Band2_4GHz, Band5GHz],
            WifiStandard::Ax => &[Band2_4GHz, Band5GHz, Band6GHz],
        }
    }

    /// The band used when none is named (ns-3 `GetDefaultPhyBand`): 2.4 GHz for b, g and n,
    /// 5 GHz for a, p, ac and ax.
    pub fn default_band(self) -> WifiPhyBand {
        match self {
            WifiStandard::B | WifiStandard::G | WifiStandard::N => WifiPhyBand::Band2_4GHz,
            WifiStandard::A | WifiStandard::P | WifiStandard::Ac | WifiStandard::Ax => WifiPhyBand::Band5GHz,
        }
    }

    /// The default channel width in MHz in `band` (ns-3 `GetDefaultChannelWidth`): 22 for
    /// 802.11b, 10 for 802.11p, 80 for 802.11ac and for 802.11ax outside 2.4 GHz, else 20.
    pub fn default_width_mhz(self, band: WifiPhyBand) -> u16 {
        match self {
            WifiStandard::B => 22,
            WifiStandard::P => 10,
            WifiStandard::Ac => 80,
            WifiStandard::Ax if band != WifiPhyBand::Band2_4GHz => 80,
            _ => 20,
        }
    }
}

impl WifiStandard {
    /// The channel widths the standard operates on (MHz; ns-3 finds no channel otherwise):
    /// 802.11b its 22 MHz DSSS channels, 802.11p 10 and 5 MHz, a and g 20, n 20 and 40, ac and
    /// ax 20 to 160.
    pub fn channel_widths(self) -> &'static [u16] {
        match self {
            WifiStandard::B => &[22],
            WifiStandard::P => &[10, 5],
            WifiStandard::A | WifiStandard::G => &[20],
            WifiStandard::N => &[20, 40],
            WifiStandard::Ac | WifiStandard::Ax => &[20, 40, 80, 160],
        }
    }
}

impl fmt::Display for WifiStandard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// A frequency band of the PHY (ns-3 `WifiPhyBand`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum WifiPhyBand {
    /// 2.4 GHz (channels 1–14).
    Band2_4GHz,
    /// 5 GHz (channels 36–181, 802.11p's 5.9 GHz channels included).
    Band5GHz,
    /// 6 GHz (channels 1–233, 802.11ax).
    Band6GHz,
}

impl WifiPhyBand {
    /// The ns-3 enumerator name (`WIFI_PHY_BAND_2_4GHZ`).
    pub fn ns3_name(self) -> &'static str {
        match self {
            WifiPhyBand::Band2_4GHz => "WIFI_PHY_BAND_2_4GHZ",
            WifiPhyBand::Band5GHz => "WIFI_PHY_BAND_5GHZ",
            WifiPhyBand::Band6GHz => "WIFI_PHY_BAND_6GHZ",
        }
    }

    /// Every band.
    pub const ALL: [WifiPhyBand; 3] = [WifiPhyBand::Band2_4GHz, WifiPhyBand::Band5GHz, WifiPhyBand::Band6GHz];

    /// The name in ns-3's `ChannelSettings` strings (`BAND_2_4GHZ`).
    pub fn settings_name(self) -> &'static str {
        self.ns3_name().strip_prefix("WIFI_PHY_").expect("every ns-3 band name starts so")
    }

    /// The suffix used in scenario strings (`2.4GHz`).
    pub fn label(self) -> &'static str {
        match self {
            WifiPhyBand::Band2_4GHz => "2.4GHz",
            WifiPhyBand::Band5GHz => "5GHz",
            WifiPhyBand::Band6GHz => "6GHz",
        }
    }

    /// Centre frequency in MHz of channel `number` in this band, if the band has such a channel
    /// number (2.4 GHz: 2407 + 5n for 1–13, 2484 for 14; 5 GHz: 5000 + 5n; 6 GHz: 5950 + 5n).
    /// Whether a channel of a given width exists there is [`channel_width_valid`].
    pub fn channel_frequency_mhz(self, number: u8) -> Option<u16> {
        let n = u16::from(number);
        match self {
            WifiPhyBand::Band2_4GHz => match number {
                1..=13 => Some(2407 + 5 * n),
                14 => Some(2484),
                _ => None,
            },
            WifiPhyBand::Band5GHz => (36..=184).contains(&number).then_some(5000 + 5 * n),
            WifiPhyBand::Band6GHz => (1..=233).contains(&number).then_some(5950 + 5 * n),
        }
    }
}

impl fmt::Display for WifiPhyBand {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// Whether a channel `number` of `width_mhz` exists in `band` (the 802.11 channel plans: 2.4 GHz
/// 20 MHz channels 1–13 (22 MHz DSSS 1–14, 40 MHz centred on 3–11); 5 GHz 20 MHz channels
/// 36–64, 100–144, 149–177 in steps of 4, 40/80/160 MHz channels at their centres
/// (38, 46, …; 42, 58, …; 50, 114, 163), 802.11p 10 MHz channels 172–184 even and 5 MHz 171–185;
/// 6 GHz channel numbers 1 + 4k (20), 3 + 8k (40), 7 + 16k (80), 15 + 32k (160)).
pub fn channel_width_valid(band: WifiPhyBand, number: u8, width_mhz: u16) -> bool {
    let n = u16::from(number);
    match (band, width_mhz) {
        (WifiPhyBand::Band2_4GHz, 22) => (1..=14).contains(&n),
        (WifiPhyBand::Band2_4GHz, 20) => (1..=13).contains(&n),
        (WifiPhyBand::Band2_4GHz, 40) => (3..=11).contains(&n),
        (WifiPhyBand::Band5GHz, 20) => {
            ((36..=64).contains(&n) || (100..=144).contains(&n)) && n % 4 == 0
                || (149..=177).contains(&n) && n % 4 == 1
        }
        (WifiPhyBand::Band5GHz, 40) => {
            [38, 46, 54, 62, 102, 110, 118, 126, 134, 142, 151, 159, 167, 175].contains(&n)
        }
        (WifiPhyBand::Band5GHz, 80) => [42, 58, 106, 122, 138, 155, 171].contains(&n),
        (WifiPhyBand::Band5GHz, 160) => [50, 114, 163].contains(&n),
        (WifiPhyBand::Band5GHz, 10) => (172..=184).contains(&n) && n % 2 == 0,
        (WifiPhyBand::Band5GHz, 5) => (171..=185).contains(&n),
        (WifiPhyBand::Band6GHz, 20) => (1..=233).contains(&n) && n % 4 == 1,
        (WifiPhyBand::Band6GHz, 40) => (3..=227).contains(&n) && n % 8 == 3,
        (WifiPhyBand::Band6GHz, 80) => (7..=215).contains(&n) && n % 16 == 7,
        (WifiPhyBand::Band6GHz, 160) => (15..=207).contains(&n) && n % 32 == 15,
        _ => false,
    }
}

/// An operating channel: number, centre frequency and width, in a band.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OperatingChannel {
    /// The channel number in its band.
    pub number: u8,
    /// Centre frequency (MHz).
    pub frequency_mhz: u16,
    /// Width (MHz).
    pub width_mhz: u16,
    /// The band.
    pub band: WifiPhyBand,
}

impl OperatingChannel {
    /// The first channel of `width_mhz` in `band` (ns-3's choice when only the width is known),
    /// if the band has channels of that width.
    pub fn first(band: WifiPhyBand, width_mhz: u16) -> Option<OperatingChannel> {
        (1..=u8::MAX).find(|&n| channel_width_valid(band, n, width_mhz)).map(|number| OperatingChannel {
            number,
            frequency_mhz: band.channel_frequency_mhz(number).expect("valid channels have a frequency"),
            width_mhz,
            band,
        })
    }
}

/// A standard operating in a band: what a scenario's `standard` string selects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct WifiPhyStandard {
    standard: WifiStandard,
    band: WifiPhyBand,
}

impl WifiPhyStandard {
    /// `standard` in `band`; an error if the standard does not operate there (802.11ac at
    /// 2.4 GHz).
    pub fn new(standard: WifiStandard, band: WifiPhyBand) -> Result<WifiPhyStandard, StandardError> {
        if standard.bands().contains(&band) {
            Ok(WifiPhyStandard { standard, band })
        } else {
            Err(StandardError::Band { standard, band })
        }
    }

    /// `standard` in its default band.
    pub fn with_default_band(standard: WifiStandard) -> WifiPhyStandard {
        WifiPhyStandard { standard, band: standard.default_band() }
    }

    /// The standard.
    pub fn standard(&self) -> WifiStandard {
        self.standard
    }

    /// The band.
    pub fn band(&self) -> WifiPhyBand {
        self.band
    }

    /// The default channel width (MHz) of this standard in this band.
    pub fn default_width_mhz(&self) -> u16 {
        self.standard.default_width_mhz(self.band)
    }

    /// The channel used unless `ChannelSettings` says otherwise: the first channel of the
    /// default width in the band.
    pub fn default_channel(&self) -> OperatingChannel {
        OperatingChannel::first(self.band, self.default_width_mhz())
            .expect("every standard's default width exists in each of its bands")
    }

    /// Every string [`FromStr`] accepts: the scenario strings, then the ns-3 spellings.
    pub fn accepted_strings() -> Vec<&'static str> {
        let mut v: Vec<&'static str> = SCENARIO_STRINGS.iter().map(|(s, _, _)| *s).collect();
        v.extend(WifiStandard::ALL.iter().map(|s| s.ns3_name()));
        v
    }
}

/// The scenario strings (spec §1.5) and what they select.
const SCENARIO_STRINGS: [(&str, WifiStandard, WifiPhyBand); 10] = [
    ("802.11a", WifiStandard::A, WifiPhyBand::Band5GHz),
    ("802.11b", WifiStandard::B, WifiPhyBand::Band2_4GHz),
    ("802.11g", WifiStandard::G, WifiPhyBand::Band2_4GHz),
    ("802.11p", WifiStandard::P, WifiPhyBand::Band5GHz),
    ("802.11n-2.4GHz", WifiStandard::N, WifiPhyBand::Band2_4GHz),
    ("802.11n-5GHz", WifiStandard::N, WifiPhyBand::Band5GHz),
    ("802.11ac", WifiStandard::Ac, WifiPhyBand::Band5GHz),
    ("802.11ax-2.4GHz", WifiStandard::Ax, WifiPhyBand::Band2_4GHz),
    ("802.11ax-5GHz", WifiStandard::Ax, WifiPhyBand::Band5GHz),
    ("802.11ax-6GHz", WifiStandard::Ax, WifiPhyBand::Band6GHz),
];

impl fmt::Display for WifiPhyStandard {
    /// The scenario string (`802.11n-5GHz`; no suffix for single-band standards).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.standard.bands().len() > 1 {
            write!(f, "{}-{}", self.standard.label(), self.band.label())
        } else {
            f.write_str(self.standard.label())
        }
    }
}

impl FromStr for WifiPhyStandard {
    type Err = StandardError;
    fn from_str(s: &str) -> Result<WifiPhyStandard, StandardError> {
        let t = s.trim();
        if let Some((_, standard, band)) = SCENARIO_STRINGS.iter().find(|(name, _, _)| *name == t) {
            return Ok(WifiPhyStandard { standard: *standard, band: *band });
        }
        if let Some(standard) = WifiStandard::ALL.iter().find(|st| st.ns3_name() == t) {
            return Ok(WifiPhyStandard::with_default_band(*standard));
        }
        Err(StandardError::Unknown(t.to_string()))
    }
}

/// Why a standard could not be selected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StandardError {
    /// The string names no standard.
    Unknown(String),
    /// The standard does not operate in the band.
    Band {
        /// The standard.
        standard: WifiStandard,
        /// The band asked for.
        band: WifiPhyBand,
    },
}

impl fmt::Display for StandardError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StandardError::Unknown(s) => {
                let accepted = WifiPhyStandard::accepted_strings();
                let hint = suggest::did_you_mean(suggest::nearest(s, accepted.iter().copied()));
                write!(f, "unknown Wi-Fi standard {s:?}{hint}; accepted: {}", accepted.join(", "))
            }
            StandardError::Band { standard, band } => {
                let bands: Vec<&str> = standard.bands().iter().map(|b| b.label()).collect();
                write!(f, "{standard} does not operate in the {band} band; its bands: {}", bands.join(", "))
            }
        }
    }
}

impl std::error::Error for StandardError {}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(s: &str) -> (WifiStandard, WifiPhyBand, u8, u16, u16) {
        let p: WifiPhyStandard = s.parse().unwrap();
        let c = p.default_channel();
        (p.standard(), p.band(), c.number, c.frequency_mhz, c.width_mhz)
    }

    #[test]
    fn every_scenario_string_selects_its_band_and_ns3_default_channel() {
        use WifiPhyBand::*;
        use WifiStandard::*;
        assert_eq!(channel("802.11a"), (A, Band5GHz, 36, 5180, 20));
        assert_eq!(channel("802.11b"), (B, Band2_4GHz, 1, 2412, 22));
        assert_eq!(channel("802.11g"), (G, Band2_4GHz, 1, 2412, 20));
        assert_eq!(channel("802.11p"), (P, Band5GHz, 172, 5860, 10));
        assert_eq!(channel("802.11n-2.4GHz"), (N, Band2_4GHz, 1, 2412, 20));
        assert_eq!(channel("802.11n-5GHz"), (N, Band5GHz, 36, 5180, 20));
        assert_eq!(channel("802.11ac"), (Ac, Band5GHz, 42, 5210, 80));
        assert_eq!(channel("802.11ax-2.4GHz"), (Ax, Band2_4GHz, 1, 2412, 20));
        assert_eq!(channel("802.11ax-5GHz"), (Ax, Band5GHz, 42, 5210, 80));
        // 6 GHz: the first 80 MHz channel, 7 at 5985 MHz.
        assert_eq!(channel("802.11ax-6GHz"), (Ax, Band6GHz, 7, 5985, 80));
    }

    #[test]
    fn ns3_spellings_take_the_default_band() {
        use WifiPhyBand::*;
        use WifiStandard::*;
        assert_eq!(channel("WIFI_STANDARD_80211n"), (N, Band2_4GHz, 1, 2412, 20));
        assert_eq!(channel("WIFI_STANDARD_80211ax"), (Ax, Band5GHz, 42, 5210, 80));
        assert_eq!(channel(" WIFI_STANDARD_80211b "), (B, Band2_4GHz, 1, 2412, 22));
        for st in WifiStandard::ALL {
            let p: WifiPhyStandard = st.ns3_name().parse().unwrap();
            assert_eq!(p, WifiPhyStandard::with_default_band(st));
        }
    }

    #[test]
    fn display_parses_back() {
        for s in SCENARIO_STRINGS.iter().map(|(s, _, _)| *s) {
            let p: WifiPhyStandard = s.parse().unwrap();
            assert_eq!(p.to_string(), s);
            assert_eq!(p.to_string().parse::<WifiPhyStandard>().unwrap(), p);
        }
    }

    #[test]
    fn unknown_strings_name_the_value_and_the_accepted_ones() {
        let e = "802.11n-5Ghz".parse::<WifiPhyStandard>().unwrap_err().to_string();
        assert!(e.contains("\"802.11n-5Ghz\""), "{e}");
        assert!(e.contains("did you mean \"802.11n-5GHz\""), "{e}");
        for s in WifiPhyStandard::accepted_strings() {
            assert!(e.contains(s), "{e} lacks {s}");
        }
        let e = WifiPhyStandard::new(WifiStandard::Ac, WifiPhyBand::Band2_4GHz).unwrap_err().to_string();
        assert_eq!(e, "802.11ac does not operate in the 2.4GHz band; its bands: 5GHz");
    }

    #[test]
    fn channel_plan() {
        use WifiPhyBand::*;
        assert_eq!(Band2_4GHz.channel_frequency_mhz(6), Some(2437));
        assert_eq!(Band2_4GHz.channel_frequency_mhz(14), Some(2484));
        assert_eq!(Band5GHz.channel_frequency_mhz(50), Some(5250));
        assert_eq!(Band6GHz.channel_frequency_mhz(1), Some(5955));
        assert_eq!(OperatingChannel::first(Band5GHz, 160).unwrap().frequency_mhz, 5250);
        assert_eq!(OperatingChannel::first(Band5GHz, 40).unwrap().number, 38);
        assert_eq!(OperatingChannel::first(Band6GHz, 20).unwrap().frequency_mhz, 5955);
        assert_eq!(OperatingChannel::first(Band6GHz, 160).unwrap().number, 15);
        assert!(OperatingChannel::first(Band2_4GHz, 80).is_none());
        for st in WifiStandard::ALL {
            for &b in st.bands() {
                WifiPhyStandard::new(st, b).unwrap().default_channel();
            }
        }
    }
}
