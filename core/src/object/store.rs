//! The arena that owns every object of a simulation, and the aggregation table.

use super::{Object, ObjectId};
use crate::registry::TypeInfo;
use std::fmt;

/// Why an object could not be reached.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ObjectError {
    /// The id refers to an object that was removed (or never existed in this simulation).
    Stale {
        /// The id used.
        id: ObjectId,
    },
    /// The object is lent out to a method call that is still running (a re-entrant call).
    Busy {
        /// The object.
        id: ObjectId,
        /// Its registered type.
        type_name: &'static str,
    },
    /// The object is not of the requested type.
    WrongType {
        /// The object.
        id: ObjectId,
        /// The Rust type asked for.
        expected: &'static str,
        /// The registered type it has.
        found: &'static str,
    },
}

impl fmt::Display for ObjectError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ObjectError::Stale { id } => write!(f, "object {id} does not exist (removed or from another simulation)"),
            ObjectError::Busy { id, type_name } => write!(
                f,
                "object {id} ({type_name}) is busy: it is running a method that (directly or through a callback) tried to reach it again"
            ),
            ObjectError::WrongType { id, expected, found } => {
                write!(f, "object {id} is a {found}, not a {expected}")
            }
        }
    }
}

impl std::error::Error for ObjectError {}

/// Why two objects could not be aggregated.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum AggregateError {
    /// Both aggregates already hold an object of this registered type (ns-3 forbids it).
    Duplicate {
        /// The registered type present twice.
        type_name: &'static str,
        /// The member already in the first aggregate.
        existing: ObjectId,
        /// The member of the second aggregate.
        incoming: ObjectId,
    },
    /// One of the objects does not exist.
    Object(ObjectError),
}

impl fmt::Display for AggregateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AggregateError::Duplicate { type_name, existing, incoming } => write!(
                f,
                "cannot aggregate {incoming}: its aggregate and that of {existing} both hold a {type_name}"
            ),
            AggregateError::Object(e) => write!(f, "cannot aggregate: {e}"),
        }
    }
}

impl std::error::Error for AggregateError {}

impl From<ObjectError> for AggregateError {
    fn from(e: ObjectError) -> Self {
        AggregateError::Object(e)
    }
}

enum State {
    Vacant,
    Present(Box<dyn Object>),
    Lent,
}

struct Slot {
    generation: u32,
    state: State,
    info: &'static TypeInfo,
    /// Index into `groups`, if the object was ever aggregated.
    group: Option<u32>,
}

/// Owns the objects of one simulation. Ids are handed out in creation order; a removed object's
/// slot is not reused, so ids stay unique for the life of the simulation.
#[derive(Default)]
pub struct ObjectStore {
    slots: Vec<Slot>,
    groups: Vec<Vec<ObjectId>>,
}

impl ObjectStore {
    /// Takes ownership of `object`, whose registry record is `info`.
    pub fn insert(&mut self, object: Box<dyn Object>, info: &'static TypeInfo) -> ObjectId {
        let index = u32::try_from(self.slots.len()).expect("more than 2^32 objects");
        self.slots.push(Slot { generation: 0, state: State::Present(object), info, group: None });
        ObjectId { index, generation: 0 }
    }

    fn slot(&self, id: ObjectId) -> Result<&Slot, ObjectError> {
        match self.slots.get(id.index as usize) {
            Some(s) if s.generation == id.generation && !matches!(s.state, State::Vacant) => Ok(s),
            _ => Err(ObjectError::Stale { id }),
        }
    }

    fn slot_mut(&mut self, id: ObjectId) -> Result<&mut Slot, ObjectError> {
        match self.slots.get_mut(id.index as usize) {
            Some(s) if s.generation == id.generation && !matches!(s.state, State::Vacant) => Ok(s),
            _ => Err(ObjectError::Stale { id }),
        }
    }

    /// How many slots the store has handed out: an upper bound on the distinct live objects, so
    /// a walk over object links that takes more steps than this has gone round a cycle.
    pub fn slot_count(&self) -> usize {
        self.slots.len()
    }

    /// Whether `id` refers to a live object (present or lent out).
    pub fn contains(&self, id: ObjectId) -> bool {
        self.slot(id).is_ok()
    }

    /// The registry record of the object's type; works while the object is lent out.
    pub fn type_info(&self, id: ObjectId) -> Result<&'static TypeInfo, ObjectError> {
        Ok(self.slot(id)?.info)
    }

    /// Shared access to the object.
    pub fn get(&self, id: ObjectId) -> Result<&dyn Object, ObjectError> {
        let slot = self.slot(id)?;
        match &slot.state {
            State::Present(o) => Ok(o.as_ref()),
            _ => Err(ObjectError::Busy { id, type_name: slot.info.name }),
        }
    }

    /// Exclusive access to the object.
    pub fn get_mut(&mut self, id: ObjectId) -> Result<&mut dyn Object, ObjectError> {
        let slot = self.slot_mut(id)?;
        let type_name = slot.info.name;
        match &mut slot.state {
            State::Present(o) => Ok(o.as_mut()),
            _ => Err(ObjectError::Busy { id, type_name }),
        }
    }

    /// Lends the object out; it must come back through [`ObjectStore::put_back`].
    pub fn take(&mut self, id: ObjectId) -> Result<Box<dyn Object>, ObjectError> {
        let slot = self.slot_mut(id)?;
        match std::mem::replace(&mut slot.state, State::Lent) {
            State::Present(o) => Ok(o),
            other => {
                slot.state = other;
                Err(ObjectError::Busy { id, type_name: slot.info.name })
            }
        }
    }

    /// Returns a lent object to its slot. An object removed while lent is dropped here.
    pub fn put_back(&mut self, id: ObjectId, object: Box<dyn Object>) {
        if let Ok(slot) = self.slot_mut(id) {
            debug_assert!(matches!(slot.state, State::Lent), "put_back of an object that was not lent");
            slot.state = State::Present(object);
        }
    }

    /// Removes the object (and its membership in an aggregate); a lent object is dropped when it
    /// comes back.
    pub fn remove(&mut self, id: ObjectId) -> Result<(), ObjectError> {
        let slot = self.slot_mut(id)?;
        slot.state = State::Vacant;
        slot.generation += 1;
        if let Some(g) = slot.group.take() {
            self.groups[g as usize].retain(|m| *m != id);
        }
        Ok(())
    }

    /// Ids of every live object, in creation order.
    pub fn ids(&self) -> impl Iterator<Item = ObjectId> + '_ {
        self.slots
            .iter()
            .enumerate()
            .filter(|(_, s)| !matches!(s.state, State::Vacant))
            .map(|(i, s)| ObjectId { index: i as u32, generation: s.generation })
    }

    /// Number of slots ever used (live or removed).
    pub fn capacity_used(&self) -> usize {
        self.slots.len()
    }

    /// The id currently in slot `index`, if live.
    pub fn id_at(&self, index: usize) -> Option<ObjectId> {
        let s = self.slots.get(index)?;
        (!matches!(s.state, State::Vacant))
            .then_some(ObjectId { index: index as u32, generation: s.generation })
    }

    /// Joins the aggregates of `a` and `b` (ns-3 `AggregateObject`). Fails, changing nothing, if
    /// the joined aggregate would hold two objects of the same registered type.
    pub fn aggregate(&mut self, a: ObjectId, b: ObjectId) -> Result<(), AggregateError> {
        let left = self.aggregate_members(a)?;
        let right = self.aggregate_members(b)?;
        if left.contains(&b) {
            return Ok(());
        }
        for &l in &left {
            for &r in &right {
                if self.slot(l)?.info.name == self.slot(r)?.info.name {
                    return Err(AggregateError::Duplicate {
                        type_name: self.slot(l)?.info.name,
                        existing: l,
                        incoming: r,
                    });
                }
            }
        }
        let group = match self.slot(a)?.group {
            Some(g) => g,
            None => {
                self.groups.push(vec![a]);
                let g = (self.groups.len() - 1) as u32;
                self.slot_mut(a)?.group = Some(g);
                g
            }
        };
        if let Some(old) = self.slot(b)?.group {
            self.groups[old as usize].clear();
        }
        for &r in &right {
            self.slot_mut(r)?.group = Some(group);
        }
        self.groups[group as usize].extend(right);
        Ok(())
    }

    /// The first member of `id`'s aggregate (itself included, in aggregation order) for which
    /// `pred` holds, without collecting the members.
    pub fn find_member(
        &self,
        id: ObjectId,
        mut pred: impl FnMut(ObjectId) -> bool,
    ) -> Result<Option<ObjectId>, ObjectError> {
        Ok(match self.slot(id)?.group {
            Some(g) => self.groups[g as usize].iter().copied().find(|&m| pred(m)),
            None => pred(id).then_some(id),
        })
    }

    /// Every member of the object's aggregate, itself included, in the order they joined.
    pub fn aggregate_members(&self, id: ObjectId) -> Result<Vec<ObjectId>, ObjectError> {
        Ok(match self.slot(id)?.group {
            Some(g) => self.groups[g as usize].clone(),
            None => vec![id],
        })
    }
}
