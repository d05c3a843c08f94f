//! IEEE 802.11 frames with their real wire format: the MAC header of data, management and control
//! frames, the management frame bodies the MAC uses (beacon, probe, association, disassociation),
//! the FCS, and the radiotap header that PCAP captures carry (IEEE 802.11-2020 clause 9;
//! radiotap.org).
//!
//! A frame travels as a [`Packet`](crate::network::Packet): [`WifiMacHeader`], the body (an
//! LLC/SNAP header and the payload for data frames, a management body, nothing for control
//! frames), and the 4-byte FCS ([`WifiMacTrailer`]). The FCS is written as zero in the
//! simulation (as ns-3 does) and computed when a frame is captured ([`fcs_of`]).
//!
//! ```
//! use iodsim_models::network::{headers::Header, Mac48Address};
//! use iodsim_models::wifi::{FrameKind, WifiMacHeader};
//!
//! let ack = WifiMacHeader::control(FrameKind::Ack, Mac48Address::from_u64(2), None, 0);
//! assert_eq!(ack.serialized_size(), 10);
//! let mut buf = [0u8; 10];
//! ack.serialize(&mut buf);
//! assert_eq!(buf[0], 0xd4); // type control, subtype 13
//! assert_eq!(WifiMacHeader::deserialize(&buf).unwrap().0, ack);
//! ```

use super::mode::{ModulationClass, WifiMode};
use super::timing::TxVector;
use crate::network::headers::{Crc32, Header, HeaderError, Trailer};
use crate::network::Mac48Address;
use std::fmt;

/// The frame types and subtypes the MAC sends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FrameKind {
    /// Association request (management 0).
    AssocRequest,
    /// Association response (management 1).
    AssocResponse,
    /// Reassociation request (management 2).
    ReassocRequest,
    /// Reassociation response (management 3).
    ReassocResponse,
    /// Probe request (management 4).
    ProbeRequest,
    /// Probe response (management 5).
    ProbeResponse,
    /// Beacon (management 8).
    Beacon,
    /// Disassociation (management 10).
    Disassociation,
    /// Request to send (control 11).
    Rts,
    /// Clear to send (control 12).
    Cts,
    /// Acknowledgement (control 13).
    Ack,
    /// CF-End (control 14): a TXOP holder gives back what its TXOP had left.
    CfEnd,
    /// Data (data 0).
    Data,
    /// QoS data (data 8), with the QoS control field.
    QosData,
}

impl FrameKind {
    /// (type, subtype) of the frame control field.
    pub fn type_subtype(self) -> (u8, u8) {
        use FrameKind::*;
        match self {
            AssocRequest => (0, 0),
            AssocResponse => (0, 1),
            ReassocRequest => (0, 2),
            ReassocResponse => (0, 3),
            ProbeRequest => (0, 4),
            ProbeResponse => (0, 5),
            Beacon => (0, 8),
            Disassociation => (0, 10),
            Rts => (1, 11),
            Cts => (1, 12),
            Ack => (1, 13),
            CfEnd => (1, 14),
            Data => (2, 0),
            QosData => (2, 8),
        }
    }

    fn from_type_subtype(t: u8, s: u8) -> Option<FrameKind> {
        use FrameKind::*;
        Some(match (t, s) {
            (0, 0) => AssocRequest,
            (0, 1) => AssocResponse,
            (0, 2) => ReassocRequest,
            (0, 3) => ReassocResponse,
            (0, 4) => ProbeRequest,
            (0, 5) => ProbeResponse,
            (0, 8) => Beacon,
            (0, 10) => Disassociation,
            (1, 11) => Rts,
            (1, 12) => Cts,
            (1, 13) => Ack,
            (1, 14) => CfEnd,
            (2, 0) => Data,
            (2, 8) => QosData,
            _ => return None,
        })
    }

    /// Whether this is a management frame.
    pub fn is_management(self) -> bool {
        self.type_subtype().0 == 0
    }
    /// Whether this is a control frame.
    pub fn is_control(self) -> bool {
        self.type_subtype().0 == 1
    }
    /// Whether this is a data frame.
    pub fn is_data(self) -> bool {
        self.type_subtype().0 == 2
    }
}

/// The 802.11 MAC header. Control frames use `addr1` (RA) and, for RTS, `addr2` (TA) only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WifiMacHeader {
    /// Frame type and subtype.
    pub kind: FrameKind,
    /// To the distribution system (station → AP).
    pub to_ds: bool,
    /// From the distribution system (AP → station).
    pub from_ds: bool,
    /// More fragments of this MSDU follow.
    pub more_fragments: bool,
    /// A retransmission.
    pub retry: bool,
    /// Duration/ID field: the NAV others set (µs).
    pub duration_us: u16,
    /// Receiver address.
    pub addr1: Mac48Address,
    /// Transmitter address (absent from ACK and CTS).
    pub addr2: Mac48Address,
    /// BSSID, source or destination, by the DS bits.
    pub addr3: Mac48Address,
    /// Sequence number (12 bits).
    pub sequence: u16,
    /// Fragment number (4 bits).
    pub fragment: u8,
    /// TID of a QoS data frame.
    pub tid: u8,
}

impl WifiMacHeader {
    /// Size of the FCS after the body.
    pub const FCS_SIZE: usize = 4;

    /// A control frame: ACK/CTS to `ra`, RTS from `ta` to `ra`.
    pub fn control(
        kind: FrameKind,
        ra: Mac48Address,
        ta: Option<Mac48Address>,
        duration_us: u16,
    ) -> WifiMacHeader {
        WifiMacHeader {
            kind,
            to_ds: false,
            from_ds: false,
            more_fragments: false,
            retry: false,
            duration_us,
            addr1: ra,
            addr2: ta.unwrap_or_default(),
            addr3: Mac48Address::default(),
            sequence: 0,
            fragment: 0,
            tid: 0,
        }
    }

    /// A management or data frame with three addresses.
    pub fn new(
        kind: FrameKind,
        addr1: Mac48Address,
        addr2: Mac48Address,
        addr3: Mac48Address,
    ) -> WifiMacHeader {
        WifiMacHeader {
            kind,
            to_ds: false,
            from_ds: false,
            more_fragments: false,
            retry: false,
            duration_us: 0,
            addr1,
            addr2,
            addr3,
            sequence: 0,
            fragment: 0,
            tid: 0,
        }
    }

    /// The source address of a data frame (by the DS bits).
    pub fn source(&self) -> Mac48Address {
        if self.from_ds {
            self.addr3
        } else {
            self.addr2
        }
    }

    /// The final destination of a data frame (by the DS bits).
    pub fn destination(&self) -> Mac48Address {
        if self.to_ds {
            self.addr3
        } else {
            self.addr1
        }
    }
}

impl Header for WifiMacHeader {
    fn serialized_size(&self) -> usize {
        match self.kind {
            FrameKind::Ack | FrameKind::Cts => 10,
            FrameKind::Rts | FrameKind::CfEnd => 16,
            FrameKind::QosData => 26,
            _ => 24,
        }
    }
    fn serialize(&self, b: &mut [u8]) {
        let (t, s) = self.kind.type_subtype();
        b[0] = (t << 2) | (s << 4);
        b[1] = u8::from(self.to_ds)
            | (u8::from(self.from_ds) << 1)
            | (u8::from(self.more_fragments) << 2)
            | (u8::from(self.retry) << 3);
        b[2..4].copy_from_slice(&self.duration_us.to_le_bytes());
        b[4..10].copy_from_slice(&self.addr1.0);
        if matches!(self.kind, FrameKind::Rts | FrameKind::CfEnd) {
            b[10..16].copy_from_slice(&self.addr2.0);
        }
        if self.kind.is_control() {
            return;
        }
        b[10..16].copy_from_slice(&self.addr2.0);
        b[16..22].copy_from_slice(&self.addr3.0);
        let seq = (self.sequence << 4) | u16::from(self.fragment & 0x0f);
        b[22..24].copy_from_slice(&seq.to_le_bytes());
        if self.kind == FrameKind::QosData {
            b[24..26].copy_from_slice(&u16::from(self.tid & 0x0f).to_le_bytes());
        }
    }
    fn deserialize(b: &[u8]) -> Result<(Self, usize), HeaderError> {
        HeaderError::need("WifiMacHeader", 10, b)?;
        let (t, s) = ((b[0] >> 2) & 3, b[0] >> 4);
        if b[0] & 3 != 0 {
            return Err(HeaderError::invalid(
                "WifiMacHeader",
                "protocol version",
                u64::from(b[0] & 3),
                "must be 0",
            ));
        }
        let kind = FrameKind::from_type_subtype(t, s).ok_or(HeaderError::invalid(
            "WifiMacHeader",
            "type/subtype",
            u64::from(b[0]),
            "not a frame this model sends",
        ))?;
        let mac = |at: usize| Mac48Address([b[at], b[at + 1], b[at + 2], b[at + 3], b[at + 4], b[at + 5]]);
        let mut h = WifiMacHeader::control(kind, mac(4), None, u16::from_le_bytes([b[2], b[3]]));
        h.to_ds = b[1] & 1 != 0;
        h.from_ds = b[1] & 2 != 0;
        h.more_fragments = b[1] & 4 != 0;
        h.retry = b[1] & 8 != 0;
        let size = h.serialized_size();
        HeaderError::need("WifiMacHeader", size, b)?;
        if matches!(kind, FrameKind::Rts | FrameKind::CfEnd) || !kind.is_control() {
            h.addr2 = mac(10);
        }
        if !kind.is_control() {
            h.addr3 = mac(16);
            let seq = u16::from_le_bytes([b[22], b[23]]);
            h.sequence = seq >> 4;
            h.fragment = (seq & 0x0f) as u8;
        }
        if kind == FrameKind::QosData {
            h.tid = b[24] & 0x0f;
        }
        Ok((h, size))
    }
}

/// ns-3 `WifiMacHeader::Print`: the type, then the fields ns-3 prints for it (none for QoS
/// data).
impl fmt::Display for WifiMacHeader {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self.kind {
            FrameKind::AssocRequest => "MGT_ASSOCIATION_REQUEST",
            FrameKind::AssocResponse => "MGT_ASSOCIATION_RESPONSE",
            FrameKind::ReassocRequest => "MGT_REASSOCIATION_REQUEST",
            FrameKind::ReassocResponse => "MGT_REASSOCIATION_RESPONSE",
            FrameKind::ProbeRequest => "MGT_PROBE_REQUEST",
            FrameKind::ProbeResponse => "MGT_PROBE_RESPONSE",
            FrameKind::Beacon => "MGT_BEACON",
            FrameKind::Disassociation => "MGT_DISASSOCIATION",
            FrameKind::Rts => "CTL_RTS",
            FrameKind::Cts => "CTL_CTS",
            FrameKind::Ack => "CTL_ACK",
            FrameKind::CfEnd => "CTL_END",
            FrameKind::Data => "DATA",
            FrameKind::QosData => "QOSDATA",
        };
        write!(f, "{name} ")?;
        match self.kind {
            FrameKind::Ack | FrameKind::Cts => write!(f, "Duration/ID={}us, RA={}", self.duration_us, self.addr1),
            FrameKind::Rts => {
                write!(f, "Duration/ID={}us, RA={}, TA={}", self.duration_us, self.addr1, self.addr2)
            }
            FrameKind::QosData | FrameKind::CfEnd => Ok(()),
            _ => write!(
                f,
                "ToDS={}, FromDS={}, MoreFrag={}, Retry={}, PowerManagement=0, MoreData=0 Duration/ID={}us, DA={}, SA={}, BSSID={}, FragNumber={}, SeqNumber={}",
                u8::from(self.to_ds),
                u8::from(self.from_ds),
                u8::from(self.more_fragments),
                u8::from(self.retry),
                self.duration_us,
                self.destination(),
                self.source(),
                if self.to_ds { self.addr1 } else if self.from_ds { self.addr2 } else { self.addr3 },
                self.fragment,
                self.sequence
            ),
        }
    }
}

/// ns-3's print of a management body (ns-3.40's `Print` of the header rebuilt from its bytes):
/// the header class, the status and AID of a response, then every element in the frame's
/// order, each followed by `" , "` (elements that print nothing too).
pub fn mgmt_body_text(kind: FrameKind, body: &MgmtBody) -> String {
    let mut out = String::with_capacity(256);
    mgmt_body_text_into(&mut out, kind, body, &body.to_bytes());
    out
}

/// [`mgmt_body_text`] appended to `out`, the elements read from `bytes` (the body as sent).
fn mgmt_body_text_into(out: &mut String, kind: FrameKind, body: &MgmtBody, bytes: &[u8]) {
    use std::fmt::Write as _;
    let class = match kind {
        FrameKind::Beacon | FrameKind::ProbeResponse => "MgtProbeResponseHeader",
        FrameKind::ProbeRequest => "MgtProbeRequestHeader",
        FrameKind::AssocRequest => "MgtAssocRequestHeader",
        FrameKind::ReassocRequest => "MgtReassocRequestHeader",
        FrameKind::AssocResponse | FrameKind::ReassocResponse => "MgtAssocResponseHeader",
        _ => "MgtDisassociationHeader",
    };
    let _ = write!(out, "ns3::{class} (");
    match kind {
        FrameKind::AssocResponse | FrameKind::ReassocResponse => {
            let status = if body.status == 0 { "success" } else { "failure" };
            let _ = write!(out, "status code={status}, aid={}, ", body.aid);
        }
        FrameKind::ReassocRequest => {
            let _ = write!(out, "current AP address={}, ", body.current_ap);
        }
        FrameKind::Disassociation => {
            let _ = write!(out, "reason={})", body.reason);
            return;
        }
        _ => {}
    }
    let mut at = MgmtBody::fixed_size(kind);
    while let (Some(&id), Some(&len)) = (bytes.get(at), bytes.get(at + 1)) {
        let contents = bytes.get(at + 2..at + 2 + usize::from(len)).unwrap_or(&[]);
        super::elements::element_text(out, id, contents);
        out.push_str(" , ");
        at += 2 + usize::from(len);
    }
    out.push(')');
}

/// ns-3's `Packet::Print` of a PSDU, as the Wi-Fi ASCII traces write it: the MAC header, then
/// the LLC/SNAP, IPv4 and transport headers of a data frame or the management body, each
/// followed by a space.
pub fn psdu_text(psdu: &crate::network::Packet) -> String {
    let mut out = String::with_capacity(256);
    psdu_text_into(&mut out, psdu);
    out
}

/// [`psdu_text`] appended to `out` (a trace writer reuses one buffer for every line).
pub fn psdu_text_into(out: &mut String, psdu: &crate::network::Packet) {
    use crate::network::ascii::{packet_summary_into, FirstHeader};
    use std::fmt::Write as _;
    let mut p = psdu.clone();
    let Ok(h) = p.pop_header::<WifiMacHeader>() else {
        let _ = write!(out, "Payload (size={}) ", psdu.len());
        return;
    };
    let _ = p.pop_trailer::<WifiMacTrailer>();
    let _ = write!(out, "ns3::WifiMacHeader ({h}) ");
    if p.is_empty() {
        return;
    }
    if h.kind.is_data() && h.fragment == 0 {
        packet_summary_into(out, FirstHeader::Llc, &p);
    } else if h.kind.is_management() {
        let bytes = p.to_bytes();
        match MgmtBody::parse(h.kind, &bytes) {
            Ok(body) => mgmt_body_text_into(out, h.kind, &body, &bytes),
            Err(_) => {
                let _ = write!(out, "Payload (size={})", p.len());
            }
        }
    } else {
        let _ = write!(out, "Payload (size={})", p.len());
    }
    out.push(' ');
}

/// The FCS after the frame body. Written as zero in the simulation; captures compute it
/// ([`fcs_of`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WifiMacTrailer {
    /// The FCS value carried (0 unless computed).
    pub fcs: u32,
}

impl Trailer for WifiMacTrailer {
    fn serialized_size(&self) -> usize {
        4
    }
    fn serialize(&self, b: &mut [u8]) {
        b[..4].copy_from_slice(&self.fcs.to_le_bytes());
    }
    fn deserialize(b: &[u8]) -> Result<(Self, usize), HeaderError> {
        HeaderError::need("WifiMacTrailer", 4, b)?;
        let n = b.len();
        Ok((WifiMacTrailer { fcs: u32::from_le_bytes([b[n - 4], b[n - 3], b[n - 2], b[n - 1]]) }, 4))
    }
}

/// ns-3 `WifiMacTrailer::Print`.
impl fmt::Display for WifiMacTrailer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "fcs={}", self.fcs)
    }
}

/// The IEEE CRC-32 of an MPDU (header and body, without its FCS field): what a capture writes
/// in the last four bytes.
pub fn fcs_of(mpdu_without_fcs: &[u8]) -> u32 {
    let mut c = Crc32::default();
    c.add_bytes(mpdu_without_fcs);
    c.finish()
}

// ---------------------------------------------------------------------------------------------
// Management bodies

/// Element ids of the information elements used.
pub mod element {
    /// SSID.
    pub const SSID: u8 = 0;
    /// Supported Rates (the first eight).
    pub const SUPPORTED_RATES: u8 = 1;
    /// DS Parameter Set (the channel, at 2.4 GHz).
    pub const DS_PARAMETER_SET: u8 = 3;
    /// EDCA Parameter Set.
    pub const EDCA_PARAMETER_SET: u8 = 12;
    /// ERP Information.
    pub const ERP_INFORMATION: u8 = 42;
    /// HT Capabilities.
    pub const HT_CAPABILITIES: u8 = 45;
    /// Extended Supported Rates (the rates beyond eight).
    pub const EXTENDED_SUPPORTED_RATES: u8 = 50;
    /// HT Operation.
    pub const HT_OPERATION: u8 = 61;
    /// Extended Capabilities.
    pub const EXTENDED_CAPABILITIES: u8 = 127;
    /// VHT Capabilities.
    pub const VHT_CAPABILITIES: u8 = 191;
    /// VHT Operation.
    pub const VHT_OPERATION: u8 = 192;
    /// Element ID Extension (HE Capabilities 35, HE Operation 36 follow as the first byte).
    pub const EXTENSION: u8 = 255;
}

/// Capability information: ESS (an AP's BSS) or IBSS.
pub mod capability {
    /// The BSS has an AP.
    pub const ESS: u16 = 0x0001;
    /// An independent (ad hoc) BSS.
    pub const IBSS: u16 = 0x0002;
    /// Short preamble supported.
    pub const SHORT_PREAMBLE: u16 = 0x0020;
    /// Short slot time in use.
    pub const SHORT_SLOT: u16 = 0x0400;
}

/// A rate of the Supported Rates element: units of 500 kb/s, top bit set for basic rates.
pub fn rate_octet(mode: WifiMode, basic: bool) -> u8 {
    let units = (mode.nominal_data_rate() / 500_000).min(0x7f) as u8;
    units | if basic { 0x80 } else { 0 }
}

/// The body of a management frame, in the fields each kind carries.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MgmtBody {
    /// Which frame this body belongs to (decides the fixed fields).
    pub kind: Option<FrameKind>,
    /// TSF timestamp (µs; beacon, probe response).
    pub timestamp_us: u64,
    /// Beacon interval (TU of 1024 µs; beacon, probe response).
    pub beacon_interval_tu: u16,
    /// Capability information.
    pub capability: u16,
    /// Listen interval (association requests).
    pub listen_interval: u16,
    /// Status code (association responses; 0 = success).
    pub status: u16,
    /// Association id (association responses).
    pub aid: u16,
    /// Reason code (disassociation).
    pub reason: u16,
    /// The current AP (reassociation requests).
    pub current_ap: Mac48Address,
    /// SSID (beacon, probe, association request); `None` = not carried.
    pub ssid: Option<String>,
    /// Supported rates, as octets ([`rate_octet`]).
    pub rates: Vec<u8>,
    /// DS parameter set: the channel (beacon, probe response).
    pub channel: Option<u8>,
    /// ERP Information (an ERP AP's beacons and probe responses).
    pub erp: Option<u8>,
    /// A byte ns-3 appends to the Extended Supported Rates of HT, VHT and HE stations (0, its
    /// BSS membership selector; Wireshark shows it as an unknown rate).
    pub rate_selector: Option<u8>,
    /// The other elements, in order: (element id, contents).
    pub elements: Vec<(u8, Vec<u8>)>,
}

impl MgmtBody {
    /// A body for `kind` with every field zero.
    pub fn new(kind: FrameKind) -> MgmtBody {
        MgmtBody { kind: Some(kind), ..MgmtBody::default() }
    }

    fn fixed_size(kind: FrameKind) -> usize {
        match kind {
            FrameKind::Beacon | FrameKind::ProbeResponse => 12,
            FrameKind::AssocRequest => 4,
            FrameKind::ReassocRequest => 10,
            FrameKind::AssocResponse | FrameKind::ReassocResponse => 6,
            FrameKind::Disassociation => 2,
            _ => 0,
        }
    }

    fn carries_elements(kind: FrameKind) -> bool {
        kind != FrameKind::Disassociation
    }

    /// Parses a body of a frame of `kind` (the header says which).
    pub fn parse(kind: FrameKind, b: &[u8]) -> Result<MgmtBody, HeaderError> {
        let fixed = Self::fixed_size(kind);
        HeaderError::need("MgmtBody", fixed, b)?;
        let le16 = |at: usize| u16::from_le_bytes([b[at], b[at + 1]]);
        let mut m = MgmtBody::new(kind);
        match kind {
            FrameKind::Beacon | FrameKind::ProbeResponse => {
                m.timestamp_us = u64::from_le_bytes(b[0..8].try_into().expect("8 bytes"));
                m.beacon_interval_tu = le16(8);
                m.capability = le16(10);
            }
            FrameKind::AssocRequest | FrameKind::ReassocRequest => {
                m.capability = le16(0);
                m.listen_interval = le16(2);
                if kind == FrameKind::ReassocRequest {
                    m.current_ap = Mac48Address([b[4], b[5], b[6], b[7], b[8], b[9]]);
                }
            }
            FrameKind::AssocResponse | FrameKind::ReassocResponse => {
                m.capability = le16(0);
                m.status = le16(2);
                m.aid = le16(4) & 0x3fff;
            }
            FrameKind::Disassociation => m.reason = le16(0),
            _ => {}
        }
        if !Self::carries_elements(kind) {
            return Ok(m);
        }
        let mut at = fixed;
        while at + 2 <= b.len() {
            let (id, len) = (b[at], usize::from(b[at + 1]));
            let Some(v) = b.get(at + 2..at + 2 + len) else {
                return Err(HeaderError::Truncated {
                    header: "MgmtBody",
                    needed: at + 2 + len,
                    available: b.len(),
                });
            };
            match id {
                element::SSID => m.ssid = Some(String::from_utf8_lossy(v).into_owned()),
                element::SUPPORTED_RATES | element::EXTENDED_SUPPORTED_RATES => {
                    for &r in v {
                        if r & 0x7f == 0 {
                            m.rate_selector = Some(r);
                        } else {
                            m.rates.push(r);
                        }
                    }
                }
                element::DS_PARAMETER_SET if len == 1 => m.channel = Some(v[0]),
                element::ERP_INFORMATION if len == 1 => m.erp = Some(v[0]),
                _ => m.elements.push((id, v.to_vec())),
            }
            at += 2 + len;
        }
        Ok(m)
    }

    /// The bytes of the body.
    pub fn to_bytes(&self) -> Vec<u8> {
        let kind = self.kind.unwrap_or(FrameKind::Beacon);
        let mut b = Vec::with_capacity(64);
        match kind {
            FrameKind::Beacon | FrameKind::ProbeResponse => {
                b.extend_from_slice(&self.timestamp_us.to_le_bytes());
                b.extend_from_slice(&self.beacon_interval_tu.to_le_bytes());
                b.extend_from_slice(&self.capability.to_le_bytes());
            }
            FrameKind::AssocRequest | FrameKind::ReassocRequest => {
                b.extend_from_slice(&self.capability.to_le_bytes());
                b.extend_from_slice(&self.listen_interval.to_le_bytes());
                if kind == FrameKind::ReassocRequest {
                    b.extend_from_slice(&self.current_ap.0);
                }
            }
            FrameKind::AssocResponse | FrameKind::ReassocResponse => {
                b.extend_from_slice(&self.capability.to_le_bytes());
                b.extend_from_slice(&self.status.to_le_bytes());
                // The AID alone, bits 14 and 15 clear (as ns-3 and IEEE 802.11-2020 write it).
                b.extend_from_slice(&self.aid.to_le_bytes());
            }
            FrameKind::Disassociation => b.extend_from_slice(&self.reason.to_le_bytes()),
            _ => {}
        }
        if !Self::carries_elements(kind) {
            return b;
        }
        if let Some(ssid) = &self.ssid {
            let s = &ssid.as_bytes()[..ssid.len().min(32)];
            b.extend_from_slice(&[element::SSID, s.len() as u8]);
            b.extend_from_slice(s);
        }
        let (basic, extended) = self.rates.split_at(self.rates.len().min(8));
        if !basic.is_empty() {
            b.extend_from_slice(&[element::SUPPORTED_RATES, basic.len() as u8]);
            b.extend_from_slice(basic);
        }
        if let Some(ch) = self.channel {
            b.extend_from_slice(&[element::DS_PARAMETER_SET, 1, ch]);
        }
        if let Some(erp) = self.erp {
            b.extend_from_slice(&[element::ERP_INFORMATION, 1, erp]);
        }
        let selector = usize::from(self.rate_selector.is_some());
        if !extended.is_empty() || selector > 0 {
            b.extend_from_slice(&[element::EXTENDED_SUPPORTED_RATES, (extended.len() + selector) as u8]);
            b.extend_from_slice(extended);
            b.extend(self.rate_selector);
        }
        for (id, v) in &self.elements {
            b.extend_from_slice(&[*id, v.len().min(255) as u8]);
            b.extend_from_slice(&v[..v.len().min(255)]);
        }
        b
    }
}

// ---------------------------------------------------------------------------------------------
// Radiotap

/// What a capture knows of a frame on the air, for its radiotap header.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadiotapInfo {
    /// How it was sent.
    pub tx: TxVector,
    /// Channel centre frequency (MHz).
    pub frequency_mhz: u16,
    /// Received signal (dBm), for received frames.
    pub signal_dbm: Option<f64>,
    /// Noise (dBm), for received frames.
    pub noise_dbm: Option<f64>,
}

/// The radiotap header (version 0) for a frame whose bytes include the FCS: Flags (FCS at end,
/// short preamble), Rate for non-HT modes, Channel, antenna signal and noise when known, and the
/// MCS field (HT) or VHT field (VHT). HE frames carry the channel and signal only.
pub fn radiotap_header(info: &RadiotapInfo) -> Vec<u8> {
    const FLAGS: u32 = 1 << 1;
    const RATE: u32 = 1 << 2;
    const CHANNEL: u32 = 1 << 3;
    const SIGNAL: u32 = 1 << 5;
    const NOISE: u32 = 1 << 6;
    const MCS: u32 = 1 << 19;
    const VHT: u32 = 1 << 21;
    let class = info.tx.mode.modulation_class();
    let legacy = matches!(
        class,
        ModulationClass::Dsss | ModulationClass::HrDsss | ModulationClass::ErpOfdm | ModulationClass::Ofdm
    );
    let mut present = FLAGS | CHANNEL;
    let mut b = vec![0u8, 0, 0, 0, 0, 0, 0, 0];
    // Flags: 0x10 = frame includes FCS, 0x02 = short preamble.
    b.push(0x10 | if info.tx.short_preamble { 0x02 } else { 0 });
    if legacy {
        present |= RATE;
        b.push((info.tx.data_rate().unwrap_or(0) / 500_000).min(255) as u8);
    }
    while b.len() % 2 != 0 {
        b.push(0);
    }
    b.extend_from_slice(&info.frequency_mhz.to_le_bytes());
    let spectrum: u16 = if info.frequency_mhz < 3000 { 0x0080 } else { 0x0100 };
    let modulation: u16 = match class {
        ModulationClass::Dsss | ModulationClass::HrDsss => 0x0020,
        ModulationClass::ErpOfdm => 0x0400,
        _ => 0x0040,
    };
    b.extend_from_slice(&(spectrum | modulation).to_le_bytes());
    let dbm = |x: f64| x.round().clamp(-128.0, 127.0) as i8 as u8;
    if let Some(s) = info.signal_dbm {
        present |= SIGNAL;
        b.push(dbm(s));
    }
    if let Some(n) = info.noise_dbm {
        present |= NOISE;
        b.push(dbm(n));
    }
    match class {
        ModulationClass::Ht => {
            present |= MCS;
            // known: bandwidth, MCS index, guard interval; flags: 40 MHz, short GI.
            let flags = u8::from(info.tx.width_mhz >= 40) | (u8::from(info.tx.gi_ns == 400) << 2);
            b.extend_from_slice(&[0x07, flags, info.tx.mode.mcs().unwrap_or(0)]);
        }
        ModulationClass::Vht => {
            present |= VHT;
            while b.len() % 2 != 0 {
                b.push(0);
            }
            // known: guard interval and bandwidth; bandwidth codes 0/1/4/11 for 20/40/80/160.
            b.extend_from_slice(&0x0044u16.to_le_bytes());
            b.push(u8::from(info.tx.gi_ns == 400) << 2);
            b.push(match info.tx.width_mhz {
                40 => 1,
                80 => 4,
                160 => 11,
                _ => 0,
            });
            let mcs_nss = (info.tx.mode.mcs().unwrap_or(0) << 4) | (info.tx.nss & 0x0f);
            b.extend_from_slice(&[mcs_nss, 0, 0, 0, 0, 0, 0, 0]);
        }
        _ => {}
    }
    let len = b.len() as u16;
    b[2..4].copy_from_slice(&len.to_le_bytes());
    b[4..8].copy_from_slice(&present.to_le_bytes());
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mac(n: u64) -> Mac48Address {
        Mac48Address::from_u64(n)
    }

    #[test]
    fn headers_round_trip_with_their_sizes() {
        let mut data = WifiMacHeader::new(FrameKind::QosData, mac(1), mac(2), mac(3));
        data.to_ds = true;
        data.retry = true;
        data.more_fragments = true;
        data.fragment = 3;
        data.sequence = 4095;
        data.tid = 0;
        data.duration_us = 44;
        for h in [
            data,
            WifiMacHeader::new(FrameKind::Beacon, Mac48Address::BROADCAST, mac(5), mac(5)),
            WifiMacHeader::control(FrameKind::Rts, mac(1), Some(mac(2)), 300),
            WifiMacHeader::control(FrameKind::Cts, mac(1), None, 200),
            WifiMacHeader::control(FrameKind::CfEnd, Mac48Address::BROADCAST, Some(mac(2)), 0),
        ] {
            let mut buf = vec![0u8; h.serialized_size()];
            h.serialize(&mut buf);
            let (back, n) = WifiMacHeader::deserialize(&buf).unwrap();
            assert_eq!((back, n), (h, buf.len()));
        }
        assert_eq!(data.source(), mac(2));
        assert_eq!(data.destination(), mac(3));
    }

    #[test]
    fn management_bodies_round_trip() {
        let mut beacon = MgmtBody::new(FrameKind::Beacon);
        beacon.timestamp_us = 123_456;
        beacon.beacon_interval_tu = 100;
        beacon.capability = capability::ESS;
        beacon.ssid = Some("wifi-default".into());
        beacon.rates = vec![0x82, 0x84, 0x8b, 0x96, 12, 18, 24, 36, 48, 72, 96, 108];
        beacon.channel = Some(1);
        let mut resp = MgmtBody::new(FrameKind::AssocResponse);
        resp.status = 0;
        resp.aid = 7;
        resp.rates = vec![0x82];
        let mut disassoc = MgmtBody::new(FrameKind::Disassociation);
        disassoc.reason = 8;
        for body in [beacon, resp, disassoc] {
            let bytes = body.to_bytes();
            assert_eq!(MgmtBody::parse(body.kind.unwrap(), &bytes).unwrap(), body);
        }
        assert!(MgmtBody::parse(FrameKind::Beacon, &[0; 5]).is_err());
        assert!(
            MgmtBody::parse(FrameKind::ProbeRequest, &[0, 9, b'a']).is_err(),
            "element overruns the body"
        );
    }

    #[test]
    fn management_bodies_print_as_ns3() {
        let mut b = MgmtBody::new(FrameKind::Beacon);
        b.ssid = Some("wifi-default".into());
        b.rates = vec![0x82, 0x84, 0x0b, 0x16, 0x8c, 108];
        b.channel = Some(1);
        assert_eq!(
            mgmt_body_text(FrameKind::Beacon, &b),
            "ns3::MgtProbeResponseHeader (ssid=wifi-default , rates=[*1mbs *2mbs 5mbs 11mbs *6mbs 54mbs] ,  , )"
        );
        let mut r = MgmtBody::new(FrameKind::AssocResponse);
        (r.status, r.aid, r.rates) = (0, 2, vec![0x82]);
        assert_eq!(
            mgmt_body_text(FrameKind::AssocResponse, &r),
            "ns3::MgtAssocResponseHeader (status code=success, aid=2, rates=[*1mbs] , )"
        );
        let mut q = MgmtBody::new(FrameKind::ReassocRequest);
        (q.ssid, q.current_ap) = (Some(String::new()), Mac48Address::from_u64(2));
        assert_eq!(
            mgmt_body_text(FrameKind::ReassocRequest, &q),
            "ns3::MgtReassocRequestHeader (current AP address=00:00:00:00:00:02, ssid= , )"
        );
    }

    #[test]
    fn radiotap_fields_are_aligned() {
        let info = RadiotapInfo {
            tx: TxVector::new(WifiMode::DSSS_1MBPS, 22),
            frequency_mhz: 2412,
            signal_dbm: Some(-60.4),
            noise_dbm: Some(-94.0),
        };
        let h = radiotap_header(&info);
        // version, pad, len 16, present flags|rate|channel|signal|noise
        assert_eq!(&h[..8], &[0, 0, 16, 0, 0x6e, 0, 0, 0]);
        assert_eq!(&h[8..], &[0x10, 2, 0x6c, 0x09, 0xa0, 0x00, (-60i8) as u8, (-94i8) as u8]);
        let ht = RadiotapInfo {
            tx: TxVector::new("HtMcs7".parse().unwrap(), 20),
            signal_dbm: None,
            noise_dbm: None,
            ..info
        };
        let h = radiotap_header(&ht);
        assert_eq!(u16::from_le_bytes([h[2], h[3]]) as usize, h.len());
        assert_eq!(&h[h.len() - 3..], &[0x07, 0, 7]);
    }
}
