//! One LTE cell (`iodsim_helpers::lte_cell::LteCell`) with the options and printout of its ns-3
//! twin `docs/ns3-comparison/lte_cell.cc`:
//! `cargo bench -p iodsim-helpers --bench lte_cell -- --ues=10 --distance=1000 --stop=10`.
//! Options: --ues, --distance (m), --scheduler (ns3::PfFfMacScheduler), --start and --stop (s:
//! the measurement window; the simulation ends at --stop), --srs (SrsPeriodicity, 40), --run.
//! Prints the RLC bytes received per UE in each direction, the events and the wall time.

use iodsim_core::{Simulation, Time};
use iodsim_helpers::lte_cell::LteCell;
use std::collections::BTreeMap;

fn main() {
    let args: BTreeMap<String, String> = std::env::args()
        .skip(1)
        .filter_map(|a| {
            a.strip_prefix("--").and_then(|a| a.split_once('=')).map(|(k, v)| (k.into(), v.into()))
        })
        .collect();
    let num = |k: &str, d: f64| args.get(k).map_or(d, |v| v.parse().unwrap_or_else(|_| panic!("--{k}={v}")));
    let scheduler = args.get("scheduler").map_or("ns3::PfFfMacScheduler", String::as_str);
    let mut cell = LteCell::uniform(num("ues", 1.0) as usize, num("distance", 0.0), scheduler);
    let (start, stop) = (Time::from_secs_f64(num("start", 0.3)), Time::from_secs_f64(num("stop", 0.7)));
    (cell.window_start, cell.window) = (start, stop - start);
    cell.srs_periodicity = num("srs", 40.0) as u32;
    let mut sim = Simulation::with_seed(1, num("run", 1.0) as u64);
    let counts = cell.build(&mut sim).expect("the cell builds");
    let t0 = std::time::Instant::now();
    sim.run().expect("run");
    let wall = t0.elapsed().as_secs_f64();
    let c = counts.borrow();
    for (k, (dl, ul)) in c.dl_bytes.iter().zip(&c.ul_bytes).enumerate() {
        println!("ue {k} dl {dl} ul {ul}");
    }
    println!("events {} wall {wall:.3}", sim.events_executed());
}
