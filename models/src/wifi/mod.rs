//! Wi-Fi (IEEE 802.11): the medium and the PHY building blocks.
//!
//! The medium is ns-3's YANS model: [`YansWifiChannel`] (`ns3::YansWifiChannel`) delivers each
//! transmission to the other attached PHYs with the power of its loss model chain and after the
//! delay of its delay model ([`channel`]). Each receiving PHY keeps an [`InterferenceHelper`]
//! ([`interference`]): the signals it hears, its noise floor, per-chunk SINR of a frame, the
//! frame's success probability from a chunk error-rate function, and energy detection for CCA.
//!
//! What is sent: [`standard`] (802.11 standards and bands, the scenario `standard` strings, the
//! default operating channel of each), [`mode`] (the transmission modes with ns-3's names, their
//! data rates and which standards allow them) and [`error_rate`] (chunk success rates from SNR,
//! mode and length: `ns3::NistErrorRateModel`, `ns3::YansErrorRateModel` and the DSSS model).

pub mod access;
pub mod channel;
pub mod device;
pub mod elements;
pub mod error_rate;
pub mod error_rate_tables;
pub mod frame;
pub mod interference;
pub mod mac;
pub mod manager;
pub mod minstrel;
pub mod minstrel_ht;
pub mod mode;
pub mod phy;
pub mod standard;
pub mod timing;

#[cfg(test)]
mod medium_tests;
#[cfg(test)]
mod wifi_tests;

pub use channel::{
    attach, transmit, RxArrival, RxParams, TxSignal, WifiChannelError, WifiEndpoint, WifiPayload,
    YansWifiChannel,
};
pub use device::{install_wifi, WifiConfig, WifiInstallError, WifiNetDevice};
pub use error_rate::{
    nist_success_rate, snr_for_success, table_success_rate, yans_success_rate, ErrorRateModel,
    NistErrorRateModel, TableBasedErrorRateModel, TxParams, YansErrorRateModel,
};
pub use frame::{
    fcs_of, mgmt_body_text, psdu_text, psdu_text_into, radiotap_header, FrameKind, MgmtBody, RadiotapInfo,
    WifiMacHeader, WifiMacTrailer,
};
pub use interference::{
    db_to_ratio, dbm_to_w, noise_floor_w, ratio_to_db, w_to_dbm, window_success, InterferenceError,
    InterferenceHelper, Signal, SignalId, SinrChunk, BOLTZMANN, DEFAULT_NOISE_FIGURE_DB, NOISE_TEMPERATURE_K,
};
pub use mac::{AdhocWifiMac, ApWifiMac, MacCore, Role, StaLink, StaWifiMac, WifiMac};
pub use manager::{ConstantRateWifiManager, IdealWifiManager, OptionalWifiMode, WifiRemoteStationManager};
pub use minstrel::MinstrelWifiManager;
pub use minstrel_ht::MinstrelHtWifiManager;
pub use mode::{check_mode, mode_allowed, modes_of, CodeRate, ModulationClass, WifiMode, WIFI_MODE};
pub use phy::{
    ChannelSettings, MonitorInfo, PhyDropReason, SimpleFrameCaptureModel, ThresholdPreambleDetectionModel,
    WifiPpdu, YansWifiPhy,
};
pub use standard::{OperatingChannel, StandardError, WifiPhyBand, WifiPhyStandard, WifiStandard};
pub use timing::{control_answer_mode, ppdu_duration, MacTiming, TxVector};
