//! Radio environment maps (ns-3 `RadioEnvironmentMapHelper`): over a grid of points at height
//! `Z`, the SINR of the strongest cell's control region against the other cells' and the
//! noise, `x y z SINR` a line, as ns-3 writes its `rem.out`.
//!
//! ns-3 places a listening PHY at each point and runs the simulation for a subframe per batch of
//! points; the received powers are those of the channel's links, so here they are computed
//! straight from the channel ([`LinkProbe`]): every eNB's control-region PSD (its `TxPower`
//! over all its blocks) through the same antenna gains and loss models, no event run: one link
//! evaluation per cell and point. ns-3's `UseDataChannel` (the PDSCH's power, which needs
//! traffic) is not offered.

use super::enb::LteEnbPhy;
use super::spectrum::{shared_rb_spectrum_model, tx_psd};
use super::spectrum_phy::{LteSpectrumPhy, PhySide};
use super::stats::ostream_f64;
use crate::mobility::MobilityModel;
use crate::spectrum::channel::LinkProbe;
use iodsim_core::attribute::Vector;
use iodsim_core::registry::TypeBuilder;
use iodsim_core::{register_type, AttrKind, Object, ObjectId, ObjectType, Simulation, Time, Unit};
use std::fmt::Write;

/// The map's settings, with ns-3's attribute names and defaults.
#[derive(Clone, Debug)]
pub struct RadioEnvironmentMapHelper {
    x_min: f64,
    x_max: f64,
    y_min: f64,
    y_max: f64,
    x_res: u32,
    y_res: u32,
    z: f64,
    earfcn: u32,
    bandwidth: u16,
    rb_id: i32,
    noise_power: f64,
}

impl Default for RadioEnvironmentMapHelper {
    fn default() -> Self {
        RadioEnvironmentMapHelper {
            x_min: 0.0,
            x_max: 1.0,
            y_min: 0.0,
            y_max: 1.0,
            x_res: 100,
            y_res: 100,
            z: 0.0,
            earfcn: 100,
            bandwidth: 25,
            rb_id: -1,
            noise_power: 1.4230e-13,
        }
    }
}

impl Object for RadioEnvironmentMapHelper {}

impl ObjectType for RadioEnvironmentMapHelper {
    const NAME: &'static str = "ns3::RadioEnvironmentMapHelper";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        let m = || AttrKind::double(Unit::Meter);
        t.help("A map of the strongest cell's SINR over a grid of points.")
            .group("Lte")
            .attr("XMin", "The grid's smallest x.", m(), 0.0, |r| r.x_min, |r, v| r.x_min = v)
            .attr("XMax", "The grid's largest x.", m(), 1.0, |r| r.x_max, |r, v| r.x_max = v)
            .attr("YMin", "The grid's smallest y.", m(), 0.0, |r| r.y_min, |r, v| r.y_min = v)
            .attr("YMax", "The grid's largest y.", m(), 1.0, |r| r.y_max, |r, v| r.y_max = v)
            .attr(
                "XRes",
                "Points along x (at least 2).",
                AttrKind::uint32(Unit::Dimensionless).min(2.0),
                100u32,
                |r| r.x_res,
                |r, v| r.x_res = v,
            )
            .attr(
                "YRes",
                "Points along y (at least 2).",
                AttrKind::uint32(Unit::Dimensionless).min(2.0),
                100u32,
                |r| r.y_res,
                |r, v| r.y_res = v,
            )
            .attr("Z", "The grid's height.", m(), 0.0, |r| r.z, |r, v| r.z = v)
            .attr(
                "Earfcn",
                "The carrier listened to.",
                AttrKind::uint32(Unit::Dimensionless),
                100u32,
                |r| r.earfcn,
                |r, v| r.earfcn = v,
            )
            .attr(
                "Bandwidth",
                "Its bandwidth (resource blocks).",
                AttrKind::uint16(Unit::Dimensionless),
                25u16,
                |r| r.bandwidth,
                |r, v| r.bandwidth = v,
            )
            .attr(
                "RbId",
                "Only this resource block (-1: the whole band).",
                AttrKind::int(Unit::Dimensionless).min(-1.0).max(99.0),
                -1i32,
                |r| r.rb_id,
                |r, v| r.rb_id = v,
            )
            .attr(
                "NoisePower",
                "The noise power in the SINR (W).",
                AttrKind::double(Unit::Watt).min(0.0),
                1.4230e-13,
                |r| r.noise_power,
                |r, v| r.noise_power = v,
            )
    }
}
register_type!(RadioEnvironmentMapHelper);

/// Why a map could not be made.
#[derive(Debug)]
pub struct RemError(String);

impl std::fmt::Display for RemError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the radio environment map could not be made: {}", self.0)
    }
}

impl std::error::Error for RemError {}

fn rem_error<E: std::fmt::Display>(e: E) -> RemError {
    RemError(e.to_string())
}

/// One point of a map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RemPoint {
    /// Where.
    pub at: Vector,
    /// The strongest cell's SINR there (linear).
    pub sinr: f64,
}

impl RadioEnvironmentMapHelper {
    /// The grid's points in ns-3's order (x outer, y inner, stepped by floating additions as
    /// ns-3 steps them).
    fn grid(&self) -> Vec<Vector> {
        let x_step = (self.x_max - self.x_min) / f64::from(self.x_res - 1);
        let y_step = (self.y_max - self.y_min) / f64::from(self.y_res - 1);
        let mut points = Vec::with_capacity(self.x_res as usize * self.y_res as usize);
        let mut x = self.x_min;
        while x < self.x_max + 0.5 * x_step {
            let mut y = self.y_min;
            while y < self.y_max + 0.5 * y_step {
                points.push(Vector::new(x, y, self.z));
                y += y_step;
            }
            x += x_step;
        }
        points
    }

    /// The map of the downlink channel `channel` (an LTE helper's `dl_channel`).
    pub fn compute(&self, sim: &mut Simulation, channel: ObjectId) -> Result<Vec<RemPoint>, RemError> {
        if self.x_res < 2 || self.y_res < 2 {
            return Err(RemError(format!("XRes {} and YRes {} must be at least 2", self.x_res, self.y_res)));
        }
        let model = shared_rb_spectrum_model(sim, self.earfcn, self.bandwidth).map_err(rem_error)?;
        if self.rb_id >= i32::from(self.bandwidth) {
            return Err(RemError(format!("RbId {} is not a block of {} blocks", self.rb_id, self.bandwidth)));
        }
        let probe = LinkProbe::new(sim, channel).map_err(rem_error)?;
        // Each eNB's control region: its power over all its blocks.
        let mut cells = Vec::new();
        for e in probe.endpoints() {
            let Ok(s) = sim.get::<LteSpectrumPhy>(e.phy) else { continue };
            let (PhySide::EnbDownlink, Some(owner)) = (s.side(), s.owner()) else { continue };
            let Ok(p) = sim.get::<LteEnbPhy>(owner) else { continue };
            let Some(dl) = p.dl_model.clone() else { continue };
            let all: Vec<usize> = (0..dl.len()).collect();
            cells.push((e.clone(), tx_psd(&dl, p.tx_power_dbm(), &all).map_err(rem_error)?));
        }
        let here = sim.create_by_name("ns3::ConstantPositionMobilityModel", &[]).map_err(rem_error)?;
        let mut out = Vec::new();
        for at in self.grid() {
            sim.get_as_mut::<dyn MobilityModel>(here).map_err(rem_error)?.set_position(Time::ZERO, at);
            let (mut strongest, mut total) = (0.0f64, 0.0);
            for (from, psd) in &cells {
                let Some(rx) = probe.received(sim, from, psd, here, &model).map_err(rem_error)? else {
                    continue;
                };
                let power = match usize::try_from(self.rb_id) {
                    Ok(rb) => rx.values().get(rb).copied().unwrap_or(0.0) * 180e3,
                    Err(_) => rx.integral(),
                };
                strongest = strongest.max(power);
                total += power;
            }
            out.push(RemPoint { at, sinr: strongest / (total - strongest + self.noise_power) });
        }
        let _ = sim.remove(here);
        Ok(out)
    }
}

/// The map as ns-3 writes it: `x\ty\tz\tSINR` a line, C++ stream number formatting.
pub fn rem_text(points: &[RemPoint]) -> String {
    let mut t = String::new();
    for p in points {
        let g = ostream_f64;
        let _ = writeln!(t, "{}\t{}\t{}\t{}", g(p.at.x), g(p.at.y), g(p.at.z), g(p.sinr));
    }
    t
}
