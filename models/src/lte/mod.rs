//! LTE (ns-3's LENA module): the radio access network of drones and ground stations.
//!
//! Built bottom-up; what exists so far (the spectrum channel and antennas it transmits over are
//! [`crate::spectrum::channel`] and [`crate::antenna`]):
//! - [`spectrum`]: E-UTRA channel numbers and carrier frequencies (3GPP TS 36.101), the
//!   resource-block spectrum model of a carrier, transmit and noise power spectral densities.
//! - [`amc`]: CQI from SINR, MCS from CQI, transport block sizes (3GPP TS 36.213).
//! - [`mi_error_model`]: transport block and PCFICH/PDCCH error rates (MIESM), with HARQ.
//! - [`interference`]: per-block SINR of a reception, averaged over its interference changes.

pub mod amc;
pub mod bearer;
pub mod device;
pub mod enb;
pub mod epc;
pub mod helper;
pub mod interference;
pub mod measurement;
pub mod messages;
pub mod mi_error_model;
mod mi_tables;
pub mod nas;
pub mod pdcp;
pub mod rem;
pub mod rlc;
pub mod rrc;
pub mod scheduler;
pub mod spectrum;
pub mod spectrum_phy;
pub mod stats;
mod tbs_table;
pub mod tft;
pub mod ue;
