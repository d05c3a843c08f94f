//! `ns3::PfFfMacScheduler`: proportional fair (the LTE helper's default). Each free resource
//! block group of the downlink goes to the UE with the highest ratio of the rate it could get
//! there (the transport block of one group at the MCS of its subband CQI) to its average
//! throughput, an exponential average over `1/99` of each subframe (ns-3's time window of 99
//! subframes); a UE's block then uses the MCS of its worst subband CQI among its groups. The
//! uplink is shared as the round-robin scheduler shares it (as in ns-3).

use super::channel_aware::{
    allocate_per_group, averages, dl_candidates, group_rates, subband_cqis, update_averages,
};
use super::rr::round_robin_ul;
use super::{DlAllocation, FfMacScheduler, SchedulerCore};
use crate::lte::messages::UlDci;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, Object, ObjectType};

/// Subframes of the throughput average.
pub(crate) const TIME_WINDOW: f64 = 99.0;

/// The proportional-fair scheduler.
#[derive(Debug, Default)]
pub struct PfFfMacScheduler {
    core: SchedulerCore,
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

impl FfMacScheduler for PfFfMacScheduler {
    fn core(&self) -> &SchedulerCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut SchedulerCore {
        &mut self.core
    }

    fn allocate_dl(&mut self, free: &mut [bool], out: &mut Vec<DlAllocation>) {
        let candidates = dl_candidates(&self.core, out);
        let rate = group_rates(&self.core);
        let cqis: Vec<Vec<u8>> =
            candidates.iter().map(|&r| subband_cqis(&self.core, r, free.len())).collect();
        let averages = averages(&self.core, &candidates);
        let metric = |k: usize, g: usize| rate[usize::from(cqis[k][g])] / averages[k];
        let booked = allocate_per_group(&mut self.core, free, out, &candidates, metric);
        update_averages(&mut self.core, &booked, TIME_WINDOW);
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
