//! `simple_wifi.json` against the reference's outputs of the same file
//! (`../shared/iodsim-reference-results/simple_wifi`): the routing tables byte for byte, the
//! RSSI the ZSP reports, the element structure of `summary.xml`, the first telemetry line of
//! the ASCII trace, the frames of the ZSP's radiotap capture counted by kind and its
//! association exchanges frame by frame.
//!
//! Tolerances: beacons and the other management frames must match exactly (AP beacons every
//! 102.4 ms, one association per drone); UDP data frames within 2 % (the reference's shared
//! random stream delays association by a few beacons; the telemetry is the same); ACKs within
//! 3 %. ARP and ICMP differ by a handful of frames (ARP cache timing; an ICMP unreachable after
//! the reference's server stops) and are not compared.

use iodsim_scenarios::run::{run, RunOptions};
use iodsim_scenarios::scenario::{load, Options};
use std::path::{Path, PathBuf};

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/iodsim-reference-results/simple_wifi")
}

/// The values of tshark `fields` (tab-separated) of the frames of `file` that match `filter`.
fn fields(file: &Path, filter: &str, fields: &[&str]) -> Vec<String> {
    let mut cmd = std::process::Command::new("tshark");
    cmd.arg("-r").arg(file).args(["-Y", filter, "-T", "fields"]);
    for f in fields {
        cmd.args(["-e", f]);
    }
    let out = cmd.output().expect("tshark runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).lines().map(str::to_owned).collect()
}

fn count(file: &Path, filter: &str) -> usize {
    fields(file, filter, &["frame.number"]).len()
}

/// Every (element path, attribute names) of an XML document, e.g. `simulation/ZSPs/ZSP/NetDevices`,
/// read by an XML parser (which also checks that the document is well formed and every text
/// and attribute value unescapes).
fn element_paths(xml: &str) -> std::collections::BTreeSet<(String, Vec<String>)> {
    use quick_xml::events::{BytesStart, Event};
    let mut out = std::collections::BTreeSet::new();
    let mut stack: Vec<String> = Vec::new();
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut element = |e: &BytesStart, stack: &[String]| {
        let name = String::from_utf8(e.name().as_ref().to_vec()).expect("UTF-8 name");
        let mut attrs: Vec<String> = e
            .attributes()
            .map(|a| {
                let a = a.expect("well-formed attribute");
                a.unescape_value().expect("attribute value unescapes");
                String::from_utf8(a.key.as_ref().to_vec()).expect("UTF-8 attribute name")
            })
            .collect();
        attrs.sort();
        let path = stack.iter().chain(std::iter::once(&name)).cloned().collect::<Vec<_>>().join("/");
        out.insert((path, attrs));
        name
    };
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) => {
                let name = element(&e, &stack);
                stack.push(name);
            }
            Event::Empty(e) => {
                element(&e, &stack);
            }
            Event::End(e) => {
                assert_eq!(
                    stack.pop().as_deref().map(str::as_bytes),
                    Some(e.name().as_ref()),
                    "balanced tags"
                );
            }
            Event::Text(t) => {
                t.unescape().expect("text unescapes");
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert!(stack.is_empty(), "every element closed");
    out
}

#[test]
fn simple_wifi_matches_the_reference_routing_and_frame_counts() {
    let reference = reference_dir();
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/iodsim-scenarios/simple_wifi.json");
    if !reference.exists() || !scenario.exists() {
        eprintln!("skipped: the shared reference results are not here");
        return;
    }
    let dir = iodsim_tests::ScratchDir::new("ref-wifi");
    let mut s = load(&scenario, Options::default()).unwrap_or_else(|e| panic!("{e}"));
    let options =
        RunOptions { results_dir: Some(dir.to_path_buf()), progress: false, ..RunOptions::default() };
    let summary = run(&mut s, &options).unwrap();
    let ours = std::fs::read_to_string(summary.results.join("ipv4-routing-tables.txt")).unwrap();
    let theirs = std::fs::read_to_string(reference.join("raw/ipv4-routing-tables.txt")).unwrap();
    assert_eq!(ours, theirs, "routing tables");
    // RSSI at the ZSP: the reference reports 10·ln(P/1 mW); in dBm its first sample from each
    // drone must equal ours (the same Friis power at the same starting positions) to 0.01 dB.
    let ours = std::fs::read_to_string(summary.results.join("rssi.csv")).unwrap();
    let theirs = std::fs::read_to_string(reference.join("report_rssi.csv")).unwrap();
    for mac in ["00:00:00:00:00:01", "00:00:00:00:00:02"] {
        let first = |text: &str, entity: &str, scale: f64| -> f64 {
            let line = text.lines().find(|l| l.starts_with(entity) && l.contains(mac)).expect("a sample");
            line.rsplit(',').next().unwrap().parse::<f64>().unwrap() * scale
        };
        let (a, b) = (first(&ours, "zsp0", 1.0), first(&theirs, "ZSP", 1.0 / std::f64::consts::LN_10));
        assert!((a - b).abs() < 0.01, "RSSI from {mac}: {a} dBm here, {b} dBm in the reference");
    }
    // summary.xml: the same elements at the same places with the same attributes.
    let ours = std::fs::read_to_string(summary.results.join("summary.xml")).unwrap();
    let theirs = std::fs::read_to_string(reference.join("summary.xml")).unwrap();
    let (a, b) = (element_paths(&ours), element_paths(&theirs));
    let missing: Vec<_> = b.difference(&a).collect();
    let extra: Vec<_> = a.difference(&b).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "summary.xml structure: missing {missing:?}, extra {extra:?}"
    );
    // The Wi-Fi ASCII trace: the drone's first telemetry transmission is the reference's line.
    let ours = std::fs::read_to_string(summary.results.join("wifi-phy-0-drones-host-0-0.log")).unwrap();
    let gz = reference.join("raw/wifi-phy-0-drones-host-0-0.log.gz");
    if let Ok(out) = std::process::Command::new("gzip").arg("-dc").arg(&gz).output() {
        let theirs = String::from_utf8_lossy(&out.stdout);
        let first_udp = |text: &str| {
            text.lines().find(|l| l.starts_with("t ") && l.contains("UdpHeader")).map(str::to_owned)
        };
        // The same line, sent within one slot of the reference's instant: an EDCA frame queued on
        // an idle medium goes at the next slot boundary, whose phase follows the last busy
        // period (a beacon at a random instant, drawn from other streams here).
        let (a, b) =
            (first_udp(&ours).expect("a UDP line here"), first_udp(&theirs).expect("a UDP line there"));
        let split = |l: &str| {
            let mut parts = l.splitn(3, ' ');
            let (_, t, rest) = (parts.next(), parts.next().unwrap_or("0"), parts.next().unwrap_or(""));
            (t.parse::<f64>().unwrap_or(f64::NAN), rest.to_string())
        };
        let ((ta, ra), (tb, rb)) = (split(&a), split(&b));
        assert_eq!(ra, rb, "first UDP transmission line");
        assert!((ta - tb).abs() <= 9.1e-6 + 5e-6, "first UDP transmission at {ta} s here, {tb} s there");
        // The management bodies, as ns-3 prints them: every element of the beacons and the
        // association frames, the AP's basic rates starred, none in a station's request.
        let (a, b) = (management_bodies(&ours), management_bodies(&theirs));
        assert_eq!(a.len(), 4, "a beacon, a request and two responses (AIDs 1 and 2): {a:#?}");
        assert_eq!(a, b, "management bodies");
    }
    if !crate::tshark::available("the reference frame counts") {
        return;
    }
    let (a, b) = (
        summary.results.join("wifi-phy-0-ZSPs-host-2-0.pcap"),
        reference.join("raw/wifi-phy-0-ZSPs-host-2-0.pcap"),
    );
    let within = |filter: &str, tolerance: f64| {
        let (x, y) = (count(&a, filter), count(&b, filter));
        assert!(y > 0, "{filter}: the reference has none");
        let rel = (x as f64 - y as f64).abs() / y as f64;
        assert!(rel <= tolerance, "{filter}: {x} frames here, {y} in the reference");
    };
    within("wlan.fc.type_subtype == 0x0008", 0.0);
    within("wlan.fc.type == 0", 0.0);
    within("udp", 0.02);
    within("wlan.fc.type_subtype == 0x001d", 0.03);
    within("wlan.fc.type_subtype == 0x001e", 0.0);
    // The association exchanges in their TXOPs, frame by frame: request (Duration/ID the rest
    // of AC_VO's 2080 us TXOP), ACK (what is left after it), CF-End; then the response's.
    let exchange = "wlan.fc.type_subtype <= 1 || wlan.fc.type_subtype == 0x001e \
                    || (wlan.fc.type_subtype == 0x001d && wlan.duration > 0)";
    let frames = |f: &Path| fields(f, exchange, &["wlan.fc.type_subtype", "wlan.duration", "wlan.ra"]);
    assert_eq!(frames(&a), frames(&b), "the association exchanges");
}

/// The distinct management bodies the lines of an ASCII trace print (from the body's header
/// class to the end of the line).
fn management_bodies(text: &str) -> std::collections::BTreeSet<String> {
    text.lines().filter_map(|l| l.find("ns3::Mgt").map(|at| l[at..].trim_end().to_owned())).collect()
}
