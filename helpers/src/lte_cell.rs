//! One LTE cell as ns-3's scheduler test suites build it (`lte-rr-ff-mac-scheduler`,
//! `lte-pf-ff-mac-scheduler`): an eNB at the origin (30 dBm, noise figure 5 dB), UEs at given
//! distances on the x axis (23 dBm, 9 dB, uplink power control off), Friis loss per resource block (`ns3::FriisSpectrumPropagationLossModel`), ideal
//! attachment, one saturated data radio bearer (RLC SM) per UE, and the RLC bytes received per
//! UE in each direction inside a measurement window. The same cell drives the tests against
//! the suites' figures and the `lte_cell` bench (against `docs/ns3-comparison/lte_cell.cc`).

use iodsim_core::attribute::Vector;
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::lte::bearer::{EpsBearer, Qci};
use iodsim_models::lte::helper::LteHelper;
use iodsim_models::lte::rlc::{LteRlc, LteRlcSm};
use iodsim_models::mobility::MobilityModel;
use iodsim_models::node::NodeContainer;
use std::cell::RefCell;
use std::rc::Rc;

/// The cell.
#[derive(Clone, Debug)]
pub struct LteCell {
    /// Each UE's distance from the eNB (m).
    pub distances: Vec<f64>,
    /// The scheduler type.
    pub scheduler: String,
    /// Start of the measurement window (ns-3's suites: 0.3 s, after attachment and SRS).
    pub window_start: Time,
    /// Length of the window (the suites: 0.4 s).
    pub window: Time,
    /// `ns3::LteEnbRrc::SrsPeriodicity` (ns-3's default 40 serves up to 40 UEs).
    pub srs_periodicity: u32,
}

impl LteCell {
    /// `ues` UEs at `distance`, the suites' window.
    pub fn uniform(ues: usize, distance: f64, scheduler: &str) -> LteCell {
        LteCell {
            distances: vec![distance; ues],
            scheduler: scheduler.into(),
            window_start: Time::from_millis(300),
            window: Time::from_millis(400),
            srs_periodicity: 40,
        }
    }
}

/// Bytes received in the window per UE (in installation order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CellCounts {
    /// Downlink (at the UEs' RLC).
    pub dl_bytes: Vec<u64>,
    /// Uplink (at the eNB's RLC).
    pub ul_bytes: Vec<u64>,
}

impl CellCounts {
    /// Throughput per UE in bytes per second over `window`, downlink and uplink.
    pub fn throughput(&self, window: Time) -> (Vec<f64>, Vec<f64>) {
        let s = window.as_secs_f64();
        let per = |v: &[u64]| v.iter().map(|&b| b as f64 / s).collect();
        (per(&self.dl_bytes), per(&self.ul_bytes))
    }
}

impl LteCell {
    /// Builds the cell in `sim` and stops it at the end of the window; the counts fill in as
    /// it runs.
    pub fn build(&self, sim: &mut Simulation) -> Result<Rc<RefCell<CellCounts>>, Box<dyn std::error::Error>> {
        let n = self.distances.len();
        let nodes = NodeContainer::create(sim, n + 1)?;
        let at = |sim: &mut Simulation, node: ObjectId, x: f64| -> Result<(), Box<dyn std::error::Error>> {
            let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[])?;
            sim.get_as_mut::<dyn MobilityModel>(m)?.set_position(Time::ZERO, Vector::new(x, 0.0, 0.0));
            sim.aggregate(node, m)?;
            Ok(())
        };
        let ids = nodes.ids().to_vec();
        at(sim, ids[0], 0.0)?;
        for (k, &d) in self.distances.iter().enumerate() {
            at(sim, ids[k + 1], d)?;
        }
        sim.set_default("ns3::LteUePhy::TxPower", 23.0)?;
        sim.set_default("ns3::LteUePhy::EnableUplinkPowerControl", false)?;
        sim.set_default("ns3::LteEnbRrc::SrsPeriodicity", self.srs_periodicity)?;
        // The suites' path loss: Friis at each block's own frequency.
        let mut lte = LteHelper::with_pathloss(sim, "ns3::FriisSpectrumPropagationLossModel")?;
        lte.scheduler_type = self.scheduler.clone();

        let enb = lte.install_enb(sim, ids[0])?;
        let counts = Rc::new(RefCell::new(CellCounts { dl_bytes: vec![0; n], ul_bytes: vec![0; n] }));
        let (from, to) = (self.window_start, self.window_start + self.window);
        // The suites' bearer.
        let voice = EpsBearer::new(Qci::GBR_CONV_VOICE)?;
        for (k, &node) in ids[1..].iter().enumerate() {
            let ue = lte.install_ue(sim, node)?;
            lte.attach(sim, ue, enb)?;
            let bearer = lte.activate_data_radio_bearer(sim, ue, &voice)?;
            for (rlc, downlink) in [(bearer.ue_rlc, true), (bearer.enb_rlc, false)] {
                let c = Rc::clone(&counts);
                sim.connect_trace::<LteRlcSm, _>(
                    rlc,
                    |r| r.core_mut().rx_pdu_trace(),
                    move |t, &(_, _, bytes, _)| {
                        if t >= from && t < to {
                            let mut c = c.borrow_mut();
                            let v = if downlink { &mut c.dl_bytes } else { &mut c.ul_bytes };
                            v[k] += u64::from(bytes);
                        }
                    },
                )?;
            }
        }
        sim.stop_at(to - Time::from_micros(100))?;
        Ok(counts)
    }
}
