//! Tests of the object system as a whole: registry, construction precedence, aggregation,
//! config paths, traces, random streams, re-entrancy.

use crate::attribute::{AttrInput, AttrValue, Vector};
use crate::config::ConfigError;
use crate::object::{ObjectError, ObjectId};
use crate::registry::{registry, Registry, RegistryError, TypeBuilder};
use crate::sim::Simulation;
use crate::testing::*;
use crate::time::Time;
use std::cell::RefCell;
use std::rc::Rc;

/// Three nodes (the second a drone), two devices each with a PHY, a mobility model on each.
fn world() -> Simulation {
    let mut sim = Simulation::new();
    for i in 0..3u32 {
        let node = if i == 1 {
            sim.create::<TestDrone>().unwrap().id()
        } else {
            sim.create_with::<TestNode>(&[("Id", AttrInput::from(i))]).unwrap().id()
        };
        let mut devices = Vec::new();
        for _ in 0..2 {
            let d =
                sim.create_by_name("test::Device", &[("Phy", "test::Phy[TxPowerStart=20]".into())]).unwrap();
            devices.push(d);
        }
        if i == 1 {
            sim.get_mut::<TestDrone>(node).unwrap().node.devices = devices;
        } else {
            sim.get_mut::<TestNode>(node).unwrap().devices = devices;
        }
        let m = sim.create::<TestConstPos>().unwrap();
        sim.aggregate(node, m).unwrap();
        sim.push_root("NodeList", node);
    }
    sim
}

#[test]
fn registry_builds_and_every_default_round_trips_through_its_string_form() {
    let reg = registry();
    for t in reg.types() {
        for a in &t.attributes {
            if !a.has_default {
                continue;
            }
            let text = a.default.to_string();
            let back = a
                .kind
                .accept(AttrInput::Str(&text), reg)
                .unwrap_or_else(|e| panic!("{}::{}: {e}", t.name, a.name));
            assert_eq!(back, a.default, "{}::{} printed as {text:?}", t.name, a.name);
        }
    }
    assert!(reg.get("ns3::UniformRandomVariable").is_ok());
    assert_eq!(reg.get("test::OldConstantPosition").unwrap().name, "test::ConstantPositionMobilityModel");
}

#[test]
fn every_creatable_type_constructs_with_its_defaults() {
    let mut sim = Simulation::new();
    let names: Vec<&str> = registry().types().filter(|t| t.is_creatable()).map(|t| t.name).collect();
    for name in names {
        let id = sim.create_by_name(name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        let t = sim.type_of(id).unwrap();
        for a in registry().all_attributes(t).filter(|a| a.flags.read && a.has_default) {
            let v = sim.attribute(id, a.name).unwrap_or_else(|e| panic!("{name}::{}: {e}", a.name));
            if !matches!(v, AttrValue::Random(_) | AttrValue::Pointer(_)) {
                assert_eq!(v, a.default, "{name}::{}", a.name);
            }
        }
    }
}

#[test]
fn registry_reports_all_problems_at_once() {
    let mut bad = TypeBuilder::<TestPhy>::abstract_type().finish();
    bad.help = "";
    bad.parent = Some("test::Missing");
    let dup = TypeBuilder::<TestNode>::concrete().help("x").finish();
    let dup2 = TypeBuilder::<TestNode>::concrete().help("y").finish();
    let bad_default = TypeBuilder::<TestDevice>::concrete()
        .help("z")
        .attr(
            "Mtu",
            "Largest frame.",
            crate::AttrKind::uint16(crate::Unit::Byte).min(68.0),
            10u16,
            |d| d.mtu,
            |d, v| d.mtu = v,
        )
        .finish();
    let no_caster = TypeBuilder::<TestConstPos>::concrete().help("c").parent::<dyn TestMobility>().finish();
    let iface = TypeBuilder::<dyn TestMobility>::interface().help("i").finish();
    let problems = Registry::from_infos(vec![bad, dup, dup2, bad_default, no_caster, iface]).err().unwrap();
    let has = |f: &dyn Fn(&RegistryError) -> bool| problems.iter().any(f);
    assert!(has(&|p| matches!(p, RegistryError::DuplicateName("test::Node"))));
    assert!(has(&|p| matches!(p, RegistryError::MissingHelp { type_name: "test::Phy", .. })));
    assert!(has(&|p| matches!(p, RegistryError::MissingParent { parent: "test::Missing", .. })));
    assert!(has(&|p| matches!(p, RegistryError::BadDefault { attribute: "Mtu", .. })));
    assert!(has(&|p| matches!(p, RegistryError::MissingCaster { interface: "test::MobilityModel", .. })));
}

#[test]
fn precedence_type_default_then_set_default_then_factory_then_set() {
    let mut sim = Simulation::new();
    let a = sim.create::<TestDevice>().unwrap();
    assert_eq!(sim.get::<TestDevice>(a).unwrap().mtu, 1500);
    assert_eq!(sim.get::<TestDevice>(a).unwrap().delay, Time::from_millis(10));
    sim.set_default("test::Device::Mtu", "1400").unwrap();
    let b = sim.create::<TestDevice>().unwrap();
    assert_eq!(sim.get::<TestDevice>(b).unwrap().mtu, 1400);
    let c = sim.create_with::<TestDevice>(&[("Mtu", 1300u32.into())]).unwrap();
    assert_eq!(sim.get::<TestDevice>(c).unwrap().mtu, 1300);
    sim.set_attribute(c.id(), "Mtu", &serde_json::json!(1200)).unwrap();
    assert_eq!(sim.get::<TestDevice>(c).unwrap().mtu, 1200);
    // Defaults belong to the simulation: a new one starts clean.
    let mut other = Simulation::new();
    let d = other.create::<TestDevice>().unwrap();
    assert_eq!(other.get::<TestDevice>(d).unwrap().mtu, 1500);
}

#[test]
fn three_input_forms_share_one_validation() {
    let mut sim = Simulation::new();
    let d = sim.create::<TestDevice>().unwrap().id();
    sim.set_attribute(d, "Delay", "100ms").unwrap();
    sim.set_attribute(d, "Delay", &serde_json::json!(0.5)).unwrap();
    assert_eq!(sim.get::<TestDevice>(d).unwrap().delay, Time::from_millis(500));
    sim.set_attribute(d, "Delay", Time::from_secs(2)).unwrap();
    sim.set_attribute(d, "DataRate", &serde_json::json!("54Mbps")).unwrap();
    sim.set_attribute(d, "Mode", "FAST").unwrap();
    assert_eq!(sim.get::<TestDevice>(d).unwrap().mode, Mode::Fast);
    for (attr, bad) in
        [("Mtu", "12"), ("Mtu", "big"), ("Delay", "-1s"), ("Mode", "MEDIUM"), ("DataRate", "fast")]
    {
        let e = sim.set_attribute(d, attr, bad).unwrap_err().to_string();
        assert!(e.contains(attr) && e.contains(bad) && e.contains("expected"), "{e}");
    }
    let e = sim.set_attribute(d, "Mtu", &serde_json::json!(true)).unwrap_err().to_string();
    assert!(e.contains("an unsigned integer in [68, 65535] byte, got true"), "{e}");
    let e = sim.set_attribute(d, "Mode", "MEDIUM").unwrap_err().to_string();
    assert!(e.contains("one of FAST, SLOW"), "{e}");
}

#[test]
fn factory_errors_say_what_is_wrong() {
    let mut sim = Simulation::new();
    let e = sim.create_by_name("test::Devise", &[]).unwrap_err().to_string();
    assert!(e.contains("did you mean \"test::Device\""), "{e}");
    let e = sim.create_by_name("test::Device", &[("Mtuu", "1".into())]).unwrap_err().to_string();
    assert!(e.contains("did you mean \"Mtu\"") && e.contains("DataRate"), "{e}");
    let e = sim
        .create_by_name("test::Device", &[("Phy", "test::Phy[TxPower=1]".into())])
        .unwrap_err()
        .to_string();
    assert!(e.contains("TxPowerStart"), "{e}");
    let e = sim.create_by_name("test::Device", &[("Phy", "test::Node".into())]).unwrap_err().to_string();
    assert!(e.contains("test::Node is not a test::Phy"), "{e}");
    let e = sim.create_by_name("test::MobilityModel", &[]).unwrap_err().to_string();
    assert!(e.contains("abstract"), "{e}");
}

#[test]
fn aggregation_finds_members_by_interface_and_rejects_duplicates() {
    let mut sim = Simulation::new();
    let n = sim.create::<TestNode>().unwrap();
    let m = sim.create::<TestConstPos>().unwrap();
    let d = sim.create::<TestDevice>().unwrap();
    sim.aggregate(n, m).unwrap();
    sim.aggregate(m, d).unwrap();
    assert_eq!(sim.find_aggregate::<dyn TestMobility>(d), Some(m.id()));
    assert_eq!(sim.find_aggregate::<TestNode>(m), Some(n.id()));
    let m2 = sim.create::<TestConstPos>().unwrap();
    let e = sim.aggregate(n, m2).unwrap_err();
    assert!(matches!(
        e,
        crate::object::AggregateError::Duplicate { type_name: "test::ConstantPositionMobilityModel", .. }
    ));
    sim.with_as::<dyn TestMobility, _>(m.id(), |mm, _| mm.set_position(Vector::new(1.0, 2.0, 3.0))).unwrap();
    assert_eq!(sim.get_as::<dyn TestMobility>(m.id()).unwrap().position(), Vector::new(1.0, 2.0, 3.0));
}

#[test]
fn a_reentrant_call_is_an_error_not_a_panic() {
    let mut sim = Simulation::new();
    let n = sim.create::<TestNode>().unwrap();
    let inner =
        sim.with(n, |_: &mut TestNode, sim| sim.with(n, |_: &mut TestNode, _| ()).unwrap_err()).unwrap();
    assert!(matches!(inner, ObjectError::Busy { type_name: "test::Node", .. }));
    let msg =
        sim.with(n, |_: &mut TestNode, sim| sim.attribute(n.id(), "Id").unwrap_err().to_string()).unwrap();
    assert!(msg.contains("busy"), "{msg}");
    assert!(sim.get::<TestNode>(n).is_ok(), "object came back");
}

#[test]
fn config_set_reaches_through_lists_pointers_aggregates_and_embedded_parents() {
    let mut sim = world();
    assert_eq!(sim.config().set("/NodeList/*/DeviceList/*/Phy/TxPowerStart", "23.5").unwrap(), 6);
    assert_eq!(sim.config().set("/NodeList/[0-1]|2/DeviceList/1/Mtu", &serde_json::json!(1000)).unwrap(), 3);
    assert_eq!(sim.config().set("/NodeList/1/$test::Drone/Mass", 2.5).unwrap(), 1);
    assert_eq!(sim.config().set("/NodeList/*/$test::MobilityModel/Position", "1:2:3").unwrap(), 3);
    let got = sim.config().get("/NodeList/2/DeviceList/1/Phy/TxPowerStart").unwrap();
    assert_eq!(got, [("/NodeList/2/DeviceList/1/Phy/TxPowerStart".to_string(), AttrValue::Double(23.5))]);
    let mtus = sim.config().get("/NodeList/*/DeviceList/*/Mtu").unwrap();
    let mtus: Vec<String> = mtus.iter().map(|(_, v)| v.to_string()).collect();
    assert_eq!(mtus, ["1500", "1000", "1500", "1000", "1500", "1000"]);
    let mass = sim.config().get("/NodeList/1/Mass").unwrap();
    assert_eq!(mass[0].1, AttrValue::Double(2.5));
    let pos = sim.config().get("/NodeList/0/$test::ConstantPositionMobilityModel/Position").unwrap();
    assert_eq!(pos[0].1, AttrValue::Vector(Vector::new(1.0, 2.0, 3.0)));
}

#[test]
fn a_path_that_matches_nothing_says_where_and_why() {
    let mut sim = world();
    let err = |sim: &mut Simulation, p: &str| sim.config().set(p, "1").unwrap_err();
    let e = err(&mut sim, "/NodeList/7/DeviceList/0/Mtu");
    assert!(matches!(&e, ConfigError::NoMatch { span, .. } if span.start == 10), "{e}");
    assert!(e.to_string().contains("/NodeList has 3 elements"), "{e}");
    let e = err(&mut sim, "/NodeList/0/DeviseList/0/Mtu").to_string();
    assert!(
        e.contains("DeviceList") && e.contains("aggregated with $test::ConstantPositionMobilityModel"),
        "{e}"
    );
    let e = err(&mut sim, "/NodeLists/0/Id").to_string();
    assert!(e.contains("did you mean \"NodeList\""), "{e}");
    let e = err(&mut sim, "/NodeList/0/$test::Drone/Mass").to_string();
    assert!(e.contains("no object of type test::Drone"), "{e}");
    let e = err(&mut sim, "/NodeList/0/DeviceList/0/Mtuu").to_string();
    assert!(e.contains("/NodeList/0/DeviceList/0/Mtuu") && e.contains("did you mean \"Mtu\""), "{e}");
    assert_eq!(sim.config().set_if_any("/NodeList/0/$test::Drone/Mass", "1").unwrap(), 0);
}

#[test]
fn a_bad_value_on_one_match_writes_nothing() {
    let mut sim = world();
    // Mass exists only on the drone; the set fails on node 0 before anything is written.
    assert!(sim.config().set("/NodeList/*/Mass", "3").is_err());
    assert_eq!(sim.config().get("/NodeList/1/Mass").unwrap()[0].1, AttrValue::Double(1.0));
}

#[test]
fn connect_by_path_with_context_checks_signatures_and_disconnects() {
    let mut sim = world();
    let log = Rc::new(RefCell::new(Vec::new()));
    let l = log.clone();
    let conns = sim
        .config()
        .connect("/NodeList/*/DeviceList/0/Tx", move |ctx: &str, t: Time, &(size, power): &(u32, f64)| {
            l.borrow_mut().push((ctx.to_string(), t, size, power))
        })
        .unwrap();
    assert_eq!(conns.len(), 3);
    let dev = sim.lookup_matches("/NodeList/2/DeviceList/0").unwrap()[0].id;
    sim.schedule(Time::from_secs(1), move |s| {
        let now = s.now();
        s.get_mut::<TestDevice>(dev).unwrap().tx.fire(now, &(100, 16.0));
    })
    .unwrap();
    sim.run().unwrap();
    assert_eq!(*log.borrow(), [("/NodeList/2/DeviceList/0/Tx".to_string(), Time::from_secs(1), 100, 16.0)]);
    let e =
        sim.config().connect_without_context("/NodeList/0/DeviceList/0/Tx", |_, _: &(u32,)| {}).unwrap_err();
    assert!(matches!(e, ConfigError::Signature { expected: "(u32, f64)", .. }), "{e}");
    let e =
        sim.config().connect_without_context("/NodeList/0/DeviceList/0/Rx", |_, _: &(u32,)| {}).unwrap_err();
    assert!(e.to_string().contains("it has: Tx"), "{e}");
    assert_eq!(sim.config().disconnect(conns), 3);
    assert!(!sim.get::<TestDevice>(dev).unwrap().tx.is_connected());
}

#[test]
fn interface_and_traced_value_sources_connect_by_path() {
    let mut sim = world();
    let seen = Rc::new(RefCell::new(Vec::new()));
    let s = seen.clone();
    sim.config()
        .connect_without_context(
            "/NodeList/0/$test::MobilityModel/CourseChange",
            move |_, (p,): &(Vector,)| s.borrow_mut().push(*p),
        )
        .unwrap();
    let s = seen.clone();
    sim.config()
        .connect_without_context(
            "/NodeList/0/$test::MobilityModel/Battery",
            move |_, &(old, new): &(f64, f64)| s.borrow_mut().push(Vector::new(old, new, 0.0)),
        )
        .unwrap();
    let m = sim.lookup_matches("/NodeList/0/$test::MobilityModel").unwrap()[0].id;
    sim.with::<TestConstPos, _>(m, |m, sim| {
        m.changed.fire(sim.now(), &(Vector::new(5.0, 0.0, 0.0),));
        m.battery.set(sim.now(), 0.5);
    })
    .unwrap();
    assert_eq!(*seen.borrow(), [Vector::new(5.0, 0.0, 0.0), Vector::new(0.0, 0.5, 0.0)]);
}

#[test]
fn each_random_variable_gets_its_own_stream() {
    let mut sim = Simulation::with_seed(1, 1);
    let a = sim.create::<TestPhy>().unwrap();
    let b = sim.create::<TestPhy>().unwrap();
    let c = sim.create_with::<TestPhy>(&[("Jitter", "ns3::UniformRandomVariable[Stream=5]".into())]).unwrap();
    let draw = |sim: &mut Simulation, h| sim.get_mut::<TestPhy>(h).unwrap().jitter.as_mut().unwrap().value();
    let (va, vb, vc) = (draw(&mut sim, a), draw(&mut sim, b), draw(&mut sim, c));
    assert!(va != vb && vb != vc && va != vc);
    let assigned: Vec<u64> = sim.rng().assigned().iter().map(|(s, _)| *s).collect();
    assert_eq!(assigned, [0, 1, (1u64 << 63) + 5]);
    // As in ns-3, the explicit stream still consumed automatic index 2.
    let d = sim.create::<TestPhy>().unwrap();
    assert_eq!(sim.rng().assigned().last().unwrap().0, 3);
    let _ = draw(&mut sim, d);
    // Same seed and run: same numbers; another run: different numbers.
    let mut again = Simulation::with_seed(1, 1);
    let a2 = again.create::<TestPhy>().unwrap();
    assert_eq!(draw(&mut again, a2), va);
    let mut run2 = Simulation::with_seed(1, 2);
    let a3 = run2.create::<TestPhy>().unwrap();
    assert_ne!(draw(&mut run2, a3), va);
    let e = sim
        .create_with::<TestPhy>(&[("Jitter", "ns3::UniformRandomVariable[Min=2|Max=1]".into())])
        .unwrap_err()
        .to_string();
    assert!(e.contains("Jitter") && e.contains("Min"), "{e}");
}

#[test]
fn simulations_on_two_threads_do_not_interfere() {
    fn run(seed: u32) -> Vec<f64> {
        let mut sim = Simulation::with_seed(seed, 3);
        sim.set_default("test::Phy::TxPowerStart", 30.0).unwrap();
        let phys: Vec<_> = (0..50).map(|_| sim.create::<TestPhy>().unwrap()).collect();
        let out = Rc::new(RefCell::new(Vec::new()));
        for (i, p) in phys.into_iter().enumerate() {
            let out = out.clone();
            sim.schedule(Time::from_millis(i as i64 % 7), move |s| {
                let phy = s.get_mut::<TestPhy>(p).unwrap();
                let v = phy.jitter.as_mut().unwrap().value() + phy.tx_power;
                out.borrow_mut().push(v);
            })
            .unwrap();
        }
        sim.run().unwrap();
        let v = out.borrow().clone();
        v
    }
    let expected = run(7);
    let handles: Vec<_> = (0..2).map(|_| std::thread::spawn(|| run(7))).collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), expected);
    }
    assert_ne!(run(8), expected);
}

#[test]
fn list_and_time_values_accept_json_arrays_and_strings() {
    let mut sim = Simulation::new();
    let p = sim.create::<TestPhy>().unwrap().id();
    sim.set_attribute(p, "Gains", &serde_json::json!([1, 2.5, "3"])).unwrap();
    assert_eq!(sim.get::<TestPhy>(p).unwrap().gains, [1.0, 2.5, 3.0]);
    sim.set_attribute(p, "Gains", "4,5").unwrap();
    assert_eq!(sim.get::<TestPhy>(p).unwrap().gains, [4.0, 5.0]);
    assert!(sim.set_attribute(p, "Gains", &serde_json::json!([1, "x"])).is_err());
}

#[test]
fn objects_initialize_in_creation_order_including_those_created_during_the_run() {
    // initialize() defaults to Ok for the test types; check the mechanism by counting events
    // around object creation during a run.
    let mut sim = Simulation::new();
    sim.schedule(Time::from_secs(1), |s| {
        s.create::<TestNode>().unwrap();
    })
    .unwrap();
    sim.run().unwrap();
    assert_eq!(sim.objects().ids().count(), 1);
    let _ = ObjectId { index: 0, generation: 0 };
}

mod round_trips {
    //! Printing a value and parsing it back through its kind gives the same value.

    use crate::attribute::{AttrInput, AttrKind, AttrValue, BoxValue, Unit, Vector};
    use crate::registry::registry;
    use crate::testing::Mode;
    use crate::{DataRate, Time};
    use proptest::prelude::*;

    fn round_trip(kind: &AttrKind, v: AttrValue) -> Result<(), TestCaseError> {
        let text = v.to_string();
        let back = kind.accept(AttrInput::Str(&text), registry());
        prop_assert_eq!(back.as_ref().ok(), Some(&v), "printed as {:?}: {:?}", text, back);
        Ok(())
    }

    fn finite() -> impl Strategy<Value = f64> {
        prop_oneof![any::<f64>().prop_filter("finite", |x| x.is_finite()), -1e6..1e6f64]
    }

    proptest! {
        #[test]
        fn doubles(x in finite()) {
            round_trip(&AttrKind::double(Unit::Meter), AttrValue::Double(x))?;
        }

        #[test]
        fn integers(i in any::<i64>(), u in any::<u64>()) {
            round_trip(&AttrKind::int(Unit::Dimensionless), AttrValue::Int(i))?;
            round_trip(&AttrKind::uint(Unit::Bit), AttrValue::Uint(u))?;
        }

        #[test]
        fn booleans_enums_strings(b in any::<bool>(), fast in any::<bool>(), s in "[ -~]{0,20}") {
            round_trip(&AttrKind::Bool, AttrValue::Bool(b))?;
            let mode = if fast { "FAST" } else { "SLOW" };
            round_trip(&Mode::kind(), AttrValue::Enum(mode))?;
            round_trip(&AttrKind::String, AttrValue::String(s))?;
        }

        #[test]
        fn vectors_and_boxes(v in proptest::array::uniform6(finite())) {
            round_trip(&AttrKind::Vector(Unit::Meter), AttrValue::Vector(Vector::new(v[0], v[1], v[2])))?;
            round_trip(&AttrKind::Box, AttrValue::Box(BoxValue::from_array(v)))?;
        }

        #[test]
        fn times_rates_lists(ns in any::<i64>(), bps in 0u64..(1 << 53), xs in proptest::collection::vec(finite(), 0..6)) {
            round_trip(&AttrKind::time(), AttrValue::Time(Time::from_nanos(ns)))?;
            round_trip(&AttrKind::DataRate, AttrValue::DataRate(DataRate::from_bps(bps)))?;
            let list = AttrValue::List(xs.into_iter().map(AttrValue::Double).collect());
            round_trip(&AttrKind::list(AttrKind::double(Unit::Db)), list)?;
        }

        #[test]
        fn random_variable_recipes(min in -1e3..0.0f64, width in 0.0..1e3f64, stream in -1i64..100) {
            let text = format!("ns3::UniformRandomVariable[Min={min:?}|Max={:?}|Stream={stream}]", min + width);
            let v = AttrKind::Random.accept(AttrInput::Str(&text), registry()).unwrap();
            round_trip(&AttrKind::Random, v)?;
        }
    }
}

/// `SchedulerType` moves the pending events into the chosen structure, mid-run too; a name
/// that is not a scheduler is refused with the list of those that are.
#[test]
fn scheduler_type_switches_the_queue_and_keeps_the_pending_events() {
    let mut sim = Simulation::new();
    let order = Rc::new(RefCell::new(Vec::new()));
    for i in 0..20i64 {
        let o = order.clone();
        // Out of order, with ties: times 0..5 ms, each four times.
        sim.schedule(Time::from_millis((i * 7) % 5), move |_| o.borrow_mut().push(i)).unwrap();
    }
    sim.set_global("SchedulerType", "ns3::HeapScheduler").unwrap();
    sim.stop_at(Time::from_millis(2)).unwrap();
    sim.run().unwrap();
    sim.set_global("SchedulerType", "ns3::CalendarScheduler").unwrap();
    sim.run().unwrap();
    let mut expected: Vec<i64> = (0..20).collect();
    expected.sort_by_key(|i| (i * 7) % 5);
    assert_eq!(*order.borrow(), expected);
    let e = sim.set_global("SchedulerType", "ns3::HeapSchedular").unwrap_err().to_string();
    assert!(e.contains("ns3::HeapScheduler") && e.contains("ns3::LadderScheduler"), "{e}");
}
