//! `ns3::LtePdcp` (3GPP TS 36.323): one entity per data radio bearer and end, between the layer
//! above (IP, or a test source) and the RLC. A PDU is the SDU behind the 2-byte header of a
//! data PDU with a 12-bit sequence number (D/C 1, SN counting from 0 and wrapping at 4096); as in
//! ns-3 there is no ciphering, header compression, reordering or duplicate discard. `TxPDU`
//! and `RxPDU` (with the delay since the PDU was sent, carried as a packet tag as ns-3's
//! `PdcpTag`) feed the PDCP statistics IoD-Sim writes.

use super::rlc::{self, SduSink};
use crate::network::headers::{Header, HeaderError};
use crate::network::Packet;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, Object, ObjectId, ObjectType, Simulation, Time, TracedCallback};

/// Sequence numbers are 12 bits.
const SN_MODULUS: u16 = 4096;

/// The PDCP data PDU header with a 12-bit sequence number (TS 36.323 §6.2.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PdcpHeader {
    /// Sequence number.
    pub sn: u16,
}

impl Header for PdcpHeader {
    fn serialized_size(&self) -> usize {
        2
    }
    fn serialize(&self, buf: &mut [u8]) {
        buf[0] = 0x80 | ((self.sn >> 8) as u8 & 0x0f);
        buf[1] = self.sn as u8;
    }
    fn deserialize(buf: &[u8]) -> Result<(PdcpHeader, usize), HeaderError> {
        if buf.len() < 2 {
            return Err(HeaderError::Truncated { header: "PdcpHeader", needed: 2, available: buf.len() });
        }
        if buf[0] & 0x80 == 0 {
            let reason = "1 (data; control PDUs are not built)";
            return Err(HeaderError::Invalid { header: "PdcpHeader", field: "D/C", value: 0, reason });
        }
        Ok((PdcpHeader { sn: (u16::from(buf[0] & 0x0f) << 8) | u16::from(buf[1]) }, 2))
    }
}

/// When a PDU was sent (ns-3 `PdcpTag`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct PdcpTag(Time);

/// A PDCP entity.
#[derive(Debug, Default)]
pub struct LtePdcp {
    pub(crate) rnti: u16,
    pub(crate) lcid: u8,
    pub(crate) rlc: Option<ObjectId>,
    /// Where received SDUs go.
    pub upper: Option<(SduSink, ObjectId)>,
    /// The UE's IMSI, the cell, and whether this end sends the downlink (the eNB's), for the
    /// statistics.
    pub(crate) imsi: u64,
    pub(crate) cell: u16,
    pub(crate) at_enb: bool,
    pub(crate) stats: Option<std::rc::Rc<std::cell::RefCell<super::stats::RadioBearerStatsCalculator>>>,
    next_sn: u16,
    tx_pdu: TracedCallback<(u16, u8, u32)>,
    rx_pdu: TracedCallback<(u16, u8, u32, u64)>,
}

impl Object for LtePdcp {}

impl ObjectType for LtePdcp {
    const NAME: &'static str = "ns3::LtePdcp";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("PDCP: sequence numbers over the RLC of a data radio bearer (TS 36.323).")
            .group("Lte")
            .trace("TxPDU", "A PDU went to the RLC (RNTI, LCID, bytes).", |p| &mut p.tx_pdu)
            .trace("RxPDU", "A PDU arrived (RNTI, LCID, bytes, delay in ns).", |p| &mut p.rx_pdu)
    }
}
register_type!(LtePdcp);

impl LtePdcp {
    /// The `RxPDU` trace, for typed sinks.
    pub fn rx_pdu_trace(&mut self) -> &mut TracedCallback<(u16, u8, u32, u64)> {
        &mut self.rx_pdu
    }

    /// The `TxPDU` trace, for typed sinks.
    pub fn tx_pdu_trace(&mut self) -> &mut TracedCallback<(u16, u8, u32)> {
        &mut self.tx_pdu
    }
}

/// An SDU from above: header, `TxPDU`, down to the RLC. False when the RLC dropped it.
pub fn transmit(sim: &mut Simulation, pdcp: ObjectId, mut sdu: Packet) -> bool {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<LtePdcp>(pdcp) else { return false };
    let header = PdcpHeader { sn: p.next_sn };
    p.next_sn = (p.next_sn + 1) % SN_MODULUS;
    sdu.push_header(&header);
    sdu.add_packet_tag(PdcpTag(now));
    p.tx_pdu.fire(now, &(p.rnti, p.lcid, sdu.len() as u32));
    if let Some(stats) = &p.stats {
        let key = super::stats::BearerKey { cell: p.cell, imsi: p.imsi, rnti: p.rnti, lcid: p.lcid };
        stats.borrow_mut().tx_pdu(now, p.at_enb, key, sdu.len() as u32);
    }
    let Some(rlc) = p.rlc else { return false };
    rlc::transmit_sdu(sim, rlc, sdu)
}

/// A PDU from the RLC (the RLC's upper sink): `RxPDU`, header off, up.
pub(crate) fn receive(sim: &mut Simulation, pdcp: ObjectId, mut pdu: Packet) {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<LtePdcp>(pdcp) else { return };
    let delay = pdu.remove_packet_tag::<PdcpTag>().map_or(0, |t| (now - t.0).as_nanos().max(0) as u64);
    p.rx_pdu.fire(now, &(p.rnti, p.lcid, pdu.len() as u32, delay));
    if let Some(stats) = &p.stats {
        let key = super::stats::BearerKey { cell: p.cell, imsi: p.imsi, rnti: p.rnti, lcid: p.lcid };
        stats.borrow_mut().rx_pdu(now, !p.at_enb, key, pdu.len() as u32, delay);
    }
    if pdu.pop_header::<PdcpHeader>().is_err() {
        return;
    }
    if let Some((sink, target)) = p.upper {
        sink(sim, target, pdu);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_bits() {
        let h = PdcpHeader { sn: 0xabc };
        let mut buf = [0; 2];
        h.serialize(&mut buf);
        assert_eq!(buf, [0x8a, 0xbc]);
        assert_eq!(PdcpHeader::deserialize(&buf).unwrap(), (h, 2));
        assert!(PdcpHeader::deserialize(&[0x0a, 0xbc]).is_err());
    }
}
