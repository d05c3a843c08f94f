//! The RLC (3GPP TS 36.322) entities of a radio bearer: ns-3's saturation mode
//! (`ns3::LteRlcSm`: a source that always has data, filling every transmission opportunity
//! with one PDU, and a sink that counts what arrives and its delay, the workload of ns-3's
//! scheduler test suites) and the unacknowledged mode's protocol machine ([`um`]: segmentation,
//! concatenation, reordering, t-Reordering), sans I/O.

pub mod um;

use super::messages::MacPdu;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, Object, ObjectType, Time, TracedCallback};

/// What an RLC entity has waiting, as the MAC reports it to the scheduler.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct BufferStatus {
    /// Bytes of new data.
    pub tx_queue: u32,
    /// Bytes of retransmissions.
    pub retx_queue: u32,
    /// Bytes of status PDUs.
    pub status_pdu: u32,
}

/// The saturation-mode RLC of one logical channel at one end.
#[derive(Debug, Default)]
pub struct LteRlcSm {
    rnti: u16,
    lcid: u8,
    tx_pdu: TracedCallback<(u16, u8, u32)>,
    rx_pdu: TracedCallback<(u16, u8, u32, u64)>,
}

impl Object for LteRlcSm {}

impl ObjectType for LteRlcSm {
    const NAME: &'static str = "ns3::LteRlcSm";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("RLC saturation mode: always data to send, PDUs counted on arrival.")
            .group("Lte")
            .trace("TxPDU", "A PDU went to the MAC (RNTI, LCID, bytes).", |r| &mut r.tx_pdu)
            .trace("RxPDU", "A PDU arrived (RNTI, LCID, bytes, delay in ns).", |r| &mut r.rx_pdu)
    }
}
register_type!(LteRlcSm);

/// The queue the saturation mode always reports (ns-3's figure).
const SATURATED_QUEUE: u32 = 80_000;

impl LteRlcSm {
    /// The entity of `lcid` of UE `rnti`.
    pub fn new(rnti: u16, lcid: u8) -> LteRlcSm {
        LteRlcSm { rnti, lcid, ..LteRlcSm::default() }
    }

    /// The UE.
    pub fn rnti(&self) -> u16 {
        self.rnti
    }

    /// The logical channel.
    pub fn lcid(&self) -> u8 {
        self.lcid
    }

    /// The `TxPDU` trace, for typed sinks ([`iodsim_core::Simulation::connect_trace`]).
    pub fn tx_pdu_trace(&mut self) -> &mut TracedCallback<(u16, u8, u32)> {
        &mut self.tx_pdu
    }

    /// The `RxPDU` trace (RNTI, LCID, bytes, delay in ns).
    pub fn rx_pdu_trace(&mut self) -> &mut TracedCallback<(u16, u8, u32, u64)> {
        &mut self.rx_pdu
    }

    /// What is waiting: always a full queue.
    pub fn buffer_status(&self) -> BufferStatus {
        BufferStatus { tx_queue: SATURATED_QUEUE, ..BufferStatus::default() }
    }

    /// The MAC offers `bytes` at `now`: one PDU filling them.
    pub fn tx_opportunity(&mut self, now: Time, bytes: u32) -> MacPdu {
        self.tx_pdu.fire(now, &(self.rnti, self.lcid, bytes));
        MacPdu { rnti: self.rnti, lcid: self.lcid, bytes, sent: now }
    }

    /// A PDU arrived at `now`.
    pub fn receive(&mut self, now: Time, pdu: &MacPdu) {
        let delay = (now - pdu.sent).as_nanos().max(0) as u64;
        self.rx_pdu.fire(now, &(self.rnti, self.lcid, pdu.bytes, delay));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_fills_every_opportunity() {
        let mut rlc = LteRlcSm::new(3, 3);
        let pdu = rlc.tx_opportunity(Time::from_millis(2), 277);
        assert_eq!((pdu.rnti, pdu.lcid, pdu.bytes), (3, 3, 277));
        assert_eq!(rlc.buffer_status().tx_queue, 80_000);
    }
}
