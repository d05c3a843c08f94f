//! ns-3 style configuration by path: `Config::set`, `set_default`, `get`, `connect`,
//! `lookup_matches`, over the roots a simulation registers (`NodeList`, `DroneList`, ...).
//!
//! Unlike ns-3, a path that matches nothing is an error that says where matching stopped and
//! what was there; [`Config::set_if_any`] is the explicit form that accepts zero matches.
//! Values are checked on every match before any is written, so a failing `set` changes nothing.

mod path;

pub use path::{ConfigPath, IndexMatcher, PathError, Segment};

use crate::attribute::{AttrInput, AttrKind, AttrValue};
use crate::object::ObjectId;
use crate::registry::{registry, FactoryError, TypeInfo};
use crate::sim::{AttrError, Simulation};
use crate::suggest;
use crate::time::Time;
use crate::trace::{erase_sink, SinkId};
use std::fmt;
use std::ops::Range;

/// An object a path reached, with the concrete path that reached it (the trace context).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PathMatch {
    /// The object.
    pub id: ObjectId,
    /// The path with every wildcard and index resolved, e.g. `/NodeList/3/DeviceList/0`.
    pub trail: String,
}

/// Why a config operation failed.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// The path does not parse.
    Path(PathError),
    /// Matching stopped: no object matched at `span` of `path`.
    NoMatch {
        /// The path as given.
        path: String,
        /// Byte span of the segment where the match set became empty.
        span: Range<usize>,
        /// What was there and what it offered.
        reason: String,
    },
    /// The leaf attribute cannot be read or written on a match.
    Attribute {
        /// The concrete path of the match.
        trail: String,
        /// What is wrong.
        error: AttrError,
    },
    /// The leaf is not a trace source of a match.
    UnknownTrace {
        /// The concrete path of the match.
        trail: String,
        /// Registered type of the match.
        type_name: &'static str,
        /// The name asked for.
        name: String,
        /// The nearest trace source name.
        suggestion: Option<&'static str>,
        /// Every trace source of the type.
        available: Vec<&'static str>,
    },
    /// The sink's argument type does not match the trace source's.
    Signature {
        /// The concrete path of the match.
        trail: String,
        /// The source's argument type.
        expected: &'static str,
        /// The sink's argument type.
        found: &'static str,
    },
    /// A `set_default` name that is not `ns3::Type::Attribute`, or a value it rejects.
    Default(FactoryError),
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::Path(e) => write!(f, "{e}"),
            ConfigError::NoMatch { path, span, reason } => write!(
                f,
                "config path {path:?} matches nothing at {:?} (after {:?}): {reason}",
                &path[span.clone()],
                &path[..span.start.saturating_sub(1)]
            ),
            ConfigError::Attribute { trail, error } => write!(f, "{trail}: {error}"),
            ConfigError::UnknownTrace { trail, type_name, name, suggestion, available } => write!(
                f,
                "{trail}: {type_name} has no trace source {name:?}{} (it has: {})",
                suggest::did_you_mean(*suggestion),
                if available.is_empty() { "none".to_string() } else { available.join(", ") }
            ),
            ConfigError::Signature { trail, expected, found } => {
                write!(f, "{trail}: trace source takes {expected}, the sink takes {found}")
            }
            ConfigError::Default(e) => write!(f, "set_default: {e}"),
        }
    }
}

impl std::error::Error for ConfigError {}

impl From<PathError> for ConfigError {
    fn from(e: PathError) -> Self {
        ConfigError::Path(e)
    }
}

/// Sinks connected by one [`Config::connect`] call, for [`Config::disconnect`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Connections {
    items: Vec<(ObjectId, &'static str, SinkId)>,
}

impl Connections {
    /// Number of trace sources connected.
    pub fn len(&self) -> usize {
        self.items.len()
    }
    /// Whether nothing was connected.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

/// The config API of one simulation: `sim.config().set(path, value)`.
///
/// ```
/// use iodsim_core::Simulation;
/// let mut sim = Simulation::new();
/// // Objects are reached from roots the models register; an unknown root is an error.
/// let err = sim.config().set("/NodeList/*/Mass", 1.0).unwrap_err();
/// assert!(err.to_string().contains("no root \"NodeList\""));
/// // The explicit form for "zero matches is fine":
/// sim.declare_root("NodeList");
/// assert_eq!(sim.config().set_if_any("/NodeList/*/Mass", 1.0).unwrap(), 0);
/// ```
pub struct Config<'a> {
    sim: &'a mut Simulation,
}

impl Simulation {
    /// The config API over this simulation's objects.
    pub fn config(&mut self) -> Config<'_> {
        Config { sim: self }
    }

    /// Sets the initial value of an attribute for objects created afterwards
    /// (`"ns3::TcpSocket::SegmentSize"`; ns-3 `Config::SetDefault`). The name is split at its
    /// last `::`; the type may be the declaring type or any subtype.
    pub fn set_default<'a>(
        &mut self,
        name: &str,
        value: impl Into<AttrInput<'a>>,
    ) -> Result<(), ConfigError> {
        let reg = registry();
        let (type_name, attr_name) = name.rsplit_once("::").ok_or_else(|| {
            ConfigError::Default(FactoryError::Syntax {
                text: name.to_owned(),
                reason: "expected ns3::Type::Attribute",
            })
        })?;
        let t = reg.get(type_name).map_err(|e| ConfigError::Default(FactoryError::UnknownType(e)))?;
        let attr = reg.settable_attribute(t, attr_name).map_err(ConfigError::Default)?;
        let v = attr.kind.accept(value.into(), reg).map_err(|error| {
            ConfigError::Default(FactoryError::BadValue { type_name: t.name, attribute: attr.name, error })
        })?;
        self.defaults.insert(t.name, attr.name, v);
        Ok(())
    }

    /// Every object `path` reaches (the whole path is traversed; its last segment is not a leaf).
    pub fn lookup_matches(&self, path: &str) -> Result<Vec<PathMatch>, ConfigError> {
        let p = ConfigPath::parse(path)?;
        self.resolve(&p, p.segments.len())
    }

    /// Resolves the first `upto` segments of `p`.
    fn resolve(&self, p: &ConfigPath, upto: usize) -> Result<Vec<PathMatch>, ConfigError> {
        let reg = registry();
        let segs = &p.segments[..upto];
        let no_match = |i: usize, reason: String| ConfigError::NoMatch {
            path: p.text.clone(),
            span: p.segments[i].1.clone(),
            reason,
        };
        let Some((Segment::Name(root), _)) = segs.first() else {
            let roots: Vec<&str> = self.root_names().collect();
            return Err(no_match(0, format!("a path starts with a root: {}", roots.join(", "))));
        };
        if !self.root_names().any(|r| r == root) {
            let roots: Vec<&str> = self.root_names().collect();
            return Err(no_match(
                0,
                format!(
                    "no root {root:?}{} (roots: {})",
                    suggest::did_you_mean(suggest::nearest(root, roots.iter().copied())),
                    roots.join(", ")
                ),
            ));
        }
        // A pending list waits for its index segment.
        // Each list's elements with their keys (positions, or a map's keys).
        let mut pending: Option<Vec<(String, Vec<(usize, ObjectId)>)>> =
            Some(vec![(format!("/{root}"), self.root(root).iter().copied().enumerate().collect())]);
        let mut matches: Vec<PathMatch> = Vec::new();
        for (i, (seg, _)) in segs.iter().enumerate().skip(1) {
            if let Some(lists) = pending.take() {
                let index: Box<dyn Fn(usize) -> bool> = match seg {
                    Segment::Wildcard => Box::new(|_| true),
                    Segment::Index(m) => Box::new(move |k| m.matches(k)),
                    _ => return Err(no_match(i, "expected an index or '*' after a list".into())),
                };
                matches = lists
                    .iter()
                    .flat_map(|(trail, ids)| {
                        ids.iter()
                            .filter(|(k, _)| index(*k))
                            .map(move |(k, id)| PathMatch { id: *id, trail: format!("{trail}/{k}") })
                    })
                    .collect();
                if matches.is_empty() {
                    let sizes: Vec<String> =
                        lists.iter().map(|(t, ids)| format!("{t} has {} elements", ids.len())).collect();
                    return Err(no_match(i, format!("no element at this index ({})", sizes.join(", "))));
                }
                continue;
            }
            match seg {
                Segment::Type(name) => {
                    if let Err(e) = reg.get(name) {
                        return Err(no_match(i, e.to_string()));
                    }
                    let found: Vec<PathMatch> = matches
                        .iter()
                        .filter_map(|m| {
                            self.find_aggregate_by_name(m.id, name)
                                .map(|id| PathMatch { id, trail: format!("{}/${name}", m.trail) })
                        })
                        .collect();
                    if found.is_empty() {
                        return Err(no_match(
                            i,
                            format!(
                                "no object of type {name} here or in its aggregate ({})",
                                self.describe(&matches)
                            ),
                        ));
                    }
                    matches = found;
                }
                Segment::Name(name) => {
                    let mut lists = Vec::new();
                    let mut next = Vec::new();
                    for m in &matches {
                        let t = self.objects.type_info(m.id).map_err(|e| no_match(i, e.to_string()))?;
                        let Some(attr) = reg.find_attribute(t, name) else {
                            continue;
                        };
                        let trail = format!("{}/{name}", m.trail);
                        match self.attribute(m.id, attr.name) {
                            Ok(AttrValue::Pointer(Some(id))) => next.push(PathMatch { id, trail }),
                            Ok(AttrValue::ObjectVec(ids)) => {
                                lists.push((trail, ids.into_iter().enumerate().collect()))
                            }
                            Ok(AttrValue::ObjectMap(entries)) => lists
                                .push((trail, entries.into_iter().map(|(k, id)| (k as usize, id)).collect())),
                            _ => {}
                        }
                    }
                    if !lists.is_empty() {
                        if !next.is_empty() {
                            return Err(no_match(
                                i,
                                format!("{name} is a list on some objects and a pointer on others"),
                            ));
                        }
                        pending = Some(lists);
                        continue;
                    }
                    if next.is_empty() {
                        return Err(no_match(
                            i,
                            format!(
                                "no object here has a non-null pointer or list {name:?} ({})",
                                self.describe(&matches)
                            ),
                        ));
                    }
                    matches = next;
                }
                Segment::Wildcard => {
                    let mut next = Vec::new();
                    for m in &matches {
                        let t = self.objects.type_info(m.id).map_err(|e| no_match(i, e.to_string()))?;
                        for attr in reg.all_attributes(t).filter(|a| matches!(a.kind, AttrKind::Pointer(_))) {
                            if let Ok(AttrValue::Pointer(Some(id))) = self.attribute(m.id, attr.name) {
                                next.push(PathMatch { id, trail: format!("{}/{}", m.trail, attr.name) });
                            }
                        }
                    }
                    if next.is_empty() {
                        return Err(no_match(
                            i,
                            format!("no pointer attribute leads anywhere ({})", self.describe(&matches)),
                        ));
                    }
                    matches = next;
                }
                Segment::Index(_) => {
                    return Err(no_match(i, "an index must follow a list attribute or a root".into()))
                }
            }
        }
        if let Some(lists) = pending {
            // The path ends on a list: every element.
            matches = lists
                .into_iter()
                .flat_map(|(trail, ids)| {
                    ids.into_iter().map(move |(k, id)| PathMatch { id, trail: format!("{trail}/{k}") })
                })
                .collect();
        }
        Ok(matches)
    }

    /// "ns3::Node offers DeviceList, ApplicationList; ..." for error messages.
    fn describe(&self, matches: &[PathMatch]) -> String {
        let reg = registry();
        let mut seen: Vec<&'static str> = Vec::new();
        let mut parts = Vec::new();
        for m in matches {
            let Ok(t) = self.objects.type_info(m.id) else {
                continue;
            };
            if seen.contains(&t.name) {
                continue;
            }
            seen.push(t.name);
            let links: Vec<&str> = reg
                .all_attributes(t)
                .filter(|a| {
                    matches!(a.kind, AttrKind::Pointer(_) | AttrKind::ObjectVec(_) | AttrKind::ObjectMap(_))
                })
                .map(|a| a.name)
                .collect();
            let aggregate: Vec<&str> = self
                .objects
                .aggregate_members(m.id)
                .unwrap_or_default()
                .iter()
                .filter(|o| **o != m.id)
                .filter_map(|o| self.objects.type_info(*o).ok().map(|t: &TypeInfo| t.name))
                .collect();
            parts.push(format!(
                "{} offers {}{}",
                t.name,
                if links.is_empty() { "no pointers or lists".to_string() } else { links.join(", ") },
                if aggregate.is_empty() {
                    String::new()
                } else {
                    format!("; aggregated with ${}", aggregate.join(", $"))
                }
            ));
        }
        parts.join("; ")
    }

    /// Splits a path into the objects it reaches and its leaf name.
    fn resolve_leaf(&self, path: &str) -> Result<(ConfigPath, Vec<PathMatch>, String), ConfigError> {
        let p = ConfigPath::parse(path)?;
        let n = p.segments.len();
        let Some((Segment::Name(leaf), _)) = p.segments.last().filter(|_| n >= 2) else {
            return Err(ConfigError::NoMatch {
                path: p.text.clone(),
                span: p.segments[n - 1].1.clone(),
                reason: "the path must end with an attribute or trace source name".into(),
            });
        };
        let leaf = leaf.clone();
        let matches = self.resolve(&p, n - 1)?;
        Ok((p, matches, leaf))
    }
}

impl Config<'_> {
    /// Sets the leaf attribute on every object the path reaches; returns how many. Zero matches
    /// is an error (see the module docs); the value is checked on every match before any write.
    pub fn set<'a>(&mut self, path: &str, value: impl Into<AttrInput<'a>>) -> Result<usize, ConfigError> {
        let (_, matches, leaf) = self.sim.resolve_leaf(path)?;
        self.write_all(&matches, &leaf, value.into())
    }

    /// Like [`Config::set`], but a path that matches nothing sets nothing and returns `Ok(0)`.
    pub fn set_if_any<'a>(
        &mut self,
        path: &str,
        value: impl Into<AttrInput<'a>>,
    ) -> Result<usize, ConfigError> {
        match self.sim.resolve_leaf(path) {
            Ok((_, matches, leaf)) => self.write_all(&matches, &leaf, value.into()),
            Err(ConfigError::NoMatch { .. }) => Ok(0),
            Err(e) => Err(e),
        }
    }

    fn write_all(
        &mut self,
        matches: &[PathMatch],
        leaf: &str,
        input: AttrInput<'_>,
    ) -> Result<usize, ConfigError> {
        let mut checked = Vec::with_capacity(matches.len());
        for m in matches {
            let at = |error| ConfigError::Attribute { trail: format!("{}/{leaf}", m.trail), error };
            let t = self.sim.type_of(m.id).map_err(|e| at(e.into()))?;
            let attr = self.sim.lookup_attribute(t, leaf).map_err(at)?;
            let v = self.sim.accept_for_set(t, attr, input.clone()).map_err(at)?;
            checked.push((m, t, attr, v));
        }
        for (m, t, attr, v) in checked {
            self.sim
                .write_attribute(m.id, t, attr, v)
                .map_err(|error| ConfigError::Attribute { trail: format!("{}/{leaf}", m.trail), error })?;
        }
        Ok(matches.len())
    }

    /// Reads the leaf attribute on every object the path reaches, with each concrete path.
    pub fn get(&self, path: &str) -> Result<Vec<(String, AttrValue)>, ConfigError> {
        let (_, matches, leaf) = self.sim.resolve_leaf(path)?;
        matches
            .iter()
            .map(|m| {
                let trail = format!("{}/{leaf}", m.trail);
                match self.sim.attribute(m.id, &leaf) {
                    Ok(v) => Ok((trail, v)),
                    Err(error) => Err(ConfigError::Attribute { trail, error }),
                }
            })
            .collect()
    }

    /// Sets a default (see [`Simulation::set_default`]).
    pub fn set_default<'a>(
        &mut self,
        name: &str,
        value: impl Into<AttrInput<'a>>,
    ) -> Result<(), ConfigError> {
        self.sim.set_default(name, value)
    }

    /// Every object the path reaches.
    pub fn lookup_matches(&self, path: &str) -> Result<Vec<PathMatch>, ConfigError> {
        self.sim.lookup_matches(path)
    }

    /// Connects a sink to the trace source named by the leaf on every object the path reaches
    /// *now* (ns-3 semantics: objects created later are not connected). The sink receives the
    /// concrete path (e.g. `/NodeList/2/$ns3::Drone/CourseChange`), the time and the arguments;
    /// each match gets its own clone of the sink.
    pub fn connect<A: 'static>(
        &mut self,
        path: &str,
        sink: impl FnMut(&str, Time, &A) + Clone + 'static,
    ) -> Result<Connections, ConfigError> {
        self.connect_erased::<A>(path, &mut |trail| {
            let mut sink = sink.clone();
            erase_sink(move |t, a: &A| sink(&trail, t, a))
        })
    }

    /// Like [`Config::connect`], for sinks that do not need the path.
    pub fn connect_without_context<A: 'static>(
        &mut self,
        path: &str,
        sink: impl FnMut(Time, &A) + Clone + 'static,
    ) -> Result<Connections, ConfigError> {
        self.connect_erased::<A>(path, &mut |_| erase_sink(sink.clone()))
    }

    fn connect_erased<A: 'static>(
        &mut self,
        path: &str,
        make_sink: &mut dyn FnMut(String) -> Box<dyn std::any::Any>,
    ) -> Result<Connections, ConfigError> {
        let reg = registry();
        let (_, matches, leaf) = self.sim.resolve_leaf(path)?;
        let mut found = Vec::with_capacity(matches.len());
        for m in &matches {
            let trail = format!("{}/{leaf}", m.trail);
            let t = self
                .sim
                .type_of(m.id)
                .map_err(|e| ConfigError::Attribute { trail: trail.clone(), error: e.into() })?;
            let Some(trace) = reg.find_trace(t, &leaf) else {
                let available: Vec<&'static str> = reg.all_traces(t).map(|tr| tr.name).collect();
                return Err(ConfigError::UnknownTrace {
                    trail,
                    type_name: t.name,
                    name: leaf.clone(),
                    suggestion: suggest::nearest(&leaf, available.iter().copied()),
                    available,
                });
            };
            if !trace.accepts::<A>() {
                return Err(ConfigError::Signature {
                    trail,
                    expected: trace.signature,
                    found: std::any::type_name::<A>(),
                });
            }
            found.push((m.id, t, trace, trail));
        }
        let mut items = Vec::with_capacity(found.len());
        for (id, t, trace, trail) in found {
            let obj = self
                .sim
                .objects
                .get_mut(id)
                .map_err(|e| ConfigError::Attribute { trail: trail.clone(), error: e.into() })?;
            let projected = reg.project_mut(obj, t, trace.declared_by).expect("trace found on an ancestor");
            let source = trace.source(projected, reg).expect("trace accessor matches its declaring type");
            let sink_id = source.connect_any(make_sink(trail.clone())).map_err(|e| {
                ConfigError::Signature { trail, expected: e.expected, found: std::any::type_name::<A>() }
            })?;
            items.push((id, trace.name, sink_id));
        }
        Ok(Connections { items })
    }

    /// Disconnects the sinks of one `connect` call; returns how many were still connected.
    pub fn disconnect(&mut self, connections: Connections) -> usize {
        let reg = registry();
        let mut count = 0;
        for (id, name, sink) in connections.items {
            let Ok(t) = self.sim.type_of(id) else {
                continue;
            };
            let Some(trace) = reg.find_trace(t, name) else {
                continue;
            };
            let Ok(obj) = self.sim.objects.get_mut(id) else {
                continue;
            };
            if let Some(source) =
                reg.project_mut(obj, t, trace.declared_by).and_then(|o| trace.source(o, reg))
            {
                count += usize::from(source.disconnect_sink(sink));
            }
        }
        count
    }
}
