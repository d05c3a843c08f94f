//! What LTE devices send each other: the ideal control messages of ns-3's `LteControlMessage`
//! (DCIs, CQI reports, buffer status reports, HARQ feedback), the MAC PDUs of a transport
//! block, the four kinds of frame a spectrum PHY puts on the air, and the subframe timing
//! constants they follow (3GPP TS 36.211: 14 symbols per 1 ms subframe, the first three for the
//! control region, the last of an uplink subframe for the SRS).

use iodsim_core::Time;

/// Duration of the downlink control region (PCFICH/PDCCH: 3 OFDM symbols), less 1 ns so that
/// the data frame that follows starts on an idle receiver.
pub const DL_CTRL_DURATION: Time = Time::from_nanos(214_286 - 1);
/// Start of the PDSCH after the subframe start.
pub const DL_DATA_DELAY: Time = Time::from_nanos(214_286);
/// Duration of the PDSCH.
pub const DL_DATA_DURATION: Time = Time::from_nanos(785_714 - 1);
/// Duration of the PUSCH (all but the last symbol).
pub const UL_DATA_DURATION: Time = Time::from_nanos(1_000_000 - 71_429 - 1);
/// Start of the SRS (the last symbol) after the subframe start.
pub const UL_SRS_DELAY: Time = Time::from_nanos(1_000_000 - 71_429);
/// Duration of the SRS.
pub const UL_SRS_DURATION: Time = Time::from_nanos(71_429 - 1);
/// One subframe (TTI).
pub const TTI: Time = Time::from_millis(1);
/// Subframes between an uplink grant on the PDCCH and the PUSCH it grants (FDD).
pub const UL_PUSCH_TTIS_DELAY: usize = 4;
/// HARQ processes per UE and direction.
pub const HARQ_PROCESSES: usize = 8;
/// Transmissions of one transport block at most (a new one and three retransmissions).
pub const HARQ_MAX_TRANSMISSIONS: u8 = 4;

/// A frame and subframe number (frames from 1, subframes 1 to 10, as ns-3 counts).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SfnSf {
    /// Frame number.
    pub frame: u32,
    /// Subframe number, 1 to 10.
    pub subframe: u32,
}

impl Default for SfnSf {
    fn default() -> Self {
        SfnSf::FIRST
    }
}

impl SfnSf {
    /// The first subframe.
    pub const FIRST: SfnSf = SfnSf { frame: 1, subframe: 1 };

    /// The subframe `n` after this one.
    pub fn plus(self, n: u32) -> SfnSf {
        let index = self.index() + u64::from(n);
        SfnSf { frame: (index / 10) as u32 + 1, subframe: (index % 10) as u32 + 1 }
    }

    /// Subframes since the first one.
    pub fn index(self) -> u64 {
        u64::from(self.frame - 1) * 10 + u64::from(self.subframe - 1)
    }
}

/// A downlink assignment (DCI format 1, resource allocation type 0: a bitmap of groups).
#[derive(Clone, Debug, PartialEq)]
pub struct DlDci {
    /// The UE.
    pub rnti: u16,
    /// Resource block groups, bit `i` for group `i`.
    pub rbg_bitmap: u32,
    /// Transport block size (bytes).
    pub tb_size: u16,
    /// Modulation and coding scheme.
    pub mcs: u8,
    /// New data indicator: true for a new transport block.
    pub ndi: bool,
    /// Redundancy version: 0 for a new block, then 1, 2, 3.
    pub rv: u8,
    /// HARQ process.
    pub harq: u8,
}

impl DlDci {
    /// The resource blocks of the assignment for groups of `rbg_size` blocks.
    pub fn rbs(&self, rbg_size: usize) -> Vec<usize> {
        let mut rbs = Vec::with_capacity(self.rbg_bitmap.count_ones() as usize * rbg_size);
        rbs.extend(self.rb_iter(rbg_size));
        rbs
    }

    /// [`DlDci::rbs`] without a list.
    pub fn rb_iter(&self, rbg_size: usize) -> impl Iterator<Item = usize> + '_ {
        (0..32)
            .filter(|g| self.rbg_bitmap & (1 << g) != 0)
            .flat_map(move |g| g * rbg_size..(g + 1) * rbg_size)
    }
}

/// An uplink grant (DCI format 0: contiguous blocks).
#[derive(Clone, Debug, PartialEq)]
pub struct UlDci {
    /// The UE.
    pub rnti: u16,
    /// First resource block.
    pub rb_start: u16,
    /// Number of resource blocks.
    pub rb_len: u16,
    /// Transport block size (bytes).
    pub tb_size: u16,
    /// Modulation and coding scheme.
    pub mcs: u8,
    /// New data indicator: false for a retransmission of the process's block.
    pub ndi: bool,
    /// HARQ process (implicit in LTE's synchronous uplink HARQ; explicit here).
    pub harq: u8,
}

impl UlDci {
    /// The resource blocks of the grant.
    pub fn rbs(&self) -> Vec<usize> {
        (usize::from(self.rb_start)..usize::from(self.rb_start + self.rb_len)).collect()
    }
}

/// A downlink channel quality report: periodic wideband (P10) or higher-layer configured
/// subband (A30), which ns-3 sends in turn.
#[derive(Clone, Debug, PartialEq)]
pub enum DlCqiReport {
    /// The wideband CQI of UE `rnti`.
    Wideband {
        /// The UE.
        rnti: u16,
        /// Its CQI.
        cqi: u8,
    },
    /// The CQI of each resource block group.
    Subband {
        /// The UE.
        rnti: u16,
        /// CQI per group.
        cqi: Vec<u8>,
    },
}

/// An ideal control message (ns-3 `LteControlMessage`).
#[derive(Clone, Debug, PartialEq)]
pub enum ControlMessage {
    /// A downlink assignment.
    DlDci(DlDci),
    /// An uplink grant.
    UlDci(UlDci),
    /// A downlink CQI report.
    DlCqi(DlCqiReport),
    /// A buffer status report: bytes waiting on the UE's logical channels.
    Bsr {
        /// The UE.
        rnti: u16,
        /// Bytes waiting, per logical channel id.
        bytes: Vec<(u8, u32)>,
    },
    /// The master information block (every frame, in subframe 1).
    Mib,
    /// System information block 1 (subframe 6 of odd frames): the cell's identity and its
    /// cell-selection threshold.
    Sib1 {
        /// The cell.
        cell: u16,
        /// q-RxLevMin, in units of 2 dBm (ns-3: −70, i.e. −140 dBm).
        q_rx_lev_min: i8,
    },
    /// A random access preamble (on the PRACH; carried with the UE's uplink messages).
    RachPreamble {
        /// The preamble (0 to `NumberOfRaPreambles` − 1).
        rap_id: u8,
    },
    /// A random access response: the preambles it answers and the temporary C-RNTIs given.
    Rar {
        /// The RA-RNTI: the subframe the preambles were chosen in, less one.
        ra_rnti: u8,
        /// (preamble, RNTI) per answered preamble.
        entries: Vec<(u8, u16)>,
    },
    /// Downlink HARQ feedback.
    DlHarq {
        /// The UE.
        rnti: u16,
        /// The process.
        harq: u8,
        /// Decoded or not.
        ack: bool,
    },
}

/// A MAC PDU: an RLC PDU of one logical channel in a transport block.
#[derive(Clone, Debug, PartialEq)]
pub struct MacPdu {
    /// The UE.
    pub rnti: u16,
    /// Logical channel.
    pub lcid: u8,
    /// The RLC PDU.
    pub packet: crate::network::Packet,
    /// When the RLC sent it (its delay is measured from here; ns-3's `RlcTag`).
    pub sent: Time,
}

/// What a spectrum PHY transmits (the payload of a spectrum transmission).
#[derive(Clone, Debug, PartialEq)]
pub enum LteFrame {
    /// The downlink control region of cell `cell`.
    DlCtrl {
        /// The sending cell.
        cell: u16,
        /// Its control messages (DCIs).
        messages: Vec<ControlMessage>,
        /// The subframe carries the primary synchronisation signal (subframes 1 and 6), which
        /// every UE on the carrier measures (RSRP, RSRQ).
        pss: bool,
    },
    /// The PDSCH of cell `cell`: every UE's MAC PDUs of the subframe.
    DlData {
        /// The sending cell.
        cell: u16,
        /// The PDUs.
        pdus: Vec<MacPdu>,
    },
    /// A UE's PUSCH (or, without PDUs, its PUCCH: control messages only).
    UlData {
        /// The serving cell.
        cell: u16,
        /// The UE.
        rnti: u16,
        /// The PDUs.
        pdus: Vec<MacPdu>,
        /// Its control messages (CQI, BSR, HARQ feedback).
        messages: Vec<ControlMessage>,
    },
    /// A UE's sounding reference signal.
    UlSrs {
        /// The serving cell.
        cell: u16,
        /// The UE.
        rnti: u16,
    },
}

impl LteFrame {
    /// The cell the frame belongs to.
    pub fn cell(&self) -> u16 {
        match self {
            LteFrame::DlCtrl { cell, .. }
            | LteFrame::DlData { cell, .. }
            | LteFrame::UlData { cell, .. }
            | LteFrame::UlSrs { cell, .. } => *cell,
        }
    }
}

/// A queue that delays what is put in its back by a fixed number of subframes (ns-3's PHY
/// queues of `MacToChannelDelay` and `UL_PUSCH_TTIS_DELAY` slots).
#[derive(Clone, Debug)]
pub struct SlotQueue<T> {
    slots: std::collections::VecDeque<Vec<T>>,
}

impl<T> SlotQueue<T> {
    /// A queue of `delay` (≥ 1) slots.
    pub fn new(delay: usize) -> SlotQueue<T> {
        SlotQueue { slots: (0..delay.max(1)).map(|_| Vec::new()).collect() }
    }

    /// Puts `item` in the last slot: it comes out `delay` subframes from now.
    pub fn push(&mut self, item: T) {
        if let Some(last) = self.slots.back_mut() {
            last.push(item);
        }
    }

    /// Puts `item` in the first slot: it comes out at the next [`SlotQueue::pop`] (ns-3's RACH
    /// preamble, sent as soon as possible).
    pub fn push_first(&mut self, item: T) {
        if let Some(first) = self.slots.front_mut() {
            first.push(item);
        }
    }

    /// Takes the first slot and opens a new last one (once per subframe).
    pub fn pop(&mut self) -> Vec<T> {
        let first = self.slots.pop_front().unwrap_or_default();
        self.slots.push_back(Vec::new());
        first
    }

    /// Removes every item for which `keep` is false.
    pub fn retain(&mut self, mut keep: impl FnMut(&T) -> bool) {
        for s in &mut self.slots {
            s.retain(&mut keep);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subframes_count_from_one() {
        assert_eq!(SfnSf::FIRST.plus(9), SfnSf { frame: 1, subframe: 10 });
        assert_eq!(SfnSf::FIRST.plus(10), SfnSf { frame: 2, subframe: 1 });
        assert_eq!(SfnSf { frame: 3, subframe: 7 }.index(), 26);
    }

    #[test]
    fn a_slot_queue_delays_by_its_length() {
        let mut q = SlotQueue::new(2);
        q.push(1);
        assert!(q.pop().is_empty());
        assert_eq!(q.pop(), vec![1]);
        assert!(q.pop().is_empty());
    }

    #[test]
    fn dci_blocks() {
        let dci = DlDci { rnti: 1, rbg_bitmap: 0b101, tb_size: 10, mcs: 0, ndi: true, rv: 0, harq: 0 };
        assert_eq!(dci.rbs(2), vec![0, 1, 4, 5]);
        let ul = UlDci { rnti: 1, rb_start: 3, rb_len: 2, tb_size: 10, mcs: 0, ndi: true, harq: 0 };
        assert_eq!(ul.rbs(), vec![3, 4]);
    }
}
