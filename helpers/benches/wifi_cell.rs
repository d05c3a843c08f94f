//! One Wi-Fi cell under load (`iodsim_helpers::wifi_cell`), with the options and printout of its
//! ns-3 twin `docs/ns3-comparison/wifi_cell.cc`, so that the two can be run side by side:
//! `cargo bench -p iodsim-helpers --bench wifi_cell -- --standard=80211b --n=10`.
//! Options: --standard 80211a|80211b|80211g|80211n-2.4|80211n-5|80211ac|80211ax-5|80211ax-2.4,
//! --width, --manager constant|ideal|minstrel|minstrelht, --mode, --n, --distance, --rate, --size, --rts,
//! --loss friis|logdistance, --frequency, --maxdelay, --start, --stop, --run; `--runs=K` repeats runs 1..=K and prints the
//! mean of each figure. `--diag=1` also prints, from the start of the window, the frames each
//! side sent and received and the PHY's drops by side, frame type and reason, summed over the
//! runs (the same lines as `wifi_cell.cc --diag=1`).

use iodsim_core::{Simulation, Time};
use iodsim_helpers::wifi_cell::{CellReport, Loss, RateControl, WifiCell};
use iodsim_models::network::Packet;
use iodsim_models::wifi::frame::{FrameKind, WifiMacHeader};
use iodsim_models::wifi::phy::{MonitorInfo, PhyDropReason};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::rc::Rc;

fn standard(name: &str) -> &'static str {
    match name {
        "80211a" => "802.11a",
        "80211b" => "802.11b",
        "80211g" => "802.11g",
        "80211n-2.4" => "802.11n-2.4GHz",
        "80211n-5" => "802.11n-5GHz",
        "80211ac" => "802.11ac",
        "80211ax-5" => "802.11ax-5GHz",
        "80211ax-2.4" => "802.11ax-2.4GHz",
        other => panic!("unknown --standard {other}"),
    }
}

fn main() {
    let args: BTreeMap<String, String> = std::env::args()
        .skip(1)
        .filter_map(|a| {
            a.strip_prefix("--").and_then(|a| a.split_once('=')).map(|(k, v)| (k.into(), v.into()))
        })
        .collect();
    let get = |k: &str| args.get(k).map(String::as_str);
    let num = |k: &str, d: f64| get(k).map_or(d, |v| v.parse().unwrap_or_else(|_| panic!("--{k}={v}")));
    let mut cell = WifiCell::new(standard(get("standard").unwrap_or("80211b")).parse().expect("a standard"));
    cell.width_mhz = num("width", 0.0) as u16;
    cell.rate_control = match get("manager").unwrap_or("constant") {
        "ideal" => RateControl::Ideal,
        "minstrel" => RateControl::Minstrel,
        "minstrelht" => RateControl::MinstrelHt,
        _ => RateControl::Constant(get("mode").unwrap_or("DsssRate1Mbps").into()),
    };
    cell.stations = num("n", 1.0) as usize;
    cell.distance_m = num("distance", 10.0);
    cell.offered_bps = num("rate", 1.65e6);
    cell.payload = num("size", 1000.0) as usize;
    cell.rts_threshold = num("rts", 65535.0) as u32;
    cell.loss = if get("loss") == Some("friis") { Loss::Friis } else { Loss::LogDistance };
    cell.frequency_hz = num("frequency", 0.0);
    cell.max_queue_delay_ms = num("maxdelay", 500.0);
    cell.start_s = num("start", 2.0);
    cell.stop_s = num("stop", 6.0);
    let first = num("run", 1.0) as u64;
    let runs = num("runs", 1.0) as u64;
    let diag: Rc<RefCell<BTreeMap<String, u64>>> = Rc::default();
    let reports: Vec<CellReport> = (first..first + runs)
        .map(|run| {
            let mut sim = Simulation::with_seed(1, run);
            let counts = cell.build(&mut sim).expect("the cell builds");
            if get("diag") == Some("1") {
                count_frames(&mut sim, Time::from_secs_f64(cell.start_s), &diag);
            }
            sim.run().expect("run");
            counts.report(&cell)
        })
        .collect();
    for (k, v) in diag.borrow().iter() {
        println!("{k}: {v}");
    }
    if runs == 1 {
        print!("{}", reports[0]);
        return;
    }
    let mean = |f: &dyn Fn(&CellReport) -> f64| reports.iter().map(f).sum::<f64>() / runs as f64;
    println!("goodput_mbps {}", mean(&|r| r.goodput_mbps));
    println!("attempts {}", mean(&|r| r.attempts as f64));
    println!("received {}", mean(&|r| r.received as f64));
    println!("collision_probability {}", mean(&|r| r.collision_probability()));
}

/// Counts, from `from` on, the frames every PHY sends and receives and the signals it drops,
/// by side (AP or station), frame type and drop reason.
fn count_frames(sim: &mut Simulation, from: Time, diag: &Rc<RefCell<BTreeMap<String, u64>>>) {
    fn side(path: &str) -> &'static str {
        if path.starts_with("/NodeList/0/") {
            "ap"
        } else {
            "sta"
        }
    }
    fn kind(p: &Packet) -> String {
        p.peek_header::<WifiMacHeader>().map_or("Other".into(), |h| match h.kind {
            FrameKind::Ack => "Ack".into(),
            FrameKind::Beacon => "Beacon".into(),
            k if k.is_data() => "Data".into(),
            _ => "Other".into(),
        })
    }
    let phys = "/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Phy";
    let mut config = sim.config();
    let d = Rc::clone(diag);
    let add = move |t: Time, key: String| {
        if t >= from {
            *d.borrow_mut().entry(key).or_default() += 1;
        }
    };
    let a = add.clone();
    config
        .connect(&format!("{phys}/PhyRxDrop"), move |path: &str, t, (p, why): &(Packet, PhyDropReason)| {
            a(t, format!("drop {} {} {why}", side(path), kind(p)))
        })
        .expect("the drop trace");
    let a = add.clone();
    config
        .connect(&format!("{phys}/MonitorSnifferTx"), move |path: &str, t, m: &MonitorInfo| {
            a(t, format!("tx {} {}", side(path), kind(&m.packet)))
        })
        .expect("the transmit trace");
    config
        .connect(&format!("{phys}/MonitorSnifferRx"), move |path: &str, t, m: &MonitorInfo| {
            add(t, format!("rx {} {}", side(path), kind(&m.packet)))
        })
        .expect("the receive trace");
}
