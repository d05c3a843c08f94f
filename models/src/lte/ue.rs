//! The UE's PHY and MAC (`ns3::LteUePhy`, `ns3::LteUeMac`).
//!
//! Each subframe the PHY sends what its MAC queued `UL_PUSCH_TTIS_DELAY` subframes earlier: the
//! PUSCH on the granted blocks with the control messages (or the control messages alone, as
//! ns-3's ideal PUCCH), and the SRS in the last symbol of its SRS subframes. It receives the
//! cell's control region (DCIs, then a CQI report from its SINR: wideband and subband in turn,
//! every `DownlinkCqiPeriodicity`; RSRP and SINR for `ReportCurrentCellRsrpSinr`) and the PDSCH
//! (its blocks, with HARQ feedback). The MAC answers each grant with PDUs from its RLC
//! entities, keeps them per HARQ process for retransmission, and sends a buffer status report
//! whenever an RLC entity's queue changed (ns-3's ideal 1 ms BSR period).

use super::amc::LteAmc;
use super::interference::RxAverages;
use super::messages::{
    ControlMessage, DlCqiReport, LteFrame, MacPdu, SfnSf, SlotQueue, UlDci, HARQ_PROCESSES, TTI,
    UL_DATA_DURATION, UL_PUSCH_TTIS_DELAY, UL_SRS_DELAY, UL_SRS_DURATION,
};
use super::rlc;
use super::scheduler::rbg_size;
use super::spectrum::tx_psd;
use super::spectrum_phy::{ExpectedTb, Handlers, LteSpectrumPhy, TbOutcome};
use super::stats::{PhyBlock, PhyStatsCalculator};
use crate::spectrum::{SpectrumModel, SpectrumValue};
use iodsim_core::random::RandomVariable;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::sim::EventId;
use iodsim_core::{
    register_type, AttrKind, Object, ObjectId, ObjectType, Simulation, Time, TracedCallback, Unit,
};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::rc::Rc;

/// The UE PHY.
#[derive(Debug)]
pub struct LteUePhy {
    tx_power_dbm: f64,
    noise_figure_db: f64,
    rsrp_sinr_sample_period: u16,
    cqi_period: Time,
    pub(crate) dl_sphy: Option<ObjectId>,
    pub(crate) ul_sphy: Option<ObjectId>,
    pub(crate) mac: Option<ObjectId>,
    pub(crate) ul_channel: Option<ObjectId>,
    pub(crate) dl_channel: Option<ObjectId>,
    pub(crate) device: Option<ObjectId>,
    /// Attached to the uplink channel (from the first synchronisation on).
    ul_attached: bool,
    pub(crate) dl_model: Option<Rc<SpectrumModel>>,
    pub(crate) ul_model: Option<Rc<SpectrumModel>>,
    pub(crate) rnti: u16,
    pub(crate) cell: u16,
    pub(crate) dl_bandwidth: u16,
    /// SRS periodicity and offset (subframes); 0: no SRS.
    pub(crate) srs: (u32, u32),
    /// SRS are sent from here on (ns-3: a subframe after the configuration).
    srs_start: Time,
    pub(crate) rrc: Option<ObjectId>,
    /// The CQI model (ns-3 creates one `LteAmc` per UE PHY).
    pub(crate) amc: LteAmc,
    enable_power_control: bool,
    pub(crate) power_control: Option<ObjectId>,
    /// Uplink configured (from SIB2): the PHY sends.
    ul_configured: bool,
    sfn: SfnSf,
    running: bool,
    ctrl_queue: SlotQueue<ControlMessage>,
    pdu_queue: SlotQueue<MacPdu>,
    rb_queue: SlotQueue<Vec<usize>>,
    last_wideband: Time,
    last_subband: Time,
    rsrp_sinr_samples: u16,
    /// The last SINR a CQI was computed from, and the wideband and subband CQIs (the Vienna
    /// model costs up to 29 error-rate evaluations per group; a static channel repeats).
    cqi_memo: Option<(Vec<f64>, u8, Vec<u8>)>,
    report_rsrp_sinr: TracedCallback<(u16, u16, f64, f64, u8)>,
    measurement_period: Time,
    rsrq_threshold: f64,
    /// RSRP and RSRQ samples (dB) per cell since the last report.
    measurements: BTreeMap<u16, Measurement>,
    /// The PSS heard in this subframe: cell and RS power summed over the blocks (W per RE).
    pss_heard: Vec<(u16, f64)>,
    report_ue_measurements: TracedCallback<(u16, u16, f64, f64, bool, u8)>,
    rlf: RlfDetection,
    pub(crate) imsi: u64,
    pub(crate) phy_stats: Option<Rc<RefCell<PhyStatsCalculator>>>,
    pub(crate) use_pdsch_for_cqi: bool,
    /// Interference and noise (W/Hz per block) of the last PDSCH, and whether a CQI has used
    /// it yet.
    data_interference: Vec<f64>,
    data_interference_fresh: bool,
    /// The receiver's noise (W/Hz per block), copied from its spectrum PHY.
    noise_psd: Vec<f64>,
    /// Scratch: the mixed SINR per block.
    mixed_sinr: Vec<f64>,
}

/// Radio link monitoring (TS 36.133 §7.6, ns-3's `RlfDetection`): the control region's SINR
/// averaged per frame against Qout (while in sync) or Qin (while T310 runs).
#[derive(Clone, Copy, Debug)]
struct RlfDetection {
    enabled: bool,
    q_out: f64,
    q_in: f64,
    qout_eval_sf: u16,
    qin_eval_sf: u16,
    subframes: u16,
    sinr_db_sum: f64,
    frames: u16,
    /// Watching for out-of-sync (true) or, once T310 runs, in-sync frames.
    in_sync: bool,
}

impl Default for RlfDetection {
    fn default() -> Self {
        RlfDetection {
            enabled: true,
            q_out: -5.0,
            q_in: -3.9,
            qout_eval_sf: 200,
            qin_eval_sf: 100,
            subframes: 0,
            sinr_db_sum: 0.0,
            frames: 0,
            in_sync: true,
        }
    }
}

/// What a frame of radio link monitoring tells the RRC.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SyncIndication {
    /// A frame broke the run: the RRC's count starts again.
    Reset,
    /// Qout's evaluation period of bad frames.
    OutOfSync,
    /// Qin's evaluation period of good frames.
    InSync,
}

impl RlfDetection {
    /// A subframe's control-region SINR (dB): what the RRC is told, if anything.
    fn sample(&mut self, sinr_db: f64) -> Option<SyncIndication> {
        self.sinr_db_sum += sinr_db;
        self.subframes += 1;
        let mut out = None;
        if self.subframes == 10 {
            let mean = self.sinr_db_sum / 10.0;
            let counts = if self.in_sync { mean < self.q_out } else { mean > self.q_in };
            if counts {
                self.frames += 1;
            } else {
                self.frames = 0;
                out = Some(SyncIndication::Reset);
            }
            self.subframes = 0;
            self.sinr_db_sum = 0.0;
        }
        let period = if self.in_sync { self.qout_eval_sf } else { self.qin_eval_sf };
        if self.frames * 10 == period && period > 0 {
            self.frames = 0;
            out = Some(if self.in_sync { SyncIndication::OutOfSync } else { SyncIndication::InSync });
        }
        out
    }

    fn reset(&mut self) {
        *self = RlfDetection {
            enabled: self.enabled,
            q_out: self.q_out,
            q_in: self.q_in,
            qout_eval_sf: self.qout_eval_sf,
            qin_eval_sf: self.qin_eval_sf,
            ..RlfDetection::default()
        };
    }
}

/// Sums of the RSRP and RSRQ samples of one cell (dBm, dB), averaged at each report as ns-3.
#[derive(Clone, Copy, Debug, Default)]
struct Measurement {
    rsrp_sum: f64,
    rsrp_n: u32,
    rsrq_sum: f64,
    rsrq_n: u32,
}

impl Default for LteUePhy {
    fn default() -> Self {
        LteUePhy {
            tx_power_dbm: 10.0,
            noise_figure_db: 9.0,
            rsrp_sinr_sample_period: 1,
            cqi_period: Time::from_millis(1),
            dl_sphy: None,
            ul_sphy: None,
            mac: None,
            ul_channel: None,
            dl_channel: None,
            device: None,
            ul_attached: false,
            dl_model: None,
            ul_model: None,
            rnti: 0,
            cell: 0,
            dl_bandwidth: 25,
            srs: (0, 0),
            srs_start: Time::ZERO,
            rrc: None,
            amc: LteAmc::default(),
            enable_power_control: true,
            power_control: None,
            ul_configured: false,
            sfn: SfnSf::FIRST,
            running: false,
            ctrl_queue: SlotQueue::new(UL_PUSCH_TTIS_DELAY),
            pdu_queue: SlotQueue::new(UL_PUSCH_TTIS_DELAY),
            rb_queue: SlotQueue::new(UL_PUSCH_TTIS_DELAY),
            last_wideband: Time::ZERO,
            last_subband: Time::ZERO,
            rsrp_sinr_samples: 0,
            cqi_memo: None,
            report_rsrp_sinr: TracedCallback::default(),
            measurement_period: Time::from_millis(200),
            rsrq_threshold: -1000.0,
            measurements: BTreeMap::new(),
            pss_heard: Vec::new(),
            report_ue_measurements: TracedCallback::default(),
            rlf: RlfDetection::default(),
            imsi: 0,
            phy_stats: None,
            use_pdsch_for_cqi: true,
            data_interference: Vec::new(),
            data_interference_fresh: false,
            noise_psd: Vec::new(),
            mixed_sinr: Vec::new(),
        }
    }
}

impl Object for LteUePhy {}

impl ObjectType for LteUePhy {
    const NAME: &'static str = "ns3::LteUePhy";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The UE's LTE PHY.")
            .group("Lte")
            .attr(
                "TxPower",
                "Transmission power.",
                AttrKind::double(Unit::Dbm),
                10.0,
                |p| p.tx_power_dbm,
                |p, v| p.tx_power_dbm = v,
            )
            .attr(
                "NoiseFigure",
                "The receiver's noise figure.",
                AttrKind::double(Unit::Db),
                9.0,
                |p| p.noise_figure_db,
                |p, v| p.noise_figure_db = v,
            )
            .attr(
                "RsrpSinrSamplePeriod",
                "Subframes between ReportCurrentCellRsrpSinr samples.",
                AttrKind::uint16(Unit::Dimensionless),
                1u16,
                |p| p.rsrp_sinr_sample_period,
                |p, v| p.rsrp_sinr_sample_period = v.max(1),
            )
            .attr(
                "DownlinkCqiPeriodicity",
                "Period of the wideband and subband CQI reports.",
                AttrKind::time(),
                Time::from_millis(1),
                |p| p.cqi_period,
                |p, v| p.cqi_period = v,
            )
            .attr(
                "EnableUplinkPowerControl",
                "Whether the uplink power follows LteUePowerControl (else TxPower).",
                AttrKind::Bool,
                true,
                |p| p.enable_power_control,
                |p, v| p.enable_power_control = v,
            )
            .pointer(
                "LteUePowerControl",
                "The uplink power control.",
                "ns3::LteUePowerControl",
                |p| p.power_control,
                |p, v| p.power_control = v,
            )
            .pointer("DlSpectrumPhy", "The downlink spectrum PHY.", "ns3::LteSpectrumPhy", |p| p.dl_sphy, |p, v| {
                p.dl_sphy = v
            })
            .pointer("UlSpectrumPhy", "The uplink spectrum PHY.", "ns3::LteSpectrumPhy", |p| p.ul_sphy, |p, v| {
                p.ul_sphy = v
            })
            .attr(
                "UeMeasurementsFilterPeriod",
                "Period of the RSRP/RSRQ reports (layer-1 averaging).",
                AttrKind::time(),
                Time::from_millis(200),
                |p| p.measurement_period,
                |p, v| p.measurement_period = v,
            )
            .attr(
                "RsrqUeMeasThreshold",
                "RSRQ samples below this are not kept.",
                AttrKind::double(Unit::Db),
                -1000.0,
                |p| p.rsrq_threshold,
                |p, v| p.rsrq_threshold = v,
            )
            .attr(
                "EnableRlfDetection",
                "Whether radio link failures are detected (Qout/Qin, T310).",
                AttrKind::Bool,
                true,
                |p| p.rlf.enabled,
                |p, v| p.rlf.enabled = v,
            )
            .attr("Qout", "Out-of-sync threshold (dB).", AttrKind::double(Unit::Db), -5.0, |p| p.rlf.q_out, |p, v| {
                p.rlf.q_out = v
            })
            .attr("Qin", "In-sync threshold (dB).", AttrKind::double(Unit::Db), -3.9, |p| p.rlf.q_in, |p, v| {
                p.rlf.q_in = v
            })
            .attr(
                "NumQoutEvalSf",
                "Subframes of bad control regions for an out-of-sync indication.",
                AttrKind::uint16(Unit::Dimensionless),
                200u16,
                |p| p.rlf.qout_eval_sf,
                |p, v| p.rlf.qout_eval_sf = v,
            )
            .attr(
                "NumQinEvalSf",
                "Subframes of good control regions for an in-sync indication.",
                AttrKind::uint16(Unit::Dimensionless),
                100u16,
                |p| p.rlf.qin_eval_sf,
                |p, v| p.rlf.qin_eval_sf = v,
            )
            .trace(
                "ReportUeMeasurements",
                "Each cell's average RSRP (dBm) and RSRQ (dB) over the filter period (RNTI, cell, RSRP, RSRQ, serving, carrier).",
                |p| &mut p.report_ue_measurements,
            )
            .trace(
                "ReportCurrentCellRsrpSinr",
                "RSRP (W per block) and average SINR (linear) of the serving cell (cell, RNTI, RSRP, SINR, carrier).",
                |p| &mut p.report_rsrp_sinr,
            )
    }
}
register_type!(LteUePhy);

impl LteUePhy {
    /// Transmission power (dBm).
    pub fn tx_power_dbm(&self) -> f64 {
        self.tx_power_dbm
    }

    /// Noise figure (dB).
    pub fn noise_figure_db(&self) -> f64 {
        self.noise_figure_db
    }

    /// The UE's RNTI in its cell (0 before it connects).
    pub fn rnti(&self) -> u16 {
        self.rnti
    }
}

/// The UE MAC.
#[derive(Debug, Default)]
pub struct LteUeMac {
    pub(crate) phy: Option<ObjectId>,
    pub(crate) rnti: u16,
    /// RLC entities by logical channel.
    pub(crate) rlcs: BTreeMap<u8, ObjectId>,
    harq: [Vec<MacPdu>; HARQ_PROCESSES],
    fresh_bsr: bool,
    pub(crate) rrc: Option<ObjectId>,
    /// The current subframe.
    subframe: SfnSf,
    preamble_draw: Option<RandomVariable>,
    ra: RandomAccess,
}

/// The state of a contention-based random access (TS 36.321 §5.1).
#[derive(Debug, Default)]
struct RandomAccess {
    preamble: Option<u8>,
    ra_rnti: u8,
    waiting: bool,
    transmissions: u32,
    timeout: Option<EventId>,
}

/// Preambles for contention-based access (ns-3 `NumberOfRaPreambles`).
const NUMBER_OF_RA_PREAMBLES: u32 = 52;
/// Preamble transmissions before the access fails (ns-3 `PreambleTransMax`).
const PREAMBLE_TRANS_MAX: u32 = 50;
/// The response window after its 3-subframe offset (ns-3 `RaResponseWindowSize`).
const RA_RESPONSE_WINDOW: i64 = 3;

impl Object for LteUeMac {}

impl ObjectType for LteUeMac {
    const NAME: &'static str = "ns3::LteUeMac";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The UE's LTE MAC: random access, buffer status reports, grants, HARQ buffers.")
            .group("Lte")
            .attr_text(
                "RaPreambleDraw",
                "Uniform draws choosing random access preambles (0 to 51).",
                AttrKind::Random,
                "ns3::UniformRandomVariable[Min=0.0|Max=51.0]",
                |m| m.preamble_draw.clone().expect("set at construction"),
                |m, v| m.preamble_draw = Some(v),
            )
    }
}
register_type!(LteUeMac);

impl LteUeMac {
    /// A logical channel's RLC entity was set up: its first buffer status is reported.
    pub fn add_lc(&mut self, lcid: u8, rlc: ObjectId) {
        self.rlcs.insert(lcid, rlc);
        self.fresh_bsr = true;
    }
}

/// Starts the UE's subframes (at a subframe boundary of its cell).
pub(crate) fn start(sim: &mut Simulation, phy: ObjectId) {
    let Ok(p) = sim.get_mut::<LteUePhy>(phy) else { return };
    if !p.running {
        p.running = true;
        let _ = sim.schedule_call(Time::ZERO, subframe, phy, 0);
    }
}

fn subframe(sim: &mut Simulation, phy: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<LteUePhy>(phy) else { return };
    let sfn = p.sfn;
    p.sfn = sfn.plus(1);
    let rbs = p.rb_queue.pop().concat();
    let messages = p.ctrl_queue.pop();
    let pdus = p.pdu_queue.pop();
    let (srs_period, srs_offset) = p.srs;
    let srs_due =
        srs_period > 0 && now >= p.srs_start && sfn.index() % u64::from(srs_period) == u64::from(srs_offset);
    let ul_configured = p.ul_configured;
    if srs_due && ul_configured {
        let _ = sim.schedule_call(UL_SRS_DELAY, send_srs, phy, 0);
    }
    if ul_configured && (!pdus.is_empty() || !messages.is_empty()) {
        let Ok(p) = sim.get::<LteUePhy>(phy) else { return };
        let frame = LteFrame::UlData { cell: p.cell, rnti: p.rnti, pdus, messages };
        let data = frame_has_pdus(&frame);
        let active: &[usize] = if data { &rbs } else { &[] };
        let power = uplink_power(sim, phy, if data { Uplink::Pusch(rbs.len()) } else { Uplink::Pucch });
        send(sim, phy, active, power, UL_DATA_DURATION, frame);
    }
    if let Some(mac) = sim.get::<LteUePhy>(phy).ok().and_then(|p| p.mac) {
        if let Ok(m) = sim.get_mut::<LteUeMac>(mac) {
            m.subframe = sfn;
        }
        mac_subframe(sim, mac);
    }
    let _ = sim.schedule_call(TTI, subframe, phy, 0);
}

fn frame_has_pdus(f: &LteFrame) -> bool {
    matches!(f, LteFrame::UlData { pdus, .. } if !pdus.is_empty())
}

fn send_srs(sim: &mut Simulation, phy: ObjectId, _: u64) {
    let Ok(p) = sim.get::<LteUePhy>(phy) else { return };
    let all: Vec<usize> = (0..p.ul_model.as_ref().map_or(0, |m| m.len())).collect();
    let frame = LteFrame::UlSrs { cell: p.cell, rnti: p.rnti };
    let power = uplink_power(sim, phy, Uplink::Srs(all.len()));
    send(sim, phy, &all, power, UL_SRS_DURATION, frame);
}

/// What the UE sends in the uplink, for its power.
enum Uplink {
    /// Data on this many blocks.
    Pusch(usize),
    /// Control messages alone.
    Pucch,
    /// A sounding reference signal on this many blocks.
    Srs(usize),
}

/// The power (dBm) of a transmission: the power control's when enabled, else `TxPower`.
fn uplink_power(sim: &mut Simulation, phy: ObjectId, what: Uplink) -> f64 {
    let now = sim.now();
    let Ok(p) = sim.get::<LteUePhy>(phy) else { return 0.0 };
    let fixed = p.tx_power_dbm;
    let Some(pc) = p.power_control.filter(|_| p.enable_power_control) else { return fixed };
    let Ok(c) = sim.get_mut::<LteUePowerControl>(pc) else { return fixed };
    match what {
        Uplink::Pusch(m) => c.pusch(now, m),
        Uplink::Pucch => c.pucch(now),
        Uplink::Srs(m) => c.srs(now, m),
    }
}

/// Puts `frame` on the uplink over blocks `rbs` at `power_dbm`.
fn send(sim: &mut Simulation, phy: ObjectId, rbs: &[usize], power_dbm: f64, duration: Time, frame: LteFrame) {
    let Ok(p) = sim.get::<LteUePhy>(phy) else { return };
    let (Some(model), Some(channel), Some(sphy)) = (p.ul_model.clone(), p.ul_channel, p.ul_sphy) else {
        return;
    };
    let Ok(psd) = tx_psd(&model, power_dbm, rbs) else { return };
    super::spectrum_phy::send(sim, channel, sphy, psd, duration, frame);
}

/// Where the UE's downlink spectrum PHY hands its receptions.
pub(crate) const HANDLERS: Handlers = Handlers {
    dl_ctrl: ctrl_received,
    dl_data: data_received,
    ul_data: |_, _, _, _, _| {},
    ul_srs: |_, _, _, _| {},
    pss: pss_received,
};

/// Power of one resource element of a block at PSD `v` (W/Hz): 12 subcarriers per block.
fn re_power(v: f64) -> f64 {
    v * super::spectrum::RB_WIDTH_HZ / 12.0
}

/// A PSS of cell `cell` arrives at PSD `psd`: an RSRP sample (the mean RE power over the
/// blocks, in dBm), and the RS power kept for the RSRQ, measured at the end of the serving
/// cell's control region (ns-3's `ReceivePss`).
fn pss_received(sim: &mut Simulation, phy: ObjectId, cell: u16, psd: &SpectrumValue) {
    let Ok(p) = sim.get_mut::<LteUePhy>(phy) else { return };
    let values = psd.values();
    let sum: f64 = values.iter().map(|&v| re_power(v)).sum();
    let rsrp = 10.0 * (1000.0 * sum / values.len().max(1) as f64).log10();
    let m = p.measurements.entry(cell).or_default();
    m.rsrp_sum += rsrp;
    m.rsrp_n += 1;
    // The RSRQ needs the serving cell's RSSI: none before the UE synchronises.
    if p.cell != 0 {
        p.pss_heard.push((cell, sum));
    }
}

/// The RSRQ of every PSS heard this subframe, over the serving cell's RSSI: twice the RE power
/// of signal, interference and noise summed over the blocks (ns-3's estimate).
fn measure_rsrq(p: &mut LteUePhy, avg: &RxAverages) {
    let rssi: f64 = avg
        .rx_power
        .values()
        .iter()
        .zip(avg.interference.values())
        .map(|(&s, &i)| 2.0 * (re_power(s) + re_power(i)))
        .sum();
    for (cell, sum) in std::mem::take(&mut p.pss_heard) {
        let rsrq = 10.0 * (sum / rssi).log10();
        if rsrq > p.rsrq_threshold {
            if let Some(m) = p.measurements.get_mut(&cell) {
                m.rsrq_sum += rsrq;
                m.rsrq_n += 1;
            }
        }
    }
}

/// Starts the periodic measurement reports (ns-3 starts them with the PHY).
pub(crate) fn start_measurements(sim: &mut Simulation, phy: ObjectId) {
    let period = sim.get::<LteUePhy>(phy).map_or(Time::from_millis(200), |p| p.measurement_period);
    let _ = sim.schedule_call(period, report_measurements, phy, 0);
}

/// Each cell's average RSRP and RSRQ since the last report (`ReportUeMeasurements`; an RSRQ
/// without samples is NaN, as ns-3's 0/0).
fn report_measurements(sim: &mut Simulation, phy: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<LteUePhy>(phy) else { return };
    let mut report = Vec::new();
    for (cell, m) in std::mem::take(&mut p.measurements) {
        let rsrp = m.rsrp_sum / f64::from(m.rsrp_n);
        let rsrq = m.rsrq_sum / f64::from(m.rsrq_n);
        let serving = cell == p.cell;
        p.report_ue_measurements.fire(now, &(p.rnti, cell, rsrp, rsrq, serving, 0));
        report.push((cell, rsrp, rsrq));
    }
    let (period, rrc) = (p.measurement_period, p.rrc);
    let _ = sim.schedule_call(period, report_measurements, phy, 0);
    if let Some(rrc) = rrc {
        super::rrc::measurements(sim, rrc, &report);
    }
}

/// The serving cell's control region ended: first what ns-3's chunk processors do with its
/// averages (RSRQ of the PSS heard, the power control's RSRP, and once the UE has an RNTI the
/// CQI report, the RSRP/SINR sample and, connected, radio link monitoring), then its messages
/// (MIB, random access response, DCIs), as ns-3's `EndRxDlCtrl` orders them.
fn ctrl_received(sim: &mut Simulation, phy: ObjectId, messages: Option<&[ControlMessage]>, avg: &RxAverages) {
    let now = sim.now();
    let Some(rrc) = sim.get::<LteUePhy>(phy).ok().and_then(|p| p.rrc) else { return };
    let connected = super::rrc::ue_state(sim, rrc) == Some(super::rrc::UeRrcState::ConnectedNormally);
    let blocks = avg.rx_power.values().len();
    let stale = sim.get::<LteUePhy>(phy).is_ok_and(|p| p.use_pdsch_for_cqi && p.noise_psd.len() != blocks);
    if let (true, Some(s)) = (stale, sim.get::<LteUePhy>(phy).ok().and_then(|p| p.dl_sphy)) {
        let noise = sim.get::<LteSpectrumPhy>(s).map(|s| s.noise().to_vec()).unwrap_or_default();
        if let Ok(p) = sim.get_mut::<LteUePhy>(phy) {
            p.noise_psd = noise;
        }
    }
    let Ok(p) = sim.get_mut::<LteUePhy>(phy) else { return };
    measure_rsrq(p, avg);
    let mut sinr = std::mem::take(&mut p.mixed_sinr);
    if p.use_pdsch_for_cqi {
        mixed_sinr(p, avg, &mut sinr);
    } else {
        sinr.clear();
        sinr.extend_from_slice(avg.sinr.values());
    }
    if p.rnti != 0 {
        report_cqi(p, now, &sinr);
    }
    report_rsrp_sinr(p, now, avg, &sinr);
    p.mixed_sinr = sinr;
    let indication = if p.rlf.enabled && connected {
        let n = avg.sinr.values().len().max(1) as f64;
        p.rlf.sample(10.0 * (avg.sinr.values().iter().sum::<f64>() / n).log10())
    } else {
        None
    };
    if let Some(pc) = p.power_control.filter(|_| p.enable_power_control) {
        // The received power of the control region over the band (ns-3's RSRP for the path
        // loss: a sum over the blocks, not a mean).
        let total_w: f64 = avg.rx_power.values().iter().map(|v| v * super::spectrum::RB_WIDTH_HZ).sum();
        if let Ok(c) = sim.get_mut::<LteUePowerControl>(pc) {
            c.set_rsrp(10.0 * total_w.log10() + 30.0);
        }
    }
    if let Some(i) = indication {
        super::rrc::sync_indication(sim, rrc, i);
    }
    let Ok(p) = sim.get::<LteUePhy>(phy) else { return };
    let (mac, dl_sphy, rbg) = (p.mac, p.dl_sphy, rbg_size(p.dl_bandwidth));
    let mut grants = Vec::new();
    for m in messages.into_iter().flatten() {
        let rnti = sim.get::<LteUePhy>(phy).map_or(0, |p| p.rnti);
        match m {
            ControlMessage::Mib => super::rrc::mib_received(sim, rrc),
            ControlMessage::Sib1 { cell, q_rx_lev_min } => {
                super::rrc::sib1_received(sim, rrc, *cell, *q_rx_lev_min)
            }
            ControlMessage::Rar { ra_rnti, entries } => {
                if let Some(mac) = mac {
                    rar_received(sim, mac, *ra_rnti, entries);
                }
            }
            ControlMessage::DlDci(d) if rnti != 0 && d.rnti == rnti => {
                let tb = ExpectedTb {
                    rnti,
                    ndi: d.ndi,
                    size: d.tb_size,
                    mcs: d.mcs,
                    rbs: d.rbs(rbg),
                    harq: d.harq,
                    rv: d.rv,
                };
                if let Some(sp) = dl_sphy.and_then(|s| sim.get_mut::<LteSpectrumPhy>(s).ok()) {
                    sp.add_expected_tb(tb);
                }
            }
            ControlMessage::UlDci(d) if rnti != 0 && d.rnti == rnti => grants.push(d.clone()),
            _ => {}
        }
    }
    if let Ok(p) = sim.get_mut::<LteUePhy>(phy) {
        for g in &grants {
            p.rb_queue.push(g.rbs());
            if let Some(s) = &p.phy_stats {
                // Stamped with the subframe it goes in; ns-3's UE never counts uplink
                // retransmissions here (its HARQ module only learns downlink ones): RV 0.
                let (ms, cell, imsi, rnti) =
                    (now.as_millis() + UL_PUSCH_TTIS_DELAY as i64, p.cell, p.imsi, g.rnti);
                s.borrow_mut().ul_tx(PhyBlock {
                    ms,
                    cell,
                    imsi,
                    rnti,
                    mcs: g.mcs,
                    size: g.tb_size,
                    rv: 0,
                    ndi: g.ndi,
                });
            }
        }
    }
    for g in grants {
        if let Some(mac) = mac {
            ul_grant(sim, mac, g);
        }
    }
}

/// The CQI reports due at `now`, from the control region's SINR: the wideband one when its
/// period has passed, then the subband one when its own has (ns-3 checks both each subframe and
/// sends both, which with one-subframe periods happens every other subframe).
fn report_cqi(p: &mut LteUePhy, now: Time, sinr: &[f64]) {
    let wideband_due = now > p.last_wideband + p.cqi_period;
    let subband_due = now > p.last_subband + p.cqi_period;
    if !wideband_due && !subband_due {
        return;
    }
    if p.cqi_memo.as_ref().is_none_or(|(s, _, _)| s != sinr) {
        let rbg = rbg_size(p.dl_bandwidth);
        let wide = p.amc.cqi_feedbacks(sinr, sinr.len());
        let wideband = average_cqi(&wide, wide.len());
        let per_rb = p.amc.cqi_feedbacks(sinr, rbg);
        let subband = per_rb.chunks(rbg).filter(|c| c.len() == rbg).map(|c| average_cqi(c, rbg)).collect();
        p.cqi_memo = Some((sinr.to_vec(), wideband, subband));
    }
    let Some((_, wideband, subband)) = &p.cqi_memo else { return };
    let (wideband, subband) = (*wideband, subband.clone());
    if wideband_due {
        p.last_wideband = now;
        p.ctrl_queue.push(ControlMessage::DlCqi(DlCqiReport::Wideband { rnti: p.rnti, cqi: wideband }));
    }
    if subband_due {
        p.last_subband = now;
        p.ctrl_queue.push(ControlMessage::DlCqi(DlCqiReport::Subband { rnti: p.rnti, cqi: subband }));
    }
}

/// ns-3's integer average of per-block CQIs (blocks without one count as 0 over `n`; a
/// wideband report without any block is CQI 1).
fn average_cqi(cqis: &[Option<u8>], n: usize) -> u8 {
    let known: Vec<u32> = cqis.iter().flatten().map(|&c| u32::from(c)).collect();
    if known.is_empty() {
        return 1;
    }
    let divisor = if n == cqis.len() { known.len() } else { n };
    (known.iter().sum::<u32>() / divisor as u32) as u8
}

/// ns-3's mixed SINR (`UsePdschForCqiGeneration`): the control region's reference-signal
/// power over the interference and noise of the last PDSCH (the noise alone when none was
/// measured since the last report). The blocks past the last whole resource block group take
/// the mean of the others, as ns-3 does (its mean stops one block early).
fn mixed_sinr(p: &mut LteUePhy, avg: &RxAverages, out: &mut Vec<f64>) {
    let n = avg.rx_power.values().len();
    let measured = std::mem::take(&mut p.data_interference_fresh) && p.data_interference.len() == n;
    let below = if measured { &p.data_interference } else { &p.noise_psd };
    out.clear();
    if below.len() != n {
        out.extend_from_slice(avg.sinr.values());
        return;
    }
    out.extend(avg.rx_power.values().iter().zip(below).map(|(s, i)| s / i));
    let modulo = n % rbg_size(n as u16);
    let used = n.saturating_sub(1 + modulo);
    if used > 0 {
        let mean = out[..used].iter().sum::<f64>() / used as f64;
        out[n - modulo..].iter_mut().for_each(|v| *v = mean);
    }
}

fn report_rsrp_sinr(p: &mut LteUePhy, now: Time, avg: &RxAverages, sinr: &[f64]) {
    p.rsrp_sinr_samples += 1;
    if p.rsrp_sinr_samples < p.rsrp_sinr_sample_period {
        return;
    }
    p.rsrp_sinr_samples = 0;
    let n = avg.rx_power.values().len().max(1) as f64;
    // Per resource element: the channel is flat within a block of 12 subcarriers (ns-3).
    let rsrp_w =
        avg.rx_power.values().iter().map(|v| v * super::spectrum::RB_WIDTH_HZ / 12.0).sum::<f64>() / n;
    let sinr = sinr.iter().sum::<f64>() / sinr.len().max(1) as f64;
    p.report_rsrp_sinr.fire(now, &(p.cell, p.rnti, rsrp_w, sinr, 0));
    if let Some(s) = &p.phy_stats {
        s.borrow_mut().dl_rsrp_sinr(now, p.cell, p.imsi, p.rnti, rsrp_w, sinr);
    }
}

fn data_received(sim: &mut Simulation, phy: ObjectId, outcomes: Vec<TbOutcome>, avg: &RxAverages) {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<LteUePhy>(phy) else { return };
    if p.use_pdsch_for_cqi {
        p.data_interference.clear();
        p.data_interference.extend_from_slice(avg.interference.values());
        p.data_interference_fresh = true;
    }
    let rnti = p.rnti;
    let mut delivered = Vec::new();
    for o in outcomes.into_iter().filter(|o| o.tb.rnti == rnti) {
        if let Some(s) = &p.phy_stats {
            let (cell, imsi, mcs, size, rv, ndi) = (p.cell, p.imsi, o.tb.mcs, o.tb.size, o.tb.rv, o.tb.ndi);
            s.borrow_mut()
                .dl_rx(PhyBlock { ms: now.as_millis(), cell, imsi, rnti, mcs, size, rv, ndi }, o.ok);
        }
        p.ctrl_queue.push(ControlMessage::DlHarq { rnti, harq: o.tb.harq, ack: o.ok });
        delivered.extend(o.pdus);
    }
    if let Some(mac) = p.mac {
        deliver_up(sim, mac, delivered);
    }
}

/// PDUs arrived at the MAC: each goes to its logical channel's RLC entity.
pub(crate) fn deliver_up(sim: &mut Simulation, mac: ObjectId, pdus: Vec<MacPdu>) {
    for pdu in pdus {
        let Some(r) = sim.get::<LteUeMac>(mac).ok().and_then(|m| m.rlcs.get(&pdu.lcid).copied()) else {
            continue;
        };
        rlc::receive(sim, r, pdu);
    }
}

/// An RLC entity's buffer changed: a buffer status report goes with the next subframe.
pub(crate) fn buffer_changed(sim: &mut Simulation, mac: ObjectId) {
    if let Ok(m) = sim.get_mut::<LteUeMac>(mac) {
        m.fresh_bsr = true;
    }
}

/// The MAC's subframe: a buffer status report if a queue changed.
fn mac_subframe(sim: &mut Simulation, mac: ObjectId) {
    let Ok(m) = sim.get_mut::<LteUeMac>(mac) else { return };
    if !m.fresh_bsr || m.rnti == 0 {
        return;
    }
    m.fresh_bsr = false;
    let (rnti, phy) = (m.rnti, m.phy);
    let Ok(m) = sim.get::<LteUeMac>(mac) else { return };
    let bytes = m.rlcs.iter().map(|(&lcid, &r)| (lcid, rlc::buffer_status(sim, r).total())).collect();
    if let Some(p) = phy.and_then(|p| sim.get_mut::<LteUePhy>(p).ok()) {
        p.ctrl_queue.push(ControlMessage::Bsr { rnti, bytes });
    }
}

/// An uplink grant: new PDUs from the active logical channels sharing the block, or the
/// process's PDUs again.
fn ul_grant(sim: &mut Simulation, mac: ObjectId, dci: UlDci) {
    let Ok(m) = sim.get::<LteUeMac>(mac) else { return };
    let harq = usize::from(dci.harq) % HARQ_PROCESSES;
    let pdus = if dci.ndi {
        let channels = m.rlcs.len();
        let share = u32::from(dci.tb_size) / channels.max(1) as u32;
        let mut pdus = Vec::with_capacity(channels);
        // By position: the RLC needs the simulation while the MAC's map is looked at.
        for k in 0..channels {
            let Some(r) = sim.get::<LteUeMac>(mac).ok().and_then(|m| m.rlcs.values().nth(k).copied()) else {
                break;
            };
            if share > 0 && rlc::buffer_status(sim, r).total() > 0 {
                pdus.extend(rlc::tx_opportunity(sim, r, share));
            }
        }
        let Ok(m) = sim.get_mut::<LteUeMac>(mac) else { return };
        m.harq[harq] = pdus.clone();
        pdus
    } else {
        m.harq[harq].clone()
    };
    let Some(phy) = sim.get::<LteUeMac>(mac).ok().and_then(|m| m.phy) else { return };
    if let Ok(p) = sim.get_mut::<LteUePhy>(phy) {
        for pdu in pdus {
            p.pdu_queue.push(pdu);
        }
    }
}

/// The UE synchronises with cell `cell` (its subframes start; it listens to the cell).
pub(crate) fn synchronise(sim: &mut Simulation, phy: ObjectId, cell: u16) {
    let Ok(p) = sim.get_mut::<LteUePhy>(phy) else { return };
    p.cell = cell;
    let dl = p.dl_sphy;
    if let Some(s) = dl.and_then(|s| sim.get_mut::<LteSpectrumPhy>(s).ok()) {
        s.set_cell(cell);
    }
    start(sim, phy);
}

/// SIB2 configured the uplink: the PHY may send; the cell's reference signal power
/// (`reference_dbm`) is the power control's.
pub(crate) fn configure_uplink(sim: &mut Simulation, phy: ObjectId, reference_dbm: f64) {
    let Ok(p) = sim.get_mut::<LteUePhy>(phy) else { return };
    p.ul_configured = true;
    let (pc, cell) = (p.power_control, p.cell);
    if let Some(c) = pc.and_then(|pc| sim.get_mut::<LteUePowerControl>(pc).ok()) {
        c.set_reference_signal_power(reference_dbm);
        c.cell = cell;
    }
}

/// The RRC connection set-up's SRS configuration.
pub(crate) fn configure_srs(sim: &mut Simulation, phy: ObjectId, periodicity: u32, offset: u32) {
    let now = sim.now();
    if let Ok(p) = sim.get_mut::<LteUePhy>(phy) {
        p.srs = (periodicity, offset);
        p.srs_start = now + TTI;
    }
}

/// Starts a contention-based random access (TS 36.321 §5.1.1).
pub(crate) fn start_random_access(sim: &mut Simulation, mac: ObjectId) {
    if let Ok(m) = sim.get_mut::<LteUeMac>(mac) {
        m.ra.transmissions = 0;
    }
    send_preamble(sim, mac);
}

/// A random preamble, sent in the next subframe; the response is awaited from 3 subframes on
/// for `RA_RESPONSE_WINDOW` subframes (TS 36.321 §5.1.2–5.1.4).
fn send_preamble(sim: &mut Simulation, mac: ObjectId) {
    let Ok(m) = sim.get_mut::<LteUeMac>(mac) else { return };
    let rap =
        m.preamble_draw.as_mut().map_or(0, RandomVariable::integer).min(NUMBER_OF_RA_PREAMBLES - 1) as u8;
    m.ra.preamble = Some(rap);
    m.ra.ra_rnti = (m.subframe.subframe - 1) as u8;
    m.ra.waiting = false;
    let phy = m.phy;
    if let Some(p) = phy.and_then(|p| sim.get_mut::<LteUePhy>(p).ok()) {
        p.ctrl_queue.push_first(ControlMessage::RachPreamble { rap_id: rap });
    }
    let _ = sim.schedule_call(
        Time::from_millis(3),
        |sim, mac, _| {
            if let Ok(m) = sim.get_mut::<LteUeMac>(mac) {
                m.ra.waiting = true;
            }
        },
        mac,
        0,
    );
    let timeout = sim.schedule_call(Time::from_millis(3 + RA_RESPONSE_WINDOW), ra_timeout, mac, 0).ok();
    if let Ok(m) = sim.get_mut::<LteUeMac>(mac) {
        m.ra.timeout = timeout;
    }
}

fn ra_timeout(sim: &mut Simulation, mac: ObjectId, _: u64) {
    let Ok(m) = sim.get_mut::<LteUeMac>(mac) else { return };
    m.ra.waiting = false;
    m.ra.timeout = None;
    m.ra.transmissions += 1;
    if m.ra.transmissions > PREAMBLE_TRANS_MAX {
        m.ra.preamble = None;
        tracing::warn!(target: "iodsim::lte", "random access failed after {PREAMBLE_TRANS_MAX} preambles");
        return;
    }
    send_preamble(sim, mac);
}

/// A random access response: if it answers this UE's preamble, the temporary C-RNTI it gives
/// is the UE's and the access succeeded (two UEs with one preamble are never answered, so no
/// contention resolution is needed, as in ns-3).
fn rar_received(sim: &mut Simulation, mac: ObjectId, ra_rnti: u8, entries: &[(u8, u16)]) {
    let Ok(m) = sim.get_mut::<LteUeMac>(mac) else { return };
    if !m.ra.waiting || ra_rnti != m.ra.ra_rnti {
        return;
    }
    let Some(&(_, rnti)) = entries.iter().find(|(rap, _)| Some(*rap) == m.ra.preamble) else { return };
    m.ra.waiting = false;
    m.ra.preamble = None;
    m.rnti = rnti;
    let (timeout, phy, rrc) = (m.ra.timeout.take(), m.phy, m.rrc);
    if let Some(t) = timeout {
        sim.cancel(t);
    }
    let pc = phy.and_then(|p| sim.get_mut::<LteUePhy>(p).ok()).and_then(|p| {
        p.rnti = rnti;
        p.power_control
    });
    if let Some(c) = pc.and_then(|pc| sim.get_mut::<LteUePowerControl>(pc).ok()) {
        c.rnti = rnti;
    }
    if let Some(rrc) = rrc {
        super::rrc::random_access_successful(sim, rrc, rnti);
    }
}

/// The layer-3 filter coefficient k of the RSRP (ns-3's default, as the eNB's): a = ½^(k/4).
const RSRP_FILTER_COEFFICIENT: u8 = 4;

/// `ns3::LteUePowerControl`: the UE's uplink power (3GPP TS 36.213 §5.1). The path loss is the
/// serving cell's reference signal power (its eNB's `TxPower`, from SIB2) less the RSRP of its
/// control regions (their received power over the band), filtered as layer 3 with coefficient
/// 4 (each new sample weighs ½); the PUSCH takes
/// `min(Pcmax, max(Pcmin, 10·log10(M) + PoNominalPusch + PoUePusch + Alpha·PL + f))` on its
/// M blocks, the PUCCH the last PUSCH power, the SRS
/// `−10.5 + 1.5·PsrsOffset + 10·log10(M_srs) + PoNominalPusch + PoUePusch + Alpha·PL + f`.
/// The closed-loop correction f accumulates the grants' TPC commands, which ns-3's schedulers
/// (and ours) always send as "0 dB".
#[derive(Debug)]
pub struct LteUePowerControl {
    closed_loop: bool,
    accumulation: bool,
    alpha: f64,
    pcmax: f64,
    pcmin: f64,
    po_nominal_pusch: i32,
    po_ue_pusch: i32,
    psrs_offset: i32,
    reference_signal_power: f64,
    rsrp: Option<f64>,
    fc: f64,
    last_pusch: f64,
    pub(crate) cell: u16,
    pub(crate) rnti: u16,
    report_pusch: TracedCallback<(u16, u16, f64)>,
    report_pucch: TracedCallback<(u16, u16, f64)>,
    report_srs: TracedCallback<(u16, u16, f64)>,
}

impl Default for LteUePowerControl {
    fn default() -> Self {
        LteUePowerControl {
            closed_loop: true,
            accumulation: true,
            alpha: 1.0,
            pcmax: 23.0,
            pcmin: -40.0,
            po_nominal_pusch: -80,
            po_ue_pusch: 0,
            psrs_offset: 7,
            reference_signal_power: 30.0,
            rsrp: None,
            fc: 0.0,
            last_pusch: 23.0,
            cell: 0,
            rnti: 0,
            report_pusch: TracedCallback::default(),
            report_pucch: TracedCallback::default(),
            report_srs: TracedCallback::default(),
        }
    }
}

impl Object for LteUePowerControl {}

impl ObjectType for LteUePowerControl {
    const NAME: &'static str = "ns3::LteUePowerControl";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Uplink power control of the PUSCH, PUCCH and SRS (TS 36.213 5.1).")
            .group("Lte")
            .attr(
                "ClosedLoop",
                "Whether TPC commands correct the power.",
                AttrKind::Bool,
                true,
                |c| c.closed_loop,
                |c, v| c.closed_loop = v,
            )
            .attr(
                "AccumulationEnabled",
                "Whether TPC commands accumulate (else they are absolute).",
                AttrKind::Bool,
                true,
                |c| c.accumulation,
                |c, v| c.accumulation = v,
            )
            .attr(
                "Alpha",
                "Path loss compensation factor.",
                AttrKind::double(Unit::Dimensionless).min(0.0).max(1.0),
                1.0,
                |c| c.alpha,
                |c, v| c.alpha = v,
            )
            .attr(
                "Pcmax",
                "Largest UE power.",
                AttrKind::double(Unit::Dbm),
                23.0,
                |c| c.pcmax,
                |c, v| c.pcmax = v,
            )
            .attr(
                "Pcmin",
                "Smallest UE power.",
                AttrKind::double(Unit::Dbm),
                -40.0,
                |c| c.pcmin,
                |c, v| c.pcmin = v,
            )
            .attr(
                "PoNominalPusch",
                "Cell-specific nominal PUSCH power per block (dBm, −126 to 24).",
                AttrKind::int(Unit::Dimensionless).min(-126.0).max(24.0),
                -80i32,
                |c| c.po_nominal_pusch,
                |c, v| c.po_nominal_pusch = v,
            )
            .attr(
                "PoUePusch",
                "UE-specific PUSCH power offset (dB, −8 to 7).",
                AttrKind::int(Unit::Dimensionless).min(-8.0).max(7.0),
                0i32,
                |c| c.po_ue_pusch,
                |c, v| c.po_ue_pusch = v,
            )
            .attr(
                "PsrsOffset",
                "SRS power offset index (0 to 15).",
                AttrKind::int(Unit::Dimensionless).min(0.0).max(15.0),
                7i32,
                |c| c.psrs_offset,
                |c, v| c.psrs_offset = v,
            )
            .trace("ReportPuschTxPower", "PUSCH power (cell, RNTI, dBm).", |c| &mut c.report_pusch)
            .trace("ReportPucchTxPower", "PUCCH power (cell, RNTI, dBm).", |c| &mut c.report_pucch)
            .trace("ReportSrsTxPower", "SRS power (cell, RNTI, dBm).", |c| &mut c.report_srs)
    }
}
register_type!(LteUePowerControl);

impl LteUePowerControl {
    /// The serving cell's reference signal power (dBm, SIB2).
    pub fn set_reference_signal_power(&mut self, dbm: f64) {
        self.reference_signal_power = dbm;
    }

    /// A new RSRP sample (dBm, total over the band): layer-3 filtered.
    pub fn set_rsrp(&mut self, dbm: f64) {
        let a = 0.5f64.powf(f64::from(RSRP_FILTER_COEFFICIENT) / 4.0);
        self.rsrp = Some(self.rsrp.map_or(dbm, |r| (1.0 - a) * r + a * dbm));
    }

    /// The filtered path loss (dB).
    pub fn path_loss(&self) -> f64 {
        self.rsrp.map_or(0.0, |r| self.reference_signal_power - r)
    }

    fn clamp(&self, p: f64) -> f64 {
        p.max(self.pcmin).min(self.pcmax)
    }

    fn open_loop(&self) -> f64 {
        f64::from(self.po_nominal_pusch + self.po_ue_pusch) + self.alpha * self.path_loss() + self.fc
    }

    /// A TPC command (0 to 3) from a grant.
    pub fn report_tpc(&mut self, tpc: u8) {
        if !self.closed_loop {
            return;
        }
        let delta = match (self.accumulation, tpc) {
            (true, 0) => -1.0,
            (true, 1) => 0.0,
            (true, 2) => 1.0,
            (true, _) => 3.0,
            (false, 0) => -4.0,
            (false, 1) => -1.0,
            (false, 2) => 1.0,
            (false, _) => 4.0,
        };
        self.fc = if self.accumulation { self.fc + delta } else { delta };
    }

    /// The PUSCH power on `blocks` blocks at `now` (fires `ReportPuschTxPower`).
    pub fn pusch(&mut self, now: Time, blocks: usize) -> f64 {
        let p = self.clamp(
            10.0 * (blocks.max(1) as f64).log10() * f64::from(u8::from(blocks > 0)) + self.open_loop(),
        );
        self.last_pusch = p;
        self.report_pusch.fire(now, &(self.cell, self.rnti, p));
        p
    }

    /// The PUCCH power: the last PUSCH power (ns-3).
    pub fn pucch(&mut self, now: Time) -> f64 {
        let p = self.last_pusch;
        self.report_pucch.fire(now, &(self.cell, self.rnti, p));
        p
    }

    /// The SRS power over `blocks` blocks.
    pub fn srs(&mut self, now: Time, blocks: usize) -> f64 {
        let offset = -10.5 + 1.5 * f64::from(self.psrs_offset);
        let p = self.clamp(offset + 10.0 * (blocks.max(1) as f64).log10() + self.open_loop());
        self.report_srs.fire(now, &(self.cell, self.rnti, p));
        p
    }
}

/// T310 started: the PHY watches for in-sync frames.
pub(crate) fn start_in_sync_detection(sim: &mut Simulation, phy: ObjectId) {
    if let Ok(p) = sim.get_mut::<LteUePhy>(phy) {
        p.rlf.reset();
        p.rlf.in_sync = false;
    }
}

/// The link recovered (or the UE left the cell): monitoring starts over.
pub(crate) fn reset_rlf(sim: &mut Simulation, phy: ObjectId) {
    if let Ok(p) = sim.get_mut::<LteUePhy>(phy) {
        p.rlf.reset();
    }
}

/// Cell search again (ns-3's `ResetPhyAfterRlf`): synchronised with no cell, the downlink on
/// the six central blocks of the UE's own carrier.
pub(crate) fn search_cells(sim: &mut Simulation, phy: ObjectId) {
    let device = sim.get::<LteUePhy>(phy).ok().and_then(|p| p.device);
    let earfcn = device.and_then(|d| sim.get::<super::device::LteUeNetDevice>(d).ok()).map(|d| d.dl_earfcn);
    let Some(earfcn) = earfcn else { return };
    match super::spectrum::shared_rb_spectrum_model(sim, earfcn, 6) {
        Ok(search) => {
            if let Err(e) = tune_downlink(sim, phy, &search) {
                tracing::warn!(target: "iodsim::lte", "the UE could not return to cell search: {e}");
            }
        }
        Err(e) => tracing::warn!(target: "iodsim::lte", "the UE could not return to cell search: {e}"),
    }
    synchronise(sim, phy, 0);
}

/// The UE left its cell (radio link failure): no RNTI, no uplink, nothing queued.
pub(crate) fn leave_cell(sim: &mut Simulation, phy: ObjectId) {
    let Ok(p) = sim.get_mut::<LteUePhy>(phy) else { return };
    p.rnti = 0;
    p.ul_configured = false;
    p.srs = (0, 0);
    p.ctrl_queue = SlotQueue::new(UL_PUSCH_TTIS_DELAY);
    p.pdu_queue = SlotQueue::new(UL_PUSCH_TTIS_DELAY);
    p.rb_queue = SlotQueue::new(UL_PUSCH_TTIS_DELAY);
    p.rlf.reset();
    let mac = p.mac;
    if let Some(m) = mac.and_then(|m| sim.get_mut::<LteUeMac>(m).ok()) {
        m.rnti = 0;
        m.rlcs.clear();
        m.harq = Default::default();
        m.fresh_bsr = false;
        let ra = std::mem::take(&mut m.ra);
        if let Some(t) = ra.timeout {
            sim.cancel(t);
        }
    }
}

/// Tunes the UE to a carrier: the downlink on `dl`'s blocks, the uplink on `ul`'s.
pub(crate) fn tune(
    sim: &mut Simulation,
    phy: ObjectId,
    dl: &Rc<SpectrumModel>,
    ul: &Rc<SpectrumModel>,
) -> Result<(), crate::spectrum::channel::SpectrumChannelError> {
    tune_downlink(sim, phy, dl)?;
    tune_uplink(sim, phy, ul)
}

/// Receives the downlink on `dl`'s blocks (ns-3 `SetDlBandwidth`: six blocks from the
/// synchronisation to the MIB, then the cell's).
pub(crate) fn tune_downlink(
    sim: &mut Simulation,
    phy: ObjectId,
    dl: &Rc<SpectrumModel>,
) -> Result<(), crate::spectrum::channel::SpectrumChannelError> {
    let Ok(p) = sim.get_mut::<LteUePhy>(phy) else { return Ok(()) };
    p.dl_bandwidth = dl.len() as u16;
    p.dl_model = Some(Rc::clone(dl));
    p.data_interference_fresh = false;
    let (Some(dl_sphy), Some(dl_ch), nf) = (p.dl_sphy, p.dl_channel, p.noise_figure_db) else {
        return Ok(());
    };
    if let Ok(s) = sim.get_mut::<LteSpectrumPhy>(dl_sphy) {
        s.configure(super::spectrum_phy::PhySide::UeDownlink, phy, dl, nf);
    }
    crate::spectrum::channel::set_rx_model(sim, dl_ch, dl_sphy, Rc::clone(dl))
}

/// Sends the uplink on `ul`'s blocks (its endpoint on the uplink channel from the first time).
fn tune_uplink(
    sim: &mut Simulation,
    phy: ObjectId,
    ul: &Rc<SpectrumModel>,
) -> Result<(), crate::spectrum::channel::SpectrumChannelError> {
    use crate::spectrum::channel::{attach, endpoint_of, set_rx_model};
    let Ok(p) = sim.get_mut::<LteUePhy>(phy) else { return Ok(()) };
    p.ul_model = Some(Rc::clone(ul));
    let (dl_sphy, ul_sphy, dl_ch, ul_ch, nf, ul_attached) =
        (p.dl_sphy, p.ul_sphy, p.dl_channel, p.ul_channel, p.noise_figure_db, p.ul_attached);
    p.ul_attached = true;
    let (Some(dl_sphy), Some(ul_sphy), Some(dl_ch), Some(ul_ch)) = (dl_sphy, ul_sphy, dl_ch, ul_ch) else {
        return Ok(());
    };
    if let Ok(s) = sim.get_mut::<LteSpectrumPhy>(ul_sphy) {
        s.configure(super::spectrum_phy::PhySide::UeUplink, phy, ul, nf);
    }
    if ul_attached {
        return set_rx_model(sim, ul_ch, ul_sphy, Rc::clone(ul));
    }
    // The uplink endpoint is the downlink one's twin (same mobility, node, device).
    let Some(mut e) = endpoint_of(sim, dl_ch, dl_sphy) else { return Ok(()) };
    (e.phy, e.rx_model, e.deliver) = (ul_sphy, Rc::clone(ul), None);
    attach(sim, ul_ch, e)
}

/// Records the serving eNB device (the UE device's `TargetEnb`) after a cell search.
pub(crate) fn set_serving_device(sim: &mut Simulation, phy: ObjectId, enb: ObjectId) {
    let Some(device) = sim.get::<LteUePhy>(phy).ok().and_then(|p| p.device) else { return };
    if let Ok(d) = sim.get_mut::<super::device::LteUeNetDevice>(device) {
        d.enb = Some(enb);
    }
}
