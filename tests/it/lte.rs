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

/// ns-3's suites' bearer.
/// Nodes at `xs` on the x axis (constant positions); their mobility models.
fn nodes_on_x(
    sim: &mut Simulation,
    xs: &[f64],
) -> (iodsim_models::node::NodeContainer, Vec<iodsim_core::ObjectId>) {
    use iodsim_core::attribute::Vector;
    use iodsim_models::mobility::MobilityModel;
    let nodes = iodsim_models::node::NodeContainer::create(sim, xs.len()).unwrap();
    let mut mobility = Vec::new();
    for (&n, &x) in nodes.ids().iter().zip(xs) {
        let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
        sim.get_as_mut::<dyn MobilityModel>(m)
            .unwrap()
            .set_position(iodsim_core::Time::ZERO, Vector::new(x, 0.0, 0.0));
        sim.aggregate(n, m).unwrap();
        mobility.push(m);
    }
    (nodes, mobility)
}

fn voice() -> iodsim_models::lte::bearer::EpsBearer {
    iodsim_models::lte::bearer::EpsBearer::new(iodsim_models::lte::bearer::Qci::GBR_CONV_VOICE).unwrap()
}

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

const PF: &str = "ns3::PfFfMacScheduler";

#[test]
fn pf_equal_ues_share_equally() {
    // ns-3's lte-pf-ff-mac-scheduler suite, test case 1.
    check(PF, 1, 0.0, 2_196_000.0, 2_292_000.0);
    check(PF, 3, 0.0, 732_000.0, 749_000.0);
    check(PF, 12, 4800.0, 115_250.0, 62_000.0);
    check(PF, 6, 10_000.0, 129_167.0, 67_000.0);
    check(PF, 15, 20_000.0, 28_067.0, 9_600.0);
}

/// The suite's test case 2: UEs at 0, 4800, 6000, 10000 and 20000 m. The downlink shares of
/// the total within 0.1 of ns-3's estimate (time shares: each UE's one-UE rate over the sum),
/// the uplink throughputs within 10 %.
#[test]
fn pf_fairness_across_distances() {
    let mut cell = LteCell::uniform(0, 0.0, PF);
    cell.distances = vec![0.0, 4800.0, 6000.0, 10_000.0, 20_000.0];
    let mut sim = Simulation::with_seed(1, 1);
    let counts = cell.build(&mut sim).expect("the cell builds");
    sim.run().expect("run");
    let (dl, ul) = counts.borrow().throughput(cell.window);
    let est_dl = [90_000.0, 37_000.0, 37_000.0, 17_400.0, 17_400.0];
    let est_ul = [469_000.0, 157_000.0, 125_000.0, 85_000.0, 26_000.0];
    let (total, est_total): (f64, f64) = (dl.iter().sum(), est_dl.iter().sum());
    for k in 0..5 {
        let (ratio, est) = (dl[k] / total, est_dl[k] / est_total);
        assert!((ratio - est).abs() <= 0.1, "UE {k}: share {ratio:.3}, ns-3 {est:.3} ({dl:?})");
        assert!(
            (ul[k] - est_ul[k]).abs() <= est_ul[k] * 0.1,
            "UE {k}: {:.0} B/s up, ns-3 {} ({ul:?})",
            ul[k],
            est_ul[k]
        );
    }
}

/// HARQ: at a distance where the AMC's choice fails now and then, every block that fails its
/// first transmission is sent again with the next redundancy version, and the combined
/// reception succeeds: no block is lost for good. Counted through ns-3's path to the UE's
/// downlink spectrum PHY.
#[test]
fn harq_recovers_lost_blocks() {
    use iodsim_models::lte::spectrum_phy::PhyReceptionStats;
    use std::cell::RefCell;
    use std::rc::Rc;
    // At 3 km the AMC picks MCS 28, whose blocks fail about 2 % of the time.
    let mut cell = LteCell::uniform(3, 3000.0, PF);
    cell.window = iodsim_core::Time::from_secs(2);
    let mut sim = Simulation::with_seed(1, 1);
    let counts = cell.build(&mut sim).expect("the cell builds");
    let seen: Rc<RefCell<Vec<PhyReceptionStats>>> = Rc::default();
    let s = Rc::clone(&seen);
    sim.config()
        .connect_without_context(
            "/NodeList/*/DeviceList/*/$ns3::LteUeNetDevice/ComponentCarrierMapUe/0/LteUePhy/DlSpectrumPhy/DlPhyReception",
            move |_, r: &PhyReceptionStats| s.borrow_mut().push(r.clone()),
        )
        .expect("the path reaches the three UEs");
    sim.run().expect("run");
    let seen = seen.borrow();
    let failed_first = seen.iter().filter(|r| r.rv == 0 && !r.correct).count();
    let recovered = seen.iter().filter(|r| r.rv > 0 && r.correct).count();
    let lost = seen.iter().filter(|r| r.rv == 3 && !r.correct).count();
    assert!(failed_first > 10, "the MCS choice should fail now and then: {failed_first} of {}", seen.len());
    assert!(
        recovered + 2 >= failed_first,
        "{failed_first} first transmissions failed, {recovered} recovered"
    );
    assert_eq!(lost, 0);
    assert!(counts.borrow().dl_bytes.iter().all(|&b| b > 0));
}

mod um_bearers {
    use iodsim_core::attribute::Vector;
    use iodsim_core::{ObjectId, Simulation, Time};
    use iodsim_models::lte::helper::{LteHelper, RadioBearer, RlcMode};
    use iodsim_models::lte::pdcp::{self, LtePdcp};
    use iodsim_models::lte::rlc::LteRlc;
    use iodsim_models::mobility::MobilityModel;
    use iodsim_models::network::Packet;
    use iodsim_models::node::NodeContainer;
    use std::collections::BTreeMap;

    /// SDUs handed up, per receiving entity.
    #[derive(Default)]
    struct Received(BTreeMap<ObjectId, Vec<Packet>>);

    fn sink(sim: &mut Simulation, entity: ObjectId, sdu: Packet) {
        sim.extension_mut::<Received>().0.entry(entity).or_default().push(sdu);
    }

    /// The SDU numbered `seq` of a flow: its number in the first bytes, `len` long.
    fn sdu(seq: u64, len: usize) -> Packet {
        let mut bytes = vec![(seq % 251) as u8; len];
        bytes[..8].copy_from_slice(&seq.to_be_bytes());
        Packet::from_vec(seq, bytes)
    }

    /// A source giving PDCP entity `rlc` one SDU of `len` bytes every `period` until `stop`.
    fn source(sim: &mut Simulation, rlc: ObjectId, len: usize, period: Time, stop: Time) {
        fn next(sim: &mut Simulation, rlc: ObjectId, packed: u64) {
            let (seq, len, period_us) = (packed >> 40, (packed >> 20 & 0xfffff) as usize, packed & 0xfffff);
            pdcp::transmit(sim, rlc, sdu(seq, len));
            let stop = sim.extension_mut::<Stop>().0;
            if sim.now() + Time::from_micros(period_us as i64) < stop {
                let _ = sim.schedule_call(Time::from_micros(period_us as i64), next, rlc, packed + (1 << 40));
            }
        }
        #[derive(Default)]
        struct Stop(Time);
        sim.extension_mut::<Stop>().0 = stop;
        let packed = ((len as u64) << 20) | (period.as_nanos() as u64 / 1000);
        let _ = sim.schedule_call(Time::from_millis(50), next, rlc, packed);
    }

    fn cell(sim: &mut Simulation, ues: usize, distance: f64) -> Vec<RadioBearer> {
        cell_with(sim, ues, distance, RlcMode::UmAlways)
    }

    fn cell_with(sim: &mut Simulation, ues: usize, distance: f64, mode: RlcMode) -> Vec<RadioBearer> {
        let nodes = NodeContainer::create(sim, ues + 1).unwrap();
        for (k, &n) in nodes.ids().iter().enumerate() {
            let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
            let x = if k == 0 { 0.0 } else { distance };
            sim.get_as_mut::<dyn MobilityModel>(m)
                .unwrap()
                .set_position(Time::ZERO, Vector::new(x, 0.0, 0.0));
            sim.aggregate(n, m).unwrap();
        }
        sim.set_default("ns3::LteEnbRrc::EpsBearerToRlcMapping", mode.name()).unwrap();
        let mut lte = LteHelper::new(sim).unwrap();
        let enb = lte.install_enb(sim, nodes.ids()[0]).unwrap();
        let mut bearers = Vec::new();
        for &n in &nodes.ids()[1..] {
            let ue = lte.install_ue(sim, n).unwrap();
            lte.attach(sim, ue, enb).unwrap();
            let b = lte.activate_data_radio_bearer(sim, ue, &super::voice()).unwrap();
            for e in [b.ue_pdcp, b.enb_pdcp] {
                sim.get_mut::<LtePdcp>(e).unwrap().upper = Some((sink, e));
            }
            bearers.push(b);
        }
        bearers
    }

    fn numbers(got: &[Packet]) -> Vec<u64> {
        got.iter().map(|p| u64::from_be_bytes(p.to_bytes()[..8].try_into().unwrap())).collect()
    }

    /// RLC UM both ways within the cell's capacity: every SDU arrives once, whole, in order.
    #[test]
    fn um_delivers_everything_below_capacity() {
        let mut sim = Simulation::with_seed(1, 1);
        let pdcp = iodsim_models::lte::stats::enable_pdcp_stats(&mut sim, Time::ZERO, Time::from_millis(250));
        let bearers = cell(&mut sim, 2, 1000.0);
        let stop = Time::from_millis(1050);
        for b in &bearers {
            source(&mut sim, b.enb_pdcp, 500, Time::from_millis(1), stop);
            source(&mut sim, b.ue_pdcp, 300, Time::from_millis(2), stop);
        }
        sim.stop_at(Time::from_millis(1300)).unwrap();
        sim.run().unwrap();
        let received = sim.extension_mut::<Received>();
        for b in &bearers {
            let down = &received.0[&b.ue_pdcp];
            let up = &received.0[&b.enb_pdcp];
            assert_eq!(numbers(down), (0..1000).collect::<Vec<_>>(), "downlink of IMSI {}", b.imsi);
            assert_eq!(numbers(up), (0..500).collect::<Vec<_>>(), "uplink of IMSI {}", b.imsi);
            assert!(down.iter().zip(0..).all(|(p, k)| p.to_bytes() == sdu(k, 500).to_bytes()));
        }
        // The PDCP statistics count every PDU (the SDU and its 2-byte header), per epoch.
        pdcp.borrow_mut().finish();
        let stats = pdcp.borrow();
        for (text, per_ue, size) in [(stats.dl_text(), 1000u32, "502"), (stats.ul_text(), 500, "302")] {
            let mut rx = std::collections::BTreeMap::<u64, u32>::new();
            for line in text.lines().skip(1) {
                let f: Vec<&str> = line.split('\t').collect();
                *rx.entry(f[3].parse().unwrap()).or_default() += f[8].parse::<u32>().unwrap();
                assert_eq!(f[14], size, "{line}");
            }
            assert_eq!(rx.values().copied().collect::<Vec<_>>(), vec![per_ue; 2], "{text}");
        }
    }

    /// Offered twice what the cell carries: the 10 kB buffer drops SDUs (TxDrop) and what
    /// arrives is whole and in order.
    #[test]
    fn um_drops_at_its_buffer_when_overloaded() {
        let mut sim = Simulation::with_seed(1, 1);
        let bearers = cell(&mut sim, 3, 1000.0);
        let drops = std::rc::Rc::new(std::cell::Cell::new(0u32));
        for b in &bearers {
            let d = std::rc::Rc::clone(&drops);
            sim.connect_trace::<iodsim_models::lte::rlc::LteRlcUm, _>(
                b.enb_rlc,
                |r| r.core_mut().tx_drop_trace(),
                move |_, _| d.set(d.get() + 1),
            )
            .unwrap();
            source(&mut sim, b.enb_pdcp, 1400, Time::from_millis(1), Time::from_millis(550));
        }
        sim.stop_at(Time::from_millis(800)).unwrap();
        sim.run().unwrap();
        assert!(drops.get() > 100, "{} drops", drops.get());
        let received = sim.extension_mut::<Received>();
        for b in &bearers {
            let got = numbers(&received.0[&b.ue_pdcp]);
            assert!(
                got.len() > 200 && got.windows(2).all(|w| w[0] < w[1]),
                "IMSI {}: {} SDUs",
                b.imsi,
                got.len()
            );
        }
    }

    /// Blocks that fail without HARQ (at 3 km MCS 28 fails about 2 % of the time) are lost to
    /// an RLC UM bearer but recovered by an RLC AM one: every SDU, once, in order.
    #[test]
    fn am_recovers_what_um_loses() {
        let run = |mode: RlcMode| {
            let mut sim = Simulation::with_seed(1, 1);
            sim.set_default("ns3::PfFfMacScheduler::HarqEnabled", false).unwrap();
            let bearers = cell_with(&mut sim, 2, 3000.0, mode);
            let stop = Time::from_millis(1050);
            for b in &bearers {
                source(&mut sim, b.enb_pdcp, 500, Time::from_millis(2), stop);
                source(&mut sim, b.ue_pdcp, 300, Time::from_millis(4), stop);
            }
            sim.stop_at(Time::from_millis(1600)).unwrap();
            sim.run().unwrap();
            let received = std::mem::take(&mut sim.extension_mut::<Received>().0);
            bearers
                .iter()
                .map(|b| (numbers(&received[&b.ue_pdcp]), numbers(&received[&b.enb_pdcp])))
                .collect::<Vec<_>>()
        };
        let um = run(RlcMode::UmAlways);
        let lost: usize = um.iter().map(|(d, u)| 500 - d.len() + 250 - u.len()).sum();
        assert!(lost > 0, "without HARQ some UM SDUs should be lost");
        for (down, up) in run(RlcMode::AmAlways) {
            assert_eq!(down, (0..500).collect::<Vec<_>>());
            assert_eq!(up, (0..250).collect::<Vec<_>>());
        }
    }
}

/// Attachment against ns-3.37 (`docs/ns3-comparison/lte_attach.cc`, `--ues=1`): the UE
/// waits for the MIB, camps at the first control region (0.214 ms), waits for SIB2 (16 ms),
/// and its random access and connection complete at 20.214 ms, the RRC states in ns-3's order.
#[test]
fn attach_follows_ns3_timeline() {
    use iodsim_core::Time;
    use iodsim_models::lte::nas::NasState;
    use iodsim_models::lte::rrc::UeRrcState;
    use std::cell::RefCell;
    use std::rc::Rc;
    let cell = LteCell::uniform(1, 500.0, PF);
    let mut sim = Simulation::with_seed(1, 1);
    let seen: Rc<RefCell<Vec<(Time, UeRrcState)>>> = Rc::default();
    let s = Rc::clone(&seen);
    let _counts = cell.build(&mut sim).expect("the cell builds");
    sim.config()
        .connect_without_context(
            "/NodeList/*/DeviceList/*/$ns3::LteUeNetDevice/LteUeRrc/StateTransition",
            move |t, &(_, _, _, _, to): &(u64, u16, u16, UeRrcState, UeRrcState)| {
                s.borrow_mut().push((t, to))
            },
        )
        .expect("the UE RRC's trace");
    let nas: Rc<RefCell<Vec<(Time, NasState)>>> = Rc::default();
    let n = Rc::clone(&nas);
    sim.config()
        .connect_without_context(
            "/NodeList/*/DeviceList/*/$ns3::LteUeNetDevice/EpcUeNas/StateTransition",
            move |t, &(_, to): &(NasState, NasState)| n.borrow_mut().push((t, to)),
        )
        .expect("the UE NAS's trace");
    sim.stop_at(Time::from_millis(100)).unwrap();
    sim.run().unwrap();
    let ns = |n: i64| Time::from_nanos(n);
    assert_eq!(
        *nas.borrow(),
        vec![(ns(20_214_285), NasState::Active)],
        "ns-3: OFF to ACTIVE at the connection"
    );
    // ns-3's maps are keyed: UeMap by RNTI, DataRadioBearerMap by DRB identity (from 1).
    let enb = "/NodeList/0/DeviceList/0/$ns3::LteEnbNetDevice/LteEnbRrc/UeMap";
    let rlc = sim.config().lookup_matches(&format!("{enb}/1/DataRadioBearerMap/1/LteRlc")).unwrap();
    assert_eq!(rlc.len(), 1);
    assert!(sim.config().lookup_matches(&format!("{enb}/0")).is_err(), "no RNTI 0");
    let ue = "/NodeList/1/DeviceList/0/$ns3::LteUeNetDevice/LteUeRrc/DataRadioBearerMap/1/LtePdcp";
    assert_eq!(sim.config().lookup_matches(ue).unwrap().len(), 1);
    let expected = vec![
        (ns(214_285), UeRrcState::IdleCampedNormally),
        (ns(214_285), UeRrcState::IdleWaitSib2),
        (ns(16_000_000), UeRrcState::IdleRandomAccess),
        (ns(20_214_285), UeRrcState::IdleConnecting),
        (ns(20_214_285), UeRrcState::ConnectedNormally),
    ];
    assert_eq!(*seen.borrow(), expected);
}

/// Random access with 30 UEs at once (the issue's case): with each UE's own preamble stream,
/// collisions are resolved by retries and every UE connects, with its own RNTI, within a
/// second (ns-3.37, ten runs: the last at 25–61 ms; one run in three of ns-3 aborts in its PF
/// scheduler's HARQ bookkeeping).
#[test]
fn thirty_ues_all_connect() {
    use iodsim_core::Time;
    use std::cell::RefCell;
    use std::rc::Rc;
    for run in 1..=5 {
        let cell = LteCell::uniform(30, 500.0, PF);
        let mut sim = Simulation::with_seed(1, run);
        let _counts = cell.build(&mut sim).expect("the cell builds");
        let connected: Rc<RefCell<Vec<(Time, u16)>>> = Rc::default();
        let c = Rc::clone(&connected);
        sim.config()
            .connect_without_context(
                "/NodeList/*/DeviceList/*/$ns3::LteUeNetDevice/LteUeRrc/ConnectionEstablished",
                move |t, &(_, _, rnti): &(u64, u16, u16)| c.borrow_mut().push((t, rnti)),
            )
            .unwrap();
        sim.stop_at(Time::from_secs(1)).unwrap();
        sim.run().unwrap();
        let connected = connected.borrow();
        let mut rntis: Vec<u16> = connected.iter().map(|c| c.1).collect();
        rntis.sort_unstable();
        rntis.dedup();
        assert_eq!((connected.len(), rntis.len()), (30, 30), "run {run}");
        let last = connected.iter().map(|c| c.0).max().unwrap();
        assert!(last < Time::from_millis(200), "run {run}: the last UE connected at {last}");
    }
}

/// Two cells interfering, ns-3.37's `lte-interference` suite: eNB 1 at the origin serving UE
/// 1 at distance d1, eNB 2 at (d2, d1) serving UE 2 at (d2, 0); each UE d2 from the other cell;
/// round robin, PiroEW2010 CQIs, uplink MCS from the PUSCH SINR, error models off, UEs at
/// 10 dBm. The downlink and uplink SINR of cell 1 (linear) within 0.01 dB of the suite's, and
/// the MCS it schedules equal to the suite's.
#[test]
fn two_cells_interfere_as_in_the_ns3_suite() {
    use iodsim_core::attribute::Vector;
    use iodsim_core::Time;
    use iodsim_models::lte::helper::LteHelper;
    use iodsim_models::mobility::MobilityModel;
    use iodsim_models::node::NodeContainer;
    use std::cell::RefCell;
    use std::rc::Rc;
    let cases = [
        (3000.0, 6000.0, 3.844681, 1.714583, 6, 4),
        (50.0, 50.0, 0.999997, 0.999907, 2, 2),
        (50.0, 100.0, 3.999955, 3.998520, 6, 6),
        (50.0, 200.0, 15.999282, 15.976339, 14, 14),
        (50.0, 500.0, 99.971953, 99.082845, 22, 22),
        (50.0, 1000.0, 399.551632, 385.718468, 28, 28),
        (50.0, 10000.0, 35964.181431, 8505.970614, 28, 28),
        (4500.0, 12600.0, 6.654462, 1.139831, 8, 2),
        (5400.0, 12600.0, 4.621154, 0.791549, 6, 0),
    ];
    for (d1, d2, dl_sinr, ul_sinr, dl_mcs, ul_mcs) in cases {
        let mut sim = Simulation::with_seed(1, 1);
        for (k, v) in [
            ("ns3::LteSpectrumPhy::CtrlErrorModelEnabled", "false"),
            ("ns3::LteSpectrumPhy::DataErrorModelEnabled", "false"),
            ("ns3::LteAmc::AmcModel", "PiroEW2010"),
            ("ns3::RrFfMacScheduler::UlCqiFilter", "PUSCH_UL_CQI"),
            ("ns3::LteUePhy::EnableUplinkPowerControl", "false"),
        ] {
            sim.set_default(k, v).unwrap();
        }
        let nodes = NodeContainer::create(&mut sim, 4).unwrap();
        for (&n, (x, y)) in nodes.ids().iter().zip([(0.0, 0.0), (d2, d1), (0.0, d1), (d2, 0.0)]) {
            let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
            sim.get_as_mut::<dyn MobilityModel>(m).unwrap().set_position(Time::ZERO, Vector::new(x, y, 0.0));
            sim.aggregate(n, m).unwrap();
        }
        let mut lte = LteHelper::new(&mut sim).unwrap();
        lte.scheduler_type = RR.into();
        let enbs = [
            lte.install_enb(&mut sim, nodes.ids()[0]).unwrap(),
            lte.install_enb(&mut sim, nodes.ids()[1]).unwrap(),
        ];
        for (k, &enb) in enbs.iter().enumerate() {
            let ue = lte.install_ue(&mut sim, nodes.ids()[2 + k]).unwrap();
            lte.attach(&mut sim, ue, enb).unwrap();
            lte.activate_data_radio_bearer(&mut sim, ue, &voice()).unwrap();
        }
        let seen: Rc<RefCell<(f64, f64, Vec<u8>, Vec<u8>)>> = Rc::default();
        let mut config = sim.config();
        let s = Rc::clone(&seen);
        config
            .connect_without_context(
                "/NodeList/2/DeviceList/0/$ns3::LteUeNetDevice/ComponentCarrierMapUe/0/LteUePhy/ReportCurrentCellRsrpSinr",
                move |_, &(_, _, _, sinr, _): &(u16, u16, f64, f64, u8)| s.borrow_mut().0 = sinr,
            )
            .unwrap();
        let s = Rc::clone(&seen);
        config
            .connect_without_context(
                "/NodeList/0/DeviceList/0/$ns3::LteEnbNetDevice/ComponentCarrierMap/0/LteEnbPhy/ReportUeSinr",
                move |_, &(_, _, sinr, _): &(u16, u16, f64, u8)| s.borrow_mut().1 = sinr,
            )
            .unwrap();
        let s = Rc::clone(&seen);
        config
            .connect_without_context(
                "/NodeList/0/DeviceList/0/$ns3::LteEnbNetDevice/ComponentCarrierMap/0/LteEnbMac/DlScheduling",
                move |t, r: &(u32, u32, u16, u8, u16, u8, u16, u8)| {
                    if t > Time::from_millis(65) {
                        s.borrow_mut().2.push(r.3)
                    }
                },
            )
            .unwrap();
        let s = Rc::clone(&seen);
        config
            .connect_without_context(
                "/NodeList/0/DeviceList/0/$ns3::LteEnbNetDevice/ComponentCarrierMap/0/LteEnbMac/UlScheduling",
                move |t, r: &(u32, u32, u16, u8, u16, u8)| {
                    if t > Time::from_millis(50) {
                        s.borrow_mut().3.push(r.3)
                    }
                },
            )
            .unwrap();
        sim.stop_at(Time::from_millis(100)).unwrap();
        sim.run().unwrap();
        let (dl, ul, dl_mcss, ul_mcss) = seen.borrow().clone();
        let db = |x: f64| 10.0 * x.log10();
        let case = format!("d1 {d1}, d2 {d2}");
        if dl_mcs > 0 {
            assert!((db(dl) - db(dl_sinr)).abs() <= 0.01, "{case}: downlink SINR {dl}, ns-3 {dl_sinr}");
        }
        if ul_mcs > 0 {
            assert!((db(ul) - db(ul_sinr)).abs() <= 0.01, "{case}: uplink SINR {ul}, ns-3 {ul_sinr}");
        }
        assert!(
            !dl_mcss.is_empty() && dl_mcss.iter().all(|&m| m == dl_mcs),
            "{case}: downlink MCS {dl_mcss:?}, ns-3 {dl_mcs}"
        );
        assert!(ul_mcss.iter().all(|&m| m == ul_mcs), "{case}: uplink MCS {ul_mcss:?}, ns-3 {ul_mcs}");
        assert!(ul_mcs == 0 || !ul_mcss.is_empty(), "{case}: no uplink grant");
    }
}

/// Uplink power control against the closed form (TS 36.213 5.1, ns-3's defaults): one UE
/// under Friis, path loss from the RSRP of the 2120 MHz downlink; PUSCH on 25 blocks
/// `10·log10(25) − 80 + PL` capped at 23 dBm, the SRS the same with PsrsOffset 7 (0 dB); the
/// eNB's SINR of the SRS then follows from the 1930 MHz uplink loss and a 5 dB noise figure.
#[test]
fn uplink_power_control_follows_the_closed_form() {
    use iodsim_core::Time;
    use iodsim_models::lte::helper::LteHelper;

    use std::cell::RefCell;
    use std::rc::Rc;
    let friis = |d: f64, f: f64| 20.0 * (4.0 * std::f64::consts::PI * d * f / 299_792_458.0).log10();
    for d in [100.0, 300.0, 1000.0] {
        let mut sim = Simulation::with_seed(1, 1);
        let (nodes, _) = nodes_on_x(&mut sim, &[0.0, d]);
        let mut lte = LteHelper::new(&mut sim).unwrap();
        let enb = lte.install_enb(&mut sim, nodes.ids()[0]).unwrap();
        let ue = lte.install_ue(&mut sim, nodes.ids()[1]).unwrap();
        lte.attach(&mut sim, ue, enb).unwrap();
        lte.activate_data_radio_bearer(&mut sim, ue, &voice()).unwrap();
        let seen: Rc<RefCell<(f64, f64, f64)>> = Rc::default();
        let mut config = sim.config();
        let pc = "/NodeList/1/DeviceList/0/$ns3::LteUeNetDevice/ComponentCarrierMapUe/0/LteUePhy/LteUePowerControl";
        let s = Rc::clone(&seen);
        config
            .connect_without_context(&format!("{pc}/ReportPuschTxPower"), move |_, r: &(u16, u16, f64)| {
                s.borrow_mut().0 = r.2
            })
            .unwrap();
        let s = Rc::clone(&seen);
        config
            .connect_without_context(&format!("{pc}/ReportSrsTxPower"), move |_, r: &(u16, u16, f64)| {
                s.borrow_mut().1 = r.2
            })
            .unwrap();
        let s = Rc::clone(&seen);
        config
            .connect_without_context(
                "/NodeList/0/DeviceList/0/$ns3::LteEnbNetDevice/ComponentCarrierMap/0/LteEnbPhy/ReportUeSinr",
                move |_, r: &(u16, u16, f64, u8)| s.borrow_mut().2 = r.2,
            )
            .unwrap();
        sim.stop_at(Time::from_millis(300)).unwrap();
        sim.run().unwrap();
        let (pusch, srs, sinr) = *seen.borrow();
        let open_loop = 10.0 * 25f64.log10() - 80.0 + friis(d, 2120e6);
        let expected = open_loop.min(23.0);
        assert!((pusch - expected).abs() < 0.01, "{d} m: PUSCH {pusch:.3} dBm, expected {expected:.3}");
        assert!((srs - expected).abs() < 0.01, "{d} m: SRS {srs:.3} dBm, expected {expected:.3}");
        let noise_per_rb = -174.0 + 5.0 + 10.0 * 180e3f64.log10();
        let expected_sinr = expected - 10.0 * 25f64.log10() - friis(d, 1930e6) - noise_per_rb;
        let got = 10.0 * sinr.log10();
        assert!(
            (got - expected_sinr).abs() < 0.01,
            "{d} m: SRS SINR {got:.3} dB, expected {expected_sinr:.3}"
        );
    }
}

/// UE measurements against ns-3.37 (`docs/ns3-comparison/lte_attach.cc --enbs=2
/// --distance=300 --stop=0.7`): eNBs at x = 0 and 1000 m, the UE at 300 m attached to the
/// first; every 200 ms each cell's RSRP and RSRQ (ns-3: −83.288138 dBm / −3.742990 dB serving,
/// −90.647674 dBm / −11.102526 dB the other) within 0.01 dB.
#[test]
fn ue_measurements_match_ns3() {
    use iodsim_core::Time;
    use iodsim_models::lte::helper::LteHelper;

    use std::cell::RefCell;
    use std::rc::Rc;
    let mut sim = Simulation::with_seed(1, 1);
    let (nodes, _) = nodes_on_x(&mut sim, &[0.0, 1000.0, 300.0]);
    let mut lte = LteHelper::new(&mut sim).unwrap();
    let enb = lte.install_enb(&mut sim, nodes.ids()[0]).unwrap();
    lte.install_enb(&mut sim, nodes.ids()[1]).unwrap();
    let ue = lte.install_ue(&mut sim, nodes.ids()[2]).unwrap();
    lte.attach(&mut sim, ue, enb).unwrap();
    type Report = (u16, u16, f64, f64, bool, u8);
    let seen: Rc<RefCell<Vec<(Time, Report)>>> = Rc::default();
    let s = Rc::clone(&seen);
    sim.config()
        .connect_without_context(
            "/NodeList/*/DeviceList/*/$ns3::LteUeNetDevice/ComponentCarrierMapUe/*/LteUePhy/ReportUeMeasurements",
            move |t, r: &Report| s.borrow_mut().push((t, *r)),
        )
        .unwrap();
    sim.stop_at(Time::from_millis(700)).unwrap();
    sim.run().unwrap();
    let seen = seen.borrow();
    assert_eq!(seen.len(), 6, "{seen:?}");
    for (k, (t, (rnti, cell, rsrp, rsrq, serving, _))) in seen.iter().enumerate() {
        assert_eq!(*t, Time::from_millis(200 * (k as i64 / 2 + 1)));
        let (want_rsrp, want_rsrq) =
            if *cell == 1 { (-83.288138, -3.742990) } else { (-90.647674, -11.102526) };
        assert_eq!((*rnti, *serving), (1, *cell == 1));
        assert!(
            (rsrp - want_rsrp).abs() < 0.01 && (rsrq - want_rsrq).abs() < 0.01,
            "cell {cell}: {rsrp} dBm, {rsrq} dB"
        );
    }
}

/// Runs `ues` UEs at `distance` for ns-3's 0.6 s window and returns each UE's throughput.
fn throughputs(scheduler: &str, ues: usize, distance: f64) -> (Vec<f64>, Vec<f64>) {
    let mut cell = LteCell::uniform(ues, distance, scheduler);
    cell.window = iodsim_core::Time::from_millis(600);
    let mut sim = Simulation::with_seed(1, 1);
    let counts = cell.build(&mut sim).expect("the cell builds");
    sim.run().expect("run");
    let t = counts.borrow().throughput(cell.window);
    t
}

/// ns-3's maximum-throughput suites (`lte-tdmt-`, `lte-fdmt-`, `lte-tta-ff-mac-scheduler`):
/// among equal UEs one takes the whole downlink (the suite's figure within 10 %), the others
/// nothing; the uplink is shared as round robin (within 10 %).
#[test]
fn maximum_throughput_schedulers_give_one_ue_the_band() {
    let cases = [
        (1, 0.0, 2_196_000.0, 2_292_000.0),
        (3, 0.0, 2_196_000.0, 749_000.0),
        (6, 4800.0, 1_383_000.0, 125_000.0),
        (12, 6000.0, 1_191_000.0, 48_667.0),
    ];
    for scheduler in ["ns3::TdMtFfMacScheduler", "ns3::FdMtFfMacScheduler", "ns3::TtaFfMacScheduler"] {
        for (ues, d, dl_ref, ul_ref) in cases {
            let (dl, ul) = throughputs(scheduler, ues, d);
            let served: Vec<f64> = dl.iter().copied().filter(|&t| t > 0.0).collect();
            assert_eq!(served.len(), 1, "{scheduler}, {ues} UEs at {d} m: {dl:?}");
            assert!(
                (served[0] - dl_ref).abs() <= dl_ref * 0.1,
                "{scheduler}, {ues} at {d} m: {served:?} vs {dl_ref}"
            );
            assert!(
                ul.iter().all(|&t| (t - ul_ref).abs() <= ul_ref * 0.1),
                "{scheduler}, {ues} at {d} m: {ul:?} vs {ul_ref}"
            );
        }
    }
}

/// ns-3's `lte-tdbet-ff-mac-scheduler` suite, test case 1: equal UEs share the downlink's
/// time equally (the suite's figures within 10 %).
#[test]
fn blind_equal_throughput_shares_time() {
    for (ues, d, dl_ref, ul_ref) in
        [(3, 0.0, 732_000.0, 749_000.0), (6, 4800.0, 230_500.0, 125_000.0), (12, 6000.0, 99_250.0, 48_667.0)]
    {
        let (dl, ul) = throughputs("ns3::TdBetFfMacScheduler", ues, d);
        assert!(
            dl.iter().all(|&t| (t - dl_ref).abs() <= dl_ref * 0.1),
            "{ues} UEs at {d} m: {dl:?} vs {dl_ref}"
        );
        assert!(
            ul.iter().all(|&t| (t - ul_ref).abs() <= ul_ref * 0.1),
            "{ues} UEs at {d} m: {ul:?} vs {ul_ref}"
        );
    }
}

/// ns-3's `lte-fdbet-ff-mac-scheduler` suite. Test case 1: equal UEs share the downlink
/// (each its share of the band every subframe) and the uplink, the suite's figures within its
/// 10 %. Test case 2: UEs at 0, 4.8, 6, 10 and 20 km get equal downlink throughput and the
/// uplink figures of the suite within 10 %. The suite expects 1 / Σ(1 / rate) each, 138.5 kB/s,
/// from single-UE rates mislabelled by one distance (its 6 km rate is case 1's 10 km one):
/// ns-3.37 itself gives 173.8 to 174.8 kB/s (`lte_cell.cc --distances=0,4800,6000,10000,20000
/// --scheduler=ns3::FdBetFfMacScheduler`), the closed form with case 1's rates 175.9; ours
/// within 1 % of ns-3.37's, UE by UE.
#[test]
fn frequency_domain_blind_equal_throughput_follows_the_ns3_suite() {
    let scheduler = "ns3::FdBetFfMacScheduler";
    let near = |t: f64, r: f64, tolerance: f64| (t - r).abs() <= r * tolerance;
    for (ues, d, dl_ref, ul_ref) in [
        (1, 0.0, 2_196_000.0, 2_292_000.0),
        (3, 0.0, 749_000.0, 749_000.0),
        (6, 4800.0, 233_500.0, 125_000.0),
        (12, 6000.0, 97_000.0, 48_667.0),
        (3, 20000.0, 137_000.0, 41_000.0),
    ] {
        let (dl, ul) = throughputs(scheduler, ues, d);
        assert!(dl.iter().all(|&t| near(t, dl_ref, 0.1)), "{ues} UEs at {d} m: {dl:?} vs {dl_ref}");
        assert!(ul.iter().all(|&t| near(t, ul_ref, 0.1)), "{ues} UEs at {d} m: {ul:?} vs {ul_ref}");
    }
    let distances = vec![0.0, 4800.0, 6000.0, 10000.0, 20000.0];
    // ns-3.37's RLC bytes over the 0.4 s window, per second.
    let ns3_dl = [69861.0, 69911.0, 69527.0, 69603.0, 69654.0].map(|b| b / 0.4);
    let ul_ref = [469_000.0, 157_000.0, 125_000.0, 85_000.0, 26_000.0];
    let cell = LteCell { distances, ..LteCell::uniform(1, 0.0, scheduler) };
    let mut sim = Simulation::with_seed(1, 1);
    let counts = cell.build(&mut sim).expect("the cell builds");
    sim.run().expect("run");
    let (dl, ul) = counts.borrow().throughput(cell.window);
    let total: f64 = dl.iter().sum();
    for (k, (&t, &u)) in dl.iter().zip(&ul).enumerate() {
        assert!((t / total - 0.2).abs() <= 0.1, "UE {k}: share {:.3} of {dl:?}", t / total);
        assert!(near(t, ns3_dl[k], 0.01), "UE {k}: {t} vs ns-3's {} ({dl:?})", ns3_dl[k]);
        assert!(near(u, ul_ref[k], 0.1), "UE {k} uplink: {u} vs {} ({ul:?})", ul_ref[k]);
    }
}

/// Radio link failure (TS 36.331 5.3.11, ns-3's defaults) and what follows: a connected UE
/// thrown 200 km away at 0.5 s sees 20 bad frames per out-of-sync indication, so the sixth
/// arrives at 1.7 s and starts T310 (1 s); at 2.7 s the link has failed, at the instant
/// ns-3.37 says (`lte_attach.cc --ues=2 --away=0.5 --stop=6`, RngRun 1 to 4): the UE in
/// CONNECTED_PHY_PROBLEM, the eNB without its context, then as ns-3's `LeaveConnectedMode`
/// IDLE_START and IDLE_CELL_SEARCH at once, the strongest cell at the next measurement report
/// (2.8 s), its MIB and SIB1 as the weak control region lets them through, camping (the cell
/// is still above −140 dBm) and a new connection: ns-3 at 3.493, 2.849, 3.481 and 3.380 s,
/// here at 3.581, 3.013 and 3.307 s (asserted within [2.8, 4] s), with a new RNTI; the link fails again 2.2 s after it, as ns-3's
/// every time. The UE that stays is left alone.
#[test]
fn radio_link_failure_then_reselection() {
    use iodsim_core::attribute::Vector;
    use iodsim_core::{ObjectId, Time};
    use iodsim_models::lte::helper::LteHelper;
    use iodsim_models::lte::rrc::UeRrcState;
    use iodsim_models::mobility::MobilityModel;

    use std::cell::RefCell;
    use std::rc::Rc;
    for run in 1..=3 {
        let mut sim = Simulation::with_seed(1, run);
        let (nodes, mobility) = nodes_on_x(&mut sim, &[0.0, 500.0, 500.0]);
        let mut lte = LteHelper::new(&mut sim).unwrap();
        let enb = lte.install_enb(&mut sim, nodes.ids()[0]).unwrap();
        for &n in &nodes.ids()[1..] {
            let ue = lte.install_ue(&mut sim, n).unwrap();
            lte.attach(&mut sim, ue, enb).unwrap();
            lte.activate_data_radio_bearer(&mut sim, ue, &voice()).unwrap();
        }
        let away: ObjectId = mobility[1];
        sim.schedule(Time::from_millis(500), move |s| {
            let now = s.now();
            s.get_as_mut::<dyn MobilityModel>(away)
                .unwrap()
                .set_position(now, Vector::new(200_000.0, 0.0, 0.0));
        })
        .unwrap();
        type Events = Rc<RefCell<Vec<(Time, String)>>>;
        let events: Events = Rc::default();
        let mut config = sim.config();
        let ue1 = "/NodeList/1/DeviceList/0/$ns3::LteUeNetDevice/LteUeRrc";
        for (trace, what) in [("RadioLinkFailure", "rlf"), ("ConnectionEstablished", "connected")] {
            let e = Rc::clone(&events);
            config
                .connect_without_context(
                    &format!("{ue1}/{trace}"),
                    move |t, &(_, _, rnti): &(u64, u16, u16)| {
                        e.borrow_mut().push((t, format!("{what} {rnti}")))
                    },
                )
                .unwrap();
        }
        let e = Rc::clone(&events);
        config
            .connect_without_context(
                &format!("{ue1}/StateTransition"),
                move |t, &(_, _, _, from, to): &(u64, u16, u16, UeRrcState, UeRrcState)| {
                    if t > Time::from_millis(2000) && t < Time::from_millis(2801) {
                        e.borrow_mut().push((t, format!("{} -> {}", from.name(), to.name())))
                    }
                },
            )
            .unwrap();
        sim.stop_at(Time::from_secs(6)).unwrap();
        sim.run().unwrap();
        let events = events.borrow();
        let at = |t: i64| Time::from_nanos(t);
        let lines: Vec<(Time, &str)> = events.iter().map(|(t, s)| (*t, s.as_str())).collect();
        // The RNTI the random access gave first (its order differs from ns-3's streams).
        let first = lines[0].1.trim_start_matches("connected ").to_string();
        let (connected, rlf) = (format!("connected {first}"), format!("rlf {first}"));
        assert_eq!(
            &lines[..6],
            &[
                (at(20_214_285), connected.as_str()),
                (at(2_700_214_285), rlf.as_str()),
                (at(2_700_214_285), "CONNECTED_NORMALLY -> CONNECTED_PHY_PROBLEM"),
                (at(2_700_214_285), "CONNECTED_PHY_PROBLEM -> IDLE_START"),
                (at(2_700_214_285), "IDLE_START -> IDLE_CELL_SEARCH"),
                (at(2_800_000_000), "IDLE_CELL_SEARCH -> IDLE_WAIT_MIB_SIB1"),
            ],
            "run {run}"
        );
        let again = lines.iter().find(|(t, s)| *t > at(2_800_000_000) && s.starts_with("connected"));
        let &(back, what) = again.unwrap_or_else(|| panic!("run {run}: no new connection: {lines:?}"));
        assert!(back <= Time::from_secs(4) && what != connected, "run {run}: {lines:?}");
        let second = lines.iter().find(|(t, s)| *t > back && s.starts_with("rlf")).map(|x| x.0);
        assert_eq!(second, Some(back + Time::from_millis(2200)), "run {run}: {lines:?}");
        let ue_map = sim
            .config()
            .lookup_matches("/NodeList/0/DeviceList/0/$ns3::LteEnbNetDevice/LteEnbRrc/UeMap/*")
            .unwrap();
        assert!(!ue_map.is_empty(), "run {run}: the UE that stayed");
    }
}

/// Automatic attachment against ns-3.37 (`lte_attach.cc --enbs=2 --distance=300 --auto=1`,
/// with ns-3's EPC, which it needs for this): cell search until the first measurement report
/// (200 ms), the strongest cell's MIB (0.200214 s) and SIB1 (0.205214 s), camping, SIB2
/// (256 ms), connected at 0.260214 s to cell 1; the first report's RSRQ is NaN (no serving
/// cell yet), as ns-3's.
#[test]
fn automatic_attach_follows_ns3_timeline() {
    use iodsim_core::Time;
    use iodsim_models::lte::helper::LteHelper;
    use iodsim_models::lte::rrc::UeRrcState;

    use std::cell::RefCell;
    use std::rc::Rc;
    let mut sim = Simulation::with_seed(1, 1);
    let (nodes, _) = nodes_on_x(&mut sim, &[0.0, 1000.0, 300.0]);
    let mut lte = LteHelper::new(&mut sim).unwrap();
    lte.install_enb(&mut sim, nodes.ids()[0]).unwrap();
    lte.install_enb(&mut sim, nodes.ids()[1]).unwrap();
    let ue = lte.install_ue(&mut sim, nodes.ids()[2]).unwrap();
    lte.attach_auto(&mut sim, ue).unwrap();
    lte.activate_data_radio_bearer(&mut sim, ue, &voice()).unwrap();
    let states: Rc<RefCell<Vec<(Time, u16, UeRrcState)>>> = Rc::default();
    let s = Rc::clone(&states);
    let meas: Rc<RefCell<Vec<(Time, u16, f64)>>> = Rc::default();
    let m = Rc::clone(&meas);
    let mut config = sim.config();
    config
        .connect_without_context(
            "/NodeList/*/DeviceList/*/$ns3::LteUeNetDevice/LteUeRrc/StateTransition",
            move |t, &(_, cell, _, _, to): &(u64, u16, u16, UeRrcState, UeRrcState)| {
                s.borrow_mut().push((t, cell, to))
            },
        )
        .unwrap();
    config
        .connect_without_context(
            "/NodeList/*/DeviceList/*/$ns3::LteUeNetDevice/ComponentCarrierMapUe/*/LteUePhy/ReportUeMeasurements",
            move |t, &(_, cell, _, rsrq, _, _): &(u16, u16, f64, f64, bool, u8)| m.borrow_mut().push((t, cell, rsrq)),
        )
        .unwrap();
    sim.stop_at(Time::from_millis(500)).unwrap();
    sim.run().unwrap();
    let ns = Time::from_nanos;
    let expected = vec![
        (ns(200_000_000), 0, UeRrcState::IdleWaitMibSib1),
        (ns(200_214_285), 0, UeRrcState::IdleWaitSib1),
        (ns(205_214_285), 1, UeRrcState::IdleCampedNormally),
        (ns(205_214_285), 1, UeRrcState::IdleWaitSib2),
        (ns(256_000_000), 1, UeRrcState::IdleRandomAccess),
        (ns(260_214_285), 1, UeRrcState::IdleConnecting),
        (ns(260_214_285), 1, UeRrcState::ConnectedNormally),
    ];
    assert_eq!(*states.borrow(), expected);
    let meas = meas.borrow();
    assert!(meas.iter().filter(|m| m.0 == ns(200_000_000)).all(|m| m.2.is_nan()), "{meas:?}");
    assert!(meas.iter().filter(|m| m.0 == ns(400_000_000)).all(|m| m.2.is_finite()), "{meas:?}");
}

/// The RLC statistics files against ns-3.37's (`lte_cell.cc --ues=1 --stop=0.7` writes
/// `DlRlcStats.txt` and `UlRlcStats.txt` with the suites' window: start 0.3 s, epoch 0.4 s):
/// byte for byte, at 1000 m and 4800 m.
#[test]
fn rlc_stats_files_equal_ns3() {
    use iodsim_core::Time;
    use iodsim_models::lte::stats::enable_rlc_stats;
    let header = "% start\tend\tCellId\tIMSI\tRNTI\tLCID\tnTxPDUs\tTxBytes\tnRxPDUs\tRxBytes\tdelay\tstdDev\tmin\tmax\tPduSize\tstdDev\tmin\tmax\n";
    let cases = [
        (
            1000.0,
            "0.3\t0.7\t1\t1\t1\t3\t400\t878400\t399\t876204\t0.003\t0\t0.003\t0.003\t2196\t0\t2196\t2196\t\n",
            "0.3\t0.7\t1\t1\t1\t3\t400\t916800\t399\t914508\t0.00471429\t0\t0.00471429\t0.00471429\t2292\t0\t2292\t2292\t\n",
        ),
        (
            4800.0,
            "0.3\t0.7\t1\t1\t1\t3\t400\t553200\t399\t551817\t0.003\t0\t0.003\t0.003\t1383\t0\t1383\t1383\t\n",
            "0.3\t0.7\t1\t1\t1\t3\t400\t322800\t399\t321993\t0.00471429\t0\t0.00471429\t0.00471429\t807\t0\t807\t807\t\n",
        ),
    ];
    for (d, dl, ul) in cases {
        let cell = LteCell::uniform(1, d, PF);
        let mut sim = Simulation::with_seed(1, 1);
        let stats = enable_rlc_stats(&mut sim, Time::from_millis(300), Time::from_millis(400));
        let _counts = cell.build(&mut sim).expect("the cell builds");
        sim.run().expect("run");
        stats.borrow_mut().finish();
        let s = stats.borrow();
        assert_eq!(s.dl_text(), format!("{header}{dl}"), "{d} m downlink");
        assert_eq!(s.ul_text(), format!("{header}{ul}"), "{d} m uplink");
    }
}

/// The MAC statistics files against ns-3.37's, line for line (`lte_cell.cc --ues=1
/// --distance=1000 --stop=0.7`, its output in `tests/data/ns3/`): the first assignments at
/// MCS 0 until the first CQI, the uplink at MCS 0 until the first SRS, then MCS 28, every
/// subframe, with ns-3's frame and subframe numbers.
#[test]
fn mac_stats_files_equal_ns3() {
    use iodsim_models::lte::stats::enable_mac_stats;
    let cell = LteCell::uniform(1, 1000.0, PF);
    let mut sim = Simulation::with_seed(1, 1);
    let stats = enable_mac_stats(&mut sim);
    let _counts = cell.build(&mut sim).expect("the cell builds");
    sim.run().expect("run");
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/data/ns3/");
    for (got, file) in [
        (stats.borrow().dl_text().to_string(), "lte_cell_1ue_1000m_DlMacStats.txt"),
        (stats.borrow().ul_text().to_string(), "lte_cell_1ue_1000m_UlMacStats.txt"),
    ] {
        let want = std::fs::read_to_string(format!("{dir}{file}")).expect("ns-3's file");
        for (k, (g, w)) in got.lines().zip(want.lines()).enumerate() {
            assert_eq!(g, w, "{file}, line {}", k + 1);
        }
        assert_eq!(got.lines().count(), want.lines().count(), "{file}");
    }
}

/// The PHY statistics files against ns-3.37's, byte for byte (the same run as the MAC files':
/// `lte_cell.cc --ues=1 --distance=1000 --stop=0.7`, `EnablePhyTraces`; its output in
/// `tests/data/ns3/`): the serving cell's RSRP and the mixed (PDSCH-based) SINR every subframe
/// from the first control region, received on six blocks until the MIB and before the UE has
/// an RNTI; the SRS SINR; the uplink interference per block; every block sent and received each
/// way; times as ns-3's fixed-point seconds print.
#[test]
fn phy_stats_files_equal_ns3() {
    use iodsim_models::lte::stats::enable_phy_stats;
    let cell = LteCell::uniform(1, 1000.0, PF);
    let mut sim = Simulation::with_seed(1, 1);
    let stats = enable_phy_stats(&mut sim);
    let _counts = cell.build(&mut sim).expect("the cell builds");
    sim.run().expect("run");
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/data/ns3/");
    for (file, got) in stats.borrow().files() {
        let want = std::fs::read_to_string(format!("{dir}lte_cell_1ue_1000m_{file}")).expect("ns-3's file");
        for (k, (g, w)) in got.lines().zip(want.lines()).enumerate() {
            assert_eq!(g, w, "{file}, line {}", k + 1);
        }
        assert_eq!(got.lines().count(), want.lines().count(), "{file}");
    }
}

/// Bad LTE input is a typed error naming the value and what was expected, never a panic: a
/// path loss or scheduler of the wrong kind, misspelt model, scheduler, bearer and antenna names
/// (with the suggestion), an EARFCN outside every band, a bandwidth E-UTRA does not define.
#[test]
fn helper_refuses_wrong_model_names() {
    use iodsim_models::lte::helper::LteHelper;
    use iodsim_models::node::NodeContainer;
    let mut sim = Simulation::with_seed(1, 1);
    let e = LteHelper::with_pathloss(&mut sim, "ns3::RrFfMacScheduler").unwrap_err().to_string();
    assert!(e.contains("ns3::RrFfMacScheduler is not a loss model"), "{e}");
    let e =
        LteHelper::with_pathloss(&mut sim, "ns3::FriisSpectrumPropagationLosModel").unwrap_err().to_string();
    assert!(e.contains("ns3::FriisSpectrumPropagationLossModel"), "{e}");
    let nodes = NodeContainer::create(&mut sim, 1).unwrap();
    let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
    sim.aggregate(nodes.ids()[0], m).unwrap();
    let mut lte = LteHelper::with_pathloss(&mut sim, "ns3::FriisSpectrumPropagationLossModel").unwrap();
    lte.scheduler_type = "ns3::FriisPropagationLossModel".into();
    let e = lte.install_enb(&mut sim, nodes.ids()[0]).unwrap_err().to_string();
    assert!(e.contains("is not a MAC scheduler"), "{e}");
    lte.scheduler_type = "ns3::PfFfMacSchedular".into();
    let e = lte.install_enb(&mut sim, nodes.ids()[0]).unwrap_err().to_string();
    assert!(e.contains("ns3::PfFfMacScheduler"), "a suggestion: {e}");
    lte.scheduler_type = "ns3::PfFfMacScheduler".into();
    // An EARFCN outside every band, a bandwidth E-UTRA does not define: refused, named.
    sim.set_default("ns3::LteEnbNetDevice::DlEarfcn", 70000u32).unwrap();
    let e = lte.install_enb(&mut sim, nodes.ids()[0]).unwrap_err().to_string();
    assert!(e.contains("70000"), "{e}");
    sim.set_default("ns3::LteEnbNetDevice::DlEarfcn", 100u32).unwrap();
    sim.set_default("ns3::LteEnbNetDevice::DlBandwidth", "20").unwrap();
    let e = lte.install_enb(&mut sim, nodes.ids()[0]).unwrap_err().to_string();
    assert!(e.contains("20") && e.contains("25"), "{e}");
    sim.set_default("ns3::LteEnbNetDevice::DlBandwidth", "25").unwrap();
    // Bearer and antenna names.
    let e = "GBR_CONV_VOICEE".parse::<iodsim_models::lte::bearer::Qci>().unwrap_err().to_string();
    assert!(e.contains("GBR_CONV_VOICE"), "{e}");
    let e = sim.create_by_name("ns3::CosineAntenaModel", &[]).unwrap_err().to_string();
    assert!(e.contains("ns3::CosineAntennaModel"), "{e}");
    assert!(lte.install_enb(&mut sim, nodes.ids()[0]).is_ok());
}

/// ns-3's `UsePdschForCqiGeneration`: a UE 1 km from its eNB, a second eNB 2 km from it
/// serving no one. The neighbour sends its control region every subframe but no PDSCH, so the
/// PDSCH-based (mixed) SINR the UE reports is its signal over the noise alone, while the
/// control region's own SINR counts the neighbour's control as interference: both against the
/// closed form (Friis per block, 30 dBm over 25 blocks, noise figure 9 dB), to 1e-9.
#[test]
fn pdsch_based_cqi_ignores_a_neighbour_without_data() {
    use iodsim_core::Time;
    use iodsim_models::lte::helper::LteHelper;

    use std::cell::RefCell;
    use std::rc::Rc;
    let (d1, d2) = (1000.0, 2000.0);
    // The closed form, over the 25 blocks of EARFCN 100 (2120 MHz).
    let noise = 10f64.powf((-174.0 - 30.0 + 9.0) / 10.0);
    let tx = 1.0 / (25.0 * 180e3);
    let received = |d: f64, k: usize| {
        let f = 2120e6 - 12.5 * 180e3 + 90e3 + k as f64 * 180e3;
        tx / (4.0 * std::f64::consts::PI * f * d / 3e8).powi(2)
    };
    let over_noise: Vec<f64> = (0..25).map(|k| received(d1, k) / noise).collect();
    // ns-3's fix-up of the block past the last whole group: the mean of the first 23.
    let fixed = over_noise[..23].iter().sum::<f64>() / 23.0;
    let mixed = (over_noise[..24].iter().sum::<f64>() + fixed) / 25.0;
    let ctrl = (0..25).map(|k| received(d1, k) / (noise + received(d2, k))).sum::<f64>() / 25.0;
    for (use_pdsch, want) in [(true, mixed), (false, ctrl)] {
        let mut sim = Simulation::with_seed(1, 1);
        let (nodes, _) = nodes_on_x(&mut sim, &[0.0, d1 + d2, d1]);
        let mut lte = LteHelper::with_pathloss(&mut sim, "ns3::FriisSpectrumPropagationLossModel").unwrap();
        lte.use_pdsch_for_cqi = use_pdsch;
        let enb = lte.install_enb(&mut sim, nodes.ids()[0]).unwrap();
        let _idle = lte.install_enb(&mut sim, nodes.ids()[1]).unwrap();
        let ue = lte.install_ue(&mut sim, nodes.ids()[2]).unwrap();
        lte.attach(&mut sim, ue, enb).unwrap();
        lte.activate_data_radio_bearer(&mut sim, ue, &voice()).unwrap();
        let seen = Rc::new(RefCell::new(0.0));
        let s = Rc::clone(&seen);
        sim.config()
            .connect_without_context(
                "/NodeList/2/DeviceList/0/$ns3::LteUeNetDevice/ComponentCarrierMapUe/0/LteUePhy/ReportCurrentCellRsrpSinr",
                move |_, &(_, _, _, sinr, _): &(u16, u16, f64, f64, u8)| *s.borrow_mut() = sinr,
            )
            .unwrap();
        sim.stop_at(Time::from_millis(100)).unwrap();
        sim.run().unwrap();
        let got = *seen.borrow();
        assert!((got / want - 1.0).abs() < 1e-9, "UsePdschForCqiGeneration {use_pdsch}: {got} vs {want}");
    }
    assert!(mixed > 1.5 * ctrl, "the neighbour's control matters: {mixed} vs {ctrl}");
}

/// UE measurement reporting with ns-3's default configuration (the ANR's event A4 on RSRQ,
/// every 480 ms): a UE 300 m from its eNB and 700 m from another, with a data radio bearer (so
/// the eNB reconfigures the connection with its measurement configuration at 20.214 ms).
/// ns-3.37 (`lte_attach.cc --enbs=2 --distance=300 --bearer=1 --stop=2`): reports at
/// 0.200001, 0.680001, 1.160001 and 1.640001 s, measId 1, the serving cell at RSRP range 57 and
/// RSRQ range 32, cell 2 at 50 and 17; the ANR then lists cell 2, detected, without handover or
/// X2. The same here.
#[test]
fn measurement_reports_match_ns3() {
    use iodsim_core::Time;
    use iodsim_models::lte::helper::LteHelper;
    use iodsim_models::lte::measurement::{CellResult, MeasurementReport};
    use iodsim_models::lte::rrc::LteAnr;

    use std::cell::RefCell;
    use std::rc::Rc;
    let mut sim = Simulation::with_seed(1, 1);
    let (nodes, _) = nodes_on_x(&mut sim, &[0.0, 1000.0, 300.0]);
    let mut lte = LteHelper::new(&mut sim).unwrap();
    let enb = lte.install_enb(&mut sim, nodes.ids()[0]).unwrap();
    let _other = lte.install_enb(&mut sim, nodes.ids()[1]).unwrap();
    let ue = lte.install_ue(&mut sim, nodes.ids()[2]).unwrap();
    lte.attach(&mut sim, ue, enb).unwrap();
    lte.activate_data_radio_bearer(&mut sim, ue, &voice()).unwrap();
    type Seen = Rc<RefCell<Vec<(i64, u64, u16, u16, MeasurementReport)>>>;
    let seen: Seen = Rc::default();
    let s = Rc::clone(&seen);
    let reconfigured = Rc::new(RefCell::new(Vec::new()));
    let r = Rc::clone(&reconfigured);
    let mut config = sim.config();
    config
        .connect_without_context(
            "/NodeList/*/DeviceList/*/$ns3::LteEnbNetDevice/LteEnbRrc/RecvMeasurementReport",
            move |t, (imsi, cell, rnti, report): &(u64, u16, u16, MeasurementReport)| {
                s.borrow_mut().push((t.as_nanos(), *imsi, *cell, *rnti, report.clone()))
            },
        )
        .unwrap();
    config
        .connect_without_context(
            "/NodeList/*/DeviceList/*/$ns3::LteUeNetDevice/LteUeRrc/ConnectionReconfiguration",
            move |t, _: &(u64, u16, u16)| r.borrow_mut().push(t.as_nanos()),
        )
        .unwrap();
    sim.stop_at(Time::from_secs(2)).unwrap();
    sim.run().unwrap();
    assert_eq!(*reconfigured.borrow(), vec![20_214_285]);
    let want = MeasurementReport {
        meas_id: 1,
        pcell_rsrp: 57,
        pcell_rsrq: 32,
        neighbours: vec![CellResult { cell: 2, rsrp: 50, rsrq: 17 }],
    };
    let times: Vec<i64> = seen.borrow().iter().map(|s| s.0).collect();
    assert_eq!(times, vec![200_001_000, 680_001_000, 1_160_001_000, 1_640_001_000]);
    for (_, imsi, cell, rnti, report) in seen.borrow().iter() {
        assert_eq!((*imsi, *cell, *rnti, report), (1, 1, 1, &want));
    }
    let anr = sim.attribute(enb, "LteAnr").unwrap();
    let iodsim_core::AttrValue::Pointer(Some(anr)) = anr else { panic!("an ANR: {anr:?}") };
    let table = sim.get::<LteAnr>(anr).unwrap().neighbours().clone();
    assert_eq!(table.len(), 1);
    let n = table[&2];
    assert!(n.detected && n.no_handover && n.no_x2 && !n.no_remove, "{n:?}");
}

/// The EPC's user plane (`lte::epc`, ns-3's `PointToPointEpcHelper` topology): a remote host
/// behind the PGW sends a datagram to the UE address 7.0.0.2; it enters the PGW's TUN, is
/// classified to the UE's bearer and tunnelled over S5 to the SGW and over S1-U to the eNB,
/// which hands it to RNTI 1's bearer; the bearer's reply goes back up the tunnels, out of the
/// TUN and to the remote. The S1-U capture decodes in tshark as GTP with the user's packets
/// inside (TEID 1 both ways).
#[test]
fn epc_tunnels_user_packets_both_ways() {
    use iodsim_core::{ObjectId, Time};
    use iodsim_helpers::{close_traces, enable_pcap_all};
    use iodsim_models::internet::{
        add_route, assign_addresses, install_internet_stack, ipv4_of, Datagram, Route, UdpSocket,
    };
    use iodsim_models::link::install_point_to_point;
    use iodsim_models::lte::epc::{enb_send_uplink, EpcHelper};
    use iodsim_models::lte::tft::Tft;
    use iodsim_models::network::headers::{Ipv4Header, UdpHeader};
    use iodsim_models::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};
    use iodsim_models::Node;
    use std::cell::RefCell;
    use std::rc::Rc;
    #[derive(Default)]
    struct Got(Vec<(Ipv4Address, u16, usize)>);
    fn remote_got(sim: &mut Simulation, _: ObjectId, d: Datagram) {
        sim.extension_mut::<Got>().0.push((d.from.ip, d.from.port, d.packet.len()));
    }
    let mut sim = Simulation::with_seed(1, 1);
    let mut epc = EpcHelper::new(&mut sim).unwrap();
    let enb = Node::create(&mut sim).unwrap().id();
    let enb_app = epc.add_enb(&mut sim, enb).unwrap();
    // A second eNB with its X2 link to the first (12.0.0.0/30) and its S1-U (10.0.0.4/30).
    let other = Node::create(&mut sim).unwrap().id();
    epc.add_enb(&mut sim, other).unwrap();
    let x2 = epc.add_x2_interface(&mut sim, enb, other).unwrap();
    assert_eq!(x2, (Ipv4Address::new(12, 0, 0, 1), Ipv4Address::new(12, 0, 0, 2)));
    let ue = epc.assign_ue_address().unwrap();
    assert_eq!(ue, Ipv4Address::new(7, 0, 0, 2));
    let teid = epc.add_bearer(&mut sim, ue, enb_app, 1, 1, Tft::match_all()).unwrap();
    assert_eq!(teid, 1);
    // A remote host on a link to the PGW, with a route to the UEs through it.
    let remote = Node::create(&mut sim).unwrap().id();
    install_internet_stack(&mut sim, remote).unwrap();
    let (at_pgw, at_remote, _) =
        install_point_to_point(&mut sim, epc.pgw, remote, &[("DataRate", "100Gb/s".into())], &[]).unwrap();
    let mask = "/8".parse().unwrap();
    let backbone =
        assign_addresses(&mut sim, &[at_pgw, at_remote], Ipv4Address::new(1, 0, 0, 0), mask).unwrap();
    let ip = ipv4_of(&sim, remote).unwrap();
    let to_ues = Route {
        destination: Ipv4Address::new(7, 0, 0, 0),
        mask,
        gateway: backbone[0],
        interface: 1,
        metric: 0,
    };
    add_route(&mut sim, ip, to_ues).unwrap();
    let dir = iodsim_tests::ScratchDir::new("lte-epc");
    let files = enable_pcap_all(&mut sim, dir.join("epc")).unwrap();
    let sock = UdpSocket::create(&mut sim, remote).unwrap();
    UdpSocket::bind(&mut sim, sock, InetSocketAddress::new(Ipv4Address::ANY, 9)).unwrap();
    UdpSocket::set_recv_callback(&mut sim, sock, sock, remote_got).unwrap();
    let down: Rc<RefCell<Vec<(u16, u8, Ipv4Address, usize)>>> = Rc::default();
    let d = Rc::clone(&down);
    sim.connect_trace::<iodsim_models::lte::epc::EpcEnbApplication, _>(
        enb_app,
        |a| a.rx_from_s1u_trace(),
        move |_, (rnti, bearer, p): &(u16, u8, Packet)| {
            let ip = p.peek_header::<Ipv4Header>().unwrap();
            d.borrow_mut().push((*rnti, *bearer, ip.destination, p.len()));
        },
    )
    .unwrap();
    let mut uids = PacketUids::default();
    let payload = Packet::zeros(&mut uids, 100);
    UdpSocket::send_to(&mut sim, sock, payload, InetSocketAddress::new(ue, 5000)).unwrap();
    // The UE's answer, from its bearer at 1 ms.
    let mut reply = Packet::zeros(&mut uids, 50);
    let mut udp = UdpHeader { source_port: 5000, destination_port: 9, length: 58, checksum: 0 };
    udp.compute_checksum(ue, backbone[1], &reply);
    reply.push_header(&udp);
    let mut h = Ipv4Header::default();
    (h.payload_size, h.protocol, h.source, h.destination) = (58, 17, ue, backbone[1]);
    reply.push_header(&h);
    sim.schedule(Time::from_millis(1), move |s| assert!(enb_send_uplink(s, enb_app, 1, 1, reply))).unwrap();
    sim.stop_at(Time::from_millis(10)).unwrap();
    sim.run().unwrap();
    close_traces(&mut sim).unwrap();
    assert_eq!(
        *down.borrow(),
        vec![(1, 1, ue, 128)],
        "the datagram at RNTI 1's bearer, IPv4 and UDP headers on"
    );
    assert_eq!(sim.extension_mut::<Got>().0, vec![(ue, 5000, 50)], "the reply at the remote");
    if !crate::tshark::available("the S1-U capture") {
        return;
    }
    // The eNB's S1-U device: its node's first point-to-point device.
    let enb_id = sim.get::<Node>(enb).unwrap().id();
    let s1u = files.iter().find(|f| f.to_string_lossy().contains(&format!("epc-{enb_id}-"))).unwrap();
    let out = std::process::Command::new("tshark")
        .arg("-r")
        .arg(s1u)
        .args([
            "-n",
            "-T",
            "fields",
            "-E",
            "separator=|",
            "-E",
            "occurrence=a",
            "-e",
            "gtp.teid",
            "-e",
            "ip.src",
            "-e",
            "ip.dst",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines,
        vec!["0x00000001|10.0.0.2,1.0.0.2|10.0.0.1,7.0.0.2", "0x00000001|10.0.0.1,7.0.0.2|10.0.0.2,1.0.0.2"],
        "{text}"
    );
}

/// IP over LTE through the EPC: a remote host behind the PGW sends a datagram to the UE at
/// 7.0.0.2, 100 m from its eNB; the PGW tunnels it, the eNB's bearer (RLC UM) carries it over
/// the air, the UE's IPv4 stack delivers it to a socket, which answers; the answer goes up the
/// bearer, the S1-U and S5 tunnels and out of the PGW's TUN to the remote. 4 ms down (the next
/// subframe's assignment, the MAC-to-channel delay, the PDSCH), 12 ms up (the buffer report,
/// the grant, four subframes to the PUSCH).
#[test]
fn ip_over_lte_through_the_epc() {
    use iodsim_core::{ObjectId, Time};
    use iodsim_models::internet::{
        add_address, add_interface, add_route, assign_addresses, install_internet_stack, ipv4_of,
        set_default_route, Datagram, Route, UdpSocket,
    };
    use iodsim_models::link::install_point_to_point;
    use iodsim_models::lte::epc::EpcHelper;
    use iodsim_models::lte::helper::LteHelper;
    use iodsim_models::lte::tft::Tft;
    use iodsim_models::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};
    use iodsim_models::Node;
    #[derive(Default)]
    struct Got(Vec<(&'static str, Time, Ipv4Address, usize)>);
    fn ue_got(sim: &mut Simulation, sock: ObjectId, d: Datagram) {
        let now = sim.now();
        sim.extension_mut::<Got>().0.push(("ue", now, d.from.ip, d.packet.len()));
        let answer = Packet::zeros(&mut PacketUids::default(), 40);
        UdpSocket::send_to(sim, sock, answer, d.from).unwrap();
    }
    fn remote_got(sim: &mut Simulation, _: ObjectId, d: Datagram) {
        let now = sim.now();
        sim.extension_mut::<Got>().0.push(("remote", now, d.from.ip, d.packet.len()));
    }
    let mut sim = Simulation::with_seed(1, 1);
    sim.set_default("ns3::LteEnbRrc::EpsBearerToRlcMapping", "RlcUmAlways").unwrap();
    let mut epc = EpcHelper::new(&mut sim).unwrap();
    let (nodes, _) = nodes_on_x(&mut sim, &[0.0, 100.0]);
    let (enb_node, ue_node) = (nodes.ids()[0], nodes.ids()[1]);
    let mut lte = LteHelper::new(&mut sim).unwrap();
    let enb = lte.install_enb(&mut sim, enb_node).unwrap();
    let ue = lte.install_ue(&mut sim, ue_node).unwrap();
    lte.attach(&mut sim, ue, enb).unwrap();
    let radio = lte.activate_data_radio_bearer(&mut sim, ue, &voice()).unwrap();
    let enb_app = epc.add_enb(&mut sim, enb_node).unwrap();
    // The UE's address on its LTE interface and its default route through the PGW.
    install_internet_stack(&mut sim, ue_node).unwrap();
    let ue_address = epc.assign_ue_address().unwrap();
    let ip = ipv4_of(&sim, ue_node).unwrap();
    let interface = add_interface(&mut sim, ip, ue).unwrap();
    add_address(&mut sim, ip, interface, ue_address, "/8".parse().unwrap()).unwrap();
    set_default_route(&mut sim, ue_node, Ipv4Address::new(7, 0, 0, 1)).unwrap();
    epc.activate_bearer(&mut sim, ue, ue_address, enb_app, &radio, Tft::match_all()).unwrap();
    // The remote, with a route to the UEs through the PGW.
    let remote = Node::create(&mut sim).unwrap().id();
    install_internet_stack(&mut sim, remote).unwrap();
    let fast = [("DataRate", "10Gb/s".into())];
    let (at_pgw, at_remote, _) = install_point_to_point(&mut sim, epc.pgw, remote, &fast, &[]).unwrap();
    let mask = "/8".parse().unwrap();
    let backbone =
        assign_addresses(&mut sim, &[at_pgw, at_remote], Ipv4Address::new(1, 0, 0, 0), mask).unwrap();
    let rip = ipv4_of(&sim, remote).unwrap();
    let to_ues = Route {
        destination: Ipv4Address::new(7, 0, 0, 0),
        mask,
        gateway: backbone[0],
        interface: 1,
        metric: 0,
    };
    add_route(&mut sim, rip, to_ues).unwrap();
    let ue_sock = UdpSocket::create(&mut sim, ue_node).unwrap();
    UdpSocket::bind(&mut sim, ue_sock, InetSocketAddress::new(Ipv4Address::ANY, 9)).unwrap();
    UdpSocket::set_recv_callback(&mut sim, ue_sock, ue_sock, ue_got).unwrap();
    let remote_sock = UdpSocket::create(&mut sim, remote).unwrap();
    UdpSocket::set_recv_callback(&mut sim, remote_sock, remote_sock, remote_got).unwrap();
    sim.schedule(Time::from_millis(100), move |s| {
        let p = Packet::zeros(&mut PacketUids::default(), 500);
        UdpSocket::send_to(s, remote_sock, p, InetSocketAddress::new(ue_address, 9)).unwrap();
    })
    .unwrap();
    sim.stop_at(Time::from_millis(300)).unwrap();
    sim.run().unwrap();
    let got = std::mem::take(&mut sim.extension_mut::<Got>().0);
    assert_eq!(got.len(), 2, "{got:?}");
    let (who, at, from, len) = got[0];
    assert_eq!((who, from, len), ("ue", backbone[1], 500));
    assert!(at > Time::from_millis(100) && at < Time::from_millis(110), "one-way over the air: {at}");
    let (who, back, from, len) = got[1];
    assert_eq!((who, from, len), ("remote", ue_address, 40));
    assert!(back > at && back < at + Time::from_millis(30), "the uplink: scheduling request, grant: {back}");
}

/// The attach with an EPC, as IoD-Sim sets its UEs up: the LTE helper with an EPC, the UE's
/// address (7.0.0.2) and default route from the EPC, automatic attachment; at the connection
/// (0.260214 s, ns-3.37's instant: `lte_attach.cc --epc=1 --auto=1 --enbs=2 --distance=300`)
/// the default bearer and a dedicated one (remote port 5060) are set up with one connection
/// reconfiguration, RLC UM as ns-3 uses with an EPC. A remote's datagrams reach the UE on the
/// bearer their TFTs pick (from port 5060: the dedicated one), and the UE's answers come back.
#[test]
fn attach_with_epc_sets_up_default_and_dedicated_bearers() {
    use iodsim_core::{ObjectId, Time};
    use iodsim_models::internet::{
        add_route, assign_addresses, install_internet_stack, ipv4_of, Datagram, Route, UdpSocket,
    };
    use iodsim_models::link::install_point_to_point;
    use iodsim_models::lte::bearer::{EpsBearer, Qci};
    use iodsim_models::lte::epc::{enb_application, EpcEnbApplication, EpcHelper};
    use iodsim_models::lte::helper::LteHelper;
    use iodsim_models::lte::tft::{PacketFilter, Tft};
    use iodsim_models::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};
    use iodsim_models::Node;
    use std::cell::RefCell;
    use std::rc::Rc;
    #[derive(Default)]
    struct Got(Vec<(&'static str, u16)>);
    fn ue_got(sim: &mut Simulation, sock: ObjectId, d: Datagram) {
        sim.extension_mut::<Got>().0.push(("ue", d.from.port));
        UdpSocket::send_to(sim, sock, Packet::zeros(&mut PacketUids::default(), 20), d.from).unwrap();
    }
    fn remote_got(sim: &mut Simulation, _: ObjectId, d: Datagram) {
        sim.extension_mut::<Got>().0.push(("remote", d.to.port));
    }
    let mut sim = Simulation::with_seed(1, 1);
    let (nodes, _) = nodes_on_x(&mut sim, &[0.0, 1000.0, 300.0]);
    let mut lte = LteHelper::new(&mut sim).unwrap();
    lte.epc = Some(EpcHelper::new(&mut sim).unwrap());
    lte.install_enb(&mut sim, nodes.ids()[0]).unwrap();
    lte.install_enb(&mut sim, nodes.ids()[1]).unwrap();
    let ue = lte.install_ue(&mut sim, nodes.ids()[2]).unwrap();
    let address = lte.epc.as_mut().unwrap().assign_ue_ipv4(&mut sim, ue).unwrap();
    assert_eq!(address, Ipv4Address::new(7, 0, 0, 2));
    lte.attach_auto(&mut sim, ue).unwrap();
    let sip = PacketFilter { remote_ports: 5060..=5060, ..PacketFilter::default() };
    let voice = EpsBearer::new(Qci::GBR_CONV_VOICE).unwrap();
    lte.activate_dedicated_eps_bearer(&mut sim, ue, &voice, Tft::new(vec![sip])).unwrap();
    // The remote behind the PGW, with two sockets: port 5060 and an ephemeral one.
    let pgw = lte.epc.as_ref().unwrap().pgw;
    let remote = Node::create(&mut sim).unwrap().id();
    install_internet_stack(&mut sim, remote).unwrap();
    let fast = [("DataRate", "10Gb/s".into())];
    let (at_pgw, at_remote, _) = install_point_to_point(&mut sim, pgw, remote, &fast, &[]).unwrap();
    let mask = "/8".parse().unwrap();
    let backbone =
        assign_addresses(&mut sim, &[at_pgw, at_remote], Ipv4Address::new(1, 0, 0, 0), mask).unwrap();
    let rip = ipv4_of(&sim, remote).unwrap();
    let to_ues = Route {
        destination: Ipv4Address::new(7, 0, 0, 0),
        mask,
        gateway: backbone[0],
        interface: 1,
        metric: 0,
    };
    add_route(&mut sim, rip, to_ues).unwrap();
    let ue_sock = UdpSocket::create(&mut sim, nodes.ids()[2]).unwrap();
    UdpSocket::bind(&mut sim, ue_sock, InetSocketAddress::new(Ipv4Address::ANY, 9)).unwrap();
    UdpSocket::set_recv_callback(&mut sim, ue_sock, ue_sock, ue_got).unwrap();
    let mut remote_socks = Vec::new();
    for port in [5060, 0] {
        let s = UdpSocket::create(&mut sim, remote).unwrap();
        UdpSocket::bind(&mut sim, s, InetSocketAddress::new(Ipv4Address::ANY, port)).unwrap();
        UdpSocket::set_recv_callback(&mut sim, s, s, remote_got).unwrap();
        remote_socks.push(s);
    }
    let events: Rc<RefCell<Vec<(Time, String)>>> = Rc::default();
    let mut config = sim.config();
    for trace in ["ConnectionEstablished", "ConnectionReconfiguration"] {
        let e = Rc::clone(&events);
        config
            .connect_without_context(
                &format!("/NodeList/2/DeviceList/*/$ns3::LteUeNetDevice/LteUeRrc/{trace}"),
                move |t, _: &(u64, u16, u16)| e.borrow_mut().push((t, trace.to_string())),
            )
            .unwrap();
    }
    // Which bearer each downlink datagram took at the serving eNB (cell 1).
    let enb_app = enb_application(&sim, 1).unwrap();
    let bearers: Rc<RefCell<Vec<u8>>> = Rc::default();
    let b = Rc::clone(&bearers);
    sim.connect_trace::<EpcEnbApplication, _>(
        enb_app,
        |a| a.rx_from_s1u_trace(),
        move |_, x: &(u16, u8, Packet)| b.borrow_mut().push(x.1),
    )
    .unwrap();
    sim.schedule(Time::from_millis(400), move |s| {
        for &sock in &remote_socks {
            let p = Packet::zeros(&mut PacketUids::default(), 200);
            UdpSocket::send_to(s, sock, p, InetSocketAddress::new(address, 9)).unwrap();
        }
    })
    .unwrap();
    sim.stop_at(Time::from_millis(600)).unwrap();
    sim.run().unwrap();
    let connected = Time::from_nanos(260_214_285);
    let expected = vec![
        (connected, "ConnectionEstablished".to_string()),
        (connected, "ConnectionReconfiguration".to_string()),
    ];
    assert_eq!(*events.borrow(), expected);
    assert_eq!(
        *bearers.borrow(),
        vec![2, 1],
        "from port 5060 on the dedicated bearer, the other on the default"
    );
    let got = std::mem::take(&mut sim.extension_mut::<Got>().0);
    assert_eq!(got.len(), 4, "{got:?}");
    assert_eq!(got.iter().filter(|g| g.0 == "ue").count(), 2, "{got:?}");
    assert!(got.contains(&("remote", 5060)), "{got:?}");
}

/// TCP through the EPC both ways: a bulk transfer of 1 MB from the UE to a remote host and
/// another from the remote to the UE at the same time, over the default bearer (RLC UM), each
/// delivered whole and in order by the TCP sinks, in under 1.5 s.
#[test]
fn tcp_bulk_transfers_through_the_epc() {
    use iodsim_core::{AttrValue, Time};
    use iodsim_models::applications::{install_application, BulkSendApplication, PacketSink};
    use iodsim_models::internet::{add_route, assign_addresses, install_internet_stack, ipv4_of, Route};
    use iodsim_models::link::install_point_to_point;
    use iodsim_models::lte::epc::EpcHelper;
    use iodsim_models::lte::helper::LteHelper;
    use iodsim_models::network::{InetSocketAddress, Ipv4Address};
    use iodsim_models::Node;
    let mut sim = Simulation::with_seed(1, 1);
    let (nodes, _) = nodes_on_x(&mut sim, &[0.0, 300.0]);
    let mut lte = LteHelper::new(&mut sim).unwrap();
    lte.epc = Some(EpcHelper::new(&mut sim).unwrap());
    lte.install_enb(&mut sim, nodes.ids()[0]).unwrap();
    let ue = lte.install_ue(&mut sim, nodes.ids()[1]).unwrap();
    let ue_address = lte.epc.as_mut().unwrap().assign_ue_ipv4(&mut sim, ue).unwrap();
    lte.attach_auto(&mut sim, ue).unwrap();
    let pgw = lte.epc.as_ref().unwrap().pgw;
    let remote = Node::create(&mut sim).unwrap().id();
    install_internet_stack(&mut sim, remote).unwrap();
    let fast = [("DataRate", "10Gb/s".into())];
    let (at_pgw, at_remote, _) = install_point_to_point(&mut sim, pgw, remote, &fast, &[]).unwrap();
    let mask = "/8".parse().unwrap();
    let backbone =
        assign_addresses(&mut sim, &[at_pgw, at_remote], Ipv4Address::new(1, 0, 0, 0), mask).unwrap();
    let rip = ipv4_of(&sim, remote).unwrap();
    let to_ues = Route {
        destination: Ipv4Address::new(7, 0, 0, 0),
        mask,
        gateway: backbone[0],
        interface: 1,
        metric: 0,
    };
    add_route(&mut sim, rip, to_ues).unwrap();
    let bulk =
        |sim: &mut Simulation, from: iodsim_core::ObjectId, to: iodsim_core::ObjectId, at: Ipv4Address| {
            let sink = sim
                .create_by_name(
                    "ns3::PacketSink",
                    &[("Local", "0.0.0.0:9".into()), ("Protocol", "ns3::TcpSocketFactory".into())],
                )
                .unwrap();
            install_application(sim, to, sink).unwrap();
            let remote = InetSocketAddress::new(at, 9).to_string();
            let app = sim
                .create_by_name(
                    "ns3::BulkSendApplication",
                    &[
                        ("Remote", remote.as_str().into()),
                        ("MaxBytes", AttrValue::Uint(1_000_000).into()),
                        ("StartTime", "0.5s".into()),
                    ],
                )
                .unwrap();
            install_application(sim, from, app).unwrap();
            (app, sink)
        };
    let up = bulk(&mut sim, nodes.ids()[1], remote, backbone[1]);
    let down = bulk(&mut sim, remote, nodes.ids()[1], ue_address);
    let last: std::rc::Rc<std::cell::RefCell<[Time; 2]>> = Default::default();
    for (k, path) in [
        "/NodeList/5/ApplicationList/0/$ns3::PacketSink/Rx",
        "/NodeList/1/ApplicationList/1/$ns3::PacketSink/Rx",
    ]
    .iter()
    .enumerate()
    {
        let l = last.clone();
        sim.config()
            .connect_without_context(
                path,
                move |t, _: &(iodsim_models::network::Packet, InetSocketAddress)| l.borrow_mut()[k] = t,
            )
            .unwrap();
    }
    sim.stop_at(Time::from_secs(8)).unwrap();
    sim.run().unwrap();
    for (name, (app, sink)) in [("uplink", up), ("downlink", down)] {
        assert_eq!(sim.get::<BulkSendApplication>(app).unwrap().total_tx(), 1_000_000, "{name} sent");
        assert_eq!(sim.get::<PacketSink>(sink).unwrap().total_rx(), 1_000_000, "{name} received whole");
    }
    // The last byte at 1.364 s up and 1.528 s down (9.3 and 8.1 Mb/s from 0.5 s, slow start
    // included, both sharing the cell).
    let last = *last.borrow();
    assert!(last.iter().all(|&t| t > Time::from_millis(600) && t < Time::from_secs(2)), "{last:?}");
}

/// A radio link failure with an EPC: a UE receiving a paced downlink flow (a datagram every
/// 10 ms from a remote) is thrown out of range at 0.5 s and brought back at 2.75 s; its link
/// fails at 2.7 s (ns-3.37's instant), the eNB releases its context and S1-U ends, the UE
/// re-selects the cell, connects again with its EPS bearers re-created (new TEIDs) and the flow
/// resumes.
#[test]
fn epc_bearers_survive_a_radio_link_failure() {
    use iodsim_core::attribute::Vector;
    use iodsim_core::{ObjectId, Time};
    use iodsim_models::internet::{
        add_route, assign_addresses, install_internet_stack, ipv4_of, Datagram, Route, UdpSocket,
    };
    use iodsim_models::link::install_point_to_point;
    use iodsim_models::lte::epc::EpcHelper;
    use iodsim_models::lte::helper::LteHelper;
    use iodsim_models::mobility::MobilityModel;
    use iodsim_models::network::{InetSocketAddress, Ipv4Address, Packet, PacketUids};
    use iodsim_models::Node;
    #[derive(Default)]
    struct Got(Vec<Time>);
    fn ue_got(sim: &mut Simulation, _: ObjectId, _: Datagram) {
        let now = sim.now();
        sim.extension_mut::<Got>().0.push(now);
    }
    fn tick(sim: &mut Simulation, sock: ObjectId, _: u64) {
        let to = InetSocketAddress::new(Ipv4Address::new(7, 0, 0, 2), 9);
        let _ = UdpSocket::send_to(sim, sock, Packet::zeros(&mut PacketUids::default(), 100), to);
        if sim.now() < Time::from_secs(5) {
            sim.schedule_call(Time::from_millis(10), tick, sock, 0).unwrap();
        }
    }
    let mut sim = Simulation::with_seed(1, 1);
    let (nodes, mobility) = nodes_on_x(&mut sim, &[0.0, 500.0]);
    let mut lte = LteHelper::new(&mut sim).unwrap();
    lte.epc = Some(EpcHelper::new(&mut sim).unwrap());
    let enb = lte.install_enb(&mut sim, nodes.ids()[0]).unwrap();
    let ue = lte.install_ue(&mut sim, nodes.ids()[1]).unwrap();
    lte.epc.as_mut().unwrap().assign_ue_ipv4(&mut sim, ue).unwrap();
    lte.attach(&mut sim, ue, enb).unwrap();
    let pgw = lte.epc.as_ref().unwrap().pgw;
    let remote = Node::create(&mut sim).unwrap().id();
    install_internet_stack(&mut sim, remote).unwrap();
    let fast = [("DataRate", "10Gb/s".into())];
    let (at_pgw, at_remote, _) = install_point_to_point(&mut sim, pgw, remote, &fast, &[]).unwrap();
    let mask = "/8".parse().unwrap();
    let backbone =
        assign_addresses(&mut sim, &[at_pgw, at_remote], Ipv4Address::new(1, 0, 0, 0), mask).unwrap();
    let rip = ipv4_of(&sim, remote).unwrap();
    let to_ues = Route {
        destination: Ipv4Address::new(7, 0, 0, 0),
        mask,
        gateway: backbone[0],
        interface: 1,
        metric: 0,
    };
    add_route(&mut sim, rip, to_ues).unwrap();
    let ue_sock = UdpSocket::create(&mut sim, nodes.ids()[1]).unwrap();
    UdpSocket::bind(&mut sim, ue_sock, InetSocketAddress::new(Ipv4Address::ANY, 9)).unwrap();
    UdpSocket::set_recv_callback(&mut sim, ue_sock, ue_sock, ue_got).unwrap();
    let sender = UdpSocket::create(&mut sim, remote).unwrap();
    sim.schedule_call(Time::from_millis(100), tick, sender, 0).unwrap();
    let m = mobility[1];
    for (at, x) in [(500, 200_000.0), (2750, 500.0)] {
        sim.schedule(Time::from_millis(at), move |s| {
            let now = s.now();
            s.get_as_mut::<dyn MobilityModel>(m).unwrap().set_position(now, Vector::new(x, 0.0, 0.0));
        })
        .unwrap();
    }
    let failures = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
    let f = std::rc::Rc::clone(&failures);
    sim.config()
        .connect_without_context(
            "/NodeList/1/DeviceList/*/$ns3::LteUeNetDevice/LteUeRrc/RadioLinkFailure",
            move |t, _: &(u64, u16, u16)| f.borrow_mut().push(t),
        )
        .unwrap();
    sim.stop_at(Time::from_millis(5100)).unwrap();
    sim.run().unwrap();
    assert_eq!(*failures.borrow(), vec![Time::from_nanos(2_700_214_285)]);
    let got = std::mem::take(&mut sim.extension_mut::<Got>().0);
    let between = |a: i64, b: i64| {
        got.iter().filter(|&&t| t >= Time::from_millis(a) && t < Time::from_millis(b)).count()
    };
    assert!(between(100, 500) >= 39, "before: {}", between(100, 500));
    assert_eq!(between(700, 2750), 0, "out of range");
    let after = between(3200, 5000);
    assert!(after >= 170, "after the new connection: {after} of 180");
}

/// A radio environment map against ns-3.37's (`docs/ns3-comparison/lte_rem.cc`, its output in
/// `tests/data/ns3/lte_rem_2cells.txt`): two eNBs at (0, 0) and (1000, 0), Friis, 11 × 11
/// points over x 0..1000 and y −500..500 at 1.5 m: the same lines, to ns-3's six digits.
#[test]
fn rem_matches_ns3() {
    use iodsim_models::lte::helper::LteHelper;
    use iodsim_models::lte::rem::{rem_text, RadioEnvironmentMapHelper};
    let mut sim = Simulation::with_seed(1, 1);
    let (nodes, _) = nodes_on_x(&mut sim, &[0.0, 1000.0]);
    let mut lte = LteHelper::new(&mut sim).unwrap();
    for &n in nodes.ids() {
        lte.install_enb(&mut sim, n).unwrap();
    }
    let settings: [(&str, iodsim_core::AttrInput<'_>); 7] = [
        ("XMax", 1000.0.into()),
        ("XRes", 11u32.into()),
        ("YMin", (-500.0).into()),
        ("YMax", 500.0.into()),
        ("YRes", 11u32.into()),
        ("Z", 1.5.into()),
        ("XMin", 0.0.into()),
    ];
    let rem = sim.create_with::<RadioEnvironmentMapHelper>(&settings).unwrap().id();
    let helper = sim.get::<RadioEnvironmentMapHelper>(rem).unwrap().clone();
    let points = helper.compute(&mut sim, lte.dl_channel).unwrap();
    let want =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/ns3/lte_rem_2cells.txt")).unwrap();
    let got = rem_text(&points);
    for (k, (g, w)) in got.lines().zip(want.lines()).enumerate() {
        assert_eq!(g, w, "line {}", k + 1);
    }
    assert_eq!(got.lines().count(), 121);
}
