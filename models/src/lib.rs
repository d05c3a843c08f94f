//! # iodsim-models: the models of the Internet of Drones
//!
//! Every model is a registered type (`ns3::Node`, `ns3::Drone`, mobility models, ...) with the
//! ns-3 / IoD-Sim names and attributes, configured through the object system of `iodsim-core`.
//!
//! Layer order (a module uses only those before it):
//! - the drone world: [`node`], [`mobility`], [`drone`], [`world`], [`peripherals`], [`energy`],
//!   [`compat`] (the switch reproducing the reference's numerics);
//! - the network: [`network`] (addresses, packets, headers, captures), [`link`] (devices,
//!   channels, queues, point-to-point, CSMA), [`tcp`] (the sans-I/O TCP state machine),
//!   [`internet`] (IPv4, ARP, ICMP, UDP and TCP sockets, routes), [`applications`];
//! - radios: [`propagation`] (loss and delay models, buildings-aware ones included), [`wifi`]
//!   (the YANS medium, PHY, MAC and rate controls), [`antenna`] (radiation patterns), [`spectrum`] (power spectral densities over
//!   frequency bands), [`lte`] (being built: carriers and their spectrum so far).
//!
//! Call [`link`] once from a binary that uses models only by name (through JSON or config
//! paths), so the linker keeps every type registration.

#![warn(missing_docs)]

pub mod antenna;
pub mod applications;
pub mod compat;
pub mod drone;
pub mod energy;
pub mod internet;
pub mod link;
pub mod lte;
pub mod mobility;
pub mod network;
pub mod node;
pub mod peripherals;
pub mod propagation;
pub mod special;
pub mod spectrum;
pub mod tcp;
pub mod wifi;
pub mod world;

pub use compat::set_reference_compat;
pub use drone::{Drone, DroneContainer};
pub use node::{Node, NodeContainer};

/// Keeps this crate's type registrations in a binary that refers to no model type directly
/// (the registrations are statics the linker could otherwise drop).
pub fn link() {
    std::hint::black_box(node::NODE_LIST);
}
