//! IoD-Sim's shared scenario files: read unmodified; today every problem reported must be a
//! capability iodsim does not have yet (radios, applications), never a misreading.

use iodsim_scenarios::scenario::{build, jsonc, load, Options};
use std::path::{Path, PathBuf};

fn shared_scenarios() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/iodsim-scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| {
            d.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|e| e == "json")).collect()
        })
        .unwrap_or_default();
    files.sort();
    if files.is_empty() {
        eprintln!("skipped: no scenario files in {}", dir.display());
    }
    files
}

#[test]
fn shared_scenarios_fail_only_on_capabilities_not_built_yet() {
    for file in shared_scenarios() {
        let errors = match load(&file, Options::default()) {
            Ok(_) => continue,
            Err(e) => e,
        };
        let misread: Vec<String> = errors
            .items
            .iter()
            .filter(|d| !d.message.contains("not supported yet"))
            .map(|d| format!("{} {}: {}", file.display(), d.pointer, d.message))
            .collect();
        assert!(misread.is_empty(), "unexpected problems:\n{}", misread.join("\n"));
    }
}

/// The world, drones, mobility, mechanics, battery and peripherals of a shared file build when
/// its network parts are removed: proof that those parts are read as the reference reads them.
#[test]
fn paper_s1_without_radios_builds_drones_batteries_and_peripherals() {
    let Some(file) = shared_scenarios().into_iter().find(|f| f.ends_with("paper_s1.json")) else { return };
    let mut doc = jsonc::parse(&std::fs::read_to_string(&file).unwrap()).unwrap();
    strip_network(&mut doc);
    let mut s = build(&doc, &file, Options::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((s.drones.len(), s.zsps.len(), s.remotes.len()), (3, 1, 0));
    let mass = s.sim.config().get("/DroneList/*/$ns3::Drone/Mass").unwrap();
    assert!(mass.iter().all(|(_, v)| v.to_string() == "0.75"), "{mass:?}");
    let states =
        s.sim.config().get("/DroneList/0/$ns3::DronePeripheralContainer/PeripheralList/*/State").unwrap();
    assert!(!states.is_empty());
    let energy = s
        .sim
        .config()
        .get("/DroneList/0/$ns3::energy::LiIonEnergySource/LiIonEnergySourceInitialEnergyJ")
        .unwrap();
    assert_eq!(energy.len(), 1);
    s.sim.run().unwrap();
    assert_eq!(s.sim.now(), s.duration);
}

fn strip_network(doc: &mut serde_json::Value) {
    for key in ["phyLayer", "macLayer", "networkLayer"] {
        doc[key] = serde_json::json!([]);
    }
    for group in ["drones", "ZSPs", "nodes", "remotes"] {
        if let Some(list) = doc.get_mut(group).and_then(|g| g.as_array_mut()) {
            for e in list {
                e["netDevices"] = serde_json::json!([]);
                e["applications"] = serde_json::json!([]);
            }
        }
    }
    if let Some(cfg) = doc.get_mut("staticNs3Config").and_then(|c| c.as_array_mut()) {
        cfg.retain(|c| {
            !c["name"].as_str().unwrap_or("").contains("Wifi")
                && !c["name"].as_str().unwrap_or("").contains("Tcp")
                && !c["name"].as_str().unwrap_or("").contains("Lte")
        });
    }
}

#[test]
fn errors_name_the_json_pointer_the_value_and_what_was_expected() {
    let doc = jsonc::parse(
        r#"{
        "name": "t", "resultsPath": "r/", "duration": "soon",
        "phyLayer": [], "macLayer": [],
        "world": {"regionsOfInterest": [[0, 1, 2]], "buildings": [{"boundaries": [0,1,0,1,0,1], "walls": "glass"}]},
        "drones": [{
            "mobilityModel": {"name": "ns3::ConstantAccelerationDroneMobilityModel",
                "attributes": [{"name": "MaxSpeed", "value": "fast"}, {"name": "MaxSped", "value": 3}]},
            "mechanics": {"name": "ns3::Drone", "attributes": [{"name": "Mass", "value": -1}]},
            "battery": {"name": "ns3::energy::LiIonEnergySorce", "attributes": []},
            "peripherals": [{"name": "ns3::DronePeripheral", "attributes": [{"name": "PowerConsumption", "value": [1]}]}]
        }],
        "drone": []
    }"#,
    )
    .unwrap();
    let e = build(&doc, Path::new("t.json"), Options::default()).err().unwrap();
    let at = |p: &str| {
        e.items
            .iter()
            .find(|d| d.pointer == p)
            .map(|d| d.message.clone())
            .unwrap_or_else(|| panic!("no error at {p}: {e}"))
    };
    assert!(at("/duration").contains("expected a number, got \"soon\""));
    assert!(at("/world/regionsOfInterest/0").contains("6 numbers"));
    assert!(at("/world/buildings/0/walls").contains("glass"));
    assert!(
        at("/drones/0/mobilityModel/attributes/0/value").contains("MaxSpeed")
            && at("/drones/0/mobilityModel/attributes/0/value").contains("\"fast\"")
    );
    assert!(at("/drones/0/mobilityModel/attributes/1/name").contains("did you mean \"MaxSpeed\""));
    assert!(at("/drones/0/mechanics/attributes/0/value").contains(">= 0 kg"));
    assert!(at("/drones/0/battery/name").contains("did you mean \"ns3::energy::LiIonEnergySource\""));
    assert!(at("/drones/0/peripherals/0/attributes/0/value").contains("at least 3"));
    assert!(at("/drone").contains("did you mean \"drones\""));
    assert!(e.to_string().starts_with("t.json: "), "{e}");
}

/// A station-manager mode the standard lacks is one error, at the macLayer attribute that set
/// it, or (set by staticNs3Config) at the first device that got it; not one more per device.
#[test]
fn a_bad_wifi_mode_is_reported_once() {
    let Some(file) = shared_scenarios().into_iter().find(|f| f.ends_with("paper_s1.json")) else { return };
    let text = std::fs::read_to_string(&file).unwrap();
    let data_mode = text.find("\"name\": \"DataMode\"").unwrap();
    let in_layer = data_mode + text[data_mode..].find("\"DsssRate1Mbps\"").unwrap();
    let in_static = text.find("\"DsssRate1Mbps\"").unwrap();
    assert!(in_static < in_layer, "staticNs3Config comes first in the file");
    for (at, pointer) in [
        (in_layer, "/macLayer/0/remoteStationManager/attributes/0/value"),
        (in_static, "/drones/0/netDevices/0"),
    ] {
        let bad = format!("{}\"VhtMcs7\"{}", &text[..at], &text[at + "\"DsssRate1Mbps\"".len()..]);
        let e = build(&jsonc::parse(&bad).unwrap(), &file, Options::default()).err().unwrap();
        let modes: Vec<_> = e.items.iter().filter(|d| d.message.contains("VhtMcs7")).collect();
        assert_eq!(modes.len(), 1, "{e}");
        assert_eq!(modes[0].pointer, pointer, "{e}");
    }
}

/// `paper_s1.json` unmodified: the three drones associate with the ZSP's AP over 802.11n at
/// 2.4 GHz (DSSS 1 Mb/s), find the telemetry server by broadcast HELLO, and stream UPDATEs to it
/// every 0.3 s until the end (the paper's behaviour; the reference, with its shared random
/// stream and its default StopTime, sends none).
#[test]
fn paper_s1_runs_unmodified_and_the_drones_stream_telemetry() {
    use iodsim_models::applications::DroneClientApplication;
    let Some(file) = shared_scenarios().into_iter().find(|f| f.ends_with("paper_s1.json")) else { return };
    let mut s = load(&file, Options::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.wifi_devices.len(), 4);
    let assoc = s.sim.config().get("/NodeList/*/DeviceList/0/$ns3::WifiNetDevice/Mac/Ssid").unwrap();
    assert!(assoc.iter().all(|(_, v)| v.to_string() == "wifi-default"), "{assoc:?}");
    // staticNs3Config reached every station manager through the interface's attributes.
    let base = "/NodeList/*/DeviceList/0/$ns3::WifiNetDevice";
    let rts = s.sim.config().get(&format!("{base}/RemoteStationManager/RtsCtsThreshold")).unwrap();
    assert!(rts.len() == 4 && rts.iter().all(|(_, v)| v.to_string() == "2200"), "{rts:?}");
    let nonunicast = s.sim.config().get(&format!("{base}/RemoteStationManager/NonUnicastMode")).unwrap();
    assert!(nonunicast.iter().all(|(_, v)| v.to_string() == "DsssRate1Mbps"), "{nonunicast:?}");
    // The PHY is configured by path as in ns-3.
    s.sim.config().set(&format!("{base}/Phy/TxPowerStart"), "18.0").unwrap();
    let power = s.sim.config().get(&format!("{base}/Phy/TxPowerStart")).unwrap();
    assert!(
        power.iter().all(|(_, v)| matches!(v, iodsim_core::attribute::AttrValue::Double(p) if *p == 18.0)),
        "{power:?}"
    );
    s.sim.config().set(&format!("{base}/Phy/TxPowerEnd"), "18.0").unwrap();
    s.sim.run().unwrap();
    assert_eq!(s.sim.now(), s.duration);
    for &drone in &s.drones {
        let node = s.sim.get_as::<iodsim_models::Node>(drone).unwrap();
        let app = node.applications()[0];
        let c = s.sim.get::<DroneClientApplication>(app).unwrap();
        let connected = c.connected_at().expect("the drone found the server").as_secs_f64();
        assert!(connected < 2.0, "connected at {connected} s");
        // UPDATEs every 0.3 s from connection to the end (51 s), nearly all acknowledged.
        let expected = ((51.0 - connected) / 0.3) as u64;
        assert!(c.updates_sent() + 2 >= expected, "{} updates, expected about {expected}", c.updates_sent());
        assert!(
            c.update_acks() as f64 >= 0.95 * c.updates_sent() as f64,
            "{} of {} acknowledged",
            c.update_acks(),
            c.updates_sent()
        );
    }
}

/// `test_periphstream-wifi.json` unmodified: the drone's TCP stub client connects to the ZSP's
/// echo server over Wi-Fi and streams a 112-byte PDU (12-byte header, 100-byte payload) every
/// second from 1 s until the end (100 s), which the server echoes (the reference's stub client
/// never starts and its server listens on loopback only).
#[test]
fn test_periphstream_wifi_streams_over_tcp_and_the_server_echoes() {
    use iodsim_models::applications::{TcpEchoServerApplication, TcpStubClientApplication};
    let Some(file) = shared_scenarios().into_iter().find(|f| f.ends_with("test_periphstream-wifi.json"))
    else {
        return;
    };
    let mut s = load(&file, Options::default()).unwrap_or_else(|e| panic!("{e}"));
    s.sim.run().unwrap();
    let app_of = |s: &iodsim_scenarios::scenario::Scenario, node| {
        s.sim.get_as::<iodsim_models::Node>(node).unwrap().applications()[0]
    };
    let client = s.sim.get::<TcpStubClientApplication>(app_of(&s, s.drones[0])).unwrap();
    let server = s.sim.get::<TcpEchoServerApplication>(app_of(&s, s.zsps[0])).unwrap();
    assert!(client.is_connected());
    // One PDU a second from about 1 s to 100 s.
    assert!((97..=100).contains(&client.sent_pdus()), "{} PDUs", client.sent_pdus());
    assert!(server.received_bytes() >= 97 * 112, "{} bytes at the server", server.received_bytes());
}

/// iodsim's own `scenarios/telemetry_to_remote.json`: the Wi-Fi network's gateway (the ZSP)
/// joins the backbone with the remote, which receives the drone's telemetry through it.
#[test]
fn telemetry_reaches_a_remote_through_the_wifi_gateway_and_the_backbone() {
    use iodsim_models::applications::{DroneClientApplication, DroneServerApplication};
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/telemetry_to_remote.json");
    let mut s = load(&file, Options::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.backbone.len(), 2, "the remote and the ZSP (the gateway) on the bus");
    s.sim.run().unwrap();
    let app = |s: &iodsim_scenarios::scenario::Scenario, node| {
        s.sim.get_as::<iodsim_models::Node>(node).unwrap().applications()[0]
    };
    let client = s.sim.get::<DroneClientApplication>(app(&s, s.drones[0])).unwrap();
    assert_eq!(client.server().map(|a| a.to_string()).as_deref(), Some("200.0.0.1"));
    assert!(client.connected_at().unwrap() < iodsim_core::Time::from_secs(2));
    assert!(
        client.updates_sent() >= 36 && client.update_acks() == client.updates_sent(),
        "{} sent, {} acknowledged",
        client.updates_sent(),
        client.update_acks()
    );
    let _ = s.sim.get::<DroneServerApplication>(app(&s, s.remotes[0])).unwrap();
}

/// The Wi-Fi files of the acceptance list run unmodified to the end and leave complete results;
/// every drone running the telemetry client connects within 2 s of its start and gets more than
/// 95 % of the UPDATEs it sent while the server was running acknowledged.
#[test]
fn the_wifi_scenario_files_run_unmodified_and_telemetry_flows() {
    use iodsim_models::applications::DroneClientApplication;
    use iodsim_scenarios::run::{run, RunOptions};
    let names = [
        "paper_simple.json",
        "paper_s1.json",
        "simple_wifi.json",
        "simple_wifi-ofdm.json",
        "simple_wifi-threelog_pathloss.json",
        "simple_peripherals.json",
        "test_periphstream-wifi.json",
    ];
    let files = shared_scenarios();
    let dir = iodsim_tests::ScratchDir::new("acceptance");
    for name in names {
        let Some(file) = files.iter().find(|f| f.ends_with(name)) else { continue };
        let mut s = load(file, Options::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        // Checked after the run: the clients of the drones.
        let clients: Vec<_> = s
            .drones
            .iter()
            .flat_map(|&d| s.sim.get_as::<iodsim_models::Node>(d).unwrap().applications().to_vec())
            .filter(|&a| s.sim.get::<DroneClientApplication>(a).is_ok())
            .collect();
        let log_on_file = s.log_on_file;
        let duration = s.duration;
        let telemetry = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
        let t = telemetry.clone();
        let probe = clients.clone();
        // UPDATEs can be acknowledged only while the server runs (simple_wifi-ofdm stops it at
        // 99 s of 300).
        let server_stop = s
            .zsps
            .iter()
            .flat_map(|&z| s.sim.get_as::<iodsim_models::Node>(z).unwrap().applications().to_vec())
            .find_map(|a| {
                s.sim.get_as::<dyn iodsim_models::applications::Application>(a).ok().map(|x| x.app().stop)
            })
            .unwrap_or(iodsim_core::Time::MAX);
        // Just before the stop (an event scheduled now at the stop instant would not run).
        s.sim
            .schedule_at(duration - iodsim_core::Time::from_nanos(1), move |sim| {
                for &c in &probe {
                    let a = sim.get::<DroneClientApplication>(c).unwrap();
                    let app = sim.get_as::<dyn iodsim_models::applications::Application>(c).unwrap().app();
                    let end = app.stop.min(server_stop).min(sim.now());
                    let interval = match sim.attribute(c, "TransmissionInterval").unwrap() {
                        iodsim_core::attribute::AttrValue::Time(t) => t,
                        iodsim_core::attribute::AttrValue::Double(s) => iodsim_core::Time::from_secs_f64(s),
                        other => panic!("{other:?}"),
                    };
                    let answerable = a
                        .connected_at()
                        .map_or(0, |c| ((end - c).as_secs_f64() / interval.as_secs_f64()) as u64);
                    t.borrow_mut().push((
                        app.start,
                        a.connected_at(),
                        a.updates_sent().min(answerable),
                        a.update_acks(),
                    ));
                }
            })
            .unwrap();
        let options =
            RunOptions { results_dir: Some(dir.to_path_buf()), progress: false, ..RunOptions::default() };
        let summary = run(&mut s, &options).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!((summary.simulated_seconds - duration.as_secs_f64()).abs() < 1e-9, "{name} ran to its end");
        assert!(summary.results.join("progress.log").exists(), "{name}");
        assert_eq!(summary.results.join("summary.xml").exists(), log_on_file, "{name}");
        let leftovers: Vec<_> = std::fs::read_dir(&summary.results)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().ends_with(".partial"))
            .collect();
        assert!(leftovers.is_empty(), "{name}: unfinished files {leftovers:?}");
        if name == "test_periphstream-wifi.json" {
            let csv = std::fs::read_to_string(summary.results.join("app_packets.csv")).unwrap();
            let sent = csv.lines().filter(|l| l.contains("TcpStubClientApplication,Tx,")).count();
            let echoed = csv.lines().filter(|l| l.contains("TcpEchoServerApplication,Rx,")).count();
            assert!(
                sent >= 97 && echoed >= 97,
                "{name}: {sent} PDUs sent, {echoed} received in app_packets.csv"
            );
        }
        assert_eq!(telemetry.borrow().len(), clients.len(), "{name}: the probe ran");
        for &(start, connected, updates, acks) in telemetry.borrow().iter() {
            let connected = connected.unwrap_or_else(|| panic!("{name}: a drone never connected"));
            assert!(
                connected - start < iodsim_core::Time::from_secs(2),
                "{name}: connected at {connected} after starting at {start}"
            );
            assert!(
                updates > 0 && acks as f64 > 0.95 * updates as f64,
                "{name}: {acks} of {updates} UPDATEs acknowledged"
            );
        }
    }
}
