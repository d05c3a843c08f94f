//! RRC (3GPP TS 36.331) with ns-3's ideal protocol (`UseIdealRrc`, IoD-Sim's setting): the
//! procedures and their timing are ns-3's, the RRC messages themselves go between the two RRC
//! objects without the radio (ns-3's `LteUeRrcProtocolIdeal` / `LteEnbRrcProtocolIdeal`, zero
//! delay), while what ns-3 sends over the air (MIB, random access preamble and response, SRS,
//! the data) goes over the air here too.
//!
//! Attachment to a given cell (ns-3 `LteHelper::Attach(ue, enb)`): the UE synchronises with the
//! cell and waits for its MIB (`IDLE_WAIT_MIB`, sent in subframe 1 of every frame), camps
//! (`IDLE_CAMPED_NORMALLY`) and waits for SIB2 (`IDLE_WAIT_SIB2`: the eNB sends system
//! information 16 ms after start, then every `SystemInformationPeriodicity`), then runs the
//! contention-based random access of its MAC (`IDLE_RANDOM_ACCESS`); the eNB gives each preamble
//! received alone a temporary C-RNTI and a UE context (`UeMap`, with its SRS configuration), the
//! response arrives, and the connection request, set-up and completion follow at once
//! (`IDLE_CONNECTING`, `CONNECTED_NORMALLY`, `ConnectionEstablished`); the data radio bearers
//! asked for are then set up at both ends (an RRC connection reconfiguration).

use super::bearer::EpsBearer;
use super::enb::LteEnbMac;
use super::measurement::{Event, MeasurementReport, Quantity, ReportConfig, TimerKind, UeMeasurements};
use super::nas::{EpcUeNas, NasState};
use super::pdcp::LtePdcp;
use super::rlc::{self, RlcSide};
use super::scheduler::FfMacScheduler;
use super::ue::LteUeMac;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{
    attr_enum, register_type, AttrKind, Object, ObjectId, ObjectType, Simulation, Time, TracedCallback, Unit,
};

/// The UE RRC's states (ns-3 `LteUeRrc::State`, by its names).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum UeRrcState {
    /// Before anything.
    #[default]
    IdleStart,
    /// Searching for cells.
    IdleCellSearch,
    /// Synchronised, waiting for the MIB and SIB1.
    IdleWaitMibSib1,
    /// Synchronised to a chosen cell, waiting for its MIB.
    IdleWaitMib,
    /// Waiting for SIB1.
    IdleWaitSib1,
    /// Camped on a cell.
    IdleCampedNormally,
    /// Waiting for SIB2 before connecting.
    IdleWaitSib2,
    /// Random access.
    IdleRandomAccess,
    /// Connection requested.
    IdleConnecting,
    /// Connected.
    ConnectedNormally,
    /// The radio link failed (T310 expired).
    ConnectedPhyProblem,
}
attr_enum!(UeRrcState {
    IdleStart => "IDLE_START",
    IdleCellSearch => "IDLE_CELL_SEARCH",
    IdleWaitMibSib1 => "IDLE_WAIT_MIB_SIB1",
    IdleWaitMib => "IDLE_WAIT_MIB",
    IdleWaitSib1 => "IDLE_WAIT_SIB1",
    IdleCampedNormally => "IDLE_CAMPED_NORMALLY",
    IdleWaitSib2 => "IDLE_WAIT_SIB2",
    IdleRandomAccess => "IDLE_RANDOM_ACCESS",
    IdleConnecting => "IDLE_CONNECTING",
    ConnectedNormally => "CONNECTED_NORMALLY",
    ConnectedPhyProblem => "CONNECTED_PHY_PROBLEM",
});

/// Which RLC a data radio bearer gets (ns-3 `LteEnbRrc::LteEpsBearerToRlcMapping_t`, by the
/// names of its attribute).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RlcMode {
    /// Saturation mode (ns-3's default without an EPC).
    #[default]
    SmAlways,
    /// Unacknowledged mode.
    UmAlways,
    /// Acknowledged mode.
    AmAlways,
    /// UM for bearers whose packet error loss rate is above 1e-5, AM for the others.
    PacketErrorRateBased,
}
attr_enum!(RlcMode {
    SmAlways => "RlcSmAlways",
    UmAlways => "RlcUmAlways",
    AmAlways => "RlcAmAlways",
    PacketErrorRateBased => "PacketErrorRateBased",
});

impl RlcMode {
    /// The registered type of `bearer`'s entities.
    pub fn type_name(self, bearer: &EpsBearer) -> &'static str {
        match self {
            RlcMode::SmAlways => "ns3::LteRlcSm",
            RlcMode::UmAlways => "ns3::LteRlcUm",
            RlcMode::AmAlways => "ns3::LteRlcAm",
            RlcMode::PacketErrorRateBased if bearer.packet_error_loss_rate() > 1.0e-5 => "ns3::LteRlcUm",
            RlcMode::PacketErrorRateBased => "ns3::LteRlcAm",
        }
    }
}

/// A data radio bearer at one end (ns-3 `LteDataRadioBearerInfo`).
#[derive(Debug, Default)]
pub struct LteDataRadioBearerInfo {
    pub(crate) lcid: u8,
    pub(crate) drb_id: u8,
    pub(crate) eps_bearer_id: u8,
    pub(crate) rlc: Option<ObjectId>,
    pub(crate) pdcp: Option<ObjectId>,
}

impl Object for LteDataRadioBearerInfo {}

impl ObjectType for LteDataRadioBearerInfo {
    const NAME: &'static str = "ns3::LteDataRadioBearerInfo";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A data radio bearer: its identities and RLC entity.")
            .group("Lte")
            .attr_read_only(
                "LogicalChannelIdentity",
                "The logical channel.",
                AttrKind::uint8(Unit::Dimensionless),
                |b| b.lcid,
            )
            .attr_read_only(
                "DrbIdentity",
                "The data radio bearer's id.",
                AttrKind::uint8(Unit::Dimensionless),
                |b| b.drb_id,
            )
            .attr_read_only(
                "EpsBearerIdentity",
                "The EPS bearer's id.",
                AttrKind::uint8(Unit::Dimensionless),
                |b| b.eps_bearer_id,
            )
            .pointer("LteRlc", "The RLC entity.", "ns3::LteRlc", |b| b.rlc, |b, v| b.rlc = v)
            .pointer("LtePdcp", "The PDCP entity.", "ns3::LtePdcp", |b| b.pdcp, |b, v| b.pdcp = v)
    }
}
register_type!(LteDataRadioBearerInfo);

/// The RLC and PDCP entities of a data radio bearer at both ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BearerEntities {
    /// The UE's RLC.
    pub ue_rlc: ObjectId,
    /// The eNB's RLC.
    pub enb_rlc: ObjectId,
    /// The UE's PDCP.
    pub ue_pdcp: ObjectId,
    /// The eNB's PDCP.
    pub enb_pdcp: ObjectId,
}

/// The UE RRC.
#[derive(Debug)]
pub struct LteUeRrc {
    pub(crate) imsi: u64,
    pub(crate) cell: u16,
    pub(crate) rnti: u16,
    state: UeRrcState,
    pub(crate) phy: Option<ObjectId>,
    pub(crate) mac: Option<ObjectId>,
    pub(crate) nas: Option<ObjectId>,
    enb_rrc: Option<ObjectId>,
    /// Bearers asked for before the connection.
    pub(crate) pending_bearers: Vec<BearerEntities>,
    drbs: Vec<(u64, ObjectId)>,
    t310: Time,
    n310: u8,
    n311: u8,
    sync_indications: u8,
    t310_event: Option<iodsim_core::sim::EventId>,
    /// Stored measurements, the eNB's reporting configuration and the reports it triggers.
    measurements: UeMeasurements,
    state_transition: TracedCallback<(u64, u16, u16, UeRrcState, UeRrcState)>,
    connection_reconfiguration: TracedCallback<(u64, u16, u16)>,
    random_access_successful: TracedCallback<(u64, u16, u16)>,
    connection_established: TracedCallback<(u64, u16, u16)>,
    radio_link_failure: TracedCallback<(u64, u16, u16)>,
    phy_sync_detection: TracedCallback<(u64, u16, u16, &'static str, u8)>,
}

impl Default for LteUeRrc {
    fn default() -> Self {
        LteUeRrc {
            imsi: 0,
            cell: 0,
            rnti: 0,
            state: UeRrcState::IdleStart,
            phy: None,
            mac: None,
            nas: None,
            enb_rrc: None,
            pending_bearers: Vec::new(),
            drbs: Vec::new(),
            t310: Time::from_millis(1000),
            n310: 6,
            n311: 2,
            sync_indications: 0,
            t310_event: None,
            measurements: UeMeasurements::default(),
            state_transition: TracedCallback::default(),
            connection_reconfiguration: TracedCallback::default(),
            random_access_successful: TracedCallback::default(),
            connection_established: TracedCallback::default(),
            radio_link_failure: TracedCallback::default(),
            phy_sync_detection: TracedCallback::default(),
        }
    }
}

impl Object for LteUeRrc {}

impl ObjectType for LteUeRrc {
    const NAME: &'static str = "ns3::LteUeRrc";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The UE's RRC: cell selection, connection, radio bearers.")
            .group("Lte")
            .attr_read_only("CellId", "The serving cell.", AttrKind::uint16(Unit::Dimensionless), |r| r.cell)
            .attr_read_only(
                "C-RNTI",
                "The UE's RNTI in its cell.",
                AttrKind::uint16(Unit::Dimensionless),
                |r| r.rnti,
            )
            .attr_read_only("State", "The RRC state.", UeRrcState::kind(), |r| r.state)
            .object_map(
                "DataRadioBearerMap",
                "The data radio bearers, by DRB identity.",
                "ns3::LteDataRadioBearerInfo",
                |r| &r.drbs,
            )
            .attr(
                "T310",
                "How long the link may stay out of sync before it has failed.",
                AttrKind::time(),
                Time::from_millis(1000),
                |r| r.t310,
                |r, v| r.t310 = v,
            )
            .attr(
                "N310",
                "Out-of-sync indications that start T310.",
                AttrKind::uint8(Unit::Dimensionless),
                6u8,
                |r| r.n310,
                |r, v| r.n310 = v,
            )
            .attr(
                "N311",
                "In-sync indications that stop T310.",
                AttrKind::uint8(Unit::Dimensionless),
                2u8,
                |r| r.n311,
                |r, v| r.n311 = v,
            )
            .trace("RadioLinkFailure", "The radio link failed (IMSI, cell, RNTI).", |r| {
                &mut r.radio_link_failure
            })
            .trace(
                "PhySyncDetection",
                "An in-sync or out-of-sync indication (IMSI, RNTI, cell, kind, count).",
                |r| &mut r.phy_sync_detection,
            )
            .trace("StateTransition", "The RRC changed state (IMSI, cell, RNTI, old, new).", |r| {
                &mut r.state_transition
            })
            .trace("RandomAccessSuccessful", "Random access succeeded (IMSI, cell, RNTI).", |r| {
                &mut r.random_access_successful
            })
            .trace(
                "ConnectionReconfiguration",
                "The eNB reconfigured the connection: bearers, measurements (IMSI, cell, RNTI).",
                |r| &mut r.connection_reconfiguration,
            )
            .trace("ConnectionEstablished", "The RRC connection is set up (IMSI, cell, RNTI).", |r| {
                &mut r.connection_established
            })
    }
}
register_type!(LteUeRrc);

impl LteUeRrc {
    /// The state.
    pub fn state(&self) -> UeRrcState {
        self.state
    }

    /// Data radio bearers set up or waiting for the connection.
    pub fn bearers_asked(&self) -> usize {
        self.drbs.len() + self.pending_bearers.len()
    }

    /// The RNTI (0 before the random access).
    pub fn rnti(&self) -> u16 {
        self.rnti
    }

    fn switch(&mut self, now: Time, to: UeRrcState) {
        let from = self.state;
        self.state = to;
        self.state_transition.fire(now, &(self.imsi, self.cell, self.rnti, from, to));
    }
}

/// A UE's context at the eNB (ns-3 `UeManager`).
#[derive(Debug, Default)]
pub struct UeManager {
    pub(crate) rnti: u16,
    pub(crate) imsi: u64,
    pub(crate) srs_offset: u32,
    drbs: Vec<(u64, ObjectId)>,
}

impl Object for UeManager {}

impl ObjectType for UeManager {
    const NAME: &'static str = "ns3::UeManager";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("A UE's context at its eNB.")
            .group("Lte")
            .attr_read_only("C-RNTI", "The UE's RNTI.", AttrKind::uint16(Unit::Dimensionless), |u| u.rnti)
            .object_map(
                "DataRadioBearerMap",
                "The UE's data radio bearers, by DRB identity.",
                "ns3::LteDataRadioBearerInfo",
                |u| &u.drbs,
            )
    }
}
register_type!(UeManager);

/// The eNB RRC.
#[derive(Debug)]
pub struct LteEnbRrc {
    srs_periodicity: u32,
    si_periodicity: Time,
    rlc_mode: RlcMode,
    pub(crate) cell: u16,
    pub(crate) phy: Option<ObjectId>,
    pub(crate) mac: Option<ObjectId>,
    pub(crate) scheduler: Option<ObjectId>,
    /// UE RRCs synchronised with the cell (the ideal protocol's reach).
    listeners: Vec<ObjectId>,
    /// UE contexts by RNTI.
    ue_map: Vec<(u64, ObjectId)>,
    last_rnti: u16,
    rsrp_filter_k: u8,
    rsrq_filter_k: u8,
    /// The reporting configurations every UE gets, measurement identity = position + 1.
    meas_configs: Vec<ReportConfig>,
    pub(crate) anr: Option<ObjectId>,
    anr_meas_id: u8,
    connection_established: TracedCallback<(u64, u16, u16)>,
    new_ue_context: TracedCallback<(u16, u16)>,
    recv_measurement_report: TracedCallback<(u64, u16, u16, MeasurementReport)>,
}

impl Default for LteEnbRrc {
    fn default() -> Self {
        LteEnbRrc {
            srs_periodicity: 40,
            si_periodicity: Time::from_millis(80),
            rlc_mode: RlcMode::SmAlways,
            cell: 0,
            phy: None,
            mac: None,
            scheduler: None,
            listeners: Vec::new(),
            ue_map: Vec::new(),
            last_rnti: 0,
            rsrp_filter_k: 4,
            rsrq_filter_k: 4,
            meas_configs: Vec::new(),
            anr: None,
            anr_meas_id: 0,
            connection_established: TracedCallback::default(),
            new_ue_context: TracedCallback::default(),
            recv_measurement_report: TracedCallback::default(),
        }
    }
}

impl Object for LteEnbRrc {}

impl ObjectType for LteEnbRrc {
    const NAME: &'static str = "ns3::LteEnbRrc";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The eNB's RRC: system information, UE contexts, radio bearers.")
            .group("Lte")
            .attr(
                "SrsPeriodicity",
                "SRS periodicity (subframes: 2, 5, 10, 20, 40, 80, 160 or 320); at most this many UEs.",
                AttrKind::uint32(Unit::Dimensionless),
                40u32,
                |r| r.srs_periodicity,
                |r, v| r.srs_periodicity = v,
            )
            .attr(
                "SystemInformationPeriodicity",
                "Period of the system information (SIB2).",
                AttrKind::time(),
                Time::from_millis(80),
                |r| r.si_periodicity,
                |r, v| r.si_periodicity = v,
            )
            .attr(
                "EpsBearerToRlcMapping",
                "The RLC mode of data radio bearers.",
                RlcMode::kind(),
                RlcMode::SmAlways,
                |r| r.rlc_mode,
                |r, v| r.rlc_mode = v,
            )
            .attr(
                "RsrpFilterCoefficient",
                "Layer-3 filtering of RSRP in the UEs: k of TS 36.331 5.5.3.2 (0: none).",
                AttrKind::uint8(Unit::Dimensionless),
                4u8,
                |r| r.rsrp_filter_k,
                |r, v| r.rsrp_filter_k = v,
            )
            .attr(
                "RsrqFilterCoefficient",
                "Layer-3 filtering of RSRQ in the UEs: k of TS 36.331 5.5.3.2 (0: none).",
                AttrKind::uint8(Unit::Dimensionless),
                4u8,
                |r| r.rsrq_filter_k,
                |r, v| r.rsrq_filter_k = v,
            )
            .object_map("UeMap", "The UE contexts, by RNTI.", "ns3::UeManager", |r| &r.ue_map)
            .trace(
                "RecvMeasurementReport",
                "A UE's measurement report arrived (IMSI, cell, RNTI, report).",
                |r| &mut r.recv_measurement_report,
            )
            .trace("ConnectionEstablished", "A UE's RRC connection is set up (IMSI, cell, RNTI).", |r| {
                &mut r.connection_established
            })
            .trace("NewUeContext", "A UE context was created (cell, RNTI).", |r| &mut r.new_ue_context)
    }
}
register_type!(LteEnbRrc);

impl LteEnbRrc {
    /// The SRS periodicity.
    pub fn srs_periodicity(&self) -> u32 {
        self.srs_periodicity
    }

    /// The RLC mode of new bearers.
    pub fn rlc_mode(&self) -> RlcMode {
        self.rlc_mode
    }

    /// Sets the RLC mode of new bearers.
    pub fn set_rlc_mode(&mut self, mode: RlcMode) {
        self.rlc_mode = mode;
    }

    /// UEs attached (synchronised) to the cell.
    pub fn attached_ues(&self) -> usize {
        self.listeners.len()
    }

    /// Adds a reporting configuration for every UE connected from now on (ns-3's
    /// `AddUeMeasReportConfig`, as a handover algorithm asks); returns its measurement identity.
    pub fn add_ue_meas_report_config(&mut self, config: ReportConfig) -> u8 {
        self.meas_configs.push(config);
        self.meas_configs.len() as u8
    }

    /// The ANR's configuration (ns-3's `LteAnr`: event A4 on RSRQ above `threshold`, every
    /// 480 ms), reported to `anr`.
    pub(crate) fn add_anr(&mut self, anr: ObjectId, threshold: u8) {
        let a4 = ReportConfig {
            event: Event::A4,
            threshold1: threshold,
            quantity: Quantity::Rsrq,
            ..ReportConfig::default()
        };
        self.anr_meas_id = self.add_ue_meas_report_config(a4);
        self.anr = Some(anr);
    }
}

/// Automatic neighbour relation (ns-3 `ns3::LteAnr`): the neighbours the UEs' event-A4 reports
/// reveal, in the cell's neighbour relation table.
#[derive(Debug, Default)]
pub struct LteAnr {
    threshold: u8,
    /// By cell: no removal, no handover, no X2, detected as a neighbour.
    table: std::collections::BTreeMap<u16, NeighbourRelation>,
}

/// One entry of the neighbour relation table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NeighbourRelation {
    /// The entry may not be removed.
    pub no_remove: bool,
    /// Handover to the cell is not allowed.
    pub no_handover: bool,
    /// No X2 interface to the cell.
    pub no_x2: bool,
    /// A UE reported it.
    pub detected: bool,
}

impl Object for LteAnr {}

impl ObjectType for LteAnr {
    const NAME: &'static str = "ns3::LteAnr";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Automatic neighbour relation: the neighbour cells UEs report.").group("Lte").attr(
            "Threshold",
            "Minimum RSRQ range (0 to 34) of a neighbour cell to be detected.",
            AttrKind::uint8(Unit::Dimensionless).max(34.0),
            0u8,
            |a| a.threshold,
            |a, v| a.threshold = v,
        )
    }
}
register_type!(LteAnr);

impl LteAnr {
    /// The RSRQ range threshold.
    pub fn threshold(&self) -> u8 {
        self.threshold
    }

    /// The neighbour relation table.
    pub fn neighbours(&self) -> &std::collections::BTreeMap<u16, NeighbourRelation> {
        &self.table
    }

    /// Adds a neighbour (ns-3's `AddNeighbourRelation`: by configuration, handover allowed).
    pub fn add_neighbour(&mut self, cell: u16) {
        let r = NeighbourRelation { no_remove: true, no_handover: false, no_x2: false, detected: false };
        self.table.insert(cell, r);
    }

    /// A report of the ANR's measurement: a new neighbour enters the table without handover or
    /// X2; a known one is marked detected (and may be handed over to if it has X2).
    fn report(&mut self, report: &MeasurementReport) {
        for n in &report.neighbours {
            let fresh =
                NeighbourRelation { no_remove: false, no_handover: true, no_x2: true, detected: true };
            let e = self.table.entry(n.cell).or_insert(fresh);
            if !e.no_x2 {
                e.no_handover = false;
            }
            e.detected = true;
        }
    }
}

/// The cells of a simulation, by identity (per simulation, not global): what a UE needs to
/// tune to one it found in cell search.
#[derive(Debug, Default)]
pub(crate) struct LteCells {
    pub(crate) cells: std::collections::BTreeMap<u16, CellInfo>,
}

/// One cell's device, RRC and carriers.
#[derive(Clone, Debug)]
pub(crate) struct CellInfo {
    pub(crate) device: ObjectId,
    pub(crate) rrc: ObjectId,
    pub(crate) dl_model: std::rc::Rc<crate::spectrum::SpectrumModel>,
    pub(crate) ul_model: std::rc::Rc<crate::spectrum::SpectrumModel>,
}

/// Starts the cell's system information (16 ms after now, then periodically).
pub(crate) fn start_enb(sim: &mut Simulation, rrc: ObjectId) {
    let _ = sim.schedule_call(Time::from_millis(16), system_information, rrc, 0);
}

fn system_information(sim: &mut Simulation, rrc: ObjectId, _: u64) {
    let Ok(r) = sim.get::<LteEnbRrc>(rrc) else { return };
    let (cell, period, listeners) = (r.cell, r.si_periodicity, r.listeners.clone());
    for ue in listeners {
        let waiting =
            sim.get::<LteUeRrc>(ue).is_ok_and(|u| u.cell == cell && u.state == UeRrcState::IdleWaitSib2);
        if waiting {
            // The ideal protocol delivers after every event already due now (ns-3 schedules
            // it with zero delay): the UE's subframe at this instant comes first.
            let _ = sim.schedule_call(Time::ZERO, |sim, ue, _| sib2_received(sim, ue), ue, 0);
        }
    }
    if period > Time::ZERO {
        let _ = sim.schedule_call(period, system_information, rrc, 0);
    }
}

/// Manual attachment: the UE synchronises with `enb_rrc`'s cell and waits for its MIB.
pub(crate) fn attach(sim: &mut Simulation, ue: ObjectId, enb_rrc: ObjectId) {
    let now = sim.now();
    let Ok(e) = sim.get_mut::<LteEnbRrc>(enb_rrc) else { return };
    e.listeners.push(ue);
    let cell = e.cell;
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    (u.cell, u.enb_rrc) = (cell, Some(enb_rrc));
    u.switch(now, UeRrcState::IdleWaitMib);
    let phy = u.phy;
    if let Some(phy) = phy {
        super::ue::synchronise(sim, phy, cell);
    }
}

/// Automatic attachment (ns-3 `Attach(ue)`): cell search until the first measurement report.
pub(crate) fn attach_auto(sim: &mut Simulation, ue: ObjectId) {
    let now = sim.now();
    if let Ok(u) = sim.get_mut::<LteUeRrc>(ue) {
        u.switch(now, UeRrcState::IdleCellSearch);
    }
}

/// The PHY's measurement report (cell, RSRP dBm, RSRQ dB): kept for cell selection; in cell
/// search the UE synchronises with the strongest cell (ns-3's `SynchronizeToStrongestCell`)
/// and waits for its MIB and SIB1.
pub(crate) fn measurements(sim: &mut Simulation, ue: ObjectId, report: &[(u16, f64, f64)]) {
    let now = sim.now();
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    // Layer-3 filtering applies in connected mode only.
    let filtered = u.state == UeRrcState::ConnectedNormally;
    for &(cell, rsrp, rsrq) in report {
        u.measurements.save(cell, rsrp, rsrq, filtered);
    }
    if u.state != UeRrcState::IdleCellSearch {
        let serving = u.cell;
        let mut reports = Vec::new();
        for id in u.measurements.meas_ids() {
            reports.extend(u.measurements.evaluate(id, serving));
        }
        measurement_follow_up(sim, ue, reports);
        return;
    }
    let Some(&(cell, _, _)) = report.iter().max_by(|a, b| a.1.total_cmp(&b.1)) else { return };
    let Some(info) = sim.extension_mut::<LteCells>().cells.get(&cell).cloned() else { return };
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    u.switch(now, UeRrcState::IdleWaitMibSib1);
    u.enb_rrc = Some(info.rrc);
    let phy = u.phy;
    let Some(phy) = phy else { return };
    super::ue::synchronise(sim, phy, cell);
    super::ue::set_serving_device(sim, phy, info.device);
}

/// SIB1 of the cell the UE synchronised with: its identity, and the cell-selection criterion
/// (TS 36.304 §5.2.3.2: the stored RSRP above q-RxLevMin) decides whether the UE camps.
pub(crate) fn sib1_received(sim: &mut Simulation, ue: ObjectId, cell: u16, q_rx_lev_min: i8) {
    let now = sim.now();
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    if u.state != UeRrcState::IdleWaitSib1 {
        return;
    }
    u.cell = cell;
    let rsrp = u.measurements.rsrp(cell).unwrap_or(f64::NEG_INFINITY);
    if rsrp - 2.0 * f64::from(q_rx_lev_min) <= 0.0 {
        u.switch(now, UeRrcState::IdleCellSearch);
        return;
    }
    u.switch(now, UeRrcState::IdleCampedNormally);
    u.switch(now, UeRrcState::IdleWaitSib2);
    let enb = u.enb_rrc;
    if let Some(e) = enb.and_then(|e| sim.get_mut::<LteEnbRrc>(e).ok()) {
        if !e.listeners.contains(&ue) {
            e.listeners.push(ue);
        }
    }
}

/// The MIB of the serving cell arrived.
pub(crate) fn mib_received(sim: &mut Simulation, ue: ObjectId) {
    let now = sim.now();
    tune_to_serving_cell(sim, ue);
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    match u.state {
        UeRrcState::IdleWaitMib => {
            u.switch(now, UeRrcState::IdleCampedNormally);
            // The NAS wants a connection at once (ns-3's Attach): SIB2 first.
            u.switch(now, UeRrcState::IdleWaitSib2);
        }
        UeRrcState::IdleWaitMibSib1 => u.switch(now, UeRrcState::IdleWaitSib1),
        _ => {}
    }
}

/// The MIB's bandwidth (ns-3 `SetDlBandwidth`): the UE leaves the six central blocks for the
/// cell's carriers, once.
fn tune_to_serving_cell(sim: &mut Simulation, ue: ObjectId) {
    let Ok(u) = sim.get::<LteUeRrc>(ue) else { return };
    let (Some(phy), Some(enb)) = (u.phy, u.enb_rrc) else { return };
    let Some(cell) = sim.get::<LteEnbRrc>(enb).ok().map(|e| e.cell) else { return };
    let Some(info) = sim.extension_mut::<LteCells>().cells.get(&cell).cloned() else { return };
    let tuned = sim.get::<super::ue::LteUePhy>(phy).ok().and_then(|p| p.dl_model.clone());
    if tuned.is_some_and(|m| std::rc::Rc::ptr_eq(&m, &info.dl_model)) {
        return;
    }
    if let Err(e) = super::ue::tune(sim, phy, &info.dl_model, &info.ul_model) {
        tracing::warn!(target: "iodsim::lte", "the UE could not tune to cell {cell}: {e}");
    }
}

fn sib2_received(sim: &mut Simulation, ue: ObjectId) {
    let now = sim.now();
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    u.switch(now, UeRrcState::IdleRandomAccess);
    let (phy, mac, enb) = (u.phy, u.mac, u.enb_rrc);
    // SIB2's reference signal power: the eNB's transmission power (ns-3).
    let enb_phy = enb.and_then(|e| sim.get::<LteEnbRrc>(e).ok()).and_then(|e| e.phy);
    let reference =
        enb_phy.and_then(|p| sim.get::<super::enb::LteEnbPhy>(p).ok()).map_or(30.0, |p| p.tx_power_dbm());
    if let Some(phy) = phy {
        super::ue::configure_uplink(sim, phy, reference);
    }
    if let Some(mac) = mac {
        super::ue::start_random_access(sim, mac);
    }
}

/// The eNB MAC received a preamble alone: a new UE context with the next RNTI and a free SRS
/// offset. `None` when every SRS offset is taken (ns-3 aborts; the preamble goes unanswered).
pub(crate) fn allocate_ue(sim: &mut Simulation, rrc: ObjectId) -> Option<u16> {
    let now = sim.now();
    let r = sim.get::<LteEnbRrc>(rrc).ok()?;
    let used: Vec<u32> =
        r.ue_map.iter().filter_map(|&(_, m)| sim.get::<UeManager>(m).ok().map(|u| u.srs_offset)).collect();
    let Some(offset) = (0..r.srs_periodicity).find(|o| !used.contains(o)) else {
        tracing::warn!(target: "iodsim::lte", "cell {}: no SRS configuration left for a new UE (SrsPeriodicity {})", r.cell, r.srs_periodicity);
        return None;
    };
    let (scheduler, mac) = (r.scheduler, r.mac);
    let rnti = r.last_rnti + 1;
    let manager = sim.insert(UeManager { rnti, imsi: 0, srs_offset: offset, drbs: Vec::new() }).ok()?.id();
    let r = sim.get_mut::<LteEnbRrc>(rrc).ok()?;
    r.last_rnti = rnti;
    r.ue_map.push((u64::from(rnti), manager));
    let cell = r.cell;
    r.new_ue_context.fire(now, &(cell, rnti));
    if let Some(s) = scheduler.and_then(|s| sim.get_as_mut::<dyn FfMacScheduler>(s).ok()) {
        s.core_mut().add_ue(rnti);
    }
    if let Some(m) = mac.and_then(|m| sim.get_mut::<LteEnbMac>(m).ok()) {
        m.add_ue(rnti);
    }
    Some(rnti)
}

/// The UE MAC's random access succeeded with temporary C-RNTI `rnti`: with the ideal
/// protocol the connection request, set-up and completion follow at once.
pub(crate) fn random_access_successful(sim: &mut Simulation, ue: ObjectId, rnti: u16) {
    let now = sim.now();
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    u.rnti = rnti;
    let (imsi, cell) = (u.imsi, u.cell);
    u.random_access_successful.fire(now, &(imsi, cell, rnti));
    u.switch(now, UeRrcState::IdleConnecting);
    let Some(enb) = u.enb_rrc else { return };
    // RRC Connection Request → Setup (its radio resource configuration: the SRS) → Complete.
    let Some(manager) = ue_manager(sim, enb, rnti) else { return };
    let (srs_period, offset) = {
        let period = sim.get::<LteEnbRrc>(enb).map_or(40, |r| r.srs_periodicity);
        (period, sim.get::<UeManager>(manager).map_or(0, |m| m.srs_offset))
    };
    if let Ok(m) = sim.get_mut::<UeManager>(manager) {
        m.imsi = imsi;
    }
    let enb_mac = sim.get::<LteEnbRrc>(enb).ok().and_then(|r| r.mac);
    if let Some(m) = enb_mac.and_then(|m| sim.get_mut::<LteEnbMac>(m).ok()) {
        m.imsis.insert(rnti, imsi);
    }
    if let Some(s) = &sim.extension_mut::<super::stats::LteStats>().phy {
        s.borrow_mut().register(cell, rnti, imsi);
    }
    let phy = sim.get::<LteUeRrc>(ue).ok().and_then(|u| u.phy);
    if let Some(phy) = phy {
        super::ue::configure_srs(sim, phy, srs_period, offset);
    }
    let nas = sim.get_mut::<LteUeRrc>(ue).ok().and_then(|u| {
        u.switch(now, UeRrcState::ConnectedNormally);
        u.nas
    });
    // Without an EPC the NAS is active as soon as the connection is (ns-3).
    if let Some(n) = nas.and_then(|n| sim.get_mut::<EpcUeNas>(n).ok()) {
        n.switch(now, NasState::Active);
    }
    if let Ok(u) = sim.get_mut::<LteUeRrc>(ue) {
        u.connection_established.fire(now, &(imsi, cell, rnti));
    }
    if let Ok(e) = sim.get_mut::<LteEnbRrc>(enb) {
        e.connection_established.fire(now, &(imsi, cell, rnti));
    }
    setup_pending_bearers(sim, ue, enb, manager);
    setup_eps_bearers(sim, ue, enb, manager);
}

/// With an EPC, the UE's EPS bearers (the default one first) at its connection, as ns-3's
/// ideal S1-AP and S11 set them up: a data radio bearer each, its tunnels to the PGW, one
/// connection reconfiguration. The UE's address is its LTE interface's.
fn setup_eps_bearers(sim: &mut Simulation, ue: ObjectId, enb: ObjectId, manager: ObjectId) {
    let Some(enb_app) = sim.get::<LteEnbRrc>(enb).ok().and_then(|e| {
        let cell = e.cell;
        sim.extension::<super::epc::EpcState>().and_then(|s| s.cells.get(&cell).copied())
    }) else {
        return;
    };
    let Some(nas) = sim.get::<LteUeRrc>(ue).ok().and_then(|u| u.nas) else { return };
    let bearers = sim.get::<EpcUeNas>(nas).map(|n| n.eps_bearers.clone()).unwrap_or_default();
    let device = sim.get::<EpcUeNas>(nas).ok().and_then(|n| n.device);
    let (Some(device), false) = (device, bearers.is_empty()) else { return };
    let Some(address) = super::epc::ue_address(sim, device) else {
        tracing::warn!(target: "iodsim::lte", "a UE without an IPv4 address on its LTE device connected: no EPS bearer");
        return;
    };
    for (bearer, tft) in bearers {
        let Ok((radio, entities)) = super::helper::new_bearer(sim, device, &bearer) else { continue };
        if setup_bearer(sim, ue, enb, manager, entities).is_some() {
            if let Err(e) = super::epc::activate_bearer(sim, device, address, enb_app, &radio, tft) {
                tracing::warn!(target: "iodsim::lte", "an EPS bearer was not set up: {e}");
            }
        }
    }
    reconfigure(sim, ue, enb);
}

fn ue_manager(sim: &Simulation, enb: ObjectId, rnti: u16) -> Option<ObjectId> {
    let r = sim.get::<LteEnbRrc>(enb).ok()?;
    r.ue_map.iter().find(|(k, _)| *k == u64::from(rnti)).map(|&(_, m)| m)
}

/// Sets up every bearer asked for: the eNB's and the UE's entities bound to the connection,
/// logical channels 3, 4, ... (an RRC connection reconfiguration).
fn setup_pending_bearers(sim: &mut Simulation, ue: ObjectId, enb: ObjectId, manager: ObjectId) {
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    let pending = std::mem::take(&mut u.pending_bearers);
    if pending.is_empty() {
        return;
    }
    for b in pending {
        let _ = setup_bearer(sim, ue, enb, manager, b);
    }
    reconfigure(sim, ue, enb);
}

/// An RRC connection reconfiguration (ns-3's ideal one, at once): the bearers just set up and
/// the cell's measurement configuration, which the UE applies whole.
fn reconfigure(sim: &mut Simulation, ue: ObjectId, enb: ObjectId) {
    let now = sim.now();
    let Ok(e) = sim.get::<LteEnbRrc>(enb) else { return };
    let (k_rsrp, k_rsrq) = (e.rsrp_filter_k, e.rsrq_filter_k);
    let ids: Vec<(u8, ReportConfig)> =
        e.meas_configs.iter().enumerate().map(|(k, &c)| (k as u8 + 1, c)).collect();
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    u.measurements.configure(k_rsrp, k_rsrq, ids);
    u.connection_reconfiguration.fire(now, &(u.imsi, u.cell, u.rnti));
}

/// Schedules the timers the measurements asked for and sends `reports` to the eNB.
fn measurement_follow_up(sim: &mut Simulation, ue: ObjectId, reports: Vec<MeasurementReport>) {
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    let (timers, rnti, enb) = (u.measurements.take_timers(), u.rnti, u.enb_rrc);
    for t in timers {
        let kind = match t.kind {
            TimerKind::Enter => 0,
            TimerKind::Leave => 1,
            TimerKind::Report => 2,
        };
        let packed = t.seq << 10 | u64::from(t.meas_id) << 2 | kind;
        let _ = sim.schedule_call(t.delay, measurement_timer, ue, packed);
    }
    let Some(enb) = enb else { return };
    for r in reports {
        receive_measurement_report(sim, enb, rnti, r);
    }
}

fn measurement_timer(sim: &mut Simulation, ue: ObjectId, packed: u64) {
    let kind = match packed & 3 {
        0 => TimerKind::Enter,
        1 => TimerKind::Leave,
        _ => TimerKind::Report,
    };
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    let serving = u.cell;
    let reports = u.measurements.fire(kind, (packed >> 2 & 0xff) as u8, packed >> 10, serving);
    measurement_follow_up(sim, ue, reports);
}

/// A measurement report reaches the eNB (ns-3's ideal protocol: at once): the
/// `RecvMeasurementReport` trace, then the ANR when the report is its own.
fn receive_measurement_report(sim: &mut Simulation, enb: ObjectId, rnti: u16, report: MeasurementReport) {
    let now = sim.now();
    let imsi = ue_manager(sim, enb, rnti).and_then(|m| sim.get::<UeManager>(m).ok()).map_or(0, |m| m.imsi);
    let Ok(e) = sim.get_mut::<LteEnbRrc>(enb) else { return };
    e.recv_measurement_report.fire(now, &(imsi, e.cell, rnti, report.clone()));
    let (anr, anr_id) = (e.anr, e.anr_meas_id);
    if let (Some(anr), true) = (anr, report.meas_id == anr_id) {
        if let Ok(a) = sim.get_mut::<LteAnr>(anr) {
            a.report(&report);
        }
    }
}

fn setup_bearer(
    sim: &mut Simulation,
    ue: ObjectId,
    enb: ObjectId,
    manager: ObjectId,
    b: BearerEntities,
) -> Option<()> {
    let u = sim.get::<LteUeRrc>(ue).ok()?;
    let (rnti, ue_mac) = (u.rnti, u.mac?);
    let drb_id = (u.drbs.len() + 1) as u8;
    let lcid = drb_id + 2;
    let enb_mac = sim.get::<LteEnbRrc>(enb).ok()?.mac?;
    let info = |rlc, pdcp| LteDataRadioBearerInfo {
        lcid,
        drb_id,
        eps_bearer_id: drb_id,
        rlc: Some(rlc),
        pdcp: Some(pdcp),
    };
    let ue_info = sim.insert(info(b.ue_rlc, b.ue_pdcp)).ok()?.id();
    let enb_info = sim.insert(info(b.enb_rlc, b.enb_pdcp)).ok()?.id();
    sim.get_mut::<LteUeRrc>(ue).ok()?.drbs.push((u64::from(drb_id), ue_info));
    sim.get_mut::<UeManager>(manager).ok()?.drbs.push((u64::from(drb_id), enb_info));
    sim.get_mut::<LteUeMac>(ue_mac).ok()?.add_lc(lcid, b.ue_rlc);
    sim.get_mut::<LteEnbMac>(enb_mac).ok()?.rlcs.insert((rnti, lcid), b.enb_rlc);
    let (imsi, cell) = sim.get::<LteUeRrc>(ue).map(|u| (u.imsi, u.cell)).ok()?;
    let pdcp_stats = sim.extension_mut::<super::stats::LteStats>().pdcp.clone();
    for (rlc, pdcp, at_enb) in [(b.ue_rlc, b.ue_pdcp, false), (b.enb_rlc, b.enb_pdcp, true)] {
        let p = sim.get_mut::<LtePdcp>(pdcp).ok()?;
        (p.rnti, p.lcid, p.rlc) = (rnti, lcid, Some(rlc));
        (p.imsi, p.cell, p.at_enb, p.stats) = (imsi, cell, at_enb, pdcp_stats.clone());
        sim.get_as_mut::<dyn rlc::LteRlc>(rlc).ok()?.core_mut().upper = Some((super::pdcp::receive, pdcp));
    }
    let stats = sim.extension_mut::<super::stats::LteStats>().rlc.clone();
    for entity in [b.ue_rlc, b.enb_rlc] {
        let core = sim.get_as_mut::<dyn rlc::LteRlc>(entity).ok()?.core_mut();
        (core.imsi, core.cell, core.stats) = (imsi, cell, stats.clone());
    }
    rlc::bind(sim, b.ue_rlc, rnti, lcid, RlcSide::Ue(ue_mac)).ok()?;
    rlc::bind(sim, b.enb_rlc, rnti, lcid, RlcSide::Enb(enb_mac)).ok()?;
    Some(())
}

/// Asks for a data radio bearer with entities `b`: set up at once when the UE is connected,
/// else at its connection.
pub(crate) fn request_bearer(sim: &mut Simulation, ue: ObjectId, b: BearerEntities) {
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    if u.state != UeRrcState::ConnectedNormally {
        u.pending_bearers.push(b);
        return;
    }
    let (enb, rnti) = (u.enb_rrc, u.rnti);
    let Some(enb) = enb else { return };
    if let Some(manager) = ue_manager(sim, enb, rnti) {
        let _ = setup_bearer(sim, ue, enb, manager, b);
        reconfigure(sim, ue, enb);
    }
}

/// The state of UE RRC `rrc`.
pub(crate) fn ue_state(sim: &Simulation, rrc: ObjectId) -> Option<UeRrcState> {
    sim.get::<LteUeRrc>(rrc).ok().map(|r| r.state)
}

/// Radio link monitoring's indications (TS 36.331 §5.3.11): N310 out-of-sync start T310 (and
/// the PHY then watches for in-sync frames), N311 in-sync stop it; T310's expiry is a radio
/// link failure.
pub(crate) fn sync_indication(sim: &mut Simulation, ue: ObjectId, indication: super::ue::SyncIndication) {
    use super::ue::SyncIndication;
    let now = sim.now();
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    let phy = u.phy;
    match indication {
        SyncIndication::Reset => u.sync_indications = 0,
        SyncIndication::OutOfSync => {
            u.sync_indications += 1;
            u.phy_sync_detection
                .fire(now, &(u.imsi, u.rnti, u.cell, "Notify out of sync", u.sync_indications));
            if u.sync_indications == u.n310 {
                u.sync_indications = 0;
                let t310 = u.t310;
                let event = sim.schedule_call(t310, radio_link_failure, ue, 0).ok();
                if let Ok(u) = sim.get_mut::<LteUeRrc>(ue) {
                    u.t310_event = event;
                }
                if let Some(phy) = phy {
                    super::ue::start_in_sync_detection(sim, phy);
                }
            }
        }
        SyncIndication::InSync => {
            u.sync_indications += 1;
            u.phy_sync_detection.fire(now, &(u.imsi, u.rnti, u.cell, "Notify in sync", u.sync_indications));
            if u.sync_indications == u.n311 {
                u.sync_indications = 0;
                let event = u.t310_event.take();
                if let Some(e) = event {
                    sim.cancel(e);
                }
                if let Some(phy) = phy {
                    super::ue::reset_rlf(sim, phy);
                }
            }
        }
    }
}

/// T310 expired: the UE leaves connected mode and the eNB forgets it (ns-3's ideal context
/// removal); the NAS is told the connection is released.
fn radio_link_failure(sim: &mut Simulation, ue: ObjectId, _: u64) {
    let now = sim.now();
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    u.t310_event = None;
    let (imsi, cell, rnti) = (u.imsi, u.cell, u.rnti);
    u.radio_link_failure.fire(now, &(imsi, cell, rnti));
    u.switch(now, UeRrcState::ConnectedPhyProblem);
    let (phy, nas, enb) = (u.phy, u.nas, u.enb_rrc);
    u.drbs.clear();
    u.measurements.clear();
    if let Some(enb) = enb {
        remove_ue_context(sim, enb, rnti);
    }
    if let Some(phy) = phy {
        super::ue::leave_cell(sim, phy);
    }
    if let Some(n) = nas.and_then(|n| sim.get_mut::<EpcUeNas>(n).ok()) {
        n.switch(now, NasState::Off);
    }
    leave_connected_mode(sim, ue);
}

/// ns-3's `LeaveConnectedMode` after a radio link failure: measurements and radio bearers
/// forgotten, the PHY back on cell search's six blocks of its own carrier, and cell selection
/// from scratch; the UE camps on the strongest suitable cell it finds and, its connection still
/// wanted (ns-3.37 keeps the attach request pending), connects again.
fn leave_connected_mode(sim: &mut Simulation, ue: ObjectId) {
    let now = sim.now();
    let Ok(u) = sim.get_mut::<LteUeRrc>(ue) else { return };
    u.measurements.clear();
    u.measurements.forget_cells();
    u.sync_indications = 0;
    let (phy, old_enb) = (u.phy, u.enb_rrc.take());
    u.switch(now, UeRrcState::IdleStart);
    u.switch(now, UeRrcState::IdleCellSearch);
    (u.cell, u.rnti) = (0, 0);
    if let Some(e) = old_enb.and_then(|e| sim.get_mut::<LteEnbRrc>(e).ok()) {
        e.listeners.retain(|&l| l != ue);
    }
    if let Some(phy) = phy {
        super::ue::search_cells(sim, phy);
    }
}

/// The eNB forgets UE `rnti`: its context, its scheduler state, its MAC's entities.
fn remove_ue_context(sim: &mut Simulation, enb: ObjectId, rnti: u16) {
    let Some(manager) = ue_manager(sim, enb, rnti) else { return };
    // The bearers' S1-U ends go with the context (ns-3's UE context release at the eNB).
    let infos: Vec<ObjectId> =
        sim.get::<UeManager>(manager).map(|m| m.drbs.iter().map(|d| d.1).collect()).unwrap_or_default();
    let pdcps: Vec<ObjectId> = infos
        .iter()
        .filter_map(|&i| sim.get::<LteDataRadioBearerInfo>(i).ok().and_then(|d| d.pdcp))
        .collect();
    super::epc::release_bearers(sim, &pdcps);
    let Ok(r) = sim.get_mut::<LteEnbRrc>(enb) else { return };
    r.ue_map.retain(|&(_, m)| m != manager);
    let (scheduler, mac) = (r.scheduler, r.mac);
    if let Some(s) = scheduler.and_then(|s| sim.get_as_mut::<dyn FfMacScheduler>(s).ok()) {
        s.core_mut().remove_ue(rnti);
    }
    if let Some(m) = mac.and_then(|m| sim.get_mut::<LteEnbMac>(m).ok()) {
        m.remove_ue(rnti);
    }
    let _ = sim.remove(manager);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lte::bearer::Qci;

    #[test]
    fn packet_error_rate_picks_the_rlc() {
        let b = |q| EpsBearer::new(q).unwrap();
        let per = RlcMode::PacketErrorRateBased;
        assert_eq!(per.type_name(&b(Qci::GBR_CONV_VOICE)), "ns3::LteRlcUm", "PELR 1e-2");
        assert_eq!(per.type_name(&b(Qci::NGBR_VIDEO_TCP_DEFAULT)), "ns3::LteRlcAm", "PELR 1e-6");
        assert_eq!(RlcMode::SmAlways.type_name(&b(Qci::NGBR_IMS)), "ns3::LteRlcSm");
        assert_eq!(RlcMode::NAMES, &["RlcSmAlways", "RlcUmAlways", "RlcAmAlways", "PacketErrorRateBased"]);
    }
}
