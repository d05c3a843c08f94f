//! `ns3::EpcUeNas`: the UE's non-access stratum, whose state says whether the UE can carry
//! traffic. With attachment to a given cell (no EPC yet) it goes from `OFF` straight to `ACTIVE`
//! when the RRC connection is set up, as ns-3's; the EPC's attach procedure (`ATTACHING`,
//! `IDLE_REGISTERED`, `CONNECTING_TO_EPC`) comes with the EPC.

use iodsim_core::registry::TypeBuilder;
use iodsim_core::{attr_enum, register_type, Object, ObjectType, Time, TracedCallback};

/// The NAS states (ns-3 `EpcUeNas::State`, by its names).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum NasState {
    /// Not attached.
    #[default]
    Off,
    /// Attaching to the EPC.
    Attaching,
    /// Registered, no connection.
    IdleRegistered,
    /// Connecting to the EPC.
    ConnectingToEpc,
    /// Connected: traffic flows.
    Active,
}
attr_enum!(NasState {
    Off => "OFF",
    Attaching => "ATTACHING",
    IdleRegistered => "IDLE_REGISTERED",
    ConnectingToEpc => "CONNECTING_TO_EPC",
    Active => "ACTIVE",
});

/// The UE NAS.
#[derive(Debug, Default)]
pub struct EpcUeNas {
    state: NasState,
    /// The EPS bearers to set up at each connection (with an EPC): the default one first.
    pub(crate) eps_bearers: Vec<(super::bearer::EpsBearer, super::tft::Tft)>,
    /// The UE's LTE device.
    pub(crate) device: Option<iodsim_core::ObjectId>,
    state_transition: TracedCallback<(NasState, NasState)>,
}

impl Object for EpcUeNas {}

impl ObjectType for EpcUeNas {
    const NAME: &'static str = "ns3::EpcUeNas";
    fn describe(t: TypeBuilder<Self>) -> TypeBuilder<Self> {
        t.help("The UE's non-access stratum: attachment state.")
            .group("Lte")
            .attr_read_only("State", "The NAS state.", NasState::kind(), |n| n.state)
            .trace("StateTransition", "The NAS changed state (old, new).", |n| &mut n.state_transition)
    }
}
register_type!(EpcUeNas);

impl EpcUeNas {
    /// The state.
    pub fn state(&self) -> NasState {
        self.state
    }

    /// Switches to `to` at `now` (firing `StateTransition`).
    pub fn switch(&mut self, now: Time, to: NasState) {
        let from = self.state;
        if from != to {
            self.state = to;
            self.state_transition.fire(now, &(from, to));
        }
    }
}
