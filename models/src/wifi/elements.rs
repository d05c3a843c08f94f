//! The information elements that say what a station can do, as ns-3 writes them into beacons,
//! probe and association frames: ERP Information, the EDCA Parameter Set, Extended
//! Capabilities, HT, VHT and HE Capabilities and Operation. They make management frames as long
//! as ns-3's (a 2.4 GHz 802.11n beacon is 145 bytes of body, not 60), so their airtime and the
//! contention they cause match, and Wireshark decodes them as it decodes ns-3's captures.
//!
//! The contents follow IEEE 802.11-2020 9.4.2 with ns-3's settings (no LDPC, no STBC, no
//! beamforming, 20/40 MHz support advertised by HT stations, A-MPDUs of 65535 bytes), checked
//! byte for byte against ns-3.37 and IoD-Sim's reference captures for one spatial stream.

use super::frame::element;
use super::mode::WifiMode;
use super::standard::{OperatingChannel, WifiPhyBand, WifiPhyStandard, WifiStandard};
use super::timing::TxVector;

/// What a station's elements describe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capabilities {
    /// The PHY's standard and band.
    pub standard: WifiPhyStandard,
    /// Its operating channel.
    pub channel: OperatingChannel,
    /// HT/VHT short guard interval support.
    pub short_gi: bool,
    /// Spatial streams.
    pub streams: u8,
    /// QoS (EDCA).
    pub qos: bool,
}

/// Which frame the elements go into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Carrier {
    /// An AP's beacon or probe response.
    Beacon,
    /// An AP's association response.
    AssocResponse,
    /// A station's association or probe request.
    Request,
}

impl Capabilities {
    fn ht(&self) -> bool {
        matches!(self.standard.standard(), WifiStandard::N | WifiStandard::Ac | WifiStandard::Ax)
            && self.standard.band() != WifiPhyBand::Band6GHz
    }
    fn vht(&self) -> bool {
        matches!(self.standard.standard(), WifiStandard::Ac | WifiStandard::Ax)
            && self.standard.band() == WifiPhyBand::Band5GHz
    }
    fn he(&self) -> bool {
        self.standard.standard() == WifiStandard::Ax
    }
    /// ERP: 802.11g, and 802.11n/ax at 2.4 GHz.
    pub fn erp(&self) -> bool {
        self.standard.band() == WifiPhyBand::Band2_4GHz && self.standard.standard() != WifiStandard::B
    }

    /// The elements that follow the rates in a `carrier` frame, in ns-3's order; the ERP
    /// Information byte and the rates' selector byte go in their own places (see
    /// [`super::MgmtBody`]).
    pub fn elements(&self, carrier: Carrier) -> Vec<(u8, Vec<u8>)> {
        let ap = carrier != Carrier::Request;
        let mut out = Vec::new();
        if ap && self.qos {
            out.push((element::EDCA_PARAMETER_SET, edca_parameter_set()));
        }
        if self.ht() {
            out.push((element::HT_CAPABILITIES, self.ht_capabilities()));
            if ap {
                out.push((element::HT_OPERATION, self.ht_operation()));
            }
        }
        if self.ht() {
            // After the HT elements, as ns-3.40 writes it. One octet for HT stations, eight
            // from VHT on (all zero: nothing extended).
            let n = if self.vht() || self.he() { 8 } else { 1 };
            out.push((element::EXTENDED_CAPABILITIES, vec![0; n]));
        }
        if self.vht() {
            out.push((element::VHT_CAPABILITIES, self.vht_capabilities()));
            if ap {
                out.push((element::VHT_OPERATION, self.vht_operation()));
            }
        }
        if self.he() {
            out.push((element::EXTENSION, he_capabilities()));
            if ap {
                out.push((element::EXTENSION, he_operation()));
            }
        }
        out
    }

    /// ERP Information of an ERP AP: Barker preamble mode (ns-3's value).
    pub fn erp_information(&self) -> Option<u8> {
        self.erp().then_some(0x04)
    }

    /// ns-3's extra byte in the Extended Supported Rates of HT, VHT and HE stations.
    pub fn rate_selector(&self) -> Option<u8> {
        self.ht().then_some(0)
    }

    /// HT Capabilities (26 octets): 20/40 MHz support and L-SIG TXOP protection, short GI as
    /// configured, A-MPDUs up to 65535 bytes, MCS 0–7 per stream and the highest rate they
    /// reach on 40 MHz.
    fn ht_capabilities(&self) -> Vec<u8> {
        let mut info: u16 = 0x8002;
        if self.short_gi {
            info |= 0x0020 | 0x0040;
        }
        let mut v = info.to_le_bytes().to_vec();
        v.push(0x03);
        v.extend(self.mcs_set(0xff, 40));
        v.extend_from_slice(&[0; 7]);
        v
    }

    /// A supported (or basic) MCS set: `mask` per stream, the highest rate on `width` MHz, and
    /// the TX set defined.
    fn mcs_set(&self, mask: u8, width: u16) -> Vec<u8> {
        let streams = self.streams.clamp(1, 4);
        let mut v = vec![0u8; 16];
        for s in 0..streams.min(if mask == 0xff { 4 } else { 1 }) {
            v[usize::from(s)] = mask;
        }
        let top = if mask == 0xff { 8 * streams - 1 } else { 0 };
        let mode: WifiMode = format!("HtMcs{top}").parse().expect("an HT MCS");
        let mut tx = TxVector::new(mode, width);
        tx.gi_ns = if self.short_gi && mask == 0xff { 400 } else { 800 };
        let mbps = (tx.data_rate().unwrap_or(0) / 1_000_000) as u16;
        v[10..12].copy_from_slice(&mbps.to_le_bytes());
        v[12] = 0x01;
        v
    }

    /// HT Operation (22 octets): the primary channel, the secondary channel offset and width
    /// for a channel of 40 MHz or more, non-greenfield stations present, MCS 0 basic.
    fn ht_operation(&self) -> Vec<u8> {
        let ch = self.channel;
        let primary = ch.number.saturating_sub(((ch.width_mhz / 20).saturating_sub(1) * 2) as u8);
        let info1 = if ch.width_mhz >= 40 { 0x05 } else { 0x00 };
        let mut v = vec![primary, info1, 0x04, 0x00, 0x00, 0x00];
        let mut basic = vec![0u8; 16];
        basic[0] = 0x01;
        basic[10] = 0x41; // ns-3 writes 65 Mb/s here
        basic[12] = 0x01;
        v.extend(basic);
        v
    }

    /// VHT Capabilities (12 octets): 3895-byte MPDUs, 160 MHz support, A-MPDUs up to 1 MiB,
    /// MCS 0–9 on each stream and the highest rate of 80 MHz.
    fn vht_capabilities(&self) -> Vec<u8> {
        let mut v = 0x0180_0004u32.to_le_bytes().to_vec();
        let map = self.vht_mcs_map();
        let mode: WifiMode = "VhtMcs9".parse().expect("a VHT MCS");
        let mut tx = TxVector::new(mode, 80);
        tx.nss = self.streams.max(1);
        let mbps = (tx.data_rate().unwrap_or(0) / 1_000_000) as u16;
        for _ in 0..2 {
            v.extend_from_slice(&map.to_le_bytes());
            v.extend_from_slice(&mbps.to_le_bytes());
        }
        v
    }

    /// Two bits per stream: MCS 0–9 (2) for ours, not supported (3) beyond.
    fn vht_mcs_map(&self) -> u16 {
        (0..8).fold(0u16, |m, s| m | (if s < self.streams.max(1) { 2 } else { 3 }) << (2 * s))
    }

    /// VHT Operation (5 octets): 80 MHz or more and the centre channel, as ns-3 writes it.
    fn vht_operation(&self) -> Vec<u8> {
        let ch = self.channel;
        let width = u8::from(ch.width_mhz >= 80);
        let centre = if ch.width_mhz >= 80 { ch.number } else { 0 };
        vec![width, centre, 0x00, 0x02, 0x00]
    }
}

/// The EDCA Parameter Set ns-3's APs advertise (IEEE 802.11-2020 Table 9-155 for a CWmin of
/// 15): BE AIFSN 3, CW 15–1023; BK 7, 15–1023; VI 2, 7–15, TXOP 4096 µs; VO 2, 3–7, 2080 µs.
fn edca_parameter_set() -> Vec<u8> {
    // ACI/AIFSN, ECWmax/ECWmin, TXOP limit in 32 µs units.
    let record = |aci: u8, aifsn: u8, ecw_min: u8, ecw_max: u8, txop_us: u16| {
        let t = (txop_us / 32).to_le_bytes();
        [aci << 5 | aifsn, ecw_max << 4 | ecw_min, t[0], t[1]]
    };
    let mut v = vec![0x00, 0x00];
    v.extend(record(0, 3, 4, 10, 0));
    v.extend(record(1, 7, 4, 10, 0));
    v.extend(record(2, 2, 3, 4, 4096));
    v.extend(record(3, 2, 2, 3, 2080));
    v
}

/// HE Capabilities (element extension 35), as ns-3.37 writes it for one stream: nothing
/// optional in the MAC and PHY capability fields but 40/80 MHz in 5 GHz, HE-MCS 0–11 on one
/// stream.
fn he_capabilities() -> Vec<u8> {
    vec![
        0x23, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
        0x00, 0x20, 0x00, 0x00, 0x00,
    ]
}

/// HE Operation (element extension 36), as ns-3.40 writes it: no parameters, BSS colour 0,
/// HE-MCS 0–11 basic on one stream and the others marked unsupported (ns-3.37 wrote 0x0002,
/// which reads as MCS 0–7 on streams 2 to 8).
fn he_operation() -> Vec<u8> {
    vec![0x24, 0x00, 0x00, 0x00, 0x00, 0xfe, 0xff]
}

/// Appends ns-3.40's print of element `id` with `contents` (its `Print` after the element is
/// rebuilt from these bytes), as the ASCII traces show management bodies.
pub fn element_text(out: &mut String, id: u8, v: &[u8]) {
    use std::fmt::Write as _;
    let byte = |i: usize| v.get(i).copied().unwrap_or(0);
    let le = |from: usize, n: usize| (0..n).fold(0u64, |acc, k| acc | u64::from(byte(from + k)) << (8 * k));
    let flag = |x: u64, bit: u32| x >> bit & 1;
    match id {
        element::SSID => {
            let end = v.iter().position(|&b| b == 0).unwrap_or(v.len());
            let _ = write!(out, "ssid={}", String::from_utf8_lossy(&v[..end]));
        }
        element::SUPPORTED_RATES | element::EXTENDED_SUPPORTED_RATES => {
            // 5.5 Mb/s prints as 5; ns-3's selector byte (0) as 0mbs.
            out.push_str("rates=[");
            for (i, r) in v.iter().enumerate() {
                let star = if r & 0x80 != 0 { "*" } else { "" };
                let sep = if i + 1 < v.len() { " " } else { "" };
                let _ = write!(out, "{star}{}mbs{sep}", (r & 0x7f) / 2);
            }
            out.push(']');
        }
        element::ERP_INFORMATION => {
            let e = u64::from(byte(0));
            let _ = write!(out, "{}|{}|{}", flag(e, 2), flag(e, 1), flag(e, 0));
        }
        element::HT_CAPABILITIES => {
            let info = le(0, 2);
            let _ = write!(out, "HT Capabilities={}|{}|{}|", flag(info, 0), flag(info, 1), flag(info, 5));
            mcs_bits(out, &v[v.len().min(3)..]);
        }
        element::HT_OPERATION => {
            let (info1, info2, info3) = (le(1, 1), le(2, 2), le(4, 2));
            let tx = le(18, 1);
            let fields = [
                u64::from(byte(0) != 0),
                info1 & 3,
                flag(info1, 2),
                flag(info1, 3),
                info2 & 3,
                flag(info2, 2),
                flag(info2, 4),
                flag(info3, 6),
                flag(info3, 7),
                flag(info3, 8),
                flag(info3, 9),
                flag(info3, 10),
                flag(info3, 11),
                le(16, 2) & 0x3ff,
                flag(tx, 0),
                flag(tx, 1),
                tx >> 2 & 3,
                flag(tx, 4),
            ];
            out.push_str("HT Operation=");
            for f in fields {
                let _ = write!(out, "{f}|");
            }
            mcs_bits(out, &v[v.len().min(6)..]);
        }
        element::EXTENDED_CAPABILITIES => {
            let _ = write!(out, "Extended Capabilities={}", byte(0));
        }
        element::VHT_CAPABILITIES => {
            let _ = write!(out, "VHT Capabilities={}|{}", le(0, 4), le(4, 8));
        }
        element::VHT_OPERATION => {
            let _ = write!(out, "VHT Operation={}|{}|{}|{}", byte(0), byte(1), byte(2), le(3, 2));
        }
        element::EXTENSION if byte(0) == HE_CAPABILITIES => {
            // ns-3.40 reads bit 58 of the first PHY word from bit 0 of the second.
            let (phy2, phy3) = (le(15, 2), le(17, 1));
            let phy1 = (le(7, 8) & !(1 << 58)) | (phy2 & 1) << 58;
            let (mac1, mac2, mcs) = (le(1, 4), le(5, 2), le(18, 2));
            let _ = write!(out, "HE Capabilities={mac1}|{mac2}|{phy1}|{phy2}|{phy3}|{mcs}");
        }
        element::EXTENSION if byte(0) == HE_OPERATION => {
            // ns-3's parameter word: BSS colour in bits 0-5, the rest zero here.
            let (params, color) = (le(1, 3), u64::from(byte(4)));
            let word = (color & 0x3f)
                | (params & 7) << 6
                | flag(params, 3) << 9
                | (params >> 4 & 0x3ff) << 10
                | flag(color, 6) << 20
                | flag(color, 7) << 30;
            let _ = write!(out, "HE Operation={word}|{}", le(5, 2));
        }
        // DS Parameter Set, EDCA Parameter Set and the rest print nothing.
        _ => {}
    }
}

/// HE Capabilities and HE Operation: the first byte of an element-extension element.
const HE_CAPABILITIES: u8 = 35;
const HE_OPERATION: u8 = 36;

/// ns-3's print of an MCS bitmask: the 77 bits of MCS 0 to 76, each followed by a space.
fn mcs_bits(out: &mut String, mask: &[u8]) {
    for i in 0..77 {
        let bit = mask.get(i / 8).map_or(0, |b| b >> (i % 8) & 1);
        out.push(char::from(b'0' + bit));
        out.push(' ');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn caps(standard: &str, width: u16, number: u8) -> Capabilities {
        let standard: WifiPhyStandard = standard.parse().unwrap();
        let band = standard.band();
        let channel = OperatingChannel {
            number,
            frequency_mhz: band.channel_frequency_mhz(number).unwrap_or(0),
            width_mhz: width,
            band,
        };
        let qos = matches!(standard.standard(), WifiStandard::N | WifiStandard::Ac | WifiStandard::Ax);
        Capabilities { standard, channel, short_gi: false, streams: 1, qos }
    }

    fn hex(v: &[u8]) -> String {
        v.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// The bytes of ns-3's captures: ns-3.37 (802.11ac, 5 GHz 802.11n) and IoD-Sim's
    /// simple_wifi reference run (802.11n at 2.4 GHz, ns-3.42: 135 Mb/s as the highest HT rate).
    #[test]
    fn elements_are_ns3s_bytes() {
        let n24 = caps("802.11n-2.4GHz", 20, 1);
        assert_eq!(hex(&edca_parameter_set()), "000003a4000027a400004243800062324100");
        assert_eq!(hex(&n24.ht_capabilities()), "028003ff00000000000000000087000100000000000000000000");
        assert_eq!(hex(&n24.ht_operation()), "01000400000001000000000000000000410001000000");
        let ac = caps("802.11ac", 80, 42);
        assert_eq!(hex(&ac.ht_operation()), "24050400000001000000000000000000410001000000");
        assert_eq!(hex(&ac.vht_capabilities()), "04008001feff8601feff8601");
        assert_eq!(hex(&ac.vht_operation()), "012a000200");
        let n5 = caps("802.11n-5GHz", 20, 36);
        assert_eq!(hex(&n5.ht_operation()), "24000400000001000000000000000000410001000000");
        // What each frame carries, in order.
        let ids = |c: &Capabilities, k| c.elements(k).iter().map(|(id, _)| *id).collect::<Vec<_>>();
        assert_eq!(ids(&n24, Carrier::Beacon), [12, 45, 61, 127]);
        assert_eq!(ids(&n24, Carrier::Request), [45, 127]);
        assert_eq!(ids(&ac, Carrier::AssocResponse), [12, 45, 61, 127, 191, 192]);
        let ax = caps("802.11ax-5GHz", 80, 42);
        assert_eq!(ids(&ax, Carrier::Beacon), [12, 45, 61, 127, 191, 192, 255, 255]);
        assert_eq!(hex(&he_capabilities()), "23000000000000040000000000000000000020000000");
        assert_eq!(hex(&he_operation()), "2400000000feff");
        assert!(caps("802.11a", 20, 36).elements(Carrier::Beacon).is_empty());
    }

    fn text(id: u8, v: &[u8]) -> String {
        let mut s = String::new();
        element_text(&mut s, id, v);
        s
    }

    /// The prints of IoD-Sim's simple_wifi trace (802.11n at 2.4 GHz), and ns-3.40's for the
    /// VHT and HE elements of one stream.
    #[test]
    fn elements_print_as_ns3() {
        let n24 = caps("802.11n-2.4GHz", 20, 1);
        let bits = |ones: usize| "1 ".repeat(ones) + &"0 ".repeat(77 - ones);
        assert_eq!(
            text(element::HT_CAPABILITIES, &n24.ht_capabilities()),
            format!("HT Capabilities=0|1|0|{}", bits(8))
        );
        assert_eq!(
            text(element::HT_OPERATION, &n24.ht_operation()),
            format!("HT Operation=1|0|0|0|0|1|0|0|0|0|0|0|0|65|1|0|0|0|{}", bits(1))
        );
        assert_eq!(text(element::ERP_INFORMATION, &[0x04]), "1|0|0");
        assert_eq!(
            text(element::EXTENDED_SUPPORTED_RATES, &[0x30 | 0x80, 72, 96, 108, 0]),
            "rates=[*24mbs 36mbs 48mbs 54mbs 0mbs]"
        );
        assert_eq!(text(element::EXTENDED_CAPABILITIES, &[0; 8]), "Extended Capabilities=0");
        assert_eq!(text(element::EDCA_PARAMETER_SET, &edca_parameter_set()), "");
        assert_eq!(text(element::DS_PARAMETER_SET, &[1]), "");
        let ac = caps("802.11ac", 80, 42);
        assert_eq!(
            text(element::VHT_CAPABILITIES, &ac.vht_capabilities()),
            "VHT Capabilities=25165828|110056707329556478"
        );
        assert_eq!(text(element::VHT_OPERATION, &ac.vht_operation()), "VHT Operation=1|42|0|2");
        assert_eq!(text(element::EXTENSION, &he_capabilities()), "HE Capabilities=0|0|4|0|0|32");
        assert_eq!(text(element::EXTENSION, &he_operation()), "HE Operation=0|65534");
    }
}
