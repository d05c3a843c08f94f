//! Global values (ns-3 `GlobalValue`): simulation-wide settings such as `RngSeed` and `RngRun`.
//! They belong to one simulation, not to the process.

use crate::attribute::{AttrInput, AttrKind, AttrValue, Unit, ValueError};
use crate::registry::Registry;
use crate::sim::SchedulerKind;
use crate::suggest;
use std::fmt;

/// One global value: name, help, kind, default.
pub struct GlobalInfo {
    /// Name as in ns-3 (`"RngSeed"`).
    pub name: &'static str,
    /// What it controls.
    pub help: &'static str,
    /// What it accepts.
    pub kind: AttrKind,
    /// Its default in string form.
    pub default: &'static str,
}

/// The global values iodsim knows, with ns-3's names and defaults.
pub fn global_infos() -> Vec<GlobalInfo> {
    vec![
        GlobalInfo {
            name: "RngSeed",
            help: "The global seed of all random number streams.",
            kind: AttrKind::Uint { min: 1, max: u32::MAX as i128, unit: Unit::Dimensionless },
            default: "1",
        },
        GlobalInfo {
            name: "RngRun",
            help: "The run number (substream) of all random number streams.",
            kind: AttrKind::uint(Unit::Dimensionless),
            default: "1",
        },
        GlobalInfo {
            name: "SchedulerType",
            help: "The structure that keeps the pending events in order: every kind runs them in the same order, at different speeds. iodsim's default is its ladder queue; ns-3's map, heap, priority-queue, calendar and list schedulers are there too.",
            kind: AttrKind::Enum(SchedulerKind::NAMES),
            default: "ns3::LadderScheduler",
        },
        GlobalInfo {
            name: "SimulatorImplementationType",
            help: "The simulator implementation; only the sequential default exists.",
            kind: AttrKind::Enum(&["ns3::DefaultSimulatorImpl"]),
            default: "ns3::DefaultSimulatorImpl",
        },
        GlobalInfo {
            name: "ChecksumEnabled",
            help: "Whether protocols compute and check header checksums.",
            kind: AttrKind::Bool,
            default: "false",
        },
    ]
}

/// A global value name that does not exist, or a value it rejects.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum GlobalError {
    /// No global value of this name.
    Unknown {
        /// The name given.
        name: String,
        /// The nearest known name.
        suggestion: Option<&'static str>,
    },
    /// The value does not fit.
    BadValue {
        /// The global value.
        name: &'static str,
        /// What is wrong.
        error: ValueError,
    },
}

impl fmt::Display for GlobalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GlobalError::Unknown { name, suggestion } => {
                write!(f, "unknown global value {name:?}{}", suggest::did_you_mean(*suggestion))
            }
            GlobalError::BadValue { name, error } => write!(f, "global value {name}: {error}"),
        }
    }
}

impl std::error::Error for GlobalError {}

/// The current global values of one simulation.
pub struct GlobalValues {
    infos: Vec<GlobalInfo>,
    values: Vec<AttrValue>,
}

impl GlobalValues {
    /// Every global value at its default.
    pub fn new(reg: &Registry) -> GlobalValues {
        let infos = global_infos();
        let values = infos
            .iter()
            .map(|g| g.kind.accept(AttrInput::Str(g.default), reg).expect("global default fits its kind"))
            .collect();
        GlobalValues { infos, values }
    }

    /// Sets a global value from any input form.
    pub fn set(&mut self, name: &str, input: AttrInput<'_>, reg: &Registry) -> Result<(), GlobalError> {
        let i = self.index(name)?;
        let info = &self.infos[i];
        self.values[i] =
            info.kind.accept(input, reg).map_err(|error| GlobalError::BadValue { name: info.name, error })?;
        Ok(())
    }

    /// The current value.
    pub fn get(&self, name: &str) -> Result<&AttrValue, GlobalError> {
        Ok(&self.values[self.index(name)?])
    }

    /// Names, help and current values, for listings.
    pub fn iter(&self) -> impl Iterator<Item = (&GlobalInfo, &AttrValue)> {
        self.infos.iter().zip(&self.values)
    }

    fn index(&self, name: &str) -> Result<usize, GlobalError> {
        self.infos.iter().position(|g| g.name == name).ok_or_else(|| GlobalError::Unknown {
            name: name.to_owned(),
            suggestion: suggest::nearest(name, self.infos.iter().map(|g| g.name)),
        })
    }
}
