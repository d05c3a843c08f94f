//! Wi-Fi end to end: received power against Friis, 802.11b goodput against its closed form,
//! association of many stations, hidden stations with and without RTS/CTS, rate adaptation.

use super::*;
use crate::link::{send, ProtocolHandler, Received};
use crate::mobility::MobilityModel;
use crate::network::headers::ether_type;
use crate::network::{Mac48Address, Packet, PacketUids};
use crate::node::Node;
use iodsim_core::attribute::{AttrValue, Vector};
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, Object, ObjectId, ObjectType, Simulation, Time};
use std::cell::RefCell;
use std::rc::Rc;

/// Counts what its node's devices hand up.
#[derive(Debug, Default)]
struct Counter {
    frames: u64,
    bytes: u64,
}
impl Object for Counter {}
impl ObjectType for Counter {
    const NAME: &'static str = "test::WifiCounter";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("Counts received frames.")
    }
}
register_type!(Counter);

fn counter_on(sim: &mut Simulation, node: ObjectId) -> ObjectId {
    let c = sim.create::<Counter>().unwrap().id();
    let deliver: fn(&mut Simulation, ObjectId, Received) = |sim, me, rx| {
        let c = sim.get_mut::<Counter>(me).unwrap();
        c.frames += 1;
        c.bytes += rx.packet.len() as u64;
    };
    sim.get_as_mut::<Node>(node).unwrap().register_protocol_handler(ProtocolHandler {
        protocol: ether_type::IPV4,
        device: None,
        target: c,
        deliver,
    });
    c
}

fn node_at(sim: &mut Simulation, x: f64, y: f64) -> ObjectId {
    let n = Node::create(sim).unwrap().id();
    let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).unwrap();
    let now = sim.now();
    sim.get_as_mut::<dyn MobilityModel>(m).unwrap().set_position(now, Vector::new(x, y, 0.0));
    sim.aggregate(n, m).unwrap();
    n
}

fn channel_with(sim: &mut Simulation, loss: &str, attrs: &[(&str, AttrValue)]) -> ObjectId {
    let inputs: Vec<_> = attrs.iter().map(|(k, v)| (*k, v.clone().into())).collect();
    let loss = sim.create_by_name(loss, &inputs).unwrap();
    let delay = sim.create_by_name("ns3::ConstantSpeedPropagationDelayModel", &[]).unwrap();
    YansWifiChannel::with_models(sim, loss, delay).unwrap()
}

fn constant(data: &str) -> Vec<(String, AttrValue)> {
    let mode: WifiMode = data.parse().unwrap();
    vec![
        ("DataMode".into(), AttrValue::Custom(Box::new(mode))),
        ("ControlMode".into(), AttrValue::Custom(Box::new(mode))),
    ]
}

fn address_of(sim: &Simulation, dev: ObjectId) -> Mac48Address {
    sim.get::<WifiNetDevice>(dev).unwrap().core().address
}

use crate::link::NetDevice;

/// Sends `bytes`-byte packets from `dev` to `to` every `interval` from `start` to `stop`.
fn traffic(
    sim: &mut Simulation,
    dev: ObjectId,
    to: Mac48Address,
    bytes: usize,
    interval: Time,
    start: Time,
    stop: Time,
) {
    fn tick(sim: &mut Simulation, dev: ObjectId, to: Mac48Address, bytes: usize, interval: Time, stop: Time) {
        if sim.now() >= stop {
            return;
        }
        let p = Packet::zeros(sim.extension_mut::<PacketUids>(), bytes);
        let _ = send(sim, dev, p, to, ether_type::IPV4);
        sim.schedule(interval, move |s| tick(s, dev, to, bytes, interval, stop)).unwrap();
    }
    sim.schedule(start, move |s| tick(s, dev, to, bytes, interval, stop)).unwrap();
}

/// Transmissions of one 1000-byte frame to an address nobody has, and whether it was dropped.
fn attempts_to_nobody(manager_attrs: Vec<(String, AttrValue)>) -> (usize, usize) {
    let mut sim = Simulation::new();
    let a = node_at(&mut sim, 0.0, 0.0);
    let ch = channel_with(&mut sim, "ns3::FriisPropagationLossModel", &[]);
    let cfg = WifiConfig::new("802.11a".parse().unwrap(), "ns3::AdhocWifiMac")
        .manager("ns3::ConstantRateWifiManager", manager_attrs);
    let devs = install_wifi(&mut sim, &[a], ch, &cfg).unwrap();
    let (sent, dropped) = (Rc::new(RefCell::new(0)), Rc::new(RefCell::new(0)));
    let (s2, d2) = (sent.clone(), dropped.clone());
    let base = "/NodeList/0/DeviceList/0/$ns3::WifiNetDevice";
    sim.config()
        .connect_without_context(&format!("{base}/Phy/PhyTxBegin"), move |_, _: &(Packet, f64)| {
            *s2.borrow_mut() += 1
        })
        .unwrap();
    sim.config()
        .connect_without_context(&format!("{base}/Mac/MacTxDrop"), move |_, _: &Packet| *d2.borrow_mut() += 1)
        .unwrap();
    let nobody = Mac48Address([0, 0, 0, 0, 0, 0x42]);
    traffic(&mut sim, devs[0], nobody, 1000, Time::from_secs(1), Time::ZERO, Time::from_millis(1));
    sim.stop_at(Time::from_secs(1)).unwrap();
    sim.run().unwrap();
    let counts = (*sent.borrow(), *dropped.borrow());
    counts
}

#[test]
fn retries_stop_at_the_short_and_long_retry_limits() {
    let limits = |ssrc: u32, slrc: u32, rts: u32| {
        let mut attrs = constant("OfdmRate6Mbps");
        attrs.push(("MaxSsrc".into(), ssrc.into()));
        attrs.push(("MaxSlrc".into(), slrc.into()));
        attrs.push(("RtsCtsThreshold".into(), rts.into()));
        attempts_to_nobody(attrs)
    };
    // Without RTS/CTS the data frame is a short frame: MaxSsrc transmissions.
    assert_eq!(limits(3, 5, 4_692_480), (3, 1));
    // With RTS/CTS the unanswered RTS is the short frame that retries, again MaxSsrc times
    // (ns-3's station short retry count), never the data frame's MaxSlrc.
    assert_eq!(limits(3, 5, 100), (3, 1));
    assert_eq!(limits(6, 2, 100), (6, 1));
}

#[test]
fn received_power_and_noise_follow_friis_and_ktb() {
    let mut sim = Simulation::new();
    let a = node_at(&mut sim, 0.0, 0.0);
    let b = node_at(&mut sim, 50.0, 0.0);
    let ch = channel_with(&mut sim, "ns3::FriisPropagationLossModel", &[("Frequency", 5.18e9.into())]);
    let cfg = WifiConfig::new("802.11a".parse().unwrap(), "ns3::AdhocWifiMac");
    let devs = install_wifi(&mut sim, &[a, b], ch, &cfg).unwrap();
    let seen = Rc::new(RefCell::new(Vec::new()));
    let s2 = seen.clone();
    sim.config()
        .connect_without_context(
            "/NodeList/1/DeviceList/0/$ns3::WifiNetDevice/Phy/MonitorSnifferRx",
            move |_, m: &MonitorInfo| {
                s2.borrow_mut().push((m.signal_dbm.unwrap(), m.noise_dbm.unwrap(), m.frequency_mhz));
            },
        )
        .unwrap();
    let counter = counter_on(&mut sim, b);
    let to = address_of(&sim, devs[1]);
    traffic(&mut sim, devs[0], to, 500, Time::from_millis(10), Time::from_millis(1), Time::from_millis(100));
    // The device-level traces of the NetDevice interface hear the PHY too.
    let device_events = Rc::new(RefCell::new((0, 0)));
    let d2 = device_events.clone();
    sim.config()
        .connect_without_context("/NodeList/1/DeviceList/0/PhyRxEnd", move |_, _: &Packet| {
            d2.borrow_mut().0 += 1
        })
        .unwrap();
    let d3 = device_events.clone();
    sim.config()
        .connect_without_context("/NodeList/0/DeviceList/0/Sniffer", move |_, _: &Packet| {
            d3.borrow_mut().1 += 1
        })
        .unwrap();
    sim.stop_at(Time::from_secs(1)).unwrap();
    sim.run().unwrap();
    // Friis at 50 m, 5180 MHz: 20·log10(4π·50·f/c).
    let lambda = 299_792_458.0 / 5.18e9;
    let expected = 16.0206 - 20.0 * (4.0 * std::f64::consts::PI * 50.0 / lambda).log10();
    // kTB over 20 MHz plus the 7 dB noise figure.
    let noise = 10.0 * (1.380_649e-23 * 290.0 * 20e6f64).log10() + 30.0 + 7.0;
    let seen = seen.borrow();
    assert_eq!(seen.len(), 10, "ten data frames received");
    for &(s, n, f) in seen.iter() {
        assert!((s - expected).abs() < 1e-9, "signal {s} vs Friis {expected}");
        assert!((n - noise).abs() < 1e-9, "noise {n} vs kTB·NF {noise}");
        assert_eq!(f, 5180);
    }
    assert_eq!(sim.get::<Counter>(counter).unwrap().frames, 10);
    assert_eq!(
        *device_events.borrow(),
        (10, 20),
        "B's PhyRxEnd: 10 data frames; A's Sniffer: 10 sent, 10 ACKs"
    );
}

#[test]
fn dsss_1mbps_goodput_matches_the_dcf_closed_form() {
    // Saturated unicast at 1 Mb/s with 1000-byte payloads: every frame costs DIFS (50 µs), the
    // mean backoff (15.5 slots of 20 µs), the data PPDU (192 µs + 8·1036 bits), SIFS and the
    // ACK (192 + 112 µs): 9154 µs for 8000 payload bits, 0.874 Mb/s.
    let mut sim = Simulation::new();
    let a = node_at(&mut sim, 0.0, 0.0);
    let b = node_at(&mut sim, 10.0, 0.0);
    let ch = channel_with(&mut sim, "ns3::FriisPropagationLossModel", &[("Frequency", 2.412e9.into())]);
    let cfg = WifiConfig::new("802.11b".parse().unwrap(), "ns3::AdhocWifiMac")
        .manager("ns3::ConstantRateWifiManager", constant("DsssRate1Mbps"));
    let devs = install_wifi(&mut sim, &[a, b], ch, &cfg).unwrap();
    let counter = counter_on(&mut sim, b);
    let to = address_of(&sim, devs[1]);
    // 1.5 Mb/s offered: the queue never runs dry.
    traffic(&mut sim, devs[0], to, 1000, Time::from_micros(5_333), Time::ZERO, Time::from_secs(20));
    let measured = Rc::new(RefCell::new((0u64, 0u64)));
    let m2 = measured.clone();
    sim.schedule(Time::from_secs(2), move |s| m2.borrow_mut().0 = s.get::<Counter>(counter).unwrap().bytes)
        .unwrap();
    let m3 = measured.clone();
    sim.schedule(Time::from_secs(12), move |s| m3.borrow_mut().1 = s.get::<Counter>(counter).unwrap().bytes)
        .unwrap();
    sim.stop_at(Time::from_secs(12)).unwrap();
    sim.run().unwrap();
    let (b0, b1) = *measured.borrow();
    let goodput = (b1 - b0) as f64 * 8.0 / 10.0;
    let expected = 8000.0 / 9154e-6;
    assert!((goodput / expected - 1.0).abs() < 0.02, "goodput {goodput:.0} b/s vs {expected:.0} b/s");
}

#[test]
fn thirty_stations_associate_with_one_ap() {
    let mut sim = Simulation::new();
    let ap = node_at(&mut sim, 0.0, 0.0);
    let stas: Vec<ObjectId> = (0..30)
        .map(|i| {
            let a = f64::from(i) * std::f64::consts::TAU / 30.0;
            node_at(&mut sim, 10.0 * a.cos(), 10.0 * a.sin())
        })
        .collect();
    let ch = channel_with(&mut sim, "ns3::LogDistancePropagationLossModel", &[]);
    let standard: WifiPhyStandard = "802.11n-5GHz".parse().unwrap();
    let ssid = AttrValue::String("drones".into());
    let ap_dev = install_wifi(
        &mut sim,
        &[ap],
        ch,
        &WifiConfig::new(standard, "ns3::ApWifiMac").mac_attr("Ssid", ssid.clone()),
    )
    .unwrap()[0];
    let sta_devs = install_wifi(
        &mut sim,
        &stas,
        ch,
        &WifiConfig::new(standard, "ns3::StaWifiMac").mac_attr("Ssid", ssid),
    )
    .unwrap();
    let assoc = Rc::new(RefCell::new(0));
    let a2 = assoc.clone();
    sim.config()
        .connect_without_context(
            "/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Mac/$ns3::StaWifiMac/Assoc",
            move |_, _: &Mac48Address| {
                *a2.borrow_mut() += 1;
            },
        )
        .unwrap();
    sim.stop_at(Time::from_secs(3)).unwrap();
    sim.run().unwrap();
    let mac = sim.get::<WifiNetDevice>(ap_dev).unwrap().mac().unwrap();
    let stations = sim.get_as::<dyn WifiMac>(mac).unwrap().mac().associated_stations();
    assert_eq!(stations.len(), 30);
    assert_eq!(*assoc.borrow(), 30, "each station associated once");
    for d in sta_devs {
        let m = sim.get::<WifiNetDevice>(d).unwrap().mac().unwrap();
        assert!(sim.get_as::<dyn WifiMac>(m).unwrap().mac().is_associated());
    }
}

#[test]
fn a_station_reassociates_after_losing_beacons() {
    let mut sim = Simulation::new();
    let ap = node_at(&mut sim, 0.0, 0.0);
    let sta = node_at(&mut sim, 5.0, 0.0);
    let ch = channel_with(&mut sim, "ns3::LogDistancePropagationLossModel", &[]);
    let standard: WifiPhyStandard = "802.11a".parse().unwrap();
    install_wifi(&mut sim, &[ap], ch, &WifiConfig::new(standard, "ns3::ApWifiMac")).unwrap();
    install_wifi(&mut sim, &[sta], ch, &WifiConfig::new(standard, "ns3::StaWifiMac")).unwrap();
    let events = Rc::new(RefCell::new(Vec::new()));
    for (trace, tag) in [("Assoc", "assoc"), ("DeAssoc", "deassoc")] {
        let e = events.clone();
        sim.config()
            .connect_without_context(
                &format!("/NodeList/1/DeviceList/0/$ns3::WifiNetDevice/Mac/$ns3::StaWifiMac/{trace}"),
                move |t, _: &Mac48Address| {
                    e.borrow_mut().push((t, tag));
                },
            )
            .unwrap();
    }
    // The AP stops beaconing from 1 s to 3 s (its PHY is moved out of range).
    let mobility = sim.find_aggregate::<dyn MobilityModel>(ap).unwrap();
    sim.schedule(Time::from_secs(1), move |s| {
        let now = s.now();
        s.get_as_mut::<dyn MobilityModel>(mobility).unwrap().set_position(now, Vector::new(1e5, 0.0, 0.0));
    })
    .unwrap();
    sim.schedule(Time::from_secs(3), move |s| {
        let now = s.now();
        s.get_as_mut::<dyn MobilityModel>(mobility).unwrap().set_position(now, Vector::new(0.0, 0.0, 0.0));
    })
    .unwrap();
    sim.stop_at(Time::from_secs(5)).unwrap();
    sim.run().unwrap();
    let ev = events.borrow();
    let tags: Vec<&str> = ev.iter().map(|e| e.1).collect();
    assert_eq!(tags, ["assoc", "deassoc", "assoc"], "{ev:?}");
    // Ten missed beacons of 102.4 ms after the last one heard before 1 s.
    let lost = ev[1].0.as_secs_f64();
    assert!((1.9..2.1).contains(&lost), "lost at {lost}");
    assert!(ev[2].0 > Time::from_secs(3));
}

fn hidden_throughput(rts: bool) -> f64 {
    // A and C are 200 m apart and cannot hear each other; B, in the middle, hears both.
    let mut sim = Simulation::new();
    let a = node_at(&mut sim, 0.0, 0.0);
    let b = node_at(&mut sim, 100.0, 0.0);
    let c = node_at(&mut sim, 200.0, 0.0);
    let ch = channel_with(&mut sim, "ns3::RangePropagationLossModel", &[("MaxRange", 150.0.into())]);
    let threshold = if rts { 100u32 } else { 4_692_480 };
    let mut attrs = constant("OfdmRate6Mbps");
    attrs.push(("RtsCtsThreshold".into(), threshold.into()));
    let cfg = WifiConfig::new("802.11a".parse().unwrap(), "ns3::AdhocWifiMac")
        .manager("ns3::ConstantRateWifiManager", attrs);
    let devs = install_wifi(&mut sim, &[a, b, c], ch, &cfg).unwrap();
    let counter = counter_on(&mut sim, b);
    let to = address_of(&sim, devs[1]);
    for dev in [devs[0], devs[2]] {
        traffic(&mut sim, dev, to, 1500, Time::from_micros(1000), Time::ZERO, Time::from_secs(5));
    }
    sim.stop_at(Time::from_secs(5)).unwrap();
    sim.run().unwrap();
    sim.get::<Counter>(counter).unwrap().bytes as f64 * 8.0 / 5.0
}

#[test]
fn rts_cts_rescues_hidden_stations() {
    let without = hidden_throughput(false);
    let with = hidden_throughput(true);
    // Without protection the two senders' 2 ms data frames collide at B most of the time; with
    // RTS/CTS only the 52 µs RTS frames can collide, and the CTS silences the hidden sender.
    assert!(with > 2.0 * without, "with RTS/CTS {with:.0} b/s, without {without:.0} b/s");
    assert!(with > 3.0e6, "with RTS/CTS {with:.0} b/s of a 6 Mb/s channel");
}

/// An 802.11a ad hoc pair `d` m apart (log-distance loss) whose sender's station manager is
/// `manager`, sending a 1000-byte frame every 5 ms for `secs` s: the simulation after the run,
/// the sender's device, the receiver's address, the frames received and the new rates the
/// manager's `Rate` trace announced.
fn rate_controlled_link(
    manager: &str,
    d: f64,
    secs: u64,
) -> (Simulation, ObjectId, Mac48Address, u64, Vec<u64>) {
    let mut sim = Simulation::new();
    let a = node_at(&mut sim, 0.0, 0.0);
    let b = node_at(&mut sim, d, 0.0);
    let ch = channel_with(&mut sim, "ns3::LogDistancePropagationLossModel", &[]);
    let cfg = WifiConfig::new("802.11a".parse().unwrap(), "ns3::AdhocWifiMac").manager(manager, vec![]);
    let devs = install_wifi(&mut sim, &[a, b], ch, &cfg).unwrap();
    let rates = Rc::new(RefCell::new(Vec::new()));
    let r2 = rates.clone();
    let path = format!("/NodeList/0/DeviceList/0/$ns3::WifiNetDevice/RemoteStationManager/${manager}/Rate");
    sim.config().connect_without_context(&path, move |_, r: &(u64, u64)| r2.borrow_mut().push(r.1)).unwrap();
    let counter = counter_on(&mut sim, b);
    let to = address_of(&sim, devs[1]);
    let end = Time::from_secs(secs as i64);
    traffic(&mut sim, devs[0], to, 1000, Time::from_millis(5), Time::ZERO, end);
    sim.stop_at(end).unwrap();
    sim.run().unwrap();
    let frames = sim.get::<Counter>(counter).unwrap().frames;
    let rates = rates.borrow().clone();
    (sim, devs[0], to, frames, rates)
}

#[test]
fn ideal_manager_slows_down_with_distance() {
    let rate_at = |d: f64| {
        let (_, _, _, got, rates) = rate_controlled_link("ns3::IdealWifiManager", d, 1);
        (rates.last().copied().unwrap_or(0), got)
    };
    let (near, near_got) = rate_at(5.0);
    // 40 m: 94.7 dB of loss, −78.7 dBm, 15.3 dB SNR (at 60 m the −84 dBm preamble would be
    // below the −82 dBm detection threshold).
    let (mid, mid_got) = rate_at(40.0);
    assert_eq!(near, 54_000_000, "at 5 m the SNR allows 54 Mb/s");
    assert!(mid < near && mid >= 6_000_000, "at 40 m: {mid}");
    assert!(near_got >= 195 && mid_got >= 190, "frames delivered: {near_got}, {mid_got}");
}

#[test]
fn minstrel_settles_on_the_fastest_mode_that_gets_through() {
    let run_at = |d: f64| {
        let (sim, dev, to, got, rates) = rate_controlled_link("ns3::MinstrelWifiManager", d, 3);
        let manager = sim.get::<WifiNetDevice>(dev).unwrap().manager().unwrap();
        let best = sim.get::<MinstrelWifiManager>(manager).unwrap().best_rate(to).unwrap();
        (best, got, rates.len())
    };
    let (near, near_got, near_changes) = run_at(5.0);
    assert_eq!(near, 54_000_000, "at 5 m every mode gets through");
    assert!(near_changes >= 1, "the Rate trace fired");
    // At 40 m (15.3 dB SNR, see the Ideal test) the 54 and 48 Mb/s modes fail; Minstrel learns
    // that from its samples and settles below them, where Ideal's SNR table also lands.
    let (mid, mid_got, _) = run_at(40.0);
    assert!((6_000_000..48_000_000).contains(&mid), "at 40 m: {mid}");
    // 600 frames offered; retries recover most of the sampled failures.
    assert!(near_got >= 595 && mid_got >= 580, "frames delivered: {near_got}, {mid_got}");
}

#[test]
fn bad_modes_and_channel_settings_are_refused_with_the_accepted_values() {
    let mut sim = Simulation::new();
    let a = node_at(&mut sim, 0.0, 0.0);
    let ch = channel_with(&mut sim, "ns3::FriisPropagationLossModel", &[]);
    let cfg = WifiConfig::new("802.11a".parse().unwrap(), "ns3::AdhocWifiMac")
        .manager("ns3::ConstantRateWifiManager", constant("DsssRate1Mbps"));
    let e = install_wifi(&mut sim, &[a], ch, &cfg).unwrap_err().to_string();
    assert!(e.contains("DataMode") && e.contains("DsssRate1Mbps") && e.contains("Ofdm"), "{e}");
    let cfg = WifiConfig::new("802.11a".parse().unwrap(), "ns3::AdhocWifiMac").phy_attr(
        "ChannelSettings",
        AttrValue::Custom(Box::new("{14, 20, BAND_5GHZ, 0}".parse::<ChannelSettings>().unwrap())),
    );
    let e = install_wifi(&mut sim, &[a], ch, &cfg).unwrap_err().to_string();
    assert!(e.contains("{14, 20, BAND_5GHZ, 0}"), "{e}");
    // Channels the band has but the standard does not use (ns-3 finds no channel either).
    for (standard, settings, accepted) in [
        ("802.11a", "{38, 40, BAND_5GHZ, 0}", "uses 20 MHz"),
        ("802.11a", "{172, 10, BAND_5GHZ, 0}", "uses 20 MHz"),
        ("802.11p", "{36, 20, BAND_5GHZ, 0}", "uses 10, 5 MHz"),
        ("802.11b", "{1, 20, BAND_2_4GHZ, 0}", "uses 22 MHz"),
        ("802.11g", "{1, 22, BAND_2_4GHZ, 0}", "uses 20 MHz"),
        ("802.11n-5GHz", "{42, 80, BAND_5GHZ, 0}", "uses 20, 40 MHz"),
    ] {
        let cfg = WifiConfig::new(standard.parse().unwrap(), "ns3::AdhocWifiMac").phy_attr(
            "ChannelSettings",
            AttrValue::Custom(Box::new(settings.parse::<ChannelSettings>().unwrap())),
        );
        let e = install_wifi(&mut sim, &[a], ch, &cfg).unwrap_err().to_string();
        assert!(e.contains(settings) && e.contains(accepted), "{standard}: {e}");
    }
    // Modes are checked in the band the channel settings choose: no DSSS for 802.11n at 5 GHz.
    let cfg = WifiConfig::new("802.11n-2.4GHz".parse().unwrap(), "ns3::AdhocWifiMac")
        .manager("ns3::ConstantRateWifiManager", constant("DsssRate1Mbps"))
        .phy_attr(
            "ChannelSettings",
            AttrValue::Custom(Box::new("{36, 20, BAND_5GHZ, 0}".parse::<ChannelSettings>().unwrap())),
        );
    let e = install_wifi(&mut sim, &[a], ch, &cfg).unwrap_err().to_string();
    assert!(e.contains("DsssRate1Mbps") && e.contains("5GHz"), "{e}");
    let e = sim
        .create_by_name("ns3::YansWifiPhy", &[("ChannelSettings", "{36, 20, BAND_9GHZ, 0}".into())])
        .unwrap_err();
    assert!(e.to_string().contains("BAND_9GHZ"), "{e}");
    let cfg = WifiConfig::new("802.11n-5GHz".parse().unwrap(), "ns3::AdhocWifiMac")
        .phy_attr("MaxSupportedTxSpatialStreams", AttrValue::Uint(2));
    let e = install_wifi(&mut sim, &[a], ch, &cfg).unwrap_err().to_string();
    assert!(e.contains("cannot exceed Antennas (1)"), "{e}");
}

#[test]
fn long_frames_go_in_acknowledged_fragments_and_are_reassembled() {
    // 1400-byte packets with FragmentationThreshold 500: 1400 + 8 (LLC) + 24 + 4 = 1436 bytes,
    // fragments of at most 500 bytes carry 472 body bytes each: 3 fragments of 472, 472, 464.
    let mut sim = Simulation::new();
    let a = node_at(&mut sim, 0.0, 0.0);
    let b = node_at(&mut sim, 10.0, 0.0);
    let ch = channel_with(&mut sim, "ns3::FriisPropagationLossModel", &[("Frequency", 5.18e9.into())]);
    let mut attrs = constant("OfdmRate24Mbps");
    attrs.push(("FragmentationThreshold".into(), 500u32.into()));
    let cfg = WifiConfig::new("802.11a".parse().unwrap(), "ns3::AdhocWifiMac")
        .manager("ns3::ConstantRateWifiManager", attrs);
    let devs = install_wifi(&mut sim, &[a, b], ch, &cfg).unwrap();
    let counter = counter_on(&mut sim, b);
    let sent = Rc::new(RefCell::new(Vec::new()));
    let s2 = sent.clone();
    sim.config()
        .connect_without_context(
            "/NodeList/0/DeviceList/0/$ns3::WifiNetDevice/Phy/PhyTxBegin",
            move |_, p: &(Packet, f64)| {
                let h = p.0.peek_header::<WifiMacHeader>().unwrap();
                if h.kind.is_data() {
                    s2.borrow_mut().push((h.sequence, h.fragment, h.more_fragments, p.0.len()));
                }
            },
        )
        .unwrap();
    let to = address_of(&sim, devs[1]);
    traffic(&mut sim, devs[0], to, 1400, Time::from_millis(10), Time::from_millis(1), Time::from_millis(50));
    sim.stop_at(Time::from_secs(1)).unwrap();
    sim.run().unwrap();
    let c = sim.get::<Counter>(counter).unwrap();
    assert_eq!((c.frames, c.bytes), (5, 5 * 1400), "five packets reassembled whole");
    let sent = sent.borrow();
    assert_eq!(sent.len(), 15, "{sent:?}");
    for burst in sent.chunks(3) {
        let seq = burst[0].0;
        let kinds: Vec<_> = burst.iter().map(|f| (f.0, f.1, f.2, f.3)).collect();
        assert_eq!(kinds, [(seq, 0, true, 500), (seq, 1, true, 500), (seq, 2, false, 492)]);
    }
}

/// `dev`'s PHY sends an RTS to `to` at `at_us` µs, straight (no MAC access).
fn send_rts_at(sim: &mut Simulation, dev: ObjectId, to: Mac48Address, at_us: i64) {
    let phy = sim.get::<WifiNetDevice>(dev).unwrap().phy().unwrap();
    let from = address_of(sim, dev);
    sim.schedule_at(Time::from_micros(at_us), move |sim| {
        let h = WifiMacHeader::control(FrameKind::Rts, to, Some(from), 100);
        let mut psdu = Packet::from_vec(0, Vec::new());
        psdu.push_header(&h);
        psdu.push_trailer(&WifiMacTrailer::default());
        phy::send(sim, phy, psdu, TxVector::new(WifiMode::OFDM_6MBPS, 20)).unwrap();
    })
    .unwrap();
}

/// Nodes on a line at `xs` (m), each with a Wi-Fi device of `cfg`, on one Friis channel.
fn wifi_line(xs: &[f64], frequency_hz: f64, cfg: &WifiConfig) -> (Simulation, Vec<ObjectId>) {
    let mut sim = Simulation::new();
    let nodes: Vec<ObjectId> = xs.iter().map(|&x| node_at(&mut sim, x, 0.0)).collect();
    let ch = channel_with(&mut sim, "ns3::FriisPropagationLossModel", &[("Frequency", frequency_hz.into())]);
    let devs = install_wifi(&mut sim, &nodes, ch, cfg).unwrap();
    (sim, devs)
}

/// The noise (dBm) of every frame the PHY of node `node` reports receiving.
fn sniffed_noise(sim: &mut Simulation, node: usize) -> Rc<RefCell<Vec<f64>>> {
    let noise = Rc::new(RefCell::new(Vec::new()));
    let n2 = noise.clone();
    sim.config()
        .connect_without_context(
            &format!("/NodeList/{node}/DeviceList/0/$ns3::WifiNetDevice/Phy/MonitorSnifferRx"),
            move |_, m: &MonitorInfo| n2.borrow_mut().push(m.noise_dbm.unwrap()),
        )
        .unwrap();
    noise
}

/// Every drop of the PHY of node `node`: when, and why.
fn phy_drops(sim: &mut Simulation, node: usize) -> Rc<RefCell<Vec<(Time, String)>>> {
    let drops = Rc::new(RefCell::new(Vec::new()));
    let d2 = drops.clone();
    sim.config()
        .connect_without_context(
            &format!("/NodeList/{node}/DeviceList/0/$ns3::WifiNetDevice/Phy/PhyRxDrop"),
            move |t, (_, why): &(Packet, PhyDropReason)| d2.borrow_mut().push((t, why.to_string())),
        )
        .unwrap();
    drops
}

/// kTB over `mhz` with the default 7 dB noise figure (dBm).
fn ktb_dbm(mhz: f64) -> f64 {
    10.0 * (1.380_649e-23 * 290.0 * mhz * 1e6).log10() + 30.0 + 7.0
}

fn adhoc(standard: &str) -> WifiConfig {
    WifiConfig::new(standard.parse().unwrap(), "ns3::AdhocWifiMac")
}

/// A stronger frame within 4 µs of a reception's start takes the PHY over; the first is dropped
/// as ns-3's PREAMBLE_DETECTION_PACKET_SWITCH (a frame capture model's switch is another reason).
#[test]
fn a_stronger_frame_in_the_detection_window_switches_the_reception() {
    let (mut sim, devs) = wifi_line(&[0.0, 60.0, 3.0], 5.18e9, &adhoc("802.11a"));
    let drops = phy_drops(&mut sim, 0);
    let to = address_of(&sim, devs[0]);
    send_rts_at(&mut sim, devs[1], to, 1000);
    send_rts_at(&mut sim, devs[2], to, 1002);
    sim.stop_at(Time::from_millis(2)).unwrap();
    sim.run().unwrap();
    let drops = drops.borrow();
    assert!(
        drops
            .iter()
            .any(|(t, why)| *t > Time::from_micros(1002) && why == "PREAMBLE_DETECTION_PACKET_SWITCH"),
        "{drops:?}"
    );
}

/// The noise floor is kTB over the channel's width: 10 MHz for 802.11p's default channel (20 MHz
/// for 802.11b's 22 MHz DSSS channel, as ns-3, is checked by the 802.11b tests' SNR figures).
#[test]
fn the_noise_of_a_10_mhz_channel_is_measured_over_10_mhz() {
    let cfg = adhoc("802.11p").manager("ns3::ConstantRateWifiManager", constant("OfdmRate6MbpsBW10MHz"));
    let (mut sim, devs) = wifi_line(&[0.0, 20.0], 5.86e9, &cfg);
    let noise = sniffed_noise(&mut sim, 1);
    let to = address_of(&sim, devs[1]);
    traffic(&mut sim, devs[0], to, 200, Time::from_millis(10), Time::from_millis(1), Time::from_millis(50));
    sim.stop_at(Time::from_secs(1)).unwrap();
    sim.run().unwrap();
    let (noise, expected) = (noise.borrow(), ktb_dbm(10.0));
    assert!(!noise.is_empty());
    assert!(noise.iter().all(|n| (n - expected).abs() < 1e-9), "{noise:?} vs {expected}");
}

/// A Wi-Fi device's MTU is ns-3's 2296 bytes, and `Config::set_default` reaches it (the device
/// is built through the object factory).
#[test]
fn wifi_devices_take_their_mtu_default_and_config_defaults() {
    let mtu_of = |set: Option<&str>| {
        let mut sim = Simulation::new();
        if let Some(v) = set {
            sim.set_default("ns3::WifiNetDevice::Mtu", v).unwrap();
        }
        let a = node_at(&mut sim, 0.0, 0.0);
        let ch = channel_with(&mut sim, "ns3::FriisPropagationLossModel", &[]);
        let cfg = WifiConfig::new("802.11a".parse().unwrap(), "ns3::AdhocWifiMac");
        let dev = install_wifi(&mut sim, &[a], ch, &cfg).unwrap()[0];
        sim.get::<WifiNetDevice>(dev).unwrap().core().mtu
    };
    assert_eq!(mtu_of(None), 2296);
    assert_eq!(mtu_of(Some("1000")), 1000);
}

/// The noise a received frame is reported with (sniffer, SNR for the MAC) is the floor plus the
/// interference present when it started, as ns-3: an interferer arriving later does not count.
#[test]
fn the_reported_noise_is_the_one_at_the_start_of_the_reception() {
    let (mut sim, devs) = wifi_line(&[0.0, 3.0, 60.0], 5.18e9, &adhoc("802.11a"));
    let noise = sniffed_noise(&mut sim, 0);
    let to = address_of(&sim, devs[0]);
    // The near RTS (52 µs) is received; the far one starts 20 µs into it and interferes.
    send_rts_at(&mut sim, devs[1], to, 1000);
    send_rts_at(&mut sim, devs[2], to, 1020);
    sim.stop_at(Time::from_millis(2)).unwrap();
    sim.run().unwrap();
    let (noise, floor) = (noise.borrow(), ktb_dbm(20.0));
    assert_eq!(noise.len(), 1, "the near RTS is received: {noise:?}");
    assert!((noise[0] - floor).abs() < 1e-9, "{} vs the floor {floor}", noise[0]);
}

/// After a frame it could not decode a station waits EIFS, but only until it transmits itself
/// (ns-3 anchors EIFS to the failed reception's end): the frame after our own (unacknowledged)
/// one waits AIFS; with a zero backoff, exactly AIFS after the first ends.
#[test]
fn eifs_ends_with_our_own_transmission() {
    let cfg = adhoc("802.11a")
        .manager("ns3::ConstantRateWifiManager", constant("OfdmRate6Mbps"))
        .mac_attr("Backoff", AttrValue::String("ns3::ConstantRandomVariable[Constant=0]".into()));
    let (mut sim, devs) = wifi_line(&[0.0, 260.0], 5.18e9, &cfg);
    let tx = Rc::new(RefCell::new(Vec::new()));
    let t2 = tx.clone();
    sim.config()
        .connect_without_context(
            "/NodeList/0/DeviceList/0/$ns3::WifiNetDevice/Phy/PhyTxBegin",
            move |t, _: &(Packet, f64)| t2.borrow_mut().push(t),
        )
        .unwrap();
    let drops = phy_drops(&mut sim, 0);
    // C's 54 Mb/s frame reaches A at about -80 dBm (14 dB SNR): detected, header decoded,
    // payload lost.
    let phy_c = sim.get::<WifiNetDevice>(devs[1]).unwrap().phy().unwrap();
    let (to, from) = (address_of(&sim, devs[0]), address_of(&sim, devs[1]));
    sim.schedule_at(Time::from_micros(1000), move |sim| {
        let mut psdu = Packet::from_vec(0, vec![0; 200]);
        psdu.push_header(&WifiMacHeader::control(FrameKind::Rts, to, Some(from), 0));
        psdu.push_trailer(&WifiMacTrailer::default());
        phy::send(sim, phy_c, psdu, TxVector::new("OfdmRate54Mbps".parse().unwrap(), 20)).unwrap();
    })
    .unwrap();
    // Two broadcast frames from A at 2 ms (no ACK: nothing received in between).
    let (start, one_ns) = (Time::from_millis(2), Time::from_nanos(1));
    traffic(&mut sim, devs[0], Mac48Address::BROADCAST, 100, one_ns, start, start + one_ns * 2);
    sim.stop_at(Time::from_millis(5)).unwrap();
    sim.run().unwrap();
    let reasons: Vec<String> = drops.borrow().iter().map(|(_, why)| why.clone()).collect();
    assert_eq!(reasons, ["PAYLOAD_DECODE_ERROR"]);
    let tx = tx.borrow();
    assert_eq!(tx.len(), 2, "{tx:?}");
    // The second starts AIFS after the first ends (zero backoff), not EIFS.
    let size = 100 + 8 + 24 + 4; // payload, LLC/SNAP, MAC header, FCS
    let first = ppdu_duration(size, &TxVector::new(WifiMode::OFDM_6MBPS, 20), WifiPhyBand::Band5GHz).unwrap();
    assert_eq!(tx[1] - tx[0], first + Time::from_micros(16 + 2 * 9), "{tx:?}");
}

/// On a 40 MHz channel a non-HT PPDU is measured over its 20 MHz and an HT40 one over 40 MHz
/// (ns-3's measurement channel width): the reported noise differs by 3 dB.
#[test]
fn the_noise_is_measured_over_the_narrower_of_the_ppdu_and_the_channel() {
    let noise_of = |mode: &str| {
        let cfg = adhoc("802.11n-5GHz").manager("ns3::ConstantRateWifiManager", constant(mode)).phy_attr(
            "ChannelSettings",
            AttrValue::Custom(Box::new("{38, 40, BAND_5GHZ, 0}".parse::<ChannelSettings>().unwrap())),
        );
        let (mut sim, devs) = wifi_line(&[0.0, 10.0], 5.19e9, &cfg);
        let noise = sniffed_noise(&mut sim, 1);
        let to = address_of(&sim, devs[1]);
        traffic(
            &mut sim,
            devs[0],
            to,
            200,
            Time::from_millis(10),
            Time::from_millis(1),
            Time::from_millis(30),
        );
        sim.stop_at(Time::from_millis(100)).unwrap();
        sim.run().unwrap();
        let noise = noise.borrow().clone();
        assert!(!noise.is_empty() && noise.iter().all(|n| *n == noise[0]), "{mode}: {noise:?}");
        noise[0]
    };
    assert!((noise_of("OfdmRate6Mbps") - ktb_dbm(20.0)).abs() < 1e-9);
    assert!((noise_of("HtMcs0") - ktb_dbm(40.0)).abs() < 1e-9);
}
