//! The Wi-Fi medium: received power and delay on a YANS channel, the noise floor, per-chunk
//! SINR with an interferer, success probability, CCA energy detection, arrival order, errors.

use super::*;
use crate::mobility::MobilityModel;
use crate::node::Node;
use crate::propagation::{PropagationError, PropagationLossModel, SPEED_OF_LIGHT};
use iodsim_core::attribute::Vector;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, Object, ObjectId, ObjectType, Simulation, Time};
use std::rc::Rc;

fn us(v: i64) -> Time {
    Time::from_micros(v)
}

// ---- interference ------------------------------------------------------------------------

#[test]
fn noise_floor_of_20_mhz_with_7_db_noise_figure() {
    let n_dbm = w_to_dbm(noise_floor_w(20e6, 7.0));
    // Closed form: 10 log10(k T B) + 30 + NF.
    let closed = 10.0 * (BOLTZMANN * 290.0 * 20e6).log10() + 30.0 + 7.0;
    assert!((n_dbm - closed).abs() < 1e-12, "{n_dbm} vs {closed}");
    // The commonly quoted value, -174 dBm/Hz + 73.01 dB + 7 dB = -93.97 dBm, to 0.01 dB
    // (kT at 290 K is -173.975 dBm/Hz, so the exact value is -93.9649 dBm).
    assert!((n_dbm - -93.97).abs() < 0.01, "{n_dbm}");
    assert!((n_dbm - -93.9649).abs() < 1e-4, "{n_dbm}");
    let ih = InterferenceHelper::new(20e6);
    assert_eq!(ih.noise_floor_w(), noise_floor_w(20e6, DEFAULT_NOISE_FIGURE_DB));
}

#[test]
fn sinr_per_chunk_with_one_interferer_over_part_of_a_frame() {
    let mut ih = InterferenceHelper::new(20e6);
    let (ps, pi) = (dbm_to_w(-70.0), dbm_to_w(-75.0));
    let n = ih.noise_floor_w();
    let frame = ih.add(us(0), us(100), ps).unwrap();
    ih.add(us(40), us(70), pi).unwrap();
    let chunks = ih.sinr_chunks(frame).unwrap();
    let expected = [(0, 40, ps / n), (40, 70, ps / (n + pi)), (70, 100, ps / n)];
    assert_eq!(chunks.len(), 3);
    for (c, (a, b, sinr)) in chunks.iter().zip(expected) {
        assert_eq!((c.start, c.end), (us(a), us(b)));
        assert!((c.sinr / sinr - 1.0).abs() < 1e-12, "{} vs {sinr}", c.sinr);
    }
    // SINR at -70 dBm over -93.965 dBm noise: 23.965 dB; with the interferer 4.96 dB.
    assert!((ratio_to_db(chunks[0].sinr) - 23.9649).abs() < 1e-3);
    assert!((ratio_to_db(chunks[1].sinr) - (-70.0 - w_to_dbm(n + pi))).abs() < 1e-9);
    assert_eq!(ih.sinr_at(frame, us(50)).unwrap(), chunks[1].sinr);
    assert_eq!(ih.snr(frame).unwrap(), ps / n);

    // The interferer sees the frame as interference over its whole length.
    let other = ih.signals()[1].id;
    let c = ih.sinr_chunks(other).unwrap();
    assert_eq!(c.len(), 1);
    assert!((c[0].sinr - pi / (n + ps)).abs() < 1e-15);

    // Success: the product of the chunk probabilities; here exp(-duration_us / sinr).
    let f = |sinr: f64, d: Time| (-(d.as_nanos() as f64 / 1e3) / sinr).exp();
    let p = ih.success_probability(frame, us(0), us(100), f).unwrap();
    let closed = (-(40.0 / (ps / n)) - 30.0 / (ps / (n + pi)) - 30.0 / (ps / n)).exp();
    assert!((p - closed).abs() < 1e-12, "{p} vs {closed}");
    // A window (e.g. only the payload after a 20 us preamble and header).
    let p = ih.success_probability(frame, us(20), us(100), f).unwrap();
    let closed = (-(20.0 / (ps / n)) - 30.0 / (ps / (n + pi)) - 30.0 / (ps / n)).exp();
    assert!((p - closed).abs() < 1e-12);
    assert!(matches!(
        ih.success_probability(frame, us(50), us(120), f),
        Err(InterferenceError::Window { .. })
    ));
}

#[test]
fn signals_touching_end_to_start_do_not_interfere() {
    let mut ih = InterferenceHelper::new(20e6);
    let a = ih.add(us(0), us(10), 1e-9).unwrap();
    ih.add(us(10), us(20), 1e-6).unwrap();
    let c = ih.sinr_chunks(a).unwrap();
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].interference_w, 0.0);
}

#[test]
fn bad_signals_and_unknown_ids_are_errors() {
    let mut ih = InterferenceHelper::new(20e6);
    assert!(matches!(ih.add(us(5), us(4), 1.0), Err(InterferenceError::BadSignal { .. })));
    assert!(matches!(ih.add(us(0), us(4), -1.0), Err(InterferenceError::BadSignal { .. })));
    assert!(matches!(ih.add(us(0), us(4), f64::NAN), Err(InterferenceError::BadSignal { .. })));
    assert_eq!(ih.sinr_chunks(SignalId(7)), Err(InterferenceError::UnknownSignal(SignalId(7))));
}

#[test]
fn old_signals_are_forgotten_once_nothing_overlaps_them() {
    let mut ih = InterferenceHelper::new(20e6);
    let a = ih.add(us(0), us(10), 1e-9).unwrap();
    let b = ih.add(us(5), us(30), 1e-9).unwrap();
    // At 20 us, b is on and overlaps a: a is kept.
    let c = ih.add(us(20), us(40), 1e-9).unwrap();
    assert!(ih.signal(a).is_ok());
    assert_eq!(ih.sinr_chunks(b).unwrap().len(), 3);
    // At 50 us nothing is on: a, b and c go.
    ih.add(us(50), us(60), 1e-9).unwrap();
    assert!(ih.signal(a).is_err() && ih.signal(b).is_err() && ih.signal(c).is_err());
    assert_eq!(ih.signals().len(), 1);
}

#[test]
fn cca_energy_detection_busy_duration() {
    let mut ih = InterferenceHelper::new(20e6);
    // -65 dBm from 0 to 100 us, -65 dBm from 60 to 150 us: together -61.99 dBm from 60 to 100.
    ih.add(us(0), us(100), dbm_to_w(-65.0)).unwrap();
    ih.add(us(60), us(150), dbm_to_w(-65.0)).unwrap();
    let ed = -62.0; // CcaEdThreshold
    assert!(!ih.is_busy(us(10), ed));
    assert_eq!(ih.busy_until(us(10), ed), None);
    assert_eq!(ih.busy_duration(us(10), ed), Time::ZERO);
    assert!(ih.is_busy(us(60), ed));
    assert_eq!(ih.busy_until(us(70), ed), Some(us(100)));
    assert_eq!(ih.busy_duration(us(70), ed), us(30));
    // A lower threshold (-82 dBm): busy while any signal is on.
    assert_eq!(ih.busy_until(us(10), -82.0), Some(us(150)));
    assert_eq!(ih.busy_duration(us(0), -82.0), us(150));
    assert!(!ih.is_busy(us(150), -82.0));
    // Noise is not energy: an empty medium is idle for any threshold above 0 W.
    assert!(!InterferenceHelper::new(20e6).is_busy(us(0), -200.0));
}

// ---- channel -----------------------------------------------------------------------------

/// Stands for a PHY: records what arrives.
#[derive(Debug, Default)]
struct RxRecorder {
    got: Vec<(Time, u32, ObjectId, f64, Time, u64)>,
}
impl Object for RxRecorder {}
impl ObjectType for RxRecorder {
    const NAME: &'static str = "test::WifiRxRecorder";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Records Wi-Fi arrivals.")
    }
}
register_type!(RxRecorder);

fn record(sim: &mut Simulation, me: ObjectId, rx: RxArrival) {
    let (now, context) = (sim.now(), sim.context());
    let tag = *rx.payload.downcast_ref::<u64>().expect("the tests send u64 payloads");
    sim.get_mut::<RxRecorder>(me).unwrap().got.push((
        now,
        context,
        rx.sender,
        rx.rx_power_dbm,
        rx.duration,
        tag,
    ));
}

fn at(sim: &mut Simulation, x: f64) -> ObjectId {
    let id = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
    let now = sim.now();
    sim.get_as_mut::<dyn MobilityModel>(id).unwrap().set_position(now, Vector::new(x, 0.0, 0.0));
    id
}

struct World {
    sim: Simulation,
    channel: ObjectId,
    friis: ObjectId,
    phys: Vec<ObjectId>,
    nodes: Vec<ObjectId>,
}

/// A channel with Friis at 2.4 GHz and constant-speed delay; one PHY per x position.
fn world(xs: &[f64]) -> World {
    let mut sim = Simulation::new();
    let friis = sim.create_by_name("ns3::FriisPropagationLossModel", &[("Frequency", 2.4e9.into())]).unwrap();
    let delay = sim.create_by_name("ns3::ConstantSpeedPropagationDelayModel", &[]).unwrap();
    let channel = YansWifiChannel::create(&mut sim, &[]).unwrap();
    sim.set_attribute(channel, "PropagationLossModel", iodsim_core::AttrValue::Pointer(Some(friis))).unwrap();
    sim.set_attribute(channel, "PropagationDelayModel", iodsim_core::AttrValue::Pointer(Some(delay)))
        .unwrap();
    let (mut phys, mut nodes) = (Vec::new(), Vec::new());
    for &x in xs {
        let node = Node::create(&mut sim).unwrap().id();
        let mobility = at(&mut sim, x);
        let phy = sim.create::<RxRecorder>().unwrap().id();
        let endpoint = WifiEndpoint {
            phy,
            mobility,
            node: Some(node),
            device: None,
            rx: RxParams::default(),
            deliver: record,
        };
        attach(&mut sim, channel, endpoint).unwrap();
        phys.push(phy);
        nodes.push(node);
    }
    World { sim, channel, friis, phys, nodes }
}

fn signal(tx_power_dbm: f64, tag: u64) -> TxSignal {
    TxSignal { tx_power_dbm, tx_gain_db: 0.0, duration: us(100), width_hz: 20e6, payload: Rc::new(tag) }
}

fn friis_loss_db(f_hz: f64, d: f64) -> f64 {
    20.0 * (4.0 * std::f64::consts::PI * d * f_hz / SPEED_OF_LIGHT).log10()
}

fn got(w: &World, i: usize) -> Vec<(Time, u32, ObjectId, f64, Time, u64)> {
    w.sim.get::<RxRecorder>(w.phys[i]).unwrap().got.clone()
}

#[test]
fn friis_link_power_and_delay() {
    let mut w = world(&[0.0, 100.0, 50.0]);
    let (channel, sender) = (w.channel, w.phys[0]);
    let n = transmit(&mut w.sim, channel, sender, signal(16.0206, 1)).unwrap();
    assert_eq!(n, 2);
    w.sim.run().unwrap();
    for (i, d) in [(1, 100.0), (2, 50.0)] {
        let g = got(&w, i);
        assert_eq!(g.len(), 1);
        let (t, context, from, rx_dbm, duration, tag) = g[0];
        let expected = 16.0206 - friis_loss_db(2.4e9, d);
        assert!((rx_dbm - expected).abs() < 1e-9, "{rx_dbm} vs {expected}");
        assert_eq!(t, Time::from_secs_f64(d / SPEED_OF_LIGHT)); // 334 ns and 167 ns
        assert_eq!(context, w.nodes[i].index());
        assert_eq!((from, duration, tag), (sender, us(100), 1));
    }
    // The spec's figure: 80.05 dB at 100 m.
    assert!((got(&w, 1)[0].3 - (16.0206 - 80.05)).abs() < 0.005);
    assert_eq!(got(&w, 1)[0].0, Time::from_nanos(334));
    // The sender hears nothing of its own transmission.
    assert!(got(&w, 0).is_empty());
}

#[test]
fn gains_sensitivity_and_channel_number() {
    let mut w = world(&[0.0, 100.0, 1000.0, 10.0]);
    let (channel, p) = (w.channel, w.phys.clone());
    let rx = RxParams { rx_gain_db: 3.0, ..RxParams::default() };
    w.sim.get_mut::<YansWifiChannel>(channel).unwrap().set_rx_params(channel, p[1], rx).unwrap();
    // Another channel number: never reached.
    let other = RxParams { channel_number: 6, ..RxParams::default() };
    w.sim.get_mut::<YansWifiChannel>(channel).unwrap().set_rx_params(channel, p[3], other).unwrap();
    // 0 dBm + 2 dB TxGain: 1000 m is at -2 - 100.05 + 0 = -98.05 dBm (above -101), 100 m at
    // -78.05 + 3 dB RxGain.
    let tx = TxSignal { tx_gain_db: 2.0, ..signal(0.0, 2) };
    assert_eq!(transmit(&mut w.sim, channel, p[0], tx.clone()).unwrap(), 2);
    // -5 dBm: 1000 m gives -105.05 dBm, below the sensitivity: skipped.
    assert_eq!(transmit(&mut w.sim, channel, p[0], TxSignal { tx_power_dbm: -5.0, ..tx }).unwrap(), 1);
    w.sim.run().unwrap();
    let near = got(&w, 1);
    assert_eq!(near.len(), 2);
    assert!((near[0].3 - (2.0 - friis_loss_db(2.4e9, 100.0) + 3.0)).abs() < 1e-9);
    assert_eq!(got(&w, 2).len(), 1);
    assert!((got(&w, 2)[0].3 - (2.0 - friis_loss_db(2.4e9, 1000.0))).abs() < 1e-9);
    assert!(got(&w, 3).is_empty());
    // The sensitivity scales with the width: at 40 MHz it is -97.99 dBm, above -98.05 dBm.
    let wide = TxSignal { width_hz: 40e6, tx_gain_db: 2.0, ..signal(0.0, 3) };
    assert_eq!(transmit(&mut w.sim, channel, p[0], wide).unwrap(), 1);
}

#[test]
fn arrivals_run_in_time_then_attachment_order_every_run() {
    fn run_once() -> Vec<(Time, u32, u64)> {
        // Two receivers at the same distance (attached second and fourth) and two others.
        let mut w = world(&[0.0, 30.0, 90.0, -30.0, 60.0]);
        let (channel, p) = (w.channel, w.phys.clone());
        for tag in 0..3u64 {
            let sender = p[tag as usize];
            w.sim
                .schedule(Time::from_micros(10 * tag as i64), move |s| {
                    transmit(s, channel, sender, signal(20.0, tag)).unwrap();
                })
                .unwrap();
        }
        w.sim.run().unwrap();
        let mut all: Vec<(Time, u32, u64)> = Vec::new();
        for i in 0..p.len() {
            all.extend(got(&w, i).into_iter().map(|(t, c, _, _, _, tag)| (t, c, tag)));
        }
        all.sort_by_key(|&(t, c, tag)| (t, tag, c));
        all
    }
    let a = run_once();
    assert_eq!(a, run_once());
    assert_eq!(a.len(), 12);
    // Receivers at 30 m from sender 0 (PHYs 1 and 3) hear it at the same instant.
    let first: Vec<_> = a.iter().filter(|e| e.2 == 0).take(2).collect();
    assert_eq!(first[0].0, first[1].0);
}

#[test]
fn simultaneous_arrivals_follow_attachment_order() {
    // PHYs 1 and 2 both at 30 m: their events are due at the same instant and run in
    // attachment order; a shared recorder sees 1 then 2.
    #[derive(Debug, Default)]
    struct Order(Vec<ObjectId>);
    impl Object for Order {}
    impl ObjectType for Order {
        const NAME: &'static str = "test::WifiArrivalOrder";
        fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
            t.help("Records the order of Wi-Fi arrivals.")
        }
    }
    register_type!(Order);
    fn note(sim: &mut Simulation, phy: ObjectId, _rx: RxArrival) {
        let log = sim.root("TestWifiOrder")[0];
        sim.get_mut::<Order>(log).unwrap().0.push(phy);
    }
    let mut sim = Simulation::new();
    let log = sim.create::<Order>().unwrap().id();
    sim.push_root("TestWifiOrder", log);
    let friis = sim.create_by_name("ns3::FriisPropagationLossModel", &[]).unwrap();
    let delay = sim.create_by_name("ns3::ConstantSpeedPropagationDelayModel", &[]).unwrap();
    let channel = YansWifiChannel::with_models(&mut sim, friis, delay).unwrap();
    let mut phys = Vec::new();
    for x in [0.0, 30.0, -30.0, 0.0, 30.0] {
        let mobility = at(&mut sim, x);
        let phy = sim.create::<RxRecorder>().unwrap().id();
        attach(
            &mut sim,
            channel,
            WifiEndpoint { phy, mobility, node: None, device: None, rx: RxParams::default(), deliver: note },
        )
        .unwrap();
        phys.push(phy);
    }
    transmit(&mut sim, channel, phys[0], signal(20.0, 0)).unwrap();
    sim.run().unwrap();
    // PHY 3 sits on the sender (delay 0), then 1, 2 and 4 at 30 m in attachment order.
    assert_eq!(sim.get::<Order>(log).unwrap().0, vec![phys[3], phys[1], phys[2], phys[4]]);
}

#[test]
fn loop_in_loss_chain_is_an_error_and_nothing_is_sent() {
    let mut w = world(&[0.0, 10.0]);
    let friis = w.friis;
    let log = w.sim.create_by_name("ns3::LogDistancePropagationLossModel", &[]).unwrap();
    w.sim.get_as_mut::<dyn PropagationLossModel>(friis).unwrap().set_next(Some(log));
    w.sim.get_as_mut::<dyn PropagationLossModel>(log).unwrap().set_next(Some(friis));
    let (channel, p) = (w.channel, w.phys.clone());
    let err = transmit(&mut w.sim, channel, p[0], signal(20.0, 0)).unwrap_err();
    match &err {
        WifiChannelError::Propagation { receiver, error: PropagationError::Cycle { chain } } => {
            assert_eq!(*receiver, p[1]);
            assert_eq!(chain, &vec![friis, log, friis]);
        }
        other => panic!("expected a cycle, got {other:?}"),
    }
    assert!(err.to_string().contains("loops"), "{err}");
    assert_eq!(w.sim.events_pending(), 0);
}

#[test]
fn channel_errors_name_what_is_missing() {
    let mut sim = Simulation::new();
    let channel = YansWifiChannel::create(&mut sim, &[]).unwrap();
    assert_eq!(sim.root(crate::link::CHANNEL_LIST), &[channel]);
    let mobility = at(&mut sim, 0.0);
    let phy = sim.create::<RxRecorder>().unwrap().id();
    let e =
        WifiEndpoint { phy, mobility, node: None, device: None, rx: RxParams::default(), deliver: record };
    attach(&mut sim, channel, e).unwrap();
    assert_eq!(attach(&mut sim, channel, e), Err(WifiChannelError::AlreadyAttached { channel, phy }));
    assert_eq!(
        transmit(&mut sim, channel, phy, signal(0.0, 0)).unwrap_err(),
        WifiChannelError::MissingModel { channel, attribute: "PropagationLossModel" }
    );
    assert_eq!(
        transmit(&mut sim, channel, mobility, signal(0.0, 0)).unwrap_err(),
        WifiChannelError::NotAttached { channel, phy: mobility }
    );
}

#[test]
fn registered_with_ns3_attribute_names() {
    let sim = Simulation::new();
    let reg = sim.registry();
    let names = reg.attribute_names(reg.get("ns3::YansWifiChannel").unwrap());
    assert!(names.contains(&"PropagationLossModel"), "{names:?}");
    assert!(names.contains(&"PropagationDelayModel"), "{names:?}");
}

#[test]
fn loss_model_reached_by_config_path() {
    let mut w = world(&[0.0, 100.0]);
    let path = "/ChannelList/0/$ns3::YansWifiChannel/PropagationLossModel/Frequency";
    assert_eq!(w.sim.config().set(path, 5.0e9).unwrap(), 1);
    let (channel, p) = (w.channel, w.phys.clone());
    transmit(&mut w.sim, channel, p[0], signal(16.0206, 9)).unwrap();
    w.sim.run().unwrap();
    let rx = got(&w, 1)[0].3;
    assert!((rx - (16.0206 - friis_loss_db(5.0e9, 100.0))).abs() < 1e-9, "{rx}");
}

proptest::proptest! {
    /// Whatever the signals, the chunks of a frame tile it without gaps, each chunk's SINR is
    /// the SINR at its start, and the success probability with a constant per-chunk factor of 1
    /// is 1.
    #[test]
    fn chunks_tile_the_frame(signals in proptest::collection::vec((0i64..200, 0i64..200, -100.0f64..-40.0), 1..8)) {
        let mut ih = InterferenceHelper::new(20e6);
        let ids: Vec<SignalId> = signals
            .iter()
            .map(|&(a, len, dbm)| ih.add(us(a), us(a + len), dbm_to_w(dbm)).unwrap())
            .collect();
        for id in ids.into_iter().filter(|&id| ih.signal(id).is_ok()) {
            let s = *ih.signal(id).unwrap();
            let chunks = ih.sinr_chunks(id).unwrap();
            if s.start == s.end {
                proptest::prop_assert!(chunks.is_empty());
                continue;
            }
            proptest::prop_assert_eq!(chunks[0].start, s.start);
            proptest::prop_assert_eq!(chunks.last().unwrap().end, s.end);
            for w in chunks.windows(2) {
                proptest::prop_assert_eq!(w[0].end, w[1].start);
            }
            for c in &chunks {
                proptest::prop_assert!(c.start < c.end);
                proptest::prop_assert_eq!(c.sinr, ih.sinr_at(id, c.start).unwrap());
            }
            proptest::prop_assert_eq!(ih.success_probability(id, s.start, s.end, |_, _| 1.0).unwrap(), 1.0);
        }
    }
}
