//! Integration tests: one binary, files named by behaviour.

mod config_paths;
mod determinism;
mod fuzz_scenarios;
mod lte;
mod network;
mod reference_trajectories;
mod reference_wifi;
mod registry;
mod run;
mod scenarios;
mod tcp;
mod tshark;
mod wifi;
mod wifi_fidelity;
