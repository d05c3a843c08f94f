//! LTE with the EPC, the uplink of many UEs (the options and printout of its ns-3 twin
//! `docs/ns3-comparison/lte_epc.cc`): one eNB, N UEs at a distance, attached automatically
//! with the default bearer, each sending 1000-byte UDP datagrams at `--rate` bit/s from 1 s to a
//! remote host behind the PGW (10 Gb/s link):
//! `cargo bench -p iodsim-helpers --bench lte_epc -- --ues=10 --distance=300 --stop=60`.
//! Prints the datagrams the remote received per UE, the events and the wall time.

use iodsim_core::attribute::Vector;
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::applications::{install_application, PacketSink};
use iodsim_models::internet::{add_route, assign_addresses, install_internet_stack, ipv4_of, Route};
use iodsim_models::link::install_point_to_point;
use iodsim_models::lte::epc::EpcHelper;
use iodsim_models::lte::helper::LteHelper;
use iodsim_models::mobility::MobilityModel;
use iodsim_models::network::{InetSocketAddress, Ipv4Address};
use iodsim_models::Node;
use std::collections::BTreeMap;

fn main() {
    let args: BTreeMap<String, String> = std::env::args()
        .skip(1)
        .filter_map(|a| {
            a.strip_prefix("--").and_then(|a| a.split_once('=')).map(|(k, v)| (k.into(), v.into()))
        })
        .collect();
    let num = |k: &str, d: f64| args.get(k).map_or(d, |v| v.parse().unwrap_or_else(|_| panic!("--{k}={v}")));
    let (ues, distance, rate, stop) =
        (num("ues", 10.0) as usize, num("distance", 300.0), num("rate", 1e6), num("stop", 60.0));
    let mut sim = Simulation::with_seed(1, num("run", 1.0) as u64);
    let sinks = build(&mut sim, ues, distance, rate).unwrap_or_else(|e| {
        eprintln!("the scenario does not build: {e}");
        std::process::exit(2)
    });
    sim.stop_at(Time::from_secs_f64(stop)).expect("a positive stop");
    let t0 = std::time::Instant::now();
    sim.run().expect("run");
    let wall = t0.elapsed().as_secs_f64();
    for (k, &s) in sinks.iter().enumerate() {
        let bytes = sim.get::<PacketSink>(s).map_or(0, PacketSink::total_rx);
        println!("ue {k} received {}", bytes / 1000);
    }
    println!("events {} wall {wall:.3}", sim.events_executed());
}

fn build(
    sim: &mut Simulation,
    ues: usize,
    distance: f64,
    rate: f64,
) -> Result<Vec<ObjectId>, Box<dyn std::error::Error>> {
    let mut lte = LteHelper::new(sim)?;
    lte.epc = Some(EpcHelper::new(sim)?);
    let pgw = lte.epc.as_ref().map(|e| e.pgw).expect("set above");
    let remote = Node::create(sim)?.id();
    install_internet_stack(sim, remote)?;
    let (at_pgw, at_remote, _) =
        install_point_to_point(sim, pgw, remote, &[("DataRate", "10Gb/s".into())], &[])?;
    let mask = "/8".parse()?;
    let backbone = assign_addresses(sim, &[at_pgw, at_remote], Ipv4Address::new(1, 0, 0, 0), mask)?;
    let ip = ipv4_of(sim, remote)?;
    add_route(
        sim,
        ip,
        Route {
            destination: Ipv4Address::new(7, 0, 0, 0),
            mask,
            gateway: backbone[0],
            interface: 1,
            metric: 0,
        },
    )?;
    let at = |sim: &mut Simulation, x: f64| -> Result<ObjectId, Box<dyn std::error::Error>> {
        let n = Node::create(sim)?.id();
        let m = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[])?;
        sim.get_as_mut::<dyn MobilityModel>(m)?.set_position(Time::ZERO, Vector::new(x, 0.0, 0.0));
        sim.aggregate(n, m)?;
        Ok(n)
    };
    let enb = at(sim, 0.0)?;
    lte.install_enb(sim, enb)?;
    let mut sinks = Vec::new();
    for k in 0..ues {
        let node = at(sim, distance)?;
        let ue = lte.install_ue(sim, node)?;
        lte.epc.as_mut().expect("set above").assign_ue_ipv4(sim, ue)?;
        lte.attach_auto(sim, ue)?;
        let port = 10000 + k;
        let local = format!("0.0.0.0:{port}");
        let sink = sim.create_by_name("ns3::PacketSink", &[("Local", local.as_str().into())])?;
        install_application(sim, remote, sink)?;
        let to = InetSocketAddress::new(backbone[1], port as u16).to_string();
        let always = "ns3::ConstantRandomVariable[Constant=1000]";
        let never = "ns3::ConstantRandomVariable[Constant=0]";
        let client = sim.create_by_name(
            "ns3::OnOffApplication",
            &[
                ("Remote", to.as_str().into()),
                ("DataRate", format!("{rate}bps").as_str().into()),
                ("PacketSize", 1000u64.into()),
                ("OnTime", always.into()),
                ("OffTime", never.into()),
                ("StartTime", "1s".into()),
            ],
        )?;
        install_application(sim, node, client)?;
        sinks.push(sink);
    }
    Ok(sinks)
}
