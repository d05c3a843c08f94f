//! ns-3's other channel-aware schedulers, each a metric over the shared allocation shapes
//! (the uplink shared round robin, as in ns-3):
//! - `ns3::FdMtFfMacScheduler`, frequency-domain maximum throughput: each group to the UE
//!   with the best rate there;
//! - `ns3::TdMtFfMacScheduler`, time-domain maximum throughput: the band to the UE with the
//!   best wideband rate;
//! - `ns3::TtaFfMacScheduler`, throughput to average: each group to the UE whose rate there is
//!   highest relative to its wideband rate;
//! - `ns3::TdBetFfMacScheduler`, time-domain blind equal throughput: the band to the UE with
//!   the lowest average throughput;
//! - `ns3::FdBetFfMacScheduler`, frequency-domain blind equal throughput: each group in turn to
//!   the UE whose average, counting the groups it has won in this subframe, is lowest.

use super::channel_aware::{
    allocate_equalising, allocate_per_group, allocate_whole_band, averages, dl_candidates, group_rates,
    subband_cqis, update_averages, wideband_cqi,
};
use super::pf::TIME_WINDOW;
use super::rr::round_robin_ul;
use super::{DlAllocation, FfMacScheduler, SchedulerCore};
use crate::lte::messages::UlDci;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, Object, ObjectType};

macro_rules! metric_scheduler {
    ($t:ident, $name:literal, $help:literal, |$s:ident, $free:ident, $out:ident| $dl:block) => {
        #[doc = concat!("`", $name, "`.")]
        #[derive(Debug, Default)]
        pub struct $t {
            core: SchedulerCore,
            next_ul: u16,
        }

        impl Object for $t {}

        impl ObjectType for $t {
            const NAME: &'static str = $name;
            fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
                t.help($help)
                    .group("Lte")
                    .parent::<dyn FfMacScheduler>()
                    .implements::<dyn FfMacScheduler>(|s| s, |s| s)
            }
        }
        register_type!($t);

        impl FfMacScheduler for $t {
            fn core(&self) -> &SchedulerCore {
                &self.core
            }
            fn core_mut(&mut self) -> &mut SchedulerCore {
                &mut self.core
            }
            fn allocate_dl(&mut self, $free: &mut [bool], $out: &mut Vec<DlAllocation>) {
                let $s = self;
                $dl
            }
            fn allocate_ul(&mut self, free: &mut [bool], out: &mut Vec<UlDci>) {
                round_robin_ul(&mut self.core, &mut self.next_ul, free, out);
            }
        }
    };
}

metric_scheduler!(
    FdMtFfMacScheduler,
    "ns3::FdMtFfMacScheduler",
    "Frequency-domain maximum throughput: each group to the best rate there.",
    |s, free, out| {
        let candidates = dl_candidates(&s.core, out);
        let rate = group_rates(&s.core);
        let cqis: Vec<Vec<u8>> = candidates.iter().map(|&r| subband_cqis(&s.core, r, free.len())).collect();
        allocate_per_group(&mut s.core, free, out, &candidates, |k, g| rate[usize::from(cqis[k][g])]);
    }
);

metric_scheduler!(
    TdMtFfMacScheduler,
    "ns3::TdMtFfMacScheduler",
    "Time-domain maximum throughput: the band to the best wideband rate.",
    |s, free, out| {
        let candidates = dl_candidates(&s.core, out);
        let rate = group_rates(&s.core);
        let wide: Vec<u8> = candidates.iter().map(|&r| wideband_cqi(&s.core, r)).collect();
        allocate_whole_band(&mut s.core, free, out, &candidates, |k| rate[usize::from(wide[k])]);
    }
);

metric_scheduler!(
    TtaFfMacScheduler,
    "ns3::TtaFfMacScheduler",
    "Throughput to average: each group to the best rate there relative to the wideband rate.",
    |s, free, out| {
        let candidates = dl_candidates(&s.core, out);
        let rate = group_rates(&s.core);
        let cqis: Vec<Vec<u8>> = candidates.iter().map(|&r| subband_cqis(&s.core, r, free.len())).collect();
        let wide: Vec<f64> =
            candidates.iter().map(|&r| rate[usize::from(wideband_cqi(&s.core, r))]).collect();
        let metric = |k: usize, g: usize| {
            if wide[k] > 0.0 {
                rate[usize::from(cqis[k][g])] / wide[k]
            } else {
                0.0
            }
        };
        allocate_per_group(&mut s.core, free, out, &candidates, metric);
    }
);

metric_scheduler!(
    TdBetFfMacScheduler,
    "ns3::TdBetFfMacScheduler",
    "Time-domain blind equal throughput: the band to the lowest average throughput.",
    |s, free, out| {
        let candidates: Vec<u16> =
            dl_candidates(&s.core, out).into_iter().filter(|&r| wideband_cqi(&s.core, r) > 0).collect();
        let averages = averages(&s.core, &candidates);
        let booked = allocate_whole_band(&mut s.core, free, out, &candidates, |k| 1.0 / averages[k]);
        update_averages(&mut s.core, &booked, TIME_WINDOW);
    }
);

metric_scheduler!(
    FdBetFfMacScheduler,
    "ns3::FdBetFfMacScheduler",
    "Frequency-domain blind equal throughput: each group in turn to the lowest expected average.",
    |s, free, out| {
        let candidates: Vec<u16> =
            dl_candidates(&s.core, out).into_iter().filter(|&r| wideband_cqi(&s.core, r) > 0).collect();
        let past = averages(&s.core, &candidates);
        let booked = allocate_equalising(&mut s.core, free, out, &candidates, &past, TIME_WINDOW);
        update_averages(&mut s.core, &booked, TIME_WINDOW);
    }
);
