//! `ns3::RrFfMacScheduler`: round robin. In the downlink the free resource block groups are
//! shared equally among the active flows (at least one group each), in the uplink the blocks
//! among the UEs with data waiting (at least three each); the UEs that get nothing in a
//! subframe are served first in the next. A UE whose CQI is 0 (out of range) is not served.

use super::{DlAllocation, FfMacScheduler, SchedulerCore};
use crate::lte::messages::UlDci;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, Object, ObjectType};

/// Fewest uplink blocks a grant gets.
const MIN_UL_RBS: usize = 3;

/// The round-robin scheduler.
#[derive(Debug, Default)]
pub struct RrFfMacScheduler {
    core: SchedulerCore,
    /// The UE served first in the next subframe, per direction.
    next_dl: u16,
    next_ul: u16,
}

impl Object for RrFfMacScheduler {}

impl ObjectType for RrFfMacScheduler {
    const NAME: &'static str = "ns3::RrFfMacScheduler";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Round robin: equal shares of the band for the active flows.")
            .group("Lte")
            .parent::<dyn FfMacScheduler>()
            .implements::<dyn FfMacScheduler>(|s| s, |s| s)
    }
}
register_type!(RrFfMacScheduler);

/// `candidates` from the first at or after `start`, cyclically.
pub(crate) fn rotated(candidates: &[u16], start: u16) -> impl Iterator<Item = u16> + '_ {
    let first = candidates.iter().position(|&r| r >= start).unwrap_or(0);
    candidates[first..].iter().chain(&candidates[..first]).copied()
}

impl FfMacScheduler for RrFfMacScheduler {
    fn core(&self) -> &SchedulerCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut SchedulerCore {
        &mut self.core
    }

    fn allocate_dl(&mut self, free: &mut [bool], out: &mut Vec<DlAllocation>) {
        let served: Vec<u16> = out.iter().map(|a| a.dci.rnti).collect();
        let candidates: Vec<u16> = self
            .core
            .ues
            .iter()
            .filter(|(r, u)| {
                u.dl_active_lcs() > 0
                    && u.wideband_cqi() != Some(0)
                    && u.dl_process_free()
                    && !served.contains(r)
            })
            .map(|(&r, _)| r)
            .collect();
        let flows: usize = candidates.iter().map(|r| self.core.ues[r].dl_active_lcs()).sum();
        let available = free.iter().filter(|&&f| f).count();
        if flows == 0 || available == 0 {
            return;
        }
        let per_ue = (available / flows).max(1);
        let order: Vec<u16> = rotated(&candidates, self.next_dl).collect();
        for (k, &rnti) in order.iter().enumerate() {
            let groups: Vec<usize> = (0..free.len()).filter(|&g| free[g]).take(per_ue).collect();
            if groups.is_empty() {
                self.next_dl = rnti;
                return;
            }
            let bitmap = groups.iter().fold(0u32, |m, &g| m | 1 << g);
            let mcs = self.core.dl_mcs(rnti);
            if let Some(a) = self.core.new_dl_block(rnti, bitmap, groups.len(), mcs) {
                groups.iter().for_each(|&g| free[g] = false);
                out.push(a);
            }
            self.next_dl = order.get(k + 1).copied().unwrap_or(order[0]);
        }
    }

    fn allocate_ul(&mut self, free: &mut [bool], out: &mut Vec<UlDci>) {
        round_robin_ul(&mut self.core, &mut self.next_ul, free, out);
    }
}

/// ns-3's uplink policy of the round-robin and proportional-fair schedulers: the free blocks
/// shared among the UEs with data waiting and no retransmission this subframe (at least
/// three blocks each, contiguous), from `next` on; the first UE left out is first next time.
pub(crate) fn round_robin_ul(
    core: &mut SchedulerCore,
    next: &mut u16,
    free: &mut [bool],
    out: &mut Vec<UlDci>,
) {
    let retx: Vec<u16> = out.iter().map(|d| d.rnti).collect();
    let candidates: Vec<u16> =
        core.ues.iter().filter(|(r, u)| u.ul_buffer() > 0 && !retx.contains(r)).map(|(&r, _)| r).collect();
    if candidates.is_empty() {
        return;
    }
    let bandwidth = free.len();
    let per_flow = (bandwidth / (candidates.len() + retx.len())).max(MIN_UL_RBS);
    let order: Vec<u16> = rotated(&candidates, *next).collect();
    let mut at = 0;
    for (k, &rnti) in order.iter().enumerate() {
        // The next run of free blocks, as long as a share or what is left of the band.
        while at < bandwidth && !free[at] {
            at += 1;
        }
        let len = per_flow.min(bandwidth - at);
        if len < MIN_UL_RBS || free[at..at + len].iter().any(|f| !f) {
            *next = rnti;
            return;
        }
        // Blocks of a UE out of range stay unused, as in ns-3.
        if let Some(dci) = core.new_ul_grant(rnti, at as u16, len as u16) {
            out.push(dci);
        }
        free[at..at + len].iter_mut().for_each(|f| *f = false);
        at += len;
        *next = order.get(k + 1).copied().unwrap_or(order[0]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lte::messages::DlCqiReport;
    use crate::lte::rlc::BufferStatus;
    use crate::lte::scheduler::{dl_trigger, ul_trigger, HarqInfo};

    fn scheduler(ues: u16) -> RrFfMacScheduler {
        let mut s = RrFfMacScheduler::default();
        for rnti in 1..=ues {
            s.core.add_ue(rnti);
            s.core.dl_rlc_buffer(rnti, 3, BufferStatus { tx_queue: 80_000, ..Default::default() });
            s.core.dl_cqi(&DlCqiReport::Wideband { rnti, cqi: 15 });
            s.core.ul_bsr(rnti, 80_000);
            s.core.ul_cqi(rnti, super::super::UlCqiSource::Srs, &[40.0; 25]);
        }
        s
    }

    #[test]
    fn downlink_shares_follow_the_suite() {
        // ns-3's lte-rr-ff-mac-scheduler suite at distance 0 (MCS 28): 1 UE 24 blocks (2196
        // bytes), 3 UEs 8 blocks (749), 6 UEs 4 (373), 9 and 12 UEs 2 (185).
        for (ues, bytes) in [(1, 2196), (3, 749), (6, 373), (9, 185), (12, 185)] {
            let mut s = scheduler(ues);
            let out = dl_trigger(&mut s, &[]);
            assert_eq!(out.len(), usize::from(ues));
            assert!(out.iter().all(|a| a.dci.tb_size == bytes && a.dci.mcs == 28), "{ues} UEs: {out:?}");
        }
    }

    #[test]
    fn fifteen_ues_take_turns() {
        // 12 groups for 15 UEs: one group each, 12 UEs a subframe, everyone 4 times in 5.
        let mut s = scheduler(15);
        let mut count = [0u32; 16];
        let mut acks = Vec::new();
        for _ in 0..5 {
            let out = dl_trigger(&mut s, &acks);
            assert_eq!(out.len(), 12);
            acks = out.iter().map(|a| HarqInfo { rnti: a.dci.rnti, harq: a.dci.harq, ack: true }).collect();
            for a in &out {
                count[usize::from(a.dci.rnti)] += 1;
                s.core.dl_rlc_buffer(a.dci.rnti, 3, BufferStatus { tx_queue: 80_000, ..Default::default() });
            }
        }
        assert!(count[1..].iter().all(|&c| c == 4), "{count:?}");
    }

    #[test]
    fn uplink_gives_three_blocks_at_least() {
        for (ues, served, len) in [(1, 1, 25), (3, 3, 8), (6, 6, 4), (9, 8, 3), (15, 8, 3)] {
            let mut s = scheduler(ues);
            let out = ul_trigger(&mut s, &[]);
            assert_eq!(out.len(), served, "{ues} UEs");
            assert!(out.iter().all(|d| usize::from(d.rb_len) == len && d.mcs == 28));
        }
        let mut s = scheduler(9);
        let first: Vec<u16> = ul_trigger(&mut s, &[]).iter().map(|d| d.rnti).collect();
        let second: Vec<u16> = ul_trigger(&mut s, &[]).iter().map(|d| d.rnti).collect();
        assert_eq!(first, (1..=8).collect::<Vec<_>>());
        assert_eq!(second[0], 9, "the UE left out is served first");
    }

    #[test]
    fn a_failed_block_is_retransmitted_with_the_next_redundancy_version() {
        let mut s = scheduler(1);
        let first = dl_trigger(&mut s, &[]).remove(0).dci;
        let nack = HarqInfo { rnti: 1, harq: first.harq, ack: false };
        let out = dl_trigger(&mut s, &[nack]);
        let retx = out.iter().find(|a| a.dci.harq == first.harq).expect("retransmitted");
        assert_eq!((retx.dci.ndi, retx.dci.rv, retx.dci.tb_size), (false, 1, first.tb_size));
        assert!(retx.lcs.is_empty());
    }
}
