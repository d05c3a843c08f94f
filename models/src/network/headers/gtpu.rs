//! The GTP-U header (3GPP TS 29.281 §5.1): what the EPC's S1-U and S5 tunnels put in front of
//! a user's IPv4 packet, inside UDP port 2152.

use super::{be16, Header, HeaderError};
use std::fmt;

/// The UDP port of GTP-U.
pub const GTPU_PORT: u16 = 2152;

/// A GTP-U header as ns-3's EPC writes it: version 1, protocol type GTP, the sequence number
/// and N-PDU number fields present (so 12 bytes), message type 255 (G-PDU).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GtpuHeader {
    /// Message type (255: G-PDU, a user packet).
    pub message_type: u8,
    /// Bytes after the first eight: the optional fields and the payload.
    pub length: u16,
    /// The tunnel endpoint identifier (the receiving end's, per bearer).
    pub teid: u32,
    /// Sequence number.
    pub sequence_number: u16,
    /// N-PDU number.
    pub n_pdu_number: u8,
    /// Next extension header type (0: none).
    pub next_extension_type: u8,
}

impl GtpuHeader {
    /// Bytes on the wire.
    pub const SIZE: usize = 12;
    /// The message type of a user packet.
    pub const G_PDU: u8 = 255;

    /// The header of a G-PDU carrying `payload` bytes to tunnel endpoint `teid`.
    pub fn g_pdu(teid: u32, payload: usize) -> GtpuHeader {
        GtpuHeader {
            message_type: Self::G_PDU,
            length: (payload + Self::SIZE - 8) as u16,
            teid,
            sequence_number: 0,
            n_pdu_number: 0,
            next_extension_type: 0,
        }
    }
}

/// Version 1, protocol type 1 (GTP), no extension header, sequence number and N-PDU number
/// present. ns-3 also sets the spare bit (0x08), which TS 29.281 reserves as 0; this does not.
const FLAGS: u8 = 1 << 5 | 1 << 4 | 1 << 1 | 1;

impl Header for GtpuHeader {
    fn serialized_size(&self) -> usize {
        Self::SIZE
    }
    fn serialize(&self, b: &mut [u8]) {
        b[0] = FLAGS;
        b[1] = self.message_type;
        b[2..4].copy_from_slice(&self.length.to_be_bytes());
        b[4..8].copy_from_slice(&self.teid.to_be_bytes());
        b[8..10].copy_from_slice(&self.sequence_number.to_be_bytes());
        b[10] = self.n_pdu_number;
        b[11] = self.next_extension_type;
    }
    fn deserialize(b: &[u8]) -> Result<(Self, usize), HeaderError> {
        HeaderError::need("GtpuHeader", 8, b)?;
        let version = b[0] >> 5;
        if version != 1 {
            return Err(HeaderError::invalid("GtpuHeader", "version", version.into(), "must be 1 (GTPv1)"));
        }
        if b[0] & 0x10 == 0 {
            return Err(HeaderError::invalid("GtpuHeader", "protocol type", 0, "must be 1 (GTP, not GTP')"));
        }
        if b[0] & 0x07 == 0 {
            return Err(HeaderError::invalid(
                "GtpuHeader",
                "flags",
                u64::from(b[0] & 0x07),
                "the optional fields must be present (ns-3's form)",
            ));
        }
        HeaderError::need("GtpuHeader", Self::SIZE, b)?;
        let h = GtpuHeader {
            message_type: b[1],
            length: be16(b, 2),
            teid: u32::from_be_bytes([b[4], b[5], b[6], b[7]]),
            sequence_number: be16(b, 8),
            n_pdu_number: b[10],
            next_extension_type: b[11],
        };
        Ok((h, Self::SIZE))
    }
}

/// ns-3 `GtpuHeader::Print`-like: ` version=1 [GTP] messageType=255 length=... teid=...`.
impl fmt::Display for GtpuHeader {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            " version=1 [GTP] messageType={} length={} teid={} sequenceNumber={} nPduNumber={} nextExtensionType={}",
            self.message_type, self.length, self.teid, self.sequence_number, self.n_pdu_number, self.next_extension_type
        )
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{never_panics, round_trip};
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn g_pdu_bytes() {
        let h = GtpuHeader::g_pdu(0x0102_0304, 84);
        let mut b = [0u8; 12];
        h.serialize(&mut b);
        assert_eq!(b, [0x33, 0xff, 0x00, 88, 1, 2, 3, 4, 0, 0, 0, 0]);
        assert_eq!(GtpuHeader::deserialize(&b).unwrap(), (h, 12));
        let mut bad = b;
        bad[0] = 0x53;
        assert!(GtpuHeader::deserialize(&bad).unwrap_err().to_string().contains("version"));
    }

    proptest! {
        #[test]
        fn gtpu_round_trips(teid in any::<u32>(), len in any::<u16>(), seq in any::<u16>(), n in any::<u8>()) {
            let h = GtpuHeader { message_type: 255, length: len, teid, sequence_number: seq, n_pdu_number: n, next_extension_type: 0 };
            round_trip(&h)?;
        }

        #[test]
        fn gtpu_parse_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..20)) {
            never_panics::<GtpuHeader>(&bytes);
        }
    }
}
