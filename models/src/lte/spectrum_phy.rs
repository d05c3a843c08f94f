//! `ns3::LteSpectrumPhy`: one direction of an LTE device on a spectrum channel. A UE has one on
//! the downlink channel (it receives the control region and the PDSCH of its cell) and one on
//! the uplink channel (it transmits); an eNB the reverse.
//!
//! Every signal that arrives is added to the receiver's [`LteInterference`]; a frame of the
//! PHY's own cell of the kind it listens to starts (or, arriving at the same instant, joins) a
//! reception. At the reception's end the per-block SINR averaged over it decides:
//! - the control region: lost with the PCFICH/PDCCH error rate of its SINR
//!   (`CtrlErrorModelEnabled`), else its messages go to the PHY;
//! - data: each transport block announced by a DCI (`add_expected_tb`) fails with the MIESM
//!   error rate of its blocks, given the earlier transmissions of the same HARQ process
//!   (`DataErrorModelEnabled`); one uniform draw from the PHY's own stream per decision;
//! - an SRS: its SINR goes to the eNB PHY for the uplink CQI.
//!
//! There is no propagation delay on LTE channels (as in ns-3's LTE helper), so the frames of
//! one subframe arrive together.

use super::interference::{LteInterference, RxAverages};
use super::messages::{ControlMessage, LteFrame, MacPdu};
use super::mi_error_model::{pcfich_pdcch_error, tb_error, HarqTransmission};
use crate::spectrum::channel::SpectrumArrival;
use crate::spectrum::{SpectrumModel, SpectrumValue};
use iodsim_core::random::RandomVariable;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, AttrKind, Object, ObjectId, ObjectType, Simulation, Time, TracedCallback};
use std::collections::BTreeMap;
use std::rc::Rc;

/// Which end of which link a spectrum PHY is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PhySide {
    /// A UE's downlink receiver.
    #[default]
    UeDownlink,
    /// A UE's uplink transmitter.
    UeUplink,
    /// An eNB's downlink transmitter.
    EnbDownlink,
    /// An eNB's uplink receiver.
    EnbUplink,
}

/// A transport block a DCI announced.
#[derive(Clone, Debug, PartialEq)]
pub struct ExpectedTb {
    /// The UE.
    pub rnti: u16,
    /// New data (resets the process's HARQ history).
    pub ndi: bool,
    /// Size (bytes).
    pub size: u16,
    /// Modulation and coding scheme.
    pub mcs: u8,
    /// Its resource blocks.
    pub rbs: Vec<usize>,
    /// HARQ process.
    pub harq: u8,
    /// Redundancy version.
    pub rv: u8,
}

/// The outcome of one transport block.
#[derive(Clone, Debug)]
pub struct TbOutcome {
    /// The block.
    pub tb: ExpectedTb,
    /// Decoded.
    pub ok: bool,
    /// Its PDUs (empty when it failed).
    pub pdus: Vec<MacPdu>,
}

/// ns-3's `PhyReceptionStatParameters` (the `DlPhyReception` and `UlPhyReception` traces).
#[derive(Clone, Debug, PartialEq)]
pub struct PhyReceptionStats {
    /// Milliseconds.
    pub timestamp_ms: i64,
    /// Cell.
    pub cell_id: u16,
    /// UE.
    pub rnti: u16,
    /// Modulation and coding scheme.
    pub mcs: u8,
    /// Size (bytes).
    pub size: u16,
    /// Redundancy version.
    pub rv: u8,
    /// New data.
    pub ndi: bool,
    /// Decoded.
    pub correct: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RxKind {
    DlCtrl,
    DlData,
    UlData,
    UlSrs,
}

#[derive(Debug)]
struct Reception {
    kind: RxKind,
    start: Time,
    frames: Vec<Rc<LteFrame>>,
}

/// The spectrum PHY.
#[derive(Debug, Default)]
pub struct LteSpectrumPhy {
    data_error_model: bool,
    ctrl_error_model: bool,
    draw: Option<RandomVariable>,
    side: PhySide,
    owner: Option<ObjectId>,
    cell: u16,
    interference: Option<LteInterference>,
    /// The averages of the last reception (buffers reused).
    averages: Option<RxAverages>,
    rx: Option<Reception>,
    expected: Vec<ExpectedTb>,
    harq: BTreeMap<(u16, u8), Vec<HarqTransmission>>,
    dl_reception: TracedCallback<PhyReceptionStats>,
    ul_reception: TracedCallback<PhyReceptionStats>,
    ctrl_memo: Option<(Vec<f64>, f64)>,
    /// Receive every PDSCH of the cell, for its interference (the UE's mixed CQI), not only
    /// those that carry a block for this UE.
    pub(crate) measure_every_pdsch: bool,
    /// The frame list of the last reception, reused by the next.
    spare_frames: Vec<Rc<LteFrame>>,
}

impl Object for LteSpectrumPhy {}

impl ObjectType for LteSpectrumPhy {
    const NAME: &'static str = "ns3::LteSpectrumPhy";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("One direction of an LTE device on a spectrum channel.")
            .group("Lte")
            .attr(
                "DataErrorModelEnabled",
                "Whether data blocks fail with the MIESM error rate.",
                AttrKind::Bool,
                true,
                |p| p.data_error_model,
                |p, v| p.data_error_model = v,
            )
            .attr(
                "CtrlErrorModelEnabled",
                "Whether the control region fails with the PCFICH/PDCCH error rate.",
                AttrKind::Bool,
                true,
                |p| p.ctrl_error_model,
                |p, v| p.ctrl_error_model = v,
            )
            .attr_text(
                "ErrorDraw",
                "Uniform draws deciding each reception.",
                AttrKind::Random,
                "ns3::UniformRandomVariable[Min=0.0|Max=1.0]",
                |p| p.draw.clone().expect("set at construction"),
                |p, v| p.draw = Some(v),
            )
            .trace("DlPhyReception", "A downlink block was received (or failed).", |p| &mut p.dl_reception)
            .trace("UlPhyReception", "An uplink block was received (or failed).", |p| &mut p.ul_reception)
    }
}
register_type!(LteSpectrumPhy);

/// Where a receiving spectrum PHY hands its receptions.
pub(crate) struct Handlers {
    /// The control region of the cell was received (`None`: lost).
    pub dl_ctrl: fn(&mut Simulation, ObjectId, Option<&[ControlMessage]>, &RxAverages),
    /// The PDSCH: the UE's blocks.
    pub dl_data: fn(&mut Simulation, ObjectId, Vec<TbOutcome>, &RxAverages),
    /// The PUSCHs of a subframe: the blocks and the control messages.
    pub ul_data: fn(&mut Simulation, ObjectId, Vec<TbOutcome>, Vec<ControlMessage>, &RxAverages),
    /// An SRS of UE `rnti`.
    pub ul_srs: fn(&mut Simulation, ObjectId, u16, &RxAverages),
    /// A control region with the PSS of cell `cell` arrives, received at PSD `psd` (any
    /// cell on the carrier).
    pub pss: fn(&mut Simulation, ObjectId, u16, &SpectrumValue),
}

impl LteSpectrumPhy {
    /// Wires the PHY: its side, its owner (the `LteUePhy` or `LteEnbPhy`), its receive model
    /// and noise figure.
    pub fn configure(
        &mut self,
        side: PhySide,
        owner: ObjectId,
        model: &Rc<SpectrumModel>,
        noise_figure_db: f64,
    ) {
        self.side = side;
        self.owner = Some(owner);
        self.interference = Some(LteInterference::new(super::spectrum::noise_psd(model, noise_figure_db)));
        let zeros = SpectrumValue::zeros(model);
        self.averages =
            Some(RxAverages { sinr: zeros.clone(), interference: zeros.clone(), rx_power: zeros });
    }

    /// The cell whose frames it receives.
    pub fn set_cell(&mut self, cell: u16) {
        self.cell = cell;
    }

    /// The PHY it belongs to (the eNB's or UE's).
    pub fn owner(&self) -> Option<ObjectId> {
        self.owner
    }

    /// Which end of which link.
    pub fn side(&self) -> PhySide {
        self.side
    }

    /// Changes the noise figure (the receive model stays).
    pub fn set_noise_figure(&mut self, nf_db: f64) {
        if let Some(i) = &mut self.interference {
            let model = Rc::clone(i.noise().model());
            i.set_noise(super::spectrum::noise_psd(&model, nf_db));
        }
    }

    /// A DCI announced a block for this PHY's next data reception.
    pub fn add_expected_tb(&mut self, tb: ExpectedTb) {
        if tb.ndi {
            self.harq.remove(&(tb.rnti, tb.harq));
        }
        self.expected.retain(|t| t.rnti != tb.rnti);
        self.expected.push(tb);
    }

    /// Forgets a UE (it left the cell).
    pub fn remove_ue(&mut self, rnti: u16) {
        self.expected.retain(|t| t.rnti != rnti);
        self.harq.retain(|(r, _), _| *r != rnti);
    }

    fn draw(&mut self) -> f64 {
        self.draw.as_mut().map_or(0.5, RandomVariable::value)
    }

    fn listens_to(&self, frame: &LteFrame) -> Option<RxKind> {
        if frame.cell() != self.cell {
            return None;
        }
        match (self.side, frame) {
            (PhySide::UeDownlink, LteFrame::DlCtrl { .. }) => Some(RxKind::DlCtrl),
            (PhySide::UeDownlink, LteFrame::DlData { .. }) => Some(RxKind::DlData),
            (PhySide::EnbUplink, LteFrame::UlData { .. }) => Some(RxKind::UlData),
            (PhySide::EnbUplink, LteFrame::UlSrs { .. }) => Some(RxKind::UlSrs),
            _ => None,
        }
    }

    /// The receiver's noise PSD (W/Hz per block; empty before it is configured).
    pub fn noise(&self) -> &[f64] {
        self.interference.as_ref().map_or(&[], |i| i.noise().values())
    }

    /// The PCFICH/PDCCH error rate over `sinr`, remembered for the next control region.
    fn ctrl_error(&mut self, sinr: &[f64]) -> f64 {
        match &self.ctrl_memo {
            Some((s, e)) if s.as_slice() == sinr => *e,
            _ => {
                let e = pcfich_pdcch_error(sinr);
                self.ctrl_memo = Some((sinr.to_vec(), e));
                e
            }
        }
    }

    /// Decides the expected blocks of a data reception over `sinr` and forgets them.
    fn decode(&mut self, now: Time, sinr: &SpectrumValue, frames: &[Rc<LteFrame>]) -> Vec<TbOutcome> {
        let expected = std::mem::take(&mut self.expected);
        let mut out = Vec::with_capacity(expected.len());
        for mut tb in expected {
            let history = self.harq.get(&(tb.rnti, tb.harq)).map_or(&[][..], Vec::as_slice);
            if self.side == PhySide::EnbUplink {
                // The uplink's redundancy version is its process's failed attempts (ns-3).
                tb.rv = history.len() as u8;
            }
            let stats = tb_error(sinr.values(), &tb.rbs, tb.size, tb.mcs, history).ok();
            let ok = match (&stats, self.data_error_model) {
                (_, false) => true,
                (Some(s), true) => self.draw() > s.tbler,
                (None, true) => false,
            };
            let key = (tb.rnti, tb.harq);
            match (ok, stats) {
                (true, _) => {
                    self.harq.remove(&key);
                }
                (false, Some(s)) => {
                    self.harq.entry(key).or_default().push(HarqTransmission::of(&s, tb.size, tb.mcs))
                }
                (false, None) => {}
            }
            let stats = PhyReceptionStats {
                timestamp_ms: now.as_millis(),
                cell_id: self.cell,
                rnti: tb.rnti,
                mcs: tb.mcs,
                size: tb.size,
                rv: tb.rv,
                ndi: tb.ndi,
                correct: ok,
            };
            match self.side {
                PhySide::UeDownlink => self.dl_reception.fire(now, &stats),
                _ => self.ul_reception.fire(now, &stats),
            }
            let pdus = if ok { pdus_of(frames, tb.rnti) } else { Vec::new() };
            out.push(TbOutcome { tb, ok, pdus });
        }
        out
    }
}

/// The PDUs of UE `rnti` in `frames`.
fn pdus_of(frames: &[Rc<LteFrame>], rnti: u16) -> Vec<MacPdu> {
    let mut out = Vec::new();
    for f in frames {
        if let LteFrame::DlData { pdus, .. } | LteFrame::UlData { pdus, .. } = &**f {
            out.extend(pdus.iter().filter(|p| p.rnti == rnti).cloned());
        }
    }
    out
}

/// A signal reached spectrum PHY `phy` (the channel's delivery function).
pub(crate) fn arrival(sim: &mut Simulation, phy: ObjectId, a: SpectrumArrival) {
    let now = sim.now();
    let Ok(frame) = a.payload.clone().downcast::<LteFrame>() else { return };
    let Ok(p) = sim.get_mut::<LteSpectrumPhy>(phy) else { return };
    if let (PhySide::UeDownlink, LteFrame::DlCtrl { cell, pss: true, .. }, Some(owner)) =
        (p.side, &*frame, p.owner)
    {
        (super::ue::HANDLERS.pss)(sim, owner, *cell, &a.psd);
    }
    let Ok(p) = sim.get_mut::<LteSpectrumPhy>(phy) else { return };
    let kind = p.listens_to(&frame);
    let joins = |rx: &Reception, kind| rx.kind == kind && rx.start == now;
    // A frame of the cell starts (or joins) a reception unless another is in progress; every
    // signal interferes. A PDSCH that carries no block for this UE is received (as ns-3) when
    // its interference makes the CQI, else it is only interference.
    let wanted = |k: RxKind| k != RxKind::DlData || p.measure_every_pdsch || !p.expected.is_empty();
    let receives = kind.filter(|&k| wanted(k) && p.rx.as_ref().is_none_or(|rx| joins(rx, k)));
    let Some(interference) = &mut p.interference else { return };
    let started = receives.is_some() && interference.start_rx(now, &a.psd).is_ok();
    interference.add_signal(now, a.psd, a.duration);
    let (true, Some(kind)) = (started, receives) else { return };
    match &mut p.rx {
        Some(rx) => rx.frames.push(frame),
        None => {
            let mut frames = std::mem::take(&mut p.spare_frames);
            frames.push(frame);
            p.rx = Some(Reception { kind, start: now, frames });
            let _ = sim.schedule_call(a.duration, end_rx, phy, 0);
        }
    }
}

fn end_rx(sim: &mut Simulation, phy: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<LteSpectrumPhy>(phy) else { return };
    let Some(rx) = p.rx.take() else { return };
    let (Some(interference), Some(mut avg)) = (p.interference.as_mut(), p.averages.take()) else { return };
    let received = interference.end_rx_into(now, &mut avg);
    let mut frames = if received { handle(sim, phy, rx, &avg) } else { rx.frames };
    frames.clear();
    if let Ok(p) = sim.get_mut::<LteSpectrumPhy>(phy) {
        // Unless the owner retuned the PHY meanwhile (new buffers for the new band).
        if p.averages.is_none() {
            p.averages = Some(avg);
        }
        p.spare_frames = frames;
    }
}

/// Hands a finished reception to the owner; gives its frame list back for reuse.
fn handle(sim: &mut Simulation, phy: ObjectId, mut rx: Reception, avg: &RxAverages) -> Vec<Rc<LteFrame>> {
    let now = sim.now();
    let Ok(p) = sim.get_mut::<LteSpectrumPhy>(phy) else { return rx.frames };
    let Some(owner) = p.owner else { return rx.frames };
    let handlers = match p.side {
        PhySide::UeDownlink => super::ue::HANDLERS,
        _ => super::enb::HANDLERS,
    };
    match rx.kind {
        RxKind::DlCtrl => {
            let error = if p.ctrl_error_model { p.ctrl_error(avg.sinr.values()) } else { 0.0 };
            let lost = error > 0.0 && p.draw() <= error;
            let messages = rx.frames.iter().find_map(|f| match &**f {
                LteFrame::DlCtrl { messages, .. } if !lost => Some(messages.as_slice()),
                _ => None,
            });
            (handlers.dl_ctrl)(sim, owner, messages, avg);
        }
        RxKind::DlData => {
            let outcomes = p.decode(now, &avg.sinr, &rx.frames);
            (handlers.dl_data)(sim, owner, outcomes, avg);
        }
        RxKind::UlData => {
            let outcomes = p.decode(now, &avg.sinr, &rx.frames);
            let mut messages = Vec::new();
            // The reception usually holds the only reference: the messages move out.
            for f in rx.frames.drain(..) {
                match Rc::try_unwrap(f) {
                    Ok(LteFrame::UlData { messages: m, .. }) => messages.extend(m),
                    Ok(_) => {}
                    Err(f) => {
                        if let LteFrame::UlData { messages: m, .. } = &*f {
                            messages.extend(m.iter().cloned());
                        }
                    }
                }
            }
            (handlers.ul_data)(sim, owner, outcomes, messages, avg);
        }
        RxKind::UlSrs => {
            for f in &rx.frames {
                if let LteFrame::UlSrs { rnti, .. } = &**f {
                    (handlers.ul_srs)(sim, owner, *rnti, avg);
                }
            }
        }
    }
    rx.frames
}

/// Puts `frame` on `channel` from spectrum PHY `sphy`.
pub(crate) fn send(
    sim: &mut Simulation,
    channel: ObjectId,
    sphy: ObjectId,
    psd: SpectrumValue,
    duration: Time,
    frame: LteFrame,
) {
    let tx = crate::spectrum::channel::SpectrumTx { psd, duration, payload: Rc::new(frame) };
    if let Err(e) = crate::spectrum::channel::transmit(sim, channel, sphy, &tx) {
        tracing::warn!(target: "iodsim::lte", "a frame was not sent: {e}");
    }
}
