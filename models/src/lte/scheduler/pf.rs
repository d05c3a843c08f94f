//! `ns3::PfFfMacScheduler`: proportional fair (the LTE helper's default). Each free resource
//! block group of the downlink goes to the UE with the highest ratio of the rate it could get
//! there (the transport block of one group at the MCS of its subband CQI) to its average
//! throughput, an exponential average over `1/99` of each subframe (ns-3's time window of 99
//! subframes); a UE's block then uses the MCS of its worst subband CQI among its groups. The
//! uplink is shared as the round-robin scheduler shares it (as in ns-3).

use super::rr::round_robin_ul;
use super::{DlAllocation, FfMacScheduler, SchedulerCore};
use crate::lte::amc::{dl_tb_size, mcs_from_cqi};
use crate::lte::messages::UlDci;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, Object, ObjectType};
use std::collections::BTreeMap;

/// Subframes of the throughput average.
const TIME_WINDOW: f64 = 99.0;

/// The proportional-fair scheduler.
#[derive(Debug, Default)]
pub struct PfFfMacScheduler {
    core: SchedulerCore,
    /// Average downlink throughput per UE (bytes/s; ns-3 starts every UE at 1).
    dl_average: BTreeMap<u16, f64>,
    next_ul: u16,
}

impl Object for PfFfMacScheduler {}

impl ObjectType for PfFfMacScheduler {
    const NAME: &'static str = "ns3::PfFfMacScheduler";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Proportional fair: each group to the best rate relative to the average throughput.")
            .group("Lte")
            .parent::<dyn FfMacScheduler>()
            .implements::<dyn FfMacScheduler>(|s| s, |s| s)
    }
}
register_type!(PfFfMacScheduler);

impl PfFfMacScheduler {
    /// The subband CQI of `rnti` on group `g` (1, the lowest, before any report).
    fn subband(&self, rnti: u16, g: usize) -> u8 {
        self.core.ues.get(&rnti).and_then(|u| u.subband_cqi()).and_then(|c| c.get(g).copied()).unwrap_or(1)
    }
}

impl FfMacScheduler for PfFfMacScheduler {
    fn core(&self) -> &SchedulerCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut SchedulerCore {
        &mut self.core
    }

    fn allocate_dl(&mut self, free: &mut [bool], out: &mut Vec<DlAllocation>) {
        for &rnti in self.core.ues.keys() {
            self.dl_average.entry(rnti).or_insert(1.0);
        }
        self.dl_average.retain(|r, _| self.core.ues.contains_key(r));
        let retx: Vec<u16> = out.iter().map(|a| a.dci.rnti).collect();
        let eligible: Vec<u16> = self
            .core
            .ues
            .iter()
            .filter(|(r, u)| u.dl_active_lcs() > 0 && u.dl_process_free() && !retx.contains(r))
            .map(|(&r, _)| r)
            .collect();
        let rbg_size = self.core.rbg_size() as u16;
        // The rate (bytes/s) of a one-group block at each CQI, and each eligible UE's subband
        // CQIs and average, looked up once per subframe.
        let rate: Vec<f64> = (0..16u8)
            .map(|c| {
                mcs_from_cqi(c)
                    .and_then(|m| dl_tb_size(m, rbg_size))
                    .map_or(0.0, |b| f64::from(b / 8) / 0.001)
            })
            .collect();
        let ues: Vec<(u16, Vec<u8>, f64)> = eligible
            .iter()
            .map(|&r| {
                let cqi = (0..free.len()).map(|g| self.subband(r, g)).collect();
                (r, cqi, self.dl_average[&r])
            })
            .collect();
        let mut groups: BTreeMap<u16, Vec<usize>> = BTreeMap::new();
        let open: Vec<usize> = (0..free.len()).filter(|&g| free[g]).collect();
        for g in open {
            let mut best: Option<(u16, f64)> = None;
            for (rnti, cqi, average) in &ues {
                let metric = rate[usize::from(cqi[g]).min(15)] / average;
                if metric > best.map_or(0.0, |b| b.1) {
                    best = Some((*rnti, metric));
                }
            }
            if let Some((rnti, _)) = best {
                free[g] = false;
                groups.entry(rnti).or_default().push(g);
            }
        }
        let mut sent: BTreeMap<u16, f64> = BTreeMap::new();
        for (rnti, gs) in groups {
            let worst = gs.iter().map(|&g| self.subband(rnti, g)).min().unwrap_or(1);
            let mcs = mcs_from_cqi(worst).unwrap_or(0);
            let bitmap = gs.iter().fold(0u32, |m, &g| m | 1 << g);
            if let Some(a) = self.core.new_dl_block(rnti, bitmap, gs.len(), mcs) {
                sent.insert(rnti, f64::from(a.dci.tb_size));
                out.push(a);
            } else {
                gs.iter().for_each(|&g| free[g] = true);
            }
        }
        for (rnti, avg) in &mut self.dl_average {
            let bytes = sent.get(rnti).copied().unwrap_or(0.0);
            *avg = (1.0 - 1.0 / TIME_WINDOW) * *avg + (1.0 / TIME_WINDOW) * (bytes / 0.001);
        }
    }

    fn allocate_ul(&mut self, free: &mut [bool], out: &mut Vec<UlDci>) {
        round_robin_ul(&mut self.core, &mut self.next_ul, free, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lte::messages::DlCqiReport;
    use crate::lte::rlc::BufferStatus;
    use crate::lte::scheduler::{dl_trigger, HarqInfo};

    /// Two UEs, one with a far better channel: over time each gets about half of the groups
    /// (shares of time, not of throughput), within ns-3's fairness tolerance of 0.1. (Not
    /// exactly half: the metric uses a one-group block, whose size is not a twelfth of a
    /// twelve-group one.)
    #[test]
    fn proportional_fair_shares_time() {
        let mut s = PfFfMacScheduler::default();
        for (rnti, cqi) in [(1u16, 15u8), (2, 7)] {
            s.core.add_ue(rnti);
            s.core.dl_cqi(&DlCqiReport::Subband { rnti, cqi: vec![cqi; 12] });
        }
        let mut groups = [0usize; 3];
        let mut acks = Vec::new();
        for _ in 0..2000 {
            for rnti in [1, 2] {
                s.core.dl_rlc_buffer(rnti, 3, BufferStatus { tx_queue: 80_000, ..Default::default() });
            }
            let out = dl_trigger(&mut s, &acks);
            acks = out.iter().map(|a| HarqInfo { rnti: a.dci.rnti, harq: a.dci.harq, ack: true }).collect();
            for a in &out {
                groups[usize::from(a.dci.rnti)] += a.dci.rbg_bitmap.count_ones() as usize;
            }
        }
        let share = groups[1] as f64 / (groups[1] + groups[2]) as f64;
        assert!((share - 0.5).abs() <= 0.1, "{groups:?}");
    }
}
