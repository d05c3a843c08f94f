//! [`LteHelper`]: builds an LTE radio access network as ns-3's `LteHelper` does: a downlink
//! and an uplink `MultiModelSpectrumChannel` (no propagation delay, each with its own loss
//! model whose `Frequency` is the eNB's carrier), eNB devices (PHY, MAC, scheduler, one cell
//! each, cell ids from 1), UE devices (IMSIs from 1), attachment and radio bearers.
//!
//! Attachment follows the RRC procedure with ns-3's ideal protocol ([`super::rrc`]): MIB, SIB2,
//! random access, connection, about 20 ms after start. Bearers use the eNB RRC's
//! `EpsBearerToRlcMapping` (saturation mode by default, the RLC ns-3 picks without an EPC).
//!
//! ```
//! use iodsim_core::{attribute::Vector, Simulation, Time};
//! use iodsim_models::lte::bearer::{EpsBearer, Qci};
//! use iodsim_models::lte::helper::LteHelper;
//! use iodsim_models::mobility::MobilityModel;
//! use iodsim_models::node::NodeContainer;
//!
//! let mut sim = Simulation::new();
//! let nodes = NodeContainer::create(&mut sim, 2).unwrap();
//! for (k, &n) in nodes.ids().iter().enumerate() {
//!     let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
//!     sim.get_as_mut::<dyn MobilityModel>(m).unwrap().set_position(Time::ZERO, Vector::new(100.0 * k as f64, 0.0, 0.0));
//!     sim.aggregate(n, m).unwrap();
//! }
//! let mut lte = LteHelper::new(&mut sim).unwrap();
//! let enb = lte.install_enb(&mut sim, nodes.ids()[0]).unwrap();
//! let ue = lte.install_ue(&mut sim, nodes.ids()[1]).unwrap();
//! lte.attach(&mut sim, ue, enb).unwrap();
//! let voice = EpsBearer::new(Qci::GBR_CONV_VOICE).unwrap();
//! let bearer = lte.activate_data_radio_bearer(&mut sim, ue, &voice).unwrap();
//! assert_eq!((bearer.imsi, bearer.lcid), (1, 3));
//! sim.stop_at(Time::from_millis(50)).unwrap();
//! sim.run().unwrap();
//! ```

use super::amc::LteAmc;
use super::bearer::EpsBearer;
use super::device::{ComponentCarrierEnb, ComponentCarrierUe, LteEnbNetDevice, LteUeNetDevice, BANDWIDTHS};
use super::enb::{LteEnbMac, LteEnbPhy};
use super::nas::EpcUeNas;
use super::pdcp::LtePdcp;
use super::rrc::{BearerEntities, LteAnr, LteEnbRrc, LteUeRrc};
use super::scheduler::FfMacScheduler;
use super::spectrum::{carrier_frequency, shared_rb_spectrum_model, LteSpectrumError};
use super::spectrum_phy::{LteSpectrumPhy, PhySide};
use super::ue::{LteUeMac, LteUePhy, LteUePowerControl};

use crate::link::add_device_with_address;
use crate::mobility::MobilityModel;
use crate::network::Mac48Address;
use crate::propagation::PropagationLossModel;
use crate::spectrum::channel::{attach, SpectrumChannel, SpectrumChannelError, SpectrumEndpoint};
use crate::spectrum::loss::SpectrumPropagationLossModel;
use crate::spectrum::MultiModelSpectrumChannel;
use iodsim_core::registry::FactoryError;
use iodsim_core::{ObjectError, ObjectId, Simulation};
use std::fmt;

/// Why an LTE network could not be built.
#[derive(Debug)]
pub enum LteInstallError {
    /// An object could not be created (unknown type, bad attribute).
    Factory(FactoryError),
    /// An object was missing or of another type.
    Object(ObjectError),
    /// A carrier setting is not valid.
    Spectrum(LteSpectrumError),
    /// The spectrum channel refused an endpoint.
    Channel(SpectrumChannelError),
    /// `Scheduler` named a type that is not a MAC scheduler.
    NotAScheduler(String),
    /// `PathlossModel` named a type that is neither a propagation nor a spectrum propagation
    /// loss model.
    NotALossModel(String),
    /// A bandwidth that E-UTRA does not define.
    Bandwidth(u16),
    /// The EPC refused (or there is none for an EPS bearer).
    Epc(String),
    /// The node has no mobility model (the channel needs positions).
    NoMobility(ObjectId),
    /// A device is missing a part (not installed by this helper) or, for a bearer, not
    /// attached to an eNB.
    NotWired(ObjectId),
    /// An `SrsPeriodicity` that TS 36.213 does not define.
    SrsPeriodicity(u32),
    /// More UEs than SRS configurations (ns-3 aborts): the periodicity must grow.
    SrsExhausted {
        /// The cell.
        cell: u16,
        /// Its `SrsPeriodicity`.
        periodicity: u32,
    },
}

impl fmt::Display for LteInstallError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LteInstallError::Factory(e) => write!(f, "{e}"),
            LteInstallError::Object(e) => write!(f, "{e}"),
            LteInstallError::Spectrum(e) => write!(f, "{e}"),
            LteInstallError::Channel(e) => write!(f, "{e}"),
            LteInstallError::NotAScheduler(t) => {
                write!(f, "{t} is not a MAC scheduler (expected ns3::RrFfMacScheduler or another ns3::FfMacScheduler)")
            }
            LteInstallError::NotALossModel(t) => write!(
                f,
                "{t} is not a loss model (expected ns3::FriisPropagationLossModel or another \
                 ns3::PropagationLossModel, or a ns3::SpectrumPropagationLossModel)"
            ),
            LteInstallError::Epc(e) => write!(f, "EPC: {e}"),
            LteInstallError::Bandwidth(b) => {
                write!(f, "{b} resource blocks is not an E-UTRA bandwidth (expected one of {BANDWIDTHS:?})")
            }
            LteInstallError::NotWired(d) => write!(f, "device {d} is not an installed and attached LTE device"),
            LteInstallError::SrsPeriodicity(p) => write!(
                f,
                "SrsPeriodicity {p} is not one of TS 36.213's ({SRS_PERIODICITIES:?})"
            ),
            LteInstallError::NoMobility(n) => write!(f, "node {n} has no mobility model"),
            LteInstallError::SrsExhausted { cell, periodicity } => write!(
                f,
                "cell {cell} cannot serve more than {periodicity} UEs with SrsPeriodicity {periodicity}: raise ns3::LteEnbRrc::SrsPeriodicity (2, 5, 10, 20, 40, 80, 160 or 320)"
            ),
        }
    }
}

impl std::error::Error for LteInstallError {}

impl From<FactoryError> for LteInstallError {
    fn from(e: FactoryError) -> Self {
        LteInstallError::Factory(e)
    }
}
impl From<ObjectError> for LteInstallError {
    fn from(e: ObjectError) -> Self {
        LteInstallError::Object(e)
    }
}
impl From<LteSpectrumError> for LteInstallError {
    fn from(e: LteSpectrumError) -> Self {
        LteInstallError::Spectrum(e)
    }
}
impl From<SpectrumChannelError> for LteInstallError {
    fn from(e: SpectrumChannelError) -> Self {
        LteInstallError::Channel(e)
    }
}

/// A data radio bearer and its RLC entities.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RadioBearer {
    /// The UE's IMSI.
    pub imsi: u64,
    /// The logical channel.
    pub lcid: u8,
    /// The UE's entity (uplink sender, downlink receiver).
    pub ue_rlc: ObjectId,
    /// The eNB's entity (downlink sender, uplink receiver).
    pub enb_rlc: ObjectId,
    /// The UE's PDCP (where uplink SDUs go in, downlink SDUs come out).
    pub ue_pdcp: ObjectId,
    /// The eNB's PDCP.
    pub enb_pdcp: ObjectId,
}

pub use super::rrc::RlcMode;

/// The SRS periodicities of TS 36.213 Table 8.2-1 (ns-3's `SrsPeriodicity` values).
pub const SRS_PERIODICITIES: [u32; 8] = [2, 5, 10, 20, 40, 80, 160, 320];

/// Builds LTE networks (ns-3 `LteHelper`).
#[derive(Debug)]
pub struct LteHelper {
    /// The downlink channel.
    pub dl_channel: ObjectId,
    /// The uplink channel.
    pub ul_channel: ObjectId,
    /// The scheduler type of new eNBs (`Scheduler`; ns-3's default, proportional fair).
    pub scheduler_type: String,
    /// ns-3's `UsePdschForCqiGeneration` (true): UEs installed afterwards report CQIs from the
    /// control region's reference-signal power over the interference measured on the PDSCH;
    /// false: from the control region's own SINR.
    pub use_pdsch_for_cqi: bool,
    /// ns-3's `AnrEnabled` (true): eNBs installed afterwards have an ANR, and so configure
    /// their UEs' event-A4 reports on neighbour cells.
    pub anr_enabled: bool,
    /// The EPC (ns-3 `SetEpcHelper`): eNBs installed afterwards join it, UEs attached afterwards
    /// get a default bearer carried over it, and bearers use RLC UM as ns-3 sets them.
    pub epc: Option<super::epc::EpcHelper>,
    cells: u16,
    imsis: u64,
    carrier_set: bool,
}

impl LteHelper {
    /// Channels with Friis loss (ns-3's `PathlossModel` default).
    pub fn new(sim: &mut Simulation) -> Result<LteHelper, LteInstallError> {
        LteHelper::with_pathloss(sim, "ns3::FriisPropagationLossModel")
    }

    /// Channels with loss models of type `pathloss` (one per direction): a
    /// `PropagationLossModel` heads each channel's loss chain, a `SpectrumPropagationLossModel`
    /// (`ns3::FriisSpectrumPropagationLossModel`) is its frequency-dependent loss, as ns-3's
    /// `PathlossModel` attribute decides.
    pub fn with_pathloss(sim: &mut Simulation, pathloss: &str) -> Result<LteHelper, LteInstallError> {
        let channel = |sim: &mut Simulation| -> Result<ObjectId, LteInstallError> {
            let loss = sim.create_by_name(pathloss, &[])?;
            let ch = MultiModelSpectrumChannel::create(sim, &[])?;
            let scalar = sim.get_as::<dyn PropagationLossModel>(loss).is_ok();
            let spectral = sim.get_as::<dyn SpectrumPropagationLossModel>(loss).is_ok();
            let core = sim.get_as_mut::<dyn SpectrumChannel>(ch)?.core_mut();
            match (scalar, spectral) {
                (true, _) => core.set_loss_model(Some(loss)),
                (false, true) => core.set_spectrum_loss_model(Some(loss)),
                (false, false) => return Err(LteInstallError::NotALossModel(pathloss.to_string())),
            }
            Ok(ch)
        };
        Ok(LteHelper {
            dl_channel: channel(sim)?,
            ul_channel: channel(sim)?,
            scheduler_type: "ns3::PfFfMacScheduler".into(),
            use_pdsch_for_cqi: true,
            anr_enabled: true,
            epc: None,
            cells: 0,
            imsis: 0,
            carrier_set: false,
        })
    }

    /// Sets the loss models' `Frequency` to the first eNB's carriers, as ns-3's helper does
    /// (loss models without that attribute keep theirs).
    fn set_frequencies(
        &mut self,
        sim: &mut Simulation,
        dl_earfcn: u32,
        ul_earfcn: u32,
    ) -> Result<(), LteInstallError> {
        if self.carrier_set {
            return Ok(());
        }
        self.carrier_set = true;
        for (ch, earfcn) in [(self.dl_channel, dl_earfcn), (self.ul_channel, ul_earfcn)] {
            let f = carrier_frequency(earfcn)?;
            let mut loss = sim.get_as::<dyn SpectrumChannel>(ch)?.core().loss_model();
            while let Some(l) = loss {
                let _ = sim.set_attribute(l, "Frequency", f);
                loss = match sim.attribute(l, "Next") {
                    Ok(iodsim_core::AttrValue::Pointer(next)) => next,
                    _ => None,
                };
            }
        }
        Ok(())
    }

    /// Installs an eNB device on `node` (its carrier settings from the
    /// `ns3::LteEnbNetDevice` defaults): PHY, MAC, scheduler, RRC; the cell starts its
    /// subframes and system information.
    pub fn install_enb(&mut self, sim: &mut Simulation, node: ObjectId) -> Result<ObjectId, LteInstallError> {
        let mobility =
            sim.find_aggregate::<dyn MobilityModel>(node).ok_or(LteInstallError::NoMobility(node))?;
        let device = sim.create::<LteEnbNetDevice>()?.id();
        let d = sim.get::<LteEnbNetDevice>(device)?;
        let (dl_bw, ul_bw, dl_earfcn, ul_earfcn) = (d.dl_bandwidth, d.ul_bandwidth, d.dl_earfcn, d.ul_earfcn);
        for bw in [dl_bw, ul_bw] {
            if !BANDWIDTHS.contains(&bw) {
                return Err(LteInstallError::Bandwidth(bw));
            }
        }
        let (dl_model, ul_model) = (
            shared_rb_spectrum_model(sim, dl_earfcn, dl_bw)?,
            shared_rb_spectrum_model(sim, ul_earfcn, ul_bw)?,
        );
        let (dl_model_keep, ul_model_keep) = (dl_model.clone(), ul_model.clone());
        self.set_frequencies(sim, dl_earfcn, ul_earfcn)?;
        self.cells += 1;
        let cell = self.cells;
        let scheduler = sim.create_by_name(&self.scheduler_type, &[])?;
        let core = sim
            .get_as_mut::<dyn FfMacScheduler>(scheduler)
            .map_err(|_| LteInstallError::NotAScheduler(self.scheduler_type.clone()))?
            .core_mut();
        (core.dl_bandwidth, core.ul_bandwidth) = (dl_bw, ul_bw);
        let phy = sim.create::<LteEnbPhy>()?.id();
        let mac = sim.create::<LteEnbMac>()?.id();
        let rrc = sim.create::<LteEnbRrc>()?.id();
        let periodicity = sim.get::<LteEnbRrc>(rrc)?.srs_periodicity();
        if !SRS_PERIODICITIES.contains(&periodicity) {
            return Err(LteInstallError::SrsPeriodicity(periodicity));
        }
        let dl_sphy = sim.create::<LteSpectrumPhy>()?.id();
        let ul_sphy = sim.create::<LteSpectrumPhy>()?.id();
        let nf = sim.get::<LteEnbPhy>(phy)?.noise_figure_db();
        sim.get_mut::<LteSpectrumPhy>(dl_sphy)?.configure(PhySide::EnbDownlink, phy, &dl_model, nf);
        let u = sim.get_mut::<LteSpectrumPhy>(ul_sphy)?;
        u.configure(PhySide::EnbUplink, phy, &ul_model, nf);
        u.set_cell(cell);
        let p = sim.get_mut::<LteEnbPhy>(phy)?;
        (p.dl_sphy, p.ul_sphy, p.mac, p.dl_channel) =
            (Some(dl_sphy), Some(ul_sphy), Some(mac), Some(self.dl_channel));
        (p.dl_model, p.cell, p.dl_bandwidth) = (Some(dl_model.clone()), cell, dl_bw);
        let mac_stats = sim.extension_mut::<super::stats::LteStats>().mac.clone();
        let phy_stats = sim.extension_mut::<super::stats::LteStats>().phy.clone();
        sim.get_mut::<LteEnbPhy>(phy)?.phy_stats = phy_stats;
        let m = sim.get_mut::<LteEnbMac>(mac)?;
        (m.phy, m.scheduler, m.rrc, m.cell, m.stats) =
            (Some(phy), Some(scheduler), Some(rrc), cell, mac_stats);
        let r = sim.get_mut::<LteEnbRrc>(rrc)?;
        (r.cell, r.phy, r.mac, r.scheduler) = (cell, Some(phy), Some(mac), Some(scheduler));
        let carrier = sim.create::<ComponentCarrierEnb>()?.id();
        let c = sim.get_mut::<ComponentCarrierEnb>(carrier)?;
        (c.phy, c.mac, c.scheduler) = (Some(phy), Some(mac), Some(scheduler));
        let anr = if self.anr_enabled {
            let anr = sim.create::<LteAnr>()?.id();
            let threshold = sim.get::<LteAnr>(anr)?.threshold();
            sim.get_mut::<LteEnbRrc>(rrc)?.add_anr(anr, threshold);
            Some(anr)
        } else {
            None
        };
        let d = sim.get_mut::<LteEnbNetDevice>(device)?;
        (d.carriers, d.cell_id, d.rrc, d.anr) = (vec![carrier], cell, Some(rrc), anr);
        if let Some(epc) = &mut self.epc {
            // ns-3: with an EPC, saturation-mode RLC gives way to UM.
            let r = sim.get_mut::<LteEnbRrc>(rrc)?;
            if r.rlc_mode() == RlcMode::SmAlways {
                r.set_rlc_mode(RlcMode::UmAlways);
            }
            let app = epc.add_enb(sim, node).map_err(|e| LteInstallError::Epc(e.to_string()))?;
            sim.extension_mut::<super::epc::EpcState>().cells.insert(cell, app);
        }
        // ns-3 gives LTE devices 64-bit addresses from their own counter: the 48-bit one that
        // Wi-Fi and CSMA devices draw from is left alone.
        add_device_with_address(sim, node, device, Mac48Address::from_u64(0))?;
        let endpoint = |phy, model, deliver| SpectrumEndpoint {
            phy,
            mobility,
            node: Some(node),
            device: Some(device),
            antenna: None,
            rx_model: model,
            deliver,
        };
        attach(sim, self.dl_channel, endpoint(dl_sphy, dl_model, None))?;
        attach(sim, self.ul_channel, endpoint(ul_sphy, ul_model, Some(super::spectrum_phy::arrival)))?;
        let info = super::rrc::CellInfo { device, rrc, dl_model: dl_model_keep, ul_model: ul_model_keep };
        sim.extension_mut::<super::rrc::LteCells>().cells.insert(cell, info);
        super::enb::start(sim, phy);
        super::rrc::start_enb(sim, rrc);
        Ok(device)
    }

    /// Installs a UE device on `node` (PHY, MAC, RRC; IMSIs from 1).
    pub fn install_ue(&mut self, sim: &mut Simulation, node: ObjectId) -> Result<ObjectId, LteInstallError> {
        let device = sim.create::<LteUeNetDevice>()?.id();
        self.imsis += 1;
        let imsi = self.imsis;
        let phy = sim.create::<LteUePhy>()?.id();
        let mac = sim.create::<LteUeMac>()?.id();
        let rrc = sim.create::<LteUeRrc>()?.id();
        // The UE's AMC takes the `ns3::LteAmc` defaults (ns-3 creates one per UE PHY).
        let amc = sim.create::<LteAmc>()?.id();
        let amc_settings = *sim.get::<LteAmc>(amc)?;
        sim.remove(amc)?;
        let dl_sphy = sim.create::<LteSpectrumPhy>()?.id();
        let ul_sphy = sim.create::<LteSpectrumPhy>()?.id();
        let p = sim.get_mut::<LteUePhy>(phy)?;
        (p.dl_sphy, p.ul_sphy, p.mac, p.ul_channel, p.rrc) =
            (Some(dl_sphy), Some(ul_sphy), Some(mac), Some(self.ul_channel), Some(rrc));
        p.amc = amc_settings;
        p.imsi = imsi;
        p.use_pdsch_for_cqi = self.use_pdsch_for_cqi;
        let phy_stats = sim.extension_mut::<super::stats::LteStats>().phy.clone();
        sim.get_mut::<LteUePhy>(phy)?.phy_stats = phy_stats;
        let power_control = sim.create::<LteUePowerControl>()?.id();
        sim.get_mut::<LteUePhy>(phy)?.power_control = Some(power_control);
        let m = sim.get_mut::<LteUeMac>(mac)?;
        (m.phy, m.rrc) = (Some(phy), Some(rrc));
        let nas = sim.create::<EpcUeNas>()?.id();
        let r = sim.get_mut::<LteUeRrc>(rrc)?;
        (r.imsi, r.phy, r.mac, r.nas) = (imsi, Some(phy), Some(mac), Some(nas));
        sim.get_mut::<EpcUeNas>(nas)?.device = Some(device);
        let carrier = sim.create::<ComponentCarrierUe>()?.id();
        let c = sim.get_mut::<ComponentCarrierUe>(carrier)?;
        (c.phy, c.mac) = (Some(phy), Some(mac));
        let d = sim.get_mut::<LteUeNetDevice>(device)?;
        (d.carriers, d.imsi, d.rrc, d.nas) = (vec![carrier], imsi, Some(rrc), Some(nas));
        add_device_with_address(sim, node, device, Mac48Address::from_u64(0))?;
        // The UE listens from installation on, on the six central blocks of its DlEarfcn
        // (ns-3's cell search bandwidth), and measures every cell it hears.
        let mobility =
            sim.find_aggregate::<dyn MobilityModel>(node).ok_or(LteInstallError::NoMobility(node))?;
        let dl_earfcn = sim.get::<LteUeNetDevice>(device)?.dl_earfcn;
        let search = shared_rb_spectrum_model(sim, dl_earfcn, 6)?;
        let p = sim.get_mut::<LteUePhy>(phy)?;
        (p.dl_channel, p.device) = (Some(self.dl_channel), Some(device));
        let nf = p.noise_figure_db();
        let s = sim.get_mut::<LteSpectrumPhy>(dl_sphy)?;
        s.configure(PhySide::UeDownlink, phy, &search, nf);
        s.measure_every_pdsch = self.use_pdsch_for_cqi;
        let endpoint = SpectrumEndpoint {
            phy: dl_sphy,
            mobility,
            node: Some(node),
            device: Some(device),
            antenna: None,
            rx_model: search,
            deliver: Some(super::spectrum_phy::arrival),
        };
        attach(sim, self.dl_channel, endpoint)?;
        super::ue::start_measurements(sim, phy);
        Ok(device)
    }

    /// Attaches UE device `ue` to eNB device `enb` (ns-3 `Attach(ue, enb)`): the UE takes the
    /// cell's carrier and connects by the RRC procedure (MIB, SIB2, random access, RRC
    /// connection), about 20 ms from start.
    pub fn attach(
        &mut self,
        sim: &mut Simulation,
        ue: ObjectId,
        enb: ObjectId,
    ) -> Result<(), LteInstallError> {
        let e = sim.get::<LteEnbNetDevice>(enb)?;
        let (cell, dl_earfcn, enb_rrc) = (e.cell_id, e.dl_earfcn, e.rrc);
        let enb_rrc = enb_rrc.ok_or(LteInstallError::NotWired(enb))?;
        let r = sim.get::<LteEnbRrc>(enb_rrc)?;
        let periodicity = r.srs_periodicity();
        if r.attached_ues() >= periodicity as usize {
            return Err(LteInstallError::SrsExhausted { cell, periodicity });
        }
        let u = sim.get::<LteUeNetDevice>(ue)?;
        let ue_rrc = u.rrc.ok_or(LteInstallError::NotWired(ue))?;
        let uc = sim.get::<ComponentCarrierUe>(u.carrier().ok_or(LteInstallError::NotWired(ue))?)?;
        let phy = uc.phy.ok_or(LteInstallError::NotWired(ue))?;
        // Synchronised on the cell's six central blocks; its MIB gives the bandwidth (ns-3).
        let search = shared_rb_spectrum_model(sim, dl_earfcn, 6)?;
        super::ue::tune_downlink(sim, phy, &search)?;
        sim.get_mut::<LteUeNetDevice>(ue)?.enb = Some(enb);
        super::rrc::attach(sim, ue_rrc, enb_rrc);
        self.default_eps_bearer(sim, ue)
    }

    /// Attaches UE device `ue` automatically (ns-3 `Attach(ue)`): it searches for cells on its
    /// `DlEarfcn`, synchronises at its first measurement report (200 ms) with the strongest,
    /// camps if SIB1's criterion holds and connects (about 260 ms from start). ns-3 refuses this
    /// without an EPC; here it works in direct mode too.
    pub fn attach_auto(&mut self, sim: &mut Simulation, ue: ObjectId) -> Result<(), LteInstallError> {
        let rrc = sim.get::<LteUeNetDevice>(ue)?.rrc.ok_or(LteInstallError::NotWired(ue))?;
        super::rrc::attach_auto(sim, rrc);
        self.default_eps_bearer(sim, ue)
    }

    /// Asks for a data radio bearer (logical channel 3, then 4, ...; the RLC of the eNB's
    /// `EpsBearerToRlcMapping` at both ends) for UE device `ue`, attached: set up when the UE
    /// connects (at once if it is connected), as ns-3's `ActivateDataRadioBearer`.
    pub fn activate_data_radio_bearer(
        &mut self,
        sim: &mut Simulation,
        ue: ObjectId,
        bearer: &EpsBearer,
    ) -> Result<RadioBearer, LteInstallError> {
        let (radio, entities) = new_bearer(sim, ue, bearer)?;
        let ue_rrc = sim.get::<LteUeNetDevice>(ue)?.rrc.ok_or(LteInstallError::NotWired(ue))?;
        super::rrc::request_bearer(sim, ue_rrc, entities);
        Ok(radio)
    }

    /// A dedicated EPS bearer for UE device `ue` with `tft` (ns-3 `ActivateDedicatedEpsBearer`),
    /// set up over the EPC with the default bearer at each connection.
    pub fn activate_dedicated_eps_bearer(
        &mut self,
        sim: &mut Simulation,
        ue: ObjectId,
        bearer: &EpsBearer,
        tft: super::tft::Tft,
    ) -> Result<(), LteInstallError> {
        if self.epc.is_none() {
            return Err(LteInstallError::Epc("dedicated EPS bearers need an EPC".into()));
        }
        self.queue_eps_bearer(sim, ue, *bearer, tft)
    }

    fn queue_eps_bearer(
        &mut self,
        sim: &mut Simulation,
        ue: ObjectId,
        bearer: EpsBearer,
        tft: super::tft::Tft,
    ) -> Result<(), LteInstallError> {
        let nas = sim.get::<LteUeNetDevice>(ue)?.nas.ok_or(LteInstallError::NotWired(ue))?;
        sim.get_mut::<EpcUeNas>(nas)?.eps_bearers.push((bearer, tft));
        Ok(())
    }

    /// With an EPC, the default EPS bearer (ns-3: `NGBR_VIDEO_TCP_DEFAULT`, every packet) that
    /// an attach sets up.
    fn default_eps_bearer(&mut self, sim: &mut Simulation, ue: ObjectId) -> Result<(), LteInstallError> {
        if self.epc.is_none() {
            return Ok(());
        }
        let default = EpsBearer::new(super::bearer::Qci::NGBR_VIDEO_TCP_DEFAULT)
            .map_err(|e| LteInstallError::Epc(e.to_string()))?;
        self.queue_eps_bearer(sim, ue, default, super::tft::Tft::match_all())
    }
}

/// The RLC and PDCP entities of a new data radio bearer of UE device `ue` (the RLC type by the
/// serving eNB's mapping; before a cell search found one, the first cell's: the mapping is the
/// eNB RRCs' default attribute), its logical channel the next free one.
pub(crate) fn new_bearer(
    sim: &mut Simulation,
    ue: ObjectId,
    bearer: &EpsBearer,
) -> Result<(RadioBearer, BearerEntities), LteInstallError> {
    let u = sim.get::<LteUeNetDevice>(ue)?;
    let (enb, ue_rrc, imsi) = (u.enb, u.rrc.ok_or(LteInstallError::NotWired(ue))?, u.imsi);
    let enb_rrc = match enb {
        Some(enb) => sim.get::<LteEnbNetDevice>(enb)?.rrc,
        None => sim.extension_mut::<super::rrc::LteCells>().cells.values().next().map(|c| c.rrc),
    }
    .ok_or(LteInstallError::NotWired(ue))?;
    let kind = sim.get::<LteEnbRrc>(enb_rrc)?.rlc_mode().type_name(bearer);
    let lcid = 3 + sim.get::<LteUeRrc>(ue_rrc)?.bearers_asked() as u8;
    let (ue_rlc, enb_rlc) = (sim.create_by_name(kind, &[])?, sim.create_by_name(kind, &[])?);
    let (ue_pdcp, enb_pdcp) = (sim.create::<LtePdcp>()?.id(), sim.create::<LtePdcp>()?.id());
    let radio = RadioBearer { imsi, lcid, ue_rlc, enb_rlc, ue_pdcp, enb_pdcp };
    Ok((radio, BearerEntities { ue_rlc, enb_rlc, ue_pdcp, enb_pdcp }))
}
