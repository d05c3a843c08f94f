//! # iodsim-helpers: installers and trace helpers in the ns-3 helper style
//!
//! - [`pcap`]: PCAP captures per device ([`enable_pcap`], [`enable_pcap_promiscuous`],
//!   [`enable_pcap_all`]), named `<prefix>-<node id>-<device index>.pcap`.
//! - [`ascii`]: ns-3 ASCII traces (`+ - r d` lines) per device ([`enable_ascii`],
//!   [`enable_ascii_all`]), named `<prefix>-<node id>-<device index>.tr`.
//! - [`routing`]: global routing, shortest paths over the built topology
//!   ([`populate_routing_tables`]).
//! - [`bianchi`]: Bianchi's analytical model of the saturated DCF.
//! - [`wifi_cell`]: one Wi-Fi cell under load (an AP, N stations sending UDP), the twin of
//!   `docs/ns3-comparison/wifi_cell.cc`, for fidelity checks.
//!
//! Trace files are written under `<name>.partial` and renamed into place when completed: by
//! [`close_traces`], or by the destroy event the first `enable_*` call registers, which
//! [`Simulation::destroy`](iodsim_core::Simulation::destroy) runs.
//!
//! ```
//! use iodsim_core::{Simulation, Time};
//! use iodsim_helpers::{close_traces, enable_pcap_all, populate_routing_tables};
//! use iodsim_models::internet::{assign_addresses, install_internet_stack, UdpSocket};
//! use iodsim_models::link::install_point_to_point;
//! use iodsim_models::network::{InetSocketAddress, Packet, PacketUids};
//! use iodsim_models::Node;
//!
//! // a -- r -- b over two point-to-point links, routes computed, captures on every device.
//! let mut sim = Simulation::new();
//! let [a, r, b] = [(); 3].map(|_| Node::create(&mut sim).unwrap().id());
//! let (ar, ra, _) = install_point_to_point(&mut sim, a, r, &[("DataRate", "5Mbps".into())], &[]).unwrap();
//! let (rb, br, _) = install_point_to_point(&mut sim, r, b, &[("DataRate", "5Mbps".into())], &[]).unwrap();
//! for n in [a, r, b] {
//!     install_internet_stack(&mut sim, n).unwrap();
//! }
//! assign_addresses(&mut sim, &[ar, ra], "10.1.1.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
//! let right = assign_addresses(&mut sim, &[rb, br], "10.1.2.0".parse().unwrap(), "/24".parse().unwrap()).unwrap();
//! populate_routing_tables(&mut sim).unwrap();
//!
//! let dir = std::env::temp_dir().join(format!("iodsim-helpers-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let files = enable_pcap_all(&mut sim, dir.join("line")).unwrap();
//! assert!(files[0].ends_with("line-0-0.pcap"));
//!
//! let server = UdpSocket::create(&mut sim, b).unwrap();
//! UdpSocket::bind(&mut sim, server, InetSocketAddress::new(right[1], 9)).unwrap();
//! let client = UdpSocket::create(&mut sim, a).unwrap();
//! sim.schedule(Time::from_secs(1), move |s| {
//!     let p = Packet::zeros(s.extension_mut::<PacketUids>(), 100);
//!     UdpSocket::send_to(s, client, p, InetSocketAddress::new(right[1], 9)).unwrap();
//! })
//! .unwrap();
//! sim.run().unwrap();
//! assert!(UdpSocket::recv(&mut sim, server).unwrap().is_some());
//! assert_eq!(close_traces(&mut sim).unwrap().len(), 4);
//! assert!(files.iter().all(|f| f.exists()));
//! # std::fs::remove_dir_all(dir).ok();
//! ```

#![warn(missing_docs)]

pub mod ascii;
pub mod bianchi;
mod capture;
pub mod lte_cell;
pub mod pcap;
pub mod routing;
pub mod wifi_cell;
mod writer;

pub use ascii::{enable_ascii, enable_ascii_all, enable_wifi_ascii};
pub use capture::{begin_closing_traces, close_traces, TraceError};
pub use pcap::{enable_pcap, enable_pcap_all, enable_pcap_promiscuous};
pub use routing::{populate_routing_tables, RoutingError};
