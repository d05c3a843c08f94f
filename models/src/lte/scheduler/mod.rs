//! MAC schedulers with the semantics of the FemtoForum MAC scheduler interface ns-3 implements
//! (`ns3::FfMacScheduler`): the eNB MAC gives the scheduler the RLC buffer statuses, CQI
//! reports, buffer status reports and HARQ feedback, and asks it once per subframe for the
//! downlink assignments and uplink grants of a future subframe.
//!
//! What every scheduler shares lives in [`SchedulerCore`]: the UEs' reports, the HARQ processes
//! (8 per UE and direction; a block is retransmitted with the next redundancy version, on its
//! own resource block groups when they are free, at most three times; a downlink process whose
//! feedback never comes is freed after 11 subframes, ns-3's `HARQ_DL_TIMEOUT`), CQI ageing
//! (`CqiTimerThreshold` subframes) and the uplink MCS from the SRS SINR. A scheduler type adds
//! only its policy for new transmissions: [`rr::RrFfMacScheduler`] shares the groups equally
//! among the active flows, round robin; [`pf::PfFfMacScheduler`] gives each group to the UE
//! whose achievable rate there is highest relative to its average throughput.

mod channel_aware;
pub mod metric;
pub mod pf;
pub mod rr;

use super::amc::{cqi_from_spectral_efficiency, dl_tb_size, mcs_from_cqi, ul_tb_size};
use super::messages::{DlCqiReport, DlDci, UlDci, HARQ_MAX_TRANSMISSIONS, HARQ_PROCESSES};
use super::rlc::BufferStatus;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{attr_enum, register_interface, AttrKind, Object, Unit};
use std::collections::BTreeMap;

/// Subframes a downlink HARQ process waits for its feedback before it is freed.
pub const HARQ_DL_TIMEOUT: u32 = 11;

/// Which uplink SINR reports set the uplink MCS (ns-3 `FfMacScheduler::UlCqiFilter`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum UlCqiFilter {
    /// Sounding reference signals.
    #[default]
    Srs,
    /// PUSCH receptions.
    Pusch,
    /// Both.
    All,
}
attr_enum!(UlCqiFilter { Srs => "SRS_UL_CQI", Pusch => "PUSCH_UL_CQI", All => "ALL_UL_CQI" });

/// Where an uplink SINR report comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UlCqiSource {
    /// A sounding reference signal.
    Srs,
    /// A PUSCH reception.
    Pusch,
}

/// The resource block group size of a downlink bandwidth (TS 36.213 Table 7.1.6.1-1).
pub fn rbg_size(dl_bandwidth: u16) -> usize {
    match dl_bandwidth {
        0..=10 => 1,
        11..=26 => 2,
        27..=63 => 3,
        _ => 4,
    }
}

/// A downlink assignment and the bytes it gives each logical channel.
#[derive(Clone, Debug, PartialEq)]
pub struct DlAllocation {
    /// The DCI.
    pub dci: DlDci,
    /// (logical channel, bytes) of a new block; empty for a retransmission (the MAC resends
    /// the process's PDUs).
    pub lcs: Vec<(u8, u32)>,
}

/// HARQ feedback of one process.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HarqInfo {
    /// The UE.
    pub rnti: u16,
    /// The process.
    pub harq: u8,
    /// Decoded or not.
    pub ack: bool,
}

#[derive(Clone, Debug, Default)]
struct DlProcess {
    /// The last DCI of the block in flight (None: the process is free).
    dci: Option<DlDci>,
    transmissions: u8,
    /// Subframes since the last transmission.
    timer: u32,
    /// Waiting for a retransmission opportunity.
    nacked: bool,
}

#[derive(Clone, Debug, Default)]
struct UlProcess {
    dci: Option<UlDci>,
    transmissions: u8,
}

/// What the scheduler knows of one UE.
#[derive(Clone, Debug, Default)]
pub struct UeState {
    dl_buffers: BTreeMap<u8, BufferStatus>,
    /// Wideband CQI and the subframes it stays valid.
    wideband: Option<(u8, u32)>,
    /// Subband CQI per group and the subframes it stays valid.
    subband: Option<(Vec<u8>, u32)>,
    /// Uplink SINR (dB) per resource block and the subframes it stays valid.
    ul_sinr: Option<(Vec<f64>, u32)>,
    /// Bytes waiting at the UE (from its buffer status reports).
    ul_buffer: u32,
    dl_harq: [DlProcess; HARQ_PROCESSES],
    next_dl_harq: u8,
    ul_harq: [UlProcess; HARQ_PROCESSES],
    next_ul_harq: u8,
    /// Average downlink throughput (bytes/s), for the fair schedulers (ns-3 starts it at 1).
    pub(crate) dl_average: f64,
}

impl UeState {
    /// Whether a logical channel has something to send.
    pub fn dl_active_lcs(&self) -> usize {
        self.dl_buffers.values().filter(|b| b.tx_queue + b.retx_queue + b.status_pdu > 0).count()
    }

    /// The wideband CQI (None before the first report).
    pub fn wideband_cqi(&self) -> Option<u8> {
        self.wideband.map(|(c, _)| c)
    }

    /// The subband CQIs (None before the first report).
    pub fn subband_cqi(&self) -> Option<&[u8]> {
        self.subband.as_ref().map(|(c, _)| c.as_slice())
    }

    /// Whether a downlink HARQ process is free.
    pub fn dl_process_free(&self) -> bool {
        self.dl_harq.iter().any(|p| p.dci.is_none())
    }

    /// Bytes waiting at the UE.
    pub fn ul_buffer(&self) -> u32 {
        self.ul_buffer
    }
}

/// The state and settings every scheduler shares.
#[derive(Clone, Debug)]
pub struct SchedulerCore {
    /// Downlink bandwidth (resource blocks).
    pub dl_bandwidth: u16,
    /// Uplink bandwidth (resource blocks).
    pub ul_bandwidth: u16,
    /// HARQ retransmissions on or off (`HarqEnabled`).
    pub harq_enabled: bool,
    /// Subframes a CQI stays valid (`CqiTimerThreshold`).
    pub cqi_timer_threshold: u32,
    /// The uplink SINR reports used (`UlCqiFilter`).
    pub ul_cqi_filter: UlCqiFilter,
    /// The UEs by RNTI.
    pub ues: BTreeMap<u16, UeState>,
}

impl Default for SchedulerCore {
    fn default() -> Self {
        SchedulerCore {
            dl_bandwidth: 25,
            ul_bandwidth: 25,
            harq_enabled: true,
            cqi_timer_threshold: 1000,
            ul_cqi_filter: UlCqiFilter::Srs,
            ues: BTreeMap::new(),
        }
    }
}

/// A MAC scheduler (ns-3 `ns3::FfMacScheduler`).
pub trait FfMacScheduler: Object {
    /// The shared part.
    fn core(&self) -> &SchedulerCore;
    /// The shared part, mutably.
    fn core_mut(&mut self) -> &mut SchedulerCore;
    /// New downlink blocks on the free groups (`free[g]`), after the retransmissions.
    fn allocate_dl(&mut self, free: &mut [bool], out: &mut Vec<DlAllocation>);
    /// New uplink grants on the free blocks, after the retransmissions.
    fn allocate_ul(&mut self, free: &mut [bool], out: &mut Vec<UlDci>);
}

fn describe_scheduler(t: TypeBuilder<dyn FfMacScheduler>) -> TypeBuilder<dyn FfMacScheduler> {
    t.help("Chooses the downlink assignments and uplink grants of each subframe.")
        .group("Lte")
        .attr(
            "HarqEnabled",
            "Whether blocks that fail are retransmitted.",
            AttrKind::Bool,
            true,
            |s| s.core().harq_enabled,
            |s, v| s.core_mut().harq_enabled = v,
        )
        .attr(
            "CqiTimerThreshold",
            "Subframes a CQI report stays valid.",
            AttrKind::uint32(Unit::Dimensionless),
            1000u32,
            |s| s.core().cqi_timer_threshold,
            |s, v| s.core_mut().cqi_timer_threshold = v,
        )
        .attr(
            "UlCqiFilter",
            "Which uplink SINR reports set the uplink MCS.",
            UlCqiFilter::kind(),
            UlCqiFilter::Srs,
            |s| s.core().ul_cqi_filter,
            |s, v| s.core_mut().ul_cqi_filter = v,
        )
}
register_interface!(dyn FfMacScheduler, "ns3::FfMacScheduler", describe_scheduler);

impl SchedulerCore {
    /// The resource block group size of the cell.
    pub fn rbg_size(&self) -> usize {
        rbg_size(self.dl_bandwidth)
    }

    /// Full groups of the downlink (a partial last group is not scheduled, as ns-3).
    pub fn rbg_count(&self) -> usize {
        usize::from(self.dl_bandwidth) / self.rbg_size()
    }

    /// A UE was admitted.
    pub fn add_ue(&mut self, rnti: u16) {
        self.ues.entry(rnti).or_insert_with(|| UeState { dl_average: 1.0, ..UeState::default() });
    }

    /// A UE left.
    pub fn remove_ue(&mut self, rnti: u16) {
        self.ues.remove(&rnti);
    }

    /// A downlink RLC buffer status.
    pub fn dl_rlc_buffer(&mut self, rnti: u16, lcid: u8, status: BufferStatus) {
        if let Some(ue) = self.ues.get_mut(&rnti) {
            ue.dl_buffers.insert(lcid, status);
        }
    }

    /// A downlink CQI report.
    pub fn dl_cqi(&mut self, report: &DlCqiReport) {
        let t = self.cqi_timer_threshold;
        match report {
            DlCqiReport::Wideband { rnti, cqi } => {
                if let Some(ue) = self.ues.get_mut(rnti) {
                    ue.wideband = Some((*cqi, t));
                }
            }
            DlCqiReport::Subband { rnti, cqi } => {
                if let Some(ue) = self.ues.get_mut(rnti) {
                    ue.subband = Some((cqi.clone(), t));
                }
            }
        }
    }

    /// An uplink SINR report (dB per resource block).
    pub fn ul_cqi(&mut self, rnti: u16, source: UlCqiSource, sinr_db: &[f64]) {
        let wanted = match (self.ul_cqi_filter, source) {
            (UlCqiFilter::All, _) => true,
            (UlCqiFilter::Srs, s) => s == UlCqiSource::Srs,
            (UlCqiFilter::Pusch, s) => s == UlCqiSource::Pusch,
        };
        let t = self.cqi_timer_threshold;
        if let (true, Some(ue)) = (wanted, self.ues.get_mut(&rnti)) {
            let mut sinr = ue.ul_sinr.take().map(|(s, _)| s).unwrap_or_default();
            sinr.resize(usize::from(self.ul_bandwidth), f64::NEG_INFINITY);
            match source {
                // An SRS spans the band: it replaces the whole map.
                UlCqiSource::Srs => {
                    for (s, &v) in sinr.iter_mut().zip(sinr_db) {
                        *s = v;
                    }
                }
                // A PUSCH report updates the blocks that carried data.
                UlCqiSource::Pusch => {
                    for (s, &v) in sinr.iter_mut().zip(sinr_db) {
                        if v.is_finite() {
                            *s = v;
                        }
                    }
                }
            }
            ue.ul_sinr = Some((sinr, t));
        }
    }

    /// A buffer status report: `bytes` waiting at the UE.
    pub fn ul_bsr(&mut self, rnti: u16, bytes: u32) {
        if let Some(ue) = self.ues.get_mut(&rnti) {
            ue.ul_buffer = bytes;
        }
    }

    /// One subframe passes for the CQI and HARQ timers.
    fn age(&mut self) {
        for ue in self.ues.values_mut() {
            for timer in [ue.wideband.as_mut().map(|w| &mut w.1), ue.subband.as_mut().map(|s| &mut s.1)]
                .into_iter()
                .flatten()
            {
                *timer = timer.saturating_sub(1);
            }
            if ue.wideband.is_some_and(|(_, t)| t == 0) {
                ue.wideband = None;
            }
            if ue.subband.as_ref().is_some_and(|(_, t)| *t == 0) {
                ue.subband = None;
            }
            if let Some((_, t)) = &mut ue.ul_sinr {
                *t = t.saturating_sub(1);
                if *t == 0 {
                    ue.ul_sinr = None;
                }
            }
            for p in ue.dl_harq.iter_mut().filter(|p| p.dci.is_some()) {
                p.timer += 1;
                if p.timer >= HARQ_DL_TIMEOUT && !p.nacked {
                    *p = DlProcess::default();
                }
            }
        }
    }

    /// The MCS of a downlink block for `rnti` (MCS 0 before any CQI).
    pub fn dl_mcs(&self, rnti: u16) -> u8 {
        self.ues.get(&rnti).and_then(UeState::wideband_cqi).and_then(mcs_from_cqi).unwrap_or(0)
    }

    /// The MCS of an uplink grant on blocks `rbs` for `rnti`: from the lowest SINR of the
    /// blocks by the Shannon gap for a BER of 5e-5 (ns-3's uplink AMC); `None` when out of
    /// range; MCS 0 before any report.
    pub fn ul_mcs(&self, rnti: u16, rbs: std::ops::Range<usize>) -> Option<u8> {
        let Some((sinr, _)) = self.ues.get(&rnti).and_then(|u| u.ul_sinr.as_ref()) else {
            return Some(0);
        };
        let min = sinr.get(rbs)?.iter().copied().fold(f64::INFINITY, f64::min);
        let gap = -(5.0f64 * 0.00005).ln() / 1.5;
        let s = (1.0 + 10f64.powf(min / 10.0) / gap).log2();
        let cqi = cqi_from_spectral_efficiency(s);
        (cqi > 0).then(|| mcs_from_cqi(cqi)).flatten()
    }

    /// Books a new downlink block for `rnti` at `mcs` on groups `bitmap`: a free process, the
    /// DCI, the bytes per active logical channel (the RLC's buffer less ns-3's 2-byte header
    /// estimate). `None` when no process is free.
    pub fn new_dl_block(&mut self, rnti: u16, bitmap: u32, groups: usize, mcs: u8) -> Option<DlAllocation> {
        let rbg_size = self.rbg_size();
        let tb_bits = dl_tb_size(mcs, (groups * rbg_size) as u16)?;
        let ue = self.ues.get_mut(&rnti)?;
        let harq = (0..HARQ_PROCESSES as u8)
            .map(|k| (ue.next_dl_harq + k) % HARQ_PROCESSES as u8)
            .find(|&h| ue.dl_harq[usize::from(h)].dci.is_none())?;
        ue.next_dl_harq = (harq + 1) % HARQ_PROCESSES as u8;
        let tb_size = (tb_bits / 8) as u16;
        let active: Vec<u8> = ue
            .dl_buffers
            .iter()
            .filter(|(_, b)| b.tx_queue + b.retx_queue + b.status_pdu > 0)
            .map(|(&l, _)| l)
            .collect();
        let per_lc = u32::from(tb_size) / active.len().max(1) as u32;
        let mut lcs = Vec::with_capacity(active.len());
        for lcid in active {
            if let Some(b) = ue.dl_buffers.get_mut(&lcid) {
                consume_dl_buffer(b, lcid, per_lc);
            }
            lcs.push((lcid, per_lc));
        }
        let dci = DlDci { rnti, rbg_bitmap: bitmap, tb_size, mcs, ndi: true, rv: 0, harq };
        if self.harq_enabled {
            ue.dl_harq[usize::from(harq)] =
                DlProcess { dci: Some(dci.clone()), transmissions: 1, timer: 0, nacked: false };
        }
        Some(DlAllocation { dci, lcs })
    }

    /// Books a new uplink grant for `rnti` on `rb_len` blocks from `rb_start`: `None` when the
    /// channel is out of range there.
    pub fn new_ul_grant(&mut self, rnti: u16, rb_start: u16, rb_len: u16) -> Option<UlDci> {
        let range = usize::from(rb_start)..usize::from(rb_start + rb_len);
        let mcs = self.ul_mcs(rnti, range)?;
        let tb_size = (ul_tb_size(mcs, rb_len)? / 8) as u16;
        let harq_enabled = self.harq_enabled;
        let ue = self.ues.get_mut(&rnti)?;
        let harq = ue.next_ul_harq;
        ue.next_ul_harq = (harq + 1) % HARQ_PROCESSES as u8;
        ue.ul_buffer = ue.ul_buffer.saturating_sub(u32::from(tb_size));
        let dci = UlDci { rnti, rb_start, rb_len, tb_size, mcs, ndi: true, harq };
        if harq_enabled {
            ue.ul_harq[usize::from(harq)] = UlProcess { dci: Some(dci.clone()), transmissions: 1 };
        }
        Some(dci)
    }
}

/// ns-3's accounting of what a transmission opportunity takes from an RLC buffer: a status PDU
/// first, then retransmissions, then new data less a 2-byte header (4 on SRB1).
fn consume_dl_buffer(b: &mut BufferStatus, lcid: u8, bytes: u32) {
    if b.status_pdu > 0 && bytes >= b.status_pdu {
        b.status_pdu = 0;
    } else if b.retx_queue > 0 && bytes >= b.retx_queue {
        b.retx_queue = 0;
    } else if b.tx_queue > 0 {
        let overhead = if lcid == 1 { 4 } else { 2 };
        b.tx_queue = b.tx_queue.saturating_sub(bytes.saturating_sub(overhead));
    }
}

/// The downlink assignments of a subframe: HARQ feedback first, retransmissions on their own
/// groups when free (else on as many other free groups), then the scheduler's new blocks.
pub fn dl_trigger(s: &mut dyn FfMacScheduler, feedback: &[HarqInfo]) -> Vec<DlAllocation> {
    let core = s.core_mut();
    core.age();
    for f in feedback {
        let Some(p) = core.ues.get_mut(&f.rnti).map(|u| &mut u.dl_harq[usize::from(f.harq)]) else {
            continue;
        };
        if f.ack || p.transmissions >= HARQ_MAX_TRANSMISSIONS {
            *p = DlProcess::default();
        } else if p.dci.is_some() {
            p.nacked = true;
        }
    }
    let groups = core.rbg_count();
    let mut free = vec![true; groups];
    let mut out = Vec::new();
    for ue in core.ues.values_mut() {
        for p in ue.dl_harq.iter_mut().filter(|p| p.nacked) {
            let Some(dci) = p.dci.clone() else { continue };
            let Some(bitmap) = take_groups(&mut free, dci.rbg_bitmap) else { continue };
            let retx = DlDci { rbg_bitmap: bitmap, ndi: false, rv: dci.rv + 1, ..dci };
            p.dci = Some(retx.clone());
            p.transmissions += 1;
            p.timer = 0;
            p.nacked = false;
            out.push(DlAllocation { dci: retx, lcs: Vec::new() });
        }
    }
    s.allocate_dl(&mut free, &mut out);
    out
}

/// The groups `bitmap` if all free, else as many other free groups; marks them taken.
fn take_groups(free: &mut [bool], bitmap: u32) -> Option<u32> {
    let wanted: Vec<usize> = (0..free.len()).filter(|g| bitmap & (1 << g) != 0).collect();
    let chosen: Vec<usize> = if wanted.iter().all(|&g| free[g]) {
        wanted
    } else {
        let others: Vec<usize> = (0..free.len()).filter(|&g| free[g]).take(wanted.len()).collect();
        if others.len() < wanted.len() {
            return None;
        }
        others
    };
    let mut out = 0;
    for g in chosen {
        free[g] = false;
        out |= 1 << g;
    }
    Some(out)
}

/// The uplink grants of a subframe: HARQ feedback first (a failed block is retransmitted on
/// its blocks when they are free), then the scheduler's new grants.
pub fn ul_trigger(s: &mut dyn FfMacScheduler, feedback: &[HarqInfo]) -> Vec<UlDci> {
    let core = s.core_mut();
    let mut free = vec![true; usize::from(core.ul_bandwidth)];
    let mut out = Vec::new();
    for f in feedback {
        let Some(p) = core.ues.get_mut(&f.rnti).map(|u| &mut u.ul_harq[usize::from(f.harq)]) else {
            continue;
        };
        if f.ack || p.transmissions >= HARQ_MAX_TRANSMISSIONS {
            *p = UlProcess::default();
            continue;
        }
        let Some(dci) = p.dci.clone() else { continue };
        let rbs = dci.rbs();
        if rbs.iter().any(|&r| !free.get(r).copied().unwrap_or(false)) {
            continue;
        }
        rbs.iter().for_each(|&r| free[r] = false);
        p.transmissions += 1;
        out.push(UlDci { ndi: false, ..dci });
    }
    s.allocate_ul(&mut free, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn group_sizes_follow_the_standard() {
        assert_eq!([6, 15, 25, 50, 75, 100].map(rbg_size), [1, 2, 2, 3, 4, 4]);
        let core = SchedulerCore::default();
        assert_eq!(core.rbg_count(), 12);
    }

    #[test]
    fn ul_mcs_from_srs_sinr() {
        let mut core = SchedulerCore::default();
        core.add_ue(1);
        assert_eq!(core.ul_mcs(1, 0..25), Some(0));
        core.ul_cqi(1, UlCqiSource::Srs, &[40.0; 25]);
        assert_eq!(core.ul_mcs(1, 0..25), Some(28));
        core.ul_cqi(1, UlCqiSource::Pusch, &[-20.0; 25]);
        assert_eq!(core.ul_mcs(1, 0..25), Some(28), "the SRS filter ignores PUSCH reports");
        core.ul_cqi(1, UlCqiSource::Srs, &[-20.0; 25]);
        assert_eq!(core.ul_mcs(1, 0..25), None);
    }
}
