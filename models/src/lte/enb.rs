//! The eNB's PHY and MAC (`ns3::LteEnbPhy`, `ns3::LteEnbMac`).
//!
//! Each subframe the PHY sends the control region on every block (the DCIs its MAC queued
//! `MacToChannelDelay` subframes earlier; the reference signals the UEs measure), then the
//! PDSCH on the assigned groups; the uplink grants it carries announce the blocks it expects
//! `UL_PUSCH_TTIS_DELAY` subframes later. Then the MAC runs: it hands the reports received
//! since the last subframe to the scheduler (CQI, buffer status, HARQ feedback, uplink SINR),
//! asks it for the downlink assignments of the subframe `MacToChannelDelay` ahead and the
//! uplink grants of the one `UL_PUSCH_TTIS_DELAY` after that, fills new blocks from the RLC
//! entities (keeping them per HARQ process) and queues everything at the PHY.

use super::interference::RxAverages;
use super::messages::{
    ControlMessage, LteFrame, MacPdu, SfnSf, SlotQueue, UlDci, DL_CTRL_DURATION, DL_DATA_DELAY,
    DL_DATA_DURATION, HARQ_PROCESSES, TTI, UL_PUSCH_TTIS_DELAY,
};
use super::rlc;
use super::scheduler::{dl_trigger, rbg_size, ul_trigger, FfMacScheduler, HarqInfo, UlCqiSource};
use super::spectrum::tx_psd;
use super::spectrum_phy::{ExpectedTb, Handlers, LteSpectrumPhy, TbOutcome};
use super::stats::{PhyBlock, PhyStatsCalculator};
use crate::spectrum::SpectrumModel;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    register_type, AttrKind, Object, ObjectId, ObjectType, Simulation, Time, TracedCallback, Unit,
};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::rc::Rc;

/// The eNB PHY.
#[derive(Debug)]
pub struct LteEnbPhy {
    tx_power_dbm: f64,
    noise_figure_db: f64,
    mac_to_channel_delay: u8,
    ue_sinr_sample_period: u16,
    pub(crate) dl_sphy: Option<ObjectId>,
    pub(crate) ul_sphy: Option<ObjectId>,
    pub(crate) mac: Option<ObjectId>,
    pub(crate) dl_channel: Option<ObjectId>,
    pub(crate) dl_model: Option<Rc<SpectrumModel>>,
    pub(crate) cell: u16,
    pub(crate) dl_bandwidth: u16,
    sfn: SfnSf,
    running: bool,
    ctrl_queue: SlotQueue<ControlMessage>,
    pdu_queue: SlotQueue<MacPdu>,
    ul_dci_queue: SlotQueue<UlDci>,
    pending_data: Option<(Vec<MacPdu>, Vec<usize>)>,
    srs_samples: BTreeMap<u16, u16>,
    report_ue_sinr: TracedCallback<(u16, u16, f64, u8)>,
    dl_phy_transmission: TracedCallback<(i64, u16, u16, u8, u16, u8, bool)>,
    pub(crate) phy_stats: Option<Rc<RefCell<PhyStatsCalculator>>>,
}

impl Default for LteEnbPhy {
    fn default() -> Self {
        LteEnbPhy {
            tx_power_dbm: 30.0,
            noise_figure_db: 5.0,
            mac_to_channel_delay: 2,
            ue_sinr_sample_period: 1,
            dl_sphy: None,
            ul_sphy: None,
            mac: None,
            dl_channel: None,
            dl_model: None,
            cell: 0,
            dl_bandwidth: 25,
            sfn: SfnSf::FIRST,
            running: false,
            ctrl_queue: SlotQueue::new(2),
            pdu_queue: SlotQueue::new(2),
            ul_dci_queue: SlotQueue::new(UL_PUSCH_TTIS_DELAY),
            pending_data: None,
            srs_samples: BTreeMap::new(),
            report_ue_sinr: TracedCallback::default(),
            dl_phy_transmission: TracedCallback::default(),
            phy_stats: None,
        }
    }
}

impl Object for LteEnbPhy {}

impl ObjectType for LteEnbPhy {
    const NAME: &'static str = "ns3::LteEnbPhy";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The eNB's LTE PHY.")
            .group("Lte")
            .attr(
                "TxPower",
                "Transmission power.",
                AttrKind::double(Unit::Dbm),
                30.0,
                |p| p.tx_power_dbm,
                |p, v| p.tx_power_dbm = v,
            )
            .attr(
                "NoiseFigure",
                "The receiver's noise figure.",
                AttrKind::double(Unit::Db),
                5.0,
                |p| p.noise_figure_db,
                |p, v| p.noise_figure_db = v,
            )
            .attr(
                "MacToChannelDelay",
                "Subframes between a scheduling decision and its transmission.",
                AttrKind::uint8(Unit::Dimensionless),
                2u8,
                |p| p.mac_to_channel_delay,
                |p, v| p.set_mac_to_channel_delay(v),
            )
            .attr(
                "UeSinrSamplePeriod",
                "SRS receptions between ReportUeSinr samples.",
                AttrKind::uint16(Unit::Dimensionless),
                1u16,
                |p| p.ue_sinr_sample_period,
                |p, v| p.ue_sinr_sample_period = v.max(1),
            )
            .pointer(
                "DlSpectrumPhy",
                "The downlink spectrum PHY.",
                "ns3::LteSpectrumPhy",
                |p| p.dl_sphy,
                |p, v| p.dl_sphy = v,
            )
            .pointer(
                "UlSpectrumPhy",
                "The uplink spectrum PHY.",
                "ns3::LteSpectrumPhy",
                |p| p.ul_sphy,
                |p, v| p.ul_sphy = v,
            )
            .trace(
                "ReportUeSinr",
                "A UE's SINR (linear) averaged over its SRS (cell, RNTI, SINR, carrier).",
                |p| &mut p.report_ue_sinr,
            )
            .trace(
                "DlPhyTransmission",
                "A downlink block was sent (ms, cell, RNTI, MCS, bytes, redundancy version, new data).",
                |p| &mut p.dl_phy_transmission,
            )
    }
}
register_type!(LteEnbPhy);

impl LteEnbPhy {
    /// Transmission power (dBm).
    pub fn tx_power_dbm(&self) -> f64 {
        self.tx_power_dbm
    }

    /// Noise figure (dB).
    pub fn noise_figure_db(&self) -> f64 {
        self.noise_figure_db
    }

    /// The delay (subframes) between scheduling and transmission.
    pub fn mac_to_channel_delay(&self) -> u8 {
        self.mac_to_channel_delay
    }

    fn set_mac_to_channel_delay(&mut self, delay: u8) {
        self.mac_to_channel_delay = delay.max(1);
        self.ctrl_queue = SlotQueue::new(usize::from(self.mac_to_channel_delay));
        self.pdu_queue = SlotQueue::new(usize::from(self.mac_to_channel_delay));
    }
}

/// Starts the cell's subframes.
pub(crate) fn start(sim: &mut Simulation, phy: ObjectId) {
    let Ok(p) = sim.get_mut::<LteEnbPhy>(phy) else { return };
    if !p.running {
        p.running = true;
        let _ = sim.schedule_call(Time::ZERO, subframe, phy, 0);
    }
}

fn subframe(sim: &mut Simulation, phy: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<LteEnbPhy>(phy) else { return };
    let sfn = p.sfn;
    p.sfn = sfn.plus(1);
    let expected = p.ul_dci_queue.pop();
    let mut messages = p.ctrl_queue.pop();
    if sfn.subframe == 1 {
        // The MIB leads every frame's first control region (ns-3 queues it at frame start).
        messages.insert(0, ControlMessage::Mib);
    }
    if sfn.subframe == 6 && sfn.frame % 2 == 1 {
        // SIB1 in subframe 6 of odd frames (TS 36.331 5.2.1.2, counted from 1 as ns-3).
        messages.insert(0, ControlMessage::Sib1 { cell: p.cell, q_rx_lev_min: -70 });
    }
    let pdus = p.pdu_queue.pop();
    let rbg = rbg_size(p.dl_bandwidth);
    let mut data_rbs = Vec::new();
    for m in &messages {
        match m {
            ControlMessage::DlDci(d) => {
                data_rbs.extend(d.rb_iter(rbg));
                let row = (now.as_millis(), p.cell, d.rnti, d.mcs, d.tb_size, d.rv, d.ndi);
                p.dl_phy_transmission.fire(now, &row);
                if let Some(s) = &p.phy_stats {
                    let mut s = s.borrow_mut();
                    let imsi = s.imsi(p.cell, d.rnti);
                    let (rnti, mcs, size, rv, ndi) = (d.rnti, d.mcs, d.tb_size, d.rv, d.ndi);
                    s.dl_tx(PhyBlock { ms: now.as_millis(), cell: p.cell, imsi, rnti, mcs, size, rv, ndi });
                }
            }
            ControlMessage::UlDci(d) => p.ul_dci_queue.push(d.clone()),
            _ => {}
        }
    }
    let (cell, ul_sphy, mac) = (p.cell, p.ul_sphy, p.mac);
    if !pdus.is_empty() {
        p.pending_data = Some((pdus, data_rbs));
        let _ = sim.schedule_call(DL_DATA_DELAY, send_data, phy, 0);
    }
    if let Some(s) = ul_sphy.and_then(|s| sim.get_mut::<LteSpectrumPhy>(s).ok()) {
        for d in expected {
            let tb = ExpectedTb {
                rnti: d.rnti,
                ndi: d.ndi,
                size: d.tb_size,
                mcs: d.mcs,
                rbs: d.rbs(),
                harq: d.harq,
                rv: 0,
            };
            s.add_expected_tb(tb);
        }
    }
    let all: Vec<usize> = (0..usize::from(sim.get::<LteEnbPhy>(phy).map_or(0, |p| p.dl_bandwidth))).collect();
    let pss = sfn.subframe == 1 || sfn.subframe == 6;
    send(sim, phy, &all, DL_CTRL_DURATION, LteFrame::DlCtrl { cell, messages, pss });
    if let Some(mac) = mac {
        mac_subframe(sim, mac, sfn);
    }
    let _ = sim.schedule_call(TTI, subframe, phy, 0);
}

fn send_data(sim: &mut Simulation, phy: ObjectId, _: u64) {
    let Ok(p) = sim.get_mut::<LteEnbPhy>(phy) else { return };
    let Some((pdus, rbs)) = p.pending_data.take() else { return };
    let cell = p.cell;
    send(sim, phy, &rbs, DL_DATA_DURATION, LteFrame::DlData { cell, pdus });
}

/// Puts `frame` on the downlink over blocks `rbs` at the PHY's power.
fn send(sim: &mut Simulation, phy: ObjectId, rbs: &[usize], duration: Time, frame: LteFrame) {
    let Ok(p) = sim.get::<LteEnbPhy>(phy) else { return };
    let (Some(model), Some(channel), Some(sphy)) = (p.dl_model.clone(), p.dl_channel, p.dl_sphy) else {
        return;
    };
    let Ok(psd) = tx_psd(&model, p.tx_power_dbm, rbs) else { return };
    super::spectrum_phy::send(sim, channel, sphy, psd, duration, frame);
}

/// Where the eNB's uplink spectrum PHY hands its receptions.
pub(crate) const HANDLERS: Handlers = Handlers {
    dl_ctrl: |_, _, _, _| {},
    dl_data: |_, _, _, _| {},
    ul_data: ul_data_received,
    ul_srs: srs_received,
    pss: |_, _, _, _| {},
};

fn sinr_db(avg: &RxAverages) -> Vec<f64> {
    avg.sinr.values().iter().map(|&s| 10.0 * s.log10()).collect()
}

fn ul_data_received(
    sim: &mut Simulation,
    phy: ObjectId,
    outcomes: Vec<TbOutcome>,
    messages: Vec<ControlMessage>,
    avg: &RxAverages,
) {
    let Ok(p) = sim.get::<LteEnbPhy>(phy) else { return };
    if let Some(s) = p.phy_stats.as_ref().filter(|_| !outcomes.is_empty()) {
        report_ul_reception(&mut s.borrow_mut(), sim.now(), p.cell, &outcomes, avg);
    }
    let Some(mac) = p.mac else { return };
    let all = avg.sinr.values();
    let Ok(m) = sim.get_mut::<LteEnbMac>(mac) else { return };
    m.inbox.extend(messages);
    let mut delivered = Vec::new();
    for o in outcomes {
        m.ul_harq.push(HarqInfo { rnti: o.tb.rnti, harq: o.tb.harq, ack: o.ok });
        // The PUSCH CQI: the SINR (dB) of the block's own resource blocks.
        let mut sinr = vec![f64::NEG_INFINITY; all.len()];
        for &rb in &o.tb.rbs {
            if let (Some(s), Some(&v)) = (sinr.get_mut(rb), all.get(rb)) {
                *s = 10.0 * v.log10();
            }
        }
        m.ul_cqi.push((o.tb.rnti, UlCqiSource::Pusch, sinr));
        delivered.extend(o.pdus);
    }
    deliver_up(sim, mac, delivered);
}

/// The PHY statistics of an uplink data reception: its interference and each block's outcome.
fn report_ul_reception(
    s: &mut PhyStatsCalculator,
    now: Time,
    cell: u16,
    outcomes: &[TbOutcome],
    avg: &RxAverages,
) {
    s.ul_interference(now, cell, avg.interference.values());
    for o in outcomes {
        let (rnti, mcs, size, rv, ndi) = (o.tb.rnti, o.tb.mcs, o.tb.size, o.tb.rv, o.tb.ndi);
        let imsi = s.imsi(cell, rnti);
        s.ul_rx(PhyBlock { ms: now.as_millis(), cell, imsi, rnti, mcs, size, rv, ndi }, o.ok);
    }
}

fn srs_received(sim: &mut Simulation, phy: ObjectId, rnti: u16, avg: &RxAverages) {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<LteEnbPhy>(phy) else { return };
    let samples = p.srs_samples.entry(rnti).or_insert(0);
    *samples += 1;
    if *samples >= p.ue_sinr_sample_period {
        *samples = 0;
        let n = avg.sinr.values().len().max(1) as f64;
        let mean = avg.sinr.values().iter().sum::<f64>() / n;
        p.report_ue_sinr.fire(now, &(p.cell, rnti, mean, 0));
        if let Some(s) = &p.phy_stats {
            let mut s = s.borrow_mut();
            let imsi = s.imsi(p.cell, rnti);
            s.ul_sinr(now, p.cell, imsi, rnti, mean);
        }
    }
    let Some(mac) = p.mac else { return };
    if let Ok(m) = sim.get_mut::<LteEnbMac>(mac) {
        m.ul_cqi.push((rnti, UlCqiSource::Srs, sinr_db(avg)));
    }
}

/// The eNB MAC.
#[derive(Debug, Default)]
pub struct LteEnbMac {
    pub(crate) phy: Option<ObjectId>,
    pub(crate) scheduler: Option<ObjectId>,
    /// RLC entities by (RNTI, logical channel).
    pub(crate) rlcs: BTreeMap<(u16, u8), ObjectId>,
    harq: BTreeMap<u16, [Vec<MacPdu>; HARQ_PROCESSES]>,
    pub(crate) rrc: Option<ObjectId>,
    pub(crate) cell: u16,
    /// Each connected UE's IMSI, for the statistics.
    pub(crate) imsis: BTreeMap<u16, u64>,
    pub(crate) stats: Option<std::rc::Rc<std::cell::RefCell<super::stats::MacStatsCalculator>>>,
    /// Control messages received since the last subframe.
    inbox: Vec<ControlMessage>,
    ul_harq: Vec<HarqInfo>,
    ul_cqi: Vec<(u16, UlCqiSource, Vec<f64>)>,
    dl_scheduling: TracedCallback<(u32, u32, u16, u8, u16, u8, u16, u8)>,
    ul_scheduling: TracedCallback<(u32, u32, u16, u8, u16, u8)>,
}

impl Object for LteEnbMac {}

impl ObjectType for LteEnbMac {
    const NAME: &'static str = "ns3::LteEnbMac";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The eNB's LTE MAC: scheduler interface, HARQ buffers.")
            .group("Lte")
            .trace(
                "DlScheduling",
                "A downlink assignment (frame, subframe, RNTI, MCS and bytes of both blocks, carrier).",
                |m| &mut m.dl_scheduling,
            )
            .trace("UlScheduling", "An uplink grant (frame, subframe, RNTI, MCS, bytes, carrier).", |m| {
                &mut m.ul_scheduling
            })
    }
}
register_type!(LteEnbMac);

impl LteEnbMac {
    /// A UE was admitted: the scheduler learns it.
    pub(crate) fn add_ue(&mut self, rnti: u16) {
        self.harq.entry(rnti).or_default();
    }

    /// A UE left: its buffers and entities go.
    pub(crate) fn remove_ue(&mut self, rnti: u16) {
        self.harq.remove(&rnti);
        self.rlcs.retain(|(r, _), _| *r != rnti);
    }
}

fn with_scheduler<R>(
    sim: &mut Simulation,
    mac: ObjectId,
    f: impl FnOnce(&mut dyn FfMacScheduler) -> R,
) -> Option<R> {
    let s = sim.get::<LteEnbMac>(mac).ok()?.scheduler?;
    sim.get_as_mut::<dyn FfMacScheduler>(s).ok().map(f)
}

/// PDUs arrived at the MAC: each goes to its UE's logical channel's RLC entity.
fn deliver_up(sim: &mut Simulation, mac: ObjectId, pdus: Vec<MacPdu>) {
    for pdu in pdus {
        let Some(r) = sim.get::<LteEnbMac>(mac).ok().and_then(|m| m.rlcs.get(&(pdu.rnti, pdu.lcid)).copied())
        else {
            continue;
        };
        rlc::receive(sim, r, pdu);
    }
}

/// Reports an RLC entity's buffer to the scheduler.
pub(crate) fn report_buffer(sim: &mut Simulation, mac: ObjectId, entity: ObjectId) {
    let Ok(r) = sim.get_as::<dyn rlc::LteRlc>(entity) else { return };
    let (rnti, lcid, status) = (r.core().rnti, r.core().lcid, r.buffer_status());
    with_scheduler(sim, mac, |s| s.core_mut().dl_rlc_buffer(rnti, lcid, status));
}

fn mac_subframe(sim: &mut Simulation, mac: ObjectId, sfn: SfnSf) {
    let now = sim.now();
    let Ok(m) = sim.get_mut::<LteEnbMac>(mac) else { return };
    let inbox = std::mem::take(&mut m.inbox);
    let ul_cqi = std::mem::take(&mut m.ul_cqi);
    let ul_harq = std::mem::take(&mut m.ul_harq);
    let Some(phy) = m.phy else { return };
    let rar = random_access_responses(sim, mac, &inbox, sfn);
    if let (Some(rar), Ok(p)) = (rar, sim.get_mut::<LteEnbPhy>(phy)) {
        p.ctrl_queue.push(rar);
    }
    let mut dl_harq = Vec::new();
    let scheduled = with_scheduler(sim, mac, |s| {
        let core = s.core_mut();
        for msg in &inbox {
            match msg {
                ControlMessage::DlCqi(r) => core.dl_cqi(r),
                ControlMessage::Bsr { rnti, bytes } => core.ul_bsr(*rnti, bytes.iter().map(|b| b.1).sum()),
                ControlMessage::DlHarq { rnti, harq, ack } => {
                    dl_harq.push(HarqInfo { rnti: *rnti, harq: *harq, ack: *ack })
                }
                _ => {}
            }
        }
        for (rnti, source, sinr) in &ul_cqi {
            core.ul_cqi(*rnti, *source, sinr);
        }
        (dl_trigger(s, &dl_harq), ul_trigger(s, &ul_harq))
    });
    let Some((dl, ul)) = scheduled else { return };
    let delay = sim.get::<LteEnbPhy>(phy).map_or(2, |p| p.mac_to_channel_delay);
    let _ = delay;
    for a in dl {
        let (rnti, harq) = (a.dci.rnti, usize::from(a.dci.harq) % HARQ_PROCESSES);
        let pdus = if a.dci.ndi {
            let mut pdus = Vec::with_capacity(a.lcs.len());
            for (lcid, bytes) in &a.lcs {
                let Some(entity) =
                    sim.get::<LteEnbMac>(mac).ok().and_then(|m| m.rlcs.get(&(rnti, *lcid)).copied())
                else {
                    continue;
                };
                pdus.extend(rlc::tx_opportunity(sim, entity, *bytes));
            }
            if let Ok(m) = sim.get_mut::<LteEnbMac>(mac) {
                m.harq.entry(rnti).or_default()[harq] = pdus.clone();
            }
            pdus
        } else {
            sim.get::<LteEnbMac>(mac)
                .ok()
                .and_then(|m| m.harq.get(&rnti))
                .map_or_else(Vec::new, |h| h[harq].clone())
        };
        if let Ok(m) = sim.get_mut::<LteEnbMac>(mac) {
            // ns-3 reports the MAC's own frame and subframe, not the one scheduled for.
            let row = (sfn.frame, sfn.subframe, rnti, a.dci.mcs, a.dci.tb_size, 0, 0, 0);
            m.dl_scheduling.fire(now, &row);
            if let Some(s) = &m.stats {
                let imsi = m.imsis.get(&rnti).copied().unwrap_or(0);
                let (frame, subframe, mcs, size) = (sfn.frame, sfn.subframe, a.dci.mcs, a.dci.tb_size);
                s.borrow_mut().dl(super::stats::Scheduled {
                    now,
                    cell: m.cell,
                    imsi,
                    frame,
                    subframe,
                    rnti,
                    mcs,
                    size,
                });
            }
        }
        if let Ok(p) = sim.get_mut::<LteEnbPhy>(phy) {
            pdus.into_iter().for_each(|pdu| p.pdu_queue.push(pdu));
            p.ctrl_queue.push(ControlMessage::DlDci(a.dci));
        }
    }
    if let Ok(m) = sim.get_mut::<LteEnbMac>(mac) {
        for d in &ul {
            m.ul_scheduling.fire(now, &(sfn.frame, sfn.subframe, d.rnti, d.mcs, d.tb_size, 0));
            if let Some(s) = &m.stats {
                let imsi = m.imsis.get(&d.rnti).copied().unwrap_or(0);
                let (frame, subframe, rnti, mcs, size) = (sfn.frame, sfn.subframe, d.rnti, d.mcs, d.tb_size);
                s.borrow_mut().ul(super::stats::Scheduled {
                    now,
                    cell: m.cell,
                    imsi,
                    frame,
                    subframe,
                    rnti,
                    mcs,
                    size,
                });
            }
        }
    }
    if let Ok(p) = sim.get_mut::<LteEnbPhy>(phy) {
        ul.into_iter().for_each(|d| p.ctrl_queue.push(ControlMessage::UlDci(d)));
    }
}

/// The preambles received since the last subframe: each received alone gets a UE context and
/// temporary C-RNTI from the RRC and an entry in one random access response; preambles that
/// collided go unanswered (ns-3). The response's RA-RNTI is the subframe the preambles were
/// chosen in, less one: three subframes before this one (TS 36.321 §5.1.4, ns-3's reckoning).
fn random_access_responses(
    sim: &mut Simulation,
    mac: ObjectId,
    inbox: &[ControlMessage],
    sfn: SfnSf,
) -> Option<ControlMessage> {
    let mut count: BTreeMap<u8, u32> = BTreeMap::new();
    for m in inbox {
        if let ControlMessage::RachPreamble { rap_id } = m {
            *count.entry(*rap_id).or_default() += 1;
        }
    }
    if count.is_empty() {
        return None;
    }
    let rrc = sim.get::<LteEnbMac>(mac).ok()?.rrc?;
    let mut entries = Vec::new();
    for (rap, n) in count {
        if n == 1 {
            if let Some(rnti) = super::rrc::allocate_ue(sim, rrc) {
                entries.push((rap, rnti));
            }
        }
    }
    let sf = sfn.subframe as u8;
    let ra_rnti = if sf < 3 { sf + 7 } else { sf - 3 };
    (!entries.is_empty()).then_some(ControlMessage::Rar { ra_rnti, entries })
}
