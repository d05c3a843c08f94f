//! What the channel-aware schedulers share: the candidates for a new downlink block, the rate
//! of a one-group block at each CQI, and the two allocation shapes of ns-3's schedulers — each
//! free group to the UE with the best metric there (frequency domain: PF, FdMt, TTA), or the
//! whole band to the UE with the best metric (time domain: TdMt, TdBet), or group by group to
//! the UE furthest behind (FdBet) — plus the exponential throughput average of the fair ones.

use super::{DlAllocation, SchedulerCore};
use crate::lte::amc::{dl_tb_size, mcs_from_cqi};
use std::collections::BTreeMap;

/// UEs that can take a new downlink block now: data waiting, a free HARQ process, no
/// retransmission in this subframe.
pub(crate) fn dl_candidates(core: &SchedulerCore, out: &[DlAllocation]) -> Vec<u16> {
    core.ues
        .iter()
        .filter(|(r, u)| {
            u.dl_active_lcs() > 0 && u.dl_process_free() && !out.iter().any(|a| a.dci.rnti == **r)
        })
        .map(|(&r, _)| r)
        .collect()
}

/// The rate (bytes/s) of a one-group block at each CQI (0 for CQI 0).
pub(crate) fn group_rates(core: &SchedulerCore) -> [f64; 16] {
    let rbg_size = core.rbg_size() as u16;
    std::array::from_fn(|c| {
        mcs_from_cqi(c as u8).and_then(|m| dl_tb_size(m, rbg_size)).map_or(0.0, |b| f64::from(b / 8) / 0.001)
    })
}

/// `rnti`'s subband CQI on each of `groups` groups (1, the lowest, where none was reported).
pub(crate) fn subband_cqis(core: &SchedulerCore, rnti: u16, groups: usize) -> Vec<u8> {
    let reported = core.ues.get(&rnti).and_then(|u| u.subband_cqi());
    (0..groups).map(|g| reported.and_then(|c| c.get(g).copied()).unwrap_or(1).min(15)).collect()
}

/// `rnti`'s wideband CQI (1 before any report: the lowest, to try a transmission).
pub(crate) fn wideband_cqi(core: &SchedulerCore, rnti: u16) -> u8 {
    core.ues.get(&rnti).and_then(|u| u.wideband_cqi()).unwrap_or(1).min(15)
}

/// Gives each free group to the candidate (index into `candidates`) with the highest positive
/// `metric(candidate, group)`, first in RNTI order on ties; then one block per UE at the MCS of
/// its worst subband CQI among its groups. Returns the bytes booked per UE.
pub(crate) fn allocate_per_group(
    core: &mut SchedulerCore,
    free: &mut [bool],
    out: &mut Vec<DlAllocation>,
    candidates: &[u16],
    metric: impl Fn(usize, usize) -> f64,
) -> BTreeMap<u16, u16> {
    // The groups each UE wins, as a bitmap (a DCI's allocation type 0 has at most 25).
    let mut groups: BTreeMap<u16, u32> = BTreeMap::new();
    for (g, f) in free.iter_mut().enumerate() {
        if !*f {
            continue;
        }
        let mut best: Option<(usize, f64)> = None;
        for k in 0..candidates.len() {
            let m = metric(k, g);
            if m > best.map_or(0.0, |b| b.1) {
                best = Some((k, m));
            }
        }
        if let Some((k, _)) = best {
            *f = false;
            *groups.entry(candidates[k]).or_default() |= 1 << g;
        }
    }
    let mut booked = BTreeMap::new();
    for (rnti, bitmap) in groups {
        let reported = core.ues.get(&rnti).and_then(|u| u.subband_cqi());
        let cqi = |g: usize| reported.and_then(|c| c.get(g).copied()).unwrap_or(1).min(15);
        let worst = groups_of(bitmap).map(cqi).min().unwrap_or(1);
        let mcs = mcs_from_cqi(worst).unwrap_or(0);
        book(core, free, out, &mut booked, rnti, bitmap, mcs);
    }
    booked
}

/// The groups of `bitmap`, in order.
fn groups_of(bitmap: u32) -> impl Iterator<Item = usize> {
    (0..32).filter(move |g| bitmap & (1 << g) != 0)
}

/// Gives every free group to the candidate with the highest positive `metric(candidate)`, at
/// the MCS of its wideband CQI. Returns the bytes booked per UE.
pub(crate) fn allocate_whole_band(
    core: &mut SchedulerCore,
    free: &mut [bool],
    out: &mut Vec<DlAllocation>,
    candidates: &[u16],
    metric: impl Fn(usize) -> f64,
) -> BTreeMap<u16, u16> {
    let mut booked = BTreeMap::new();
    let mut best: Option<(usize, f64)> = None;
    for k in 0..candidates.len() {
        let m = metric(k);
        if m > best.map_or(0.0, |b| b.1) {
            best = Some((k, m));
        }
    }
    if let Some((k, _)) = best {
        let rnti = candidates[k];
        let mut bitmap = 0u32;
        for (g, f) in free.iter_mut().enumerate().filter(|(_, f)| **f) {
            *f = false;
            bitmap |= 1 << g;
        }
        let mcs = core.dl_mcs(rnti);
        book(core, free, out, &mut booked, rnti, bitmap, mcs);
    }
    booked
}

/// ns-3's frequency-domain blind equal throughput: the free groups in order, each to the
/// candidate with the lowest expected average throughput (`past` at first; after each group,
/// the average it would have with the groups won so far at its wideband MCS), all at the
/// wideband MCS. Returns the bytes booked per UE.
pub(crate) fn allocate_equalising(
    core: &mut SchedulerCore,
    free: &mut [bool],
    out: &mut Vec<DlAllocation>,
    candidates: &[u16],
    past: &[f64],
    window: f64,
) -> BTreeMap<u16, u16> {
    let mut booked = BTreeMap::new();
    let rbg_size = core.rbg_size() as u16;
    let mcs: Vec<u8> = candidates.iter().map(|&r| core.dl_mcs(r)).collect();
    let mut expected = past.to_vec();
    let mut won = vec![0u32; candidates.len()];
    // The lowest expected average (the highest inverse, first in RNTI order on ties); ns-3
    // keeps its choice when no inverse is positive.
    let lowest = |expected: &[f64]| {
        let mut best: Option<(usize, f64)> = None;
        for (k, &e) in expected.iter().enumerate() {
            if 1.0 / e > best.map_or(0.0, |b| b.1) {
                best = Some((k, 1.0 / e));
            }
        }
        best.map(|b| b.0)
    };
    let mut current = lowest(&expected);
    for (g, f) in free.iter_mut().enumerate() {
        let Some(k) = current.filter(|_| *f) else { continue };
        *f = false;
        won[k] |= 1 << g;
        let groups = won[k].count_ones() as u16;
        let bytes = dl_tb_size(mcs[k], groups * rbg_size).map_or(0.0, |b| f64::from(b / 8));
        expected[k] = (1.0 - 1.0 / window) * past[k] + (1.0 / window) * (bytes / 0.001);
        current = lowest(&expected).or(current);
    }
    for (k, &rnti) in candidates.iter().enumerate() {
        book(core, free, out, &mut booked, rnti, won[k], mcs[k]);
    }
    booked
}

fn book(
    core: &mut SchedulerCore,
    free: &mut [bool],
    out: &mut Vec<DlAllocation>,
    booked: &mut BTreeMap<u16, u16>,
    rnti: u16,
    bitmap: u32,
    mcs: u8,
) {
    if bitmap == 0 {
        return;
    }
    match core.new_dl_block(rnti, bitmap, bitmap.count_ones() as usize, mcs) {
        Some(a) => {
            booked.insert(rnti, a.dci.tb_size);
            out.push(a);
        }
        None => groups_of(bitmap).for_each(|g| free[g] = true),
    }
}

/// The exponential throughput averages (bytes/s) of every UE after a subframe that booked
/// `booked`: (1 − 1/w)·avg + (1/w)·(bytes / 1 ms).
pub(crate) fn update_averages(core: &mut SchedulerCore, booked: &BTreeMap<u16, u16>, window: f64) {
    for (rnti, ue) in core.ues.iter_mut() {
        let bytes = booked.get(rnti).map_or(0.0, |&b| f64::from(b));
        ue.dl_average = (1.0 - 1.0 / window) * ue.dl_average + (1.0 / window) * (bytes / 0.001);
    }
}

/// Each candidate's average throughput.
pub(crate) fn averages(core: &SchedulerCore, candidates: &[u16]) -> Vec<f64> {
    candidates.iter().map(|r| core.ues.get(r).map_or(1.0, |u| u.dl_average)).collect()
}
