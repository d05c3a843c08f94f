//! The General Purpose Scenario: an IoD-Sim JSON scenario file read into a simulation.
//!
//! Reading follows the reference's construction order (spec §2.1): entity nodes and their lists,
//! `staticNs3Config` as defaults, the world, the protocol layers, then each entity (mobility,
//! devices, applications, mechanics, battery, peripherals). Every problem is recorded at its JSON
//! pointer and reading goes on, so one run of `iodsim check` lists them all.

mod build;
mod diagnostics;
pub mod jsonc;
mod model;
mod stack;

pub use build::{build, load, Options, Scenario};
pub use diagnostics::{Diagnostic, Diagnostics, ScenarioErrors};
pub use stack::WifiDeviceInfo;
