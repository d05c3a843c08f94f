//! The CSV files a researcher reads without parsing `summary.xml` or the captures: trajectory,
//! energy, peripheral states, telemetry transfers, application packets, RSSI.
//!
//! They are written from recorded data only, on a thread of their own while the simulation's
//! thread writes `summary.xml`; [`DeviceLabels`] carries the little they need of the
//! simulation's objects. Each line is pushed field by field ([`Row`]): a run's files hold tens of
//! thousands of numbers, and `write!` with a format string per line cost more than the numbers.

use super::netrec::NetRecorder;
use super::record::{Sample, StateChange};
use iodsim_core::text::{push_f64, NineDecimals};
use iodsim_core::{ObjectId, Simulation, Time};
use iodsim_models::applications::MessageType;
use iodsim_models::network::Ipv4Address;
use std::fmt::{Display, Write as _};

/// One line being appended to a CSV text: fields separated by commas, ended by [`Row::end`].
struct Row<'a> {
    out: &'a mut String,
    first: bool,
}

impl<'a> Row<'a> {
    fn new(out: &'a mut String) -> Row<'a> {
        Row { out, first: true }
    }
    fn comma(&mut self) -> &mut String {
        if !std::mem::take(&mut self.first) {
            self.out.push(',');
        }
        self.out
    }
    fn str(&mut self, s: &str) -> &mut Self {
        self.comma().push_str(s);
        self
    }
    fn int(&mut self, v: impl itoa::Integer) -> &mut Self {
        self.comma().push_str(itoa::Buffer::new().format(v));
        self
    }
    /// `{}` of the float.
    fn f64(&mut self, v: f64) -> &mut Self {
        push_f64(self.comma(), v);
        self
    }
    /// Seconds with nine decimals.
    fn secs(&mut self, t: Time) -> &mut Self {
        self.display(NineDecimals(t))
    }
    fn display(&mut self, v: impl Display) -> &mut Self {
        let _ = write!(self.comma(), "{v}");
        self
    }
    fn end(&mut self) {
        self.out.push('\n');
    }
}

/// `trajectory.csv`: every sample of every drone.
pub fn trajectory_csv(samples_per_drone: &[Vec<Sample>]) -> String {
    let mut out = String::from("drone,t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps\n");
    for (i, samples) in samples_per_drone.iter().enumerate() {
        for s in samples {
            let (p, v) = (s.position, s.velocity);
            let mut row = Row::new(&mut out);
            row.int(i).f64(s.t.as_secs_f64());
            [p.x, p.y, p.z, v.x, v.y, v.z].into_iter().for_each(|c| _ = row.f64(c));
            row.end();
        }
    }
    out
}

/// `energy.csv`: power terms and battery state of every drone with an energy model.
pub fn energy_csv(samples_per_drone: &[Vec<Sample>]) -> String {
    let mut out = String::from(
        "drone,t_s,p_total_W,p_level_W,p_drag_W,p_vertical_W,p_peripherals_W,remaining_J,voltage_V\n",
    );
    for (i, samples) in samples_per_drone.iter().enumerate() {
        for s in samples {
            let Some(p) = s.power else { continue };
            let (e, v) = s.battery.unwrap_or((f64::NAN, f64::NAN));
            let mut row = Row::new(&mut out);
            row.int(i).f64(s.t.as_secs_f64());
            [p.total(), p.level, p.drag, p.vertical, p.peripherals, e, v]
                .into_iter()
                .for_each(|c| _ = row.f64(c));
            row.end();
        }
    }
    out
}

/// `peripheral_states.csv`: every state change.
pub fn peripheral_states_csv(changes: &[StateChange]) -> String {
    let mut out = String::from("drone,peripheral,t_s,old_state,new_state\n");
    for c in changes {
        Row::new(&mut out)
            .int(c.drone)
            .int(c.peripheral)
            .f64(c.t.as_secs_f64())
            .str(c.change.0)
            .str(c.change.1)
            .end();
    }
    out
}

/// `transfers.csv`: every telemetry packet of every entity, with its one-way delay for
/// receptions (from the sender's transmission of the same source, type and sequence number).
pub fn transfers_csv(net: &NetRecorder, names: &[(ObjectId, String)]) -> String {
    use std::collections::HashMap;
    let mut sent: HashMap<(Ipv4Address, MessageType, u64), Time> = HashMap::new();
    for (_, r) in &net.entities {
        for t in r.transfers.iter().filter(|t| t.tx) {
            sent.entry((t.source, t.kind, t.sn)).or_insert(t.time);
        }
    }
    let mut out = String::from("entity,node,direction,type,sn,bytes,t_s,source,destination,delay_s\n");
    for (node, r) in &net.entities {
        let name = name_of(names, *node);
        for t in &r.transfers {
            let mut row = Row::new(&mut out);
            row.str(name).int(t.node_id).str(if t.tx { "Tx" } else { "Rx" }).str(t.kind.as_str());
            row.int(t.sn).int(t.length).secs(t.time).display(t.source).display(t.destination);
            match (!t.tx).then(|| sent.get(&(t.source, t.kind, t.sn))).flatten() {
                Some(&at) => row.secs(t.time - at),
                None => row.str(""),
            }
            .end();
        }
    }
    out
}

/// `app_packets.csv`: the packets of the UDP echo and TCP applications, with the sequence number
/// and delay (round trip for echoes) their 12-byte header gives.
pub fn app_packets_csv(net: &NetRecorder) -> String {
    let mut out = String::from("node,application,type,direction,seq,bytes,t_s,delay_s\n");
    for p in &net.app_packets {
        let mut row = Row::new(&mut out);
        row.int(p.node_id).int(p.app).str(p.type_name).str(if p.tx { "Tx" } else { "Rx" });
        match p.seq {
            Some(seq) => row.int(seq),
            None => row.str(""),
        };
        row.int(p.bytes).secs(p.time);
        match p.delay {
            Some(d) => row.secs(d),
            None => row.str(""),
        }
        .end();
    }
    out
}

/// What `rssi.csv` needs of the simulation's objects: the node id of each entity and the
/// interface index of each device, in the order of the [`NetRecorder`]'s records.
pub struct DeviceLabels {
    node_ids: Vec<u32>,
    device_indices: Vec<Vec<u32>>,
}

/// The [`DeviceLabels`] of the entities and devices `net` recorded.
pub fn device_labels(sim: &Simulation, net: &NetRecorder) -> DeviceLabels {
    let node_id = |node| sim.get_as::<iodsim_models::Node>(node).map_or(0, |n| n.id());
    let index = |dev| sim.get_as::<dyn iodsim_models::link::NetDevice>(dev).map_or(0, |d| d.core().if_index);
    DeviceLabels {
        node_ids: net.entities.iter().map(|(node, _)| node_id(*node)).collect(),
        device_indices: net
            .entities
            .iter()
            .map(|(_, r)| r.rssi.iter().map(|(d, _)| index(*d)).collect())
            .collect(),
    }
}

/// `rssi.csv`: every RSSI sample of every Wi-Fi device (dBm).
pub fn rssi_csv(net: &NetRecorder, names: &[(ObjectId, String)], labels: &DeviceLabels) -> String {
    let mut out = String::from("entity,node,device,t_s,from,rssi_dbm\n");
    for (((node, r), &id), indices) in net.entities.iter().zip(&labels.node_ids).zip(&labels.device_indices) {
        let name = name_of(names, *node);
        for ((_, samples), &index) in r.rssi.iter().zip(indices) {
            for s in samples {
                let mut row = Row::new(&mut out);
                row.str(name).int(id).int(index).secs(s.time).display(s.from);
                row.display(format_args!("{:.3}", s.dbm)).end();
            }
        }
    }
    out
}

fn name_of(names: &[(ObjectId, String)], node: ObjectId) -> &str {
    names.iter().find(|(n, _)| *n == node).map_or("", |(_, s)| s.as_str())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::netrec::AppPacket;
    use iodsim_core::attribute::Vector;
    use iodsim_models::energy::PowerBreakdown;

    #[test]
    fn sample_rows_write_every_field_as_display_does() {
        let power = PowerBreakdown { level: 30.05, drag: 0.5, vertical: 0.0, peripherals: 1.0 };
        let sample = Sample {
            t: Time::from_millis(100),
            position: Vector::new(50.0, -0.25, 1e-7),
            velocity: Vector::new(0.0, 0.0, 2.5),
            power: Some(power),
            battery: Some((4996.894781100391, 3.6)),
        };
        let unpowered = Sample { power: None, battery: None, ..sample.clone() };
        let drones = [vec![sample], vec![unpowered]];
        assert_eq!(
            trajectory_csv(&drones).lines().skip(1).collect::<Vec<_>>(),
            ["0,0.1,50,-0.25,0.0000001,0,0,2.5", "1,0.1,50,-0.25,0.0000001,0,0,2.5"]
        );
        assert_eq!(
            energy_csv(&drones).lines().skip(1).collect::<Vec<_>>(),
            ["0,0.1,31.55,30.05,0.5,0,1,4996.894781100391,3.6"],
            "a drone without an energy model has no energy rows"
        );
    }

    #[test]
    fn unknown_sequence_numbers_and_delays_are_empty_fields() {
        let packet = |tx, seq, delay| AppPacket {
            node_id: 3,
            app: 1,
            type_name: "ns3::UdpEchoClientApplication",
            tx,
            seq,
            bytes: 1024,
            time: Time::from_nanos(2_000_000_001),
            delay,
        };
        let mut net = NetRecorder::default();
        net.app_packets =
            vec![packet(true, None, None), packet(false, Some(7), Some(Time::from_micros(1500)))];
        assert_eq!(
            app_packets_csv(&net).lines().skip(1).collect::<Vec<_>>(),
            [
                "3,1,ns3::UdpEchoClientApplication,Tx,,1024,2.000000001,",
                "3,1,ns3::UdpEchoClientApplication,Rx,7,1024,2.000000001,0.001500000"
            ]
        );
    }
}
