//! The association storm (`iodsim_helpers::wifi_cell::AssociationStorm`) with the options and
//! printout of its ns-3 twin `docs/ns3-comparison/wifi_assoc.cc`:
//! `cargo bench -p iodsim-helpers --bench wifi_assoc -- --n=30 --run=1`. Options: --n, --distance,
//! --stop, --run; `--runs=K` runs 1..=K and prints one line per run; `--verbose=1` prints every
//! association request and response sent (time, node, kind, retry bit).

use iodsim_helpers::wifi_cell::AssociationStorm;
use std::collections::BTreeMap;

fn main() {
    let args: BTreeMap<String, String> = std::env::args()
        .skip(1)
        .filter_map(|a| {
            a.strip_prefix("--").and_then(|a| a.split_once('=')).map(|(k, v)| (k.into(), v.into()))
        })
        .collect();
    let num = |k: &str, d: f64| args.get(k).map_or(d, |v| v.parse().unwrap_or_else(|_| panic!("--{k}={v}")));
    let storm = AssociationStorm {
        stations: num("n", 30.0) as usize,
        distance_m: num("distance", 10.0),
        stop_s: num("stop", 5.0),
    };
    let first = num("run", 1.0) as u64;
    let runs = num("runs", 1.0) as u64;
    let verbose = num("verbose", 0.0) > 0.0;
    for run in first..first + runs {
        let mut sim = iodsim_core::Simulation::with_seed(1, run);
        let counts = storm.build(&mut sim).expect("the storm builds");
        if verbose {
            sim.config()
                .connect(
                    "/NodeList/*/DeviceList/*/$ns3::WifiNetDevice/Phy/MonitorSnifferTx",
                    |path: &str, t: iodsim_core::Time, m: &iodsim_models::wifi::MonitorInfo| {
                        if let Ok(h) = m.packet.peek_header::<iodsim_models::wifi::WifiMacHeader>() {
                            let node = path.split('/').nth(2).unwrap_or("?");
                            if h.kind.is_management() || h.kind.is_data() {
                                println!("{t} node {node} {:?} retry {}", h.kind, h.retry);
                            }
                        }
                    },
                )
                .expect("connect");
        }
        sim.run().expect("run");
        let report = counts.borrow().0.clone();
        if runs == 1 {
            print!("{report}");
        } else {
            println!("run {run} {}", report.to_string().replace('\n', " "));
        }
    }
}
