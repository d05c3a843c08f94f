//! LTE against ns-3's own test suites. The figures are the suites' (ns-3.37
//! `src/lte/test/lte-test-rr-ff-mac-scheduler.cc`): RLC throughput per UE in bytes per second,
//! derived there from the TS 36.213 transport block sizes, checked as the suite checks them:
//! 95 % of the figure (the Vienna AMC aims at a block error rate up to 10 %) within 10 %.

use iodsim_core::Simulation;
use iodsim_helpers::lte_cell::LteCell;

/// Runs `ues` UEs at `distance` under `scheduler` and checks every UE's throughput.
fn check(scheduler: &str, ues: usize, distance: f64, dl_ref: f64, ul_ref: f64) {
    let cell = LteCell::uniform(ues, distance, scheduler);
    let mut sim = Simulation::with_seed(1, 1);
    let counts = cell.build(&mut sim).expect("the cell builds");
    sim.run().expect("run");
    let (dl, ul) = counts.borrow().throughput(cell.window);
    for (what, got, reference) in [("downlink", &dl, dl_ref), ("uplink", &ul, ul_ref)] {
        let expected = reference * 0.95;
        for (k, &g) in got.iter().enumerate() {
            assert!(
                (g - expected).abs() <= expected * 0.1 + 1e-9,
                "{scheduler}, {ues} UEs at {distance} m, {what} UE {k}: {g:.0} B/s, ns-3's suite {expected:.0} ± 10 % ({got:?})"
            );
        }
    }
}

const RR: &str = "ns3::RrFfMacScheduler";

#[test]
fn rr_one_ue_next_to_the_enb() {
    check(RR, 1, 0.0, 2_196_000.0, 2_292_000.0);
}

#[test]
fn rr_three_ues_share_equally() {
    check(RR, 3, 0.0, 749_000.0, 749_000.0);
}

#[test]
fn rr_fifteen_ues_take_turns() {
    check(RR, 15, 0.0, 148_000.0, 147_730.0);
}

#[test]
fn rr_at_4800_m() {
    check(RR, 1, 4800.0, 1_383_000.0, 807_000.0);
    check(RR, 6, 4800.0, 233_000.0, 125_000.0);
}

#[test]
fn rr_at_6000_and_20000_m() {
    check(RR, 9, 6000.0, 97_000.0, 64_889.0);
    check(RR, 3, 20_000.0, 137_000.0, 41_000.0);
}

#[test]
fn rr_out_of_range() {
    check(RR, 1, 100_000.0, 0.0, 0.0);
}
