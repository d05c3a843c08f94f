//! The type registry: one read-only record per registered type, collected at link time with
//! `inventory` and built once, lazily, into a process-wide table (the only global in iodsim, and
//! it is immutable).
//!
//! Building checks every entry and reports all problems at once: duplicate names and aliases,
//! missing parents, parent cycles, missing help, duplicate attribute or trace names, defaults
//! that their own kind rejects, interfaces without a caster. A test builds it.

mod builder;

pub(crate) use builder::CasterFns;
pub use builder::{Facet, TypeBuilder};

use crate::attribute::{AttrInput, AttrKind, AttrValue, ObjectFactory, SetCtx, ValueError};
use crate::hash::FastHash;
use crate::object::Object;
use crate::suggest;
use crate::trace::ErasedTrace;
use once_cell::sync::Lazy;
use std::any::{Any, TypeId as RustTypeId};
use std::collections::HashMap;
use std::fmt;

pub(crate) type Getter =
    Box<dyn Fn(&dyn Object, &Registry, crate::time::Time) -> Option<AttrValue> + Send + Sync>;
pub(crate) type Setter =
    Box<dyn Fn(&mut dyn Object, AttrValue, &mut SetCtx<'_>) -> Result<(), &'static str> + Send + Sync>;
pub(crate) type TraceAccess =
    Box<dyn for<'a> Fn(&'a mut dyn Object, &Registry) -> Option<&'a mut dyn ErasedTrace> + Send + Sync>;

/// An entry submitted by [`register_type!`](crate::register_type) or
/// [`register_interface!`](crate::register_interface).
pub struct TypeEntry {
    /// Produces the type's record.
    pub build: fn() -> TypeInfo,
}
inventory::collect!(TypeEntry);

/// What may be done with an attribute (ns-3's `ATTR_GET`, `ATTR_SET`, `ATTR_CONSTRUCT`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AttrFlags {
    /// Readable with `get`.
    pub read: bool,
    /// Writable after construction with `set`.
    pub write: bool,
    /// Given a value (default or factory value) at construction.
    pub construct: bool,
}

impl AttrFlags {
    /// Read, write and construct.
    pub const ALL: AttrFlags = AttrFlags { read: true, write: true, construct: true };

    /// `"RWC"`-style letters for listings.
    pub fn letters(self) -> String {
        [(self.read, 'R'), (self.write, 'W'), (self.construct, 'C')]
            .iter()
            .map(|&(on, c)| if on { c } else { '-' })
            .collect()
    }
}

/// One attribute of a registered type.
pub struct AttributeInfo {
    /// Name, verbatim from ns-3 (`"Mass"`, `"TxPowerStart"`).
    pub name: &'static str,
    /// One sentence saying what the value means.
    pub help: &'static str,
    /// What it accepts, with unit and range.
    pub kind: AttrKind,
    /// What may be done with it.
    pub flags: AttrFlags,
    /// The type default (meaningful when `has_default`).
    pub default: AttrValue,
    pub(crate) default_text: Option<&'static str>,
    /// Whether the attribute has an initial value applied at construction.
    pub has_default: bool,
    /// The type that declared it (the concrete type or one of its ancestors).
    pub declared_by: &'static str,
    pub(crate) get: Option<Getter>,
    pub(crate) set: Option<Setter>,
}

/// One trace source of a registered type.
pub struct TraceInfo {
    /// Name, verbatim from ns-3 (`"CourseChange"`).
    pub name: &'static str,
    /// What firing it means.
    pub help: &'static str,
    /// The argument type, as Rust prints it.
    pub signature: &'static str,
    pub(crate) arg_type: RustTypeId,
    /// The type that declared it.
    pub declared_by: &'static str,
    pub(crate) access: TraceAccess,
}

impl TraceInfo {
    /// The source on `o` (already projected to the declaring type).
    pub(crate) fn source<'a>(
        &self,
        o: &'a mut dyn Object,
        reg: &Registry,
    ) -> Option<&'a mut dyn ErasedTrace> {
        (self.access)(o, reg)
    }
    /// Whether sinks taking `A` fit this source.
    pub fn accepts<A: 'static>(&self) -> bool {
        self.arg_type == RustTypeId::of::<A>()
    }
}

pub(crate) struct Embed {
    pub(crate) get: Box<dyn Fn(&dyn Object) -> Option<&dyn Object> + Send + Sync>,
    pub(crate) get_mut: Box<dyn Fn(&mut dyn Object) -> Option<&mut dyn Object> + Send + Sync>,
}

pub(crate) struct Caster {
    pub(crate) interface: &'static str,
    /// `I` of the `CasterFns<I>` in `fns`: found by comparing ids, without a call per caster.
    pub(crate) interface_type: RustTypeId,
    pub(crate) fns: Box<dyn Any + Send + Sync>,
}

/// The registry record of a type (ns-3's `TypeId`; named differently to avoid a clash with
/// `std::any::TypeId`).
pub struct TypeInfo {
    /// Registered name, e.g. `"ns3::Drone"`.
    pub name: &'static str,
    /// Parent type name; `None` means directly below `ns3::Object`.
    pub parent: Option<&'static str>,
    /// Group for listings.
    pub group: &'static str,
    /// What the type models.
    pub help: &'static str,
    /// Whether this is an interface (abstract; only reached through implementors).
    pub is_interface: bool,
    /// Deprecated names that resolve to this type.
    pub aliases: Vec<&'static str>,
    /// Attributes declared by this type itself (ancestors' are found through `parent`).
    pub attributes: Vec<AttributeInfo>,
    /// Trace sources declared by this type itself.
    pub traces: Vec<TraceInfo>,
    /// The Rust type behind it.
    pub rust_name: &'static str,
    pub(crate) rust_type: RustTypeId,
    pub(crate) constructor: Option<fn() -> Box<dyn Object>>,
    pub(crate) embed: Option<Embed>,
    pub(crate) casters: Vec<Caster>,
    /// Index of the parent in the registry (resolved when the registry is built).
    pub(crate) parent_index: Option<usize>,
}

impl TypeInfo {
    pub(crate) fn empty(name: &'static str, rust_type: RustTypeId, rust_name: &'static str) -> TypeInfo {
        TypeInfo {
            name,
            parent: None,
            group: "",
            help: "",
            is_interface: false,
            aliases: Vec::new(),
            attributes: Vec::new(),
            traces: Vec::new(),
            rust_name,
            rust_type,
            constructor: None,
            embed: None,
            casters: Vec::new(),
            parent_index: None,
        }
    }

    /// Whether objects of this type can be created by name.
    pub fn is_creatable(&self) -> bool {
        self.constructor.is_some()
    }

    /// An attribute declared by this type itself.
    pub fn own_attribute(&self, name: &str) -> Option<&AttributeInfo> {
        self.attributes.iter().find(|a| a.name == name)
    }

    fn caster<I: ?Sized + 'static>(&self) -> Option<&CasterFns<I>> {
        let wanted = RustTypeId::of::<I>();
        self.casters.iter().find(|c| c.interface_type == wanted)?.fns.downcast_ref::<CasterFns<I>>()
    }
}

/// A problem found while building the registry.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
#[allow(missing_docs)] // fields name the type and item concerned
pub enum RegistryError {
    /// Two types (or a type and an alias) share a name.
    DuplicateName(&'static str),
    /// A type names a parent that is not registered.
    MissingParent { type_name: &'static str, parent: &'static str },
    /// The parent chain of a type loops.
    ParentCycle(&'static str),
    /// A type, attribute or trace source has no help text.
    MissingHelp { type_name: &'static str, item: &'static str },
    /// A type declares the same attribute or trace name twice (itself or with an ancestor).
    DuplicateItem { type_name: &'static str, item: &'static str },
    /// An attribute's default is rejected by its own kind.
    BadDefault { type_name: &'static str, attribute: &'static str, error: ValueError },
    /// A concrete type has an interface ancestor but no caster to it.
    MissingCaster { type_name: &'static str, interface: &'static str },
}

impl fmt::Display for RegistryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RegistryError::DuplicateName(n) => write!(f, "type name {n} is registered twice"),
            RegistryError::MissingParent { type_name, parent } => {
                write!(f, "{type_name}: parent {parent} is not registered")
            }
            RegistryError::ParentCycle(n) => write!(f, "{n}: parent chain loops"),
            RegistryError::MissingHelp { type_name, item } => {
                write!(f, "{type_name}: {item} has no help text")
            }
            RegistryError::DuplicateItem { type_name, item } => {
                write!(f, "{type_name}: {item} is declared twice (by the type or an ancestor)")
            }
            RegistryError::BadDefault { type_name, attribute, error } => {
                write!(f, "{type_name}::{attribute}: default rejected: {error}")
            }
            RegistryError::MissingCaster { type_name, interface } => write!(
                f,
                "{type_name}: has interface ancestor {interface} but no `.implements::<dyn ...>()` caster"
            ),
        }
    }
}

impl std::error::Error for RegistryError {}

/// A type name that is not registered.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownType {
    /// The name asked for.
    pub name: String,
    /// The nearest registered name, if one is close.
    pub suggestion: Option<&'static str>,
}

impl fmt::Display for UnknownType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown type {:?}{}", self.name, suggest::did_you_mean(self.suggestion))
    }
}

impl std::error::Error for UnknownType {}

/// Why an object-factory string or JSON model object is invalid.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
#[allow(missing_docs)] // fields name the type, attribute and offending text
pub enum FactoryError {
    /// Not of the form `ns3::Type[A=v|B=w]`.
    Syntax { text: String, reason: &'static str },
    /// The type is not registered.
    UnknownType(UnknownType),
    /// The type is registered but not derived from what the attribute needs.
    NotDerived { type_name: &'static str, base: &'static str },
    /// The type cannot be created (an interface or abstract type).
    NotCreatable { type_name: &'static str },
    /// An attribute is unknown for the type.
    UnknownAttribute {
        type_name: &'static str,
        attribute: String,
        suggestion: Option<&'static str>,
        available: Vec<&'static str>,
    },
    /// An attribute cannot be given at construction.
    NotSettable { type_name: &'static str, attribute: &'static str },
    /// A value does not fit its attribute.
    BadValue { type_name: &'static str, attribute: &'static str, error: ValueError },
}

impl fmt::Display for FactoryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FactoryError::Syntax { text, reason } => {
                write!(f, "invalid object factory {text:?}: {reason}")
            }
            FactoryError::UnknownType(u) => write!(f, "{u}"),
            FactoryError::NotDerived { type_name, base } => {
                write!(f, "{type_name} is not a {base}")
            }
            FactoryError::NotCreatable { type_name } => {
                write!(f, "{type_name} is abstract and cannot be created")
            }
            FactoryError::UnknownAttribute { type_name, attribute, suggestion, available } => write!(
                f,
                "{type_name} has no attribute {attribute:?}{} (it has: {})",
                suggest::did_you_mean(*suggestion),
                available.join(", ")
            ),
            FactoryError::NotSettable { type_name, attribute } => {
                write!(f, "attribute {attribute} of {type_name} cannot be set")
            }
            FactoryError::BadValue { type_name, attribute, error } => {
                write!(f, "attribute {attribute} of {type_name}: {error}")
            }
        }
    }
}

impl std::error::Error for FactoryError {}

/// The table of every registered type.
pub struct Registry {
    types: Vec<TypeInfo>,
    by_name: HashMap<&'static str, usize, FastHash>,
    by_rust: HashMap<RustTypeId, usize, FastHash>,
}

static REGISTRY: Lazy<Registry> = Lazy::new(|| match Registry::build() {
    Ok(r) => r,
    Err(problems) => {
        let list: Vec<String> = problems.iter().map(|p| format!("  - {p}")).collect();
        panic!("the type registry is invalid ({} problems):\n{}", problems.len(), list.join("\n"))
    }
});

/// Name equality with the common case first: a facet's `NAME` and its record's name are usually
/// the same string constant, so the pointers match and no bytes are compared.
#[inline]
fn same_name(a: &str, b: &str) -> bool {
    (a.as_ptr() == b.as_ptr() && a.len() == b.len()) || a == b
}

/// The process-wide registry, built on first use.
///
/// # Panics
/// If a registered type is invalid (a programming error in a model, listed in full); the
/// registry test catches this before anything ships.
pub fn registry() -> &'static Registry {
    &REGISTRY
}

impl Registry {
    /// Builds a registry from every `inventory` submission, reporting all problems at once.
    pub fn build() -> Result<Registry, Vec<RegistryError>> {
        Registry::from_infos(inventory::iter::<TypeEntry>.into_iter().map(|e| (e.build)()).collect())
    }

    /// Builds a registry from explicit records (for tests of the registry itself).
    pub fn from_infos(mut types: Vec<TypeInfo>) -> Result<Registry, Vec<RegistryError>> {
        types.sort_by(|a, b| a.name.cmp(b.name));
        let mut problems = Vec::new();
        let mut by_name = HashMap::with_hasher(FastHash);
        let mut by_rust = HashMap::with_hasher(FastHash);
        for (i, t) in types.iter().enumerate() {
            for name in std::iter::once(&t.name).chain(&t.aliases) {
                if by_name.insert(*name, i).is_some() {
                    problems.push(RegistryError::DuplicateName(name));
                }
            }
            by_rust.insert(t.rust_type, i);
        }
        for t in types.iter_mut() {
            t.parent_index = t.parent.and_then(|p| by_name.get(p).copied());
        }
        let mut reg = Registry { types, by_name, by_rust };
        reg.check(&mut problems);
        reg.resolve_defaults(&mut problems);
        if problems.is_empty() {
            Ok(reg)
        } else {
            Err(problems)
        }
    }

    fn check(&self, problems: &mut Vec<RegistryError>) {
        for t in &self.types {
            if t.help.is_empty() {
                problems.push(RegistryError::MissingHelp { type_name: t.name, item: "the type" });
            }
            if let Some(p) = t.parent {
                if !self.by_name.contains_key(p) {
                    problems.push(RegistryError::MissingParent { type_name: t.name, parent: p });
                    continue;
                }
            }
            let chain = match self.chain_checked(t) {
                Some(chain) => chain,
                None => {
                    problems.push(RegistryError::ParentCycle(t.name));
                    continue;
                }
            };
            let mut seen = std::collections::HashSet::with_hasher(FastHash);
            for a in chain.iter().flat_map(|c| c.attributes.iter().map(|a| (a.name, a.help))) {
                if !seen.insert(("attr", a.0)) {
                    problems.push(RegistryError::DuplicateItem { type_name: t.name, item: a.0 });
                }
            }
            for tr in chain.iter().flat_map(|c| c.traces.iter().map(|tr| tr.name)) {
                if !seen.insert(("trace", tr)) {
                    problems.push(RegistryError::DuplicateItem { type_name: t.name, item: tr });
                }
            }
            for a in &t.attributes {
                if a.help.is_empty() {
                    problems.push(RegistryError::MissingHelp { type_name: t.name, item: a.name });
                }
            }
            for tr in &t.traces {
                if tr.help.is_empty() {
                    problems.push(RegistryError::MissingHelp { type_name: t.name, item: tr.name });
                }
            }
            if !t.is_interface {
                self.check_casters(t, &chain, problems);
            }
        }
    }

    /// Every interface ancestor must be reachable: the nearest concrete type below it in the
    /// chain (the type itself or an embedded parent) must declare a caster.
    fn check_casters(&self, t: &TypeInfo, chain: &[&TypeInfo], problems: &mut Vec<RegistryError>) {
        let mut concrete = t;
        for c in chain.iter().skip(1) {
            if c.is_interface {
                if !concrete.casters.iter().any(|k| k.interface == c.name) {
                    problems
                        .push(RegistryError::MissingCaster { type_name: concrete.name, interface: c.name });
                }
            } else {
                concrete = c;
            }
        }
    }

    fn resolve_defaults(&mut self, problems: &mut Vec<RegistryError>) {
        let mut resolved = Vec::new();
        for (ti, t) in self.types.iter().enumerate() {
            for (ai, a) in t.attributes.iter().enumerate() {
                if !a.has_default {
                    continue;
                }
                let input = match a.default_text {
                    Some(text) => AttrInput::Str(text),
                    None => AttrInput::Value(a.default.clone()),
                };
                match a.kind.accept(input, self) {
                    Ok(v) => resolved.push((ti, ai, v)),
                    Err(error) => problems.push(RegistryError::BadDefault {
                        type_name: t.name,
                        attribute: a.name,
                        error,
                    }),
                }
            }
        }
        for (ti, ai, v) in resolved {
            self.types[ti].attributes[ai].default = v;
        }
    }

    fn chain_checked<'a>(&'a self, t: &'a TypeInfo) -> Option<Vec<&'a TypeInfo>> {
        let mut chain = vec![t];
        let mut cur = t;
        while let Some(p) = cur.parent {
            cur = &self.types[*self.by_name.get(p)?];
            if chain.len() > self.types.len() {
                return None;
            }
            chain.push(cur);
        }
        Some(chain)
    }

    /// Every registered type, sorted by name.
    pub fn types(&self) -> impl Iterator<Item = &TypeInfo> {
        self.types.iter()
    }

    /// The type registered under `name` or an alias of it.
    pub fn get(&self, name: &str) -> Result<&TypeInfo, UnknownType> {
        match self.by_name.get(name) {
            Some(&i) => {
                let t = &self.types[i];
                if t.name != name {
                    tracing::warn!(target: "iodsim::registry", "type name {name} is deprecated; use {}", t.name);
                }
                Ok(t)
            }
            None => Err(UnknownType {
                name: name.to_owned(),
                suggestion: suggest::nearest(name, self.by_name.keys().copied()),
            }),
        }
    }

    /// The record of a Rust type, if registered.
    pub fn by_rust_type(&self, rust: RustTypeId) -> Option<&TypeInfo> {
        self.by_rust.get(&rust).map(|&i| &self.types[i])
    }

    /// The record of an object's concrete type.
    pub fn info_of(&self, o: &dyn Object) -> Option<&TypeInfo> {
        self.by_rust_type(o.as_any().type_id())
    }

    /// The type and its ancestors, most derived first.
    pub fn ancestors<'a>(&'a self, t: &'a TypeInfo) -> impl Iterator<Item = &'a TypeInfo> + 'a {
        std::iter::successors(Some(t), move |c| c.parent_index.map(|i| &self.types[i]))
    }

    /// Whether `name` is `base` or derives from it (through parents and aliases).
    pub fn is_subtype(&self, name: &str, base: &str) -> bool {
        let (Ok(t), Ok(b)) = (self.get(name), self.get(base)) else {
            return false;
        };
        self.derives_from(t, b)
    }

    /// Whether `t` is `base` or derives from it (both records of this registry).
    pub fn derives_from(&self, t: &TypeInfo, base: &TypeInfo) -> bool {
        self.ancestors(t).any(|a| std::ptr::eq(a, base))
    }

    /// Finds an attribute on the type or its ancestors.
    pub fn find_attribute<'a>(&'a self, t: &'a TypeInfo, name: &str) -> Option<&'a AttributeInfo> {
        self.ancestors(t).find_map(|a| a.own_attribute(name))
    }

    /// Finds a trace source on the type or its ancestors.
    pub fn find_trace<'a>(&'a self, t: &'a TypeInfo, name: &str) -> Option<&'a TraceInfo> {
        self.ancestors(t).find_map(|a| a.traces.iter().find(|tr| tr.name == name))
    }

    /// Every attribute of the type, most derived type first, each in declaration order (the
    /// order ns-3 applies initial values in).
    pub fn all_attributes<'a>(&'a self, t: &'a TypeInfo) -> impl Iterator<Item = &'a AttributeInfo> + 'a {
        self.ancestors(t).flat_map(|a| a.attributes.iter())
    }

    /// Every trace source of the type, most derived type first.
    pub fn all_traces<'a>(&'a self, t: &'a TypeInfo) -> impl Iterator<Item = &'a TraceInfo> + 'a {
        self.ancestors(t).flat_map(|a| a.traces.iter())
    }

    /// Names of all attributes of the type, for error messages.
    pub fn attribute_names(&self, t: &TypeInfo) -> Vec<&'static str> {
        self.all_attributes(t).map(|a| a.name).collect()
    }

    /// Views `o` (of concrete type `concrete`) as its ancestor `target`, following embedded
    /// parents. `None` if `target` is not an ancestor.
    pub(crate) fn project<'a>(
        &self,
        o: &'a dyn Object,
        concrete: &TypeInfo,
        target: &str,
    ) -> Option<&'a dyn Object> {
        let mut obj = o;
        for t in self.ancestors(concrete) {
            if same_name(t.name, target) {
                return Some(obj);
            }
            if let Some(e) = &t.embed {
                obj = (e.get)(obj)?;
            }
        }
        None
    }

    /// Mutable form of [`Registry::project`].
    pub(crate) fn project_mut<'a>(
        &self,
        o: &'a mut dyn Object,
        concrete: &TypeInfo,
        target: &str,
    ) -> Option<&'a mut dyn Object> {
        let mut obj = o;
        for t in self.ancestors(concrete) {
            if same_name(t.name, target) {
                return Some(obj);
            }
            if let Some(e) = &t.embed {
                obj = (e.get_mut)(obj)?;
            }
        }
        None
    }

    /// Views an object as interface `I`: through the caster of its concrete type or of an
    /// embedded parent.
    pub fn cast<'a, I: ?Sized + 'static>(&self, o: &'a dyn Object) -> Option<&'a I> {
        self.cast_in(o, self.info_of(o)?)
    }

    /// [`Registry::cast`] of an object whose concrete type `t` the caller knows (the object
    /// store keeps it): no lookup by Rust type. A wrong `t` finds nothing (the casters check
    /// the type), never a wrong object.
    pub fn cast_in<'a, I: ?Sized + 'static>(&self, o: &'a dyn Object, t: &TypeInfo) -> Option<&'a I> {
        let (mut obj, mut t) = (o, t);
        loop {
            if let Some(c) = t.caster::<I>() {
                return (c.get)(obj);
            }
            let e = t.embed.as_ref()?;
            obj = (e.get)(obj)?;
            t = &self.types[t.parent_index?];
        }
    }

    /// Mutable form of [`Registry::cast`].
    pub fn cast_mut<'a, I: ?Sized + 'static>(&self, o: &'a mut dyn Object) -> Option<&'a mut I> {
        let t = self.info_of(o)?;
        self.cast_mut_in(o, t)
    }

    /// Mutable form of [`Registry::cast_in`].
    pub fn cast_mut_in<'a, I: ?Sized + 'static>(
        &self,
        o: &'a mut dyn Object,
        t: &TypeInfo,
    ) -> Option<&'a mut I> {
        let (mut obj, mut t) = (o, t);
        loop {
            if let Some(c) = t.caster::<I>() {
                return (c.get_mut)(obj);
            }
            let e = t.embed.as_ref()?;
            obj = (e.get_mut)(obj)?;
            t = &self.types[t.parent_index?];
        }
    }

    /// Reads an attribute of an object of concrete type `concrete` at time `now`.
    pub fn get_attribute(
        &self,
        o: &dyn Object,
        concrete: &TypeInfo,
        attr: &AttributeInfo,
        now: crate::time::Time,
    ) -> Option<AttrValue> {
        let get = attr.get.as_ref()?;
        get(self.project(o, concrete, attr.declared_by)?, self, now)
    }

    /// Writes an already accepted value through the attribute's setter.
    pub fn set_attribute(
        &self,
        o: &mut dyn Object,
        concrete: &TypeInfo,
        attr: &AttributeInfo,
        value: AttrValue,
        cx: &mut SetCtx<'_>,
    ) -> Result<(), &'static str> {
        let set = attr.set.as_ref().ok_or("attribute has no setter")?;
        let target =
            self.project_mut(o, concrete, attr.declared_by).ok_or("attribute belongs to another type")?;
        set(target, value, cx)
    }

    /// Creates an object of a creatable type with its Rust defaults (no attribute applied).
    pub fn construct(&self, t: &TypeInfo) -> Result<Box<dyn Object>, FactoryError> {
        let ctor = t.constructor.ok_or(FactoryError::NotCreatable { type_name: t.name })?;
        Ok(ctor())
    }

    /// Parses `"ns3::Type"` or `"ns3::Type[A=v|B=w]"` into a checked factory of a type derived
    /// from `base`.
    pub fn parse_factory(&self, text: &str, base: &str) -> Result<ObjectFactory, FactoryError> {
        let syntax = |reason| FactoryError::Syntax { text: text.to_owned(), reason };
        let text = text.trim();
        let (name, body) = match text.find('[') {
            Some(i) => {
                let body = text[i + 1..].strip_suffix(']').ok_or_else(|| syntax("missing closing ']'"))?;
                (&text[..i], Some(body))
            }
            None => (text, None),
        };
        let mut pairs = Vec::new();
        for part in split_top_level(body.unwrap_or(""), '|').map_err(syntax)? {
            if part.is_empty() {
                continue;
            }
            let (k, v) = part.split_once('=').ok_or_else(|| syntax("expected Attribute=value"))?;
            pairs.push((k.trim().to_owned(), AttrInput::Str(v)));
        }
        self.make_factory(name, base, pairs)
    }

    /// Converts a JSON model object `{"name": ..., "attributes": [{"name": ..., "value": ...}]}`
    /// into a checked factory.
    pub fn factory_from_json(
        &self,
        json: &serde_json::Value,
        base: &str,
    ) -> Result<ObjectFactory, FactoryError> {
        let text = json.to_string();
        let syntax = |reason| FactoryError::Syntax { text: text.clone(), reason };
        let name =
            json.get("name").and_then(|n| n.as_str()).ok_or_else(|| syntax("missing string \"name\""))?;
        let mut pairs = Vec::new();
        if let Some(attrs) = json.get("attributes") {
            for a in attrs.as_array().ok_or_else(|| syntax("\"attributes\" must be an array"))? {
                let k = a
                    .get("name")
                    .and_then(|n| n.as_str())
                    .ok_or_else(|| syntax("attribute without \"name\""))?;
                let v = a.get("value").ok_or_else(|| syntax("attribute without \"value\""))?;
                pairs.push((k.to_owned(), AttrInput::Json(v)));
            }
        }
        self.make_factory(name, base, pairs)
    }

    fn make_factory(
        &self,
        name: &str,
        base: &str,
        pairs: Vec<(String, AttrInput<'_>)>,
    ) -> Result<ObjectFactory, FactoryError> {
        let t = self.get(name.trim()).map_err(FactoryError::UnknownType)?;
        if !self.is_subtype(t.name, base) {
            let base = self.get(base).map(|b| b.name).unwrap_or("?");
            return Err(FactoryError::NotDerived { type_name: t.name, base });
        }
        if !t.is_creatable() {
            return Err(FactoryError::NotCreatable { type_name: t.name });
        }
        let mut values = Vec::new();
        for (k, input) in pairs {
            let attr = self.settable_attribute(t, &k)?;
            let v = attr.kind.accept(input, self).map_err(|error| FactoryError::BadValue {
                type_name: t.name,
                attribute: attr.name,
                error,
            })?;
            values.push((attr.name, v));
        }
        Ok(ObjectFactory { type_name: t.name, values })
    }

    /// The attribute `name` of `t` if it can be given at construction, else a descriptive error.
    pub fn settable_attribute<'a>(
        &'a self,
        t: &'a TypeInfo,
        name: &str,
    ) -> Result<&'a AttributeInfo, FactoryError> {
        match self.find_attribute(t, name) {
            Some(a) if a.flags.construct => Ok(a),
            Some(a) => Err(FactoryError::NotSettable { type_name: t.name, attribute: a.name }),
            None => {
                let available = self.attribute_names(t);
                Err(FactoryError::UnknownAttribute {
                    type_name: t.name,
                    attribute: name.to_owned(),
                    suggestion: suggest::nearest(name, available.iter().copied()),
                    available,
                })
            }
        }
    }
}

/// Splits at `sep` outside of brackets.
fn split_top_level(s: &str, sep: char) -> Result<Vec<&str>, &'static str> {
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0i32, 0);
    for (i, c) in s.char_indices() {
        match c {
            '[' => depth += 1,
            ']' => {
                depth -= 1;
                if depth < 0 {
                    return Err("unbalanced ']'");
                }
            }
            c if c == sep && depth == 0 => {
                parts.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    if depth != 0 {
        return Err("unbalanced '['");
    }
    parts.push(&s[start..]);
    Ok(parts)
}
